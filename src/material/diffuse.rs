//! The Lambertian BRDF `albedo / π`, sampled with a cosine-weighted hemisphere (pbrt-v4 §9.2).

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use super::BsdfSample;
use crate::sampling::warp::square_to_cosine_hemisphere;

/// A Lambertian reflector. Directions are local (+z is the shading normal); the BRDF is
/// two-sided: it reflects on whichever side `wo` is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Diffuse {
    pub albedo: Vec3,
}

impl Diffuse {
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z * wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        self.albedo * FRAC_1_PI
    }

    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z * wi.z <= 0.0 {
            return 0.0;
        }
        wi.z.abs() * FRAC_1_PI
    }

    #[inline]
    pub fn sample(&self, wo: Vec3, _u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        let mut wi = square_to_cosine_hemisphere(u);
        if wo.z < 0.0 {
            wi.z = -wi.z;
        }
        let pdf = wi.z.abs() * FRAC_1_PI;
        if pdf <= 0.0 || wo.z == 0.0 {
            return None;
        }
        Some(BsdfSample { wi, f: self.albedo * FRAC_1_PI, pdf, is_specular: false, eta: 1.0 })
    }
}
