//! Pixel reconstruction filters and filter importance sampling (Ernst et al. 2006; pbrt-v4
//! §8.8): instead of splatting each sample into its neighbours with weight `f`, each pixel draws
//! its own film offsets with density `|f(p)| / ∫|f|` and weights them by
//! `sign(f(p)) · ∫|f| / ∫f`. The pixel value is then a plain mean of independent samples, an
//! unbiased estimate of `∫ f(p) L(p) dp / ∫ f` whose per-pixel variance stays meaningful.
//! Filters with no negative lobes (box, tent, Gaussian, Blackman–Harris) have weight exactly 1;
//! Mitchell–Netravali's weights are `±∫|f|/∫f` (a constant magnitude, ≈ 1.03 at B = C = 1/3).
//!
//! All filters are separable, `f(x, y) = f₁(x)·f₁(y)` on `[−r, r]²`, so each axis is sampled
//! by inverting its own 1D distribution: analytically for the box and tent, and for the others
//! from a 1024-segment piecewise-linear table of `|f₁|` (inverted exactly, quadratic per
//! segment). The table's relative density error is below 10⁻⁶ — far under what any test or
//! image can see — and documented in `docs/camera.md`.

use glam::Vec2;

/// Segments of the tabulated 1D distributions.
const TABLE_SEGMENTS: usize = 1024;

/// Which filter, with its shape parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FilterKind {
    /// Constant over the square.
    Box,
    /// `max(0, 1 − |x|/r)` per axis.
    Tent,
    /// `max(0, exp(−x²/2σ²) − exp(−r²/2σ²))` per axis (pbrt-v4's Gaussian).
    Gaussian { sigma: f32 },
    /// Mitchell–Netravali cubic with parameters `B`, `C`, stretched to `[−r, r]`.
    Mitchell { b: f32, c: f32 },
    /// The 4-term Blackman–Harris window over `[−r, r]`.
    BlackmanHarris,
}

/// A filter importance sample: the film offset from the pixel centre (pixels) and its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterSample {
    pub offset: Vec2,
    pub weight: f32,
}

/// A 1D piecewise-linear distribution of `|f₁|` on `[−r, r]`.
#[derive(Clone, Debug, PartialEq)]
struct Table {
    /// `|f₁|` at the `TABLE_SEGMENTS + 1` nodes.
    values: Vec<f32>,
    /// Cumulative integral at the nodes (`cdf[0] = 0`), in f64 for the inversion.
    cdf: Vec<f64>,
}

/// A pixel filter of a given radius (pixels).
#[derive(Clone, Debug, PartialEq)]
pub struct Filter {
    pub kind: FilterKind,
    pub radius: f32,
    /// `∫|f₁|` and `∫f₁` over `[−r, r]`.
    abs_integral: f64,
    integral: f64,
    table: Option<Table>,
}

impl Default for Filter {
    /// The default: Gaussian, radius 1.5 pixels, σ = 0.5 (pbrt-v4's default). It is positive (all
    /// weights 1, so the variance estimate is that of a plain mean), suppresses the aliasing a
    /// one-pixel box lets through, and blurs less than a tent of the same radius.
    fn default() -> Filter {
        Filter::new(FilterKind::Gaussian { sigma: 0.5 }, 1.5).expect("valid default")
    }
}

impl Filter {
    /// The one-pixel box (radius ½): samples uniform over the pixel, weight 1.
    pub fn unit_box() -> Filter {
        Filter::new(FilterKind::Box, 0.5).expect("valid box")
    }

