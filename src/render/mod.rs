//! The renderer: splits the film into tiles, renders them in parallel with rayon, and
//! accumulates each pixel's samples in order, so the image depends only on the world, the
//! settings and the seed — never on the thread count or tile scheduling (pbrt-v4 §1.3.4,
//! `RenderCPU`; §1.3.3 for the world/settings split).
//!
//! A [`Renderer`] owns everything a render needs: the [`RenderContext`] (world and built
//! acceleration structure), the [`RenderSettings`], the [`Integrator`] built from them, and the
//! rayon thread pool whose workers set flush-to-zero. The command line and every test render
//! through it.

mod packet;
pub mod settings;

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glam::{UVec2, Vec2};
use rayon::prelude::*;
use thiserror::Error;

pub use settings::{FilmSettings, RenderPath, RenderSettings};

use crate::accel::{AccelError, Backend};
use crate::context::RenderContext;
use crate::film::{self, AovStats, Film, PathSample, PixelStats};
use crate::geometry::Ray;
use crate::integrator::{Integrator, PathTracer};
use crate::sampling::{Sampler, SamplerConfig, SamplerKind, SamplerType};
use crate::world::World;

/// Tile edge in pixels.
pub const TILE: u32 = 16;

/// Seed salt of adaptive sampling's pilot samples, so they are independent of the image's.
pub const PILOT_SALT: u64 = 0x5EED_0FA1_10FF_1C00;

/// The sample stream of one pass: how many samples per pixel, the seed and the sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Stream {
    spp: u32,
    seed: u64,
    sampler: SamplerType,
}

/// One pass: its sample stream, the sample indices it adds, and per-pixel caps (adaptive).
struct Pass<'a> {
    stream: Stream,
    range: Range<u32>,
    caps: Option<&'a [u32]>,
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

/// A render job: where, which samples, and when to stop (the film size, samples per pixel,
/// seed and sampler are the renderer's [`RenderSettings`]).
#[derive(Clone, Debug, Default)]
pub struct RenderJob {
    /// The window rendered; pixels outside keep zero samples. `None`: the whole film.
    pub crop: Option<Window>,
    /// Sample indices rendered in each pixel (within `0..spp`, which is also the adaptive
    /// maximum). `None`: all of them.
    pub sample_range: Option<Range<u32>>,
    pub adaptive: Option<Adaptive>,
    /// Stop at the last pass finished before this moment.
    pub time_limit: Option<Duration>,
    /// Keep the first-hit AOV statistics (albedo, normal, depth: [`film::Aov::needs_first_hit`]);
    /// without them the film costs [`film::BYTES_PER_PIXEL`] per pixel.
    pub first_hit_aovs: bool,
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

/// The render threads: a rayon pool of `threads` workers (`None`: one per core), each of which
/// sets flush-to-zero and denormals-are-zero (Embree's recommendation) when it starts. This is
/// the only place the floating-point mode is changed, and only for these threads, so no other
/// thread's arithmetic is affected. Every [`Renderer`] has one; `strata bench` uses it too.
pub fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, rayon::ThreadPoolBuildError> {
    let mut b =
        rayon::ThreadPoolBuilder::new().start_handler(|_| crate::accel::embree::enable_flush_to_zero());
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    b.build()
}

/// Errors setting up a render.
#[derive(Debug, Error)]
pub enum RenderError {
    #[error("building the {backend} acceleration structure")]
    Accel { backend: Backend, source: AccelError },
    #[error("cannot start the render threads")]
    Threads(#[from] rayon::ThreadPoolBuildError),
}

/// Everything a render needs, built once: world and acceleration structure, settings, the
/// integrator built from them, and a thread pool whose workers set flush-to-zero.
pub struct Renderer {
    ctx: RenderContext,
    settings: RenderSettings,
    integrator: Integrator,
    pool: rayon::ThreadPool,
    build_time: Duration,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("ctx", &self.ctx)
            .field("settings", &self.settings)
            .field("threads", &self.threads())
            .finish()
    }
}

impl Renderer {
    /// Builds `backend`'s acceleration structure over `world` and a pool of `threads` render
    /// threads (`None`: one per core). The camera must already match the film size (the loader
    /// and [`crate::scene::LoadedScene::set_resolution`] keep them in step).
    pub fn new(
        world: World,
        settings: RenderSettings,
        backend: Backend,
        threads: Option<usize>,
    ) -> Result<Renderer, RenderError> {
        let start = Instant::now();
        let ctx =
            RenderContext::new(world, backend).map_err(|source| RenderError::Accel { backend, source })?;
        let build_time = start.elapsed();
        let pool = thread_pool(threads)?;
        let integrator = settings.integrator();
        Ok(Renderer { ctx, settings, integrator, pool, build_time })
    }

