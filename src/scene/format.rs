//! The TOML scene file as serde types (documented in `docs/scene-format.md`).
//!
//! Every table that has a `type` (camera, filter, material, shape, light) is an internally
//! tagged enum in the file: the table's own keys are the struct's fields, and the keys of its
//! `type` are the fields of one variant's struct. serde's `#[serde(tag = "type")]` would buffer
//! such a table and lose every error's position (toml-rs/toml#535, serde-rs/serde#1183), so
//! `tagged` moves the variant's keys under `type = { variant = { ... } }` in toml's spanned
//! document tree first, and these types read that externally tagged form without buffering.
//! Unknown keys are rejected, fixed-length arrays must have their length, and non-finite
//! numbers are rejected where they are read, so every error carries the file's line and column.

use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;

use serde::de::{self, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;

/// A finite float that fits an `f32`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Finite(pub f32);

impl Finite {
    fn new<E: de::Error>(v: f64) -> Result<Self, E> {
        if v.is_nan() {
            return Err(E::custom("NaN is not a finite number"));
        }
        if v.is_infinite() {
            return Err(E::custom(format!("{v} is not a finite number")));
        }
        if v.abs() > f32::MAX as f64 {
            return Err(E::custom(format!(
                "{v:e} is out of range for a 32-bit float (|x| ≤ {:e})",
                f32::MAX
            )));
        }
        Ok(Finite(v as f32))
    }
}

impl<'de> Deserialize<'de> for Finite {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Checked inside the visitor, so that the error gets the number's own position.
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Finite;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Finite, E> {
                Finite::new(v)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Finite, E> {
                Finite::new(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Finite, E> {
                Finite::new(v as f64)
            }
        }
        d.deserialize_f64(V)
    }
}

/// An array of exactly `N` elements (serde's `[T; N]` ignores extra elements).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Array<T, const N: usize>(pub [T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Array<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Exact<T, const N: usize>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for Exact<T, N> {
            type Value = [T; N];
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of exactly {N} elements")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
                let mut items = Vec::with_capacity(N);
                while items.len() < N {
                    match seq.next_element()? {
                        Some(x) => items.push(x),
                        None => return Err(de::Error::invalid_length(items.len(), &self)),
                    }
                }
                let mut len = N;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    len += 1;
                }
                if len != N {
                    return Err(de::Error::invalid_length(len, &self));
                }
                Ok(items.try_into().unwrap_or_else(|_| unreachable!("exactly N items")))
            }
        }
        d.deserialize_seq(Exact::<T, N>(PhantomData)).map(Array)
    }
}

/// A vector of three finite floats, written `[x, y, z]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3(pub glam::Vec3);

impl<'de> Deserialize<'de> for V3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let Array([x, y, z]) = Array::<Finite, 3>::deserialize(d)?;
        Ok(V3(glam::Vec3::new(x.0, y.0, z.0)))
    }
}

/// A number (all three components) or an `[x, y, z]` triple: an RGB value, or a scale.
#[derive(Clone, Copy, Debug, PartialEq)]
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

impl<'de> Deserialize<'de> for ScalarOrV3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ScalarOrV3;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an [x, y, z] array")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ScalarOrV3, E> {
                Finite::new(v).map(ScalarOrV3::Scalar)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ScalarOrV3, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ScalarOrV3, E> {
                self.visit_f64(v as f64)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<ScalarOrV3, A::Error> {
                V3::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(ScalarOrV3::Rgb)
            }
        }
        d.deserialize_any(V)
    }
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
    /// One number (uniform) or three.
    pub scale: Option<ScalarOrV3>,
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

