//! Validation of the materials (issue 4, "Materials"): χ² goodness of fit of every non-delta
//! BSDF's sampling against its pdf, `sample`/`eval`/`pdf` consistency, reciprocity, white
//! furnaces (directional albedo ≤ 1, = 1 where it must), an importance-sampled albedo against
//! a uniformly sampled one built from `eval`, textures, and the scene keys.
//!
//! Fixed seeds throughout; every assertion can fail. The furnace numbers printed here (run with
//! `--nocapture`) are the ones quoted in `docs/materials.md`.

use glam::{DVec3, UVec2, Vec2, Vec3};
use strata::material::fresnel::{fresnel_dielectric, ConductorFresnel};
use strata::material::{
    Bsdf, BsdfSample, Conductor, Dielectric, Diffuse, ImageTexture, MetallicRoughness, Plastic,
    RoughConductor, RoughDielectric, Texture,
};
use strata::sampling::warp::{square_to_uniform_sphere, square_to_uniform_sphere_pdf};
use strata::sampling::{IndependentSampler, Sampler};
use strata::stats::{sidak_alpha, ChiSquareTest, Domain};

/// χ² tests in this file (for the Šidák correction): see `chi2_cases`.
const CHI2_TESTS: usize = 39;
const ALPHA: f64 = 0.01;
const CHI2_SAMPLES: u32 = 200_000;

/// A stream of (u_lobe, u) triples with a fixed seed.
pub(crate) fn uniforms(n: u32, seed: u64) -> impl Iterator<Item = (f32, Vec2)> {
    let mut s = IndependentSampler::new(1, seed);
    (0..n).map(move |i| {
        s.start_pixel_sample(UVec2::ZERO, i);
        let u = s.next_2d();
        (s.next_1d(), u)
    })
}

/// A local direction at polar angle `deg` (negative z for `deg > 90`), azimuth 0.3 rad.
pub(crate) fn dir(deg: f32) -> Vec3 {
    let (s, c) = deg.to_radians().sin_cos();
    Vec3::new(s * 0.3f32.cos(), s * 0.3f32.sin(), c)
}

fn schlick(r0: f32) -> ConductorFresnel {
    ConductorFresnel::Schlick { r0: Vec3::splat(r0) }
}

fn gold() -> ConductorFresnel {
    let m = strata::material::fresnel::metal("gold").unwrap();
    ConductorFresnel::Complex { eta: m.eta, k: m.k }
}

fn rough_conductor(roughness: f32, fresnel: ConductorFresnel) -> Bsdf {
    Bsdf::RoughConductor(RoughConductor { fresnel, alpha: Vec2::splat(roughness * roughness) })
}

fn rough_glass(roughness: f32) -> Bsdf {
    Bsdf::RoughDielectric(RoughDielectric { eta: 1.5, alpha: Vec2::splat(roughness * roughness) })
}

