//! Light transport: direct lighting against closed forms for every estimator, light-sampling
//! densities against χ², and agreement of all estimators on the Cornell box.

use glam::{DVec3, UVec2, Vec2, Vec3};
use strata::accel::Backend;
use strata::context::RenderContext;
use strata::film::Film;
use strata::geometry::Ray;
use strata::integrator::IntegratorType;
use strata::light::{Light, LightSampling};
use strata::render::Renderer;
use strata::sampling::{Estimator, Sampler, SamplerConfig, SamplerType};
use strata::scene::LoadedScene;
use strata::stats::{sidak_alpha, ChiSquareTest, Domain};

use crate::util;

const STRATEGIES: [LightSampling; 4] =
    [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Bsdf, LightSampling::Mis];

/// Irradiance at `x` (normal `n`) from a polygon of uniform radiance `l` (Lambert 1760; the
/// form in Arvo 1995, "Applications of irradiance tensors"): E = (L/2) Σ Θᵢ (Γᵢ · n).
fn polygon_irradiance(x: DVec3, n: DVec3, polygon: &[DVec3], l: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..polygon.len() {
        let a = (polygon[i] - x).normalize();
        let b = (polygon[(i + 1) % polygon.len()] - x).normalize();
        let theta = a.dot(b).clamp(-1.0, 1.0).acos();
        sum += theta * a.cross(b).normalize().dot(n);
    }
    0.5 * l * sum.abs()
}

/// The floor under a one-sided square light of half-size `a` at height `h` facing down,
/// radiance 1, and the light's polygon.
fn floor_and_light(a: f32, h: f32) -> (LoadedScene, Vec<DVec3>) {
    let scene = floor_under(&format!(
        "type = \"quad\"\nvertices = [[-{a}, {h}, -{a}], [{a}, {h}, -{a}], [{a}, {h}, {a}], [-{a}, {h}, {a}]]"
    ));
    let (a, h) = (a as f64, h as f64);
    let polygon =
        vec![DVec3::new(-a, h, -a), DVec3::new(a, h, -a), DVec3::new(a, h, a), DVec3::new(-a, h, a)];
    (scene, polygon)
}

/// The renderer of `scene` with the two-segment path tracer (direct light) and `strategy`.
fn direct(scene: &LoadedScene, strategy: LightSampling) -> Renderer {
    let mut s = scene.clone();
    s.settings.integrator = IntegratorType::Direct;
    s.settings.light_sampling = strategy;
    util::renderer(&s, Backend::Embree)
}

/// The renderer of `scene` with ambient occlusion of reach `distance`.
fn ambient_occlusion(scene: &LoadedScene, distance: f32) -> Renderer {
    let mut s = scene.clone();
    s.settings.integrator = IntegratorType::Ao;
    s.settings.ao_distance = distance;
    util::renderer(&s, Backend::Embree)
}

#[test]
fn direct_lighting_matches_lamberts_polygon_formula_for_every_estimator() {
    let (scene, polygon) = floor_and_light(0.5, 1.0);
    for x in [Vec3::ZERO, Vec3::new(0.8, 0.0, 0.3), Vec3::new(2.5, 0.0, -1.0)] {
        // Radiance of a white Lambertian floor: E/π.
        let truth = polygon_irradiance(x.as_dvec3(), DVec3::Y, &polygon, 1.0) / std::f64::consts::PI;
        for strategy in STRATEGIES {
            let est = util::estimate_at(&direct(&scene, strategy), x, 40_000, 3);
            let z = (est.mean() - truth) / est.std_error();
            eprintln!(
                "x {x}: {:<11} {:.5} vs {truth:.5}  (z {z:+.2}, σ {:.2e})",
                strategy,
                est.mean(),
                est.std_error()
            );
            assert!(z.abs() < 4.0, "{} at {x}: {} vs {truth} (z = {z})", strategy, est.mean());
        }
    }
}

#[test]
fn solid_angle_sampling_beats_area_sampling_near_a_large_light() {
    let (scene, _) = floor_and_light(2.0, 0.3);
    let var = |strategy| util::estimate_at(&direct(&scene, strategy), Vec3::ZERO, 20_000, 5).variance();
    let (area, solid) = (var(LightSampling::Area), var(LightSampling::SolidAngle));
    eprintln!(
        "variance near a large light: area {area:.3e}, solid angle {solid:.3e} (ratio {:.1})",
        area / solid
    );
    assert!(solid * 10.0 < area, "solid-angle sampling should be far better here: {solid} vs {area}");
}

