//! Statistical validation of the Monte Carlo core (issue 3, "Validation"): χ² goodness of fit
//! for every warp and distribution, pdf normalisation, sample/pdf agreement, inverse round
//! trips, unbiasedness of every strategy on every built-in integrand, convergence rates,
//! importance-sampling variance reduction, sample-set stratification properties, and
//! determinism of every sampler in any call order.
//!
//! All tests use fixed seeds, so they are reproducible; every assertion can fail.

use std::f64::consts::PI;

use glam::{DVec2, DVec3, UVec2, Vec2, Vec3};
use strata::sampling::integrate::{Integrand, Strategy};
use strata::sampling::microfacet::{ggx_visible_normal_pdf, sample_ggx_visible_normal};
use strata::sampling::spherical::{
    invert_spherical_rectangle_sample, invert_spherical_triangle_sample, sample_spherical_rectangle,
    sample_spherical_triangle, spherical_rectangle_pdf, spherical_triangle_pdf,
};
use strata::sampling::warp::*;
use strata::sampling::{
    near_square_factors, Distribution1D, Distribution2D, IndependentSampler, Sampler, SamplerConfig,
    SamplerType,
};
use strata::stats::{fit_loglog, sidak_alpha, ChiSquareTest, Domain};

// -------------------------------------------------------------------------------------------
// χ² tests

/// Number of χ² tests in this file, for the Šidák correction.
const CHI2_TESTS: usize = 16;
/// Family-wise significance level.
const ALPHA: f64 = 0.01;
/// Samples per χ² test.
const CHI2_SAMPLES: u32 = 200_000;

fn alpha() -> f64 {
    sidak_alpha(ALPHA, CHI2_TESTS)
}

/// `n` independent uniform pairs with a fixed seed.
fn uniforms(seed: u64) -> impl Iterator<Item = Vec2> {
    let mut s = IndependentSampler::new(1, seed);
    (0..CHI2_SAMPLES).map(move |i| {
        s.start_pixel_sample(UVec2::ZERO, i);
        s.next_2d()
    })
}

fn check(name: &str, outcome: strata::stats::ChiSquareOutcome, normalised: bool) {
    println!("{name}: {outcome}");
    assert!(outcome.passed(), "{name}: χ² test failed: {outcome}");
    if normalised {
        // The cell quadrature is a midpoint rule (refined on cells that straddle a discontinuity
        // of the pdf), hence the tolerance; normalisation bugs are off by far more.
        assert!(
            (outcome.pdf_integral - 1.0).abs() < 2e-3,
            "{name}: pdf integrates to {}",
            outcome.pdf_integral
        );
    }
}

fn chi2_direction(name: &str, sample: impl Fn(Vec2) -> Vec3, pdf: impl Fn(Vec3) -> f32, seed: u64) {
    let mut t = ChiSquareTest::new(Domain::Sphere, 21, 41);
    for u in uniforms(seed) {
        t.add_direction(sample(u).as_dvec3());
    }
    check(name, t.run_spherical(|d: DVec3| pdf(d.as_vec3()) as f64, alpha()), true);
}

fn chi2_plane(name: &str, min: DVec2, max: DVec2, sample: impl Fn(Vec2) -> Vec2, pdf: impl Fn(Vec2) -> f32) {
    let mut t = ChiSquareTest::new(Domain::Plane { min, max }, 31, 31);
    for u in uniforms(7) {
        t.add_point(sample(u).as_dvec2());
    }
    check(name, t.run_planar(|p: DVec2| pdf(p.as_vec2()) as f64, alpha()), true);
}

#[test]
fn chi2_uniform_sphere() {
    chi2_direction("uniform sphere", square_to_uniform_sphere, square_to_uniform_sphere_pdf, 1);
}

#[test]
fn chi2_uniform_hemisphere() {
    chi2_direction("uniform hemisphere", square_to_uniform_hemisphere, square_to_uniform_hemisphere_pdf, 2);
}

#[test]
fn chi2_cosine_hemisphere() {
    chi2_direction("cosine hemisphere", square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf, 3);
}

