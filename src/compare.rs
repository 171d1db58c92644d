//! Comparing two renders of the same scene pixel by pixel (what `strata ab` reports).
//!
//! **Paired** ([`render_paired`], [`compare_paired`]; `strata ab`): two renderers (the two
//! backends) render every pixel sample from the *same* sample stream, so their samples are
//! paired and the only noise in a pixel's difference is that of the per-sample differences
//! `d_i = a_i − b_i`. A pixel "differs beyond noise" when some channel's mean difference
//! exceeds [`Z_LIMIT`] standard errors of the mean difference, `sqrt(s_d² / n)` with `s_d²` the
//! sample variance of the `d_i`, plus a floor of `1e-4·(1 + |mean|)` for float-rounding-level
//! differences that every sample shares. Where the backends resolve every ray alike, `d_i = 0`
//! and the pixel cannot differ; a pixel where a few samples take a different path (a ray
//! grazing an edge) has a mean difference of about one standard error per differing sample's
//! worth (`k` equal differing samples give z ≈ √k), so it takes some 16 same-signed
//! differences to exceed 4σ; a bias shared by every sample of a pixel (a wrong shading of one
//! object, a missing triangle) exceeds it at once, however noisy the image.
//!
//! The per-pixel variance AOVs of the two films cannot give this: `Var(a − b) = Var a + Var b −
//! 2 Cov(a, b)` and the films do not know the covariance, which for paired samples is nearly
//! all of it. [`compare`] is that independent model (the sum of the two variances of the
//! mean), right for two renders from *different* samples and far too lenient for paired ones.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use glam::UVec2;
use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

use crate::film::{self, Film, PixelStats};
use crate::render::Renderer;
use crate::sampling::SamplerConfig;

/// Standard errors of the mean difference beyond which a channel differs.
pub const Z_LIMIT: f64 = 4.0;

/// The default largest share of pixels, in percent, allowed to differ beyond noise in the
/// paired comparison (`strata ab --tolerance`): 0.01%. On every shipped scene the share is
/// 0.000% at the spp of the tests (docs/light-transport.md lists them), so this allows a
/// handful of pixels on a large image and nothing that a bias on a visible object would give.
pub const DEFAULT_TOLERANCE_PERCENT: f64 = 0.01;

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

/// Whether one channel's difference `d` with standard error `sigma` is beyond noise (`mean` is
/// the channel's value, for the rounding floor).
#[inline]
fn beyond(d: f64, sigma: f64, mean: f64) -> bool {
    d.abs() > Z_LIMIT * sigma + 1e-4 * (1.0 + mean.abs())
}

/// Compares two films of the same size rendered from *independent* samples: each film knows
/// its per-pixel variance of the mean, and two independent estimates' difference has the sum
/// of their variances. For two renders from the same samples use [`compare_paired`].
pub fn compare(a: &Film, b: &Film) -> Comparison {
    assert_eq!((a.width, a.height), (b.width, b.height), "films of different sizes");
    let mut sq = 0.0;
    let mut max = 0.0f64;
    let mut differing = 0usize;
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        let (va, vb) = (pa.mean_variance(), pb.mean_variance());
        let (ma, mb) = (pa.mean(), pb.mean());
        let mut out = false;
        for c in 0..3 {
            let d = (ma[c] - mb[c]).abs();
            sq += d * d;
            max = max.max(d);
            out |= beyond(d, (va[c] + vb[c]).sqrt(), ma[c]);
        }
        differing += out as usize;
    }
    summary(a, b, sq, max, differing)
}

fn summary(a: &Film, b: &Film, sq: f64, max: f64, differing: usize) -> Comparison {
    let n = a.pixels.len().max(1) as f64;
    Comparison {
        rmse: (sq / (3.0 * n)).sqrt(),
        max_abs_diff: max,
        differing_pixels_percent: 100.0 * differing as f64 / n,
        mean_a: a.mean().0,
        mean_b: b.mean().0,
    }
}

/// Two renders from the same samples, and the statistics of their per-sample differences.
#[derive(Clone, Debug, PartialEq)]
pub struct PairedRender {
    /// The first renderer's film (bit-identical to its own [`Renderer::render`], AOVs too).
    pub a: Film,
    /// The second renderer's film.
    pub b: Film,
    /// Per pixel, the statistics of the differences `a_i − b_i` of the samples both rendered
    /// finite (row by row, like the films' pixels).
    pub diff: Vec<PixelStats>,
    /// Samples that were NaN or infinite in either film (their pairs are left out of `diff`).
    pub invalid_pairs: u64,
    /// Seconds each renderer spent on its samples, summed over the render threads and divided
    /// by their number (about the wall time of a render of its own).
    pub seconds: [f64; 2],
}

