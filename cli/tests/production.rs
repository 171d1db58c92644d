//! Production features end to end: AOV layers, crop windows and sample ranges that merge into
//! the single render, adaptive sampling, time limits, Ctrl-C, progress output, NaN counting.

use std::process::{Command, Stdio};
use std::sync::atomic::AtomicU64;
use std::time::{Duration, Instant};

use strata::accel::Backend;
use strata::film::{self, Film};
use strata::image_io::{self, Image};
use strata::render::{Adaptive, RenderJob, RenderStats, Window};
use strata::scene::LoadedScene;

use crate::cli::{binary, ok, strata};
use crate::util;

fn cornell(size: u32) -> LoadedScene {
    let mut scene = util::load("cornell-box");
    scene.set_resolution(size, size);
    scene
}

/// `scene` with `spp` samples per pixel and `seed`.
fn with(scene: &LoadedScene, spp: u32, seed: u64) -> LoadedScene {
    let mut s = scene.clone();
    s.settings.film.spp = spp;
    s.settings.film.seed = seed;
    s
}

fn run(scene: &LoadedScene, job: &RenderJob) -> (Film, RenderStats) {
    util::render_job(scene, job)
}

/// The image mean (over pixels and channels) and its standard error: pixels are independent.
fn mean_and_error(film: &Film) -> (f64, f64) {
    let n = (film.pixels.len() * 3) as f64;
    let mean = film.pixels.iter().map(|p| p.mean().iter().sum::<f64>()).sum::<f64>() / n;
    // The three channels of one pixel are correlated: the pixel's channel mean is one
    // estimate, with variance at most the mean of the channels' variances.
    let var: f64 = film.pixels.iter().map(|p| p.mean_variance().iter().sum::<f64>() / 3.0).sum();
    (mean, var.sqrt() / film.pixels.len() as f64)
}

fn attr<'a>(attrs: &'a [(String, String)], key: &str) -> &'a str {
    attrs
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
        .unwrap_or_else(|| panic!("no {key} in {attrs:?}"))
}

fn channel(img: &Image, name: &str) -> Vec<f32> {
    let c = img.channel(name).unwrap_or_else(|| panic!("no {name} in {:?}", img.channels));
    img.pixels.chunks_exact(img.channels.len()).map(|p| p[c]).collect()
}

#[test]
fn progressive_passes_equal_one_pass_and_sample_ranges_merge_exactly() {
    let scene = with(&cornell(32), 24, 3);
    let aovs = RenderJob { first_hit_aovs: true, ..RenderJob::default() };
    let (full, stats) = run(&scene, &aovs);
    assert_eq!((stats.spp_done, stats.complete), (24, true));
    assert!(stats.passes > 1, "the render should be progressive");
    // The same samples one by one, no passes: bit-identical.
    let one = util::renderer_with_threads(&scene, Backend::Embree, 1).render(&AtomicU64::new(0)).0;
    assert_eq!(one.pixels, full.pixels);
    // Three sample ranges times two crop halves, merged in order.
    let mut merged = Film::new(32, 32);
    for range in [0..7, 7..8, 8..24] {
        for crop in [Window { x0: 0, y0: 0, x1: 32, y1: 13 }, Window { x0: 0, y0: 13, x1: 32, y1: 32 }] {
            let job = RenderJob { crop: Some(crop), sample_range: Some(range.clone()), ..aovs.clone() };
            merged.merge(&run(&scene, &job).0);
        }
    }
    for (a, b) in full.pixels.iter().zip(&merged.pixels) {
        // The estimate is an exact sum over the count: bit-identical, in f64 already.
        assert_eq!((a.count(), a.sum(), a.estimate()), (b.count(), b.sum(), b.estimate()));
        for c in 0..3 {
            // Welford's variance merges within f64 rounding.
            let (ma, mb) = (a.m2(), b.m2());
            assert!((ma[c] - mb[c]).abs() <= 1e-9 * ma[c].abs().max(1e-6), "{a:?} vs {b:?}");
        }
    }
    assert_eq!(full.to_image().pixels, merged.to_image().pixels);
    assert_eq!((full.aovs.len(), merged.aovs.len()), (32 * 32, 32 * 32));
    for (a, b) in full.aovs.iter().zip(&merged.aovs) {
        assert!((a.depth - b.depth).abs() <= 1e-9 * a.depth.max(1.0));
        assert!((0..3).all(|c| (a.albedo[c] - b.albedo[c]).abs() <= 1e-12));
    }
}

