//! Analytic spheres (issue 14): the A/B contract on random rays with every kind of sphere
//! motion, the hit semantics both backends share (`geometry::sphere`), rays from inside, and
//! the exact sphere light (its sampled densities, irradiance from inside).

use glam::{Affine3A, Quat, Vec3, Vec4};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::util;
use strata::accel::{self, Backend};
use strata::geometry::{
    shapes, Geometry, InstanceMotion, Object, Placement, QuatDecomposition, Ray, Spheres, TimeRange,
};

/// Spheres in every placement both backends support, beside one triangle mesh: a static set of
/// 200 small spheres (radii 0.02–0.2), a sphere translating and growing over three time steps,
/// one existing only in `[0.3, 0.7)`, a quaternion-keyed instance (rotating, scaling 0.5 → 1.5,
/// translating), a matrix-keyed instance, a static ellipsoid instance (scale 1, 0.4, 2), and a
/// level-3 icosphere.
fn sphere_zoo() -> Geometry {
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    let small: Vec<Vec4> = (0..200)
        .map(|_| {
            Vec4::new(
                rng.random_range(-4.0..4.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-6.0..-2.0),
                rng.random_range(0.02..0.2),
            )
        })
        .collect();
    let moving = Spheres {
        steps: vec![
            vec![Vec4::new(-2.0, 0.0, -4.0, 0.3)],
            vec![Vec4::new(-1.0, 0.5, -4.0, 0.6)],
            vec![Vec4::new(0.0, 0.0, -4.5, 0.2)],
        ],
    };
    let unit = Spheres::one(Vec3::ZERO, 1.0);
    let spheres = vec![Spheres::new(small), moving, Spheres::one(Vec3::new(2.0, -2.0, -3.0), 0.7), unit];
    let spin = vec![
        QuatDecomposition::from_trs(Vec3::new(2.5, 1.5, -4.0), Quat::IDENTITY, Vec3::splat(0.5)),
        QuatDecomposition::from_trs(Vec3::new(2.0, 1.0, -4.5), Quat::from_rotation_z(2.0), Vec3::splat(1.5)),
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
    let ellipsoid = Affine3A::from_scale_rotation_translation(
        Vec3::new(1.0, 0.4, 2.0),
        Quat::from_rotation_x(0.5),
        Vec3::new(0.0, -2.0, -5.0),
    );
    let objects = vec![
        Object::spheres(0, Placement::World, TimeRange::FULL),
        Object::spheres(1, Placement::World, TimeRange::FULL),
        Object::spheres(2, Placement::World, TimeRange::new(0.3, 0.7).unwrap()),
        Object::spheres(3, Placement::Instance(Box::new(InstanceMotion::Quaternions(spin))), TimeRange::FULL),
        Object::spheres(
            3,
            Placement::Instance(Box::new(InstanceMotion::Matrices(matrices))),
            TimeRange::FULL,
        ),
        Object::spheres(3, Placement::Instance(Box::new(InstanceMotion::Static(ellipsoid))), TimeRange::FULL),
        Object::mesh(0, Placement::World, TimeRange::FULL),
    ];
    let mut ico = shapes::sphere(Vec3::new(3.0, -1.0, -3.5), 0.5, 3);
    ico.normals = None;
    Geometry { meshes: vec![ico].into(), spheres, objects, ..Default::default() }
}

#[test]
fn backends_agree_on_random_rays_at_spheres() {
    // Seed 7, as for the triangle test, fixed before the first run; its bounds.
    util::ab_agreement(&sphere_zoo(), 7, 100_000, true).assert_within_bounds("spheres");
}

backend_test!(rays_from_inside_an_analytic_sphere_never_escape, |backend| {
    // Static, moving (centre and radius over time steps) and instanced, rays from inside in
    // random directions: an analytic sphere is closed by construction.
    let one = |spheres: Spheres, placement| Geometry {
        spheres: vec![spheres],
        objects: vec![Object::spheres(0, placement, TimeRange::FULL)],
        ..Default::default()
    };
    let keys = vec![
        QuatDecomposition::from_trs(Vec3::ZERO, Quat::IDENTITY, Vec3::ONE),
        QuatDecomposition::from_trs(Vec3::X, Quat::from_rotation_y(1.0), Vec3::splat(2.0)),
    ];
    let growing =
        Spheres { steps: vec![vec![Vec4::new(0.0, 0.0, 0.0, 1.0)], vec![Vec4::new(1.0, 0.0, 0.0, 2.0)]] };
    let cases = [
        ("static", one(Spheres::one(Vec3::ZERO, 1.0), Placement::World)),
        ("growing", one(growing, Placement::World)),
        (
            "instanced",
            one(
                Spheres::one(Vec3::ZERO, 1.0),
                Placement::Instance(Box::new(InstanceMotion::Quaternions(keys))),
            ),
        ),
    ];
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for (name, geometry) in cases {
        let accel = accel::build(backend, &geometry).unwrap();
        for i in 0..20_000 {
            let time: f32 = rng.random_range(0.0..1.0);
            // At `time` the moving cases are a sphere of radius 1 + time around (time, 0, 0).
            let (c, r) =
                if name == "static" { (Vec3::ZERO, 1.0) } else { (Vec3::new(time, 0.0, 0.0), 1.0 + time) };
            let o = c + util::direction(&mut rng) * rng.random_range(0.0f32..0.95);
            let d = util::direction(&mut rng);
            let ray = Ray::new(o, d, time);
            let hit = accel.intersect(&ray);
            assert!(hit.is_some(), "{name}: ray {i} from {o} along {d} at {time} escaped");
            let si = geometry.interaction(&ray, &hit.unwrap());
            assert!(((si.p - c).length() - r).abs() < 1e-5 * r, "{name}: hit point off the sphere");
        }
    }
});

backend_test!(sphere_hit_semantics, |backend| {
    // t, primitive id, point, normals and uv of a known hit, world and instanced (ellipsoid).
    let centre = Vec3::new(0.0, 0.0, -5.0);
    let ellipsoid = Affine3A::from_scale_rotation_translation(
        Vec3::new(2.0, 1.0, 1.0),
        Quat::IDENTITY,
        Vec3::new(10.0, 0.0, -5.0),
    );
    let geometry = Geometry {
        spheres: vec![
            Spheres::new(vec![Vec4::new(5.0, 5.0, 5.0, 0.1), centre.extend(1.0)]),
            Spheres::one(Vec3::ZERO, 1.0),
        ],
        objects: vec![
            Object::spheres(0, Placement::World, TimeRange::FULL),
            Object::spheres(
                1,
                Placement::Instance(Box::new(InstanceMotion::Static(ellipsoid))),
                TimeRange::FULL,
            ),
        ],
        ..Default::default()
    };
    let accel = accel::build(backend, &geometry).unwrap();
    let ray = Ray::new(Vec3::ZERO, Vec3::NEG_Z, 0.5);
    let hit = accel.intersect(&ray).expect("missed the sphere");
    assert!((hit.t - 4.0).abs() < 1e-5, "t = {}", hit.t);
    assert_eq!((hit.geom_id, hit.prim_id), (0, 1));
    let si = geometry.interaction(&ray, &hit);
    assert!((si.p - Vec3::new(0.0, 0.0, -4.0)).length() < 1e-6, "p = {}", si.p);
    assert!((si.ng - Vec3::Z).length() < 1e-6 && si.ns == si.ng, "ng = {}", si.ng);
    // n = +z: φ = atan2(1, 0) = π/2, θ = π/2.
    assert!((si.uv - glam::Vec2::new(0.25, 0.5)).length() < 1e-6, "uv = {}", si.uv);
    // A ray from the sphere's centre hits the far side with the outward normal.
    let inside = Ray::new(centre, Vec3::Y, 0.5);
    let hit = accel.intersect(&inside).unwrap();
    let si = geometry.interaction(&inside, &hit);
    assert!((hit.t - 1.0).abs() < 1e-6 && (si.ng - Vec3::Y).length() < 1e-6);
    assert!(si.uv.y.abs() < 1e-6, "the +y pole has v = 0: {}", si.uv);
    // The ellipsoid (semi-axes 2, 1, 1 around (10, 0, −5)): from +x at its tip, and at 45° in
    // object space, where the world normal is the inverse transpose of the object normal.
    let tip = Ray::new(Vec3::new(20.0, 0.0, -5.0), Vec3::NEG_X, 0.5);
    let hit = accel.intersect(&tip).unwrap();
    assert_eq!(hit.geom_id, 1);
    assert!((hit.t - 8.0).abs() < 1e-5, "t = {}", hit.t);
    let si = geometry.interaction(&tip, &hit);
    assert!((si.ng - Vec3::X).length() < 1e-5, "ng = {}", si.ng);
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let target = Vec3::new(10.0 + 2.0 * s, s, -5.0);
    let expect = Vec3::new(s / 2.0, s, 0.0).normalize();
    let oblique = Ray::new(target + expect * 3.0, -expect, 0.5);
    let hit = accel.intersect(&oblique).unwrap();
    let si = geometry.interaction(&oblique, &hit);
    assert!((hit.t - 3.0).abs() < 1e-5, "t = {}", hit.t);
    assert!((si.p - target).length() < 1e-5, "p = {} vs {target}", si.p);
    assert!((si.ng - expect).length() < 1e-5, "ng = {} vs {expect}", si.ng);
});

/// The geometry's validation refuses bad spheres on both backends with a message, never
/// reaching Embree.
#[test]
fn bad_spheres_are_refused() {
    for (what, s) in [
        ("zero radius", Vec4::new(0.0, 0.0, 0.0, 0.0)),
        ("negative radius", Vec4::new(0.0, 0.0, 0.0, -1.0)),
        ("NaN centre", Vec4::new(f32::NAN, 0.0, 0.0, 1.0)),
        ("infinite radius", Vec4::new(0.0, 0.0, 0.0, f32::INFINITY)),
    ] {
        let g = Geometry {
            spheres: vec![Spheres::new(vec![s])],
            objects: vec![Object::spheres(0, Placement::World, TimeRange::FULL)],
            ..Default::default()
        };
        for backend in Backend::ALL {
            let e = accel::build(backend, &g).err().unwrap_or_else(|| panic!("{what} accepted by {backend}"));
            assert!(e.to_string().contains("sphere set 0"), "{what}: {e}");
        }
    }
}

/// The scene format's sphere motion: `center_steps` / `radius_steps` become time steps,
/// `velocity` two, a uniform `transform` applies to every step; mistakes name their key.
#[test]
fn sphere_time_steps_from_the_scene_file() {
    let parse = |shape: &str| {
        let text = format!(
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.m]\nalbedo = 0.5\n\
             [[shapes]]\ntype = \"sphere\"\nmaterial = \"m\"\n{shape}\n"
        );
        strata::scene::parse(&text, std::path::Path::new("s.toml"), std::path::Path::new("."))
    };
    let scene = parse(
        "center_steps = [[0, 0, 0], [1, 0, 0], [1, 1, 0]]\nradius_steps = [1, 2, 0.5]\n\
         transform = { translate = [0, 0, -3], scale = 2 }",
    )
    .unwrap();
    let g = &scene.world.geometry;
    assert_eq!(g.spheres.len(), 1);
    let expect =
        [Vec4::new(0.0, 0.0, -3.0, 2.0), Vec4::new(2.0, 0.0, -3.0, 4.0), Vec4::new(2.0, 2.0, -3.0, 1.0)];
    assert_eq!(g.spheres[0].steps, expect.map(|s| vec![s]).to_vec());
    // Traced at the middle of the second segment on both backends: centre (2, 1, −3), radius 2.5.
    for backend in Backend::ALL {
        let accel = accel::build(backend, g).unwrap();
        let hit = accel.intersect(&Ray::new(Vec3::new(2.0, 1.0, 5.0), Vec3::NEG_Z, 0.75)).unwrap();
        assert!((hit.t - 5.5).abs() < 1e-4, "{backend}: t = {}", hit.t);
    }
    let scene = parse("radius_steps = [1, 3]\nvelocity = [1, 0, 0]");
    assert!(scene.is_err(), "velocity with steps accepted");
    let scene = parse("center = [0, 0, 0]\nvelocity = [0, 2, 0]").unwrap();
    let steps = &scene.world.geometry.spheres[0].steps;
    assert_eq!(steps.len(), 2);
    assert_eq!(steps[1][0], Vec4::new(0.0, 2.0, 0.0, 1.0));
    for (shape, key) in [
        ("center_steps = [[0, 0, 0]]\nradius_steps = [1, 2]", "shapes[0].radius_steps"),
        ("center = [0, 0, 0]\ncenter_steps = [[0, 0, 0]]", "shapes[0]"),
        ("radius_steps = [1, -2]", "shapes[0].radius_steps[1]"),
        ("radius = 0", "shapes[0].radius"),
        ("subdivisions = 4", "subdivisions"),
        ("center_steps = [[0, 0, 0], [1, 0, 0]]\ntransform = { scale = [1, 2, 1] }", "shapes[0].transform"),
    ] {
        let e = parse(shape).err().unwrap_or_else(|| panic!("`{shape}` accepted")).to_string();
        assert!(e.contains(key), "`{shape}`: {e}");
    }
}
