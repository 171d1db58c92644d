//! Pearson's χ² goodness-of-fit test of a sampling routine against its pdf, in the manner of
//! Mitsuba 3's `chi2.py` (`src/python/python/chi2.py`) and pbrt-v4's `bsdfs_test.cpp`.
//!
//! Samples are binned on a `res_x × res_y` grid over a [`Domain`]; the expected count of each
//! cell is the pdf integrated over the cell times the sample count. The integral is a 16 × 16
//! midpoint rule, checked against an 8 × 8 one: where the two differ by more than
//! [`ADAPTIVE_TOLERANCE`] standard deviations of the cell's count (Richardson's estimate of the
//! 16 × 16 rule's error, `(I₁₆ − I₈)/3`), the cell is split in four and each quarter is
//! integrated the same way, down to [`MAX_REFINEMENT`] levels. A fixed 16² rule is several
//! per cent wrong on a lobe only a few sub-cells wide (GGX at `α = 0.01`: `∫pdf` 1.026 instead
//! of 0.9996, single cells 12 % off), which the test then reports as a sampling error. Cells
//! that straddle the edge of the pdf's support (a disk's rim) use a 96 × 96 rule instead. Cells with an
//! expected count below [`MIN_EXPECTED`] are all pooled into one cell (and, taking cells in
//! increasing order of expected count, more join it until the pool expects at least that many),
//! as Mitsuba's `math::chi2` does, so the χ² approximation holds. Samples in cells whose quadrature gives an
//! expected count of zero go into that pool too (a boundary cell whose sliver of support holds
//! no quadrature point can legitimately catch a stray sample), but more than
//! [`ZERO_CELL_TOLERANCE`] of all samples there, or any sample outside the domain, fails the
//! test outright. The p-value is the upper tail of the χ² distribution, `Q(dof/2, χ²/2)`
//! ([`chi_square_sf`]).
//!
//! Use an odd resolution so that bin edges do not line up with symmetric features of the pdf,
//! a fixed seed, and a significance level corrected for the number of tests ([`super::sidak_alpha`]).

use std::f64::consts::PI;
use std::fmt;

use glam::{DVec2, DVec3};

use super::special::chi_square_sf;

/// Cells expected to receive fewer samples than this are pooled.
pub const MIN_EXPECTED: f64 = 5.0;

/// Largest fraction of the samples that may land in cells with zero expected count.
pub const ZERO_CELL_TOLERANCE: f64 = 1e-4;

/// Sub-samples per axis used to integrate the pdf over one cell.
const CELL_QUADRATURE: usize = 16;
/// Sub-samples per axis for cells that straddle the edge of the pdf's support.
const EDGE_QUADRATURE: usize = 96;
/// Largest accepted error estimate of a cell's expected count, in standard deviations
/// `√max(expected, 1)` of that count: the bias it adds to χ² is at most this squared per cell.
pub const ADAPTIVE_TOLERANCE: f64 = 0.01;
/// Most times a cell is split in four to meet [`ADAPTIVE_TOLERANCE`] (a `16 · 2⁵`-point rule
/// per axis at the deepest level).
pub const MAX_REFINEMENT: u32 = 5;

/// The domain a sampling routine maps to, and the measure its pdf refers to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    /// A rectangle `[min, max]` of the plane; pdfs per unit area.
    Plane { min: DVec2, max: DVec2 },
    /// The unit sphere of directions, binned in `(cos θ, φ) ∈ [−1, 1] × [−π, π]` (an
    /// area-preserving parametrisation); pdfs per steradian.
    Sphere,
}

impl Domain {
    /// The unit square `[0, 1]²`.
    pub const UNIT_SQUARE: Domain = Domain::Plane { min: DVec2::ZERO, max: DVec2::ONE };

    fn bounds(&self) -> (DVec2, DVec2) {
        match *self {
            Domain::Plane { min, max } => (min, max),
            Domain::Sphere => (DVec2::new(-1.0, -PI), DVec2::new(1.0, PI)),
        }
    }

    /// Direction for sphere coordinates `(cos θ, φ)`.
    pub fn direction(c: DVec2) -> DVec3 {
        let z = c.x.clamp(-1.0, 1.0);
        let r = (1.0 - z * z).max(0.0).sqrt();
        DVec3::new(r * c.y.cos(), r * c.y.sin(), z)
    }
}

