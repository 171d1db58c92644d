//! The glTF 2.0 metallic-roughness BRDF (scene type `pbr`), as the glTF 2.0 specification's
//! Appendix B, "BRDF Implementation", defines it:
//!
//! ```text
//! material        = mix(dielectric_brdf, metal_brdf, metallic)
//! metal_brdf      = conductor_fresnel(f0 = base_color, bsdf = specular_brdf(α = roughness²))
//! dielectric_brdf = fresnel_mix(ior = 1.5, base = diffuse_brdf(base_color),
//!                               layer = specular_brdf(α = roughness²))
//! ```
//!
//! with `specular_brdf = D(h) G2(wo, wi) / (4 |cos θo| |cos θi|)` (GGX / Trowbridge–Reitz `D`
//! and Smith's height-correlated `G2`, the spec's `V_GGX · D_GGX`, shared with
//! [`super::RoughConductor`]), `diffuse_brdf = base_color / π`, `h = normalize(wo + wi)` and
//! Schlick's Fresnel at `|wo·h|`: `conductor_fresnel` uses `F0 = base_color`, `fresnel_mix`
//! uses `F0 = ((1 − ior)/(1 + ior))² = 0.04` and blends `mix(base, layer, F)`. So
//!
//! `f = (1 − m) [(1 − F_d) c/π + F_d s] + m F_c s`, with `F_d = 0.04 + 0.96 (1 − |wo·h|)⁵`,
//! `F_c = c + (1 − c)(1 − |wo·h|)⁵`, `s` the specular BRDF, `c` the base colour, `m` metallic.
//!
//! It is reciprocal (`wo·h = wi·h`). It does not conserve energy, as defined: the diffuse lobe
//! is weighted by `1 − F(wo·h)` with each pair's half vector, not by what the specular lobe
//! leaves, so a white dielectric's directional albedo exceeds 1 towards grazing `wo` (1.22 at
//! roughness 0.3, θo 80°, by quadrature of the spec's formulas), while single-scattering GGX
//! loses energy at high roughness (a white metal of roughness 1: 0.31 at normal incidence);
//! measured in `docs/materials.md`. This is the glTF model as written, kept so that a glTF
//! asset renders as its authors' tools show it.
//!
//! Sampling is a mixture of two lobes: a visible normal (Heitz 2018) reflected about, with
//! probability `p_s = w_s / (w_s + w_d)`, else a cosine-weighted direction, the weights taken
//! from the Fresnel terms at `cos θo` (the half vector is not known before sampling):
//! `w_s = (1 − m) F_d(cos θo) + m F̄_c(cos θo)`, `w_d = (1 − m)(1 − F_d(cos θo)) c̄` (`¯` the mean
//! over RGB). Both lobes cover the whole hemisphere, so the mixture density
//! `pdf = p_s pdf_spec + (1 − p_s) cos θi/π` is what `sample` returns and `pdf` evaluates (the
//! one-sample MIS of the two strategies). Two-sided: directions below the surface are mirrored
//! above it.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::fresnel::{flip_z, reflect};
use super::rough_conductor::{ggx_g2, roughness_to_alpha, MIN_ALPHA};
use super::BsdfSample;
use crate::sampling::microfacet::{ggx_d, ggx_visible_normal_pdf, sample_ggx_visible_normal};
use crate::sampling::warp::square_to_cosine_hemisphere;

/// The dielectric's normal-incidence reflectance, `((1 − 1.5)/(1 + 1.5))²`.
pub const DIELECTRIC_F0: f32 = 0.04;

/// The glTF 2.0 metallic-roughness BRDF (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetallicRoughness {
    /// The base colour `c`, each component in [0, 1].
    pub base_color: Vec3,
    /// `m ∈ [0, 1]`: 0 a dielectric, 1 a metal.
    pub metallic: f32,
    /// GGX `(αx, αy)`, each at least [`MIN_ALPHA`] (`α = roughness²`).
    pub alpha: Vec2,
}

/// Schlick's weight `(1 − c)⁵`.
#[inline]
fn schlick_weight(cos: f32) -> f32 {
    (1.0 - cos.clamp(0.0, 1.0)).powi(5)
}

