//! Scene files: TOML in, a [`LoadedScene`] out — the backend-neutral [`World`] the file
//! describes and the [`RenderSettings`] it asks for (format in `docs/scene-format.md`).
//!
//! Loading validates everything a render relies on, so that bad input stops here with one
//! line naming the file, the line or key, and what to do — never a panic later. This module
//! holds the public API and the `Builder`'s order of work, ending in the one place the world
//! and the settings are assembled (`Builder::build`); each kind of thing the file describes becomes its domain
//! type in its own module: [`format`] (the file as serde types), [`tagged`] (`type`-tagged
//! tables, error positions), `camera`, `filter`, `materials`, `objects` (shape → mesh),
//! [`obj`] (OBJ files and their time steps), [`ply`] (PLY files), [`gltf`] (glTF geometry), `motion` (transform baking, rigid motion, vertex
//! velocities), `lights`.

mod camera;
mod filter;
pub mod format;
pub mod gltf;
mod lights;
mod loaded;
mod materials;
mod motion;
pub mod obj;
mod objects;
pub mod ply;
pub mod tagged;

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::geometry::{Geometry, Object};
use crate::image_io::ImageIoError;
use crate::integrator::{IntegratorType, MAX_DEPTH_LIMIT};
use crate::light::{AreaLight, Light, LightSampling, LightSet};
use crate::render::{FilmSettings, RenderSettings};
use crate::sampling::SamplerType;
use crate::world::World;
use format::SceneFile;
pub use loaded::LoadedScene;

/// Errors loading a scene, each naming where the problem is.
#[derive(Debug, Error)]
pub enum SceneError {
    /// The scene file cannot be read (the reason is the source).
    #[error("{path}: cannot read the scene file")]
    Io { path: PathBuf, source: std::io::Error },
    /// Malformed TOML, an unknown key, a wrong type or length, a non-finite number: where it is.
    #[error("{path}:{line}:{column}: {message}")]
    Syntax { path: PathBuf, line: usize, column: usize, message: String },
    /// A well-formed value the renderer cannot use.
    #[error("{path}: {key}: {message}")]
    Invalid { path: PathBuf, key: String, message: String },
    /// A mesh file that cannot be loaded (the reason is the source).
    #[error("{path}: {key}: cannot load {file}")]
    Mesh { path: PathBuf, key: String, file: PathBuf, source: obj::MeshError },
    /// An image (texture or environment map) that cannot be read.
    #[error("{path}: {key}: cannot load {file}: {reason}")]
    Image { path: PathBuf, key: String, file: PathBuf, reason: String },
}

/// Loads the scene file at `path`; relative mesh paths are relative to its folder.
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    let text = crate::fsutil::read_input_to_string(path, crate::fsutil::MAX_SCENE_BYTES)
        .map_err(|source| SceneError::Io { path: path.into(), source })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, path, &base)
}

/// Parses scene `text`; `path` is used in messages, `base` to resolve mesh files.
pub fn parse(text: &str, path: &Path, base: &Path) -> Result<LoadedScene, SceneError> {
    let syntax = |span: Option<Range<usize>>, message: &str| {
        let (line, column) = span.as_ref().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
        let message = message.trim().replace('\n', " ");
        let message = match span.and_then(|s| tagged::key_at(text, s)) {
            Some(key) => format!("{key}: {message}"),
            None => message,
        };
        SceneError::Syntax { path: path.into(), line, column, message }
    };
    let mut doc = toml::de::DeTable::parse(text).map_err(|e| syntax(e.span(), e.message()))?;
    tagged::untag_scene(doc.get_mut()).map_err(|e| syntax(Some(e.span), &e.message))?;
    let file = SceneFile::deserialize(toml::de::Deserializer::from(doc))
        .map_err(|e| syntax(e.span(), e.message()))?;
    Builder { path, base, loaded: Default::default() }.build(file)
}

/// 1-based line and column of byte `offset`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Turns a parsed [`SceneFile`] into a [`LoadedScene`]; its methods live in the module of what
/// they build.
struct Builder<'a> {
    /// The scene file, for messages.
    path: &'a Path,
    /// Where relative file names (meshes, images) start.
    base: &'a Path,
    /// Every file read besides the scene file (meshes, textures, environment maps), in order.
    loaded: std::cell::RefCell<Vec<PathBuf>>,
}

