//! glTF 2.0's metallic-roughness material with `KHR_materials_transmission` and
//! `KHR_materials_ior`: the core BRDF ([`super::MetallicRoughness`]) mixed with a rough
//! dielectric ([`super::RoughDielectric`]) whose transmission is tinted by the base colour.
//!
//! The extension (its README, "Transmission BTDF") replaces the dielectric's diffuse base by
//! the specular BTDF in proportion to `transmission`:
//!
//! ```text
//! dielectric_brdf = fresnel_mix(ior, base = mix(diffuse_brdf(c), c · specular_btdf(α), t),
//!                               layer = specular_brdf(α))
//! material        = mix(dielectric_brdf, metal_brdf, m)
//! ```
//!
//! Here that is the mixture `f = (1 − w) f_opaque + w f_glass` with `w = t (1 − m)`:
//! `f_opaque` is the core BRDF of base colour `c`, roughness `r`, metallic `m' = m / (1 − w)`
//! (so that `(1 − w)(1 − m') = (1 − m)(1 − t)` and `(1 − w) m' = m`, the extension's weights)
//! and dielectric reflectance `F0 = ((ior − 1)/(ior + 1))²` (`KHR_materials_ior`; 0.04 at the
//! default 1.5); `f_glass` is Walter's rough dielectric of relative index `ior` and GGX
//! `α = r²`, its reflection the specular layer and its refraction the BTDF. Where the extension
//! writes Schlick's Fresnel at `F0` the glass uses the exact dielectric Fresnel at `ior`.
//!
//! Refraction, not thin walls: the extension's default is an infinitely thin surface, light
//! leaving it unbent, with refraction left to `KHR_materials_volume`. Strata treats every
//! transmissive surface as the boundary of a solid (Cycles' Principled BSDF does the same with
//! an imported glTF): light bends entering and leaving, with the `1/η'²` radiance scaling. The
//! tint `c` multiplies refraction from outside to inside (`wo` outside the surface, `wi`
//! inside, in the frame the integrator builds on the geometric normal's side) and not the way
//! out, so a path through a closed object is tinted by `c` once, as the extension's thin
//! surface tints it once.
//!
//! Sampling picks the glass with probability `w` (using and rescaling `u_lobe`) and the core
//! BRDF otherwise; `f` and `pdf` of the sample are the mixture's, `pdf = (1 − w) pdf_opaque +
//! w pdf_glass`, which is what [`PbrTransmission::pdf`] evaluates (one-sample MIS of the two
//! strategies, as [`super::MetallicRoughness`] does for its own two lobes).

use glam::{Vec2, Vec3};

use super::rough_conductor::{roughness_to_alpha, MIN_ALPHA};
use super::{BsdfSample, MetallicRoughness, RoughDielectric};

/// The glTF metallic-roughness material with transmission and an index of refraction (see the
/// module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PbrTransmission {
    /// The base colour `c`, each component in [0, 1]: the core BRDF's colour and the tint of
    /// transmitted light.
    pub base_color: Vec3,
    /// `m ∈ [0, 1]`.
    pub metallic: f32,
    /// GGX `(αx, αy)`, each at least [`MIN_ALPHA`] (`α = roughness²`).
    pub alpha: Vec2,
    /// `t ∈ [0, 1]`: `KHR_materials_transmission`'s `transmissionFactor` (times its texture).
    pub transmission: f32,
    /// The index of refraction inside / outside, more than 1 (`KHR_materials_ior`, 1.5 by
    /// default).
    pub eta: f32,
}

impl PbrTransmission {
    /// glTF's parameters: perceptual `roughness` (`α = roughness²`, at least [`MIN_ALPHA`]),
    /// `transmission` and `ior`.
    pub fn new(base_color: Vec3, metallic: f32, roughness: f32, transmission: f32, ior: f32) -> Self {
        let alpha = roughness_to_alpha(roughness).max(MIN_ALPHA);
        PbrTransmission { base_color, metallic, alpha: Vec2::splat(alpha), transmission, eta: ior }
    }

    /// The glass lobe's weight `w = t (1 − m)`.
    #[inline]
    fn glass_weight(&self) -> f32 {
        (self.transmission * (1.0 - self.metallic)).clamp(0.0, 1.0)
    }

    /// The core BRDF's lobe, with metallic `m / (1 − w)` (for `w < 1`).
    #[inline]
    fn opaque(&self, w: f32) -> MetallicRoughness {
        let metallic = if w < 1.0 { (self.metallic / (1.0 - w)).min(1.0) } else { 0.0 };
        MetallicRoughness { base_color: self.base_color, metallic, alpha: self.alpha }
    }

    #[inline]
    fn glass(&self) -> RoughDielectric {
        RoughDielectric { eta: self.eta, alpha: self.alpha }
    }

    /// The dielectric's normal-incidence reflectance `((η − 1)/(η + 1))²`.
    #[inline]
    pub fn f0(&self) -> f32 {
        let r = (self.eta - 1.0) / (self.eta + 1.0);
        r * r
    }