#[test]
fn chi2_uniform_cone() {
    let c = 0.6f32;
    chi2_direction("uniform cone", |u| square_to_uniform_cone(u, c), |v| square_to_uniform_cone_pdf(v, c), 4);
}

#[test]
fn chi2_concentric_disk() {
    chi2_plane(
        "concentric disk",
        DVec2::splat(-1.0),
        DVec2::splat(1.0),
        square_to_uniform_disk_concentric,
        square_to_uniform_disk_concentric_pdf,
    );
}

#[test]
fn chi2_uniform_triangle() {
    chi2_plane(
        "uniform triangle",
        DVec2::ZERO,
        DVec2::ONE,
        square_to_uniform_triangle,
        square_to_uniform_triangle_pdf,
    );
}

#[test]
fn chi2_regular_polygon() {
    chi2_plane(
        "pentagon aperture",
        DVec2::splat(-1.0),
        DVec2::splat(1.0),
        |u| square_to_regular_polygon(u, 5),
        |p| square_to_regular_polygon_pdf(p, 5),
    );
}

fn triangle() -> ([Vec3; 3], Vec3) {
    (
        [Vec3::new(-0.5, -0.3, 1.0), Vec3::new(0.9, -0.2, 0.4), Vec3::new(0.1, 0.8, 0.9)],
        Vec3::new(0.0, 0.1, -0.2),
    )
}

/// Does the ray from `p` along `w` hit triangle `v`?
fn hits_triangle(v: [Vec3; 3], p: Vec3, w: Vec3) -> bool {
    let n = (v[1] - v[0]).cross(v[2] - v[0]);
    let t = (v[0] - p).dot(n) / w.dot(n);
    let x = p + t * w;
    t > 0.0 && (0..3).all(|k| (v[(k + 1) % 3] - v[k]).cross(x - v[k]).dot(n) >= 0.0)
}

#[test]
fn chi2_spherical_triangle() {
    let (v, p) = triangle();
    let pdf = spherical_triangle_pdf(v, p);
    let mut t = ChiSquareTest::new(Domain::Sphere, 21, 41);
    for u in uniforms(5) {
        match sample_spherical_triangle(v, p, u) {
            Some(s) => {
                // Sample and pdf agree, and the inverse recovers u.
                assert!((s.pdf - pdf).abs() < 1e-5 * pdf, "pdf {} vs {}", s.pdf, pdf);
                let back = invert_spherical_triangle_sample(v, p, s.w).unwrap();
                assert!((back - u).abs().max_element() < 5e-3, "inverse {u} -> {back}");
                t.add_direction(s.w.as_dvec3())
            }
            None => t.add_failure(),
        }
    }
    let outcome =
        t.run_spherical(|d| if hits_triangle(v, p, d.as_vec3()) { pdf as f64 } else { 0.0 }, alpha());
    check("spherical triangle", outcome, true);
}

#[test]
fn chi2_spherical_rectangle() {
    let (corner, ex, ey) = (Vec3::new(-0.4, -0.3, 0.5), Vec3::new(1.1, 0.0, 0.3), Vec3::new(0.0, 0.9, 0.0));
    let p = Vec3::new(0.2, -0.1, -0.1);
    let pdf = spherical_rectangle_pdf(p, corner, ex, ey);
    let n = ex.cross(ey);
    let hits = |w: Vec3| {
        let t = (corner - p).dot(n) / w.dot(n);
        let x = p + t * w - corner;
        let (a, b) = (x.dot(ex) / ex.length_squared(), x.dot(ey) / ey.length_squared());
        t > 0.0 && (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b)
    };
    let mut t = ChiSquareTest::new(Domain::Sphere, 21, 41);
    for u in uniforms(6) {
        match sample_spherical_rectangle(p, corner, ex, ey, u) {
            Some(s) => {
                assert!((s.pdf - pdf).abs() < 1e-5 * pdf);
                let back = invert_spherical_rectangle_sample(p, corner, ex, ey, s.w).unwrap();
                assert!((back - u).abs().max_element() < 5e-3, "inverse {u} -> {back}");
                t.add_direction(s.w.as_dvec3())
            }
            None => t.add_failure(),
        }
    }
    check(
        "spherical rectangle",
        t.run_spherical(|d| if hits(d.as_vec3()) { pdf as f64 } else { 0.0 }, alpha()),
        true,
    );
}