#[test]
fn split_render_merges_to_the_single_render_through_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let scene = util::scene_path("cornell-box");
    let s = scene.to_str().unwrap();
    let common = ["--resolution", "40x30", "--spp", "12", "--seed", "7", "--quiet"];
    let full =
        [&["render", s, "-o", "full.exr", "--aov", "merge,albedo,normal,depth,stderr"][..], &common].concat();
    ok(&strata(&full, dir.path()));
    // Sample ranges of two crop windows (the farm's two axes at once), listed out of order.
    let mut parts = Vec::new();
    for (i, (range, crop)) in [
        ("4..12", ["0", "0", "40", "17"]),
        ("0..4", ["0", "0", "40", "17"]),
        ("0..12", ["0", "17", "40", "30"]),
    ]
    .iter()
    .enumerate()
    {
        let name = format!("part{i}.exr");
        let mut args =
            vec!["render", s, "-o", &name, "--sample-range", range, "--aov", "albedo,normal,depth,stderr"];
        args.push("--crop");
        args.extend(crop);
        args.extend(common);
        ok(&strata(&args, dir.path()));
        parts.push(name);
    }
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(String::as_str));
    args.extend(["-o", "merged.exr"]);
    assert!(ok(&strata(&args, dir.path())).contains("merged 3 parts"));
    let (a, _) = image_io::read_image_with(&dir.path().join("full.exr")).unwrap();
    let (b, battrs) = image_io::read_image_with(&dir.path().join("merged.exr")).unwrap();
    assert_eq!(attr(&battrs, "strata:spp"), "12");
    for name in ["R", "G", "B", "samples.Y"] {
        assert_eq!(channel(&a, name), channel(&b, name), "{name} is not bit-identical");
    }
    for name in ["variance.R", "stderr.G", "albedo.B", "normal.Y", "depth.Z"] {
        for (x, y) in channel(&a, name).iter().zip(channel(&b, name)) {
            assert!((x - y).abs() <= 4e-6 * x.abs().max(1e-3), "{name}: {x} vs {y}");
        }
    }
    // Overlapping parts would count samples twice.
    let out = strata(&["merge", "part0.exr", "part0.exr", "-o", "twice.exr"], dir.path());
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("overlap"));
    // A plain image cannot be merged.
    ok(&strata(&[&["render", s, "-o", "plain.exr"][..], &common].concat(), dir.path()));
    let out = strata(&["merge", "plain.exr", "-o", "x.exr"], dir.path());
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("samples.Y"));
}

#[test]
fn aovs_are_layers_with_channel_names_and_metadata() {
    let dir = tempfile::tempdir().unwrap();
    let s = util::scene_path("cornell-box");
    ok(&strata(
        &[
            "render",
            s.to_str().unwrap(),
            "--resolution",
            "24x24",
            "--spp",
            "8",
            "--aov",
            "all",
            "-o",
            "a.exr",
            "-q",
        ],
        dir.path(),
    ));
    let (img, attrs) = image_io::read_image_with(&dir.path().join("a.exr")).unwrap();
    for name in [
        "R",
        "G",
        "B",
        "albedo.R",
        "albedo.G",
        "albedo.B",
        "normal.X",
        "normal.Y",
        "normal.Z",
        "depth.Z",
        "samples.Y",
        "variance.R",
        "variance.G",
        "variance.B",
        "stderr.R",
        "stderr.G",
        "stderr.B",
        "merge.R0",
    ] {
        assert!(img.channel(name).is_some(), "{name} missing from {:?}", img.channels);
    }
    assert_eq!(attr(&attrs, "strata:spp"), "8");
    assert_eq!(attr(&attrs, "strata:complete"), "true");
    assert!(channel(&img, "samples.Y").iter().all(|&n| n == 8.0));
    // The Cornell box is closed behind the camera's view: every pixel hits something.
    let depth = channel(&img, "depth.Z");
    assert!(depth.iter().all(|&d| d > 0.5 && d < 10.0), "{depth:?}");
    let (nx, ny, nz) = (channel(&img, "normal.X"), channel(&img, "normal.Y"), channel(&img, "normal.Z"));
    // Mean unit normals: length 1 inside a face, shorter where a pixel straddles an edge.
    let mut lens: Vec<f32> =
        (0..nx.len()).map(|i| (nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i]).sqrt()).collect();
    assert!(lens.iter().all(|&l| l > 0.0 && l <= 1.0 + 1e-4), "{lens:?}");
    lens.sort_by(f32::total_cmp);
    assert!(lens[lens.len() / 2] > 0.999, "median normal length {}", lens[lens.len() / 2]);
    let (var, err) = (channel(&img, "variance.G"), channel(&img, "stderr.G"));
    for (v, e) in var.iter().zip(&err) {
        assert!((e - (v / 8.0).sqrt()).abs() <= 1e-5 * e.max(1e-3));
    }
    let albedo = channel(&img, "albedo.R");
    assert!(albedo.iter().all(|&a| (0.0..=1.0).contains(&a)) && albedo.iter().any(|&a| a > 0.3));
}

