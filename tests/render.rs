//! The renderer end to end: determinism, backend A/B on the shipped scenes, a furnace test
//! with a closed-form answer, and the Cornell box against its converged reference.

use std::sync::atomic::{AtomicBool, AtomicU64};

use strata::accel::Backend;
use strata::compare::{compare, compare_paired, render_paired, DEFAULT_TOLERANCE_PERCENT};
use strata::film::Film;
use strata::render::RenderJob;
use strata::scene::LoadedScene;

use crate::util;

/// Renders `scene` on `backend` with `spp` and `seed` on `threads` render threads.
fn render_scene(scene: &LoadedScene, backend: Backend, spp: u32, seed: u64, threads: usize) -> Film {
    let mut s = scene.clone();
    s.settings.film.spp = spp;
    s.settings.film.seed = seed;
    util::renderer_with_threads(&s, backend, threads).render(&std::sync::atomic::AtomicU64::new(0)).0
}

/// The image mean and its standard error (pixels are independent estimates).
fn mean_and_error(film: &Film) -> ([f64; 3], [f64; 3]) {
    let n = film.pixels.len() as f64;
    let mut mean = [0.0; 3];
    let mut var = [0.0; 3];
    for p in &film.pixels {
        let v = p.mean_variance();
        for c in 0..3 {
            mean[c] += p.mean()[c] / n;
            var[c] += v[c] / (n * n);
        }
    }
    (mean, var.map(f64::sqrt))
}

backend_test!(same_seed_same_image_at_any_thread_count_and_pass_split, |backend| {
    let mut scene = util::load("cornell-box");
    scene.set_resolution(40, 40);
    scene.settings.film.spp = 19;
    scene.settings.film.seed = 5;
    let render_in = |threads: usize, range: Option<std::ops::Range<u32>>, scene: &LoadedScene| {
        // The acceleration structure is built on a pool of the same size too (obvhs builds its
        // BLAS in parallel).
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let renderer = pool.install(|| util::renderer_with_threads(scene, backend, threads));
        let job = RenderJob { sample_range: range, ..RenderJob::default() };
        renderer.render_job(&job, &AtomicU64::new(0), &AtomicBool::new(false)).0
    };
    let one = render_in(1, None, &scene);
    let two = render_in(2, None, &scene);
    assert!(one == two, "{backend:?}: the thread count changed the image");
    // Uneven sample ranges (so uneven passes: 1 | 1, 2 | 1 | 1, 2, 3 | 1, 2, 4, 1), merged in
    // order, at one and two threads, give the same estimates as the whole render's passes of
    // 1, 2, 4, 8, 4.
    for threads in [1, 2] {
        let mut merged = Film::new(40, 40);
        for r in [0..1, 1..4, 4..5, 5..11, 11..19] {
            merged.merge(&render_in(threads, Some(r), &scene));
        }
        for (a, b) in one.pixels.iter().zip(&merged.pixels) {
            assert_eq!(
                (a.count(), a.sum(), a.estimate()),
                (b.count(), b.sum(), b.estimate()),
                "{backend:?}, {threads} threads"
            );
        }
    }
    let mut other = scene.clone();
    other.settings.film.seed = 6;
    assert!(one != render_in(2, None, &other), "the seed has no effect");
});

/// `strata ab` on a shipped scene at `spp`, seed 1: the paired comparison passes at the default
/// tolerance (every shipped scene measures 0.000% here; docs/light-transport.md).
fn ab_passes(name: &str, spp: u32) {
    let mut scene = util::load(name);
    (scene.settings.film.spp, scene.settings.film.seed) = (spp, 1);
    let p = util::paired_ab(&scene);
    let c = compare_paired(&p);
    eprintln!("{name}: {c:?} (the independent model: {:.3}%)", compare(&p.a, &p.b).differing_pixels_percent);
    assert!(c.differing_pixels_percent <= DEFAULT_TOLERANCE_PERCENT, "{name}: {c:?}");
}

#[test]
fn ab_cornell_box() {
    ab_passes("cornell-box", 16);
}

#[test]
fn ab_motion_blur() {
    ab_passes("motion-blur", 16);
}

#[test]
fn ab_materials() {
    ab_passes("materials", 4);
}

backend_test!(furnace_enclosure_has_the_geometric_series, |backend| {
    // Inside a closed box whose every surface has albedo a and emits Le (both sides), the
    // radiance with max depth D (segments) is Le·(1 + a + … + a^(D−1)). (Flat faces: shading
    // normals would break the enclosure's energy balance.)
    let text = r#"
        [camera]
        from = [0, 0, 0]
        to = [0, 0, -1]
        fov = 90
        [film]
        resolution = [16, 16]
        [render]
        max_depth = 5
        [materials.wall]
        albedo = [0.5, 0.8, 0.95]
        emission = [1, 1, 1]
        two_sided = true
        [[shapes]]
        type = "box"
        material = "wall"
        transform = { scale = [2, 1.5, 3] }
    "#;
    let scene = util::parse_named(text, "furnace.toml");
    let film = render_scene(&scene, backend, 64, 9, 2);
    let (mean, err) = mean_and_error(&film);
    for (c, a) in [0.5f64, 0.8, 0.95].into_iter().enumerate() {
        let truth = (1.0 - a.powi(5)) / (1.0 - a);
        let z = (mean[c] - truth) / err[c].max(1e-12);
        eprintln!("channel {c}: {:.5} vs {truth:.5} (z = {z:.2})", mean[c]);
        assert!(z.abs() < 4.0, "channel {c}: mean {} truth {truth} stderr {}", mean[c], err[c]);
    }
});