/// The result of one χ² test.
#[derive(Clone, Debug)]
pub struct ChiSquareOutcome {
    /// Pearson's statistic after pooling.
    pub statistic: f64,
    /// Degrees of freedom (cells after pooling − 1).
    pub dof: usize,
    /// `P(χ²_dof ≥ statistic)`.
    pub p_value: f64,
    /// `∫ pdf` over the domain, from the cell quadrature (should be ≈ 1).
    pub pdf_integral: f64,
    /// Samples that fell outside the domain or were not finite.
    pub outside: usize,
    /// Samples in cells whose expected count is zero.
    pub in_zero_cells: f64,
    /// Total number of samples.
    pub samples: usize,
    /// The significance level the test was run at.
    pub alpha: f64,
}

impl ChiSquareOutcome {
    /// Whether the samples are consistent with the pdf at level `alpha`.
    pub fn passed(&self) -> bool {
        self.outside == 0
            && self.in_zero_cells <= ZERO_CELL_TOLERANCE * self.samples as f64
            && self.p_value >= self.alpha
    }
}

impl fmt::Display for ChiSquareOutcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "χ² = {:.2}, dof = {}, p = {:.4} (α = {:.2e}), ∫pdf = {:.5}, outside = {}, in zero cells = {}",
            self.statistic,
            self.dof,
            self.p_value,
            self.alpha,
            self.pdf_integral,
            self.outside,
            self.in_zero_cells
        )
    }
}

/// Midpoint-rule integral of `pdf` over one cell with `k × k` points, and whether the cell
/// straddles the edge of the support (some points zero, some positive).
fn cell_integral(pdf: &dyn Fn(DVec2) -> f64, origin: DVec2, cell: DVec2, k: usize) -> (f64, bool) {
    let sub = cell / k as f64;
    let (mut sum, mut zeros) = (0.0, 0usize);
    for sy in 0..k {
        for sx in 0..k {
            let v = pdf(origin + sub * DVec2::new(sx as f64 + 0.5, sy as f64 + 0.5));
            if v.is_finite() && v > 0.0 {
                sum += v;
            } else {
                zeros += 1;
            }
        }
    }
    (sum * sub.x * sub.y, zeros > 0 && zeros < k * k)
}

/// Adaptive integral of a smooth `pdf` over one cell whose 16 × 16 midpoint rule gave `fine`:
/// that value where its Richardson error estimate `|I₁₆ − I₈| / 3` is within `tolerance`, else
/// the sum over the cell's four quarters, each integrated the same way to half the tolerance
/// (four errors of half the size add up, in quadrature, to the whole), at most `depth` more
/// levels.
fn adaptive_integral(
    pdf: &dyn Fn(DVec2) -> f64,
    origin: DVec2,
    cell: DVec2,
    fine: f64,
    tolerance: f64,
    depth: u32,
) -> f64 {
    if depth == 0 {
        return fine;
    }
    let coarse = cell_integral(pdf, origin, cell, CELL_QUADRATURE / 2).0;
    if (fine - coarse).abs() / 3.0 <= tolerance {
        return fine;
    }
    let half = cell / 2.0;
    [DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::ONE]
        .iter()
        .map(|&q| {
            let o = origin + half * q;
            let fine = cell_integral(pdf, o, half, CELL_QUADRATURE).0;
            adaptive_integral(pdf, o, half, fine, tolerance / 2.0, depth - 1)
        })
        .sum()
}

/// A histogram of samples over a [`Domain`], ready to be tested against a pdf.
#[derive(Clone, Debug)]
pub struct ChiSquareTest {
    domain: Domain,
    res: [usize; 2],
    histogram: Vec<f64>,
    samples: usize,
    outside: usize,
}

impl ChiSquareTest {
    /// An empty histogram with `res_x × res_y` cells (each at least 1).
    pub fn new(domain: Domain, res_x: usize, res_y: usize) -> Self {
        let res = [res_x.max(1), res_y.max(1)];
        ChiSquareTest { domain, res, histogram: vec![0.0; res[0] * res[1]], samples: 0, outside: 0 }
    }

    /// Number of samples added.
    pub fn samples(&self) -> usize {
        self.samples
    }

    fn add_coords(&mut self, c: DVec2) {
        self.samples += 1;
        let (min, max) = self.domain.bounds();
        let t = (c - min) / (max - min);
        if !t.is_finite() || t.x < 0.0 || t.y < 0.0 || t.x > 1.0 || t.y > 1.0 {
            self.outside += 1;
            return;
        }
        let ix = ((t.x * self.res[0] as f64) as usize).min(self.res[0] - 1);
        let iy = ((t.y * self.res[1] as f64) as usize).min(self.res[1] - 1);
        self.histogram[iy * self.res[0] + ix] += 1.0;
    }

