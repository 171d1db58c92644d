//! The scene format's errors: every bad key, `type`, value, array length and number is one
//! line `file:line:column: key: what`, the position being where the problem is in the text
//! (found here by searching the text for a marker, independently of the loader), and every
//! message says its reason once.

use std::path::Path;
use std::process::Command;

use strata::integrator::MAX_DEPTH_LIMIT;
use strata::scene;

const CAMERA: &str = "[camera]\nfrom = [0, 0, 3]\nto = [0, 0, 0]\nfov = 40\n";
const MATERIAL: &str = "[materials.m]\nalbedo = 0.5\n";
const QUAD: &str = "[[shapes]]\ntype = \"quad\"\nmaterial = \"m\"\nvertices = [[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]]\n";

fn parse(text: &str) -> Result<scene::LoadedScene, String> {
    crate::util::try_parse(text, "t.toml").map_err(|e| e.to_string())
}

/// The 1-based line and column of byte `at` of `text`.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let line = text[..at].matches('\n').count() + 1;
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    (line, at - line_start + 1)
}

/// The 1-based line and column of the first `marker` in `text`.
fn position(text: &str, marker: &str) -> (usize, usize) {
    line_col(text, text.find(marker).unwrap_or_else(|| panic!("marker {marker:?} not in {text}")))
}

/// Asserts that `text` fails with one line `t.toml:L:C: want...`, `L:C` being `marker`'s.
fn assert_error_at(text: &str, marker: &str, want: &str) {
    assert_error_at_byte(text, text.find(marker).unwrap_or_else(|| panic!("{marker:?} not in {text}")), want);
}

/// Asserts that `text` fails with one line `t.toml:L:C: want...`, `L:C` being byte `at`'s.
fn assert_error_at_byte(text: &str, at: usize, want: &str) {
    let err = parse(text).err().unwrap_or_else(|| panic!("accepted:\n{text}"));
    let (line, column) = line_col(text, at);
    let expected = format!("t.toml:{line}:{column}: {want}");
    assert!(!err.contains('\n'), "not one line: {err}");
    assert!(err.starts_with(&expected), "\n{text}\n  gave: {err}\n  want: {expected}...");
}

#[test]
fn camera_key_type_and_field_errors_name_the_key_where_it_is() {
    let thin = "[camera]\ntype = \"thin_lens\"\nfrom = [0, 0, 3]\nto = [0, 0, 0]\nfov = 40\n";
    let cases = [
        (format!("{CAMERA}bogus = 1\n"), "bogus", "camera.bogus: unknown field `bogus`, expected `fov`"),
        (
            CAMERA.replace("[camera]\n", "[camera]\ntype = \"fisheye\"\n"),
            "\"fisheye\"",
            "camera.type: unknown variant `fisheye`, expected one of `pinhole`, `thin_lens`, `orthographic`",
        ),
        (
            format!("{thin}aperture_radus = 0.1\n"),
            "aperture_radus",
            "camera.aperture_radus: unknown field `aperture_radus`, expected one of `fov`, `aperture_radius`",
        ),
        (
            CAMERA.replace("fov = 40", "fov = \"wide\""),
            "\"wide\"",
            "camera.fov: invalid type: string \"wide\"",
        ),
        // Another projection's key.
        (format!("{CAMERA}height = 2\n"), "height", "camera.height: unknown field `height`, expected `fov`"),
        (
            CAMERA.replace("[camera]\n", "[camera]\ntype = 7\n"),
            "7",
            "camera.type: `type` must be a string, not integer",
        ),
        // A missing key of the projection: at the table.
        (
            "[camera]\ntype = \"orthographic\"\nfrom = [0, 0, 3]\nto = [0, 0, 0]\n".to_string(),
            "[camera]",
            "camera: missing field `height`",
        ),
    ];
    for (text, marker, want) in cases {
        assert_error_at(&format!("{text}{MATERIAL}"), marker, want);
    }
}

#[test]
fn filter_key_type_and_field_errors_name_the_key_where_it_is() {
    let cases = [
        ("{ type = \"gaussian\", sigma = 0.5, bogus = 1 }", "bogus", "film.filter.bogus: unknown field `bogus`"),
        (
            "{ type = \"lanczos\" }",
            "\"lanczos\"",
            "film.filter.type: unknown variant `lanczos`, expected one of `box`, `tent`, `gaussian`, `mitchell`, `blackman-harris`",
        ),
        (
            "{ type = \"mitchell\", bee = 0.3 }",
            "bee",
            "film.filter.bee: unknown field `bee`, expected `b` or `c`",
        ),
        ("{ type = \"box\", sigma = 1 }", "sigma", "film.filter.sigma: unknown field `sigma`, there are no fields"),
        ("{ type = \"tent\", radius = \"1\" }", "\"1\"", "film.filter.radius: invalid type: string \"1\""),
        ("{ radius = 2 }", "{ radius", "film.filter: missing field `type`"),
    ];
    for (filter, marker, want) in cases {
        let text = format!("{CAMERA}[film]\nfilter = {filter}\n");
        assert_error_at(&text, marker, want);
    }
}