impl MetallicRoughness {
    /// glTF's parameters: `base_color`, `metallic` and perceptual `roughness` (`α = roughness²`,
    /// at least [`MIN_ALPHA`]: roughness 0 is a very sharp lobe, not a delta).
    pub fn new(base_color: Vec3, metallic: f32, roughness: f32) -> Self {
        let alpha = roughness_to_alpha(roughness).max(MIN_ALPHA);
        MetallicRoughness { base_color, metallic, alpha: Vec2::splat(alpha) }
    }

    /// `wo`, `wi` turned to the upper hemisphere, or `None` if they are on different sides.
    #[inline]
    fn upper(wo: Vec3, wi: Vec3) -> Option<(Vec3, Vec3)> {
        if wo.z * wi.z <= 0.0 {
            return None;
        }
        Some(if wo.z < 0.0 { (flip_z(wo), flip_z(wi)) } else { (wo, wi) })
    }

    /// The BRDF for upper-hemisphere `wo`, `wi`.
    #[inline]
    fn f_upper(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        self.f_upper_f0(wo, wi, DIELECTRIC_F0)
    }

    /// [`Self::f_upper`] with dielectric normal-incidence reflectance `f0` (0.04 in glTF's core
    /// model; `((ior − 1)/(ior + 1))²` with `KHR_materials_ior`).
    #[inline]
    fn f_upper_f0(&self, wo: Vec3, wi: Vec3, f0: f32) -> Vec3 {
        let h = (wo + wi).normalize_or_zero();
        if h == Vec3::ZERO {
            return Vec3::ZERO;
        }
        let w = schlick_weight(wo.dot(h).abs());
        let specular = ggx_d(h, self.alpha) * ggx_g2(wo, wi, self.alpha) / (4.0 * wo.z * wi.z);
        let f_d = f0 + (1.0 - f0) * w;
        let f_c = self.base_color + (Vec3::ONE - self.base_color) * w;
        let dielectric = self.base_color * ((1.0 - f_d) * FRAC_1_PI) + Vec3::splat(f_d * specular);
        dielectric * (1.0 - self.metallic) + f_c * (specular * self.metallic)
    }

    /// Probability of sampling the specular lobe from upper-hemisphere `wo`.
    #[inline]
    fn specular_probability(&self, cos_o: f32) -> f32 {
        self.specular_probability_f0(cos_o, DIELECTRIC_F0)
    }

    /// [`Self::specular_probability`] with dielectric reflectance `f0`.
    #[inline]
    fn specular_probability_f0(&self, cos_o: f32, f0: f32) -> f32 {
        let w = schlick_weight(cos_o);
        let f_d = f0 + (1.0 - f0) * w;
        let f_c = self.base_color.element_sum() / 3.0 * (1.0 - w) + w;
        let specular = (1.0 - self.metallic) * f_d + self.metallic * f_c;
        let diffuse = (1.0 - self.metallic) * (1.0 - f_d) * self.base_color.element_sum() / 3.0;
        if specular + diffuse <= 0.0 {
            1.0
        } else {
            specular / (specular + diffuse)
        }
    }

    /// The mixture density for upper-hemisphere `wo`, `wi`.
    #[inline]
    fn pdf_upper(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.pdf_upper_f0(wo, wi, DIELECTRIC_F0)
    }

    /// [`Self::pdf_upper`] with dielectric reflectance `f0`.
    #[inline]
    fn pdf_upper_f0(&self, wo: Vec3, wi: Vec3, f0: f32) -> f32 {
        let p_s = self.specular_probability_f0(wo.z, f0);
        let h = (wo + wi).normalize_or_zero();
        let dot = wo.dot(h);
        let specular = if h == Vec3::ZERO || dot <= 0.0 {
            0.0
        } else {
            ggx_visible_normal_pdf(wo, h, self.alpha) / (4.0 * dot)
        };
        p_s * specular + (1.0 - p_s) * wi.z * FRAC_1_PI
    }

