//! The TOML scene file as serde types (documented in `docs/scene-format.md`). Unknown keys
//! are rejected, and non-finite numbers are rejected where they are read, so every error
//! carries the file's line and column.

use std::collections::BTreeMap;

use serde::{Deserialize, Deserializer};

/// A finite float.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Finite(pub f32);

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = f64::deserialize(d)?;
        if !v.is_finite() || v.abs() > f32::MAX as f64 {
            return Err(serde::de::Error::custom(format!("{v} is not a finite number")));
        }
        Ok(Finite(v as f32))
    }
}

/// A vector of three finite floats, written `[x, y, z]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3(pub glam::Vec3);

impl<'de> Deserialize<'de> for V3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let [x, y, z] = <[Finite; 3]>::deserialize(d)?;
        Ok(V3(glam::Vec3::new(x.0, y.0, z.0)))
    }
}

/// A scale: one number (uniform) or three.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum ScaleSpec {
    Uniform(Finite),
    Axes(V3),
}

/// A rotation: `{ axis = [x, y, z], degrees = a }`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotateSpec {
    pub axis: V3,
    pub degrees: Finite,
}

/// `translate · rotate · scale`, each optional.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformSpec {
    /// Motion keys only: the key's time (all keys or none; without, keys spread uniformly).
    pub time: Option<Finite>,
    pub translate: Option<V3>,
    pub rotate: Option<RotateSpec>,
    pub scale: Option<ScaleSpec>,
}

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub camera: CameraSpec,
    #[serde(default)]
    pub film: FilmSpec,
    #[serde(default)]
    pub render: RenderSpec,
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialSpec>,
    #[serde(default)]
    pub shapes: Vec<ShapeSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// "pinhole" (default), "thin_lens" or "orthographic".
    #[serde(rename = "type", default = "pinhole")]
    pub kind: String,
    /// The eye and the point looked at (required unless `keys` is given).
    pub from: Option<V3>,
    pub to: Option<V3>,
    #[serde(default = "y_up")]
    pub up: V3,
    /// Vertical field of view, degrees (pinhole and thin lens).
    pub fov: Option<Finite>,
    /// orthographic: the view height in scene units.
    pub height: Option<Finite>,
    /// thin lens: the aperture radius (scene units), or `f_number` with `focal_length`.
    pub aperture_radius: Option<Finite>,
    pub f_number: Option<Finite>,
    pub focal_length: Option<Finite>,
    /// thin lens: the distance in focus along the view direction, or a point in focus;
    /// default `|to − from|`.
    pub focus_distance: Option<Finite>,
    pub focus_point: Option<V3>,
    /// thin lens: aperture blades (0 = a circle, else ≥ 3) and their rotation in degrees.
    pub blades: Option<u32>,
    pub blade_rotation: Option<Finite>,
    /// Camera motion: keys `{ time, from, to, up }` at increasing times (instead of from/to).
    pub keys: Option<Vec<CameraKeySpec>>,
}

/// One camera keyframe.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraKeySpec {
    pub time: Finite,
    pub from: V3,
    pub to: V3,
    #[serde(default = "y_up")]
    pub up: V3,
}

/// The pixel filter: `{ type = "gaussian", radius = 1.5, sigma = 0.5 }` and the like.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterSpec {
    /// box, tent, gaussian, mitchell, blackman-harris.
    #[serde(rename = "type")]
    pub kind: String,
    /// Radius in pixels (default: box 0.5, tent 1, gaussian 1.5, mitchell 2, blackman-harris 2).
    pub radius: Option<Finite>,
    /// gaussian: standard deviation in pixels (default 0.5).
    pub sigma: Option<Finite>,
    /// mitchell: B and C (default 1/3 each).
    pub b: Option<Finite>,
    pub c: Option<Finite>,
}

/// Vertex velocities: one vector for every vertex, or one per vertex.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum VelocitySpec {
    One(V3),
    PerVertex(Vec<V3>),
}

