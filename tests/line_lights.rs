//! Capsule segments and line lights (issue 14 stage 2): the A/B contract on random rays, the
//! shared hit semantics (`geometry::segment`), rays from inside; the line light's estimators
//! against the closed-form irradiance of a segment on both backends, χ² of its sampled
//! directions, and the variance of length vs angle sampling near and far (`light::line`).

use glam::{Affine3A, DVec3, Quat, UVec2, Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::util;
use strata::accel::{self, Backend};
use strata::context::RenderContext;
use strata::geometry::{
    shapes, Geometry, InstanceMotion, Object, Placement, QuatDecomposition, Ray, Segments, TimeRange,
};
use strata::integrator::IntegratorType;
use strata::light::{Light, LightSampling};
use strata::render::Renderer;
use strata::sampling::{Sampler, SamplerConfig, SamplerType};
use strata::scene::LoadedScene;
use strata::stats::{sidak_alpha, ChiSquareTest, Domain};

/// Segments in every placement both backends support, beside one triangle mesh: 200 random
/// thin capsules (radii 0.01–0.1), one moving over three time steps, one existing only in
/// `[0.3, 0.7)`, a quaternion-keyed instance, a matrix-keyed (translating) instance.
fn segment_zoo() -> Geometry {
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let random: Vec<(Vec3, Vec3, f32)> = (0..200)
        .map(|_| {
            let a = Vec3::new(
                rng.random_range(-4.0..4.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-6.0..-2.0),
            );
            let d = util::direction(&mut rng) * rng.random_range(0.1..1.5);
            (a, a + d, rng.random_range(0.01..0.1))
        })
        .collect();
    let step = |a: Vec3, b: Vec3, r: f32| vec![a.extend(r), b.extend(r)];
    let moving = Segments {
        steps: vec![
            step(Vec3::new(-2.0, 0.0, -4.0), Vec3::new(-1.0, 0.5, -4.0), 0.2),
            step(Vec3::new(-1.5, 0.5, -4.0), Vec3::new(-0.5, 1.0, -4.5), 0.2),
            step(Vec3::new(-1.0, 0.0, -4.5), Vec3::new(0.0, -0.5, -3.5), 0.2),
        ],
    };
    let unit = Segments::one(Vec3::new(-0.5, 0.0, 0.0), Vec3::new(0.5, 0.0, 0.0), 0.25);
    let segments = vec![
        Segments::new(&random),
        moving,
        Segments::one(Vec3::new(2.0, -2.0, -3.0), Vec3::new(2.5, -1.0, -3.5), 0.4),
        unit,
    ];
    let spin = vec![
        QuatDecomposition::from_trs(Vec3::new(2.5, 1.5, -4.0), Quat::IDENTITY, Vec3::splat(0.5)),
        QuatDecomposition::from_trs(Vec3::new(2.0, 1.0, -4.5), Quat::from_rotation_z(2.0), Vec3::splat(1.5)),
    ];
    let matrices = vec![
        Affine3A::from_translation(Vec3::new(-3.0, 2.0, -5.0)),
        Affine3A::from_translation(Vec3::new(-2.5, 2.5, -4.0)),
    ];
    let objects = vec![
        Object::segments(0, Placement::World, TimeRange::FULL),
        Object::segments(1, Placement::World, TimeRange::FULL),
        Object::segments(2, Placement::World, TimeRange::new(0.3, 0.7).unwrap()),
        Object::segments(
            3,
            Placement::Instance(Box::new(InstanceMotion::Quaternions(spin))),
            TimeRange::FULL,
        ),
        Object::segments(
            3,
            Placement::Instance(Box::new(InstanceMotion::Matrices(matrices))),
            TimeRange::FULL,
        ),
        Object::mesh(0, Placement::World, TimeRange::FULL),
    ];
    let mut ico = shapes::sphere(Vec3::new(3.0, -1.0, -3.5), 0.5, 3);
    ico.normals = None;
    Geometry { meshes: vec![ico].into(), segments, objects, ..Default::default() }
}

#[test]
fn backends_agree_on_random_rays_at_segments() {
    // Seed 7, as for the triangle and sphere tests, fixed before the first run; their bounds.
    util::ab_agreement(&segment_zoo(), 7, 100_000, true).assert_within_bounds("segments");
}

backend_test!(segment_hit_semantics, |backend| {
    // t, ids, point, normal, uv and the dark caps of known hits; a ray from inside.
    let (a, b) = (Vec3::new(-1.0, 0.0, -5.0), Vec3::new(1.0, 0.0, -5.0));
    let geometry = Geometry {
        segments: vec![Segments::new(&[
            (Vec3::new(5.0, 5.0, 5.0), Vec3::new(6.0, 5.0, 5.0), 0.1),
            (a, b, 0.5),
        ])],
        objects: vec![Object::segments(0, Placement::World, TimeRange::FULL)],
        ..Default::default()
    };
    let accel = accel::build(backend, &geometry).unwrap();
    let ray = Ray::new(Vec3::new(0.5, 0.0, 0.0), Vec3::NEG_Z, 0.5);
    let hit = accel.intersect(&ray).expect("missed the side");
    assert!((hit.t - 4.5).abs() < 1e-5, "t = {}", hit.t);
    assert_eq!((hit.geom_id, hit.prim_id), (0, 1));
    let si = geometry.interaction(&ray, &hit);
    assert!((si.p - Vec3::new(0.5, 0.0, -4.5)).length() < 1e-5, "p = {}", si.p);
    assert!((si.ng - Vec3::Z).length() < 1e-5 && si.ns == si.ng, "ng = {}", si.ng);
    assert!((si.uv.x - 0.75).abs() < 1e-5 && si.emits, "uv = {}", si.uv);
    // The cap around b, from beyond it: the sphere of radius 0.5 around b, dark. (Tilted:
    // Embree's curve intersector misses rays exactly parallel to the axis, measured; the
    // obvhs test hits them.)
    let cap = Ray::new(Vec3::new(4.0, 0.1, -5.0), Vec3::new(-1.0, -0.01, 0.0).normalize(), 0.5);
    let hit = accel.intersect(&cap).expect("missed the cap");
    let t = strata::geometry::sphere::intersect_sphere(cap.o, cap.d, b, 0.5, 0.0, f32::INFINITY).unwrap();
    assert!((hit.t - t).abs() < 1e-4, "t = {} vs {t}", hit.t);
    let si = geometry.interaction(&cap, &hit);
    assert!((si.ng - (cap.at(t) - b) / 0.5).length() < 1e-4 && si.uv.x == 1.0 && !si.emits, "{si:?}");
    // From the axis: the far wall, outward normal.
    let inside = Ray::new(Vec3::new(0.2, 0.0, -5.0), Vec3::Y, 0.5);
    let hit = accel.intersect(&inside).expect("escaped from inside");
    assert!((hit.t - 0.5).abs() < 1e-5, "t = {}", hit.t);
    assert!((geometry.interaction(&inside, &hit).ng - Vec3::Y).length() < 1e-5);
});

backend_test!(rays_from_inside_a_capsule_never_escape, |backend| {
    let geometry = Geometry {
        segments: vec![Segments::one(Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 0.0), 0.3)],
        disks: Vec::new(),
        objects: vec![Object::segments(0, Placement::World, TimeRange::FULL)],
        ..Default::default()
    };
    let accel = accel::build(backend, &geometry).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let (a, b) = (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(1.0, 0.5, 0.0));
    for i in 0..20_000 {
        let o = a.lerp(b, rng.random_range(0.0..1.0))
            + util::direction(&mut rng) * rng.random_range(0.0f32..0.28);
        let d = util::direction(&mut rng);
        let ray = Ray::new(o, d, 0.5);
        let hit = accel.intersect(&ray).unwrap_or_else(|| panic!("ray {i} from {o} along {d} escaped"));
        let si = geometry.interaction(&ray, &hit);
        let s = ((si.p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        let dist = (si.p - a.lerp(b, s)).length();
        assert!((dist - 0.3).abs() < 1e-5, "ray {i}: hit point {dist} from the axis");
    }
});

/// The capsule validation refuses bad segments on both backends, never reaching Embree.
#[test]
fn bad_segments_are_refused() {
    for (what, s) in [
        ("unequal radii", vec![Vec4::new(0.0, 0.0, 0.0, 0.1), Vec4::new(1.0, 0.0, 0.0, 0.2)]),
        ("zero radius", vec![Vec4::new(0.0, 0.0, 0.0, 0.0), Vec4::new(1.0, 0.0, 0.0, 0.0)]),
        ("zero length", vec![Vec4::new(1.0, 0.0, 0.0, 0.1), Vec4::new(1.0, 0.0, 0.0, 0.1)]),
        ("NaN end", vec![Vec4::new(f32::NAN, 0.0, 0.0, 0.1), Vec4::new(1.0, 0.0, 0.0, 0.1)]),
        ("odd count", vec![Vec4::new(0.0, 0.0, 0.0, 0.1)]),
    ] {
        let g = Geometry {
            segments: vec![Segments { steps: vec![s] }],
            disks: Vec::new(),
            objects: vec![Object::segments(0, Placement::World, TimeRange::FULL)],
            ..Default::default()
        };
        for backend in Backend::ALL {
            let e = accel::build(backend, &g).err().unwrap_or_else(|| panic!("{what} accepted by {backend}"));
            assert!(e.to_string().contains("segment set 0"), "{what}: {e}");
        }
    }
}

/// The scene format's `line`: one segment or several, a uniform transform, the `sampling`
/// key; mistakes name their key.
#[test]
fn lines_from_the_scene_file() {
    let parse = |shape: &str| {
        let text = format!(
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.m]\nalbedo = 0\nemission = [2, 2, 2]\n\
             [[shapes]]\ntype = \"line\"\nmaterial = \"m\"\n{shape}\n"
        );
        strata::scene::parse(&text, std::path::Path::new("s.toml"), std::path::Path::new("."))
    };
    let scene = parse(
        "segments = [[[0, 0, 0], [1, 0, 0]], [[0, 1, 0], [0, 3, 0]]]\nradius = 0.1\nsampling = \"length\"\n\
         transform = { translate = [0, 0, -3], scale = 2 }",
    )
    .unwrap();
    let g = &scene.world.geometry;
    assert_eq!(g.segments.len(), 1);
    assert_eq!(g.segments[0].len(), 2);
    assert_eq!(g.segments[0].steps[0][3], Vec4::new(0.0, 6.0, -3.0, 0.2));
    let Light::Line(light) = &scene.world.lights.lights[0] else { panic!("not a line light") };
    assert_eq!(light.sampling, Some(strata::light::LineSampling::Length));
    for (shape, key) in [
        ("from = [0, 0, 0]\nto = [0, 0, 0]", "shapes[0].to"),
        ("from = [0, 0, 0]", "shapes[0]"),
        ("from = [0, 0, 0]\nto = [1, 0, 0]\nradius = -1", "shapes[0].radius"),
        ("from = [0, 0, 0]\nto = [1, 0, 0]\nsampling = \"area\"", "shapes[0].sampling"),
        ("from = [0, 0, 0]\nto = [1, 0, 0]\ntransform = { scale = [1, 2, 1] }", "shapes[0].transform"),
        ("segments = [[[0, 0, 0], [1, 0, 0]], [[2, 0, 0], [2, 0, 0]]]", "shapes[0].segments[1]"),
    ] {
        let e = parse(shape).err().unwrap_or_else(|| panic!("`{shape}` accepted")).to_string();
        assert!(e.contains(key), "`{shape}`: {e}");
    }
}

/// The closed-form irradiance at `x` (normal `n`) of a thin cylinder of radius `r` and
/// radiance `l` around the segment `a → b`, wholly above `x`'s horizon (derived here, after
/// Nishita et al. 1985 / Picott 1992): each length element shows the projected width
/// `2r sin α`, so `E = 2rL ∫ sin α cos θ / ρ² dl`. With `h` the distance from `x` to the line,
/// `f` the foot of the perpendicular and `φ = atan((l − l_f)/h)`: `ρ = h / cos φ`,
/// `sin α = cos φ`, `dl = h dφ / cos² φ`, `cos θ = (A + B h tan φ) cos φ / h` with
/// `A = n·(f − x)`, `B = n·ŵ`, so
/// `E = (2rL/h²) ∫ (A cos² φ + B h sin φ cos φ) dφ = (rL/h²) [A(φ + ½ sin 2φ) − B h cos² φ]`.
fn segment_irradiance(x: DVec3, n: DVec3, a: DVec3, b: DVec3, r: f64, l: f64) -> f64 {
    let ell = (b - a).length();
    let w = (b - a) / ell;
    let l0 = (x - a).dot(w);
    let foot = a + w * l0;
    let h = (foot - x).length();
    let (big_a, big_b) = (n.dot(foot - x), n.dot(w));
    let f = |phi: f64| big_a * (phi + 0.5 * (2.0 * phi).sin()) - big_b * h * phi.cos().powi(2);
    let (phi0, phi1) = ((-l0).atan2(h), (ell - l0).atan2(h));
    r * l / (h * h) * (f(phi1) - f(phi0))
}

/// The same integral by midpoint quadrature (a check of the closed form, independent of it).
fn segment_irradiance_quadrature(x: DVec3, n: DVec3, a: DVec3, b: DVec3, r: f64, l: f64) -> f64 {
    let k = 100_000;
    let ell = (b - a).length();
    let w = (b - a) / ell;
    (0..k)
        .map(|i| {
            let q = a + (b - a) * ((i as f64 + 0.5) / k as f64);
            let d = q - x;
            let rho = d.length();
            let sin_alpha = (d / rho).cross(w).length();
            2.0 * r * l * sin_alpha * n.dot(d / rho).max(0.0) / (rho * rho) * (ell / k as f64)
        })
        .sum()
}

/// Three oblique configurations: the receiver on the floor (normal +y), a segment above it.
const CONFIGS: [([f32; 3], [f32; 3], [f32; 3]); 3] = [
    ([0.3, 0.0, 0.2], [-1.0, 1.0, 0.0], [1.0, 1.2, 0.3]),
    ([0.0, 0.0, 0.0], [0.5, 0.4, -1.0], [0.9, 0.8, 1.0]),
    ([2.0, 0.0, 0.0], [-1.0, 1.5, 0.0], [1.0, 0.5, 0.5]),
];

/// The floor under one emissive line of radiance 1 and radius `r`.
fn floor_under_line(a: [f32; 3], b: [f32; 3], r: f32) -> LoadedScene {
    util::floor_scene(&format!(
        "[[shapes]]\nmaterial = \"light\"\ntype = \"line\"\nfrom = {a:?}\nto = {b:?}\nradius = {r}"
    ))
}

/// The direct-lighting renderer of `scene` with `strategy` on `backend`.
fn direct(scene: &LoadedScene, strategy: LightSampling, backend: Backend) -> Renderer {
    let mut s = scene.clone();
    s.settings.integrator = IntegratorType::Direct;
    s.settings.light_sampling = strategy;
    util::renderer(&s, backend)
}

#[test]
fn closed_form_matches_its_quadrature() {
    for (x, a, b) in CONFIGS {
        let (x, a, b) = (Vec3::from(x).as_dvec3(), Vec3::from(a).as_dvec3(), Vec3::from(b).as_dvec3());
        let closed = segment_irradiance(x, DVec3::Y, a, b, 0.01, 1.0);
        let quad = segment_irradiance_quadrature(x, DVec3::Y, a, b, 0.01, 1.0);
        assert!(((closed - quad) / quad).abs() < 1e-6, "closed form {closed} vs quadrature {quad}");
    }
}

backend_test!(line_light_matches_the_closed_form_for_every_estimator, |backend| {
    use std::f64::consts::PI;
    // The closed form is the thin-cylinder limit; a cylinder of radius r is off by a relative
    // O(r/h) (its near side is closer). The light-sampling estimators run on r = 10⁻⁴ (allowed
    // 2·r/h relative, h ≥ 0.6 here: 3.3·10⁻⁴); BSDF sampling, which must hit the cylinder,
    // on r = 3·10⁻³ with 2·r/h = 1% allowed. (A 2D quadrature of the exact cylinder, done
    // while writing this test, put the thickness error at 0.3–1.3 r/h for these configurations.)
    for (k, (x, a, b)) in CONFIGS.into_iter().enumerate() {
        let xd = Vec3::from(x).as_dvec3();
        let (ad, bd) = (Vec3::from(a).as_dvec3(), Vec3::from(b).as_dvec3());
        for (strategies, r, samples) in [
            (&[LightSampling::Area, LightSampling::SolidAngle, LightSampling::Mis][..], 1e-4f32, 100_000),
            (&[LightSampling::Bsdf, LightSampling::Mis][..], 3e-3, 400_000),
        ] {
            let scene = floor_under_line(a, b, r);
            let truth = segment_irradiance(xd, DVec3::Y, ad, bd, r as f64, 1.0) / PI;
            let h = (xd - ad).cross(bd - ad).length() / (bd - ad).length();
            let slack = 2.0 * r as f64 / h * truth;
            for &strategy in strategies {
                let est = util::estimate_at(
                    &direct(&scene, strategy, backend),
                    Vec3::from(x),
                    samples,
                    19 + k as u64,
                );
                let z = (est.mean() - truth) / est.std_error();
                eprintln!(
                    "line {k} (r {r}) {backend}: {strategy:<11} {:.6e} vs {truth:.6e} (z {z:+.2}, σ/mean {:.2e})",
                    est.mean(),
                    est.std_error() / truth
                );
                assert!(
                    (est.mean() - truth).abs() <= 4.0 * est.std_error() + slack,
                    "line {k}, {strategy}: {} vs {truth} (z = {z})",
                    est.mean()
                );
            }
        }
    }
});

/// χ² of a line light's sampled directions (a fat capsule, so the directions fill bins)
/// against the solid-angle density `LineLight::pdf` reports at the first hit, for both
/// techniques (Šidák over the two).
fn chi2_line(technique: LightSampling) {
    let scene = util::parse_named(
        "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.light]\nalbedo = 0\nemission = [1, 1, 1]\n\
         [[shapes]]\ntype = \"line\"\nmaterial = \"light\"\nfrom = [-1, 0.8, -0.3]\nto = [1.2, 1.1, 0.4]\nradius = 0.15",
        "chi2-line.toml",
    )
    .world;
    let ctx = RenderContext::new(scene.clone(), Backend::Embree).unwrap();
    let Light::Line(light) = &scene.lights.lights[0] else { panic!("not a line light") };
    let p = Vec3::new(0.2, 0.0, 0.1);
    let pdf = |d: DVec3| {
        let ray = Ray::new(p, d.as_vec3(), 0.0);
        ctx.intersect(&ray)
            .map(|h| light.pdf(&scene.geometry, p, 0.0, technique, h.prim_id, ray.at(h.t)) as f64)
            .unwrap_or(0.0)
    };
    let mut sampler = SamplerConfig::new(SamplerType::Independent, 1, 23).build();
    let mut test = ChiSquareTest::new(Domain::Sphere, 41, 81);
    for i in 0..400_000 {
        sampler.start_pixel_sample(UVec2::ZERO, i);
        let (u_prim, u) = (sampler.next_1d(), sampler.next_2d());
        match light.sample(&scene.geometry, p, 0.0, technique, u_prim, u) {
            Some(s) => test.add_direction(s.wi.as_dvec3()),
            None => test.add_failure(),
        }
    }
    let outcome = test.run_spherical(pdf, sidak_alpha(0.01, 2));
    eprintln!("line light, {technique}: {outcome}");
    assert!(outcome.passed(), "{technique}: {outcome}");
    assert!((outcome.pdf_integral - 1.0).abs() < 0.01, "pdf integrates to {}", outcome.pdf_integral);
}

#[test]
fn chi2_line_light_angle() {
    chi2_line(LightSampling::SolidAngle);
}

#[test]
fn chi2_line_light_length() {
    chi2_line(LightSampling::Area);
}

#[test]
fn angle_sampling_beats_length_sampling_near_and_far() {
    // A segment from (−1, h, 0) to (1, h, 0) over the floor point below its middle. In the
    // thin limit the per-sample relative variances are, by 1D quadrature of the two
    // estimators (light::line): h = 0.1: length 6.96, angle 0.406 (ratio 17.2); h = 5: length
    // 5.42·10⁻⁴, angle 1.35·10⁻⁴ (ratio 4.0). Asserted with margin: ratio > 8 near, > 2 far.
    for (h, margin) in [(0.1f32, 8.0), (5.0, 2.0)] {
        let scene = floor_under_line([-1.0, h, 0.0], [1.0, h, 0.0], 1e-4);
        let var = |s| {
            let e = util::estimate_at(&direct(&scene, s, Backend::Embree), Vec3::ZERO, 100_000, 29);
            e.variance() / (e.mean() * e.mean())
        };
        let (length, angle) = (var(LightSampling::Area), var(LightSampling::SolidAngle));
        eprintln!(
            "line light at h = {h}: relative variance length {length:.3e}, angle {angle:.3e} (ratio {:.2})",
            length / angle
        );
        assert!(angle * margin < length, "h = {h}: angle {angle} vs length {length}");
    }
}
