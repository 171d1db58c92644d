//! `strata integrate`: watch Monte Carlo convergence happen on integrals with known values.
//!
//! For every chosen integrand and strategy and for `N = 2^k` between `--n-min` and `--n-max`,
//! the integral is estimated `--reps` times with independent seeds; the mean absolute error
//! over the repetitions is fitted against `N` on log–log axes (the slope is `−0.5` for
//! independent sampling, steeper for stratified and quasi-random points on smooth integrands).
//! Output is a table, or with `--json` one JSON object per line: first one per
//! (integrand, strategy, N), then one per (integrand, strategy) with the fitted slope.
//! `--plot FILE.png|FILE.svg` draws the log–log error plot with `plotters`.
//!
//! This is CLI code: errors are `anyhow`. The computation itself ([`study`]) is reusable.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::bail;
use rayon::prelude::*;
use serde::Serialize;

use super::plot::{Panel, Series};
use strata::sampling::hash::hash_u64s;
use strata::sampling::integrate::{Integrand, Strategy};
use strata::stats::fit_loglog;

/// Arguments of `strata integrate`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct IntegrateArgs {
    /// Integrand(s), comma separated: quarter-circle, smooth-2d, disk, product-D (D = 1..10).
    /// Default: quarter-circle, smooth-2d, disk, product-4.
    #[arg(long, value_name = "NAME", value_delimiter = ',')]
    pub integrand: Vec<String>,
    /// Strategies, comma separated: uniform, stratified, lhs (cmj), sobol, sobol-global, halton,
    /// importance. Default: uniform, stratified, lhs, sobol, importance.
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    pub strategy: Vec<String>,
    /// Smallest sample count (rounded up to a power of two).
    #[arg(long, default_value_t = 16)]
    pub n_min: u32,
    /// Largest sample count (rounded down to a power of two).
    #[arg(long, default_value_t = 16384)]
    pub n_max: u32,
    /// Independent repetitions per (integrand, strategy, N).
    #[arg(long, default_value_t = 32)]
    pub reps: u32,
    /// Base seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// One JSON object per line instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write a log–log plot of mean |error| against N (`.png` or `.svg`).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// List the integrands and strategies and exit.
    #[arg(long)]
    pub list: bool,
}

/// The validated form of [`IntegrateArgs`].
#[derive(Clone, Debug)]
pub struct IntegrateConfig {
    pub integrands: Vec<Integrand>,
    pub strategies: Vec<Strategy>,
    pub sample_counts: Vec<u32>,
    pub reps: u32,
    pub seed: u64,
}

impl IntegrateConfig {
    /// Validate raw arguments.
    pub fn from_args(args: &IntegrateArgs) -> anyhow::Result<Self> {
        let integrands = if args.integrand.is_empty() {
            Integrand::DEFAULT.to_vec()
        } else {
            args.integrand.iter().map(|s| Integrand::parse(s)).collect::<Result<Vec<_>, _>>()?
        };
        let strategies = if args.strategy.is_empty() {
            Strategy::DEFAULT.to_vec()
        } else {
            args.strategy.iter().map(|s| s.parse::<Strategy>()).collect::<Result<Vec<_>, _>>()?
        };
        if args.n_min == 0 || args.n_max < args.n_min {
            bail!("need 1 ≤ --n-min ≤ --n-max (got {} and {})", args.n_min, args.n_max);
        }
        if args.reps < 2 {
            bail!("--reps must be at least 2 to measure an error spread");
        }
        let first = args.n_min.next_power_of_two();
        let sample_counts: Vec<u32> = (0..32)
            .map(|k| 1u64 << k)
            .filter(|&n| n >= first as u64 && n <= args.n_max as u64)
            .map(|n| n as u32)
            .collect();
        if sample_counts.is_empty() {
            bail!("no power of two lies between --n-min {} and --n-max {}", args.n_min, args.n_max);
        }
        Ok(IntegrateConfig { integrands, strategies, sample_counts, reps: args.reps, seed: args.seed })
    }
}

/// One (integrand, strategy, N) result, averaged over the repetitions.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub integrand: String,
    pub strategy: String,
    pub n: u32,
    /// Mean of the repetitions' estimates.
    pub estimate: f64,
    /// RMS over repetitions of the i.i.d. standard error `√(Var[f/p]/N)` of one estimate.
    pub std_error: f64,
    pub truth: f64,
    /// Mean |estimate − truth| over the repetitions.
    pub abs_error: f64,
    /// Root-mean-square error over the repetitions.
    pub rms_error: f64,
    /// Mean per-sample variance of `f/p`.
    pub variance: f64,
    pub reps: u32,
}

