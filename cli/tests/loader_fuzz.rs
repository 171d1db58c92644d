//! Every loader of user files — scene TOML, OBJ, PLY and glTF meshes, textures and environment maps (through
//! OpenImageIO), `strata merge` parts — on special files and on damaged copies of every shipped
//! file (issue 15): each gives a one-line error or a valid load, never a panic, a hang or
//! unbounded memory.
//!
//! The damaged copies are every shipped scene file and every mesh and image it reads (and the
//! Blender-exported `tests/data/blender/scene.glb`), truncated
//! at each of the first 64 bytes and at every k-th byte after (k = length / cases), and with
//! `cases` single bits flipped at seeded positions; a merge part (an EXR with the `merge.*`
//! channels) is damaged the same way. The special files are `/dev/zero`, `/dev/urandom`, a FIFO
//! whose writer stays open and one whose writer has closed, a folder, `/proc/self/mem`,
//! `/proc/self/status` (regular but of size 0), a mode-000 file, a symbolic-link loop and a
//! dangling link, each in every role.
//!
//! The cases run in a child process (this test binary again) under an address-space limit
//! (`ulimit -v`, [`ADDRESS_SPACE_KIB`]) and a wall-clock limit, so unbounded memory is an
//! allocation failure and a hang a timeout, both reported as failures; each case's own time is
//! bounded too ([`CASE_SECONDS`]). `STRATA_LOADER_FUZZ_CASES` sets `cases` (default 24, the CI
//! budget of a few seconds; `all` truncates at every byte; scripts/fuzz uses 400).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;
use strata::film::{Aov, Film};
use strata::image_io;
use strata::scene;

use crate::util;

/// The child's address-space limit: loading any of these files takes well under 200 MB.
const ADDRESS_SPACE_KIB: u64 = 3 << 20;
/// The longest one load may take.
const CASE_SECONDS: f64 = 5.0;
/// Set in the child process.
const CHILD: &str = "STRATA_LOADER_FUZZ_CHILD";

/// How many truncation points (beyond the first 64 bytes) and bit flips per file; `None`: every byte.
fn cases() -> Option<usize> {
    match std::env::var("STRATA_LOADER_FUZZ_CASES").as_deref() {
        Ok("all") => None,
        Ok(n) => Some(n.parse().expect("STRATA_LOADER_FUZZ_CASES: a number or `all`")),
        Err(_) => Some(24),
    }
}

/// The truncation lengths of a `len`-byte file.
fn cut_points(len: usize, cases: Option<usize>) -> Vec<usize> {
    let k = cases.map_or(1, |c| (len / c.max(1)).max(1));
    let mut v: Vec<usize> = (0..len.min(64)).chain((64..len).step_by(k)).collect();
    v.push(len.saturating_sub(1));
    v.sort_unstable();
    v.dedup();
    v
}

/// One damaged copy: its name for messages and its bytes.
fn damaged(bytes: &[u8], cases: Option<usize>, rng: &mut Pcg64) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = cut_points(bytes.len(), cases)
        .into_iter()
        .map(|n| (format!("cut at {n}"), bytes[..n].to_vec()))
        .collect();
    let flips = cases.unwrap_or(bytes.len()).min(bytes.len() * 8);
    for _ in 0..flips {
        let (at, bit) = (rng.random_range(0..bytes.len()), rng.random_range(0..8));
        let mut b = bytes.to_vec();
        b[at] ^= 1 << bit;
        out.push((format!("bit {bit} of byte {at} flipped"), b));
    }
    out
}

