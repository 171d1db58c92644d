//! Several lights of very different power and size (issue 12, item 1): the light a shading
//! point samples is chosen by power or uniformly (`render.light_selection`), and MIS weighs a
//! BSDF-sampled hit on a light by that light's own selection probability. Both are checked
//! against numbers computed here, not by `strata::light`:
//!
//! - the selection: `LightSet::probabilities` against powers computed from the scene's own
//!   triangles (`π A L` per emitter, `4π I` per point light), and a χ² of `LightSet::choose`
//!   over (light, remapped-u decile) cells;
//! - the estimate: direct light on a white floor under two rectangles, a sphere and a point
//!   light, whose irradiance is the sum of their closed forms (Lambert's polygon formula for
//!   every emitting triangle that faces the point, `I cos θ / d²` for the point), for every
//!   estimator and every selection rule (power, uniform, the light tree);
//! - the light tree's choice: a χ² of `LightSet::choose` at fixed shading points against the
//!   probabilities `LightSet::pmf` gives (what MIS weighs with), which must also sum to 1; and
//!   on 64 point lights, the tree's estimate against the closed form, its variance against
//!   choosing by power, and `auto` choosing the tree from 16 lights on.

use std::f64::consts::PI;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use strata::accel::Backend;
use strata::integrator::IntegratorType;
use strata::light::{Light, LightSampling};
use strata::scene::LoadedScene as Scene;
use strata::stats::chi_square_sf;

use crate::util;

/// Rectangle A: 2 × 2 at y = 2, radiance 0.5 (power 2π); rectangle B: 0.1 × 0.1 at y = 2,
/// radiance 150 (power 1.5π); a sphere of radius 0.3 at y = 3, radiance 8 (power ≈ 8.8π);
/// a point light of intensity 0.2 at y = 1 (power 0.8π). Sizes span 400×, radiances 300×,
/// the powers 11× (by power the probabilities are 0.15, 0.11, 0.67, 0.06), and no light
/// dominates the irradiance at the test points. All emitters face the floor; none hides another from the test points
/// (checked in [`assert_unoccluded`]).
fn lights_toml() -> String {
    r#"
    [materials.a]
    albedo = [0, 0, 0]
    emission = [0.5, 0.5, 0.5]
    [materials.b]
    albedo = [0, 0, 0]
    emission = [150, 150, 150]
    [materials.c]
    albedo = [0, 0, 0]
    emission = [8, 8, 8]
    [[shapes]]
    type = "quad"
    material = "a"
    vertices = [[-2.5, 2, -1], [-0.5, 2, -1], [-0.5, 2, 1], [-2.5, 2, 1]]
    [[shapes]]
    type = "quad"
    material = "b"
    vertices = [[0.95, 2, 0.45], [1.05, 2, 0.45], [1.05, 2, 0.55], [0.95, 2, 0.55]]
    [[shapes]]
    type = "icosphere"
    material = "c"
    center = [0.5, 3, -1.5]
    radius = 0.3
    subdivisions = 2
    [[lights]]
    type = "point"
    position = [0.2, 1, 0.8]
    intensity = [0.2, 0.2, 0.2]
    "#
    .to_string()
}

/// The white floor (y = 0) under [`lights_toml`], lights chosen by `selection`.
fn scene_with(selection: &str) -> Scene {
    let text = format!(
        r#"
        [camera]
        from = [0, 5, 5]
        to = [0, 0, 0]
        fov = 40
        [render]
        integrator = "direct"
        light_selection = "{selection}"
        {}
        {}
        "#,
        util::WHITE_FLOOR,
        lights_toml()
    );
    util::parse_named(&text, "lights.toml")
}

/// The world triangles of an area light's object.
fn triangles(scene: &Scene, object: u32) -> Vec<[DVec3; 3]> {
    let mesh = &scene
        .world
        .geometry
        .meshes
        .get(scene.world.geometry.objects[object as usize].mesh_id().unwrap())
        .to_mesh();
    (0..mesh.len() as u32)
        .map(|prim| scene.world.geometry.world_triangle(object, prim, 0.0).map(|v| v.as_dvec3()))
        .collect()
}