fn chi2_ggx(name: &str, wo: Vec3, alpha_xy: Vec2, seed: u64) {
    let wo = wo.normalize();
    chi2_direction(
        name,
        |u| sample_ggx_visible_normal(wo, alpha_xy, u),
        |wm| ggx_visible_normal_pdf(wo, wm, alpha_xy),
        seed,
    );
}

#[test]
fn chi2_ggx_visible_normals_isotropic() {
    chi2_ggx("GGX VNDF isotropic", Vec3::new(0.4, 0.1, 0.7), Vec2::splat(0.5), 8);
}

#[test]
fn chi2_ggx_visible_normals_anisotropic_grazing() {
    chi2_ggx("GGX VNDF anisotropic", Vec3::new(-0.8, 0.3, 0.2), Vec2::new(0.3, 0.7), 9);
}

#[test]
fn chi2_ggx_visible_normals_from_below() {
    chi2_ggx("GGX VNDF wo below", Vec3::new(0.2, -0.3, -0.6), Vec2::new(0.6, 0.4), 10);
}

fn distribution_1d() -> Distribution1D {
    Distribution1D::new(&[0.5, 2.0, 0.0, 1.0, 4.0, 0.25, 3.0]).unwrap()
}

#[test]
fn chi2_distribution_1d() {
    let d = distribution_1d();
    let mut t = ChiSquareTest::new(Domain::UNIT_SQUARE, 35, 1);
    for u in uniforms(11) {
        let (x, pdf, _) = d.sample_continuous(u.x);
        assert!((pdf - d.pdf(x)).abs() < 1e-5, "pdf mismatch at {x}");
        assert!((d.invert(x) - u.x).abs() < 1e-5);
        t.add_point(DVec2::new(x as f64, 0.5));
    }
    check("distribution 1D", t.run_planar(|p| d.pdf(p.x as f32) as f64, alpha()), true);
}

#[test]
fn chi2_distribution_1d_discrete() {
    let d = distribution_1d();
    let mut t = ChiSquareTest::new(Domain::UNIT_SQUARE, 7, 1);
    for u in uniforms(12) {
        let (k, pmf, remapped) = d.sample_discrete(u.x);
        assert!((pmf - d.pmf(k)).abs() < 1e-7 && (0.0..1.0).contains(&remapped));
        t.add_point(DVec2::new((k as f64 + 0.5) / 7.0, 0.5));
    }
    check(
        "distribution 1D discrete",
        t.run_planar(|p| 7.0 * d.pmf((p.x * 7.0) as usize) as f64, alpha()),
        true,
    );
}

#[test]
fn chi2_distribution_2d() {
    let (nu, nv) = (6, 4);
    let f: Vec<f32> =
        (0..nu * nv).map(|i| ((i * 7) % 5) as f32 + if i % 4 == 0 { 0.0 } else { 0.3 }).collect();
    let d = Distribution2D::new(&f, nu, nv).unwrap();
    let mut t = ChiSquareTest::new(Domain::UNIT_SQUARE, 25, 23);
    for u in uniforms(13) {
        let (p, pdf) = d.sample(u);
        assert!((pdf - d.pdf(p)).abs() < 1e-4 * pdf.max(1.0));
        assert!((d.invert(p) - u).abs().max_element() < 1e-4);
        t.add_point(p.as_dvec2());
    }
    check("distribution 2D", t.run_planar(|p| d.pdf(p.as_vec2()) as f64, alpha()), true);
}

#[test]
fn chi2_detects_a_wrong_pdf() {
    // The harness must be able to fail: cosine samples against the uniform-hemisphere pdf.
    let mut t = ChiSquareTest::new(Domain::Sphere, 21, 41);
    for u in uniforms(14) {
        t.add_direction(square_to_cosine_hemisphere(u).as_dvec3());
    }
    let outcome = t.run_spherical(|d| square_to_uniform_hemisphere_pdf(d.as_vec3()) as f64, alpha());
    assert!(!outcome.passed(), "wrong pdf accepted: {outcome}");
}