#[test]
fn adaptive_sampling_reaches_the_target_or_max_spp_and_saves_samples() {
    let max_spp = 1024;
    let scene = with(&cornell(32), max_spp, 1);
    let a = Adaptive { target: 0.1, floor: 0.01, min_spp: 16 };
    let (film, stats) = run(&scene, &RenderJob { adaptive: Some(a), ..RenderJob::default() });
    let n = film.pixels.len();
    let mut reached = 0;
    let mut capped = 0;
    for p in &film.pixels {
        if p.count() >= max_spp {
            capped += 1;
        } else if film::relative_error(p, a.floor) <= 1.25 * a.target {
            reached += 1;
        }
    }
    let mean_spp = stats.samples as f64 / n as f64;
    let mut ratios: Vec<f64> = film
        .pixels
        .iter()
        .filter(|p| p.count() < max_spp)
        .map(|p| film::relative_error(p, a.floor) / a.target)
        .collect();
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "error/target quantiles 10..99%: {:.2?}",
        [0.1, 0.5, 0.9, 0.99].map(|q| ratios[(q * ratios.len() as f64) as usize])
    );
    eprintln!(
        "adaptive: {reached} reached, {capped} capped of {n}; {mean_spp:.1} spp mean of max 1024, {} pilot",
        stats.pilot_samples
    );
    // The count is predicted from a pilot, and each pixel's own error estimate is noisy too:
    // the median pixel reaches the target and nine in ten come within 35% of it (or cap).
    let q = |f: f64| ratios[((f * ratios.len() as f64) as usize).min(ratios.len() - 1)];
    assert!(q(0.5) <= 1.0 && q(0.9) <= 1.35, "error / target quantiles {} {}", q(0.5), q(0.9));
    assert!(reached + capped >= n * 8 / 10, "{reached} + {capped} of {n}");
    let spent = mean_spp + stats.pilot_samples as f64 / n as f64;
    assert!(spent < 0.5 * max_spp as f64, "no savings: {spent} spp with the pilot");
    let counts: Vec<u32> = film.pixels.iter().map(|p| p.count()).collect();
    assert!(counts.iter().max() > counts.iter().min(), "every pixel got the same count");
    // The image mean agrees with a uniform render within 4 standard errors of the difference
    // (unbiasedness itself: `adaptive_sampling_is_unbiased_over_many_seeds`).
    let (uniform, _) = run(&with(&scene, 256, 2), &RenderJob::default());
    let ((ma, sa), (mb, sb)) = (mean_and_error(&film), mean_and_error(&uniform));
    let z = (ma - mb) / (sa * sa + sb * sb).sqrt();
    eprintln!("adaptive mean {ma:.5} ± {sa:.5}, uniform {mb:.5} ± {sb:.5} (z {z:+.2})");
    assert!(z.abs() < 4.0, "adaptive mean {ma} ± {sa} vs uniform {mb} ± {sb} (z = {z:.2})");
}

