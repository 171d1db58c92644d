//! glTF 2.0 deforming meshes: morph targets (the spec's §3.7.2.2 "Morph Targets") and skins
//! (§3.7.3 "Skins"), posed over the frame window as vertex time steps of one mesh
//! (<https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html>).
//!
//! - **Morph targets.** A primitive's position (and normal) is its base attribute plus the
//!   weighted sum of its targets' displacements, `p = p₀ + Σᵢ wᵢ·Δpᵢ`. The weights are the
//!   node's `weights`, else the mesh's `weights`, else zero (§3.7.2.2: "When `node.weights`
//!   is undefined, `mesh.weights` property MUST be used"; a `weights` animation channel
//!   replaces them), so static weights shape a still mesh too. A `weights` channel is
//!   interpolated per target ([`super::gltf_animation::WeightCurve`]); `TANGENT` targets are
//!   read past (tangents are the pose's at shutter open, below).
//! - **Skins.** Each vertex is placed by linear blend skinning, `p' = Σₖ wₖ·J[jₖ]·p` with the
//!   joint matrix `J[j] = G(joint j) · IBM[j]`, `G` the joint node's world transform at the
//!   time (animated or not, [`super::gltf::NodeAnimation::world_at`]) and `IBM` the skin's
//!   `inverseBindMatrices` (identity without them); `jₖ`, `wₖ` from every `JOINTS_n` /
//!   `WEIGHTS_n` set, the weights divided by their sum (the spec asks for sums of 1; a float
//!   sum off by rounding would scale the vertex about the origin). The spec, §3.7.3.2 "Joint
//!   Hierarchy": "Only the joint transforms are applied to the skinned mesh; the transform of
//!   the skinned mesh node MUST be ignored", so the node's own world transform is not used. A
//!   normal goes by the inverse transpose of the vertex's blended matrix `Σₖ wₖ·J[jₖ]`. Morph
//!   targets apply before skinning.
//!
//! **Time steps.** A node deforms over the window when a `weights` channel targets it or (for
//! a skin) a joint's world transform is animated. Its world-space vertices are then posed at
//! the 129 reference times of the rigid motion keys ([`super::gltf_animation::reference_times`]),
//! and the steps are the fewest uniform segments `n` of 1, 2, 4, …, 128 (the rigid keys' search)
//! whose linear interpolation, as both backends interpolate vertex steps, puts every vertex
//! within [`super::gltf_animation::MOTION_TOLERANCE`] of the mesh's box diagonal (its box over
//! shutter open and close) of its true pose at every reference time. A `LINEAR` weight
//! animation without keys inside the window moves every vertex on a straight line at constant
//! speed: one segment (two steps), exact. A rotating joint, or glTF keys inside the window,
//! get as many as the arc needs; a `STEP` jump inside the window gets 128. A mesh that comes out
//! the same at every reference time has one step. Only deforming nodes get more than one step:
//! a skinned or morphed node still over the window is posed once and merged into the still
//! mesh. A morphed node (static weights) that moves rigidly keeps the rigid path (node-space
//! mesh, instance motion keys). Normals are posed at every step; tangents (normal maps) are
//! those of the pose at shutter open. Vertices whose primitive has no `NORMAL` get each step's
//! face normals. A skinned mesh keeps the file's winding (the spec leaves a mirroring joint
//! matrix to the renderer); a morphed one on a mirroring node is reversed as a still one.
//!
//! Peak memory is the steps kept (at most 129 copies of the positions and normals), plus, for
//! meshes of up to 2¹⁰·⁵ ≈ 8,000 vertices, the 129 reference poses, which the search reuses
//! instead of posing again.

