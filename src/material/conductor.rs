//! The smooth conductor: a perfect mirror weighted by the conductor's Fresnel reflectance
//! (pbrt-v4 §9.4, "Conductor BRDF", the `alpha = 0` case; Fresnel in [`super::fresnel`]).
//!
//! The BRDF is a Dirac delta `F(θo) δ(wi − mirror(wo)) / |cos θi|`, so `eval` and `pdf` are 0
//! and only `sample` produces it, with `is_specular` set and `pdf = 1` standing for the
//! discrete probability of the one direction. Two-sided: it reflects on whichever side `wo` is.

use glam::{Vec2, Vec3};

use super::fresnel::ConductorFresnel;
use super::BsdfSample;

/// A perfectly smooth metal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conductor {
    pub fresnel: ConductorFresnel,
}

impl Conductor {
    /// 0: a delta distribution has no density.
    #[inline]
    pub fn eval(&self, _wo: Vec3, _wi: Vec3) -> Vec3 {
        Vec3::ZERO
    }

    /// 0: a delta distribution has no density.
    #[inline]
    pub fn pdf(&self, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }

    /// The mirror direction, with weight `f·|cos θi|/pdf = F(θo)`.
    #[inline]
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let wi = Vec3::new(-wo.x, -wo.y, wo.z);
        let f = self.fresnel.eval(wo.z.abs()) / wi.z.abs();
        Some(BsdfSample { wi, f, pdf: 1.0, is_specular: true, eta: 1.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirror_direction_and_weight() {
        let c = Conductor { fresnel: ConductorFresnel::Schlick { r0: Vec3::new(0.9, 0.5, 0.1) } };
        let wo = Vec3::new(0.3, -0.4, 0.866).normalize();
        let s = c.sample(wo, 0.5, Vec2::splat(0.5)).unwrap();
        assert!(s.is_specular && s.pdf == 1.0);
        assert!((s.wi - Vec3::new(-wo.x, -wo.y, wo.z)).length() < 1e-6);
        let weight = s.f * s.wi.z.abs() / s.pdf;
        assert!((weight - c.fresnel.eval(wo.z)).abs().max_element() < 1e-6);
        assert_eq!(c.eval(wo, s.wi), Vec3::ZERO);
        assert_eq!(c.pdf(wo, s.wi), 0.0);
        // Below the surface it mirrors too.
        let s = c.sample(-wo, 0.5, Vec2::splat(0.5)).unwrap();
        assert!(s.wi.z < 0.0);
    }
}
