//! Scene files: TOML in, a backend-neutral [`Scene`] out (format in `docs/scene-format.md`).
//!
//! Loading validates everything a render relies on, so that bad input stops here with one
//! line naming the file, the line or key, and what to do — never a panic later.

pub mod format;
pub mod shapes;

use std::path::{Path, PathBuf};

use glam::{Affine3A, Quat, Vec3};
use thiserror::Error;

use crate::camera::{
    Aperture, ApertureShape, Camera, CameraKey, CameraMotion, Orthographic, Pinhole, ThinLens,
};
use crate::film::{Filter, FilterKind};
use crate::geometry::{
    Geometry, InstanceMotion, Object, Placement, QuatDecomposition, TimeRange, TriangleMesh,
};
use crate::light::{AreaLight, Light, LightSet};
use crate::material::{Bsdf, Diffuse, Material};
use crate::sampling::SamplerType;
use format::{
    CameraSpec, FilterSpec, Interpolation, ScaleSpec, SceneFile, ShapeKind, ShapeSpec, TransformSpec,
    VelocitySpec,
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
    #[error("{path}: {key}: cannot load mesh {file}: {message}")]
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
    Builder { path, base, text }.build(file)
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
            let key = format!("materials.{name}");
            if m.kind != "diffuse" {
                return Err(self.invalid(
                    format!("{key}.type"),
                    format!("unknown material '{}' (known: diffuse)", m.kind),
                ));
            }
            let albedo = m.albedo.0;
            if albedo.min_element() < 0.0 || albedo.max_element() > 1.0 {
                return Err(self.invalid(format!("{key}.albedo"), "each component must be in [0, 1]"));
            }
            let emission = m.emission.map(|e| e.0).unwrap_or(Vec3::ZERO);
            if emission.min_element() < 0.0 {
                return Err(self.invalid(format!("{key}.emission"), "must not be negative"));
            }
            materials.push(Material {
                bsdf: Bsdf::Diffuse(Diffuse { albedo }),
                emission,
                two_sided: m.two_sided,
            });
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

        // Lights: every emissive object.
        let mut lights = Vec::new();
        for (o, &m) in object_materials.iter().enumerate() {
            let mat = &materials[m as usize];
            if mat.is_emissive() {
                if let Some(l) = AreaLight::new(&geometry, o as u32, mat.emission, mat.two_sided) {
                    lights.push(Light::Area(l));
                }
            }
        }

        Ok(Scene {
            path: self.path.into(),
            geometry,
            materials,
            object_materials,
            object_names,
            lights: LightSet::new(lights),
            camera,
            film: FilmSettings { width, height, spp: file.film.spp, seed: file.film.seed, sampler },
            filter,
            max_depth: file.render.max_depth,
            shutter,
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
            ShapeKind::Obj => &["file", "files"],
        };
        let given = [
            ("vertices", s.vertices.is_some()),
            ("vertex_steps", s.vertex_steps.is_some()),
            ("center", s.center.is_some()),
            ("radius", s.radius.is_some()),
            ("subdivisions", s.subdivisions.is_some()),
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
            ShapeKind::Obj => {
                let files: Vec<&String> = match (&s.file, &s.files) {
                    (Some(f), None) => vec![f],
                    (None, Some(fs)) if !fs.is_empty() => fs.iter().collect(),
                    _ => return Err(self.invalid(key, "an obj shape needs exactly one of `file` or `files`")),
                };
                let mut steps = Vec::new();
                for (fi, f) in files.iter().enumerate() {
                    let file = self.base.join(f);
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
