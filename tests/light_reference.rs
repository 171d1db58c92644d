//! Lights against first principles at the unit level (issue 12, items 3 and 5): no scene is
//! rendered; each test calls a light's `sample` / `pdf` / `emitted` and writes its own
//! next-event estimator `E = mean(L cos θ / pdf)`, compared with a closed form within 4
//! standard errors.
//!
//! - The environment map's orientation: the documented lat-long convention
//!   (`docs/light-transport.md`: `u = (π + atan2(x, −z)) / 2π`, `v = acos(y)/π`, top row up,
//!   centre column −z) at the poles and the axes, and a map with one bright texel whose
//!   irradiance vector `L ∫ ω dω` over the texel's lat-long bounds is a closed form.
//! - Spot light in its smoothstep zone, the sun at oblique incidence, the disk light seen from
//!   off its axis (Howell's B-13 form factor), the sphere light from surfaces whose horizon cuts
//!   the cone it subtends.

use std::f64::consts::PI;

use glam::{DVec3, Vec2, Vec3};
use rand::{Rng, SeedableRng};
use strata::image_io::Image;
use strata::light::environment::{direction_to_uv, uv_to_direction};
use strata::light::{DistantLight, EnvironmentLight, PointLight, SpotCone};

/// Mean and standard error of `n` samples of a vector quantity.
fn mean_and_error(n: usize, mut sample: impl FnMut() -> DVec3) -> (DVec3, DVec3) {
    let (mut sum, mut sum2) = (DVec3::ZERO, DVec3::ZERO);
    for _ in 0..n {
        let x = sample();
        sum += x;
        sum2 += x * x;
    }
    let mean = sum / n as f64;
    let var = (sum2 / n as f64 - mean * mean).max(DVec3::ZERO);
    (mean, (var / (n as f64 - 1.0)).powf(0.5))
}

fn assert_within_4_sigma(what: &str, (est, se): (f64, f64), truth: f64) {
    let tol = 4.0 * se + 1e-6 * truth.abs() + 1e-9;
    println!("{what}: {est:.6} ± {se:.6}, closed form {truth:.6}");
    assert!(
        (est - truth).abs() <= tol,
        "{what}: {est} ± {se}, closed form {truth} (z = {:.2})",
        (est - truth) / se
    );
}

#[test]
fn environment_uv_convention_at_the_poles_and_axes() {
    let close = |a: Vec2, b: Vec2| (a - b).length() < 1e-6;
    // v: +y (up) is the top row, −y the bottom.
    assert!(direction_to_uv(Vec3::Y).y.abs() < 1e-6, "{}", direction_to_uv(Vec3::Y));
    assert!((direction_to_uv(Vec3::NEG_Y).y - 1.0).abs() < 1e-6, "{}", direction_to_uv(Vec3::NEG_Y));
    // u = (π + atan2(x, −z)) / 2π: −z is the centre column, +x three quarters, −x one quarter,
    // +z the seam.
    assert!(close(direction_to_uv(Vec3::NEG_Z), Vec2::new(0.5, 0.5)), "{}", direction_to_uv(Vec3::NEG_Z));
    assert!(close(direction_to_uv(Vec3::X), Vec2::new(0.75, 0.5)), "{}", direction_to_uv(Vec3::X));
    assert!(close(direction_to_uv(Vec3::NEG_X), Vec2::new(0.25, 0.5)), "{}", direction_to_uv(Vec3::NEG_X));
    let z = direction_to_uv(Vec3::Z);
    assert!((z.x.min(1.0 - z.x)).abs() < 1e-6 && (z.y - 0.5).abs() < 1e-6, "{z}");
    // And back: the inverse sends those coordinates to the same axes.
    for (uv, w) in [
        (Vec2::new(0.5, 0.5), Vec3::NEG_Z),
        (Vec2::new(0.75, 0.5), Vec3::X),
        (Vec2::new(0.25, 0.5), Vec3::NEG_X),
        (Vec2::new(0.0, 0.5), Vec3::Z),
        (Vec2::new(0.3, 0.0), Vec3::Y),
        (Vec2::new(0.8, 1.0), Vec3::NEG_Y),
    ] {
        assert!((uv_to_direction(uv) - w).length() < 1e-6, "{uv} → {}, want {w}", uv_to_direction(uv));
    }
}

/// A `w × h` black map with texel `(tx, ty)` (x right, y down from the top row) of radiance `l`.
fn one_texel_map(w: u32, h: u32, tx: u32, ty: u32, l: f32) -> Image {
    let mut img = Image::rgb(w, h);
    let i = ((ty * w + tx) * 3) as usize;
    img.pixels[i..i + 3].copy_from_slice(&[l, l, l]);
    img
}