#[test]
fn adaptive_sample_ranges_merge_like_uniform_ones() {
    let scene = with(&cornell(16), 128, 4);
    let a = Some(Adaptive { target: 0.1, floor: 0.01, min_spp: 8 });
    let (full, _) = run(&scene, &RenderJob { adaptive: a, ..RenderJob::default() });
    let mut merged = Film::new(16, 16);
    for r in [0..40, 40..128] {
        merged
            .merge(&run(&scene, &RenderJob { adaptive: a, sample_range: Some(r), ..RenderJob::default() }).0);
    }
    for (x, y) in full.pixels.iter().zip(&merged.pixels) {
        assert_eq!((x.count(), x.estimate()), (y.count(), y.estimate()));
    }
}

#[test]
fn time_limit_stops_with_a_valid_image() {
    let dir = tempfile::tempdir().unwrap();
    let s = util::scene_path("cornell-box");
    let start = Instant::now();
    let out = strata(
        &[
            "render",
            s.to_str().unwrap(),
            "--spp",
            "100000",
            "--time-limit",
            "1.5s",
            // Small, so the first pass finishes within the limit on a loaded machine too.
            "--resolution",
            "64x64",
            "-o",
            "t.exr",
            "-o",
            "t.png",
            "-q",
        ],
        dir.path(),
    );
    let took = start.elapsed();
    let text = ok(&out);
    assert!(took < Duration::from_secs(8), "took {took:?}");
    assert!(text.contains("time limit reached"), "{text}");
    let (img, attrs) = image_io::read_image_with(&dir.path().join("t.exr")).unwrap();
    let spp: u32 = attr(&attrs, "strata:spp").parse().unwrap();
    assert!((1..100000).contains(&spp));
    assert_eq!(attr(&attrs, "strata:complete"), "false");
    assert_eq!(attr(&attrs, "strata:sample_range"), format!("0..{spp}"));
    assert!(img.pixels.iter().all(|v| v.is_finite()) && img.pixels.iter().any(|&v| v > 0.0));
    assert!(dir.path().join("t.png").is_file());
}

#[test]
fn sigint_writes_the_image_so_far_marked_with_its_sample_count() {
    interrupted_by("-INT");
}

#[test]
fn sigterm_as_from_a_batch_scheduler_does_the_same() {
    interrupted_by("-TERM");
}