    /// The world and its acceleration structure.
    pub fn context(&self) -> &RenderContext {
        &self.ctx
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.ctx.world
    }

    /// The settings.
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The integrator built from the settings.
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }

    /// The backend the acceleration structure was built with.
    pub fn backend(&self) -> Backend {
        self.ctx.accel.backend()
    }

    /// How long building the acceleration structure took.
    pub fn build_time(&self) -> Duration {
        self.build_time
    }

    /// Render threads.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// Replaces the settings (and so the integrator); a new film size resizes the camera too.
    /// The world and its acceleration structure are kept.
    pub fn set_settings(&mut self, settings: RenderSettings) {
        let (w, h) = (settings.film.width, settings.film.height);
        if (w, h) != (self.settings.film.width, self.settings.film.height) {
            self.ctx.world.camera = self.ctx.world.camera.resized(w, h);
        }
        self.integrator = settings.integrator();
        self.settings = settings;
    }

    /// Runs `f` on one of the render threads (flush-to-zero set), e.g. to call the integrator
    /// directly.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }

    /// Renders the whole film with every sample. `progress` counts finished samples.
    pub fn render(&self, progress: &AtomicU64) -> (Film, RenderStats) {
        self.render_job(&RenderJob::default(), progress, &AtomicBool::new(false))
    }

    /// Renders a job progressively: passes of sample indices (1, 2, 4, … up to 64 per
    /// pass, smaller near a time limit), each sample added to its pixel in index order, so the
    /// image is bit-identical to a one-pass render whatever the pass sizes. `stop` and the
    /// time limit are checked between tiles (and tile rows); a pass they interrupt is
    /// discarded, so the film always holds whole passes.
    pub fn render_job(
        &self,
        job: &RenderJob,
        progress: &AtomicU64,
        stop: &AtomicBool,
    ) -> (Film, RenderStats) {
        self.pool.install(|| self.render_in_pool(job, progress, stop))
    }

    /// One radiance sample of `pixel`, in the documented dimension order: film position (2,
    /// warped by the pixel filter's importance sampling), lens (2), time (1), then the
    /// integrator's dimensions (lens and time are reserved even where the camera or the
    /// shutter does not use them, and then skipped rather than drawn). The radiance is
    /// multiplied by the filter weight (`±∫|f|/∫f`, 1 for positive filters), so the pixel mean
    /// is an unbiased estimate of the filtered pixel value.
    #[inline]
    pub fn sample(&self, sampler: &mut SamplerKind, pixel: UVec2, index: u32) -> PathSample {
        let (ray, weight) = self.camera_ray(sampler, pixel, index);
        let mut s = self.integrator.li(ray, &self.ctx, sampler);
        s.radiance *= weight;
        s
    }

    /// The camera ray of sample `index` of `pixel` and its filter weight: `sampler` started at
    /// the sample, its film, lens and time dimensions drawn (what [`Renderer::sample`] and the
    /// packet path do before the integrator's dimensions).
    #[inline]
    fn camera_ray(&self, sampler: &mut SamplerKind, pixel: UVec2, index: u32) -> (Ray, f32) {
        let world = &self.ctx.world;
        sampler.start_pixel_sample(pixel, index);
        let fs = self.settings.filter.sample(sampler.next_pixel_2d());
        let film = Vec2::new(pixel.x as f32 + 0.5, pixel.y as f32 + 0.5) + fs.offset;
        // A camera without an aperture and a shutter that does not open skip the numbers they
        // would ignore (the integrator's dimensions stay where they are). With t0 = t1 the
        // time is t0 + (+0)·u = t0 + 0 for any u, so u = 0 gives the same bits.
        let lens = sampler.next_2d_if(world.camera.reads_lens_sample());
        let u_time = sampler.next_1d_if(world.shutter.0 != world.shutter.1);
        let time = world.shutter.0 + (world.shutter.1 - world.shutter.0) * u_time;
        (world.camera.generate_ray(film, lens, time), fs.weight)
    }

