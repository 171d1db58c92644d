//! Piecewise-constant 1D and 2D distributions sampled by CDF inversion (pbrt-v4 §A.4,
//! `PiecewiseConstant1D` / `PiecewiseConstant2D`; Pharr, Jakob & Humphreys, "Physically Based
//! Rendering", 4th ed.). Used for environment maps, light selection and textures.
//!
//! The domain is `[0, 1)` (1D) or `[0, 1)²` (2D); densities are with respect to that measure.
//! Negative entries are rejected; an all-zero function falls back to the uniform distribution
//! so that sampling never fails. Construction allocates; sampling does not.
//!
//! Finding the bin of `u` starts from a guide table (Chen & Asau 1974, the "cutpoint method";
//! Devroye 1986 §III.2.4): for each of `⌈n/4⌉` equal cells of `[0, 1)`, the bin its left end
//! falls in. The walk from there visits a bin or two for any reasonably smooth distribution,
//! where a binary search over the whole CDF waits on a chain of dependent loads (issue 10's
//! profile of an environment-lit scene: 4 % of the render); it finds the same bin, and hands
//! over to the binary search after a few steps.

use glam::Vec2;
use thiserror::Error;

/// Why a distribution could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DistributionError {
    #[error("a distribution needs at least one value")]
    Empty,
    #[error("value {value} at index {index} is negative or not finite")]
    InvalidValue { index: usize, value: f32 },
    #[error("2D distribution of {nu}×{nv} needs {expected} values, got {got}")]
    Shape { nu: usize, nv: usize, expected: usize, got: usize },
}

/// A piecewise-constant density on `[0, 1)` with `n` equal bins.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    func: Vec<f32>,
    cdf: Vec<f32>,
    integral: f32,
    /// `guide[k]`: the bin of `k / guide.len()` (see the module doc).
    guide: Vec<u32>,
}

/// Bins per guide-table cell.
const GUIDE_CELL_BINS: usize = 4;

/// Steps of the walk from the guide before the binary search takes over.
const GUIDE_MAX_STEPS: usize = 8;

/// The bin of `u`: the last `j < n` with `cdf[j] ≤ u` (0 when there is none).
#[inline]
fn search(cdf: &[f32], u: f32) -> usize {
    let n = cdf.len() - 1;
    cdf.partition_point(|&c| c <= u).saturating_sub(1).min(n - 1)
}

impl Distribution1D {
    /// Build from the (non-negative) bin values.
    pub fn new(func: &[f32]) -> Result<Self, DistributionError> {
        if func.is_empty() {
            return Err(DistributionError::Empty);
        }
        if let Some((index, &value)) = func.iter().enumerate().find(|(_, v)| !v.is_finite() || **v < 0.0) {
            return Err(DistributionError::InvalidValue { index, value });
        }
        let n = func.len();
        let mut cdf = Vec::with_capacity(n + 1);
        cdf.push(0.0f32);
        let mut sum = 0.0f64;
        for &f in func {
            sum += f as f64 / n as f64;
            cdf.push(sum as f32);
        }
        let (func, integral) = if sum > 0.0 {
            for c in cdf.iter_mut() {
                *c = (*c as f64 / sum) as f32;
            }
            (func.to_vec(), sum as f32)
        } else {
            for (i, c) in cdf.iter_mut().enumerate() {
                *c = i as f32 / n as f32;
            }
            (vec![1.0; n], 0.0)
        };
        cdf[n] = 1.0;
        let m = n.div_ceil(GUIDE_CELL_BINS);
        let guide = (0..m).map(|k| search(&cdf, k as f32 / m as f32) as u32).collect();
        Ok(Distribution1D { func, cdf, integral, guide })
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        self.func.len()
    }

    /// Always false: a distribution has at least one bin.
    pub fn is_empty(&self) -> bool {
        self.func.is_empty()
    }

    /// `∫₀¹ f(x) dx` of the original function (0 for an all-zero function).
    pub fn integral(&self) -> f32 {
        self.integral
    }

    #[inline]
    fn normaliser(&self) -> f32 {
        // The uniform fallback has func = 1 everywhere and integral 1.
        if self.integral > 0.0 {
            self.integral
        } else {
            1.0
        }
    }

