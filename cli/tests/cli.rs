//! The `strata` binary: bad input gives one clear line and a non-zero exit, never a panic and
//! never an output file; good input renders.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::util;

/// The binary under test: `STRATA_BIN` if set (to run these tests against another build),
/// else this build's.
pub(crate) fn binary() -> PathBuf {
    std::env::var_os("STRATA_BIN").map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_strata")), PathBuf::from)
}

pub(crate) fn strata<S: AsRef<std::ffi::OsStr>>(args: &[S], dir: &Path) -> Output {
    Command::new(binary()).args(args).current_dir(dir).output().expect("runs strata")
}

/// Asserts a successful run; returns its stdout and stderr.
pub(crate) fn ok(out: &Output) -> String {
    let (so, se) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "strata failed ({:?}): {so} {se}", out.status);
    format!("{so}{se}")
}

/// Asserts a failed run: non-zero exit, one line on stderr containing every `needle`, no panic.
pub(crate) fn assert_fails(out: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "expected failure, got success; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected one line, got: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "'{n}' not in: {stderr}");
    }
}

/// A scratch folder with a scene file of `text`, returning the folder and the file.
pub(crate) fn scene_dir(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("scene.toml");
    std::fs::write(&file, text).unwrap();
    (dir, file)
}

pub(crate) const MINIMAL: &str = r#"
[camera]
from = [0, 0, 3]
to = [0, 0, 0]
fov = 40

[film]
resolution = [8, 8]
spp = 2

[materials.white]
albedo = [0.8, 0.8, 0.8]

[materials.light]
albedo = [0, 0, 0]
emission = [5, 5, 5]

[[shapes]]
type = "quad"
material = "white"
vertices = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]

[[shapes]]
type = "quad"
material = "light"
vertices = [[-1, 1, 2], [1, 1, 2], [1, 1, 0], [-1, 1, 0]]
"#;

pub(crate) fn no_images(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".toml") && !n.ends_with(".obj"))
        .collect();
    assert!(left.is_empty(), "files left behind: {left:?}");
}

#[test]
fn renders_a_minimal_scene_to_exr_and_png() {
    let (dir, _) = scene_dir(MINIMAL);
    let out = strata(&["render", "scene.toml", "-o", "a.exr", "-o", "a.png", "--quiet"], dir.path());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("samples/s"));
    assert!(dir.path().join("a.exr").is_file() && dir.path().join("a.png").is_file());
}

#[test]
fn missing_scene() {
    let dir = tempfile::tempdir().unwrap();
    let out = strata(&["render", "nope.toml", "-o", "x.exr"], dir.path());
    assert_fails(&out, &["nope.toml", "cannot read"]);
    no_images(dir.path());
}

#[test]
fn toml_syntax_error_names_file_and_line() {
    let text = MINIMAL.replace("fov = 40", "fov = = 40");
    let (dir, _) = scene_dir(&text);
    let out = strata(&["render", "scene.toml", "-o", "x.exr"], dir.path());
    assert_fails(&out, &["scene.toml:5:"]);
    no_images(dir.path());
}

#[test]
fn unknown_key_is_rejected_with_its_line() {
    let text = MINIMAL.replace("spp = 2", "spp = 2\nsamples = 4");
    let (dir, _) = scene_dir(&text);
    let out = strata(&["render", "scene.toml", "-o", "x.exr"], dir.path());
    assert_fails(&out, &["scene.toml:10:1:", "samples"]);
    no_images(dir.path());
}

#[test]
fn missing_mesh_names_the_file_and_key() {
    let text = format!("{MINIMAL}\n[[shapes]]\ntype = \"obj\"\nmaterial = \"white\"\nfile = \"bunny.obj\"\n");
    let (dir, _) = scene_dir(&text);
    let out = strata(&["render", "scene.toml", "-o", "x.exr"], dir.path());
    assert_fails(&out, &["shapes[2].file", "bunny.obj"]);
    no_images(dir.path());
}

#[test]
fn nan_in_a_vector_is_rejected_with_its_line() {
    let text = MINIMAL.replace("to = [0, 0, 0]", "to = [0, nan, 0]");
    let (dir, _) = scene_dir(&text);
    let out = strata(&["render", "scene.toml", "-o", "x.exr"], dir.path());
    assert_fails(&out, &["scene.toml:4:", "finite"]);
    no_images(dir.path());
}