impl Builder<'_> {
    fn invalid(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid { path: self.path.into(), key: key.into(), message: message.into() }
    }

    /// An image that cannot be read, with the reason said once (the image error's own
    /// message repeats the path, and its I/O source).
    fn image_error(&self, key: String, file: &Path, e: &ImageIoError) -> SceneError {
        let reason = match e {
            ImageIoError::Read { error, .. } | ImageIoError::Write { error, .. } => error.to_string(),
            ImageIoError::Oiio { message, .. } => message.clone(),
            ImageIoError::UnsupportedExtension { .. } => "unsupported image extension".into(),
            other => other.to_string(),
        };
        SceneError::Image { path: self.path.into(), key, file: file.into(), reason }
    }

    fn build(&self, file: SceneFile) -> Result<LoadedScene, SceneError> {
        // Film and render settings.
        let [width, height] = file.film.resolution.0;
        if width == 0 || height == 0 || width > 1 << 15 || height > 1 << 15 {
            return Err(self.invalid("film.resolution", "each side must be between 1 and 32768 pixels"));
        }
        if file.film.spp == 0 {
            return Err(self.invalid("film.spp", "must be at least 1"));
        }
        let max_depth = file.render.max_depth;
        if max_depth == 0 {
            return Err(
                self.invalid("render.max_depth", "must be at least 1 (1 = emitters seen by the camera only)")
            );
        }
        if max_depth > MAX_DEPTH_LIMIT {
            return Err(self.invalid(
                "render.max_depth",
                format!("{max_depth} is more than the limit of {MAX_DEPTH_LIMIT} path segments"),
            ));
        }
        let sampler: SamplerType = file
            .film
            .sampler
            .parse()
            .map_err(|e: crate::sampling::UnknownSampler| self.invalid("film.sampler", e.to_string()))?;
        let [open, close] = file.render.shutter.0;
        let shutter = (open.0, close.0);
        let integrator: IntegratorType =
            file.render.integrator.parse().map_err(|e: crate::integrator::UnknownIntegrator| {
                self.invalid("render.integrator", e.to_string())
            })?;
        let light_sampling: LightSampling =
            file.render.light_sampling.parse().map_err(|e: crate::light::UnknownLightSampling| {
                self.invalid("render.light_sampling", e.to_string())
            })?;
        let clamp = match file.render.clamp {
            None => None,
            Some(c) if c.0 > 0.0 => Some(c.0),
            Some(_) => {
                return Err(
                    self.invalid("render.clamp", "must be positive (leave it out to turn clamping off)")
                )
            }
        };
        let ao_distance = file.render.ao_distance.map_or(f32::INFINITY, |d| d.0);
        if ao_distance <= 0.0 {
            return Err(self.invalid("render.ao_distance", "must be positive"));
        }
        crate::geometry::motion::check_shutter(shutter.0, shutter.1)
            .map_err(|e| self.invalid("render.shutter", e.to_string()))?;

        // Camera and pixel filter.
        let camera = self.camera(&file.camera, width, height)?;
        let filter = self.filter(file.film.filter.as_ref())?;

        // Materials.
        let mut materials = Vec::new();
        let mut names = Vec::new();
        for (name, m) in &file.materials {
            materials.push(self.material(m, &format!("materials.{name}"))?);
            names.push(name.clone());
        }

        // Shapes.
        let mut geometry = Geometry::default();
        let mut object_materials = Vec::new();
        let mut object_names = Vec::new();
        let mut emitter_shapes = Vec::new();
        for (i, shape) in file.shapes.iter().enumerate() {
            let key = format!("shapes[{i}]");
            let material = names.iter().position(|n| *n == shape.material).ok_or_else(|| {
                self.invalid(
                    format!("{key}.material"),
                    format!("unknown material '{}' (defined: {})", shape.material, names.join(", ")),
                )
            })?;
            let (built, placement, time_range) = self.shape(shape, &key)?;
            emitter_shapes.push(self.emitter_shape(shape, &built, &placement, &key)?);
            if materials[material].is_emissive()
                && matches!(built, objects::Built::Spheres(_))
                && !crate::light::keeps_spheres(&placement)
            {
                return Err(self.invalid(
                    key,
                    "an emissive sphere must stay a sphere (uniform scale; quaternion motion keys with \
                     uniform scale, or matrix keys that only translate); use type = \"icosphere\" otherwise",
                ));
            }
            match built {
                objects::Built::Mesh(mesh) => {
                    geometry.meshes.push(mesh);
                    let id = geometry.meshes.len() as u32 - 1;
                    geometry.objects.push(Object::mesh(id, placement, time_range));
                }
                objects::Built::Spheres(spheres) => {
                    geometry.spheres.push(spheres);
                    let id = geometry.spheres.len() as u32 - 1;
                    geometry.objects.push(Object::spheres(id, placement, time_range));
                }
            }
            object_materials.push(material as u32);
            object_names.push(shape.name.clone().unwrap_or(key));
        }

        // Lights: every emissive object, then the others.
        let by_power = match file.render.light_selection.as_str() {
            "power" => true,
            "uniform" => false,
            other => {
                return Err(self.invalid(
                    "render.light_selection",
                    format!("unknown selection '{other}' (known: power, uniform)"),
                ))
            }
        };
        let object_count = object_materials.len();
        let mut lights = Vec::new();
        for (o, &m) in object_materials.iter().enumerate() {
            let mat = &materials[m as usize];
            if mat.is_emissive() {
                let shape = emitter_shapes[o];
                if let Some(l) = AreaLight::new(&geometry, o as u32, shape, mat.emission, mat.two_sided) {
                    lights.push(Light::Area(l));
                }
            }
        }

        for (i, spec) in file.lights.iter().enumerate() {
            let key = format!("lights[{i}]");
            match &spec.kind {
                format::LightKind::Gltf(g) => lights.extend(self.gltf_lights(g, &key)?),
                _ => lights.push(self.light(spec, &key)?),
            }
        }

        let radius = lights::scene_radius(&geometry);
        let world = World {
            path: self.path.into(),
            geometry,
            materials,
            object_materials,
            object_names,
            lights: LightSet::with_selection(lights, object_count, radius, by_power),
            camera,
            shutter,
            files: self.loaded.take(),
        };
        let settings = RenderSettings {
            film: FilmSettings { width, height, spp: file.film.spp, seed: file.film.seed, sampler },
            filter,
            integrator,
            max_depth,
            light_sampling,
            ao_distance,
            clamp,
        };
        Ok(LoadedScene { world, settings })
    }
}
