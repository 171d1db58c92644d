//! The renderer: splits the film into tiles, renders them in parallel with rayon, and
//! accumulates each pixel's samples in order, so the image depends only on the scene and the
//! seed — never on the thread count or tile scheduling (pbrt-v4 §1.3.4, `RenderCPU`).

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glam::{UVec2, Vec2};
use rayon::prelude::*;

use crate::accel::Accel;
use crate::film::{self, AovStats, Film, PixelStats};
use crate::integrator::{Integrator, PathSample};
use crate::sampling::{Sampler, SamplerConfig, SamplerKind, SamplerType};
use crate::scene::Scene;

/// Tile edge in pixels.
pub const TILE: u32 = 16;

/// Seed salt of adaptive sampling's pilot samples, so they are independent of the image's.
pub const PILOT_SALT: u64 = 0x5EED_0FA1_10FF_1C00;

/// What to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub spp: u32,
    pub seed: u64,
    pub sampler: SamplerType,
}

/// A pixel window `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Window {
    /// The number of pixels inside.
    pub fn area(&self) -> u64 {
        (self.x1 - self.x0) as u64 * (self.y1 - self.y0) as u64
    }
}

/// Adaptive sampling by relative standard error (docs/production.md explains why it is unbiased).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptive {
    /// Target relative standard error of each pixel's mean (see [`film::relative_error`]).
    pub target: f64,
    /// Brightness floor of the relative error, so dark pixels don't take `max_spp` for nothing.
    pub floor: f64,
    /// Pilot samples per pixel (an independent stream) and the least image samples per pixel.
    pub min_spp: u32,
}

/// A render job: the options plus where, which samples, and when to stop.
#[derive(Clone, Debug)]
pub struct RenderJob {
    pub options: RenderOptions,
    /// The window rendered; pixels outside keep zero samples. `None`: the whole film.
    pub crop: Option<Window>,
    /// Sample indices rendered in each pixel (within `0..options.spp`, which is also the
    /// adaptive maximum). `None`: all of them.
    pub sample_range: Option<Range<u32>>,
    pub adaptive: Option<Adaptive>,
    /// Stop at the last pass finished before this moment.
    pub time_limit: Option<Duration>,
}

impl RenderJob {
    /// The whole film, every sample, no limits.
    pub fn new(options: RenderOptions) -> Self {
        RenderJob { options, crop: None, sample_range: None, adaptive: None, time_limit: None }
    }
}

/// Counts from a render.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Radiance samples taken for the image (pilot samples excluded).
    pub samples: u64,
    /// Samples that were NaN or infinite, dropped from the image.
    pub invalid_samples: u64,
    /// Adaptive sampling's pilot samples (spent on the decision only).
    pub pilot_samples: u64,
    /// Sample indices completed in every pixel: the image holds indices
    /// `range_start..range_start + spp_done` (capped per pixel by adaptive sampling).
    pub spp_done: u32,
    /// The first sample index rendered.
    pub range_start: u32,
    /// False when a time limit or a stop request ended the render early.
    pub complete: bool,
    /// Progressive passes finished.
    pub passes: u32,
}

/// Renders `scene` with `accel` on the current rayon pool. `progress` counts finished samples.
pub fn render<A: Accel + ?Sized>(
    scene: &Scene,
    accel: &A,
    integrator: &Integrator,
    options: &RenderOptions,
    progress: &AtomicU64,
) -> (Film, RenderStats) {
    render_job(scene, accel, integrator, &RenderJob::new(*options), progress, &AtomicBool::new(false))
}

