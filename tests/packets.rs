//! The packet render path against the scalar one: the same samples, so the same image where
//! the batch queries give the single-ray hits (static geometry), and an image that no
//! comparison can tell apart where Embree's packet kernels round moving geometry differently;
//! and the same image at any thread count.

use std::sync::atomic::{AtomicBool, AtomicU64};

use strata::accel::Backend;
use strata::film::Film;
use strata::integrator::IntegratorType;
use strata::render::{Adaptive, RenderJob, RenderPath};
use strata::scene::LoadedScene;

use crate::util;

/// `scene` at 32 × 24 pixels and `spp` samples.
fn small(name: &str, spp: u32) -> LoadedScene {
    let mut s = util::load(name);
    s.set_resolution(32, 24);
    s.settings.film.spp = spp;
    s
}

/// Renders `job` of `scene` with `path` on `backend` with `threads` threads.
fn render(scene: &LoadedScene, path: RenderPath, backend: Backend, threads: usize, job: &RenderJob) -> Film {
    let mut s = scene.clone();
    s.settings.render_path = path;
    let r = util::renderer_with_threads(&s, backend, threads);
    r.render_job(job, &AtomicU64::new(0), &AtomicBool::new(false)).0
}

/// The packet path's bookkeeping (lane refill, result slots, crop, sample range, per-pixel
/// caps under adaptive sampling) against the scalar path, bit for bit: the obvhs backend's
/// batches are its single-ray queries, so forcing it onto the packet path must give the scalar
/// path's films exactly, pixel statistics and first-hit AOVs, for the path and direct
/// integrators.
#[test]
fn packet_path_is_the_scalar_path_where_batches_are_single_rays() {
    let aovs = RenderJob { first_hit_aovs: true, ..Default::default() };
    let partial = RenderJob {
        crop: Some(strata::render::Window { x0: 3, y0: 5, x1: 29, y1: 20 }),
        sample_range: Some(2..7),
        ..Default::default()
    };
    let adaptive =
        RenderJob { adaptive: Some(Adaptive { target: 0.2, floor: 0.01, min_spp: 2 }), ..Default::default() };
    for (name, integrator) in [("cornell-box", IntegratorType::Path), ("materials", IntegratorType::Direct)] {
        let mut scene = small(name, 8);
        scene.settings.integrator = integrator;
        for (what, job) in [("aovs", &aovs), ("crop and sample range", &partial), ("adaptive", &adaptive)] {
            let a = render(&scene, RenderPath::Auto, Backend::Bvh, 2, job);
            let b = render(&scene, RenderPath::Packet, Backend::Bvh, 2, job);
            assert!(a.pixels == b.pixels, "{name} {what}: packet image differs");
            assert!(a.aovs == b.aovs, "{name} {what}: packet AOVs differ");
            if what == "adaptive" {
                let counts: Vec<u32> = a.pixels.iter().map(|p| p.count()).collect();
                assert!(counts.iter().min() < counts.iter().max(), "adaptive caps did not vary");
            }
        }
    }
}

/// Embree's packet kernels compute some hits with other rounding than its single-ray kernels
/// (tests/accel_agreement.rs bounds the difference), so the packet image equals the scalar one
/// only up to that rounding, and a path that grazes an edge may now and then go another way.
/// From the same samples, then, no pixel may differ beyond its noise (the independent-samples
/// model of [`strata::compare::compare`], 4 standard errors: looser than a paired comparison,
/// but it catches any bias a wrong lane bookkeeping would give, e.g. a sample in the wrong
/// pixel or a shadow ray resolved on the wrong path), on every shipped scene but the slow
/// ones, for the path and direct integrators.
#[test]
fn packet_path_agrees_with_the_scalar_path_on_embree() {
    for name in ["cornell-box", "materials", "mis", "env-map", "dof", "lights", "soft-shadows", "motion-blur"]
    {
        for integrator in [IntegratorType::Path, IntegratorType::Direct] {
            let mut scene = small(name, 8);
            scene.settings.integrator = integrator;
            let job = RenderJob::default();
            let scalar = render(&scene, RenderPath::Scalar, Backend::Embree, 2, &job);
            let packet = render(&scene, RenderPath::Auto, Backend::Embree, 2, &job);
            let c = strata::compare::compare(&scalar, &packet);
            let exact = scalar.pixels.iter().zip(&packet.pixels).filter(|(a, b)| a == b).count();
            eprintln!("{name} {integrator}: {exact} of {} pixels bit-identical, {c:?}", scalar.pixels.len());
            assert_eq!(c.differing_pixels_percent, 0.0, "{name} {integrator}: {c:?}");
        }
    }
}

/// The packet path's image depends neither on the thread count nor on how the samples are
/// split into passes or sample ranges: Embree's answer for a lane does not depend on the
/// other lanes of its packet, and each path's numbers come from its own pixel and index.
/// (`dof` and `motion-blur`: scenes where the packet image is not the scalar one.)
#[test]
fn packet_path_is_independent_of_threads_and_passes() {
    for name in ["dof", "motion-blur"] {
        let scene = small(name, 8);
        let job = RenderJob::default();
        let one = render(&scene, RenderPath::Packet, Backend::Embree, 1, &job);
        let three = render(&scene, RenderPath::Packet, Backend::Embree, 3, &job);
        assert!(one.pixels == three.pixels, "{name}: packet image depends on the thread count");
        let mut merged = Film::new(32, 24);
        for range in [0..3, 3..4, 4..8] {
            let part = RenderJob { sample_range: Some(range), ..Default::default() };
            merged.merge(&render(&scene, RenderPath::Packet, Backend::Embree, 2, &part));
        }
        for (a, b) in one.pixels.iter().zip(&merged.pixels) {
            assert_eq!(
                (a.count(), a.sum()),
                (b.count(), b.sum()),
                "{name}: sample ranges change the samples"
            );
        }
    }
}
