//! Monte Carlo integration over the unit cube with any sampler or with importance sampling,
//! and built-in integrands with known values, for the tests and `strata integrate`.
//!
//! The estimator is `F_N = (1/N) Σ f(Xᵢ) / p(Xᵢ)` (pbrt-v4 §2.1). With the uniform pdf on
//! `[0, 1)^d` it is the sample mean of `f`; its variance is `Var[f]/N` for independent samples,
//! so the error falls as `σ/√N` in any dimension. Stratified, Latin-hypercube and
//! quasi-random points reduce the variance of smooth integrands further; importance sampling
//! lowers `σ` itself by choosing `p` close in shape to `f` (pbrt-v4 §2.2).
//!
//! Points are drawn exactly as the renderer draws them: one [`Sampler`] per estimate, sample
//! `i` started with `start_pixel_sample(pixel 0, i)`, coordinates taken as pairs with
//! `next_2d` (and a final `next_1d` for odd `d`).

use std::fmt;
use std::str::FromStr;

use glam::{UVec2, Vec2};
use thiserror::Error;

use super::distribution::Distribution2D;
use super::estimator::Estimator;
use super::hash::hash_u64s;
use super::{IndependentSampler, Sampler, SamplerConfig, SamplerType};

/// Largest dimension a built-in integrand or [`integrate`] supports.
pub const MAX_DIMENSION: usize = 10;

/// The outcome of one Monte Carlo estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// `F_N`.
    pub mean: f64,
    /// Sample variance of `f(X)/p(X)`.
    pub variance: f64,
    /// `√(variance/N)`: the standard error for independent samples. For stratified and
    /// quasi-random points it overestimates the true error (the points are not independent);
    /// use the spread over independent repetitions instead.
    pub std_error: f64,
    /// Number of samples.
    pub n: u32,
}

impl From<&Estimator<f64>> for Estimate {
    fn from(e: &Estimator<f64>) -> Self {
        Estimate { mean: e.mean(), variance: e.variance(), std_error: e.std_error(), n: e.count() as u32 }
    }
}

/// How integration points are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// Uniform points from one of the samplers (`uniform` = independent).
    Sampler(SamplerType),
    /// Independent points warped to the integrand's importance pdf ([`Integrand::importance_pdf_doc`]).
    Importance,
}

impl Strategy {
    /// The strategies `strata integrate` runs by default: independent, stratified, LHS and
    /// Sobol points, and importance sampling.
    pub const DEFAULT: [Strategy; 5] = [
        Strategy::Sampler(SamplerType::Independent),
        Strategy::Sampler(SamplerType::Stratified),
        Strategy::Sampler(SamplerType::Lhs),
        Strategy::Sampler(SamplerType::Sobol),
        Strategy::Importance,
    ];

    /// Every strategy.
    pub const ALL: [Strategy; 7] = [
        Strategy::Sampler(SamplerType::Independent),
        Strategy::Sampler(SamplerType::Stratified),
        Strategy::Sampler(SamplerType::Lhs),
        Strategy::Sampler(SamplerType::Sobol),
        Strategy::Sampler(SamplerType::SobolGlobal),
        Strategy::Sampler(SamplerType::Halton),
        Strategy::Importance,
    ];
}

impl fmt::Display for Strategy {
    /// The name used on the command line and in JSON.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Strategy::Sampler(SamplerType::Independent) => f.pad("uniform"),
            Strategy::Sampler(t) => f.pad(&t.to_string()),
            Strategy::Importance => f.pad("importance"),
        }
    }
}

/// Errors naming integrands and strategies.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum IntegrateError {
    #[error("unknown strategy `{0}` (expected uniform, stratified, lhs, sobol, sobol-global, halton or importance)")]
    UnknownStrategy(String),
    #[error("unknown integrand `{0}` (run with --list to see the built-in integrands)")]
    UnknownIntegrand(String),
    #[error("dimension {0} is outside 1..={MAX_DIMENSION}")]
    Dimension(usize),
}

impl FromStr for Strategy {
    type Err = IntegrateError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "importance" | "is" => Ok(Strategy::Importance),
            other => other
                .parse::<SamplerType>()
                .map(Strategy::Sampler)
                .map_err(|_| IntegrateError::UnknownStrategy(s.to_string())),
        }
    }
}

