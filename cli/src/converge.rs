//! `strata converge`: how fast a scene's renders converge. Renders at spp = 1, 2, 4, … for
//! each sampler asked for, measures the RMSE and the relative MSE against a reference (an EXR
//! given with `--reference`, or a high-spp render with an independent seed), fits the log–log
//! slope of RMSE against spp (−0.5 for independent samples: error ∝ 1/√N), and writes a
//! table, JSON and a PNG/SVG plot.
//!
//! The relative MSE is the mean over pixels and channels of (x − r)² / (r² + 0.01) (the
//! 0.01 keeps black pixels from dominating, as in Rousselle et al. 2011). When Strata renders
//! the reference itself, its own variance (known per pixel) is also reported, because the
//! measured MSE includes it: the reference should have many more samples than `--max-spp`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};
use serde::Serialize;

use super::common::{self, Progress, SceneArgs};
use super::names::enum_parser;
use super::plot::{Panel, Series};
use strata::accel::Backend;
use strata::film::Film;
use strata::fsutil;
use strata::image_io;
use strata::light::LightSampling;
use strata::render::RenderJob;
use strata::sampling::SamplerType;
use strata::stats;

#[derive(Debug, clap::Args)]
pub struct ConvergeArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Reference image (EXR with R,G,B of the scene's resolution). Default: render one.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Samples per pixel of the reference Strata renders when --reference is not given.
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u32).range(1..))]
    pub reference_spp: u32,
    /// Largest spp of the sweep (rounded down to a power of two).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=1 << 20))]
    pub max_spp: u32,
    /// Samplers to compare, comma-separated (default: the scene's).
    #[arg(long, value_delimiter = ',')]
    pub samplers: Vec<SamplerType>,
    /// Direct-light strategies to compare, comma-separated: area, solid-angle, bsdf, mis
    /// (default: the scene's). Every sampler is run with every strategy.
    #[arg(long, value_delimiter = ',', value_parser = enum_parser(&LightSampling::ALL))]
    pub strategies: Vec<LightSampling>,
    /// Write the report as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a log–log plot of RMSE against spp here (.png or .svg).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Ray-tracing backend.
    #[arg(long, value_parser = enum_parser(&Backend::ALL), default_value_t = Backend::Embree)]
    pub accel: Backend,
}

/// One render of the sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    pub sampler: String,
    pub strategy: String,
    pub spp: u32,
    pub rmse: f64,
    pub rel_mse: f64,
    pub seconds: f64,
}

/// The fitted convergence of one sampler.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    pub sampler: String,
    pub strategy: String,
    /// Slope of log RMSE against log spp (−0.5 for independent sampling).
    pub rmse_slope: f64,
    pub rmse_r_squared: f64,
    /// Slope of log relative MSE against log spp (−1 for independent sampling).
    pub rel_mse_slope: f64,
}

#[derive(Debug, Serialize)]
struct Report {
    scene: String,
    resolution: [u32; 2],
    reference: String,
    /// Mean over pixels and channels of the reference's own variance of the mean (only when
    /// Strata rendered it): a floor under every MSE below.
    reference_mse: Option<f64>,
    rows: Vec<Row>,
    fits: Vec<Fit>,
}

/// RMSE and relative MSE of `film` against `reference` (interleaved RGB).
pub fn errors(film: &Film, reference: &[[f32; 3]]) -> (f64, f64) {
    let (mut sq, mut rel) = (0.0, 0.0);
    for (p, r) in film.pixels.iter().zip(reference) {
        let x = p.estimate();
        for c in 0..3 {
            let (d, rc) = (x[c] - r[c] as f64, r[c] as f64);
            sq += d * d;
            rel += d * d / (rc * rc + 0.01);
        }
    }
    let n = 3.0 * film.pixels.len().max(1) as f64;
    ((sq / n).sqrt(), rel / n)
}