/// One non-shape light (a tagged table: every key belongs to its `type`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSpec {
    #[serde(rename = "type")]
    pub kind: LightKind,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    Point(PointSpec),
    Spot(SpotSpec),
    Directional(DistantSpec),
    Sun(SunSpec),
    Environment(EnvironmentSpec),
    Gltf(GltfLightSpec),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GltfLightSpec {
    /// Every `KHR_lights_punctual` light of this `.gltf` / `.glb` file's scene.
    pub file: String,
    /// The frame window of the file's animations that places the lights' nodes (each at its
    /// pose at the window's mid-time), as a `gltf` shape's keys of the same names
    /// ([`GltfSpec`]).
    pub time: Option<Finite>,
    pub frame: Option<Finite>,
    pub fps: Option<Finite>,
    pub shutter_frames: Option<Finite>,
    pub shutter_seconds: Option<Finite>,
    pub animation: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointSpec {
    pub position: V3,
    /// Radiant intensity (W/sr per channel).
    pub intensity: V3,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotSpec {
    pub position: V3,
    pub intensity: V3,
    /// The point it aims at.
    pub to: V3,
    /// The full-intensity half-angle and the half-angle where it reaches zero, degrees.
    pub inner_angle: Option<Finite>,
    pub outer_angle: Option<Finite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DistantSpec {
    /// The direction the light travels in.
    pub direction: V3,
    /// Irradiance at normal incidence.
    pub irradiance: V3,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunSpec {
    pub direction: V3,
    pub irradiance: V3,
    /// Apparent diameter, degrees (the Sun's is about 0.53).
    pub angle: Option<Finite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentSpec {
    /// Constant radiance, or the scale of `file`'s radiance.
    pub radiance: Option<V3>,
    /// A lat-long HDR image (EXR, HDR, ...), relative to the scene file.
    pub file: Option<String>,
}

/// The `[camera]` table: the frame here, the projection's keys under its `type`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSpec {
    /// pinhole (the default when `type` is absent), thin_lens, orthographic, or gltf (a glTF file's camera).
    #[serde(rename = "type")]
    pub projection: Projection,
    /// The eye and the point looked at (required unless `keys` is given).
    pub from: Option<V3>,
    pub to: Option<V3>,
    #[serde(default = "y_up")]
    pub up: V3,
    /// Camera motion: keys `{ time, from, to, up }` at increasing times (instead of from/to).
    pub keys: Option<Vec<CameraKeySpec>>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Projection {
    Pinhole(PinholeSpec),
    ThinLens(ThinLensSpec),
    Orthographic(OrthographicSpec),
    Gltf(GltfCameraSpec),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GltfCameraSpec {
    /// The `.gltf` / `.glb` file (relative to the scene file) ...
    pub file: String,
    /// ... and its camera: by `cameras[i].name`, or by index into `cameras`; default the first
    /// camera a node of the scene places.
    pub name: Option<String>,
    pub index: Option<u32>,
    /// The frame window of the file's animations that moves the camera's node, as a `gltf`
    /// shape's keys of the same names ([`GltfSpec`]).
    pub time: Option<Finite>,
    pub frame: Option<Finite>,
    pub fps: Option<Finite>,
    pub shutter_frames: Option<Finite>,
    pub shutter_seconds: Option<Finite>,
    pub animation: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PinholeSpec {
    /// Vertical field of view, degrees.
    pub fov: Finite,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThinLensSpec {
    pub fov: Finite,
    /// The aperture radius (scene units), or `f_number` with `focal_length`.
    pub aperture_radius: Option<Finite>,
    pub f_number: Option<Finite>,
    pub focal_length: Option<Finite>,
    /// The distance in focus along the view direction, or a point in focus; default
    /// `|to − from|`.
    pub focus_distance: Option<Finite>,
    pub focus_point: Option<V3>,
    /// Aperture blades (0 = a circle, else ≥ 3) and their rotation in degrees.
    pub blades: Option<u32>,
    pub blade_rotation: Option<Finite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrthographicSpec {
    /// The view height in scene units.
    pub height: Finite,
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
    #[serde(rename = "type")]
    pub kind: FilterType,
    /// Radius in pixels (default: box 0.5, tent 1, gaussian 1.5, mitchell 2, blackman-harris 2).
    pub radius: Option<Finite>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterType {
    Box(NoKeys),
    Tent(NoKeys),
    Gaussian(GaussianSpec),
    Mitchell(MitchellSpec),
    BlackmanHarris(NoKeys),
}

/// A variant without keys of its own.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoKeys {}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianSpec {
    /// Standard deviation in pixels (default 0.5).
    pub sigma: Option<Finite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MitchellSpec {
    /// B and C (default 1/3 each).
    pub b: Option<Finite>,
    pub c: Option<Finite>,
}

/// Vertex velocities: one vector for every vertex, or one per vertex.
#[derive(Clone, Debug, PartialEq)]
pub enum VelocitySpec {
    One(V3),
    PerVertex(Vec<V3>),
}

impl<'de> Deserialize<'de> for VelocitySpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // `[x, y, z]` or `[[x, y, z], ...]`: told apart by the first element, unbuffered.
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = VelocitySpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a vector [x, y, z] or one vector per vertex")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<VelocitySpec, A::Error> {
                let Some(first) = seq.next_element::<NumberOrV3>()? else {
                    return Err(de::Error::invalid_length(0, &self));
                };
                match first {
                    NumberOrV3::Number(x) => {
                        let mut v = [x.0, 0.0, 0.0];
                        let mut len = 1;
                        while let Some(c) = seq.next_element::<Finite>()? {
                            if len < 3 {
                                v[len] = c.0;
                            }
                            len += 1;
                        }
                        if len != 3 {
                            return Err(de::Error::invalid_length(len, &"an array of exactly 3 numbers"));
                        }
                        Ok(VelocitySpec::One(V3(glam::Vec3::from_array(v))))
                    }
                    NumberOrV3::V3(v) => {
                        let mut all = vec![v];
                        while let Some(v) = seq.next_element::<V3>()? {
                            all.push(v);
                        }
                        Ok(VelocitySpec::PerVertex(all))
                    }
                }
            }
        }
        enum NumberOrV3 {
            Number(Finite),
            V3(V3),
        }
        impl<'de> Deserialize<'de> for NumberOrV3 {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                match ScalarOrV3::deserialize(d)? {
                    ScalarOrV3::Scalar(x) => Ok(NumberOrV3::Number(x)),
                    ScalarOrV3::Rgb(v) => Ok(NumberOrV3::V3(v)),
                }
            }
        }
        d.deserialize_seq(V)
    }
}

fn y_up() -> V3 {
    V3(glam::Vec3::Y)
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmSpec {
    #[serde(default = "default_resolution")]
    pub resolution: Array<u32, 2>,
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

fn default_resolution() -> Array<u32, 2> {
    Array([512, 512])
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
    /// The first path segment Russian roulette may end (2 = from the first bounce on).
    #[serde(default = "default_rr_depth")]
    pub rr_depth: u32,
    /// Shutter open and close times.
    #[serde(default = "default_shutter")]
    pub shutter: Array<Finite, 2>,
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
    /// How a light is chosen per shading point: "auto" (default: "power" below 16 finite
    /// lights, else "tree"), "power", "uniform" or "tree" (the light BVH).
    #[serde(default = "default_light_selection")]
    pub light_selection: String,
    /// How paths are traced: "auto" (default), "scalar" or "packet".
    #[serde(default = "default_render_path")]
    pub path: String,
}

fn default_render_path() -> String {
    "auto".into()
}

fn default_light_selection() -> String {
    "auto".into()
}

impl Default for RenderSpec {
    fn default() -> Self {
        RenderSpec {
            max_depth: default_depth(),
            rr_depth: default_rr_depth(),
            shutter: default_shutter(),
            integrator: default_integrator(),
            light_sampling: default_light_sampling(),
            ao_distance: None,
            clamp: None,
            light_selection: default_light_selection(),
            path: default_render_path(),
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

fn default_rr_depth() -> u32 {
    crate::integrator::DEFAULT_RR_DEPTH
}

fn default_shutter() -> Array<Finite, 2> {
    Array([Finite(0.0), Finite(1.0)])
}

/// One material: the keys every material takes here, the BSDF's keys under its `type`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// diffuse (the default when `type` is absent), conductor, dielectric, plastic or pbr.
    #[serde(rename = "type")]
    pub bsdf: BsdfSpec,
    /// Emitted radiance; absent or zero for non-emitters.
    pub emission: Option<V3>,
    #[serde(default)]
    pub two_sided: bool,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BsdfSpec {
    Diffuse(DiffuseSpec),
    Conductor(ConductorSpec),
    Dielectric(DielectricSpec),
    Plastic(PlasticSpec),
    Pbr(PbrSpec),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffuseSpec {
    pub albedo: Option<ColourSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConductorSpec {
    /// An artist's normal-incidence colour (Schlick's Fresnel) ...
    pub reflectance: Option<ColourSpec>,
    /// ... or a named metal preset ...
    pub metal: Option<String>,
    /// ... or the complex index of refraction `eta + i k` per RGB channel.
    pub eta: Option<ScalarOrV3>,
    pub k: Option<ScalarOrV3>,
    /// Perceptual roughness in [0, 1] (alpha = roughness²).
    pub roughness: Option<Finite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DielectricSpec {
    /// Index of refraction (inside / outside).
    pub ior: Option<Finite>,
    pub roughness: Option<Finite>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlasticSpec {
    pub albedo: Option<ColourSpec>,
    pub ior: Option<Finite>,
}

/// glTF 2.0's metallic-roughness material; defaults are glTF's (`1`, `1`, `1`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PbrSpec {
    pub base_color: Option<ColourSpec>,
    /// In [0, 1]: 0 a dielectric (diffuse + 0.04 specular), 1 a metal of the base colour.
    pub metallic: Option<Finite>,
    /// Perceptual roughness in [0, 1] (alpha = roughness²).
    pub roughness: Option<Finite>,
    /// An image read as linear (glTF's `metallicRoughnessTexture`): metallic × B, roughness × G.
    pub metallic_roughness: Option<String>,
}

/// A colour: `[r, g, b]`, a grey number, `{ checker = { a, b, scale } }` or
/// `{ texture = "file.png" }`.
#[derive(Clone, Debug, PartialEq)]
pub enum ColourSpec {
    Constant(ScalarOrV3),
    Checker(CheckerSpec),
    Texture(String),
}

impl<'de> Deserialize<'de> for ColourSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        // Told apart by the value's TOML type, so that an error inside (a NaN, a wrong
        // length) is reported as itself, where it is.
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ColourSpec;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a colour: [r, g, b], a number, { checker = { a = .., b = .., scale = .. } } \
                     or { texture = \"file\" }",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<ColourSpec, E> {
                Finite::new(v).map(|x| ColourSpec::Constant(ScalarOrV3::Scalar(x)))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<ColourSpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<ColourSpec, E> {
                self.visit_f64(v as f64)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<ColourSpec, A::Error> {
                let v = V3::deserialize(de::value::SeqAccessDeserializer::new(seq))?;
                Ok(ColourSpec::Constant(ScalarOrV3::Rgb(v)))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<ColourSpec, A::Error> {
                const KINDS: &[&str] = &["checker", "texture"];
                let Some(kind) = map.next_key::<String>()? else {
                    return Err(de::Error::invalid_length(0, &"one key: checker or texture"));
                };
                let colour = match kind.as_str() {
                    "checker" => ColourSpec::Checker(map.next_value()?),
                    "texture" => ColourSpec::Texture(map.next_value()?),
                    other => return Err(de::Error::unknown_field(other, KINDS)),
                };
                if let Some(extra) = map.next_key::<String>()? {
                    return Err(de::Error::custom(format!(
                        "a colour table has one key, `checker` or `texture`, not also `{extra}`"
                    )));
                }
                Ok(colour)
            }
        }
        d.deserialize_any(V)
    }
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

/// One shape: the keys every shape takes here, the geometry's keys under its `type`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    #[serde(rename = "type")]
    pub geometry: GeometrySpec,
    pub name: Option<String>,
    /// Required, except by a `gltf` shape: without one it takes the file's own materials.
    pub material: Option<String>,
    /// Static placement, baked into the vertices.
    pub transform: Option<TransformSpec>,
    /// Rigid motion: keys spread uniformly over `time_range`.
    pub motion: Option<MotionSpec>,
    /// Deformation by constant vertex velocities (instead of steps): vertices `p + v·t`.
    pub velocity: Option<VelocitySpec>,
    /// When the shape exists, within the shutter; `[0, 1]` by default.
    pub time_range: Option<Array<Finite, 2>>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GeometrySpec {
    Quad(QuadSpec),
    Box(NoKeys),
    Sphere(SphereSpec),
    Icosphere(IcosphereSpec),
    Disk(DiskSpec),
    #[serde(rename = "disk-mesh")]
    DiskMesh(DiskMeshSpec),
    Tube(TubeSpec),
    Line(LineSpec),
    Obj(ObjSpec),
    Ply(ObjSpec),
    Gltf(GltfSpec),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuadSpec {
    /// The four corners `v0 v1 v2 v3` (triangles (v0,v1,v2), (v0,v2,v3)) ...
    pub vertices: Option<Vec<V3>>,
    /// ... or corners per time step (deformation).
    pub vertex_steps: Option<Vec<Vec<V3>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Centre and radius (before `transform`) of the analytic sphere ...
    pub center: Option<V3>,
    pub radius: Option<Finite>,
    /// ... or centres and/or radii per time step (spread uniformly over `time_range`).
    pub center_steps: Option<Vec<V3>>,
    pub radius_steps: Option<Vec<Finite>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IcosphereSpec {
    /// Centre and radius (before `transform`) of the sphere the tessellation is inscribed in.
    pub center: Option<V3>,
    pub radius: Option<Finite>,
    /// Icosphere subdivisions (5 by default).
    pub subdivisions: Option<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskSpec {
    /// Centre and radius (before `transform`) of the analytic disk ...
    pub center: Option<V3>,
    pub radius: Option<Finite>,
    /// ... or centres and/or radii per time step (spread uniformly over `time_range`).
    pub center_steps: Option<Vec<V3>>,
    pub radius_steps: Option<Vec<Finite>>,
    /// The side it faces (its front).
    pub normal: Option<V3>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiskMeshSpec {
    pub center: Option<V3>,
    pub radius: Option<Finite>,
    /// The side it faces (its front).
    pub normal: Option<V3>,
    /// Fan segments (256 by default).
    pub subdivisions: Option<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeSpec {
    /// The segment's ends.
    pub from: V3,
    pub to: V3,
    pub radius: Option<Finite>,
    /// Facets around (64 by default).
    pub subdivisions: Option<u32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LineSpec {
    /// The segment's ends (before `transform`) ...
    pub from: Option<V3>,
    pub to: Option<V3>,
    /// ... or several segments, `[from, to]` each.
    pub segments: Option<Vec<[V3; 2]>>,
    /// The capsule's radius (0.01 by default).
    pub radius: Option<Finite>,
    /// For an emitter: "length" or "angle" fixes its light-sampling technique (`light::line`).
    pub sampling: Option<String>,
}

/// An `obj` or `ply` shape's file(s).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjSpec {
    /// The mesh file (relative to the scene file) ...
    pub file: Option<String>,
    /// ... or one file per time step (deformation).
    pub files: Option<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GltfSpec {
    /// The `.gltf` or `.glb` file (relative to the scene file).
    pub file: String,
    /// When the shutter opens, in seconds of the file's animations (default 0) ...
    pub time: Option<Finite>,
    /// ... or as a frame number at `fps` (time = frame / fps).
    pub frame: Option<Finite>,
    /// Frames per second for `frame` and `shutter_frames` (default 24).
    pub fps: Option<Finite>,
    /// How long the shutter is open, in frames (default 0.5) ...
    pub shutter_frames: Option<Finite>,
    /// ... or in seconds.
    pub shutter_seconds: Option<Finite>,
    /// The one animation of the file that plays, by name (or `animations[i]`); default all of
    /// them at once.
    pub animation: Option<String>,
}

/// `window_keys()`: the frame-window keys `[time, frame, fps, shutter_frames, shutter_seconds]`
/// of the specs that carry them (each spec names the keys itself: `#[serde(flatten)]` of a
/// shared struct would lose `deny_unknown_fields`).
macro_rules! window_keys {
    ($($spec:ty),*) => {$(
        impl $spec {
            pub fn window_keys(&self) -> [Option<Finite>; 5] {
                [self.time, self.frame, self.fps, self.shutter_frames, self.shutter_seconds]
            }
        }
    )*};
}
window_keys!(GltfSpec, GltfCameraSpec, GltfLightSpec);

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