use glam::{Mat3, Mat4, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::mesh::Semantic;

use super::gltf::{at, check_accessor, GltfError, NodeAnimation, Parts};
use super::gltf_animation::{
    reference_times, CurveError, Interpolation, WeightCurve, Window, MOTION_TOLERANCE, SEGMENT_COUNTS,
};
use crate::geometry::{TimeRange, TriangleMesh};

/// Whether a node's mesh deforms with morph targets or a skin (and so is posed here).
pub(super) fn deforms(node: &gltf::Node) -> bool {
    node.skin().is_some() || node.mesh().is_some_and(|m| m.primitives().any(|p| p.morph_targets().len() > 0))
}

/// The morph-target count of a mesh (its first primitive's; [`Deformer::node`] checks that
/// every primitive has as many).
fn target_count(mesh: &gltf::Mesh) -> usize {
    mesh.primitives().next().map_or(0, |p| p.morph_targets().len())
}

/// The curve of `weights` channel `channel` (named `ckey`): its sampler's times and one weight
/// per morph target of the node's mesh per key.
pub(super) fn weight_curve(
    channel: &gltf::animation::Channel,
    ckey: &str,
    buffers: &[Vec<u8>],
) -> Result<WeightCurve, GltfError> {
    let node = channel.target().node();
    let targets = node.mesh().map_or(0, |m| target_count(&m));
    if targets == 0 {
        return Err(at(
            format!("{ckey}.target"),
            format!("animates the weights of nodes[{}], whose mesh has no morph targets", node.index()),
        ));
    }
    let sampler = channel.sampler();
    let anim = channel.animation().index();
    let skey = format!("animations[{anim}].samplers[{}]", sampler.index());
    let (ikey, okey) = (format!("{skey}.input"), format!("{skey}.output"));
    check_accessor(&sampler.input(), &ikey, Dimensions::Scalar, &[DataType::F32], buffers)?;
    let types = [DataType::F32, DataType::I8, DataType::U8, DataType::I16, DataType::U16];
    check_accessor(&sampler.output(), &okey, Dimensions::Scalar, &types, buffers)?;
    let reader = channel.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let times: Vec<f32> = reader.read_inputs().ok_or_else(|| at(&ikey, "cannot be read"))?.collect();
    use gltf::animation::util::ReadOutputs;
    let values: Vec<f32> = match reader.read_outputs().ok_or_else(|| at(&okey, "cannot be read"))? {
        ReadOutputs::MorphTargetWeights(w) => w.into_f32().collect(),
        _ => return Err(at(&okey, "is not a weights output")),
    };
    let interpolation = match sampler.interpolation() {
        gltf::animation::Interpolation::Linear => Interpolation::Linear,
        gltf::animation::Interpolation::Step => Interpolation::Step,
        gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
    };
    WeightCurve::new(interpolation, times, values, targets).map_err(|e| match e {
        CurveError::Input(m) => at(&ikey, m),
        CurveError::Output(m) => at(&okey, m),
    })
}

/// What a deforming node becomes.
pub(super) enum Deformed {
    /// Posed once in world space (still over the window): merged into the still mesh.
    Still(Parts),
    /// World-space vertex (and normal) steps uniform over the time range.
    Steps(TriangleMesh),
    /// Morphed by its static weights in node space, for the node's rigid motion keys.
    Rigid(Parts),
}

/// A skin: per joint, its node's path from its root and its inverse bind matrix.
struct Skin {
    paths: Vec<Vec<usize>>,
    inverse_bind: Vec<Mat4>,
}

/// Poses a file's deforming nodes over the frame window ([`Deformer::node`]).
pub(super) struct Deformer<'a> {
    buffers: &'a [Vec<u8>],
    animation: &'a NodeAnimation,
    window: &'a Window,
    range: &'a TimeRange,
    skins: Vec<Skin>,
}

/// A deforming node's per-vertex data (vertex order: its node-space [`Parts`]).
struct Shape {
    /// `nodes[i]`, for messages.
    nkey: String,
    base: Vec<Vec3>,
    base_normals: Vec<Vec3>,
    targets: usize,
    /// Position displacements, target-major (`targets × vertices`; empty if none has any).
    dpos: Vec<Vec3>,
    /// Normal displacements, the same way.
    dnorm: Vec<Vec3>,
    /// Default weights (`node.weights`, `mesh.weights` or zeros) and the animated ones.
    weights: Vec<f32>,
    /// Joint slots per vertex (4 per `JOINTS_n` set) and their joints and weights
    /// (`slots × vertices`), for a skinned node.
    slots: usize,
    joints: Vec<u16>,
    joint_weights: Vec<f32>,
    /// The triangles of primitives without `NORMAL` (their vertices get face normals).
    flat: Vec<usize>,
    indices: Vec<[u32; 3]>,
}

/// One pose: world-space positions, and normals and tangents where asked.
struct Posed {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    tangents: Vec<Vec4>,
}