    /// The BSDF for local directions (see the module doc).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        let w = self.glass_weight();
        let mut f = Vec3::ZERO;
        if w < 1.0 {
            f += self.opaque(w).eval_f0(wo, wi, self.f0()) * (1.0 - w);
        }
        if w > 0.0 {
            let glass = self.glass().eval(wo, wi) * w;
            f += if wo.z > 0.0 && wi.z < 0.0 { glass * self.base_color } else { glass };
        }
        f
    }

    /// Density of [`Self::sample`] per steradian of `wi`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        let w = self.glass_weight();
        let mut pdf = 0.0;
        if w < 1.0 {
            pdf += self.opaque(w).pdf_f0(wo, wi, self.f0()) * (1.0 - w);
        }
        if w > 0.0 {
            pdf += self.glass().pdf(wo, wi) * w;
        }
        pdf
    }

    /// The glass lobe with probability `w` (then `u_lobe / w` chooses its reflection or
    /// refraction), the core BRDF otherwise (with `(u_lobe − w)/(1 − w)`).
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let w = self.glass_weight();
        let wi = if u_lobe < w {
            self.glass().sample(wo, (u_lobe / w).min(1.0), u)?.wi
        } else {
            let u_lobe = ((u_lobe - w) / (1.0 - w)).clamp(0.0, 1.0);
            self.opaque(w).sample_direction_f0(wo, u_lobe, u, self.f0())?
        };
        let (f, pdf) = (self.eval(wo, wi), self.pdf(wo, wi));
        // Crossing the surface, the glass lobe scaled radiance by 1/η'² (η' as `refract` has it).
        let eta = if wo.z * wi.z >= 0.0 {
            1.0
        } else if wo.z > 0.0 {
            self.eta
        } else {
            1.0 / self.eta
        };
        (pdf > 0.0 && pdf.is_finite() && f.is_finite()).then_some(BsdfSample {
            wi,
            f,
            pdf,
            is_specular: false,
            eta,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_are_the_lobes() {
        let (wo, wi) = (Vec3::new(0.3, 0.1, 0.9).normalize(), Vec3::new(-0.5, 0.2, 0.6).normalize());
        let c = Vec3::new(0.9, 0.5, 0.2);
        // No transmission at the default ior: the core BRDF.
        let opaque = PbrTransmission::new(c, 0.3, 0.5, 0.0, 1.5);
        let core = MetallicRoughness::new(c, 0.3, 0.5);
        assert!((opaque.eval(wo, wi) - core.eval(wo, wi)).abs().max_element() < 1e-6);
        // A metal transmits nothing, whatever t.
        let metal = PbrTransmission::new(c, 1.0, 0.5, 1.0, 1.5);
        let core = MetallicRoughness::new(c, 1.0, 0.5);
        assert!((metal.eval(wo, wi) - core.eval(wo, wi)).abs().max_element() < 1e-6);
        // Full transmission: the rough dielectric, its refraction into the surface tinted.
        let glass = PbrTransmission::new(c, 0.0, 0.5, 1.0, 1.5);
        let rough = RoughDielectric { eta: 1.5, alpha: Vec2::splat(0.25) };
        let below = Vec3::new(0.2, -0.1, -0.9).normalize();
        assert!((glass.eval(wo, wi) - rough.eval(wo, wi)).abs().max_element() < 1e-6);
        assert!((glass.eval(wo, below) - rough.eval(wo, below) * c).abs().max_element() < 1e-6);
        assert!((glass.eval(below, wo) - rough.eval(below, wo)).abs().max_element() < 1e-6);
    }

    /// Every sample of the rough dielectric and of the glTF transmission lobe reports the
    /// relative index it crossed: η' = 1.5 entering, 1/1.5 leaving, 1 for a reflection.
    #[test]
    fn eta_is_the_relative_index_crossed() {
        let rough = RoughDielectric { eta: 1.5, alpha: Vec2::splat(0.25) };
        let glass = PbrTransmission::new(Vec3::ONE, 0.0, 0.5, 1.0, 1.5);
        let (mut crossings, mut reflections) = (0, 0);
        for wo in [Vec3::new(0.3, 0.1, 0.9).normalize(), Vec3::new(0.2, -0.1, -0.9).normalize()] {
            for i in 0..64 {
                for j in 0..16 {
                    let (u_lobe, u) = ((i as f32 + 0.5) / 64.0, Vec2::new((j as f32 + 0.5) / 16.0, 0.37));
                    let samples = [rough.sample(wo, u_lobe, u), glass.sample(wo, u_lobe, u)];
                    for s in samples.into_iter().flatten() {
                        if s.wi.z * wo.z > 0.0 {
                            reflections += 1;
                            assert_eq!(s.eta, 1.0, "reflection from {wo}");
                        } else {
                            crossings += 1;
                            let want = if wo.z > 0.0 { 1.5 } else { 1.0 / 1.5 };
                            assert_eq!(s.eta, want, "crossing from {wo}");
                        }
                    }
                }
            }
        }
        assert!(crossings > 500 && reflections > 50, "{crossings} crossings, {reflections} reflections");
    }
}
