//! The pure-Rust ray-tracing backend: a two-level compressed wide BVH built with obvhs.
//!
//! # Structure
//!
//! * **BLAS**: one eight-wide compressed BVH ("CWBVH", Ylitie, Karras, Laine 2017, "Efficient
//!   Incoherent Ray Traversal on GPUs Through Compressed Wide BVHs", HPG) per mesh, in object
//!   space, built by obvhs from a PLOC binary BVH (Meister, Bittner 2018, "Parallel Locally-Ordered
//!   Clustering for Bounding Volume Hierarchy Construction", IEEE TVCG) collapsed to eight-wide
//!   nodes. obvhs knows nothing about time, so each triangle's box is the union of its vertices
//!   over *all* time steps: vertices move linearly between steps, so this bounds the triangle at
//!   every time. A mesh used by several objects is built once.
//! * **TLAS**: one CWBVH over the objects. An object's box is its mesh box mapped through
//!   [`InstanceMotion::world_bounds`] (conservative over the whole motion), or the mesh box itself
//!   for [`Placement::World`]. Objects whose mesh has no triangles are left out.
//!
//! # Traversal
//!
//! For every object the TLAS yields, the object is skipped unless its time range contains the
//! ray time (Embree's rule, [`crate::geometry::TimeRange::contains`]). Instanced rays are taken
//! to object space with the inverse of [`InstanceMotion::at`] at the ray time (inverted once at
//! build time for static instances); the direction is *not* normalised, so
//! the ray parameter `t` is the same in both spaces and hits compare directly. Each triangle is
//! fetched at the ray time with [`TriangleMesh::triangle_at`] and tested with the watertight
//! test of Woop, Benthin and Wald (2013, "Watertight Ray/Triangle Intersection", JCGT 2(1)),
//! double-sided, with Embree's barycentrics `p = (1−u−v)·v0 + u·v1 + v·v2`. All motion rules come
//! from [`crate::geometry::motion`]; nothing is interpolated here.
//!
//! A hit is accepted for `t_min < t ≤ t_max`, the comparisons Embree's triangle intersectors make
//! (exclusive near bound, inclusive far bound). While searching for the closest hit the far bound
//! shrinks to the closest hit so far; `occluded` stops at the first accepted hit.
//!
//! Both levels are walked with obvhs's `traverse!` macro — the loop behind its `ray_traverse`
//! (closest hit) and `ray_traverse_miss` (any hit) — but with our own node test
//! (`intersect_node`) instead of `CwBvhNode::intersect_ray`, which
//!
//! * culls every box whose interval ends before `t = 1e-4` (a fixed epsilon, ignoring `t_min`),
//!   so hits closer than that, which Embree reports, would be lost;
//! * takes the octant from `d < 0` but the reciprocal from the sign bit, so a direction component
//!   of `-0.0` (as in `-Vec3::Z`) gets swapped slab planes and misses everything;
//! * is not conservative under rounding (Ize 2013, "Robust BVH Ray Traversal", JCGT 2(2)), and
//!   with its `±1/ε` reciprocal for zero components culls boxes whose face contains the origin:
//!   in this file's watertightness test it lets 1.9 % of the rays escape the cube (ours without
//!   the widening below lets some escape too).
//!
//! Ours uses the ray's `t_min`, picks near/far planes and reciprocal signs from the same sign
//! bit, and widens each slab interval by a few ulps of the quantities it was computed from.
//!
//! Queries allocate nothing: the traversal stacks are fixed arrays on the call stack.

use std::time::Duration;

use glam::{Affine3A, UVec2, Vec3, Vec3A, Vec4};
use obvhs::{
    aabb::Aabb,
    cwbvh::{builder::build_cwbvh, node::extract_byte64, node::CwBvhNode, CwBvh},
    traverse, BvhBuildParams,
};
use rayon::prelude::*;

use super::{Accel, AccelError, Backend, Hit, Ray};
use crate::geometry::{Geometry, InstanceMotion, Object, Placement, TriangleMesh};

/// The obvhs build preset for both levels: `very_fast_build` (PLOC search radius 1, 1 %
/// reinsertion, up to 3 triangles per leaf). The higher-quality presets built slower and traced
/// no faster on million-triangle meshes (ARCHITECTURE.md, "Benchmarks"; `strata bench` measures
/// the backends). Debug builds also run obvhs's validation: about 4 s for 1.3M triangles.
pub const BUILD_PARAMS: BvhBuildParams = BvhBuildParams::very_fast_build();

/// Largest magnitude used for a reciprocal direction component (for components that are zero or
/// nearly so). Finite, so that `0 · inv` is never NaN in the slab test; large enough that the slab
/// of a box up to ~10⁸ units across still spans every `t` that matters.
const MAX_INV_DIR: f32 = 1.0e30;

/// Relative widening of each slab interval: the slab test's rounding error (about 4 ulps of the
/// quantities it sums) and the builder's quantisation rounding (about 1 ulp of the node extent),
/// with margin.
const SLAB_SLACK: f32 = 8.0 * f32::EPSILON;

/// The obvhs backend: one CWBVH per mesh under one CWBVH over the objects.
///
/// Holds a copy of the geometry. Build times are in [`BUILD_PARAMS`].
pub struct BvhAccel {
    /// A copy of the scene geometry (the accelerator must own what it traverses).
    geometry: Geometry,
    /// One BLAS per mesh; `None` for meshes without triangles or not used by any object.
    blas: Vec<Option<CwBvh>>,
    /// BVH over the traceable objects.
    tlas: CwBvh,
    /// TLAS primitive slot (position in `tlas.primitive_indices` order) → object index.
    tlas_objects: Vec<u32>,
    /// How to take a world ray into each object's space.
    to_object: Vec<ToObject>,
}

/// How a world ray reaches an object's space.
#[derive(Clone, Copy, Debug)]
enum ToObject {
    /// The mesh is in world space.
    Identity,
    /// A fixed instance: the world-to-object transform, inverted once at build time.
    Static(Affine3A),
    /// A moving instance: invert `InstanceMotion::at` at the ray time.
    Moving,
}