impl<'a> Deformer<'a> {
    /// Reads the file's skins (joints, checked inverse bind matrices) for posing nodes by
    /// `animation` over `window` and Strata's time range `range`.
    pub(super) fn new(
        doc: &gltf::Gltf,
        buffers: &'a [Vec<u8>],
        animation: &'a NodeAnimation,
        window: &'a Window,
        range: &'a TimeRange,
    ) -> Result<Self, GltfError> {
        let count = doc.nodes().len();
        let mut parents = vec![None; count];
        for n in doc.nodes() {
            for c in n.children() {
                parents[c.index()] = Some(n.index());
            }
        }
        let path_of = |n: usize| {
            let mut path = vec![n];
            while let Some(p) = parents[*path.last().unwrap_or(&n)] {
                if path.len() > count {
                    return Err(at(format!("nodes[{n}]"), "the node hierarchy has a cycle"));
                }
                path.push(p);
            }
            path.reverse();
            Ok(path)
        };
        let mut skins = Vec::new();
        for skin in doc.skins() {
            let skey = format!("skins[{}]", skin.index());
            let paths = skin.joints().map(|j| path_of(j.index())).collect::<Result<Vec<_>, _>>()?;
            let inverse_bind = match skin.inverse_bind_matrices() {
                None => vec![Mat4::IDENTITY; paths.len()],
                Some(a) => {
                    let ikey = format!("{skey}.inverseBindMatrices");
                    check_accessor(&a, &ikey, Dimensions::Mat4, &[DataType::F32], buffers)?;
                    let reader = skin.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
                    let m: Vec<Mat4> = reader
                        .read_inverse_bind_matrices()
                        .ok_or_else(|| at(&ikey, "cannot be read"))?
                        .map(|c| Mat4::from_cols_array_2d(&c))
                        .collect();
                    if m.len() < paths.len() {
                        return Err(at(ikey, format!("{} matrices for {} joints", m.len(), paths.len())));
                    }
                    if let Some(i) = m.iter().position(|m| !m.is_finite()) {
                        return Err(at(ikey, format!("matrix {i} is not finite")));
                    }
                    m
                }
            };
            skins.push(Skin { paths, inverse_bind });
        }
        Ok(Deformer { buffers, animation, window, range, skins })
    }

    /// Deforming node `node` (at the end of `path`, still world transform `world`) whose
    /// primitives in node space are `own` (primitive `p` from vertex and triangle
    /// `starts[p]`), as [`Deformed`] (see the module doc).
    pub(super) fn node(
        &self,
        node: &gltf::Node,
        path: &[usize],
        world: Mat4,
        mut own: Parts,
        starts: &[(usize, usize)],
    ) -> Result<Deformed, GltfError> {
        let shape = self.shape(node, &own, starts)?;
        let skin = node.skin().map(|s| &self.skins[s.index()]);
        let curve = self.animation.weights[node.index()].as_ref();
        let moves = self.animation.moves(path);
        let joints_move = skin.is_some_and(|s| s.paths.iter().any(|p| self.animation.moves(p)));
        // The node's world transform at Strata time x (unused for a skin).
        let world_at = |x: f32| if moves { self.animation.world_at(path, self.window, x) } else { world };
        if skin.is_none() && curve.is_none() && moves {
            // Static weights on a rigidly moving node: morphed in node space.
            let posed = self.pose(&shape, None, curve, &|_| Mat4::IDENTITY, self.range.start, true, &own)?;
            return Ok(Deformed::Rigid(replace(own, posed)));
        }
        // A mirroring node keeps its front side, as a still one does.
        if skin.is_none() && Mat3::from_mat4(world_at(self.range.start)).determinant() < 0.0 {
            for t in &mut own.indices {
                t.swap(1, 2);
            }
        }
        let shape = Shape { indices: own.indices.clone(), ..shape };
        let pose = |x: f32, full: bool| self.pose(&shape, skin, curve, &world_at, x, full, &own);
        let keys = if curve.is_some() || joints_move || (skin.is_none() && moves) {
            self.key_times(shape.base.len(), &shape.nkey, |x| Ok(pose(x, false)?.positions))?
        } else {
            vec![self.range.start]
        };
        let first = pose(keys[0], true)?;
        if keys.len() == 1 {
            return Ok(Deformed::Still(replace(own, first)));
        }
        let any_normals = own.any_normals;
        let mut positions = Vec::with_capacity(keys.len());
        let mut normals = Vec::with_capacity(keys.len());
        let Posed { positions: p0, normals: n0, tangents } = first;
        positions.push(p0);
        normals.push(n0);
        for &x in &keys[1..] {
            let p = pose(x, any_normals)?;
            positions.push(p.positions);
            normals.push(p.normals);
        }
        own.tangents = tangents;
        let mut mesh = own.into_mesh();
        mesh.positions = positions;
        mesh.normals = any_normals.then_some(normals);
        Ok(Deformed::Steps(mesh))
    }