/// Every non-delta case: (name, BSDF, wo).
fn chi2_cases() -> Vec<(String, Bsdf, Vec3)> {
    let mut cases = Vec::new();
    let diffuse = Bsdf::Diffuse(Diffuse { albedo: Vec3::splat(0.7) });
    cases.push(("diffuse, wo 40°".into(), diffuse, dir(40.0)));
    cases.push(("diffuse, wo from below".into(), diffuse, dir(130.0)));
    for r in [0.4f32, 0.7, 1.0] {
        for deg in [30.0f32, 75.0] {
            cases.push((format!("rough conductor r {r}, wo {deg}°"), rough_conductor(r, gold()), dir(deg)));
        }
    }
    let aniso = Bsdf::RoughConductor(RoughConductor { fresnel: gold(), alpha: Vec2::new(0.2, 0.6) });
    cases.push(("rough conductor α (0.2, 0.6), wo 50°".into(), aniso, dir(50.0)));
    for r in [0.4f32, 0.7, 1.0] {
        // Outside at two angles; inside below and beyond the critical angle (41.8°).
        for deg in [30.0f32, 75.0, 150.0, 120.0] {
            cases.push((format!("rough dielectric r {r}, wo {deg}°"), rough_glass(r), dir(deg)));
        }
    }
    let plastic = Bsdf::Plastic(Plastic::new(Vec3::new(0.8, 0.3, 0.1), 1.5));
    cases.push(("plastic, wo 20°".into(), plastic, dir(20.0)));
    cases.push(("plastic, wo 80°".into(), plastic, dir(80.0)));
    // glTF's metallic-roughness BRDF: dielectric, mixed and metal, lobe choice from both sides.
    let pbr = |c: Vec3, m: f32, r: f32| Bsdf::MetallicRoughness(MetallicRoughness::new(c, m, r));
    let orange = Vec3::new(0.9, 0.5, 0.2);
    for deg in [30.0f32, 75.0] {
        cases.push((format!("pbr m 0 r 0.5, wo {deg}°"), pbr(Vec3::splat(0.8), 0.0, 0.5), dir(deg)));
    }
    cases.push(("pbr m 0.5 r 0.4, wo 45°".into(), pbr(orange, 0.5, 0.4), dir(45.0)));
    cases.push(("pbr m 1 r 0.4, wo 30°".into(), pbr(orange, 1.0, 0.4), dir(30.0)));
    cases.push(("pbr m 1 r 0.8, wo 70°".into(), pbr(orange, 1.0, 0.8), dir(70.0)));
    cases.push(("pbr m 0 r 1 dark, wo 60°".into(), pbr(Vec3::splat(0.05), 0.0, 1.0), dir(60.0)));
    cases.push(("pbr m 0.3 r 0.6, wo from below".into(), pbr(orange, 0.3, 0.6), dir(130.0)));
    // Narrow GGX lobes (α 0.09, 0.04, 0.01), appended so that the cases above keep their seeds.
    // These once failed for a correct sampler: the χ² harness integrated the pdf over each cell
    // with a fixed 16² midpoint rule, 12 % off per cell at α 0.01 (∫pdf 1.026 instead of 0.9996;
    // every one of 150 seeds failed at r 0.1, 75°). It now refines cells adaptively. At r 0.3
    // the old rule was already accurate (χ² 822.1 against 823.3 with a 128² rule for the same
    // samples) and the p = 2·10⁻⁵ once seen there (seed 126, 30°) shows no systematic cause:
    // over 300 seeds with this sampler and 300 with PCG64 the p-values are uniform (smallest
    // 0.0029, 0.0003), so it is chance (or a quirk of that one stream), not a biased sampler.
    for r in [0.3f32, 0.2, 0.1] {
        for deg in [30.0f32, 75.0] {
            cases.push((format!("rough conductor r {r}, wo {deg}°"), rough_conductor(r, gold()), dir(deg)));
        }
    }
    for (r, deg) in [(0.3f32, 30.0f32), (0.2, 60.0), (0.1, 75.0)] {
        cases.push((format!("pbr m 1 r {r}, wo {deg}°"), pbr(orange, 1.0, r), dir(deg)));
    }
    assert_eq!(cases.len(), CHI2_TESTS);
    cases
}

/// χ² of the non-specular samples against `pdf` normalised by its integral, and a check that
/// the integral equals the fraction of samples that were non-specular and valid (binomial
/// 4σ, plus the quadrature's error).
fn chi2_bsdf(name: &str, bsdf: &Bsdf, wo: Vec3, seed: u64) {
    chi2_bsdf_of(name, bsdf, wo, seed, CHI2_TESTS)
}

/// [`chi2_bsdf`] for one of `tests` χ² tests of a family (the Šidák correction's count).
pub(crate) fn chi2_bsdf_of(name: &str, bsdf: &Bsdf, wo: Vec3, seed: u64, tests: usize) {
    let mut t = ChiSquareTest::new(Domain::Sphere, 31, 61);
    let mut kept = 0u32;
    for (u_lobe, u) in uniforms(CHI2_SAMPLES, seed) {
        if let Some(s) = bsdf.sample(wo, u_lobe, u) {
            if !s.is_specular {
                t.add_direction(s.wi.as_dvec3());
                kept += 1;
            }
        }
    }
    let pdf = |d: DVec3| bsdf.pdf(wo, d.as_vec3()) as f64;
    let integral = t.run_spherical(pdf, 1.0).pdf_integral;
    let outcome = t.run_spherical(|d| pdf(d) / integral, sidak_alpha(ALPHA, tests));
    let fraction = kept as f64 / CHI2_SAMPLES as f64;
    let sigma = (fraction * (1.0 - fraction) / CHI2_SAMPLES as f64).sqrt();
    println!("{name}: {outcome}; ∫pdf {integral:.5}, non-specular fraction {fraction:.5}");
    assert!(outcome.passed(), "{name}: χ² test failed: {outcome}");
    assert!(
        (integral - fraction).abs() < 4.0 * sigma + 3e-3,
        "{name}: pdf integrates to {integral}, but {fraction} of the samples were produced"
    );
}

