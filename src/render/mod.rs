//! The renderer: splits the film into tiles, renders them in parallel with rayon, and
//! accumulates each pixel's samples in order, so the image depends only on the scene and the
//! seed — never on the thread count or tile scheduling (pbrt-v4 §1.3.4, `RenderCPU`).

use std::sync::atomic::{AtomicU64, Ordering};

use glam::{UVec2, Vec2};
use rayon::prelude::*;

use crate::accel::Accel;
use crate::film::{Film, PixelStats};
use crate::integrator::{Integrator, PathSample};
use crate::sampling::{Sampler, SamplerConfig, SamplerKind, SamplerType};
use crate::scene::Scene;

/// Tile edge in pixels.
pub const TILE: u32 = 16;

/// What to render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub spp: u32,
    pub seed: u64,
    pub sampler: SamplerType,
}

/// Counts from a render.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Radiance samples taken.
    pub samples: u64,
    /// Samples that were NaN or infinite, dropped from the image.
    pub invalid_samples: u64,
}

/// Renders `scene` with `accel` on the current rayon pool. `progress` counts finished samples.
pub fn render<A: Accel + ?Sized>(
    scene: &Scene,
    accel: &A,
    integrator: &Integrator,
    options: &RenderOptions,
    progress: &AtomicU64,
) -> (Film, RenderStats) {
    let (w, h) = (scene.film.width, scene.film.height);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let invalid = AtomicU64::new(0);
    let rendered: Vec<((u32, u32), Vec<PixelStats>)> = tiles
        .par_iter()
        .map(|&(x0, y0)| {
            let mut sampler = SamplerConfig::new(options.sampler, options.spp, options.seed).build();
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
            let mut bad = 0;
            for y in y0..y1 {
                for x in x0..x1 {
                    let mut stats = PixelStats::default();
                    for index in 0..options.spp {
                        let value =
                            sample(scene, accel, integrator, &mut sampler, UVec2::new(x, y), index).radiance;
                        if value.is_finite() {
                            stats.add(value);
                        } else {
                            bad += 1;
                        }
                    }
                    out.push(stats);
                }
                progress.fetch_add(((x1 - x0) * options.spp) as u64, Ordering::Relaxed);
            }
            invalid.fetch_add(bad, Ordering::Relaxed);
            ((x0, y0), out)
        })
        .collect();
    let mut film = Film::new(w, h);
    for ((x0, y0), stats) in rendered {
        let tw = (x0 + TILE).min(w) - x0;
        for (i, s) in stats.into_iter().enumerate() {
            let (x, y) = (x0 + i as u32 % tw, y0 + i as u32 / tw);
            film.pixels[(y * w + x) as usize] = s;
        }
    }
    let stats = RenderStats {
        samples: w as u64 * h as u64 * options.spp as u64,
        invalid_samples: invalid.into_inner(),
    };
    (film, stats)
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