    /// The BRDF for local directions (see the module doc).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match Self::upper(wo, wi) {
            Some((wo, wi)) => self.f_upper(wo, wi),
            None => Vec3::ZERO,
        }
    }

    /// Density of [`Self::sample`] per steradian of `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match Self::upper(wo, wi) {
            Some((wo, wi)) => self.pdf_upper(wo, wi),
            None => 0.0,
        }
    }

    /// [`Self::eval`] with the dielectric's normal-incidence reflectance `f0` in place of
    /// [`DIELECTRIC_F0`] (`KHR_materials_ior`).
    #[inline]
    pub fn eval_f0(&self, wo: Vec3, wi: Vec3, f0: f32) -> Vec3 {
        match Self::upper(wo, wi) {
            Some((wo, wi)) => self.f_upper_f0(wo, wi, f0),
            None => Vec3::ZERO,
        }
    }

    /// [`Self::pdf`] with dielectric reflectance `f0`.
    #[inline]
    pub fn pdf_f0(&self, wo: Vec3, wi: Vec3, f0: f32) -> f32 {
        match Self::upper(wo, wi) {
            Some((wo, wi)) => self.pdf_upper_f0(wo, wi, f0),
            None => 0.0,
        }
    }

    /// [`Self::sample`]'s direction with dielectric reflectance `f0`, without its value and
    /// density (a mixture evaluates those over all its lobes); `None` if it fails.
    #[inline]
    pub fn sample_direction_f0(&self, wo: Vec3, u_lobe: f32, u: Vec2, f0: f32) -> Option<Vec3> {
        if wo.z == 0.0 {
            return None;
        }
        let below = wo.z < 0.0;
        let wo_up = if below { flip_z(wo) } else { wo };
        let wi_up = if u_lobe < self.specular_probability_f0(wo_up.z, f0) {
            reflect(wo_up, sample_ggx_visible_normal(wo_up, self.alpha, u))
        } else {
            square_to_cosine_hemisphere(u)
        };
        if wi_up.z <= 0.0 {
            return None;
        }
        Some(if below { flip_z(wi_up) } else { wi_up })
    }

    /// The specular lobe (a reflected visible normal drawn with `u`) or the diffuse one (a
    /// cosine-weighted direction), chosen by `u_lobe`.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let below = wo.z < 0.0;
        let wo_up = if below { flip_z(wo) } else { wo };
        let wi_up = if u_lobe < self.specular_probability(wo_up.z) {
            reflect(wo_up, sample_ggx_visible_normal(wo_up, self.alpha, u))
        } else {
            square_to_cosine_hemisphere(u)
        };
        if wi_up.z <= 0.0 {
            return None;
        }
        let pdf = self.pdf_upper(wo_up, wi_up);
        let f = self.f_upper(wo_up, wi_up);
        if !(pdf.is_finite() && pdf > 0.0 && f.is_finite()) {
            return None;
        }
        let wi = if below { flip_z(wi_up) } else { wi_up };
        Some(BsdfSample { wi, f, pdf, is_specular: false, eta: 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_the_lobes() {
        let (wo, wi) = (Vec3::new(0.3, 0.1, 0.9).normalize(), Vec3::new(-0.5, 0.2, 0.6).normalize());
        let alpha = Vec2::splat(0.25);
        let c = Vec3::new(0.9, 0.5, 0.2);
        // Metallic 1 is the Schlick rough conductor of colour c.
        let metal = MetallicRoughness { base_color: c, metallic: 1.0, alpha };
        let conductor = super::super::RoughConductor {
            fresnel: super::super::ConductorFresnel::Schlick { r0: c },
            alpha,
        };
        assert!((metal.eval(wo, wi) - conductor.eval(wo, wi)).abs().max_element() < 1e-6);
        // Black dielectric: only the 0.04-Fresnel specular lobe.
        let black = MetallicRoughness { base_color: Vec3::ZERO, metallic: 0.0, alpha };
        let white_metal = super::super::RoughConductor {
            fresnel: super::super::ConductorFresnel::Schlick { r0: Vec3::splat(DIELECTRIC_F0) },
            alpha,
        };
        assert!((black.eval(wo, wi) - white_metal.eval(wo, wi)).abs().max_element() < 1e-6);
        // Black metal at normal incidence to h: nothing to sample diffusely, p_s = 1.
        let none = MetallicRoughness { base_color: Vec3::ZERO, metallic: 1.0, alpha };
        assert_eq!(none.specular_probability(1.0), 1.0);
    }
}