#[test]
fn chi2_every_non_delta_bsdf() {
    for (i, (name, bsdf, wo)) in chi2_cases().iter().enumerate() {
        chi2_bsdf(name, bsdf, *wo, 100 + i as u64);
    }
}

/// A chi-square test that must fail: rough conductor samples against a pdf with the wrong
/// roughness (shows the test has power), at a wide lobe and at the narrowest one tested, where
/// the lobe covers few cells (10 % too rough there: χ² ≈ 2700 on 98 dof; 5 % gives ≈ 750 on 89).
#[test]
fn chi2_rejects_a_wrong_pdf() {
    for (right, wrong, deg) in [(0.6f32, 0.5f32, 40.0f32), (0.1, 0.11, 30.0)] {
        let (good, bad) = (rough_conductor(right, gold()), rough_conductor(wrong, gold()));
        let wo = dir(deg);
        let mut t = ChiSquareTest::new(Domain::Sphere, 31, 61);
        for (u_lobe, u) in uniforms(CHI2_SAMPLES, 5) {
            if let Some(s) = good.sample(wo, u_lobe, u) {
                t.add_direction(s.wi.as_dvec3());
            }
        }
        let pdf = |d: DVec3| bad.pdf(wo, d.as_vec3()) as f64;
        let integral = t.run_spherical(pdf, 1.0).pdf_integral;
        let outcome = t.run_spherical(|d| pdf(d) / integral, sidak_alpha(ALPHA, CHI2_TESTS));
        assert!(!outcome.passed(), "r {right} against r {wrong}: {outcome}");
    }
}

/// Every BSDF, including the delta ones, at several `wo`.
fn all_bsdfs() -> Vec<(String, Bsdf)> {
    let mut v: Vec<(String, Bsdf)> =
        chi2_cases().into_iter().map(|(n, b, _)| (n.split(", wo").next().unwrap().to_string(), b)).collect();
    v.dedup_by(|a, b| a.0 == b.0);
    v.push(("mirror".into(), Bsdf::Conductor(Conductor { fresnel: gold() })));
    v.push(("glass".into(), Bsdf::Dielectric(Dielectric { eta: 1.5 })));
    v
}

const ANGLES: [f32; 6] = [0.0, 35.0, 70.0, 88.0, 120.0, 170.0];

#[test]
fn sample_agrees_with_eval_and_pdf() {
    for (name, bsdf) in all_bsdfs() {
        for deg in ANGLES {
            let wo = dir(deg);
            let (mut checked, mut specular) = (0, 0);
            for (u_lobe, u) in uniforms(4000, 11) {
                let Some(s) = bsdf.sample(wo, u_lobe, u) else { continue };
                assert!(s.pdf > 0.0 && s.f.is_finite() && s.f.min_element() >= 0.0, "{name} {deg}°: {s:?}");
                assert!((s.wi.length() - 1.0).abs() < 1e-4, "{name}: |wi| = {}", s.wi.length());
                if s.is_specular {
                    specular += 1;
                    continue;
                }
                let (f, pdf) = (bsdf.eval(wo, s.wi), bsdf.pdf(wo, s.wi));
                let rel = |a: f32, b: f32| (a - b).abs() / a.abs().max(b.abs()).max(1e-6);
                assert!(rel(pdf, s.pdf) < 2e-3, "{name} {deg}° wi {}: pdf {pdf} vs sampled {}", s.wi, s.pdf);
                for c in 0..3 {
                    assert!(
                        rel(f[c], s.f[c]) < 2e-3,
                        "{name} {deg}° wi {}: eval {f} vs sampled {}",
                        s.wi,
                        s.f
                    );
                }
                checked += 1;
            }
            if bsdf.is_specular() {
                assert!(checked == 0 && specular > 0, "{name}: delta BSDF produced non-delta samples");
            } else if !matches!(bsdf, Bsdf::Plastic(_)) {
                assert_eq!(specular, 0, "{name}: specular samples from a non-delta BSDF");
            }
            if bsdf.is_specular() {
                // Delta lobes have no density anywhere.
                for (_, u) in uniforms(200, 3) {
                    let wi = square_to_uniform_sphere(u);
                    assert_eq!((bsdf.eval(wo, wi), bsdf.pdf(wo, wi)), (Vec3::ZERO, 0.0), "{name}");
                }
            }
        }
    }
}

