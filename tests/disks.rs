//! Analytic disks (issue 14): the A/B contract on random rays with every kind of disk motion,
//! the hit semantics both backends share (`geometry::disk`), the scene format's disks, and the
//! disk light against the closed-form irradiance of a Lambertian disk, on the axis and off it.

use glam::{Affine3A, DVec2, Quat, Vec2, Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::util;
use strata::accel::{self, Backend};
use strata::geometry::{
    shapes, Disks, Frame, Geometry, InstanceMotion, Object, Placement, QuatDecomposition, Ray, TimeRange,
};
use strata::integrator::IntegratorType;
use strata::light::LightSampling;
use strata::render::Renderer;
use strata::scene::LoadedScene;

/// Disks in every placement both backends support, beside one triangle mesh: a static set of
/// 300 disks (radii 0.05–0.35, random normals), a disk translating and growing over three
/// time steps, one existing only in `[0.3, 0.7)`, a quaternion-keyed instance (rotating,
/// scaling 0.5 → 1.5, translating), a matrix-keyed instance, a static ellipse instance (scale
/// 1, 0.4, 2, rotated), and a level-3 icosphere.
fn disk_zoo() -> Geometry {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let (mut centres, mut normals) = (Vec::new(), Vec::new());
    for _ in 0..300 {
        centres.push(Vec4::new(
            rng.random_range(-4.0..4.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-6.0..-2.0),
            rng.random_range(0.05..0.35),
        ));
        normals.push(util::direction(&mut rng));
    }
    let moving = Disks {
        steps: vec![
            vec![Vec4::new(-2.0, 0.0, -4.0, 0.3)],
            vec![Vec4::new(-1.0, 0.5, -4.0, 0.6)],
            vec![Vec4::new(0.0, 0.0, -4.5, 0.2)],
        ],
        normals: vec![Vec3::new(0.3, 0.2, 1.0).normalize()],
    };
    let unit = Disks::one(Vec3::ZERO, Vec3::Z, 1.0);
    let disks = vec![
        Disks::new(centres, normals),
        moving,
        Disks::one(Vec3::new(2.0, -2.0, -3.0), Vec3::new(-1.0, 0.5, 1.0), 0.7),
        unit,
    ];
    let spin = vec![
        QuatDecomposition::from_trs(Vec3::new(2.5, 1.5, -4.0), Quat::IDENTITY, Vec3::splat(0.5)),
        QuatDecomposition::from_trs(Vec3::new(2.0, 1.0, -4.5), Quat::from_rotation_y(2.0), Vec3::splat(1.5)),
    ];
    let matrices = vec![
        Affine3A::from_scale_rotation_translation(
            Vec3::splat(0.4),
            Quat::IDENTITY,
            Vec3::new(-3.0, 2.0, -5.0),
        ),
        Affine3A::from_scale_rotation_translation(
            Vec3::new(0.8, 0.4, 0.4),
            Quat::from_rotation_y(1.0),
            Vec3::new(-2.5, 2.5, -5.0),
        ),
    ];
    let ellipse = Affine3A::from_scale_rotation_translation(
        Vec3::new(1.0, 0.4, 2.0),
        Quat::from_rotation_x(0.5),
        Vec3::new(0.0, -2.0, -5.0),
    );
    let objects = vec![
        Object::disks(0, Placement::World, TimeRange::FULL),
        Object::disks(1, Placement::World, TimeRange::FULL),
        Object::disks(2, Placement::World, TimeRange::new(0.3, 0.7).unwrap()),
        Object::disks(3, Placement::Instance(Box::new(InstanceMotion::Quaternions(spin))), TimeRange::FULL),
        Object::disks(3, Placement::Instance(Box::new(InstanceMotion::Matrices(matrices))), TimeRange::FULL),
        Object::disks(3, Placement::Instance(Box::new(InstanceMotion::Static(ellipse))), TimeRange::FULL),
        Object::mesh(0, Placement::World, TimeRange::FULL),
    ];
    let mut ico = shapes::sphere(Vec3::new(3.0, -1.0, -3.5), 0.5, 3);
    ico.normals = None;
    Geometry { meshes: vec![ico].into(), disks, objects, ..Default::default() }
}

#[test]
fn backends_agree_on_random_rays_at_disks() {
    // Seed 7 and the bounds of the triangle and sphere tests, fixed before the first run.
    util::ab_agreement(&disk_zoo(), 7, 100_000, true).assert_within_bounds("disks");
}

backend_test!(disk_hit_semantics, |backend| {
    // t, primitive id, point, normals (the front, from either side) and uv of known hits, in
    // world space and on an instanced ellipse.
    let (c, n) = (Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
    let ellipse = Affine3A::from_scale_rotation_translation(
        Vec3::new(1.0, 2.0, 1.0),
        Quat::IDENTITY,
        Vec3::new(10.0, 0.0, -5.0),
    );
    let geometry = Geometry {
        disks: vec![
            Disks::new(vec![Vec4::new(5.0, 5.0, 5.0, 0.1), c.extend(1.0)], vec![Vec3::X, n]),
            Disks::one(Vec3::ZERO, Vec3::X, 1.0),
        ],
        objects: vec![
            Object::disks(0, Placement::World, TimeRange::FULL),
            Object::disks(1, Placement::Instance(Box::new(InstanceMotion::Static(ellipse))), TimeRange::FULL),
        ],
        ..Default::default()
    };
    let accel = accel::build(backend, &geometry).unwrap();
    let frame = Frame::from_normal(n);
    // Half way out along the frame's second axis: φ = π/2, v = 1 − 0.5.
    let target = c + frame.t * 0.5;
    let ray = Ray::new(target + Vec3::new(0.0, 0.0, 4.0), Vec3::NEG_Z, 0.5);
    let hit = accel.intersect(&ray).expect("missed the disk");
    assert!((hit.t - 4.0).abs() < 1e-5, "t = {}", hit.t);
    assert_eq!((hit.geom_id, hit.prim_id), (0, 1));
    let si = geometry.interaction(&ray, &hit);
    assert!((si.p - target).length() < 1e-6, "p = {}", si.p);
    assert!((si.ng - n).length() < 1e-6 && si.ns == si.ng, "ng = {}", si.ng);
    assert!((si.uv - Vec2::new(0.25, 0.5)).length() < 1e-6, "uv = {}", si.uv);
    // From behind: the same front normal (the ray sees the back side: ng · d > 0).
    let back = Ray::new(target - Vec3::new(0.0, 0.0, 2.0), Vec3::Z, 0.5);
    let hit = accel.intersect(&back).unwrap();
    let si = geometry.interaction(&back, &hit);
    assert!((hit.t - 2.0).abs() < 1e-5 && (si.ng - n).length() < 1e-6 && si.ng.dot(back.d) > 0.0);
    // Just outside the rim, and edge-on in its plane: no hit.
    let rim = Ray::new(c + frame.s * 1.001 + Vec3::Z * 3.0, Vec3::NEG_Z, 0.5);
    assert!(accel.intersect(&rim).is_none(), "hit outside the rim");
    let edge = Ray::new(c - frame.s * 3.0, frame.s, 0.5);
    let beyond = accel.intersect(&edge).map(|h| h.geom_id);
    assert_eq!(beyond, Some(1), "edge-on: the ray passes through the disk to the ellipse behind it");
    // The ellipse (the unit disk facing +x, scaled by (1, 2, 1) around (10, 0, −5): semi-axes
    // 2 along y and 1 along z in the plane x = 10): a world point at (y, z) = (1.2, 0.6)
    // relative to the centre is inside (0.6² + 0.6² < 1), and its normal is +x; (1.5, 0.75)
    // is outside.
    let inside = Ray::new(Vec3::new(20.0, 1.2, -4.4), Vec3::NEG_X, 0.5);
    let hit = accel.intersect(&inside).unwrap();
    assert_eq!(hit.geom_id, 1);
    assert!((hit.t - 10.0).abs() < 1e-5, "t = {}", hit.t);
    let si = geometry.interaction(&inside, &hit);
    assert!((si.ng - Vec3::X).length() < 1e-6, "ng = {}", si.ng);
    assert!((si.p - Vec3::new(10.0, 1.2, -4.4)).length() < 1e-5, "p = {}", si.p);
    assert!(accel.intersect(&Ray::new(Vec3::new(20.0, 1.5, -4.25), Vec3::NEG_X, 0.5)).is_none());
    // A tilted ellipse: the instance normal is the inverse transpose of the object normal.
    let shear = Affine3A::from_scale_rotation_translation(
        Vec3::new(1.0, 2.0, 1.0),
        Quat::from_rotation_z(0.6),
        Vec3::new(0.0, 0.0, -5.0),
    );
    let tilted = Geometry {
        disks: vec![Disks::one(Vec3::ZERO, Vec3::ONE.normalize(), 1.0)],
        objects: vec![Object::disks(
            0,
            Placement::Instance(Box::new(InstanceMotion::Static(shear))),
            TimeRange::FULL,
        )],
        ..Default::default()
    };
    let accel = accel::build(backend, &tilted).unwrap();
    let ray = Ray::new(Vec3::new(0.05, 0.02, 0.0), Vec3::new(0.0, 0.0, -1.0), 0.5);
    let hit = accel.intersect(&ray).expect("missed the tilted ellipse");
    let si = tilted.interaction(&ray, &hit);
    let expect = (shear.matrix3.inverse().transpose() * Vec3::ONE).normalize();
    assert!((si.ng - expect).length() < 1e-5, "ng = {} vs {expect}", si.ng);
});

backend_test!(moving_disks_are_where_their_steps_say, |backend| {
    // A disk facing +z that moves from x = −1 (radius 0.5) to x = 1 (radius 1) over two steps,
    // and the same disk as a quaternion instance rotating 90° about y over the frame.
    let steps = Disks {
        steps: vec![vec![Vec4::new(-1.0, 0.0, -5.0, 0.5)], vec![Vec4::new(1.0, 0.0, -5.0, 1.0)]],
        normals: vec![Vec3::Z],
    };
    let g = Geometry {
        disks: vec![steps],
        objects: vec![Object::disks(0, Placement::World, TimeRange::FULL)],
        ..Default::default()
    };
    let accel = accel::build(backend, &g).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    for _ in 0..2000 {
        let time: f32 = rng.random_range(0.0..1.0);
        let (cx, r) = (-1.0 + 2.0 * time, 0.5 + 0.5 * time);
        let (x, y): (f32, f32) = (rng.random_range(-2.5..2.5), rng.random_range(-1.5..1.5));
        let rho = ((x - cx).powi(2) + y * y).sqrt();
        if (rho - r).abs() < 1e-3 {
            continue;
        }
        let hit = accel.intersect(&Ray::new(Vec3::new(x, y, 0.0), Vec3::NEG_Z, time));
        assert_eq!(hit.is_some(), rho < r, "({x}, {y}) at {time}: disk at x = {cx}, r = {r}");
    }
    let keys = vec![
        QuatDecomposition::from_trs(Vec3::new(0.0, 0.0, -5.0), Quat::IDENTITY, Vec3::ONE),
        QuatDecomposition::from_trs(Vec3::new(0.0, 0.0, -5.0), Quat::from_rotation_y(1.5), Vec3::ONE),
    ];
    let g = Geometry {
        disks: vec![Disks::one(Vec3::ZERO, Vec3::Z, 1.0)],
        objects: vec![Object::disks(
            0,
            Placement::Instance(Box::new(InstanceMotion::Quaternions(keys))),
            TimeRange::FULL,
        )],
        ..Default::default()
    };
    let accel = accel::build(backend, &g).unwrap();
    for time in [0.0f32, 0.3, 0.6, 0.8] {
        let ray = Ray::new(Vec3::new(0.2, 0.1, 0.0), Vec3::NEG_Z, time);
        let hit = accel.intersect(&ray).unwrap();
        let si = g.interaction(&ray, &hit);
        let angle = 1.5 * time;
        let n = Vec3::new(angle.sin(), 0.0, angle.cos());
        assert!((si.ng - n).length() < 1e-4, "t {time}: ng = {} vs {n}", si.ng);
        // The plane through (0, 0, −5) with normal n, met at x = 0.2.
        let z = -5.0 - 0.2 * n.x / n.z;
        assert!((si.p.z - z).abs() < 1e-4, "t {time}: p = {}", si.p);
    }
});

#[test]
fn bad_disks_are_refused() {
    for (what, d, n) in [
        ("zero radius", Vec4::new(0.0, 0.0, 0.0, 0.0), Vec3::Y),
        ("NaN centre", Vec4::new(f32::NAN, 0.0, 0.0, 1.0), Vec3::Y),
        ("infinite radius", Vec4::new(0.0, 0.0, 0.0, f32::INFINITY), Vec3::Y),
        ("zero normal", Vec4::new(0.0, 0.0, 0.0, 1.0), Vec3::ZERO),
        ("long normal", Vec4::new(0.0, 0.0, 0.0, 1.0), Vec3::Y * 2.0),
    ] {
        let g = Geometry {
            disks: vec![Disks::new(vec![d], vec![n])],
            objects: vec![Object::disks(0, Placement::World, TimeRange::FULL)],
            ..Default::default()
        };
        for backend in Backend::ALL {
            let e = accel::build(backend, &g).err().unwrap_or_else(|| panic!("{what} accepted by {backend}"));
            assert!(e.to_string().contains("disk set 0"), "{what}: {e}");
        }
    }
}

/// The scene format's disks: `type = "disk"` is analytic (centre, normal, radius, with time
/// steps and a uniform `transform` baked in), `type = "disk-mesh"` the triangle fan;
/// mistakes name their key.
#[test]
fn disks_from_the_scene_file() {
    let parse = |kind: &str, shape: &str| {
        let text = format!(
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.m]\nalbedo = 0.5\n\
             [[shapes]]\ntype = \"{kind}\"\nmaterial = \"m\"\n{shape}\n"
        );
        strata::scene::parse(&text, std::path::Path::new("s.toml"), std::path::Path::new("."))
    };
    let scene = parse(
        "disk",
        "center_steps = [[0, 0, 0], [1, 0, 0], [1, 1, 0]]\nradius_steps = [1, 2, 0.5]\nnormal = [0, 0, 3]\n\
         transform = { translate = [0, 0, -3], scale = 2, rotate = { axis = [0, 1, 0], degrees = 90 } }",
    )
    .unwrap();
    let g = &scene.world.geometry;
    assert_eq!((g.disks.len(), g.triangle_count()), (1, 0));
    let d = &g.disks[0];
    // Rotated 90° about y: +x → −z, +z → +x; scaled by 2, moved to z = −3.
    let expect =
        [Vec4::new(0.0, 0.0, -3.0, 2.0), Vec4::new(0.0, 0.0, -5.0, 4.0), Vec4::new(0.0, 2.0, -5.0, 1.0)];
    for (s, e) in d.steps.iter().zip(expect) {
        assert!((s[0] - e).abs().max_element() < 1e-5, "{} vs {e}", s[0]);
    }
    assert!((d.normals[0] - Vec3::X).length() < 1e-6, "{}", d.normals[0]);
    // Traced at the middle of the second segment: centre (0, 1, −5), radius 2.5, facing +x.
    for backend in Backend::ALL {
        let accel = accel::build(backend, g).unwrap();
        let hit = accel.intersect(&Ray::new(Vec3::new(5.0, 1.0, -3.0), Vec3::NEG_X, 0.75)).unwrap();
        assert!((hit.t - 5.0).abs() < 1e-4, "{backend}: t = {}", hit.t);
        assert!(accel.intersect(&Ray::new(Vec3::new(5.0, 1.0, -2.4), Vec3::NEG_X, 0.75)).is_none());
    }
    // The fan stays available, with its subdivisions.
    let scene = parse("disk-mesh", "subdivisions = 12\nnormal = [0, 0, 1]").unwrap();
    let g = &scene.world.geometry;
    assert_eq!((g.disks.len(), g.triangle_count()), (0, 12));
    // A non-uniform scale makes a static disk an ellipse instance.
    let scene = parse("disk", "normal = [0, 0, 1]\ntransform = { scale = [2, 1, 1] }").unwrap();
    assert!(matches!(scene.world.geometry.objects[0].placement, Placement::Instance(_)));
    for (kind, shape, key) in [
        ("disk", "subdivisions = 4", "subdivisions"),
        ("disk", "normal = [0, 0, 0]", "shapes[0].normal"),
        ("disk", "radius = -1", "shapes[0].radius"),
        ("disk", "center_steps = [[0, 0, 0]]\nradius_steps = [1, 2]", "shapes[0].radius_steps"),
        (
            "disk",
            "center_steps = [[0, 0, 0], [1, 0, 0]]\ntransform = { scale = [1, 2, 1] }",
            "shapes[0].transform",
        ),
        ("disk", "velocity = [[1, 0, 0]]", "shapes[0].velocity"),
        ("disk-mesh", "subdivisions = 2", "shapes[0].subdivisions"),
        ("disk-mesh", "center_steps = [[0, 0, 0]]", "center_steps"),
    ] {
        let e = parse(kind, shape).err().unwrap_or_else(|| panic!("{kind} `{shape}` accepted")).to_string();
        assert!(e.contains(key), "{kind} `{shape}`: {e}");
    }
}

/// The irradiance from a Lambertian disk of radiance `l` and radius `r` at a point at height
/// `h` below its plane, `a` off its axis, on a receiver parallel to the disk and facing it
/// (the differential-element-to-parallel-disk view factor; Howell, "A Catalog of Radiation
/// Heat Transfer Configuration Factors", B-13; on the axis, `a = 0`, it is `π l r² / (r² + h²)`).
fn disk_irradiance(l: f64, r: f64, h: f64, a: f64) -> f64 {
    let z = a * a + h * h + r * r;
    let f = 0.5 * (1.0 - (a * a + h * h - r * r) / (z * z - 4.0 * a * a * r * r).sqrt());
    std::f64::consts::PI * l * f
}

/// The same irradiance by midpoint quadrature over the disk (a check of the closed form,
/// independent of it): `E = ∫ l cos θ cos θ' / d² dA` with `cos θ = cos θ' = h / d`.
fn disk_irradiance_quadrature(l: f64, r: f64, h: f64, a: f64) -> f64 {
    let n = 600;
    let mut sum = 0.0;
    for i in 0..n {
        let rho = (i as f64 + 0.5) / n as f64 * r;
        for j in 0..n {
            let phi = (j as f64 + 0.5) / n as f64 * std::f64::consts::TAU;
            let q = DVec2::new(rho * phi.cos() - a, rho * phi.sin());
            let d2 = q.length_squared() + h * h;
            sum += h * h / (d2 * d2) * rho;
        }
    }
    l * sum * (r / n as f64) * (std::f64::consts::TAU / n as f64)
}

/// Disk configurations `(radius, height, offset)`: on the axis, off it under the disk, and
/// beside it (outside its footprint).
const CONFIGS: [(f64, f64, f64); 3] = [(0.5, 1.0, 0.0), (0.6, 1.2, 0.4), (0.5, 0.7, 1.5)];

#[test]
fn closed_form_matches_its_quadrature() {
    for (r, h, a) in CONFIGS {
        let (closed, quad) = (disk_irradiance(1.0, r, h, a), disk_irradiance_quadrature(1.0, r, h, a));
        assert!(
            ((closed - quad) / quad).abs() < 1e-5,
            "r {r} h {h} a {a}: closed form {closed} vs quadrature {quad}"
        );
    }
    let (r, h) = (0.5f64, 1.0f64);
    assert!(
        (disk_irradiance(2.0, r, h, 0.0) - std::f64::consts::PI * 2.0 * r * r / (r * r + h * h)).abs()
            < 1e-12
    );
}

/// The floor under one analytic disk light of radiance 1 facing down at height `h`, centred
/// `a` along x from the origin, and its direct-lighting renderer with `strategy`.
fn floor_under_disk(r: f64, h: f64, a: f64) -> LoadedScene {
    util::floor_scene(&format!(
        "[[shapes]]\nmaterial = \"light\"\ntype = \"disk\"\ncenter = [{a}, {h}, 0]\nradius = {r}\nnormal = [0, -1, 0]"
    ))
}

fn direct(scene: &LoadedScene, strategy: LightSampling, backend: Backend) -> Renderer {
    let mut s = scene.clone();
    s.settings.integrator = IntegratorType::Direct;
    s.settings.light_sampling = strategy;
    util::renderer(&s, backend)
}

backend_test!(disk_light_matches_the_closed_form, |backend| {
    // The radiance leaving the white floor (albedo 1) at the origin is E/π; light sampling
    // (uniform area), BSDF sampling (rays must hit the analytic disk) and MIS (the disk's pdf).
    for (k, (r, h, a)) in CONFIGS.into_iter().enumerate() {
        let scene = floor_under_disk(r, h, a);
        let truth = disk_irradiance(1.0, r, h, a) / std::f64::consts::PI;
        for strategy in [LightSampling::Area, LightSampling::Bsdf, LightSampling::Mis] {
            let est =
                util::estimate_at(&direct(&scene, strategy, backend), Vec3::ZERO, 100_000, 31 + k as u64);
            let z = (est.mean() - truth) / est.std_error();
            eprintln!(
                "disk {k} {backend}: {strategy:<11} {:.6e} vs {truth:.6e} (z {z:+.2}, σ/mean {:.2e})",
                est.mean(),
                est.std_error() / truth
            );
            assert!((est.mean() - truth).abs() <= 4.0 * est.std_error(), "disk {k}, {strategy}: z = {z}");
        }
        // Chosen by the light tree, whose bounds give the disk its normal cone: no bias where
        // the disk shines (beside it too, at grazing angles).
        let tree = util::parse_named(
            &format!(
                "[camera]\nfrom = [0, 5, 5]\nto = [0, 0, 0]\nfov = 40\n[render]\nintegrator = \"direct\"\n\
                 light_selection = \"tree\"\n[materials.light]\nalbedo = [0, 0, 0]\nemission = [1, 1, 1]\n{}\n\
                 [[shapes]]\nmaterial = \"light\"\ntype = \"disk\"\ncenter = [{a}, {h}, 0]\nradius = {r}\n\
                 normal = [0, -1, 0]\n",
                util::WHITE_FLOOR
            ),
            "tree.toml",
        );
        assert_eq!(tree.world.lights.selection(), strata::light::LightSelection::Tree);
        let est = util::estimate_at(
            &direct(&tree, LightSampling::Mis, backend),
            Vec3::ZERO,
            100_000,
            41 + k as u64,
        );
        let z = (est.mean() - truth) / est.std_error();
        eprintln!("disk {k} {backend}: tree, mis {:.6e} vs {truth:.6e} (z {z:+.2})", est.mean());
        assert!((est.mean() - truth).abs() <= 4.0 * est.std_error(), "disk {k}, tree: z = {z}");
    }
});