/// One (integrand, strategy) summary: the fitted convergence rate.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub integrand: String,
    pub strategy: String,
    /// Least-squares slope of log10(abs_error) against log10(n).
    pub slope: f64,
    pub r_squared: f64,
    /// Per-sample variance of `f/p` at the largest N (for importance-sampling comparisons).
    pub variance: f64,
}

/// Repetitions estimated at once (bounds the memory of a study to a few hundred KB).
const REP_CHUNK: u32 = 4096;

/// Running sums over repetitions, added in repetition order.
#[derive(Default)]
struct RepSums {
    mean: f64,
    var_of_mean: f64,
    abs_error: f64,
    sq_error: f64,
    variance: f64,
}

impl RepSums {
    fn add(&mut self, mean: f64, std_error: f64, variance: f64, truth: f64) {
        self.mean += mean;
        self.var_of_mean += std_error.powi(2);
        self.abs_error += (mean - truth).abs();
        self.sq_error += (mean - truth).powi(2);
        self.variance += variance;
    }
}

/// Run every (integrand, strategy, N) of `config`.
pub fn study(config: &IntegrateConfig) -> (Vec<Row>, Vec<Summary>) {
    let mut rows = Vec::new();
    let mut summaries = Vec::new();
    for integrand in &config.integrands {
        for &strategy in &config.strategies {
            let first = rows.len();
            for &n in &config.sample_counts {
                // The repetitions in fixed-size chunks, summed in index order: memory stays
                // bounded whatever --reps is, and the sums are the same bits at any thread count.
                let truth = integrand.truth();
                let mut sums = RepSums::default();
                for start in (0..config.reps).step_by(REP_CHUNK as usize) {
                    let end = config.reps.min(start.saturating_add(REP_CHUNK));
                    let chunk: Vec<_> = (start..end)
                        .into_par_iter()
                        .map(|r| {
                            let seed = hash_u64s(&[config.seed, r as u64, n as u64]);
                            integrand.integrate(strategy, seed, n)
                        })
                        .collect();
                    chunk.iter().for_each(|e| sums.add(e.mean, e.std_error, e.variance, truth));
                }
                let reps = config.reps as f64;
                rows.push(Row {
                    integrand: integrand.name(),
                    strategy: strategy.to_string(),
                    n,
                    estimate: sums.mean / reps,
                    std_error: (sums.var_of_mean / reps).sqrt(),
                    truth,
                    abs_error: sums.abs_error / reps,
                    rms_error: (sums.sq_error / reps).sqrt(),
                    variance: sums.variance / reps,
                    reps: config.reps,
                });
            }
            let mine = &rows[first..];
            let ns: Vec<f64> = mine.iter().map(|r| r.n as f64).collect();
            let errs: Vec<f64> = mine.iter().map(|r| r.abs_error).collect();
            let fit = fit_loglog(&ns, &errs);
            summaries.push(Summary {
                integrand: integrand.name(),
                strategy: strategy.to_string(),
                slope: fit.map_or(f64::NAN, |f| f.slope),
                r_squared: fit.map_or(f64::NAN, |f| f.r_squared),
                variance: mine.last().map_or(f64::NAN, |r| r.variance),
            });
        }
    }
    (rows, summaries)
}

fn print_list() {
    println!("integrands:");
    for i in Integrand::DEFAULT.iter().chain(&[Integrand::Product(10)]) {
        println!("  {:<15} {}", i.name(), i.description());
        println!("  {:<15} importance pdf: {}", "", i.importance_pdf_doc());
    }
    println!("  (product-D exists for every D in 1..=10)");
    println!("strategies:");
    for s in Strategy::ALL {
        let what = match s {
            Strategy::Importance => "independent points warped to the integrand's importance pdf",
            Strategy::Sampler(strata::sampling::SamplerType::Independent) => {
                "independent uniform points (PCG32)"
            }
            Strategy::Sampler(strata::sampling::SamplerType::Stratified) => {
                "jittered strata per dimension pair"
            }
            Strategy::Sampler(strata::sampling::SamplerType::Lhs) => {
                "Latin hypercube / correlated multi-jitter (Kensler 2013); alias cmj"
            }
            Strategy::Sampler(strata::sampling::SamplerType::Sobol) => {
                "Owen-scrambled Sobol, padded per pair"
            }
            Strategy::Sampler(strata::sampling::SamplerType::SobolGlobal) => {
                "Owen-scrambled Sobol, one d-dimensional point per sample"
            }
            Strategy::Sampler(strata::sampling::SamplerType::Halton) => {
                "Halton with random digit permutations"
            }
        };
        println!("  {:<15} {}", s, what);
    }
}