/// `reads_lobe_sample` and `reads_direction_sample` say which of `sample`'s numbers each BSDF
/// may read: changing an unread one never changes the sample (the path tracer skips computing
/// it). The declaration is per kind of BSDF, so it may be conservative for one instance (a
/// fully metallic PBR material never uses its lobe choice), but every kind that declares a
/// number reads it for some instance and `wo`.
#[test]
fn sample_reads_the_numbers_it_declares() {
    let same = |a: Option<BsdfSample>, b: Option<BsdfSample>| match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => a.wi == b.wi && a.f == b.f && a.pdf == b.pdf,
        _ => false,
    };
    // Per kind of BSDF: (declares u_lobe, u read, some instance's sample changed with u_lobe, with u).
    let mut kinds: Vec<(std::mem::Discriminant<Bsdf>, String, [bool; 4])> = Vec::new();
    for (name, bsdf) in all_bsdfs() {
        let (mut lobe_matters, mut direction_matters) = (false, false);
        for deg in ANGLES {
            let wo = dir(deg);
            for ((u_lobe, u), (v_lobe, v)) in uniforms(300, 5).zip(uniforms(300, 6)) {
                let base = bsdf.sample(wo, u_lobe, u);
                let lobe_same = same(base, bsdf.sample(wo, v_lobe, u));
                let direction_same = same(base, bsdf.sample(wo, u_lobe, v));
                assert!(bsdf.reads_lobe_sample() || lobe_same, "{name} {deg}°: u_lobe changed the sample");
                assert!(
                    bsdf.reads_direction_sample() || direction_same,
                    "{name} {deg}°: u changed the sample"
                );
                lobe_matters |= !lobe_same;
                direction_matters |= !direction_same;
            }
        }
        let kind = std::mem::discriminant(&bsdf);
        let declared = [bsdf.reads_lobe_sample(), bsdf.reads_direction_sample()];
        match kinds.iter_mut().find(|k| k.0 == kind) {
            Some(k) => {
                k.2[2] |= lobe_matters;
                k.2[3] |= direction_matters;
            }
            None => kinds.push((kind, name, [declared[0], declared[1], lobe_matters, direction_matters])),
        }
    }
    for (_, name, [lobe, direction, lobe_matters, direction_matters]) in kinds {
        assert_eq!(lobe_matters, lobe, "{name} and its kind: reads u_lobe");
        assert_eq!(direction_matters, direction, "{name} and its kind: reads u");
    }
}

#[test]
fn reflection_is_reciprocal() {
    for (name, bsdf) in all_bsdfs() {
        let mut nonzero = 0;
        for (i, (_, u)) in uniforms(2000, 21).enumerate() {
            let wo = dir(5.0 + 80.0 * (i % 17) as f32 / 17.0);
            let mut wi = square_to_uniform_sphere(u);
            wi.z = wi.z.abs();
            let (a, b) = (bsdf.eval(wo, wi), bsdf.eval(wi, wo));
            assert!((a - b).abs().max_element() <= 1e-4 * a.max_element().max(1.0), "{name}: {a} vs {b}");
            nonzero += (a.max_element() > 0.0) as u32;
        }
        assert!(bsdf.is_specular() || nonzero > 1000, "{name}: eval is mostly zero");
    }
}

/// Across a dielectric interface a radiance BTDF obeys `f(wi→wo)/η_o² = f(wo→wi)/η_i²`
/// (Veach 1997, eq. 5.14), `η` the index on each direction's side; `eval(wo, wi)` is
/// `f(wi→wo)`, light arriving along `wi` leaving along `wo`.
#[test]
fn transmission_obeys_generalised_reciprocity() {
    let n = |w: Vec3| if w.z > 0.0 { 1.0 } else { 1.5f32 };
    for r in [0.3f32, 0.8] {
        let bsdf = rough_glass(r);
        let mut nonzero = 0;
        for (i, (_, u)) in uniforms(2000, 31).enumerate() {
            let wo = dir(5.0 + 80.0 * (i % 13) as f32 / 13.0);
            let mut wi = square_to_uniform_sphere(u);
            wi.z = -wi.z.abs();
            let (a, b) = (bsdf.eval(wo, wi).x / (n(wo) * n(wo)), bsdf.eval(wi, wo).x / (n(wi) * n(wi)));
            assert!((a - b).abs() <= 2e-3 * a.max(b) + 1e-7, "r {r} wo {wo} wi {wi}: {a} vs {b}");
            nonzero += (a > 0.0) as u32;
        }
        assert!(nonzero > 200, "r {r}: only {nonzero} non-zero pairs");
    }
}