fn interrupted_by(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let s = util::scene_path("cornell-box");
    let mut child = Command::new(binary())
        .args([
            "render",
            s.to_str().unwrap(),
            "--spp",
            "100000",
            // Small passes (12288 samples), so the first ones end quickly on a loaded machine
            // too; the re-render below uses the same size.
            "--resolution",
            "128x96",
            "-o",
            "i.exr",
            "--aov",
            "samples",
            "--progress-every",
            "0.2",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Let it finish a few passes (the progress lines count samples; three samples per pixel
    // of the 128 × 96 film are past the first two passes, whatever the machine's load), then
    // send a real signal. A pass the signal interrupts is discarded, so waiting a fixed time
    // would fail on a loaded machine that had not finished the first pass yet.
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        use std::io::BufRead;
        let mut all = String::new();
        for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line.clone());
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    let samples = |line: &str| -> Option<u64> {
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = words.iter().position(|w| *w == "samples")?;
        words.get(at.checked_sub(1)?)?.parse().ok()
    };
    let start = Instant::now();
    loop {
        let line = rx.recv_timeout(Duration::from_secs(120)).expect("strata stopped printing progress");
        if samples(&line).is_some_and(|n| n >= 3 * 128 * 96) {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no progress in 120 s");
    }
    let kill = Command::new("kill").args([signal, &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let start = Instant::now();
    let out = loop {
        if let Some(_status) = child.try_wait().unwrap() {
            break child.wait_with_output().unwrap();
        }
        assert!(start.elapsed() < Duration::from_secs(20), "strata did not stop after {signal}");
        std::thread::sleep(Duration::from_millis(50));
    };
    let se = reader.join().unwrap();
    let so = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(130), "{so} {se}");
    assert!(so.contains("interrupted"), "{so}");
    // Not a terminal: plain periodic progress lines with the rate and an ETA.
    assert!(
        se.lines().any(|l| l.starts_with("render:") && l.contains("samples/s") && l.contains("ETA")),
        "{se}"
    );
    let (img, attrs) = image_io::read_image_with(&dir.path().join("i.exr")).unwrap();
    let spp: u32 = attr(&attrs, "strata:spp").parse().unwrap();
    assert!((1..100000).contains(&spp));
    assert_eq!(attr(&attrs, "strata:complete"), "false");
    assert!(channel(&img, "samples.Y").iter().all(|&n| n == spp as f32));
    assert!(img.pixels.iter().all(|v| v.is_finite()));
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 1, "temporary files left: {left:?}");
    // The partial image is exactly a render of the sample range it records (whole passes, the
    // interrupted one discarded, indices from 0): bit-identical.
    let range = attr(&attrs, "strata:sample_range").to_string();
    assert_eq!(range, format!("0..{spp}"));
    let args = [
        "render",
        s.to_str().unwrap(),
        "--spp",
        "100000",
        "--resolution",
        "128x96",
        "--sample-range",
        &range,
        "-o",
        "r.exr",
        "-q",
    ];
    ok(&strata(&args, dir.path()));
    let (again, _) = image_io::read_image_with(&dir.path().join("r.exr")).unwrap();
    for name in ["R", "G", "B"] {
        assert!(channel(&img, name) == channel(&again, name), "{name}: the partial image is not {range}");
    }
}

#[test]
fn quiet_prints_no_progress() {
    let dir = tempfile::tempdir().unwrap();
    let s = util::scene_path("cornell-box");
    let out = strata(
        &[
            "render",
            s.to_str().unwrap(),
            "--spp",
            "64",
            "--resolution",
            "64x64",
            "-o",
            "q.exr",
            "--progress-every",
            "0.01",
            "-q",
        ],
        dir.path(),
    );
    ok(&out);
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn bad_production_flags_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let s = util::scene_path("cornell-box");
    let s = s.to_str().unwrap();
    for (args, needle) in [
        (&["render", s, "--crop", "0", "0", "300", "10"][..], "--crop"),
        (&["render", s, "--crop", "5", "5", "5", "10"], "--crop"),
        (&["render", s, "--spp", "8", "--sample-range", "4..9"], "8 samples per pixel"),
        (&["render", s, "--sample-range", "4..4"], "empty range"),
        (&["render", s, "--max-spp", "8"], "--target-error"),
        (&["render", s, "--time-limit", "soon"], "time"),
        (&["render", s, "--aov", "beauty"], "unknown AOV"),
    ] {
        let out = strata(args, dir.path());
        let se = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && se.contains(needle) && !se.contains("panicked"), "{args:?}: {se}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

/// A floor under a square light the camera does not see: smooth, no fireflies.
const LIT_FLOOR: &str = r#"
[camera]
from = [0, 2, 3]
to = [0, 0, 0]
fov = 50
[film]
resolution = [32, 32]
spp = 4
[materials.white]
albedo = [0.7, 0.6, 0.5]
[materials.light]
albedo = [0, 0, 0]
emission = [4, 4, 4]
two_sided = true
[[shapes]]
type = "quad"
material = "white"
vertices = [[-3, 0, -3], [-3, 0, 3], [3, 0, 3], [3, 0, -3]]
[[shapes]]
type = "quad"
material = "light"
vertices = [[-1, 2.5, -1], [1, 2.5, -1], [1, 2.5, 1], [-1, 2.5, 1]]
"#;

#[test]
fn converge_reports_the_inverse_square_root_slope_with_json_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), LIT_FLOOR).unwrap();
    let out = strata(
        &[
            "converge",
            "scene.toml",
            "--reference-spp",
            "4096",
            "--max-spp",
            "64",
            "--samplers",
            "independent,stratified",
            "--json",
            "c.json",
            "--plot",
            "c.png",
            "-q",
        ],
        dir.path(),
    );
    let text = ok(&out);
    assert!(text.contains("RMSE slope"), "{text}");
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("c.json")).unwrap()).unwrap();
    assert_eq!(v["rows"].as_array().unwrap().len(), 2 * 7, "spp 1..64 for two samplers");
    let fits = v["fits"].as_array().unwrap();
    let slope =
        |name: &str| fits.iter().find(|f| f["sampler"] == name).unwrap()["rmse_slope"].as_f64().unwrap();
    let (ind, strat) = (slope("independent"), slope("stratified"));
    eprintln!("RMSE slopes: independent {ind:.3}, stratified {strat:.3}");
    assert!((ind + 0.5).abs() < 0.08, "independent slope {ind}");
    assert!(strat < ind, "stratification should converge faster: {strat} vs {ind}");
    assert!(v["reference_mse"].as_f64().unwrap() > 0.0);
    let png = std::fs::read(dir.path().join("c.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 10_000);
    // A given reference works too, and must match the resolution.
    ok(&strata(&["render", "scene.toml", "--spp", "256", "-o", "ref.exr", "-q"], dir.path()));
    let text = ok(&strata(
        &["converge", "scene.toml", "--reference", "ref.exr", "--max-spp", "4", "-q"],
        dir.path(),
    ));
    assert!(text.contains("ref.exr"));
    let out = strata(
        &["converge", "scene.toml", "--reference", "ref.exr", "--resolution", "8x8", "-q"],
        dir.path(),
    );
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("32x32"));
}

#[test]
fn nan_and_inf_samples_are_counted_reported_and_kept_out() {
    // A floor that emits nearly f32::MAX under a light as bright: adding any light it reflects
    // to what it emits overflows f32.
    let dir = tempfile::tempdir().unwrap();
    let text = LIT_FLOOR
        .replace("[4, 4, 4]", "[3e38, 3e38, 3e38]")
        .replace("albedo = [0.7, 0.6, 0.5]", "albedo = [0.7, 0.6, 0.5]\nemission = [3.4e38, 3.4e38, 3.4e38]");
    std::fs::write(dir.path().join("scene.toml"), text).unwrap();
    let out =
        strata(&["render", "scene.toml", "--spp", "4", "--aov", "samples", "-o", "n.exr", "-q"], dir.path());
    let text = ok(&out);
    let warning = text.lines().find(|l| l.contains("NaN or infinite")).unwrap_or_else(|| panic!("{text}"));
    let (img, attrs) = image_io::read_image_with(&dir.path().join("n.exr")).unwrap();
    let invalid: u64 = attr(&attrs, "strata:invalid_samples").parse().unwrap();
    assert!(invalid > 0 && warning.contains(&format!("{invalid} of 4096")), "{warning} / {invalid}");
    assert!(img.pixels.iter().all(|v| v.is_finite()), "a non-finite value reached the image");
    let counts = channel(&img, "samples.Y");
    assert_eq!(
        counts.iter().map(|&c| 4 - c as u64).sum::<u64>(),
        invalid,
        "dropped samples = missing counts"
    );
}

#[test]
fn assets_writes_man_pages_and_completions_from_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    ok(&strata(&["assets", "out"], dir.path()));
    let read = |f: &str| std::fs::read_to_string(dir.path().join("out").join(f)).unwrap();
    let man = read("strata.1");
    assert!(man.starts_with(".ie") || man.contains(".TH strata 1"), "{}", &man[..200.min(man.len())]);
    for cmd in ["render", "merge", "converge"] {
        assert!(man.contains(cmd), "strata.1 does not mention {cmd}");
    }
    let render = read("strata-render.1");
    for flag in ["sample\\-range", "target\\-error", "time\\-limit", "aov"] {
        assert!(render.contains(flag), "strata-render.1 lacks --{flag}");
    }
    assert!(read("strata.bash").contains("--sample-range"));
    assert!(read("_strata").contains("#compdef strata"));
    assert!(read("strata.fish").contains("complete -c strata"));
    // Hidden from the help, not from the completions' concern.
    let help = ok(&strata(&["--help"], dir.path()));
    assert!(!help.contains("assets") && help.contains("merge") && help.contains("converge"));
}

