//! A file exported by Blender's own glTF exporter (`tests/data/blender/scene.glb`, written by
//! `scripts/blender_fixtures.py` with the `bpy` 5.0.1 wheel) against Blender's own numbers
//! (`truth.json`, computed by the script from Blender's data and evaluated depsgraph, not from
//! the file) and against Cycles' render of the same file (`cycles-albedo.exr`): the importer's
//! triangle and vertex counts and world bounds per object, the animated objects' poses at
//! frames 0, 6, 12 and 24, the camera's field of view and framing (each object's origin lands
//! at the pixel `bpy_extras.object_utils.world_to_camera_view` projects it to), the lights in
//! the units of docs/gltf.md, the albedo AOV against Cycles' base colour (silhouettes,
//! texture orientation, per-pixel difference, on both backends), and the direct light of the
//! file's point light on white diffuse surfaces against Cycles' (`point-only.glb`,
//! `cycles-direct.exr`). See docs/gltf.md, "Blender fixtures".
//!
//! Blender is Z-up, glTF Y-up: the exporter writes a Blender point `(x, y, z)` as glTF
//! `(x, z, −y)` ([`yup`]), a rotation `R` as `C · R · Cᵀ`.
//!
//! `Morph` (a shape key: a glTF morph target whose weight goes 0 → 1 over frames 0–24) and
//! `Skinned` (a column on a two-bone armature: a glTF skin) are checked like the rigid objects:
//! their bounds at frames 0, 6, 12, 24 against Blender's evaluated meshes, and their pixels in
//! both comparisons with Cycles.
//!
//! Seed: film seed 1, fixed before the first run.

use std::collections::BTreeMap;
use std::path::PathBuf;

use glam::{DMat3, DVec3, Vec2, Vec3};
use serde_json::Value;
use strata::accel::Backend;
use strata::geometry::TimeRange;
use strata::image_io::read_image;
use strata::render::RenderJob;
use strata::scene::gltf::{self, GltfLight, GltfMesh, GltfProjection};
use strata::scene::gltf_animation::Window;

use crate::util;

/// Blender's frames per second in the script (the exporter writes frame `f` at `f / fps` s).
const FPS: f64 = 24.0;

fn dir() -> PathBuf {
    util::root().join("tests/data/blender")
}

fn glb() -> PathBuf {
    dir().join("scene.glb")
}

