//! Lights at infinity in one direction: a delta directional light, and a sun-like light with an
//! angular extent whose domain is the cone of directions it subtends (pbrt-v4 §12.4; the cone
//! warp is `sampling::warp::square_to_uniform_cone`). The sun's radiance is uniform over its
//! disk, so its irradiance at normal incidence is `E = π L sin²α` for half-angle `α`.

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::geometry::Frame;
use crate::sampling::warp::{square_to_uniform_cone, square_to_uniform_cone_pdf};

/// A distant light arriving from direction `to_light` (unit, pointing at the light).
#[derive(Clone, Debug)]
pub struct DistantLight {
    pub to_light: Vec3,
    /// `None`: a delta light of irradiance `irradiance`. `Some(cos α)`: a disk of half-angle α.
    pub cos_half_angle: Option<f32>,
    /// Irradiance at normal incidence (W/m² per channel).
    pub irradiance: Vec3,
    frame: Frame,
}

impl DistantLight {
    /// A distant light towards `to_light` with irradiance `irradiance` at normal incidence and
    /// half-angle `half_angle` radians (0 for a delta light).
    pub fn new(to_light: Vec3, irradiance: Vec3, half_angle: f32) -> DistantLight {
        let to_light = to_light.normalize();
        let cos_half_angle = (half_angle > 0.0).then(|| half_angle.cos());
        DistantLight { to_light, cos_half_angle, irradiance, frame: Frame::from_normal(to_light) }
    }

    /// Radiance within the disk: `E / (π sin²α)`.
    #[inline]
    pub fn radiance(&self) -> Vec3 {
        match self.cos_half_angle {
            None => self.irradiance,
            Some(c) => self.irradiance / (std::f32::consts::PI * (1.0 - c * c)),
        }
    }

    /// Samples a direction to the light (uniform over the cone).
    #[inline]
    pub fn sample(&self, u: Vec2) -> Option<LightSample> {
        match self.cos_half_angle {
            None => Some(LightSample {
                wi: self.to_light,
                dist: f32::INFINITY,
                radiance: self.irradiance,
                pdf: 1.0,
                delta: true,
                first_hit: None,
                own_primitive: None,
            }),
            Some(c) => {
                let local = square_to_uniform_cone(u, c);
                let pdf = square_to_uniform_cone_pdf(local, c);
                Some(LightSample {
                    wi: self.frame.to_world(local),
                    dist: f32::INFINITY,
                    radiance: self.radiance(),
                    pdf,
                    delta: false,
                    first_hit: None,
                    own_primitive: None,
                })
            }
        }
    }

    /// Solid-angle density of sampling `w`.
    #[inline]
    pub fn pdf(&self, w: Vec3) -> f32 {
        match self.cos_half_angle {
            None => 0.0,
            Some(c) => square_to_uniform_cone_pdf(self.frame.to_local(w), c),
        }
    }

    /// Radiance arriving along direction `w` (towards the light) from an escaped ray.
    #[inline]
    pub fn emitted(&self, w: Vec3) -> Vec3 {
        match self.cos_half_angle {
            Some(c) if w.dot(self.to_light) >= c => self.radiance(),
            _ => Vec3::ZERO,
        }
    }

    /// Power through a disk of the scene's radius, for light selection.
    pub fn power(&self, scene_radius: f32) -> f32 {
        std::f32::consts::PI * scene_radius * scene_radius * super::area::luminance(self.irradiance)
    }
}
