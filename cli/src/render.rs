//! `strata render`: render a scene to one or more image files: the whole frame or a crop
//! window, every sample or a sample-index range (for render farms, see docs/render-farm.md),
//! uniformly or adaptively, until done, a time limit, or Ctrl-C.

use std::ops::Range;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::{bail, Context};

use super::common::{self, Progress, SceneArgs};
use super::names::enum_parser;
use super::part;
use strata::accel::Backend;
use strata::film::{Aov, Film};
use strata::image_io;
use strata::render::{Adaptive, RenderJob, RenderStats, Renderer, Window};
use strata::scene::LoadedScene;

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output image(s); the format follows the extension. Repeat for several
    /// (e.g. -o out.exr -o out.png). Default: <scene folder name>.exr here (<stem>.exr for a .gltf/.glb).
    #[arg(short, long = "output")]
    pub outputs: Vec<PathBuf>,
    /// Ray-tracing backend.
    #[arg(long, value_parser = enum_parser(&Backend::ALL), default_value_t = Backend::Embree)]
    pub accel: Backend,
    /// Extra EXR layers, comma-separated: albedo, normal, depth, samples, variance, stderr,
    /// merge (what `strata merge` needs), or all.
    #[arg(long, value_delimiter = ',', value_parser = parse_aov)]
    pub aov: Vec<AovChoice>,
    /// Render only the pixel window [X0, X1) x [Y0, Y1) (pixels outside get no samples).
    #[arg(long, num_args = 4, value_names = ["X0", "Y0", "X1", "Y1"])]
    pub crop: Option<Vec<u32>>,
    /// Render only sample indices A..B of each pixel (of 0..spp): partial renders of the same
    /// scene and seed add up, with `strata merge`, to the full render.
    #[arg(long, value_parser = parse_range, value_name = "A..B")]
    pub sample_range: Option<Range<u32>>,
    /// Adaptive sampling: keep sampling each pixel until its relative standard error reaches
    /// E (or --max-spp).
    #[arg(long, value_name = "E", value_parser = parse_fraction)]
    pub target_error: Option<f64>,
    /// The most samples per pixel under --target-error (default: the scene's spp).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), requires = "target_error")]
    pub max_spp: Option<u32>,
    /// Pilot samples per pixel (and the least samples) under --target-error [default: 16, or
    /// --max-spp if smaller]; more than --max-spp is an error.
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..), requires = "target_error")]
    pub min_spp: Option<u32>,
    /// Brightness floor of the relative error under --target-error: pixels darker than this
    /// aim at an absolute error of E x floor.
    #[arg(long, default_value_t = 0.01, value_parser = parse_fraction, requires = "target_error")]
    pub error_floor: f64,
    /// Stop at the last whole pass before this time (e.g. 30s, 5m, 1.5h, 500ms).
    #[arg(long, value_parser = parse_duration, value_name = "TIME")]
    pub time_limit: Option<Duration>,
}

/// One `--aov` value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AovChoice {
    One(Aov),
    All,
}

fn parse_aov(s: &str) -> Result<AovChoice, String> {
    if s.eq_ignore_ascii_case("all") {
        return Ok(AovChoice::All);
    }
    s.parse().map(AovChoice::One).map_err(|e: strata::film::UnknownAov| e.to_string())
}

fn parse_range(s: &str) -> Result<Range<u32>, String> {
    let (a, b) = s.split_once("..").ok_or("expected A..B, e.g. 0..64")?;
    let a: u32 = a.trim().parse().map_err(|_| format!("bad start '{a}'"))?;
    let b: u32 = b.trim().parse().map_err(|_| format!("bad end '{b}'"))?;
    if a >= b {
        return Err(format!("empty range {a}..{b}"));
    }
    Ok(a..b)
}

fn parse_fraction(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive number, got '{s}'")),
    }
}

/// `30s`, `5m`, `1.5h`, `500ms`, or plain seconds.
pub fn parse_duration(s: &str) -> Result<Duration, String> {
    let t = s.trim();
    let (num, scale) = if let Some(n) = t.strip_suffix("ms") {
        (n, 1e-3)
    } else if let Some(n) = t.strip_suffix('s') {
        (n, 1.0)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 60.0)
    } else if let Some(n) = t.strip_suffix('h') {
        (n, 3600.0)
    } else {
        (t, 1.0)
    };
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v * scale < 1e9 => Ok(Duration::from_secs_f64(v * scale)),
        _ => Err(format!("expected a time such as 30s, 5m or 1.5h, got '{s}'")),
    }
}

/// Set by Ctrl-C (SIGINT), SIGTERM or SIGHUP (Slurm's time limit sends SIGTERM); a second
/// signal exits at once.
static STOP: AtomicBool = AtomicBool::new(false);

