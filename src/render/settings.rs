//! How to render a world: film size and samples, the pixel filter, and the integrator with its
//! strategy (pbrt-v4's film, sampler and integrator parameters, kept apart from the
//! `BasicScene` geometry). The loader reads them from the scene file's `[film]` and `[render]`
//! sections; the command line may override them. [`RenderSettings::integrator`] is the one
//! place an [`Integrator`] is built.

use crate::film::Filter;
use crate::integrator::{AmbientOcclusion, Integrator, IntegratorType, PathTracer};
use crate::light::LightSampling;
use crate::sampling::SamplerType;

/// Film size and sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmSettings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u64,
    pub sampler: SamplerType,
}

/// Everything about a render that is not the world.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    pub film: FilmSettings,
    /// The pixel filter (importance-sampled; `docs/camera.md`).
    pub filter: Filter,
    pub integrator: IntegratorType,
    /// Maximum path segments, the camera ray being the first
    /// (1..=[`crate::integrator::MAX_DEPTH_LIMIT`]).
    pub max_depth: u32,
    pub light_sampling: LightSampling,
    /// Per-sample radiance clamp (off: `None`).
    pub clamp: Option<f32>,
    /// Ambient occlusion's reach.
    pub ao_distance: f32,
}

impl RenderSettings {
    /// The integrator these settings ask for: `path` with the depth, strategy and clamp,
    /// `direct` as a two-segment path tracer with the same strategy and clamp, `ao` with its
    /// reach. Russian roulette starts at segment 4.
    pub fn integrator(&self) -> Integrator {
        let path = |max_depth| {
            Integrator::Path(PathTracer {
                max_depth,
                rr_depth: 4,
                light_sampling: self.light_sampling,
                clamp: self.clamp,
            })
        };
        match self.integrator {
            IntegratorType::Path => path(self.max_depth),
            IntegratorType::Direct => path(2),
            IntegratorType::Ao => Integrator::Ao(AmbientOcclusion { max_distance: self.ao_distance }),
        }
    }
}
