//! Integrators compute the radiance arriving along one camera ray (pbrt-v4 ch. 13); the
//! renderer owns tiles, threads and the film.

pub mod path;

use glam::Vec3;

pub use path::PathTracer;

use crate::accel::{Accel, Ray};
use crate::sampling::SamplerKind;
use crate::scene::Scene;

/// The closed set of integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    Path(PathTracer),
}

impl Integrator {
    /// Radiance along `ray`, taking random numbers from `sampler`.
    #[inline]
    pub fn li<A: Accel + ?Sized>(
        &self,
        ray: Ray,
        scene: &Scene,
        accel: &A,
        sampler: &mut SamplerKind,
    ) -> Vec3 {
        match self {
            Integrator::Path(p) => p.li(ray, scene, accel, sampler),
        }
    }
}