/// Renders a job progressively: passes of sample indices (1, 2, 4, … up to 64 per pass,
/// smaller near a time limit), each sample added to its pixel in index order, so the image is
/// bit-identical to a one-pass render whatever the pass sizes. A pass interrupted by `stop`
/// (or the time limit) is discarded: the film always holds whole passes.
pub fn render_job<A: Accel + ?Sized>(
    scene: &Scene,
    accel: &A,
    integrator: &Integrator,
    job: &RenderJob,
    progress: &AtomicU64,
    stop: &AtomicBool,
) -> (Film, RenderStats) {
    let start = Instant::now();
    let deadline = job.time_limit.map(|t| start + t);
    let (w, h) = (scene.film.width, scene.film.height);
    let win = job.crop.unwrap_or(Window { x0: 0, y0: 0, x1: w, y1: h });
    let spp = job.options.spp;
    let range = job.sample_range.clone().unwrap_or(0..spp);
    let tiles: Vec<Window> = (win.y0..win.y1)
        .step_by(TILE as usize)
        .flat_map(|y0| {
            (win.x0..win.x1).step_by(TILE as usize).map(move |x0| Window {
                x0,
                y0,
                x1: (x0 + TILE).min(win.x1),
                y1: (y0 + TILE).min(win.y1),
            })
        })
        .collect();
    let mut film = Film::new(w, h);
    let mut stats = RenderStats { range_start: range.start, complete: true, ..Default::default() };
    let should_stop = || stop.load(Ordering::Relaxed) || deadline.is_some_and(|d| Instant::now() >= d);

    // Adaptive sampling: each pixel's sample count is decided from a pilot stream only.
    let mut caps: Option<Vec<u32>> = None;
    if let Some(a) = job.adaptive {
        match pilot(scene, accel, integrator, job, &a, &tiles, progress, &should_stop) {
            Some((c, pilot_samples)) => {
                caps = Some(c);
                stats.pilot_samples = pilot_samples;
            }
            None => {
                stats.complete = false;
                return (film, stats);
            }
        }
    }

    // Progressive passes over the sample range.
    let mut next = range.start;
    let mut pass_len = 1u32;
    let mut rate = 0.0f64; // samples per second, measured
    while next < range.end {
        let mut len = pass_len.min(range.end - next);
        if let (Some(d), true) = (deadline, rate > 0.0) {
            let left = d.saturating_duration_since(Instant::now()).as_secs_f64();
            let fit = (left * rate / win.area().max(1) as f64).floor() as u32;
            len = len.min(fit.max(1));
        }
        if should_stop() {
            stats.complete = false;
            break;
        }
        let t0 = Instant::now();
        let mut trial = film.clone(); // discarded if the pass is interrupted
        let r = next..next + len;
        let Some(bad) = pass(
            scene,
            accel,
            integrator,
            &job.options,
            &tiles,
            &mut trial,
            r,
            caps.as_deref(),
            progress,
            &should_stop,
        ) else {
            stats.complete = false;
            break;
        };
        stats.invalid_samples += bad;
        film = trial;
        let secs = t0.elapsed().as_secs_f64();
        if secs > 0.0 {
            rate = (win.area() * len as u64) as f64 / secs;
        }
        next += len;
        stats.passes += 1;
        stats.spp_done = next - range.start;
        pass_len = (pass_len * 2).min(64);
    }
    stats.samples = film.pixels.iter().map(|p| p.count as u64).sum::<u64>() + stats.invalid_samples;
    (film, stats)
}

