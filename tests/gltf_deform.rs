//! glTF morph targets and skins as deforming meshes (`scene::gltf_deform`), on files the tests
//! write: a morph target moving a quad by a known offset under a `LINEAR` weight puts its box
//! where `p₀ + w(t)·Δp` does at shutter open, middle and close, and leaves a streak of the
//! travel's length; static `mesh.weights` / `node.weights` shape a still mesh (and a rigidly
//! moving one); `CUBICSPLINE` weights follow the Hermite curve with the spec's tangent layout; a
//! two-joint skin whose tip joint turns 90° puts each vertex (and normal) where linear blend
//! skinning computed by hand in f64 does, ignoring the skinned node's own transform; Embree and
//! obvhs agree on deforming files; bad skins and morph targets are one line naming the glTF
//! path; `summarize_gltf` lists them.
//!
//! Seeds: film seed 1 (the shared emitter scene), ab seed 13, fixed before the first run.

use std::f64::consts::PI;
use std::path::Path;

use glam::{DVec3, Vec3};
use strata::geometry::{Placement, Shape};
use strata::scene::{self, LoadedScene};

use crate::gltf::Doc;
use crate::gltf_animation::{emitter_scene, image, moments};
use crate::util;

fn floats(d: &mut Doc, v: &[f32], ty: &str, per: usize) -> usize {
    let b: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
    d.accessor(&b, v.len() / per, ty, 5126)
}

/// `,"animations":[...]` with one channel on `node`'s `path`.
fn animation(d: &mut Doc, node: usize, path: &str, interp: &str, times: &[f32], values: &[f32]) -> String {
    let input = floats(d, times, "SCALAR", 1);
    let (ty, per) = match path {
        "weights" => ("SCALAR", 1),
        "rotation" => ("VEC4", 4),
        _ => ("VEC3", 3),
    };
    let output = floats(d, values, ty, per);
    format!(
        r#","animations":[{{"samplers":[{{"input":{input},"output":{output},"interpolation":"{interp}"}}],"channels":[{{"sampler":0,"target":{{"node":{node},"path":"{path}"}}}}]}}]"#
    )
}

/// A channel on node 0: its path ("weights", "translation", ...), interpolation, key times,
/// values.
type Channel<'a> = (&'a str, &'a str, &'a [f32], &'a [f32]);

/// Writes `name`: a quad of half-sizes `(a, b)` centred at `(cx, 0, 0)` facing +z, with one
/// morph target per entry of `disps` (each displacing every vertex by it); `mesh_extra` and
/// `node` are JSON (the mesh's further members, node 0), `anim` a channel on node 0.
#[allow(clippy::too_many_arguments)] // the fixture's knobs, each varied by some test
fn write_morph(
    dir: &Path,
    name: &str,
    (a, b): (f32, f32),
    cx: f32,
    disps: &[[f32; 3]],
    mesh_extra: &str,
    node: &str,
    anim: Option<Channel>,
) {
    let mut d = Doc::default();
    let p = d.vec3(&[[cx - a, -b, 0.0], [cx + a, -b, 0.0], [cx + a, b, 0.0], [cx - a, b, 0.0]]);
    let i = d.u16s(&[0, 1, 2, 0, 2, 3]);
    let targets: Vec<String> =
        disps.iter().map(|&t| format!(r#"{{"POSITION":{}}}"#, d.vec3(&[t; 4]))).collect();
    let anims = anim.map_or(String::new(), |(path, interp, times, values)| {
        animation(&mut d, 0, path, interp, times, values)
    });
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p}}},"indices":{i},"targets":[{}]}}]{mesh_extra}}}],"nodes":[{node}],"scenes":[{{"nodes":[0]}}],"scene":0{anims}"#,
        targets.join(",")
    );
    std::fs::write(dir.join(name), d.gltf(&rest)).unwrap();
}

/// Object `k`'s vertices at Strata time `t` (world-placed meshes: lerp of its steps).
fn vertices_at(scene: &LoadedScene, k: usize, t: f32) -> Vec<Vec3> {
    let g = &scene.world.geometry;
    let o = &g.objects[k];
    let Shape::Mesh(m) = o.shape else { panic!("not a mesh") };
    let mesh = g.meshes.get(m);
    let (s, f) = o.time_range.segment(t, mesh.steps());
    let a = mesh.positions(s);
    let b = if mesh.steps() > 1 { mesh.positions(s + 1) } else { a };
    let x = match &o.placement {
        Placement::World => glam::Affine3A::IDENTITY,
        Placement::Instance(motion) => motion.at(&o.time_range, t),
    };
    a.iter().zip(b).map(|(p, q)| x.transform_point3(p.lerp(*q, f))).collect()
}