#[test]
fn converge_compares_light_sampling_strategies() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), LIT_FLOOR).unwrap();
    let out = strata(
        &[
            "converge",
            "scene.toml",
            "--strategies",
            "area,bsdf,mis",
            "--max-spp",
            "8",
            "--reference-spp",
            "256",
            "--json",
            "s.json",
            "-q",
        ],
        dir.path(),
    );
    ok(&out);
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("s.json")).unwrap()).unwrap();
    let fits = v["fits"].as_array().unwrap();
    let strategies: Vec<&str> = fits.iter().map(|f| f["strategy"].as_str().unwrap()).collect();
    assert_eq!(strategies, ["area", "bsdf", "mis"]);
    let rmse_at_8 = |s: &str| {
        v["rows"].as_array().unwrap().iter().find(|r| r["strategy"] == s && r["spp"] == 8).unwrap()["rmse"]
            .as_f64()
            .unwrap()
    };
    // BSDF sampling alone of a 2 × 2 light is the worst of the three here.
    assert!(rmse_at_8("bsdf") > rmse_at_8("mis"), "bsdf {} vs mis {}", rmse_at_8("bsdf"), rmse_at_8("mis"));
}

/// An orthographic camera at height 0.1 looking straight down at a floor; ambient occlusion
/// under a 1 × 1 square at height 0.5 (above the camera, so no camera ray meets it). Each AO
/// sample is 0 or 1: the skewed, value-dependent variance under which adaptive sampling that
/// let the samples decide their own count would be biased.
fn ao_under_a_square() -> String {
    format!(
        r#"
[camera]
type = "orthographic"
from = [0, 0.1, 0]
to = [0, 0, 0]
up = [0, 0, -1]
height = 2
[film]
resolution = [16, 16]
sampler = "independent"
filter = {{ type = "box" }}
[render]
integrator = "ao"
{}
[[shapes]]
type = "quad"
material = "white"
vertices = [[-0.5, 0.5, -0.5], [0.5, 0.5, -0.5], [0.5, 0.5, 0.5], [-0.5, 0.5, 0.5]]
"#,
        util::WHITE_FLOOR
    )
}