/// What went wrong in one case, if anything: a panic, a multi-line or empty error, a slow load.
fn check<E: std::fmt::Display>(what: &str, f: impl FnOnce() -> Result<(), E>) -> Option<String> {
    let start = Instant::now();
    let r = catch_unwind(AssertUnwindSafe(f));
    let secs = start.elapsed().as_secs_f64();
    let problem = match r {
        Err(e) => Some(format!(
            "panicked: {}",
            e.downcast_ref::<String>()
                .cloned()
                .or(e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        )),
        Ok(Err(e)) => {
            let m = e.to_string();
            (m.trim().is_empty() || m.contains('\n')).then(|| format!("error is not one line: {m:?}"))
        }
        Ok(Ok(())) => None,
    };
    let problem = problem.or_else(|| (secs > CASE_SECONDS).then(|| format!("took {secs:.1} s")));
    problem.map(|p| format!("{what}: {p}"))
}

/// Loads the scene at `path` (meshes and images it names included).
fn load_scene(path: &Path) -> Result<(), scene::SceneError> {
    scene::load(path).map(drop)
}

/// Reads `path` as a merge part: the image and its `strata:*` attributes, then the film.
fn load_part(path: &Path) -> Result<(), String> {
    let (image, _attrs) = image_io::read_image_with(path).map_err(|e| e.to_string())?;
    Film::from_image(&image).map(drop).map_err(|e| e.to_string())
}

/// Copies `from`'s files (not folders) into `to`.
fn copy_folder(from: &Path, to: &Path) {
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
        }
    }
}

/// A small merge part: a 5 × 4 film of a few samples with every AOV, as `strata render
/// --aov all` writes it.
fn merge_part(path: &Path) {
    let mut film = Film::with_aovs(5, 4);
    let mut rng = Pcg64::seed_from_u64(3);
    for i in 0..film.pixels.len() {
        for _ in 0..3 {
            let v = glam::Vec3::new(rng.random(), rng.random(), rng.random());
            film.add(i, &strata::film::PathSample { radiance: v, albedo: v, normal: v, depth: 1.0 });
        }
    }
    let attrs = vec![("strata:holds".to_string(), "0..3 0 0 5 4".to_string())];
    image_io::write_image_with(path, &film.to_image_with(&Aov::ALL), &attrs).unwrap();
}

/// The child's work; returns every problem found.
fn run_cases() -> Vec<String> {
    let cases = cases();
    let mut rng = Pcg64::seed_from_u64(0x10AD_F022);
    let mut problems = Vec::new();
    let mut n = 0usize;
    let scenes = util::root().join("scenes");
    let mut folders: Vec<PathBuf> = std::fs::read_dir(&scenes).unwrap().map(|e| e.unwrap().path()).collect();
    folders.sort();
    for folder in folders.iter().filter(|f| f.is_dir()) {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path();
        copy_folder(folder, d);
        let mut files: Vec<PathBuf> = std::fs::read_dir(folder).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        let tomls: Vec<&PathBuf> =
            files.iter().filter(|f| f.extension().is_some_and(|e| e == "toml")).collect();
        for f in &files {
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            let ext = f.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
            let original = std::fs::read(f).unwrap();
            // The scene that loads this file: itself, or the first scene file that names it.
            let scene = match ext.as_str() {
                "toml" => d.join("damaged.toml"),
                "obj" | "ply" | "gltf" | "glb" | "bin" | "png" | "hdr" | "exr" => {
                    match tomls.iter().find(|t| std::fs::read_to_string(t).unwrap().contains(&name)) {
                        Some(t) => d.join(t.file_name().unwrap()),
                        None => continue,
                    }
                }
                _ => continue,
            };
            let target = if ext == "toml" { scene.clone() } else { d.join(&name) };
            for (how, bytes) in damaged(&original, cases, &mut rng) {
                std::fs::write(&target, &bytes).unwrap();
                let what = format!("{}/{name}, {how}", folder.file_name().unwrap().to_string_lossy());
                problems.extend(check(&what, || load_scene(&scene)));
                n += 1;
            }
            std::fs::write(&target, &original).unwrap();
        }
    }
    // The file Blender's exporter wrote (tests/data/blender: a skin, sparse morph targets,
    // animations, lights, a camera), damaged, with its own generator (the cases above and below
    // keep theirs).
    let mut blender_rng = Pcg64::seed_from_u64(0xB1E4_DE42);
    let tmp = tempfile::tempdir().unwrap();
    let glb = tmp.path().join("scene.glb");
    let blender_scene = tmp.path().join("blender.toml");
    let text = ["camera", "[shapes]", "[lights]"]
        .map(|t| format!("[{t}]\ntype = \"gltf\"\nfile = \"scene.glb\"\n"))
        .concat();
    std::fs::write(&blender_scene, text).unwrap();
    let original = std::fs::read(util::root().join("tests/data/blender/scene.glb")).unwrap();
    std::fs::write(&glb, &original).unwrap();
    assert!(load_scene(&blender_scene).is_ok(), "the undamaged Blender file must load");
    for (how, bytes) in damaged(&original, cases, &mut blender_rng) {
        std::fs::write(&glb, &bytes).unwrap();
        problems
            .extend(check(&format!("tests/data/blender/scene.glb, {how}"), || load_scene(&blender_scene)));
        n += 1;
    }
    // A merge part, damaged.
    let tmp = tempfile::tempdir().unwrap();
    let part = tmp.path().join("part.exr");
    merge_part(&part);
    assert!(load_part(&part).is_ok(), "the undamaged part must load");
    let original = std::fs::read(&part).unwrap();
    let damaged_part = tmp.path().join("damaged.exr");
    for (how, bytes) in damaged(&original, cases, &mut rng) {
        std::fs::write(&damaged_part, &bytes).unwrap();
        problems.extend(check(&format!("merge part, {how}"), || load_part(&damaged_part)));
        n += 1;
    }
    n += special_files(&mut problems);
    eprintln!("loader fuzz: {n} loads ({} problems)", problems.len());
    assert!(n > 500, "only {n} cases ran");
    problems
}

