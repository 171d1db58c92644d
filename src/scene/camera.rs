//! `[camera]` → [`Camera`]: the frame (fixed, or keyed over time) and the projection its
//! `type` selects (pinhole, thin lens, orthographic; `docs/camera.md`), or a glTF file's
//! camera ([`super::gltf`]).

use glam::Vec3;

use super::format::{CameraSpec, Finite, GltfCameraSpec, Projection};
use super::gltf::GltfProjection;
use super::{Builder, SceneError};
use crate::camera::{
    Aperture, ApertureShape, Camera, CameraKey, CameraMotion, Orthographic, Pinhole, ThinLens,
};
use crate::geometry::TimeRange;

impl Builder<'_> {
    /// The `[camera]` section.
    pub(super) fn camera(&self, c: &CameraSpec, width: u32, height: u32) -> Result<Camera, SceneError> {
        if let Projection::Gltf(g) = &c.projection {
            return self.gltf_camera(c, g, width, height);
        }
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
        let pinhole = |fov: Finite| {
            Pinhole::new(motion.clone(), fov.0, width, height).ok_or_else(|| {
                if fov.0 == 180.0 {
                    // E.g. 179.9999999: inside (0, 180), but 180 as the renderer's f32.
                    let largest = f32::from_bits(180f32.to_bits() - 1);
                    self.invalid(
                        "camera.fov",
                        format!(
                            "rounds to 180 degrees as a 32-bit float; the largest field of view is {largest}"
                        ),
                    )
                } else {
                    self.invalid("camera.fov", format!("{} is not in (0, 180) degrees", fov.0))
                }
            })
        };
        match &c.projection {
            Projection::Pinhole(p) => Ok(Camera::Pinhole(pinhole(p.fov)?)),
            Projection::Orthographic(o) => Orthographic::new(motion, o.height.0, width, height)
                .map(Camera::Orthographic)
                .ok_or_else(|| self.invalid("camera.height", "must be positive")),
            Projection::Gltf(_) => unreachable!("handled by gltf_camera"),
            Projection::ThinLens(t) => {
                let radius = match (t.aperture_radius, t.f_number, t.focal_length) {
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
                let focus_distance = match (t.focus_distance, t.focus_point) {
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
                let shape = match t.blades.unwrap_or(0) {
                    0 => ApertureShape::Circle,
                    n if n >= 3 => ApertureShape::Polygon {
                        blades: n,
                        rotation: t.blade_rotation.map(|r| r.0).unwrap_or(0.0).to_radians(),
                    },
                    _ => return Err(self.invalid("camera.blades", "0 (a circle) or at least 3")),
                };
                ThinLens::new(pinhole(t.fov)?, Aperture { radius, shape }, focus_distance)
                    .map(Camera::ThinLens)
                    .ok_or_else(|| self.invalid("camera", "invalid thin lens"))
            }
        }
    }

    /// `type = "gltf"`: the camera of a glTF file, placed by its node, moving over the shutter
    /// where the file's animations move the node over the camera's frame window.
    fn gltf_camera(
        &self,
        c: &CameraSpec,
        g: &GltfCameraSpec,
        width: u32,
        height: u32,
    ) -> Result<Camera, SceneError> {
        if c.from.is_some() || c.to.is_some() || c.keys.is_some() {
            return Err(
                self.invalid("camera", "a glTF camera is placed by its node: no `from`, `to` or `keys`")
            );
        }
        let window = self.gltf_window(g.window_keys(), "camera")?.with_animation(g.animation.as_deref());
        let file = self.base.join(&g.file);
        self.loaded.borrow_mut().push(file.clone());
        let (name, index) = (g.name.as_deref(), g.index.map(|i| i as usize));
        // The camera's keys span Strata's whole frame; `render.shutter` selects part of it.
        let cam = super::gltf::load_gltf_camera_at(&file, name, index, &window, &TimeRange::FULL).map_err(
            |source| SceneError::Mesh {
                path: self.path.into(),
                key: "camera.file".into(),
                file: file.clone(),
                source: source.into(),
            },
        )?;
        self.loaded.borrow_mut().extend(cam.files.iter().cloned());
        let motion = match cam.keys.as_slice() {
            [key] => CameraMotion::fixed(*key),
            _ => CameraMotion::keyed(cam.keys)
                .ok_or_else(|| self.invalid("camera.file", "the glTF camera's keys are not in time order"))?,
        };
        match cam.projection {
            GltfProjection::Perspective { yfov_degrees } => Pinhole::new(motion, yfov_degrees, width, height)
                .map(Camera::Pinhole)
                .ok_or_else(|| self.invalid("camera.file", "the glTF camera's yfov is not usable")),
            GltfProjection::Orthographic { height: h } => Orthographic::new(motion, h, width, height)
                .map(Camera::Orthographic)
                .ok_or_else(|| self.invalid("camera.file", "the glTF camera's ymag is not usable")),
        }
    }
}
