//! Statistical tools for validating Monte Carlo code: χ² goodness of fit ([`chi2`]), the
//! special functions behind the p-values ([`special`]), a Šidák multiple-test correction, a
//! z-test of an estimate against a reference, and least-squares fits of convergence rates on
//! log–log axes. Public so the CLI and integration tests use the same code.
//!
//! References: Šidák 1967, "Rectangular confidence regions for the means of multivariate
//! normal distributions"; Mitsuba 3 `chi2.py` for the χ² methodology.

pub mod chi2;
pub mod special;

pub use chi2::{ChiSquareOutcome, ChiSquareTest, Domain};
pub use special::{
    chi_square_sf, erfc, ln_gamma, normal_cdf, normal_quantile, regularized_gamma_p, regularized_gamma_q,
};

/// Per-test significance so that `tests` independent tests have family-wise level `alpha`:
/// `1 − (1 − α)^(1/m)` (Šidák).
pub fn sidak_alpha(alpha: f64, tests: usize) -> f64 {
    1.0 - (1.0 - alpha).powf(1.0 / tests.max(1) as f64)
}

/// The z-score `(estimate − reference) / std_error`.
pub fn z_score(estimate: f64, reference: f64, std_error: f64) -> f64 {
    (estimate - reference) / std_error
}

/// Two-sided p-value of a z-test of `estimate` against `reference` with the given standard
/// error (normal approximation). A zero standard error gives 1 if equal, else 0.
pub fn z_test(estimate: f64, reference: f64, std_error: f64) -> f64 {
    if std_error <= 0.0 {
        return if estimate == reference { 1.0 } else { 0.0 };
    }
    erfc(z_score(estimate, reference, std_error).abs() / std::f64::consts::SQRT_2)
}

/// A least-squares line `log10 y = intercept + slope · log10 x`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogLogFit {
    pub slope: f64,
    pub intercept: f64,
    /// Coefficient of determination of the fit on log axes.
    pub r_squared: f64,
}

impl LogLogFit {
    /// The fitted `y` at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        10f64.powf(self.intercept + self.slope * x.log10())
    }
}

/// Fit `log y` against `log x` by least squares, skipping pairs with a non-positive or
/// non-finite value. `None` with fewer than two usable points or constant `x`.
pub fn fit_loglog(xs: &[f64], ys: &[f64]) -> Option<LogLogFit> {
    let pts: Vec<(f64, f64)> = xs
        .iter()
        .zip(ys)
        .filter(|(x, y)| x.is_finite() && y.is_finite() && **x > 0.0 && **y > 0.0)
        .map(|(x, y)| (x.log10(), y.log10()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let r_squared = if syy == 0.0 { 1.0 } else { (sxy * sxy) / (sxx * syy) };
    Some(LogLogFit { slope, intercept: my - slope * mx, r_squared })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sidak_is_slightly_above_bonferroni() {
        let a = sidak_alpha(0.01, 20);
        assert!(a > 0.01 / 20.0 && a < 0.01 / 19.0);
        assert!((1.0 - (1.0 - a).powi(20) - 0.01).abs() < 1e-12);
    }

    #[test]
    fn z_test_values() {
        assert!((z_test(1.96, 0.0, 1.0) - 0.05).abs() < 1e-3);
        assert_eq!(z_test(1.0, 1.0, 0.0), 1.0);
        assert!(z_test(5.0, 0.0, 1.0) < 1e-5);
    }

    #[test]
    fn fits_power_laws() {
        let xs: Vec<f64> = (4..16).map(|k| (1u64 << k) as f64).collect();
        let ys: Vec<f64> = xs.iter().map(|x| 3.0 * x.powf(-0.75)).collect();
        let fit = fit_loglog(&xs, &ys).unwrap();
        assert!((fit.slope + 0.75).abs() < 1e-12 && (fit.r_squared - 1.0).abs() < 1e-12);
        assert!((fit.eval(100.0) - 3.0 * 100f64.powf(-0.75)).abs() < 1e-12);
        assert!(fit_loglog(&[1.0], &[1.0]).is_none());
        assert!(fit_loglog(&[1.0, 2.0], &[0.0, -1.0]).is_none());
    }
}