    /// Add a planar sample (for [`Domain::Plane`]).
    pub fn add_point(&mut self, p: DVec2) {
        debug_assert!(matches!(self.domain, Domain::Plane { .. }));
        self.add_coords(p);
    }

    /// Add a direction (for [`Domain::Sphere`]); it need not be exactly unit length.
    pub fn add_direction(&mut self, d: DVec3) {
        debug_assert!(self.domain == Domain::Sphere);
        let d = d.normalize_or_zero();
        if d == DVec3::ZERO {
            self.samples += 1;
            self.outside += 1;
            return;
        }
        self.add_coords(DVec2::new(d.z, d.y.atan2(d.x)));
    }

    /// Record a sample the routine failed to produce (counts as outside, failing the test).
    pub fn add_failure(&mut self) {
        self.samples += 1;
        self.outside += 1;
    }

    /// Expected counts per cell and `∫ pdf`, for a pdf in the domain's coordinates.
    fn expected(&self, pdf: &dyn Fn(DVec2) -> f64) -> (Vec<f64>, f64) {
        let (min, max) = self.domain.bounds();
        let cell = (max - min) / DVec2::new(self.res[0] as f64, self.res[1] as f64);
        let [rx, ry] = self.res;
        let origin = |ix: usize, iy: usize| min + cell * DVec2::new(ix as f64, iy as f64);
        let coarse: Vec<(f64, bool)> =
            (0..rx * ry).map(|i| cell_integral(pdf, origin(i % rx, i / rx), cell, CELL_QUADRATURE)).collect();
        let mut expected = vec![0.0; self.histogram.len()];
        let mut integral = 0.0;
        for iy in 0..ry {
            for ix in 0..rx {
                let (mut mass, straddles) = coarse[iy * rx + ix];
                // A cell whose neighbours disagree with it about being in the support may hold
                // a sliver of the support's edge that the coarse points missed.
                let inside = mass > 0.0;
                let neighbour_differs = (iy.saturating_sub(1)..(iy + 2).min(ry))
                    .flat_map(|jy| (ix.saturating_sub(1)..(ix + 2).min(rx)).map(move |jx| (jx, jy)))
                    .any(|(jx, jy)| (coarse[jy * rx + jx].0 > 0.0) != inside);
                if straddles || neighbour_differs {
                    // The midpoint rule is first-order across a discontinuity: refine there.
                    mass = cell_integral(pdf, origin(ix, iy), cell, EDGE_QUADRATURE).0;
                } else if mass > 0.0 {
                    // A smooth cell: refine until the count's error is a small fraction of its
                    // standard deviation.
                    let n = self.samples.max(1) as f64;
                    let tolerance = ADAPTIVE_TOLERANCE * (mass * n).max(1.0).sqrt() / n;
                    mass = adaptive_integral(pdf, origin(ix, iy), cell, mass, tolerance, MAX_REFINEMENT);
                }
                integral += mass;
                expected[iy * rx + ix] = mass * self.samples as f64;
            }
        }
        (expected, integral)
    }

    fn run(&self, pdf: &dyn Fn(DVec2) -> f64, alpha: f64) -> ChiSquareOutcome {
        let (expected, pdf_integral) = self.expected(pdf);
        let mut order: Vec<usize> = (0..expected.len()).collect();
        order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
        let (mut statistic, mut cells) = (0.0, 0usize);
        let (mut pooled_obs, mut pooled_exp) = (0.0, 0.0);
        let mut in_zero_cells = 0.0;
        for &i in &order {
            let (obs, exp) = (self.histogram[i], expected[i]);
            if exp == 0.0 {
                in_zero_cells += obs;
                if obs == 0.0 {
                    continue;
                }
            }
            // Every cell expecting fewer than MIN_EXPECTED samples goes into the pool, and the
            // pool keeps taking cells (in increasing order of expected count) until it expects
            // at least MIN_EXPECTED itself. Testing a cell of expected count 1–5 on its own
            // gives (obs − exp)²/exp a far heavier tail than its χ²₁ share: a filter whose
            // rim holds a hundred such cells saw p < 10⁻³ three times in 150 seeds.
            if exp < MIN_EXPECTED || pooled_exp < MIN_EXPECTED {
                pooled_obs += obs;
                pooled_exp += exp;
            } else {
                statistic += (obs - exp) * (obs - exp) / exp;
                cells += 1;
            }
        }
        if pooled_exp > 0.0 || pooled_obs > 0.0 {
            // With nothing expected in the pool, any observation there is infinitely unlikely.
            statistic += if pooled_exp > 0.0 {
                (pooled_obs - pooled_exp) * (pooled_obs - pooled_exp) / pooled_exp
            } else {
                f64::INFINITY
            };
            cells += 1;
        }
        let dof = cells.saturating_sub(1);
        let p_value = if !statistic.is_finite() {
            0.0
        } else if dof == 0 {
            1.0
        } else {
            chi_square_sf(statistic, dof as f64)
        };
        ChiSquareOutcome {
            statistic,
            dof,
            p_value,
            pdf_integral,
            outside: self.outside,
            in_zero_cells,
            samples: self.samples,
            alpha,
        }
    }

