//! Pieces shared by the commands: loading and overriding a scene, building the renderer,
//! progress display, and checking output paths before a long render.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};

use strata::accel::Backend;
use strata::film::Film;
use strata::fsutil;
use strata::integrator::IntegratorType;
use strata::integrator::MAX_DEPTH_LIMIT;
use strata::light::{LightSampling, LightSelection};
use strata::render::{RenderJob, RenderPath, RenderStats, Renderer};
use strata::sampling::SamplerType;
use strata::scene::{self, LoadedScene};

use super::names::enum_parser;

/// Flags every rendering command takes.
#[derive(Debug, Clone, clap::Args)]
pub struct SceneArgs {
    /// The scene file (TOML), e.g. scenes/cornell-box/scene.toml, or its folder, or a glTF file
    /// (.gltf/.glb) to render with its own camera and lights.
    pub scene: PathBuf,
    /// Samples per pixel (overrides the scene's film.spp).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: Option<u32>,
    /// Random seed (overrides the scene's film.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Sample generator: independent, stratified, lhs, sobol, sobol-global, halton
    /// (overrides film.sampler).
    #[arg(long, value_parser = clap::value_parser!(SamplerType))]
    pub sampler: Option<SamplerType>,
    /// Integrator: path (global illumination), direct (soft shadows only) or ao
    /// (overrides render.integrator).
    #[arg(long, value_parser = enum_parser(&IntegratorType::ALL))]
    pub integrator: Option<IntegratorType>,
    /// Direct-light estimator (overrides render.light_sampling).
    #[arg(long, value_parser = enum_parser(&LightSampling::ALL))]
    pub light_sampling: Option<LightSampling>,
    /// How paths are traced: auto (packets with Embree, scalar with bvh), scalar or packet
    /// (overrides render.path).
    #[arg(long, value_parser = enum_parser(&RenderPath::ALL))]
    pub render_path: Option<RenderPath>,
    /// How each shading point chooses a light: auto, power, uniform or tree (the light BVH)
    /// (overrides render.light_selection).
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(LightSelection::NAMES))]
    pub light_selection: Option<String>,
    /// Clamp each sample's radiance to at most this per channel (biased; off by default).
    #[arg(long, value_parser = parse_positive)]
    pub clamp: Option<f64>,
    /// Render threads (default: all cores).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// Maximum path segments, camera ray = 1 (overrides render.max_depth).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=MAX_DEPTH_LIMIT as i64))]
    pub max_depth: Option<u32>,
    /// The first path segment Russian roulette may end: 2 = from the first bounce on
    /// (overrides render.rr_depth; default 6, Mitsuba 3's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..=MAX_DEPTH_LIMIT as i64))]
    pub rr_depth: Option<u32>,
    /// Image size as WIDTHxHEIGHT (overrides film.resolution).
    #[arg(long, value_parser = parse_resolution)]
    pub resolution: Option<(u32, u32)>,
    /// glTF file only: when the shutter opens, in seconds of the file's animations (default 0).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_finite, conflicts_with = "frame", help_heading = "glTF animation")]
    pub time: Option<f64>,
    /// glTF file only: when the shutter opens, as a frame number at --fps.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_finite, requires = "fps", help_heading = "glTF animation")]
    pub frame: Option<f64>,
    /// glTF file only: frames per second for --frame and --shutter-frames (default 24).
    #[arg(long, value_parser = parse_positive, help_heading = "glTF animation")]
    pub fps: Option<f64>,
    /// glTF file only: how long the shutter is open, in frames (default 0.5).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_finite, conflicts_with = "shutter_seconds", help_heading = "glTF animation")]
    pub shutter_frames: Option<f64>,
    /// glTF file only: how long the shutter is open, in seconds.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_finite, help_heading = "glTF animation")]
    pub shutter_seconds: Option<f64>,
    /// glTF file only: play only the animation NAME (as `strata info` lists them; default all at once).
    #[arg(long, value_name = "NAME", help_heading = "glTF animation")]
    pub animation: Option<String>,
    /// No progress output at all (bar on a terminal, periodic lines otherwise).
    #[arg(long, short)]
    pub quiet: bool,
    /// Seconds between plain progress lines when stderr is not a terminal.
    #[arg(long, default_value_t = 10.0, value_parser = parse_positive)]
    pub progress_every: f64,
}

fn parse_positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive number, got '{s}'")),
    }
}

