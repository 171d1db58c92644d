//! `[[lights]]` → [`Light`]s that are not shapes (point, spot, directional, sun,
//! environment; `docs/light-transport.md`; a glTF file's `KHR_lights_punctual` lights), and the scene radius the light set needs for
//! distant lights.

use glam::Vec3;

use super::format::{GltfLightSpec, LightKind, LightSpec};
use super::gltf::GltfLight;
use super::{Builder, SceneError};
use crate::geometry::Geometry;
use crate::light::{DistantLight, EnvironmentLight, Light, PointLight, SpotCone};

impl Builder<'_> {
    /// One non-shape light.
    pub(super) fn light(&self, s: &LightSpec, key: &str) -> Result<Light, SceneError> {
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
        Ok(match &s.kind {
            LightKind::Point(p) => {
                let intensity = colour(p.intensity.0, "intensity")?;
                Light::Point(PointLight { position: p.position.0, intensity, cone: None })
            }
            LightKind::Spot(p) => {
                let position = p.position.0;
                let intensity = colour(p.intensity.0, "intensity")?;
                let axis = direction(p.to.0 - position, "to")?;
                let outer = p.outer_angle.map_or(30.0, |a| a.0);
                let inner = p.inner_angle.map_or(outer * 0.8, |a| a.0);
                if !(0.0 < inner && inner <= outer && outer < 180.0) {
                    return Err(self.invalid(
                        format!("{key}.outer_angle"),
                        "need 0 < inner_angle ≤ outer_angle < 180 (degrees)",
                    ));
                }
                let (cos_inner, cos_outer) = (inner.to_radians().cos(), outer.to_radians().cos());
                Light::Point(PointLight {
                    position,
                    intensity,
                    cone: Some(SpotCone { axis, cos_inner, cos_outer }),
                })
            }
            LightKind::Directional(d) => {
                let travel = direction(d.direction.0, "direction")?;
                let irradiance = colour(d.irradiance.0, "irradiance")?;
                Light::Distant(DistantLight::new(-travel, irradiance, 0.0))
            }
            LightKind::Sun(d) => {
                let travel = direction(d.direction.0, "direction")?;
                let irradiance = colour(d.irradiance.0, "irradiance")?;
                let a = d.angle.map_or(0.53, |a| a.0);
                if !(a > 0.0 && a < 180.0) {
                    return Err(self.invalid(
                        format!("{key}.angle"),
                        "the apparent diameter must be in (0, 180) degrees",
                    ));
                }
                Light::Distant(DistantLight::new(-travel, irradiance, 0.5 * a.to_radians()))
            }
            LightKind::Gltf(_) => unreachable!("gltf light files are read by gltf_lights"),
            LightKind::Environment(e) => {
                let scale = colour(e.radiance.map_or(Vec3::ONE, |v| v.0), "radiance")?;
                match &e.file {
                    None => Light::Environment(EnvironmentLight::constant(scale)),
                    Some(f) => {
                        let file = self.base.join(f);
                        self.loaded.borrow_mut().push(file.clone());
                        let image = crate::image_io::read_image(&file)
                            .map_err(|e| self.image_error(format!("{key}.file"), &file, &e))?;
                        let env = EnvironmentLight::from_image(&image, scale)
                            .map_err(|m| self.invalid(format!("{key}.file"), m.to_string()))?;
                        Light::Environment(env)
                    }
                }
            }
        })
    }
}

impl Builder<'_> {
    /// `type = "gltf"`: the `KHR_lights_punctual` lights of a glTF file (units converted in
    /// [`super::gltf::load_gltf_lights`]).
    pub(super) fn gltf_lights(&self, g: &GltfLightSpec, key: &str) -> Result<Vec<Light>, SceneError> {
        let file = self.base.join(&g.file);
        self.loaded.borrow_mut().push(file.clone());
        let window = self.gltf_window(g.window_keys(), key)?.with_animation(g.animation.as_deref());
        let lights = super::gltf::load_gltf_lights_at(&file, &window).map_err(|source| SceneError::Mesh {
            path: self.path.into(),
            key: format!("{key}.file"),
            file: file.clone(),
            source: source.into(),
        })?;
        Ok(lights
            .into_iter()
            .map(|l| match l {
                GltfLight::Point { position, intensity } => {
                    Light::Point(PointLight { position, intensity, cone: None })
                }
                GltfLight::Spot { position, axis, intensity, inner, outer } => Light::Point(PointLight {
                    position,
                    intensity,
                    cone: Some(SpotCone { axis, cos_inner: inner.cos(), cos_outer: outer.cos() }),
                }),
                GltfLight::Directional { travel, irradiance } => {
                    Light::Distant(DistantLight::new(-travel, irradiance, 0.0))
                }
            })
            .collect())
    }
}

/// The radius of a sphere around all geometry (over all time steps), at least 1.
pub(super) fn scene_radius(geometry: &Geometry) -> f32 {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for (i, obj) in geometry.objects.iter().enumerate() {
        let (mlo, mhi) = geometry.shape_bounds(obj.shape);
        if !(mlo.is_finite() && mhi.is_finite()) {
            continue;
        }
        let (wlo, whi) = geometry.object_bounds(i as u32);
        lo = lo.min(wlo);
        hi = hi.max(whi);
    }
    if lo.is_finite() && hi.is_finite() {
        (0.5 * (hi - lo).length()).max(1.0)
    } else {
        1.0
    }
}