fn bounds(v: &[Vec3]) -> (Vec3, Vec3) {
    v.iter().fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
}

fn steps_of(scene: &LoadedScene, k: usize) -> usize {
    let g = &scene.world.geometry;
    let Shape::Mesh(m) = g.objects[k].shape else { panic!("not a mesh") };
    g.meshes.get(m).steps()
}

/// Asserts that the quad's box at `t` is `[cx − a, cx + a] × [cy − b, cy + b]` within `tol`.
fn assert_box(scene: &LoadedScene, t: f32, (cx, cy): (f64, f64), (a, b): (f64, f64), tol: f64, what: &str) {
    let (lo, hi) = bounds(&vertices_at(scene, 0, t));
    let want_lo = DVec3::new(cx - a, cy - b, 0.0);
    let want_hi = DVec3::new(cx + a, cy + b, 0.0);
    let err =
        (lo.as_dvec3() - want_lo).abs().max_element().max((hi.as_dvec3() - want_hi).abs().max_element());
    assert!(err <= tol, "{what}: time {t}: box {lo}..{hi}, by hand {want_lo}..{want_hi} (tol {tol})");
}

const CAMERA: &str = "from = [0, 0, 5]\nto = [0, 0, 0]\nheight = 2";

#[test]
fn a_linear_weight_moves_a_morph_target_quad_on_a_straight_line_in_two_steps() {
    let dir = tempfile::tempdir().unwrap();
    // Base quad at x = −1, target Δp = (2, 0, 0), weight 0 → 1 over [0, 2] s. The window opens at
    // 0.5 s for 1 s: w = (0.5 + x)/2 at Strata time x, so the centre is at −1 + 2w = x − 0.5.
    let anim = ("weights", "LINEAR", &[0.0f32, 2.0][..], &[0.0f32, 1.0][..]);
    write_morph(
        dir.path(),
        "morph.gltf",
        (0.1, 0.4),
        -1.0,
        &[[2.0, 0.0, 0.0]],
        "",
        r#"{"mesh":0}"#,
        Some(anim),
    );
    let scene = emitter_scene(
        dir.path(),
        CAMERA,
        [8, 8],
        [0.0, 1.0],
        "file = \"morph.gltf\"\ntime = 0.5\nshutter_seconds = 1",
    );
    assert_eq!(scene.world.geometry.objects.len(), 1);
    assert_eq!(scene.world.geometry.objects[0].placement, Placement::World);
    // Every vertex moves at constant velocity: one segment is exact.
    assert_eq!(steps_of(&scene, 0), 2);
    for t in [0.0f32, 0.25, 0.5, 1.0] {
        assert_box(&scene, t, (t as f64 - 0.5, 0.0), (0.1, 0.4), 1e-5, "LINEAR weight");
    }
}

/// The streak of the morphing quad of the test above (0.2 wide, travelling 1 unit = 16 pixels
/// over the window) through `shutter`: its length from the column profile's second moment, the
/// expected length, and the estimate's standard error (as `gltf_animation`'s streak test).
fn streak(shutter: [f32; 2]) -> (f64, f64, f64) {
    let dir = tempfile::tempdir().unwrap();
    let anim = ("weights", "LINEAR", &[0.0f32, 2.0][..], &[0.0f32, 1.0][..]);
    write_morph(
        dir.path(),
        "morph.gltf",
        (0.1, 0.4),
        -1.0,
        &[[2.0, 0.0, 0.0]],
        "",
        r#"{"mesh":0}"#,
        Some(anim),
    );
    let (w, h) = (64u32, 32u32);
    let scene = emitter_scene(
        dir.path(),
        CAMERA,
        [w, h],
        shutter,
        "file = \"morph.gltf\"\ntime = 0.5\nshutter_seconds = 1",
    );
    let (m, var) = image(&scene);
    let cols: Vec<f64> = (0..w).map(|x| (0..h).map(|y| m[(y * w + x) as usize]).sum()).collect();
    let col_var: Vec<f64> = (0..w).map(|x| (0..h).map(|y| var[(y * w + x) as usize]).sum()).collect();
    let xs: Vec<f64> = (0..w).map(|x| x as f64 + 0.5).collect();
    let (_, v2, se_v2, _) = moments(&xs, &cols, &col_var);
    // The quad's box (3.2 px) convolved with the travel's box (d) and the pixel's (1 px):
    // V = (3.2² + d² + 1)/12.
    let width_px = 0.2 * 16.0;
    let d = (12.0 * v2 - 1.0 - width_px * width_px).sqrt();
    (d, 16.0 * (shutter[1] - shutter[0]) as f64, 6.0 * se_v2 / d)
}

