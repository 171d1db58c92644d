//! Integrators compute the radiance arriving along one camera ray (pbrt-v4 ch. 13); the
//! renderer owns tiles, threads and the film.

pub mod path;

use glam::Vec3;

pub use path::PathTracer;

use crate::accel::{Accel, Ray};
use crate::sampling::SamplerKind;
use crate::scene::Scene;

/// What one camera sample measured: the radiance, and the first hit's albedo, shading normal
/// (world space, facing the camera) and distance, for AOVs (all zero when the ray escapes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathSample {
    pub radiance: Vec3,
    pub albedo: Vec3,
    pub normal: Vec3,
    pub depth: f32,
}

/// The closed set of integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    Path(PathTracer),
}

impl Integrator {
    /// Radiance along `ray` (and the first hit's AOVs), taking random numbers from `sampler`.
    #[inline]
    pub fn li<A: Accel + ?Sized>(
        &self,
        ray: Ray,
        scene: &Scene,
        accel: &A,
        sampler: &mut SamplerKind,
    ) -> PathSample {
        match self {
            Integrator::Path(p) => p.li(ray, scene, accel, sampler),
        }
    }
}