/// `∫ ω dω` over the lat-long texel `[u0, u1] × [v0, v1]` with θ = πv from +y and
/// φ = 2πu − π, ω = (sin θ sin φ, cos θ, −sin θ cos φ): closed form.
fn texel_vector_integral(u0: f64, u1: f64, v0: f64, v1: f64) -> (DVec3, f64) {
    let (t0, t1) = (PI * v0, PI * v1);
    let (p0, p1) = (2.0 * PI * u0 - PI, 2.0 * PI * u1 - PI);
    let s2 = (t1 - t0) / 2.0 - ((2.0 * t1).sin() - (2.0 * t0).sin()) / 4.0; // ∫ sin²θ dθ
    let sc = (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0; // ∫ sin θ cos θ dθ
    let v = DVec3::new(s2 * (p0.cos() - p1.cos()), sc * (p1 - p0), -s2 * (p1.sin() - p0.sin()));
    let solid_angle = (p1 - p0) * (t0.cos() - t1.cos());
    (v, solid_angle)
}

#[test]
fn environment_map_bright_texel_irradiance_from_first_principles() {
    // 16 × 8 map, texel (12, 2): u ∈ [0.75, 0.8125], φ = 2πu − π from π/2 to 5π/8 (from +x
    // towards +z); v ∈ [0.25, 0.375], θ from 45° to 67.5° below +y (above the horizon).
    let (w, h, tx, ty, l) = (16u32, 8u32, 12u32, 2u32, 50.0f32);
    let env = EnvironmentLight::from_image(&one_texel_map(w, h, tx, ty, l), Vec3::ONE).unwrap();
    let (u0, u1) = (tx as f64 / w as f64, (tx + 1) as f64 / w as f64);
    let (v0, v1) = (ty as f64 / h as f64, (ty + 1) as f64 / h as f64);
    let (vector, solid_angle) = texel_vector_integral(u0, u1, v0, v1);
    let centre = vector.normalize();
    // The texel's centre direction, written out: θ = 9π/32 from +y, φ = 9π/16.
    let (tc, pc) = (PI * (v0 + v1) / 2.0, 2.0 * PI * (u0 + u1) / 2.0 - PI);
    let mid = DVec3::new(tc.sin() * pc.sin(), tc.cos(), -tc.sin() * pc.cos());
    assert!(mid.x > 0.8 && mid.y > 0.3 && mid.z > 0.0, "texel (12, 2) is up and towards +x, +z: {mid}");
    assert!((env.emitted(mid.as_vec3()).x - l).abs() < 1e-6, "emitted towards the texel centre");
    for mirrored in
        [DVec3::new(-mid.x, mid.y, mid.z), DVec3::new(mid.x, mid.y, -mid.z), DVec3::new(mid.x, -mid.y, mid.z)]
    {
        assert_eq!(
            env.emitted(mirrored.as_vec3()),
            Vec3::ZERO,
            "mirror image {mirrored} of the texel is dark"
        );
    }
    // Seed 3, fixed before the test was first run.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
    let n = 200_000;
    let (mut count, mut sa_sum, mut sa_sum2) = (0usize, 0.0f64, 0.0f64);
    let irradiance_vector = mean_and_error(n, || {
        let s =
            env.sample(Vec2::new(rng.random(), rng.random())).expect("the bright texel is always sampled");
        assert!((env.pdf(s.wi) - s.pdf).abs() <= 1e-4 * s.pdf, "pdf() agrees with the sample's pdf");
        let w = s.wi.as_dvec3();
        count += 1;
        sa_sum += 1.0 / s.pdf as f64;
        sa_sum2 += (1.0 / s.pdf as f64).powi(2);
        w * (s.radiance.x as f64 / s.pdf as f64)
    });
    let (est, se) = irradiance_vector;
    for (c, name) in [(0, "x"), (1, "y"), (2, "z")] {
        assert_within_4_sigma(&format!("env texel ∫ L ω dω, {name}"), (est[c], se[c]), l as f64 * vector[c]);
    }
    // Irradiance on a surface facing the texel centre, and on one facing away (zero).
    assert_within_4_sigma(
        "env texel, E(n = centre)",
        (est.dot(centre), se.length()),
        l as f64 * vector.length(),
    );
    // E[1/pdf] is the texel's solid angle.
    let m = sa_sum / count as f64;
    let se_sa = ((sa_sum2 / count as f64 - m * m).max(0.0) / (count as f64 - 1.0)).sqrt();
    assert_within_4_sigma("env texel solid angle", (m, se_sa), solid_angle);
    assert!(
        (vector.normalize() - mid).length() < 0.05,
        "irradiance direction {} near the texel centre",
        centre
    );
}

/// A spot light's irradiance at points inside its smoothstep zone: `I s(t) cos θ / d²` with
/// `s(t) = 3t² − 2t³`, `t = (cos ψ − cos 30°)/(cos 24° − cos 30°)`, written out here.
#[test]
fn spot_light_in_its_falloff_zone() {
    let (inner, outer) = (24f64.to_radians(), 30f64.to_radians());
    let axis = Vec3::new(0.0, -1.0, 0.0);
    let light = PointLight {
        position: Vec3::new(0.0, 4.0, 0.0),
        intensity: Vec3::splat(10.0),
        cone: Some(SpotCone { axis, cos_inner: inner.cos() as f32, cos_outer: outer.cos() as f32 }),
    };
    let normal = DVec3::Y;
    for psi_deg in [23.0f64, 24.5, 26.0, 27.0, 28.5, 29.8, 30.5] {
        let psi = psi_deg.to_radians();
        // A floor point at angle ψ off the axis: x = 4 tan ψ.
        let p = DVec3::new(4.0 * psi.tan(), 0.0, 0.0);
        let d = DVec3::new(0.0, 4.0, 0.0) - p;
        let t = ((psi.cos() - outer.cos()) / (inner.cos() - outer.cos())).clamp(0.0, 1.0);
        let s = t * t * (3.0 - 2.0 * t);
        let truth = 10.0 * s * d.normalize().dot(normal) / d.length_squared();
        let got =
            light.sample(p.as_vec3()).map_or(0.0, |l| l.radiance.x as f64 * l.wi.as_dvec3().dot(normal));
        // A delta light: one deterministic sample, f32 precision.
        assert!(
            (got - truth).abs() <= 2e-5 * truth.abs() + 1e-7,
            "spot at ψ = {psi_deg}°: E = {got}, closed form {truth}"
        );
        println!("spot at ψ = {psi_deg}°: E = {got:.6}, closed form {truth:.6}");
    }
}

/// The sun (a uniform disk of half-angle α) at oblique incidence: when the whole disk is above
/// the horizon, `E = L ∫cone ω·n dω = L cos θ · π sin²α = E⊥ cos θ` exactly (by symmetry only
/// the axis component of ω survives; `∫cone cos β dω = π sin²α`, `L = E⊥/(π sin²α)`); when it
/// straddles the horizon only the visible part counts, a 2D midpoint quadrature of the cone.
#[test]
fn sun_at_oblique_incidence() {
    // Seed 5, fixed before the test was first run.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    let half = 5f64.to_radians();
    for theta_deg in [0.0f64, 40.0, 70.0, 86.0, 88.0] {
        let theta = theta_deg.to_radians();
        let to_light = DVec3::new(theta.sin(), theta.cos(), 0.0);
        let sun = DistantLight::new(to_light.as_vec3(), Vec3::splat(3.0), half as f32);
        let radiance = 3.0 / (PI * half.sin().powi(2));
        let truth = if theta + half <= PI / 2.0 {
            3.0 * theta.cos()
        } else {
            // ∫ over the cone of max(0, ω·n): cone coordinates (β from the axis, γ around it),
            // ω·n = cos β cos θ − sin β cos γ sin θ (n = +y, the axis tilted by θ in x).
            let (nb, ng) = (2000, 4000);
            let mut sum = 0.0;
            for i in 0..nb {
                let b = half * (i as f64 + 0.5) / nb as f64;
                for j in 0..ng {
                    let g = 2.0 * PI * (j as f64 + 0.5) / ng as f64;
                    let c = b.cos() * theta.cos() - b.sin() * g.cos() * theta.sin();
                    sum += c.max(0.0) * b.sin();
                }
            }
            radiance * sum * (half / nb as f64) * (2.0 * PI / ng as f64)
        };
        let (est, se) = mean_and_error(200_000, || {
            let s = sun.sample(Vec2::new(rng.random(), rng.random())).unwrap();
            let c = s.wi.as_dvec3().dot(DVec3::Y).max(0.0);
            DVec3::splat(s.radiance.x as f64 * c / s.pdf as f64)
        });
        assert_within_4_sigma(&format!("sun at θ = {theta_deg}°"), (est.x, se.x), truth);
    }
}

/// A scene holding only `shape` as an emitter of radiance 1 (parsed, never rendered): its
/// geometry and its one light.
fn emitter(shape: &str) -> (strata::geometry::Geometry, strata::light::Light) {
    let text = format!(
        "[camera]\nfrom = [0, 5, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.light]\nalbedo = [0, 0, 0]\n\
         emission = [1, 1, 1]\n[[shapes]]\nmaterial = \"light\"\n{shape}\n"
    );
    let scene =
        strata::scene::parse(&text, std::path::Path::new("light.toml"), std::path::Path::new(".")).unwrap();
    assert_eq!(scene.world.lights.lights.len(), 1);
    (std::sync::Arc::unwrap_or_clone(scene.world.geometry), scene.world.lights.lights[0].clone())
}

/// `E = mean(L max(0, n·ωi) / pdf)` over `n_samples` samples of `light` from `p`.
fn nee_irradiance(
    geometry: &strata::geometry::Geometry,
    light: &strata::light::Light,
    p: DVec3,
    normal: DVec3,
    strategy: strata::light::LightSampling,
    n_samples: usize,
    rng: &mut impl Rng,
) -> (f64, f64) {
    let (m, se) = mean_and_error(n_samples, || {
        let (u_tri, u) = (rng.random::<f32>(), Vec2::new(rng.random(), rng.random()));
        match light.sample(geometry, p.as_vec3(), 0.0, strategy, u_tri, u) {
            Some(s) => {
                let c = s.wi.as_dvec3().dot(normal).max(0.0);
                DVec3::splat(s.radiance.x as f64 * c / s.pdf as f64)
            }
            None => DVec3::ZERO,
        }
    });
    (m.x, se.x)
}

/// A disk of radius R seen from a point at height h below it and horizontal offset d, the
/// receiver parallel to the disk: `E = πL/2 · (1 − (h² + d² − R²)/√((h² + d² + R²)² − 4R²d²))`
/// (the form factor from a differential area to a parallel coaxial-offset disk; Howell's
/// catalogue, configuration B-13). The analytic `disk` has no tessellation error; the
/// `disk-mesh` light is a 256-segment fan inscribed in the circle: the missing slivers (area
/// `πR² − 128 R² sin(2π/256)`) can lower E by at most `L · ΔA · max(cos cos / r²) ≤ L · ΔA / h²`,
/// added to its tolerance.
#[test]
fn disk_light_off_axis() {
    use strata::light::LightSampling;
    let (r, h) = (1.0f64, 2.0f64);
    let missing = PI * r * r - 128.0 * r * r * (2.0 * PI / 256.0).sin();
    // Seed 7, fixed before the test was first run.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    for (kind, slack) in [("disk", 0.0), ("disk-mesh", missing / (h * h))] {
        let (geometry, light) =
            emitter(&format!("type = \"{kind}\"\ncenter = [0, 2, 0]\nradius = 1\nnormal = [0, -1, 0]"));
        for d in [0.0f64, 0.5, 1.0, 2.0, 4.0] {
            let s2 = h * h + d * d + r * r;
            let truth = PI / 2.0 * (1.0 - (h * h + d * d - r * r) / (s2 * s2 - 4.0 * r * r * d * d).sqrt());
            for strategy in [LightSampling::Area, LightSampling::SolidAngle] {
                let (est, se) = nee_irradiance(
                    &geometry,
                    &light,
                    DVec3::new(d, 0.0, 0.0),
                    DVec3::Y,
                    strategy,
                    200_000,
                    &mut rng,
                );
                println!("{kind} at offset {d}, {}: {est:.6} ± {se:.6}, closed form {truth:.6}", strategy);
                assert!(
                    est <= truth + 4.0 * se && est >= truth - 4.0 * se - slack,
                    "{kind} at offset {d}, {}: {est} ± {se}, closed form {truth} (tessellation slack {slack:.1e})",
                    strategy
                );
            }
        }
    }
}