fn parse_finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("expected a finite number, got '{s}'")),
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

/// Loads the scene and applies the command-line overrides to its settings.
pub fn load_scene(args: &SceneArgs) -> anyhow::Result<LoadedScene> {
    let file = scene_file(&args.scene);
    let window = scene::gltf_scene::FrameWindow {
        time: args.time,
        frame: args.frame,
        fps: args.fps,
        shutter_frames: args.shutter_frames,
        shutter_seconds: args.shutter_seconds,
        animation: args.animation.clone(),
    };
    let mut scene = if window == scene::gltf_scene::FrameWindow::default() {
        scene::load(&file)?
    } else if scene::gltf_scene::is_gltf(&file) {
        scene::gltf_scene::load_at(&file, &window)?
    } else {
        bail!(
            "{}: --time, --frame, --fps, --shutter-frames, --shutter-seconds and --animation are for a glTF file (in a TOML scene, give them as keys of its gltf shape)",
            file.display()
        );
    };
    for w in &scene.warnings {
        eprintln!("strata: warning: {w}");
    }
    let s = &mut scene.settings;
    if let Some(spp) = args.spp {
        s.film.spp = spp;
    }
    if let Some(seed) = args.seed {
        s.film.seed = seed;
    }
    if let Some(i) = args.integrator {
        s.integrator = i;
    }
    if let Some(c) = args.clamp {
        s.clamp = Some(c as f32);
    }
    if let Some(l) = args.light_sampling {
        s.light_sampling = l;
    }
    if let Some(p) = args.render_path {
        s.render_path = p;
    }
    // clap admits only LightSelection::NAMES, which all resolve.
    let rule =
        args.light_selection.as_deref().and_then(|n| LightSelection::resolve(n, &scene.world.lights.lights));
    if let Some(rule) = rule {
        scene.set_light_selection(rule);
    }
    let s = &mut scene.settings;
    if let Some(sm) = args.sampler {
        s.film.sampler = sm;
    }
    if let Some(d) = args.max_depth {
        s.max_depth = d;
    }
    if let Some(d) = args.rr_depth {
        s.rr_depth = d;
    }
    if let Some((w, h)) = args.resolution {
        scene.set_resolution(w, h);
    }
    Ok(scene)
}

/// Refuses work that needs more memory than the machine has available (`MemAvailable` in
/// `/proc/meminfo`; no check where that cannot be read), before anything is allocated:
/// an allocation that fails aborts the process instead of reporting an error.
pub fn check_memory(need: u64, what: &str) -> anyhow::Result<()> {
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    if let Some(available) = available_memory() {
        if need > available {
            bail!(
                "{what} needs about {:.1} GiB of memory, but this machine has {:.1} GiB available",
                gib(need),
                gib(available)
            );
        }
    }
    Ok(())
}

/// `MemAvailable` from `/proc/meminfo`, in bytes.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The renderer for `scene` on `backend` with `threads` render threads (default: all cores):
/// the acceleration structure is built here (`Renderer::build_time` says how long it took).
pub fn renderer(scene: LoadedScene, backend: Backend, threads: Option<u32>) -> anyhow::Result<Renderer> {
    let path = scene.world.path.display().to_string();
    Renderer::new(scene.world, scene.settings, backend, threads.map(|n| n as usize))
        .with_context(|| path.to_string())
}

/// How to show progress.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress {
    Quiet,
    /// A bar on a terminal; otherwise a plain line every this many seconds.
    Auto(f64),
}