fn truth() -> Value {
    let text = std::fs::read_to_string(dir().join("truth.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn v3(v: &Value) -> DVec3 {
    DVec3::new(f(&v[0]), f(&v[1]), f(&v[2]))
}

/// Blender's Z-up `(x, y, z)` as the exporter writes it, glTF's Y-up `(x, z, −y)`.
fn yup(b: DVec3) -> DVec3 {
    DVec3::new(b.x, b.z, -b.y)
}

/// The exporter's basis change as a matrix: `yup(b) = C · b`.
const C: DMat3 = DMat3::from_cols(DVec3::X, DVec3::NEG_Z, DVec3::Y);

/// The glTF file's material names, in order (the file's structure, to find each object's
/// triangles: every object of the scene has a material of its own).
fn material_names() -> Vec<String> {
    let bytes = std::fs::read(glb()).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    json["materials"].as_array().unwrap().iter().map(|m| m["name"].as_str().unwrap().to_string()).collect()
}

/// The file posed at `seconds` with the shutter closed (every node baked into the still mesh).
fn still_at(seconds: f64) -> GltfMesh {
    let window = Window { start: seconds, length: 0.0, animation: None };
    gltf::load_gltf_at(&glb(), true, &window, &TimeRange::FULL).unwrap()
}

/// Per material index: triangles, distinct vertices, world bounds (glTF's Y-up space).
fn per_material(m: &GltfMesh) -> BTreeMap<u32, (usize, usize, DVec3, DVec3)> {
    assert!(m.animated.is_empty(), "a closed shutter leaves no node animated");
    let pos = &m.mesh.positions[0];
    let mut out: BTreeMap<u32, (usize, std::collections::BTreeSet<u32>, DVec3, DVec3)> = BTreeMap::new();
    for (t, &mat) in m.mesh.indices.iter().zip(&m.triangle_materials) {
        let e =
            out.entry(mat).or_insert_with(|| (0, Default::default(), DVec3::INFINITY, DVec3::NEG_INFINITY));
        e.0 += 1;
        for &i in t {
            e.1.insert(i);
            let p = pos[i as usize].as_dvec3();
            e.2 = e.2.min(p);
            e.3 = e.3.max(p);
        }
    }
    out.into_iter().map(|(k, (t, v, lo, hi))| (k, (t, v.len(), lo, hi))).collect()
}

/// Blender's world bounds of `object` at `frame`, in glTF's space (the box of the converted
/// corners: the conversion only permutes and negates axes).
fn blender_bounds(truth: &Value, object: &str, frame: u32) -> (DVec3, DVec3) {
    let fr = &truth["objects"][object]["frames"][frame.to_string()];
    let (a, b) = (yup(v3(&fr["bounds_min"])), yup(v3(&fr["bounds_max"])));
    (a.min(b), a.max(b))
}

/// Every object: the triangles Blender's triangulation gives, the vertices the exporter
/// writes (one per distinct vertex, corner normal and uv), and Blender's world bounds at
/// frames 0, 6, 12 and 24 (10⁻⁵: f32 positions of size ~5 through one or two f32 transforms),
/// posed by Strata's curve evaluation: rigid motion, the morph target's weight, the skin's joints.
#[test]
fn blender_objects_import_with_blenders_counts_and_bounds() {
    let truth = truth();
    let names = material_names();
    let objects = truth["objects"].as_object().unwrap();
    assert_eq!(objects.len(), 8);
    for frame in [0u32, 6, 12, 24] {
        let m = still_at(frame as f64 / FPS);
        let got = per_material(&m);
        for (name, o) in objects {
            let mat = names.iter().position(|n| n == o["material"].as_str().unwrap()).unwrap() as u32;
            let (tris, verts, lo, hi) = got[&mat];
            if frame == 0 {
                assert_eq!(tris as u64, o["triangles"].as_u64().unwrap(), "{name}: triangles");
                assert_eq!(verts as u64, o["exported_vertices"].as_u64().unwrap(), "{name}: vertices");
            }
            let (blo, bhi) = blender_bounds(&truth, name, frame);
            let err = (lo - blo).abs().max_element().max((hi - bhi).abs().max_element());
            assert!(err < 1e-5, "{name} at frame {frame}: bounds {lo}..{hi}, Blender's {blo}..{bhi}");
        }
    }
}

/// The glTF file's node names, in order.
fn node_names() -> Vec<String> {
    let bytes = std::fs::read(glb()).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&bytes[20..20 + len]).unwrap();
    json["nodes"].as_array().unwrap().iter().map(|n| n["name"].as_str().unwrap().to_string()).collect()
}

/// The rigid animated objects' node-to-world transforms at the open and close of shutters
/// over frames 0–6, 6–12 and 12–24 (Strata's keys from its evaluation of the exporter's
/// sampled curves) against Blender's evaluated `matrix_world` at those frames, converted to
/// Y-up (`C · M · Cᵀ`): rotation entries and translation within 10⁻⁵ (f32); and inside one
/// window over frames 0–24, the interpolated keys against Blender's bounds at frames 6 and 12.
#[test]
fn blender_animated_objects_are_posed_as_blender_evaluates_them() {
    let truth = truth();
    let nodes = node_names();
    for (open, close) in [(0u32, 6u32), (6, 12), (12, 24)] {
        let window =
            Window { start: open as f64 / FPS, length: (close - open) as f64 / FPS, animation: None };
        let m = gltf::load_gltf_at(&glb(), true, &window, &TimeRange::FULL).unwrap();
        let mut seen: Vec<&str> = m.animated.iter().map(|a| nodes[a.node].as_str()).collect();
        seen.sort();
        assert_eq!(seen, ["Slider", "Spinner"], "frames {open}–{close}");
        for a in &m.animated {
            let name = &nodes[a.node];
            for (key, frame) in [(a.keys.first().unwrap(), open), (a.keys.last().unwrap(), close)] {
                let mw = &truth["objects"][name]["frames"][frame.to_string()]["matrix_world"];
                let b = |i: usize, j: usize| f(&mw[i][j]);
                let lin = DMat3::from_cols(
                    DVec3::new(b(0, 0), b(1, 0), b(2, 0)),
                    DVec3::new(b(0, 1), b(1, 1), b(2, 1)),
                    DVec3::new(b(0, 2), b(1, 2), b(2, 2)),
                );
                let want_lin = C * lin * C.transpose();
                let want_t = yup(DVec3::new(b(0, 3), b(1, 3), b(2, 3)));
                let got = key.to_affine();
                let got_lin = glam::Mat3::from(got.matrix3).as_dmat3();
                let got_t = Vec3::from(got.translation).as_dvec3();
                let err = (0..3)
                    .map(|c| (got_lin.col(c) - want_lin.col(c)).abs().max_element())
                    .fold(0.0, f64::max);
                assert!(err < 1e-5, "{name} at frame {frame}: linear part {got_lin} vs Blender's {want_lin}");
                assert!(
                    (got_t - want_t).abs().max_element() < 1e-5,
                    "{name} at frame {frame}: {got_t} vs {want_t}"
                );
            }
        }
    }
    // One window over frames 0–24: the keys the loader fits (docs/gltf.md, "Motion keys"),
    // interpolated as both backends do, put the objects' vertices where Blender puts them at
    // frames 6 and 12, inside the window: bounds within the loader's 10⁻³ of the box diagonal.
    let window = Window { start: 0.0, length: 24.0 / FPS, animation: None };
    let m = gltf::load_gltf_at(&glb(), true, &window, &TimeRange::FULL).unwrap();
    for a in &m.animated {
        let name = &nodes[a.node];
        for frame in [6u32, 12] {
            let (i, t) = TimeRange::FULL.segment(frame as f32 / 24.0, a.keys.len());
            let xf = a.keys[i].interpolate(&a.keys[i + 1], t).to_affine();
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            for p in &a.mesh.positions[0] {
                let q = xf.transform_point3(*p).as_dvec3();
                (lo, hi) = (lo.min(q), hi.max(q));
            }
            let (blo, bhi) = blender_bounds(&truth, name, frame);
            let err = (lo - blo).abs().max_element().max((hi - bhi).abs().max_element());
            let tol = 1e-3 * (bhi - blo).length();
            assert!(
                err < tol,
                "{name} at frame {frame} ({} keys): {lo}..{hi}, Blender's {blo}..{bhi}",
                a.keys.len()
            );
        }
    }
}

/// The scene of the Cycles comparison: the file's camera, no lights, Strata's one-pixel box
/// filter (Cycles' box of width 1), the shutter closed at frame 0.
fn albedo_scene(spp: u32) -> strata::scene::LoadedScene {
    let file = glb();
    let text = format!(
        r#"[film]
resolution = [128, 96]
spp = {spp}
seed = 1
filter = {{ type = "box" }}
[camera]
type = "gltf"
file = "{f}"
shutter_seconds = 0
[render]
max_depth = 1
[[shapes]]
type = "gltf"
file = "{f}"
shutter_seconds = 0
"#,
        f = file.display()
    );
    util::parse_named(&text, "blender.toml")
}

/// The camera: its eye and view direction are Blender's (converted), its vertical field of
/// view that of Blender's projection matrix for the 128 × 96 render (sensor fit AUTO: the 36 mm
/// sensor spans the width), and the ray through the pixel where Blender projects each object's
/// origin passes through that origin, within 10⁻³ pixel.
#[test]
fn blender_camera_frames_each_object_where_blender_projects_it() {
    let truth = truth();
    let cam = &truth["camera"];
    let c = gltf::load_gltf_camera(&glb(), None, None).unwrap();
    let GltfProjection::Perspective { yfov_degrees } = c.projection else { panic!("{:?}", c.projection) };
    let yfov = f(&cam["yfov"]);
    assert!(((yfov_degrees as f64).to_radians() - yfov).abs() < 1e-6, "yfov {yfov_degrees}° vs {yfov} rad");
    let scene = albedo_scene(1);
    let h = 96.0f64;
    let centre = scene.world.camera.generate_ray(Vec2::new(64.0, 48.0), Vec2::ZERO, 0.0);
    assert!((centre.o.as_dvec3() - yup(v3(&cam["location"]))).length() < 1e-5, "eye {}", centre.o);
    let fwd = yup(v3(&cam["forward"]));
    assert!(centre.d.as_dvec3().normalize().dot(fwd) > 1.0 - 1e-10, "forward {} vs {fwd}", centre.d);
    let pixel_angle = yfov / h;
    for (name, o) in truth["objects"].as_object().unwrap() {
        let px = &o["origin_pixel"];
        let ray =
            scene.world.camera.generate_ray(Vec2::new(f(&px[0]) as f32, f(&px[1]) as f32), Vec2::ZERO, 0.0);
        let to = yup(v3(&o["origin_world"])) - ray.o.as_dvec3();
        let angle = to.normalize().cross(ray.d.as_dvec3().normalize()).length().asin();
        assert!(
            angle / pixel_angle < 1e-3,
            "{name}: the ray through {px} misses the origin by {} px",
            angle / pixel_angle
        );
    }
}

/// The lights: Blender's point and spot of power `P` watts radiate `P / 4π` W/sr (Cycles'
/// convention; the exporter's "Standard" lighting mode writes `P / 4π · 683` cd, Strata reads
/// `cd / 683`): intensity `colour · P / 4π` within 10⁻⁶ relative; positions and the spot's
/// axis Blender's (converted); the spot's outer half-angle half Blender's `spot_size`, its
/// inner one the exporter's `outer · (1 − spot_blend)`.
#[test]
fn blender_lights_keep_their_power_and_cones() {
    use std::f64::consts::PI;
    let truth = truth();
    let lights = gltf::load_gltf_lights(&glb()).unwrap();
    assert_eq!(lights.len(), 2);
    let close = |a: Vec3, b: DVec3, tol: f64, what: &str| {
        assert!(
            (a.as_dvec3() - b).abs().max_element() <= tol * b.abs().max_element().max(1.0),
            "{what}: {a} vs {b}"
        );
    };
    let want_i = |l: &Value| v3(&l["color"]) * (f(&l["energy_w"]) / (4.0 * PI));
    for l in &lights {
        match *l {
            GltfLight::Point { position, intensity } => {
                let b = &truth["lights"]["Point"];
                close(position, yup(v3(&b["location"])), 1e-6, "point position");
                close(intensity, want_i(b), 1e-6, "point intensity");
            }
            GltfLight::Spot { position, axis, intensity, inner, outer } => {
                let b = &truth["lights"]["Spot"];
                close(position, yup(v3(&b["location"])), 1e-6, "spot position");
                close(axis.normalize(), yup(v3(&b["direction"])), 1e-6, "spot axis");
                close(intensity, want_i(b), 1e-6, "spot intensity");
                let want_outer = f(&b["spot_size"]) / 2.0;
                assert!((outer as f64 - want_outer).abs() < 1e-6, "outer {outer} vs {want_outer}");
                let want_inner = want_outer * (1.0 - f(&b["spot_blend"]));
                assert!((inner as f64 - want_inner).abs() < 1e-6, "inner {inner} vs {want_inner}");
            }
            GltfLight::Directional { .. } => panic!("the scene has no sun"),
        }
    }
}

/// Strata's albedo AOV of the file against Cycles' render of the same file with every
/// material's base colour as its emission (docs/gltf.md, "Blender fixtures").
#[test]
fn blender_file_renders_the_albedo_cycles_renders() {
    for backend in [Backend::Embree, Backend::Bvh] {
        albedo_against_cycles(backend);
    }
}

/// The R, G, B of pixel (x, y) of Cycles' render `file` (tests/data/blender), which must be
/// `w` × `h`.
fn cycles_rgb(file: &str, w: usize, h: usize) -> impl Fn(usize, usize) -> [f64; 3] {
    let cycles = read_image(&dir().join(file)).unwrap();
    assert_eq!((cycles.width as usize, cycles.height as usize), (w, h), "{file}");
    let ch: Vec<usize> =
        ["R", "G", "B"].iter().map(|c| cycles.channels.iter().position(|n| n == c).unwrap()).collect();
    let nc = cycles.channels.len();
    move |x, y| std::array::from_fn(|c| cycles.pixels[(y * w + x) * nc + ch[c]] as f64)
}

/// [`blender_file_renders_the_albedo_cycles_renders`] on `backend`.
fn albedo_against_cycles(backend: Backend) {
    let truth = truth();
    let scene = albedo_scene(64);
    let job = RenderJob { first_hit_aovs: true, ..RenderJob::default() };
    let stop = std::sync::atomic::AtomicBool::new(false);
    let (film, _) =
        util::renderer(&scene, backend).render_job(&job, &std::sync::atomic::AtomicU64::new(0), &stop);
    let (w, h) = (128usize, 96usize);
    let cyc = cycles_rgb("cycles-albedo.exr", w, h);
    let strata = |x: usize, y: usize| -> [f64; 3] { film.aovs[y * w + x].albedo };
    // A pixel is flat where Cycles' 3 × 3 neighbourhood is one colour (within 10⁻⁴): no edge
    // crosses it, so both estimators see one base colour.
    let flat = |x: usize, y: usize| {
        let c = cyc(x, y);
        (y.saturating_sub(1)..(y + 2).min(h)).all(|yy| {
            (x.saturating_sub(1)..(x + 2).min(w))
                .all(|xx| (0..3).all(|k| (cyc(xx, yy)[k] - c[k]).abs() < 1e-4))
        })
    };
    let (mut sum, mut n) = (0.0, 0usize);
    let (mut flat_worst, mut edge_worst, mut edges) = (0.0f64, 0.0f64, 0usize);
    let mut diffs = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (strata(x, y), cyc(x, y));
            let d = (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f64::max);
            sum += (0..3).map(|c| (a[c] - b[c]).abs()).sum::<f64>();
            n += 1;
            diffs.push(d);
            if flat(x, y) {
                flat_worst = flat_worst.max(d);
            } else {
                edges += 1;
                edge_worst = edge_worst.max(d);
            }
        }
    }
    let mean_abs = sum / (3 * n) as f64;
    let frac = |t: f64| diffs.iter().filter(|&&d| d > t).count() as f64 / diffs.len() as f64;
    eprintln!(
        "{backend:?}: albedo vs Cycles: {n} pixels, mean abs {mean_abs:.5}; flat {} worst {flat_worst:.2e}; \
         edges {edges} worst {edge_worst:.4}; > 0.01: {:.4}, > 0.05: {:.4}, > 0.1: {:.4}",
        n - edges,
        frac(0.01),
        frac(0.05),
        frac(0.1)
    );
    // Flat pixels see one base colour in both renderers: equal up to the f32 sums of the
    // films (1024 samples in Cycles'), 10⁻⁴. Edge pixels average coverage: a pixel mean of n
    // samples of a quantity within [0, Δ], Δ ≤ 1 per channel, has a standard error of at most
    // Δ / (2√n) with independent samples (stratified ones do better): 1/16 at Strata's 64,
    // 1/64 at Cycles' 1024, together σ ≤ 0.0644; a pixel off by more than 4σ = 0.26 is a
    // silhouette or texture in the wrong place. The mean over all pixels is then at most the
    // edge pixels' share of E|N(0, σ)| = 0.8σ.
    assert!(flat_worst < 1e-4, "{backend:?}: a flat pixel differs by {flat_worst}");
    assert!(edge_worst < 0.26, "{backend:?}: an edge pixel differs by {edge_worst}");
    let mean_bound = edges as f64 / n as f64 * 0.8 * 0.0644;
    assert!(mean_abs < mean_bound, "{backend:?}: mean abs difference {mean_abs} above {mean_bound}");
    // The textured quad's quadrants: the colour Blender shows there, in both images.
    for (key, q) in truth["textured_quadrants"].as_object().unwrap() {
        let (x, y) = (f(&q["pixel"][0]) as usize, f(&q["pixel"][1]) as usize);
        let want = v3(&q["srgb"]);
        for (who, got) in [("Strata", strata(x, y)), ("Cycles", cyc(x, y))] {
            let err = (DVec3::from_array(got) - want).abs().max_element();
            assert!(
                err < 0.02,
                "{backend:?}: {key} quadrant at ({x}, {y}): {who} {got:?}, Blender shows {want}"
            );
        }
    }
}

