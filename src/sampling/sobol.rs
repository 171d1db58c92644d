//! Owen-scrambled Sobol samples (Sobol 1967; Joe & Kuo 2008 direction numbers; Burley 2020,
//! "Practical Hash-based Owen Scrambling", JCGT 9(4); pbrt-v4 §8.7).
//!
//! A Sobol point is the XOR of the generator-matrix columns selected by the set bits of its
//! index ([`sobol_bits`]); every coordinate is then Owen-scrambled with Burley's hash-based
//! nested uniform scramble ([`nested_uniform_scramble`]), seeded per (seed, pixel, dimension).
//! Owen scrambling keeps the net structure (every power-of-two prefix of dimensions 0 and 1 is a
//! (0, m, 2)-net) while making each point uniformly distributed, so estimates are unbiased and
//! independent between pixels.
//!
//! Two modes ([`SobolMode`]):
//! - **Padded** (default, pbrt-v4's `PaddedSobolSampler`, Burley's "shuffled" Sobol): every 1D
//!   request uses Sobol dimension 0 and every 2D request dimensions 0–1, with the sample index
//!   shuffled by a nested uniform scramble seeded per dimension. Each pair is therefore a
//!   scrambled (0, 2)-sequence — the best 2D projection Sobol has — and pairs are decorrelated
//!   from each other, like stratified sampling's per-dimension permutations.
//! - **Global**: dimension `d` of the sample is Sobol dimension `d` (up to
//!   [`SOBOL_DIMENSIONS`]); a true `d`-dimensional low-discrepancy point, which suits
//!   moderate-dimensional integrals. Dimensions beyond the table fall back to padding.
//!
//! # Sample counts that are not powers of two
//! Any `N` works: the first `N` points are always used in order. Nets exist only at powers of
//! two; for other `N`, the first `2^⌊log2 N⌋` points form a (0, m, 2)-net and the remainder is
//! the start of the next net, so the estimate is still unbiased and well stratified, but the
//! error is somewhat higher than at the neighbouring powers of two. Because the index shuffle
//! maps aligned blocks of `2^k` indices onto aligned blocks, this holds in padded mode too.

use glam::Vec2;

use super::hash::{
    fixed_to_unit_f32, hash_dimension, mix_bits, nested_uniform_scramble, nested_uniform_scramble_reversed,
};
pub use super::sobol_matrices::SOBOL_DIMENSIONS;
use super::sobol_matrices::{SOBOL_BYTE_TABLES, SOBOL_DIM1_REVERSED_BYTE_TABLES, SOBOL_MATRICES};
use super::{SampleCursor, Sampler};
use glam::UVec2;

/// How sample dimensions map onto Sobol dimensions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SobolMode {
    /// Every 1D/2D request uses Sobol dimensions 0(–1) with a shuffled index (pbrt-v4 padded).
    Padded,
    /// Sample dimension `d` is Sobol dimension `d` (for `d` < [`SOBOL_DIMENSIONS`]).
    Global,
}

/// The unscrambled Sobol coordinate of `index` in `dimension`, as a 0.32 fixed-point fraction.
#[inline]
pub fn sobol_bits(mut index: u32, dimension: usize) -> u32 {
    debug_assert!(dimension < SOBOL_DIMENSIONS);
    if dimension < SOBOL_BYTE_TABLES.len() {
        // Dimensions 0 and 1 serve every padded request with a shuffled (full 32-bit) index:
        // four byte-table lookups instead of up to 32 data-dependent steps.
        return byte_table_lookup(&SOBOL_BYTE_TABLES[dimension], index);
    }
    let matrix = &SOBOL_MATRICES[dimension];
    let mut x = 0u32;
    while index != 0 {
        x ^= matrix[index.trailing_zeros() as usize];
        index &= index - 1;
    }
    x
}

/// The XOR of the columns `index`'s bytes select, from per-byte tables (four lookups).
#[inline]
fn byte_table_lookup(t: &[[u32; 256]; 4], index: u32) -> u32 {
    let b = index.to_le_bytes();
    t[0][b[0] as usize] ^ t[1][b[1] as usize] ^ t[2][b[2] as usize] ^ t[3][b[3] as usize]
}

