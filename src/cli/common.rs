//! Pieces shared by the commands: loading and overriding a scene, building the backend, the
//! thread pool, progress display, and checking output paths before a long render.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};

use crate::accel::{self, Accel, Backend};
use crate::film::Film;
use crate::integrator::{Integrator, IntegratorType};
use crate::light::LightSampling;
use crate::render::{self, RenderOptions, RenderStats};
use crate::sampling::SamplerType;
use crate::scene::{self, Scene};

/// Flags every rendering command takes.
#[derive(Debug, Clone, clap::Args)]
pub struct SceneArgs {
    /// The scene file (TOML), e.g. scenes/cornell-box/scene.toml, or its folder.
    pub scene: PathBuf,
    /// Samples per pixel (overrides the scene's film.spp).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Random seed (overrides the scene's film.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Sample generator: independent, stratified, lhs, sobol, sobol-global, halton
    /// (overrides film.sampler).
    #[arg(long)]
    pub sampler: Option<SamplerType>,
    /// Integrator: path (global illumination), direct (soft shadows only) or ao
    /// (overrides render.integrator).
    #[arg(long, value_enum)]
    pub integrator: Option<IntegratorType>,
    /// Direct-light estimator (overrides render.light_sampling).
    #[arg(long, value_enum)]
    pub light_sampling: Option<LightSampling>,
    /// Clamp each sample's radiance to at most this per channel (biased; off by default).
    #[arg(long, value_parser = parse_positive)]
    pub clamp: Option<f32>,
    /// Render threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// Maximum path segments, camera ray = 1 (overrides render.max_depth).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub max_depth: Option<u32>,
    /// Image size as WIDTHxHEIGHT (overrides film.resolution).
    #[arg(long, value_parser = parse_resolution)]
    pub resolution: Option<(u32, u32)>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

fn parse_positive(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a positive number")),
    }
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or("expected WIDTHxHEIGHT, e.g. 640x480")?;
    let w: u32 = w.trim().parse().map_err(|_| format!("bad width '{w}'"))?;
    let h: u32 = h.trim().parse().map_err(|_| format!("bad height '{h}'"))?;
    if w == 0 || h == 0 || w > 1 << 15 || h > 1 << 15 {
        return Err("each side must be between 1 and 32768".into());
    }
    Ok((w, h))
}

/// The scene file for `path`, accepting a scene folder too.
pub fn scene_file(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.join("scene.toml")
    } else {
        path.to_path_buf()
    }
}

/// Loads the scene and applies the command-line overrides.
pub fn load_scene(args: &SceneArgs) -> anyhow::Result<Scene> {
    let mut scene = scene::load(&scene_file(&args.scene))?;
    if let Some(spp) = args.spp {
        scene.film.spp = spp;
    }
    if let Some(seed) = args.seed {
        scene.film.seed = seed;
    }
    if let Some(i) = args.integrator {
        scene.integrator = i;
    }
    if let Some(c) = args.clamp {
        scene.clamp = Some(c);
    }
    if let Some(l) = args.light_sampling {
        scene.light_sampling = l;
    }
    if let Some(s) = args.sampler {
        scene.film.sampler = s;
    }
    if let Some(d) = args.max_depth {
        scene.max_depth = d;
    }
    if let Some((w, h)) = args.resolution {
        scene.film.width = w;
        scene.film.height = h;
        scene.camera = scene.camera.resized(w, h);
    }
    Ok(scene)
}

/// A rayon pool of `threads` workers (default: all cores), each with flush-to-zero set.
pub fn thread_pool(threads: Option<u32>) -> anyhow::Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new().start_handler(|_| accel::embree::enable_flush_to_zero());
    if let Some(n) = threads {
        b = b.num_threads(n as usize);
    }
    b.build().context("cannot start the render threads")
}

/// Builds the acceleration structure, timing it.
pub fn build_accel(backend: Backend, scene: &Scene) -> anyhow::Result<(Box<dyn Accel>, Duration)> {
    let start = Instant::now();
    let accel = accel::build(backend, &scene.geometry).with_context(|| {
        format!("{}: building the {backend} acceleration structure", scene.path.display())
    })?;
    Ok((accel, start.elapsed()))
}

/// Renders with a progress bar on a terminal (unless `quiet`), returning the film, the counts
/// and the render time.
pub fn render_with_progress(
    scene: &Scene,
    accel: &dyn Accel,
    pool: &rayon::ThreadPool,
    quiet: bool,
    label: &str,
) -> (Film, RenderStats, Duration) {
    let integrator = Integrator::for_scene(scene);
    let options = RenderOptions { spp: scene.film.spp, seed: scene.film.seed, sampler: scene.film.sampler };
    let total = scene.film.width as u64 * scene.film.height as u64 * options.spp as u64;
    let progress = AtomicU64::new(0);
    let show = !quiet && std::io::stderr().is_terminal();
    let start = Instant::now();
    let done = std::sync::atomic::AtomicBool::new(false);
    let result = std::thread::scope(|s| {
        let watcher = show.then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{prefix} [{bar:40}] {percent:>3}%  {per_sec} samples  ETA {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            let (bar_ref, progress, done) = (bar.clone(), &progress, &done);
            s.spawn(move || {
                while !done.load(Ordering::Relaxed) {
                    bar_ref.set_position(progress.load(Ordering::Relaxed));
                    std::thread::sleep(Duration::from_millis(100));
                }
                bar_ref.finish_and_clear();
            });
            bar
        });
        let r = pool.install(|| render::render(scene, accel, &integrator, &options, &progress));
        done.store(true, Ordering::Relaxed);
        drop(watcher);
        r
    });
    (result.0, result.1, start.elapsed())
}

/// Checks that each output can be written (extension known, folder exists and is writable)
/// before any rendering starts.
pub fn check_outputs(outputs: &[PathBuf]) -> anyhow::Result<()> {
    for out in outputs {
        let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("exr" | "png" | "jpg" | "jpeg" | "hdr" | "tif" | "tiff" | "pfm")) {
            bail!("{}: unsupported output extension (use .exr, .png, .jpg, .hdr or .tif)", out.display());
        }
        let dir = match out.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        if !dir.is_dir() {
            bail!("{}: the folder {} does not exist (create it first)", out.display(), dir.display());
        }
        if out.is_dir() {
            bail!("{}: is a folder, not an image file", out.display());
        }
        let probe = dir.join(format!(".strata-probe-{}", std::process::id()));
        std::fs::write(&probe, b"")
            .with_context(|| format!("{}: cannot write in {}", out.display(), dir.display()))?;
        let _ = std::fs::remove_file(&probe);
    }
    Ok(())
}

/// A human-readable rate.
pub fn rate(count: u64, time: Duration) -> String {
    let r = count as f64 / time.as_secs_f64().max(1e-9);
    if r >= 1e6 {
        format!("{:.2} M", r / 1e6)
    } else if r >= 1e3 {
        format!("{:.1} k", r / 1e3)
    } else {
        format!("{r:.0} ")
    }
}
