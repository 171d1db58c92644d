//! Motion: a ray at time t hits where the analytic moving object is at t, on both backends.

use glam::{Affine3A, Quat, Vec3};
use strata::accel;
use strata::geometry::shapes;
use strata::geometry::Ray;
use strata::geometry::{
    Geometry, InstanceMotion, Object, Placement, QuatDecomposition, Shape, TimeRange, TriangleMesh,
};

use crate::util;

/// A thin wall at x ∈ [-1, 1] (a quad in the plane z = 0) facing +z.
fn wall() -> TriangleMesh {
    shapes::quad(&[
        Vec3::new(-1.0, -0.05, 0.0),
        Vec3::new(1.0, -0.05, 0.0),
        Vec3::new(1.0, 0.05, 0.0),
        Vec3::new(-1.0, 0.05, 0.0),
    ])
}

backend_test!(deforming_mesh_is_where_its_steps_say, |backend| {
    // A quad at z = -1, -2, -4 at its three steps: depth is piecewise linear in time.
    let q = |z: f32| {
        vec![
            Vec3::new(-1.0, -1.0, z),
            Vec3::new(1.0, -1.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(-1.0, 1.0, z),
        ]
    };
    let mut mesh = shapes::quad(&q(-1.0));
    mesh.positions = vec![q(-1.0), q(-2.0), q(-4.0)];
    let accel = accel::build(backend, &util::single(mesh, TimeRange::FULL)).unwrap();
    for (time, depth) in [(0.0, 1.0), (0.25, 1.5), (0.5, 2.0), (0.75, 3.0), (1.0, 4.0)] {
        let hit = accel.intersect(&Ray::new(Vec3::new(0.3, 0.2, 0.0), Vec3::NEG_Z, time)).unwrap();
        assert!((hit.t - depth).abs() < 1e-4, "time {time}: t = {}, expected {depth}", hit.t);
    }
});

backend_test!(time_ranges_are_half_open, |backend| {
    let mesh = wall();
    let range = TimeRange { start: 0.25, end: 0.75 };
    let accel = accel::build(backend, &util::single(mesh, range)).unwrap();
    let ray = |t| Ray::new(Vec3::new(0.0, 0.0, 1.0), Vec3::NEG_Z, t);
    for (t, expect) in [
        (0.0, false),
        (0.2499, false),
        (0.25, true),
        (0.5, true),
        (0.7499, true),
        (0.75, false),
        (1.0, false),
    ] {
        assert_eq!(accel.intersect(&ray(t)).is_some(), expect, "time {t}");
    }
});

backend_test!(translation_keys_move_the_object, |backend| {
    let keys = vec![
        Affine3A::from_translation(Vec3::new(-2.0, 0.0, -3.0)),
        Affine3A::from_translation(Vec3::new(2.0, 0.0, -3.0)),
    ];
    let geometry = Geometry {
        spheres: Vec::new(),
        meshes: vec![shapes::unit_box()],
        objects: vec![Object {
            shape: Shape::Mesh(0),
            placement: Placement::Instance(InstanceMotion::Matrices(keys)),
            time_range: TimeRange::FULL,
        }],
    };
    let accel = accel::build(backend, &geometry).unwrap();
    for time in [0.0f32, 0.3, 0.5, 0.9] {
        let centre_x = -2.0 + 4.0 * time;
        // Just inside each side of the moving box: hit; just outside: miss.
        for (dx, expect) in [(0.98, true), (-0.98, true), (1.02, false), (-1.02, false)] {
            let ray = Ray::new(Vec3::new(centre_x + dx, 0.0, 0.0), Vec3::NEG_Z, time);
            let hit = accel.intersect(&ray);
            assert_eq!(hit.is_some(), expect, "time {time}, dx {dx}");
            if let Some(h) = hit {
                assert!((h.t - 2.0).abs() < 1e-4, "front face at z = -2, got t = {}", h.t);
            }
        }
    }
});

/// Where the tip of a bar of half-length 1, spinning 90° about z, is seen half-way.
fn spinning_bar_tip(backend: strata::accel::Backend, motion: InstanceMotion) -> f32 {
    let geometry = Geometry {
        spheres: Vec::new(),
        meshes: vec![wall()],
        objects: vec![Object {
            shape: Shape::Mesh(0),
            placement: Placement::Instance(motion),
            time_range: TimeRange::FULL,
        }],
    };
    let accel = accel::build(backend, &geometry).unwrap();
    // March along the 45° diagonal at t = 0.5: the last radius that still hits is the tip.
    let dir = Vec3::new(1.0, 1.0, 0.0).normalize();
    let mut tip = 0.0;
    for i in 0..=2000 {
        let r = i as f32 * 0.001;
        let o = dir * r + Vec3::Z;
        if accel.intersect(&Ray::new(o, Vec3::NEG_Z, 0.5)).is_some() {
            tip = r;
        }
    }
    tip
}

backend_test!(quaternion_spin_keeps_length_matrix_spin_shrinks, |backend| {
    let a = QuatDecomposition::default();
    let b = QuatDecomposition {
        rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
        ..Default::default()
    };
    let quat = spinning_bar_tip(backend, InstanceMotion::Quaternions(vec![a, b]));
    let matrix = spinning_bar_tip(backend, InstanceMotion::Matrices(vec![a.to_affine(), b.to_affine()]));
    // Slerp: the bar is at 45° with its full half-length 1 (the tip of a 0.1-wide bar reaches
    // a little past 1 on the diagonal only by its width, which the 45° line crosses at r ≈ 1).
    assert!((quat - 1.0).abs() < 0.01, "quaternion tip at {quat}");
    // Linear matrix blending: the half-way matrix is (R0 + R1)/2, which scales by cos 45°.
    assert!((matrix - std::f32::consts::FRAC_1_SQRT_2).abs() < 0.01, "matrix tip at {matrix}");
});
