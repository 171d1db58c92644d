//! Alpha masks: glTF 2.0's `alphaMode` `MASK` (spec §3.9.4, "Alpha Coverage"): a surface
//! exists where its alpha is at least `alphaCutoff` and is absent elsewhere: rays of every kind
//! (camera, bounce, shadow) pass through it there, as if the triangle were not there.
//!
//! The alpha at a point is the product the spec's base colour has: `baseColorFactor`'s alpha ×
//! `baseColorTexture`'s alpha (linear, bilinear at the point's texture coordinates, the texture's
//! wrap modes, [`super::texel`]) × `COLOR_0`'s alpha (interpolated over the triangle) where the
//! primitive has one. The test is deterministic, a comparison at the hit's barycentrics
//! (no stochastic transparency), and the one function [`covers`] both backends call: the obvhs
//! backend inside its triangle loop, Embree from a geometry filter function on each masked
//! mesh (only those: every other geometry has none and pays nothing). It allocates nothing.

use std::sync::Arc;

use glam::Vec2;

use super::mesh::MeshRef;
use super::texel::{bilinear_taps, Wrap};

/// The alpha channel of an image texture, row by row from the top, linear in `[0, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaTexture {
    pub width: u32,
    pub height: u32,
    pub alpha: Vec<f32>,
    /// Wrapping along `u` (columns) and `v` (rows).
    pub wrap: [Wrap; 2],
}

impl AlphaTexture {
    /// Bilinear lookup at `uv` (as the colour textures look up theirs); 1 for an empty image.
    #[inline]
    pub fn lookup(&self, uv: Vec2) -> f32 {
        if self.alpha.is_empty() {
            return 1.0;
        }
        let ([a, b, c, d], fx, fy) = bilinear_taps(self.width, self.height, self.wrap, uv);
        let t = &self.alpha;
        let lerp = |x: f32, y: f32, f: f32| x + (y - x) * f;
        lerp(lerp(t[a], t[b], fx), lerp(t[c], t[d], fx), fy)
    }

    /// The smallest alpha of any texel (a bilinear lookup never goes below it).
    pub fn min(&self) -> f32 {
        self.alpha.iter().copied().fold(1.0, f32::min)
    }
}

/// A material's alpha mask (glTF `alphaMode: MASK`): its cutoff and the factor and texture the
/// alpha is made of. Shared (`Arc`) by every mesh of the material.
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaMask {
    /// `alphaCutoff`: the surface exists where alpha ≥ cutoff.
    pub cutoff: f32,
    /// `baseColorFactor`'s alpha.
    pub factor: f32,
    /// `baseColorTexture`'s alpha channel, if the texture has one.
    pub texture: Option<AlphaTexture>,
}

impl AlphaMask {
    /// Whether the mask keeps every point of a surface whose vertex alphas are at least
    /// `min_vertex`: then it tests nothing and can be left out. (Bilinear and barycentric
    /// interpolation never go below their smallest input.)
    pub fn covers_everywhere(&self, min_vertex: f32) -> bool {
        self.factor * self.texture.as_ref().map_or(1.0, AlphaTexture::min) * min_vertex >= self.cutoff
    }
}

/// Whether the surface exists at barycentrics `(u, v)` of a triangle with vertex indices `tri`
/// (`p = (1 − u − v)·v0 + u·v1 + v·v2`), for a mesh with texture coordinates `uvs` and vertex
/// alphas `alphas` (each one per vertex, if any): `alpha ≥ mask.cutoff` (see the module doc).
#[inline]
pub fn covers(
    mask: &AlphaMask,
    uvs: Option<&[Vec2]>,
    alphas: Option<&[f32]>,
    tri: [u32; 3],
    u: f32,
    v: f32,
) -> bool {
    let w = 1.0 - u - v;
    let [i, j, k] = tri.map(|i| i as usize);
    let mut alpha = mask.factor;
    if let Some(a) = alphas {
        alpha *= a[i] * w + a[j] * u + a[k] * v;
    }
    if let Some(t) = &mask.texture {
        let uv = match uvs {
            Some(t) => t[i] * w + t[j] * u + t[k] * v,
            None => Vec2::new(u, v),
        };
        alpha *= t.lookup(uv);
    }
    alpha >= mask.cutoff
}

/// What [`covers`] reads of one mesh, owned: for a backend that needs it beyond the
/// [`super::Geometry`] it was built from (Embree, whose filter function gets a pointer to it).
#[derive(Clone, Debug)]
pub struct MeshCoverage {
    mask: Arc<AlphaMask>,
    indices: Vec<[u32; 3]>,
    uvs: Option<Vec<Vec2>>,
    alphas: Option<Vec<f32>>,
}

impl MeshCoverage {
    /// A copy of `mesh`'s triangles, texture coordinates and vertex alphas with its mask, if it
    /// has one.
    pub fn of(mesh: &MeshRef<'_>) -> Option<MeshCoverage> {
        let mask = mesh.alpha_mask()?;
        Some(MeshCoverage {
            mask: Arc::clone(mask),
            indices: mesh.triangles().collect(),
            uvs: mesh.uvs().map(<[Vec2]>::to_vec),
            alphas: mesh.alphas().map(<[f32]>::to_vec),
        })
    }

    /// [`covers`] on triangle `prim` (`false` for a triangle the mesh does not have).
    #[inline]
    pub fn covers(&self, prim: u32, u: f32, v: f32) -> bool {
        match self.indices.get(prim as usize) {
            Some(&tri) => covers(&self.mask, self.uvs.as_deref(), self.alphas.as_deref(), tri, u, v),
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cutoff is inclusive (alpha ≥ cutoff exists), the three alphas multiply, and the
    /// texture is looked up at the interpolated texture coordinates.
    #[test]
    fn coverage_is_the_product_against_the_cutoff() {
        let mask = |factor: f32, texture| AlphaMask { cutoff: 0.5, factor, texture };
        let tri = [0, 1, 2];
        assert!(covers(&mask(0.5, None), None, None, tri, 0.2, 0.2), "alpha = cutoff exists");
        assert!(!covers(&mask(0.4999, None), None, None, tri, 0.2, 0.2));
        // Vertex alphas 1, 0, 0: alpha = factor · (1 − u − v).
        let a = [1.0, 0.0, 0.0];
        assert!(covers(&mask(1.0, None), None, Some(&a), tri, 0.2, 0.2));
        assert!(!covers(&mask(1.0, None), None, Some(&a), tri, 0.3, 0.3));
        // A 2 × 1 texture, alpha 0 on the left, 1 on the right, clamped: 0.5 at u = 0.5.
        let t = AlphaTexture { width: 2, height: 1, alpha: vec![0.0, 1.0], wrap: [Wrap::Clamp; 2] };
        let uvs = [Vec2::new(0.0, 0.5), Vec2::new(1.0, 0.5), Vec2::new(0.0, 0.5)];
        let m = mask(1.0, Some(t));
        assert!(!covers(&m, Some(&uvs), None, tri, 0.2, 0.0), "u = 0.2: the left texel");
        assert!(covers(&m, Some(&uvs), None, tri, 0.8, 0.0), "u = 0.8: the right texel");
        assert!(covers(&m, Some(&uvs), None, tri, 0.5, 0.0), "u = 0.5: alpha 0.5 = cutoff");
        assert!(!m.covers_everywhere(1.0) && mask(0.6, None).covers_everywhere(1.0));
        assert!(!mask(0.6, None).covers_everywhere(0.5));
    }
}