/// Runs `job` on `pool`, showing progress: an `indicatif` bar with samples/s and ETA when
/// stderr is a terminal, plain periodic lines when it is not. `stop` ends the render at the
/// last whole pass.
pub fn run_job(
    renderer: &Renderer,
    job: &RenderJob,
    show: Progress,
    label: &str,
    stop: &AtomicBool,
) -> (Film, RenderStats, Duration) {
    let film = &renderer.settings().film;
    let area = job.crop.map_or(film.width as u64 * film.height as u64, |w| w.area());
    let range = job.sample_range.clone().unwrap_or(0..film.spp);
    let pilot = job.adaptive.map_or(0, |a| a.min_spp as u64);
    let total = area * (range.end - range.start) as u64 + area * pilot;
    let progress = AtomicU64::new(0);
    let start = Instant::now();
    let done = AtomicBool::new(false);
    let result = std::thread::scope(|s| {
        if let Progress::Auto(every) = show {
            let (progress, done) = (&progress, &done);
            let limit = job.time_limit;
            if std::io::stderr().is_terminal() {
                let bar = indicatif::ProgressBar::new(total);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{prefix} [{bar:40}] {percent:>3}%  {per_sec} samples  ETA {eta}",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                bar.set_prefix(label.to_string());
                s.spawn(move || {
                    while !done.load(Ordering::Relaxed) {
                        bar.set_position(progress.load(Ordering::Relaxed));
                        std::thread::sleep(Duration::from_millis(100));
                    }
                    bar.finish_and_clear();
                });
            } else {
                let label = label.to_string();
                s.spawn(move || {
                    let mut last = Instant::now();
                    while !done.load(Ordering::Relaxed) {
                        std::thread::sleep(Duration::from_millis(50));
                        if last.elapsed().as_secs_f64() < every {
                            continue;
                        }
                        last = Instant::now();
                        let n = progress.load(Ordering::Relaxed);
                        let t = start.elapsed();
                        let per = n as f64 / t.as_secs_f64().max(1e-9);
                        let mut eta = (total.saturating_sub(n)) as f64 / per.max(1e-9);
                        if let Some(l) = limit {
                            eta = eta.min(l.saturating_sub(t).as_secs_f64());
                        }
                        eprintln!(
                            "{label}: {:5.1}%  {n} samples  {}samples/s  ETA {:.0} s",
                            100.0 * n as f64 / total.max(1) as f64,
                            rate(n, t),
                            eta
                        );
                    }
                });
            }
        }
        let r = renderer.render_job(job, &progress, stop);
        done.store(true, Ordering::Relaxed);
        r
    });
    (result.0, result.1, start.elapsed())
}

/// Checks that each output can be written (extension known, and [`check_outputs_any`])
/// before any rendering starts.
pub fn check_outputs(outputs: &[PathBuf]) -> anyhow::Result<()> {
    for out in outputs {
        let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("exr" | "png" | "jpg" | "jpeg" | "hdr" | "tif" | "tiff" | "pfm")) {
            bail!("{}: unsupported output extension (use .exr, .png, .jpg, .hdr or .tif)", out.display());
        }
    }
    check_outputs_any(outputs)
}

/// Checks that each output (any file type) can be replaced safely, before any work starts:
/// its folder exists, it is not write-protected, its name fits the filesystem, and the
/// temporary file of the atomic write can be created next to it ([`fsutil::check_output`]).
pub fn check_outputs_any(outputs: &[PathBuf]) -> anyhow::Result<()> {
    for out in outputs {
        fsutil::check_output(out).with_context(|| format!("{}: cannot write", out.display()))?;
    }
    Ok(())
}

/// Refuses an output that is one of the inputs: one of `inputs`, or any file read so far (the
/// scene, its meshes and images: [`fsutil::is_input`]), compared by canonical path and by
/// device and inode (so symbolic and hard links are caught), and two outputs that are one file.
/// Call it after the inputs are loaded, before any work.
pub fn check_not_inputs(outputs: &[PathBuf], inputs: &[&Path]) -> anyhow::Result<()> {
    for (i, out) in outputs.iter().enumerate() {
        let input = inputs.iter().find(|p| fsutil::same_file(out, p)).map(|p| p.to_path_buf());
        if let Some(input) = input.or_else(|| fsutil::is_input(out)) {
            bail!(
                "{}: is the input {}; refusing to overwrite it (choose another output)",
                out.display(),
                input.display()
            );
        }
        let same = |o: &&PathBuf| fsutil::same_file(out, o) || canonical_target(o) == canonical_target(out);
        if let Some(other) = outputs[..i].iter().find(same) {
            bail!("{}: is also given as output {}", out.display(), other.display());
        }
    }
    Ok(())
}

/// The canonical path `out` will have once written (its folder canonicalized).
fn canonical_target(out: &Path) -> Option<PathBuf> {
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Some(std::fs::canonicalize(dir).ok()?.join(out.file_name()?))
}

/// This process's peak resident memory so far, in bytes (`VmHWM` of `/proc/self/status`, the
/// kernel's high-water mark); `None` where there is no such file.
pub fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let kib: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .strip_suffix("kB")?
        .trim()
        .parse()
        .ok()?;
    Some(kib * 1024)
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