fn pinhole() -> String {
    "pinhole".into()
}

fn y_up() -> V3 {
    V3(glam::Vec3::Y)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmSpec {
    #[serde(default = "default_resolution")]
    pub resolution: [u32; 2],
    #[serde(default = "default_spp")]
    pub spp: u32,
    #[serde(default)]
    pub seed: u64,
    /// The sample generator: independent, stratified, lhs, sobol (default), sobol-global, halton.
    #[serde(default = "default_sampler")]
    pub sampler: String,
    /// The pixel filter (default: Gaussian, radius 1.5, σ 0.5).
    pub filter: Option<FilterSpec>,
}

impl Default for FilmSpec {
    fn default() -> Self {
        FilmSpec {
            resolution: default_resolution(),
            spp: default_spp(),
            seed: 0,
            sampler: default_sampler(),
            filter: None,
        }
    }
}

fn default_sampler() -> String {
    "sobol".into()
}

fn default_resolution() -> [u32; 2] {
    [512, 512]
}

fn default_spp() -> u32 {
    64
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSpec {
    /// Path segments, the camera ray being the first (2 = direct light only).
    #[serde(default = "default_depth")]
    pub max_depth: u32,
    /// Shutter open and close times.
    #[serde(default = "default_shutter")]
    pub shutter: [Finite; 2],
}

impl Default for RenderSpec {
    fn default() -> Self {
        RenderSpec { max_depth: default_depth(), shutter: default_shutter() }
    }
}

fn default_depth() -> u32 {
    8
}

fn default_shutter() -> [Finite; 2] {
    [Finite(0.0), Finite(1.0)]
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Only "diffuse" so far.
    #[serde(rename = "type", default = "diffuse")]
    pub kind: String,
    #[serde(default = "grey")]
    pub albedo: V3,
    /// Emitted radiance; absent or zero for non-emitters.
    pub emission: Option<V3>,
    #[serde(default)]
    pub two_sided: bool,
}

fn diffuse() -> String {
    "diffuse".into()
}

fn grey() -> V3 {
    V3(glam::Vec3::splat(0.5))
}

/// One shape; `type` selects the kind and the kind-specific keys.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    #[serde(rename = "type")]
    pub kind: ShapeKind,
    pub name: Option<String>,
    pub material: String,
    /// quad: the four corners `v0 v1 v2 v3` (triangles (v0,v1,v2), (v0,v2,v3)).
    pub vertices: Option<Vec<V3>>,
    /// quad: corners per time step (deformation), instead of `vertices`.
    pub vertex_steps: Option<Vec<Vec<V3>>>,
    /// sphere: centre and radius (before `transform`).
    pub center: Option<V3>,
    pub radius: Option<Finite>,
    /// sphere: tessellation level (icosphere subdivisions; 5 by default).
    pub subdivisions: Option<u32>,
    /// obj: the mesh file (relative to the scene file).
    pub file: Option<String>,
    /// obj: one file per time step (deformation), instead of `file`.
    pub files: Option<Vec<String>>,
    /// Static placement, baked into the vertices.
    pub transform: Option<TransformSpec>,
    /// Rigid motion: keys spread uniformly over `time_range`.
    pub motion: Option<MotionSpec>,
    /// Deformation by constant vertex velocities (instead of steps): vertices `p + v·t`.
    pub velocity: Option<VelocitySpec>,
    /// When the shape exists, within the shutter; `[0, 1]` by default.
    pub time_range: Option<[Finite; 2]>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeKind {
    Quad,
    Box,
    Sphere,
    Obj,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// "quaternion" (rotations interpolate as rotations, the default) or "matrix".
    #[serde(default = "quaternion")]
    pub interpolation: Interpolation,
    pub keys: Vec<TransformSpec>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    Quaternion,
    Matrix,
}

fn quaternion() -> Interpolation {
    Interpolation::Quaternion
}