#[test]
fn inverses_round_trip_on_random_points() {
    for u in uniforms(15).take(20_000) {
        let close = |a: Vec2, what: &str| assert!((a - u).abs().max_element() < 1e-3, "{what}: {u} -> {a}");
        close(uniform_disk_concentric_to_square(square_to_uniform_disk_concentric(u)), "disk");
        close(uniform_sphere_to_square(square_to_uniform_sphere(u)), "sphere");
        close(uniform_hemisphere_to_square(square_to_uniform_hemisphere(u)), "hemisphere");
        close(cosine_hemisphere_to_square(square_to_cosine_hemisphere(u)), "cosine hemisphere");
        close(uniform_cone_to_square(square_to_uniform_cone(u, 0.2), 0.2), "cone");
        close(uniform_triangle_to_square(square_to_uniform_triangle(u)), "triangle");
        close(regular_polygon_to_square(square_to_regular_polygon(u, 6), 6), "hexagon");
    }
}

// -------------------------------------------------------------------------------------------
// Estimators and convergence

/// Mean and standard error of the mean over `reps` independent estimates.
fn replicate(integrand: Integrand, strategy: Strategy, n: u32, reps: u32, seed: u64) -> (f64, f64, Vec<f64>) {
    let est: Vec<f64> =
        (0..reps).map(|r| integrand.integrate(strategy, Integrand::rep_seed(seed, r), n).mean).collect();
    let mean = est.iter().sum::<f64>() / reps as f64;
    let var = est.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (reps - 1) as f64;
    (mean, (var / reps as f64).sqrt(), est)
}

#[test]
fn every_strategy_is_unbiased_on_every_integrand() {
    let integrands = [
        Integrand::QuarterCircle,
        Integrand::Smooth2D,
        Integrand::Disk,
        Integrand::Product(4),
        Integrand::Product(10),
    ];
    for integrand in integrands {
        for strategy in Strategy::ALL {
            // A power of two and a count that is neither a square nor a power of two.
            for n in [64u32, 50] {
                let (mean, se, _) = replicate(integrand, strategy, n, 64, 2024);
                let err = (mean - integrand.truth()).abs();
                assert!(
                    err < 4.0 * se + 1e-7,
                    "{} {strategy} N={n}: |{mean} − {}| = {err:.3e} ≥ 4σ = {:.3e}",
                    integrand.name(),
                    integrand.truth(),
                    4.0 * se
                );
            }
        }
    }
}

/// The log–log slope of mean |error| against N over `N = 2^k_min .. 2^k_max`.
fn slope(integrand: Integrand, strategy: Strategy, k_min: u32, k_max: u32, reps: u32) -> f64 {
    let ns: Vec<f64> = (k_min..=k_max).map(|k| (1u64 << k) as f64).collect();
    let errs: Vec<f64> = ns
        .iter()
        .map(|&n| {
            let (_, _, est) = replicate(integrand, strategy, n as u32, reps, 77 + n as u64);
            est.iter().map(|e| (e - integrand.truth()).abs()).sum::<f64>() / reps as f64
        })
        .collect();
    fit_loglog(&ns, &errs).expect("fit").slope
}