/// Why two renderers cannot be compared sample by sample.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PairedError {
    #[error("the two renderers' settings differ (film size, samples, seed, sampler, filter or integrator)")]
    Settings,
}

/// Renders every sample of every pixel with both renderers from the same sample stream (the
/// settings of `a`, which must equal those of `b`), on `a`'s render threads. Each pixel's
/// samples are added in index order, so both films are bit-identical to the renderers' own
/// renders and the result does not depend on the thread count. `progress` counts finished
/// samples of both renderers.
pub fn render_paired(a: &Renderer, b: &Renderer, progress: &AtomicU64) -> Result<PairedRender, PairedError> {
    if a.settings() != b.settings() || a.world().shutter != b.world().shutter {
        return Err(PairedError::Settings);
    }
    let f = &a.settings().film;
    let (w, h, spp) = (f.width, f.height, f.spp);
    let config = SamplerConfig::new(f.sampler, spp, f.seed);
    type Row = (Vec<PixelStats>, Vec<PixelStats>, Vec<PixelStats>, u64, [f64; 2]);
    let rows: Vec<Row> = a.install(|| {
        (0..h)
            .into_par_iter()
            .map(|y| {
                let mut sampler = config.build();
                let mut radiance = Vec::with_capacity(spp as usize);
                let row = w as usize;
                let (mut pa, mut pb, mut pd) =
                    (Vec::with_capacity(row), Vec::with_capacity(row), Vec::with_capacity(row));
                let (mut bad, mut secs) = (0u64, [0.0f64; 2]);
                for x in 0..w {
                    let pixel = UVec2::new(x, y);
                    let [mut sa, mut sb, mut sd] = [PixelStats::default(); 3];
                    radiance.clear();
                    let t0 = Instant::now();
                    for index in 0..spp {
                        let s = a.sample(&mut sampler, pixel, index);
                        film::add_sample(&mut sa, None, &s);
                        radiance.push(s.radiance);
                    }
                    let t1 = Instant::now();
                    for (index, ra) in (0..spp).zip(&radiance) {
                        let s = b.sample(&mut sampler, pixel, index);
                        film::add_sample(&mut sb, None, &s);
                        if ra.is_finite() && s.radiance.is_finite() {
                            sd.add(*ra - s.radiance);
                        } else {
                            bad += 1;
                        }
                    }
                    secs[0] += (t1 - t0).as_secs_f64();
                    secs[1] += t1.elapsed().as_secs_f64();
                    pa.push(sa);
                    pb.push(sb);
                    pd.push(sd);
                }
                progress.fetch_add(2 * w as u64 * spp as u64, Ordering::Relaxed);
                (pa, pb, pd, bad, secs)
            })
            .collect()
    });
    let threads = a.threads().max(1) as f64;
    let mut out = PairedRender {
        a: Film::new(w, h),
        b: Film::new(w, h),
        diff: Vec::with_capacity(w as usize * h as usize),
        invalid_pairs: 0,
        seconds: [0.0; 2],
    };
    let (mut i, mut j) = (0, 0);
    for (pa, pb, pd, bad, secs) in rows {
        for s in pa {
            out.a.pixels[i] = s;
            i += 1;
        }
        for s in pb {
            out.b.pixels[j] = s;
            j += 1;
        }
        out.diff.extend(pd);
        out.invalid_pairs += bad;
        for (s, t) in out.seconds.iter_mut().zip(secs) {
            *s += t / threads;
        }
    }
    Ok(out)
}

/// Compares a paired render by the noise of its per-sample differences (see the module doc).
pub fn compare_paired(p: &PairedRender) -> Comparison {
    let mut sq = 0.0;
    let mut max = 0.0f64;
    let mut differing = 0usize;
    for (d, pa) in p.diff.iter().zip(&p.a.pixels) {
        let (md, vd, ma) = (d.mean(), d.mean_variance(), pa.mean());
        let mut out = false;
        for c in 0..3 {
            sq += md[c] * md[c];
            max = max.max(md[c].abs());
            out |= beyond(md[c], vd[c].sqrt(), ma[c]);
        }
        differing += out as usize;
    }
    summary(&p.a, &p.b, sq, max, differing)
}