/// Fill `u` with the next `u.len()` coordinates, as pairs where possible.
#[inline]
fn fill_point(sampler: &mut impl Sampler, u: &mut [f64]) {
    let mut k = 0;
    while k + 1 < u.len() {
        let p = sampler.next_2d();
        u[k] = p.x as f64;
        u[k + 1] = p.y as f64;
        k += 2;
    }
    if k < u.len() {
        u[k] = sampler.next_1d() as f64;
    }
}

/// Estimate `∫_{[0,1)^dim} f` with `n` points of the sampler `strategy` seeded with `seed`.
pub fn integrate(
    f: impl Fn(&[f64]) -> f64,
    dim: usize,
    strategy: SamplerType,
    seed: u64,
    n: u32,
) -> Estimate {
    assert!((1..=MAX_DIMENSION).contains(&dim), "dimension {dim} out of range");
    let mut sampler = SamplerConfig::new(strategy, n, seed).build();
    let mut u = [0.0f64; MAX_DIMENSION];
    let mut e = Estimator::<f64>::new();
    for i in 0..n {
        sampler.start_pixel_sample(UVec2::ZERO, i);
        fill_point(&mut sampler, &mut u[..dim]);
        e.add(f(&u[..dim]));
    }
    Estimate::from(&e)
}

/// Estimate `∫ f` by importance sampling: `sample(u, x)` warps independent uniforms `u` to a
/// point `x` and returns its pdf (0 for "no sample", which contributes zero).
pub fn integrate_importance(
    f: impl Fn(&[f64]) -> f64,
    dim: usize,
    sample: impl Fn(&[f64], &mut [f64]) -> f64,
    seed: u64,
    n: u32,
) -> Estimate {
    assert!((1..=MAX_DIMENSION).contains(&dim), "dimension {dim} out of range");
    let mut sampler = IndependentSampler::new(n, seed);
    let (mut u, mut x) = ([0.0f64; MAX_DIMENSION], [0.0f64; MAX_DIMENSION]);
    let mut e = Estimator::<f64>::new();
    for i in 0..n {
        sampler.start_pixel_sample(UVec2::ZERO, i);
        fill_point(&mut sampler, &mut u[..dim]);
        let pdf = sample(&u[..dim], &mut x[..dim]);
        e.add(if pdf > 0.0 { f(&x[..dim]) / pdf } else { 0.0 });
    }
    Estimate::from(&e)
}

/// Disk of the `disk` integrand: centre and radius.
const DISK_CENTRE: (f64, f64) = (0.5, 0.5);
const DISK_RADIUS: f64 = 0.4;
/// Resolution of the tabulated importance pdf of the `disk` integrand.
const DISK_GRID: usize = 16;

/// The built-in integrands with closed-form values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Integrand {
    /// `∫₀¹ √(1 − x²) dx = π/4`: the classic example; its derivative is infinite at `x = 1`.
    QuarterCircle,
    /// `∫∫ (1 + x + y)⁻² dx dy = ln(4/3)`: smooth, not separable.
    Smooth2D,
    /// `∫∫ 1[(x−½)² + (y−½)² < 0.4²] = 0.16π`: discontinuous along the circle.
    Disk,
    /// `∫_{[0,1]^d} Π (π/2) sin(π xᵢ) = 1`, for `d` in `1..=10`.
    Product(usize),
}

impl Integrand {
    /// The integrands `strata integrate` runs when none is named.
    pub const DEFAULT: [Integrand; 4] =
        [Integrand::QuarterCircle, Integrand::Smooth2D, Integrand::Disk, Integrand::Product(4)];

    /// The name used on the command line (`product-D` for the product in `D` dimensions).
    pub fn name(&self) -> String {
        match self {
            Integrand::QuarterCircle => "quarter-circle".into(),
            Integrand::Smooth2D => "smooth-2d".into(),
            Integrand::Disk => "disk".into(),
            Integrand::Product(d) => format!("product-{d}"),
        }
    }

    /// The formula and value, for `--list`.
    pub fn description(&self) -> String {
        match self {
            Integrand::QuarterCircle => "∫₀¹ √(1−x²) dx = π/4".into(),
            Integrand::Smooth2D => "∫∫ (1+x+y)⁻² dx dy = ln(4/3)".into(),
            Integrand::Disk => "∫∫ 1[(x−½)²+(y−½)² < 0.16] dx dy = 0.16π".into(),
            Integrand::Product(d) => format!("∫ Π_{{i=1}}^{d} (π/2)·sin(π xᵢ) dx = 1 (d = 1..10)"),
        }
    }