#[test]
fn a_morphing_quad_leaves_a_streak_of_its_travel() {
    // Tolerance: 4 standard errors plus 0.1 px for the pixel-centre sums (as for node motion).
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
fn static_weights_shape_a_still_mesh_and_a_rigidly_moving_one() {
    let dir = tempfile::tempdir().unwrap();
    let shape = "file = \"w.gltf\"\ntime = 0\nshutter_seconds = 1";
    // w.gltf: the 0.2 × 0.8 quad centred at (−1, 0, 0) with these targets, mesh members, node
    // and channel.
    let write = |targets: &[[f32; 3]], mesh_extra: &str, node: &str, anim: Option<Channel>| {
        write_morph(dir.path(), "w.gltf", (0.1, 0.4), -1.0, targets, mesh_extra, node, anim)
    };
    // mesh.weights 0.5 with Δp = (2, 0, 0): the centre at −1 + 1 = 0; no animation, one step.
    write(&[[2.0, 0.0, 0.0]], r#","weights":[0.5]"#, r#"{"mesh":0}"#, None);
    let scene = emitter_scene(dir.path(), CAMERA, [8, 8], [0.0, 1.0], shape);
    assert_eq!(scene.world.geometry.objects.len(), 1);
    assert_eq!(steps_of(&scene, 0), 1, "static weights give one step");
    assert_eq!(scene.world.geometry.objects[0].placement, Placement::World);
    assert_box(&scene, 0.5, (0.0, 0.0), (0.1, 0.4), 1e-6, "mesh.weights");
    // node.weights 0.25 overrides them: −1 + 0.5.
    write(&[[2.0, 0.0, 0.0]], r#","weights":[0.5]"#, r#"{"mesh":0,"weights":[0.25]}"#, None);
    let scene = emitter_scene(dir.path(), CAMERA, [8, 8], [0.0, 1.0], shape);
    assert_box(&scene, 0.5, (-0.5, 0.0), (0.1, 0.4), 1e-6, "node.weights");
    // Two targets, neither weight given: zero, the base shape.
    write(&[[2.0, 0.0, 0.0], [0.0, 3.0, 0.0]], "", r#"{"mesh":0}"#, None);
    let scene = emitter_scene(dir.path(), CAMERA, [8, 8], [0.0, 1.0], shape);
    assert_box(&scene, 0.5, (-1.0, 0.0), (0.1, 0.4), 1e-6, "no weights");
    // Static weights on a node sliding LINEAR (0, 0, 0) → (1, 0, 0) over the 1 s window: the
    // morphed quad (centre 0) in node space, moved rigidly by instance keys: centre at x.
    let slide = ("translation", "LINEAR", &[0.0f32, 1.0][..], &[0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0][..]);
    write(&[[2.0, 0.0, 0.0]], r#","weights":[0.5]"#, r#"{"mesh":0}"#, Some(slide));
    let scene = emitter_scene(dir.path(), CAMERA, [8, 8], [0.0, 1.0], shape);
    assert!(matches!(scene.world.geometry.objects[0].placement, Placement::Instance(_)));
    assert_eq!(steps_of(&scene, 0), 1);
    for t in [0.0f32, 0.5, 1.0] {
        assert_box(&scene, t, (t as f64, 0.0), (0.1, 0.4), 1e-5, "static weights, moving node");
    }
}

#[test]
fn cubic_spline_weights_follow_the_hermite_curve_with_the_spec_tangent_layout() {
    let dir = tempfile::tempdir().unwrap();
    // Two targets, Δp₀ = (2, 0, 0) and Δp₁ = (0, 1, 0); keys at 0 and 2 s, per key
    // [a₀ a₁ | v₀ v₁ | b₀ b₁]: w₀ goes 0 → 1 with zero tangents (w₀ = 3s² − 2s³, s = t/2), w₁
    // holds 0.5; the 9s are tangents outside the curve (key 0's in, key 1's out), never read.
    let values = [9.0, 9.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 9.0, 9.0];
    let anim = ("weights", "CUBICSPLINE", &[0.0f32, 2.0][..], &values[..]);
    write_morph(
        dir.path(),
        "cubic.gltf",
        (0.1, 0.4),
        -1.0,
        &[[2.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "",
        r#"{"mesh":0}"#,
        Some(anim),
    );
    // The window is the whole curve: s = x.
    let scene = emitter_scene(
        dir.path(),
        CAMERA,
        [8, 8],
        [0.0, 1.0],
        "file = \"cubic.gltf\"\ntime = 0\nshutter_seconds = 2",
    );
    let n = steps_of(&scene, 0);
    assert!(n > 2, "a cubic needs more than one segment ({n} steps)");
    let centre = |s: f64| (-1.0 + 2.0 * (3.0 * s * s - 2.0 * s * s * s), 0.5);
    // The box over open and close: x in [−1.1, 1.1], y in [0.1, 0.9]; its diagonal.
    let diag = (2.2f64 * 2.2 + 0.8 * 0.8).sqrt();
    for (t, exact) in [(0.0f32, true), (0.3, false), (0.5, true), (0.7, false), (1.0, true)] {
        // Steps are the curve itself (f32 rounding); between them within the loader's
        // tolerance, 10⁻³ of the diagonal.
        let tol = if exact { 1e-5 } else { 1e-3 * diag + 1e-5 };
        assert_box(&scene, t, centre(t as f64), (0.1, 0.4), tol, "CUBICSPLINE weights");
    }
}

/// Writes `name`: a 0.2 × 2 strip along y (vertices at y = 0, 1, 2, x = ±0.1, NORMAL +z)
/// skinned by joints 1 (the root, at the origin) and 2 (its child at y = 1, turning 0 → 90°
/// about x over [0, 1] s, LINEAR); the bottom pair bound to joint 0 of the skin, the middle
/// half and half, the top to joint 1. The skinned node 0 is translated by (100, 0, 0), which
/// the spec says to ignore. `joints` / `weights` / `ibm_count` replace the good values, and
/// `skin_attributes: false` leaves JOINTS_0/WEIGHTS_0 out.
fn write_skin(
    dir: &Path,
    name: &str,
    joints: Option<&[[u8; 4]]>,
    weights: Option<&[[f32; 4]]>,
    ibm_count: usize,
    skin_attributes: bool,
) {
    let mut d = Doc::default();
    let pos: Vec<[f32; 3]> =
        (0..6).map(|i| [if i % 2 == 0 { -0.1 } else { 0.1 }, (i / 2) as f32, 0.0]).collect();
    let p = d.vec3(&pos);
    let nrm: Vec<f32> = [0.0, 0.0, 1.0].repeat(6);
    let n = floats(&mut d, &nrm, "VEC3", 3);
    let i = d.u16s(&[0, 1, 3, 0, 3, 2, 2, 3, 5, 2, 5, 4]);
    let good_j = [[0u8, 0, 0, 0], [0, 0, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]];
    let good_w = [
        [1.0f32, 0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0, 0.0],
        [0.5, 0.5, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0],
    ];
    let jb: Vec<u8> = joints.unwrap_or(&good_j).iter().flatten().copied().collect();
    let j = d.accessor(&jb, jb.len() / 4, "VEC4", 5121);
    let wv: Vec<f32> = weights.unwrap_or(&good_w).iter().flatten().copied().collect();
    let w = floats(&mut d, &wv, "VEC4", 4);
    let ibms: Vec<f32> = [
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 1.0],
    ][..ibm_count]
        .concat();
    let ibm = floats(&mut d, &ibms, "MAT4", 16);
    let h = (PI / 4.0).sin() as f32;
    let anims =
        animation(&mut d, 2, "rotation", "LINEAR", &[0.0, 1.0], &[0.0, 0.0, 0.0, 1.0, h, 0.0, 0.0, h]);
    let skin_attrs =
        if skin_attributes { format!(r#","JOINTS_0":{j},"WEIGHTS_0":{w}"#) } else { String::new() };
    let rest = format!(
        r#""meshes":[{{"primitives":[{{"attributes":{{"POSITION":{p},"NORMAL":{n}{skin_attrs}}},"indices":{i}}}]}}],
          "skins":[{{"joints":[1,2],"inverseBindMatrices":{ibm}}}],
          "nodes":[{{"mesh":0,"skin":0,"translation":[100,0,0]}},{{"children":[2]}},{{"translation":[0,1,0]}}],
          "scenes":[{{"nodes":[0,1]}}],"scene":0{anims}"#
    );
    std::fs::write(dir.join(name), d.gltf(&rest)).unwrap();
}

#[test]
fn a_two_joint_skin_places_each_vertex_by_linear_blend_skinning() {
    let dir = tempfile::tempdir().unwrap();
    write_skin(dir.path(), "skin.gltf", None, None, 2, true);
    let scene = emitter_scene(
        dir.path(),
        CAMERA,
        [8, 8],
        [0.0, 1.0],
        "file = \"skin.gltf\"\ntime = 0\nshutter_seconds = 1",
    );
    let g = &scene.world.geometry;
    assert_eq!(g.objects.len(), 1);
    assert_eq!(g.objects[0].placement, Placement::World);
    let n = steps_of(&scene, 0);
    assert!(n > 2, "the tip turns on an arc: more than one segment ({n} steps)");
    // By hand, θ = 90°·x (a LINEAR slerp about one axis turns at constant speed), J₁ =
    // T(0,1,0)·Rx(θ)·T(0,−1,0), J₀ = I: bottom (x, 0, 0) stays; middle ½p + ½J₁p = (x, 1, 0)
    // (J₁ fixes the pivot's level); top J₁(x, 2, 0) = (x, 1 + cos θ, sin θ). The node's own
    // (100, 0, 0) is ignored. Normals: the top's Rx(θ)(0, 0, 1) = (0, −sin θ, cos θ); the
    // middle's by the inverse transpose of ½(I + Rx(θ)) = cos(θ/2)·Rx(θ/2): (0, −sin θ/2, cos θ/2).
    let truth = |i: usize, x: f64| {
        let th = x * PI / 2.0;
        let px = if i.is_multiple_of(2) { -0.1 } else { 0.1 };
        match i / 2 {
            0 => (DVec3::new(px, 0.0, 0.0), DVec3::Z),
            1 => (DVec3::new(px, 1.0, 0.0), DVec3::new(0.0, -(th / 2.0).sin(), (th / 2.0).cos())),
            _ => (DVec3::new(px, 1.0 + th.cos(), th.sin()), DVec3::new(0.0, -th.sin(), th.cos())),
        }
    };
    // The box over open and close: x ±0.1, y [0, 2], z [0, 1].
    let diag = (0.2f64 * 0.2 + 4.0 + 1.0).sqrt();
    let Shape::Mesh(m) = g.objects[0].shape else { panic!("not a mesh") };
    let mesh = g.meshes.get(m);
    for (t, exact) in [(0.0f32, true), (0.3, false), (0.5, true), (0.77, false), (1.0, true)] {
        let v = vertices_at(&scene, 0, t);
        assert_eq!(v.len(), 6, "the strip keeps its six vertices");
        let tol = if exact { 1e-5 } else { 1e-3 * diag + 1e-5 };
        for (i, p) in v.iter().enumerate() {
            let (want, _) = truth(i, t as f64);
            let err = (p.as_dvec3() - want).length();
            assert!(
                err <= tol,
                "time {t}: vertex {i} at {p}, by hand {want} ({err:.2e} apart, tol {tol:.1e})"
            );
        }
        if exact {
            // At a step the normals are the step's own.
            let (s, f) = g.objects[0].time_range.segment(t, mesh.steps());
            let step = if f > 0.5 { s + 1 } else { s };
            let normals = mesh.normals(step).expect("the strip has normals");
            for (i, nrm) in normals.iter().enumerate() {
                let (_, want) = truth(i, t as f64);
                let err = (nrm.as_dvec3() - want).length();
                assert!(err <= 1e-5, "time {t}: normal {i} {nrm}, by hand {want}");
            }
        }
    }
}

#[test]
fn embree_and_obvhs_agree_on_deforming_gltf_files() {
    // A still backdrop (z = −6) behind the skinned strip (scaled to 4 × 4, at z = −4) and the
    // cubic-weight quad (scaled to 0.8 × 4.8 sweeping x from −4 to 4, at z = −3): rays at
    // uniform times see both deform.
    let dir = tempfile::tempdir().unwrap();
    write_skin(dir.path(), "skin.gltf", None, None, 2, true);
    let values = [9.0, 9.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 1.0, 0.5, 9.0, 9.0];
    let anim = ("weights", "CUBICSPLINE", &[0.0f32, 2.0][..], &values[..]);
    write_morph(
        dir.path(),
        "cubic.gltf",
        (0.1, 0.4),
        -1.0,
        &[[2.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "",
        r#"{"mesh":0}"#,
        Some(anim),
    );
    let text = r#"
[camera]
from = [0, 0, 5]
to = [0, 0, 0]
fov = 30
[materials.m]
albedo = 0.5
[[shapes]]
type = "quad"
material = "m"
vertices = [[-4, -3, -6], [4, -3, -6], [4, 3, -6], [-4, 3, -6]]
[[shapes]]
type = "gltf"
material = "m"
file = "skin.gltf"
time = 0
shutter_seconds = 1
transform = { translate = [0, -2, -4], scale = [20, 2, 1] }
[[shapes]]
type = "gltf"
material = "m"
file = "cubic.gltf"
time = 0
shutter_seconds = 2
transform = { translate = [0, -1.5, -3], scale = [4, 6, 1] }
"#;
    let scene = scene::parse(text, &dir.path().join("scene.toml"), dir.path()).unwrap();
    let g = &scene.world.geometry;
    assert_eq!(g.objects.len(), 3);
    for k in [1, 2] {
        assert!(steps_of(&scene, k) > 2, "object {k} deforms");
    }
    util::ab_agreement(g, 13, 100_000, true).assert_within_bounds("deforming glTF files");
}

/// Loads `file` as a gltf shape with a TOML material; the error's one line.
fn error_of(dir: &Path, file: &str) -> String {
    let text = format!(
        "[camera]\nfrom = [0, 0, 5]\nto = [0, 0, 0]\nfov = 30\n[materials.m]\nalbedo = 0.5\n[[shapes]]\ntype = \"gltf\"\nmaterial = \"m\"\nfile = \"{file}\"\n"
    );
    let err = scene::parse(&text, &dir.join("scene.toml"), dir).expect_err(file);
    crate::gltf::chain(&err)
}

#[test]
fn bad_skins_and_morph_targets_are_one_line_naming_the_gltf_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut cases: Vec<(&str, &str)> = Vec::new();
    // A joint index past the skin's two joints.
    let j = [[0u8, 0, 0, 0], [0, 0, 0, 0], [0, 2, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]];
    write_skin(d, "joint.gltf", Some(&j), None, 2, true);
    cases.push(("joint.gltf", "meshes[0].primitives[0].attributes.JOINTS_0"));
    // Five weight sets for six positions.
    write_skin(d, "wcount.gltf", None, Some(&[[1.0, 0.0, 0.0, 0.0]; 5]), 2, true);
    cases.push(("wcount.gltf", "meshes[0].primitives[0].attributes.WEIGHTS_0"));
    // A negative weight.
    let mut w = [[1.0f32, 0.0, 0.0, 0.0]; 6];
    w[3] = [1.5, -0.5, 0.0, 0.0];
    write_skin(d, "negative.gltf", None, Some(&w), 2, true);
    cases.push(("negative.gltf", "meshes[0].primitives[0].attributes.WEIGHTS_0"));
    // One inverse bind matrix for two joints.
    write_skin(d, "ibm.gltf", None, None, 1, true);
    cases.push(("ibm.gltf", "skins[0].inverseBindMatrices"));
    // A skinned node whose primitive has no JOINTS_0 / WEIGHTS_0.
    write_skin(d, "nojoints.gltf", None, None, 2, false);
    cases.push(("nojoints.gltf", "meshes[0].primitives[0].attributes"));
    // node.weights of the wrong length.
    write_morph(
        d,
        "nodew.gltf",
        (0.1, 0.1),
        0.0,
        &[[1.0, 0.0, 0.0]],
        "",
        r#"{"mesh":0,"weights":[0.5,0.5]}"#,
        None,
    );
    cases.push(("nodew.gltf", "nodes[0].weights"));
    write_morph(
        d,
        "meshw.gltf",
        (0.1, 0.1),
        0.0,
        &[[1.0, 0.0, 0.0]],
        r#","weights":[]"#,
        r#"{"mesh":0}"#,
        None,
    );
    cases.push(("meshw.gltf", "meshes[0].weights"));
    // A weights channel with three values for two keys of one target.
    let anim = ("weights", "LINEAR", &[0.0f32, 1.0][..], &[0.0f32, 1.0, 2.0][..]);
    write_morph(d, "wout.gltf", (0.1, 0.1), 0.0, &[[1.0, 0.0, 0.0]], "", r#"{"mesh":0}"#, Some(anim));
    cases.push(("wout.gltf", "animations[0].samplers[0].output"));
    // A weights channel on a mesh without morph targets.
    let anim = ("weights", "LINEAR", &[0.0f32, 1.0][..], &[0.0f32, 1.0][..]);
    write_morph(d, "notargets.gltf", (0.1, 0.1), 0.0, &[], "", r#"{"mesh":0}"#, Some(anim));
    let text = std::fs::read_to_string(d.join("notargets.gltf")).unwrap().replace(r#","targets":[]"#, "");
    std::fs::write(d.join("notargets.gltf"), text).unwrap();
    cases.push(("notargets.gltf", "animations[0].channels[0].target"));
    // Primitives with different target counts, and a second target's POSITION too short.
    let mut doc = Doc::default();
    let p = doc.vec3(&[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
    let i = doc.u16s(&[0, 1, 2, 0, 2, 3]);
    let t = doc.vec3(&[[1.0, 0.0, 0.0]; 4]);
    let short = doc.vec3(&[[1.0, 0.0, 0.0]; 3]);
    let prim =
        |targets: &str| format!(r#"{{"attributes":{{"POSITION":{p}}},"indices":{i},"targets":[{targets}]}}"#);
    let one = format!(r#"{{"POSITION":{t}}}"#);
    let counts = format!(
        r#""meshes":[{{"primitives":[{},{}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#,
        prim(&one),
        prim(&format!("{one},{one}"))
    );
    std::fs::write(d.join("counts.gltf"), doc.gltf(&counts)).unwrap();
    cases.push(("counts.gltf", "meshes[0].primitives[1].targets"));
    let shortened = format!(
        r#""meshes":[{{"primitives":[{}]}}],"nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0"#,
        prim(&format!(r#"{one},{{"POSITION":{short}}}"#))
    );
    std::fs::write(d.join("short.gltf"), doc.gltf(&shortened)).unwrap();
    cases.push(("short.gltf", "meshes[0].primitives[0].targets[1].POSITION"));
    for (file, want) in cases {
        let line = error_of(d, file);
        eprintln!("{file}: {line}");
        assert!(line.contains(want) && line.contains(file) && !line.contains('\n'), "{file}: {line}");
    }
}

#[test]
fn summaries_list_morph_targets_and_skins() {
    let dir = tempfile::tempdir().unwrap();
    write_skin(dir.path(), "skin.gltf", None, None, 2, true);
    let s = scene::gltf::summarize_gltf(&dir.path().join("skin.gltf")).unwrap();
    assert_eq!(
        (s.skins, s.morph_targets, s.warnings.len()),
        (vec!["skins[0] (2 joints)".to_string()], vec![], 0)
    );
    // As imported at the default window's start (time 0, the bind pose): six vertices.
    assert_eq!((s.triangles, s.vertices), (4, 6));
    write_morph(
        dir.path(),
        "m.gltf",
        (0.1, 0.1),
        0.0,
        &[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "",
        r#"{"mesh":0}"#,
        None,
    );
    let s = scene::gltf::summarize_gltf(&dir.path().join("m.gltf")).unwrap();
    assert_eq!((s.skins, s.morph_targets), (vec![], vec!["meshes[0] (2 targets)".to_string()]));
}
