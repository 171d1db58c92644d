//! Scene files: TOML in, a backend-neutral [`Scene`] out (format in `docs/scene-format.md`).
//!
//! Loading validates everything a render relies on, so that bad input stops here with one
//! line naming the file, the line or key, and what to do — never a panic later.

pub mod format;
pub mod shapes;

use std::path::{Path, PathBuf};

use glam::{Affine3A, Quat, Vec2, Vec3};
use thiserror::Error;

use crate::camera::{
    Aperture, ApertureShape, Camera, CameraKey, CameraMotion, Orthographic, Pinhole, ThinLens,
};
use crate::film::{Filter, FilterKind};
use crate::geometry::{
    Geometry, InstanceMotion, Object, Placement, QuatDecomposition, TimeRange, TriangleMesh,
};
use crate::integrator::IntegratorType;
use crate::light::{
    AreaLight, DistantLight, EnvironmentLight, Light, LightSampling, LightSet, PointLight, SpotCone,
};
use crate::material::fresnel::{metal, METALS};
use crate::material::{
    roughness_to_alpha, Bsdf, Conductor, ConductorFresnel, Dielectric, Diffuse, ImageTexture, Material,
    Plastic, RoughConductor, RoughDielectric, Texture, MIN_ALPHA,
};
use crate::sampling::SamplerType;
use format::{
    CameraSpec, ColourSpec, FilterSpec, Interpolation, LightKind, LightSpec, MaterialSpec, ScaleSpec,
    SceneFile, ShapeKind, ShapeSpec, TransformSpec, VelocitySpec,
};

/// Errors loading a scene, each naming where the problem is.
#[derive(Debug, Error)]
pub enum SceneError {
    #[error("{path}: cannot read the scene file: {source}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{path}:{line}:{column}: {message}")]
    Syntax { path: PathBuf, line: usize, column: usize, message: String },
    #[error("{path}: {key}: {message}")]
    Invalid { path: PathBuf, key: String, message: String },
    #[error("{path}: {key}: cannot load {file}: {message}")]
    Mesh { path: PathBuf, key: String, file: PathBuf, message: String },
}

/// Film settings from the scene file (the CLI may override them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmSettings {
    pub width: u32,
    pub height: u32,
    pub spp: u32,
    pub seed: u64,
    pub sampler: SamplerType,
}

/// A loaded scene: geometry for the backends, and everything shading needs.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The file it came from.
    pub path: PathBuf,
    pub geometry: Geometry,
    pub materials: Vec<Material>,
    /// Material of each object (index into `materials`).
    pub object_materials: Vec<u32>,
    /// Name of each object (the shape's `name`, or `shapes[i]`).
    pub object_names: Vec<String>,
    pub lights: LightSet,
    pub camera: Camera,
    pub film: FilmSettings,
    /// The pixel filter (importance-sampled; `docs/camera.md`).
    pub filter: Filter,
    /// Maximum path segments, the camera ray being the first.
    pub max_depth: u32,
    /// Shutter open and close times.
    pub shutter: (f32, f32),
    pub integrator: IntegratorType,
    pub light_sampling: LightSampling,
    /// Ambient occlusion's reach.
    pub ao_distance: f32,
    /// Per-sample radiance clamp (off: `None`).
    pub clamp: Option<f32>,
    /// Every file the scene loaded besides the scene file itself (meshes, textures,
    /// environment maps), in load order: what a render depends on (`strata:inputs`).
    pub files: Vec<PathBuf>,
}

impl Scene {
    /// The material of `object`.
    #[inline]
    pub fn material(&self, object: u32) -> &Material {
        &self.materials[self.object_materials[object as usize] as usize]
    }
}

/// Loads the scene file at `path`; relative mesh paths are relative to its folder.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let text =
        std::fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.into(), source })?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    parse(&text, path, &base)
}

/// Parses scene `text`; `path` is used in messages, `base` to resolve mesh files.
pub fn parse(text: &str, path: &Path, base: &Path) -> Result<Scene, SceneError> {
    let file: SceneFile = toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
        SceneError::Syntax { path: path.into(), line, column, message: e.message().trim().replace('\n', " ") }
    })?;
    Builder { path, base, text, loaded: Default::default() }.build(file)
}

/// Area-weighted vertex normals of a triangle mesh (for per-vertex velocity deformation).
fn vertex_normals(positions: &[Vec3], indices: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in indices {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    n.into_iter().map(|v| v.normalize_or_zero()).collect()
}

/// 1-based line and column of byte `offset`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

struct Builder<'a> {
    path: &'a Path,
    base: &'a Path,
    #[allow(dead_code)] // reason: kept for locating keys in future messages.
    text: &'a str,
    /// Every file read besides the scene file (meshes, textures, environment maps), in order.
    loaded: std::cell::RefCell<Vec<PathBuf>>,
}

