//! `strata ab`: the A/B check of the two backends. Both render the same scene from the same
//! samples, so the images differ only where a ray is resolved differently; a pixel "differs
//! beyond noise" when some channel's difference exceeds 4 standard errors of the difference
//! (plus a small absolute floor for noise-free pixels).

use std::process::ExitCode;

use serde::Serialize;

use super::common::{self, SceneArgs};
use crate::accel::Backend;
use crate::film::Film;

#[derive(Debug, clap::Args)]
pub struct AbArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Print the figures as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Largest share of pixels allowed to differ beyond noise, in percent (0 to 100).
    #[arg(long, default_value_t = 0.5, value_parser = parse_percent, allow_negative_numbers = true)]
    pub tolerance: f64,
}

fn parse_percent(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=100.0).contains(&v) => Ok(v),
        _ => Err(format!("expected a percentage from 0 to 100, got '{s}'")),
    }
}

/// The comparison of two films.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Comparison {
    pub rmse: f64,
    pub max_abs_diff: f64,
    /// Percentage of pixels differing by more than their noise.
    pub differing_pixels_percent: f64,
    pub mean_a: f64,
    pub mean_b: f64,
}

/// Compares two films of the same size (see the module doc for the noise rule).
pub fn compare(a: &Film, b: &Film) -> Comparison {
    assert_eq!((a.width, a.height), (b.width, b.height), "films of different sizes");
    let mut sq = 0.0;
    let mut max = 0.0f64;
    let mut differing = 0usize;
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        let (va, vb) = (pa.mean_variance(), pb.mean_variance());
        let mut beyond = false;
        for c in 0..3 {
            let d = (pa.mean[c] - pb.mean[c]).abs();
            sq += d * d;
            max = max.max(d);
            let sigma = (va[c] + vb[c]).sqrt();
            if d > 4.0 * sigma + 1e-4 * (1.0 + pa.mean[c].abs()) {
                beyond = true;
            }
        }
        differing += beyond as usize;
    }
    let n = a.pixels.len().max(1) as f64;
    Comparison {
        rmse: (sq / (3.0 * n)).sqrt(),
        max_abs_diff: max,
        differing_pixels_percent: 100.0 * differing as f64 / n,
        mean_a: a.mean().0,
        mean_b: b.mean().0,
    }
}

#[derive(Serialize)]
struct Report {
    scene: String,
    spp: u32,
    #[serde(flatten)]
    comparison: Comparison,
    embree_seconds: f64,
    bvh_seconds: f64,
    time_ratio_embree_over_bvh: f64,
    agree: bool,
}

pub fn run(args: &AbArgs) -> anyhow::Result<ExitCode> {
    let scene = common::load_scene(&args.scene)?;
    let pool = common::thread_pool(args.scene.threads)?;
    let mut films = Vec::new();
    let mut times = Vec::new();
    for backend in [Backend::Embree, Backend::Bvh] {
        let (accel, _build) = common::build_accel(backend, &scene)?;
        let quiet = args.scene.quiet || args.json;
        let (film, _stats, time) =
            common::render_with_progress(&scene, accel.as_ref(), &pool, quiet, &backend.to_string());
        films.push(film);
        times.push(time.as_secs_f64());
    }
    let comparison = compare(&films[0], &films[1]);
    let agree = comparison.differing_pixels_percent <= args.tolerance;
    let report = Report {
        scene: scene.path.display().to_string(),
        spp: scene.film.spp,
        comparison: comparison.clone(),
        embree_seconds: times[0],
        bvh_seconds: times[1],
        time_ratio_embree_over_bvh: times[0] / times[1].max(1e-9),
        agree,
    };
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        println!("scene           {} ({} spp)", report.scene, report.spp);
        println!("rmse            {:.3e}", comparison.rmse);
        println!("max |diff|      {:.3e}", comparison.max_abs_diff);
        println!(
            "beyond noise    {:.3}% of pixels (tolerance {}%)",
            comparison.differing_pixels_percent, args.tolerance
        );
        println!("means           embree {:.5}, bvh {:.5}", comparison.mean_a, comparison.mean_b);
        println!(
            "time            embree {:.2} s, bvh {:.2} s, ratio embree/bvh {:.2}",
            times[0], times[1], report.time_ratio_embree_over_bvh
        );
        println!("{}", if agree { "AGREE" } else { "DISAGREE" });
    }
    Ok(if agree { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