#[test]
fn degenerate_quad_and_unknown_material() {
    let text = MINIMAL.replace(
        "[[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]",
        "[[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]",
    );
    let (dir, _) = scene_dir(&text);
    assert_fails(
        &strata(&["render", "scene.toml", "-o", "x.exr"], dir.path()),
        &["shapes[0].vertices", "degenerate"],
    );
    let text = MINIMAL.replace("material = \"white\"", "material = \"chalk\"");
    let (dir, _) = scene_dir(&text);
    assert_fails(
        &strata(&["render", "scene.toml", "-o", "x.exr"], dir.path()),
        &["shapes[0].material", "chalk"],
    );
}

#[test]
fn unwritable_outputs_fail_before_rendering() {
    let (dir, _) = scene_dir(MINIMAL);
    assert_fails(
        &strata(&["render", "scene.toml", "-o", "no/such/dir/x.exr"], dir.path()),
        &["does not exist"],
    );
    assert_fails(
        &strata(&["render", "scene.toml", "-o", "/proc/strata-test.exr"], dir.path()),
        &["cannot write"],
    );
    assert_fails(
        &strata(&["render", "scene.toml", "-o", "x.bmpx"], dir.path()),
        &["unsupported output extension"],
    );
    no_images(dir.path());
}

#[test]
fn bad_cli_values_are_rejected() {
    let (dir, _) = scene_dir(MINIMAL);
    for args in [
        &["render", "scene.toml", "--spp", "0"][..],
        &["render", "scene.toml", "--accel", "optix"],
        &["render", "scene.toml", "--threads", "-3"],
        &["render", "scene.toml", "--resolution", "10by10"],
    ] {
        let out = strata(args, dir.path());
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
    }
    no_images(dir.path());
}

#[test]
fn ab_and_info_run() {
    let out = strata(&["info", "--json"], &util::root());
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["embree"]["library_version"].as_str().unwrap().starts_with(['3', '4']));
    let (dir, _) = scene_dir(MINIMAL);
    let out = strata(&["ab", "scene.toml", "--json", "--spp", "4"], dir.path());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout} {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in ["rmse", "max_abs_diff", "differing_pixels_percent", "time_ratio_embree_over_bvh"] {
        assert!(v[key].is_number(), "{key} missing in {stdout}");
    }
    assert_eq!(v["agree"], true);
}

/// Times are fractions of the frame, `[0, 1]` (docs/scene-format.md, "Time"): a time range or a
/// shutter outside it is a one-line error on both backends, never an Embree assertion (issue 15
/// item 2: these used to abort with SIGABRT on Embree).
#[test]
fn times_outside_the_frame_are_rejected_on_both_backends() {
    let moving = "[[shapes]]\ntype = \"box\"\nmaterial = \"white\"\ntransform = { scale = 0.2 }\n\
                  motion = { keys = [{ translate = [-0.5, 0, 1] }, { translate = [0.5, 0, 1] }] }\n";
    for range in ["[1, 2]", "[5, 6]", "[-1, 0]", "[-1, -0.5]", "[0.5, 1.5]"] {
        for shape in [String::new(), moving.to_string()] {
            let text = if shape.is_empty() {
                // The time range on the first (static) quad.
                let with_range = format!("material = \"white\"\ntime_range = {range}\n");
                MINIMAL.replacen("material = \"white\"\n", &with_range, 1)
            } else {
                format!("{MINIMAL}\n{shape}time_range = {range}\n")
            };
            let (dir, _) = scene_dir(&text);
            for accel in ["embree", "bvh"] {
                let out = strata(&["render", "scene.toml", "--accel", accel, "-o", "x.exr"], dir.path());
                assert_fails(&out, &["time_range", "[0, 1]"]);
                no_images(dir.path());
            }
        }
    }
    // Inside the frame but with time steps too close for Embree (it asserted or hung on these).
    let keys: Vec<String> = (0..9).map(|k| format!("{{ translate = [{}, 0, 1] }}", k as f32 * 0.1)).collect();
    let text = format!(
        "{MINIMAL}\n[[shapes]]\ntype = \"box\"\nmaterial = \"white\"\ntime_range = [0.5, 0.5000001]\n\
         motion = {{ keys = [{}] }}\n",
        keys.join(", ")
    );
    let (dir, _) = scene_dir(&text);
    for accel in ["embree", "bvh"] {
        let out = strata(&["render", "scene.toml", "--accel", accel, "-o", "x.exr"], dir.path());
        assert_fails(&out, &["time range", "too short"]);
        no_images(dir.path());
    }
    let scene = util::root().join("scenes/motion-blur/scene.toml");
    let text = std::fs::read_to_string(&scene).unwrap();
    for shutter in ["[0, 2]", "[1, 2]", "[-0.5, 0.5]"] {
        let dir = tempfile::tempdir().unwrap();
        for entry in std::fs::read_dir(scene.parent().unwrap()).unwrap() {
            let p = entry.unwrap().path();
            if p.extension().is_some_and(|e| e != "obj") {
                continue;
            }
            std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
        }
        let edited = text.replace("shutter = [0, 1]", &format!("shutter = {shutter}"));
        assert_ne!(edited, text);
        std::fs::write(dir.path().join("scene.toml"), edited).unwrap();
        for accel in ["embree", "bvh"] {
            let out = strata(
                &[
                    "render",
                    "scene.toml",
                    "--accel",
                    accel,
                    "--spp",
                    "1",
                    "--resolution",
                    "16x12",
                    "-o",
                    "x.exr",
                ],
                dir.path(),
            );
            assert_fails(&out, &["render.shutter", "[0, 1]"]);
            no_images(dir.path());
        }
    }
}