impl BvhAccel {
    /// Builds the two-level BVH for `geometry` with [`BUILD_PARAMS`].
    pub fn build(geometry: &Geometry) -> Result<Self, AccelError> {
        Self::build_with(geometry, BUILD_PARAMS)
    }

    /// Builds the two-level BVH with the given obvhs preset.
    pub fn build_with(geometry: &Geometry, params: BvhBuildParams) -> Result<Self, AccelError> {
        super::validate(geometry)?;

        // BLAS for every non-empty mesh some object uses, in parallel over meshes.
        let mut used = vec![false; geometry.meshes.len()];
        for o in &geometry.objects {
            used[o.mesh as usize] = true;
        }
        let blas: Vec<Option<CwBvh>> = geometry
            .meshes
            .par_iter()
            .zip(used.par_iter())
            .map(|(mesh, &used)| (used && !mesh.is_empty()).then(|| build_blas(mesh, params)))
            .collect();

        // TLAS over the objects that have triangles.
        let mut boxes = Vec::with_capacity(geometry.objects.len());
        let mut objects = Vec::with_capacity(geometry.objects.len());
        for (i, o) in geometry.objects.iter().enumerate() {
            if blas[o.mesh as usize].is_none() {
                continue;
            }
            let b = object_bounds(o, &geometry.meshes[o.mesh as usize]);
            if !(b.min.is_finite() && b.max.is_finite()) {
                return Err(AccelError::InvalidGeometry(format!(
                    "object {i}: non-finite bounds (bad instance transform?)"
                )));
            }
            boxes.push(b);
            objects.push(i as u32);
        }
        let tlas = if boxes.is_empty() {
            CwBvh::default()
        } else {
            build_cwbvh(&boxes, params, &mut Duration::default())
        };
        // Resolve the TLAS's primitive order once, so traversal maps a slot straight to an object.
        let tlas_objects = tlas.primitive_indices.iter().map(|&p| objects[p as usize]).collect();

        let to_object = geometry
            .objects
            .iter()
            .map(|o| match &o.placement {
                Placement::World => ToObject::Identity,
                Placement::Instance(InstanceMotion::Static(m)) => ToObject::Static(m.inverse()),
                Placement::Instance(_) => ToObject::Moving,
            })
            .collect();

        Ok(BvhAccel { geometry: geometry.clone(), blas, tlas, tlas_objects, to_object })
    }

    /// The closest hit (`ANY_HIT = false`) or the first hit found (`ANY_HIT = true`) in
    /// `(t_min, t_max]`.
    #[inline]
    fn trace<const ANY_HIT: bool>(&self, ray: &Ray) -> Option<Hit> {
        if self.tlas.nodes.is_empty() {
            return None;
        }
        let world = RayFrame::new(ray.o, ray.d, ray.t_min);
        let mut t_max = ray.t_max;
        let mut best = None;

        let mut state = self.tlas.new_traversal(Vec3A::ZERO);
        state.oct_inv4 = world.node.oct_inv4;
        let mut node: &CwBvhNode;
        'done: {
            traverse!(self.tlas, node, state, intersect_node(node, &world.node, t_max), {
                let object = self.tlas_objects[state.primitive_id as usize];
                if let Some(hit) = self.trace_object::<ANY_HIT>(object, ray, &world, t_max) {
                    t_max = hit.t;
                    best = Some(hit);
                    if ANY_HIT {
                        break 'done;
                    }
                }
            });
        }
        best
    }

    /// Traces `ray` through one object's BLAS with far bound `t_max`.
    #[inline]
    fn trace_object<const ANY_HIT: bool>(
        &self,
        object: u32,
        ray: &Ray,
        world: &RayFrame,
        mut t_max: f32,
    ) -> Option<Hit> {
        let o = &self.geometry.objects[object as usize];
        if !o.time_range.contains(ray.time) {
            return None;
        }
        let blas = self.blas[o.mesh as usize].as_ref()?;
        let mesh = &self.geometry.meshes[o.mesh as usize];

        // Take the ray to object space (direction not normalised: same t in both spaces).
        let local;
        let frame = match self.to_object[object as usize] {
            ToObject::Identity => world,
            ToObject::Static(w2o) => {
                local = RayFrame::new(w2o.transform_point3(ray.o), w2o.transform_vector3(ray.d), ray.t_min);
                &local
            }
            ToObject::Moving => {
                let Placement::Instance(motion) = &o.placement else { unreachable!() };
                let w2o = motion.at(&o.time_range, ray.time).inverse();
                local = RayFrame::new(w2o.transform_point3(ray.o), w2o.transform_vector3(ray.d), ray.t_min);
                &local
            }
        };
        if !frame.is_finite() {
            return None;
        }

        let mut hit = None;
        let mut state = blas.new_traversal(Vec3A::ZERO);
        state.oct_inv4 = frame.node.oct_inv4;
        let mut node: &CwBvhNode;
        'found: {
            traverse!(blas, node, state, intersect_node(node, &frame.node, t_max), {
                let prim = blas.primitive_indices[state.primitive_id as usize];
                let tri = mesh.triangle_at(prim, &o.time_range, ray.time);
                if let Some((t, u, v)) = intersect_triangle(&frame.tri, &tri, ray.t_min, t_max) {
                    t_max = t;
                    hit = Some(Hit { t, geom_id: object, prim_id: prim, u, v });
                    if ANY_HIT {
                        break 'found;
                    }
                }
            });
        }
        hit
    }
}

impl Accel for BvhAccel {
    fn intersect(&self, ray: &Ray) -> Option<Hit> {
        self.trace::<false>(ray)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.trace::<true>(ray).is_some()
    }

    fn backend(&self) -> Backend {
        Backend::Bvh
    }
}

/// Builds one mesh's BLAS over its triangles' boxes, each the union over all time steps.
fn build_blas(mesh: &TriangleMesh, params: BvhBuildParams) -> CwBvh {
    let boxes: Vec<Aabb> = mesh
        .indices
        .iter()
        .map(|idx| {
            let mut b = Aabb::INVALID;
            for step in &mesh.positions {
                for &i in idx {
                    b.extend(step[i as usize].into());
                }
            }
            b
        })
        .collect();
    build_cwbvh(&boxes, params, &mut Duration::default())
}

