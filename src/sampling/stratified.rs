//! Jittered stratified sampling with strata shuffled across dimensions (pbrt-v4 §8.5,
//! `StratifiedSampler`).
//!
//! For `N` samples per pixel, every 1D request splits `[0, 1)` into `N` strata and every 2D
//! request splits `[0, 1)²` into an `nx × ny = N` grid; sample `index` falls in the stratum
//! `π(index)`, where `π` is a random permutation of `0..N` chosen by a hash of
//! `(seed, pixel, dimension)` (Kensler's [`permutation_element`]). Distinct permutations per
//! dimension decorrelate the dimensions, so a path's lens, light and BSDF pairs are each
//! stratified, as pbrt-v4 does. The point is jittered uniformly inside its stratum.
//!
//! # Sample counts that are not squares
//! Any `N` works. 1D requests always have exactly `N` strata. 2D requests use the most nearly
//! square factorisation `nx · ny = N` ([`near_square_factors`]), so there is always exactly one
//! point per cell, but the cells get elongated when `N` is not a square (`N = 32` → `4 × 8`)
//! and a prime `N` degenerates into `1 × N` strips, stratified along `y` only. Indices `≥ N`
//! start a fresh, independently permuted pass of `N` samples.

use glam::Vec2;

use super::hash::{hash_dimension, hash_index, permutation_element, stratum_sample, u32_to_unit_f32};
use super::{near_square_factors, SampleCursor, Sampler};

/// Distinguishes this sampler's hashes from the other samplers' (stratified).
const SALT: u64 = 0x5354_0000_0000;
/// Jittered stratified samples, `N` strata per dimension (pair).
#[derive(Clone, Debug)]
pub struct StratifiedSampler {
    cursor: SampleCursor,
    nx: u32,
    ny: u32,
}

impl StratifiedSampler {
    /// A sampler that stratifies `samples_per_pixel` samples (any count ≥ 1).
    pub fn new(samples_per_pixel: u32, seed: u64) -> Self {
        let cursor = SampleCursor::new(samples_per_pixel, seed);
        let (nx, ny) = near_square_factors(cursor.samples_per_pixel);
        StratifiedSampler { cursor, nx, ny }
    }

    /// The 2D strata grid `(nx, ny)`.
    pub fn grid(&self) -> (u32, u32) {
        (self.nx, self.ny)
    }

    /// The stratum of the current sample and 64 hash bits for the jitter.
    #[inline]
    fn stratum(&self) -> (u32, u64) {
        let c = &self.cursor;
        let n = c.samples_per_pixel;
        let pass = c.index / n;
        let h = hash_dimension(c.pixel_hash, c.dimension, pass as u64 | SALT);
        let s = permutation_element(c.index % n, n, h as u32);
        let jitter = hash_index(h, c.index);
        (s, jitter)
    }
}

impl Sampler for StratifiedSampler {
    cursor_field!();

    #[inline]
    fn sample_1d(&mut self) -> f32 {
        let (s, j) = self.stratum();
        stratum_sample(s, u32_to_unit_f32(j as u32), self.cursor.samples_per_pixel)
    }

    #[inline]
    fn sample_2d(&mut self) -> Vec2 {
        let (s, j) = self.stratum();
        let (x, y) = (s % self.nx, s / self.nx);
        let dx = u32_to_unit_f32(j as u32);
        let dy = u32_to_unit_f32((j >> 32) as u32);
        Vec2::new(stratum_sample(x, dx, self.nx), stratum_sample(y, dy, self.ny))
    }
}

#[cfg(test)]
mod tests {
    use glam::UVec2;

    use super::*;

    fn points_2d(n: u32, dims: u32) -> Vec<Vec2> {
        let mut s = StratifiedSampler::new(n, 42);
        (0..n)
            .map(|i| {
                s.start_pixel_sample_at(UVec2::new(7, 9), i, dims);
                s.next_2d()
            })
            .collect()
    }

    #[test]
    fn exactly_one_point_per_stratum_2d() {
        for n in [1u32, 6, 16, 32, 13, 100] {
            let (nx, ny) = near_square_factors(n);
            for dim in [0u32, 2, 11] {
                let mut count = vec![0u32; n as usize];
                for p in points_2d(n, dim) {
                    let cx = (p.x as f64 * nx as f64) as u32;
                    let cy = (p.y as f64 * ny as f64) as u32;
                    count[(cy * nx + cx) as usize] += 1;
                }
                assert!(count.iter().all(|&c| c == 1), "n={n} dim={dim}: {count:?}");
            }
        }
    }

    #[test]
    fn exactly_one_point_per_stratum_1d() {
        let n = 37u32;
        let mut s = StratifiedSampler::new(n, 1);
        let mut count = vec![0u32; n as usize];
        for i in 0..n {
            s.start_pixel_sample_at(UVec2::ZERO, i, 5);
            count[(s.next_1d() as f64 * n as f64) as usize] += 1;
        }
        assert!(count.iter().all(|&c| c == 1));
    }

    #[test]
    fn dimensions_use_different_permutations() {
        let a = points_2d(64, 0);
        let b = points_2d(64, 2);
        let same = a.iter().zip(&b).filter(|(p, q)| (p.x * 8.0) as u32 == (q.x * 8.0) as u32).count();
        assert!(same < 32, "strata are correlated across dimensions: {same}");
    }
}
