//! `[[shapes]]` → objects: each shape's mesh from the kind its `type` selects (tessellated by
//! [`crate::geometry::shapes`], or read by [`super::obj`] / [`super::ply`] / [`super::gltf`]) or its analytic sphere, disk or line, then its
//! placement and time range ([`super::motion`]).

use glam::{Affine3A, Vec3};

use super::format::{
    DiskSpec, Finite, GeometrySpec, GltfSpec, LineSpec, ShapeSpec, SphereSpec, VelocitySpec, V3,
};
use super::gltf::GltfMesh;
use super::gltf_animation::Window;
use super::{Builder, SceneError};
use crate::geometry::shapes;
use crate::geometry::{Disks, InstanceMotion, Placement, Segments, Spheres, TimeRange, TriangleMesh};
use crate::light::{is_rectangle, EmitterShape};
use crate::material::Material;

/// One object of a `gltf` shape ([`Builder::gltf_objects`]).
pub(super) struct GltfObject {
    pub mesh: TriangleMesh,
    /// The file's material, or `None`: the shape's `material`.
    pub material: Option<Material>,
    pub placement: Placement,
    pub time_range: TimeRange,
}

/// What a shape becomes: a triangle mesh, analytic spheres, capsule segments or analytic disks.
pub(super) enum Built {
    Mesh(TriangleMesh),
    Spheres(Spheres),
    Segments(Segments),
    Disks(Disks),
}

/// The centre and radius keys of an analytic sphere or disk.
struct Steps<'a> {
    center: Option<V3>,
    radius: Option<Finite>,
    center_steps: &'a Option<Vec<V3>>,
    radius_steps: &'a Option<Vec<Finite>>,
}

/// An analytic shape's `(centre, radius)` per time step, placement and time range.
struct StepsAndMotion {
    steps: Vec<(Vec3, f32)>,
    placement: Placement,
    time_range: TimeRange,
}

