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
    /// Lights that are not shapes: point, spot, directional, sun, environment.
    #[serde(default)]
    pub lights: Vec<LightSpec>,
}

/// One non-shape light; `type` selects the kind and its keys.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSpec {
    #[serde(rename = "type")]
    pub kind: LightKind,
    /// point, spot: where the light is.
    pub position: Option<V3>,
    /// point, spot: radiant intensity (W/sr per channel).
    pub intensity: Option<V3>,
    /// spot: the point it aims at.
    pub to: Option<V3>,
    /// spot: the full-intensity half-angle and the half-angle where it reaches zero, degrees.
    pub inner_angle: Option<Finite>,
    pub outer_angle: Option<Finite>,
    /// directional, sun: the direction the light travels in.
    pub direction: Option<V3>,
    /// directional, sun: irradiance at normal incidence.
    pub irradiance: Option<V3>,
    /// sun: apparent diameter, degrees (the Sun's is about 0.53).
    pub angle: Option<Finite>,
    /// environment: constant radiance, or the scale of `file`'s radiance.
    pub radiance: Option<V3>,
    /// environment: a lat-long HDR image (EXR, HDR, ...), relative to the scene file.
    pub file: Option<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    Point,
    Spot,
    Directional,
    Sun,
    Environment,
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
    /// "path" (default), "direct" or "ao".
    #[serde(default = "default_integrator")]
    pub integrator: String,
    /// "area", "solid-angle", "bsdf" or "mis" (default).
    #[serde(default = "default_light_sampling")]
    pub light_sampling: String,
    /// Ambient occlusion's reach (default: unlimited).
    pub ao_distance: Option<Finite>,
    /// Largest radiance a sample may carry (per channel); off by default (unbiased).
    pub clamp: Option<Finite>,
    /// How a light is chosen per shading point: "power" (default) or "uniform".
    #[serde(default = "default_light_selection")]
    pub light_selection: String,
}

fn default_light_selection() -> String {
    "power".into()
}

impl Default for RenderSpec {
    fn default() -> Self {
        RenderSpec {
            max_depth: default_depth(),
            shutter: default_shutter(),
            integrator: default_integrator(),
            light_sampling: default_light_sampling(),
            ao_distance: None,
            clamp: None,
            light_selection: default_light_selection(),
        }
    }
}

fn default_integrator() -> String {
    "path".into()
}

fn default_light_sampling() -> String {
    "mis".into()
}

fn default_depth() -> u32 {
    8
}

fn default_shutter() -> [Finite; 2] {
    [Finite(0.0), Finite(1.0)]
}

/// One material. Which keys apply depends on `type` (checked when the scene is built, so the
/// message can name the key and the type); every key is optional here.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// "diffuse" (default), "conductor", "dielectric" or "plastic".
    #[serde(rename = "type", default = "diffuse")]
    pub kind: String,
    /// diffuse, plastic: the (base) albedo.
    pub albedo: Option<ColourSpec>,
    /// conductor: an artist's normal-incidence colour (Schlick's Fresnel).
    pub reflectance: Option<ColourSpec>,
    /// conductor: a named metal preset.
    pub metal: Option<String>,
    /// conductor: the complex index of refraction `eta + i k` per RGB channel.
    pub eta: Option<ScalarOrV3>,
    pub k: Option<ScalarOrV3>,
    /// dielectric, plastic: index of refraction (inside / outside).
    pub ior: Option<Finite>,
    /// conductor, dielectric: perceptual roughness in [0, 1] (alpha = roughness²).
    pub roughness: Option<Finite>,
    /// Emitted radiance; absent or zero for non-emitters.
    pub emission: Option<V3>,
    #[serde(default)]
    pub two_sided: bool,
}

fn diffuse() -> String {
    "diffuse".into()
}

/// A number (all channels) or an RGB triple.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(untagged, expecting = "a number or an [r, g, b] array")]
pub enum ScalarOrV3 {
    Scalar(Finite),
    Rgb(V3),
}

impl ScalarOrV3 {
    pub fn rgb(self) -> glam::Vec3 {
        match self {
            ScalarOrV3::Scalar(x) => glam::Vec3::splat(x.0),
            ScalarOrV3::Rgb(v) => v.0,
        }
    }
}

/// A colour: `[r, g, b]`, a grey number, `{ checker = { a, b, scale } }` or
/// `{ texture = "file.png" }`.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(
    untagged,
    expecting = "a colour: [r, g, b], a number, { checker = { a = .., b = .., scale = .. } } or { texture = \"file\" }",
    deny_unknown_fields
)]
pub enum ColourSpec {
    Rgb(V3),
    Grey(Finite),
    Checker { checker: CheckerSpec },
    Texture { texture: String },
}

/// A checkerboard of colours `a` and `b`, `scale` squares per unit of `u` and `v`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerSpec {
    pub a: ScalarOrV3,
    pub b: ScalarOrV3,
    #[serde(default = "default_checks")]
    pub scale: Finite,
}

fn default_checks() -> Finite {
    Finite(8.0)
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
    /// sphere: tessellation level (icosphere subdivisions; 5 by default); disk: fan
    /// segments (256 by default).
    pub subdivisions: Option<u32>,
    /// disk: the side it faces (its front).
    pub normal: Option<V3>,
    /// tube: the segment's ends.
    pub from: Option<V3>,
    pub to: Option<V3>,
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
    Disk,
    Tube,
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