impl Builder<'_> {
    fn invalid(&self, key: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::Invalid { path: self.path.into(), key: key.into(), message: message.into() }
    }

    fn build(&self, file: SceneFile) -> Result<Scene, SceneError> {
        // Film and render settings.
        let [width, height] = file.film.resolution;
        if width == 0 || height == 0 || width > 1 << 15 || height > 1 << 15 {
            return Err(self.invalid("film.resolution", "each side must be between 1 and 32768 pixels"));
        }
        if file.film.spp == 0 {
            return Err(self.invalid("film.spp", "must be at least 1"));
        }
        if file.render.max_depth == 0 {
            return Err(
                self.invalid("render.max_depth", "must be at least 1 (1 = emitters seen by the camera only)")
            );
        }
        let sampler: SamplerType = file
            .film
            .sampler
            .parse()
            .map_err(|e: crate::sampling::UnknownSampler| self.invalid("film.sampler", e.to_string()))?;
        let shutter = (file.render.shutter[0].0, file.render.shutter[1].0);
        let integrator = IntegratorType::from_name(&file.render.integrator).ok_or_else(|| {
            self.invalid(
                "render.integrator",
                format!("unknown integrator '{}' (known: path, direct, ao)", file.render.integrator),
            )
        })?;
        let light_sampling = LightSampling::from_name(&file.render.light_sampling).ok_or_else(|| {
            self.invalid(
                "render.light_sampling",
                format!(
                    "unknown strategy '{}' (known: area, solid-angle, bsdf, mis)",
                    file.render.light_sampling
                ),
            )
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
        if shutter.0 > shutter.1 {
            return Err(self.invalid("render.shutter", "open time is after close time"));
        }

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
        for (i, shape) in file.shapes.iter().enumerate() {
            let key = format!("shapes[{i}]");
            let material = names.iter().position(|n| *n == shape.material).ok_or_else(|| {
                self.invalid(
                    format!("{key}.material"),
                    format!("unknown material '{}' (defined: {})", shape.material, names.join(", ")),
                )
            })?;
            let (mesh, placement, time_range) = self.shape(shape, &key)?;
            geometry.meshes.push(mesh);
            geometry.objects.push(Object { mesh: geometry.meshes.len() as u32 - 1, placement, time_range });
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
                if let Some(l) = AreaLight::new(&geometry, o as u32, mat.emission, mat.two_sided) {
                    lights.push(Light::Area(l));
                }
            }
        }

        for (i, spec) in file.lights.iter().enumerate() {
            lights.push(self.light(spec, &format!("lights[{i}]"))?);
        }

        let radius = scene_radius(&geometry);
        Ok(Scene {
            path: self.path.into(),
            geometry,
            materials,
            object_materials,
            object_names,
            lights: LightSet::with_selection(lights, object_count, radius, by_power),
            camera,
            film: FilmSettings { width, height, spp: file.film.spp, seed: file.film.seed, sampler },
            filter,
            max_depth: file.render.max_depth,
            shutter,
            integrator,
            light_sampling,
            ao_distance,
            clamp,
            files: self.loaded.take(),
        })
    }

    /// One material, with its type's keys checked and validated.
    fn material(&self, m: &MaterialSpec, key: &str) -> Result<Material, SceneError> {
        // Which keys each type takes.
        let allowed: &[&str] = match m.kind.as_str() {
            "diffuse" => &["albedo"],
            "conductor" => &["reflectance", "metal", "eta", "k", "roughness"],
            "dielectric" => &["ior", "roughness"],
            "plastic" => &["albedo", "ior"],
            other => {
                return Err(self.invalid(
                    format!("{key}.type"),
                    format!("unknown material '{other}' (known: diffuse, conductor, dielectric, plastic)"),
                ))
            }
        };
        let present = [
            ("albedo", m.albedo.is_some()),
            ("reflectance", m.reflectance.is_some()),
            ("metal", m.metal.is_some()),
            ("eta", m.eta.is_some()),
            ("k", m.k.is_some()),
            ("ior", m.ior.is_some()),
            ("roughness", m.roughness.is_some()),
        ];
        for (name, is_present) in present {
            if is_present && !allowed.contains(&name) {
                return Err(self.invalid(
                    format!("{key}.{name}"),
                    format!(
                        "not a key of a '{}' material (its keys: {}, emission, two_sided)",
                        m.kind,
                        allowed.join(", ")
                    ),
                ));
            }
        }

        let roughness = match m.roughness {
            None => 0.0,
            Some(r) if (0.0..=1.0).contains(&r.0) => r.0,
            Some(_) => return Err(self.invalid(format!("{key}.roughness"), "must be in [0, 1]")),
        };
        let alpha = roughness_to_alpha(roughness);
        let ior = match m.ior {
            None => 1.5,
            Some(x) if x.0 > 0.0 => x.0,
            Some(_) => return Err(self.invalid(format!("{key}.ior"), "must be positive")),
        };

        let mut texture = None;
        let bsdf = match m.kind.as_str() {
            "diffuse" | "plastic" => {
                let (albedo, tex) = match &m.albedo {
                    None => (Vec3::splat(0.5), None),
                    Some(c) => self.colour(c, &format!("{key}.albedo"))?,
                };
                texture = tex;
                if m.kind == "diffuse" {
                    Bsdf::Diffuse(Diffuse { albedo })
                } else {
                    Bsdf::Plastic(Plastic::new(albedo, ior))
                }
            }
            "conductor" => {
                let fresnel = match (&m.reflectance, &m.metal, m.eta, m.k) {
                    (Some(c), None, None, None) => {
                        let (r0, tex) = self.colour(c, &format!("{key}.reflectance"))?;
                        texture = tex;
                        ConductorFresnel::Schlick { r0 }
                    }
                    (None, Some(name), None, None) => {
                        let preset = metal(name).ok_or_else(|| {
                            let known: Vec<_> = METALS.iter().map(|m| m.name).collect();
                            self.invalid(
                                format!("{key}.metal"),
                                format!("unknown metal '{name}' (known: {})", known.join(", ")),
                            )
                        })?;
                        ConductorFresnel::Complex { eta: preset.eta, k: preset.k }
                    }
                    (None, None, Some(eta), Some(k)) => {
                        let (eta, k) = (eta.rgb(), k.rgb());
                        if eta.min_element() <= 0.0 {
                            return Err(self.invalid(format!("{key}.eta"), "each component must be positive"));
                        }
                        if k.min_element() < 0.0 {
                            return Err(self.invalid(format!("{key}.k"), "must not be negative"));
                        }
                        ConductorFresnel::Complex { eta, k }
                    }
                    (None, None, Some(_), None) | (None, None, None, Some(_)) => {
                        return Err(self.invalid(key.to_string(), "a conductor needs both eta and k"))
                    }
                    _ => {
                        return Err(self.invalid(
                            key.to_string(),
                            "a conductor takes exactly one of: reflectance (an artist's colour), \
                             metal (a preset), or eta and k (complex index of refraction)",
                        ))
                    }
                };
                if alpha < MIN_ALPHA {
                    Bsdf::Conductor(Conductor { fresnel })
                } else {
                    Bsdf::RoughConductor(RoughConductor { fresnel, alpha: Vec2::splat(alpha) })
                }
            }
            _ => {
                if alpha < MIN_ALPHA {
                    Bsdf::Dielectric(Dielectric { eta: ior })
                } else {
                    Bsdf::RoughDielectric(RoughDielectric { eta: ior, alpha: Vec2::splat(alpha) })
                }
            }
        };

        let emission = m.emission.map(|e| e.0).unwrap_or(Vec3::ZERO);
        if emission.min_element() < 0.0 {
            return Err(self.invalid(format!("{key}.emission"), "must not be negative"));
        }
        Ok(Material { bsdf, texture, emission, two_sided: m.two_sided })
    }

    /// A colour key: its constant value, or a placeholder and the texture that replaces it at
    /// every hit. Every value the colour can take must be in [0, 1].
    fn colour(&self, c: &ColourSpec, key: &str) -> Result<(Vec3, Option<Texture>), SceneError> {
        let texture = match c {
            ColourSpec::Rgb(v) => Texture::Constant(v.0),
            ColourSpec::Grey(x) => Texture::Constant(Vec3::splat(x.0)),
            ColourSpec::Checker { checker } => {
                if checker.scale.0 <= 0.0 {
                    return Err(self.invalid(format!("{key}.checker.scale"), "must be positive"));
                }
                Texture::Checkerboard { a: checker.a.rgb(), b: checker.b.rgb(), scale: checker.scale.0 }
            }
            ColourSpec::Texture { texture } => {
                let path = self.base.join(texture);
                self.loaded.borrow_mut().push(path.clone());
                let image = ImageTexture::load(&path).map_err(|e| {
                    self.invalid(format!("{key}.texture"), format!("cannot load texture: {e}"))
                })?;
                if image.texels.is_empty() {
                    return Err(self.invalid(format!("{key}.texture"), "the image is empty"));
                }
                Texture::Image(std::sync::Arc::new(image))
            }
        };
        let (lo, hi) = (texture.min_component(), texture.max_component());
        if !(lo >= 0.0 && hi <= 1.0) {
            return Err(self.invalid(
                key.to_string(),
                format!("each component must be in [0, 1] (this colour spans {lo} to {hi})"),
            ));
        }
        Ok(match texture {
            Texture::Constant(v) => (v, None),
            t => (Vec3::splat(0.5), Some(t)),
        })
    }

    /// The `[camera]` section.
    fn camera(&self, c: &CameraSpec, width: u32, height: u32) -> Result<Camera, SceneError> {
        // The frame: fixed (from/to/up) or keyed.
        let motion = match (&c.keys, c.from, c.to) {
            (None, Some(from), Some(to)) => {
                CameraKey::look_at(0.0, from.0, to.0, c.up.0).map(CameraMotion::fixed).ok_or_else(|| {
                    self.invalid("camera", "degenerate camera: from = to, or up parallel to the view")
                })?
            }
            (Some(keys), None, None) => {
                let mut ks = Vec::new();
                for (i, k) in keys.iter().enumerate() {
                    ks.push(CameraKey::look_at(k.time.0, k.from.0, k.to.0, k.up.0).ok_or_else(|| {
                        self.invalid(
                            format!("camera.keys[{i}]"),
                            "degenerate key: from = to, or up parallel to the view",
                        )
                    })?);
                }
                CameraMotion::keyed(ks).ok_or_else(|| {
                    self.invalid("camera.keys", "needs at least one key, at strictly increasing times")
                })?
            }
            _ => return Err(self.invalid("camera", "give either `from` and `to`, or `keys` (not both)")),
        };
        let focus_target = c.to.map(|t| t.0).or_else(|| c.keys.as_ref().map(|k| k[0].to.0));
        let eye = motion.keys()[0].position;
        let forward = motion.keys()[0].rotation * Vec3::NEG_Z;
        let lens_keys = [
            ("aperture_radius", c.aperture_radius.is_some()),
            ("f_number", c.f_number.is_some()),
            ("focal_length", c.focal_length.is_some()),
            ("focus_distance", c.focus_distance.is_some()),
            ("focus_point", c.focus_point.is_some()),
            ("blades", c.blades.is_some()),
            ("blade_rotation", c.blade_rotation.is_some()),
        ];
        let not_for = |kind: &str, keys: &[(&str, bool)]| -> Result<(), SceneError> {
            if let Some((k, _)) = keys.iter().find(|(_, g)| *g) {
                return Err(self.invalid(format!("camera.{k}"), format!("not a key of a {kind} camera")));
            }
            Ok(())
        };
        let fov =
            || c.fov.map(|f| f.0).ok_or_else(|| self.invalid("camera.fov", "required for this camera type"));
        let pinhole = |fov: f32| {
            Pinhole::new(motion.clone(), fov, width, height)
                .ok_or_else(|| self.invalid("camera.fov", "must be in (0, 180) degrees"))
        };
        match c.kind.as_str() {
            "pinhole" => {
                not_for("pinhole", &lens_keys)?;
                not_for("pinhole", &[("height", c.height.is_some())])?;
                Ok(Camera::Pinhole(pinhole(fov()?)?))
            }
            "orthographic" => {
                not_for("orthographic", &lens_keys)?;
                not_for("orthographic", &[("fov", c.fov.is_some())])?;
                let h = c.height.ok_or_else(|| self.invalid("camera.height", "required (view height)"))?;
                Orthographic::new(motion, h.0, width, height)
                    .map(Camera::Orthographic)
                    .ok_or_else(|| self.invalid("camera.height", "must be positive"))
            }
            "thin_lens" => {
                not_for("thin_lens", &[("height", c.height.is_some())])?;
                let radius = match (c.aperture_radius, c.f_number, c.focal_length) {
                    (Some(r), None, None) => r.0,
                    (None, Some(n), Some(f)) => {
                        if !(n.0 > 0.0 && f.0 > 0.0) {
                            return Err(
                                self.invalid("camera.f_number", "f_number and focal_length must be positive")
                            );
                        }
                        f.0 / (2.0 * n.0)
                    }
                    _ => {
                        return Err(self.invalid(
                            "camera",
                            "a thin lens needs `aperture_radius`, or `f_number` with `focal_length`",
                        ))
                    }
                };
                if radius < 0.0 {
                    return Err(self.invalid("camera.aperture_radius", "must not be negative"));
                }
                let focus_distance = match (c.focus_distance, c.focus_point) {
                    (Some(d), None) => d.0,
                    (None, Some(p)) => (p.0 - eye).dot(forward),
                    (None, None) => focus_target.map(|t| (t - eye).dot(forward)).unwrap_or(1.0),
                    _ => {
                        return Err(self.invalid("camera", "give `focus_distance` or `focus_point`, not both"))
                    }
                };
                if focus_distance.is_nan() || focus_distance <= 0.0 {
                    return Err(
                        self.invalid("camera.focus_distance", "the focus must be in front of the camera")
                    );
                }
                let shape = match c.blades.unwrap_or(0) {
                    0 => ApertureShape::Circle,
                    n if n >= 3 => ApertureShape::Polygon {
                        blades: n,
                        rotation: c.blade_rotation.map(|r| r.0).unwrap_or(0.0).to_radians(),
                    },
                    _ => return Err(self.invalid("camera.blades", "0 (a circle) or at least 3")),
                };
                ThinLens::new(pinhole(fov()?)?, Aperture { radius, shape }, focus_distance)
                    .map(Camera::ThinLens)
                    .ok_or_else(|| self.invalid("camera", "invalid thin lens"))
            }
            other => Err(self.invalid(
                "camera.type",
                format!("unknown camera '{other}' (known: pinhole, thin_lens, orthographic)"),
            )),
        }
    }

    /// The `[film] filter` key.
    fn filter(&self, spec: Option<&FilterSpec>) -> Result<Filter, SceneError> {
        let Some(f) = spec else { return Ok(Filter::default()) };
        let (kind, radius) = match f.kind.as_str() {
            "box" => (FilterKind::Box, 0.5),
            "tent" => (FilterKind::Tent, 1.0),
            "gaussian" => (FilterKind::Gaussian { sigma: f.sigma.map(|s| s.0).unwrap_or(0.5) }, 1.5),
            "mitchell" => (
                FilterKind::Mitchell {
                    b: f.b.map(|b| b.0).unwrap_or(1.0 / 3.0),
                    c: f.c.map(|c| c.0).unwrap_or(1.0 / 3.0),
                },
                2.0,
            ),
            "blackman-harris" => (FilterKind::BlackmanHarris, 2.0),
            other => {
                return Err(self.invalid(
                    "film.filter.type",
                    format!(
                        "unknown filter '{other}' (known: box, tent, gaussian, mitchell, blackman-harris)"
                    ),
                ))
            }
        };
        if f.sigma.is_some() && !matches!(kind, FilterKind::Gaussian { .. }) {
            return Err(self.invalid("film.filter.sigma", "only for the gaussian filter"));
        }
        if (f.b.is_some() || f.c.is_some()) && !matches!(kind, FilterKind::Mitchell { .. }) {
            return Err(self.invalid("film.filter.b", "b and c are only for the mitchell filter"));
        }
        Filter::new(kind, f.radius.map(|r| r.0).unwrap_or(radius)).ok_or_else(|| {
            self.invalid(
                "film.filter",
                "radius and sigma must be positive (and a mitchell filter's integral too)",
            )
        })
    }

    /// One shape's mesh (object space, static transform baked in), placement and time range.
    fn shape(&self, s: &ShapeSpec, key: &str) -> Result<(TriangleMesh, Placement, TimeRange), SceneError> {
        let allowed: &[&str] = match s.kind {
            ShapeKind::Quad => &["vertices", "vertex_steps"],
            ShapeKind::Box => &[],
            ShapeKind::Sphere => &["center", "radius", "subdivisions"],
            ShapeKind::Disk => &["center", "radius", "normal", "subdivisions"],
            ShapeKind::Tube => &["from", "to", "radius", "subdivisions"],
            ShapeKind::Obj => &["file", "files"],
        };
        let given = [
            ("vertices", s.vertices.is_some()),
            ("vertex_steps", s.vertex_steps.is_some()),
            ("center", s.center.is_some()),
            ("radius", s.radius.is_some()),
            ("subdivisions", s.subdivisions.is_some()),
            ("normal", s.normal.is_some()),
            ("from", s.from.is_some()),
            ("to", s.to.is_some()),
            ("file", s.file.is_some()),
            ("files", s.files.is_some()),
        ];
        if let Some((k, _)) = given.iter().find(|(k, g)| *g && !allowed.contains(k)) {
            return Err(self
                .invalid(format!("{key}.{k}"), format!("not a key of a {:?} shape", s.kind).to_lowercase()));
        }
        let mut mesh = match s.kind {
            ShapeKind::Quad => {
                let steps: Vec<Vec<Vec3>> = match (&s.vertices, &s.vertex_steps) {
                    (Some(v), None) => vec![v.iter().map(|p| p.0).collect()],
                    (None, Some(steps)) => steps.iter().map(|v| v.iter().map(|p| p.0).collect()).collect(),
                    _ => {
                        return Err(
                            self.invalid(key, "a quad needs exactly one of `vertices` or `vertex_steps`")
                        )
                    }
                };
                if steps.is_empty() || steps.iter().any(|v| v.len() != 4) {
                    return Err(
                        self.invalid(format!("{key}.vertices"), "a quad has exactly 4 vertices per step")
                    );
                }
                for (si, v) in steps.iter().enumerate() {
                    let n = (v[1] - v[0]).cross(v[2] - v[0]);
                    let n2 = (v[2] - v[0]).cross(v[3] - v[0]);
                    if n.length() < 1e-12 || n2.length() < 1e-12 {
                        return Err(self.invalid(
                            format!("{key}.vertices"),
                            format!("degenerate quad (zero area) at step {si}"),
                        ));
                    }
                }
                let mut m = shapes::quad(&steps[0]);
                m.positions = steps;
                m
            }
            ShapeKind::Box => shapes::unit_box(),
            ShapeKind::Sphere => {
                let r = s.radius.map(|r| r.0).unwrap_or(1.0);
                if r <= 0.0 {
                    return Err(self.invalid(format!("{key}.radius"), "must be positive"));
                }
                let level = s.subdivisions.unwrap_or(5);
                if level > 8 {
                    return Err(self.invalid(format!("{key}.subdivisions"), "at most 8 (1.3M triangles)"));
                }
                shapes::sphere(s.center.map(|c| c.0).unwrap_or(Vec3::ZERO), r, level)
            }
            ShapeKind::Disk => {
                let r = s.radius.map(|r| r.0).unwrap_or(1.0);
                if r <= 0.0 {
                    return Err(self.invalid(format!("{key}.radius"), "must be positive"));
                }
                let n = s.normal.map(|n| n.0).unwrap_or(Vec3::Y);
                let n = n
                    .try_normalize()
                    .ok_or_else(|| self.invalid(format!("{key}.normal"), "must not be zero"))?;
                let segments = s.subdivisions.unwrap_or(256);
                if !(3..=65536).contains(&segments) {
                    return Err(
                        self.invalid(format!("{key}.subdivisions"), "a disk needs 3 to 65536 segments")
                    );
                }
                shapes::disk(s.center.map(|c| c.0).unwrap_or(Vec3::ZERO), n, r, segments)
            }
            ShapeKind::Tube => {
                let (Some(from), Some(to)) = (s.from, s.to) else {
                    return Err(self.invalid(key, "a tube needs `from` and `to`"));
                };
                if (to.0 - from.0).length() <= 0.0 {
                    return Err(self.invalid(format!("{key}.to"), "the tube has zero length"));
                }
                let r = s.radius.map(|r| r.0).unwrap_or(0.01);
                if r <= 0.0 {
                    return Err(self.invalid(format!("{key}.radius"), "must be positive"));
                }
                let segments = s.subdivisions.unwrap_or(64);
                if !(3..=65536).contains(&segments) {
                    return Err(self.invalid(format!("{key}.subdivisions"), "a tube needs 3 to 65536 facets"));
                }
                shapes::tube(from.0, to.0, r, segments)
            }
            ShapeKind::Obj => {
                let files: Vec<&String> = match (&s.file, &s.files) {
                    (Some(f), None) => vec![f],
                    (None, Some(fs)) if !fs.is_empty() => fs.iter().collect(),
                    _ => return Err(self.invalid(key, "an obj shape needs exactly one of `file` or `files`")),
                };
                let mut steps = Vec::new();
                for (fi, f) in files.iter().enumerate() {
                    let file = self.base.join(f);
                    self.loaded.borrow_mut().push(file.clone());
                    let fkey =
                        if s.file.is_some() { format!("{key}.file") } else { format!("{key}.files[{fi}]") };
                    let m = shapes::load_obj(&file).map_err(|message| SceneError::Mesh {
                        path: self.path.into(),
                        key: fkey.clone(),
                        file: file.clone(),
                        message,
                    })?;
                    steps.push(m);
                }
                let mut first = steps.remove(0);
                for (fi, m) in steps.into_iter().enumerate() {
                    if m.indices != first.indices {
                        return Err(self.invalid(
                            format!("{key}.files[{}]", fi + 1),
                            "every time step must have the same vertices and faces as the first",
                        ));
                    }
                    first.positions.push(m.positions.into_iter().next().unwrap_or_default());
                    if let (Some(n), Some(mn)) = (&mut first.normals, m.normals) {
                        n.extend(mn);
                    }
                }
                if first.normals.as_ref().is_some_and(|n| n.len() != first.positions.len()) {
                    first.normals = None;
                }
                first
            }
        };

        // Bake the static transform into the vertices (and normals).
        if let Some(t) = &s.transform {
            if t.time.is_some() {
                return Err(self.invalid(format!("{key}.transform.time"), "only motion keys have times"));
            }
            let x = self.transform(t, &format!("{key}.transform"))?;
            if x.matrix3.determinant().abs() < 1e-12 {
                return Err(
                    self.invalid(format!("{key}.transform"), "the transform is singular (a zero scale?)")
                );
            }
            let normal_matrix = x.matrix3.inverse().transpose();
            for step in &mut mesh.positions {
                for p in step {
                    *p = x.transform_point3(*p);
                }
            }
            if let Some(normals) = &mut mesh.normals {
                for n in normals.iter_mut().flatten() {
                    *n = (normal_matrix * *n).normalize_or_zero();
                }
            }
        }

        // Time range.
        let time_range = match s.time_range {
            None => TimeRange::FULL,
            Some([a, b]) if a.0 < b.0 => TimeRange { start: a.0, end: b.0 },
            Some(_) => return Err(self.invalid(format!("{key}.time_range"), "start must be before end")),
        };

        // Rigid motion.
        let placement = match &s.motion {
            None => Placement::World,
            Some(m) => {
                if m.keys.is_empty() {
                    return Err(self.invalid(format!("{key}.motion.keys"), "needs at least one key"));
                }
                let ks = format!("{key}.motion.keys");
                match m.interpolation {
                    Interpolation::Matrix => {
                        let keys = m
                            .keys
                            .iter()
                            .enumerate()
                            .map(|(k, t)| self.transform(t, &format!("{ks}[{k}]")))
                            .collect::<Result<Vec<_>, _>>()?;
                        Placement::Instance(InstanceMotion::Matrices(keys))
                    }
                    Interpolation::Quaternion => {
                        let keys = m
                            .keys
                            .iter()
                            .enumerate()
                            .map(|(k, t)| {
                                let key = format!("{ks}[{k}]");
                                let (tr, r, sc) = self.trs(t, &key)?;
                                Ok(QuatDecomposition::from_trs(tr, r, sc))
                            })
                            .collect::<Result<Vec<_>, SceneError>>()?;
                        Placement::Instance(InstanceMotion::Quaternions(keys))
                    }
                }
            }
        };
        let placement = match (&s.motion, placement) {
            (Some(m), Placement::Instance(keys)) if m.keys.iter().any(|k| k.time.is_some()) => {
                // Keys at given times: resampled onto uniform steps over the time range.
                let ks = format!("{key}.motion.keys");
                let mut times = Vec::new();
                for (k, t) in m.keys.iter().enumerate() {
                    let time = t.time.ok_or_else(|| {
                        self.invalid(format!("{ks}[{k}].time"), "give every key a time, or none")
                    })?;
                    if times.last().is_some_and(|&l| l >= time.0) {
                        return Err(
                            self.invalid(format!("{ks}[{k}].time"), "key times must strictly increase")
                        );
                    }
                    times.push(time.0);
                }
                Placement::Instance(InstanceMotion::from_timed_keys(&times, &keys, &time_range).0)
            }
            (_, p) => p,
        };

        // Deformation by vertex velocities.
        if let Some(v) = &s.velocity {
            let vel: Vec<Vec3> = match v {
                VelocitySpec::One(v) => vec![v.0],
                VelocitySpec::PerVertex(vs) => vs.iter().map(|v| v.0).collect(),
            };
            if mesh.steps() != 1 {
                return Err(self.invalid(format!("{key}.velocity"), "cannot be combined with time steps"));
            }
            if vel.len() != 1 && vel.len() != mesh.positions[0].len() {
                return Err(self.invalid(
                    format!("{key}.velocity"),
                    format!("one vector, or one per vertex ({} here)", mesh.positions[0].len()),
                ));
            }
            mesh.positions = crate::geometry::motion::velocity_steps(&mesh.positions[0], &vel, &time_range);
            if let Some(n) = &mut mesh.normals {
                if vel.len() == 1 {
                    n.push(n[0].clone());
                } else {
                    *n = mesh.positions.iter().map(|p| vertex_normals(p, &mesh.indices)).collect();
                }
            }
        }
        Ok((mesh, placement, time_range))
    }

    /// One non-shape light.
    fn light(&self, s: &LightSpec, key: &str) -> Result<Light, SceneError> {
        let need = |v: Option<format::V3>, name: &str| {
            v.map(|v| v.0).ok_or_else(|| self.invalid(format!("{key}.{name}"), "required for this light"))
        };
        let colour = |v: Vec3, name: &str| {
            if v.min_element() < 0.0 {
                Err(self.invalid(format!("{key}.{name}"), "must not be negative"))
            } else {
                Ok(v)
            }
        };
        let direction = |v: Vec3, name: &str| {
            v.try_normalize().ok_or_else(|| self.invalid(format!("{key}.{name}"), "must not be zero"))
        };
        let allowed: &[&str] = match s.kind {
            LightKind::Point => &["position", "intensity"],
            LightKind::Spot => &["position", "intensity", "to", "inner_angle", "outer_angle"],
            LightKind::Directional => &["direction", "irradiance"],
            LightKind::Sun => &["direction", "irradiance", "angle"],
            LightKind::Environment => &["radiance", "file"],
        };
        let given = [
            ("position", s.position.is_some()),
            ("intensity", s.intensity.is_some()),
            ("to", s.to.is_some()),
            ("inner_angle", s.inner_angle.is_some()),
            ("outer_angle", s.outer_angle.is_some()),
            ("direction", s.direction.is_some()),
            ("irradiance", s.irradiance.is_some()),
            ("angle", s.angle.is_some()),
            ("radiance", s.radiance.is_some()),
            ("file", s.file.is_some()),
        ];
        if let Some((k, _)) = given.iter().find(|(k, g)| *g && !allowed.contains(k)) {
            let kind = format!("{:?}", s.kind).to_lowercase();
            return Err(self.invalid(format!("{key}.{k}"), format!("not a key of a {kind} light")));
        }
        Ok(match s.kind {
            LightKind::Point | LightKind::Spot => {
                let position = need(s.position, "position")?;
                let intensity = colour(need(s.intensity, "intensity")?, "intensity")?;
                let cone = if s.kind == LightKind::Spot {
                    let axis = direction(need(s.to, "to")? - position, "to")?;
                    let outer = s.outer_angle.map_or(30.0, |a| a.0);
                    let inner = s.inner_angle.map_or(outer * 0.8, |a| a.0);
                    if !(0.0 < inner && inner <= outer && outer < 180.0) {
                        return Err(self.invalid(
                            format!("{key}.outer_angle"),
                            "need 0 < inner_angle ≤ outer_angle < 180 (degrees)",
                        ));
                    }
                    let (cos_inner, cos_outer) = (inner.to_radians().cos(), outer.to_radians().cos());
                    Some(SpotCone { axis, cos_inner, cos_outer })
                } else {
                    None
                };
                Light::Point(PointLight { position, intensity, cone })
            }
            LightKind::Directional | LightKind::Sun => {
                let travel = direction(need(s.direction, "direction")?, "direction")?;
                let irradiance = colour(need(s.irradiance, "irradiance")?, "irradiance")?;
                let half_angle = if s.kind == LightKind::Sun {
                    let a = s.angle.map_or(0.53, |a| a.0);
                    if !(a > 0.0 && a < 180.0) {
                        return Err(self.invalid(
                            format!("{key}.angle"),
                            "the apparent diameter must be in (0, 180) degrees",
                        ));
                    }
                    0.5 * a.to_radians()
                } else {
                    0.0
                };
                Light::Distant(DistantLight::new(-travel, irradiance, half_angle))
            }
            LightKind::Environment => {
                let scale = colour(s.radiance.map_or(Vec3::ONE, |v| v.0), "radiance")?;
                match &s.file {
                    None => Light::Environment(EnvironmentLight::constant(scale)),
                    Some(f) => {
                        let file = self.base.join(f);
                        self.loaded.borrow_mut().push(file.clone());
                        let image = crate::image_io::read_image(&file).map_err(|e| SceneError::Mesh {
                            path: self.path.into(),
                            key: format!("{key}.file"),
                            file: file.clone(),
                            message: e.to_string(),
                        })?;
                        let env = EnvironmentLight::from_image(&image, scale)
                            .map_err(|m| self.invalid(format!("{key}.file"), m))?;
                        Light::Environment(env)
                    }
                }
            }
        })
    }

    fn trs(&self, t: &TransformSpec, key: &str) -> Result<(Vec3, Quat, Vec3), SceneError> {
        let translate = t.translate.map(|v| v.0).unwrap_or(Vec3::ZERO);
        let rotate = match &t.rotate {
            None => Quat::IDENTITY,
            Some(r) => {
                let axis = r
                    .axis
                    .0
                    .try_normalize()
                    .ok_or_else(|| self.invalid(format!("{key}.rotate.axis"), "must not be zero"))?;
                Quat::from_axis_angle(axis, r.degrees.0.to_radians())
            }
        };
        let scale = match t.scale {
            None => Vec3::ONE,
            Some(ScaleSpec::Uniform(s)) => Vec3::splat(s.0),
            Some(ScaleSpec::Axes(v)) => v.0,
        };
        if scale.abs().min_element() < 1e-12 {
            return Err(self.invalid(format!("{key}.scale"), "must not be zero"));
        }
        Ok((translate, rotate, scale))
    }

    fn transform(&self, t: &TransformSpec, key: &str) -> Result<Affine3A, SceneError> {
        let (tr, r, s) = self.trs(t, key)?;
        Ok(Affine3A::from_scale_rotation_translation(s, r, tr))
    }
}

/// The radius of a sphere around all geometry (over all time steps), at least 1.
fn scene_radius(geometry: &Geometry) -> f32 {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for obj in &geometry.objects {
        let (mlo, mhi) = geometry.meshes[obj.mesh as usize].bounds();
        if !(mlo.is_finite() && mhi.is_finite()) {
            continue;
        }
        let (wlo, whi) = match &obj.placement {
            Placement::World => (mlo, mhi),
            Placement::Instance(m) => m.world_bounds(mlo, mhi),
        };
        lo = lo.min(wlo);
        hi = hi.max(whi);
    }
    if lo.is_finite() && hi.is_finite() {
        (0.5 * (hi - lo).length()).max(1.0)
    } else {
        1.0
    }
}