#[test]
fn ambient_occlusion_under_a_square_is_one_minus_its_projected_solid_angle() {
    let (scene, polygon) = floor_and_light(0.5, 0.5);
    let ao = ambient_occlusion(&scene, f32::INFINITY);
    for x in [Vec3::ZERO, Vec3::new(0.6, 0.0, 0.0)] {
        // The open fraction is 1 − (1/π)·(projected solid angle) = 1 − E/π for L = 1.
        let truth = 1.0 - polygon_irradiance(x.as_dvec3(), DVec3::Y, &polygon, 1.0) / std::f64::consts::PI;
        let est = util::estimate_at(&ao, x, 40_000, 8);
        let z = (est.mean() - truth) / est.std_error();
        eprintln!("ao at {x}: {:.5} vs {truth:.5} (z {z:+.2})", est.mean());
        assert!(z.abs() < 4.0, "ao at {x}: {} vs {truth}", est.mean());
    }
    // A short reach sees nothing at height 0.5.
    let short = ambient_occlusion(&scene, 0.4);
    assert_eq!(util::estimate_at(&short, Vec3::ZERO, 1000, 9).mean(), 1.0);
}

/// χ² of `n` directions drawn by `sample` (from a fixed-seed independent sampler) against the
/// solid-angle density `pdf`, at α = 0.01 with a Šidák correction over the file's seven tests.
fn chi2_directions(
    name: &str,
    n: u32,
    seed: u64,
    mut sample: impl FnMut(&mut strata::sampling::SamplerKind) -> Option<Vec3>,
    pdf: impl Fn(DVec3) -> f64,
) -> strata::stats::ChiSquareOutcome {
    let mut sampler = SamplerConfig::new(SamplerType::Independent, 1, seed).build();
    let mut test = ChiSquareTest::new(Domain::Sphere, 41, 81);
    for i in 0..n {
        sampler.start_pixel_sample(UVec2::ZERO, i);
        match sample(&mut sampler) {
            Some(w) => test.add_direction(w.as_dvec3()),
            None => test.add_failure(),
        }
    }
    let outcome = test.run_spherical(pdf, sidak_alpha(0.01, 7));
    eprintln!("{name}: {outcome}");
    assert!(outcome.passed(), "{name}: {outcome}");
    outcome
}

/// χ² of a light's sampled directions from `p` against the density `AreaLight::pdf` reports.
fn chi2_light(name: &str, vertices: &str, p: Vec3, strategy: LightSampling) {
    let text = format!(
        r#"
        [camera]
        from = [0, 0, 5]
        to = [0, 0, 0]
        fov = 40
        [materials.light]
        albedo = [0, 0, 0]
        emission = [1, 1, 1]
        two_sided = true
        [[shapes]]
        type = "quad"
        material = "light"
        vertices = {vertices}
        "#
    );
    let scene = util::parse_named(&text, "chi2.toml").world;
    let ctx = RenderContext::new(scene.clone(), Backend::Embree).unwrap();
    let Light::Area(light) = &scene.lights.lights[0] else { panic!("not an area light") };
    let pdf = |d: DVec3| {
        let ray = Ray::new(p, d.as_vec3(), 0.0);
        ctx.intersect(&ray)
            .map(|h| light.pdf(&scene.geometry, p, 0.0, strategy, h.prim_id, ray.at(h.t)) as f64)
            .unwrap_or(0.0)
    };
    let sample = |s: &mut strata::sampling::SamplerKind| {
        let (u_tri, u) = (s.next_1d(), s.next_2d());
        light.sample(&scene.geometry, p, 0.0, strategy, u_tri, u).map(|l| l.wi)
    };
    let outcome = chi2_directions(name, 400_000, 17, sample, pdf);
    assert!((outcome.pdf_integral - 1.0).abs() < 0.01, "{name}: pdf integrates to {}", outcome.pdf_integral);
}

/// A 1 × 0.7 rectangle at y = 1, turned 30° about y (edges parallel to the χ² binning's
/// z axis would put the support's edge along a bin boundary).
const RECTANGLE: &str =
    "[[-0.2580, 1, -0.5031], [0.6080, 1, -0.0031], [0.2580, 1, 0.6031], [-0.6080, 1, 0.1031]]";
const PARALLELOGRAM: &str = "[[-0.5, 1, -0.3], [0.5, 1.2, -0.3], [0.9, 1.4, 0.4], [-0.1, 1.2, 0.4]]";

#[test]
fn chi2_rectangle_light_solid_angle() {
    chi2_light("rectangle, solid angle", RECTANGLE, Vec3::new(0.2, 0.0, 0.1), LightSampling::SolidAngle);
}

/// From 1 further below (distance spread 1.16 over the rectangle), solid-angle sampling samples
/// the rectangle uniformly by area (`light::area::AREA_SAMPLING_MAX_SPREAD`); from the point
/// above (spread 1.65) by its spherical rectangle.
#[test]
fn chi2_rectangle_light_solid_angle_from_afar() {
    chi2_light(
        "rectangle, solid angle, far",
        RECTANGLE,
        Vec3::new(0.2, -1.0, 0.1),
        LightSampling::SolidAngle,
    );
}

