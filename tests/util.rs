//! Helpers shared by the integration tests.
#![allow(dead_code)] // reason: each test module uses a different subset.

use std::path::PathBuf;

use glam::Vec3;
use strata::geometry::shapes;
use strata::geometry::{Geometry, InstanceMotion, Object, Placement, TimeRange, TriangleMesh};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scene folder's file.
pub fn scene_path(name: &str) -> PathBuf {
    root().join("scenes").join(name).join("scene.toml")
}

/// One world-space object with `mesh`.
pub fn single(mesh: TriangleMesh, range: TimeRange) -> Geometry {
    Geometry {
        meshes: vec![mesh],
        objects: vec![Object { mesh: 0, placement: Placement::World, time_range: range }],
    }
}

/// A geometry mixing every kind of motion, with time ranges: a static icosphere, a deforming
/// quad, a translating box, a box spinning with matrix keys, one spinning with quaternion keys,
/// and a sphere that exists for `[0.3, 0.7)` only.
pub fn motion_zoo() -> Geometry {
    use glam::{Affine3A, Quat};
    use strata::geometry::QuatDecomposition;
    let sphere = shapes::sphere(Vec3::ZERO, 1.0, 3);
    let cube = shapes::unit_box();
    let mut quad = shapes::quad(&[
        Vec3::new(-1.0, -1.0, -3.0),
        Vec3::new(1.0, -1.0, -3.0),
        Vec3::new(1.0, 1.0, -3.0),
        Vec3::new(-1.0, 1.0, -3.0),
    ]);
    quad.positions.push(quad.positions[0].iter().map(|p| *p + Vec3::new(0.5, 0.3, 1.0)).collect());
    quad.positions.push(quad.positions[0].iter().map(|p| *p + Vec3::new(-0.5, 0.6, 0.0)).collect());
    let spin = |t: Vec3| {
        [
            QuatDecomposition::from_trs(t, Quat::IDENTITY, Vec3::new(0.8, 0.2, 0.2)),
            QuatDecomposition::from_trs(t, Quat::from_rotation_z(1.2), Vec3::new(0.8, 0.2, 0.2)),
            QuatDecomposition::from_trs(t, Quat::from_rotation_z(2.4), Vec3::new(0.8, 0.2, 0.2)),
        ]
    };
    let objects = vec![
        Object {
            mesh: 0,
            placement: Placement::Instance(InstanceMotion::Static(Affine3A::from_translation(Vec3::new(
                -2.5, 0.0, -4.0,
            )))),
            time_range: TimeRange::FULL,
        },
        Object { mesh: 2, placement: Placement::World, time_range: TimeRange::FULL },
        Object {
            mesh: 1,
            placement: Placement::Instance(InstanceMotion::Matrices(vec![
                Affine3A::from_scale_rotation_translation(
                    Vec3::splat(0.4),
                    Quat::IDENTITY,
                    Vec3::new(-1.0, 2.0, -4.0),
                ),
                Affine3A::from_scale_rotation_translation(
                    Vec3::splat(0.4),
                    Quat::IDENTITY,
                    Vec3::new(1.0, 2.0, -4.0),
                ),
            ])),
            time_range: TimeRange::FULL,
        },
        Object {
            mesh: 1,
            placement: Placement::Instance(InstanceMotion::Matrices(
                spin(Vec3::new(2.5, -1.5, -4.0)).map(|k| k.to_affine()).to_vec(),
            )),
            time_range: TimeRange::FULL,
        },
        Object {
            mesh: 1,
            placement: Placement::Instance(InstanceMotion::Quaternions(
                spin(Vec3::new(0.0, -2.0, -4.5)).to_vec(),
            )),
            time_range: TimeRange::FULL,
        },
        Object {
            mesh: 0,
            placement: Placement::Instance(InstanceMotion::Static(
                Affine3A::from_scale_rotation_translation(
                    Vec3::splat(0.6),
                    Quat::IDENTITY,
                    Vec3::new(2.5, 1.5, -4.0),
                ),
            )),
            time_range: TimeRange { start: 0.3, end: 0.7 },
        },
    ];
    Geometry { meshes: vec![sphere, cube, quad], objects }
}
