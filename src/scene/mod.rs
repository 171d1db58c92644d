//! Scene files: TOML in, a [`LoadedScene`] out — the backend-neutral [`World`] the file
//! describes and the [`RenderSettings`] it asks for (format in `docs/scene-format.md`).
//!
//! Loading validates everything a render relies on, so that bad input stops here with one
//! line naming the file, the line or key, and what to do — never a panic later. This module
//! holds the public API and the `Builder`'s order of work, ending in the one place the world
//! and the settings are assembled (`Builder::build`); each kind of thing the file describes becomes its domain
//! type in its own module: [`format`] (the file as serde types), [`tagged`] (`type`-tagged
//! tables, error positions), `camera`, `filter`, `materials`, `objects` (shape → mesh),
//! [`obj`] (OBJ files and their time steps), [`ply`] (PLY files), [`gltf`] (glTF geometry), [`gltf_animation`] (glTF animation curves → motion keys), [`gltf_deform`] (glTF morph targets and skins → vertex time steps), `motion` (transform baking, rigid motion, vertex
//! velocities), `lights`.

mod camera;
mod filter;
pub mod format;
pub mod gltf;
pub mod gltf_animation;
pub mod gltf_deform;
pub mod gltf_scene;
mod lights;
mod loaded;
mod materials;
mod motion;
pub mod obj;
mod objects;
pub mod ply;
mod split;
pub mod tagged;

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use thiserror::Error;

use crate::geometry::{Geometry, Object};
use crate::image_io::ImageIoError;
use crate::integrator::{IntegratorType, MAX_DEPTH_LIMIT};
use crate::light::{AreaLight, EmitterShape, Light, LightSampling, LightSelection, LightSet, LineLight};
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
    /// A glTF file read as a whole scene ([`gltf_scene`]) that cannot be read.
    #[error("{path}")]
    Gltf { path: PathBuf, source: gltf::GltfError },
    /// An image (texture or environment map) that cannot be read.
    #[error("{path}: {key}: cannot load {file}: {reason}")]
    Image { path: PathBuf, key: String, file: PathBuf, reason: String },
}

/// Loads the scene file at `path`; relative mesh paths are relative to its folder. A `.gltf`
/// or `.glb` file is read as a whole scene ([`gltf_scene`]).
pub fn load(path: &Path) -> Result<LoadedScene, SceneError> {
    if gltf_scene::is_gltf(path) {
        return gltf_scene::load(path);
    }
    let text = crate::fsutil::read_input_to_string(path, crate::fsutil::MAX_SCENE_BYTES)
        .map_err(|source| SceneError::Io { path: path.into(), source })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, path, &base)
}

/// Parses scene `text`; `path` is used in messages, `base` to resolve mesh files.
///
/// Shapes are parsed and built one `[[shapes]]` table at a time ([`split`]), so that the
/// file's size costs no more than its text while it loads; a file that cannot be cut that way,
/// and every file with an error, is parsed as one document, whose messages name the line,
/// column and key path.
pub fn parse(text: &str, path: &Path, base: &Path) -> Result<LoadedScene, SceneError> {
    if let Some(split) = split::split(text) {
        if let Some(scene) = parse_split(text, &split, path, base) {
            return Ok(scene);
        }
    }
    parse_whole(text, path, base)
}

/// The scene from its [`split::Split`]: the rest as one document, then each shape's text
/// alone. `None` on any error (the whole document is then parsed, for its message), or when
/// the rest has a `shapes` key of its own (an array that cannot be cut).
fn parse_split(text: &str, split: &split::Split, path: &Path, base: &Path) -> Option<LoadedScene> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct OneShape {
        shapes: Vec<format::ShapeSpec>,
    }
    let mut doc = toml::de::DeTable::parse(&split.rest).ok()?;
    if doc.get_ref().get("shapes").is_some() {
        return None;
    }
    tagged::untag_scene(doc.get_mut()).ok()?;
    let file = SceneFile::deserialize(toml::de::Deserializer::from(doc)).ok()?;
    let shapes = split.shapes.iter().map(|range| {
        let unusable =
            || SceneError::Invalid { path: path.into(), key: "shapes".into(), message: String::new() };
        let mut doc = toml::de::DeTable::parse(&text[range.clone()]).map_err(|_| unusable())?;
        tagged::untag_scene(doc.get_mut()).map_err(|_| unusable())?;
        let one = OneShape::deserialize(toml::de::Deserializer::from(doc)).map_err(|_| unusable())?;
        let [shape] = <[_; 1]>::try_from(one.shapes).map_err(|_| unusable())?;
        Ok(shape)
    });
    Builder { path, base, loaded: Default::default() }.build(file, shapes).ok()
}