/// An object's world box over its whole motion.
fn object_bounds(object: &Object, mesh: &TriangleMesh) -> Aabb {
    let (lo, hi) = mesh.bounds();
    let (lo, hi) = match &object.placement {
        Placement::World => (lo, hi),
        Placement::Instance(m) => m.world_bounds(lo, hi),
    };
    Aabb::new(lo.into(), hi.into())
}

/// A ray prepared for both tests, in one space.
struct RayFrame {
    node: NodeRay,
    tri: ShearedRay,
}

impl RayFrame {
    #[inline]
    fn new(o: Vec3, d: Vec3, t_min: f32) -> Self {
        RayFrame { node: NodeRay::new(o, d, t_min), tri: ShearedRay::new(o, d) }
    }

    #[inline]
    fn is_finite(&self) -> bool {
        self.node.o.is_finite() && self.tri.s.is_finite()
    }
}

/// A ray prepared for the CWBVH node test.
struct NodeRay {
    o: Vec3A,
    /// Reciprocal direction, sign taken from the direction's sign bit, magnitude ≤ [`MAX_INV_DIR`].
    inv: Vec3A,
    /// Per axis: whether the direction's sign bit is set (then the near plane is the box's max).
    neg: [bool; 3],
    /// obvhs's child-ordering octant code, from the same sign bits.
    oct_inv4: u32,
    t_min: f32,
}

impl NodeRay {
    #[inline]
    fn new(o: Vec3, d: Vec3, t_min: f32) -> Self {
        let inv =
            d.to_array().map(|c| if c.abs() > 1.0 / MAX_INV_DIR { 1.0 / c } else { MAX_INV_DIR.copysign(c) });
        let neg = d.to_array().map(f32::is_sign_negative);
        // obvhs's encoding: each byte holds the bits of the axes the ray runs *up* (x = 4, y = 2, z = 1).
        let oct_inv4 = (if neg[0] { 0 } else { 0x0404_0404 })
            | (if neg[1] { 0 } else { 0x0202_0202 })
            | (if neg[2] { 0 } else { 0x0101_0101 });
        NodeRay { o: o.into(), inv: Vec3A::from_array(inv), neg, oct_inv4, t_min }
    }
}

/// Which of a CWBVH node's eight children `ray` enters within `[ray.t_min, t_max]`, as the hit
/// mask obvhs's `traverse!` expects (inner children in the top byte, leaf triangles in the low
/// 24 bits).
///
/// Slab test on the quantised child boxes (Ylitie et al. 2017), four children at a time,
/// with each slab interval widened by [`SLAB_SLACK`] times the magnitudes it was computed from,
/// so that rounding never culls a box the ray touches.
#[inline(always)]
fn intersect_node(node: &CwBvhNode, ray: &NodeRay, t_max: f32) -> u32 {
    // Child plane q (0..=255 on the node grid) is at p + q·e, so its t is q·a + b.
    let a = node.compute_extent() * ray.inv;
    let b = (Vec3A::from(node.p) - ray.o) * ray.inv;
    let slack = (b.abs() + a.abs() * 255.0) * SLAB_SLACK;
    let (b_near, b_far) = (b - slack, b + slack);

    let (child_bits8, bit_index8) = node.get_child_and_index_bits(ray.oct_inv4);
    let t_min4 = Vec4::splat(ray.t_min);
    let t_max4 = Vec4::splat(t_max);

    // The near and far t of one axis for four children.
    #[inline(always)]
    fn slab(
        lo: &[u8; 8],
        hi: &[u8; 8],
        i: usize,
        neg: bool,
        a: f32,
        b_near: f32,
        b_far: f32,
    ) -> (Vec4, Vec4) {
        let q = |v: &[u8; 8]| Vec4::new(v[i] as f32, v[i + 1] as f32, v[i + 2] as f32, v[i + 3] as f32);
        let (near, far) = if neg { (q(hi), q(lo)) } else { (q(lo), q(hi)) };
        (near * a + Vec4::splat(b_near), far * a + Vec4::splat(b_far))
    }

    let mut hit_mask = 0;
    for i in [0, 4] {
        let (nx, fx) = slab(&node.child_min_x, &node.child_max_x, i, ray.neg[0], a.x, b_near.x, b_far.x);
        let (ny, fy) = slab(&node.child_min_y, &node.child_max_y, i, ray.neg[1], a.y, b_near.y, b_far.y);
        let (nz, fz) = slab(&node.child_min_z, &node.child_max_z, i, ray.neg[2], a.z, b_near.z, b_far.z);
        let near = nx.max(ny).max(nz).max(t_min4);
        let far = fx.min(fy).min(fz).min(t_max4);
        let mask = near.cmple(far).bitmask();
        for j in 0..4 {
            if mask & (1 << j) != 0 {
                hit_mask |= extract_byte64(child_bits8, i + j) << extract_byte64(bit_index8, i + j);
            }
        }
    }
    hit_mask
}

/// A ray prepared for the watertight triangle test: the axis permutation and shear of
/// Woop et al. 2013 (computed once per ray and space, not per triangle).
struct ShearedRay {
    o: Vec3,
    /// `[kx, ky, kz]`: `kz` is the dominant direction axis; `kx, ky` keep the winding.
    k: [usize; 3],
    /// `(Sx, Sy, Sz)`: shear and scale that map the direction to `(0, 0, 1)`.
    s: Vec3,
}