/// [`owen_scrambled_sobol`] in dimension 0, the one every padded request uses: dimension 0's
/// bits are `index.reverse_bits()`, so its nested uniform scramble,
/// `reverse(LK(reverse(reverse(index))))`, is `reverse(LK(index))`: the same bits with two bit
/// reversals and a table lookup fewer (the sampler's hottest line, issue 10's profile).
#[inline]
pub fn owen_scrambled_sobol_dim0(index: u32, seed: u32) -> f32 {
    fixed_to_unit_f32(nested_uniform_scramble_reversed(index, seed))
}

/// [`owen_scrambled_sobol`] in dimension 1, the second coordinate of every padded 2D request:
/// the scramble `reverse(LK(reverse(bits)))` starts from the bit-reversed coordinate, which
/// the reversed byte tables give directly, so one bit reversal fewer.
#[inline]
pub fn owen_scrambled_sobol_dim1(index: u32, seed: u32) -> f32 {
    let reversed = byte_table_lookup(&SOBOL_DIM1_REVERSED_BYTE_TABLES, index);
    fixed_to_unit_f32(nested_uniform_scramble_reversed(reversed, seed))
}

/// The Owen-scrambled Sobol coordinate in `[0, 1)` of `index` in `dimension` for `seed`.
#[inline]
pub fn owen_scrambled_sobol(index: u32, dimension: usize, seed: u32) -> f32 {
    fixed_to_unit_f32(nested_uniform_scramble(sobol_bits(index, dimension), seed))
}

/// Owen-scrambled Sobol samples, padded or global.
#[derive(Clone, Debug)]
pub struct SobolSampler {
    cursor: SampleCursor,
    mode: SobolMode,
    /// `cursor.index.reverse_bits()`, kept per sample: every padded request's index shuffle
    /// starts from it.
    reversed_index: u32,
}

impl SobolSampler {
    /// A sampler for `samples_per_pixel` samples (best at powers of two; any count works).
    pub fn new(samples_per_pixel: u32, seed: u64, mode: SobolMode) -> Self {
        SobolSampler { cursor: SampleCursor::new(samples_per_pixel, seed), mode, reversed_index: 0 }
    }

    /// The mode chosen at construction.
    pub fn mode(&self) -> SobolMode {
        self.mode
    }

    #[inline]
    fn hash(&self) -> u64 {
        hash_dimension(self.cursor.pixel_hash, self.cursor.dimension, 0x0005_0b01)
    }

    #[inline]
    fn global(&self, width: u32) -> bool {
        self.mode == SobolMode::Global && (self.cursor.dimension + width) as usize <= SOBOL_DIMENSIONS
    }

    /// The padded mode's shuffled index under `seed`.
    #[inline]
    fn shuffled_index(&self, seed: u32) -> u32 {
        debug_assert_eq!(
            self.reversed_index,
            self.cursor.index.reverse_bits(),
            "index moved without a start"
        );
        nested_uniform_scramble_reversed(self.reversed_index, seed)
    }
}

impl Sampler for SobolSampler {
    cursor_field!();

    #[inline]
    fn start_pixel_sample_at(&mut self, pixel: UVec2, index: u32, dimension: u32) {
        self.cursor.start(pixel, index, dimension);
        self.reversed_index = index.reverse_bits();
    }

    #[inline]
    fn sample_1d(&mut self) -> f32 {
        let h = self.hash();
        let c = &self.cursor;
        if self.global(1) {
            owen_scrambled_sobol(c.index, c.dimension as usize, h as u32)
        } else {
            let index = self.shuffled_index(h as u32);
            owen_scrambled_sobol_dim0(index, (h >> 32) as u32)
        }
    }

