//! Scene loading never panics: a deterministic mutation fuzzer (the stable-toolchain stand-in
//! for `fuzz/`'s cargo-fuzz targets) feeds mutated scene files and OBJ meshes to
//! `scene::parse` and `obj::load_obj`; every scene that parses is built by both
//! accelerators and rendered (4 × 4, 1 spp); and every input kept in `tests/fuzz-regressions/`
//! (crashes found before, by either fuzzer) is replayed.
//!
//! `STRATA_FUZZ_SECONDS` runs it for longer than the test suite's default budget (scripts/fuzz).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use strata::scene::{self, obj};

use crate::util;

/// Tokens that steer mutations towards the grammar's corners.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-0",
    "1e-45",
    "4294967296",
    "-1",
    "[]",
    "[[]]",
    "{}",
    "\"\"",
    "[1, 2]",
    "[0, 0, 0]",
    "=",
    "[[shapes]]",
    "type = \"obj\"",
    "file = \"mesh.obj\"",
    "type = \"quad\"",
    "type = \"box\"",
    "type = \"sphere\"",
    "[film]",
    "resolution = [0, 0]",
    "spp = 0",
    "[render]",
    "max_depth = 0",
    "[camera]",
    "fov = 180",
    "fov = 0",
    "\n",
    "#",
    "'",
    "\"",
    "\\u0000",
    "time_range = [1, 0]",
    "keys = []",
    "\u{1F600}",
    "v 1 2 3\n",
    "f 1 2 3\n",
    "f 1 2 99999999\n",
    "f -1 -2 -3\n",
    "vn 0 0 0\n",
    "f 1/1/1 2/2/2 3/3/3\n",
];

