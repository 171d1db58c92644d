//! The GGX / Trowbridge–Reitz microfacet distribution and its visible-normal sampling.
//!
//! Distribution, masking and Smith `Λ`: Walter et al. 2007, "Microfacet Models for Refraction
//! through Rough Surfaces"; Heitz 2014, "Understanding the Masking-Shadowing Function".
//! Sampling the distribution of normals visible from `wo`,
//! `D_wo(wm) = G1(wo) · max(0, wo·wm) · D(wm) / cos θo`: Heitz 2018, "Sampling the GGX
//! Distribution of Visible Normals", JCGT 7(4) (pbrt-v4 §9.6.4). Anisotropic roughness
//! `alpha = (αx, αy)`, local frame with `+z` the macro normal.

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

/// The GGX normal distribution `D(wm)` (per steradian of `wm`, normalised so that
/// `∫ D(wm) cos θm dωm = 1`).
#[inline]
pub fn ggx_d(wm: Vec3, alpha: Vec2) -> f32 {
    if wm.z <= 0.0 {
        return 0.0;
    }
    let (x, y) = (wm.x / alpha.x, wm.y / alpha.y);
    let t = x * x + y * y + wm.z * wm.z;
    1.0 / (PI * alpha.x * alpha.y * t * t)
}

/// Smith's `Λ(w)` for GGX.
#[inline]
pub fn ggx_lambda(w: Vec3, alpha: Vec2) -> f32 {
    let cos2 = w.z * w.z;
    if cos2 == 0.0 {
        return f32::INFINITY;
    }
    let a2_tan2 = ((w.x * alpha.x).powi(2) + (w.y * alpha.y).powi(2)) / cos2;
    0.5 * ((1.0 + a2_tan2).sqrt() - 1.0)
}

/// Smith masking `G1(w) = 1 / (1 + Λ(w))`.
#[inline]
pub fn ggx_g1(w: Vec3, alpha: Vec2) -> f32 {
    1.0 / (1.0 + ggx_lambda(w, alpha))
}

/// Sample a microfacet normal visible from `wo` (Heitz 2018). `wo` below the surface is
/// treated as its mirror image above it.
#[inline]
pub fn sample_ggx_visible_normal(wo: Vec3, alpha: Vec2, u: Vec2) -> Vec3 {
    // Transform the view direction to the hemisphere configuration.
    let mut wh = Vec3::new(alpha.x * wo.x, alpha.y * wo.y, wo.z).normalize();
    if wh.z < 0.0 {
        wh = -wh;
    }
    // Orthonormal basis around wh.
    let len2 = wh.x * wh.x + wh.y * wh.y;
    let t1 = if len2 > 0.0 { Vec3::new(-wh.y, wh.x, 0.0) / len2.sqrt() } else { Vec3::X };
    let t2 = wh.cross(t1);
    // Uniform disk sample, warped to the projected visible half-disk.
    let r = u.x.sqrt();
    let (s, c) = (TAU * u.y).sin_cos();
    let p1 = r * c;
    let mut p2 = r * s;
    let h = (1.0 - p1 * p1).max(0.0).sqrt();
    let blend = 0.5 * (1.0 + wh.z);
    p2 = (1.0 - blend) * h + blend * p2;
    // Reproject onto the hemisphere and back to the ellipsoid configuration.
    let pz = (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
    let nh = p1 * t1 + p2 * t2 + pz * wh;
    Vec3::new(alpha.x * nh.x, alpha.y * nh.y, nh.z.max(1e-6)).normalize()
}

/// Density of [`sample_ggx_visible_normal`] per steradian of `wm`.
#[inline]
pub fn ggx_visible_normal_pdf(wo: Vec3, wm: Vec3, alpha: Vec2) -> f32 {
    let wo = if wo.z < 0.0 { -wo } else { wo };
    if wo.z == 0.0 {
        return 0.0;
    }
    ggx_g1(wo, alpha) / wo.z * ggx_d(wm, alpha) * wo.dot(wm).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projected_area_of_normals_is_one() {
        // ∫ D(wm) cos θm dωm = 1, integrated in (cos θ, φ).
        for alpha in [Vec2::splat(0.3), Vec2::new(0.2, 0.6), Vec2::splat(0.9)] {
            let (n_t, n_p) = (400, 200);
            let mut sum = 0.0f64;
            for i in 0..n_t {
                let z = (i as f32 + 0.5) / n_t as f32;
                let r = (1.0 - z * z).sqrt();
                for j in 0..n_p {
                    let phi = TAU * (j as f32 + 0.5) / n_p as f32;
                    let wm = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                    sum += (ggx_d(wm, alpha) * z) as f64;
                }
            }
            let integral = sum * (1.0 / n_t as f64) * (std::f64::consts::TAU / n_p as f64);
            assert!((integral - 1.0).abs() < 0.02, "alpha {alpha}: {integral}");
        }
    }

    #[test]
    fn visible_normals_face_the_viewer() {
        let wo = Vec3::new(0.6, -0.2, 0.5).normalize();
        for i in 0..100 {
            let u = Vec2::new((i % 10) as f32 / 10.0 + 0.05, (i / 10) as f32 / 10.0 + 0.05);
            let wm = sample_ggx_visible_normal(wo, Vec2::new(0.3, 0.5), u);
            assert!(wm.z > 0.0 && wo.dot(wm) >= -1e-4 && (wm.length() - 1.0).abs() < 1e-5);
            assert!(ggx_visible_normal_pdf(wo, wm, Vec2::new(0.3, 0.5)) >= 0.0);
        }
    }
}