impl ShearedRay {
    #[inline]
    fn new(o: Vec3, d: Vec3) -> Self {
        let a = d.abs();
        let kz = if a.x > a.y {
            if a.x > a.z {
                0
            } else {
                2
            }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let s = Vec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
        ShearedRay { o, k: [kx, ky, kz], s }
    }
}

/// Watertight, double-sided ray/triangle intersection: Woop, Benthin, Wald 2013, "Watertight
/// Ray/Triangle Intersection", Journal of Computer Graphics Techniques 2(1), 65–82.
///
/// The triangle is moved into the ray's sheared space, where the ray is the +z axis from the
/// origin; the 2D edge functions there have exact signs on shared edges and vertices (they are
/// recomputed in double precision when one is zero), so a ray through an edge or vertex of a
/// closed mesh hits at least one of the triangles sharing it.
///
/// Returns `(t, u, v)` with `p = (1−u−v)·v0 + u·v1 + v·v2` (Embree's barycentrics) if the ray
/// hits with `t_min < t ≤ t_max`; degenerate triangles never hit.
#[inline(always)]
fn intersect_triangle(ray: &ShearedRay, tri: &[Vec3; 3], t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
    let [kx, ky, kz] = ray.k;
    let s = ray.s;
    // Vertices relative to the ray origin, sheared so the ray runs along +z.
    let a = tri[0] - ray.o;
    let b = tri[1] - ray.o;
    let c = tri[2] - ray.o;
    let (ax, ay) = (a[kx] - s.x * a[kz], a[ky] - s.y * a[kz]);
    let (bx, by) = (b[kx] - s.x * b[kz], b[ky] - s.y * b[kz]);
    let (cx, cy) = (c[kx] - s.x * c[kz], c[ky] - s.y * c[kz]);

    // Scaled barycentrics (2D edge functions); redo in f64 if any is exactly zero.
    let mut u = cx * by - cy * bx;
    let mut v = ax * cy - ay * cx;
    let mut w = bx * ay - by * ax;
    if u == 0.0 || v == 0.0 || w == 0.0 {
        let edge = |p: f32, q: f32, r: f32, s: f32| (p as f64 * q as f64 - r as f64 * s as f64) as f32;
        u = edge(cx, by, cy, bx);
        v = edge(ax, cy, ay, cx);
        w = edge(bx, ay, by, ax);
    }

    // Double-sided: outside only if the signs are mixed.
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }

    // Scaled hit distance, then the depth test on the true t.
    let t_scaled = u * (s.z * a[kz]) + v * (s.z * b[kz]) + w * (s.z * c[kz]);
    let rcp = 1.0 / det;
    let t = t_scaled * rcp;
    if t > t_min && t <= t_max {
        Some((t, v * rcp, w * rcp))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;
    use std::f32::consts::{FRAC_1_SQRT_2, FRAC_PI_2};

    use glam::Quat;
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    use super::*;
    use crate::geometry::motion::box_corners;
    use crate::geometry::{QuatDecomposition, TimeRange};

    fn object(mesh: u32, placement: Placement, time_range: TimeRange) -> Object {
        Object { mesh, placement, time_range }
    }

    /// One world-space mesh, existing at all times.
    fn world(mesh: TriangleMesh) -> Geometry {
        Geometry { meshes: vec![mesh], objects: vec![object(0, Placement::World, TimeRange::FULL)] }
    }

    fn build(g: &Geometry) -> BvhAccel {
        BvhAccel::build(g).expect("build")
    }

    fn ray(o: Vec3, d: Vec3, time: f32) -> Ray {
        Ray::new(o, d, time)
    }

    /// The world-space point of `hit` from its barycentrics, through the shared geometry code.
    fn hit_point(g: &Geometry, hit: &Hit, time: f32) -> Vec3 {
        let [a, b, c] = g.world_triangle(hit.geom_id, hit.prim_id, time);
        a * (1.0 - hit.u - hit.v) + b * hit.u + c * hit.v
    }

    /// The 12-triangle surface of a box.
    fn box_mesh(lo: Vec3, hi: Vec3) -> TriangleMesh {
        // Corner i has x = hi if i & 4, y = hi if i & 2, z = hi if i & 1.
        let faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
        let indices = faces.iter().flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]]).collect();
        TriangleMesh::new(box_corners(lo, hi).to_vec(), indices)
    }

    /// A quad `[x0, x0+1] × [0, 1]` at height `z` for each time step (two triangles).
    fn moving_quad(steps: &[(f32, f32)]) -> TriangleMesh {
        let positions = steps
            .iter()
            .map(|&(x, z)| {
                vec![
                    Vec3::new(x, 0.0, z),
                    Vec3::new(x + 1.0, 0.0, z),
                    Vec3::new(x + 1.0, 1.0, z),
                    Vec3::new(x, 1.0, z),
                ]
            })
            .collect();
        TriangleMesh { positions, normals: None, uvs: None, indices: vec![[0, 1, 2], [0, 2, 3]] }
    }

    /// The closed surface of the cube `[-n/2, n/2]³` split into `n × n` quads per face, with shared
    /// (welded) vertices at integer coordinates, so positions and edge midpoints are exact.
    fn lattice_cube(n: i32) -> TriangleMesh {
        let mut index: HashMap<[i32; 3], u32> = HashMap::new();
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        let mut vertex = |p: [i32; 3]| {
            *index.entry(p).or_insert_with(|| {
                positions
                    .push(Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32) - Vec3::splat(n as f32 / 2.0));
                positions.len() as u32 - 1
            })
        };
        for axis in 0..3 {
            for side in [0, n] {
                for i in 0..n {
                    for j in 0..n {
                        let at = |di: i32, dj: i32| {
                            let mut p = [0; 3];
                            p[axis] = side;
                            p[(axis + 1) % 3] = i + di;
                            p[(axis + 2) % 3] = j + dj;
                            p
                        };
                        let q = [at(0, 0), at(1, 0), at(1, 1), at(0, 1)].map(&mut vertex);
                        indices.push([q[0], q[1], q[2]]);
                        indices.push([q[0], q[2], q[3]]);
                    }
                }
            }
        }
        TriangleMesh::new(positions, indices)
    }

    /// A unit icosphere (the scene loader's), with welded vertices and no shading normals.
    fn icosphere(levels: u32) -> TriangleMesh {
        let mut m = crate::geometry::shapes::sphere(Vec3::ZERO, 1.0, levels);
        m.normals = None;
        m
    }

    fn unit_vector(rng: &mut Pcg64Mcg) -> Vec3 {
        let z = rng.random_range(-1.0f32..1.0);
        let phi = rng.random_range(0.0f32..std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    #[test]
    fn single_triangle_analytic_hit_miss_and_bounds() {
        let tri = vec![Vec3::new(0.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 2.0), Vec3::new(0.0, 1.0, 2.0)];
        let g = world(TriangleMesh::new(tri, vec![[0, 1, 2]]));
        let a = build(&g);
        assert_eq!(a.backend(), Backend::Bvh);

        // Straight up at (0.2, 0.3): t = 2, u = 0.2 (weight of v1), v = 0.3 (weight of v2).
        let h = a.intersect(&ray(Vec3::new(0.2, 0.3, 0.0), Vec3::Z, 0.5)).expect("hit");
        assert_eq!((h.geom_id, h.prim_id), (0, 0));
        assert!((h.t - 2.0).abs() < 1e-6 && (h.u - 0.2).abs() < 1e-6 && (h.v - 0.3).abs() < 1e-6, "{h:?}");

        // From behind (double-sided), with an unnormalised direction: t scales with 1/|d|.
        let h =
            a.intersect(&ray(Vec3::new(0.2, 0.3, 4.0), Vec3::new(0.0, 0.0, -4.0), 0.5)).expect("back hit");
        assert!((h.t - 0.5).abs() < 1e-6 && (h.u - 0.2).abs() < 1e-6 && (h.v - 0.3).abs() < 1e-6, "{h:?}");

        // Oblique: from (0.1, 0.1, 0) towards (0.5, 0.25, 2).
        let d = Vec3::new(0.4, 0.15, 2.0);
        let h = a.intersect(&ray(Vec3::new(0.1, 0.1, 0.0), d, 0.5)).expect("oblique hit");
        assert!((h.t - 1.0).abs() < 1e-6 && (h.u - 0.5).abs() < 1e-6 && (h.v - 0.25).abs() < 1e-6, "{h:?}");

        // Misses: beyond the hypotenuse, left of the triangle, pointing away.
        for (o, d) in [
            (Vec3::new(0.6, 0.6, 0.0), Vec3::Z),
            (Vec3::new(-0.1, 0.5, 0.0), Vec3::Z),
            (Vec3::new(0.2, 0.3, 0.0), -Vec3::Z),
            (Vec3::new(0.2, 0.3, 3.0), Vec3::Z),
        ] {
            assert_eq!(a.intersect(&ray(o, d, 0.5)), None, "{o} {d}");
            assert!(!a.occluded(&ray(o, d, 0.5)));
        }

        // The interval is (t_min, t_max]: a hit at exactly t_max counts, at exactly t_min does not.
        let base = ray(Vec3::new(0.2, 0.3, 0.0), Vec3::Z, 0.5);
        for (t_min, t_max, expect) in
            [(0.0, 1.99, false), (0.0, 2.0, true), (1.99, 2.01, true), (2.0, 3.0, false), (2.01, 9.0, false)]
        {
            let r = Ray { t_min, t_max, ..base };
            assert_eq!(a.intersect(&r).is_some(), expect, "[{t_min}, {t_max}]");
            assert_eq!(a.occluded(&r), expect, "[{t_min}, {t_max}]");
        }
    }

    #[test]
    fn negative_zero_directions_and_very_close_hits() {
        // obvhs's own node test misses both of these (see the module docs).
        let tri = vec![Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];
        let g = world(TriangleMesh::new(tri, vec![[0, 1, 2]]));
        let a = build(&g);
        for d in [-Vec3::Z, Vec3::new(-0.0, -0.0, -1.0), Vec3::new(-0.0, 0.0, -2.0)] {
            let h = a.intersect(&ray(Vec3::new(0.1, 0.1, 3.0), d, 0.0)).expect("hit with -0.0 components");
            assert!((h.t * d.length() - 3.0).abs() < 1e-6);
        }
        let h = a.intersect(&ray(Vec3::new(0.1, 0.1, 5e-5), -Vec3::Z, 0.0)).expect("hit at t = 5e-5");
        assert!((h.t - 5e-5).abs() < 1e-9);
        assert!(a.occluded(&ray(Vec3::new(0.1, 0.1, 1e-6), -Vec3::Z, 0.0)));
    }

    /// Every ray from inside a closed mesh hits it, including rays aimed exactly at vertices and
    /// edges shared by several triangles.
    #[test]
    fn closed_meshes_are_watertight() {
        let mut rng = Pcg64Mcg::seed_from_u64(0x5eed_0001);
        const N: usize = 100_000;

        // Lattice cube [-4, 4]³: integer vertices, half-integer edge midpoints, both exact.
        let cube = lattice_cube(8);
        let g = world(cube.clone());
        let a = build(&g);
        let verts = &cube.positions[0];
        for k in 0..N {
            let o = match k % 3 {
                // Lattice points inside: ray directions through vertices are exact integers.
                0 => Vec3::new(
                    rng.random_range(-3..=3) as f32,
                    rng.random_range(-3..=3) as f32,
                    rng.random_range(-3..=3) as f32,
                ),
                _ => Vec3::new(
                    rng.random_range(-3.99..3.99),
                    rng.random_range(-3.99..3.99),
                    rng.random_range(-3.99..3.99),
                ),
            };
            let tri = cube.indices[rng.random_range(0..cube.len())];
            let (i, j) = (tri[rng.random_range(0..3)] as usize, tri[rng.random_range(0..3)] as usize);
            let d = match k % 4 {
                0 => unit_vector(&mut rng),
                1 => verts[i] - o,
                // An edge midpoint (a vertex if i == j).
                2 => (verts[i] + verts[j]) * 0.5 - o,
                _ => verts[i].lerp(verts[j], rng.random::<f32>()) - o,
            };
            let r = ray(o, d, 0.5);
            let h = a.intersect(&r).unwrap_or_else(|| panic!("ray {k} escaped the cube: {r:?}"));
            let p = r.at(h.t);
            assert!((p.abs().max_element() - 4.0).abs() < 1e-4, "ray {k}: hit at {p} is not on the cube");
            assert!(a.occluded(&r), "ray {k}: occluded disagrees");
        }

        // Icosphere: 20·4⁴ = 5120 triangles; its faces are at least 0.99 from the centre.
        let sphere = icosphere(4);
        let g = world(sphere.clone());
        let a = build(&g);
        let verts = &sphere.positions[0];
        for k in 0..N {
            let o =
                if k % 10 == 0 { Vec3::ZERO } else { unit_vector(&mut rng) * rng.random_range(0.0f32..0.9) };
            let tri = sphere.indices[rng.random_range(0..sphere.len())];
            let (i, j) = (tri[rng.random_range(0..3)] as usize, tri[rng.random_range(0..3)] as usize);
            let d = match k % 4 {
                0 => unit_vector(&mut rng),
                1 => verts[i] - o,
                2 => (verts[i] + verts[j]) * 0.5 - o,
                _ => verts[i].lerp(verts[j], rng.random::<f32>()) - o,
            };
            let r = ray(o, d, 0.5);
            let h = a.intersect(&r).unwrap_or_else(|| panic!("ray {k} escaped the sphere: {r:?}"));
            let len = r.at(h.t).length();
            assert!((0.99..=1.0001).contains(&len), "ray {k}: hit at radius {len}");
            assert!(a.occluded(&r), "ray {k}: occluded disagrees");
        }
    }

    #[test]
    fn deforming_mesh_is_hit_where_the_interpolated_mesh_is() {
        // Three steps at t = 0, 0.5, 1: x offset 0 → 2 → 6, height 1 → 2 → 0.
        let g = world(moving_quad(&[(0.0, 1.0), (2.0, 2.0), (6.0, 0.0)]));
        let a = build(&g);
        let up = |x: f32, time: f32| ray(Vec3::new(x, 0.5, -5.0), Vec3::Z, time);
        // (time, x offset, height) of the linearly interpolated quad.
        for (time, x0, z) in
            [(0.0, 0.0, 1.0), (0.25, 1.0, 1.5), (0.5, 2.0, 2.0), (0.75, 4.0, 1.0), (1.0, 6.0, 0.0)]
        {
            for x in [x0 + 0.01, x0 + 0.5, x0 + 0.99] {
                let h = a.intersect(&up(x, time)).unwrap_or_else(|| panic!("miss at time {time}, x {x}"));
                assert!((h.t - (z + 5.0)).abs() < 1e-5, "time {time}: t = {}", h.t);
                let p = hit_point(&g, &h, time);
                assert!((p - Vec3::new(x, 0.5, z)).length() < 1e-5, "time {time}: hit at {p}");
            }
            for x in [x0 - 0.01, x0 + 1.01] {
                assert_eq!(a.intersect(&up(x, time)), None, "time {time}, x {x}");
                assert!(!a.occluded(&up(x, time)));
            }
        }
    }

    #[test]
    fn time_range_limits_existence_and_spreads_steps() {
        // A static quad that exists for [0.25, 0.75) only.
        let range = TimeRange { start: 0.25, end: 0.75 };
        let quad = TriangleMesh::new(
            vec![
                Vec3::new(-9.0, -9.0, 1.0),
                Vec3::new(9.0, -9.0, 1.0),
                Vec3::new(9.0, 9.0, 1.0),
                Vec3::new(-9.0, 9.0, 1.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let g = Geometry { meshes: vec![quad], objects: vec![object(0, Placement::World, range)] };
        let a = build(&g);
        for (time, expect) in [
            (0.1, false),
            (0.2499, false),
            (0.25, true),
            (0.5, true),
            (0.7499, true),
            (0.75, false),
            (0.8, false),
        ] {
            let r = ray(Vec3::ZERO, Vec3::Z, time);
            assert_eq!(a.intersect(&r).is_some(), expect, "time {time}");
            assert_eq!(a.occluded(&r), expect, "time {time}");
        }

        // Two steps spread over [0.25, 0.75): at time 0.375 the quad is a quarter of the way from
        // x = 0 to x = 2, so it covers [0.5, 1.5].
        let g = Geometry {
            meshes: vec![moving_quad(&[(0.0, 1.0), (2.0, 1.0)])],
            objects: vec![object(0, Placement::World, range)],
        };
        let a = build(&g);
        let up = |x: f32, time: f32| ray(Vec3::new(x, 0.5, 0.0), Vec3::Z, time);
        assert!(a.intersect(&up(0.51, 0.375)).is_some() && a.intersect(&up(1.49, 0.375)).is_some());
        assert!(a.intersect(&up(0.49, 0.375)).is_none() && a.intersect(&up(1.51, 0.375)).is_none());
        let h = a.intersect(&up(0.75, 0.375)).unwrap();
        assert!((hit_point(&g, &h, 0.375) - Vec3::new(0.75, 0.5, 1.0)).length() < 1e-5);
    }

    #[test]
    fn instance_translation_keys() {
        let quad = moving_quad(&[(0.0, 0.0)]);
        let keys = [Vec3::ZERO, Vec3::new(4.0, 0.0, 2.0)];
        let motions = [
            InstanceMotion::Matrices(keys.map(Affine3A::from_translation).to_vec()),
            InstanceMotion::Quaternions(
                keys.map(|t| QuatDecomposition::from_trs(t, Quat::IDENTITY, Vec3::ONE)).to_vec(),
            ),
        ];
        for motion in motions {
            let g = Geometry {
                meshes: vec![quad.clone()],
                objects: vec![object(0, Placement::Instance(motion), TimeRange::FULL)],
            };
            let a = build(&g);
            // At time 0.5 the quad is translated by (2, 0, 1): x in [2, 3] at height 1.
            let h = a.intersect(&ray(Vec3::new(2.5, 0.5, -5.0), Vec3::Z, 0.5)).expect("hit");
            assert!((h.t - 6.0).abs() < 1e-5, "t = {}", h.t);
            assert!((hit_point(&g, &h, 0.5) - Vec3::new(2.5, 0.5, 1.0)).length() < 1e-5);
            assert!(a.intersect(&ray(Vec3::new(1.9, 0.5, -5.0), Vec3::Z, 0.5)).is_none());
            // At time 0 and 1, the keys themselves.
            assert!(
                (a.intersect(&ray(Vec3::new(0.5, 0.5, -5.0), Vec3::Z, 0.0)).unwrap().t - 5.0).abs() < 1e-5
            );
            assert!(
                (a.intersect(&ray(Vec3::new(4.5, 0.5, -5.0), Vec3::Z, 1.0)).unwrap().t - 7.0).abs() < 1e-5
            );
        }
    }

    /// A bar of length 2 along +x spins 90° about y. Half-way, quaternion keys put its tip at the
    /// 45° position at full length; matrix keys (entry-wise lerp) at length 2·cos 45°.
    #[test]
    fn instance_rotation_quaternion_vs_matrix_keys() {
        let (len, w) = (2.0, 0.1);
        let bar = box_mesh(Vec3::new(0.0, -w, -w), Vec3::new(len, w, w));
        let spin = Quat::from_rotation_y(FRAC_PI_2); // x → −z
        let quat = InstanceMotion::Quaternions(vec![
            QuatDecomposition::default(),
            QuatDecomposition::from_trs(Vec3::ZERO, spin, Vec3::ONE),
        ]);
        let matrix = InstanceMotion::Matrices(vec![Affine3A::IDENTITY, Affine3A::from_quat(spin)]);
        let g = Geometry {
            meshes: vec![bar],
            objects: vec![
                object(0, Placement::Instance(quat), TimeRange::FULL),
                object(0, Placement::Instance(matrix), TimeRange::FULL),
            ],
        };
        let only = |i: usize| Geometry { meshes: g.meshes.clone(), objects: vec![g.objects[i].clone()] };
        let (gq, gm) = (only(0), only(1));
        let (aq, am) = (build(&gq), build(&gm));
        let diag = Vec3::new(FRAC_1_SQRT_2, 0.0, -FRAC_1_SQRT_2);

        // Along the 45° line towards the pivot: the bar's end face.
        let r = ray(diag * 5.0, -diag, 0.5);
        let hq = aq.intersect(&r).expect("quaternion bar");
        let hm = am.intersect(&r).expect("matrix bar");
        assert!((hq.t - (5.0 - len)).abs() < 1e-4, "quaternion tip at {}", 5.0 - hq.t);
        assert!((hm.t - (5.0 - len * FRAC_1_SQRT_2)).abs() < 1e-4, "matrix tip at {}", 5.0 - hm.t);
        assert!((hit_point(&gq, &hq, 0.5) - diag * len).length() < 1e-4);
        assert!((hit_point(&gm, &hm, 0.5) - diag * len * FRAC_1_SQRT_2).length() < 1e-4);

        // Straight down at radius 1.9 on the 45° line: only the full-length bar is there.
        let down = ray(diag * 1.9 + Vec3::Y * 5.0, -Vec3::Y, 0.5);
        let h = aq.intersect(&down).expect("quaternion bar from above");
        assert!((h.t - (5.0 - w)).abs() < 1e-4);
        assert!(am.intersect(&down).is_none() && !am.occluded(&down));

        // At the keys both agree: tip at (2, 0, 0) at time 0 and (0, 0, −2) at time 1.
        for (time, tip) in [(0.0, Vec3::new(len, 0.0, 0.0)), (1.0, Vec3::new(0.0, 0.0, -len))] {
            let r = ray(tip * 2.5, -tip, time);
            for a in [&aq, &am] {
                assert!((a.intersect(&r).unwrap().t - 1.5).abs() < 1e-4, "time {time}");
            }
        }

        // Both together: the closest is the quaternion bar, object 0.
        let both = build(&g);
        let h = both.intersect(&r).unwrap();
        assert_eq!(h.geom_id, 0);
        assert!((h.t - hq.t).abs() < 1e-6);
    }

    #[test]
    fn closest_hit_across_objects_and_shared_meshes() {
        let cube = box_mesh(Vec3::splat(-0.5), Vec3::splat(0.5));
        let wall = TriangleMesh::new(
            vec![Vec3::new(3.0, -5.0, -5.0), Vec3::new(3.0, 5.0, -5.0), Vec3::new(3.0, 0.0, 5.0)],
            vec![[0, 1, 2]],
        );
        let at = |x: f32| {
            Placement::Instance(InstanceMotion::Static(Affine3A::from_translation(Vec3::new(x, 0.0, 0.0))))
        };
        let g = Geometry {
            meshes: vec![cube, TriangleMesh::new(vec![], vec![]), wall],
            objects: vec![
                object(0, at(10.0), TimeRange::FULL),
                object(0, at(4.5), TimeRange::FULL),
                object(1, Placement::World, TimeRange::FULL), // no triangles: skipped
                object(2, Placement::World, TimeRange::FULL), // the wall at x = 3
                object(0, at(7.0), TimeRange::FULL),
                object(0, at(1.5), TimeRange { start: 0.6, end: 1.0 }), // nearest, but only late
            ],
        };
        let a = build(&g);
        assert_eq!(a.blas.iter().flatten().count(), 2, "the shared cube is built once");

        let r = |time: f32| ray(Vec3::new(-1.0, 0.1, 0.2), Vec3::X, time);
        let h = a.intersect(&r(0.3)).unwrap();
        assert_eq!((h.geom_id, h.t), (3, 4.0));
        let h = a.intersect(&r(0.7)).unwrap();
        assert_eq!(h.geom_id, 5);
        assert!((h.t - 2.0).abs() < 1e-6);
        assert!((hit_point(&g, &h, 0.7) - Vec3::new(1.0, 0.1, 0.2)).length() < 1e-6);
        // Behind the wall: the cube at 4.5 (faces at x = 4, 5), then at 7 (faces at 6.5, 7.5).
        let h = a.intersect(&Ray { t_min: 4.5, ..r(0.3) }).unwrap();
        assert_eq!(h.geom_id, 1);
        assert!((h.t - 5.0).abs() < 1e-6);
        let h = a.intersect(&Ray { t_min: 5.5, ..r(0.3) }).unwrap();
        assert_eq!((h.geom_id, h.t), (1, 6.0), "exit face of the same cube");
        // The near bound is exclusive: from t_min = 6 the next cube's entry face at 7.5.
        let h = a.intersect(&Ray { t_min: 6.0, ..r(0.3) }).unwrap();
        assert_eq!((h.geom_id, h.t), (4, 7.5));
        assert!(a.intersect(&Ray { t_max: 3.9, ..r(0.3) }).is_none());
        assert!(!a.occluded(&Ray { t_max: 3.9, ..r(0.3) }));
        assert!(a.occluded(&Ray { t_max: 4.0, ..r(0.3) }));
    }

    #[test]
    fn empty_geometry_misses_everything() {
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let empty_mesh = Geometry {
            meshes: vec![TriangleMesh::new(vec![], vec![])],
            objects: vec![object(0, Placement::World, TimeRange::FULL)],
        };
        let unused = Geometry { meshes: vec![box_mesh(Vec3::ZERO, Vec3::ONE)], objects: vec![] };
        for g in [Geometry::default(), empty_mesh, unused] {
            let a = build(&g);
            for _ in 0..100 {
                let r = ray(unit_vector(&mut rng), unit_vector(&mut rng), rng.random());
                assert_eq!(a.intersect(&r), None);
                assert!(!a.occluded(&r));
            }
        }
    }

    /// A random scene of static, moving and deforming objects: the BVH's answer equals a brute-force
    /// loop over every triangle in world space, and `occluded` agrees with `intersect`.
    #[test]
    fn random_rays_match_brute_force() {
        let mut rng = Pcg64Mcg::seed_from_u64(0x5eed_0002);
        let v = |rng: &mut Pcg64Mcg, s: f32| {
            Vec3::new(rng.random_range(-s..s), rng.random_range(-s..s), rng.random_range(-s..s))
        };
        let mut meshes = vec![icosphere(1), box_mesh(Vec3::splat(-0.5), Vec3::new(0.5, 2.0, 0.3))];
        // A deforming soup of triangles (3 steps).
        let soup: Vec<Vec3> = (0..60).map(|_| v(&mut rng, 6.0)).collect();
        let steps = (0..3).map(|_| soup.iter().map(|&p| p + v(&mut rng, 0.5)).collect()).collect();
        meshes.push(TriangleMesh {
            positions: steps,
            normals: None,
            uvs: None,
            indices: (0..20).map(|i| [3 * i, 3 * i + 1, 3 * i + 2]).collect(),
        });
        let mut objects = vec![object(2, Placement::World, TimeRange::FULL)];
        for i in 0..30 {
            let key = |rng: &mut Pcg64Mcg| {
                QuatDecomposition::from_trs(
                    v(rng, 5.0),
                    Quat::from_axis_angle(unit_vector(rng), rng.random_range(0.0..3.0)),
                    Vec3::splat(rng.random_range(0.3..1.5)),
                )
            };
            let motion = match i % 3 {
                0 => InstanceMotion::Static(key(&mut rng).to_affine()),
                1 => InstanceMotion::Matrices((0..3).map(|_| key(&mut rng).to_affine()).collect()),
                _ => InstanceMotion::Quaternions((0..2).map(|_| key(&mut rng)).collect()),
            };
            let start = if i % 4 == 0 { rng.random_range(0.0..0.5) } else { 0.0 };
            let end = if i % 4 == 0 { start + 0.5 } else { 1.0 };
            objects.push(object(i % 2, Placement::Instance(motion), TimeRange { start, end }));
        }
        let g = Geometry { meshes, objects };
        let a = build(&g);

        let brute = |r: &Ray| {
            let mut best: Option<Hit> = None;
            let sheared = ShearedRay::new(r.o, r.d);
            for (i, o) in g.objects.iter().enumerate() {
                if !o.time_range.contains(r.time) {
                    continue;
                }
                for prim in 0..g.meshes[o.mesh as usize].len() as u32 {
                    let tri = g.world_triangle(i as u32, prim, r.time);
                    let t_max = best.map_or(r.t_max, |h| h.t);
                    if let Some((t, u, v)) = intersect_triangle(&sheared, &tri, r.t_min, t_max) {
                        best = Some(Hit { t, geom_id: i as u32, prim_id: prim, u, v });
                    }
                }
            }
            best
        };
        let near_edge = |h: &Hit| h.u.min(h.v).min(1.0 - h.u - h.v) < 1e-4;

        let (mut hits, mut edge_cases) = (0, 0);
        for k in 0..10_000 {
            let mut r =
                ray(v(&mut rng, 8.0), unit_vector(&mut rng) * rng.random_range(0.5..2.0), rng.random());
            if k % 2 == 0 {
                r.t_min = rng.random_range(0.0..2.0);
                r.t_max = r.t_min + rng.random_range(0.0..10.0);
            }
            let (got, want) = (a.intersect(&r), brute(&r));
            assert_eq!(a.occluded(&r), got.is_some(), "ray {k}: occluded disagrees with intersect");
            match (got, want) {
                (Some(x), Some(y)) => {
                    hits += 1;
                    assert!(
                        (x.t - y.t).abs() <= 1e-4 * x.t.max(1.0),
                        "ray {k}: t {} vs brute force {}",
                        x.t,
                        y.t
                    );
                    if (x.geom_id, x.prim_id) != (y.geom_id, y.prim_id) {
                        // Only a tie (a shared edge, or touching objects) may pick another triangle.
                        assert!(
                            near_edge(&x) || (x.t - y.t).abs() <= 1e-5 * x.t.max(1.0),
                            "ray {k}: {x:?} vs {y:?}"
                        );
                        edge_cases += 1;
                    }
                }
                (None, None) => {}
                (x, y) => {
                    // Rounding differs between object and world space: only grazing hits may differ.
                    let h = x.or(y).unwrap();
                    assert!(near_edge(&h), "ray {k}: {x:?} vs brute force {y:?}");
                    edge_cases += 1;
                }
            }
        }
        assert!(hits > 2_000, "too few hits ({hits}) to mean anything");
        assert!(edge_cases < 20, "{edge_cases} edge cases");
    }
}