#[test]
fn chi2_rectangle_light_area() {
    chi2_light("rectangle, area", RECTANGLE, Vec3::new(0.2, 0.0, 0.1), LightSampling::Area);
}

#[test]
fn chi2_parallelogram_light_spherical_triangles() {
    chi2_light(
        "parallelogram, solid angle",
        PARALLELOGRAM,
        Vec3::new(-0.3, 0.2, 0.0),
        LightSampling::SolidAngle,
    );
}

#[test]
fn chi2_parallelogram_light_area() {
    chi2_light("parallelogram, area", PARALLELOGRAM, Vec3::new(-0.3, 0.2, 0.0), LightSampling::Area);
}

fn render_with(scene: &LoadedScene, strategy: LightSampling, spp: u32) -> Film {
    let mut s = scene.clone();
    s.settings.light_sampling = strategy;
    s.settings.film.spp = spp;
    s.settings.film.seed = 21;
    s.settings.film.sampler = SamplerType::Independent;
    util::render(&s, Backend::Embree)
}

/// Means and variances of the means over `k × k` pixel blocks, summed over channels.
fn blocks(film: &Film, k: u32) -> Vec<(f64, f64)> {
    let (bw, bh) = (film.width / k, film.height / k);
    let mut out = vec![(0.0, 0.0); (bw * bh) as usize];
    let n = (k * k) as f64;
    for y in 0..bh * k {
        for x in 0..bw * k {
            let p = film.pixel(x, y);
            let b = &mut out[((y / k) * bw + x / k) as usize];
            b.0 += p.mean().iter().sum::<f64>() / n;
            b.1 += p.mean_variance().iter().sum::<f64>() / (n * n);
        }
    }
    out
}

#[test]
fn every_estimator_converges_to_the_same_cornell_box() {
    // Each strategy alone and MIS estimate the same image: z-tests on 8×8-pixel blocks (BSDF
    // sampling of a small light is heavy-tailed, so single pixels at low spp have unreliable
    // variance estimates) and on the image mean.
    let mut scene = util::load("cornell-box");
    scene.set_resolution(64, 64);
    let reference = render_with(&scene, LightSampling::Mis, 128);
    let ref_blocks = blocks(&reference, 8);
    for strategy in [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Bsdf] {
        let film = render_with(&scene, strategy, 128);
        let b = blocks(&film, 8);
        let beyond =
            b.iter().zip(&ref_blocks).filter(|(a, r)| (a.0 - r.0).abs() > 4.0 * (a.1 + r.1).sqrt()).count();
        let share = beyond as f64 / b.len() as f64;
        let mean = |v: &[(f64, f64)]| {
            let n = v.len() as f64;
            (v.iter().map(|x| x.0).sum::<f64>() / n, v.iter().map(|x| x.1).sum::<f64>().sqrt() / n)
        };
        let ((ma, sa), (mb, sb)) = (mean(&b), mean(&ref_blocks));
        let z = (ma - mb) / (sa * sa + sb * sb).sqrt();
        eprintln!(
            "{}: {:.2}% of blocks beyond 4σ of MIS; means {ma:.5} vs {mb:.5} (z {z:+.2})",
            strategy,
            100.0 * share
        );
        assert!(share <= 0.02, "{}: {share}", strategy);
        assert!(z.abs() < 4.0, "{}: image mean {ma} vs {mb}", strategy);
    }
}

#[test]
fn light_samples_are_stratified_by_the_sampler() {
    // Direct light at one point with 64 stratified samples beats 64 independent ones.
    let (scene, _) = floor_and_light(1.0, 0.5);
    let renderer = direct(&scene, LightSampling::SolidAngle);
    let (integrator, ctx) = (renderer.integrator(), renderer.context());
    let o = Vec3::new(0.0, 0.05, 0.01);
    let ray = Ray::new(o, (Vec3::ZERO - o).normalize(), 0.0);
    let spread = |kind: SamplerType| {
        let mut errors = Estimator::<f64>::new();
        for seed in 0..200 {
            let mut sampler = SamplerConfig::new(kind, 64, seed).build();
            let mut est = Estimator::<f64>::new();
            for i in 0..64 {
                sampler.start_pixel_sample(UVec2::ZERO, i);
                let _ = sampler.next_2d();
                est.add(integrator.li(ray, ctx, &mut sampler).radiance.x as f64);
            }
            errors.add(est.mean());
        }
        errors.variance()
    };
    let (independent, sobol) =
        renderer.install(|| (spread(SamplerType::Independent), spread(SamplerType::Sobol)));
    eprintln!("variance of a 64-sample estimate: independent {independent:.3e}, sobol {sobol:.3e}");
    assert!(sobol * 4.0 < independent, "stratification did not help: {sobol} vs {independent}");
    let _ = Vec2::ZERO;
}

/// The floor and `lights` (TOML `[[lights]]` tables); no emissive shapes.
fn floor_with(lights: &str) -> LoadedScene {
    util::floor_scene(lights)
}

