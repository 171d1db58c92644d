//! Independent uniform random samples (pbrt-v4 §8.3, `IndependentSampler`).
//!
//! One PCG32 stream (O'Neill 2014, via the `rand_pcg` crate) per pixel, selected by a hash of
//! `(seed, pixel)`; sample `index` at dimension `d` is the `(index · 2^16 + d)`-th output of
//! that stream, reached with PCG's O(log n) jump-ahead. The values are therefore a pure function
//! of `(seed, pixel, index, dimension)` for dimensions below 65 536.
//!
//! No stratification at all: the error of any estimator falls as `σ/√N` for every `N`.

use glam::{UVec2, Vec2};
use rand_pcg::rand_core::RngCore;
use rand_pcg::Pcg32;

use super::hash::{hash_u64s, u32_to_unit_f32};
use super::{SampleCursor, Sampler};

/// Dimensions reserved per sample index in the pixel's PCG stream.
const DIMENSIONS_PER_SAMPLE: u64 = 1 << 16;

/// Uniform random samples from PCG32.
#[derive(Clone, Debug)]
pub struct IndependentSampler {
    cursor: SampleCursor,
    rng: Pcg32,
}

impl IndependentSampler {
    /// A sampler for `samples_per_pixel` samples (used only for reporting) and `seed`.
    pub fn new(samples_per_pixel: u32, seed: u64) -> Self {
        IndependentSampler { cursor: SampleCursor::new(samples_per_pixel, seed), rng: Pcg32::new(0, 0) }
    }
}

impl Sampler for IndependentSampler {
    cursor_field!();

    /// Also moves the pixel's PCG stream to `(index, dimension)`.
    #[inline]
    fn start_pixel_sample_at(&mut self, pixel: UVec2, index: u32, dimension: u32) {
        self.cursor.start(pixel, index, dimension);
        let stream = hash_u64s(&[self.cursor.seed, ((pixel.x as u64) << 32) | pixel.y as u64]);
        self.rng = Pcg32::new(0x853c_49e6_748f_ea9b, stream);
        self.rng.advance(index as u64 * DIMENSIONS_PER_SAMPLE + dimension as u64);
    }

    /// The stream's next value: one stream step per dimension, so the stream stays at the
    /// cursor's dimension once `next_1d` has advanced it.
    #[inline]
    fn sample_1d(&mut self) -> f32 {
        u32_to_unit_f32(self.rng.next_u32())
    }

    /// Advances the stream past the skipped dimensions too.
    #[inline]
    fn skip(&mut self, n: u32) {
        self.cursor.dimension += n;
        self.rng.advance(n as u64);
    }

    #[inline]
    fn sample_2d(&mut self) -> Vec2 {
        let x = u32_to_unit_f32(self.rng.next_u32());
        let y = u32_to_unit_f32(self.rng.next_u32());
        Vec2::new(x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jumping_to_a_dimension_matches_walking_to_it() {
        let mut a = IndependentSampler::new(16, 3);
        let mut b = a.clone();
        a.start_pixel_sample(UVec2::new(10, 20), 5);
        let walked: Vec<f32> = (0..9).map(|_| a.next_1d()).collect();
        b.start_pixel_sample_at(UVec2::new(10, 20), 5, 6);
        assert_eq!(b.next_1d(), walked[6]);
        b.start_pixel_sample_at(UVec2::new(10, 20), 5, 2);
        assert_eq!(b.next_2d(), Vec2::new(walked[2], walked[3]));
    }

    #[test]
    fn pixels_and_seeds_get_different_streams() {
        let mut s = IndependentSampler::new(1, 1);
        s.start_pixel_sample(UVec2::new(0, 0), 0);
        let a = s.next_1d();
        s.start_pixel_sample(UVec2::new(1, 0), 0);
        let b = s.next_1d();
        let mut t = IndependentSampler::new(1, 2);
        t.start_pixel_sample(UVec2::new(0, 0), 0);
        let c = t.next_1d();
        assert!(a != b && a != c);
    }

    #[test]
    fn mean_and_variance_are_uniform() {
        let mut s = IndependentSampler::new(1, 9);
        let (mut sum, mut sum2, n) = (0.0f64, 0.0f64, 20_000);
        for i in 0..n {
            s.start_pixel_sample(UVec2::ZERO, i);
            let x = s.next_1d() as f64;
            sum += x;
            sum2 += x * x;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        assert!((mean - 0.5).abs() < 4.0 * (1.0f64 / 12.0 / n as f64).sqrt());
        assert!((var - 1.0 / 12.0).abs() < 0.003);
    }
}
