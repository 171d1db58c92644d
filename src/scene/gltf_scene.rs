//! A glTF file as a whole scene: `strata render model.glb`.
//!
//! The file is read as the scene description a TOML scene would give for it
//! (docs/gltf.md, "Rendering a glTF file directly"): its meshes as one `[[shapes]] type =
//! "gltf"` with the file's own materials, its camera (`[camera] type = "gltf"`) if a node of its scene places one, else a
//! pinhole that frames the meshes' bounding box from +z (glTF's front) and a little above; its
//! `KHR_lights_punctual` lights (`[[lights]] type = "gltf"`) if it has any, else a grey sky
//! and a sun (a key light over the camera's shoulder and a fill), so that an unlit asset shows
//! its shape. The film
//! has the camera's `aspectRatio` where the file gives one (long side 640 pixels); it, the
//! sampler and the integrator are otherwise the scene format's defaults, and every command-line override
//! applies as for a TOML scene. The frame window (`--time`, ...) goes into the shape and the
//! file's own camera alike, so an animated camera moves on the meshes' clock. That scene is written as TOML text and built by the one scene
//! loader, so a glTF file gets exactly the checks and messages of `type = "gltf"` in a scene.

use std::fmt::Write as _;
use std::path::Path;

use glam::Vec3;

use super::gltf::{self, GltfError};
use super::{LoadedScene, SceneError};

/// The vertical field of view of the framing camera, degrees.
const FRAMING_FOV_DEGREES: f32 = 40.0;

/// The light of a file without lights: a grey sky (radiance per channel) ...
const SKY_RADIANCE: [f32; 3] = [0.25, 0.25, 0.25];
/// ... and a sun from above, behind the camera's right shoulder (the direction its light
/// travels in, glTF's +y up and +z front), irradiance at normal incidence per channel: a face
/// turned to it shows `0.8 / π · 2.5 ≈ 0.64` above the sky's share.
const SUN_TRAVEL: [f32; 3] = [-0.4, -1.0, -0.5];
const SUN_IRRADIANCE: [f32; 3] = [2.5, 2.5, 2.5];

/// The film's long side, pixels, when the file's camera gives an aspect ratio.
const LONG_SIDE: u32 = 640;

/// Whether `path` names a glTF file (`.gltf` / `.glb`, any case).
pub fn is_gltf(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
}

/// The frame window of a glTF file rendered as a whole scene: the `gltf` shape's keys of the
/// same names (docs/gltf.md, "Animation → motion blur"), given to the file's own camera too;
/// `None` takes the key's default.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameWindow {
    /// The one animation to play (`animation` key; `None`: all).
    pub animation: Option<String>,
    pub time: Option<f64>,
    pub frame: Option<f64>,
    pub fps: Option<f64>,
    pub shutter_frames: Option<f64>,
    pub shutter_seconds: Option<f64>,
}

/// Loads the glTF file at `path` as a scene (see the module documentation).
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    load_at(path, &FrameWindow::default())
}

/// [`load`] over the frame window `window` (the command line's `--time`, `--frame`, `--fps`,
/// `--shutter-frames`, `--shutter-seconds`).
pub fn load_at(path: &Path, window: &FrameWindow) -> Result<LoadedScene, SceneError> {
    // The framing camera frames the pose at the window's start; a bad window frames the
    // default's and is then reported by the loader, naming its key.
    let w = super::gltf_animation::Window::from_keys(
        window.time,
        window.frame,
        window.fps,
        window.shutter_frames,
        window.shutter_seconds,
    )
    .unwrap_or(super::gltf_animation::Window::DEFAULT)
    .with_animation(window.animation.as_deref());
    let mut text =
        scene_text_at(path, &w).map_err(|source| SceneError::Gltf { path: path.into(), source })?;
    let keys = [
        ("time", window.time),
        ("frame", window.frame),
        ("fps", window.fps),
        ("shutter_frames", window.shutter_frames),
        ("shutter_seconds", window.shutter_seconds),
    ];
    let mut shape = String::new();
    for (k, v) in keys {
        if let Some(v) = v {
            // Writing to a String cannot fail.
            let _ = writeln!(shape, "{k} = {}", toml::Value::Float(v));
        }
    }
    if let Some(a) = &window.animation {
        let _ = writeln!(shape, "animation = {}", toml::Value::String(a.clone()));
    }
    // The shape's table is the one `scene_text` opens with `[[shapes]]`; the file's own camera
    // (if it has one) and lights take the same window, so animated camera and light nodes move
    // with it.
    for table in ["[[shapes]]", "[camera]", "[[lights]]"] {
        let head = format!("{table}\ntype = \"gltf\"\n");
        text = text.replacen(&head, &format!("{head}{shape}"), 1);
    }
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    super::parse(&text, path, &base)
}

/// The TOML scene that stands for the glTF file at `path`.
pub fn scene_text(path: &Path) -> Result<String, GltfError> {
    scene_text_at(path, &super::gltf_animation::Window::DEFAULT)
}

