//! The film: per-pixel running mean and variance of the radiance samples (Welford's algorithm
//! in f64, as pbrt-v4's `VarianceEstimator`), so every render also knows its own standard error.
//!
//! Each pixel is the plain mean of its own samples, each already weighted by the pixel filter's
//! importance-sampling weight ([`filter`]: `sign(f)·∫|f|/∫f`, exactly 1 for positive filters):
//! the estimate of the filtered pixel integral is unbiased and its variance is the sample
//! variance over the sample count.

pub mod filter;

use glam::Vec3;

pub use filter::{Filter, FilterKind, FilterSample};

use crate::image_io::Image;

/// Streaming statistics of one pixel's samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    pub count: u32,
    pub mean: [f64; 3],
    /// Sum of squared deviations from the mean (Welford's M2).
    pub m2: [f64; 3],
}

impl PixelStats {
    /// Adds one sample.
    #[inline]
    pub fn add(&mut self, v: Vec3) {
        self.count += 1;
        let n = self.count as f64;
        for (c, x) in v.to_array().into_iter().enumerate() {
            let x = x as f64;
            let delta = x - self.mean[c];
            self.mean[c] += delta / n;
            self.m2[c] += delta * (x - self.mean[c]);
        }
    }

    /// Combines two sets of samples (Chan et al. 1979 parallel update).
    pub fn merge(&mut self, other: &PixelStats) {
        if other.count == 0 {
            return;
        }
        let (na, nb) = (self.count as f64, other.count as f64);
        let n = na + nb;
        for c in 0..3 {
            let delta = other.mean[c] - self.mean[c];
            self.mean[c] += delta * nb / n;
            self.m2[c] += other.m2[c] + delta * delta * na * nb / n;
        }
        self.count += other.count;
    }

    /// The unbiased sample variance of one sample, per channel.
    pub fn variance(&self) -> [f64; 3] {
        if self.count < 2 {
            return [0.0; 3];
        }
        self.m2.map(|m| m / (self.count - 1) as f64)
    }

    /// The variance of the pixel's mean (variance / count), per channel.
    pub fn mean_variance(&self) -> [f64; 3] {
        if self.count == 0 {
            return [0.0; 3];
        }
        self.variance().map(|v| v / self.count as f64)
    }
}

/// A rectangle of pixel statistics, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<PixelStats>,
}

impl Film {
    /// An empty film.
    pub fn new(width: u32, height: u32) -> Film {
        Film { width, height, pixels: vec![PixelStats::default(); width as usize * height as usize] }
    }

    /// The statistics of pixel `(x, y)`.
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> &PixelStats {
        &self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// The pixel means as an RGB image.
    pub fn to_image(&self) -> Image {
        let mut img = Image::rgb(self.width, self.height);
        for (dst, p) in img.pixels.chunks_exact_mut(3).zip(&self.pixels) {
            for (d, m) in dst.iter_mut().zip(p.mean) {
                *d = m as f32;
            }
        }
        img
    }

    /// The mean over all pixels and channels, and per channel.
    pub fn mean(&self) -> (f64, [f64; 3]) {
        let mut sum = [0.0f64; 3];
        for p in &self.pixels {
            for (s, m) in sum.iter_mut().zip(p.mean) {
                *s += m;
            }
        }
        let n = self.pixels.len().max(1) as f64;
        let per = sum.map(|s| s / n);
        ((per[0] + per[1] + per[2]) / 3.0, per)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_matches_two_pass_and_merges() {
        let xs: Vec<f32> = (0..100).map(|i| ((i * 37) % 11) as f32 * 0.3 + 1e3).collect();
        let mut all = PixelStats::default();
        let (mut a, mut b) = (PixelStats::default(), PixelStats::default());
        for (i, &x) in xs.iter().enumerate() {
            all.add(Vec3::splat(x));
            if i < 40 {
                a.add(Vec3::splat(x))
            } else {
                b.add(Vec3::splat(x))
            }
        }
        a.merge(&b);
        let mean = xs.iter().map(|&x| x as f64).sum::<f64>() / 100.0;
        let var = xs.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / 99.0;
        assert!((all.mean[0] - mean).abs() < 1e-9);
        assert!((all.variance()[0] - var).abs() < 1e-9);
        assert!((a.mean[0] - mean).abs() < 1e-9 && (a.variance()[0] - var).abs() < 1e-9);
        assert_eq!(a.count, 100);
    }
}