#[test]
fn material_key_type_and_field_errors_name_the_key_where_it_is() {
    let cases = [
        ("albedo = 0.5\nbogus = 1", "bogus", "materials.m.bogus: unknown field `bogus`, expected `albedo`"),
        (
            "type = \"metal\"",
            "\"metal\"",
            "materials.m.type: unknown variant `metal`, expected one of `diffuse`, `conductor`, `dielectric`, `plastic`",
        ),
        ("type = \"dielectric\"\nior_ = 1.5", "ior_", "materials.m.ior_: unknown field `ior_`, expected `ior` or `roughness`"),
        ("type = \"dielectric\"\nroughness = \"high\"", "\"high\"", "materials.m.roughness: invalid type: string"),
        ("two_sided = 1", "1", "materials.m.two_sided: invalid type: integer `1`, expected a boolean"),
        (
            "albedo = { texture = \"a.png\", checker = { a = 0, b = 1 } }",
            "{ texture",
            "materials.m.albedo: a colour table has one key, `checker` or `texture`, not also `texture`",
        ),
    ];
    for (body, marker, want) in cases {
        let text = format!("{CAMERA}[materials.m]\n{body}\n");
        assert_error_at(&text, marker, want);
    }
}

#[test]
fn shape_and_light_key_and_type_errors_name_the_key_where_it_is() {
    let cases = [
        (
            "[[shapes]]\ntype = \"sphere\"\nmaterial = \"m\"\nnormal = [0, 1, 0]\n",
            "normal",
            "shapes[0].normal: unknown field `normal`, expected one of `center`, `radius`",
        ),
        ("[[shapes]]\ntype = \"cone\"\nmaterial = \"m\"\n", "\"cone\"", "shapes[0].type: unknown variant `cone`"),
        ("[[shapes]]\nmaterial = \"m\"\n", "[[shapes]]", "shapes[0]: missing field `type`"),
        (
            "[[lights]]\ntype = \"point\"\nposition = [0, 1, 0]\nintensity = [1, 1, 1]\ndirection = [0, -1, 0]\n",
            "direction",
            "lights[0].direction: unknown field `direction`, expected `position` or `intensity`",
        ),
        ("[[lights]]\ntype = \"sun\"\ndirection = [0, -1, 0]\n", "[[lights]]", "lights[0]: missing field `irradiance`"),
    ];
    for (body, marker, want) in cases {
        assert_error_at(&format!("{CAMERA}{MATERIAL}{body}"), marker, want);
    }
}

