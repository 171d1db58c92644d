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
//! * **Spheres**: a sphere set (analytic spheres, `geometry::sphere`) gets a BLAS of the same
//!   kind over its spheres' boxes, each the union over all time steps of `centre ± radius`
//!   (centre and radius are linear in time between steps, so this bounds every time); its
//!   leaves are tested with `geometry::sphere::intersect_sphere` at the ray time.
//! * **Segments**: a capsule segment set (`geometry::segment`) likewise, over each capsule's
//!   box (its end spheres' boxes over all time steps), tested with
//!   `geometry::segment::intersect_capsule` at the ray time.
//! * **Disks**: a disk set (analytic disks, `geometry::disk`) likewise, over each disk's exact
//!   box over all time steps, tested with `geometry::disk::intersect_disk` at the ray time.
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
//! A triangle of an alpha-masked mesh (glTF `alphaMode` `MASK`) is hit only where
//! [`crate::geometry::MeshRef::covers`] says the surface exists, tested inside the triangle
//! loop (an any-hit test), so a masked-out hit neither ends an occlusion query nor shortens
//! the closest-hit search; unmasked meshes take the loop without the test.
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
//!   in this backend's watertightness test (`tests.rs`) it lets 1.9 % of the rays escape the cube (ours without
//!   the widening below lets some escape too).
//!
//! Ours uses the ray's `t_min`, picks near/far planes and reciprocal signs from the same sign
//! bit, and widens each slab interval by a few ulps of the quantities it was computed from.
//!
//! Queries allocate nothing: the traversal stacks are fixed arrays on the call stack.
//!
//! # Files
//!
//! * this one: [`BvhAccel`] and the two-level traversal;
//! * `build.rs`: the CWBVH builds (BLAS per mesh, TLAS over objects) and their preset;
//! * `node.rs`: the conservative CWBVH node test;
//! * `triangle.rs`: the watertight triangle test;
//! * `tests.rs`: the backend's tests.

mod build;
mod node;
mod triangle;

#[cfg(test)]
mod tests;

use std::sync::Arc;

use glam::{Affine3A, UVec2, Vec3, Vec3A};
use obvhs::{cwbvh::node::CwBvhNode, cwbvh::CwBvh, traverse};

pub use build::BUILD_PARAMS;
use node::{intersect_node, NodeRay};
use triangle::{intersect_triangle, ShearedRay};

use super::{Accel, Backend, Hit, Ray};
use crate::geometry::disk::intersect_disk;
use crate::geometry::segment::intersect_capsule;
use crate::geometry::sphere::intersect_sphere;
use crate::geometry::{Geometry, Placement, Shape};

