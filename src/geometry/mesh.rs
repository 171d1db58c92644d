//! Triangle meshes with deformation motion: one vertex array per time step (pbrt-v4 §6.5).
//!
//! A [`TriangleMesh`] is what loaders and shape tessellation build; a scene keeps its meshes in
//! [`Meshes`], which stores a small static mesh (one time step, at most [`POOL_MAX_TRIANGLES`]
//! triangles: quads, boxes, small fans) not as a `TriangleMesh` of four or five allocations but
//! as ranges into arrays shared by all of them (its vertices, triangles, normals, uvs and
//! colours one after the other), and hands out every mesh, pooled or not, as a [`MeshRef`] of
//! slices with the same accessors. A scene of many quads thus costs ~100 bytes per quad instead
//! of ~300, and Embree can trace the pooled vertices and triangles where they are (the merged
//! small-mesh geometry of `accel::embree` shares them instead of copying them).

use std::sync::Arc;

use glam::{Vec2, Vec3, Vec4};

use super::alpha::{self, AlphaMask};
use super::motion::TimeRange;

/// A triangle mesh in object space. `positions[s]` holds the vertices at time step `s`; steps
/// are spread uniformly over the owning object's time range (see [`super::motion`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions per time step; every step has the same vertex count.
    pub positions: Vec<Vec<Vec3>>,
    /// Optional shading normals per time step (same layout as `positions`).
    pub normals: Option<Vec<Vec<Vec3>>>,
    /// Optional texture coordinates, one per vertex (they do not move).
    pub uvs: Option<Vec<Vec2>>,
    /// Optional linear RGB vertex colours, one per vertex (glTF's `COLOR_0`), multiplying the
    /// material's base colour.
    pub colors: Option<Vec<Vec3>>,
    /// Optional tangents, one per vertex (they do not move): `xyz` the tangent (the direction
    /// of increasing `u`) in the mesh's space, `w` the handedness ±1 of the bitangent
    /// `w · (n × t)` (glTF's `TANGENT`, or MikkTSpace's). Only meshes whose material has a
    /// normal map carry them; such a mesh is not pooled.
    pub tangents: Option<Vec<Vec4>>,
    /// Optional vertex alphas, one per vertex (glTF's `COLOR_0` alpha): part of the alpha of
    /// `alpha_mask`, carried only with one.
    pub alphas: Option<Vec<f32>>,
    /// Where the surface exists (glTF's `alphaMode` `MASK`, [`super::alpha`]): both backends
    /// ignore hits where it does not. Only meshes of a masked material carry one; such a mesh
    /// is not pooled.
    pub alpha_mask: Option<Arc<AlphaMask>>,
    /// Vertex indices of each triangle.
    pub indices: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// A static mesh (one time step).
    pub fn new(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Self {
        TriangleMesh {
            positions: vec![positions],
            normals: None,
            uvs: None,
            colors: None,
            tangents: None,
            alphas: None,
            alpha_mask: None,
            indices,
        }
    }

    /// Number of time steps.
    pub fn steps(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The three vertices of triangle `prim` at `time`.
    #[inline]
    pub fn triangle_at(&self, prim: u32, range: &TimeRange, time: f32) -> [Vec3; 3] {
        self.view().triangle_at(prim, range, time)
    }

    /// Object-space box of the mesh over all its time steps.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.view().bounds()
    }

    /// Whether the mesh can be stored in a [`Meshes`] pool as it is: one time step, every
    /// attribute one per vertex, every index in range, no tangents (anything else stays a mesh
    /// of its own, for `accel::validate` to report as before; the pool has no tangent array,
    /// as only normal-mapped meshes carry tangents).
    fn poolable(&self) -> bool {
        if self.tangents.is_some() || self.alphas.is_some() || self.alpha_mask.is_some() {
            return false;
        }
        let [vertices] = &self.positions[..] else { return false };
        let n = vertices.len();
        let per_vertex = |len: usize| len == n;
        self.normals.as_ref().is_none_or(|s| matches!(&s[..], [one] if per_vertex(one.len())))
            && self.uvs.as_ref().is_none_or(|uv| per_vertex(uv.len()))
            && self.colors.as_ref().is_none_or(|c| per_vertex(c.len()))
            && self.indices.iter().flatten().all(|&i| (i as usize) < n)
    }

    /// The mesh as the slices a [`MeshRef`] reads (an empty mesh without time steps has one
    /// empty step).
    pub fn view(&self) -> MeshRef<'_> {
        let (first, later): (&[Vec3], &[Vec<Vec3>]) = match self.positions.split_first() {
            Some((first, later)) => (first, later),
            None => (&[], &[]),
        };
        let (normals, normals_later): (Option<&[Vec3]>, &[Vec<Vec3>]) =
            match self.normals.as_deref().and_then(|n| n.split_first()) {
                Some((first, later)) => (Some(first), later),
                None => (None, &[]),
            };
        MeshRef {
            first,
            later,
            normals,
            normals_later,
            uvs: self.uvs.as_deref(),
            colors: self.colors.as_deref(),
            tangents: self.tangents.as_deref(),
            alphas: self.alphas.as_deref(),
            alpha_mask: self.alpha_mask.as_ref(),
            indices: &self.indices,
            base: 0,
            stepless: self.positions.is_empty(),
        }
    }
}

