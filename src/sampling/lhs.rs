//! Latin hypercube and correlated multi-jittered sampling (Kensler 2013, "Correlated
//! Multi-Jittered Sampling", Pixar Technical Memo 13-01).
//!
//! Each 1D request is a Latin hypercube stratum: sample `index` lands in stratum
//! `π_d(index)` of `N` equal strata, with an independent hash permutation `π_d` per dimension.
//! Each 2D request is Kensler's correlated multi-jittered pattern on an `m × n = N` grid: the
//! points form a Latin hypercube in both axes (exactly one point in each of the `N` columns and
//! `N` rows) *and* one point in each coarse `m × n` cell. All permutations come from Kensler's
//! hash-based `permute`, so nothing is stored and any `N` works.
//!
//! # Sample counts that are not squares
//! The Latin hypercube property (one point per row and per column) holds for every `N`. The
//! coarse `m × n` jitter grid uses the most nearly square factorisation of `N`
//! ([`near_square_factors`]): for `N = 2^k` it is `2^⌊k/2⌋ × 2^⌈k/2⌉`; for prime `N` it is
//! `1 × N` and the pattern reduces to a plain Latin hypercube without 2D stratification.
//! Indices `≥ N` start a fresh, independently permuted pass.

use glam::Vec2;

use super::hash::{hash_dimension, hash_index, permutation_element, stratum_sample, u32_to_unit_f32};
use super::{near_square_factors, SampleCursor, Sampler};

/// Distinguishes this sampler's hashes from the other samplers' (LHS).
const SALT: u64 = 0x4c48_0000_0000;
/// Latin hypercube (1D) / correlated multi-jittered (2D) samples.
#[derive(Clone, Debug)]
pub struct LhsSampler {
    cursor: SampleCursor,
    m: u32,
    n: u32,
}

impl LhsSampler {
    /// A sampler for `samples_per_pixel` samples (any count ≥ 1).
    pub fn new(samples_per_pixel: u32, seed: u64) -> Self {
        let cursor = SampleCursor::new(samples_per_pixel, seed);
        let (m, n) = near_square_factors(cursor.samples_per_pixel);
        LhsSampler { cursor, m, n }
    }

    /// The coarse multi-jitter grid `(m, n)` used by 2D requests.
    pub fn grid(&self) -> (u32, u32) {
        (self.m, self.n)
    }

    /// The pattern hash for the current (pixel, pass, dimension) and the index within the pass.
    #[inline]
    fn pattern(&self) -> (u64, u32) {
        let c = &self.cursor;
        let count = c.samples_per_pixel;
        let pass = c.index / count;
        let h = hash_dimension(c.pixel_hash, c.dimension, pass as u64 | SALT);
        (h, c.index % count)
    }
}

impl Sampler for LhsSampler {
    cursor_field!();

    #[inline]
    fn sample_1d(&mut self) -> f32 {
        let (h, s) = self.pattern();
        let count = self.cursor.samples_per_pixel;
        let stratum = permutation_element(s, count, h as u32);
        let jitter = u32_to_unit_f32(hash_index(h, s) as u32);
        stratum_sample(stratum, jitter, count)
    }

    #[inline]
    fn sample_2d(&mut self) -> Vec2 {
        let (h, s) = self.pattern();
        let (m, n, count) = (self.m, self.n, self.cursor.samples_per_pixel);
        let p = h as u32;
        // Kensler's cmj(): shuffle the sample order, then place it in its coarse cell with
        // the same (correlated) column/row permutations for every cell.
        let s = permutation_element(s, count, p.wrapping_mul(0x5163_3e2d));
        let sx = permutation_element(s % m, m, p.wrapping_mul(0x68bc_21eb));
        let sy = permutation_element(s / m, n, p.wrapping_mul(0x02e5_be93));
        let j = hash_index(h, s);
        let jx = u32_to_unit_f32(j as u32);
        let jy = u32_to_unit_f32((j >> 32) as u32);
        // x = (s%m + (sy + jx)/n)/m and y = (s/m + (sx + jy)/m)/n, as fine strata of N.
        let x = stratum_sample((s % m) * n + sy, jx, count);
        let y = stratum_sample((s / m) * m + sx, jy, count);
        Vec2::new(x, y)
    }
}

#[cfg(test)]
mod tests {
    use glam::UVec2;

    use super::*;

    #[test]
    fn one_point_per_row_and_column_and_coarse_cell() {
        for count in [1u32, 2, 7, 12, 16, 31, 64, 100] {
            let mut sampler = LhsSampler::new(count, 11);
            let (m, n) = sampler.grid();
            let (mut rows, mut cols) = (vec![0; count as usize], vec![0; count as usize]);
            let mut cells = vec![0; count as usize];
            for i in 0..count {
                sampler.start_pixel_sample_at(UVec2::new(1, 2), i, 4);
                let p = sampler.next_2d();
                cols[(p.x as f64 * count as f64) as usize] += 1;
                rows[(p.y as f64 * count as f64) as usize] += 1;
                let (cx, cy) = ((p.x as f64 * m as f64) as u32, (p.y as f64 * n as f64) as u32);
                cells[(cy * m + cx) as usize] += 1;
            }
            assert!(rows.iter().all(|&c| c == 1), "N={count} rows {rows:?}");
            assert!(cols.iter().all(|&c| c == 1), "N={count} cols {cols:?}");
            assert!(cells.iter().all(|&c| c == 1), "N={count} cells {cells:?}");
        }
    }

    #[test]
    fn one_point_per_stratum_1d() {
        let count = 29u32;
        let mut sampler = LhsSampler::new(count, 5);
        let mut strata = vec![0; count as usize];
        for i in 0..count {
            sampler.start_pixel_sample_at(UVec2::ZERO, i, 3);
            strata[(sampler.next_1d() as f64 * count as f64) as usize] += 1;
        }
        assert!(strata.iter().all(|&c| c == 1));
    }
}
