//! glTF node animation as motion blur (`scene::gltf_animation`), on files the tests write: a
//! CUBICSPLINE-translated node's keys put its box where the curve evaluated by hand does at
//! shutter open, middle and close; a LINEAR-translated bright quad leaves a streak whose length
//! (from the second moment of its column profile) is speed × shutter, with and without a
//! narrower `render.shutter` on top; a quad on a turning parent blurs along the arc (its
//! time-averaged centroid at the closed-form distance `2√2/π · R` from the pivot, not on the
//! chord); Embree and obvhs agree on an animated scene; bad channels are one line naming the
//! glTF path; morph-target weights and skins are warned about.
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
fn emitter_scene(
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
fn image(scene: &LoadedScene) -> (Vec<f64>, Vec<f64>) {
    let film = util::render(scene, Backend::Embree);
    (
        film.pixels.iter().map(|p| p.mean()[0]).collect(),
        film.pixels.iter().map(|p| p.mean_variance()[0]).collect(),
    )
}

/// The weighted mean and variance of positions `x` with weights `c`, the standard error of
/// the variance from the weights' own variances `v` (delta method), and the mean's.
fn moments(x: &[f64], c: &[f64], v: &[f64]) -> (f64, f64, f64, f64) {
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
fn morph_weights_and_skins_are_warned_about_and_still_files_are_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    write_file(
        dir.path(),
        "weights.gltf",
        (0.1, 0.1),
        r#"[{"mesh":0,"skin":0}]"#,
        "[0]",
        &[Channel {
            node: 0,
            path: "weights",
            interpolation: "LINEAR",
            times: &[0.0, 1.0],
            values: &[[0.0; 4], [1.0; 4]],
        }],
        r#","skins":[{"joints":[0]}]"#,
    );
    let text = "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 30\n[materials.m]\nalbedo = 0.5\n[[shapes]]\ntype = \"gltf\"\nmaterial = \"m\"\nfile = \"weights.gltf\"\n";
    let scene = scene::parse(text, &dir.path().join("scene.toml"), dir.path()).unwrap();
    assert_eq!(scene.warnings.len(), 2, "{:?}", scene.warnings);
    assert!(
        scene.warnings[0].contains("morph-target weight") && scene.warnings[1].contains("skin"),
        "{:?}",
        scene.warnings
    );
    // Nothing moves: the node is baked into one world-space mesh, as without animations.
    assert_eq!(scene.world.geometry.objects.len(), 1);
    assert_eq!(scene.world.geometry.objects[0].placement, Placement::World);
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