fn mutate(rng: &mut Pcg64, input: &str) -> String {
    let mut bytes = input.as_bytes().to_vec();
    for _ in 0..rng.random_range(1..6) {
        let at = if bytes.is_empty() { 0 } else { rng.random_range(0..bytes.len()) };
        match rng.random_range(0..6) {
            0 => {
                let end = (at + rng.random_range(0..32)).min(bytes.len());
                bytes.drain(at..end);
            }
            1 => {
                let t = TOKENS[rng.random_range(0..TOKENS.len())].as_bytes();
                bytes.splice(at..at, t.iter().copied());
            }
            2 if !bytes.is_empty() => bytes[at] = rng.random(),
            3 if !bytes.is_empty() => {
                // Replace a number-looking run with a token.
                let end =
                    (at..bytes.len()).find(|&i| !bytes[i].is_ascii_digit() && bytes[i] != b'.').unwrap_or(at);
                let t = TOKENS[rng.random_range(0..16)].as_bytes();
                bytes.splice(at..end, t.iter().copied());
            }
            4 => {
                let start = rng.random_range(0..bytes.len().max(1));
                let end = (start + rng.random_range(0..64)).min(bytes.len());
                let chunk = bytes[start..end].to_vec();
                bytes.splice(at..at, chunk);
            }
            _ => bytes.truncate(at),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// Parses `scene` with `mesh` as `mesh.obj` next to it; Err(message) on a panic.
fn try_input(dir: &Path, scene_text: &str, mesh: Option<&str>) -> Result<(), String> {
    if let Some(m) = mesh {
        std::fs::write(dir.join("mesh.obj"), m).unwrap();
    }
    let r = catch_unwind(AssertUnwindSafe(|| {
        if let Ok(scene) = scene::parse(scene_text, &dir.join("scene.toml"), dir) {
            build_and_render(scene);
        }
        if mesh.is_some() {
            let _ = obj::load_obj(&dir.join("mesh.obj"));
        }
    }));
    r.map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or(e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

/// Renders done by [`build_and_render`] (both backends count).
static RENDERED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A scene that parsed: both accelerators build (or refuse with an error) and a 4 × 4 render
/// at 1 spp, depth 3, runs on each, all without panicking. Scenes over 50 000 triangles (a
/// mutated `subdivisions`) are only built by obvhs, to keep the fuzzer's rate.
fn build_and_render(mut scene: strata::scene::LoadedScene) {
    use std::sync::atomic::{AtomicU64, Ordering};
    use strata::accel::Backend;
    use strata::render::Renderer;
    scene.set_resolution(4, 4);
    scene.settings.film.spp = 1;
    scene.settings.max_depth = scene.settings.max_depth.min(3);
    let big = scene.world.geometry.triangle_count() > 50_000;
    for backend in [Backend::Embree, Backend::Bvh] {
        if big && backend == Backend::Embree {
            continue;
        }
        let Ok(renderer) = Renderer::new(scene.world.clone(), scene.settings.clone(), backend, Some(1))
        else {
            continue;
        };
        if big {
            continue;
        }
        let (film, _) = renderer.render(&AtomicU64::new(0));
        RENDERED.fetch_add(1, Ordering::Relaxed);
        assert!(film.pixels.iter().all(|p| p.mean().iter().all(|v| v.is_finite())), "non-finite pixel");
    }
}

fn seeds() -> (Vec<String>, Vec<String>) {
    let root = util::root();
    let mut scenes = vec![
        std::fs::read_to_string(root.join("scenes/cornell-box/scene.toml")).unwrap(),
        std::fs::read_to_string(root.join("scenes/motion-blur/scene.toml")).unwrap(),
    ];
    scenes.push(format!(
        "{}\n[[shapes]]\ntype = \"obj\"\nmaterial = \"floor\"\nfile = \"mesh.obj\"\n",
        scenes[1].replace("flag-", "mesh-")
    ));
    let meshes = vec![
        std::fs::read_to_string(root.join("scenes/motion-blur/flag-0.obj"))
            .unwrap()
            .lines()
            .take(60)
            .collect::<Vec<_>>()
            .join("\n"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf 1/1/1 2/1/1 3/1/1\n".to_string(),
    ];
    (scenes, meshes)
}

#[test]
fn scene_loading_never_panics_on_mutated_input() {
    let budget = std::env::var("STRATA_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(3.0);
    let dir = tempfile::tempdir().unwrap();
    let (scenes, meshes) = seeds();
    let mut rng = Pcg64::seed_from_u64(0x5CE9E);
    let start = Instant::now();
    let mut runs = 0u64;
    let mut crashes = Vec::new();
    // Silence the default panic message per crash; crashes are collected and reported below.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    while start.elapsed() < Duration::from_secs_f64(budget) {
        let base = &scenes[rng.random_range(0..scenes.len())];
        let text = mutate(&mut rng, base);
        let pick = rng.random_range(0..meshes.len());
        let mesh = if rng.random_bool(0.5) { Some(mutate(&mut rng, &meshes[pick])) } else { None };
        if let Err(msg) = try_input(dir.path(), &text, mesh.as_deref()) {
            crashes.push((text, mesh, msg));
        }
        runs += 1;
    }
    std::panic::set_hook(hook);
    let rendered = RENDERED.load(std::sync::atomic::Ordering::Relaxed);
    eprintln!(
        "scene fuzz: {runs} inputs in {:.1} s, {rendered} renders of the scenes that parsed, {} crashes",
        start.elapsed().as_secs_f64(),
        crashes.len()
    );
    // Keep crashing inputs (for tests/fuzz-regressions/ if they are new) and fail.
    if let Some((text, mesh, msg)) = crashes.first() {
        let keep = std::env::temp_dir().join(format!("strata-fuzz-crash-{}", std::process::id()));
        std::fs::create_dir_all(&keep).unwrap();
        std::fs::write(keep.join("scene.toml"), text).unwrap();
        if let Some(m) = mesh {
            std::fs::write(keep.join("mesh.obj"), m).unwrap();
        }
        panic!(
            "{} inputs panicked, first: {msg}; kept in {} (copy it to tests/fuzz-regressions/)",
            crashes.len(),
            keep.display()
        );
    }
    assert!(runs > 100, "only {runs} inputs");
    assert!(rendered > 10, "only {rendered} fuzzed scenes were rendered");
}

#[test]
fn fuzz_regressions_still_load_without_panicking() {
    let dir = util::root().join("tests/fuzz-regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let case = entry.unwrap().path();
        if !case.is_dir() {
            continue;
        }
        let text = std::fs::read_to_string(case.join("scene.toml")).unwrap_or_default();
        let mesh = std::fs::read_to_string(case.join("mesh.obj")).ok();
        let tmp = tempfile::tempdir().unwrap();
        try_input(tmp.path(), &text, mesh.as_deref()).unwrap_or_else(|m| panic!("{}: {m}", case.display()));
        n += 1;
    }
    assert!(n >= 1, "no regression inputs in {}", dir.display());
}