#[test]
fn fixed_length_arrays_reject_other_lengths_naming_the_key() {
    // (replace this, with this, the key, the expected length)
    let exact = |n: usize| format!("expected an array of exactly {n} elements");
    let base = format!(
        "{CAMERA}[film]\nresolution = [16, 16]\n[render]\nshutter = [0, 1]\n{MATERIAL}emission = [1, 1, 1]\n{QUAD}\
         time_range = [0, 1]\nvelocity = [0, 0, 1]\ntransform = {{ translate = [0, 0, 0], rotate = {{ axis = [0, 1, 0], degrees = 10 }}, scale = [1, 1, 1] }}\n\
         [[lights]]\ntype = \"point\"\nposition = [0, 2, 0]\nintensity = [1, 1, 1]\n"
    );
    parse(&base).expect("the base scene loads");
    let cases = [
        ("resolution = [16, 16]", "resolution = [16, 16, \"x\"]", "film.resolution", "invalid length 3", 2),
        ("resolution = [16, 16]", "resolution = [16]", "film.resolution", "invalid length 1", 2),
        ("from = [0, 0, 3]", "from = [0, 0, 3, 1]", "camera.from", "invalid length 4", 3),
        ("to = [0, 0, 0]", "to = [0, 0]", "camera.to", "invalid length 2", 3),
        ("fov = 40", "fov = 40\nup = [0, 1, 0, 0]", "camera.up", "invalid length 4", 3),
        ("shutter = [0, 1]", "shutter = [0, 1, 2]", "render.shutter", "invalid length 3", 2),
        ("time_range = [0, 1]", "time_range = [0, 1, 1]", "shapes[0].time_range", "invalid length 3", 2),
        ("[1, -1, 0], [1, 1, 0]", "[1, -1, 0, 7], [1, 1, 0]", "shapes[0].vertices[1]", "invalid length 4", 3),
        ("velocity = [0, 0, 1]", "velocity = [0, 0, 1, 0]", "shapes[0].velocity", "invalid length 4", 3),
        (
            "translate = [0, 0, 0]",
            "translate = [0, 0, 0, 0]",
            "shapes[0].transform.translate",
            "invalid length 4",
            3,
        ),
        ("axis = [0, 1, 0]", "axis = [0, 1]", "shapes[0].transform.rotate.axis", "invalid length 2", 3),
        ("scale = [1, 1, 1]", "scale = [1, 1]", "shapes[0].transform.scale", "invalid length 2", 3),
        ("albedo = 0.5", "albedo = [0.5, 0.5]", "materials.m.albedo", "invalid length 2", 3),
        ("emission = [1, 1, 1]", "emission = [1, 1, 1, 1]", "materials.m.emission", "invalid length 4", 3),
        ("position = [0, 2, 0]", "position = [0, 2, 0, 1]", "lights[0].position", "invalid length 4", 3),
    ];
    for (from, to, key, length, n) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        // The error is at the array: the first `[` of the replacement.
        let at = text.find(to).unwrap() + to.find('[').unwrap();
        // `velocity` says "3 numbers" (it may also be one vector per vertex).
        let tail = if key.ends_with("velocity") {
            "expected an array of exactly 3 numbers".into()
        } else {
            exact(n)
        };
        assert_error_at_byte(&text, at, &format!("{key}: {length}, {tail}"));
    }
    // Through the binary: the issue's own case no longer renders 16×16.
    let dir = tempfile::tempdir().unwrap();
    let text = base.replacen("resolution = [16, 16]", "resolution = [16, 16, \"x\"]", 1);
    std::fs::write(dir.path().join("scene.toml"), &text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["render", "scene.toml", "-o", "x.exr", "-q"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let (line, column) = position(&text, "[16, 16, \"x\"]");
    assert!(!out.status.success());
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains(&format!("scene.toml:{line}:{column}: film.resolution: invalid length 3")),
        "{stderr}"
    );
    assert!(!dir.path().join("x.exr").exists());
}

#[test]
fn numbers_are_named_for_what_is_wrong_with_them() {
    let text = CAMERA.replace("from = [0, 0, 3]", "from = [0, 0, 1e308]");
    assert_error_at(&text, "1e308", "camera.from[2]: 1e308 is out of range for a 32-bit float");
    let text = CAMERA.replace("fov = 40", "fov = -inf");
    assert_error_at(&text, "-inf", "camera.fov: -inf is not a finite number");
    for albedo in ["nan", "[0.5, nan, 0.5]", "{ checker = { a = nan, b = 1 } }"] {
        let text = format!("{CAMERA}[materials.m]\nalbedo = {albedo}\n");
        let err = parse(&text).unwrap_err();
        assert!(err.contains("materials.m.albedo") && err.contains("NaN is not a finite number"), "{err}");
    }

    // 179.9999999 is inside (0, 180), but the renderer's f32 makes it 180: said so.
    let err = parse(&CAMERA.replace("fov = 40", "fov = 179.9999999")).unwrap_err();
    assert_eq!(
        err,
        "t.toml: camera.fov: rounds to 180 degrees as a 32-bit float; the largest field of view is 179.99998"
    );
    parse(&CAMERA.replace("fov = 40", "fov = 179.99998")).expect("the largest f32 below 180 is a valid fov");
    let err = parse(&CAMERA.replace("fov = 40", "fov = 200")).unwrap_err();
    assert_eq!(err, "t.toml: camera.fov: 200 is not in (0, 180) degrees");
}

/// A directory holding `scene.toml`: the test camera, a 4 × 4 film, 1 spp.
fn tiny_scene_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), format!("{CAMERA}[film]\nresolution = [4, 4]\nspp = 1\n"))
        .unwrap();
    dir
}

/// `strata render scene.toml -q -o x.exr` with `flags`, in `dir`.
fn render_in(dir: &tempfile::TempDir, flags: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["render", "scene.toml", "-q", "-o", "x.exr"])
        .args(flags)
        .current_dir(dir.path())
        .output()
        .unwrap()
}