/// Every special file in every role; returns the number of cases.
fn special_files(problems: &mut Vec<String>) -> usize {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let mkfifo = |p: &Path| assert!(Command::new("mkfifo").arg(p).status().unwrap().success());
    // A FIFO whose writer (this process, reading and writing) never closes it, and one whose
    // other writer wrote and closed (Linux opens a FIFO read-write without blocking).
    let open_fifo = d.join("open-fifo");
    mkfifo(&open_fifo);
    let mut held = std::fs::OpenOptions::new().read(true).write(true).open(&open_fifo).unwrap();
    std::io::Write::write_all(&mut held, b"[camera]\n").unwrap();
    let closed_fifo = d.join("closed-fifo");
    mkfifo(&closed_fifo);
    let held_too = std::fs::OpenOptions::new().read(true).write(true).open(&closed_fifo).unwrap();
    let wrote = Command::new("sh").arg("-c").arg("echo v 0 0 0 > \"$0\"").arg(&closed_fifo).status().unwrap();
    assert!(wrote.success());
    std::fs::create_dir(d.join("folder")).unwrap();
    let locked = d.join("mode-000");
    std::fs::write(&locked, "[camera]\nfrom = [0, 0, 1]\n").unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o000)).unwrap();
    std::os::unix::fs::symlink(d.join("loop-b"), d.join("loop-a")).unwrap();
    std::os::unix::fs::symlink(d.join("loop-a"), d.join("loop-b")).unwrap();
    std::os::unix::fs::symlink(d.join("nowhere"), d.join("dangling")).unwrap();
    let specials: Vec<PathBuf> = ["/dev/zero", "/dev/urandom", "/proc/self/mem", "/proc/self/status"]
        .into_iter()
        .map(PathBuf::from)
        .chain(["open-fifo", "closed-fifo", "folder", "mode-000", "loop-a", "dangling"].map(|n| d.join(n)))
        .collect();
    let base = "[camera]\nfrom = [0, 0, 3]\nto = [0, 0, 0]\nfov = 40\n[film]\nresolution = [4, 4]\n\
                [materials.white]\nalbedo = [0.8, 0.8, 0.8]\n";
    let mut n = 0;
    for s in &specials {
        let p = s.display().to_string().replace('\\', "\\\\").replace('"', "\\\"");
        let roles = [
            ("mesh", format!("{base}[[shapes]]\ntype = \"obj\"\nmaterial = \"white\"\nfile = \"{p}\"\n")),
            (
                "texture",
                format!(
                    "{}[[shapes]]\ntype = \"sphere\"\nmaterial = \"white\"\n",
                    base.replace("[0.8, 0.8, 0.8]", &format!("{{ texture = \"{p}\" }}"))
                ),
            ),
            (
                "environment map",
                format!("{base}[[shapes]]\ntype = \"sphere\"\nmaterial = \"white\"\n[[lights]]\ntype = \"environment\"\nfile = \"{p}\"\n"),
            ),
        ];
        for (role, text) in roles {
            let path = d.join("scene.toml");
            std::fs::write(&path, text).unwrap();
            problems.extend(check(&format!("{} as {role}", s.display()), || load_scene(&path)));
            n += 1;
        }
        problems.extend(check(&format!("{} as scene file", s.display()), || load_scene(s)));
        problems.extend(check(&format!("{} as merge part", s.display()), || load_part(s)));
        n += 2;
    }
    drop((held, held_too));
    n
}

