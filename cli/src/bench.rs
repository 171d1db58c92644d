//! `strata bench`: rays per second for both backends on a ~1M-triangle mesh — coherent primary
//! rays and incoherent rays — at each thread count, plus the acceleration-structure build time.
//! For Embree it also traces the same rays in a bare loop that calls `rtcIntersect1` directly on
//! rays already in Embree's layout ([`strata::accel::embree::bare`]), and prints the wrapper's
//! speed as a fraction of that (issue 10's goal: at least 90%).
//! A benchmark, not a test: run it on a quiet machine and compare ratios within one run.

use std::process::ExitCode;
use std::time::Instant;

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;

use strata::accel::embree::bare::BareRays;
use strata::accel::embree::EmbreeAccel;
use strata::accel::{self, Accel, Backend};
use strata::geometry::shapes;
use strata::geometry::Ray;
use strata::geometry::{Geometry, Object, Placement, TimeRange};

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Icosphere subdivision level of the test mesh (8 = 1.31M triangles, 7 = 328k).
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=9))]
    pub level: u32,
    /// Rays per measurement.
    #[arg(long, default_value_t = 2_000_000, value_parser = clap::value_parser!(u64).range(1000..))]
    pub rays: u64,
    /// Thread counts to measure.
    #[arg(long, value_delimiter = ',', default_values_t = [1u32, 2])]
    pub threads: Vec<u32>,
    /// Print one JSON object per line.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct Row {
    backend: Backend,
    triangles: usize,
    build_seconds: f64,
    threads: u32,
    kind: &'static str,
    mrays_per_second: f64,
    /// Embree only: the same rays in the bare `rtcIntersect1` loop.
    #[serde(skip_serializing_if = "Option::is_none")]
    bare_mrays_per_second: Option<f64>,
}

/// A bumpy sphere (so the BVH has real work), centred at the origin.
fn test_geometry(level: u32) -> Geometry {
    let mut mesh = shapes::sphere(Vec3::ZERO, 1.0, level);
    for p in &mut mesh.positions[0] {
        let bump = 1.0 + 0.05 * (12.0 * p.x).sin() * (9.0 * p.y).cos() * (7.0 * p.z).sin();
        *p *= bump;
    }
    mesh.normals = None;
    Geometry {
        spheres: Vec::new(),
        segments: Vec::new(),
        disks: Vec::new(),
        meshes: vec![mesh].into(),
        objects: vec![Object::mesh(0, Placement::World, TimeRange::FULL)],
    }
}

/// Camera rays from a 1024-wide grid at z = 3 looking at the sphere (coherent).
fn primary(i: u64) -> Ray {
    let (x, y) = ((i % 1024) as f32 / 1024.0, ((i / 1024) % 1024) as f32 / 1024.0);
    let d = Vec3::new((x - 0.5) * 0.9, (y - 0.5) * 0.9, -1.0).normalize();
    Ray::new(Vec3::new(0.0, 0.0, 3.0), d, 0.0)
}