/// Run `strata integrate`, printing to stdout.
pub fn run(args: &IntegrateArgs) -> anyhow::Result<ExitCode> {
    if args.list {
        print_list();
        return Ok(ExitCode::SUCCESS);
    }
    let config = IntegrateConfig::from_args(args)?;
    if let Some(path) = &args.plot {
        super::plot::check_path(path)?;
        super::common::check_outputs_any(std::slice::from_ref(path))?;
    }
    let (rows, summaries) = study(&config);
    if args.json {
        for r in &rows {
            println!("{}", serde_json::to_string(r)?);
        }
        for s in &summaries {
            println!("{}", serde_json::to_string(s)?);
        }
    } else {
        for integrand in &config.integrands {
            let name = integrand.name();
            println!(
                "{}  (truth {:.10}, {} repetitions)",
                integrand.description(),
                integrand.truth(),
                config.reps
            );
            println!(
                "  {:<13} {:>8} {:>14} {:>12} {:>12}",
                "strategy", "N", "estimate", "std_error", "|error|"
            );
            for r in rows.iter().filter(|r| r.integrand == name) {
                println!(
                    "  {:<13} {:>8} {:>14.10} {:>12.3e} {:>12.3e}",
                    r.strategy, r.n, r.estimate, r.std_error, r.abs_error
                );
            }
            for s in summaries.iter().filter(|s| s.integrand == name) {
                println!("  slope {:<13} {:+.3}  (r² {:.3})", s.strategy, s.slope, s.r_squared);
            }
            println!();
        }
    }
    if let Some(path) = &args.plot {
        plot(path, &config, &rows, &summaries)?;
        if !args.json {
            println!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The log–log plot: one panel per integrand, one line per strategy.
fn plot(path: &Path, config: &IntegrateConfig, rows: &[Row], summaries: &[Summary]) -> anyhow::Result<()> {
    let panels: Vec<Panel> = config
        .integrands
        .iter()
        .map(|integrand| {
            let name = integrand.name();
            let series = config
                .strategies
                .iter()
                .map(|strategy| {
                    let slope = summaries
                        .iter()
                        .find(|s| s.integrand == name && s.strategy == strategy.to_string())
                        .map_or(f64::NAN, |s| s.slope);
                    Series {
                        label: format!("{strategy} (slope {slope:+.2})"),
                        points: rows
                            .iter()
                            .filter(|r| r.integrand == name && r.strategy == strategy.to_string())
                            .map(|r| (r.n as f64, r.abs_error))
                            .collect(),
                    }
                })
                .collect();
            Panel {
                title: format!("{}: mean |error| over {} reps", integrand.description(), config.reps),
                x_desc: "N (samples)".into(),
                y_desc: "mean |estimate − truth|".into(),
                series,
            }
        })
        .collect();
    super::plot::write(path, &panels, 2, (900, 650))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args() -> IntegrateArgs {
        IntegrateArgs { n_min: 16, n_max: 256, reps: 4, seed: 1, ..Default::default() }
    }

    #[test]
    fn validates_arguments() {
        let c = IntegrateConfig::from_args(&IntegrateArgs { n_min: 10, n_max: 100, ..args() }).unwrap();
        assert_eq!(c.sample_counts, vec![16, 32, 64]);
        assert_eq!(c.integrands.len(), 4);
        assert!(IntegrateConfig::from_args(&IntegrateArgs { n_min: 0, ..args() }).is_err());
        assert!(IntegrateConfig::from_args(&IntegrateArgs { n_min: 65, n_max: 100, ..args() }).is_err());
        let bad = IntegrateArgs { strategy: vec!["owen".into()], ..args() };
        assert!(IntegrateConfig::from_args(&bad).is_err());
        let bad = IntegrateArgs { integrand: vec!["product-12".into()], ..args() };
        assert!(IntegrateConfig::from_args(&bad).is_err());
    }

    #[test]
    fn study_produces_rows_and_slopes() {
        let a = IntegrateArgs {
            integrand: vec!["quarter-circle".into()],
            strategy: vec!["uniform".into(), "sobol".into()],
            ..args()
        };
        let (rows, sums) = study(&IntegrateConfig::from_args(&a).unwrap());
        assert_eq!(rows.len(), 2 * 5);
        assert_eq!(sums.len(), 2);
        assert!(sums.iter().all(|s| s.slope.is_finite()));
        let json = serde_json::to_value(&rows[0]).unwrap();
        for key in ["integrand", "strategy", "n", "estimate", "std_error", "truth", "abs_error", "reps"] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
    }

    #[test]
    fn plot_rejects_unknown_extensions() {
        let a = IntegrateArgs { integrand: vec!["disk".into()], plot: Some("x.gif".into()), ..args() };
        let c = IntegrateConfig::from_args(&a).unwrap();
        let (rows, sums) = study(&c);
        assert!(plot(Path::new("x.gif"), &c, &rows, &sums).is_err());
    }
}
