//! Halton samples with random digit permutations (Halton 1960; Faure & Lemieux 2009 for the
//! randomisation; pbrt-v4 §8.6.2, `RandomizeStrategy::PermuteDigits`).
//!
//! Dimension `d` of sample `i` is the radical inverse of `i` in the `d`-th prime base `b`,
//! `Σ_j π_j(a_j) b^−(j+1)` where `a_j` are the base-`b` digits of `i` and each digit position `j`
//! has its own random permutation `π_j` of `0..b`. The permutations are not stored: `π_j(a)` is
//! Kensler's hash permutation ([`permutation_element`]) keyed by (seed, pixel, dimension, `j`),
//! and for base 2 a permutation of `{0, 1}` is an XOR with one random bit, so the whole
//! coordinate is a bit reversal plus an XOR. Digits are taken to 2^−25 precision (beyond `f32`) (trailing zero
//! digits are permuted too, which keeps every coordinate uniformly distributed).
//!
//! Each pixel gets its own randomised sequence (pbrt-v4 instead spreads one sequence over the
//! image, which needs the resolution). Beyond the first [`HALTON_PRIMES`] dimensions the bases
//! repeat with fresh permutations.
//!
//! # Sample counts
//! Any `N` works. In dimensions `(0, 1)` (bases 2 and 3) the first `2^a · 3^b` points are
//! stratified on the `2^a × 3^b` grid; other counts are partially stratified, like any prefix of
//! a low-discrepancy sequence. High bases stratify only at large `N` (base 311 needs 311 points
//! for one point per 1/311), which is the usual weakness of Halton in high dimensions.

use glam::Vec2;

use super::hash::{fixed_to_unit_f32, hash_dimension, mix_bits, permutation_element, ONE_MINUS_EPSILON};
use super::{SampleCursor, Sampler};

/// Number of prime bases before they repeat.
pub const HALTON_PRIMES: usize = 128;

/// The first [`HALTON_PRIMES`] primes.
pub static PRIMES: [u32; HALTON_PRIMES] = first_primes();

const fn first_primes() -> [u32; HALTON_PRIMES] {
    let mut out = [0u32; HALTON_PRIMES];
    let mut count = 0;
    let mut candidate = 2u32;
    while count < HALTON_PRIMES {
        let mut d = 2;
        let mut prime = true;
        while d * d <= candidate {
            if candidate.is_multiple_of(d) {
                prime = false;
                break;
            }
            d += 1;
        }
        if prime {
            out[count] = candidate;
            count += 1;
        }
        candidate += 1;
    }
    out
}

/// The radical inverse of `index` in `base` with digit permutations keyed by `seed`.
#[inline]
pub fn permuted_radical_inverse(index: u32, base: u32, seed: u64) -> f32 {
    if base == 2 {
        // π_j is "flip or not": one random bit per digit position.
        return fixed_to_unit_f32(index.reverse_bits() ^ (seed as u32));
    }
    let inv_base = 1.0 / base as f64;
    let mut a = index;
    let mut weight = inv_base;
    let mut result = 0.0f64;
    let mut j = 0u64;
    while weight > 1.0 / 33_554_432.0 {
        let digit = a % base;
        a /= base;
        let p = mix_bits(seed ^ j.wrapping_mul(0x9e37_79b9_7f4a_7c15)) as u32;
        result += permutation_element(digit, base, p) as f64 * weight;
        weight *= inv_base;
        j += 1;
    }
    (result as f32).min(ONE_MINUS_EPSILON)
}

/// Randomised Halton samples, one sequence per pixel.
#[derive(Clone, Debug)]
pub struct HaltonSampler {
    cursor: SampleCursor,
}

impl HaltonSampler {
    /// A sampler for `samples_per_pixel` samples (any count).
    pub fn new(samples_per_pixel: u32, seed: u64) -> Self {
        HaltonSampler { cursor: SampleCursor::new(samples_per_pixel, seed) }
    }

    #[inline]
    fn coordinate(&self, dimension: u32) -> f32 {
        let base = PRIMES[dimension as usize % HALTON_PRIMES];
        let key = hash_dimension(self.cursor.pixel_hash, dimension, 0x004a_170e);
        permuted_radical_inverse(self.cursor.index, base, key)
    }
}

impl Sampler for HaltonSampler {
    cursor_field!();

    #[inline]
    fn sample_1d(&mut self) -> f32 {
        self.coordinate(self.cursor.dimension)
    }

    #[inline]
    fn sample_2d(&mut self) -> Vec2 {
        let d = self.cursor.dimension;
        Vec2::new(self.coordinate(d), self.coordinate(d + 1))
    }
}

#[cfg(test)]
mod tests {
    use glam::UVec2;

    use super::*;

    #[test]
    fn primes_are_primes() {
        assert_eq!(&PRIMES[..6], &[2, 3, 5, 7, 11, 13]);
        assert_eq!(PRIMES[HALTON_PRIMES - 1], 719);
    }

    #[test]
    fn first_dims_stratify_on_the_2_by_3_grid() {
        let mut s = HaltonSampler::new(36, 99);
        let mut cells = [0u32; 36];
        for i in 0..36 {
            s.start_pixel_sample(UVec2::new(4, 4), i);
            let p = s.next_2d();
            cells[(p.y * 9.0) as usize * 4 + (p.x * 4.0) as usize] += 1;
        }
        assert!(cells.iter().all(|&c| c == 1), "{cells:?}");
    }

    #[test]
    fn radical_inverse_base_5_is_stratified() {
        let n = 125u32;
        let mut cells = vec![0; n as usize];
        for i in 0..n {
            cells[(permuted_radical_inverse(i, 5, 1234) * n as f32) as usize] += 1;
        }
        assert!(cells.iter().all(|&c| c == 1));
    }
}