/// Irradiance at `x` (normal `n`) from a polygon of radiance 1 wholly above `x`'s horizon
/// (Lambert 1760, in Arvo's form): `E = ½ Σ Θᵢ (Γᵢ · n)`.
fn polygon_irradiance(x: DVec3, n: DVec3, polygon: &[DVec3]) -> f64 {
    let mut sum = 0.0;
    for i in 0..polygon.len() {
        let a = (polygon[i] - x).normalize();
        let b = (polygon[(i + 1) % polygon.len()] - x).normalize();
        sum += a.dot(b).clamp(-1.0, 1.0).acos() * a.cross(b).normalize().dot(n);
    }
    0.5 * sum.abs()
}

/// Each light's irradiance at floor point `x` (normal +y), by its closed form: one-sided
/// emitters give the sum over their triangles whose front faces `x` (for a convex emitter these
/// are exactly the visible ones, and they do not overlap as seen from `x`).
fn irradiance_per_light(scene: &Scene, x: DVec3) -> Vec<f64> {
    scene
        .world
        .lights
        .lights
        .iter()
        .map(|light| match light {
            Light::Area(a) => {
                assert!(!a.two_sided);
                let e: f64 = triangles(scene, a.object)
                    .iter()
                    .filter(|t| (t[1] - t[0]).cross(t[2] - t[0]).dot(x - t[0]) > 0.0)
                    .map(|t| polygon_irradiance(x, DVec3::Y, t))
                    .sum();
                e * a.radiance.x as f64
            }
            Light::Point(p) => {
                assert!(p.cone.is_none());
                let d = p.position.as_dvec3() - x;
                p.intensity.x as f64 * (d.y / d.length()).max(0.0) / d.length_squared()
            }
            other => panic!("unexpected light {other:?}"),
        })
        .collect()
}

/// Asserts no emitter hides another from `x`: the rectangles lie in the plane y = 2, the sphere
/// above it and the point light below it, so only the rectangles can hide the sphere; the
/// sphere's bounding box, projected from `x` onto y = 2, must miss both rectangles.
fn assert_unoccluded(scene: &Scene, x: DVec3) {
    let rects: Vec<(DVec3, DVec3)> = scene
        .world
        .lights
        .lights
        .iter()
        .filter_map(|l| match l {
            Light::Area(a) if a.is_rectangle() => {
                let t = triangles(scene, a.object);
                let pts = t.iter().flatten();
                let lo = pts.clone().fold(DVec3::INFINITY, |m, p| m.min(*p));
                let hi = pts.fold(DVec3::NEG_INFINITY, |m, p| m.max(*p));
                assert!((lo.y - 2.0).abs() < 1e-6 && (hi.y - 2.0).abs() < 1e-6);
                Some((lo, hi))
            }
            _ => None,
        })
        .collect();
    assert_eq!(rects.len(), 2);
    let (c, r) = (DVec3::new(0.5, 3.0, -1.5), 0.3);
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    for corner in 0..8 {
        let pick = |bit: i32| if corner & (1 << bit) != 0 { r } else { -r };
        let q = c + DVec3::new(pick(0), pick(1), pick(2));
        assert!(q.y > 2.0);
        let on_plane = x + (q - x) * ((2.0 - x.y) / (q.y - x.y));
        (lo, hi) = (lo.min(on_plane), hi.max(on_plane));
    }
    for (a, b) in rects {
        let apart = hi.x < a.x || lo.x > b.x || hi.z < a.z || lo.z > b.z;
        assert!(apart, "the sphere may be hidden from {x} by the rectangle {a}..{b}");
    }
}

/// Selection probabilities computed here: `π A L` for one-sided emitters (A from the
/// triangles), `4π I` for point lights, normalised; or 1/N.
fn expected_probabilities(scene: &Scene, by_power: bool) -> Vec<f64> {
    let powers: Vec<f64> = scene
        .world
        .lights
        .lights
        .iter()
        .map(|light| match (by_power, light) {
            (false, _) => 1.0,
            (true, Light::Area(a)) => {
                let area: f64 = triangles(scene, a.object)
                    .iter()
                    .map(|t| 0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length())
                    .sum();
                PI * area * a.radiance.x as f64
            }
            (true, Light::Point(p)) => 4.0 * PI * p.intensity.x as f64,
            (true, other) => panic!("unexpected light {other:?}"),
        })
        .collect();
    let total: f64 = powers.iter().sum();
    powers.iter().map(|p| p / total).collect()
}