/// Validated job settings and the AOVs to write; under adaptive sampling the scene's spp
/// becomes `--max-spp`.
fn job(args: &RenderArgs, scene: &mut LoadedScene) -> anyhow::Result<(RenderJob, Vec<Aov>)> {
    if args.target_error.is_some() {
        if let Some(max) = args.max_spp {
            scene.settings.film.spp = max;
        }
    }
    let f = scene.settings.film;
    let spp = f.spp;
    let mut job = RenderJob::default();
    let (w, h) = (f.width, f.height);
    if let Some(c) = &args.crop {
        let win = Window { x0: c[0], y0: c[1], x1: c[2], y1: c[3] };
        if win.x0 >= win.x1 || win.y0 >= win.y1 || win.x1 > w || win.y1 > h {
            bail!(
                "--crop {} {} {} {}: need X0 < X1 <= {w} and Y0 < Y1 <= {h} (the film is {w}x{h})",
                c[0],
                c[1],
                c[2],
                c[3]
            );
        }
        job.crop = Some(win);
    }
    if let Some(r) = &args.sample_range {
        if r.end > spp {
            bail!(
                "--sample-range {}..{}: the scene has {spp} samples per pixel (indices 0..{spp})",
                r.start,
                r.end
            );
        }
        job.sample_range = Some(r.clone());
    }
    if let Some(target) = args.target_error {
        let min_spp = match args.min_spp {
            Some(m) if m > spp => bail!("--min-spp {m} is more than --max-spp {spp}"),
            Some(m) => m,
            None => 16.min(spp),
        };
        job.adaptive = Some(Adaptive { target, floor: args.error_floor, min_spp });
    }
    job.time_limit = args.time_limit;
    let mut aovs = Vec::new();
    for a in &args.aov {
        match a {
            AovChoice::All => aovs.extend(Aov::ALL),
            AovChoice::One(a) => aovs.push(*a),
        }
    }
    if job.crop.is_some() || job.sample_range.is_some() {
        aovs.push(Aov::Merge);
    }
    if job.adaptive.is_some() {
        aovs.push(Aov::Samples);
    }
    job.first_hit_aovs = Aov::needs_first_hit(&aovs);
    Ok((job, aovs))
}