/// Adaptive sampling's pilot: an independent stream (seed salted with [`PILOT_SALT`]) of
/// `min_spp` samples per pixel, doubled in pixels whose predicted count is over 4 times the
/// pilot's (up to a quarter of the maximum), so the variance the count is predicted from rests
/// on enough samples. Returns each pixel's image sample count and the pilot samples spent, or
/// `None` when stopped.
#[allow(clippy::too_many_arguments)] // reason: the renderer's own context, passed through.
fn pilot<A: Accel + ?Sized>(
    scene: &Scene,
    accel: &A,
    integrator: &Integrator,
    job: &RenderJob,
    a: &Adaptive,
    tiles: &[Window],
    progress: &AtomicU64,
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<(Vec<u32>, u64)> {
    let max = job.options.spp;
    let opts = RenderOptions { seed: job.options.seed ^ PILOT_SALT, ..job.options };
    let mut film = Film::new(scene.film.width, scene.film.height);
    let mut want = vec![a.min_spp.min(max); film.pixels.len()];
    let (mut from, mut to) = (0, a.min_spp.min(max));
    loop {
        let mut next = film.clone();
        pass(scene, accel, integrator, &opts, tiles, &mut next, from..to, Some(&want), progress, stop)?;
        film = next;
        let mut grow = false;
        for (w, p) in want.iter_mut().zip(&film.pixels) {
            if *w == to && p.count > 0 && 2 * to <= max / 4 && adaptive_count(p, a, max) > 4 * to {
                *w = 2 * to;
                grow = true;
            }
        }
        if !grow {
            break;
        }
        (from, to) = (to, 2 * to);
    }
    let spent = film.pixels.iter().map(|p| p.count as u64).sum();
    Some((film.pixels.iter().map(|p| adaptive_count(p, a, max)).collect(), spent))
}

/// The image samples a pixel gets under adaptive sampling, from its pilot statistics: enough
/// for the target error at an upper bound of the pilot's variance (the estimate times
/// 1 + 2·sqrt(2 / (k − 1)), two standard errors of a k-sample variance of Gaussian samples,
/// since a small pilot underestimates the variance of skewed samples more often than not),
/// between `min_spp` and `max_spp`.
pub fn adaptive_count(pilot: &PixelStats, a: &Adaptive, max_spp: u32) -> u32 {
    let v = pilot.variance();
    let k = pilot.count.max(2) as f64;
    let var = (v[0] + v[1] + v[2]) / 3.0 * (1.0 + 2.0 * (2.0 / (k - 1.0)).sqrt());
    let level = ((pilot.mean[0] + pilot.mean[1] + pilot.mean[2]) / 3.0).max(a.floor);
    let need = (var / (a.target * a.target * level * level)).ceil();
    let need = if need.is_finite() { need.min(u32::MAX as f64) as u32 } else { max_spp };
    need.clamp(a.min_spp.min(max_spp), max_spp)
}

/// Renders sample indices `range` (capped per pixel by `caps`) of every tile into `film`.
/// Returns the number of NaN/Inf samples dropped, or `None` (with `film` unchanged) when
/// `stop` said so.
#[allow(clippy::too_many_arguments)] // reason: one internal routine; a struct would only rename them.
fn pass<A: Accel + ?Sized>(
    scene: &Scene,
    accel: &A,
    integrator: &Integrator,
    options: &RenderOptions,
    tiles: &[Window],
    film: &mut Film,
    range: Range<u32>,
    caps: Option<&[u32]>,
    progress: &AtomicU64,
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<u64> {
    let invalid = AtomicU64::new(0);
    let w = film.width as usize;
    let src = &*film;
    type Tile = (Window, Vec<(PixelStats, AovStats)>);
    let rendered: Option<Vec<Tile>> = tiles
        .par_iter()
        .map(|&t| {
            if stop() {
                return None;
            }
            let mut sampler = SamplerConfig::new(options.sampler, options.spp, options.seed).build();
            let mut out = Vec::with_capacity(t.area() as usize);
            let mut bad = 0;
            for y in t.y0..t.y1 {
                let mut taken = 0u64;
                for x in t.x0..t.x1 {
                    let i = y as usize * w + x as usize;
                    let (mut p, mut a) = (src.pixels[i], src.aovs[i]);
                    let end = caps.map_or(range.end, |c| range.end.min(c[i]));
                    for index in range.start..end {
                        let s: PathSample =
                            sample(scene, accel, integrator, &mut sampler, UVec2::new(x, y), index);
                        if !film::add_sample(&mut p, &mut a, &s) {
                            bad += 1;
                        }
                    }
                    taken += end.saturating_sub(range.start) as u64;
                    out.push((p, a));
                }
                progress.fetch_add(taken, Ordering::Relaxed);
            }
            invalid.fetch_add(bad, Ordering::Relaxed);
            Some((t, out))
        })
        .collect();
    let rendered = rendered?;
    for (t, px) in rendered {
        let tw = (t.x1 - t.x0) as usize;
        for (k, (p, a)) in px.into_iter().enumerate() {
            let i = (t.y0 as usize + k / tw) * w + t.x0 as usize + k % tw;
            film.pixels[i] = p;
            film.aovs[i] = a;
        }
    }
    Some(invalid.into_inner())
}

/// One radiance sample of `pixel`, in the documented dimension order: film position (2, warped
/// by the pixel filter's importance sampling), lens (2), time (1), then the integrator's
/// dimensions. The radiance is multiplied by the filter weight (`±∫|f|/∫f`, 1 for positive
/// filters), so the pixel mean is an unbiased estimate of the filtered pixel value.
#[inline]
fn sample<A: Accel + ?Sized>(
    scene: &Scene,
    accel: &A,
    integrator: &Integrator,
    sampler: &mut SamplerKind,
    pixel: UVec2,
    index: u32,
) -> PathSample {
    sampler.start_pixel_sample(pixel, index);
    let fs = scene.filter.sample(sampler.next_pixel_2d());
    let film = Vec2::new(pixel.x as f32 + 0.5, pixel.y as f32 + 0.5) + fs.offset;
    let lens = sampler.next_2d();
    let u_time = sampler.next_1d();
    let time = scene.shutter.0 + (scene.shutter.1 - scene.shutter.0) * u_time;
    let ray = scene.camera.generate_ray(film, lens, time);
    let mut s = integrator.li(ray, scene, accel, sampler);
    s.radiance *= fs.weight;
    s
}