/// Meshes of one time step and at most this many triangles are pooled by [`Meshes`] (and, in
/// world space, merged into one Embree geometry): for them, four separate allocations and a
/// 120-byte `TriangleMesh` cost more than their triangles.
pub const POOL_MAX_TRIANGLES: usize = 64;

/// A mesh as slices, pooled or not: what [`Meshes::get`] returns. Indices are stored relative
/// to `base` (the mesh's first vertex in the pool; 0 for a mesh of its own): [`MeshRef::triangle`]
/// gives them relative to the mesh's own vertex slices.
#[derive(Clone, Copy, Debug)]
pub struct MeshRef<'a> {
    first: &'a [Vec3],
    later: &'a [Vec<Vec3>],
    normals: Option<&'a [Vec3]>,
    normals_later: &'a [Vec<Vec3>],
    uvs: Option<&'a [Vec2]>,
    colors: Option<&'a [Vec3]>,
    tangents: Option<&'a [Vec4]>,
    alphas: Option<&'a [f32]>,
    alpha_mask: Option<&'a Arc<AlphaMask>>,
    indices: &'a [[u32; 3]],
    base: u32,
    /// A `TriangleMesh` without any time step (which `accel::validate` rejects): `first` is
    /// then empty and [`MeshRef::steps`] 0.
    stepless: bool,
}

impl<'a> MeshRef<'a> {
    /// Number of time steps.
    #[inline]
    pub fn steps(&self) -> usize {
        if self.stepless {
            0
        } else {
            1 + self.later.len()
        }
    }

    /// Number of triangles.
    #[inline]
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether the mesh has no triangles.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Number of vertices (of every time step).
    #[inline]
    pub fn vertex_count(&self) -> usize {
        self.first.len()
    }