    /// Test against a planar pdf (per unit area) at significance `alpha`.
    pub fn run_planar(&self, pdf: impl Fn(DVec2) -> f64, alpha: f64) -> ChiSquareOutcome {
        self.run(&pdf, alpha)
    }

    /// Test against a directional pdf (per steradian) at significance `alpha`.
    pub fn run_spherical(&self, pdf: impl Fn(DVec3) -> f64, alpha: f64) -> ChiSquareOutcome {
        self.run(&|c: DVec2| pdf(Domain::direction(c)), alpha)
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    use super::*;

    #[test]
    fn accepts_the_right_pdf_and_rejects_a_wrong_one() {
        // Samples of p(x, y) = 2x on the unit square, by inversion x = √u.
        let mut rng = Pcg64::seed_from_u64(1);
        let mut t = ChiSquareTest::new(Domain::UNIT_SQUARE, 15, 9);
        for _ in 0..50_000 {
            t.add_point(DVec2::new(rng.random::<f64>().sqrt(), rng.random::<f64>()));
        }
        let good = t.run_planar(|p| 2.0 * p.x, 0.01);
        assert!(good.passed(), "{good}");
        assert!((good.pdf_integral - 1.0).abs() < 1e-6);
        let bad = t.run_planar(|p| 1.5 * p.x + 0.25, 0.01);
        assert!(!bad.passed(), "{bad}");
    }

    #[test]
    fn narrow_peak_is_integrated_adaptively() {
        // A Gaussian of σ = 0.008 on a 15 × 9 grid, spread over a few cells: a 16² rule per
        // cell has a point every 0.0042 in x and 0.0069 in y, and misses the cell masses by
        // more than their standard deviations (χ² = 30.3, 3 dof, with the refinement off).
        let (c, s) = (DVec2::new(0.53, 0.47), 0.008);
        let pdf = |p: DVec2| (-(p - c).length_squared() / (2.0 * s * s)).exp() / (2.0 * PI * s * s);
        let mut rng = Pcg64::seed_from_u64(3);
        let mut t = ChiSquareTest::new(Domain::UNIT_SQUARE, 15, 9);
        for _ in 0..200_000 {
            let (u1, u2): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
            let r = s * (-2.0 * u1.ln()).sqrt();
            t.add_point(c + r * DVec2::new((2.0 * PI * u2).cos(), (2.0 * PI * u2).sin()));
        }
        let r = t.run_planar(pdf, 0.01);
        assert!((r.pdf_integral - 1.0).abs() < 1e-4 && r.dof >= 3, "{r}");
        assert!(r.passed(), "{r}");
    }

    #[test]
    fn samples_where_pdf_is_zero_fail() {
        let mut t = ChiSquareTest::new(Domain::UNIT_SQUARE, 5, 5);
        for i in 0..1000 {
            t.add_point(DVec2::new((i as f64 + 0.5) / 1000.0, 0.5));
        }
        let r = t.run_planar(|p| if p.x < 0.6 { 1.0 / 0.6 } else { 0.0 }, 0.01);
        assert!(r.in_zero_cells > 0.0 && !r.passed(), "{r}");
    }

    #[test]
    fn sphere_domain_uniform() {
        let mut rng = Pcg64::seed_from_u64(2);
        let mut t = ChiSquareTest::new(Domain::Sphere, 11, 21);
        for _ in 0..40_000 {
            let z = 1.0 - 2.0 * rng.random::<f64>();
            let phi = 2.0 * PI * rng.random::<f64>();
            t.add_direction(Domain::direction(DVec2::new(z, phi)));
        }
        let r = t.run_spherical(|_| 0.25 / PI, 0.01);
        assert!(r.passed(), "{r}");
    }
}