    /// The per-vertex data of deforming node `node` (see [`Deformer::node`]), checked.
    fn shape(&self, node: &gltf::Node, own: &Parts, starts: &[(usize, usize)]) -> Result<Shape, GltfError> {
        let mesh = node.mesh().expect("deforming nodes have a mesh");
        let mkey = format!("meshes[{}]", mesh.index());
        let nkey = format!("nodes[{}]", node.index());
        let targets = target_count(&mesh);
        let v = own.positions.len();
        let weights = match (node.weights(), mesh.weights()) {
            (Some(w), _) => check_weights(w, targets, &format!("{nkey}.weights"))?,
            (None, Some(w)) => check_weights(w, targets, &format!("{mkey}.weights"))?,
            (None, None) => vec![0.0; targets],
        };
        let skin = node.skin();
        let joint_count = skin.as_ref().map_or(0, |s| self.skins[s.index()].paths.len());
        let mut shape = Shape {
            nkey,
            base: own.positions.clone(),
            base_normals: own.normals.clone(),
            targets,
            dpos: Vec::new(),
            dnorm: Vec::new(),
            weights,
            slots: 0,
            joints: Vec::new(),
            joint_weights: Vec::new(),
            flat: Vec::new(),
            indices: own.indices.clone(),
        };
        // Per primitive: its displacements and joints, by source vertex.
        let mut skinning: Vec<(usize, Influences)> = Vec::new();
        for (p, (&(v0, t0), prim)) in starts.iter().zip(mesh.primitives()).enumerate() {
            let (v1, t1) = starts.get(p + 1).copied().unwrap_or((v, own.indices.len()));
            let key = format!("{mkey}.primitives[{p}]");
            if prim.get(&Semantic::Normals).is_none() {
                shape.flat.extend(t0..t1);
            }
            let n = prim.get(&Semantic::Positions).map_or(0, |a| a.count());
            if prim.morph_targets().len() != targets {
                return Err(at(
                    format!("{key}.targets"),
                    format!(
                        "has {} morph targets but {mkey}.primitives[0] has {targets} (every primitive must have as many)",
                        prim.morph_targets().len()
                    ),
                ));
            }
            for (t, target) in prim.morph_targets().enumerate() {
                let tkey = format!("{key}.targets[{t}]");
                let read = |a: gltf::Accessor, what: &str| -> Result<Vec<Vec3>, GltfError> {
                    let akey = format!("{tkey}.{what}");
                    check_accessor(&a, &akey, Dimensions::Vec3, &[DataType::F32], self.buffers)?;
                    let d: Vec<Vec3> = gltf::accessor::Iter::<[f32; 3]>::new(a, |b: gltf::Buffer| {
                        self.buffers.get(b.index()).map(Vec::as_slice)
                    })
                    .ok_or_else(|| at(&akey, "cannot be read"))?
                    .map(Vec3::from)
                    .collect();
                    if d.len() != n {
                        return Err(at(akey, format!("{} displacements for {n} positions", d.len())));
                    }
                    if let Some(i) = d.iter().position(|d| !d.is_finite()) {
                        return Err(at(akey, format!("displacement {i} is not finite")));
                    }
                    Ok(d)
                };
                if let Some(a) = target.positions() {
                    let d = read(a, "POSITION")?;
                    let all = shape.dpos.is_empty().then(|| vec![Vec3::ZERO; targets * v]);
                    if let Some(all) = all {
                        shape.dpos = all;
                    }
                    for i in v0..v1 {
                        shape.dpos[t * v + i] = d[own.sources[i] as usize];
                    }
                }
                if let Some(a) = target.normals().filter(|_| own.any_normals) {
                    let d = read(a, "NORMAL")?;
                    if shape.dnorm.is_empty() {
                        shape.dnorm = vec![Vec3::ZERO; targets * v];
                    }
                    for i in v0..v1 {
                        shape.dnorm[t * v + i] = d[own.sources[i] as usize];
                    }
                }
            }
            if let Some(s) = &skin {
                skinning.push((p, read_influences(&prim, &key, n, joint_count, s.index(), self.buffers)?));
            }
        }
        // Joint slots: 4 per set, as many as the primitive with the most sets has.
        if skin.is_some() {
            let slots = 4 * skinning.iter().map(|(_, f)| f.sets).max().unwrap_or(1);
            shape.slots = slots;
            shape.joints = vec![0; slots * v];
            shape.joint_weights = vec![0.0; slots * v];
            for (p, f) in &skinning {
                let (v0, _) = starts[*p];
                let v1 = starts.get(p + 1).map_or(v, |s| s.0);
                for i in v0..v1 {
                    let src = own.sources[i] as usize;
                    for s in 0..f.sets {
                        let (j, w) = (f.joints[s * f.vertices + src], f.weights[s * f.vertices + src]);
                        shape.joints[i * slots + 4 * s..i * slots + 4 * s + 4].copy_from_slice(&j);
                        shape.joint_weights[i * slots + 4 * s..i * slots + 4 * s + 4].copy_from_slice(&w);
                    }
                }
            }
        }
        Ok(shape)
    }