#[test]
fn light_selection_follows_power_or_is_uniform() {
    for (rule, by_power, seed) in [("power", true, 101u64), ("uniform", false, 102)] {
        // Seeds 101 and 102 were fixed before the test was first run.
        let scene = scene_with(rule);
        let lights = &scene.world.lights;
        let expected = expected_probabilities(&scene, by_power);
        assert_eq!(lights.lights.len(), 4);
        eprintln!("{rule}: probabilities {:?}, expected {expected:.5?}", lights.probabilities);
        for (p, e) in lights.probabilities.iter().zip(&expected) {
            assert!((*p as f64 - e).abs() <= 2e-6, "{rule}: {:?} vs {expected:?}", lights.probabilities);
        }
        // χ² of `choose` over (light, decile of the remapped u): each light with its
        // probability, and the remapped u uniform within it (it picks the triangle next).
        let (n, deciles) = (1_000_000usize, 10usize);
        let mut counts = vec![0u64; lights.lights.len() * deciles];
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        for _ in 0..n {
            let (i, p, u) = lights.choose(rng.random::<f32>(), glam::Vec3::ZERO, glam::Vec3::ZERO).unwrap();
            assert_eq!(p, lights.probabilities[i]);
            assert!((0.0..1.0).contains(&u), "remapped u {u}");
            counts[i * deciles + ((u * deciles as f32) as usize).min(deciles - 1)] += 1;
        }
        let mut chi2 = 0.0;
        for (cell, &o) in counts.iter().enumerate() {
            let e = n as f64 * expected[cell / deciles] / deciles as f64;
            chi2 += (o as f64 - e).powi(2) / e;
        }
        let dof = (counts.len() - 1) as f64;
        let p_value = chi_square_sf(chi2, dof);
        eprintln!("{rule}: χ² {chi2:.1} on {dof} dof, p = {p_value:.3}");
        // α = 0.01, Šidák-corrected over the two rules.
        assert!(p_value > 1.0 - 0.99f64.powf(0.5), "{rule}: χ² {chi2} on {dof} dof (p = {p_value:.2e})");
    }
}

#[test]
fn unequal_lights_sum_to_their_closed_forms_for_every_estimator_and_selection_rule() {
    let points = [DVec3::ZERO, DVec3::new(-1.0, 0.0, 0.5), DVec3::new(1.2, 0.0, 0.3)];
    // Seed 211 was fixed before the test was first run; every estimate uses it.
    let seed = 211;
    for rule in ["power", "uniform", "tree"] {
        let scene = scene_with(rule);
        for x in points {
            assert_unoccluded(&scene, x);
            let parts = irradiance_per_light(&scene, x);
            // A white Lambertian floor reflects E/π.
            let truth = parts.iter().sum::<f64>() / PI;
            for strategy in
                [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Bsdf, LightSampling::Mis]
            {
                let mut s = scene.clone();
                assert_eq!(s.settings.integrator, IntegratorType::Direct);
                s.settings.light_sampling = strategy;
                let renderer = util::renderer(&s, Backend::Embree);
                // BSDF sampling finds the 0.1 × 0.1 light rarely: more samples (σ/mean ≈ 2.5%).
                let n = if strategy == LightSampling::Bsdf { 400_000 } else { 100_000 };
                let est = util::estimate_at(&renderer, x.as_vec3(), n, seed);
                let z = (est.mean() - truth) / est.std_error();
                eprintln!(
                    "{rule} x {x}: {:<11} {:.5} vs {truth:.5} (z {z:+.2}, σ/mean {:.1e}; parts {:.4?})",
                    strategy,
                    est.mean(),
                    est.std_error() / truth,
                    parts.iter().map(|e| e / PI).collect::<Vec<_>>()
                );
                assert!(z.abs() < 4.0, "{rule}, {} at {x}: {} vs {truth} (z = {z:.2})", strategy, est.mean());
            }
        }
    }
}