    /// The vertices at time step `step`.
    #[inline]
    pub fn positions(&self, step: usize) -> &'a [Vec3] {
        if step == 0 {
            self.first
        } else {
            &self.later[step - 1]
        }
    }

    /// The vertices of every time step, in order.
    pub fn position_steps(&self) -> impl Iterator<Item = &'a [Vec3]> + 'a {
        std::iter::once(self.first).take(self.steps().min(1)).chain(self.later.iter().map(Vec::as_slice))
    }

    /// Number of time steps of the shading normals (0 without normals).
    #[inline]
    pub fn normal_steps(&self) -> usize {
        self.normals.map_or(0, |_| 1 + self.normals_later.len())
    }

    /// The shading normals at time step `step`, if the mesh has normals.
    #[inline]
    pub fn normals(&self, step: usize) -> Option<&'a [Vec3]> {
        let first = self.normals?;
        Some(if step == 0 { first } else { &self.normals_later[step - 1] })
    }

    /// The texture coordinates, one per vertex, if any.
    #[inline]
    pub fn uvs(&self) -> Option<&'a [Vec2]> {
        self.uvs
    }

    /// The vertex colours, one per vertex, if any.
    #[inline]
    pub fn colors(&self) -> Option<&'a [Vec3]> {
        self.colors
    }

    /// The vertex alphas, one per vertex, if any (see [`TriangleMesh::alphas`]).
    #[inline]
    pub fn alphas(&self) -> Option<&'a [f32]> {
        self.alphas
    }

    /// The alpha mask, if any (see [`TriangleMesh::alpha_mask`]).
    #[inline]
    pub fn alpha_mask(&self) -> Option<&'a Arc<AlphaMask>> {
        self.alpha_mask
    }

    /// Whether the surface exists at barycentrics `(u, v)` of triangle `prim`: always without
    /// an alpha mask, else [`alpha::covers`].
    #[inline]
    pub fn covers(&self, prim: u32, u: f32, v: f32) -> bool {
        match self.alpha_mask {
            None => true,
            Some(mask) => alpha::covers(mask, self.uvs, self.alphas, self.triangle(prim), u, v),
        }
    }

    /// The tangents, one per vertex, if any (see [`TriangleMesh::tangents`]).
    #[inline]
    pub fn tangents(&self) -> Option<&'a [Vec4]> {
        self.tangents
    }

    /// The interpolated tangent of `prim` at barycentrics `(u, v)` (object space, not
    /// normalised) with the handedness `w` of the triangle's first vertex, if the mesh has
    /// tangents. (A triangle's vertices share one handedness unless a uv seam mirrors inside
    /// it, where no consistent frame exists.)
    #[inline]
    pub fn tangent_at(&self, prim: u32, u: f32, v: f32) -> Option<Vec4> {
        let t = self.tangents?;
        let idx = self.triangle(prim);
        let [a, b, c] = idx.map(|i| t[i as usize]);
        let xyz = a.truncate() * (1.0 - u - v) + b.truncate() * u + c.truncate() * v;
        Some(xyz.extend(if a.w < 0.0 { -1.0 } else { 1.0 }))
    }

    /// The vertex indices of triangle `prim` (into the mesh's own vertex slices).
    #[inline]
    pub fn triangle(&self, prim: u32) -> [u32; 3] {
        self.indices[prim as usize].map(|i| i - self.base)
    }

    /// The vertex indices of every triangle, in order.
    pub fn triangles(&self) -> impl ExactSizeIterator<Item = [u32; 3]> + 'a {
        let base = self.base;
        self.indices.iter().map(move |t| t.map(|i| i - base))
    }

    /// The three vertices of triangle `prim` at `time`.
    #[inline]
    pub fn triangle_at(&self, prim: u32, range: &TimeRange, time: f32) -> [Vec3; 3] {
        let idx = self.triangle(prim);
        if self.later.is_empty() {
            let p = self.first;
            return idx.map(|i| p[i as usize]);
        }
        let (s, f) = range.segment(time, self.steps());
        let (a, b) = (self.positions(s), self.positions(s + 1));
        idx.map(|i| a[i as usize].lerp(b[i as usize], f))
    }

    /// The texture coordinates at barycentrics `(u, v)` of triangle `prim` (the point
    /// `v0·(1 − u − v) + v1·u + v2·v`): interpolated from the mesh's, or `(u, v)` itself for a
    /// mesh without any.
    #[inline]
    pub fn uv_at(&self, prim: u32, u: f32, v: f32) -> Vec2 {
        match self.uvs {
            Some(t) => {
                let idx = self.triangle(prim);
                t[idx[0] as usize] * (1.0 - u - v) + t[idx[1] as usize] * u + t[idx[2] as usize] * v
            }
            None => Vec2::new(u, v),
        }
    }

    /// The interpolated shading normal of `prim` at barycentrics `(u, v)` and `time`, if the
    /// mesh has normals (object space, not normalised).
    #[inline]
    pub fn shading_normal_at(&self, prim: u32, u: f32, v: f32, range: &TimeRange, time: f32) -> Option<Vec3> {
        let first = self.normals?;
        let idx = self.triangle(prim);
        let (s, f) = range.segment(time, self.normal_steps());
        let step = |k: usize| if k == 0 { first } else { &self.normals_later[k - 1] };
        let at = |i: u32| {
            if self.normals_later.is_empty() {
                first[i as usize]
            } else {
                step(s)[i as usize].lerp(step(s + 1)[i as usize], f)
            }
        };
        Some(at(idx[0]) * (1.0 - u - v) + at(idx[1]) * u + at(idx[2]) * v)
    }

    /// Object-space box of the mesh over all its time steps.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for step in self.position_steps() {
            for p in step {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        (lo, hi)
    }

    /// An owned copy.
    pub fn to_mesh(&self) -> TriangleMesh {
        TriangleMesh {
            positions: self.position_steps().map(<[Vec3]>::to_vec).collect(),
            normals: self.normals.map(|first| {
                std::iter::once(first)
                    .chain(self.normals_later.iter().map(Vec::as_slice))
                    .map(<[Vec3]>::to_vec)
                    .collect()
            }),
            uvs: self.uvs.map(<[Vec2]>::to_vec),
            colors: self.colors.map(<[Vec3]>::to_vec),
            tangents: self.tangents.map(<[Vec4]>::to_vec),
            alphas: self.alphas.map(<[f32]>::to_vec),
            alpha_mask: self.alpha_mask.cloned(),
            indices: self.triangles().collect(),
        }
    }
}

