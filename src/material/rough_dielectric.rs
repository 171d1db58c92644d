//! The rough dielectric: GGX microfacet reflection and refraction (Walter et al. 2007,
//! "Microfacet Models for Refraction through Rough Surfaces"; pbrt-v4 §9.7, "Rough Dielectric
//! BSDF"), sampled with visible normals (Heitz 2018).
//!
//! Conventions as for [`super::Dielectric`]: `+z` is the outside, `eta` is inside / outside.
//! For a pair `(wo, wi)` on the same side the half vector is `wm = normalize(wo + wi)`; across
//! the interface it is the generalised half vector `wm = normalize(η' wi + wo)` (Walter eq. 16)
//! with `η' = eta` when `wo` is outside, `1/eta` inside; `wm` is turned to `+z`, and pairs for
//! which `wm` is back-facing to either direction have zero value (Walter §5.2).
//!
//! - reflection: `f_r = D(wm) G2 F / (4 |cos θo cos θi|)`;
//! - transmission: `f_t = D(wm) G2 (1 − F) |wi·wm| |wo·wm| / (|cos θi cos θo| (wi·wm + wo·wm/η')²)`,
//!   divided by `η'²` for radiance transport (pbrt-v4 eq. 9.40 with `TransportMode::Radiance`);
//!
//! with `F = F(wo·wm)` and Smith's height-correlated `G2 = 1/(1 + Λ(wo) + Λ(wi))`. Sampling:
//! draw `wm` from the normals visible from `wo`, choose reflection with probability `F(wo·wm)`
//! using `u_lobe`, then reflect or refract about `wm`; the pdf is `D_wo(wm)·F/(4|wo·wm|)` or
//! `D_wo(wm)·(1 − F)·|wi·wm|/(wi·wm + wo·wm/η')²` (the Jacobian of the refracted half vector).
//! Single scattering only: light that would scatter again between microfacets is lost.

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, reflect, refract};
use super::rough_conductor::ggx_g2;
use super::BsdfSample;
use crate::sampling::microfacet::{ggx_d, ggx_visible_normal_pdf, sample_ggx_visible_normal};

/// A rough dielectric interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoughDielectric {
    /// Relative index of refraction, inside / outside.
    pub eta: f32,
    /// GGX `(αx, αy)`, each at least [`super::rough_conductor::MIN_ALPHA`].
    pub alpha: Vec2,
}

/// The half vector of a pair (turned to `+z`), and `η'` (1 for reflection), or `None` when
/// the pair is degenerate or its microfacet is back-facing to either direction.
#[inline]
fn half_vector(wo: Vec3, wi: Vec3, eta: f32) -> Option<(Vec3, f32, bool)> {
    let (cos_o, cos_i) = (wo.z, wi.z);
    if cos_o == 0.0 || cos_i == 0.0 {
        return None;
    }
    let reflect = cos_o * cos_i > 0.0;
    let etap = if reflect {
        1.0
    } else if cos_o > 0.0 {
        eta
    } else {
        1.0 / eta
    };
    let mut wm = (wi * etap + wo).normalize_or_zero();
    if wm == Vec3::ZERO {
        return None;
    }
    if wm.z < 0.0 {
        wm = -wm;
    }
    if wm.dot(wi) * cos_i < 0.0 || wm.dot(wo) * cos_o < 0.0 {
        return None;
    }
    Some((wm, etap, reflect))
}

impl RoughDielectric {
    /// The BSDF for local directions (see the module doc).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        let Some((wm, etap, is_reflection)) = half_vector(wo, wi, self.eta) else {
            return Vec3::ZERO;
        };
        let f = fresnel_dielectric(wo.dot(wm), self.eta);
        let d = ggx_d(wm, self.alpha);
        let g = ggx_g2(wo, wi, self.alpha);
        if is_reflection {
            return Vec3::splat(d * g * f / (4.0 * (wo.z * wi.z).abs()));
        }
        let denom = wi.dot(wm) + wo.dot(wm) / etap;
        let ft = d * (1.0 - f) * g * (wi.dot(wm) * wo.dot(wm)).abs()
            / ((wi.z * wo.z).abs() * denom * denom)
            / (etap * etap);
        Vec3::splat(ft)
    }

    /// Density of [`Self::sample`] per steradian of `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let Some((wm, etap, is_reflection)) = half_vector(wo, wi, self.eta) else {
            return 0.0;
        };
        let r = fresnel_dielectric(wo.dot(wm), self.eta);
        let pdf_wm = ggx_visible_normal_pdf(wo, wm, self.alpha);
        if is_reflection {
            pdf_wm / (4.0 * wo.dot(wm).abs()) * r
        } else {
            let denom = wi.dot(wm) + wo.dot(wm) / etap;
            pdf_wm * wi.dot(wm).abs() / (denom * denom) * (1.0 - r)
        }
    }

    /// Visible-normal sample, then reflection or refraction chosen by `u_lobe` with probability
    /// `F(wo·wm)`.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let wm = sample_ggx_visible_normal(wo, self.alpha, u);
        let r = fresnel_dielectric(wo.dot(wm), self.eta);
        let pdf_wm = ggx_visible_normal_pdf(wo, wm, self.alpha);
        let d = ggx_d(wm, self.alpha);
        if u_lobe < r {
            let wi = reflect(wo, wm);
            if wo.z * wi.z <= 0.0 {
                return None;
            }
            let pdf = pdf_wm / (4.0 * wo.dot(wm).abs()) * r;
            let f = d * ggx_g2(wo, wi, self.alpha) * r / (4.0 * (wo.z * wi.z).abs());
            return finite(BsdfSample { wi, f: Vec3::splat(f), pdf, is_specular: false, eta: 1.0 });
        }
        let (wi, etap) = refract(wo, wm, self.eta)?;
        if wo.z * wi.z >= 0.0 {
            return None;
        }
        let denom = wi.dot(wm) + wo.dot(wm) / etap;
        let pdf = pdf_wm * wi.dot(wm).abs() / (denom * denom) * (1.0 - r);
        let ft = d * (1.0 - r) * ggx_g2(wo, wi, self.alpha) * (wi.dot(wm) * wo.dot(wm)).abs()
            / ((wi.z * wo.z).abs() * denom * denom)
            / (etap * etap);
        finite(BsdfSample { wi, f: Vec3::splat(ft), pdf, is_specular: false, eta: etap })
    }
}

#[inline]
fn finite(s: BsdfSample) -> Option<BsdfSample> {
    (s.pdf > 0.0 && s.pdf.is_finite() && s.f.is_finite()).then_some(s)
}