/// Asserts every estimator gives `truth` for the radiance leaving the floor at `x`: within 4σ
/// plus `rel · truth` (for tessellation, or exactly for delta lights, whose estimators have no
/// variance), from `samples` samples with `seed`.
fn check_strategies(scene: &LoadedScene, x: Vec3, truth: f64, rel: f64, samples: u32, seed: u64, name: &str) {
    for strategy in STRATEGIES {
        let est = util::estimate_at(&direct(scene, strategy), x, samples, seed);
        let err = (est.mean() - truth).abs();
        eprintln!(
            "{name} at {x}: {:<11} {:.6} vs {truth:.6} (σ {:.2e})",
            strategy,
            est.mean(),
            est.std_error()
        );
        assert!(
            err <= 4.0 * est.std_error() + rel * truth.abs(),
            "{name}, {}: {} vs {truth}",
            strategy,
            est.mean()
        );
    }
}

/// [`check_strategies`] for lights without tessellation error.
fn assert_all_strategies(scene: &LoadedScene, x: Vec3, truth: f64, name: &str) {
    check_strategies(scene, x, truth, 1e-5, 20_000, 31, name);
}

#[test]
fn point_and_spot_lights_follow_the_inverse_square_law() {
    use std::f64::consts::PI;
    let scene = floor_with("[[lights]]\ntype = \"point\"\nposition = [0.5, 2, 0]\nintensity = [3, 3, 3]");
    for x in [Vec3::ZERO, Vec3::new(-1.0, 0.0, 1.0)] {
        let d = Vec3::new(0.5, 2.0, 0.0) - x;
        let truth = 3.0 * (d.y / d.length()) as f64 / d.length_squared() as f64 / PI;
        assert_all_strategies(&scene, x, truth, "point");
    }
    let spot = floor_with(
        "[[lights]]\ntype = \"spot\"\nposition = [0, 2, 0]\nto = [0, 0, 0]\nintensity = [3, 3, 3]\ninner_angle = 20\nouter_angle = 30",
    );
    assert_all_strategies(
        &spot,
        Vec3::new(0.3, 0.0, 0.0),
        3.0 * (2.0 / 4.09f64.sqrt()) / 4.09 / PI,
        "spot inside",
    );
    assert_all_strategies(&spot, Vec3::new(1.5, 0.0, 0.0), 0.0, "spot outside");
}

#[test]
fn directional_and_sun_lights_give_their_irradiance() {
    use std::f64::consts::PI;
    let tilt = 30f32.to_radians();
    let dir = format!("[{}, {}, 0]", tilt.sin(), -tilt.cos());
    let directional =
        floor_with(&format!("[[lights]]\ntype = \"directional\"\ndirection = {dir}\nirradiance = [2, 2, 2]"));
    assert_all_strategies(&directional, Vec3::ZERO, 2.0 * (tilt.cos() as f64) / PI, "directional");
    // A sun straight overhead: its irradiance at normal incidence is the given one.
    let sun =
        floor_with("[[lights]]\ntype = \"sun\"\ndirection = [0, -1, 0]\nirradiance = [2, 2, 2]\nangle = 20");
    assert_all_strategies(&sun, Vec3::ZERO, 2.0 / PI, "sun");
}

#[test]
fn constant_environment_lights_the_floor_with_pi_l() {
    // E = π L over the open hemisphere, so a white floor reflects exactly L.
    let scene = floor_with("[[lights]]\ntype = \"environment\"\nradiance = [0.7, 0.7, 0.7]");
    assert_all_strategies(&scene, Vec3::ZERO, 0.7, "constant environment");
}

/// A small lat-long map with structure: a bright band, a hot spot, and a dark half.
fn test_sky() -> strata::image_io::Image {
    let (w, h) = (24u32, 12u32);
    let mut img = strata::image_io::Image::rgb(w, h);
    for y in 0..h {
        for x in 0..w {
            let mut v = if y < h / 2 { 1.0 + 0.5 * (x as f32 / w as f32) } else { 0.05 };
            if (x, y) == (5, 3) {
                v = 40.0;
            }
            let i = ((y * w + x) * 3) as usize;
            img.pixels[i..i + 3].copy_from_slice(&[v, v, v]);
        }
    }
    img
}