/// Where a mesh of [`Meshes`] is: bit 31 set, in the pool (the rest: its index there); else
/// `Meshes::own[i]`.
const POOLED: u32 = 1 << 31;

/// An attribute a pooled mesh does not have.
const NONE: u32 = u32::MAX;

/// Where a pooled mesh's data starts in each shared array; its counts are where the next one's
/// start (the pool keeps one more entry at the ends).
#[derive(Clone, Copy, Debug, PartialEq)]
struct PoolStart {
    vertex: u32,
    triangle: u32,
    normal: u32,
    uv: u32,
    color: u32,
}

/// The shared arrays of the pooled meshes (see the module doc).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshPool {
    /// Every pooled mesh's vertices, one after the other, then one padding vertex: Embree
    /// requires a shared vertex buffer to be readable 16 bytes from its last vertex's start.
    /// Shared (`Arc`) with the Embree geometry that traces them in place.
    positions: Arc<Vec<Vec3>>,
    /// Every pooled mesh's triangles, one after the other, indexing `positions` (pool-wide
    /// indices). Shared with Embree as `positions`.
    indices: Arc<Vec<[u32; 3]>>,
    normals: Vec<Vec3>,
    /// Texture coordinates; a mesh whose uvs equal the previous pooled mesh's (quads: all the
    /// same) refers to those instead of storing them again.
    uvs: Vec<Vec2>,
    colors: Vec<Vec3>,
    /// Per pooled mesh, then one entry holding the ends.
    starts: Vec<PoolStart>,
    /// The uv start and count of the last pooled mesh with uvs, to share equal uvs.
    last_uvs: (u32, u32),
}

impl Default for MeshPool {
    fn default() -> Self {
        MeshPool {
            positions: Arc::new(vec![Vec3::ZERO]),
            indices: Arc::default(),
            normals: Vec::new(),
            uvs: Vec::new(),
            colors: Vec::new(),
            starts: vec![PoolStart { vertex: 0, triangle: 0, normal: NONE, uv: NONE, color: NONE }],
            last_uvs: (NONE, 0),
        }
    }
}

impl MeshPool {
    /// The vertices of every pooled mesh (without the padding vertex).
    pub fn positions(&self) -> &[Vec3] {
        &self.positions[..self.positions.len() - 1]
    }

    /// The vertices with the padding vertex after them, to share with Embree: alive as long as
    /// the caller keeps its `Arc`.
    pub fn padded_positions(&self) -> &Arc<Vec<Vec3>> {
        &self.positions
    }

    /// The triangles of every pooled mesh, indexing [`MeshPool::positions`].
    pub fn indices(&self) -> &Arc<Vec<[u32; 3]>> {
        &self.indices
    }

    /// The pool-wide triangle range of pooled mesh `i`.
    fn triangles(&self, i: usize) -> std::ops::Range<usize> {
        self.starts[i].triangle as usize..self.starts[i + 1].triangle as usize
    }