#[test]
fn convergence_rates() {
    let uniform = Strategy::Sampler(SamplerType::Independent);
    let stratified = Strategy::Sampler(SamplerType::Stratified);
    let sobol = Strategy::Sampler(SamplerType::Sobol);
    for integrand in [Integrand::QuarterCircle, Integrand::Smooth2D] {
        // 64 repetitions keep the fit's noise (≈ ±0.03) well inside the margins below.
        let s_uniform = slope(integrand, uniform, 4, 13, 64);
        let s_stratified = slope(integrand, stratified, 4, 13, 64);
        let s_sobol = slope(integrand, sobol, 4, 13, 32);
        println!(
            "{}: slope uniform {s_uniform:+.3}, stratified {s_stratified:+.3}, sobol {s_sobol:+.3}",
            integrand.name()
        );
        // Around the documented slopes (docs/monte-carlo.md, other seeds and N ≤ 16384) within
        // 0.1, about 3× the fit's noise; uniform around the 1/√N law.
        let (doc_stratified, doc_sobol) = match integrand {
            Integrand::QuarterCircle => (-1.41, -1.34),
            _ => (-1.02, -1.41),
        };
        assert!((-0.62..=-0.38).contains(&s_uniform), "{}: uniform slope {s_uniform}", integrand.name());
        assert!(
            (s_stratified - doc_stratified).abs() <= 0.1,
            "{}: stratified slope {s_stratified}",
            integrand.name()
        );
        assert!((s_sobol - doc_sobol).abs() <= 0.1, "{}: sobol slope {s_sobol}", integrand.name());
    }
}

/// The slope `strata integrate` fits (docs/monte-carlo.md, "Measured slopes"): mean |error|
/// over 32 repetitions seeded `hash(seed, rep, N)`, at `N = 16 … 16384`, seed 1.
fn documented_slope(integrand: Integrand, strategy: Strategy) -> f64 {
    use strata::sampling::hash::hash_u64s;
    let ns: Vec<u32> = (4..=14).map(|k| 1u32 << k).collect();
    let errs: Vec<f64> = ns
        .iter()
        .map(|&n| {
            (0..32u64)
                .map(|r| {
                    (integrand.integrate(strategy, hash_u64s(&[1, r, n as u64]), n).mean - integrand.truth())
                        .abs()
                })
                .sum::<f64>()
                / 32.0
        })
        .collect();
    let ns: Vec<f64> = ns.iter().map(|&n| n as f64).collect();
    fit_loglog(&ns, &errs).expect("fit").slope
}

#[test]
fn measured_slopes_are_the_documented_ones() {
    // The table of docs/monte-carlo.md, recomputed the way it was made (deterministic at its
    // seed, so the margin is its rounding to two decimals). A sampler change that moves a rate
    // must regenerate the table; `convergence_rates` checks the rates over other seeds.
    use SamplerType::{Halton, Independent, Lhs, Sobol, Stratified};
    let table = [
        (Integrand::QuarterCircle, [-0.47, -1.41, -1.45, -1.34, -0.98]),
        (Integrand::Smooth2D, [-0.50, -1.02, -0.75, -1.41, -0.95]),
        (Integrand::Disk, [-0.49, -0.78, -0.76, -0.79, -0.77]),
    ];
    for (integrand, documented) in table {
        for (kind, doc) in [Independent, Stratified, Lhs, Sobol, Halton].into_iter().zip(documented) {
            let slope = documented_slope(integrand, Strategy::Sampler(kind));
            println!("{} {kind}: slope {slope:+.3}, documented {doc:+.2}", integrand.name());
            assert!(
                (slope - doc).abs() <= 0.005 + 1e-9,
                "{} {kind}: slope {slope:.4}, docs say {doc}",
                integrand.name()
            );
        }
    }
}

#[test]
fn importance_sampling_reduces_variance_by_the_documented_ratios() {
    // Per-sample variance of f/p with the matched pdf against uniform sampling, at N = 65536
    // over seeds 0..8 (fixed when the test was written), against docs/monte-carlo.md's table
    // (N = 16384, 32 repetitions, rounded). Tolerance: 4σ of the difference, σ² = s²/8 for our
    // mean plus s²·(65536/16384)/32 = s²/8 for the table's (s the spread of one ratio over the
    // seeds), plus the table's rounding.
    let documented = [
        (Integrand::QuarterCircle, 9.3, 0.05),
        (Integrand::Smooth2D, 7.5, 0.05),
        (Integrand::Disk, 4.7, 0.05),
        (Integrand::Product(4), 134.0, 0.5),
    ];
    for (integrand, doc, rounding) in documented {
        let ratios: Vec<f64> = (0..8u64)
            .map(|seed| {
                let u = integrand.integrate(Strategy::Sampler(SamplerType::Independent), seed, 1 << 16);
                let is = integrand.integrate(Strategy::Importance, seed, 1 << 16);
                u.variance / is.variance
            })
            .collect();
        let mean = ratios.iter().sum::<f64>() / 8.0;
        let sd = (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / 7.0).sqrt();
        let tol = 4.0 * sd * (1.0f64 / 8.0 + 1.0 / 8.0).sqrt() + rounding;
        println!("{}: variance ratio {mean:.3} (spread {sd:.3}), documented {doc}", integrand.name());
        assert!(
            (mean - doc).abs() <= tol,
            "{}: variance ratio {mean} vs documented {doc} (±{tol:.3})",
            integrand.name()
        );
    }
}