/// Rays from random points near the surface in random directions (incoherent).
fn incoherent(rng: &mut Pcg64Mcg) -> Ray {
    let dir = |rng: &mut Pcg64Mcg| {
        let z: f32 = rng.random_range(-1.0..1.0);
        let phi: f32 = rng.random_range(0.0..std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    };
    let o = dir(rng) * rng.random_range(0.5f32..1.5);
    Ray::new(o, dir(rng), 0.0)
}

/// Measurements per cell, of which the fastest is printed.
const REPEATS: usize = 3;

/// Rays per chunk of work handed to a thread.
const CHUNK: usize = 4096;

/// Million rays per second through the `Accel` interface.
fn measure(accel: &dyn Accel, rays: &[Ray], pool: &rayon::ThreadPool) -> f64 {
    let start = Instant::now();
    let hits: usize = pool.install(|| {
        rays.par_chunks(CHUNK).map(|c| c.iter().filter(|r| accel.intersect(r).is_some()).count()).sum()
    });
    let t = start.elapsed().as_secs_f64();
    std::hint::black_box(hits);
    rays.len() as f64 / t / 1e6
}

/// Million rays per second of the bare `rtcIntersect1` loop on the same rays, chunked the same.
fn measure_bare(accel: &EmbreeAccel, rays: &BareRays, pool: &rayon::ThreadPool) -> f64 {
    let start = Instant::now();
    let hits: usize = pool.install(|| {
        (0..rays.len().div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| rays.count_hits(accel, c * CHUNK, ((c + 1) * CHUNK).min(rays.len())))
            .sum()
    });
    let t = start.elapsed().as_secs_f64();
    std::hint::black_box(hits);
    rays.len() as f64 / t / 1e6
}

pub fn run(args: &BenchArgs) -> anyhow::Result<ExitCode> {
    let geometry = std::sync::Arc::new(test_geometry(args.level));
    let triangles = geometry.triangle_count();
    let primary_rays: Vec<Ray> = (0..args.rays).map(primary).collect();
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let incoherent_rays: Vec<Ray> = (0..args.rays).map(|_| incoherent(&mut rng)).collect();
    let bare = [BareRays::new(&primary_rays), BareRays::new(&incoherent_rays)];
    if !args.json {
        println!("{triangles} triangles, {} rays per measurement", args.rays);
        println!(
            "{:<8} {:>9} {:>8} {:>18} {:>18}   of bare Embree",
            "backend", "build s", "threads", "primary Mrays/s", "incoherent Mrays/s"
        );
    }
    for backend in [Backend::Embree, Backend::Bvh] {
        let start = Instant::now();
        // The same `dyn Accel` call the renderer makes; for Embree also the concrete scene.
        let (embree_owned, bvh_owned);
        let (accel, embree): (&dyn Accel, Option<&EmbreeAccel>) = match backend {
            Backend::Embree => {
                embree_owned = EmbreeAccel::build(&geometry)?;
                (&embree_owned, Some(&embree_owned))
            }
            Backend::Bvh => {
                bvh_owned = accel::build_shared(backend, &geometry)?;
                (bvh_owned.as_ref(), None)
            }
        };
        let build = start.elapsed().as_secs_f64();
        for &threads in &args.threads {
            let pool = strata::render::thread_pool(Some(threads as usize))?;
            let mut cells = Vec::new();
            let mut rows = Vec::new();
            for (i, (kind, rays)) in
                [("primary", &primary_rays), ("incoherent", &incoherent_rays)].into_iter().enumerate()
            {
                // Best of REPEATS, the wrapper and the bare loop alternating, so that a noisy
                // moment of the machine does not land on one side only.
                let mut m = 0.0f64;
                let mut bare_m: Option<f64> = None;
                for _ in 0..REPEATS {
                    m = m.max(measure(accel, rays, &pool));
                    if let Some(e) = embree {
                        let b = measure_bare(e, &bare[i], &pool);
                        bare_m = Some(bare_m.map_or(b, |x| x.max(b)));
                    }
                }
                if let Some(b) = bare_m {
                    cells.push(format!("{kind} {:.0}%", 100.0 * m / b));
                }
                rows.push(Row {
                    backend,
                    triangles,
                    build_seconds: build,
                    threads,
                    kind,
                    mrays_per_second: m,
                    bare_mrays_per_second: bare_m,
                });
            }
            if args.json {
                for row in &rows {
                    println!("{}", serde_json::to_string(row)?);
                }
            } else {
                println!(
                    "{:<8} {:>9.3} {:>8} {:>18.2} {:>18.2}   {}",
                    backend.to_string(),
                    build,
                    threads,
                    rows[0].mrays_per_second,
                    rows[1].mrays_per_second,
                    if cells.is_empty() { "-".to_string() } else { cells.join(", ") }
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
