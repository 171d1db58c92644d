//! Integrators compute the radiance arriving along one camera ray (pbrt-v4 ch. 13); the
//! renderer owns tiles, threads and the film. Next-event estimation and MIS live once, in
//! [`nee`], shared by the direct and path integrators.

pub mod ao;
pub mod nee;
pub mod path;

use glam::Vec3;

pub use ao::AmbientOcclusion;
pub use path::PathTracer;

use crate::accel::{Accel, Ray};
use crate::sampling::SamplerKind;
use crate::scene::Scene;

/// The most path segments a render may ask for (scene `render.max_depth` and `--max-depth`):
/// far beyond what converged images need (Russian roulette ends paths long before), and a
/// bound on the work one sample can take.
pub const MAX_DEPTH_LIMIT: u32 = 1024;

/// What one camera sample measured: the radiance, and the first hit's albedo, shading normal
/// (world space, facing the camera) and distance, for AOVs (all zero when the ray escapes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathSample {
    pub radiance: Vec3,
    pub albedo: Vec3,
    pub normal: Vec3,
    pub depth: f32,
}

/// The integrator families, as named in scene files and on the command line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum IntegratorType {
    /// Global illumination: paths of up to `max_depth` segments.
    #[default]
    Path,
    /// Direct lighting only (soft shadows): a path tracer with two segments.
    Direct,
    /// Ambient occlusion.
    Ao,
}

impl IntegratorType {
    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorType::Path => "path",
            IntegratorType::Direct => "direct",
            IntegratorType::Ao => "ao",
        }
    }

    /// Parses a scene-file name.
    pub fn from_name(name: &str) -> Option<Self> {
        [IntegratorType::Path, IntegratorType::Direct, IntegratorType::Ao]
            .into_iter()
            .find(|t| t.name() == name)
    }
}

/// The closed set of integrators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    Path(PathTracer),
    Ao(AmbientOcclusion),
}

impl Integrator {
    /// The integrator a scene's settings ask for.
    pub fn for_scene(scene: &Scene) -> Integrator {
        let path = |max_depth| {
            Integrator::Path(PathTracer {
                light_sampling: scene.light_sampling,
                clamp: scene.clamp,
                ..PathTracer::new(max_depth)
            })
        };
        match scene.integrator {
            IntegratorType::Path => path(scene.max_depth),
            IntegratorType::Direct => path(2),
            IntegratorType::Ao => Integrator::Ao(AmbientOcclusion { max_distance: scene.ao_distance }),
        }
    }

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
            Integrator::Ao(a) => a.li(ray, scene, accel, sampler),
        }
    }
}
