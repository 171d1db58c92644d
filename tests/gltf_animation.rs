//! glTF node animation as motion blur (`scene::gltf_animation`), on files the tests write: a
//! CUBICSPLINE-translated node's keys put its box where the curve evaluated by hand does at
//! shutter open, middle and close; a LINEAR-translated bright quad leaves a streak whose length
//! (from the second moment of its column profile) is speed × shutter, with and without a
//! narrower `render.shutter` on top; a quad on a turning parent blurs along the arc (its
//! time-averaged centroid at the closed-form distance `2√2/π · R` from the pivot, not on the
//! chord); Embree and obvhs agree on an animated scene; bad channels are one line naming the
//! glTF path. (Morph targets and skins: `gltf_deform.rs`.)
//!
//! Seeds: film seed 1 and ab seed 11, fixed before the first run.

use std::f64::consts::PI;
use std::path::Path;

use glam::Vec3;
use strata::accel::Backend;
use strata::geometry::{InstanceMotion, Placement};
use strata::scene::{self, LoadedScene};

use crate::gltf::Doc;
use crate::util;

/// One animation channel: node, `path`, `interpolation`, key times, values (xyz or xyzw).
#[derive(Clone, Copy)]
struct Channel<'a> {
    node: usize,
    path: &'a str,
    interpolation: &'a str,
    times: &'a [f32],
    values: &'a [[f32; 4]],
}

/// Writes `name.gltf` into `dir`: mesh 0 is a quad of half-sizes `(a, b)` in the node's xy
/// plane facing +z; `nodes` and `scene_nodes` are JSON; `extra` more top-level members.
fn write_file(
    dir: &Path,
    name: &str,
    (a, b): (f32, f32),
    nodes: &str,
    scene_nodes: &str,
    channels: &[Channel],
    extra: &str,
) {
    let mut d = Doc::default();
    let p = d.vec3(&[[-a, -b, 0.0], [a, -b, 0.0], [a, b, 0.0], [-a, b, 0.0]]);
    let i = d.u16s(&[0, 1, 2, 0, 2, 3]);
    let mut samplers = Vec::new();
    let mut chans = Vec::new();
    for (k, c) in channels.iter().enumerate() {
        let tb: Vec<u8> = c.times.iter().flat_map(|x| x.to_le_bytes()).collect();
        let input = d.accessor(&tb, c.times.len(), "SCALAR", 5126);
        let (ty, n) = if c.path == "rotation" { ("VEC4", 4) } else { ("VEC3", 3) };
        let ob: Vec<u8> =
            c.values.iter().flat_map(|v| v[..n].to_vec()).flat_map(|x| x.to_le_bytes()).collect();
        let output = d.accessor(&ob, c.values.len(), ty, 5126);
        samplers
            .push(format!(r#"{{"input":{input},"output":{output},"interpolation":"{}"}}"#, c.interpolation));
        chans.push(format!(r#"{{"sampler":{k},"target":{{"node":{},"path":"{}"}}}}"#, c.node, c.path));
    }
    let anims = if channels.is_empty() {
        String::new()
    } else {
        format!(r#","animations":[{{"samplers":[{}],"channels":[{}]}}]"#, samplers.join(","), chans.join(","))
    };
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i}}}]}}],"nodes":{nodes},"scenes":[{{"nodes":{scene_nodes}}}],"scene":0{anims}{extra}"#
    );
    std::fs::write(dir.join(name), d.gltf(&rest)).unwrap();
}

/// An orthographic view of the emitters alone: max depth 1, box filter, independent samples,
/// seed 1; `shape` is the gltf shape's extra keys.
pub(crate) fn emitter_scene(
    dir: &Path,
    camera: &str,
    resolution: [u32; 2],
    shutter: [f32; 2],
    shape: &str,
) -> LoadedScene {
    let text = format!(
        r#"
[camera]
type = "orthographic"
{camera}
[film]
resolution = {resolution:?}
spp = 16
seed = 1
sampler = "independent"
filter = {{ type = "box" }}
[render]
max_depth = 1
shutter = {shutter:?}
[materials.light]
albedo = 0
emission = [1, 1, 1]
[[shapes]]
type = "gltf"
material = "light"
{shape}
"#
    );
    scene::parse(&text, &dir.join("scene.toml"), dir).unwrap()
}

/// Per-pixel means (channel 0) and variances of the mean, row by row.
pub(crate) fn image(scene: &LoadedScene) -> (Vec<f64>, Vec<f64>) {
    let film = util::render(scene, Backend::Embree);
    (
        film.pixels.iter().map(|p| p.mean()[0]).collect(),
        film.pixels.iter().map(|p| p.mean_variance()[0]).collect(),
    )
}

