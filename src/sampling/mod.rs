//! Sample generation, warps and estimators: the Monte Carlo core of Strata.
//!
//! A sample is a point in a high-dimensional unit cube (pbrt-v4 §8.3, "Sampling Interface").
//! A [`Sampler`] hands out its coordinates one or two at a time; every sampler here is a pure
//! function of `(seed, pixel, sample index, dimension)`, so an image does not depend on the
//! thread count or the order in which tiles or pixels are visited.
//!
//! # Dimension order used by the renderer
//! Consumed in this fixed order for every camera sample (`Renderer::sample` and the
//! integrators):
//!
//! | dims | use |
//! | --- | --- |
//! | 0–1 | film position ([`Sampler::next_pixel_2d`]) |
//! | 2–3 | lens position |
//! | 4 | shutter time |
//! | then per bounce | light choice (1), light position (2), BSDF direction (2) + BSDF lobe (1), Russian roulette (1) |
//!
//! That is 5 + 7·bounce dimensions. Samplers that stratify pairs (stratified, LHS/CMJ, padded
//! Sobol) stratify each `next_2d` call as a pair, so the renderer must request 2D quantities
//! with `next_2d`, never as two `next_1d` calls.
//!
//! # Samplers
//! - [`IndependentSampler`]: PCG32 (`rand_pcg`), one stream per pixel (pbrt-v4 §8.3).
//! - [`StratifiedSampler`]: jittered strata, permuted per dimension (pbrt-v4 §8.5).
//! - [`LhsSampler`]: Latin hypercube / correlated multi-jitter (Kensler 2013).
//! - [`SobolSampler`]: Owen-scrambled Sobol (Burley 2020), padded or global (pbrt-v4 §8.7).
//! - [`HaltonSampler`]: Halton with random digit permutations (pbrt-v4 §8.6.2).
//!
//! [`SamplerKind`] stores any of them and forwards by `match` (static dispatch).

/// [`Sampler::cursor`] and [`Sampler::cursor_mut`] of a sampler that keeps its
/// [`SampleCursor`] in a field `cursor`, as every sampler here does:
/// `impl Sampler for S { cursor_field!(); … }`. (Defined before the sampler modules, which
/// use it.)
macro_rules! cursor_field {
    () => {
        #[inline]
        fn cursor(&self) -> &$crate::sampling::SampleCursor {
            &self.cursor
        }

        #[inline]
        fn cursor_mut(&mut self) -> &mut $crate::sampling::SampleCursor {
            &mut self.cursor
        }
    };
}

pub mod distribution;
pub mod estimator;
pub mod halton;
pub mod hash;
pub mod independent;
pub mod integrate;
pub mod lhs;
pub mod microfacet;
pub mod sobol;
mod sobol_matrices;
pub mod spherical;
pub mod stratified;
pub mod warp;

use std::fmt;
use std::str::FromStr;

use glam::{UVec2, Vec2};
use thiserror::Error;

pub use distribution::{Distribution1D, Distribution2D};
pub use estimator::{balance_heuristic, power_heuristic, Estimator, EstimatorValue};
pub use halton::HaltonSampler;
pub use independent::IndependentSampler;
pub use lhs::LhsSampler;
pub use sobol::{SobolMode, SobolSampler};
pub use stratified::StratifiedSampler;

/// Where a sampler is in its sample space: the pixel (as a hash of seed and pixel), the sample
/// index and the next dimension, plus the sample count and seed it was built with. Every
/// sampler embeds one and [`Sampler`]'s default methods keep it, so the bookkeeping is written
/// once.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleCursor {
    /// The sample count per pixel the sampler was built for (at least 1).
    pub samples_per_pixel: u32,
    /// The sampler's seed.
    pub seed: u64,
    /// [`hash::hash_pixel`] of the seed and the current pixel.
    pub pixel_hash: u64,
    /// The current sample index.
    pub index: u32,
    /// The next dimension to be consumed.
    pub dimension: u32,
}

impl SampleCursor {
    /// A cursor for `samples_per_pixel` (clamped to at least one) samples and `seed`, at pixel
    /// (0, 0)'s placeholder state until the first [`SampleCursor::start`].
    pub fn new(samples_per_pixel: u32, seed: u64) -> Self {
        SampleCursor {
            samples_per_pixel: samples_per_pixel.max(1),
            seed,
            pixel_hash: 0,
            index: 0,
            dimension: 0,
        }
    }

