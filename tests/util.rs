//! Helpers shared by the integration tests, and the one render harness they all use: a scene
//! is loaded (or parsed from text), its settings changed as the test needs, and rendered by the
//! same [`Renderer`] the command line uses (its thread pool with flush-to-zero, its integrator
//! built from the settings).
#![allow(dead_code)] // reason: each test module uses a different subset.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64};

use glam::{UVec2, Vec3};
use strata::accel::Backend;
use strata::film::Film;
use strata::geometry::{shapes, Ray};
use strata::geometry::{Geometry, InstanceMotion, Object, Placement, Shape, TimeRange, TriangleMesh};
use strata::render::{RenderJob, RenderStats, Renderer};
use strata::sampling::{Estimator, Sampler, SamplerConfig, SamplerType};
use strata::scene::{self, LoadedScene, SceneError};

/// Render threads of every test render (images do not depend on it).
pub const THREADS: usize = 2;

/// A white floor (y = 0, 40 × 40) seen from above by the direct-lighting integrator, with a
/// material `light` (black, radiance 1) for emitters; `{extra}` is replaced by more TOML
/// (shapes or lights). The light-transport tests' one fixture.
pub const FLOOR: &str = include_str!("fixtures/floor.toml");

/// The white floor of [`FLOOR`] alone (material `white`, albedo 1; the quad y = 0, 40 × 40), for
/// scenes that need another camera or other settings than [`FLOOR`]'s.
pub const WHITE_FLOOR: &str = r#"
[materials.white]
albedo = [1, 1, 1]
[[shapes]]
type = "quad"
material = "white"
vertices = [[-20, 0, 20], [20, 0, 20], [20, 0, -20], [-20, 0, -20]]
"#;

/// [`FLOOR`] with `extra` (shapes or `[[lights]]` tables) added.
pub fn floor_scene(extra: &str) -> LoadedScene {
    parse_named(&FLOOR.replace("{extra}", extra), "floor.toml")
}

/// The repository root (the library's package folder; `cli/` for the binary's tests is one
/// below it).
pub fn root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let root = manifest.ancestors().find(|d| d.join("src/lib.rs").is_file());
    root.unwrap_or_else(|| panic!("no src/lib.rs above {}", manifest.display())).to_path_buf()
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

/// Mean and variance of `n` one-sample estimates (independent sampler, `seed`) of the radiance
/// leaving the floor (y = 0) at `x` upwards, by `renderer`'s integrator on one of its render
/// threads: the light-transport tests' closed-form checks.
pub fn estimate_at(renderer: &Renderer, x: Vec3, n: u32, seed: u64) -> Estimator<f64> {
    renderer.install(|| {
        let (integrator, ctx) = (renderer.integrator(), renderer.context());
        let mut sampler = SamplerConfig::new(SamplerType::Independent, n, seed).build();
        let mut est = Estimator::<f64>::new();
        // Look down at x from just above it, slightly tilted so the ray misses every light.
        let o = x + Vec3::new(0.0, 0.05, 0.01);
        let ray = Ray::new(o, (x - o).normalize(), 0.0);
        for i in 0..n {
            sampler.start_pixel_sample(UVec2::ZERO, i);
            est.add(integrator.li(ray, ctx, &mut sampler).radiance.x as f64);
        }
        est
    })
}

/// One world-space object with `mesh`.
pub fn single(mesh: TriangleMesh, range: TimeRange) -> Geometry {
    Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![mesh].into(),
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
            placement: Placement::Instance(Box::new(InstanceMotion::Static(Affine3A::from_translation(
                Vec3::new(-2.5, 0.0, -4.0),
            )))),
            time_range: TimeRange::FULL,
        },
        Object::mesh(2, Placement::World, TimeRange::FULL),
        Object {
            shape: Shape::Mesh(1),
            placement: Placement::Instance(Box::new(InstanceMotion::Matrices(vec![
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
            ]))),
            time_range: TimeRange::FULL,
        },
        Object {
            shape: Shape::Mesh(1),
            placement: Placement::Instance(Box::new(InstanceMotion::Matrices(
                spin(Vec3::new(2.5, -1.5, -4.0)).map(|k| k.to_affine()).to_vec(),
            ))),
            time_range: TimeRange::FULL,
        },
        Object {
            shape: Shape::Mesh(1),
            placement: Placement::Instance(Box::new(InstanceMotion::Quaternions(
                spin(Vec3::new(0.0, -2.0, -4.5)).to_vec(),
            ))),
            time_range: TimeRange::FULL,
        },
        Object {
            shape: Shape::Mesh(0),
            placement: Placement::Instance(Box::new(InstanceMotion::Static(
                Affine3A::from_scale_rotation_translation(
                    Vec3::splat(0.6),
                    Quat::IDENTITY,
                    Vec3::new(2.5, 1.5, -4.0),
                ),
            ))),
            time_range: TimeRange { start: 0.3, end: 0.7 },
        },
    ];
    Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![sphere, cube, quad].into(),
        objects,
    }
}

/// The paired A/B render of `scene` (Embree vs obvhs from the same samples, as `strata ab`).
pub fn paired_ab(scene: &LoadedScene) -> strata::compare::PairedRender {
    let (a, b) = (renderer(scene, Backend::Embree), renderer(scene, Backend::Bvh));
    strata::compare::render_paired(&a, &b, &AtomicU64::new(0)).unwrap()
}