#[test]
fn max_depth_has_the_cli_cap() {
    assert_eq!(MAX_DEPTH_LIMIT, 1024);
    let at = |d: u64| parse(&format!("{CAMERA}[render]\nmax_depth = {d}\n"));
    assert_eq!(at(u64::from(MAX_DEPTH_LIMIT)).unwrap().settings.max_depth, MAX_DEPTH_LIMIT);
    assert_eq!(
        at(u64::from(MAX_DEPTH_LIMIT) + 1).unwrap_err(),
        "t.toml: render.max_depth: 1025 is more than the limit of 1024 path segments"
    );
    assert!(at(1_000_000_000).is_err());
    // The CLI refuses the same values.
    let dir = tiny_scene_dir();
    assert!(render_in(&dir, &["--max-depth", &MAX_DEPTH_LIMIT.to_string()]).status.success());
    assert!(!render_in(&dir, &["--max-depth", &(MAX_DEPTH_LIMIT + 1).to_string()]).status.success());
}

#[test]
fn rr_depth_is_read_checked_and_overridden() {
    let at = |d: u64| parse(&format!("{CAMERA}[render]\nrr_depth = {d}\n"));
    assert_eq!(parse(CAMERA).unwrap().settings.rr_depth, strata::integrator::DEFAULT_RR_DEPTH);
    assert_eq!(at(2).unwrap().settings.rr_depth, 2);
    assert_eq!(at(u64::from(MAX_DEPTH_LIMIT)).unwrap().settings.rr_depth, MAX_DEPTH_LIMIT);
    assert_eq!(
        at(1).unwrap_err(),
        "t.toml: render.rr_depth: 1 is not between 2 and 1024 (the first segment Russian roulette may end; the camera ray, segment 1, never is)"
    );
    assert!(at(u64::from(MAX_DEPTH_LIMIT) + 1).is_err());
    // The CLI overrides it, refuses what the scene refuses, and records it with the settings.
    let dir = tiny_scene_dir();
    let run = |d: u32| render_in(&dir, &["--rr-depth", &d.to_string()]);
    assert!(run(3).status.success());
    let (_, meta) = strata::image_io::read_image_with(&dir.path().join("x.exr")).unwrap();
    let settings = meta.iter().find(|(k, _)| k == "strata:settings").map(|(_, v)| v.clone()).unwrap();
    assert!(settings.contains(" rr_depth=3 "), "{settings}");
    let refused = run(1);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--rr-depth"));
}

/// Runs the binary on `scene` (written to a scratch folder), expecting failure; its stderr.
fn stderr_of(scene: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("scene.toml"), scene).unwrap();
    let out = render_in(&dir, &[]);
    assert!(!out.status.success());
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn load_failures_say_their_reason_once() {
    // A missing scene file.
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_strata"))
        .args(["render", "missing.toml", "-o", "x.exr"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("missing.toml: cannot read the scene file: "), "{stderr}");
    assert_eq!(stderr.matches("(os error 2)").count(), 1, "{stderr}");

    // A missing mesh: its own variant, the OS reason once.
    let stderr = stderr_of(&format!(
        "{CAMERA}{MATERIAL}[[shapes]]\ntype = \"obj\"\nmaterial = \"m\"\nfile = \"gone.obj\"\n"
    ));
    assert!(stderr.contains("scene.toml: shapes[0].file: cannot load gone.obj: "), "{stderr}");
    assert_eq!(stderr.matches("(os error 2)").count(), 1, "{stderr}");

    // A missing environment map: an image error, not a mesh error, the reason once.
    let stderr = stderr_of(&format!("{CAMERA}[[lights]]\ntype = \"environment\"\nfile = \"gone.exr\"\n"));
    // (fsutil reads the file, so the reason is the OS's.)
    assert!(stderr.contains("scene.toml: lights[0].file: cannot load gone.exr: No such file"), "{stderr}");
    assert_eq!(stderr.matches("gone.exr").count(), 1, "{stderr}");
    assert_eq!(stderr.matches("(os error 2)").count(), 1, "{stderr}");

    // The library's variants.
    let err = scene::parse(
        &format!("{CAMERA}[[lights]]\ntype = \"environment\"\nfile = \"gone.exr\"\n"),
        Path::new("t.toml"),
        dir.path(),
    )
    .unwrap_err();
    assert!(matches!(err, scene::SceneError::Image { ref key, .. } if key == "lights[0].file"), "{err:?}");
    let err = scene::parse(
        &format!("{CAMERA}{MATERIAL}[[shapes]]\ntype = \"obj\"\nmaterial = \"m\"\nfile = \"gone.obj\"\n"),
        Path::new("t.toml"),
        dir.path(),
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            scene::SceneError::Mesh { source: scene::obj::MeshError::Obj(scene::obj::ObjError::Open(_)), .. }
        ),
        "{err:?}"
    );
}