    /// `shape` posed at Strata time `x`: morphed by its weights (the curve's at the time, else
    /// its defaults), then skinned by `skin`'s joints at `x`, or placed by `world(x)`. With
    /// `full`, its normals (and `own`'s tangents, by the same linear map) too.
    #[allow(clippy::too_many_arguments)] // one call site, the pose's inputs
    fn pose(
        &self,
        shape: &Shape,
        skin: Option<&Skin>,
        curve: Option<&WeightCurve>,
        world: &dyn Fn(f32) -> Mat4,
        x: f32,
        full: bool,
        own: &Parts,
    ) -> Result<Posed, GltfError> {
        let t = self.window.seconds(x);
        let mut w = shape.weights.clone();
        if let Some(c) = curve {
            c.eval(t, &mut w);
        }
        let v = shape.base.len();
        let mut positions = shape.base.clone();
        let mut normals = if full { shape.base_normals.clone() } else { Vec::new() };
        for (k, &wk) in w.iter().enumerate().take(shape.targets) {
            if wk == 0.0 {
                continue;
            }
            if !shape.dpos.is_empty() {
                for (p, d) in positions.iter_mut().zip(&shape.dpos[k * v..(k + 1) * v]) {
                    *p += wk * *d;
                }
            }
            if full && !shape.dnorm.is_empty() {
                for (n, d) in normals.iter_mut().zip(&shape.dnorm[k * v..(k + 1) * v]) {
                    *n += wk * *d;
                }
            }
        }
        let mut tangents = if full { own.tangents.clone() } else { Vec::new() };
        match skin {
            Some(skin) => {
                let joints: Vec<Mat4> = skin
                    .paths
                    .iter()
                    .zip(&skin.inverse_bind)
                    .map(|(path, ibm)| self.animation.world_at(path, self.window, x) * *ibm)
                    .collect();
                let slots = shape.slots;
                for i in 0..v {
                    let mut m = Mat4::ZERO;
                    for k in 0..slots {
                        let wk = shape.joint_weights[i * slots + k];
                        if wk != 0.0 {
                            m += joints[shape.joints[i * slots + k] as usize] * wk;
                        }
                    }
                    positions[i] = m.transform_point3(positions[i]);
                    if full {
                        let l = Mat3::from_mat4(m);
                        let det = l.determinant();
                        let normal_matrix =
                            if det.abs() > 1e-30 { l.inverse().transpose() } else { Mat3::ZERO };
                        normals[i] = (normal_matrix * normals[i]).normalize_or_zero();
                        let tw = tangents[i];
                        if tw != Vec4::ZERO {
                            tangents[i] = (l * tw.truncate()).extend(if det < 0.0 { -tw.w } else { tw.w });
                        }
                    }
                }
            }
            None => {
                let m = world(x);
                let l = Mat3::from_mat4(m);
                let mirror = l.determinant() < 0.0;
                let normal_matrix = l.inverse().transpose();
                for p in &mut positions {
                    *p = m.transform_point3(*p);
                }
                for n in &mut normals {
                    *n = (normal_matrix * *n).normalize_or_zero();
                }
                for tw in &mut tangents {
                    if *tw != Vec4::ZERO {
                        *tw = (l * tw.truncate()).extend(if mirror { -tw.w } else { tw.w });
                    }
                }
            }
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(at(
                &shape.nkey,
                format!(
                    "the deformed vertex {i} is not finite at {t} s (weights or joint matrices too large?)"
                ),
            ));
        }
        if full {
            // Primitives without NORMAL: each triangle's face normal, as a still one gets.
            for &k in &shape.flat {
                let tri = shape.indices[k];
                let [a, b, c] = tri.map(|i| positions[i as usize]);
                let face = (b - a).cross(c - a).normalize_or_zero();
                for i in tri {
                    normals[i as usize] = face;
                }
            }
        }
        Ok(Posed { positions, normals, tangents })
    }

