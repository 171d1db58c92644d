//! glTF 2.0's metallic-roughness BRDF (`type = "pbr"`) against its specification: an f64
//! implementation of Appendix B written here from the spec's formulas (sharing no code with
//! `src/material`), the directional albedo by deterministic quadrature of that implementation,
//! and the scene keys. χ², sample/eval/pdf agreement and reciprocity are in `materials.rs`
//! (the `pbr` cases of its `chi2_cases`).

use std::f64::consts::{FRAC_1_PI, PI, TAU};

use glam::{DVec3, Vec2, Vec3};
use strata::material::{Bsdf, MetallicRoughness};
use strata::sampling::warp::square_to_uniform_sphere;

use crate::materials::{dir, uniforms};

/// glTF 2.0 Appendix B in f64: `mix(fresnel_mix(1.5, diffuse, specular), conductor_fresnel(c,
/// specular), m)`, upper hemisphere only.
struct Reference {
    c: DVec3,
    m: f64,
    alpha: f64,
}

impl Reference {
    fn new(c: Vec3, m: f32, roughness: f32) -> Self {
        Reference { c: c.as_dvec3(), m: m as f64, alpha: (roughness as f64).powi(2) }
    }

    /// `D_GGX(h) = α² / (π ((n·h)² (α² − 1) + 1)²)`.
    fn d(&self, h: DVec3) -> f64 {
        let a2 = self.alpha * self.alpha;
        let t = h.z * h.z * (a2 - 1.0) + 1.0;
        a2 / (PI * t * t)
    }

    /// Smith's `Λ` for GGX: `(√(1 + α² tan²θ) − 1)/2`.
    fn lambda(&self, w: DVec3) -> f64 {
        let tan2 = (1.0 - w.z * w.z).max(0.0) / (w.z * w.z);
        0.5 * ((1.0 + self.alpha * self.alpha * tan2).sqrt() - 1.0)
    }

    /// The spec's `V_GGX · D_GGX` with the height-correlated `G2 = 1/(1 + Λo + Λi)`, split into
    /// its Fresnel-free specular part `s` and the Fresnel weights at `|wo·h|`.
    fn f(&self, wo: DVec3, wi: DVec3) -> DVec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return DVec3::ZERO;
        }
        let h = (wo + wi).normalize();
        let s = self.d(h) / (1.0 + self.lambda(wo) + self.lambda(wi)) / (4.0 * wo.z * wi.z);
        self.diffuse_part(wo, wi) + self.specular_fresnel(wo.dot(h)) * s
    }

    /// `(1 − m)(1 − F_dielectric) c/π`.
    fn diffuse_part(&self, wo: DVec3, wi: DVec3) -> DVec3 {
        let h = (wo + wi).normalize();
        let w = (1.0 - wo.dot(h).abs()).powi(5);
        let fr = 0.04 + 0.96 * w;
        self.c * ((1.0 - self.m) * (1.0 - fr) * FRAC_1_PI)
    }

    /// `(1 − m) F_dielectric + m F_conductor` at `cos = |wo·h|`.
    fn specular_fresnel(&self, cos: f64) -> DVec3 {
        let w = (1.0 - cos.abs()).powi(5);
        let dielectric = 0.04 + 0.96 * w;
        let conductor = self.c + (DVec3::ONE - self.c) * w;
        DVec3::splat((1.0 - self.m) * dielectric) + conductor * self.m
    }

    /// `∫ f cos θi dωi` by the midpoint rule on `n × n/2` points per lobe: the diffuse part over
    /// `wi` in `(cos²θ, φ)` (where `cos θ dω = ½ d(cos²θ) dφ`), the specular part over the half
    /// vector in GGX's own coordinates (`tan²θh = α² ξ/(1 − ξ)`, `φ = 2πη`, where
    /// `D cos θh dωh = dξ dη`) with `dωi = 4 |wo·h| dωh`, so its peak is resolved at any α.
    fn albedo(&self, wo: DVec3, n: usize) -> DVec3 {
        let (nu, nphi) = (n, n / 2);
        let mut diffuse = DVec3::ZERO;
        let mut specular = DVec3::ZERO;
        for i in 0..nu {
            let u = (i as f64 + 0.5) / nu as f64;
            for j in 0..nphi {
                let phi = TAU * (j as f64 + 0.5) / nphi as f64;
                let (sp, cp) = phi.sin_cos();
                // Diffuse: wi with cos²θ = u.
                let r = (1.0 - u).sqrt();
                let wi = DVec3::new(r * cp, r * sp, u.sqrt());
                diffuse += self.diffuse_part(wo, wi) * 0.5;
                // Specular: h with ξ = u.
                let cos_h = (1.0 / (1.0 + self.alpha * self.alpha * u / (1.0 - u))).sqrt();
                let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
                let h = DVec3::new(sin_h * cp, sin_h * sp, cos_h);
                let oh = wo.dot(h);
                let wi = 2.0 * oh * h - wo;
                if oh > 0.0 && wi.z > 0.0 {
                    // f_spec cos θi · 4 (wo·h) / (D cos θh), D cancelled by hand.
                    let g2 = 1.0 / (1.0 + self.lambda(wo) + self.lambda(wi));
                    specular += self.specular_fresnel(oh) * (g2 * oh / (wo.z * cos_h));
                }
            }
        }
        diffuse * (TAU / (nu * nphi) as f64) + specular / (nu * nphi) as f64
    }
}

