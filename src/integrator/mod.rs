//! Integrators compute the radiance arriving along one camera ray (pbrt-v4 ch. 13); the
//! renderer owns tiles, threads and the film. Next-event estimation and MIS live once, in
//! [`nee`], shared by the direct and path integrators.

pub mod ao;
pub mod nee;
pub mod path;

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

pub use ao::AmbientOcclusion;
pub use path::PathTracer;

use crate::context::RenderContext;
use crate::film::PathSample;
use crate::geometry::Ray;
use crate::sampling::SamplerKind;

/// The most path segments a render may ask for (scene `render.max_depth` and `--max-depth`):
/// far beyond what converged images need (Russian roulette ends paths long before), and a
/// bound on the work one sample can take.
pub const MAX_DEPTH_LIMIT: u32 = 1024;

/// The first segment Russian roulette may end unless the scene says otherwise (`render.rr_depth`,
/// `--rr-depth`): the sixth, after five bounces, which is Mitsuba 3's default (`rr_depth = 5`,
/// counted in vertices). With low-discrepancy samples an early roulette costs more in variance
/// than it saves in time: on the Cornell box (depth 8) and the benchmark's heavy scene, ending
/// paths from the sixth segment on gave a lower time × variance than from the fourth, Strata's
/// earlier start (docs/light-transport.md, "Why 6"; measured, not asserted).
pub const DEFAULT_RR_DEPTH: u32 = 6;

/// The integrator families, as named in scene files and on the command line.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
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
    /// Every integrator type.
    pub const ALL: [IntegratorType; 3] = [IntegratorType::Path, IntegratorType::Direct, IntegratorType::Ao];
}

impl fmt::Display for IntegratorType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(match self {
            IntegratorType::Path => "path",
            IntegratorType::Direct => "direct",
            IntegratorType::Ao => "ao",
        })
    }
}

/// An integrator name that is not one of [`IntegratorType::ALL`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("unknown integrator '{0}' (known: path, direct, ao)")]
pub struct UnknownIntegrator(pub String);

impl FromStr for IntegratorType {
    type Err = UnknownIntegrator;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        IntegratorType::ALL
            .into_iter()
            .find(|t| t.to_string() == s)
            .ok_or_else(|| UnknownIntegrator(s.into()))
    }
}

/// The closed set of integrators (built by [`crate::render::RenderSettings::integrator`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    Path(PathTracer),
    Ao(AmbientOcclusion),
}

impl Integrator {
    /// Radiance along `ray` (and the first hit's AOVs), taking random numbers from `sampler`.
    #[inline]
    pub fn li(&self, ray: Ray, ctx: &RenderContext, sampler: &mut SamplerKind) -> PathSample {
        match self {
            Integrator::Path(p) => p.li(ray, ctx, sampler),
            Integrator::Ao(a) => a.li(ray, ctx, sampler),
        }
    }
}