    #[inline]
    fn sample_2d(&mut self) -> Vec2 {
        let h = self.hash();
        let h2 = mix_bits(h);
        let c = &self.cursor;
        if self.global(2) {
            let d = c.dimension as usize;
            Vec2::new(
                owen_scrambled_sobol(c.index, d, h as u32),
                owen_scrambled_sobol(c.index, d + 1, (h >> 32) as u32),
            )
        } else {
            let index = self.shuffled_index(h as u32);
            Vec2::new(
                owen_scrambled_sobol_dim0(index, (h >> 32) as u32),
                owen_scrambled_sobol_dim1(index, h2 as u32),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::sobol_matrices::JOE_KUO;
    use super::*;

    /// Multiplicative order of `x` modulo the GF(2) polynomial `poly` of degree `s`.
    fn order_of_x(poly: u32, s: u32) -> u32 {
        let mut r = 1u32;
        for e in 1..=(1u32 << s) {
            r <<= 1;
            if r & (1 << s) != 0 {
                r ^= poly;
            }
            if r == 1 {
                return e;
            }
        }
        0
    }

    #[test]
    fn joe_kuo_polynomials_are_primitive_and_distinct() {
        let mut seen = std::collections::HashSet::new();
        for &(s, a, m) in JOE_KUO.iter() {
            let poly = (1 << s) | (a << 1) | 1;
            assert_eq!(order_of_x(poly, s), (1 << s) - 1, "x^{s} poly a={a} is not primitive");
            assert!(seen.insert(poly), "polynomial repeated");
            for (k, &mk) in m.iter().take(s as usize).enumerate() {
                assert!(mk % 2 == 1 && mk < (2 << k), "bad m_{k} = {mk}");
            }
        }
    }

    #[test]
    fn every_dimension_is_a_0_1_sequence() {
        for d in 0..SOBOL_DIMENSIONS {
            for m in 0..=10u32 {
                let n = 1u32 << m;
                for block in 0..2u32 {
                    let mut seen = vec![false; n as usize];
                    for i in block * n..(block + 1) * n {
                        let cell = if m == 0 { 0 } else { (sobol_bits(i, d) >> (32 - m)) as usize };
                        assert!(!seen[cell], "dim {d}, m {m}: cell {cell} twice");
                        seen[cell] = true;
                    }
                }
            }
        }
    }

    #[test]
    fn byte_tables_match_the_matrices() {
        for (d, matrix) in SOBOL_MATRICES.iter().take(2).enumerate() {
            for i in [0u32, 1, 2, 255, 256, 0xdead_beef, u32::MAX, 0x8000_0001] {
                let x =
                    matrix.iter().enumerate().filter(|(k, _)| (i >> k) & 1 == 1).fold(0, |x, (_, &c)| x ^ c);
                assert_eq!(sobol_bits(i, d), x);
            }
        }
    }

    /// 100 000 (index, seed) pairs from an xorshift32 stream started at `x`, the seed being
    /// the state turned left by `turn` and XORed with `mix`.
    fn xorshift_pairs(mut x: u32, turn: u32, mix: u32) -> impl Iterator<Item = (u32, u32)> {
        (0..100_000).map(move |_| {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            (x, x.rotate_left(turn) ^ mix)
        })
    }

    #[test]
    fn dimension_0_shortcut_is_the_scrambled_sobol_bit_for_bit() {
        for (index, seed) in xorshift_pairs(0x2545_f491, 11, 0x9e37_79b9) {
            let a = owen_scrambled_sobol(index, 0, seed);
            assert_eq!(a.to_bits(), owen_scrambled_sobol_dim0(index, seed).to_bits(), "{index} {seed}");
        }
    }

    #[test]
    fn dimension_1_and_index_shortcuts_are_the_scramble_bit_for_bit() {
        for (index, seed) in xorshift_pairs(0x9e37_79b9, 7, 0x2545_f491) {
            let a = owen_scrambled_sobol(index, 1, seed);
            assert_eq!(a.to_bits(), owen_scrambled_sobol_dim1(index, seed).to_bits(), "{index} {seed}");
            let s = nested_uniform_scramble(index, seed);
            assert_eq!(s, nested_uniform_scramble_reversed(index.reverse_bits(), seed), "{index} {seed}");
        }
    }

    #[test]
    fn known_values_of_the_first_dimensions() {
        // Dimension 1 (s=1, a=0, m=1) in natural (not Gray-code) order.
        let expected = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, &e) in expected.iter().enumerate() {
            assert_eq!(sobol_bits(i as u32, 1) as f64 / 4_294_967_296.0, e);
            assert_eq!(sobol_bits(i as u32, 0), (i as u32).reverse_bits());
        }
    }
}