    /// Moves to sample `index` of `pixel` at `dimension`.
    #[inline]
    pub fn start(&mut self, pixel: UVec2, index: u32, dimension: u32) {
        self.pixel_hash = hash::hash_pixel(self.seed, pixel.x, pixel.y);
        self.index = index;
        self.dimension = dimension;
    }
}

/// A source of sample coordinates in `[0, 1)`.
///
/// Contract: after `start_pixel_sample_at(pixel, index, dim)`, the values returned are a pure
/// function of `(seed, pixel, index, dimension)`; `next_1d` consumes one dimension and
/// `next_2d` / `next_pixel_2d` two. Implementations allocate nothing per sample.
///
/// An implementation provides its [`SampleCursor`] (`cursor_field!()` writes the two accessors
/// for a field `cursor`) and the coordinates at the cursor (`sample_1d`, `sample_2d`); the
/// default methods start samples and advance the cursor.
pub trait Sampler {
    /// The sampler's position.
    fn cursor(&self) -> &SampleCursor;

    /// The sampler's position, to move it.
    fn cursor_mut(&mut self) -> &mut SampleCursor;

    /// The coordinate at the cursor's dimension. Does not advance the cursor: call it through
    /// [`Sampler::next_1d`] (a stream-based sampler may advance its stream).
    fn sample_1d(&mut self) -> f32;

    /// The two coordinates at the cursor's dimension and the next, stratified together where
    /// the sampler stratifies pairs. Does not advance the cursor: call it through
    /// [`Sampler::next_2d`].
    fn sample_2d(&mut self) -> Vec2;

    /// The sample count per pixel this sampler was built for (its stratification target).
    /// Indices at or beyond it are still valid: they start a new, independent pattern.
    #[inline]
    fn samples_per_pixel(&self) -> u32 {
        self.cursor().samples_per_pixel
    }

    /// Start sample `index` of `pixel` at dimension `dimension`.
    #[inline]
    fn start_pixel_sample_at(&mut self, pixel: UVec2, index: u32, dimension: u32) {
        self.cursor_mut().start(pixel, index, dimension);
    }

    /// Start sample `index` of `pixel` at dimension 0.
    #[inline]
    fn start_pixel_sample(&mut self, pixel: UVec2, index: u32) {
        self.start_pixel_sample_at(pixel, index, 0);
    }

    /// The next dimension that will be consumed.
    #[inline]
    fn dimension(&self) -> u32 {
        self.cursor().dimension
    }

    /// One coordinate in `[0, 1)`.
    #[inline]
    fn next_1d(&mut self) -> f32 {
        let v = self.sample_1d();
        self.cursor_mut().dimension += 1;
        v
    }

    /// Two coordinates in `[0, 1)²`, stratified together where the sampler stratifies pairs.
    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        let v = self.sample_2d();
        self.cursor_mut().dimension += 2;
        v
    }

    /// The film position within the pixel; call it first, at dimension 0.
    #[inline]
    fn next_pixel_2d(&mut self) -> Vec2 {
        self.next_2d()
    }

    /// Consumes `n` dimensions without computing their values, as `n` calls of
    /// [`Sampler::next_1d`] would: for coordinates a path vertex reserves but does not use
    /// (the dimensions after it stay where they were).
    #[inline]
    fn skip(&mut self, n: u32) {
        self.cursor_mut().dimension += n;
    }

    /// [`Sampler::next_1d`] if the caller will `read` the value; otherwise its dimension is
    /// skipped and 0 returned (the coordinates after it are the same either way).
    #[inline]
    fn next_1d_if(&mut self, read: bool) -> f32 {
        if read {
            self.next_1d()
        } else {
            self.skip(1);
            0.0
        }
    }

    /// [`Sampler::next_2d`] if the caller will `read` the value; otherwise its two dimensions
    /// are skipped and `(0, 0)` returned.
    #[inline]
    fn next_2d_if(&mut self, read: bool) -> Vec2 {
        if read {
            self.next_2d()
        } else {
            self.skip(2);
            Vec2::ZERO
        }
    }
}

/// Any of the built-in samplers, dispatched by `match` (no `Box<dyn>` on the per-sample path).
#[derive(Clone, Debug)]
pub enum SamplerKind {
    Independent(IndependentSampler),
    Stratified(StratifiedSampler),
    Lhs(LhsSampler),
    Sobol(SobolSampler),
    Halton(HaltonSampler),
}