    fn get(&self, i: usize) -> MeshRef<'_> {
        let (s, next) = (self.starts[i], self.starts[i + 1]);
        let (v0, v1) = (s.vertex as usize, next.vertex as usize);
        let n = v1 - v0;
        let slice = |start: u32| (start != NONE).then(|| start as usize..start as usize + n);
        MeshRef {
            first: &self.positions[v0..v1],
            later: &[],
            normals: slice(s.normal).map(|r| &self.normals[r]),
            normals_later: &[],
            uvs: slice(s.uv).map(|r| &self.uvs[r]),
            colors: slice(s.color).map(|r| &self.colors[r]),
            tangents: None,
            alphas: None,
            alpha_mask: None,
            indices: &self.indices[self.triangles(i)],
            base: s.vertex,
            stepless: false,
        }
    }

    /// Appends `mesh` (one time step), returning its pool index.
    fn push(&mut self, mesh: TriangleMesh) -> u32 {
        let i = self.starts.len() as u32 - 1;
        let TriangleMesh { positions, normals, uvs, colors, indices, .. } = mesh;
        let vertices = positions.into_iter().next().unwrap_or_default();
        let start = self.starts.last_mut().expect("the pool keeps an end entry");
        let base = start.vertex;
        let at = |len: usize| len as u32;
        if let Some(n) = normals.and_then(|n| n.into_iter().next()) {
            start.normal = at(self.normals.len());
            self.normals.extend(n);
        }
        if let Some(uv) = uvs {
            let (last, count) = self.last_uvs;
            if last != NONE && count as usize == uv.len() && self.uvs[last as usize..][..uv.len()] == uv[..] {
                start.uv = last;
            } else {
                start.uv = at(self.uvs.len());
                self.last_uvs = (start.uv, at(uv.len()));
                self.uvs.extend(uv);
            }
        }
        if let Some(c) = colors {
            start.color = at(self.colors.len());
            self.colors.extend(c);
        }
        let positions = Arc::make_mut(&mut self.positions);
        positions.pop();
        positions.extend(&vertices);
        positions.push(Vec3::ZERO);
        Arc::make_mut(&mut self.indices).extend(indices.iter().map(|t| t.map(|v| v + base)));
        let end = PoolStart {
            vertex: at(positions.len() - 1),
            triangle: at(self.indices.len()),
            normal: NONE,
            uv: NONE,
            color: NONE,
        };
        self.starts.push(end);
        i
    }

    fn shrink_to_fit(&mut self) {
        Arc::make_mut(&mut self.positions).shrink_to_fit();
        Arc::make_mut(&mut self.indices).shrink_to_fit();
        self.normals.shrink_to_fit();
        self.uvs.shrink_to_fit();
        self.colors.shrink_to_fit();
        self.starts.shrink_to_fit();
    }
}

/// The triangle meshes of a scene, by [`super::MeshId`]: small static ones pooled (see the
/// module doc), the others (deforming or larger) kept as they are.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Meshes {
    /// Where each mesh is ([`POOLED`]).
    slots: Vec<u32>,
    own: Vec<TriangleMesh>,
    pool: MeshPool,
}

impl Meshes {
    /// Adds `mesh`, returning its index.
    pub fn push(&mut self, mesh: TriangleMesh) -> u32 {
        let pooled = mesh.steps() == 1
            && !mesh.is_empty()
            && mesh.len() <= POOL_MAX_TRIANGLES
            && mesh.poolable()
            && self.pool.positions.len() + mesh.positions[0].len() < (NONE / 2) as usize;
        let slot = if pooled {
            POOLED | self.pool.push(mesh)
        } else {
            self.own.push(mesh);
            self.own.len() as u32 - 1
        };
        self.slots.push(slot);
        self.slots.len() as u32 - 1
    }

    /// Mesh `id`. Panics if there is none.
    #[inline]
    pub fn get(&self, id: u32) -> MeshRef<'_> {
        let slot = self.slots[id as usize];
        if slot & POOLED != 0 {
            self.pool.get((slot & !POOLED) as usize)
        } else {
            self.own[slot as usize].view()
        }
    }

    /// The pool-wide triangle range of mesh `id` if it is pooled ([`Meshes::pool`]).
    pub fn pooled_triangles(&self, id: u32) -> Option<std::ops::Range<usize>> {
        let slot = self.slots[id as usize];
        (slot & POOLED != 0).then(|| self.pool.triangles((slot & !POOLED) as usize))
    }

    /// The shared arrays of the pooled meshes.
    pub fn pool(&self) -> &MeshPool {
        &self.pool
    }

    /// Number of meshes.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Every mesh, by index.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = MeshRef<'_>> + '_ {
        (0..self.slots.len() as u32).map(|m| self.get(m))
    }

    /// Gives back the capacity the vectors grew beyond their contents.
    pub fn shrink_to_fit(&mut self) {
        self.slots.shrink_to_fit();
        self.own.shrink_to_fit();
        self.pool.shrink_to_fit();
    }
}

impl FromIterator<TriangleMesh> for Meshes {
    fn from_iter<I: IntoIterator<Item = TriangleMesh>>(iter: I) -> Self {
        let mut meshes = Meshes::default();
        for m in iter {
            meshes.push(m);
        }
        meshes
    }
}

impl From<Vec<TriangleMesh>> for Meshes {
    fn from(meshes: Vec<TriangleMesh>) -> Self {
        meshes.into_iter().collect()
    }
}