    /// The bin of `u`, [`search`]'s answer, found from the guide table.
    #[inline]
    fn find_bin(&self, u: f32) -> usize {
        let (cdf, n, m) = (&self.cdf, self.func.len(), self.guide.len());
        if !(u > 0.0 && u < 1.0) {
            return search(cdf, u); // the ends, and NaN
        }
        let mut o = self.guide[((u * m as f32) as usize).min(m - 1)] as usize;
        // cdf is non-decreasing and cdf[0] = 0 < u, so the walk only ever goes one way and
        // stops at the last j with cdf[j] ≤ u.
        for _ in 0..GUIDE_MAX_STEPS {
            if cdf[o] > u {
                o -= 1;
            } else if o + 1 < n && cdf[o + 1] <= u {
                o += 1;
            } else {
                return o;
            }
        }
        search(cdf, u)
    }

    /// Sample `x ∈ [0, 1)`; returns `(x, pdf(x), bin)`.
    #[inline]
    pub fn sample_continuous(&self, u: f32) -> (f32, f32, usize) {
        let o = self.find_bin(u);
        let width = self.cdf[o + 1] - self.cdf[o];
        let du = if width > 0.0 { ((u - self.cdf[o]) / width).clamp(0.0, 1.0) } else { 0.5 };
        let x = super::hash::stratum_sample(o as u32, du, self.func.len() as u32);
        (x, self.func[o] / self.normaliser(), o)
    }

    /// Density of [`Self::sample_continuous`] at `x` (with respect to `dx` on `[0, 1)`).
    #[inline]
    pub fn pdf(&self, x: f32) -> f32 {
        if !(0.0..1.0).contains(&x) {
            return 0.0;
        }
        let o = ((x as f64 * self.func.len() as f64) as usize).min(self.func.len() - 1);
        self.func[o] / self.normaliser()
    }

    /// Inverse of [`Self::sample_continuous`]: the `u` that maps to `x`.
    #[inline]
    pub fn invert(&self, x: f32) -> f32 {
        let n = self.func.len() as f64;
        let t = x.clamp(0.0, 1.0) as f64 * n;
        let o = (t as usize).min(self.func.len() - 1);
        let du = (t - o as f64) as f32;
        self.cdf[o] + du * (self.cdf[o + 1] - self.cdf[o])
    }

    /// Sample a bin index; returns `(index, pmf, u remapped to [0, 1) within the bin)`.
    #[inline]
    pub fn sample_discrete(&self, u: f32) -> (usize, f32, f32) {
        let o = self.find_bin(u);
        let width = self.cdf[o + 1] - self.cdf[o];
        let remapped =
            if width > 0.0 { ((u - self.cdf[o]) / width).min(super::hash::ONE_MINUS_EPSILON) } else { 0.0 };
        (o, width, remapped.max(0.0))
    }

    /// Probability of choosing bin `index` with [`Self::sample_discrete`].
    #[inline]
    pub fn pmf(&self, index: usize) -> f32 {
        self.cdf[index + 1] - self.cdf[index]
    }
}

/// A piecewise-constant density on `[0, 1)²`: a marginal over rows `v` and one conditional
/// per row over columns `u`.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    conditional: Vec<Distribution1D>,
    marginal: Distribution1D,
}

impl Distribution2D {
    /// Build from `nu × nv` values in row-major order (`func[v * nu + u]`).
    pub fn new(func: &[f32], nu: usize, nv: usize) -> Result<Self, DistributionError> {
        if nu == 0 || nv == 0 {
            return Err(DistributionError::Empty);
        }
        if func.len() != nu * nv {
            return Err(DistributionError::Shape { nu, nv, expected: nu * nv, got: func.len() });
        }
        let conditional = func.chunks_exact(nu).map(Distribution1D::new).collect::<Result<Vec<_>, _>>()?;
        let rows: Vec<f32> = conditional.iter().map(|d| d.integral()).collect();
        let marginal = Distribution1D::new(&rows)?;
        Ok(Distribution2D { conditional, marginal })
    }

    /// `∫∫ f` of the original function.
    pub fn integral(&self) -> f32 {
        self.marginal.integral()
    }