#[test]
fn cornell_box_matches_the_converged_reference() {
    // ../shared/docs/cornell-box.md: Mitsuba 3 at 32768 spp, mean 0.11788, R 0.1924, G 0.1253, B 0.0359.
    let scene = util::load("cornell-box");
    let s = &scene.settings;
    assert_eq!((s.film.width, s.film.height, s.max_depth), (256, 256, 8));
    let film = render_scene(&scene, Backend::Embree, 256, 0, 2);
    let (mean, per) = film.mean();
    eprintln!("cornell box: mean {mean:.5}, per channel {per:.4?}");
    assert!((mean / 0.11788 - 1.0).abs() < 0.005, "image mean {mean}");
    for (c, r) in [0.1924, 0.1253, 0.0359].into_iter().enumerate() {
        assert!((per[c] / r - 1.0).abs() < 0.01, "channel {c}: {} vs {r}", per[c]);
    }
}

#[test]
fn cornell_box_geometry_matches_the_spec_corners() {
    // The small box's world-space corners from the spec, local signs −−− and +++.
    let scene = util::load("cornell-box").world;
    let idx = scene.object_named("small box").unwrap() as usize;
    let mesh = &scene.geometry.meshes.get(scene.geometry.objects[idx].mesh_id().unwrap()).to_mesh();
    for corner in [glam::Vec3::new(0.13582, -1.0, 0.005_397_06), glam::Vec3::new(0.53418, -0.4, 0.754_603)] {
        let nearest = mesh.positions[0].iter().map(|p| (*p - corner).length()).fold(f32::INFINITY, f32::min);
        assert!(nearest < 1e-4, "corner {corner} is {nearest} from the mesh");
    }
}

#[test]
fn ab_light_transport_scenes() {
    for name in ["soft-shadows", "line-lights", "lights", "env-map", "mis"] {
        ab_passes(name, 8);
    }
}

/// The albedo AOV of ambient occlusion shows a material's texture, as the path tracer's does:
/// both report `bsdf_at(uv)` at the first hit of the same camera rays, so the layers are
/// identical, and a checkerboard of 0.9 and 0.1 shows both colours (the old placeholder colour
/// was 0.5 everywhere).
#[test]
fn ambient_occlusion_albedo_shows_the_texture() {
    let text = r#"
        [camera]
        from = [0, 0, 3]
        to = [0, 0, 0]
        fov = 40
        [film]
        resolution = [32, 32]
        spp = 4
        [materials.board]
        albedo = { checker = { a = 0.9, b = 0.1, scale = 4 } }
        [[shapes]]
        type = "quad"
        material = "board"
        vertices = [[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, 2, 0]]
    "#;
    let mut scene = util::parse(text);
    let job = RenderJob { first_hit_aovs: true, ..RenderJob::default() };
    let path = util::render_job(&scene, &job).0;
    scene.settings.integrator = strata::integrator::IntegratorType::Ao;
    let ao = util::render_job(&scene, &job).0;
    assert_eq!(ao.aovs.len(), 32 * 32);
    assert_eq!(ao.aovs, path.aovs, "AO and path tracing disagree on the first-hit AOVs");
    let albedo: Vec<f64> = ao.aovs.iter().map(|a| a.albedo[0]).collect();
    let (lo, hi) = albedo.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &a| (lo.min(a), hi.max(a)));
    assert!(lo < 0.1 + 1e-6 && hi > 0.9 - 1e-6, "the albedo AOV does not show the checkerboard: {lo}..{hi}");
}

/// `render.max_depth` is capped as `--max-depth` is (issue 15: unbounded depth is unbounded
/// work per sample), with an error naming the key.
#[test]
fn scene_max_depth_is_capped_like_the_command_line() {
    let text =
        |d: u32| format!("[camera]\nfrom = [0, 0, 1]\nto = [0, 0, 0]\nfov = 40\n[render]\nmax_depth = {d}\n");
    let limit = strata::integrator::MAX_DEPTH_LIMIT;
    assert_eq!(util::parse(&text(limit)).settings.max_depth, limit);
    let e = util::try_parse(&text(limit + 1), "t.toml").unwrap_err().to_string();
    assert!(e.contains("render.max_depth") && e.contains("1024"), "{e}");
}

// -------------------------------------------------------------------------------------------
// The paired A/B noise model (issue 12 item 8). "Backend bugs" are injected by rendering the
// second image from an edited world on the same backend: the comparison sees only two
// renderers that should agree sample for sample. Seed 1 throughout, fixed in advance.

