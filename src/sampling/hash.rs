//! Integer hashing and hash-driven permutations shared by the samplers.
//!
//! Every sampler in this module is a pure function of (seed, pixel, sample index, dimension);
//! these helpers turn such tuples into well-mixed bits without any state or allocation:
//!
//! - [`mix_bits`]: the 64-bit finaliser pbrt-v4 uses (`util/hash.h`, `MixBits`), a variant of
//!   Stafford's "Mix13" / splitmix64 finaliser.
//! - [`permutation_element`]: Kensler's hash-based permutation (Kensler 2013, "Correlated
//!   Multi-Jittered Sampling", Pixar TM 13-01, §3 `permute`), which returns the `i`-th element
//!   of a random permutation of `0..n` for any `n` by cycle walking.
//! - [`laine_karras_permutation`] and [`nested_uniform_scramble`]: Burley 2020, "Practical
//!   Hash-based Owen Scrambling", JCGT 9(4), listings 2–3. An Owen (nested uniform) scramble of
//!   base-2 digits computed from a hash instead of a stored random tree.

/// The 64-bit bit mixer of pbrt-v4 (`MixBits`): a bijection on `u64` with full avalanche.
#[inline]
pub fn mix_bits(mut v: u64) -> u64 {
    v ^= v >> 31;
    v = v.wrapping_mul(0x7fb5_d329_728e_a185);
    v ^= v >> 27;
    v = v.wrapping_mul(0x81da_def4_bc2d_d44d);
    v ^= v >> 33;
    v
}

/// Hash a short tuple of integers into 64 well-mixed bits (order matters).
#[inline]
pub fn hash_u64s(values: &[u64]) -> u64 {
    let mut h = 0x9e37_79b9_7f4a_7c15_u64;
    for &v in values {
        h = mix_bits(h ^ v.wrapping_mul(0xbf58_476d_1ce4_e5b9).wrapping_add(0x94d0_49bb_1331_11eb));
    }
    h
}

/// The hash every sampler uses for one (seed, pixel, extra, dimension) tuple.
#[inline]
pub fn hash_sample(seed: u64, px: u32, py: u32, extra: u64, dimension: u32) -> u64 {
    hash_dimension(hash_pixel(seed, px, py), dimension, extra)
}

/// Hash of `(seed, pixel)`; samplers compute it once per `start_pixel_sample`.
#[inline]
pub fn hash_pixel(seed: u64, px: u32, py: u32) -> u64 {
    hash_u64s(&[seed, ((px as u64) << 32) | py as u64])
}

/// One mixing round from a pixel hash to the hash of `(dimension, extra)` within the pixel.
#[inline]
pub fn hash_dimension(pixel_hash: u64, dimension: u32, extra: u64) -> u64 {
    mix_bits(
        pixel_hash
            ^ (dimension as u64 + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ extra.wrapping_mul(0xd1b5_4a32_d192_ed03),
    )
}

/// 64 random bits for sample `index` under a dimension hash (jitter within a stratum).
#[inline]
pub fn hash_index(dimension_hash: u64, index: u32) -> u64 {
    mix_bits(dimension_hash ^ (index as u64 + 1).wrapping_mul(0xbf58_476d_1ce4_e5b9))
}

/// The largest `f32` below one: samples are returned in `[0, 1)`.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// Map 32 random bits to a float in `[0, 1)` (the top 24 bits, so every value is exact).
#[inline]
pub fn u32_to_unit_f32(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// Map a 0.32 fixed-point fraction `bits / 2^32` to `[0, 1)`, truncated to 24 bits.
///
/// Truncation (not rounding) keeps every point inside the dyadic interval its bits name, so
/// the net properties of Sobol and Halton points survive the conversion to `f32`.
#[inline]
pub fn fixed_to_unit_f32(bits: u32) -> f32 {
    u32_to_unit_f32(bits)
}

/// The point `(stratum + jitter) / strata`, guaranteed to lie in
/// `[stratum / strata, (stratum + 1) / strata)` despite `f32` rounding.
#[inline]
pub fn stratum_sample(stratum: u32, jitter: f32, strata: u32) -> f32 {
    let n = strata as f64;
    let (lo, hi) = (stratum as f64 / n, (stratum as f64 + 1.0) / n);
    let mut x = ((stratum as f64 + jitter as f64) / n) as f32;
    if x as f64 >= hi {
        x = f32::from_bits(x.to_bits() - 1);
    }
    if (x as f64) < lo {
        x = f32::from_bits(x.to_bits() + 1);
    }
    x.min(ONE_MINUS_EPSILON)
}

/// The `i`-th element of the permutation of `0..n` selected by `p` (Kensler 2013, `permute`).
///
/// `n` may be any positive count; `i` must be below `n`.
#[inline]
pub fn permutation_element(mut i: u32, n: u32, p: u32) -> u32 {
    debug_assert!(n > 0 && i < n);
    let mut w = n - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | (p >> 27));
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < n {
            break;
        }
    }
    ((i as u64 + p as u64) % n as u64) as u32
}

