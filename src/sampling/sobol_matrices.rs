//! Sobol generator matrices for the first 64 dimensions.
//!
//! The primitive polynomials and initial direction numbers `m_1 … m_s` are those of Joe & Kuo,
//! "Constructing Sobol sequences with better two-dimensional projections", SIAM J. Sci. Comput.
//! 30 (2008), data file `new-joe-kuo-6.21201` (dimensions 2–64; dimension 1 is van der Corput).
//! Each row is `(s, a, [m_1, …, m_s])`: degree, the polynomial's inner coefficients as bits, and
//! the initial odd direction numbers. The 32 direction numbers per dimension are expanded at
//! compile time with the Bratley–Fox recurrence (ACM TOMS Algorithm 659), left-aligned so that
//! `v_k = m_k · 2^(32−k)`.

/// Number of Sobol dimensions available.
pub const SOBOL_DIMENSIONS: usize = 64;

/// `(s, a, m_1..m_s)` for dimensions 2..=64 (Joe & Kuo, `new-joe-kuo-6.21201`).
pub(crate) const JOE_KUO: [(u32, u32, [u32; 9]); SOBOL_DIMENSIONS - 1] = [
    (1, 0, [1, 0, 0, 0, 0, 0, 0, 0, 0]),
    (2, 1, [1, 3, 0, 0, 0, 0, 0, 0, 0]),
    (3, 1, [1, 3, 1, 0, 0, 0, 0, 0, 0]),
    (3, 2, [1, 1, 1, 0, 0, 0, 0, 0, 0]),
    (4, 1, [1, 1, 3, 3, 0, 0, 0, 0, 0]),
    (4, 4, [1, 3, 5, 13, 0, 0, 0, 0, 0]),
    (5, 2, [1, 1, 5, 5, 17, 0, 0, 0, 0]),
    (5, 4, [1, 1, 5, 5, 5, 0, 0, 0, 0]),
    (5, 7, [1, 1, 7, 11, 19, 0, 0, 0, 0]),
    (5, 11, [1, 1, 5, 1, 1, 0, 0, 0, 0]),
    (5, 13, [1, 1, 1, 3, 11, 0, 0, 0, 0]),
    (5, 14, [1, 3, 5, 5, 31, 0, 0, 0, 0]),
    (6, 1, [1, 3, 3, 9, 7, 49, 0, 0, 0]),
    (6, 13, [1, 1, 1, 15, 21, 21, 0, 0, 0]),
    (6, 16, [1, 3, 1, 13, 27, 49, 0, 0, 0]),
    (6, 19, [1, 1, 1, 15, 7, 5, 0, 0, 0]),
    (6, 22, [1, 3, 1, 15, 13, 25, 0, 0, 0]),
    (6, 25, [1, 1, 5, 5, 19, 61, 0, 0, 0]),
    (7, 1, [1, 3, 7, 11, 23, 15, 103, 0, 0]),
    (7, 4, [1, 3, 7, 13, 13, 15, 69, 0, 0]),
    (7, 7, [1, 1, 3, 13, 7, 35, 63, 0, 0]),
    (7, 8, [1, 3, 5, 9, 1, 25, 53, 0, 0]),
    (7, 14, [1, 3, 1, 13, 9, 35, 107, 0, 0]),
    (7, 19, [1, 3, 1, 5, 27, 61, 31, 0, 0]),
    (7, 21, [1, 1, 5, 11, 19, 41, 61, 0, 0]),
    (7, 28, [1, 3, 5, 3, 3, 13, 69, 0, 0]),
    (7, 31, [1, 1, 7, 13, 1, 19, 1, 0, 0]),
    (7, 32, [1, 3, 7, 5, 13, 19, 59, 0, 0]),
    (7, 37, [1, 1, 3, 9, 25, 29, 41, 0, 0]),
    (7, 41, [1, 3, 5, 13, 23, 1, 55, 0, 0]),
    (7, 42, [1, 3, 7, 3, 13, 59, 17, 0, 0]),
    (7, 50, [1, 3, 1, 3, 5, 53, 69, 0, 0]),
    (7, 55, [1, 1, 5, 5, 23, 33, 13, 0, 0]),
    (7, 56, [1, 1, 7, 7, 1, 61, 123, 0, 0]),
    (7, 59, [1, 1, 7, 9, 13, 61, 49, 0, 0]),
    (7, 62, [1, 3, 3, 5, 3, 55, 33, 0, 0]),
    (8, 14, [1, 3, 1, 15, 31, 13, 49, 245, 0]),
    (8, 21, [1, 3, 5, 15, 31, 59, 63, 97, 0]),
    (8, 22, [1, 3, 1, 11, 11, 11, 77, 249, 0]),
    (8, 38, [1, 3, 1, 11, 27, 43, 71, 9, 0]),
    (8, 47, [1, 1, 7, 15, 21, 11, 81, 45, 0]),
    (8, 49, [1, 3, 7, 3, 25, 31, 65, 79, 0]),
    (8, 50, [1, 3, 1, 1, 19, 11, 3, 205, 0]),
    (8, 52, [1, 1, 5, 9, 19, 21, 29, 157, 0]),
    (8, 56, [1, 3, 7, 11, 1, 33, 89, 185, 0]),
    (8, 67, [1, 3, 3, 3, 15, 9, 79, 71, 0]),
    (8, 70, [1, 3, 7, 11, 15, 39, 119, 27, 0]),
    (8, 84, [1, 1, 3, 1, 11, 31, 97, 225, 0]),
    (8, 97, [1, 1, 1, 3, 23, 43, 57, 177, 0]),
    (8, 103, [1, 3, 7, 7, 17, 17, 37, 71, 0]),
    (8, 115, [1, 3, 1, 5, 27, 63, 123, 213, 0]),
    (8, 122, [1, 1, 3, 5, 11, 43, 53, 133, 0]),
    (9, 8, [1, 3, 5, 5, 29, 17, 47, 173, 479]),
    (9, 13, [1, 3, 3, 11, 3, 1, 109, 9, 69]),
    (9, 16, [1, 1, 1, 5, 17, 39, 23, 5, 343]),
    (9, 22, [1, 3, 1, 5, 25, 15, 31, 103, 499]),
    (9, 25, [1, 1, 1, 11, 11, 17, 63, 105, 183]),
    (9, 44, [1, 1, 5, 11, 9, 29, 97, 231, 363]),
    (9, 47, [1, 1, 5, 15, 19, 45, 41, 7, 383]),
    (9, 52, [1, 3, 7, 7, 31, 19, 83, 137, 221]),
    (9, 55, [1, 1, 1, 3, 23, 15, 111, 223, 83]),
    (9, 59, [1, 1, 5, 13, 31, 15, 55, 25, 161]),
    (9, 62, [1, 1, 3, 13, 25, 47, 39, 87, 257]),
];