/// The obvhs backend: one CWBVH per mesh under one CWBVH over the objects.
///
/// Shares the geometry it traverses with the world (no copy). Build times are in
/// [`BUILD_PARAMS`].
pub struct BvhAccel {
    /// The scene geometry, shared with the world that was built from it.
    geometry: Arc<Geometry>,
    /// One BLAS per mesh; `None` for meshes without triangles or not used by any object.
    blas: Vec<Option<CwBvh>>,
    /// One BLAS per sphere set; `None` for empty or unused sets.
    sphere_blas: Vec<Option<CwBvh>>,
    /// One BLAS per segment set; `None` for empty or unused sets.
    segment_blas: Vec<Option<CwBvh>>,
    /// One BLAS per disk set; `None` for empty or unused sets.
    disk_blas: Vec<Option<CwBvh>>,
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
    /// The closest hit (`ANY_HIT = false`) or the first hit found (`ANY_HIT = true`) in
    /// `(t_min, t_max]`.
    #[inline]
    fn trace<const ANY_HIT: bool>(&self, ray: &Ray) -> Option<Hit> {
        if self.tlas.nodes.is_empty() || !super::traceable_time(ray.time) {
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
        t_max: f32,
    ) -> Option<Hit> {
        let o = &self.geometry.objects[object as usize];
        if !o.time_range.contains(ray.time) {
            return None;
        }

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
        match o.shape {
            Shape::Mesh(m) => self.trace_mesh::<ANY_HIT>(object, m, ray, frame, t_max),
            Shape::Spheres(s) => self.trace_spheres::<ANY_HIT>(object, s, ray, frame, t_max),
            Shape::Segments(s) => self.trace_segments::<ANY_HIT>(object, s, ray, frame, t_max),
            Shape::Disks(s) => self.trace_disks::<ANY_HIT>(object, s, ray, frame, t_max),
        }
    }

    /// Traces `frame` (the ray in the object's space) through mesh `m`'s BLAS.
    #[inline]
    fn trace_mesh<const ANY_HIT: bool>(
        &self,
        object: u32,
        m: u32,
        ray: &Ray,
        frame: &RayFrame,
        t_max: f32,
    ) -> Option<Hit> {
        let range = &self.geometry.objects[object as usize].time_range;
        let mesh = self.geometry.meshes.get(m);
        let blas = self.blas[m as usize].as_ref()?;
        if mesh.alpha_mask().is_some() {
            // The any-hit test of an alpha-masked mesh: a hit where the mask has no surface is
            // no hit, for the closest hit and occlusion alike (`geometry::alpha`).
            return trace_blas::<ANY_HIT>(blas, object, frame, t_max, |prim, t_max| {
                let tri = mesh.triangle_at(prim, range, ray.time);
                intersect_triangle(&frame.tri, &tri, ray.t_min, t_max)
                    .filter(|&(_, u, v)| mesh.covers(prim, u, v))
            });
        }
        trace_blas::<ANY_HIT>(blas, object, frame, t_max, |prim, t_max| {
            let tri = mesh.triangle_at(prim, range, ray.time);
            intersect_triangle(&frame.tri, &tri, ray.t_min, t_max)
        })
    }

    /// Traces `frame` (the ray in the object's space) through sphere set `s`'s BLAS, each
    /// sphere at the ray time ([`intersect_sphere`]; `u = v = 0`, see `geometry::sphere`).
    #[inline]
    fn trace_spheres<const ANY_HIT: bool>(
        &self,
        object: u32,
        s: u32,
        ray: &Ray,
        frame: &RayFrame,
        t_max: f32,
    ) -> Option<Hit> {
        let range = &self.geometry.objects[object as usize].time_range;
        let spheres = &self.geometry.spheres[s as usize];
        let blas = self.sphere_blas[s as usize].as_ref()?;
        trace_blas::<ANY_HIT>(blas, object, frame, t_max, |prim, t_max| {
            let (c, r) = spheres.sphere_at(prim, range, ray.time);
            intersect_sphere(frame.o, frame.d, c, r, ray.t_min, t_max).map(|t| (t, 0.0, 0.0))
        })
    }
}

impl BvhAccel {
    /// Traces `frame` through segment set `s`'s BLAS, each capsule at the ray time
    /// ([`intersect_capsule`]; `u = v = 0`, see `geometry::segment`).
    #[inline]
    fn trace_segments<const ANY_HIT: bool>(
        &self,
        object: u32,
        s: u32,
        ray: &Ray,
        frame: &RayFrame,
        t_max: f32,
    ) -> Option<Hit> {
        let range = &self.geometry.objects[object as usize].time_range;
        let segments = &self.geometry.segments[s as usize];
        let blas = self.segment_blas[s as usize].as_ref()?;
        trace_blas::<ANY_HIT>(blas, object, frame, t_max, |prim, t_max| {
            let (a, b, r) = segments.segment_at(prim, range, ray.time);
            intersect_capsule(frame.o, frame.d, a, b, r, ray.t_min, t_max).map(|t| (t, 0.0, 0.0))
        })
    }
}

impl BvhAccel {
    /// Traces `frame` through disk set `s`'s BLAS, each disk at the ray time
    /// ([`intersect_disk`]; `u = v = 0`, see `geometry::disk`).
    #[inline]
    fn trace_disks<const ANY_HIT: bool>(
        &self,
        object: u32,
        s: u32,
        ray: &Ray,
        frame: &RayFrame,
        t_max: f32,
    ) -> Option<Hit> {
        let range = &self.geometry.objects[object as usize].time_range;
        let disks = &self.geometry.disks[s as usize];
        let blas = self.disk_blas[s as usize].as_ref()?;
        trace_blas::<ANY_HIT>(blas, object, frame, t_max, |prim, t_max| {
            let (c, n, r) = disks.disk_at(prim, range, ray.time);
            intersect_disk(frame.o, frame.d, c, n, r, ray.t_min, t_max).map(|t| (t, 0.0, 0.0))
        })
    }
}

/// One BLAS traversal for any primitive kind: `hit(prim, t_max)` tests primitive `prim` and
/// returns `(t, u, v)` of a hit closer than `t_max`; the closest hit (or, with `ANY_HIT`, the
/// first) is returned for `object`.
#[inline(always)]
fn trace_blas<const ANY_HIT: bool>(
    blas: &CwBvh,
    object: u32,
    frame: &RayFrame,
    mut t_max: f32,
    mut hit_prim: impl FnMut(u32, f32) -> Option<(f32, f32, f32)>,
) -> Option<Hit> {
    let mut hit = None;
    let mut state = blas.new_traversal(Vec3A::ZERO);
    state.oct_inv4 = frame.node.oct_inv4;
    let mut node: &CwBvhNode;
    'found: {
        traverse!(blas, node, state, intersect_node(node, &frame.node, t_max), {
            let prim = blas.primitive_indices[state.primitive_id as usize];
            if let Some((t, u, v)) = hit_prim(prim, t_max) {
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

    // The batch queries are the trait's defaults: one traversal per lane (the CWBVH loop is
    // per ray), so a batch answers exactly what the single-ray queries answer.
}

/// A ray prepared for the node and triangle tests, in one space (origin and direction kept for
/// the sphere test).
struct RayFrame {
    node: NodeRay,
    tri: ShearedRay,
    o: Vec3,
    d: Vec3,
}

impl RayFrame {
    #[inline]
    fn new(o: Vec3, d: Vec3, t_min: f32) -> Self {
        RayFrame { node: NodeRay::new(o, d, t_min), tri: ShearedRay::new(o, d), o, d }
    }

    #[inline]
    fn is_finite(&self) -> bool {
        self.node.o.is_finite() && self.tri.s.is_finite()
    }
}
