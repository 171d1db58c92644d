//! The rough conductor: a GGX / Trowbridge–Reitz microfacet BRDF (Walter et al. 2007,
//! "Microfacet Models for Refraction through Rough Surfaces"; pbrt-v4 §9.6, "Roughness Using
//! Microfacet Theory").
//!
//! `f(wo, wi) = D(wm) G2(wo, wi) F(wo·wm) / (4 cos θo cos θi)` with `wm = normalize(wo + wi)`,
//! Smith's **height-correlated** masking-shadowing `G2 = 1 / (1 + Λ(wo) + Λ(wi))` (Heitz 2014,
//! "Understanding the Masking-Shadowing Function", eq. 99). Sampling draws a normal from the
//! distribution of normals visible from `wo` (Heitz 2018, "Sampling the GGX Distribution of
//! Visible Normals") and reflects `wo` about it, so
//! `pdf(wi) = D_wo(wm) / (4 |wo·wm|)` with `D_wo(wm) = G1(wo) max(0, wo·wm) D(wm) / cos θo`.
//!
//! Roughness → alpha: scene files give a perceptual `roughness ∈ [0, 1]` and
//! `alpha = roughness²` (Burley 2012, "Physically-Based Shading at Disney"); see
//! [`roughness_to_alpha`]. Single scattering only: energy that would bounce between microfacets
//! is lost, which shows as darkening at high roughness (measured in `docs/materials.md`).
//! Two-sided: directions below the surface are mirrored above it.

use glam::{Vec2, Vec3};

use super::fresnel::{flip_z, reflect, ConductorFresnel};
use super::BsdfSample;
use crate::sampling::microfacet::{ggx_d, ggx_lambda, ggx_visible_normal_pdf, sample_ggx_visible_normal};

/// Below this alpha a surface is treated as perfectly smooth (the microfacet terms lose
/// float precision as `D` becomes a spike).
pub const MIN_ALPHA: f32 = 1e-3;

/// `alpha = roughness²` (Burley 2012).
#[inline]
pub fn roughness_to_alpha(roughness: f32) -> f32 {
    roughness * roughness
}

/// Smith's height-correlated masking-shadowing for GGX.
#[inline]
pub fn ggx_g2(wo: Vec3, wi: Vec3, alpha: Vec2) -> f32 {
    1.0 / (1.0 + ggx_lambda(wo, alpha) + ggx_lambda(wi, alpha))
}

/// A rough metal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughConductor {
    pub fresnel: ConductorFresnel,
    /// GGX `(αx, αy)`, each at least [`MIN_ALPHA`].
    pub alpha: Vec2,
}

impl RoughConductor {
    /// The BRDF for local directions (see the module doc).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z * wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        let (wo, wi) = if wo.z < 0.0 { (flip_z(wo), flip_z(wi)) } else { (wo, wi) };
        let wm = (wo + wi).normalize_or_zero();
        if wm == Vec3::ZERO {
            return Vec3::ZERO;
        }
        let d = ggx_d(wm, self.alpha);
        let g = ggx_g2(wo, wi, self.alpha);
        self.fresnel.eval(wo.dot(wm).abs()) * (d * g / (4.0 * wo.z * wi.z))
    }

    /// Density of [`Self::sample`] per steradian of `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z * wi.z <= 0.0 {
            return 0.0;
        }
        let (wo, wi) = if wo.z < 0.0 { (flip_z(wo), flip_z(wi)) } else { (wo, wi) };
        let wm = (wo + wi).normalize_or_zero();
        if wm == Vec3::ZERO {
            return 0.0;
        }
        let dot = wo.dot(wm);
        if dot <= 0.0 {
            return 0.0;
        }
        ggx_visible_normal_pdf(wo, wm, self.alpha) / (4.0 * dot)
    }

    /// Reflects `wo` about a visible normal drawn with `u`.
    #[inline]
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let below = wo.z < 0.0;
        let wo_up = if below { flip_z(wo) } else { wo };
        let wm = sample_ggx_visible_normal(wo_up, self.alpha, u);
        let wi_up = reflect(wo_up, wm);
        if wi_up.z <= 0.0 {
            return None;
        }
        let dot = wo_up.dot(wm);
        let pdf = ggx_visible_normal_pdf(wo_up, wm, self.alpha) / (4.0 * dot);
        if !pdf.is_finite() || pdf <= 0.0 {
            return None;
        }
        let f = self.fresnel.eval(dot.abs())
            * (ggx_d(wm, self.alpha) * ggx_g2(wo_up, wi_up, self.alpha) / (4.0 * wo_up.z * wi_up.z));
        let wi = if below { flip_z(wi_up) } else { wi_up };
        Some(BsdfSample { wi, f, pdf, is_specular: false, eta: 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g2_is_at_most_either_g1() {
        let a = Vec2::splat(0.5);
        let (wo, wi) = (Vec3::new(0.5, 0.1, 0.7).normalize(), Vec3::new(-0.2, 0.6, 0.4).normalize());
        let g1 = |w| 1.0 / (1.0 + ggx_lambda(w, a));
        let g2 = ggx_g2(wo, wi, a);
        assert!(g2 <= g1(wo) && g2 <= g1(wi) && g2 >= g1(wo) * g1(wi) - 1e-6);
    }

    #[test]
    fn roughness_mapping() {
        assert_eq!(roughness_to_alpha(0.5), 0.25);
        assert_eq!(roughness_to_alpha(1.0), 1.0);
    }
}