// -------------------------------------------------------------------------------------------
// Sample-set properties

fn first_2d(kind: SamplerType, n: u32, pixel: UVec2, dimension: u32, seed: u64) -> Vec<Vec2> {
    let mut s = SamplerConfig::new(kind, n, seed).build();
    (0..n)
        .map(|i| {
            s.start_pixel_sample_at(pixel, i, dimension);
            s.next_2d()
        })
        .collect()
}

fn cell(v: f32, cells: u32) -> u32 {
    (v as f64 * cells as f64) as u32
}

#[test]
fn stratified_puts_one_point_per_stratum() {
    for n in [1u32, 4, 9, 16, 24, 64, 17, 256] {
        let (nx, ny) = near_square_factors(n);
        for (pixel, dim) in [(UVec2::ZERO, 0), (UVec2::new(31, 7), 2), (UVec2::new(5, 5), 9)] {
            let mut count = vec![0u32; n as usize];
            for p in first_2d(SamplerType::Stratified, n, pixel, dim, 3) {
                count[(cell(p.y, ny) * nx + cell(p.x, nx)) as usize] += 1;
            }
            assert!(count.iter().all(|&c| c == 1), "N={n} ({nx}×{ny}) dim {dim}: {count:?}");
        }
    }
}

#[test]
fn lhs_has_one_point_per_row_and_column() {
    for n in [2u32, 8, 15, 64, 97, 1024] {
        for (pixel, dim) in [(UVec2::ZERO, 0), (UVec2::new(3, 8), 6)] {
            let (mut rows, mut cols) = (vec![0u32; n as usize], vec![0u32; n as usize]);
            for p in first_2d(SamplerType::Lhs, n, pixel, dim, 9) {
                cols[cell(p.x, n) as usize] += 1;
                rows[cell(p.y, n) as usize] += 1;
            }
            assert!(rows.iter().all(|&c| c == 1) && cols.iter().all(|&c| c == 1), "N={n} dim {dim}");
        }
    }
}

fn assert_0_2_net(points: &[Vec2], m: u32, what: &str) {
    for a in 0..=m {
        let (cx, cy) = (1u32 << a, 1u32 << (m - a));
        let mut count = vec![0u32; points.len()];
        for p in points {
            count[(cell(p.y, cy) * cx + cell(p.x, cx)) as usize] += 1;
        }
        assert!(count.iter().all(|&c| c == 1), "{what}: N=2^{m} not a net for {cx}×{cy} intervals");
    }
}

#[test]
fn sobol_first_two_dimensions_form_a_0_2_sequence() {
    for m in 0..=12u32 {
        let n = 1u32 << m;
        for (kind, pixel, dim) in [
            (SamplerType::Sobol, UVec2::ZERO, 0),
            (SamplerType::Sobol, UVec2::new(17, 3), 0),
            (SamplerType::Sobol, UVec2::new(17, 3), 8),
            (SamplerType::SobolGlobal, UVec2::new(2, 9), 0),
        ] {
            let pts = first_2d(kind, n, pixel, dim, 5);
            assert_0_2_net(&pts, m, &format!("{kind} pixel {pixel} dim {dim}"));
            // The second block of 2^m points is a net as well (a (0,2)-sequence, not just a net).
            let mut s = SamplerConfig::new(kind, n, 5).build();
            let next: Vec<Vec2> = (n..2 * n)
                .map(|i| {
                    s.start_pixel_sample_at(pixel, i, dim);
                    s.next_2d()
                })
                .collect();
            assert_0_2_net(&next, m, &format!("{kind} second block"));
        }
    }
}

