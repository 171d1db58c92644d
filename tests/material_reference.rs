//! Rough conductor, rough dielectric and plastic against independent numbers (issue 12, item 2):
//! `tests/data/material-albedo.csv` (directional albedo by quadrature of the published
//! formulas) and `tests/data/material-points.csv` (BSDF values and pdfs from Mitsuba 3.9.1,
//! converted where its model differs by design), both written by
//! `scripts/make-material-reference.py`, which shares no code with `src/material`.
//!
//! Albedo: Strata's `sample` estimates `∫ f |cos θi| dωi` per lobe (reflection: `wi` on `wo`'s
//! side, transmission: across) with 100 000 samples; it must be within 4 standard errors plus
//! the table's own quadrature error. Points: `eval` and `pdf` within 2·10⁻⁴ relative (f32).

use std::path::Path;

use glam::{Vec2, Vec3};
use rand::{Rng, SeedableRng};
use strata::material::{Bsdf, ConductorFresnel, Plastic, RoughConductor, RoughDielectric};

const GOLDISH_ETA: Vec3 = Vec3::new(0.2, 0.4, 1.4);
const GOLDISH_K: Vec3 = Vec3::new(3.4, 2.3, 1.8);
const GLASS: f32 = 1.5;

fn rows(name: &str) -> Vec<Vec<String>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines().skip(1).map(|l| l.split(',').map(str::to_owned).collect()).collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}"))
}

fn bsdf(kind: &str, alpha: Vec2, rho: f32) -> Bsdf {
    match kind {
        "conductor_white" => Bsdf::RoughConductor(RoughConductor {
            fresnel: ConductorFresnel::Schlick { r0: Vec3::ONE },
            alpha,
        }),
        "conductor_complex" => Bsdf::RoughConductor(RoughConductor {
            fresnel: ConductorFresnel::Complex { eta: GOLDISH_ETA, k: GOLDISH_K },
            alpha,
        }),
        "dielectric" => Bsdf::RoughDielectric(RoughDielectric { eta: GLASS, alpha }),
        "plastic" => Bsdf::Plastic(Plastic::new(Vec3::splat(rho), GLASS)),
        other => panic!("unknown bsdf {other}"),
    }
}

/// Mean and standard error of the reflected (`wi` on `wo`'s side) and transmitted parts of
/// `f |cos θi| / pdf` over `n` samples.
fn sampled_albedo(b: &Bsdf, wo: Vec3, n: usize, rng: &mut impl Rng) -> [(Vec3, Vec3); 2] {
    let (mut sum, mut sum2) = ([Vec3::ZERO; 2], [Vec3::ZERO; 2]);
    for _ in 0..n {
        let u_lobe = rng.random::<f32>();
        let u = Vec2::new(rng.random::<f32>(), rng.random::<f32>());
        let Some(s) = b.sample(wo, u_lobe, u) else { continue };
        let w = s.f * s.wi.z.abs() / s.pdf;
        let lobe = usize::from(s.wi.z * wo.z < 0.0);
        sum[lobe] += w;
        sum2[lobe] += w * w;
    }
    let n = n as f32;
    [0, 1].map(|l| {
        let mean = sum[l] / n;
        let var = (sum2[l] / n - mean * mean).max(Vec3::ZERO);
        (mean, (var / (n - 1.0)).powf(0.5))
    })
}

#[test]
fn directional_albedo_matches_quadrature_of_the_published_models() {
    // Seed 12 (the number), fixed before the test was first run; one stream for all rows.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(12);
    let table = rows("material-albedo.csv");
    assert_eq!(table.len(), 100, "the reference table has 100 rows");
    let mut worst = 0.0f64;
    for r in &table {
        let (kind, lobe) = (r[0].as_str(), r[6].as_str());
        let alpha = if r[1].is_empty() { Vec2::ZERO } else { Vec2::splat(num(&r[1]) as f32) };
        let rho = if r[2].is_empty() { 0.0 } else { num(&r[2]) as f32 };
        let wo = Vec3::new(num(&r[4]) as f32, num(&r[5]) as f32, num(&r[3]) as f32);
        let want = [num(&r[7]), num(&r[8]), num(&r[9])];
        let quad_err = num(&r[10]);
        let b = bsdf(kind, alpha, rho);
        let [refl, trans] = sampled_albedo(&b, wo, 100_000, &mut rng);
        let (mean, se) = match lobe {
            "R" => refl,
            "T" => trans,
            // Plastic: the whole albedo (coat delta + diffuse base, all on wo's side).
            _ => (refl.0 + trans.0, refl.1 + trans.1),
        };
        for c in 0..3 {
            let (m, s) = (mean[c] as f64, se[c] as f64);
            let tol = 4.0 * s + quad_err + 1e-5;
            let z = (m - want[c]) / s.max(1e-12);
            worst = worst.max(((m - want[c]).abs() - quad_err).max(0.0) / s.max(1e-12));
            assert!(
                (m - want[c]).abs() <= tol,
                "{kind} α {alpha} ρ {rho} cos θo {:.4} {lobe}[{c}]: sampled {m:.5} ± {s:.5}, reference {:.5} \
                 (z = {z:.2}, quadrature error {quad_err:.1e})",
                wo.z,
                want[c]
            );
        }
    }
    println!("albedo: {} rows within 4σ + quadrature error; worst |z| beyond it {worst:.2}", table.len());
}

#[test]
fn bsdf_values_and_pdfs_match_mitsuba() {
    let points = rows("material-points.csv");
    assert_eq!(points.len(), 14);
    for r in &points {
        let kind = r[0].as_str();
        let alpha =
            if r[1].is_empty() { Vec2::ZERO } else { Vec2::new(num(&r[1]) as f32, num(&r[2]) as f32) };
        let rho = if r[3].is_empty() { 0.0 } else { num(&r[3]) as f32 };
        let v = |i: usize| Vec3::new(num(&r[i]) as f32, num(&r[i + 1]) as f32, num(&r[i + 2]) as f32);
        let (wo, wi) = (v(4), v(7));
        let want_f = [num(&r[10]), num(&r[11]), num(&r[12])];
        let want_pdf = num(&r[13]);
        let b = bsdf(kind, alpha, rho);
        let f = b.eval(wo, wi);
        for c in 0..3 {
            assert!(
                (f[c] as f64 - want_f[c]).abs() <= 2e-4 * want_f[c].abs() + 1e-6,
                "{kind} α {alpha} wo {wo} wi {wi}: f[{c}] = {}, {} says {}",
                f[c],
                r[14],
                want_f[c]
            );
        }
        // Plastic's pdf is Strata's own lobe choice (Mitsuba's differs): no reference.
        if want_pdf.is_finite() {
            let pdf = b.pdf(wo, wi) as f64;
            assert!(
                (pdf - want_pdf).abs() <= 2e-4 * want_pdf.abs() + 1e-6,
                "{kind} α {alpha} wo {wo} wi {wi}: pdf = {pdf}, {} says {want_pdf}",
                r[14]
            );
        }
    }
}