/// Burley's Laine–Karras-style hash: each output bit depends only on the same and lower bits.
#[inline]
pub fn laine_karras_permutation(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// Owen-scramble the base-2 digits of a 0.32 fixed-point fraction (Burley 2020, listing 3).
///
/// Also used to shuffle sample indices: it maps each aligned block of `2^k` indices onto an
/// aligned block of `2^k` indices, so power-of-two prefixes of a net stay nets.
#[inline]
pub fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    nested_uniform_scramble_reversed(x.reverse_bits(), seed)
}

/// [`nested_uniform_scramble`] of `x`, given `reversed = x.reverse_bits()`: callers that have
/// the reversed bits already (the Sobol sampler's dimension 0, its reversed dimension-1 tables,
/// its per-sample reversed index) skip one bit reversal.
#[inline]
pub fn nested_uniform_scramble_reversed(reversed: u32, seed: u32) -> u32 {
    laine_karras_permutation(reversed, seed).reverse_bits()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutation_element_is_a_permutation_for_any_n() {
        for n in [1u32, 2, 3, 5, 7, 16, 17, 100, 257] {
            for p in [0u32, 1, 0xdead_beef, 12345] {
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let j = permutation_element(i, n, p) as usize;
                    assert!(!seen[j], "n={n} p={p}: {j} twice");
                    seen[j] = true;
                }
            }
        }
    }

    #[test]
    fn nested_uniform_scramble_is_blockwise_bijective() {
        // The first 2^k indices must map onto one aligned block of 2^k values.
        for seed in [1u32, 77, 0x1234_5678] {
            for k in 0..8u32 {
                let n = 1u32 << k;
                let block = nested_uniform_scramble(0, seed) >> k;
                let mut seen = vec![false; n as usize];
                for i in 0..n {
                    let j = nested_uniform_scramble(i, seed);
                    assert_eq!(j >> k, block);
                    let low = (j & (n - 1)) as usize;
                    assert!(!seen[low]);
                    seen[low] = true;
                }
            }
        }
    }

    #[test]
    fn stratum_samples_stay_in_their_stratum() {
        for n in [3u32, 7, 10, 1000, 1 << 20, 999_983] {
            for s in [0, 1, n / 3, n - 1] {
                for j in [0.0, 0.5, ONE_MINUS_EPSILON] {
                    let x = stratum_sample(s, j, n) as f64;
                    assert!((x * n as f64).floor() as u32 == s, "n={n} s={s} j={j}: {x}");
                }
            }
        }
    }

    #[test]
    fn unit_floats_are_below_one() {
        assert!(u32_to_unit_f32(u32::MAX) < 1.0);
        assert!(fixed_to_unit_f32(u32::MAX) < 1.0);
        assert_eq!(fixed_to_unit_f32(1 << 31), 0.5);
    }
}