#[test]
fn the_light_tree_chooses_with_the_probabilities_it_reports() {
    let scene = scene_with("tree");
    let lights = &scene.world.lights;
    assert_eq!(lights.selection(), strata::light::LightSelection::Tree);
    let n_lights = lights.lights.len();
    // Seed 103 was fixed before the test was first run.
    let mut rng = rand_pcg::Pcg64::seed_from_u64(103);
    let points = [(glam::Vec3::ZERO, glam::Vec3::Y), (glam::Vec3::new(1.2, 0.0, 0.3), glam::Vec3::Y)];
    let (n, deciles) = (400_000usize, 5usize);
    for (x, normal) in points {
        let pmf: Vec<f64> = (0..n_lights).map(|i| lights.pmf(i, x, normal) as f64).collect();
        let total: f64 = pmf.iter().sum();
        assert!((total - 1.0).abs() < 1e-5, "pmf at {x} sums to {total}: {pmf:?}");
        let mut counts = vec![0u64; n_lights * deciles];
        for _ in 0..n {
            let (i, p, u) = lights.choose(rng.random::<f32>(), x, normal).unwrap();
            assert!(
                ((p as f64) - pmf[i]).abs() <= 1e-6 * pmf[i].max(1e-3),
                "choose says {p}, pmf {}",
                pmf[i]
            );
            assert!((0.0..1.0).contains(&u), "remapped u {u}");
            counts[i * deciles + ((u * deciles as f32) as usize).min(deciles - 1)] += 1;
        }
        let mut chi2 = 0.0;
        let mut cells = 0;
        for (cell, &o) in counts.iter().enumerate() {
            let e = n as f64 * pmf[cell / deciles] / deciles as f64;
            if e > 0.0 {
                chi2 += (o as f64 - e).powi(2) / e;
                cells += 1;
            } else {
                assert_eq!(o, 0, "light {} chosen though its probability is 0", cell / deciles);
            }
        }
        let dof = (cells - 1) as f64;
        let p_value = chi_square_sf(chi2, dof);
        eprintln!("tree at {x}: pmf {pmf:.4?}, χ² {chi2:.1} on {dof} dof, p = {p_value:.3}");
        // α = 0.01, Šidák-corrected over the two points.
        assert!(p_value > 1.0 - 0.99f64.powf(0.5), "tree at {x}: χ² {chi2} on {dof} dof (p = {p_value:.2e})");
    }
}

/// 64 point lights of intensity 0.05 … 3.2 on an 8 × 8 grid 1.5 above the floor, 2 apart.
fn grid_lights(selection: &str) -> Scene {
    let mut lights = String::new();
    for k in 0..64 {
        let (i, j) = (k % 8, k / 8);
        let intensity = 0.05 * (1 + k) as f64;
        lights += &format!(
            "[[lights]]\ntype = \"point\"\nposition = [{}, 1.5, {}]\nintensity = [{intensity}, {intensity}, {intensity}]\n",
            -7.0 + 2.0 * i as f64,
            -7.0 + 2.0 * j as f64
        );
    }
    let selection =
        if selection.is_empty() { String::new() } else { format!("light_selection = \"{selection}\"") };
    let text = format!(
        r#"
        [camera]
        from = [0, 5, 5]
        to = [0, 0, 0]
        fov = 40
        [render]
        integrator = "direct"
        {selection}
        {}
        {lights}
        "#,
        util::WHITE_FLOOR
    );
    util::parse_named(&text, "grid.toml")
}

#[test]
fn on_many_lights_the_tree_is_unbiased_and_beats_choosing_by_power() {
    let x = DVec3::new(-5.2, 0.0, -4.7);
    // Closed form: Σ I cos θ / d² over the 64 point lights; the white floor reflects E/π.
    let truth: f64 = (0..64)
        .map(|k| {
            let (i, j) = (k % 8, k / 8);
            let d = DVec3::new(-7.0 + 2.0 * i as f64, 1.5, -7.0 + 2.0 * j as f64) - x;
            0.05 * (1 + k) as f64 * (d.y / d.length()) / d.length_squared()
        })
        .sum::<f64>()
        / PI;
    // Seed 307 was fixed before the test was first run.
    let mut std_errors = Vec::new();
    for rule in ["tree", "power"] {
        let scene = grid_lights(rule);
        let renderer = util::renderer(&scene, Backend::Embree);
        let est = util::estimate_at(&renderer, x.as_vec3(), 50_000, 307);
        let z = (est.mean() - truth) / est.std_error();
        eprintln!(
            "{rule}: {:.5} vs {truth:.5} (z {z:+.2}, σ/mean {:.2e})",
            est.mean(),
            est.std_error() / truth
        );
        assert!(z.abs() < 4.0, "{rule}: {} vs {truth} (z = {z:.2})", est.mean());
        std_errors.push(est.std_error());
    }
    // Near one corner of the grid, the tree picks the near lights; by power, the far bright
    // ones dominate. Measured when written: see the eprintln; asserted: at least 2× less σ.
    let ratio = std_errors[1] / std_errors[0];
    eprintln!("σ(power) / σ(tree) = {ratio:.2}");
    assert!(ratio > 2.0, "the tree's standard error is only {ratio:.2}× below power's");
}