/// Partial time ranges and shutters inside the frame render on both backends, including an
/// instantaneous shutter and a range that ends where the shutter opens.
#[test]
fn time_ranges_inside_the_frame_render_on_both_backends() {
    for (range, shutter) in
        [("[0.25, 0.75]", "[0.5, 1]"), ("[0, 0.5]", "[0.5, 0.5]"), ("[0.9, 1]", "[0, 0.1]")]
    {
        let text = MINIMAL
            .replacen("material = \"white\"\n", &format!("material = \"white\"\ntime_range = {range}\n"), 1)
            .replace("[materials.white]", &format!("[render]\nshutter = {shutter}\n\n[materials.white]"));
        let (dir, _) = scene_dir(&text);
        for accel in ["embree", "bvh"] {
            let out = strata(&["render", "scene.toml", "--accel", accel, "-q", "-o", "x.exr"], dir.path());
            assert!(
                out.status.success(),
                "{range} {shutter} {accel}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(dir.path().join("x.exr").is_file());
        }
    }
}

/// `strata bench --json` gives, per backend, thread count and ray kind, one row with a positive
/// speed; the Embree rows also carry the bare `rtcIntersect1` loop's speed, the BVH rows do not.
#[test]
fn bench_reports_both_backends_and_the_bare_embree_loop() {
    let dir = tempfile::tempdir().unwrap();
    let out = strata(&["bench", "--level", "2", "--rays", "2000", "--threads", "1", "--json"], dir.path());
    let text = ok(&out);
    let rows: Vec<serde_json::Value> =
        text.lines().filter(|l| l.starts_with('{')).map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(rows.len(), 4, "{text}");
    for row in &rows {
        assert!(row["mrays_per_second"].as_f64().unwrap() > 0.0, "{row}");
        let bare = row.get("bare_mrays_per_second").and_then(|b| b.as_f64());
        match row["backend"].as_str().unwrap() {
            "embree" => assert!(bare.is_some_and(|b| b > 0.0), "{row}"),
            "bvh" => assert!(bare.is_none(), "{row}"),
            other => panic!("unknown backend {other}"),
        }
    }
}

/// `strata render model.glb`: the glTF file is the whole scene and names the default output;
/// a damaged one is one line naming it, and writes nothing.
#[test]
fn a_gltf_file_renders_as_a_scene_to_its_stem_exr() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = util::root().join("scenes/imports/stack.glb");
    std::fs::copy(&shipped, dir.path().join("stack.glb")).unwrap();
    ok(&strata(&["render", "stack.glb", "--spp", "1", "--resolution", "16x12", "-q"], dir.path()));
    assert!(dir.path().join("stack.exr").is_file(), "stack.exr written");
    let bytes = std::fs::read(&shipped).unwrap();
    std::fs::write(dir.path().join("cut.glb"), &bytes[..bytes.len() / 2]).unwrap();
    let out = strata(&["render", "cut.glb", "--spp", "1", "-q"], dir.path());
    assert_fails(&out, &["cut.glb"]);
    assert!(!dir.path().join("cut.exr").exists(), "no output for a damaged file");
}