/// Mean and standard error of `f cos / pdf` over `n` samples (0 for failed samples); with
/// `energy`, transmitted samples are multiplied by `η'²` to undo the radiance scaling, so the
/// result is the fraction of energy reflected or transmitted.
fn albedo(bsdf: &Bsdf, wo: Vec3, n: u32, seed: u64, energy: bool) -> (f64, f64) {
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for (u_lobe, u) in uniforms(n, seed) {
        let Some(s) = bsdf.sample(wo, u_lobe, u) else { continue };
        let mut w = (s.f.x * s.wi.z.abs() / s.pdf) as f64;
        if energy && s.wi.z * wo.z < 0.0 {
            let etap = if wo.z > 0.0 { 1.5 } else { 1.0 / 1.5 };
            w *= etap * etap;
        }
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / n as f64;
    let var = (sum2 / n as f64 - mean * mean).max(0.0);
    (mean, (var / n as f64).sqrt())
}

/// The same directional albedo by uniform sphere sampling of `eval` (independent of `sample`).
fn albedo_uniform(bsdf: &Bsdf, wo: Vec3, n: u32, seed: u64) -> (f64, f64) {
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    for (_, u) in uniforms(n, seed) {
        let wi = square_to_uniform_sphere(u);
        let w = (bsdf.eval(wo, wi).x * wi.z.abs() / square_to_uniform_sphere_pdf(wi)) as f64;
        sum += w;
        sum2 += w * w;
    }
    let mean = sum / n as f64;
    ((mean), ((sum2 / n as f64 - mean * mean).max(0.0) / n as f64).sqrt())
}

const FURNACE_SAMPLES: u32 = 200_000;

fn furnace(name: &str, bsdf: &Bsdf, wo: Vec3, energy: bool, must_be_one: bool) -> f64 {
    let (mean, se) = albedo(bsdf, wo, FURNACE_SAMPLES, 41, energy);
    println!("furnace {name}, θo {:.0}°: {mean:.5} ± {se:.5}", wo.z.acos().to_degrees());
    assert!(mean <= 1.0 + 4.0 * se + 1e-5, "{name}: albedo {mean} ± {se} exceeds 1");
    if must_be_one {
        assert!((mean - 1.0).abs() <= 4.0 * se + 1e-5, "{name}: albedo {mean} ± {se}, expected 1");
    }
    mean
}

#[test]
fn white_furnace_exact_cases() {
    for deg in [0.0, 45.0, 80.0, 135.0] {
        let wo = dir(deg);
        let white = Bsdf::Diffuse(Diffuse { albedo: Vec3::ONE });
        furnace("white diffuse", &white, wo, false, true);
        let mirror = Bsdf::Conductor(Conductor { fresnel: schlick(1.0) });
        furnace("mirror (artist colour 1)", &mirror, wo, false, true);
        let glass = Bsdf::Dielectric(Dielectric { eta: 1.5 });
        furnace("smooth glass, R + T", &glass, wo, true, true);
        let plastic = Bsdf::Plastic(Plastic::new(Vec3::ONE, 1.5));
        furnace("white plastic", &plastic, wo, false, true);
        let plastic = Bsdf::Plastic(Plastic::new(Vec3::ONE, 1.8));
        furnace("white plastic η 1.8", &plastic, wo, false, true);
    }
}

#[test]
fn white_furnace_bounded_cases() {
    for deg in [0.0, 45.0, 80.0] {
        let wo = dir(deg);
        furnace("gold mirror", &Bsdf::Conductor(Conductor { fresnel: gold() }), wo, false, false);
        furnace("grey plastic", &Bsdf::Plastic(Plastic::new(Vec3::splat(0.5), 1.5)), wo, false, false);
        for r in [0.25f32, 0.5, 0.75, 1.0] {
            furnace(
                &format!("rough conductor, colour 1, r {r}"),
                &rough_conductor(r, schlick(1.0)),
                wo,
                false,
                false,
            );
            furnace(&format!("rough glass R + T, r {r}"), &rough_glass(r), wo, true, false);
            furnace(
                &format!("rough glass R + T from inside, r {r}"),
                &rough_glass(r),
                dir(180.0 - deg),
                true,
                false,
            );
        }
    }
    // GGX single scattering loses energy at high roughness (the light that would bounce between
    // microfacets; Heitz et al. 2016, "Multiple-Scattering Microfacet BSDFs with the Smith
    // Model"). Measured here: albedo 0.993 at roughness 0.25 / 45°, 0.668 at roughness 1 / 80°,
    // 0.307 at roughness 1 / normal incidence; these bounds catch a regression either way.
    let low = albedo(&rough_conductor(0.25, schlick(1.0)), dir(45.0), FURNACE_SAMPLES, 41, false).0;
    let high = albedo(&rough_conductor(1.0, schlick(1.0)), dir(80.0), FURNACE_SAMPLES, 41, false).0;
    assert!(low > 0.98, "{low}");
    assert!(high > 0.5 && high < 0.8, "{high}");
}

/// Importance-sampled albedo (from `sample`) equals the uniformly sampled one (from `eval`).
#[test]
fn sampled_albedo_matches_eval() {
    for (name, bsdf, wo) in chi2_cases() {
        let (a, sa) = albedo(&bsdf, wo, 100_000, 51, false);
        let (b, sb) = albedo_uniform(&bsdf, wo, 400_000, 52);
        // Plastic's delta coat is invisible to eval: subtract it.
        let a = match bsdf {
            Bsdf::Plastic(p) => a - fresnel_dielectric(wo.z.abs(), p.eta) as f64,
            _ => a,
        };
        let sigma = (sa * sa + sb * sb).sqrt();
        assert!((a - b).abs() < 4.0 * sigma + 1e-4, "{name}: sampled {a} ± {sa}, uniform {b} ± {sb}");
    }
}

// -------------------------------------------------------------------------------------------
// Textures

#[test]
fn exr_texture_bilinear_lookup() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.exr");
    let mut image = strata::image_io::Image::rgb(2, 2);
    // Top row: 0.1, 0.9; bottom row: 0.3, 0.5 (green channel 2× red, blue 0).
    for (i, v) in [0.1f32, 0.9, 0.3, 0.5].iter().enumerate() {
        image.pixels[i * 3] = *v;
        image.pixels[i * 3 + 1] = 2.0 * v;
    }
    strata::image_io::write_image(&path, &image).unwrap();
    let t = ImageTexture::load(&path).unwrap();
    assert_eq!((t.width, t.height), (2, 2));
    let at = |u, v| t.lookup(Vec2::new(u, v));
    assert!((at(0.25, 0.75).x - 0.1).abs() < 1e-6, "top-left texel centre");
    assert!((at(0.75, 0.25).x - 0.5).abs() < 1e-6, "bottom-right texel centre");
    assert!((at(0.5, 0.5).x - 0.45).abs() < 1e-6, "mean of four");
    assert!((at(0.5, 0.75).x - 0.5).abs() < 1e-6, "between the top two");
    assert!((at(0.5, 0.75).y - 1.0).abs() < 1e-6 && at(0.5, 0.75).z == 0.0);
    assert!((at(1.25, -0.25).x - 0.1).abs() < 1e-6, "repeat wrap");
}