/// `∫ max(0, ω·n) dω` over the cone of half-angle `a` whose axis is `theta` from the normal:
/// a midpoint quadrature in cone coordinates (β from the axis, γ around it), where
/// `ω·n = cos β cos θ − sin β cos γ sin θ`.
fn clipped_cone_cosine_integral(a: f64, theta: f64) -> f64 {
    let (nb, ng) = (1500, 3000);
    let mut sum = 0.0;
    for i in 0..nb {
        let b = a * (i as f64 + 0.5) / nb as f64;
        for j in 0..ng {
            let g = 2.0 * PI * (j as f64 + 0.5) / ng as f64;
            sum += (b.cos() * theta.cos() - b.sin() * g.cos() * theta.sin()).max(0.0) * b.sin();
        }
    }
    sum * (a / nb as f64) * (2.0 * PI / ng as f64)
}

/// A sphere light seen by surfaces whose horizon cuts the cone it subtends (the grazing range):
/// E is the cone's cosine integral clipped at the horizon (quadrature above; fully visible it
/// is `π sin²α cos θ`, checked too). The sphere is analytic: every direction of the cone
/// reaches it, so the truth here is the exact sphere.
#[test]
fn sphere_light_in_the_grazing_range() {
    use strata::light::LightSampling;
    let (geometry, light) = emitter("type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1");
    // Seed 11, fixed before the test was first run.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
    let dist = 3.0f64;
    let p = DVec3::new(0.0, 0.0, dist);
    let a = (1.0 / dist).asin();
    for theta_deg in [0.0f64, 60.0, 80.0, 90.0, 100.0, 105.0] {
        let theta = theta_deg.to_radians();
        // The normal at angle θ from the direction to the centre (−z), tilted towards +x.
        let normal = DVec3::new(theta.sin(), 0.0, -theta.cos());
        let truth = clipped_cone_cosine_integral(a, theta);
        if theta + a <= PI / 2.0 {
            assert!((truth - PI * a.sin().powi(2) * theta.cos()).abs() < 1e-5 * truth, "quadrature check");
        }
        let (est, se) =
            nee_irradiance(&geometry, &light, p, normal, LightSampling::SolidAngle, 200_000, &mut rng);
        assert_within_4_sigma(
            &format!("sphere light, normal {theta_deg}° from its centre"),
            (est, se),
            truth,
        );
    }
}

