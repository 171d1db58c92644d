//! `strata bench`: rays per second for both backends on a ~1M-triangle mesh — coherent primary
//! rays and incoherent rays — at each thread count, plus the acceleration-structure build time.
//! A benchmark, not a test: run it on a quiet machine and compare ratios within one run.

use std::process::ExitCode;
use std::time::Instant;

use glam::Vec3;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::Serialize;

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
        meshes: vec![mesh],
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

fn measure(accel: &dyn Accel, rays: &[Ray], pool: &rayon::ThreadPool) -> f64 {
    let start = Instant::now();
    let hits: usize = pool.install(|| {
        rays.par_chunks(4096).map(|c| c.iter().filter(|r| accel.intersect(r).is_some()).count()).sum()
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
    if !args.json {
        println!("{triangles} triangles, {} rays per measurement", args.rays);
        println!(
            "{:<8} {:>9} {:>8} {:>18} {:>18}",
            "backend", "build s", "threads", "primary Mrays/s", "incoherent Mrays/s"
        );
    }
    for backend in [Backend::Embree, Backend::Bvh] {
        let start = Instant::now();
        let accel = accel::build_shared(backend, &geometry)?;
        let build = start.elapsed().as_secs_f64();
        for &threads in &args.threads {
            let pool = strata::render::thread_pool(Some(threads as usize))?;
            let p = measure(accel.as_ref(), &primary_rays, &pool);
            let q = measure(accel.as_ref(), &incoherent_rays, &pool);
            if args.json {
                for (kind, m) in [("primary", p), ("incoherent", q)] {
                    let row =
                        Row { backend, triangles, build_seconds: build, threads, kind, mrays_per_second: m };
                    println!("{}", serde_json::to_string(&row)?);
                }
            } else {
                println!("{:<8} {:>9.3} {:>8} {:>18.2} {:>18.2}", backend.to_string(), build, threads, p, q);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