/// Column `k` of dimension `d` is the direction number for bit `k` of the sample index.
pub(crate) static SOBOL_MATRICES: [[u32; 32]; SOBOL_DIMENSIONS] = SOBOL_MATRICES_CONST;

const fn expand() -> [[u32; 32]; SOBOL_DIMENSIONS] {
    let mut out = [[0u32; 32]; SOBOL_DIMENSIONS];
    let mut k = 0;
    while k < 32 {
        out[0][k] = 1u32 << (31 - k);
        k += 1;
    }
    let mut d = 1;
    while d < SOBOL_DIMENSIONS {
        let (s, a, m) = JOE_KUO[d - 1];
        let s = s as usize;
        let mut k = 0;
        while k < 32 {
            if k < s {
                out[d][k] = m[k] << (31 - k);
            } else {
                let mut x = out[d][k - s] ^ (out[d][k - s] >> s);
                let mut j = 1;
                while j < s {
                    if (a >> (s - 1 - j)) & 1 == 1 {
                        x ^= out[d][k - j];
                    }
                    j += 1;
                }
                out[d][k] = x;
            }
            k += 1;
        }
        d += 1;
    }
    out
}

/// For dimensions 0 and 1: `SOBOL_BYTE_TABLES[d][j][b]` is the XOR of the columns selected by
/// byte value `b` in byte `j` of the index, so a coordinate is four lookups.
pub(crate) static SOBOL_BYTE_TABLES: [[[u32; 256]; 4]; 2] = [byte_tables(0), byte_tables(1)];

/// Dimension 1's byte tables with every entry bit-reversed: XOR commutes with bit reversal, so
/// four lookups here give `sobol_bits(index, 1).reverse_bits()`, the form the nested uniform
/// scramble starts from.
pub(crate) static SOBOL_DIM1_REVERSED_BYTE_TABLES: [[u32; 256]; 4] = reversed(byte_tables(1));

const fn reversed(mut t: [[u32; 256]; 4]) -> [[u32; 256]; 4] {
    let mut j = 0;
    while j < 4 {
        let mut b = 0;
        while b < 256 {
            t[j][b] = t[j][b].reverse_bits();
            b += 1;
        }
        j += 1;
    }
    t
}

const fn byte_tables(d: usize) -> [[u32; 256]; 4] {
    let mut out = [[0u32; 256]; 4];
    let mut j = 0;
    while j < 4 {
        let mut b = 0;
        while b < 256 {
            let mut x = 0u32;
            let mut k = 0;
            while k < 8 {
                if (b >> k) & 1 == 1 {
                    x ^= SOBOL_MATRICES_CONST[d][8 * j + k];
                }
                k += 1;
            }
            out[j][b] = x;
            b += 1;
        }
        j += 1;
    }
    out
}

const SOBOL_MATRICES_CONST: [[u32; 32]; SOBOL_DIMENSIONS] = expand();
