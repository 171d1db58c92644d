//! Outputs and inputs through the real binary (issue 15): a full disk, a write-protected or
//! unwritable output, a long name, an output that is an input, special files as inputs,
//! non-UTF-8 paths, and argument errors. The guarantees in docs/production.md are these tests.

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::cli::{assert_fails, binary, no_images, scene_dir, strata, MINIMAL};

fn ok(out: &Output) {
    assert!(out.status.success(), "failed: {}", String::from_utf8_lossy(&out.stderr));
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn mode(path: &Path) -> u32 {
    std::fs::metadata(path).unwrap().permissions().mode() & 0o7777
}

/// Runs strata with a deadline: a hang is a failure, not a stuck test.
fn strata_within(args: &[&OsStr], dir: &Path, limit: Duration) -> Output {
    let mut child = Command::new(binary())
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("strata {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn is_root() -> bool {
    // The owner of a file this process just created is its effective uid.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("probe");
    std::fs::write(&p, b"").unwrap();
    std::os::unix::fs::MetadataExt::uid(&std::fs::metadata(&p).unwrap()) == 0
}

/// A tmpfs of 64 KiB mounted on a fresh folder, unmounted on drop; `None` (with the reason
/// printed) when this process may not mount.
struct TinyDisk {
    dir: tempfile::TempDir,
}

impl TinyDisk {
    fn mount() -> Option<TinyDisk> {
        if !is_root() {
            eprintln!("skipped: mounting a tmpfs needs root");
            return None;
        }
        let dir = tempfile::tempdir().unwrap();
        let out = Command::new("mount")
            .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
            .arg(dir.path())
            .output()
            .expect("runs mount");
        if !out.status.success() {
            eprintln!("skipped: cannot mount a tmpfs: {}", String::from_utf8_lossy(&out.stderr).trim());
            return None;
        }
        Some(TinyDisk { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Fills the disk, then frees `free` bytes.
    fn fill(&self, free: u64) {
        let fill = self.path().join("fill");
        let mut f = std::fs::File::create(&fill).unwrap();
        let block = vec![0u8; 1024];
        while std::io::Write::write_all(&mut f, &block).is_ok() {}
        drop(f);
        let len = std::fs::metadata(&fill).unwrap().len();
        std::fs::OpenOptions::new()
            .write(true)
            .open(&fill)
            .unwrap()
            .set_len(len.saturating_sub(free))
            .unwrap();
    }
}

impl Drop for TinyDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(self.dir.path()).status();
    }
}

#[test]
fn full_disk_keeps_the_old_image_for_every_format() {
    // The Cornell box: noisy, so every format encodes 128x128 in more than 8 KiB.
    let scene = crate::util::scene_path("cornell-box");
    let dir = tempfile::tempdir().unwrap();
    for ext in ["exr", "png", "jpg", "hdr", "tif"] {
        for free in [0, 8 << 10] {
            let Some(disk) = TinyDisk::mount() else { return };
            let good = disk.path().join(format!("good.{ext}"));
            let good_s = good.to_str().unwrap();
            let small =
                ["render", scene.to_str().unwrap(), "-o", good_s, "-q", "--resolution", "8x8", "--spp", "1"];
            ok(&strata(&small, dir.path()));
            let before = std::fs::read(&good).unwrap();
            disk.fill(free);
            let args = [
                "render",
                scene.to_str().unwrap(),
                "-o",
                good_s,
                "-q",
                "--resolution",
                "256x256",
                "--spp",
                "1",
            ];
            let out = strata(&args, dir.path());
            assert_fails(&out, &[good_s, "No space left on device"]);
            assert_eq!(std::fs::read(&good).unwrap(), before, "{ext}, {free} bytes free: old image changed");
            assert_eq!(names(disk.path()), ["fill".to_string(), format!("good.{ext}")], "{ext}: left behind");
        }
    }
}

#[test]
fn write_protected_output_is_refused_before_rendering_and_modes_are_kept() {
    let (dir, _) = scene_dir(MINIMAL);
    let final_exr = dir.path().join("final.exr");
    ok(&strata(&["render", "scene.toml", "-o", "final.exr", "-q"], dir.path()));
    // A new output gets the mode any new file gets here (0666 less the umask).
    std::fs::write(dir.path().join("probe"), b"").unwrap();
    assert_eq!(mode(&final_exr), mode(&dir.path().join("probe")));
    std::fs::remove_file(dir.path().join("probe")).unwrap();
    // A replaced output keeps its mode.
    std::fs::set_permissions(&final_exr, std::fs::Permissions::from_mode(0o640)).unwrap();
    ok(&strata(&["render", "scene.toml", "-o", "final.exr", "-q", "--spp", "1"], dir.path()));
    assert_eq!(mode(&final_exr), 0o640);
    // A write-protected output is an error, even for root, before any rendering.
    std::fs::set_permissions(&final_exr, std::fs::Permissions::from_mode(0o444)).unwrap();
    let before = std::fs::read(&final_exr).unwrap();
    let out = strata(&["render", "scene.toml", "-o", "final.exr", "--spp", "4096"], dir.path());
    assert_fails(&out, &["final.exr", "write-protected", "0444"]);
    assert!(out.stdout.is_empty(), "rendered first: {}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(std::fs::read(&final_exr).unwrap(), before);
    assert_eq!(mode(&final_exr), 0o444);
    assert_eq!(names(dir.path()), ["final.exr", "scene.toml"]);
}

#[test]
fn output_another_user_owns_is_refused_for_an_unprivileged_user() {
    if !is_root() {
        eprintln!("skipped: needs root to run strata as the user nobody");
        return;
    }
    let (dir, _) = scene_dir(MINIMAL);
    // The folder is writable by nobody (so a rename would succeed), the file is root's 0644.
    std::fs::set_permissions(dir.path(), std::fs::Permissions::from_mode(0o777)).unwrap();
    std::fs::set_permissions(dir.path().join("scene.toml"), std::fs::Permissions::from_mode(0o644)).unwrap();
    ok(&strata(&["render", "scene.toml", "-o", "final.exr", "-q"], dir.path()));
    let before = std::fs::read(dir.path().join("final.exr")).unwrap();
    let out = Command::new("setpriv")
        .args(["--reuid=nobody", "--regid=nogroup", "--clear-groups"])
        .arg(binary())
        .args(["render", "scene.toml", "-o", "final.exr", "-q"])
        .current_dir(dir.path())
        .output();
    let out = match out {
        Ok(o) if !String::from_utf8_lossy(&o.stderr).contains("setpriv:") => o,
        other => {
            eprintln!("skipped: setpriv cannot run as nobody: {other:?}");
            return;
        }
    };
    assert_fails(&out, &["final.exr", "Permission denied"]);
    assert_eq!(std::fs::read(dir.path().join("final.exr")).unwrap(), before);
    assert_eq!(mode(&dir.path().join("final.exr")), 0o644);
    assert_eq!(names(dir.path()), ["final.exr", "scene.toml"]);
}

#[test]
fn long_output_names() {
    let (dir, _) = scene_dir(MINIMAL);
    // 244 bytes: valid on every Linux filesystem (255 is the limit).
    let name = format!("{}.exr", "a".repeat(240));
    ok(&strata(&["render", "scene.toml", "-o", &name, "-q"], dir.path()));
    assert_eq!(names(dir.path()), [name, "scene.toml".into()]);
    // 256 bytes: an error before rendering, naming the problem.
    let (dir, _) = scene_dir(MINIMAL);
    let name = format!("{}.exr", "b".repeat(252));
    let out = strata(&["render", "scene.toml", "-o", &name, "--spp", "4096"], dir.path());
    assert_fails(&out, &["File name too long"]);
    assert!(out.stdout.is_empty());
    no_images(dir.path());
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let (dir, _) = scene_dir(MINIMAL);
    let d = dir.path();
    ok(&strata(&["render", "scene.toml", "-o", "tex.png", "-o", "ref.exr", "-o", "ref.png", "-q"], d));
    let text = MINIMAL.replace("albedo = [0.8, 0.8, 0.8]", "albedo = { texture = \"tex.png\" }");
    std::fs::write(d.join("scene.toml"), text).unwrap();
    std::fs::hard_link(d.join("scene.toml"), d.join("link.json")).unwrap();
    let files = ["scene.toml", "tex.png", "ref.exr", "ref.png"];
    let read_all = || files.iter().map(|f| std::fs::read(d.join(f)).unwrap()).collect::<Vec<_>>();
    let before = read_all();
    let input = "refusing to overwrite it";
    let cases: [(&[&str], &str); 9] = [
        (&["converge", "scene.toml", "--json", "scene.toml"], input),
        (&["converge", "scene.toml", "--json", "./link.json"], input),
        (&["converge", "scene.toml", "--reference", "ref.exr", "--json", "ref.exr"], input),
        (&["converge", "scene.toml", "--reference", "ref.png", "--plot", "ref.png"], input),
        (&["converge", "scene.toml", "--plot", "tex.png"], input),
        (&["render", "scene.toml", "-o", "tex.png"], input),
        (&["merge", "ref.exr", "-o", "ref.exr"], input),
        (&["render", "scene.toml", "-o", "out.exr", "-o", "./out.exr"], "also given as output"),
        (&["converge", "scene.toml", "--json", "c.json", "--plot", "c.json"], "must end in .png"),
    ];
    for (args, needle) in cases {
        assert_fails(&strata(args, d), &[needle]);
    }
    assert_eq!(read_all(), before);
    assert_eq!(names(d), ["link.json", "ref.exr", "ref.png", "scene.toml", "tex.png"]);
}

#[test]
fn special_files_as_inputs_are_refused() {
    let (dir, _) = scene_dir(MINIMAL);
    let d = dir.path();
    let fifo = d.join("pipe.png");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let mesh = format!("{MINIMAL}\n[[shapes]]\ntype = \"obj\"\nmaterial = \"white\"\nfile = \"/dev/zero\"\n");
    let texture = MINIMAL.replace("albedo = [0.8, 0.8, 0.8]", "albedo = { texture = \"pipe.png\" }");
    let env = format!("{MINIMAL}\n[[lights]]\ntype = \"environment\"\nfile = \"/dev/zero\"\n");
    let env_fifo = format!("{MINIMAL}\n[[lights]]\ntype = \"environment\"\nfile = \"pipe.png\"\n");
    for (i, (text, needle)) in
        [(mesh, "character device"), (texture, "FIFO"), (env, "character device"), (env_fifo, "FIFO")]
            .into_iter()
            .enumerate()
    {
        let name = format!("s{i}.toml");
        std::fs::write(d.join(&name), text).unwrap();
        let args = ["render", &name, "-o", "x.exr"].map(OsStr::new);
        let out = strata_within(&args, d, Duration::from_secs(30));
        assert_fails(&out, &[&name, needle, "not a regular file"]);
    }
    for args in [
        &["render", "/dev/zero", "-o", "x.exr"][..],
        &["render", "pipe.png", "-o", "x.exr"],
        &["merge", "/dev/zero", "-o", "x.exr"],
        &["merge", "pipe.png", "-o", "x.exr"],
        &["converge", "scene.toml", "--reference", "pipe.png"],
    ] {
        let out = strata_within(&args.iter().map(OsStr::new).collect::<Vec<_>>(), d, Duration::from_secs(30));
        assert_fails(&out, &["not a regular file"]);
    }
    assert!(!d.join("x.exr").exists());
}

#[test]
fn non_utf8_paths_are_used_as_given() {
    let (dir, _) = scene_dir(MINIMAL);
    let d = dir.path();
    let folder = OsStr::from_bytes(b"caf\xe9");
    std::fs::create_dir(d.join(folder)).unwrap();
    let part = PathBuf::from(folder).join(OsStr::from_bytes(b"p\xff.exr"));
    let args: Vec<&OsStr> = ["render", "scene.toml", "-q", "--aov", "merge", "-o"]
        .into_iter()
        .map(OsStr::new)
        .chain([part.as_os_str()])
        .collect();
    ok(&strata(&args, d));
    assert_eq!(std::fs::read_dir(d.join(folder)).unwrap().count(), 1);
    assert!(d.join(&part).is_file(), "written under its exact name");
    let merged = PathBuf::from(folder).join(OsStr::from_bytes(b"m\xfe.exr"));
    let args: Vec<&OsStr> =
        [OsStr::new("merge"), part.as_os_str(), OsStr::new("-o"), merged.as_os_str()].into();
    ok(&strata(&args, d));
    assert!(d.join(&merged).is_file());
    assert_eq!(names(d), ["caf\u{fffd}", "scene.toml"]);
}

#[test]
fn bad_tolerance_and_spp_bounds_are_argument_errors() {
    let (dir, _) = scene_dir(MINIMAL);
    for t in ["-1", "NaN", "101", "inf"] {
        let out = strata(&["ab", "scene.toml", "--tolerance", t], dir.path());
        assert_eq!(out.status.code(), Some(2), "--tolerance {t}: {}", String::from_utf8_lossy(&out.stderr));
        assert!(String::from_utf8_lossy(&out.stderr).contains("expected a percentage from 0 to 100"));
    }
    let args = [
        "render",
        "scene.toml",
        "-o",
        "x.exr",
        "--target-error",
        "0.1",
        "--min-spp",
        "64",
        "--max-spp",
        "16",
    ];
    assert_fails(&strata(&args, dir.path()), &["--min-spp 64", "--max-spp 16"]);
    no_images(dir.path());
}

#[test]
fn messages_name_the_file_and_do_not_repeat() {
    let (dir, _) = scene_dir(MINIMAL);
    let d = dir.path();
    // A grey reference: the message names it.
    ok(&strata(&["render", "scene.toml", "-o", "ref.exr", "-q"], d));
    let mut img = strata::image_io::read_image(&d.join("ref.exr")).unwrap();
    img.pixels = img.pixels.chunks(img.channels.len()).map(|p| p[0]).collect();
    img.channels = vec!["Y".into()];
    strata::image_io::write_image(&d.join("grey.exr"), &img).unwrap();
    let out = strata(&["converge", "scene.toml", "--reference", "grey.exr", "-q", "--max-spp", "1"], d);
    assert_fails(&out, &["grey.exr", "R,G,B"]);
    // Missing files: the OS's message once.
    for args in [
        &["render", "nope.toml", "-o", "x.exr"][..],
        &["merge", "nope.exr", "-o", "x.exr"],
        &["converge", "scene.toml", "--reference", "nope.exr", "-q"],
    ] {
        let out = strata(args, d);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_fails(&out, &["nope."]);
        assert_eq!(stderr.matches("No such file").count(), 1, "{stderr}");
    }
}

/// Issue 15.5: a film larger than the machine's memory is refused before anything is
/// allocated (it was "memory allocation of 120259084288 bytes failed", SIGABRT, exit 134),
/// with the estimate and the memory available. 32768² needs about 140 GiB, more than any
/// machine this runs on.
#[test]
fn an_oversized_film_is_refused_with_the_estimate() {
    let (dir, file) = scene_dir(MINIMAL);
    let out = strata_within(
        &[OsStr::new("render"), file.as_os_str(), OsStr::new("--resolution"), OsStr::new("32768x32768")]
            .into_iter()
            .chain([OsStr::new("-o"), OsStr::new("huge.exr")])
            .collect::<Vec<_>>(),
        dir.path(),
        Duration::from_secs(60),
    );
    assert_fails(&out, &["32768x32768 film", "GiB of memory", "GiB available"]);
    no_images(dir.path());
}

/// Issue 15.5: `integrate --reps 4294967295` asked for 137 GB at once (an abort); now the
/// repetitions run in bounded chunks. The run is stopped after 3 s, still running, with its
/// resident memory under 1 GiB.
#[test]
fn integrate_with_huge_reps_runs_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(binary())
        .args(["integrate", "--reps", "4294967295", "--n-max", "16"])
        // An abort would otherwise spend seconds symbolising its backtrace, looking alive.
        .env("RUST_BACKTRACE", "0")
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut peak_kib = 0u64;
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(3) {
        if let Some(status) = child.try_wait().unwrap() {
            let err = child.wait_with_output().unwrap().stderr;
            panic!("integrate ended early ({status}): {}", String::from_utf8_lossy(&err));
        }
        let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap_or_default();
        if let Some(kib) =
            status.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1))
        {
            peak_kib = peak_kib.max(kib.parse().unwrap());
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(peak_kib > 0 && peak_kib < 1 << 20, "peak resident memory {peak_kib} KiB");
}