/// The weighted mean and variance of positions `x` with weights `c`, the standard error of
/// the variance from the weights' own variances `v` (delta method), and the mean's.
pub(crate) fn moments(x: &[f64], c: &[f64], v: &[f64]) -> (f64, f64, f64, f64) {
    let s: f64 = c.iter().sum();
    let mu = x.iter().zip(c).map(|(x, c)| x * c).sum::<f64>() / s;
    let var = x.iter().zip(c).map(|(x, c)| (x - mu).powi(2) * c).sum::<f64>() / s;
    let se_var = (x.iter().zip(v).map(|(x, v)| ((x - mu).powi(2) - var).powi(2) * v).sum::<f64>()).sqrt() / s;
    let se_mu = (x.iter().zip(v).map(|(x, v)| (x - mu).powi(2) * v).sum::<f64>()).sqrt() / s;
    (mu, var, se_var, se_mu)
}

#[test]
fn a_cubic_spline_translation_places_the_node_where_the_curve_says_over_the_shutter() {
    let dir = tempfile::tempdir().unwrap();
    // x(t) on [0, 2] s: keys (v = 0, out-tangent 0) and (in-tangent 0, v = 4), so
    // x = 4·(3s² − 2s³) with s = t/2. The window opens at 0.5 s for 1 s: s = 0.25 → 0.625,
    // s = 0.5 → 2, s = 0.75 → 3.375.
    let v = |x: f32| [x, 0.0, 0.0, 0.0];
    write_file(
        dir.path(),
        "cubic.gltf",
        (0.1, 0.2),
        r#"[{"mesh":0,"translation":[9,1,0],"scale":[1,1,1]}]"#,
        "[0]",
        &[Channel {
            node: 0,
            path: "translation",
            interpolation: "CUBICSPLINE",
            times: &[0.0, 2.0],
            values: &[v(0.0), v(0.0), v(0.0), v(0.0), v(4.0), v(0.0)],
        }],
        "",
    );
    let scene = emitter_scene(
        dir.path(),
        "from = [0, 0, 5]\nto = [0, 0, 0]\nheight = 2",
        [8, 8],
        [0.0, 1.0],
        "file = \"cubic.gltf\"\ntime = 0.5\nshutter_seconds = 1.0",
    );
    let g = &scene.world.geometry;
    assert_eq!(g.objects.len(), 1);
    let o = &g.objects[0];
    let Placement::Instance(motion) = &o.placement else {
        panic!("the animated node is not a moving instance: {:?}", o.placement)
    };
    let InstanceMotion::Quaternions(keys) = &**motion else {
        panic!("the animated node is not a moving instance: {:?}", o.placement)
    };
    assert!(keys.len() > 2, "a cubic curve needs more than one segment ({} keys)", keys.len());
    let strata::geometry::Shape::Mesh(m) = o.shape else { panic!("not a mesh") };
    let (lo, hi) = g.meshes.get(m).to_mesh().bounds();
    for (time, x, exact) in [(0.0, 0.625, true), (0.5, 2.0, false), (1.0, 3.375, true)] {
        let a = motion.at(&o.time_range, time);
        let (wlo, whi) = (a.transform_point3(lo), a.transform_point3(hi));
        // Keys at the window's ends are the curve itself (f32 rounding); between keys the
        // interpolation is within the loader's tolerance (10⁻³ of the box diagonal).
        let tol = if exact { 1e-5 } else { 1e-3 * (hi - lo).length() + 1e-5 };
        // The channel replaces the node's whole `translation` ([9, 1, 0]): y is the curve's 0.
        let want_lo = Vec3::new(x - 0.1, -0.2, 0.0);
        let want_hi = Vec3::new(x + 0.1, 0.2, 0.0);
        assert!(
            (wlo - want_lo).abs().max_element() < tol && (whi - want_hi).abs().max_element() < tol,
            "time {time}: box {wlo}..{whi}, curve gives {want_lo}..{want_hi}"
        );
    }
}