/// The settings of the tests below: (base colour, metallic, roughness).
fn settings() -> Vec<(Vec3, f32, f32)> {
    let orange = Vec3::new(0.9, 0.5, 0.2);
    let mut v = Vec::new();
    for r in [0.3f32, 0.7, 1.0] {
        v.push((Vec3::ONE, 0.0, r));
        v.push((Vec3::ONE, 1.0, r));
        v.push((orange, 0.5, r));
    }
    v
}

#[test]
fn eval_matches_the_specification() {
    for (c, m, r) in settings() {
        let bsdf = Bsdf::MetallicRoughness(MetallicRoughness::new(c, m, r));
        let reference = Reference::new(c, m, r);
        let mut nonzero = 0;
        for (i, (_, u)) in uniforms(2000, 61).enumerate() {
            let wo = dir(2.0 + 86.0 * (i % 23) as f32 / 23.0);
            let wi = square_to_uniform_sphere(u);
            let want = reference.f(wo.as_dvec3(), wi.as_dvec3());
            let got = bsdf.eval(wo, wi).as_dvec3();
            let tol = 2e-4 * want.max_element() + 1e-6;
            assert!(
                (got - want).abs().max_element() <= tol,
                "c {c} m {m} r {r} wo {wo} wi {wi}: {got} vs {want}"
            );
            // Two-sided: the mirrored pair has the same value.
            let flip = |w: Vec3| Vec3::new(w.x, w.y, -w.z);
            assert_eq!(bsdf.eval(flip(wo), flip(wi)), bsdf.eval(wo, wi));
            nonzero += (want.max_element() > 0.0) as u32;
        }
        assert!(nonzero > 800, "{nonzero}");
    }
}

const ALBEDO_SAMPLES: u32 = 100_000;

/// Directional albedo: the mean of `f cos/pdf` over `sample` against the quadrature of the
/// reference (4 standard errors plus the quadrature's own error, taken as the change from
/// `n = 256` to `n = 512`); at most 1 + 4σ for the metals and the coloured mix.
///
/// The white *dielectric* is not bounded by 1, and that is the specification's BRDF, not this
/// code: its diffuse lobe is weighted by `1 − F(wo·h)` with the half vector of each pair,
/// which near normal `wi` is small whatever `wo`, while the specular lobe's Fresnel grows
/// towards grazing `wo`. The quadrature of the spec's formulas gives 1.0010 at roughness 0.3,
/// θo 45°, and 1.2213 at θo 80°; asserted here so that a change of model is noticed.
#[test]
fn sampled_albedo_matches_quadrature() {
    let mut max_excess = 0.0f64;
    for (k, (c, m, r)) in settings().into_iter().enumerate() {
        let bsdf = Bsdf::MetallicRoughness(MetallicRoughness::new(c, m, r));
        let reference = Reference::new(c, m, r);
        for deg in [0.0f32, 45.0, 80.0] {
            let wo = dir(deg);
            let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
            for (u_lobe, u) in uniforms(ALBEDO_SAMPLES, 70 + k as u64) {
                let Some(s) = bsdf.sample(wo, u_lobe, u) else { continue };
                let w = (s.f * s.wi.z.abs() / s.pdf).as_dvec3();
                sum += w;
                sum2 += w * w;
            }
            let n = ALBEDO_SAMPLES as f64;
            let mean = sum / n;
            let se = ((sum2 / n - mean * mean).max(DVec3::ZERO) / n).powf(0.5);
            let fine = reference.albedo(wo.as_dvec3(), 512);
            let quad_err = (fine - reference.albedo(wo.as_dvec3(), 256)).abs();
            println!(
                "pbr albedo c {c} m {m} r {r} θo {deg}°: sampled {mean:.5} ± {se:.5}, quadrature {fine:.5} (± {:.1e})",
                quad_err.max_element()
            );
            for ch in 0..3 {
                let tol = 4.0 * se[ch] + quad_err[ch] + 1e-5;
                assert!(
                    (mean[ch] - fine[ch]).abs() <= tol,
                    "c {c} m {m} r {r} θo {deg}° channel {ch}: sampled {} ± {}, quadrature {}",
                    mean[ch],
                    se[ch],
                    fine[ch]
                );
                max_excess = max_excess.max(fine[ch] - 1.0);
                if m == 1.0 || c != Vec3::ONE {
                    // A metal (Schlick F ≤ 1, single-scattering GGX) and the coloured mix stay ≤ 1.
                    assert!(mean[ch] <= 1.0 + 4.0 * se[ch], "c {c} m {m} r {r} θo {deg}°: albedo {mean} > 1");
                }
            }
        }
    }
    assert!(max_excess > 0.2 && max_excess < 0.25, "the spec's white dielectric gains {max_excess} at 80°");
    let spec = Reference::new(Vec3::ONE, 0.0, 0.3).albedo(dir(80.0).as_dvec3(), 512).x;
    assert!((spec - 1.2213).abs() < 1e-3, "{spec}");
}