pub fn run(args: &ConvergeArgs) -> anyhow::Result<ExitCode> {
    let scene = common::load_scene(&args.scene)?;
    let outputs: Vec<PathBuf> = args.json.iter().chain(&args.plot).cloned().collect();
    if let Some(p) = &args.plot {
        super::plot::check_path(p)?;
    }
    common::check_outputs_any(&outputs)?;
    let scene_file = common::scene_file(&args.scene.scene);
    let inputs: Vec<&Path> = std::iter::once(scene_file.as_path()).chain(args.reference.as_deref()).collect();
    common::check_not_inputs(&outputs, &inputs)?;
    let base = scene.settings.clone();
    let path = scene.world.path.display().to_string();
    let mut renderer = common::renderer(scene, args.accel, args.scene.threads)?;
    let show = if args.scene.quiet { Progress::Quiet } else { Progress::Auto(args.scene.progress_every) };
    let (w, h) = (base.film.width, base.film.height);
    let stop = std::sync::atomic::AtomicBool::new(false);

    // The reference: a file, or an independent high-spp render.
    let (reference, reference_name, reference_mse) = match &args.reference {
        Some(path) => {
            let img = image_io::read_image(path).context("reading the reference")?;
            if (img.width, img.height) != (w, h) {
                bail!("{}: is {}x{}, the scene renders {w}x{h}", path.display(), img.width, img.height);
            }
            let rgb = img
                .rgb_pixels()
                .with_context(|| format!("{}: not usable as the reference", path.display()))?;
            (rgb, path.display().to_string(), None)
        }
        None => {
            let mut reference = base.clone();
            reference.film.spp = args.reference_spp;
            reference.film.seed = base.film.seed ^ 0xC0FF_EE00_D00D_F00D;
            renderer.set_settings(reference);
            let (film, _, _) = common::run_job(&renderer, &RenderJob::default(), show, "reference", &stop);
            let mse = film.pixels.iter().map(|p| p.mean_variance().iter().sum::<f64>()).sum::<f64>()
                / (3.0 * film.pixels.len().max(1) as f64);
            let rgb = film.pixels.iter().map(|p| p.estimate().map(|v| v as f32)).collect();
            (
                rgb,
                format!("rendered at {} spp ({}, independent seed)", args.reference_spp, base.film.sampler),
                Some(mse),
            )
        }
    };

    let samplers = if args.samplers.is_empty() { vec![base.film.sampler] } else { args.samplers.clone() };
    let mut counts = vec![1u32];
    while counts.last().unwrap() * 2 <= args.max_spp {
        counts.push(counts.last().unwrap() * 2);
    }
    let mut rows = Vec::new();
    let mut fits = Vec::new();
    let strategies =
        if args.strategies.is_empty() { vec![base.light_sampling] } else { args.strategies.clone() };
    let combos: Vec<(SamplerType, LightSampling)> =
        samplers.iter().flat_map(|&s| strategies.iter().map(move |&l| (s, l))).collect();
    for &(sampler, strategy) in &combos {
        let mut mine = Vec::new();
        for &spp in &counts {
            // Only the settings change between renders: the world and its acceleration
            // structure are built once.
            let mut settings = base.clone();
            settings.light_sampling = strategy;
            settings.film.spp = spp;
            settings.film.sampler = sampler;
            renderer.set_settings(settings);
            let label = format!("{sampler} {strategy} {spp} spp");
            let (film, _, time) = common::run_job(&renderer, &RenderJob::default(), show, &label, &stop);
            let (rmse, rel_mse) = errors(&film, &reference);
            let (sampler, strategy) = (sampler.to_string(), strategy.to_string());
            mine.push(Row { sampler, strategy, spp, rmse, rel_mse, seconds: time.as_secs_f64() });
        }
        let xs: Vec<f64> = mine.iter().map(|r| r.spp as f64).collect();
        let rmse: Vec<f64> = mine.iter().map(|r| r.rmse).collect();
        let rel: Vec<f64> = mine.iter().map(|r| r.rel_mse).collect();
        let a = stats::fit_loglog(&xs, &rmse);
        let b = stats::fit_loglog(&xs, &rel);
        fits.push(Fit {
            sampler: sampler.to_string(),
            strategy: strategy.to_string(),
            rmse_slope: a.as_ref().map_or(f64::NAN, |f| f.slope),
            rmse_r_squared: a.as_ref().map_or(f64::NAN, |f| f.r_squared),
            rel_mse_slope: b.as_ref().map_or(f64::NAN, |f| f.slope),
        });
        rows.extend(mine);
    }

    println!("scene      {path} ({w}x{h})");
    println!("reference  {reference_name}");
    println!(
        "{:<14} {:<12} {:>7} {:>12} {:>12} {:>9}",
        "sampler", "strategy", "spp", "rmse", "rel_mse", "seconds"
    );
    for r in &rows {
        println!(
            "{:<14} {:<12} {:>7} {:>12.4e} {:>12.4e} {:>9.3}",
            r.sampler, r.strategy, r.spp, r.rmse, r.rel_mse, r.seconds
        );
    }
    for f in &fits {
        println!(
            "{:<14} {:<12} RMSE slope {:+.3} (r² {:.3}), relative MSE slope {:+.3}",
            f.sampler, f.strategy, f.rmse_slope, f.rmse_r_squared, f.rel_mse_slope
        );
    }
    let report =
        Report { scene: path, resolution: [w, h], reference: reference_name, reference_mse, rows, fits };
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        fsutil::write_atomic(path, text.as_bytes())
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    if let Some(path) = &args.plot {
        plot(path, &report)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The log–log plot of RMSE against spp, one line per (sampler, strategy).
fn plot(path: &Path, report: &Report) -> anyhow::Result<()> {
    let series = report
        .fits
        .iter()
        .map(|fit| Series {
            label: format!("{} {} (slope {:+.2})", fit.sampler, fit.strategy, fit.rmse_slope),
            points: report
                .rows
                .iter()
                .filter(|r| r.sampler == fit.sampler && r.strategy == fit.strategy)
                .map(|r| (r.spp as f64, r.rmse))
                .collect(),
        })
        .collect();
    let panel = Panel {
        title: format!("RMSE against spp: {}", report.scene),
        x_desc: "samples per pixel".into(),
        y_desc: "RMSE against the reference".into(),
        series,
    };
    super::plot::write(path, &[panel], 1, (900, 650))
}