/// The Cornell box at 64 × 64 and `spp`, seed 1, from `text` (the shipped file, edited).
fn cornell_from(text: &str, spp: u32) -> LoadedScene {
    let path = util::scene_path("cornell-box");
    let mut scene = strata::scene::parse(text, &path, path.parent().unwrap()).unwrap();
    scene.set_resolution(64, 64);
    (scene.settings.film.spp, scene.settings.film.seed) = (spp, 1);
    scene
}

/// The paired render of `a` and `b` on Embree.
fn paired(a: &LoadedScene, b: &LoadedScene) -> strata::compare::PairedRender {
    let (ra, rb) = (util::renderer(a, Backend::Embree), util::renderer(b, Backend::Embree));
    render_paired(&ra, &rb, &AtomicU64::new(0)).unwrap()
}

#[test]
fn paired_render_films_are_each_backends_own_render() {
    let scene = cornell_from(&std::fs::read_to_string(util::scene_path("cornell-box")).unwrap(), 4);
    let p = util::paired_ab(&scene);
    assert!(p.a == util::render(&scene, Backend::Embree), "the paired Embree film differs from a render");
    assert!(p.b == util::render(&scene, Backend::Bvh), "the paired obvhs film differs from a render");
    assert_eq!(p.invalid_pairs, 0);
    let mut other = scene.clone();
    other.settings.film.spp = 8;
    let (ra, rb) = (util::renderer(&scene, Backend::Embree), util::renderer(&other, Backend::Bvh));
    assert!(render_paired(&ra, &rb, &AtomicU64::new(0)).is_err(), "different settings were paired");
}

#[test]
fn paired_identical_renders_never_differ() {
    let scene = cornell_from(&std::fs::read_to_string(util::scene_path("cornell-box")).unwrap(), 8);
    let p = paired(&scene, &scene);
    assert!(p.diff.iter().all(|d| d.mean() == [0.0; 3] && d.variance() == [0.0; 3]));
    let c = compare_paired(&p);
    assert_eq!((c.differing_pixels_percent, c.rmse, c.max_abs_diff), (0.0, 0.0, 0.0));
}

#[test]
fn ab_catches_a_one_percent_shading_bias_the_independent_model_passes() {
    // The second renderer shades the small box with 99% of its albedo (a "backend" whose
    // shading of one object is biased by 1%). At 16 spp the independent model's σ of a pixel
    // difference is about 10% of the pixel, so a 1% shift is invisible to it; the paired
    // differences are about 1% of every sample on the box, with a spread of about 1% of the
    // samples' own, so their z is about the pixel's own signal-to-noise ratio.
    let text = std::fs::read_to_string(util::scene_path("cornell-box")).unwrap();
    let with_box = |albedo: &str| {
        text.replace("name = \"small box\"\nmaterial = \"white\"", "name = \"small box\"\nmaterial = \"box\"")
            + &format!("\n[materials.box]\nalbedo = {albedo}\n")
    };
    let a = cornell_from(&with_box("[0.725, 0.71, 0.68]"), 16);
    let b = cornell_from(&with_box("[0.71775, 0.7029, 0.6732]"), 16);
    let p = paired(&a, &b);
    let (new, old) = (compare_paired(&p), compare(&p.a, &p.b));
    eprintln!("1% bias on the small box: paired {new:?}; independent {old:?}");
    assert!(old.differing_pixels_percent <= 0.5, "the old model already failed: {old:?}");
    // Flagged: the box's pixels whose own signal-to-noise ratio at 16 spp exceeds 4 (its lit
    // top, 0.66% of the image, measured), far beyond the default tolerance.
    assert!(new.differing_pixels_percent > DEFAULT_TOLERANCE_PERCENT, "the paired model passed: {new:?}");
}

#[test]
fn ab_catches_a_few_wrong_pixels_the_independent_model_allowed() {
    // The second renderer sees a black 0.16 × 0.16 patch on the back wall (a "backend" that
    // resolves ~9 of 4096 pixels' rays differently, 0.2%): under the old 0.5% allowance this
    // passed whatever the noise model (both flag about 0.2% here); the paired default
    // tolerance, 0.01%, fails it.
    let text = std::fs::read_to_string(util::scene_path("cornell-box")).unwrap();
    let patch = "\n[materials.black]\nalbedo = [0, 0, 0]\n[[shapes]]\ntype = \"quad\"\nmaterial = \"black\"\n\
                 vertices = [[0.42, 0.32, -0.99], [0.58, 0.32, -0.99], [0.58, 0.48, -0.99], [0.42, 0.48, -0.99]]\n";
    let (a, b) = (cornell_from(&text, 16), cornell_from(&(text.clone() + patch), 16));
    let p = paired(&a, &b);
    let (new, old) = (compare_paired(&p), compare(&p.a, &p.b));
    eprintln!("black patch: paired {new:?}; independent {old:?}");
    assert!(old.differing_pixels_percent <= 0.5, "the old model already failed: {old:?}");
    assert!(new.differing_pixels_percent > DEFAULT_TOLERANCE_PERCENT, "the paired model passed: {new:?}");
}