/// The streak of a 0.2-wide quad moving along x at 1 unit/s (16 pixels/s), seen by an
/// orthographic camera 2 units (32 pixels) high, over `shutter` of a 1 s window that opens at
/// frame 6 of 12 fps: its length from the column profile's second moment, the expected length
/// in pixels, and the estimate's standard error.
fn streak(shutter: [f32; 2]) -> (f64, f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let v = |x: f32| [x, 0.0, 0.0, 0.0];
    // x = −1 + t (t in seconds, keys at 0 and 2 s).
    write_file(
        dir.path(),
        "slide.gltf",
        (0.1, 0.4),
        r#"[{"mesh":0}]"#,
        "[0]",
        &[Channel {
            node: 0,
            path: "translation",
            interpolation: "LINEAR",
            times: &[0.0, 2.0],
            values: &[v(-1.0), v(1.0)],
        }],
        "",
    );
    let (w, h) = (64u32, 32u32);
    let scene = emitter_scene(
        dir.path(),
        "from = [0, 0, 5]\nto = [0, 0, 0]\nheight = 2",
        [w, h],
        shutter,
        "file = \"slide.gltf\"\nframe = 6\nfps = 12\nshutter_frames = 12",
    );
    let (m, var) = image(&scene);
    // Column sums: the profile along x (rows are all alike).
    let cols: Vec<f64> = (0..w).map(|x| (0..h).map(|y| m[(y * w + x) as usize]).sum()).collect();
    let col_var: Vec<f64> = (0..w).map(|x| (0..h).map(|y| var[(y * w + x) as usize]).sum()).collect();
    let xs: Vec<f64> = (0..w).map(|x| x as f64 + 0.5).collect();
    let (_, v2, se_v2, _) = moments(&xs, &cols, &col_var);
    // The profile is the quad's box (width 3.2 px) convolved with the travel's box (length d),
    // seen through the pixel box (1 px): variances add, V = (3.2² + d² + 1)/12.
    let width_px = 0.2 * 16.0;
    let d = (12.0 * v2 - 1.0 - width_px * width_px).sqrt();
    let expected = 16.0 * (shutter[1] - shutter[0]) as f64;
    (d, expected, 6.0 * se_v2 / d)
}

#[test]
fn a_translating_node_leaves_a_streak_of_speed_times_shutter() {
    // Tolerance: 4 standard errors of the estimate, plus 0.1 px for reading a continuous
    // profile at pixel centres (the box-filtered profile is piecewise quadratic and C¹;
    // Euler–Maclaurin puts the sum's second moment within a few hundredths of a px² of the
    // integral's for these widths).
    for shutter in [[0.0, 1.0], [0.25, 0.75]] {
        let (d, expected, se) = streak(shutter);
        eprintln!("shutter {shutter:?}: streak {d:.3} px, expected {expected} px, se {se:.3}");
        assert!(
            (d - expected).abs() < 0.1 + 4.0 * se,
            "shutter {shutter:?}: streak {d} px, expected {expected} (se {se})"
        );
    }
}

#[test]
fn a_node_on_a_turning_parent_blurs_along_the_arc() {
    let dir = tempfile::tempdir().unwrap();
    // Parent 0 turns 0 → 90° about z over 1 s (LINEAR: slerp); child 1, a 0.2 quad, sits at
    // x = 1 on it. Its centre runs along the quarter circle of radius 1; the blurred image's
    // centroid is the time average (2/π)(1, 1), at 2√2/π ≈ 0.900 from the pivot (the chord's
    // middle is at 0.707).
    let q90 = [0.0, 0.0, (PI / 4.0).sin() as f32, (PI / 4.0).cos() as f32];
    write_file(
        dir.path(),
        "turn.gltf",
        (0.1, 0.1),
        r#"[{"children":[1]},{"mesh":0,"translation":[1,0,0]}]"#,
        "[0]",
        &[Channel {
            node: 0,
            path: "rotation",
            interpolation: "LINEAR",
            times: &[0.0, 1.0],
            values: &[[0.0, 0.0, 0.0, 1.0], q90],
        }],
        "",
    );
    let n = 64u32;
    let scene = emitter_scene(
        dir.path(),
        "from = [0.5, 0.5, 5]\nto = [0.5, 0.5, 0]\nheight = 1.6",
        [n, n],
        [0.0, 1.0],
        "file = \"turn.gltf\"\ntime = 0\nshutter_seconds = 1",
    );
    let (m, var) = image(&scene);
    // Pixel centres in world units (0.025 per pixel).
    let px = 1.6 / n as f64;
    let xs: Vec<f64> = (0..n * n).map(|i| 0.5 + ((i % n) as f64 + 0.5 - n as f64 / 2.0) * px).collect();
    let ys: Vec<f64> = (0..n * n).map(|i| 0.5 - ((i / n) as f64 + 0.5 - n as f64 / 2.0) * px).collect();
    let (mx, _, _, sx) = moments(&xs, &m, &var);
    let (my, _, _, sy) = moments(&ys, &m, &var);
    let r = (mx * mx + my * my).sqrt();
    let want = 2.0 * 2f64.sqrt() / PI;
    let se = (sx * sx + sy * sy).sqrt();
    eprintln!("centroid ({mx:.4}, {my:.4}), {r:.4} from the pivot (arc {want:.4}, chord 0.7071), se {se:.5}");
    // 4 standard errors, plus a tenth of a pixel for pixel-centre positions.
    let tol = 4.0 * se + 0.1 * px;
    assert!((r - want).abs() < tol, "centroid {r} from the pivot, the arc gives {want} (tol {tol})");
    assert!((mx - my).abs() < tol * 2f64.sqrt(), "the centroid ({mx}, {my}) is off the 45° line");
}