#[test]
fn auto_chooses_the_light_tree_from_sixteen_finite_lights() {
    use strata::light::LightSelection;
    assert_eq!(LightSelection::AUTO_TREE_FROM, 16);
    assert_eq!(grid_lights("").world.lights.selection(), LightSelection::Tree);
    assert_eq!(scene_with("auto").world.lights.selection(), LightSelection::Power);
    let err = util::try_parse(
        &format!(
            "[camera]\nfrom = [0, 1, 1]\nto = [0, 0, 0]\nfov = 40\n[render]\nlight_selection = \"bvh\"\n{}",
            util::WHITE_FLOOR
        ),
        "bad.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("render.light_selection") && err.contains("tree"), "{err}");
}

/// An emissive disk (a fan of triangles, sampled triangle by triangle) and a small bright
/// rectangle over the floor: with the tree, the disk is a light per triangle.
fn disk_scene(selection: &str) -> Scene {
    let text = format!(
        r#"
        [camera]
        from = [0, 5, 5]
        to = [0, 0, 0]
        fov = 40
        [render]
        integrator = "direct"
        light_selection = "{selection}"
        [materials.disk]
        albedo = [0, 0, 0]
        emission = [2, 2, 2]
        [materials.b]
        albedo = [0, 0, 0]
        emission = [150, 150, 150]
        [[shapes]]
        type = "disk-mesh"
        material = "disk"
        center = [-0.5, 1.5, 0]
        radius = 0.8
        normal = [0, -1, 0]
        [[shapes]]
        type = "quad"
        material = "b"
        vertices = [[0.95, 2, 0.45], [1.05, 2, 0.45], [1.05, 2, 0.55], [0.95, 2, 0.55]]
        {}
        "#,
        util::WHITE_FLOOR
    );
    util::parse_named(&text, "disk.toml")
}

#[test]
fn with_the_tree_an_emissive_mesh_is_a_light_per_triangle_and_stays_unbiased() {
    let power = disk_scene("power");
    let tree = disk_scene("tree");
    let fan = power.world.lights.lights.iter().find_map(|l| match l {
        Light::Area(a) if !a.is_rectangle() => Some(a.object),
        _ => None,
    });
    let fan = fan.expect("the disk is a light");
    let fan_triangles = triangles(&power, fan).len();
    assert!(fan_triangles >= 32, "the disk has only {fan_triangles} triangles");
    assert_eq!(power.world.lights.lights.len(), 2);
    assert_eq!(tree.world.lights.lights.len(), fan_triangles + 1);
    // Every triangle of the disk is its own light, found from the hit primitive.
    for prim in [0, 7, fan_triangles as u32 - 1] {
        let i = tree.world.lights.light_of(fan, prim).unwrap();
        assert!(
            matches!(&tree.world.lights.lights[i], Light::Area(a) if a.single_triangle && a.object == fan)
        );
    }
    // Closed form (Lambert's formula per triangle, all facing the floor) for MIS and light
    // sampling alone. Seed 409 was fixed before the test was first run.
    for x in [DVec3::new(-0.3, 0.0, 0.2), DVec3::new(1.5, 0.0, -1.0)] {
        let mut truth = 0.0;
        for l in &power.world.lights.lights {
            let Light::Area(a) = l else { unreachable!() };
            let e: f64 = triangles(&power, a.object).iter().map(|t| polygon_irradiance(x, DVec3::Y, t)).sum();
            truth += e * a.radiance.x as f64 / PI;
        }
        for strategy in [LightSampling::SolidAngle, LightSampling::Mis] {
            let mut s = tree.clone();
            s.settings.light_sampling = strategy;
            let est = util::estimate_at(&util::renderer(&s, Backend::Embree), x.as_vec3(), 100_000, 409);
            let z = (est.mean() - truth) / est.std_error();
            eprintln!("tree, disk x {x}: {strategy:<11} {:.5} vs {truth:.5} (z {z:+.2})", est.mean());
            assert!(z.abs() < 4.0, "{strategy} at {x}: {} vs {truth} (z = {z:.2})", est.mean());
        }
    }
}