// -------------------------------------------------------------------------------------------
// Determinism

/// The renderer's consumption pattern: film 2, lens 2, time 1, then per bounce 1, 2, 2, 1, 1.
const PATTERN: [u32; 12] = [2, 2, 1, 1, 2, 2, 1, 1, 1, 2, 2, 1];

fn path_values(s: &mut impl Sampler, pixel: UVec2, index: u32) -> Vec<f32> {
    s.start_pixel_sample(pixel, index);
    let mut out = Vec::new();
    for (k, &w) in PATTERN.iter().enumerate() {
        if w == 2 {
            let v = if k == 0 { s.next_pixel_2d() } else { s.next_2d() };
            out.extend([v.x, v.y]);
        } else {
            out.push(s.next_1d());
        }
    }
    out
}

#[test]
fn samplers_are_deterministic_in_any_call_order() {
    let pixels = [UVec2::new(0, 0), UVec2::new(1, 0), UVec2::new(13, 200), UVec2::new(4000, 3000)];
    for kind in SamplerType::ALL {
        for spp in [1u32, 16, 7] {
            let mut forward = SamplerConfig::new(kind, spp, 42).build();
            let mut reference = Vec::new();
            for &p in &pixels {
                for i in 0..spp + 3 {
                    reference.push(((p, i), path_values(&mut forward, p, i)));
                }
            }
            // Replay in a scrambled order on a fresh sampler, interleaved with unrelated work.
            let mut other = SamplerConfig::new(kind, spp, 42).build();
            let mut order: Vec<usize> = (0..reference.len()).collect();
            order.sort_by_key(|&k| (k * 7919) % reference.len());
            for k in order {
                let ((p, i), ref expect) = reference[k];
                other.start_pixel_sample(UVec2::new(99, 99), 5);
                let _ = other.next_2d();
                assert_eq!(&path_values(&mut other, p, i), expect, "{kind} spp {spp} pixel {p} index {i}");
                // Jumping straight to a dimension gives the same value as walking to it.
                let mut dim = 0;
                for (step, &w) in PATTERN.iter().enumerate() {
                    other.start_pixel_sample_at(p, i, dim);
                    let at = dim as usize;
                    if w == 2 {
                        let v = if step == 0 { other.next_pixel_2d() } else { other.next_2d() };
                        assert_eq!([v.x, v.y], [expect[at], expect[at + 1]], "{kind} jump to dim {dim}");
                    } else {
                        assert_eq!(other.next_1d(), expect[at], "{kind} jump to dim {dim}");
                    }
                    dim += w;
                }
            }
            // A different seed changes the values.
            let mut reseeded = SamplerConfig::new(kind, spp, 43).build();
            assert_ne!(path_values(&mut reseeded, pixels[2], 0), reference[2 * (spp as usize + 3)].1);
        }
    }
}

#[test]
fn estimates_do_not_depend_on_pixel_visit_order() {
    // A pixel's estimate of a 2D integral is the same whether pixels are visited forwards or backwards.
    let f = |v: Vec2| (-(v.x * v.x + v.y)).exp() as f64;
    for kind in SamplerType::ALL {
        let estimate = |pixels: &mut dyn Iterator<Item = u32>| -> Vec<(u32, f64)> {
            let mut s = SamplerConfig::new(kind, 8, 1).build();
            let mut out: Vec<(u32, f64)> = pixels
                .map(|x| {
                    let sum: f64 = (0..8)
                        .map(|i| {
                            s.start_pixel_sample(UVec2::new(x, 1), i);
                            f(s.next_pixel_2d())
                        })
                        .sum();
                    (x, sum / 8.0)
                })
                .collect();
            out.sort_by_key(|e| e.0);
            out
        };
        assert_eq!(estimate(&mut (0..32)), estimate(&mut (0..32).rev()), "{kind}");
    }
    let _ = PI;
}