#[test]
fn embree_and_obvhs_agree_on_an_animated_gltf_scene() {
    let dir = tempfile::tempdir().unwrap();
    let q90 = [0.0, 0.0, (PI / 4.0).sin() as f32, (PI / 4.0).cos() as f32];
    let v = |x: f32, y: f32| [x, y, 0.0, 0.0];
    // A still backdrop (node 0), a bar turning about a parent (nodes 1, 2) and a quad sliding
    // along a cubic curve (node 3), 1 unit half-sizes, placed at z = −4 by the shape.
    write_file(
        dir.path(),
        "ab.gltf",
        (1.0, 1.0),
        r#"[{"mesh":0,"translation":[0,0,-3],"scale":[5,4,1]},{"children":[2]},{"mesh":0,"translation":[1.5,0,0],"scale":[1,0.3,1]},{"mesh":0,"translation":[-3,1,1]}]"#,
        "[0,1,3]",
        &[
            Channel {
                node: 1,
                path: "rotation",
                interpolation: "LINEAR",
                times: &[0.0, 1.0],
                values: &[[0.0, 0.0, 0.0, 1.0], q90],
            },
            Channel {
                node: 3,
                path: "translation",
                interpolation: "CUBICSPLINE",
                times: &[0.0, 1.0],
                // The values at z = 1 (the channel replaces the whole translation), in front of
                // the bar's plane: never coplanar with it.
                values: &[
                    v(0.0, 0.0),
                    [-3.0, 1.0, 1.0, 0.0],
                    v(2.0, 0.0),
                    v(2.0, 0.0),
                    [3.0, 1.0, 1.0, 0.0],
                    v(0.0, 0.0),
                ],
            },
        ],
        "",
    );
    let scene = emitter_scene(
        dir.path(),
        "from = [0, 0, 5]\nto = [0, 0, 0]\nheight = 2",
        [8, 8],
        [0.0, 1.0],
        "file = \"ab.gltf\"\ntime = 0\nshutter_seconds = 1\ntransform = { translate = [0, 0, -4] }",
    );
    let g = &scene.world.geometry;
    let moving = g.objects.iter().filter(|o| matches!(o.placement, Placement::Instance(_))).count();
    assert_eq!((g.objects.len(), moving), (3, 2), "one still mesh and two moving nodes");
    util::ab_agreement(g, 11, 100_000, true).assert_within_bounds("animated glTF");
}

/// A bad channel: name, interpolation, times, values, the glTF path the message must name.
type BadCase<'a> = (&'a str, &'a str, &'a [f32], &'a [[f32; 4]], &'a str);

#[test]
fn bad_animation_channels_are_one_line_naming_the_gltf_path() {
    let dir = tempfile::tempdir().unwrap();
    let t = |x: f32| [x, 0.0, 0.0, 0.0];
    let cases: [BadCase; 4] = [
        ("counts", "LINEAR", &[0.0, 1.0], &[t(0.0), t(1.0), t(2.0)], "animations[0].samplers[0].output"),
        ("order", "LINEAR", &[0.0, 1.0, 1.0], &[t(0.0), t(1.0), t(2.0)], "animations[0].samplers[0].input"),
        ("cubic", "CUBICSPLINE", &[0.0, 1.0], &[t(0.0), t(1.0)], "animations[0].samplers[0].output"),
        ("interp", "SMOOTH", &[0.0, 1.0], &[t(0.0), t(1.0)], "animations[0].samplers[0].interpolation"),
    ];
    for (name, interpolation, times, values, want) in cases {
        let file = format!("{name}.gltf");
        write_file(
            dir.path(),
            &file,
            (0.1, 0.1),
            r#"[{"mesh":0}]"#,
            "[0]",
            &[Channel { node: 0, path: "translation", interpolation, times, values }],
            "",
        );
        let text = format!(
            "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 30\n[materials.m]\nalbedo = 0.5\n[[shapes]]\ntype = \"gltf\"\nmaterial = \"m\"\nfile = \"{file}\"\n"
        );
        let err = scene::parse(&text, &dir.path().join("scene.toml"), dir.path()).expect_err(name);
        let line = crate::gltf::chain(&err);
        eprintln!("{name}: {line}");
        assert!(line.contains(want) && line.contains(&file) && !line.contains('\n'), "{name}: {line}");
    }
}