/// Inside a two-sided analytic sphere light every direction sees it: `E = π L` for any normal,
/// from any point inside (the sphere is sampled by area there, `d² / (A |cos θ_light|)`). And
/// outside, facing its centre, `E = π L (r/d)²` for near and far spheres, by cone and by area,
/// with the shadow ray of each sample traced (area samples on the far side are hidden).
#[test]
fn sphere_light_irradiance_inside_and_facing_it() {
    use strata::accel::{self, Backend};
    use strata::geometry::Ray;
    use strata::light::LightSampling;
    let text =
        "[camera]\nfrom = [0, 5, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.light]\nalbedo = [0, 0, 0]\n\
                emission = [1, 1, 1]\ntwo_sided = true\n[[shapes]]\nmaterial = \"light\"\ntype = \"sphere\"\n\
                center = [0, 0, 0]\nradius = 1\n";
    let scene =
        strata::scene::parse(text, std::path::Path::new("light.toml"), std::path::Path::new(".")).unwrap();
    let (geometry, light) = (scene.world.geometry, scene.world.lights.lights[0].clone());
    // Seed 5, fixed before the test was first run.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
    for backend in Backend::ALL {
        let accel = accel::build(backend, &geometry).unwrap();
        let mut irradiance = |p: DVec3, normal: DVec3, strategy| {
            let (m, se) = mean_and_error(100_000, || {
                let (u_tri, u) = (rng.random::<f32>(), Vec2::new(rng.random(), rng.random()));
                let Some(s) = light.sample(&geometry, p.as_vec3(), 0.0, strategy, u_tri, u) else {
                    return DVec3::ZERO;
                };
                let shadow =
                    Ray { o: p.as_vec3(), d: s.wi * s.dist, t_min: 0.0, t_max: 1.0 - 1e-4, time: 0.0 };
                if accel.occluded(&shadow) {
                    return DVec3::ZERO;
                }
                DVec3::splat(s.radiance.x as f64 * s.wi.as_dvec3().dot(normal).max(0.0) / s.pdf as f64)
            });
            (m.x, se.x)
        };
        for (p, normal) in [
            (DVec3::ZERO, DVec3::Y),
            (DVec3::new(0.3, -0.5, 0.2), DVec3::new(1.0, 1.0, 0.0).normalize()),
            (DVec3::new(0.0, 0.0, 0.9), DVec3::Z),
        ] {
            for strategy in [LightSampling::Area, LightSampling::SolidAngle] {
                let e = irradiance(p, normal, strategy);
                assert_within_4_sigma(&format!("{backend}: inside at {p}, {strategy}"), e, PI);
            }
        }
        for d in [1.5f64, 4.0, 50.0] {
            let p = DVec3::new(0.0, 0.0, d);
            for strategy in [LightSampling::Area, LightSampling::SolidAngle] {
                let e = irradiance(p, -DVec3::Z, strategy);
                assert_within_4_sigma(&format!("{backend}: facing at d = {d}, {strategy}"), e, PI / (d * d));
            }
        }
    }
}
