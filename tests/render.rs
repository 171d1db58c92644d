//! The renderer end to end: determinism, backend A/B on the shipped scenes, a furnace test
//! with a closed-form answer, and the Cornell box against its converged reference.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64};

use strata::accel::{self, Backend};
use strata::cli::ab::compare;
use strata::film::Film;
use strata::integrator::Integrator;
use strata::render::{render, render_job, RenderJob, RenderOptions};
use strata::scene::{self, Scene};

use crate::util;

fn render_scene(scene: &Scene, backend: Backend, spp: u32, seed: u64, threads: usize) -> Film {
    let accel = accel::build(backend, &scene.geometry).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| accel::embree::enable_flush_to_zero())
        .build()
        .unwrap();
    let integrator = Integrator::for_scene(scene);
    let progress = AtomicU64::new(0);
    let options = RenderOptions { spp, seed, sampler: scene.film.sampler };
    pool.install(|| render(scene, accel.as_ref(), &integrator, &options, &progress)).0
}

/// The image mean and its standard error (pixels are independent estimates).
fn mean_and_error(film: &Film) -> ([f64; 3], [f64; 3]) {
    let n = film.pixels.len() as f64;
    let mut mean = [0.0; 3];
    let mut var = [0.0; 3];
    for p in &film.pixels {
        let v = p.mean_variance();
        for c in 0..3 {
            mean[c] += p.mean[c] / n;
            var[c] += v[c] / (n * n);
        }
    }
    (mean, var.map(f64::sqrt))
}

backend_test!(same_seed_same_image_at_any_thread_count_and_pass_split, |backend| {
    // The accelerator is built inside each pool too (obvhs builds its BLAS in parallel).
    let mut scene = scene::load(&util::scene_path("cornell-box")).unwrap();
    scene.film.width = 40;
    scene.film.height = 40;
    scene.camera = scene.camera.resized(40, 40);
    let options = RenderOptions { spp: 19, seed: 5, sampler: scene.film.sampler };
    let render_in = |threads: usize, range: Option<std::ops::Range<u32>>, options: RenderOptions| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .start_handler(|_| accel::embree::enable_flush_to_zero())
            .build()
            .unwrap();
        pool.install(|| {
            let accel = accel::build(backend, &scene.geometry).unwrap();
            let job = RenderJob { sample_range: range, ..RenderJob::new(options) };
            let integrator = Integrator::for_scene(&scene);
            render_job(&scene, accel.as_ref(), &integrator, &job, &AtomicU64::new(0), &AtomicBool::new(false))
                .0
        })
    };
    let one = render_in(1, None, options);
    let two = render_in(2, None, options);
    assert!(one == two, "{backend:?}: the thread count changed the image");
    // Uneven sample ranges (so uneven passes: 1 | 1, 2 | 1 | 1, 2, 3 | 1, 2, 4, 1), merged in
    // order, at one and two threads, give the same estimates as the whole render's passes of
    // 1, 2, 4, 8, 4.
    for threads in [1, 2] {
        let mut merged = Film::new(40, 40);
        for r in [0..1, 1..4, 4..5, 5..11, 11..19] {
            merged.merge(&render_in(threads, Some(r), options));
        }
        for (a, b) in one.pixels.iter().zip(&merged.pixels) {
            assert_eq!(
                (a.count, a.sum, a.estimate()),
                (b.count, b.sum, b.estimate()),
                "{backend:?}, {threads} threads"
            );
        }
    }
    let other_seed = render_in(2, None, RenderOptions { seed: 6, ..options });
    assert!(one != other_seed, "the seed has no effect");
});

fn ab_passes(name: &str, spp: u32) {
    let scene = scene::load(&util::scene_path(name)).unwrap();
    let a = render_scene(&scene, Backend::Embree, spp, 1, 2);
    let b = render_scene(&scene, Backend::Bvh, spp, 1, 2);
    let c = compare(&a, &b);
    eprintln!("{name}: {c:?}");
    assert!(c.differing_pixels_percent <= 0.5, "{name}: {c:?}");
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
    let scene = scene::parse(text, Path::new("furnace.toml"), Path::new(".")).unwrap();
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
    let scene = scene::load(&util::scene_path("cornell-box")).unwrap();
    assert_eq!((scene.film.width, scene.film.height, scene.max_depth), (256, 256, 8));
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
    let scene = scene::load(&util::scene_path("cornell-box")).unwrap();
    let idx = scene.object_names.iter().position(|n| n == "small box").unwrap();
    let mesh = &scene.geometry.meshes[scene.geometry.objects[idx].mesh as usize];
    for corner in [glam::Vec3::new(0.13582, -1.0, 0.005_397_06), glam::Vec3::new(0.53418, -0.4, 0.754_603)] {
        let nearest = mesh.positions[0].iter().map(|p| (*p - corner).length()).fold(f32::INFINITY, f32::min);
        assert!(nearest < 1e-4, "corner {corner} is {nearest} from the mesh");
    }
}

#[test]
fn ab_light_transport_scenes() {
    for name in ["soft-shadows", "lights", "env-map", "mis"] {
        ab_passes(name, 8);
    }
}