#[test]
fn a_mirroring_animated_node_keeps_its_front_side_as_a_still_one_does() {
    let dir = tempfile::tempdir().unwrap();
    let t = |x: f32| [x, 0.0, 0.0, 0.0];
    // The same mirrored quad (scale −1 in x) twice: node 0 still, node 1 sliding.
    write_file(
        dir.path(),
        "mirror.gltf",
        (0.1, 0.1),
        r#"[{"mesh":0,"scale":[-1,1,1]},{"mesh":0,"scale":[-1,1,1]}]"#,
        "[0,1]",
        &[Channel {
            node: 1,
            path: "translation",
            interpolation: "LINEAR",
            times: &[0.0, 1.0],
            values: &[t(0.0), t(1.0)],
        }],
        "",
    );
    let scene = emitter_scene(
        dir.path(),
        "from = [0, 0, 5]\nto = [0, 0, 0]\nheight = 2",
        [8, 8],
        [0.0, 1.0],
        "file = \"mirror.gltf\"\ntime = 0\nshutter_seconds = 1",
    );
    let g = &scene.world.geometry;
    let normal = |o: &strata::geometry::Object| {
        let strata::geometry::Shape::Mesh(m) = o.shape else { panic!("not a mesh") };
        let mesh = &g.meshes.get(m).to_mesh();
        let x = match &o.placement {
            Placement::World => glam::Affine3A::IDENTITY,
            Placement::Instance(motion) => motion.at(&o.time_range, 0.0),
        };
        let [a, b, c] = mesh.indices[0].map(|i| x.transform_point3(mesh.positions[0][i as usize]));
        (b - a).cross(c - a).normalize()
    };
    assert_eq!(g.objects.len(), 2);
    let (still, moving) = (normal(&g.objects[0]), normal(&g.objects[1]));
    assert!(still.dot(moving) > 0.999, "still {still}, moving {moving}");
}

// -------------------------------------------------------------------------------------------
// Animated glTF cameras: the camera's node (or an ancestor) animated over the frame window
// gives the camera motion keys over the shutter (docs/gltf.md, "Animated cameras").