#[test]
fn png_texture_is_decoded_to_linear() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.png");
    let mut image = strata::image_io::Image::rgb(4, 1);
    let values = [0.0f32, 0.05, 0.18, 0.75];
    for (i, v) in values.iter().enumerate() {
        image.pixels[i * 3..i * 3 + 3].fill(*v);
    }
    // write_image stores 8-bit sRGB; the texture must undo it (0.18 would read 0.46 otherwise).
    strata::image_io::write_image(&path, &image).unwrap();
    let t = ImageTexture::load(&path).unwrap();
    for (i, v) in values.iter().enumerate() {
        let got = t.texels[i].x;
        assert!((got - v).abs() < 0.01 * v + 2e-3, "texel {i}: {got} vs {v}");
    }
}

#[test]
fn textured_material_resolves_at_uv() {
    let text = r#"
        [camera]
        from = [0, 0, 1]
        to = [0, 0, 0]
        fov = 40
        [materials.floor]
        albedo = { checker = { a = [0.8, 0.8, 0.8], b = 0.1, scale = 2 } }
        [materials.plastic]
        type = "plastic"
        albedo = { checker = { a = 0.9, b = [0.2, 0.3, 0.4], scale = 4 } }
        ior = 1.6
        [materials.tinted]
        type = "conductor"
        reflectance = { checker = { a = 0.9, b = 0.4 } }
        roughness = 0.5
    "#;
    let scene = crate::util::parse_named(text, "t.toml").world;
    let floor = &scene.materials[0];
    assert!(matches!(floor.texture(), Some(Texture::Checkerboard { .. })));
    assert_eq!(floor.bsdf_at(Vec2::new(0.1, 0.1)).albedo(), Vec3::splat(0.8));
    assert_eq!(floor.bsdf_at(Vec2::new(0.6, 0.1)).albedo(), Vec3::splat(0.1));
    let plastic = scene.materials.iter().find(|m| matches!(m.bsdf_at(Vec2::ZERO), Bsdf::Plastic(_))).unwrap();
    match plastic.bsdf_at(Vec2::new(0.3, 0.1)) {
        Bsdf::Plastic(p) => assert!(p.albedo == Vec3::new(0.2, 0.3, 0.4) && p.eta == 1.6),
        b => panic!("{b:?}"),
    }
    let tinted =
        scene.materials.iter().find(|m| matches!(m.bsdf_at(Vec2::ZERO), Bsdf::RoughConductor(_))).unwrap();
    match tinted.bsdf_at(Vec2::new(0.01, 0.01)) {
        Bsdf::RoughConductor(c) => {
            assert_eq!(c.fresnel, schlick(0.9));
            assert_eq!(c.alpha, Vec2::splat(0.25));
        }
        b => panic!("{b:?}"),
    }
}