macro_rules! forward {
    ($self:ident, $s:ident => $e:expr) => {
        match $self {
            SamplerKind::Independent($s) => $e,
            SamplerKind::Stratified($s) => $e,
            SamplerKind::Lhs($s) => $e,
            SamplerKind::Sobol($s) => $e,
            SamplerKind::Halton($s) => $e,
        }
    };
}

/// Forwards every method, including the defaults, so each call is one `match`.
impl Sampler for SamplerKind {
    #[inline]
    fn cursor(&self) -> &SampleCursor {
        forward!(self, s => s.cursor())
    }
    #[inline]
    fn cursor_mut(&mut self) -> &mut SampleCursor {
        forward!(self, s => s.cursor_mut())
    }
    #[inline]
    fn sample_1d(&mut self) -> f32 {
        forward!(self, s => s.sample_1d())
    }
    #[inline]
    fn sample_2d(&mut self) -> Vec2 {
        forward!(self, s => s.sample_2d())
    }
    #[inline]
    fn start_pixel_sample_at(&mut self, pixel: UVec2, index: u32, dimension: u32) {
        forward!(self, s => s.start_pixel_sample_at(pixel, index, dimension))
    }
    #[inline]
    fn next_1d(&mut self) -> f32 {
        forward!(self, s => s.next_1d())
    }
    #[inline]
    fn next_2d(&mut self) -> Vec2 {
        forward!(self, s => s.next_2d())
    }
    #[inline]
    fn next_pixel_2d(&mut self) -> Vec2 {
        forward!(self, s => s.next_pixel_2d())
    }
    #[inline]
    fn skip(&mut self, n: u32) {
        forward!(self, s => s.skip(n))
    }
}

/// The sampler families, as named in scene files and on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SamplerType {
    /// `independent` (alias `uniform`, `random`).
    Independent,
    /// `stratified` (alias `jittered`).
    Stratified,
    /// `lhs` (alias `cmj`, `latin-hypercube`).
    Lhs,
    /// `sobol`: Owen-scrambled Sobol padded across dimension pairs (the default for rendering).
    Sobol,
    /// `sobol-global`: one Owen-scrambled Sobol point of up to 64 dimensions per sample.
    SobolGlobal,
    /// `halton`.
    Halton,
}

impl SamplerType {
    /// Every sampler type, in the order `--list` prints them.
    pub const ALL: [SamplerType; 6] = [
        SamplerType::Independent,
        SamplerType::Stratified,
        SamplerType::Lhs,
        SamplerType::Sobol,
        SamplerType::SobolGlobal,
        SamplerType::Halton,
    ];
}

impl fmt::Display for SamplerType {
    /// The canonical name (the scene-file and command-line name; [`FromStr`] also takes
    /// aliases).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(match self {
            SamplerType::Independent => "independent",
            SamplerType::Stratified => "stratified",
            SamplerType::Lhs => "lhs",
            SamplerType::Sobol => "sobol",
            SamplerType::SobolGlobal => "sobol-global",
            SamplerType::Halton => "halton",
        })
    }
}

/// A sampler name that is not one of [`SamplerType::ALL`] or their aliases.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("unknown sampler `{0}` (expected independent, stratified, lhs|cmj, sobol, sobol-global or halton)")]
pub struct UnknownSampler(pub String);

impl FromStr for SamplerType {
    type Err = UnknownSampler;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "independent" | "uniform" | "random" => Ok(SamplerType::Independent),
            "stratified" | "jittered" => Ok(SamplerType::Stratified),
            "lhs" | "cmj" | "latin-hypercube" => Ok(SamplerType::Lhs),
            "sobol" | "padded-sobol" => Ok(SamplerType::Sobol),
            "sobol-global" | "global-sobol" => Ok(SamplerType::SobolGlobal),
            "halton" => Ok(SamplerType::Halton),
            _ => Err(UnknownSampler(s.to_string())),
        }
    }
}

/// Everything needed to build a sampler: its type, the samples per pixel and a seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerConfig {
    pub kind: SamplerType,
    pub samples_per_pixel: u32,
    pub seed: u64,
}

impl SamplerConfig {
    /// A config; `samples_per_pixel` is clamped to at least one.
    pub fn new(kind: SamplerType, samples_per_pixel: u32, seed: u64) -> Self {
        SamplerConfig { kind, samples_per_pixel: samples_per_pixel.max(1), seed }
    }