    /// A filter of `kind` and `radius`; `None` if the radius is not positive and finite or a
    /// parameter is out of range (σ > 0, or a Mitchell filter whose integral is not positive).
    pub fn new(kind: FilterKind, radius: f32) -> Option<Filter> {
        if !(radius > 0.0 && radius.is_finite()) {
            return None;
        }
        if let FilterKind::Gaussian { sigma } = kind {
            if !(sigma > 0.0 && sigma.is_finite()) {
                return None;
            }
        }
        let mut f = Filter { kind, radius, abs_integral: 0.0, integral: 0.0, table: None };
        match kind {
            FilterKind::Box => {
                f.abs_integral = 2.0 * radius as f64;
                f.integral = f.abs_integral;
            }
            FilterKind::Tent => {
                f.abs_integral = radius as f64;
                f.integral = f.abs_integral;
            }
            _ => {
                let n = TABLE_SEGMENTS;
                let h = 2.0 * radius as f64 / n as f64;
                let signed: Vec<f64> =
                    (0..=n).map(|i| f.eval_1d((-radius as f64 + h * i as f64) as f32) as f64).collect();
                let values: Vec<f32> = signed.iter().map(|v| v.abs() as f32).collect();
                let mut cdf = vec![0.0f64; n + 1];
                let mut integral = 0.0;
                for i in 0..n {
                    cdf[i + 1] = cdf[i] + 0.5 * h * (values[i] as f64 + values[i + 1] as f64);
                    integral += 0.5 * h * (signed[i] + signed[i + 1]);
                }
                f.abs_integral = cdf[n];
                f.integral = integral;
                f.table = Some(Table { values, cdf });
            }
        }
        if !(f.integral > 0.0 && f.abs_integral > 0.0) {
            return None;
        }
        Some(f)
    }

    /// The filter's 1D profile `f₁(x)` (zero outside `[−r, r]`; not normalised).
    #[inline]
    pub fn eval_1d(&self, x: f32) -> f32 {
        let r = self.radius;
        if x.abs() > r {
            return 0.0;
        }
        match self.kind {
            FilterKind::Box => 1.0,
            FilterKind::Tent => (1.0 - x.abs() / r).max(0.0),
            FilterKind::Gaussian { sigma } => {
                let g = |v: f32| (-v * v / (2.0 * sigma * sigma)).exp();
                (g(x) - g(r)).max(0.0)
            }
            FilterKind::Mitchell { b, c } => mitchell_1d(2.0 * x / r, b, c),
            FilterKind::BlackmanHarris => {
                let t = std::f32::consts::TAU * x / (2.0 * r);
                0.35875 + 0.48829 * t.cos() + 0.14128 * (2.0 * t).cos() + 0.01168 * (3.0 * t).cos()
            }
        }
    }

    /// The filter `f(p) = f₁(x)·f₁(y)` (not normalised).
    #[inline]
    pub fn eval(&self, p: Vec2) -> f32 {
        self.eval_1d(p.x) * self.eval_1d(p.y)
    }

    /// `∫∫ f`, and `∫∫ |f|`, over the filter's square.
    pub fn integrals(&self) -> (f64, f64) {
        (self.integral * self.integral, self.abs_integral * self.abs_integral)
    }

    /// The constant magnitude of the sample weights, `∫|f| / ∫f` (1 for positive filters).
    pub fn weight_magnitude(&self) -> f32 {
        let (i, a) = self.integrals();
        (a / i) as f32
    }

    /// Density of [`Self::sample`]'s offsets (per pixel², on `[−r, r]²`).
    pub fn pdf(&self, p: Vec2) -> f32 {
        self.pdf_1d(p.x) * self.pdf_1d(p.y)
    }

    fn pdf_1d(&self, x: f32) -> f32 {
        let r = self.radius;
        if x.abs() > r {
            return 0.0;
        }
        match &self.table {
            None => (self.eval_1d(x) as f64 / self.abs_integral) as f32,
            Some(t) => {
                let n = TABLE_SEGMENTS;
                let s = ((x + r) as f64 / (2.0 * r as f64) * n as f64).clamp(0.0, n as f64);
                let i = (s as usize).min(n - 1);
                let f = (s - i as f64) as f32;
                let v = t.values[i] * (1.0 - f) + t.values[i + 1] * f;
                (v as f64 / self.abs_integral) as f32
            }
        }
    }