    /// The importance pdf used by [`Strategy::Importance`], for docs and `--list`.
    pub fn importance_pdf_doc(&self) -> &'static str {
        match self {
            Integrand::QuarterCircle => {
                "p(x) = (3/2)·√(1−x), matching the square-root edge at x = 1; x = 1 − (1−u)^(2/3)"
            }
            Integrand::Smooth2D => "p(x,y) = q(x)·q(y), q(t) = 1/((1+t)·ln 2); t = 2^u − 1",
            Integrand::Disk => {
                "piecewise-constant 16×16 table: constant on cells that meet the disk, 0 elsewhere"
            }
            Integrand::Product(_) => "Π 6xᵢ(1−xᵢ) (Beta(2,2) per axis); x = ½ + sin(asin(2u−1)/3)",
        }
    }

    /// Parse a name as printed by [`Self::name`].
    pub fn parse(name: &str) -> Result<Self, IntegrateError> {
        let lower = name.trim().to_ascii_lowercase();
        match lower.as_str() {
            "quarter-circle" | "1d" | "pi" => Ok(Integrand::QuarterCircle),
            "smooth-2d" | "smooth" => Ok(Integrand::Smooth2D),
            "disk" | "disc" => Ok(Integrand::Disk),
            _ => {
                let d = lower
                    .strip_prefix("product-")
                    .and_then(|d| d.parse::<usize>().ok())
                    .ok_or_else(|| IntegrateError::UnknownIntegrand(name.to_string()))?;
                if (1..=MAX_DIMENSION).contains(&d) {
                    Ok(Integrand::Product(d))
                } else {
                    Err(IntegrateError::Dimension(d))
                }
            }
        }
    }

    /// The dimension of the domain `[0, 1)^d`.
    pub fn dim(&self) -> usize {
        match self {
            Integrand::QuarterCircle => 1,
            Integrand::Smooth2D | Integrand::Disk => 2,
            Integrand::Product(d) => *d,
        }
    }

    /// The exact value of the integral.
    pub fn truth(&self) -> f64 {
        match self {
            Integrand::QuarterCircle => std::f64::consts::FRAC_PI_4,
            Integrand::Smooth2D => (4.0f64 / 3.0).ln(),
            Integrand::Disk => std::f64::consts::PI * DISK_RADIUS * DISK_RADIUS,
            Integrand::Product(_) => 1.0,
        }
    }

    /// `f(x)`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Integrand::QuarterCircle => (1.0 - x[0] * x[0]).max(0.0).sqrt(),
            Integrand::Smooth2D => 1.0 / (1.0 + x[0] + x[1]).powi(2),
            Integrand::Disk => {
                let (dx, dy) = (x[0] - DISK_CENTRE.0, x[1] - DISK_CENTRE.1);
                if dx * dx + dy * dy < DISK_RADIUS * DISK_RADIUS {
                    1.0
                } else {
                    0.0
                }
            }
            Integrand::Product(_) => {
                x.iter().map(|&t| std::f64::consts::FRAC_PI_2 * (std::f64::consts::PI * t).sin()).product()
            }
        }
    }

    /// The tabulated pdf of the disk integrand: cells that meet the disk.
    fn disk_table() -> Distribution2D {
        let g = DISK_GRID;
        let mut w = vec![0.0f32; g * g];
        for iy in 0..g {
            for ix in 0..g {
                let (x0, x1) = (ix as f64 / g as f64, (ix + 1) as f64 / g as f64);
                let (y0, y1) = (iy as f64 / g as f64, (iy + 1) as f64 / g as f64);
                let cx = DISK_CENTRE.0.clamp(x0, x1) - DISK_CENTRE.0;
                let cy = DISK_CENTRE.1.clamp(y0, y1) - DISK_CENTRE.1;
                if cx * cx + cy * cy < DISK_RADIUS * DISK_RADIUS {
                    w[iy * g + ix] = 1.0;
                }
            }
        }
        Distribution2D::new(&w, g, g).expect("disk table is valid")
    }

    /// One estimate with `n` points of `strategy`.
    pub fn integrate(&self, strategy: Strategy, seed: u64, n: u32) -> Estimate {
        let dim = self.dim();
        let f = |x: &[f64]| self.eval(x);
        match (strategy, self) {
            (Strategy::Sampler(t), _) => integrate(f, dim, t, seed, n),
            (Strategy::Importance, Integrand::QuarterCircle) => integrate_importance(
                f,
                dim,
                |u, x| {
                    x[0] = 1.0 - (1.0 - u[0]).powf(2.0 / 3.0);
                    1.5 * (1.0 - x[0]).max(0.0).sqrt()
                },
                seed,
                n,
            ),
            (Strategy::Importance, Integrand::Smooth2D) => integrate_importance(
                f,
                dim,
                |u, x| {
                    let ln2 = std::f64::consts::LN_2;
                    x[0] = 2f64.powf(u[0]) - 1.0;
                    x[1] = 2f64.powf(u[1]) - 1.0;
                    1.0 / ((1.0 + x[0]) * ln2 * (1.0 + x[1]) * ln2)
                },
                seed,
                n,
            ),
            (Strategy::Importance, Integrand::Disk) => {
                let table = Self::disk_table();
                integrate_importance(
                    f,
                    dim,
                    |u, x| {
                        let (p, pdf) = table.sample(Vec2::new(u[0] as f32, u[1] as f32));
                        x[0] = p.x as f64;
                        x[1] = p.y as f64;
                        pdf as f64
                    },
                    seed,
                    n,
                )
            }
            (Strategy::Importance, Integrand::Product(_)) => integrate_importance(
                f,
                dim,
                |u, x| {
                    let mut pdf = 1.0;
                    for (xi, &ui) in x.iter_mut().zip(u) {
                        *xi = 0.5 + ((2.0 * ui - 1.0).asin() / 3.0).sin();
                        pdf *= 6.0 * *xi * (1.0 - *xi);
                    }
                    pdf
                },
                seed,
                n,
            ),
        }
    }

    /// The seed of repetition `rep` for a base seed (independent streams per repetition).
    pub fn rep_seed(seed: u64, rep: u32) -> u64 {
        hash_u64s(&[seed, rep as u64, 0x1e57])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for i in Integrand::DEFAULT.iter().chain(&[Integrand::Product(10)]) {
            assert_eq!(Integrand::parse(&i.name()).unwrap(), *i);
        }
        assert!(Integrand::parse("product-11").is_err());
        assert!(Integrand::parse("banana").is_err());
        for s in Strategy::ALL {
            assert_eq!(s.to_string().parse::<Strategy>().unwrap(), s);
        }
        assert_eq!("cmj".parse::<Strategy>().unwrap(), Strategy::Sampler(SamplerType::Lhs));
    }

    #[test]
    fn importance_pdfs_are_normalised() {
        // ∫ p = 1 checked by integrating the pdf itself with the sampler-independent midpoint rule.
        let m = 2000;
        let q: f64 = (0..m).map(|i| 1.5 * (1.0 - (i as f64 + 0.5) / m as f64).sqrt()).sum::<f64>() / m as f64;
        assert!((q - 1.0).abs() < 1e-3);
        let b: f64 = (0..m)
            .map(|i| {
                let t = (i as f64 + 0.5) / m as f64;
                6.0 * t * (1.0 - t)
            })
            .sum::<f64>()
            / m as f64;
        assert!((b - 1.0).abs() < 1e-6);
        let l: f64 =
            (0..m).map(|i| 1.0 / ((1.0 + (i as f64 + 0.5) / m as f64) * std::f64::consts::LN_2)).sum::<f64>()
                / m as f64;
        assert!((l - 1.0).abs() < 1e-6);
    }

    #[test]
    fn estimates_are_close_to_truth() {
        for integrand in Integrand::DEFAULT {
            for s in Strategy::ALL {
                let e = integrand.integrate(s, 3, 4096);
                let tol = 5.0 * e.std_error.max(1e-6);
                assert!(
                    (e.mean - integrand.truth()).abs() < tol,
                    "{} {s}: {} vs {}",
                    integrand.name(),
                    e.mean,
                    integrand.truth()
                );
            }
        }
    }
}