#[test]
fn adaptive_sampling_is_unbiased_over_many_seeds() {
    use glam::DVec3;
    // The image covers x, z in [-1, 1]; its mean is the mean of AO(x) = 1 − E(x)/π there,
    // with E Lambert's polygon formula for the square seen from x (midpoint quadrature,
    // 400 × 400: the integrand is smooth, the error far below 1e-6).
    let square = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)].map(|(x, z)| DVec3::new(x, 0.5, z));
    let k = 400;
    let mut truth = 0.0;
    for i in 0..k {
        for j in 0..k {
            let x = DVec3::new(
                -1.0 + 2.0 * (i as f64 + 0.5) / k as f64,
                0.0,
                -1.0 + 2.0 * (j as f64 + 0.5) / k as f64,
            );
            let mut e = 0.0;
            for v in 0..4 {
                let a = (square[v] - x).normalize();
                let b = (square[(v + 1) % 4] - x).normalize();
                e += a.dot(b).clamp(-1.0, 1.0).acos() * a.cross(b).normalize().y;
            }
            truth += 1.0 - 0.5 * e.abs() / std::f64::consts::PI;
        }
    }
    truth /= (k * k) as f64;
    let mut scene = util::parse_named(&ao_under_a_square(), "ao.toml");
    scene.settings.film.spp = 512;
    let mut renderer = util::renderer(&scene, Backend::Embree);
    let a = Adaptive { target: 0.05, floor: 0.01, min_spp: 8 };
    // Seeds 0..48, fixed before the test was first run: 48 independent adaptive renders, whose
    // image means are compared with the truth by their own spread.
    let seeds = 48;
    let mut means = strata::sampling::Estimator::<f64>::new();
    let mut spp = 0.0;
    for seed in 0..seeds {
        let mut settings = scene.settings.clone();
        settings.film.seed = seed;
        renderer.set_settings(settings);
        let job = RenderJob { adaptive: Some(a), ..RenderJob::default() };
        let (film, stats) =
            renderer.render_job(&job, &AtomicU64::new(0), &std::sync::atomic::AtomicBool::new(false));
        means.add(film.mean().0);
        spp += stats.samples as f64 / film.pixels.len() as f64 / seeds as f64;
    }
    let z = (means.mean() - truth) / means.std_error();
    eprintln!(
        "adaptive AO over {seeds} seeds: {:.6} ± {:.6} vs {truth:.6} (z {z:+.2}; {spp:.0} spp mean)",
        means.mean(),
        means.std_error()
    );
    assert!(
        z.abs() < 4.0,
        "adaptive sampling is biased: {} ± {} vs {truth} (z = {z:.2})",
        means.mean(),
        means.std_error()
    );
}