/// The test: runs [`run_cases`] in a child process under the address-space and time limits.
#[test]
fn loaders_give_errors_on_special_and_damaged_files_within_bounded_memory_and_time() {
    if std::env::var_os(CHILD).is_some() {
        let problems = run_cases();
        let hwm = std::fs::read_to_string("/proc/self/status")
            .unwrap()
            .lines()
            .find(|l| l.starts_with("VmHWM:"))
            .map(|l| l.to_string())
            .unwrap_or_default();
        eprintln!("loader fuzz: peak resident memory {hwm}");
        assert!(problems.is_empty(), "{} problems:\n{}", problems.len(), problems.join("\n"));
        return;
    }
    let limit = Duration::from_secs(if cases().is_some_and(|c| c <= 64) { 120 } else { 3600 });
    let exe = std::env::current_exe().unwrap();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {ADDRESS_SPACE_KIB} && exec \"$0\" \"$@\""))
        .arg(&exe)
        .args([
            "--exact",
            "loader_fuzz::loaders_give_errors_on_special_and_damaged_files_within_bounded_memory_and_time",
        ])
        .args(["--nocapture", "--test-threads", "1"])
        .env(CHILD, "1")
        .env("RUST_BACKTRACE", "0")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "the loader fuzz child still ran after {limit:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let summary: Vec<&str> = stderr.lines().filter(|l| l.starts_with("loader fuzz:")).collect();
    eprintln!("{} in {:.1} s", summary.join("; "), start.elapsed().as_secs_f64());
    assert!(
        out.status.success() && summary.len() == 2,
        "the loader fuzz child failed ({}; an allocation failure under the {ADDRESS_SPACE_KIB} KiB \
         address-space limit aborts it):\n{stderr}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout)
    );
}

/// Issue 15 (found while fuzzing the loaders): an image header declaring far more pixels than
/// the file holds made the decoder allocate and zero the declared size before finding the data
/// missing — a 60-byte HDR declaring 8000 × 8000 pixels took 880 MB, one declaring 37000 ×
/// 37000 (still under the 2^32-value cap) 16 GB. Decoding in bands now fails at the first
/// missing band. Through the binary, with its resident memory watched (killed past 1 GiB).
#[test]
fn an_image_header_that_lies_about_its_size_costs_no_memory() {
    let (dir, _) = crate::cli::scene_dir(crate::cli::MINIMAL);
    let d = dir.path();
    let mut hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 37000 +X 37000\n".to_vec();
    hdr.extend([2, 2, 0x90, 0x88]);
    std::fs::write(d.join("sky.hdr"), hdr).unwrap();
    let text = format!("{}\n[[lights]]\ntype = \"environment\"\nfile = \"sky.hdr\"\n", crate::cli::MINIMAL);
    std::fs::write(d.join("lying.toml"), text).unwrap();
    let mut child = Command::new(crate::cli::binary())
        .args(["render", "lying.toml", "-o", "x.exr"])
        .env("RUST_BACKTRACE", "0")
        .current_dir(d)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (start, mut peak_kib) = (Instant::now(), 0u64);
    while child.try_wait().unwrap().is_none() {
        let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap_or_default();
        if let Some(kib) =
            status.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| l.split_whitespace().nth(1))
        {
            peak_kib = peak_kib.max(kib.parse().unwrap());
        }
        if peak_kib > 1 << 20 || start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("still running after {:?} at {peak_kib} KiB resident", start.elapsed());
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    let out = child.wait_with_output().unwrap();
    crate::cli::assert_fails(&out, &["lying.toml", "lights[0].file", "sky.hdr"]);
    assert!(peak_kib < 512 << 10, "peak resident memory {peak_kib} KiB");
    assert!(!d.join("x.exr").exists());
}
