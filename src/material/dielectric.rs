//! The smooth dielectric (glass): exact Fresnel reflection and refraction at a perfectly flat
//! interface (pbrt-v4 §9.5, "Dielectric BSDF", the smooth case).
//!
//! The front side (`+z` of the frame the integrator builds from the geometric normal's side) is
//! the outside; `eta` is the relative index inside / outside (1.5 for glass in air). The BSDF is
//! a pair of Dirac deltas: reflection with weight `F(θo)` and refraction with weight `1 − F`.
//! The lobe is chosen stochastically with the 1D lobe sample `u_lobe`, with probability `F` for
//! reflection, so every sample's weight `f·|cos θi|/pdf` is 1 (reflection) or `1/η'²`
//! (refraction). Total internal reflection makes `F = 1`.
//!
//! Radiance transport: refraction compresses solid angle, so radiance is scaled by `1/η'²`
//! where `η' = η_t/η_i` is the relative index across the interface in the direction the light
//! travels' reverse, i.e. `f_t = (1 − F) / (η'² |cos θi|)` with `η' = eta` when `wo` is outside
//! and `1/eta` when inside (pbrt-v4 eq. 9.30, `TransportMode::Radiance`). This makes the BSDF
//! non-symmetric across the interface, as it must be for radiance; energy (`R + T` without the
//! scaling) sums to 1 exactly.
//!
//! `eval` and `pdf` are 0: a delta distribution has no density.

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, refract};
use super::BsdfSample;

/// A smooth dielectric interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dielectric {
    /// Relative index of refraction, inside / outside.
    pub eta: f32,
}

impl Dielectric {
    /// 0 (delta distribution).
    #[inline]
    pub fn eval(&self, _wo: Vec3, _wi: Vec3) -> Vec3 {
        Vec3::ZERO
    }

    /// 0 (delta distribution).
    #[inline]
    pub fn pdf(&self, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }

    /// Reflection with probability `F(θo)`, refraction otherwise, chosen with `u_lobe`.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, _u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let r = fresnel_dielectric(wo.z, self.eta);
        if u_lobe < r {
            // Specular reflection (always, on total internal reflection).
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample {
                wi,
                f: Vec3::splat(r / wi.z.abs()),
                pdf: r,
                is_specular: true,
                eta: 1.0,
            });
        }
        // Specular transmission, radiance scaled by 1/η'².
        let (wi, etap) = refract(wo, Vec3::Z, self.eta)?;
        if wi.z == 0.0 {
            return None;
        }
        let t = 1.0 - r;
        let f = t / (wi.z.abs() * etap * etap);
        Some(BsdfSample { wi, f: Vec3::splat(f), pdf: t, is_specular: true, eta: etap })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lobes_and_weights() {
        let g = Dielectric { eta: 1.5 };
        let wo = Vec3::new(0.5, 0.0, 0.866_025_4);
        let r = fresnel_dielectric(wo.z, 1.5);
        // Reflection below u = F, refraction above.
        let s = g.sample(wo, r * 0.5, Vec2::ZERO).unwrap();
        assert!(s.wi.z > 0.0 && (s.f.x * s.wi.z / s.pdf - 1.0).abs() < 1e-5);
        let s = g.sample(wo, 0.99, Vec2::ZERO).unwrap();
        assert!(s.wi.z < 0.0);
        assert!((s.f.x * s.wi.z.abs() / s.pdf - 1.0 / 2.25).abs() < 1e-5, "1/η² scaling");
        // Leaving the glass the scaling is η².
        let s = g.sample(Vec3::new(0.3, 0.0, -0.953_939_2), 0.99, Vec2::ZERO).unwrap();
        assert!(s.wi.z > 0.0 && (s.f.x * s.wi.z / s.pdf - 2.25).abs() < 1e-4);
        // Total internal reflection: reflect whatever u_lobe says.
        let tir = Vec3::new(0.8, 0.0, -0.6);
        let s = g.sample(tir, 0.999, Vec2::ZERO).unwrap();
        assert!(s.wi.z < 0.0 && s.pdf == 1.0);
    }

    #[test]
    fn eta_is_the_relative_index_crossed() {
        let g = Dielectric { eta: 1.5 };
        let (outside, inside) = (Vec3::new(0.5, 0.0, 0.866_025_4), Vec3::new(0.3, 0.0, -0.953_939_2));
        assert_eq!(g.sample(outside, 0.0, Vec2::ZERO).unwrap().eta, 1.0, "reflection");
        assert_eq!(g.sample(outside, 0.99, Vec2::ZERO).unwrap().eta, 1.5, "entering");
        assert_eq!(g.sample(inside, 0.99, Vec2::ZERO).unwrap().eta, 1.0 / 1.5, "leaving");
        assert_eq!(g.sample(Vec3::new(0.8, 0.0, -0.6), 0.999, Vec2::ZERO).unwrap().eta, 1.0, "TIR");
    }
}