/// The 2D diffuse quadrature against a 1D reduction of it at normal incidence (a check of the
/// grid and its measure, not of the BRDF).
#[test]
fn diffuse_quadrature_matches_its_1d_form() {
    let r = Reference::new(Vec3::ONE, 0.0, 0.5);
    let wo = DVec3::Z;
    let (nu, nphi) = (256, 128);
    let mut sum = 0.0;
    for i in 0..nu {
        let u = (i as f64 + 0.5) / nu as f64;
        for j in 0..nphi {
            let phi = TAU * (j as f64 + 0.5) / nphi as f64;
            let q = (1.0 - u).sqrt();
            let wi = DVec3::new(q * phi.cos(), q * phi.sin(), u.sqrt());
            sum += r.diffuse_part(wo, wi).x * 0.5;
        }
    }
    let diffuse = sum * TAU / (nu * nphi) as f64;
    // Closed form at normal incidence: wo·h = cos(θi/2) = √((1 + μ)/2) with μ = cos θi, and
    // ∫ (1 − F) /π μ dω = 2 ∫₀¹ (0.96 − 0.96 (1 − √((1+μ)/2))⁵) μ dμ, done here by a 1D
    // midpoint rule of 20 000 points (independent of the 2D grid above).
    let n = 20_000;
    let one_d: f64 = (0..n)
        .map(|i| {
            let mu = (i as f64 + 0.5) / n as f64;
            let w = (1.0 - ((1.0 + mu) / 2.0).sqrt()).powi(5);
            2.0 * (1.0 - 0.04 - 0.96 * w) * mu
        })
        .sum::<f64>()
        / n as f64;
    assert!((diffuse - one_d).abs() < 1e-5, "2D {diffuse} vs 1D {one_d}");
}

fn parse(materials: &str) -> Result<strata::scene::LoadedScene, String> {
    let text = format!("[camera]\nfrom = [0, 0, 1]\nto = [0, 0, 0]\nfov = 40\n{materials}");
    strata::scene::parse(&text, "t.toml".as_ref(), ".".as_ref()).map_err(|e| e.to_string())
}

#[test]
fn scene_keys() {
    let scene = parse(
        "[materials.a]\ntype = \"pbr\"\nbase_color = [0.9, 0.5, 0.2]\nmetallic = 0.25\nroughness = 0.5\n\
         [materials.b]\ntype = \"pbr\"\n",
    )
    .unwrap();
    let m: Vec<Bsdf> = scene.world.materials.iter().map(|m| m.bsdf_at(Vec2::ZERO)).collect();
    assert_eq!(
        m[0],
        Bsdf::MetallicRoughness(MetallicRoughness {
            base_color: Vec3::new(0.9, 0.5, 0.2),
            metallic: 0.25,
            alpha: Vec2::splat(0.25)
        })
    );
    // glTF's defaults: white, metallic 1, roughness 1.
    assert_eq!(m[1], Bsdf::MetallicRoughness(MetallicRoughness::new(Vec3::ONE, 1.0, 1.0)));
    let cases = [
        ("metallic = 1.5", "materials.m.metallic: must be in [0, 1]"),
        ("roughness = -0.1", "materials.m.roughness: must be in [0, 1]"),
        ("base_color = [2, 0, 0]", "materials.m.base_color: each component must be in [0, 1]"),
        ("albedo = 0.5", "unknown field `albedo`, expected one of `base_color`, `metallic`, `roughness`"),
    ];
    for (key, want) in cases {
        let err = parse(&format!("[materials.m]\ntype = \"pbr\"\n{key}")).err().unwrap();
        assert!(err.contains(want), "{key}\n  gave: {err}\n  want: {want}");
    }
}
