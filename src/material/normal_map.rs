//! Tangent-space normal maps (glTF 2.0 §3.9.3 "Additional Textures", `normalTexture`; pbrt-v4
//! §10.5.3 "Normal Mapping").
//!
//! A texel `t` (linear RGB in [0, 1], not sRGB-decoded) encodes the normal
//! `m = normalize((2t − 1) · (s, s, 1))` in the tangent frame `(T, B, N)` of the surface, `s` the
//! material's `scale`: `+x` along the tangent `T` (increasing `u`), `+y` along the bitangent
//! `B = w · (N × T)` (increasing Strata `v`, glTF's image "up": Strata's `v` is glTF's `1 − v`),
//! `+z` along the interpolated shading normal `N`. The shading normal at the hit is then
//! `n_s = normalize(T·m_x + B·m_y + N·m_z)`, with `T` made orthogonal to `N` first (Gram–Schmidt,
//! as MikkTSpace's reference shader does with the interpolated tangent). Tangents come from the
//! mesh (`TriangleMesh::tangents`: glTF's `TANGENT`, or MikkTSpace's where the file has none).

use glam::{Vec2, Vec3, Vec4};

use super::texture::Texture;

/// A normal map and its `scale` (glTF's `normalTexture.scale`, default 1).
#[derive(Clone, Debug, PartialEq)]
pub struct NormalMap {
    /// The encoded normals, linear (no sRGB decode).
    pub texture: Texture,
    /// Scales the tangent-space `x` and `y` of the decoded normal before normalising.
    pub scale: f32,
}

impl NormalMap {
    /// The shading normal at texture coordinates `uv` of a surface with unit shading normal
    /// `n` and tangent `tangent` (`xyz` the tangent, `w` the bitangent's handedness): see the
    /// module doc. Returns `n` itself where the tangent is zero or parallel to `n`, or the
    /// mapped normal degenerates (a texel of `(½, ½, ½)` with scale 0, say).
    #[inline]
    pub fn shading_normal(&self, n: Vec3, tangent: Vec4, uv: Vec2) -> Vec3 {
        let t = tangent.truncate();
        let t = (t - n * n.dot(t)).normalize_or_zero();
        if t == Vec3::ZERO {
            return n;
        }
        let b = n.cross(t) * if tangent.w < 0.0 { -1.0 } else { 1.0 };
        let c = self.texture.eval(uv) * 2.0 - Vec3::ONE;
        let m = (t * (c.x * self.scale) + b * (c.y * self.scale) + n * c.z).normalize_or_zero();
        if m == Vec3::ZERO {
            n
        } else {
            m
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A constant texel `(0.75, 0.5, 1)`: `m = normalize(0.5, 0, 1)` in the frame; by hand,
    /// with `T = +x`, `N = +z` (`B = +y`), `n_s = (0.5, 0, 1)/√1.25`; with `w = −1` the same
    /// (no `y`), with texel `y` = 0.75 the bitangent's sign shows.
    #[test]
    fn perturbs_in_the_tangent_frame() {
        let map = |c: Vec3, scale| NormalMap { texture: Texture::Constant(c), scale };
        let close = |a: Vec3, b: [f64; 3]| {
            let b = glam::DVec3::from(b).normalize().as_vec3();
            assert!((a - b).length() < 1e-6, "{a} vs {b}");
        };
        let n = Vec3::Z;
        close(
            map(Vec3::new(0.75, 0.5, 1.0), 1.0).shading_normal(n, Vec4::new(1.0, 0.0, 0.0, 1.0), Vec2::ZERO),
            [0.5, 0.0, 1.0],
        );
        // y = 2·0.75 − 1 = 0.5 along B = w·(z × x) = w·(+y).
        let m = map(Vec3::new(0.5, 0.75, 1.0), 1.0);
        close(m.shading_normal(n, Vec4::new(1.0, 0.0, 0.0, 1.0), Vec2::ZERO), [0.0, 0.5, 1.0]);
        close(m.shading_normal(n, Vec4::new(1.0, 0.0, 0.0, -1.0), Vec2::ZERO), [0.0, -0.5, 1.0]);
        // A tangent not orthogonal to n is made so; its length does not matter.
        close(m.shading_normal(n, Vec4::new(0.0, 3.0, 3.0, 1.0), Vec2::ZERO), [-0.5, 0.0, 1.0]);
        // scale ½ halves x and y before normalising.
        close(
            map(Vec3::new(0.75, 0.75, 1.0), 0.5).shading_normal(n, Vec4::new(1.0, 0.0, 0.0, 1.0), Vec2::ZERO),
            [0.25, 0.25, 1.0],
        );
        // No usable tangent: the normal unchanged.
        assert_eq!(m.shading_normal(n, Vec4::new(0.0, 0.0, 2.0, 1.0), Vec2::ZERO), n);
        assert_eq!(m.shading_normal(n, Vec4::ZERO, Vec2::ZERO), n);
    }
}