    /// The Strata times of a deforming mesh's steps (see the module doc): the fewest uniform
    /// segments of [`SEGMENT_COUNTS`] over the time range whose lerp keeps every vertex of
    /// `pose(x)` within [`MOTION_TOLERANCE`] of the box diagonal at every reference time; one
    /// time (the range's start) if every reference pose is the same.
    fn key_times(
        &self,
        vertices: usize,
        nkey: &str,
        pose: impl Fn(f32) -> Result<Vec<Vec3>, GltfError>,
    ) -> Result<Vec<f32>, GltfError> {
        let times = reference_times(self.range);
        let max = SEGMENT_COUNTS[SEGMENT_COUNTS.len() - 1];
        debug_assert_eq!(times.len(), max + 1);
        // Reference poses kept: the keys always, every one for small meshes.
        let keep_all = vertices * times.len() <= 1 << 20;
        let mut cache: Vec<Option<Vec<Vec3>>> = vec![None; times.len()];
        let get =
            |j: usize, keep: bool, cache: &mut Vec<Option<Vec<Vec3>>>| -> Result<Vec<Vec3>, GltfError> {
                if let Some(p) = &cache[j] {
                    return Ok(p.clone());
                }
                let p = pose(times[j])?;
                if keep || keep_all {
                    cache[j] = Some(p.clone());
                }
                Ok(p)
            };
        let (first, last) = (get(0, true, &mut cache)?, get(max, true, &mut cache)?);
        let (lo, hi) = first
            .iter()
            .chain(&last)
            .fold((Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        let tol = MOTION_TOLERANCE * (hi - lo).length().max(1e-12);
        for &n in &SEGMENT_COUNTS {
            let stride = max / n;
            for k in 0..=n {
                get(k * stride, true, &mut cache)?;
            }
            let mut fit = true;
            let mut same = first == last;
            for j in 0..=max {
                if j % stride == 0 {
                    continue;
                }
                let (k, f) = (j / stride, (j % stride) as f32 / stride as f32);
                let sample = get(j, false, &mut cache)?;
                let (a, b) = (
                    cache[k * stride].as_ref().unwrap_or(&first),
                    cache[(k + 1) * stride].as_ref().unwrap_or(&last),
                );
                same &= sample == first;
                if !sample.iter().zip(a.iter().zip(b)).all(|(s, (a, b))| (a.lerp(*b, f) - *s).length() <= tol)
                {
                    fit = false;
                    break;
                }
            }
            if fit && n == 1 && same {
                return Ok(vec![times[0]]);
            }
            if fit || n == max {
                return Ok((0..=n).map(|k| times[k * stride]).collect());
            }
        }
        Err(at(nkey, "no time steps fit (unreachable: 128 segments are always taken)"))
    }
}

/// One primitive's joint influences: `sets` `JOINTS_n`/`WEIGHTS_n` sets of `vertices`
/// entries each, set-major, weights divided by each vertex's sum.
struct Influences {
    sets: usize,
    vertices: usize,
    joints: Vec<[u16; 4]>,
    weights: Vec<[f32; 4]>,
}

/// The `JOINTS_n` / `WEIGHTS_n` sets of skinned primitive `prim` (named `key`, `n` vertices),
/// of skin `skin` with `joint_count` joints: checked (each set has both, the counts match,
/// joint indices within the skin's joints, weights finite and not negative, every vertex
/// some weight), the weights normalised per vertex.
fn read_influences(
    prim: &gltf::Primitive,
    key: &str,
    n: usize,
    joint_count: usize,
    skin: usize,
    buffers: &[Vec<u8>],
) -> Result<Influences, GltfError> {
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let mut joints: Vec<[u16; 4]> = Vec::new();
    let mut weights: Vec<[f32; 4]> = Vec::new();
    let mut sets = 0;
    loop {
        let set = sets as u32;
        let (j, w) = (prim.get(&Semantic::Joints(set)), prim.get(&Semantic::Weights(set)));
        let (ja, wa) = match (j, w) {
            (None, None) => break,
            (Some(j), Some(w)) => (j, w),
            (j, _) => {
                let (has, lacks) = if j.is_some() { ("JOINTS", "WEIGHTS") } else { ("WEIGHTS", "JOINTS") };
                return Err(at(format!("{key}.attributes"), format!("has {has}_{set} but no {lacks}_{set}")));
            }
        };
        let (jkey, wkey) =
            (format!("{key}.attributes.JOINTS_{set}"), format!("{key}.attributes.WEIGHTS_{set}"));
        check_accessor(&ja, &jkey, Dimensions::Vec4, &[DataType::U8, DataType::U16], buffers)?;
        check_accessor(&wa, &wkey, Dimensions::Vec4, &[DataType::F32, DataType::U8, DataType::U16], buffers)?;
        let j: Vec<[u16; 4]> =
            reader.read_joints(set).ok_or_else(|| at(&jkey, "cannot be read"))?.into_u16().collect();
        let w: Vec<[f32; 4]> =
            reader.read_weights(set).ok_or_else(|| at(&wkey, "cannot be read"))?.into_f32().collect();
        if j.len() != n {
            return Err(at(jkey, format!("{} joint sets for {n} positions", j.len())));
        }
        if w.len() != n {
            return Err(at(wkey, format!("{} weight sets for {n} positions", w.len())));
        }
        if let Some((i, bad)) = j
            .iter()
            .enumerate()
            .find_map(|(i, j)| j.iter().find(|&&x| x as usize >= joint_count).map(|&x| (i, x)))
        {
            return Err(at(
                jkey,
                format!(
                    "vertex {i}: joint {bad} is past the last of skins[{skin}].joints ({} joints)",
                    joint_count
                ),
            ));
        }
        if let Some(i) = w.iter().position(|w| !w.iter().all(|x| x.is_finite() && *x >= 0.0)) {
            return Err(at(wkey, format!("vertex {i}: weights must be finite and not negative")));
        }
        joints.extend(j);
        weights.extend(w);
        sets += 1;
    }
    if sets == 0 {
        return Err(at(
            format!("{key}.attributes"),
            format!("has no JOINTS_0 and WEIGHTS_0, which its node's skin (skins[{skin}]) needs"),
        ));
    }
    for i in 0..n {
        let sum: f32 = (0..sets).map(|s| weights[s * n + i].iter().sum::<f32>()).sum();
        if sum <= 0.0 || !sum.is_finite() {
            return Err(at(
                format!("{key}.attributes.WEIGHTS_0"),
                format!("vertex {i} has no joint weight (all zero), or their sum is not finite"),
            ));
        }
        for s in 0..sets {
            for x in &mut weights[s * n + i] {
                *x /= sum;
            }
        }
    }
    Ok(Influences { sets, vertices: n, joints, weights })
}

/// Default weights `w` (named `key`) for `targets` morph targets: one each, finite.
fn check_weights(w: &[f32], targets: usize, key: &str) -> Result<Vec<f32>, GltfError> {
    if w.len() != targets {
        return Err(at(key, format!("has {} weights for {targets} morph targets", w.len())));
    }
    if w.iter().any(|x| !x.is_finite()) {
        return Err(at(key, "weights must be finite"));
    }
    Ok(w.to_vec())
}

/// `own` with the vertices, normals and tangents of `posed`.
fn replace(mut own: Parts, posed: Posed) -> Parts {
    own.positions = posed.positions;
    own.normals = posed.normals;
    own.tangents = posed.tangents;
    own
}

impl Parts {
    /// Appends `other` (vertices renumbered).
    pub(super) fn append(&mut self, other: Parts) {
        let base = self.positions.len() as u32;
        self.positions.extend(other.positions);
        self.normals.extend(other.normals);
        self.uvs.extend(other.uvs);
        self.colors.extend(other.colors);
        self.tangents.extend(other.tangents);
        self.sources.extend(other.sources);
        self.indices.extend(other.indices.iter().map(|t| t.map(|i| base + i)));
        self.any_colors |= other.any_colors;
        self.any_normals |= other.any_normals;
        self.any_uvs |= other.any_uvs;
        self.any_tangents |= other.any_tangents;
    }
}
