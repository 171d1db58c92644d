//! The packet (wavefront) render path: a tile's pixel samples are traced by a pool of paths,
//! one per lane of the backend's batch width ([`crate::accel::Accel::batch_width`]; Embree: 8
//! on AVX2, 16 on AVX-512). Each round gathers every live lane's next ray into one batch
//! (`intersect_batch`), shades each lane ([`PathTracer::shade`], scalar per lane), gathers the
//! shadow rays the lanes' light samples made into a second batch (`occluded_batch`) and
//! resolves them; a lane whose path ended writes its sample into the tile's result slot and
//! takes the tile's next pixel sample at once, so the packets stay full until the tile runs
//! out of samples.
//!
//! Determinism: a path's random numbers come from its own sampler, started at (pixel, sample
//! index) like the scalar path's, so they depend only on (seed, pixel, index, dimension), never
//! on the lane or the round; the results are added to each pixel in sample-index order, as the
//! scalar path adds them. A path's arithmetic is the scalar path's, in the same order, so the
//! image differs from the scalar render only where a batch query's hit differs from the single-
//! ray query's (Embree on moving geometry, in the last bits).

use std::ops::Range;

use glam::{UVec2, Vec3};

use super::{Renderer, Window};
use crate::accel::MAX_BATCH;
use crate::film::PathSample;
use crate::geometry::{Hit, Ray};
use crate::integrator::path::{PathState, PathTracer};
use crate::sampling::SamplerKind;

/// One lane of the pool: its path, its own sampler, the filter weight of its camera sample
/// and the result slot it writes.
struct Lane {
    state: PathState,
    sampler: SamplerKind,
    weight: f32,
    slot: usize,
    active: bool,
}

/// The tile's pixel samples in the scalar path's order: pixels row by row, each pixel's
/// sample indices in order (capped per pixel under adaptive sampling).
struct Samples<'a> {
    tile: Window,
    range: Range<u32>,
    caps: Option<&'a [u32]>,
    film_width: usize,
    x: u32,
    y: u32,
    index: u32,
    end: u32,
    issued: usize,
}

impl<'a> Samples<'a> {
    fn new(tile: Window, range: Range<u32>, caps: Option<&'a [u32]>, film_width: usize) -> Self {
        let mut s =
            Samples { tile, range, caps, film_width, x: tile.x0, y: tile.y0, index: 0, end: 0, issued: 0 };
        s.enter_pixel();
        s
    }

    /// The sample range of the pixel at the cursor.
    fn pixel_end(&self, x: u32, y: u32) -> u32 {
        let i = y as usize * self.film_width + x as usize;
        self.caps.map_or(self.range.end, |c| self.range.end.min(c[i]))
    }

    fn enter_pixel(&mut self) {
        self.index = self.range.start;
        self.end = if self.y < self.tile.y1 { self.pixel_end(self.x, self.y) } else { 0 };
    }

    /// How many samples the whole tile holds.
    fn total(&self) -> usize {
        let mut n = 0;
        for y in self.tile.y0..self.tile.y1 {
            for x in self.tile.x0..self.tile.x1 {
                n += self.pixel_end(x, y).saturating_sub(self.range.start) as usize;
            }
        }
        n
    }

    /// The next pixel sample and its result slot; `Err(())` when `stop` says so on entering a
    /// new tile row (as the scalar path checks it before each row).
    fn next(&mut self, stop: &(dyn Fn() -> bool + Sync)) -> Result<Option<(UVec2, u32, usize)>, ()> {
        while self.y < self.tile.y1 {
            if self.index < self.end {
                let item = (UVec2::new(self.x, self.y), self.index, self.issued);
                self.index += 1;
                self.issued += 1;
                return Ok(Some(item));
            }
            self.x += 1;
            if self.x == self.tile.x1 {
                self.x = self.tile.x0;
                self.y += 1;
                if self.y < self.tile.y1 && stop() {
                    return Err(());
                }
            }
            self.enter_pixel();
        }
        Ok(None)
    }
}

impl Renderer {
    /// Traces the pixel samples of `tile` (indices `range`, capped by `caps`) with `tracer` in
    /// packets, and returns them in the scalar path's order (pixel by pixel, index by index),
    /// or `None` when `stop` said so. `proto` is a sampler of the pass's stream that each lane
    /// copies.
    pub(super) fn trace_tile_packets(
        &self,
        tracer: &PathTracer,
        tile: Window,
        range: Range<u32>,
        caps: Option<&[u32]>,
        proto: &SamplerKind,
        stop: &(dyn Fn() -> bool + Sync),
    ) -> Option<Vec<PathSample>> {
        let ctx = &self.ctx;
        let accel = &*ctx.accel;
        let width = accel.batch_width().clamp(1, MAX_BATCH);
        let mut samples = Samples::new(tile, range, caps, self.settings.film.width as usize);
        let mut results = vec![PathSample::default(); samples.total()];
        if stop() {
            return None;
        }
        let idle = tracer.start(Ray::new(Vec3::ZERO, Vec3::Z, 0.0));
        let mut lanes: Vec<Lane> = (0..width)
            .map(|_| Lane { state: idle, sampler: proto.clone(), weight: 0.0, slot: 0, active: false })
            .collect();
        let mut rays = [idle.ray; MAX_BATCH];
        let mut valid = [false; MAX_BATCH];
        let mut hits: [Option<Hit>; MAX_BATCH] = [None; MAX_BATCH];
        let mut shadows = [idle.ray; MAX_BATCH];
        let mut shadow_valid = [false; MAX_BATCH];
        let mut occluded = [false; MAX_BATCH];
        let mut more = [false; MAX_BATCH];
        let mut exhausted = false;
        loop {
            // Refill: every free lane takes the tile's next pixel sample.
            if !exhausted {
                for lane in lanes.iter_mut().filter(|l| !l.active) {
                    match samples.next(stop) {
                        Err(()) => return None,
                        Ok(None) => {
                            exhausted = true;
                            break;
                        }
                        Ok(Some((pixel, index, slot))) => {
                            let (ray, weight) = self.camera_ray(&mut lane.sampler, pixel, index);
                            lane.state = tracer.start(ray);
                            lane.weight = weight;
                            lane.slot = slot;
                            lane.active = true;
                        }
                    }
                }
            }
            let mut live = false;
            for (i, lane) in lanes.iter().enumerate() {
                valid[i] = lane.active;
                rays[i] = lane.state.ray;
                live |= lane.active;
            }
            if !live {
                break;
            }
            accel.intersect_batch(&rays[..width], &valid[..width], &mut hits[..width]);
            let mut any_shadow = false;
            for (i, lane) in lanes.iter_mut().enumerate() {
                shadow_valid[i] = false;
                if !lane.active {
                    continue;
                }
                more[i] = tracer.shade(&mut lane.state, hits[i], ctx, &mut lane.sampler);
                if let Some(s) = lane.state.shadow_ray() {
                    shadows[i] = s;
                    shadow_valid[i] = true;
                    any_shadow = true;
                }
            }
            if any_shadow {
                accel.occluded_batch(&shadows[..width], &shadow_valid[..width], &mut occluded[..width]);
            }
            for (i, lane) in lanes.iter_mut().enumerate() {
                if !lane.active {
                    continue;
                }
                if shadow_valid[i] {
                    lane.state.resolve_shadow(occluded[i]);
                }
                if !more[i] {
                    let mut s = tracer.finish(&lane.state);
                    s.radiance *= lane.weight;
                    results[lane.slot] = s;
                    lane.active = false;
                }
            }
        }
        Some(results)
    }
}