// -------------------------------------------------------------------------------------------
// Scene keys

fn parse_materials(materials: &str) -> Result<strata::scene::LoadedScene, String> {
    let text = format!("[camera]\nfrom = [0, 0, 1]\nto = [0, 0, 0]\nfov = 40\n{materials}");
    strata::scene::parse(&text, "t.toml".as_ref(), ".".as_ref()).map_err(|e| e.to_string())
}

#[test]
fn scene_material_types() {
    let scene = parse_materials(
        r#"
        [materials.a_gold]
        type = "conductor"
        metal = "gold"
        [materials.b_rough_copper]
        type = "conductor"
        metal = "copper"
        roughness = 0.3
        [materials.c_custom]
        type = "conductor"
        eta = [0.2, 0.4, 1.4]
        k = 3
        [materials.d_glass]
        type = "dielectric"
        [materials.e_frosted]
        type = "dielectric"
        ior = 1.33
        roughness = 0.4
        [materials.f_plastic]
        type = "plastic"
        albedo = [0.1, 0.2, 0.7]
    "#,
    )
    .unwrap();
    let m: Vec<Bsdf> = scene.world.materials.iter().map(|m| m.bsdf_at(Vec2::ZERO)).collect();
    assert!(matches!(m[0], Bsdf::Conductor(_)));
    assert!(matches!(m[1], Bsdf::RoughConductor(r) if (r.alpha.x - 0.09).abs() < 1e-6));
    assert!(
        matches!(m[2], Bsdf::Conductor(Conductor { fresnel: ConductorFresnel::Complex { k, .. } }) if k == Vec3::splat(3.0))
    );
    assert!(matches!(m[3], Bsdf::Dielectric(Dielectric { eta }) if eta == 1.5));
    assert!(matches!(m[4], Bsdf::RoughDielectric(r) if r.eta == 1.33 && (r.alpha.x - 0.16).abs() < 1e-6));
    assert!(matches!(m[5], Bsdf::Plastic(p) if p.albedo == Vec3::new(0.1, 0.2, 0.7) && p.eta == 1.5));
}

#[test]
fn scene_material_errors_name_the_key() {
    let cases = [
        (
            "[materials.m]\ntype = \"diffuse\"\nroughness = 0.5",
            "t.toml:7:1: materials.m.roughness: unknown field `roughness`, expected `albedo`",
        ),
        (
            "[materials.m]\ntype = \"plastic\"\neta = 1.5",
            "materials.m.eta: unknown field `eta`, expected `albedo` or `ior`",
        ),
        (
            "[materials.m]\ntype = \"metal\"",
            "t.toml:6:8: materials.m.type: unknown variant `metal`, expected one of `diffuse`",
        ),
        ("[materials.m]\ntype = \"conductor\"\nmetal = \"unobtainium\"", "materials.m.metal: unknown metal"),
        ("[materials.m]\ntype = \"conductor\"", "a conductor takes exactly one of"),
        ("[materials.m]\ntype = \"conductor\"\nmetal = \"gold\"\nreflectance = 0.5", "exactly one of"),
        ("[materials.m]\ntype = \"conductor\"\neta = 1.5", "needs both eta and k"),
        (
            "[materials.m]\ntype = \"conductor\"\nmetal = \"gold\"\nroughness = 1.5",
            "materials.m.roughness: must be in [0, 1]",
        ),
        ("[materials.m]\ntype = \"dielectric\"\nior = -1", "materials.m.ior: must be positive"),
        ("[materials.m]\nalbedo = [1.2, 0, 0]", "materials.m.albedo: each component must be in [0, 1]"),
        ("[materials.m]\nalbedo = { checker = { a = 0, b = 2 } }", "materials.m.albedo: each component"),
        (
            "[materials.m]\nalbedo = { checker = { a = 0, b = 1, scale = 0 } }",
            "materials.m.albedo.checker.scale",
        ),
        ("[materials.m]\nalbedo = { texture = \"missing.png\" }", "materials.m.albedo.texture: cannot load"),
        (
            "[materials.m]\nalbedo = { checkers = 1 }",
            "materials.m.albedo: unknown field `checkers`, expected `checker` or `texture`",
        ),
        ("[materials.m]\nshininess = 3", "unknown field `shininess`"),
    ];
    for (text, want) in cases {
        let err = parse_materials(text).err().unwrap_or_else(|| panic!("accepted: {text}"));
        assert!(err.contains(want), "{text}\n  gave: {err}\n  want: {want}");
    }
}

