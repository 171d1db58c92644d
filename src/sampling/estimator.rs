//! Streaming Monte Carlo estimation and multiple-importance-sampling weights.
//!
//! [`Estimator`] keeps the running mean and the sum of squared deviations with Welford's
//! algorithm (Welford 1962; Knuth TAOCP vol. 2 §4.2.2) in `f64`, and merges partial
//! estimators with Chan, Golub & LeVeque's pairwise update (1979), as pbrt-v4's
//! `VarianceEstimator` does (`util/sampling.h`). It works for scalars and RGB triples through
//! [`EstimatorValue`].
//!
//! The MIS weights are Veach's balance and power heuristics (Veach 1997, §9.2; pbrt-v4 §2.2.3).

use glam::DVec3;

use crate::stats::normal_quantile;

/// A value an [`Estimator`] can average: `f64`, `[f64; 3]` or `glam::DVec3` (RGB).
pub trait EstimatorValue: Copy {
    /// The additive identity.
    fn zero() -> Self;
    /// Component-wise `self + other`.
    fn add(self, other: Self) -> Self;
    /// Component-wise `self − other`.
    fn sub(self, other: Self) -> Self;
    /// Component-wise `self · other`.
    fn mul(self, other: Self) -> Self;
    /// `self · s`.
    fn scale(self, s: f64) -> Self;
    /// `self / s`.
    fn div(self, s: f64) -> Self;
    /// Component-wise square root (of non-negative components).
    fn sqrt(self) -> Self;
}

impl EstimatorValue for f64 {
    fn zero() -> Self {
        0.0
    }
    fn add(self, o: Self) -> Self {
        self + o
    }
    fn sub(self, o: Self) -> Self {
        self - o
    }
    fn mul(self, o: Self) -> Self {
        self * o
    }
    fn scale(self, s: f64) -> Self {
        self * s
    }
    fn div(self, s: f64) -> Self {
        self / s
    }
    fn sqrt(self) -> Self {
        self.max(0.0).sqrt()
    }
}

impl EstimatorValue for [f64; 3] {
    fn zero() -> Self {
        [0.0; 3]
    }
    fn add(self, o: Self) -> Self {
        [self[0] + o[0], self[1] + o[1], self[2] + o[2]]
    }
    fn sub(self, o: Self) -> Self {
        [self[0] - o[0], self[1] - o[1], self[2] - o[2]]
    }
    fn mul(self, o: Self) -> Self {
        [self[0] * o[0], self[1] * o[1], self[2] * o[2]]
    }
    fn scale(self, s: f64) -> Self {
        [self[0] * s, self[1] * s, self[2] * s]
    }
    fn div(self, s: f64) -> Self {
        [self[0] / s, self[1] / s, self[2] / s]
    }
    fn sqrt(self) -> Self {
        self.map(|x| x.max(0.0).sqrt())
    }
}

impl EstimatorValue for DVec3 {
    fn zero() -> Self {
        DVec3::ZERO
    }
    fn add(self, o: Self) -> Self {
        self + o
    }
    fn sub(self, o: Self) -> Self {
        self - o
    }
    fn mul(self, o: Self) -> Self {
        self * o
    }
    fn scale(self, s: f64) -> Self {
        self * s
    }
    fn div(self, s: f64) -> Self {
        self / s
    }
    fn sqrt(self) -> Self {
        self.max(DVec3::ZERO).to_array().map(f64::sqrt).into()
    }
}

/// Streaming mean and variance of independent samples (Welford), mergeable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimator<T: EstimatorValue = f64> {
    n: u64,
    mean: T,
    m2: T,
}

impl<T: EstimatorValue> Default for Estimator<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: EstimatorValue> Estimator<T> {
    /// An empty estimator.
    pub fn new() -> Self {
        Estimator { n: 0, mean: T::zero(), m2: T::zero() }
    }

    /// An estimator of `n` samples with this mean and sum of squared deviations (e.g. read
    /// back from an image's variance channels).
    pub fn from_parts(n: u64, mean: T, m2: T) -> Self {
        Estimator { n, mean, m2 }
    }

    /// Add one sample.
    #[inline]
    pub fn add(&mut self, x: T) {
        self.n += 1;
        let delta = x.sub(self.mean);
        self.mean = self.mean.add(delta.div(self.n as f64));
        let delta2 = x.sub(self.mean);
        self.m2 = self.m2.add(delta.mul(delta2));
    }

