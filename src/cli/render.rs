//! `strata render`: render a scene to one or more image files.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;

use super::common::{self, SceneArgs};
use crate::accel::Backend;
use crate::image_io;

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output image(s); the format follows the extension. Repeat for several
    /// (e.g. -o out.exr -o out.png). Default: <scene folder name>.exr here.
    #[arg(short, long = "output")]
    pub outputs: Vec<PathBuf>,
    /// Ray-tracing backend.
    #[arg(long, value_enum, default_value_t = Backend::Embree)]
    pub accel: Backend,
}

pub fn run(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let scene = common::load_scene(&args.scene)?;
    let outputs = if args.outputs.is_empty() {
        let name = scene
            .path
            .parent()
            .and_then(|p| p.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| "render".into());
        vec![PathBuf::from(format!("{name}.exr"))]
    } else {
        args.outputs.clone()
    };
    common::check_outputs(&outputs)?;
    let pool = common::thread_pool(args.scene.threads)?;
    let (accel, build_time) = common::build_accel(args.accel, &scene)?;
    let (film, stats, time) =
        common::render_with_progress(&scene, accel.as_ref(), &pool, args.scene.quiet, "render");
    let image = film.to_image();
    for out in &outputs {
        image_io::write_image(out, &image).with_context(|| format!("writing {}", out.display()))?;
    }
    if stats.invalid_samples > 0 {
        eprintln!(
            "strata: warning: {} of {} samples were NaN or infinite and were left out",
            stats.invalid_samples, stats.samples
        );
    }
    let (mean, _) = film.mean();
    println!(
        "rendered {} ({}x{}, {} spp, {}, {} threads) in {:.2} s (+{:.2} s build): {}samples/s, mean {:.5} -> {}",
        scene.path.display(),
        scene.film.width,
        scene.film.height,
        scene.film.spp,
        args.accel,
        pool.current_num_threads(),
        time.as_secs_f64(),
        build_time.as_secs_f64(),
        common::rate(stats.samples, time),
        mean,
        outputs.iter().map(|o| o.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    Ok(ExitCode::SUCCESS)
}
