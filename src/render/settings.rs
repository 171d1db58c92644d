//! How to render a world: film size and samples, the pixel filter, and the integrator with its
//! strategy (pbrt-v4's film, sampler and integrator parameters, kept apart from the
//! `BasicScene` geometry). The loader reads them from the scene file's `[film]` and `[render]`
//! sections; the command line may override them. [`RenderSettings::integrator`] is the one
//! place an [`Integrator`] is built.

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

use crate::accel::Backend;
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
    /// The first path segment Russian roulette may end (2..=[`crate::integrator::MAX_DEPTH_LIMIT`];
    /// [`crate::integrator::DEFAULT_RR_DEPTH`] unless the scene or the command line says).
    pub rr_depth: u32,
    pub light_sampling: LightSampling,
    /// Per-sample radiance clamp (off: `None`).
    pub clamp: Option<f32>,
    /// Ambient occlusion's reach.
    pub ao_distance: f32,
    /// How paths are traced: one at a time or in packets (`render.path`, `--render-path`).
    pub render_path: RenderPath,
}

/// How the path and direct integrators trace their paths (`render.path`, `--render-path`).
/// Both give the same samples: on static geometry the same image bit for bit, on moving
/// geometry the same up to Embree's rounding of the time-step interpolation (ARCHITECTURE.md,
/// "The packet render path").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RenderPath {
    /// `packet` with Embree, `scalar` with the obvhs backend (whose batches are a loop over
    /// its single-ray traversal, so packets only add bookkeeping there).
    #[default]
    Auto,
    /// One path at a time, each ray traced as it is made (the reference implementation).
    Scalar,
    /// A pool of paths per tile, one per lane of the backend's batch width; their rays and
    /// shadow rays are traced in batches (Embree: `rtcIntersect4/8/16`, `rtcOccluded4/8/16`).
    Packet,
}

impl RenderPath {
    /// Every render path.
    pub const ALL: [RenderPath; 3] = [RenderPath::Auto, RenderPath::Scalar, RenderPath::Packet];

    /// Whether paths are traced in packets on `backend`.
    pub fn packets(self, backend: Backend) -> bool {
        match self {
            RenderPath::Auto => backend == Backend::Embree,
            RenderPath::Scalar => false,
            RenderPath::Packet => true,
        }
    }
}

impl fmt::Display for RenderPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(match self {
            RenderPath::Auto => "auto",
            RenderPath::Scalar => "scalar",
            RenderPath::Packet => "packet",
        })
    }
}

/// A render path name that is not one of [`RenderPath::ALL`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("unknown render path '{0}' (known: auto, scalar, packet)")]
pub struct UnknownRenderPath(pub String);

impl FromStr for RenderPath {
    type Err = UnknownRenderPath;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        RenderPath::ALL.into_iter().find(|p| p.to_string() == s).ok_or_else(|| UnknownRenderPath(s.into()))
    }
}

impl RenderSettings {
    /// The integrator these settings ask for: `path` with the depth, strategy and clamp,
    /// `direct` as a two-segment path tracer with the same strategy and clamp, `ao` with its
    /// reach. Russian roulette may end segment `rr_depth` and later ones.
    pub fn integrator(&self) -> Integrator {
        let path = |max_depth| {
            Integrator::Path(PathTracer {
                max_depth,
                rr_depth: self.rr_depth,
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
