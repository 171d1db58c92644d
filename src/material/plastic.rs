//! Plastic: a Lambertian base under a smooth dielectric coat, the layered approximation of
//! Mitsuba's `plastic` plugin (Jakob, Mitsuba 0.6 documentation §8.2 "Smooth plastic"; the
//! internal-reflection factor is Weidlich & Wilkie 2007, "Arbitrarily Layered Micro-Facet
//! Surfaces", and pbrt-v3's `FresnelBlend` idea with exact Fresnel).
//!
//! Two lobes:
//! - the coat's **specular reflection**, a delta lobe of weight `F(θo)` (exact dielectric Fresnel,
//!   index `eta` inside / outside);
//! - the **diffuse** body: light enters (`1 − F(θo)`), is scattered by the base of albedo `ρ`,
//!   bounces between base and coat (the coat reflects diffuse light back down with the internal
//!   hemispherical reflectance `F_dr,int`, a geometric series `1/(1 − ρ F_dr,int)`), and leaves
//!   (`1 − F(θi)`, radiance compressed by `1/η²`):
//!   `f_d(wo, wi) = (1 − F(θo)) (1 − F(θi)) ρ / (π η² (1 − ρ F_dr,int))`.
//!
//! What it conserves: with `F_dr,int = 1 − (1 − F_dr,ext)/η²` (the exact relation between the
//! two hemispherical averages, used here so that the identity holds to rounding),
//! `∫ f_d cos θi dωi = (1 − F(θo)) ρ (1 − F_dr,int) / (1 − ρ F_dr,int)`, so the directional albedo
//! `F(θo) + (1 − F(θo)) ρ (1 − F_dr,int)/(1 − ρ F_dr,int)` is ≤ 1 for `ρ ≤ 1` and exactly 1 for a
//! white base: energy is conserved, not just bounded (tested by the white furnace). The model
//! is reciprocal (symmetric in `θo`, `θi`). It assumes the diffuse light under the coat is
//! isotropic (the standard approximation); the base's colour saturates through the series.
//!
//! Sampling picks the specular lobe with probability `F(θo) / (F(θo) + (1 − F(θo)) ρ̄)` (`ρ̄`
//! the mean albedo), else a cosine-weighted direction; `eval` and `pdf` cover the diffuse lobe
//! only (the delta lobe has no density), with the lobe probability folded into `pdf`.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance};
use super::BsdfSample;
use crate::sampling::warp::square_to_cosine_hemisphere;

/// A diffuse base under a smooth dielectric coat.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plastic {
    /// The base's albedo `ρ`.
    pub albedo: Vec3,
    /// The coat's relative index (inside / outside).
    pub eta: f32,
    /// Hemispherical reflectance of the coat seen from below, `1 − (1 − F_dr,ext)/η²`.
    pub fdr_int: f32,
}

impl Plastic {
    /// A plastic of base `albedo` and coat index `eta` (computes `F_dr,int`, a 1D quadrature:
    /// call at load time, not per sample).
    pub fn new(albedo: Vec3, eta: f32) -> Self {
        let fdr_ext = fresnel_diffuse_reflectance(eta);
        Plastic { albedo, eta, fdr_int: 1.0 - (1.0 - fdr_ext) / (eta * eta) }
    }

    /// Probability of sampling the specular lobe from `wo`.
    #[inline]
    fn specular_probability(&self, f_o: f32) -> f32 {
        let diffuse = (1.0 - f_o) * self.albedo.element_sum() / 3.0;
        if f_o + diffuse <= 0.0 {
            1.0
        } else {
            f_o / (f_o + diffuse)
        }
    }

    #[inline]
    fn diffuse(&self, cos_o: f32, cos_i: f32) -> Vec3 {
        let f_o = fresnel_dielectric(cos_o, self.eta);
        let f_i = fresnel_dielectric(cos_i, self.eta);
        let series = Vec3::ONE / (Vec3::ONE - self.albedo * self.fdr_int);
        self.albedo * series * ((1.0 - f_o) * (1.0 - f_i) * FRAC_1_PI / (self.eta * self.eta))
    }

    /// The diffuse lobe (the specular one is a delta).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z * wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        self.diffuse(wo.z.abs(), wi.z.abs())
    }

    /// Density of the diffuse lobe's samples (times its selection probability).
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z * wi.z <= 0.0 {
            return 0.0;
        }
        let p_spec = self.specular_probability(fresnel_dielectric(wo.z.abs(), self.eta));
        (1.0 - p_spec) * wi.z.abs() * FRAC_1_PI
    }

    /// The coat's mirror reflection or a cosine-weighted diffuse direction, chosen by `u_lobe`.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let cos_o = wo.z.abs();
        let f_o = fresnel_dielectric(cos_o, self.eta);
        let p_spec = self.specular_probability(f_o);
        if u_lobe < p_spec {
            let wi = Vec3::new(-wo.x, -wo.y, wo.z);
            return Some(BsdfSample {
                wi,
                f: Vec3::splat(f_o / cos_o),
                pdf: p_spec,
                is_specular: true,
                eta: 1.0,
            });
        }
        let mut wi = square_to_cosine_hemisphere(u);
        if wo.z < 0.0 {
            wi.z = -wi.z;
        }
        let pdf = (1.0 - p_spec) * wi.z.abs() * FRAC_1_PI;
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample { wi, f: self.diffuse(cos_o, wi.z.abs()), pdf, is_specular: false, eta: 1.0 })
    }
}