/// The scene from `text` parsed as one document.
fn parse_whole(text: &str, path: &Path, base: &Path) -> Result<LoadedScene, SceneError> {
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
    let mut file = SceneFile::deserialize(toml::de::Deserializer::from(doc))
        .map_err(|e| syntax(e.span(), e.message()))?;
    let shapes = std::mem::take(&mut file.shapes);
    Builder { path, base, loaded: Default::default() }.build(file, shapes.into_iter().map(Ok))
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

    /// The scene from its parsed `file` and its `shapes`, built one by one as they come.
    fn build(
        &self,
        file: SceneFile,
        shapes: impl Iterator<Item = Result<format::ShapeSpec, SceneError>>,
    ) -> Result<LoadedScene, SceneError> {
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
        let rr_depth = file.render.rr_depth;
        if !(2..=MAX_DEPTH_LIMIT).contains(&rr_depth) {
            return Err(self.invalid(
                "render.rr_depth",
                format!(
                    "{rr_depth} is not between 2 and {MAX_DEPTH_LIMIT} (the first segment Russian roulette may end; the camera ray, segment 1, never is)"
                ),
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
        let render_path: crate::render::settings::RenderPath =
            file.render.path.parse().map_err(|e: crate::render::settings::UnknownRenderPath| {
                self.invalid("render.path", e.to_string())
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
        let mut warnings = Vec::new();
        for (i, shape) in shapes.enumerate() {
            let shape = &shape?;
            let key = format!("shapes[{i}]");
            let material = match &shape.material {
                None if !matches!(shape.geometry, format::GeometrySpec::Gltf(_)) => {
                    return Err(self.invalid(
                        format!("{key}.material"),
                        "missing (only a gltf shape may leave it out, to take its file's materials)",
                    ));
                }
                None => None,
                Some(material_name) => {
                    Some(names.iter().position(|n| n == material_name).ok_or_else(|| {
                        self.invalid(
                            format!("{key}.material"),
                            format!("unknown material '{material_name}' (defined: {})", names.join(", ")),
                        )
                    })?)
                }
            };
            if matches!(shape.geometry, format::GeometrySpec::Gltf(_)) {
                // A glTF file: its still nodes as one mesh (per file material without a
                // `material`), each animated node its own object(s).
                let (objects, file_warnings) = self.gltf_objects(shape, &key, material.is_none())?;
                warnings.extend(file_warnings.into_iter().map(|w| format!("{key}.file: {w}")));
                for o in objects {
                    let m = match o.material {
                        Some(own) => {
                            materials.push(own);
                            materials.len() - 1
                        }
                        None => material.expect("a shape material when the file's are not used"),
                    };
                    geometry.meshes.push(o.mesh);
                    let id = geometry.meshes.len() as u32 - 1;
                    geometry.objects.push(Object::mesh(id, o.placement, o.time_range));
                    emitter_shapes.push(EmitterShape::Mesh);
                    object_materials.push(m as u32);
                    if let Some(name) = &shape.name {
                        object_names.push((object_materials.len() as u32 - 1, Box::from(name.as_str())));
                    }
                }
                continue;
            }
            let material = material.expect("only gltf shapes may leave out their material");
            let (built, placement, time_range) = self.shape(shape, &key)?;
            emitter_shapes.push(self.emitter_shape(shape, &built, &placement, &key)?);
            if materials[material].is_emissive()
                && matches!(
                    built,
                    objects::Built::Spheres(_) | objects::Built::Segments(_) | objects::Built::Disks(_)
                )
                && !crate::light::keeps_spheres(&placement)
            {
                return Err(self.invalid(
                    key,
                    "an emissive sphere, disk or line must keep its shape (uniform scale; quaternion motion keys with \
                     uniform scale, or matrix keys that only translate); use type = \"icosphere\" or \"disk-mesh\" otherwise",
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
                objects::Built::Segments(segments) => {
                    geometry.segments.push(segments);
                    let id = geometry.segments.len() as u32 - 1;
                    geometry.objects.push(Object::segments(id, placement, time_range));
                }
                objects::Built::Disks(disks) => {
                    geometry.disks.push(disks);
                    let id = geometry.disks.len() as u32 - 1;
                    geometry.objects.push(Object::disks(id, placement, time_range));
                }
            }
            object_materials.push(material as u32);
            if let Some(name) = &shape.name {
                object_names.push((object_materials.len() as u32 - 1, Box::from(name.as_str())));
            }
        }

        // Lights: every emissive object, then the others.
        let mut lights = Vec::new();
        for (o, &m) in object_materials.iter().enumerate() {
            let mat = &materials[m as usize];
            if mat.is_emissive() {
                let shape = emitter_shapes[o];
                if let EmitterShape::Line(sampling) = shape {
                    if let Some(l) = LineLight::new(&geometry, o as u32, mat.emission, sampling) {
                        lights.push(Light::Line(l));
                    }
                } else if let Some(l) =
                    AreaLight::new(&geometry, o as u32, shape, mat.emission, mat.two_sided)
                {
                    lights.push(Light::Area(match mat.emission_texture() {
                        Some(t) => l.with_texture(t.clone()),
                        None => l,
                    }));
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

        // The per-object vectors grew by doubling: give back the unused half before the
        // backends are built beside them.
        geometry.meshes.shrink_to_fit();
        geometry.spheres.shrink_to_fit();
        geometry.disks.shrink_to_fit();
        geometry.objects.shrink_to_fit();
        object_materials.shrink_to_fit();
        object_names.shrink_to_fit();
        let radius = lights::scene_radius(&geometry);
        let Some(selection) = LightSelection::resolve(&file.render.light_selection, &lights) else {
            return Err(self.invalid(
                "render.light_selection",
                format!(
                    "unknown selection '{}' (known: {})",
                    file.render.light_selection,
                    LightSelection::NAMES.join(", ")
                ),
            ));
        };
        let lights = LightSet::with_selection(lights, &geometry, radius, selection);
        let world = World {
            path: self.path.into(),
            geometry: std::sync::Arc::new(geometry),
            materials,
            object_materials,
            object_names,
            lights,
            camera,
            shutter,
            files: self.loaded.take(),
        };
        let settings = RenderSettings {
            film: FilmSettings { width, height, spp: file.film.spp, seed: file.film.seed, sampler },
            filter,
            integrator,
            max_depth,
            rr_depth,
            light_sampling,
            ao_distance,
            clamp,
            render_path,
        };
        Ok(LoadedScene { world, settings, warnings })
    }
}