/// Strata's `direct` integrator on `point-only.glb` (the scene without its spot) with a white
/// `diffuse` material for every mesh and the file's point light, against Cycles' render of the
/// same file with white Lambertian materials and direct light only (`cycles-direct.exr`): each
/// pixel within 5 standard errors of the difference of the two pixel means (the per-sample
/// variance Strata measures, over Strata's 128 and Cycles' 1024 samples: the same integrand,
/// the point light being deterministic; for a pixel whose samples all missed a sliver of lit
/// surface, the largest of its 3 × 3 neighbourhood), plus 10⁻⁴ relative for the films' f32
/// sums. This is
/// the light's unit end to end: Blender's 500 W point light is `P / 4π` W/sr in both.
#[test]
fn blender_point_light_lights_the_file_as_cycles_does() {
    let file = dir().join("point-only.glb");
    let text = format!(
        r#"[film]
resolution = [128, 96]
spp = 128
seed = 1
filter = {{ type = "box" }}
[camera]
type = "gltf"
file = "{f}"
shutter_seconds = 0
[render]
integrator = "direct"
[materials.white]
albedo = [1, 1, 1]
[[shapes]]
type = "gltf"
file = "{f}"
material = "white"
shutter_seconds = 0
[[lights]]
type = "gltf"
file = "{f}"
"#,
        f = file.display()
    );
    let scene = util::parse_named(&text, "direct.toml");
    let film = util::render(&scene, Backend::Embree);
    let (w, h) = (128usize, 96usize);
    let cyc = cycles_rgb("cycles-direct.exr", w, h);
    let (mut worst, mut worst_at, mut n, mut sum_abs, mut sum_c) = (0.0f64, (0, 0), 0usize, 0.0, 0.0);
    let (mut lit, mut lit_rel, mut lit_se) = (0usize, 0.0f64, 0.0f64);
    // The whole image's signed difference and its variance (pixels are independent).
    let (mut total, mut total_var) = (0.0f64, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            n += 1;
            let p = film.pixel(x as u32, y as u32);
            let (m, k) = (p.estimate(), p.count() as f64);
            // A pixel's own samples can miss (or rarely hit) a sliver of lit surface that
            // Cycles' 1024 samples see: its per-sample variance is then too small or zero (at
            // the skinned column's edge, one pixel measured 7 of its own standard errors off for
            // a coverage difference of 0.2 % of a pixel, smaller than Cycles' own noise there).
            // The largest per-sample variance of its 3 × 3 neighbourhood stands for it (the
            // sliver's edge runs on through a neighbour).
            let own = p.variance();
            let mut var = own;
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    let v = film.pixel(xx as u32, yy as u32).variance();
                    var = std::array::from_fn(|c| var[c].max(v[c]));
                }
            }
            for c in 0..3 {
                let cy = cyc(x, y)[c];
                let se = (var[c] / k + var[c] / 1024.0).sqrt();
                let d = (m[c] - cy).abs();
                // The sum's variance from each pixel's own variance: the few edge pixels whose
                // own is too small change it little, and the neighbourhood's would inflate it
                // (measured: nearly twice the standard error, enough to hide a 0.3 % scale).
                (total, total_var) = (total + (m[c] - cy), total_var + own[c] / k + own[c] / 1024.0);
                sum_abs += d;
                sum_c += cy;
                let z = (d - 1e-4 * cy.abs()).max(0.0) / se.max(1e-12);
                if cy > 0.05 {
                    (lit, lit_rel, lit_se) = (lit + 1, lit_rel + d / cy, lit_se + se / cy);
                }
                if z > worst {
                    (worst, worst_at) = (z, (x, y));
                }
            }
        }
    }
    eprintln!(
        "direct vs Cycles: {n} pixels, mean abs {:.2e} (mean Cycles {:.4}), worst {worst:.2} standard errors at {worst_at:?}; over the {lit} channels above 0.05 the mean relative difference {:.2e}, the mean relative standard error {:.2e}",
        sum_abs / (3 * n) as f64,
        sum_c / (3 * n) as f64,
        lit_rel / lit as f64,
        lit_se / lit as f64
    );
    assert!(worst <= 5.0, "pixel {worst_at:?} is {worst} standard errors from Cycles'");
    // Summed over the image, a difference in the light's units (or any overall scale) stands
    // out: the sum within 5 of its standard errors.
    let z = total / total_var.sqrt();
    eprintln!("direct vs Cycles: summed difference {total:.4e}, {z:.2} standard errors");
    assert!(z.abs() <= 5.0, "the image differs from Cycles' by {z} standard errors in sum");
}