impl Builder<'_> {
    /// One shape's mesh or sphere (object space, static transform baked in), placement and
    /// time range.
    pub(super) fn shape(
        &self,
        s: &ShapeSpec,
        key: &str,
    ) -> Result<(Built, Placement, TimeRange), SceneError> {
        if let GeometrySpec::Sphere(sphere) = &s.geometry {
            let (spheres, placement, range) = self.analytic_sphere(s, sphere, key)?;
            return Ok((Built::Spheres(spheres), placement, range));
        }
        if let GeometrySpec::Line(line) = &s.geometry {
            let (segments, placement, range) = self.line(s, line, key)?;
            return Ok((Built::Segments(segments), placement, range));
        }
        if let GeometrySpec::Disk(disk) = &s.geometry {
            let (disks, placement, range) = self.analytic_disk(s, disk, key)?;
            return Ok((Built::Disks(disks), placement, range));
        }
        let (mesh, placement, range) = self.mesh_shape(s, key)?;
        Ok((Built::Mesh(mesh), placement, range))
    }

    /// The time range of shape `s`.
    fn time_range(&self, s: &ShapeSpec, key: &str) -> Result<TimeRange, SceneError> {
        match s.time_range {
            None => Ok(TimeRange::FULL),
            Some(r) => TimeRange::new(r.0[0].0, r.0[1].0)
                .map_err(|e| self.invalid(format!("{key}.time_range"), e.to_string())),
        }
    }

    /// An analytic `sphere`: a static transform that keeps it a sphere (translation, rotation,
    /// uniform scale) moves its centres and scales its radii; any other (non-uniform scale)
    /// makes a static sphere an instance (an ellipsoid). `center_steps` / `radius_steps` give
    /// time steps of a translating and scaling sphere, `velocity` (one vector) translates it
    /// over two; `motion` keys are instance keys, as for meshes.
    fn analytic_sphere(
        &self,
        s: &ShapeSpec,
        sphere: &SphereSpec,
        key: &str,
    ) -> Result<(Spheres, Placement, TimeRange), SceneError> {
        let StepsAndMotion { mut steps, mut placement, time_range } = self.centre_radius_steps(
            s,
            Steps {
                center: sphere.center,
                radius: sphere.radius,
                center_steps: &sphere.center_steps,
                radius_steps: &sphere.radius_steps,
            },
            "sphere",
            key,
        )?;
        if let Some((x, uniform)) = self.static_transform(s, key)? {
            let tkey = format!("{key}.transform");
            if let Some(k) = uniform {
                for (c, r) in &mut steps {
                    *c = x.transform_point3(*c);
                    *r *= k;
                }
            } else if placement == Placement::World && steps.len() == 1 && s.velocity.is_none() {
                // An ellipsoid: the unit sphere, placed by the transform.
                let (c, r) = steps[0];
                placement = Placement::Instance(Box::new(InstanceMotion::Static(
                    x * Affine3A::from_translation(c) * Affine3A::from_scale(Vec3::splat(r)),
                )));
                steps = vec![(Vec3::ZERO, 1.0)];
            } else {
                return Err(self.invalid(
                    tkey,
                    "a moving sphere takes a uniform scale only (use type = \"icosphere\" for a moving ellipsoid)",
                ));
            }
        }
        let spheres = Spheres { steps: steps.iter().map(|&(c, r)| vec![c.extend(r)]).collect() };
        Ok((spheres, placement, time_range))
    }

    /// An analytic `disk` (`geometry::disk`): centre, radius and normal, with time steps,
    /// velocity and motion keys as for [`Builder::analytic_sphere`]. A static transform that
    /// keeps it a disk (uniform scale) is baked into its centres, normal and radii; any other
    /// makes a static disk an instance (an ellipse).
    fn analytic_disk(
        &self,
        s: &ShapeSpec,
        disk: &DiskSpec,
        key: &str,
    ) -> Result<(Disks, Placement, TimeRange), SceneError> {
        let mut normal = disk
            .normal
            .map_or(Vec3::Y, |n| n.0)
            .try_normalize()
            .ok_or_else(|| self.invalid(format!("{key}.normal"), "must not be zero"))?;
        let StepsAndMotion { mut steps, mut placement, time_range } = self.centre_radius_steps(
            s,
            Steps {
                center: disk.center,
                radius: disk.radius,
                center_steps: &disk.center_steps,
                radius_steps: &disk.radius_steps,
            },
            "disk",
            key,
        )?;
        if let Some((x, uniform)) = self.static_transform(s, key)? {
            let tkey = format!("{key}.transform");
            if let Some(k) = uniform {
                for (c, r) in &mut steps {
                    *c = x.transform_point3(*c);
                    *r *= k;
                }
                // A similarity maps normals like vectors (up to scale).
                normal = (x.matrix3 * normal).normalize();
            } else if placement == Placement::World && steps.len() == 1 && s.velocity.is_none() {
                // An ellipse: the disk, placed by the transform.
                placement = Placement::Instance(Box::new(InstanceMotion::Static(x)));
            } else {
                return Err(self.invalid(
                    tkey,
                    "a moving disk takes a uniform scale only (use type = \"disk-mesh\" for a moving ellipse)",
                ));
            }
        }
        let disks =
            Disks { steps: steps.iter().map(|&(c, r)| vec![c.extend(r)]).collect(), normals: vec![normal] };
        Ok((disks, placement, time_range))
    }

    /// The checked static `transform` of an analytic sphere or disk, if it has one, with its
    /// uniform scale factor where it is a similarity (translation, rotation, uniform scale),
    /// which keeps a sphere a sphere and a disk a disk.
    fn static_transform(
        &self,
        s: &ShapeSpec,
        key: &str,
    ) -> Result<Option<(Affine3A, Option<f32>)>, SceneError> {
        let Some(t) = &s.transform else { return Ok(None) };
        let tkey = format!("{key}.transform");
        if t.time.is_some() {
            return Err(self.invalid(format!("{tkey}.time"), "only motion keys have times"));
        }
        let (_, _, scale) = self.trs(t, &tkey)?;
        let x = self.transform(t, &tkey)?;
        if x.matrix3.determinant().abs() < crate::geometry::MIN_INVERTIBLE_DETERMINANT {
            return Err(self.invalid(tkey, "the transform is singular (a zero scale?)"));
        }
        let uniform =
            (scale.x.abs() == scale.y.abs() && scale.y.abs() == scale.z.abs()).then_some(scale.x.abs());
        Ok(Some((x, uniform)))
    }

    /// The `(centre, radius)` time steps of an analytic sphere or disk (`center` /
    /// `center_steps`, `radius` / `radius_steps`, or one `velocity`), its time range and its
    /// rigid motion keys, checked; `what` names the shape in messages.
    fn centre_radius_steps(
        &self,
        s: &ShapeSpec,
        spec: Steps<'_>,
        what: &str,
        key: &str,
    ) -> Result<StepsAndMotion, SceneError> {
        let centre = spec.center.map_or(Vec3::ZERO, |c| c.0);
        let radius = spec.radius.map_or(1.0, |r| r.0);
        // (centre, radius) per time step, in the shape's own space.
        let mut steps: Vec<(Vec3, f32)> = match (spec.center_steps, spec.radius_steps) {
            (None, None) => vec![(centre, radius)],
            (c, r) => {
                if spec.center.is_some() && c.is_some() || spec.radius.is_some() && r.is_some() {
                    return Err(self.invalid(
                        key,
                        "give `center` or `center_steps`, and `radius` or `radius_steps`, not both",
                    ));
                }
                let n = c.as_ref().map_or(0, Vec::len).max(r.as_ref().map_or(0, Vec::len));
                if let (Some(c), Some(r)) = (c, r) {
                    if c.len() != r.len() {
                        return Err(self.invalid(
                            format!("{key}.radius_steps"),
                            format!("{} radii for {} centres: one per time step", r.len(), c.len()),
                        ));
                    }
                }
                if n == 0 {
                    return Err(self.invalid(key, "`center_steps` and `radius_steps` need at least one step"));
                }
                (0..n)
                    .map(|i| (c.as_ref().map_or(centre, |c| c[i].0), r.as_ref().map_or(radius, |r| r[i].0)))
                    .collect()
            }
        };
        if let Some(i) = steps.iter().position(|&(_, r)| r <= 0.0) {
            let k = if spec.radius_steps.is_some() {
                format!("{key}.radius_steps[{i}]")
            } else {
                format!("{key}.radius")
            };
            return Err(self.invalid(k, "must be positive"));
        }
        let time_range = self.time_range(s, key)?;
        let placement = match &s.motion {
            None => Placement::World,
            Some(m) => self.rigid_motion(m, &time_range, key)?,
        };
        if let Some(v) = &s.velocity {
            let VelocitySpec::One(v) = v else {
                return Err(
                    self.invalid(format!("{key}.velocity"), format!("a {what} takes one velocity vector"))
                );
            };
            if steps.len() != 1 {
                return Err(self.invalid(format!("{key}.velocity"), "cannot be combined with time steps"));
            }
            let (c, r) = steps[0];
            steps = crate::geometry::motion::velocity_steps(&[c], &[v.0], &time_range)
                .iter()
                .map(|p| (p[0], r))
                .collect();
        }
        Ok(StepsAndMotion { steps, placement, time_range })
    }

    /// A `line`: capsule segments (`geometry::segment`), static, placed by a `transform` of
    /// uniform scale (translations, rotations) baked into the ends; motion keys make it an
    /// instance as for meshes.
    fn line(
        &self,
        s: &ShapeSpec,
        line: &LineSpec,
        key: &str,
    ) -> Result<(Segments, Placement, TimeRange), SceneError> {
        let ends: Vec<(Vec3, Vec3, String)> = match (&line.from, &line.to, &line.segments) {
            (Some(a), Some(b), None) => vec![(a.0, b.0, format!("{key}.to"))],
            (None, None, Some(list)) if !list.is_empty() => list
                .iter()
                .enumerate()
                .map(|(i, [a, b])| (a.0, b.0, format!("{key}.segments[{i}]")))
                .collect(),
            _ => return Err(self.invalid(key, "a line needs `from` and `to`, or a non-empty `segments`")),
        };
        let mut radius = line.radius.map_or(0.01, |r| r.0);
        if radius <= 0.0 {
            return Err(self.invalid(format!("{key}.radius"), "must be positive"));
        }
        if let Some(m) = &line.sampling {
            m.parse::<crate::light::LineSampling>()
                .map_err(|e| self.invalid(format!("{key}.sampling"), e))?;
        }
        if s.velocity.is_some() {
            return Err(self.invalid(format!("{key}.velocity"), "a line does not deform (use `motion` keys)"));
        }
        let mut x = Affine3A::IDENTITY;
        if let Some(t) = &s.transform {
            let tkey = format!("{key}.transform");
            if t.time.is_some() {
                return Err(self.invalid(format!("{tkey}.time"), "only motion keys have times"));
            }
            let (_, _, scale) = self.trs(t, &tkey)?;
            if !(scale.x.abs() == scale.y.abs() && scale.y.abs() == scale.z.abs() && scale.x != 0.0) {
                return Err(self.invalid(tkey, "a line takes a uniform, non-zero scale only"));
            }
            x = self.transform(t, &tkey)?;
            radius *= scale.x.abs();
        }
        let mut list = Vec::with_capacity(ends.len());
        for (a, b, k) in ends {
            let (a, b) = (x.transform_point3(a), x.transform_point3(b));
            if (b - a).length().is_nan() || (b - a).length() <= 0.0 {
                return Err(self.invalid(k, "the segment has zero length"));
            }
            list.push((a, b, radius));
        }
        let time_range = self.time_range(s, key)?;
        let placement = match &s.motion {
            None => Placement::World,
            Some(m) => self.rigid_motion(m, &time_range, key)?,
        };
        Ok((Segments::new(&list), placement, time_range))
    }

    /// One mesh shape's mesh (object space, static transform baked in), placement and time range.
    fn mesh_shape(
        &self,
        s: &ShapeSpec,
        key: &str,
    ) -> Result<(TriangleMesh, Placement, TimeRange), SceneError> {
        let mesh = self.geometry(&s.geometry, key)?;
        self.place_mesh(s, mesh, key)
    }

    /// The objects of a `gltf` shape: with `own_materials` (no `material` key) one per material
    /// of the file ([`super::gltf::load_gltf_with_materials`]), else one for all of it, with
    /// `None` for its material (the shape's). The nodes that are still over the frame window
    /// are one mesh placed as a mesh shape would be (`transform`, `motion`, `velocity`); each
    /// animated node is its own object(s), an instance whose motion keys are the node's world
    /// transform over the window ([`super::gltf_animation`]) after the shape's `transform`.
    /// Also the file's warnings.
    pub(super) fn gltf_objects(
        &self,
        s: &ShapeSpec,
        key: &str,
        own_materials: bool,
    ) -> Result<(Vec<GltfObject>, Vec<String>), SceneError> {
        let GeometrySpec::Gltf(g) = &s.geometry else { unreachable!("called for gltf shapes") };
        let window = self.gltf_window(g.window_keys(), key)?.with_animation(g.animation.as_deref());
        let range = self.time_range(s, key)?;
        let loaded = self.gltf_file(g, key, own_materials, &window, &range)?;
        let mut out = Vec::new();
        let first_moving = loaded.animated.first().map(|a| (a.node, "moves"));
        if let Some((node, how)) = first_moving.or(loaded.deformed.first().map(|d| (d.node, "deforms"))) {
            let why = |k: &str| {
                self.invalid(
                    format!("{key}.{k}"),
                    format!("cannot be combined with the file's animation (nodes[{node}] {how})"),
                )
            };
            if s.motion.is_some() {
                return Err(why("motion"));
            }
            if s.velocity.is_some() {
                return Err(why("velocity"));
            }
        }
        let shape_transform = match &s.transform {
            Some(t) => self.transform(t, &format!("{key}.transform"))?,
            None => Affine3A::IDENTITY,
        };
        // One mesh's objects: one per material it uses (split_by_material leaves out the ones
        // its triangles do not use), or itself with the shape's material.
        let objects = |mesh: TriangleMesh, groups: &[u32], placement: Placement, time_range: TimeRange| {
            if !own_materials {
                return vec![GltfObject { mesh, material: None, placement, time_range }];
            }
            let parts =
                super::gltf::split_by_material(&mesh, groups, loaded.materials.clone(), &loaded.alpha_masks);
            parts
                .into_iter()
                .map(|(mesh, m)| GltfObject {
                    mesh,
                    material: Some(m),
                    placement: placement.clone(),
                    time_range,
                })
                .collect::<Vec<_>>()
        };
        let mut moving = Vec::new();
        for node in loaded.animated {
            let keys = node
                .keys
                .iter()
                .map(|k| {
                    super::gltf_animation::decompose(
                        &(glam::Mat4::from(shape_transform) * glam::Mat4::from(k.to_affine())),
                    )
                })
                .collect();
            let placement = Placement::Instance(Box::new(InstanceMotion::Quaternions(
                super::gltf_animation::continuous(keys),
            )));
            moving.extend(objects(node.mesh, &node.triangle_materials, placement, range));
        }
        if !loaded.mesh.indices.is_empty() {
            let (mesh, placement, time_range) = self.place_mesh(s, loaded.mesh, key)?;
            out.extend(objects(mesh, &loaded.triangle_materials, placement, time_range));
        }
        // Deforming nodes: world-space vertex steps, placed as the still mesh (the shape's
        // `transform` baked into every step).
        for node in loaded.deformed {
            let (mesh, placement, time_range) = self.place_mesh(s, node.mesh, key)?;
            moving.extend(objects(mesh, &node.triangle_materials, placement, time_range));
        }
        out.extend(moving);
        Ok((out, loaded.warnings))
    }

    /// The frame window of a `gltf` shape's or camera's keys `[time, frame, fps,
    /// shutter_frames, shutter_seconds]` (docs/gltf.md, "Animation"), an error naming `key.k`.
    pub(super) fn gltf_window(
        &self,
        keys: [Option<super::format::Finite>; 5],
        key: &str,
    ) -> Result<Window, SceneError> {
        let [time, frame, fps, shutter_frames, shutter_seconds] = keys.map(|x| x.map(|x| x.0 as f64));
        Window::from_keys(time, frame, fps, shutter_frames, shutter_seconds)
            .map_err(|(k, message)| self.invalid(format!("{key}.{k}"), message))
    }

    /// A glTF file's mesh (and, with `materials`, its materials) over `window` and `range`,
    /// its files recorded.
    fn gltf_file(
        &self,
        g: &GltfSpec,
        key: &str,
        materials: bool,
        window: &Window,
        range: &TimeRange,
    ) -> Result<GltfMesh, SceneError> {
        let file = self.base.join(&g.file);
        self.loaded.borrow_mut().push(file.clone());
        let g = super::gltf::load_gltf_at(&file, materials, window, range).map_err(|source| {
            SceneError::Mesh {
                path: self.path.into(),
                key: format!("{key}.file"),
                file: file.clone(),
                source: source.into(),
            }
        })?;
        self.loaded.borrow_mut().extend(g.files.iter().cloned());
        Ok(g)
    }

    /// A shape's mesh with its static transform baked in, its placement and time range.
    fn place_mesh(
        &self,
        s: &ShapeSpec,
        mut mesh: TriangleMesh,
        key: &str,
    ) -> Result<(TriangleMesh, Placement, TimeRange), SceneError> {
        if let Some(t) = &s.transform {
            self.bake_transform(&mut mesh, t, key)?;
        }
        let time_range = self.time_range(s, key)?;
        let placement = match &s.motion {
            None => Placement::World,
            Some(m) => self.rigid_motion(m, &time_range, key)?,
        };
        if let Some(v) = &s.velocity {
            self.deform(&mut mesh, v, &time_range, key)?;
        }
        Ok((mesh, placement, time_range))
    }

    /// The shape's own mesh, in object space.
    fn geometry(&self, g: &GeometrySpec, key: &str) -> Result<TriangleMesh, SceneError> {
        Ok(match g {
            GeometrySpec::Quad(s) => {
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
            GeometrySpec::Gltf(_) => unreachable!("gltf shapes are built by gltf_objects"),
            GeometrySpec::Box(_) => shapes::unit_box(),
            GeometrySpec::Sphere(_) => unreachable!("analytic spheres are built by analytic_sphere"),
            GeometrySpec::Line(_) => unreachable!("lines are built by line"),
            GeometrySpec::Icosphere(s) => {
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
            GeometrySpec::Disk(_) => unreachable!("analytic disks are built by analytic_disk"),
            GeometrySpec::DiskMesh(s) => {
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
            GeometrySpec::Tube(s) => {
                let (from, to) = (s.from, s.to);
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
            GeometrySpec::Obj(s) | GeometrySpec::Ply(s) => {
                let kind = if matches!(g, GeometrySpec::Obj(_)) { "obj" } else { "ply" };
                let files: Vec<(String, &String)> = match (&s.file, &s.files) {
                    (Some(f), None) => vec![(format!("{key}.file"), f)],
                    (None, Some(fs)) if !fs.is_empty() => {
                        fs.iter().enumerate().map(|(i, f)| (format!("{key}.files[{i}]"), f)).collect()
                    }
                    _ => {
                        return Err(self
                            .invalid(key, format!("a {kind} shape needs exactly one of `file` or `files`")))
                    }
                };
                if kind == "obj" {
                    self.mesh_steps(&files, super::obj::load_obj)?
                } else {
                    self.mesh_steps(&files, super::ply::load_ply)?
                }
            }
        })
    }

    /// What shape `s` (already made into `built` and `placement`) is as an emitter, for light
    /// sampling: from its type and placement, so the light never has to guess it from vertices.
    /// (Analytic spheres and disks are sampled as such whatever this says.)
    pub(super) fn emitter_shape(
        &self,
        s: &ShapeSpec,
        built: &Built,
        placement: &Placement,
        key: &str,
    ) -> Result<EmitterShape, SceneError> {
        let mesh = match built {
            Built::Mesh(m) => m,
            Built::Spheres(_) | Built::Disks(_) => return Ok(EmitterShape::Mesh),
            Built::Segments(_) => {
                let GeometrySpec::Line(line) = &s.geometry else { unreachable!("segments come from lines") };
                let sampling = line.sampling.as_deref().map(|m| m.parse().expect("checked by line()"));
                return Ok(EmitterShape::Line(sampling));
            }
        };
        // Whether the instance motion keeps right angles at every time.
        let rigid = match placement {
            Placement::World => true,
            Placement::Instance(motion) => match &**motion {
                InstanceMotion::Quaternions(keys) => keys.iter().all(|k| k.is_similarity()),
                InstanceMotion::Static(_) | InstanceMotion::Matrices(_) => false,
            },
        };
        Ok(match &s.geometry {
            // The corners after the static transform, so a shearing transform is seen.
            GeometrySpec::Quad(_) => {
                let v = &mesh.positions;
                let rectangle = v.len() == 1 && is_rectangle([v[0][0], v[0][1], v[0][2], v[0][3]]);
                if rectangle && rigid {
                    EmitterShape::Rectangle
                } else {
                    EmitterShape::Mesh
                }
            }
            GeometrySpec::Sphere(_) | GeometrySpec::Line(_) | GeometrySpec::Disk(_) => EmitterShape::Mesh,
            GeometrySpec::Icosphere(sphere) => {
                let mut centre = sphere.center.map_or(Vec3::ZERO, |c| c.0);
                let mut radius = sphere.radius.map_or(1.0, |r| r.0);
                let mut uniform = true;
                if let Some(t) = &s.transform {
                    let tkey = format!("{key}.transform");
                    let (_, _, scale) = self.trs(t, &tkey)?;
                    uniform = scale.x == scale.y && scale.y == scale.z;
                    centre = self.transform(t, &tkey)?.transform_point3(centre);
                    radius *= scale.x.abs();
                }
                if uniform && *placement == Placement::World && mesh.steps() == 1 {
                    EmitterShape::Sphere { centre, radius }
                } else {
                    EmitterShape::Mesh
                }
            }
            GeometrySpec::DiskMesh(_) => EmitterShape::Disk,
            GeometrySpec::Tube(_) => EmitterShape::Tube,
            GeometrySpec::Box(_) | GeometrySpec::Obj(_) | GeometrySpec::Ply(_) | GeometrySpec::Gltf(_) => {
                EmitterShape::Mesh
            }
        })
    }
}
