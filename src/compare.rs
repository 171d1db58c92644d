//! Comparing two renders of the same scene pixel by pixel (what `strata ab` reports): a pixel
//! "differs beyond noise" when some channel's difference exceeds 4 standard errors of the
//! difference — each film knows its per-pixel variance of the mean (`film`), and two
//! independent estimates' difference has the sum of their variances — plus a small absolute
//! floor for noise-free pixels.

use serde::Serialize;

use crate::film::Film;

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

/// Compares two films of the same size (see the module doc for the noise rule).
pub fn compare(a: &Film, b: &Film) -> Comparison {
    assert_eq!((a.width, a.height), (b.width, b.height), "films of different sizes");
    let mut sq = 0.0;
    let mut max = 0.0f64;
    let mut differing = 0usize;
    for (pa, pb) in a.pixels.iter().zip(&b.pixels) {
        let (va, vb) = (pa.mean_variance(), pb.mean_variance());
        let (ma, mb) = (pa.mean(), pb.mean());
        let mut beyond = false;
        for c in 0..3 {
            let d = (ma[c] - mb[c]).abs();
            sq += d * d;
            max = max.max(d);
            let sigma = (va[c] + vb[c]).sqrt();
            if d > 4.0 * sigma + 1e-4 * (1.0 + ma[c].abs()) {
                beyond = true;
            }
        }
        differing += beyond as usize;
    }
    let n = a.pixels.len().max(1) as f64;
    Comparison {
        rmse: (sq / (3.0 * n)).sqrt(),
        max_abs_diff: max,
        differing_pixels_percent: 100.0 * differing as f64 / n,
        mean_a: a.mean().0,
        mean_b: b.mean().0,
    }
}