    /// Offset (pixels, from the pixel centre) distributed like `|f|` and its weight
    /// `sign(f) · ∫|f|/∫f`, from uniform `u ∈ [0, 1)²`.
    #[inline]
    pub fn sample(&self, u: Vec2) -> FilterSample {
        let offset = Vec2::new(self.sample_1d(u.x), self.sample_1d(u.y));
        let mut weight = self.weight_magnitude();
        if self.eval(offset) < 0.0 {
            weight = -weight;
        }
        FilterSample { offset, weight }
    }

    fn sample_1d(&self, u: f32) -> f32 {
        let r = self.radius;
        match (&self.kind, &self.table) {
            (FilterKind::Box, _) => (2.0 * u - 1.0) * r,
            (FilterKind::Tent, _) => {
                if u < 0.5 {
                    r * ((2.0 * u).sqrt() - 1.0)
                } else {
                    r * (1.0 - (2.0 - 2.0 * u).sqrt())
                }
            }
            (_, Some(t)) => {
                let n = TABLE_SEGMENTS;
                let target = u as f64 * t.cdf[n];
                // Segment i with cdf[i] <= target < cdf[i+1].
                let i = t.cdf.partition_point(|&c| c <= target).saturating_sub(1).min(n - 1);
                let h = 2.0 * r as f64 / n as f64;
                let (a, b) = (t.values[i] as f64, t.values[i + 1] as f64);
                let rest = (target - t.cdf[i]).max(0.0);
                // Solve a·s + (b − a)·s²/(2h) = rest for s in [0, h] (stable form).
                let disc = (a * a + 2.0 * (b - a) * rest / h).max(0.0);
                let denom = a + disc.sqrt();
                let s = if denom > 0.0 { (2.0 * rest / denom).min(h) } else { 0.5 * h };
                (-(r as f64) + h * i as f64 + s) as f32
            }
            (_, None) => unreachable!("tabulated filters always have a table"),
        }
    }
}

/// The Mitchell–Netravali cubic on `[−2, 2]` (Mitchell & Netravali 1988).
#[inline]
fn mitchell_1d(x: f32, b: f32, c: f32) -> f32 {
    let x = x.abs();
    let v = if x <= 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x * x * x + (-18.0 + 12.0 * b + 6.0 * c) * x * x + (6.0 - 2.0 * b)
    } else if x <= 2.0 {
        (-b - 6.0 * c) * x * x * x
            + (6.0 * b + 30.0 * c) * x * x
            + (-12.0 * b - 48.0 * c) * x
            + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    v / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrals_and_weights() {
        let m = Filter::new(FilterKind::Mitchell { b: 1.0 / 3.0, c: 1.0 / 3.0 }, 2.0).unwrap();
        // Mitchell's 1D integral over [−2, 2] is 1 (in its own units): here r/2 · 1 = 1.
        assert!((m.integral - 1.0).abs() < 1e-5, "{}", m.integral);
        assert!(m.weight_magnitude() > 1.0);
        let g = Filter::default();
        assert_eq!(g.sample(Vec2::splat(0.3)).weight, 1.0);
        let b = Filter::unit_box();
        assert_eq!(b.sample(Vec2::new(0.0, 0.999)).offset, Vec2::new(-0.5, 0.499));
        assert!(Filter::new(FilterKind::Box, 0.0).is_none());
        assert!(Filter::new(FilterKind::Gaussian { sigma: 0.0 }, 1.0).is_none());
    }

    #[test]
    fn tabulated_inversion_is_monotone_and_inside() {
        let f = Filter::new(FilterKind::BlackmanHarris, 2.0).unwrap();
        let mut last = -3.0;
        for i in 0..=1000 {
            let x = f.sample_1d(i as f32 / 1000.0 * 0.999_999);
            assert!(x >= last && x.abs() <= 2.0, "{x}");
            last = x;
        }
        // Median at 0 by symmetry.
        assert!(f.sample_1d(0.5).abs() < 1e-4);
    }
}