    /// Build the sampler.
    pub fn build(&self) -> SamplerKind {
        let (n, seed) = (self.samples_per_pixel, self.seed);
        match self.kind {
            SamplerType::Independent => SamplerKind::Independent(IndependentSampler::new(n, seed)),
            SamplerType::Stratified => SamplerKind::Stratified(StratifiedSampler::new(n, seed)),
            SamplerType::Lhs => SamplerKind::Lhs(LhsSampler::new(n, seed)),
            SamplerType::Sobol => SamplerKind::Sobol(SobolSampler::new(n, seed, SobolMode::Padded)),
            SamplerType::SobolGlobal => SamplerKind::Sobol(SobolSampler::new(n, seed, SobolMode::Global)),
            SamplerType::Halton => SamplerKind::Halton(HaltonSampler::new(n, seed)),
        }
    }
}

/// Split `n` into `(nx, ny)` with `nx · ny = n` and `nx ≤ ny` as close to square as possible.
///
/// Used by the stratified and CMJ samplers so every sample count keeps exactly one sample per
/// cell; a prime `n` degenerates to `1 × n` strips.
pub fn near_square_factors(n: u32) -> (u32, u32) {
    let n = n.max(1);
    let mut nx = (n as f64).sqrt() as u32;
    while nx > 1 && !n.is_multiple_of(nx) {
        nx -= 1;
    }
    let nx = nx.max(1);
    (nx, n / nx)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_with_aliases() {
        for t in SamplerType::ALL {
            assert_eq!(t.to_string().parse::<SamplerType>().unwrap(), t);
        }
        assert_eq!("cmj".parse::<SamplerType>().unwrap(), SamplerType::Lhs);
        assert_eq!(" Sobol ".parse::<SamplerType>().unwrap(), SamplerType::Sobol);
        assert!("owen".parse::<SamplerType>().is_err());
    }

    #[test]
    fn factors_are_near_square() {
        assert_eq!(near_square_factors(16), (4, 4));
        assert_eq!(near_square_factors(32), (4, 8));
        assert_eq!(near_square_factors(12), (3, 4));
        assert_eq!(near_square_factors(13), (1, 13));
        assert_eq!(near_square_factors(1), (1, 1));
        assert_eq!(near_square_factors(0), (1, 1));
    }

    #[test]
    fn every_sampler_stays_in_unit_square_for_odd_counts() {
        for kind in SamplerType::ALL {
            for n in [1u32, 3, 7, 10, 33] {
                let mut s = SamplerConfig::new(kind, n, 7).build();
                for i in 0..2 * n {
                    s.start_pixel_sample(UVec2::new(3, 5), i);
                    for _ in 0..20 {
                        let a = s.next_1d();
                        let b = s.next_2d();
                        assert!((0.0..1.0).contains(&a), "{kind}: {a}");
                        assert!((0.0..1.0).contains(&b.x) && (0.0..1.0).contains(&b.y));
                    }
                    assert_eq!(s.dimension(), 60);
                }
            }
        }
    }

    /// `skip(n)` leaves the sampler exactly where `n` draws would: a path vertex may skip the
    /// coordinates it reserves but does not use, and every later coordinate is unchanged.
    #[test]
    fn skipping_dimensions_leaves_later_coordinates_unchanged() {
        // A vertex's draws: light choice, light position, BSDF direction, lobe, roulette.
        let draws = |s: &mut SamplerKind, skip: &[bool; 5]| -> Vec<u32> {
            let mut out = Vec::new();
            for _ in 0..6 {
                for (k, &n) in [1, 2, 2, 1, 1].iter().enumerate() {
                    if skip[k] {
                        s.skip(n);
                    } else if n == 1 {
                        out.push(s.next_1d().to_bits());
                    } else {
                        let v = s.next_2d();
                        out.extend([v.x.to_bits(), v.y.to_bits()]);
                    }
                }
            }
            out
        };
        for kind in SamplerType::ALL {
            let mut s = SamplerConfig::new(kind, 16, 3).build();
            for i in [0u32, 5, 15, 16, 40] {
                s.start_pixel_sample(UVec2::new(9, 2), i);
                let all = draws(&mut s, &[false; 5]);
                s.start_pixel_sample(UVec2::new(9, 2), i);
                let some = draws(&mut s, &[false, true, false, true, true]);
                // Of each vertex's 7 values, the light choice (0) and BSDF direction (3, 4).
                let kept: Vec<u32> = all.chunks(7).flat_map(|v| [v[0], v[3], v[4]]).collect();
                assert_eq!(some, kept, "{kind}, index {i}");
                assert_eq!(s.dimension(), 42, "{kind}");
            }
        }
    }
}