/// [`scene_text`], a framing camera framing the pose at the start of `window`.
fn scene_text_at(path: &Path, window: &super::gltf_animation::Window) -> Result<String, GltfError> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let file = toml::Value::String(name).to_string();
    let contents = gltf::load_gltf_contents(path)?;
    let mut t = String::new();
    // Writing to a String cannot fail.
    if contents.has_camera {
        let _ = writeln!(t, "[camera]\ntype = \"gltf\"\nfile = {file}\n");
        if let Some(a) = contents.aspect_ratio {
            let [w, h] = film_size(a);
            let _ = writeln!(t, "[film]\nresolution = [{w}, {h}]\n");
        }
    } else {
        let still = super::gltf_animation::Window { length: 0.0, ..window.clone() };
        let (from, to) =
            framing(bounds(&gltf::load_gltf_at(path, false, &still, &crate::geometry::TimeRange::FULL)?));
        let _ = writeln!(
            t,
            "[camera]\nfrom = {}\nto = {}\nfov = {FRAMING_FOV_DEGREES}\n",
            toml_vec(from),
            toml_vec(to)
        );
    }
    // No `material`: the shape takes the file's own materials.
    let _ = writeln!(t, "[[shapes]]\ntype = \"gltf\"\nfile = {file}\n");
    if contents.lights > 0 {
        let _ = writeln!(t, "[[lights]]\ntype = \"gltf\"\nfile = {file}");
    } else {
        let _ = writeln!(t, "[[lights]]\ntype = \"environment\"\nradiance = {SKY_RADIANCE:?}\n");
        let _ = writeln!(
            t,
            "[[lights]]\ntype = \"directional\"\ndirection = {:?}\nirradiance = {SUN_IRRADIANCE:?}",
            SUN_TRAVEL
        );
    }
    Ok(t)
}

/// The world box of a loaded file's meshes: its still mesh, each animated node at its first
/// key and each deforming node over its steps.
fn bounds(g: &gltf::GltfMesh) -> (Vec3, Vec3) {
    let mut b = if g.mesh.indices.is_empty() {
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY))
    } else {
        g.mesh.bounds()
    };
    for node in &g.animated {
        let (lo, hi) = node.mesh.bounds();
        let x = node.keys[0].to_affine();
        for p in crate::geometry::motion::box_corners(lo, hi) {
            let q = x.transform_point3(p);
            b = (b.0.min(q), b.1.max(q));
        }
    }
    // Deforming nodes are in world space (over a still window they are merged into the
    // still mesh, so this is for completeness).
    for node in &g.deformed {
        let (lo, hi) = node.mesh.bounds();
        b = (b.0.min(lo), b.1.max(hi));
    }
    b
}

/// A camera position and target that show the box `(lo, hi)` whole: looking at its centre
/// from +z and 15° above, at the distance where its bounding sphere fills the vertical field
/// of view with a 10% margin.
fn framing((lo, hi): (Vec3, Vec3)) -> (Vec3, Vec3) {
    let centre = (lo + hi) / 2.0;
    let radius = ((hi - lo).length() / 2.0).max(1e-3);
    let half_fov = (FRAMING_FOV_DEGREES / 2.0).to_radians();
    let distance = 1.1 * radius / half_fov.sin();
    let elevation = 15f32.to_radians();
    let dir = Vec3::new(0.0, elevation.sin(), elevation.cos());
    (centre + distance * dir, centre)
}

/// A film of the camera's aspect ratio whose long side is [`LONG_SIDE`] pixels.
fn film_size(aspect: f32) -> [u32; 2] {
    let short = |r: f32| ((LONG_SIDE as f32 * r).round() as u32).clamp(1, LONG_SIDE);
    if aspect >= 1.0 {
        [LONG_SIDE, short(1.0 / aspect)]
    } else {
        [short(aspect), LONG_SIDE]
    }
}

fn toml_vec(v: Vec3) -> String {
    format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn framing_keeps_the_bounding_sphere_inside_the_field_of_view() {
        let (lo, hi) = (Vec3::new(-1.0, 0.0, -2.0), Vec3::new(3.0, 2.0, 0.0));
        let (from, to) = framing((lo, hi));
        let radius = (hi - lo).length() / 2.0;
        assert_eq!(to, (lo + hi) / 2.0);
        // The sphere's angular radius seen from `from` is under half the field of view.
        let angular = (radius / (from - to).length()).asin().to_degrees();
        assert!(
            angular < FRAMING_FOV_DEGREES / 2.0 && angular > 0.8 * FRAMING_FOV_DEGREES / 2.0,
            "{angular}"
        );
        assert!(from.y > to.y && from.z > to.z);
    }

    #[test]
    fn the_film_follows_the_camera_aspect_ratio() {
        assert_eq!(film_size(16.0 / 9.0), [640, 360]);
        assert_eq!(film_size(0.5), [320, 640]);
        assert_eq!(film_size(1.0), [640, 640]);
        assert_eq!(film_size(1e9), [640, 1]);
    }

    #[test]
    fn only_gltf_extensions_are_gltf() {
        for (p, want) in [("a.glb", true), ("b/A.GLTF", true), ("scene.toml", false), ("glb", false)] {
            assert_eq!(is_gltf(Path::new(p)), want, "{p}");
        }
    }
}