/// Writes `name.gltf` with `nodes` (JSON) as the scene's roots `scene_nodes`, `channels`, and
/// one perspective camera of vertical field of view `yfov_degrees` (mesh 0, a small quad, is
/// in the file but placed by no node unless `nodes` does).
fn write_camera_file(
    dir: &Path,
    name: &str,
    nodes: &str,
    scene_nodes: &str,
    channels: &[Channel],
    yfov_degrees: f64,
) {
    let yfov = yfov_degrees.to_radians();
    let extra =
        format!(r#","cameras":[{{"type":"perspective","perspective":{{"yfov":{yfov},"znear":0.01}}}}]"#);
    write_file(dir, name, (0.1, 0.1), nodes, scene_nodes, channels, &extra);
}

/// A scene of `camera` (the `[camera]` table's keys after `type = "gltf"`) over a 64 × 16 box
/// filtered film, max depth 1, shutter `[0, 1]`, and `shapes` (TOML).
fn camera_scene(dir: &Path, camera: &str, shapes: &str) -> Result<LoadedScene, String> {
    let text = format!(
        "[camera]\ntype = \"gltf\"\n{camera}\n[film]\nresolution = [64, 16]\nfilter = {{ type = \"box\" }}\n\
         [render]\nmax_depth = 1\nshutter = [0, 1]\n\
         [materials.white]\nalbedo = [0, 0, 0]\nemission = [1, 1, 1]\n{shapes}"
    );
    scene::parse(&text, &dir.join("scene.toml"), dir).map_err(|e| crate::gltf::chain(&e))
}

/// An emissive half-plane x ≥ `edge` at depth z = −`depth`, facing +z.
fn half_plane(edge: f64, depth: f64) -> String {
    format!(
        "[[shapes]]\ntype = \"quad\"\nmaterial = \"white\"\n\
         vertices = [[{edge}, -50, -{depth}], [100, -50, -{depth}], [100, 50, -{depth}], [{edge}, 50, -{depth}]]\n"
    )
}

/// The camera's eye and view direction (its −z, through the film's centre) at Strata time `t`.
fn eye_and_view(s: &LoadedScene, t: f32) -> (glam::DVec3, glam::DVec3) {
    let (w, h) = (s.settings.film.width as f32, s.settings.film.height as f32);
    let ray = s.world.camera.generate_ray(glam::Vec2::new(w / 2.0, h / 2.0), glam::Vec2::ZERO, t);
    (ray.o.as_dvec3(), ray.d.as_dvec3().normalize())
}

#[test]
fn a_translating_gltf_camera_has_keys_where_its_curve_is_over_the_shutter() {
    let dir = tempfile::tempdir().unwrap();
    // The camera node slides LINEAR from (0, 0.5, 3) at 0 s to (D, 0.5, 3) at 1 s, D = 2: by
    // hand x(t) = D·t (the channel replaces the node's whole rest translation [9, 9, 9]). Its
    // rest rotation, 30° about y, stays: it looks along R_y(30°)(−z) = (−sin 30°, 0, −cos 30°).
    // Its scale 2 is ignored, as for a still camera. The window opens at 0.25 s for 0.5 s:
    // x = 0.5 at shutter open, 1 in the middle, 1.5 at close.
    let d = 2.0f32;
    let (s15, c15) = (15f64.to_radians().sin() as f32, 15f64.to_radians().cos() as f32);
    write_camera_file(
        dir.path(),
        "slide.gltf",
        // Node 1 places the quad, so the file is a scene of its own too.
        &format!(
            r#"[{{"camera":0,"translation":[9,9,9],"rotation":[0,{s15},0,{c15}],"scale":[2,2,2]}},{{"mesh":0,"translation":[0,0,-5]}}]"#
        ),
        "[0,1]",
        &[Channel {
            node: 0,
            path: "translation",
            interpolation: "LINEAR",
            times: &[0.0, 1.0],
            values: &[[0.0, 0.5, 3.0, 0.0], [d, 0.5, 3.0, 0.0]],
        }],
        40.0,
    );
    let view = glam::DVec3::new(-30f64.to_radians().sin(), 0.0, -30f64.to_radians().cos());
    let check = |s: &LoadedScene, what: &str, open: f64, close: f64| {
        let motion = s.world.camera.motion();
        // A linear translation is exact with one segment: keys at shutter open and close.
        let times: Vec<f32> = motion.keys().iter().map(|k| k.time).collect();
        assert_eq!(times, [0.0, 1.0], "{what}: key times");
        for (t, x) in [(0.0, open), (0.5, (open + close) / 2.0), (1.0, close)] {
            let (eye, dir) = eye_and_view(s, t);
            let want = glam::DVec3::new(x, 0.5, 3.0);
            assert!((eye - want).length() < 1e-6, "{what}: time {t}: eye {eye}, curve {want}");
            assert!((dir - view).length() < 1e-6, "{what}: time {t}: view {dir}, want {view}");
        }
    };
    let s =
        camera_scene(dir.path(), "file = \"slide.gltf\"\ntime = 0.25\nshutter_seconds = 0.5", "").unwrap();
    check(&s, "[camera] keys", 0.5, 1.5);
    // The same window as `strata render slide.gltf --time 0.25 --shutter-seconds 0.5` (whole-file
    // scene): the keys reach the file's own camera. Its default window (0 s, 1/48 s) likewise.
    let file = dir.path().join("slide.gltf");
    let window =
        scene::gltf_scene::FrameWindow { time: Some(0.25), shutter_seconds: Some(0.5), ..Default::default() };
    let s =
        scene::gltf_scene::load_at(&file, &window).unwrap_or_else(|e| panic!("{}", crate::gltf::chain(&e)));
    check(&s, "whole file, --time 0.25 --shutter-seconds 0.5", 0.5, 1.5);
    let s = scene::load(&file).unwrap_or_else(|e| panic!("{}", crate::gltf::chain(&e)));
    check(&s, "whole file, default window", 0.0, 2.0 / 48.0);
    // A still frame (shutter 0 s) and a window past the last key: one key, the pose there.
    for (keys, x) in [("time = 0.25\nshutter_seconds = 0", 0.5), ("time = 3", 2.0)] {
        let s = camera_scene(dir.path(), &format!("file = \"slide.gltf\"\n{keys}"), "").unwrap();
        assert!(!s.world.camera.motion().is_moving(), "{keys}: a still window gives a still camera");
        let (eye, _) = eye_and_view(&s, 0.7);
        assert!((eye - glam::DVec3::new(x, 0.5, 3.0)).length() < 1e-6, "{keys}: eye {eye}");
    }
}

#[test]
fn a_panning_gltf_camera_turns_along_the_slerp_and_an_orbiting_one_along_the_arc() {
    let dir = tempfile::tempdir().unwrap();
    // Node 0 yaws LINEAR from 0 to 90° about y over 1 s (the window, [0, 1] s). Its view
    // direction at Strata time t is R_y(90°·t)(−z) = (−sin θ, 0, −cos θ), θ = 90°·t: 22.5° at a
    // quarter, 45° in the middle, 67.5° at three quarters. The chord between the end frames
    // (their directions lerped, then normalised) would give atan(1/3) = 18.43° at a quarter.
    let h = (PI / 4.0).sin() as f32;
    let yaw = Channel {
        node: 0,
        path: "rotation",
        interpolation: "LINEAR",
        times: &[0.0, 1.0],
        values: &[[0.0, 0.0, 0.0, 1.0], [0.0, h, 0.0, h]],
    };
    write_camera_file(dir.path(), "pan.gltf", r#"[{"camera":0,"translation":[0,1,0]}]"#, "[0]", &[yaw], 40.0);
    let s = camera_scene(dir.path(), "file = \"pan.gltf\"\ntime = 0\nshutter_seconds = 1", "").unwrap();
    // A rotation about the camera's own eye at constant speed is exact with one segment.
    assert_eq!(s.world.camera.motion().keys().len(), 2);
    for t in [0.0f64, 0.25, 0.5, 0.75, 1.0] {
        let th = t * PI / 2.0;
        let (eye, view) = eye_and_view(&s, t as f32);
        let want = glam::DVec3::new(-th.sin(), 0.0, -th.cos());
        let angle = view.angle_between(want);
        eprintln!("pan t = {t}: view {view:.6}, slerp {want:.6}, {angle:.2e} rad apart");
        assert!(angle < 1e-5, "t = {t}: view {view}, the slerp gives {want} ({angle} rad apart)");
        assert!((eye - glam::DVec3::Y).length() < 1e-6, "t = {t}: the eye {eye} stays at (0, 1, 0)");
    }
    let (_, quarter) = eye_and_view(&s, 0.25);
    let chord = glam::DVec3::new(-0.25, 0.0, -0.75).normalize();
    assert!(quarter.angle_between(chord) > 0.05, "the view at a quarter is the chord's {chord}");

    // An orbit: parent 0 yaws the same way, camera node 1 sits 5 down its +z. The eye runs on
    // the circle 5·(sin θ, 0, cos θ), always looking at the pivot; at the middle it is 5 from
    // the pivot (the chord's middle: 5·cos 45° = 3.54). The keys follow the arc within the
    // loader's tolerance, 10⁻³ of the eye's largest travel from shutter open (5√2) and of the
    // largest turn (90°).
    write_camera_file(
        dir.path(),
        "orbit.gltf",
        r#"[{"children":[1]},{"camera":0,"translation":[0,0,5]}]"#,
        "[0]",
        &[Channel { node: 0, ..yaw }],
        40.0,
    );
    let s = camera_scene(dir.path(), "file = \"orbit.gltf\"\ntime = 0\nshutter_seconds = 1", "").unwrap();
    let n = s.world.camera.motion().keys().len();
    assert!(n > 2, "an orbit needs more than one segment ({n} keys)");
    let (tol_eye, tol_angle) = (1e-3 * 5.0 * 2f64.sqrt() + 1e-5, 1e-3 * PI / 2.0 + 1e-5);
    for t in [0.0f64, 0.13, 0.5, 0.61, 0.9, 1.0] {
        let th = t * PI / 2.0;
        let (eye, view) = eye_and_view(&s, t as f32);
        let want = 5.0 * glam::DVec3::new(th.sin(), 0.0, th.cos());
        eprintln!("orbit t = {t}: eye {eye:.5} ({:.2e} off the arc), {n} keys", (eye - want).length());
        assert!((eye - want).length() < tol_eye, "t = {t}: eye {eye}, the arc gives {want}");
        assert!(view.angle_between(-want.normalize()) < tol_angle, "t = {t}: view {view}");
    }
}

backend_test!(a_translating_gltf_camera_blurs_a_static_edge_into_a_linear_ramp, |backend| {
    // `motion::camera_pan_blurs_a_static_edge_into_a_linear_ramp` with the camera a glTF node:
    // yfov 40°, 64 × 16 px, the node sliding LINEAR from x = 0 to x = D = 3.5 over the 1 s
    // window, looking down −z at the emissive half-plane x ≥ 1.8 at depth d = 4. The
    // time-averaged edge is a linear ramp of width D·h/(2d·tan 20°) = 19.2 px; each column's
    // coverage against the closed form (z-tests, Šidák α = 0.01 over the 64 columns and the
    // image, seed 1, 256 spp).
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (64u32, 16u32);
    let (dist, depth, edge, fov) = (3.5f64, 4.0f64, 1.8f64, 40.0f64);
    write_camera_file(
        dir.path(),
        "dolly.gltf",
        r#"[{"camera":0}]"#,
        "[0]",
        &[Channel {
            node: 0,
            path: "translation",
            interpolation: "LINEAR",
            times: &[0.0, 1.0],
            values: &[[0.0; 4], [dist as f32, 0.0, 0.0, 0.0]],
        }],
        fov,
    );
    let scene = camera_scene(
        dir.path(),
        "file = \"dolly.gltf\"\ntime = 0\nshutter_seconds = 1",
        &half_plane(edge, depth),
    )
    .unwrap();
    assert_eq!((scene.settings.film.width, scene.settings.film.height), (w, h));
    let (_, measured) = crate::motion::coverage_of(scene, backend);
    let k = h as f64 / (2.0 * depth * (fov / 2.0).to_radians().tan());
    let (e0, width) = (w as f64 / 2.0 + edge * k, dist * k);
    assert!((width - 19.2).abs() < 0.05, "ramp width {width} px");
    let e1 = e0 - width;
    let ramp = crate::motion::ramp_integral;
    let column = |x: u32| (ramp(x as f64 + 1.0 - e1) - ramp(x as f64 + 1.0 - e0)) / width;
    let truth: Vec<f64> = (0..w * h).map(|i| column(i % w)).collect();
    crate::motion::assert_regions("glTF camera pan", w, &measured, &truth, w as usize, |x, _| {
        Some(x as usize)
    });
});

#[test]
fn bad_animated_cameras_are_one_line_naming_the_gltf_path() {
    let dir = tempfile::tempdir().unwrap();
    let t = |x: f32| [x, 0.0, 0.0, 0.0];
    // A camera channel whose sampler's times do not increase, or whose outputs are too few.
    let cases: [BadCase; 2] = [
        ("order", "LINEAR", &[0.0, 1.0, 1.0], &[t(0.0), t(1.0), t(2.0)], "animations[0].samplers[0].input"),
        ("counts", "LINEAR", &[0.0, 1.0], &[t(0.0)], "animations[0].samplers[0].output"),
    ];
    for (name, interpolation, times, values, want) in cases {
        let file = format!("cam-{name}.gltf");
        let path = "translation";
        write_camera_file(
            dir.path(),
            &file,
            r#"[{"camera":0}]"#,
            "[0]",
            &[Channel { node: 0, path, interpolation, times, values }],
            40.0,
        );
        let e = camera_scene(dir.path(), &format!("file = \"{file}\""), "").expect_err(name);
        eprintln!("{name}: {e}");
        assert!(
            e.contains(want) && e.contains(&file) && e.contains("camera.file") && !e.contains('\n'),
            "{name}: {e}"
        );
    }
    // A camera whose scale shrinks to 0 at 1 s, inside the window: singular there.
    write_camera_file(
        dir.path(),
        "shrink.gltf",
        r#"[{"camera":0}]"#,
        "[0]",
        &[Channel {
            node: 0,
            path: "scale",
            interpolation: "LINEAR",
            times: &[0.0, 1.0],
            values: &[[1.0, 1.0, 1.0, 0.0], [0.0; 4]],
        }],
        40.0,
    );
    let e =
        camera_scene(dir.path(), "file = \"shrink.gltf\"\ntime = 0\nshutter_seconds = 1", "").unwrap_err();
    assert!(e.contains("nodes[0] (cameras[0])") && e.contains("at 1 s") && !e.contains('\n'), "{e}");
    // Bad window keys name the camera's key.
    for (keys, want) in [
        ("fps = 0", "camera.fps: must be positive"),
        ("frame = 3", "camera.fps: `frame` needs `fps`"),
        ("time = 1\nframe = 3\nfps = 24", "camera.frame: give `time` or `frame`"),
        ("shutter_seconds = -1", "camera.shutter_seconds: must not be negative"),
    ] {
        let e = camera_scene(dir.path(), &format!("file = \"shrink.gltf\"\n{keys}"), "").unwrap_err();
        assert!(e.contains(want) && !e.contains('\n'), "{keys}: {e}");
    }
}