    /// The path tracer to trace in packets, when the settings' render path and the backend
    /// say packets and the integrator is a path tracer (ambient occlusion stays scalar).
    pub fn packet_tracer(&self) -> Option<&PathTracer> {
        match &self.integrator {
            Integrator::Path(p) if self.settings.render_path.packets(self.backend()) => Some(p),
            _ => None,
        }
    }

    fn render_in_pool(
        &self,
        job: &RenderJob,
        progress: &AtomicU64,
        stop: &AtomicBool,
    ) -> (Film, RenderStats) {
        let start = Instant::now();
        let deadline = job.time_limit.map(|t| start + t);
        let f = &self.settings.film;
        let (w, h) = (f.width, f.height);
        let stream = Stream { spp: f.spp, seed: f.seed, sampler: f.sampler };
        let win = job.crop.unwrap_or(Window { x0: 0, y0: 0, x1: w, y1: h });
        let range = job.sample_range.clone().unwrap_or(0..stream.spp);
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
        let mut film = if job.first_hit_aovs { Film::with_aovs(w, h) } else { Film::new(w, h) };
        let mut stats = RenderStats { range_start: range.start, complete: true, ..Default::default() };
        let should_stop = || stop.load(Ordering::Relaxed) || deadline.is_some_and(|d| Instant::now() >= d);

        // Adaptive sampling: each pixel's sample count is decided from a pilot stream only.
        let mut caps: Option<Vec<u32>> = None;
        if let Some(a) = job.adaptive {
            match self.pilot(stream, &a, &tiles, progress, &should_stop) {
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
            let p = Pass { stream, range: next..next + len, caps: caps.as_deref() };
            let Some(bad) = self.pass(&p, &tiles, &mut film, progress, &should_stop) else {
                stats.complete = false;
                break;
            };
            stats.invalid_samples += bad;
            let secs = t0.elapsed().as_secs_f64();
            if secs > 0.0 {
                rate = (win.area() * len as u64) as f64 / secs;
            }
            next += len;
            stats.passes += 1;
            stats.spp_done = next - range.start;
            pass_len = (pass_len * 2).min(64);
        }
        stats.samples = film.pixels.iter().map(|p| p.count() as u64).sum::<u64>() + stats.invalid_samples;
        (film, stats)
    }

    /// Adaptive sampling's pilot: an independent stream (seed salted with [`PILOT_SALT`]) of
    /// `min_spp` samples per pixel, doubled in pixels whose predicted count is over 4 times
    /// the pilot's (up to a quarter of the maximum), so the variance the count is predicted
    /// from rests on enough samples. Returns each pixel's image sample count and the pilot
    /// samples spent, or `None` when stopped.
    fn pilot(
        &self,
        stream: Stream,
        a: &Adaptive,
        tiles: &[Window],
        progress: &AtomicU64,
        stop: &(dyn Fn() -> bool + Sync),
    ) -> Option<(Vec<u32>, u64)> {
        let max = stream.spp;
        let pilot = Stream { seed: stream.seed ^ PILOT_SALT, ..stream };
        let mut film = Film::new(self.settings.film.width, self.settings.film.height);
        let mut want = vec![a.min_spp.min(max); film.pixels.len()];
        let (mut from, mut to) = (0, a.min_spp.min(max));
        loop {
            let p = Pass { stream: pilot, range: from..to, caps: Some(&want) };
            self.pass(&p, tiles, &mut film, progress, stop)?;
            let mut grow = false;
            for (w, p) in want.iter_mut().zip(&film.pixels) {
                if *w == to && p.count() > 0 && 2 * to <= max / 4 && adaptive_count(p, a, max) > 4 * to {
                    *w = 2 * to;
                    grow = true;
                }
            }
            if !grow {
                break;
            }
            (from, to) = (to, 2 * to);
        }
        let spent = film.pixels.iter().map(|p| p.count() as u64).sum();
        Some((film.pixels.iter().map(|p| adaptive_count(p, a, max)).collect(), spent))
    }

    /// Renders sample indices `range` (capped per pixel by `caps`) of every tile into `film`.
    /// Each tile renders into its own pass buffer (its pixels' statistics so far, plus this
    /// pass's samples in index order); the buffers are written into `film` only once every
    /// tile has finished, so an interrupted pass is discarded by construction. Returns the
    /// number of NaN/Inf samples dropped, or `None` (with `film` unchanged) when `stop` said
    /// so, which is checked before each tile and each tile row.
    fn pass(
        &self,
        pass: &Pass<'_>,
        tiles: &[Window],
        film: &mut Film,
        progress: &AtomicU64,
        stop: &(dyn Fn() -> bool + Sync),
    ) -> Option<u64> {
        let Pass { stream, ref range, caps } = *pass;
        let invalid = AtomicU64::new(0);
        let w = film.width as usize;
        let src = &*film;
        let first_hit = film.has_aovs();
        let packets = self.packet_tracer();
        type Tile = (Window, Vec<PixelStats>, Vec<AovStats>);
        let rendered: Option<Vec<Tile>> = tiles
            .par_iter()
            .map(|&t| {
                let mut sampler = SamplerConfig::new(stream.sampler, stream.spp, stream.seed).build();
                // The packet path traces the whole tile first, then its samples are added
                // below in the same order as the scalar path's.
                let traced = match packets {
                    Some(tracer) => {
                        Some(self.trace_tile_packets(tracer, t, range.clone(), caps, &sampler, stop)?)
                    }
                    None => None,
                };
                let mut traced = traced.iter().flatten();
                let mut out = Vec::with_capacity(t.area() as usize);
                let mut out_aovs = Vec::with_capacity(if first_hit { t.area() as usize } else { 0 });
                let mut bad = 0;
                for y in t.y0..t.y1 {
                    if packets.is_none() && stop() {
                        return None;
                    }
                    let mut taken = 0u64;
                    for x in t.x0..t.x1 {
                        let i = y as usize * w + x as usize;
                        let mut p = src.pixels[i];
                        let mut a = src.aovs.get(i).copied();
                        let end = caps.map_or(range.end, |c| range.end.min(c[i]));
                        for index in range.start..end {
                            let s = match traced.next() {
                                Some(s) => *s,
                                None => self.sample(&mut sampler, UVec2::new(x, y), index),
                            };
                            if !film::add_sample(&mut p, a.as_mut(), &s) {
                                bad += 1;
                            }
                        }
                        taken += end.saturating_sub(range.start) as u64;
                        out.push(p);
                        out_aovs.extend(a);
                    }
                    progress.fetch_add(taken, Ordering::Relaxed);
                }
                invalid.fetch_add(bad, Ordering::Relaxed);
                Some((t, out, out_aovs))
            })
            .collect();
        let rendered = rendered?;
        for (t, px, aovs) in rendered {
            let tw = (t.x1 - t.x0) as usize;
            let at = |k: usize| (t.y0 as usize + k / tw) * w + t.x0 as usize + k % tw;
            for (k, p) in px.into_iter().enumerate() {
                film.pixels[at(k)] = p;
            }
            for (k, a) in aovs.into_iter().enumerate() {
                film.aovs[at(k)] = a;
            }
        }
        Some(invalid.into_inner())
    }
}

/// The image samples a pixel gets under adaptive sampling, from its pilot statistics: enough
/// for the target error at an upper bound of the pilot's variance (the estimate times
/// 1 + 2·sqrt(2 / (k − 1)), two standard errors of a k-sample variance of Gaussian samples,
/// since a small pilot underestimates the variance of skewed samples more often than not),
/// between `min_spp` and `max_spp`.
pub fn adaptive_count(pilot: &PixelStats, a: &Adaptive, max_spp: u32) -> u32 {
    let v = pilot.variance();
    let k = pilot.count().max(2) as f64;
    let var = (v[0] + v[1] + v[2]) / 3.0 * (1.0 + 2.0 * (2.0 / (k - 1.0)).sqrt());
    let m = pilot.mean();
    let level = ((m[0] + m[1] + m[2]) / 3.0).max(a.floor);
    let need = (var / (a.target * a.target * level * level)).ceil();
    let need = if need.is_finite() { need.min(u32::MAX as f64) as u32 } else { max_spp };
    need.clamp(a.min_spp.min(max_spp), max_spp)
}
