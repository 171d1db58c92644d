//! `strata ab`: the A/B check of the two backends. Both render the same scene from the same
//! samples, so the images differ only where a ray is resolved differently; the paired render
//! and its noise model are [`strata::compare`].

use std::process::ExitCode;

use serde::Serialize;

use super::common::{self, SceneArgs};
use strata::accel::Backend;
use strata::compare::{self, Comparison};

#[derive(Debug, clap::Args)]
pub struct AbArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Print the figures as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Largest share of pixels allowed to differ beyond the noise of the paired per-sample
    /// differences, in percent (0 to 100).
    #[arg(long, default_value_t = compare::DEFAULT_TOLERANCE_PERCENT, value_parser = parse_percent, allow_negative_numbers = true)]
    pub tolerance: f64,
}

fn parse_percent(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=100.0).contains(&v) => Ok(v),
        _ => Err(format!("expected a percentage from 0 to 100, got '{s}'")),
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
    let (path, spp) = (scene.world.path.display().to_string(), scene.settings.film.spp);
    let embree = common::renderer(scene.clone(), Backend::Embree, args.scene.threads)?;
    let bvh = common::renderer(scene, Backend::Bvh, args.scene.threads)?;
    if !(args.scene.quiet || args.json) {
        eprintln!("rendering with embree and bvh from the same samples");
    }
    let paired = compare::render_paired(&embree, &bvh, &std::sync::atomic::AtomicU64::new(0))?;
    let comparison = compare::compare_paired(&paired);
    let times = paired.seconds;
    let agree = comparison.differing_pixels_percent <= args.tolerance;
    let report = Report {
        scene: path,
        spp,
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