    /// Combine with an estimator of other, independent samples (Chan et al. 1979).
    pub fn merge(&mut self, other: &Self) {
        if other.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *other;
            return;
        }
        let (na, nb) = (self.n as f64, other.n as f64);
        let n = na + nb;
        let delta = other.mean.sub(self.mean);
        self.mean = self.mean.add(delta.scale(nb).div(n));
        self.m2 = self.m2.add(other.m2.add(delta.mul(delta).scale(na).scale(nb).div(n)));
        self.n += other.n;
    }

    /// Number of samples.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The sum of squared deviations from the mean (Welford's M2).
    pub fn m2(&self) -> T {
        self.m2
    }

    /// The sample mean (zero when empty).
    pub fn mean(&self) -> T {
        self.mean
    }

    /// The unbiased sample variance `Σ(x − x̄)² / (n − 1)` (zero for fewer than two samples).
    pub fn variance(&self) -> T {
        if self.n < 2 {
            T::zero()
        } else {
            self.m2.scale(1.0 / (self.n - 1) as f64)
        }
    }

    /// The standard error of the mean, `√(variance / n)`.
    pub fn std_error(&self) -> T {
        if self.n < 2 {
            T::zero()
        } else {
            self.variance().scale(1.0 / self.n as f64).sqrt()
        }
    }

    /// The normal-approximation confidence interval `mean ± z·SE` at `level` (e.g. 0.95).
    /// Suitable for the large sample counts of Monte Carlo integration.
    pub fn confidence_interval(&self, level: f64) -> (T, T) {
        let z = normal_quantile(0.5 + 0.5 * level.clamp(0.0, 1.0 - 1e-16));
        let half = self.std_error().scale(z);
        (self.mean.sub(half), self.mean.add(half))
    }
}

/// Veach's balance heuristic for `nf` samples of pdf `f_pdf` against `ng` of pdf `g_pdf`.
#[inline]
pub fn balance_heuristic(nf: u32, f_pdf: f32, ng: u32, g_pdf: f32) -> f32 {
    let (f, g) = (nf as f32 * f_pdf, ng as f32 * g_pdf);
    if f.is_infinite() {
        return 1.0;
    }
    if f + g == 0.0 {
        0.0
    } else {
        f / (f + g)
    }
}

/// Veach's power heuristic with β = 2.
#[inline]
pub fn power_heuristic(nf: u32, f_pdf: f32, ng: u32, g_pdf: f32) -> f32 {
    let (f, g) = (nf as f32 * f_pdf, ng as f32 * g_pdf);
    if f.is_infinite() {
        return 1.0;
    }
    let (f2, g2) = (f * f, g * g);
    if f2 + g2 == 0.0 {
        0.0
    } else {
        f2 / (f2 + g2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_two_pass_formulas() {
        let xs = [1.5, 2.0, -0.5, 10.0, 3.25, 4.0, 4.0];
        let mut e = Estimator::<f64>::new();
        xs.iter().for_each(|&x| e.add(x));
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (xs.len() - 1) as f64;
        assert!((e.mean() - mean).abs() < 1e-12 && (e.variance() - var).abs() < 1e-12);
        assert!((e.std_error() - (var / 7.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn merge_equals_sequential() {
        let xs: Vec<f64> = (0..100).map(|i| ((i * 37) % 17) as f64 * 0.3 + 1e6).collect();
        let mut all = Estimator::<f64>::new();
        xs.iter().for_each(|&x| all.add(x));
        let (mut a, mut b) = (Estimator::<f64>::new(), Estimator::<f64>::new());
        xs[..30].iter().for_each(|&x| a.add(x));
        xs[30..].iter().for_each(|&x| b.add(x));
        a.merge(&b);
        assert_eq!(a.count(), 100);
        assert!((a.mean() - all.mean()).abs() < 1e-8);
        assert!((a.variance() - all.variance()).abs() < 1e-8 * all.variance());
        let mut empty = Estimator::<f64>::new();
        empty.merge(&a);
        assert_eq!(empty, a);
    }

    #[test]
    fn rgb_is_componentwise() {
        let mut e = Estimator::<DVec3>::new();
        let mut r = Estimator::<[f64; 3]>::new();
        for i in 0..10 {
            let v = DVec3::new(i as f64, 2.0 * i as f64, 5.0);
            e.add(v);
            r.add(v.to_array());
        }
        assert!((e.mean() - DVec3::new(4.5, 9.0, 5.0)).abs().max_element() < 1e-12);
        assert_eq!(e.variance().z, 0.0);
        assert!((e.variance().y - 4.0 * e.variance().x).abs() < 1e-9);
        assert_eq!(r.mean(), e.mean().to_array());
    }

    #[test]
    fn confidence_interval_uses_normal_quantile() {
        let mut e = Estimator::<f64>::new();
        (0..1000).for_each(|i| e.add((i % 2) as f64));
        let (lo, hi) = e.confidence_interval(0.95);
        assert!(((hi - lo) / 2.0 / e.std_error() - 1.959_964).abs() < 1e-4);
    }

    #[test]
    fn heuristics_sum_to_one() {
        for (a, b) in [(0.3f32, 2.0f32), (1.0, 1.0), (5.0, 0.01)] {
            assert!((balance_heuristic(1, a, 1, b) + balance_heuristic(1, b, 1, a) - 1.0).abs() < 1e-6);
            assert!((power_heuristic(1, a, 1, b) + power_heuristic(1, b, 1, a) - 1.0).abs() < 1e-6);
        }
        assert_eq!(power_heuristic(1, 0.0, 1, 0.0), 0.0);
        assert_eq!(balance_heuristic(1, f32::INFINITY, 1, 1.0), 1.0);
    }
}
