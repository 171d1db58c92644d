//! Helpers shared by the integration tests, and the one render harness they all use: a scene
//! is loaded (or parsed from text), its settings changed as the test needs, and rendered by the
//! same [`Renderer`] the command line uses (its thread pool with flush-to-zero, its integrator
//! built from the settings).
#![allow(dead_code)] // reason: each test module uses a different subset.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64};

use glam::Vec3;
use strata::accel::Backend;
use strata::film::Film;
use strata::geometry::shapes;
use strata::geometry::{Geometry, InstanceMotion, Object, Placement, Shape, TimeRange, TriangleMesh};
use strata::render::{RenderJob, RenderStats, Renderer};
use strata::scene::{self, LoadedScene, SceneError};

/// Render threads of every test render (images do not depend on it).
pub const THREADS: usize = 2;

/// A white floor (y = 0, 40 × 40) seen from above by the direct-lighting integrator, with a
/// material `light` (black, radiance 1) for emitters; `{extra}` is replaced by more TOML
/// (shapes or lights). The light-transport tests' one fixture.
pub const FLOOR: &str = include_str!("fixtures/floor.toml");

/// [`FLOOR`] with `extra` (shapes or `[[lights]]` tables) added.
pub fn floor_scene(extra: &str) -> LoadedScene {
    parse_named(&FLOOR.replace("{extra}", extra), "floor.toml")
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A scene folder's file.
pub fn scene_path(name: &str) -> PathBuf {
    root().join("scenes").join(name).join("scene.toml")
}

/// Loads `scenes/<name>/scene.toml`.
pub fn load(name: &str) -> LoadedScene {
    scene::load(&scene_path(name)).unwrap_or_else(|e| panic!("{e}"))
}

/// Parses scene `text` (named `test.toml`, meshes relative to the current folder).
pub fn parse(text: &str) -> LoadedScene {
    parse_named(text, "test.toml")
}

/// Parses scene `text` named `name`.
pub fn parse_named(text: &str, name: &str) -> LoadedScene {
    try_parse(text, name).unwrap_or_else(|e| panic!("{e}"))
}

/// Parses scene `text` named `name`, returning the loader's error.
pub fn try_parse(text: &str, name: &str) -> Result<LoadedScene, SceneError> {
    scene::parse(text, Path::new(name), Path::new("."))
}

/// The renderer for `scene` (its world and settings as they are) on `backend`.
pub fn renderer(scene: &LoadedScene, backend: Backend) -> Renderer {
    renderer_with_threads(scene, backend, THREADS)
}

/// The renderer for `scene` on `backend` with `threads` render threads.
pub fn renderer_with_threads(scene: &LoadedScene, backend: Backend, threads: usize) -> Renderer {
    Renderer::new(scene.world.clone(), scene.settings.clone(), backend, Some(threads))
        .unwrap_or_else(|e| panic!("{e}: {:?}", std::error::Error::source(&e)))
}

/// Renders `scene` with its settings on `backend`: the whole film, every sample.
pub fn render(scene: &LoadedScene, backend: Backend) -> Film {
    renderer(scene, backend).render(&AtomicU64::new(0)).0
}

/// Renders `job` of `scene` on the Embree backend.
pub fn render_job(scene: &LoadedScene, job: &RenderJob) -> (Film, RenderStats) {
    renderer(scene, Backend::Embree).render_job(job, &AtomicU64::new(0), &AtomicBool::new(false))
}

/// One world-space object with `mesh`.
pub fn single(mesh: TriangleMesh, range: TimeRange) -> Geometry {
    Geometry {
        spheres: Vec::new(),
        meshes: vec![mesh],
        objects: vec![Object::mesh(0, Placement::World, range)],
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
            shape: Shape::Mesh(0),
            placement: Placement::Instance(InstanceMotion::Static(Affine3A::from_translation(Vec3::new(
                -2.5, 0.0, -4.0,
            )))),
            time_range: TimeRange::FULL,
        },
        Object::mesh(2, Placement::World, TimeRange::FULL),
        Object {
            shape: Shape::Mesh(1),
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
            shape: Shape::Mesh(1),
            placement: Placement::Instance(InstanceMotion::Matrices(
                spin(Vec3::new(2.5, -1.5, -4.0)).map(|k| k.to_affine()).to_vec(),
            )),
            time_range: TimeRange::FULL,
        },
        Object {
            shape: Shape::Mesh(1),
            placement: Placement::Instance(InstanceMotion::Quaternions(
                spin(Vec3::new(0.0, -2.0, -4.5)).to_vec(),
            )),
            time_range: TimeRange::FULL,
        },
        Object {
            shape: Shape::Mesh(0),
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
    Geometry { spheres: Vec::new(), meshes: vec![sphere, cube, quad], objects }
}
