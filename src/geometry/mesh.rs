//! Triangle meshes with deformation motion: one vertex array per time step (pbrt-v4 §6.5).

use glam::{Vec2, Vec3};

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
    /// Vertex indices of each triangle.
    pub indices: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// A static mesh (one time step).
    pub fn new(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Self {
        TriangleMesh { positions: vec![positions], normals: None, uvs: None, colors: None, indices }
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
        let idx = self.indices[prim as usize];
        let (s, f) = range.segment(time, self.steps());
        if self.steps() == 1 {
            let p = &self.positions[0];
            return idx.map(|i| p[i as usize]);
        }
        let (a, b) = (&self.positions[s], &self.positions[s + 1]);
        idx.map(|i| a[i as usize].lerp(b[i as usize], f))
    }

    /// The texture coordinates at barycentrics `(u, v)` of triangle `prim` (the point
    /// `v0·(1 − u − v) + v1·u + v2·v`): interpolated from the mesh's, or `(u, v)` itself for a
    /// mesh without any.
    #[inline]
    pub fn uv_at(&self, prim: u32, u: f32, v: f32) -> Vec2 {
        match &self.uvs {
            Some(t) => {
                let idx = self.indices[prim as usize];
                t[idx[0] as usize] * (1.0 - u - v) + t[idx[1] as usize] * u + t[idx[2] as usize] * v
            }
            None => Vec2::new(u, v),
        }
    }

    /// The interpolated shading normal of `prim` at barycentrics `(u, v)` and `time`, if the
    /// mesh has normals (object space, not normalised).
    #[inline]
    pub fn shading_normal_at(&self, prim: u32, u: f32, v: f32, range: &TimeRange, time: f32) -> Option<Vec3> {
        let normals = self.normals.as_ref()?;
        let idx = self.indices[prim as usize];
        let (s, f) = range.segment(time, normals.len());
        let at = |i: u32| {
            if normals.len() == 1 {
                normals[0][i as usize]
            } else {
                normals[s][i as usize].lerp(normals[s + 1][i as usize], f)
            }
        };
        Some(at(idx[0]) * (1.0 - u - v) + at(idx[1]) * u + at(idx[2]) * v)
    }

    /// Object-space box of the mesh over all its time steps.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for step in &self.positions {
            for p in step {
                lo = lo.min(*p);
                hi = hi.max(*p);
            }
        }
        (lo, hi)
    }
}