/// Issue 15.9: bounded work. A closed white box at `max_depth = 1000000000` took 10.5 s per
/// sample on a9f95b4 and `--time-limit 1s` ran on for minutes (SIGTERM too waits for the tile):
/// now such a depth is refused at load, naming the key, within seconds. At the cap (1024) a
/// 512x512 pass takes minutes, and the deadline, checked between tiles and tile rows, still
/// stops the render within seconds; having no whole pass, it writes nothing and says so.
#[test]
fn time_limit_is_checked_between_tiles() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("white-box.toml");
    std::fs::write(
        &scene,
        r#"
[camera]
from = [0, 0, 0]
to = [0, 0, -1]
fov = 90
[film]
resolution = [512, 512]
spp = 64
[render]
max_depth = 1024
[materials.white]
albedo = [1, 1, 1]
emission = [0.1, 0.1, 0.1]
two_sided = true
[[shapes]]
type = "box"
material = "white"
transform = { scale = [2, 2, 2] }
"#,
    )
    .unwrap();
    let deep = dir.path().join("deep.toml");
    std::fs::write(&deep, std::fs::read_to_string(&scene).unwrap().replace("1024", "1000000000")).unwrap();
    let out = strata(&["render", deep.to_str().unwrap(), "--time-limit", "1s", "-o", "d.exr"], dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(
        stderr.contains("deep.toml: render.max_depth: 1000000000 is more than the limit of 1024"),
        "{stderr}"
    );

    let start = Instant::now();
    let mut child = Command::new(binary())
        .args(["render", scene.to_str().unwrap(), "--time-limit", "1s", "-q", "-o", "w.exr"])
        .current_dir(dir.path())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(20) {
            child.kill().unwrap();
            child.wait().unwrap();
            panic!("--time-limit 1s still rendering after 20 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let took = start.elapsed();
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("time limit reached before the first pass finished"), "{stderr}");
    assert!(took < Duration::from_secs(10), "took {took:?}");
    assert!(!dir.path().join("w.exr").exists());
}

/// Issue 10's film target through the binary: a 1024 × 1024 render at 1 spp (ambient
/// occlusion, default AOVs) peaks at most 160 bytes per pixel above a 16 × 16 render of the same
/// scene — the film's 64 B, its pass buffers' 64 B, the RGB image's 12 B, and 20 B of margin for
/// the encoder (before: 335 B per pixel measured this way, the 168-byte film twice).
/// Resident memory is sampled every 2 ms (a peak shorter than that could be missed; the
/// film and the pass buffers are held for the whole pass).
#[test]
fn the_film_costs_at_most_160_bytes_per_pixel_at_peak() {
    let dir = tempfile::tempdir().unwrap();
    let peak = |res: &str| {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_strata"))
            .args(["render", util::scene_path("cornell-box").to_str().unwrap(), "--integrator", "ao"])
            .args(["--spp", "1", "--threads", "2", "--quiet", "--resolution", res, "-o", "x.exr"])
            .current_dir(dir.path())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut kib = 0u64;
        while child.try_wait().unwrap().is_none() {
            let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).unwrap_or_default();
            if let Some(k) =
                status.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1))
            {
                kib = kib.max(k.parse().unwrap());
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        kib
    };
    let (small, big) = (peak("16x16"), peak("1024x1024"));
    let per_pixel = (big.saturating_sub(small) * 1024) as f64 / (1024.0 * 1024.0 - 256.0);
    eprintln!("film peak: {small} KiB at 16x16, {big} KiB at 1024x1024: {per_pixel:.1} B per pixel");
    assert!(big > small, "no growth measured ({small} -> {big} KiB)");
    assert!(per_pixel <= 160.0, "{per_pixel:.1} bytes per pixel at peak");
}