#[test]
fn environment_map_sampling_matches_its_pdf_and_its_irradiance() {
    use strata::light::environment::uv_to_direction;
    use strata::light::EnvironmentLight;
    let sky = test_sky();
    let env = EnvironmentLight::from_image(&sky, Vec3::ONE).unwrap();
    // χ² of the sampled directions against the density.
    let sample = |s: &mut strata::sampling::SamplerKind| env.sample(s.next_2d()).map(|l| l.wi);
    chi2_directions("environment map", 400_000, 41, sample, |d| env.pdf(d.as_vec3()) as f64);
    // Irradiance on an upward floor by quadrature over the texels (each constant).
    let (w, h) = (sky.width as usize, sky.height as usize);
    let k = 32;
    let mut irradiance = 0.0f64;
    for ty in 0..h * k {
        for tx in 0..w * k {
            let uv = Vec2::new((tx as f32 + 0.5) / (w * k) as f32, (ty as f32 + 0.5) / (h * k) as f32);
            let d = uv_to_direction(uv);
            let sin = (std::f32::consts::PI * uv.y).sin() as f64;
            let domega = 2.0 * std::f64::consts::PI * std::f64::consts::PI * sin / ((w * k * h * k) as f64);
            irradiance += env.emitted(d).x as f64 * (d.y.max(0.0) as f64) * domega;
        }
    }
    let dir = std::env::temp_dir().join(format!("strata-sky-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("sky.exr");
    strata::image_io::write_image(&file, &sky).unwrap();
    let scene = floor_with(&format!("[[lights]]\ntype = \"environment\"\nfile = \"{}\"", file.display()));
    assert_all_strategies(&scene, Vec3::ZERO, irradiance / std::f64::consts::PI, "environment map");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The floor under one emissive `shape` (TOML table body, material `light`) of radiance 1.
fn floor_under(shape: &str) -> LoadedScene {
    util::floor_scene(&format!("[[shapes]]\nmaterial = \"light\"\n{shape}"))
}

/// [`check_strategies`] allowing a relative tessellation error `tess`.
fn assert_all_strategies_within(scene: &LoadedScene, x: Vec3, truth: f64, tess: f64, name: &str) {
    check_strategies(scene, x, truth, tess, 40_000, 37, name);
}

#[test]
fn disk_light_on_its_axis() {
    // E = π L R² / (h² + R²) on the axis; the floor reflects E/π. The analytic disk has no
    // tessellation error (the 10⁻⁵ floor of the tessellation-free lights); the `disk-mesh`
    // 256-gon has 1.0e-4 less area than its circle.
    let disk = "center = [0, 1, 0]\nnormal = [0, -1, 0]\nradius = 0.7";
    let truth = 0.49 / (1.0 + 0.49);
    let scene = floor_under(&format!("type = \"disk\"\n{disk}"));
    check_strategies(&scene, Vec3::ZERO, truth, 1e-5, 40_000, 37, "disk light");
    let scene = floor_under(&format!("type = \"disk-mesh\"\n{disk}"));
    assert_all_strategies_within(&scene, Vec3::ZERO, truth, 2e-4, "disk-mesh light");
}

#[test]
fn sphere_light_gives_pi_l_sin2_alpha_cos_theta() {
    // A sphere of radius R at distance D, straight above: E = π L (R/D)², radiance L (R/D)².
    // The sphere is analytic and its cone and area densities exact: no tessellation slack
    // (it was 3·10⁻⁴ for the level-6 icosphere this test used before).
    let scene = floor_under("type = \"sphere\"\ncenter = [0, 2, 0]\nradius = 0.5");
    assert_all_strategies(&scene, Vec3::ZERO, 0.0625, "sphere light");
    // Off to the side the sphere is seen at θ from the normal: E = π L sin²α cos θ.
    let x = Vec3::new(1.5, 0.0, 0.0);
    let d = (Vec3::new(0.0, 2.0, 0.0) - x).length() as f64;
    let truth = (0.5 / d).powi(2) * (2.0 / d);
    assert_all_strategies(&scene, x, truth, "sphere light, oblique");
    // The same sphere as a level-6 icosphere, sampled by its circumscribed cone, still agrees
    // within its tessellation slack.
    let ico = floor_under("type = \"icosphere\"\ncenter = [0, 2, 0]\nradius = 0.5\nsubdivisions = 6");
    assert_all_strategies_within(&ico, Vec3::ZERO, 0.0625, 3e-4, "icosphere light");
}

#[test]
fn veach_scene_every_strategy_agrees_and_mis_has_the_least_variance() {
    // scenes/mis: glossy plates of four roughnesses under four spheres of four sizes, with the
    // extremes narrowed (roughness 0.25–0.6 instead of 0.08–0.5, radii 0.3–0.7 instead of
    // 0.05–1): at the shipped extremes one strategy alone finds some highlights with a
    // probability so small that at any affordable sample count its sample mean and variance
    // are both near zero there, and no z-test can be valid. MIS, by design, has no such
    // regions. The z-tests use 8×8-pixel blocks at 1024 spp.
    let path = util::scene_path("mis");
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in [("0.08", "0.25"), ("0.15", "0.35"), ("0.3", "0.45"), ("0.5", "0.6")] {
        text = text.replace(&format!("roughness = {from}\n"), &format!("roughness = {to}\n"));
    }
    // Equal power: radiance 0.25 / r².
    for (radius, emission, new_radius) in
        [("0.05", "100", 0.3f32), ("0.15", "11.11", 0.4), ("0.4", "1.562", 0.5), ("1.0", "0.25", 0.7)]
    {
        let e = 0.25 / (new_radius * new_radius);
        text = text.replace(&format!("radius = {radius}\n"), &format!("radius = {new_radius}\n"));
        text = text.replace(
            &format!("emission = [{emission}, {emission}, {emission}]"),
            &format!("emission = [{e}, {e}, {e}]"),
        );
    }
    assert_eq!(text.matches("radius = 0.").count() + text.matches("radius = 1").count(), 4);
    let mut scene = strata::scene::parse(&text, &path, path.parent().unwrap()).unwrap();
    scene.set_resolution(96, 64);
    let reference = render_with(&scene, LightSampling::Mis, 1024);
    let ref_blocks = blocks(&reference, 8);
    let total_variance =
        |film: &Film| -> f64 { film.pixels.iter().map(|p| p.variance().iter().sum::<f64>()).sum() };
    let mis = total_variance(&render_with(&scene, LightSampling::Mis, 64));
    for strategy in [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Bsdf] {
        let film = render_with(&scene, strategy, 1024);
        let b = blocks(&film, 8);
        let beyond =
            b.iter().zip(&ref_blocks).filter(|(a, r)| (a.0 - r.0).abs() > 4.0 * (a.1 + r.1).sqrt()).count();
        let share = beyond as f64 / b.len() as f64;
        let v = total_variance(&render_with(&scene, strategy, 64));
        eprintln!(
            "{}: {:.1}% of blocks beyond 4σ of MIS; total variance {v:.3e} vs MIS {mis:.3e} ({:.1}×)",
            strategy,
            100.0 * share,
            v / mis
        );
        assert!(share <= 0.02, "{}: {share}", strategy);
        assert!(v > 1.5 * mis, "{}: variance {v} not above MIS's {mis}", strategy);
    }
}

#[test]
fn veach_scene_as_shipped_mis_has_the_least_error() {
    // scenes/mis as shipped (roughness 0.08–0.5, radii 0.05–1) at 96 × 64: no per-block z-test
    // is valid here (see the test above), so the claims are the documented ones, pooled over
    // seeds 1..=4 (fixed before any was run): each strategy alone has a larger RMSE against a
    // 1024-spp MIS reference (seed 99) at 16 spp than MIS, the pooled ratio beyond 1 + 4
    // standard errors (delta method over the seeds). The total per-pixel variance ratio is only
    // printed: on the shipped extremes it is carried by rare huge samples (area sampling of the
    // 0.05 sphere on the sharpest plate), so four seeds' variance estimates spread too widely for
    // a 4σ claim (area measured 9.9 ± 3.1); the narrowed test above asserts the ordering.
    let mut scene = util::load("mis");
    scene.set_resolution(96, 64);
    let render = |strategy, spp, seed| {
        let mut s = scene.clone();
        s.settings.light_sampling = strategy;
        (s.settings.film.spp, s.settings.film.seed) = (spp, seed);
        s.settings.film.sampler = SamplerType::Independent;
        util::render(&s, Backend::Embree)
    };
    let reference = render(LightSampling::Mis, 1024, 99);
    let mse = |film: &Film| -> f64 {
        let sq: f64 = film
            .pixels
            .iter()
            .zip(&reference.pixels)
            .map(|(a, b)| (0..3).map(|c| (a.mean()[c] - b.mean()[c]).powi(2)).sum::<f64>())
            .sum();
        sq / (3 * film.pixels.len()) as f64
    };
    let variance =
        |film: &Film| -> f64 { film.pixels.iter().map(|p| p.variance().iter().sum::<f64>()).sum() };
    let seeds = [1u64, 2, 3, 4];
    let figures = |strategy| -> Vec<(f64, f64)> {
        seeds
            .iter()
            .map(|&seed| {
                let film = render(strategy, 16, seed);
                (mse(&film), variance(&film))
            })
            .collect()
    };
    let mis = figures(LightSampling::Mis);
    for strategy in [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Bsdf] {
        let other = figures(strategy);
        let pair = |k: usize| -> Vec<(f64, f64)> {
            other.iter().zip(&mis).map(|(o, m)| if k == 0 { (o.0, m.0) } else { (o.1, m.1) }).collect()
        };
        let (q, se_q) = util::pooled_ratio(&pair(0));
        let (rmse, se_rmse) = (q.sqrt(), se_q / (2.0 * q.sqrt()));
        let (var, se_var) = util::pooled_ratio(&pair(1));
        let rmse_mis = (mis.iter().map(|m| m.0).sum::<f64>() / mis.len() as f64).sqrt();
        eprintln!(
            "{strategy} as shipped: RMSE {:.4} vs MIS {rmse_mis:.4}: ratio {rmse:.2} ± {se_rmse:.2}; \
             total variance ratio {var:.2} ± {se_var:.2}",
            rmse * rmse_mis
        );
        assert!(rmse > 1.0 + 4.0 * se_rmse, "{strategy}: RMSE ratio {rmse} ± {se_rmse}");
    }
}

#[test]
fn line_light_matches_its_line_integral() {
    // A thin emissive tube (radius r ≪ distance) along x at height 1: each length element
    // shows a projected width 2r·sin ψ, so E = ∫ L 2r sin ψ cos θ / d² dl, here by quadrature.
    // Tessellation (64 facets) and thickness errors are below 1e-3.
    let r = 0.005f64;
    let scene = floor_under(&format!("type = \"tube\"\nfrom = [-1, 1, 0]\nto = [1, 1, 0]\nradius = {r}"));
    let x = DVec3::new(0.3, 0.0, 0.2);
    let n = 20_000;
    let mut e = 0.0;
    for i in 0..n {
        let l = -1.0 + 2.0 * (i as f64 + 0.5) / n as f64;
        let to_x = x - DVec3::new(l, 1.0, 0.0);
        let d2 = to_x.length_squared();
        let w = to_x / d2.sqrt();
        let sin_psi = w.cross(DVec3::X).length();
        e += 2.0 * r * sin_psi * (-w.y) / d2 * (2.0 / n as f64);
    }
    assert_all_strategies_within(&scene, x.as_vec3(), e / std::f64::consts::PI, 1e-3, "line light");
}

#[test]
fn chi2_sun_cone() {
    use strata::light::DistantLight;
    let sun = DistantLight::new(Vec3::new(0.3, 1.0, -0.2), Vec3::ONE, 12f32.to_radians());
    let sample = |s: &mut strata::sampling::SamplerKind| sun.sample(s.next_2d()).map(|l| l.wi);
    chi2_directions("sun cone", 200_000, 43, sample, |d| sun.pdf(d.as_vec3()) as f64);
}

#[test]
fn clamping_bounds_every_sample_and_is_off_by_default() {
    let mut scene = util::load("cornell-box");
    assert_eq!(scene.settings.clamp, None, "clamping must be off unless asked for");
    scene.set_resolution(32, 32);
    let free = render_with(&scene, LightSampling::Mis, 16);
    scene.settings.clamp = Some(0.5);
    let clamped = render_with(&scene, LightSampling::Mis, 16);
    let max = clamped.pixels.iter().flat_map(|p| p.mean()).fold(0.0f64, f64::max);
    assert!(max <= 0.5 + 1e-6, "a pixel mean exceeds the clamp: {max}");
    assert!(clamped.mean().0 < free.mean().0, "clamping should remove energy here");
}

#[test]
fn sphere_lights_are_sampled_by_their_cone() {
    // Cone sampling (solid angle) of a sphere light beats area sampling of its surface, which
    // wastes the far half.
    let scene = floor_under("type = \"sphere\"\ncenter = [0, 2, 0]\nradius = 0.5");
    let var = |strategy| {
        util::estimate_at(&direct(&scene, strategy), Vec3::new(0.7, 0.0, 0.0), 20_000, 5).variance()
    };
    let (area, cone) = (var(LightSampling::Area), var(LightSampling::SolidAngle));
    eprintln!("sphere light variance: area {area:.3e}, cone {cone:.3e} (ratio {:.0})", area / cone);
    assert!(cone * 100.0 < area, "cone sampling should be far better: {cone} vs {area}");
}

/// The six walls of the cube `[−h, h]³`, each a `quad` shape of material `glow`, as scene text.
fn glowing_cube_walls(h: i32) -> String {
    let (m, n) = (-h, h);
    [
        [[m, m, m], [n, m, m], [n, n, m], [m, n, m]],
        [[m, m, n], [n, m, n], [n, n, n], [m, n, n]],
        [[m, m, m], [m, n, m], [m, n, n], [m, m, n]],
        [[n, m, m], [n, n, m], [n, n, n], [n, m, n]],
        [[m, m, m], [n, m, m], [n, m, n], [m, m, n]],
        [[m, n, m], [n, n, m], [n, n, n], [m, n, n]],
    ]
    .iter()
    .map(|v| format!("[[shapes]]\ntype = \"quad\"\nmaterial = \"glow\"\nvertices = {v:?}\n"))
    .collect()
}

/// Inside a closed box whose every wall emits `Le = 1` (both sides) and reflects diffusely with
/// albedo ρ, the radiance along any ray of a path of at most `D` segments is the geometric sum
/// `Σ_{k<D} ρ^k = (1 − ρ^D)/(1 − ρ)`: each bounce sees the previous order's uniform radiance.
/// Russian roulette must leave that mean where it is wherever it starts (`rr_depth` 2: from the
/// first bounce; 9: never, for D = 8), and from segment 2 on it must actually end paths, which
/// shows as a larger variance than without it. Seed 47, 20 000 one-path estimates each, z < 4.
#[test]
fn russian_roulette_is_unbiased_wherever_it_starts() {
    let (rho, depth) = (0.6f64, 8u32);
    let mut text = String::from(
        "[camera]\nfrom = [0, 0, 0]\nto = [0, 0, -1]\nfov = 40\n[render]\nmax_depth = 8\n\
         [materials.glow]\nalbedo = [0.6, 0.6, 0.6]\nemission = [1, 1, 1]\ntwo_sided = true\n",
    );
    text += &glowing_cube_walls(1);
    let truth = (1.0 - rho.powi(depth as i32)) / (1.0 - rho);
    let mut variances = Vec::new();
    for rr_depth in [2, 4, 6, 9] {
        let mut scene = util::parse(&text);
        scene.settings.rr_depth = rr_depth;
        let renderer = util::renderer(&scene, Backend::Embree);
        let est = renderer.install(|| {
            let (integrator, ctx) = (renderer.integrator(), renderer.context());
            let mut sampler = SamplerConfig::new(SamplerType::Independent, 20_000, 47).build();
            let mut est = Estimator::<f64>::new();
            let o = Vec3::new(0.1, -0.2, 0.3);
            for i in 0..20_000 {
                sampler.start_pixel_sample(UVec2::ZERO, i);
                let d = Vec3::new(0.3, 0.5, -1.0).normalize();
                est.add(integrator.li(Ray::new(o, d, 0.0), ctx, &mut sampler).radiance.x as f64);
            }
            est
        });
        let z = (est.mean() - truth) / est.std_error();
        eprintln!(
            "rr_depth {rr_depth}: {:.5} ± {:.5} vs {truth:.5} (z {z:+.2})",
            est.mean(),
            est.std_error()
        );
        assert!(z.abs() < 4.0, "rr_depth {rr_depth}: {} vs {truth}", est.mean());
        variances.push(est.variance());
    }
    assert!(variances[0] > 4.0 * variances[3], "roulette from segment 2 ended no paths: {variances:?}");
}

/// A smooth glass sphere (η 1.5) in a box whose black walls emit 1: every path that leaves the
/// sphere finds the walls, and each specular bounce's weight `f·|cos|/pdf` is 1 for a reflection
/// and 1/η'² for a refraction, so every camera path's estimate is exactly 1 (`η²·η⁻²`) — when
/// Russian roulette judges the throughput with the `1/η'²` divided back out (pbrt-v4's
/// `etaScale`). Judged on the raw throughput, a path inside the glass (throughput 1/2.25)
/// would survive with probability 0.44 and come out as 2.25 or 0. Roulette from segment 2,
/// 20 000 camera rays over the sphere and around it, seed 61: each estimate within 1e-3 of 1.
#[test]
fn russian_roulette_sees_through_glass() {
    let mut text = String::from(
        "[camera]\nfrom = [0, 0, 0]\nto = [0, 0, -1]\nfov = 40\n[render]\nmax_depth = 1024\n\
         [materials.glow]\nalbedo = [0, 0, 0]\nemission = [1, 1, 1]\ntwo_sided = true\n\
         [materials.glass]\ntype = \"dielectric\"\nior = 1.5\n\
         [[shapes]]\ntype = \"sphere\"\nmaterial = \"glass\"\nradius = 1\n",
    );
    text += &glowing_cube_walls(2);
    let mut scene = util::parse(&text);
    scene.settings.rr_depth = 2;
    let renderer = util::renderer(&scene, Backend::Embree);
    let (mut outliers, mut through_glass) = (Vec::new(), 0);
    renderer.install(|| {
        let (integrator, ctx) = (renderer.integrator(), renderer.context());
        let mut sampler = SamplerConfig::new(SamplerType::Independent, 20_000, 61).build();
        let o = Vec3::new(0.1, -0.2, 1.8);
        for i in 0..20_000u32 {
            sampler.start_pixel_sample(UVec2::ZERO, i);
            // Aim at a 100 × 200 grid over [−1.2, 1.2]² in the sphere's plane z = 0.
            let target =
                Vec3::new((i % 100) as f32 / 99.0 * 2.4 - 1.2, (i / 100) as f32 / 199.0 * 2.4 - 1.2, 0.0);
            let d = (target - o).normalize();
            let b = o.dot(d);
            through_glass += u32::from(b * b - (o.length_squared() - 1.0) > 0.0);
            let l = integrator.li(Ray::new(o, d, 0.0), ctx, &mut sampler).radiance.x;
            if (l - 1.0).abs() > 1e-3 {
                outliers.push((i, l));
            }
        }
    });
    eprintln!("{through_glass} of 20000 rays hit the glass; {} estimates off 1", outliers.len());
    assert!(through_glass > 10_000, "the rays must mostly meet the sphere: {through_glass}");
    assert!(
        outliers.is_empty(),
        "{} estimates off 1, first {:?}",
        outliers.len(),
        &outliers[..outliers.len().min(8)]
    );
}
