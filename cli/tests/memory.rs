//! Peak resident memory per object and per triangle, through the binary (issue 10's memory
//! targets; the film's per-pixel bound is in `production.rs`). Each bound is the peak of a large
//! scene minus the peak of a small one of the same kind, divided by the difference in objects or
//! triangles, so the fixed cost (libraries, Embree's and OpenImageIO's start-up) cancels.

use std::path::Path;
use std::process::Command;

/// The peak resident memory (KiB) of `strata render SCENE ARGS` run in `dir`, as the render
/// prints it after writing its image (`VmHWM`, the kernel's high-water mark: sampling it from
/// outside misses what the last milliseconds add, such as the image writer's plug-ins).
fn peak_kib(dir: &Path, scene: &str, args: &[&str]) -> u64 {
    let out = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["render", scene, "--threads", "2", "--quiet", "--resolution", "16x16", "--spp", "1"])
        .args(args)
        .args(["-o", "x.exr"])
        .current_dir(dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mb: f64 = stdout
        .lines()
        .find_map(|l| l.strip_prefix("peak resident memory "))
        .and_then(|l| l.strip_suffix(" MB"))
        .unwrap_or_else(|| panic!("no peak memory in {stdout:?}"))
        .parse()
        .unwrap();
    (mb * 1e6 / 1024.0) as u64
}

/// Bytes per unit between a small and a large case.
fn per_unit(small: (u64, usize), large: (u64, usize)) -> f64 {
    assert!(large.0 > small.0, "no growth measured ({} -> {} KiB)", small.0, large.0);
    (large.0 - small.0) as f64 * 1024.0 / (large.1 - small.1) as f64
}

/// A scene of `n` separate quads (each its own `[[shapes]]` table, 4 corners) under one light.
fn quads(n: usize) -> String {
    let mut s = String::from(
        "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.white]\nalbedo = 0.5\n\
         [materials.light]\nemission = [4, 4, 4]\n[[shapes]]\ntype = \"quad\"\nmaterial = \"light\"\n\
         vertices = [[-1, 3, -1], [1, 3, -1], [1, 3, 1], [-1, 3, 1]]\n",
    );
    for i in 0..n {
        let (x, y) = ((i % 400) as f32 * 0.01 - 2.0, (i / 400) as f32 * 0.01 - 1.25);
        let (x1, y1) = (x + 0.008, y + 0.008);
        s += &format!(
            "[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\n\
             vertices = [[{x:.3}, {y:.3}, 0], [{x1:.3}, {y:.3}, 0], [{x1:.3}, {y1:.3}, 0], [{x:.3}, {y1:.3}, 0]]\n"
        );
    }
    s
}

/// Issue 10's per-object target is 300 bytes; this bounds it at 400 (measured 311–321 B on Embree 3
/// between 500 and 80,000 quads, 2026-12-21; 303 and 308 B between 500 and 20,000 quads the day
/// before, but the peak of the 500-quad scene alone varies by 1.4 MB from run to run (136.7 MB in a
/// CI run, 138.0–138.2 MB in six runs beside it: the libraries' resident pages), 72 B per object at
/// 20,000 quads and 18 B at 80,000, so the large scene has 80,000; 436 B with Embree copying the pooled vertices and triangles,
/// 744 B before the mesh pool, 5.7 KB before the shape-by-shape loader): the scene is parsed one
/// `[[shapes]]` table at a time, small static meshes live in one shared pool that the merged
/// Embree geometry reads in place, and an object is 24 bytes with no inline transform or name.
/// What is left is each quad's 4 vertices and 2 triangles in the pool, its object and material,
/// the merged geometry's hit table and Embree's BVH (docs/production.md, "Memory").
#[test]
fn an_object_costs_at_most_400_bytes_at_peak() {
    let dir = tempfile::tempdir().unwrap();
    let (small_n, large_n) = (500, 80_000);
    std::fs::write(dir.path().join("small.toml"), quads(small_n)).unwrap();
    std::fs::write(dir.path().join("large.toml"), quads(large_n)).unwrap();
    let small = peak_kib(dir.path(), "small.toml", &[]);
    let large = peak_kib(dir.path(), "large.toml", &[]);
    let per_object = per_unit((small, small_n), (large, large_n));
    eprintln!("objects: {small} KiB at {small_n}, {large} KiB at {large_n}: {per_object:.0} B per object");
    assert!(per_object <= 400.0, "{per_object:.0} bytes per object at peak");
}

/// Issue 10's per-triangle target (120 bytes per static triangle beyond Embree's own BVH),
/// through the binary: one static icosphere of 327,680 triangles (level 7) against one of 320
/// (level 2). The peak on Embree, its BVH and build included, is bounded at 150 B (measured 134:
/// the world's positions, normals and indices ~24 B, Embree's copy of positions and indices
/// 18 B, so ~42 B beyond the BVH); the obvhs backend, which shares the world's geometry instead
/// of copying it, peaks while obvhs builds (boxes, the PLOC binary BVH and its collapse to
/// 8-wide nodes): measured 278 B, bounded at 320.
#[test]
fn a_static_triangle_costs_at_most_150_bytes_on_embree_and_320_on_obvhs() {
    let dir = tempfile::tempdir().unwrap();
    let sphere = |level: u32| {
        format!(
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 40\n[materials.white]\nalbedo = 0.5\n\
             [[shapes]]\ntype = \"icosphere\"\nsubdivisions = {level}\nmaterial = \"white\"\n"
        )
    };
    std::fs::write(dir.path().join("small.toml"), sphere(2)).unwrap();
    std::fs::write(dir.path().join("large.toml"), sphere(7)).unwrap();
    let (small_n, large_n) = (20 << 4, 20 << 14);
    for (backend, bound) in [("embree", 150.0), ("bvh", 320.0)] {
        let small = peak_kib(dir.path(), "small.toml", &["--accel", backend]);
        let large = peak_kib(dir.path(), "large.toml", &["--accel", backend]);
        let per_triangle = per_unit((small, small_n), (large, large_n));
        eprintln!("{backend}: {small} KiB at {small_n} triangles, {large} KiB at {large_n}: {per_triangle:.0} B each");
        assert!(per_triangle <= bound, "{backend}: {per_triangle:.0} bytes per triangle at peak");
    }
}