/// One triangle, and two extensions used: one Strata reads, one it does not.
const EXT_GLTF: &str = r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_materials_clearcoat","KHR_materials_emissive_strength","KHR_lights_punctual"],"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],"bufferViews":[{"buffer":0,"byteLength":36}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#;

/// `strata info FILE.glb` lists what the importer reads, against what scenes/gltf-motion's
/// make-spinner.py wrote: four cubes (12 triangles and 24 normal-carrying vertices each) placed
/// by four mesh nodes, four named materials, one animation over 0–1 s with two channels, no
/// camera, light or extension; `--json` gives the same numbers; a file that is not glTF, or a
/// missing one, is one line.
#[test]
fn info_describes_a_gltf_file() {
    let dir = util::root().join("scenes/gltf-motion");
    let out = strata(&["info", "spinner.glb"], &dir);
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    for line in [
        "meshes       4 (48 triangles, 96 vertices as imported)",
        "materials    4: \"white\", \"orange\", \"blue\", \"steel\"",
        "cameras      none",
        "lights       none",
        "emissive     none",
        "animations   1: \"spin and slide\" 0–1 s, 2 channels",
        "morphs       none",
        "skins        none",
        "ignored      none",
    ] {
        assert!(text.lines().any(|l| l == line), "no line {line:?} in:\n{text}");
    }
    let out = strata(&["info", "spinner.glb", "--json"], &dir);
    ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!((v["triangles"].as_u64(), v["vertices"].as_u64()), (Some(48), Some(96)));
    assert_eq!(
        (v["animations"][0]["start"].as_f64(), v["animations"][0]["end"].as_f64()),
        (Some(0.0), Some(1.0))
    );
    // scenes/imports/stack.glb (make-meshes.py): one cube without normals placed three times,
    // flat-shaded, so three vertices of its own per triangle.
    let stack = strata(&["info", "stack.glb"], &util::root().join("scenes/imports"));
    ok(&stack);
    assert!(String::from_utf8_lossy(&stack.stdout)
        .contains("meshes       1 (36 triangles, 108 vertices as imported)"));
    // An extension Strata reads past is listed; KHR_lights_punctual and
    // KHR_materials_emissive_strength, which it reads, are not.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("ext.gltf"), EXT_GLTF).unwrap();
    let ext = strata(&["info", "ext.gltf"], tmp.path());
    ok(&ext);
    let ext_text = String::from_utf8_lossy(&ext.stdout);
    assert!(ext_text.lines().any(|l| l == "ignored      1: KHR_materials_clearcoat"), "{ext_text}");
    assert!(ext_text.lines().any(|l| l == "emissive     none"), "{ext_text}");
    // An emissive material (factor times strength) is listed as one.
    let lamp = EXT_GLTF.replace(
        r#""scene":0}"#,
        r#""scene":0,"materials":[{"name":"lamp","emissiveFactor":[1,0.5,0],"extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":3}}},{"name":"dark"}]}"#,
    );
    std::fs::write(tmp.path().join("lamp.gltf"), lamp).unwrap();
    let out = strata(&["info", "lamp.gltf"], tmp.path());
    ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.lines().any(|l| l == "emissive     1: \"lamp\" (radiance up to 3)"), "{text}");
    assert_fails(&strata(&["info", "scene.toml"], &dir), &["scene.toml", ".glb"]);
    assert_fails(&strata(&["info", "missing.glb"], &dir), &["missing.glb"]);
}

/// The frame-window flags of a glTF file: accepted for one (a still file renders as before),
/// checked by the loader (a negative shutter names its key), refused for a TOML scene.
#[test]
fn gltf_frame_window_flags() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(util::root().join("scenes/imports/stack.glb"), dir.path().join("stack.glb")).unwrap();
    let small = ["--spp", "1", "--resolution", "16x12", "-q"];
    let run = |extra: &[&str]| strata(&[&["render", "stack.glb"], extra, &small].concat(), dir.path());
    ok(&run(&["--frame", "3", "--fps", "30", "--shutter-frames", "0.5"]));
    assert_fails(&run(&["--time", "1", "--shutter-seconds", "-1"]), &["stack.glb", "shutter_seconds"]);
    let out =
        strata(&["render", "scene.toml", "--time", "1", "-q"], &util::root().join("scenes/cornell-box"));
    assert_fails(&out, &["--time", "glTF"]);
}

/// `--animation NAME` plays one animation of a glTF file: scenes/gltf-motion/spinner.glb's one
/// animation by its name, or by `animations[0]`; an unknown name is one line listing the
/// file's animations; a TOML scene refuses the flag.
#[test]
fn gltf_animation_flag_chooses_one_by_name() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(util::root().join("scenes/gltf-motion/spinner.glb"), dir.path().join("spinner.glb"))
        .unwrap();
    let small = ["--spp", "1", "--resolution", "16x12", "-q"];
    let run = |extra: &[&str]| strata(&[&["render", "spinner.glb"], extra, &small].concat(), dir.path());
    ok(&run(&["--animation", "spin and slide"]));
    ok(&run(&["--animation", "animations[0]"]));
    let out = run(&["--animation", "walk"]);
    assert_fails(&out, &["spinner.glb", r#"no animation "walk"; the file has "spin and slide""#]);
    let out = strata(
        &["render", "scene.toml", "--animation", "walk", "-q"],
        &util::root().join("scenes/cornell-box"),
    );
    assert_fails(&out, &["--animation", "glTF"]);
}