/// The ratio `Σ a / Σ b` of paired per-seed figures `(a, b)` (e.g. the mean squared errors of
/// two samplers from the same seeds) and its standard error by the delta method over the seeds:
/// `Var(ā/b̄) ≈ (s_a² − 2q s_ab + q² s_b²) / (n b̄²)`.
pub fn pooled_ratio(pairs: &[(f64, f64)]) -> (f64, f64) {
    let n = pairs.len() as f64;
    let ma = pairs.iter().map(|p| p.0).sum::<f64>() / n;
    let mb = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let (mut va, mut vb, mut vab) = (0.0, 0.0, 0.0);
    for &(a, b) in pairs {
        va += (a - ma) * (a - ma) / (n - 1.0);
        vb += (b - mb) * (b - mb) / (n - 1.0);
        vab += (a - ma) * (b - mb) / (n - 1.0);
    }
    let q = ma / mb;
    let var_q = (va - 2.0 * q * vab + q * q * vb) / (n * mb * mb);
    (q, var_q.max(0.0).sqrt())
}

/// A random direction (uniform on the sphere), for the backends' agreement tests.
pub fn direction(rng: &mut rand_pcg::Pcg64Mcg) -> Vec3 {
    use rand::Rng;
    let z: f32 = rng.random_range(-1.0..1.0);
    let phi: f32 = rng.random_range(0.0..std::f32::consts::TAU);
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// The agreement tests' random ray: from a box around the camera-ish region, 80% towards the
/// scene's box at z in [-6, -2] and 20% in a uniform direction, at a uniform time.
pub fn ab_ray(rng: &mut rand_pcg::Pcg64Mcg) -> Ray {
    use rand::Rng;
    let o = Vec3::new(rng.random_range(-4.0..4.0), rng.random_range(-3.0..3.0), rng.random_range(-1.0..2.0));
    let target =
        Vec3::new(rng.random_range(-4.0..4.0), rng.random_range(-3.0..3.0), rng.random_range(-6.0..-2.0));
    let d = if rng.random_bool(0.8) { (target - o).normalize() } else { direction(rng) };
    Ray::new(o, d, rng.random_range(0.0..1.0))
}

/// How Embree and obvhs agree on `n` random rays ([`ab_ray`], from `seed`) at `geometry`: per
/// ray, each backend's `occluded` must match its own `intersect`; with `surfaces`, hits on the
/// same primitive must also give the same surface from the shared code (normals within 0.999,
/// points compared in [`AbAgreement::worst_dp`]).
pub fn ab_agreement(geometry: &Geometry, seed: u64, n: usize, surfaces: bool) -> AbAgreement {
    use rand::SeedableRng;
    use strata::accel;
    let embree = accel::build(Backend::Embree, geometry).unwrap();
    let bvh = accel::build(Backend::Bvh, geometry).unwrap();
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
    let mut out = AbAgreement { n, disagree: 0, hits: 0, other_prim: 0, worst_dt: 0.0, worst_dp: 0.0 };
    for _ in 0..n {
        let ray = ab_ray(&mut rng);
        let (a, b) = (embree.intersect(&ray), bvh.intersect(&ray));
        assert_eq!(embree.occluded(&ray), a.is_some(), "embree occluded/intersect disagree");
        assert_eq!(bvh.occluded(&ray), b.is_some(), "bvh occluded/intersect disagree");
        match (a, b) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                out.hits += 1;
                if (a.geom_id, a.prim_id) != (b.geom_id, b.prim_id) {
                    out.other_prim += 1;
                    continue;
                }
                out.worst_dt = out.worst_dt.max((a.t - b.t).abs() / a.t);
                if surfaces {
                    let (sa, sb) = (geometry.interaction(&ray, &a), geometry.interaction(&ray, &b));
                    out.worst_dp = out.worst_dp.max((sa.p - sb.p).length() / sa.p.length().max(1.0));
                    assert!(sa.ng.dot(sb.ng) > 0.999, "normals differ: {} vs {}", sa.ng, sb.ng);
                }
            }
            _ => out.disagree += 1,
        }
    }
    out
}

/// What [`ab_agreement`] counted.
#[derive(Debug)]
pub struct AbAgreement {
    pub n: usize,
    /// Rays one backend hit and the other missed.
    pub disagree: usize,
    pub hits: usize,
    /// Hits on a different (object, primitive).
    pub other_prim: usize,
    /// The largest |Δt|/t, and (with surfaces) |Δp|/max(|p|, 1), over same-primitive hits.
    pub worst_dt: f32,
    pub worst_dp: f32,
}

impl AbAgreement {
    /// The triangle test's bounds (tests/accel_agreement.rs, Poisson upper limits from seeds
    /// 0..16, see there), which the sphere and segment tests took before they first ran: at most
    /// 2 hit/miss disagreements in 10⁵ rays, at most 5 different primitives, |Δt|/t and |Δp| <
    /// 10⁻⁴, and at least a fifth of the rays hitting something.
    pub fn assert_within_bounds(&self, what: &str) {
        eprintln!(
            "{what}: hit/miss disagree on {} of {}, other primitive on {} of {} hits, worst |dt|/t {:e}, worst |dp| {:e}",
            self.disagree, self.n, self.other_prim, self.hits, self.worst_dt, self.worst_dp
        );
        assert!(self.hits > self.n / 5, "{what}: too few hits ({}) for a meaningful test", self.hits);
        assert!(self.disagree <= 2, "{what}: hit/miss disagree on {} of {} rays", self.disagree, self.n);
        assert!(
            self.other_prim <= 5,
            "{what}: different primitive on {} of {} hits",
            self.other_prim,
            self.hits
        );
        assert!(self.worst_dt < 1e-4, "{what}: worst relative t difference {}", self.worst_dt);
        assert!(self.worst_dp < 1e-4, "{what}: worst relative point difference {}", self.worst_dp);
    }
}