/// The `strata:*` EXR attributes: what the file holds (`strata:holds`, and the same as
/// `strata:sample_range` and `strata:crop`) and what it was rendered from (the identity keys of
/// [`part::IDENTITY`], which `strata merge` requires to agree). `inputs` is
/// [`part::input_hash`] of the scene, taken before rendering.
fn attributes(
    renderer: &Renderer,
    job: &RenderJob,
    stats: &RenderStats,
    inputs: &str,
    accel: Backend,
) -> Vec<(String, String)> {
    let s = renderer.settings();
    let f = &s.film;
    let (w, h) = (f.width, f.height);
    let crop = job.crop.unwrap_or(Window { x0: 0, y0: 0, x1: w, y1: h });
    let range = (stats.range_start, stats.range_start + stats.spp_done);
    let holds = part::Block { samples: range, window: [crop.x0, crop.y0, crop.x1, crop.y1] };
    let clamp = s.clamp.map_or("none".to_string(), |c| c.to_string());
    let settings = format!(
        "integrator={} light_sampling={} max_depth={} rr_depth={} clamp={clamp} ao_distance={} accel={accel}",
        s.integrator, s.light_sampling, s.max_depth, s.rr_depth, s.ao_distance
    );
    let mut a = vec![
        ("strata:spp", stats.spp_done.to_string()),
        ("strata:holds", part::format_holds(&[holds])),
        ("strata:sample_range", format!("{}..{}", range.0, range.1)),
        ("strata:crop", format!("{} {} {} {}", crop.x0, crop.y0, crop.x1, crop.y1)),
        ("strata:target_spp", f.spp.to_string()),
        ("strata:resolution", format!("{w}x{h}")),
        ("strata:seed", f.seed.to_string()),
        ("strata:sampler", f.sampler.to_string()),
        ("strata:settings", settings),
        ("strata:version", env!("CARGO_PKG_VERSION").to_string()),
        ("strata:inputs", inputs.to_string()),
        ("strata:complete", stats.complete.to_string()),
        ("strata:invalid_samples", stats.invalid_samples.to_string()),
        ("strata:scene", renderer.world().path.display().to_string()),
    ];
    if let Some(ad) = job.adaptive {
        a.push((
            "strata:adaptive",
            format!("target={} floor={} min_spp={}", ad.target, ad.floor, ad.min_spp),
        ));
    }
    a.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

pub fn run(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let mut scene = common::load_scene(&args.scene)?;
    let (job, aovs) = job(args, &mut scene)?;
    let inputs = part::input_hash(&scene.world)?;
    let f = &scene.settings.film;
    common::check_memory(
        strata::film::peak_bytes(
            f.width,
            f.height,
            job.adaptive.is_some(),
            job.first_hit_aovs,
            Film::channel_count(&aovs),
        ),
        &format!(
            "a {}x{} film ({} B of statistics per pixel)",
            f.width,
            f.height,
            strata::film::BYTES_PER_PIXEL
        ),
    )?;
    let outputs = if args.outputs.is_empty() {
        // A scene folder's name, or a glTF file's stem (`model.glb` -> `model.exr`).
        let path = &scene.world.path;
        let name = if strata::scene::gltf_scene::is_gltf(path) {
            path.file_stem()
        } else {
            path.parent().and_then(|p| p.file_name())
        };
        let name = name
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| "render".into());
        vec![PathBuf::from(format!("{name}.exr"))]
    } else {
        args.outputs.clone()
    };
    common::check_outputs(&outputs)?;
    common::check_not_inputs(&outputs, &[&common::scene_file(&args.scene.scene)])?;
    // Ctrl-C / SIGTERM / SIGHUP: finish at the last whole pass and write it; a second one
    // exits at once.
    ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    })
    .context("cannot install the Ctrl-C handler")?;
    let renderer = common::renderer(scene, args.accel, args.scene.threads)?;
    let show = if args.scene.quiet { Progress::Quiet } else { Progress::Auto(args.scene.progress_every) };
    let (film, stats, time) = common::run_job(&renderer, &job, show, "render", &STOP);
    let interrupted = STOP.load(Ordering::SeqCst);
    if stats.spp_done == 0 {
        bail!(
            "{} before the first pass finished; no image written",
            if interrupted { "interrupted" } else { "time limit reached" }
        );
    }
    let image = film.to_image_with(&aovs);
    let attrs = attributes(&renderer, &job, &stats, &inputs, args.accel);
    for out in &outputs {
        image_io::write_image_with(out, &image, &attrs)?;
    }
    if stats.invalid_samples > 0 {
        eprintln!(
            "strata: warning: {} of {} samples were NaN or infinite and were left out of the image",
            stats.invalid_samples, stats.samples
        );
    }
    let (mean, _) = film.mean();
    let spp_text = match job.adaptive {
        Some(_) => {
            let area = job.crop.map_or(film.pixels.len() as u64, |w| w.area());
            format!(
                "adaptive {:.1} spp mean of max {} (+{} pilot)",
                stats.samples as f64 / area.max(1) as f64,
                renderer.settings().film.spp,
                job.adaptive.map_or(0, |a| a.min_spp)
            )
        }
        None => format!("{} spp", stats.spp_done),
    };
    println!(
        "rendered {} ({}x{}, {spp_text}, {}, {} threads) in {:.2} s (+{:.2} s build): {}samples/s, mean {:.5} -> {}",
        renderer.world().path.display(),
        renderer.settings().film.width,
        renderer.settings().film.height,
        args.accel,
        renderer.threads(),
        time.as_secs_f64(),
        renderer.build_time().as_secs_f64(),
        common::rate(stats.samples, time),
        mean,
        outputs.iter().map(|o| o.display().to_string()).collect::<Vec<_>>().join(", ")
    );
    if let Some(peak) = common::peak_resident_bytes() {
        // After the image is written: the peak of the whole run but its exit.
        println!("peak resident memory {:.1} MB", peak as f64 / 1e6);
    }
    if !stats.complete {
        let why = if interrupted { "interrupted" } else { "time limit reached" };
        println!(
            "{why}: the image holds sample indices {}..{} ({} spp) of {}",
            stats.range_start,
            stats.range_start + stats.spp_done,
            stats.spp_done,
            job.sample_range.as_ref().map_or(format!("0..{}", renderer.settings().film.spp), |r| format!(
                "{}..{}",
                r.start, r.end
            ))
        );
    }
    Ok(if interrupted { ExitCode::from(130) } else { ExitCode::SUCCESS })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_durations_and_ranges() {
        assert_eq!(parse_duration("30s"), Ok(Duration::from_secs(30)));
        assert_eq!(parse_duration("2m"), Ok(Duration::from_secs(120)));
        assert_eq!(parse_duration("500ms"), Ok(Duration::from_millis(500)));
        assert_eq!(parse_duration("1.5h"), Ok(Duration::from_secs(5400)));
        assert!(parse_duration("-1s").is_err() && parse_duration("soon").is_err());
        assert_eq!(parse_range("0..64"), Ok(0..64));
        assert!(parse_range("5..5").is_err() && parse_range("7").is_err());
    }
}