    /// Sample a point; returns `(point, pdf)`.
    #[inline]
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let (y, pdf_y, row) = self.marginal.sample_continuous(u.y);
        let (x, pdf_x, _) = self.conditional[row].sample_continuous(u.x);
        (Vec2::new(x, y), pdf_x * pdf_y)
    }

    /// Density of [`Self::sample`] at `p`.
    #[inline]
    pub fn pdf(&self, p: Vec2) -> f32 {
        if !(0.0..1.0).contains(&p.y) {
            return 0.0;
        }
        let nv = self.conditional.len();
        let row = ((p.y as f64 * nv as f64) as usize).min(nv - 1);
        self.marginal.pdf(p.y) * self.conditional[row].pdf(p.x)
    }

    /// Inverse of [`Self::sample`].
    #[inline]
    pub fn invert(&self, p: Vec2) -> Vec2 {
        let nv = self.conditional.len();
        let row = ((p.y.clamp(0.0, 1.0) as f64 * nv as f64) as usize).min(nv - 1);
        Vec2::new(self.conditional[row].invert(p.x), self.marginal.invert(p.y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_input() {
        assert_eq!(Distribution1D::new(&[]).unwrap_err(), DistributionError::Empty);
        assert!(matches!(
            Distribution1D::new(&[1.0, -1.0]),
            Err(DistributionError::InvalidValue { index: 1, .. })
        ));
        assert!(matches!(Distribution2D::new(&[1.0; 5], 2, 3), Err(DistributionError::Shape { .. })));
    }

    #[test]
    fn pdf_integrates_to_one_and_matches_samples() {
        let d = Distribution1D::new(&[1.0, 0.0, 3.0, 0.5, 2.0]).unwrap();
        let sum: f32 = (0..1000).map(|i| d.pdf((i as f32 + 0.5) / 1000.0) / 1000.0).sum();
        assert!((sum - 1.0).abs() < 1e-4);
        for i in 0..200 {
            let u = (i as f32 + 0.5) / 200.0;
            let (x, pdf, bin) = d.sample_continuous(u);
            assert_ne!(bin, 1, "zero bin sampled");
            assert!((pdf - d.pdf(x)).abs() < 1e-5);
            assert!((d.invert(x) - u).abs() < 1e-5);
            let (k, pmf, _) = d.sample_discrete(u);
            assert!((pmf - d.pmf(k)).abs() < 1e-7);
        }
    }

    /// The guided walk finds the bin the binary search over the whole CDF finds, for `u` at
    /// and next to every CDF value, at the ends, and at random; on smooth, spiky, zero-laden
    /// and tiny distributions (many tiny bins in one guide cell force the hand-over).
    #[test]
    fn guided_bin_search_matches_the_binary_search() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut cases: Vec<Vec<f32>> = vec![
            vec![1.0],
            vec![0.0, 0.0, 5.0],
            vec![1.0, 0.0, 3.0, 0.5, 2.0],
            vec![0.0; 9],
            (0..256).map(|_| 1.0).collect(),
            (0..1000).map(|i| if i == 700 { 1e6 } else { 1e-3 }).collect(),
            (0..777).map(|i| if i % 3 == 0 { 0.0 } else { (i as f32 * 0.37).sin().abs() }).collect(),
        ];
        cases.push(
            (0..4096).map(|_| (next() % 1000) as f32 * if next() % 5 == 0 { 0.0 } else { 1.0 }).collect(),
        );
        for func in cases {
            let d = Distribution1D::new(&func).unwrap();
            let mut us =
                vec![0.0, -0.0, 1.0, -1.0, 2.0, f32::NAN, f32::MIN_POSITIVE, 1.0 - f32::EPSILON / 2.0];
            for &c in &d.cdf {
                us.extend([c, c.next_up(), c.next_down()]);
            }
            us.extend((0..20_000).map(|_| (next() >> 40) as f32 / (1u64 << 24) as f32));
            for u in us {
                assert_eq!(d.find_bin(u), search(&d.cdf, u), "n {}, u {u:e}", func.len());
            }
        }
    }

    #[test]
    fn all_zero_falls_back_to_uniform() {
        let d = Distribution1D::new(&[0.0; 4]).unwrap();
        assert_eq!(d.integral(), 0.0);
        let (x, pdf, _) = d.sample_continuous(0.3);
        assert!((x - 0.3).abs() < 1e-6 && (pdf - 1.0).abs() < 1e-6);
    }

    #[test]
    fn two_d_round_trips() {
        let f: Vec<f32> = (0..15).map(|i| (i % 4) as f32 + 0.1).collect();
        let d = Distribution2D::new(&f, 5, 3).unwrap();
        for i in 0..100 {
            let u = Vec2::new(((i % 10) as f32 + 0.5) / 10.0, ((i / 10) as f32 + 0.5) / 10.0);
            let (p, pdf) = d.sample(u);
            assert!((pdf - d.pdf(p)).abs() < 1e-4 * pdf.max(1.0));
            assert!((d.invert(p) - u).abs().max_element() < 1e-4);
        }
    }
}