// -------------------------------------------------------------------------------------------
// The materials in the path tracer: a furnace render

/// Image mean and standard error of `material` (a sphere of radius 1) seen from inside a
/// closed, uniformly emitting sphere (radiance 1, both sides), every pixel on the object.
fn furnace_render(material: &str, max_depth: u32) -> (f64, f64) {
    use strata::accel::Backend;
    let text = format!(
        r#"
        [camera]
        from = [0, 0, 4]
        to = [0, 0, 0]
        fov = 20
        [film]
        resolution = [24, 24]
        [materials.object]
        {material}
        [materials.sky]
        albedo = 0
        emission = [1, 1, 1]
        two_sided = true
        [[shapes]]
        type = "sphere"
        material = "object"
        [[shapes]]
        type = "sphere"
        material = "sky"
        radius = 10
    "#
    );
    let mut scene = crate::util::parse_named(&text, "furnace.toml");
    scene.settings.max_depth = max_depth;
    scene.settings.film.spp = 32;
    scene.settings.film.seed = 3;
    let film = crate::util::render(&scene, Backend::Embree);
    let n = film.pixels.len() as f64;
    let (mut mean, mut var) = (0.0, 0.0);
    for p in &film.pixels {
        mean += p.mean()[1] / n;
        var += p.mean_variance()[1] / (n * n);
    }
    (mean, var.sqrt())
}

/// Through the integrator: a white plastic, a mirror of colour 1 and smooth glass in a white
/// furnace all return radiance 1 (the glass only once its internal bounces fit in the depth
/// budget), which needs NEE skipped and emission counted after delta bounces, transmission
/// handled on both sides, and the `η²` radiance scaling to cancel on the way out.
#[test]
fn furnace_render_of_lossless_materials() {
    let cases = [
        ("white plastic", "type = \"plastic\"\nalbedo = 1", 3),
        ("white mirror", "type = \"conductor\"\nreflectance = 1", 3),
        ("smooth glass", "type = \"dielectric\"", 64),
    ];
    for (name, material, depth) in cases {
        let (mean, se) = furnace_render(material, depth);
        println!("furnace render {name}: {mean:.5} ± {se:.5}");
        assert!((mean - 1.0).abs() < 4.0 * se + 2e-3, "{name}: {mean} ± {se}");
    }
    // Glass with too few segments for light to get through loses energy (a check that the
    // test can tell).
    let (short, _) = furnace_render("type = \"dielectric\"", 2);
    assert!(short < 0.2, "glass at depth 2: {short}");
}

/// The shipped scene's poster: an sRGB PNG read through OpenImageIO, oriented with `u = 0` at
/// the image's left (red) and `v = 1` at its top (bright).
#[test]
fn materials_scene_image_texture() {
    let scene = crate::util::load("materials").world;
    let poster = scene.object_named("poster").unwrap() as usize;
    let material = scene.material(poster as u32);
    let Some(Texture::Image(image)) = material.texture() else { panic!("{:?}", material.texture()) };
    assert_eq!((image.width, image.height), (128, 64));
    let top_left = material.bsdf_at(Vec2::new(0.05, 0.9)).albedo();
    assert!(top_left.x > 0.8 && top_left.x > 4.0 * top_left.z, "red, bright: {top_left}");
    let bottom_right = material.bsdf_at(Vec2::new(0.95, 0.1)).albedo();
    assert!(
        bottom_right.z > bottom_right.y && bottom_right.max_element() < 0.3,
        "dark violet: {bottom_right}"
    );
}
