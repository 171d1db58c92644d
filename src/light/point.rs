//! Point and spot lights: delta lights, sampled only by next-event estimation (pbrt-v4
//! §12.1). Their "radiance" in a sample is the irradiance-carrying term `I / d²`.

use glam::Vec3;

use super::LightSample;

/// An isotropic point light of intensity `intensity` (W/sr per channel), or a spot light when
/// `cone` is set.
#[derive(Clone, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    pub intensity: Vec3,
    pub cone: Option<SpotCone>,
}

/// A spot light's cone: full intensity within `cos_inner` of `axis`, a smooth falloff to zero
/// at `cos_outer` (smoothstep, as pbrt-v4's `SpotLight`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotCone {
    pub axis: Vec3,
    pub cos_inner: f32,
    pub cos_outer: f32,
}

impl SpotCone {
    /// The intensity factor towards `w` (unit, from the light).
    #[inline]
    pub fn falloff(&self, w: Vec3) -> f32 {
        let c = w.dot(self.axis);
        if c >= self.cos_inner {
            return 1.0;
        }
        if c <= self.cos_outer {
            return 0.0;
        }
        let t = (c - self.cos_outer) / (self.cos_inner - self.cos_outer);
        t * t * (3.0 - 2.0 * t)
    }
}

impl PointLight {
    /// The light as seen from `p`.
    #[inline]
    pub fn sample(&self, p: Vec3) -> Option<LightSample> {
        let to = self.position - p;
        let d2 = to.length_squared();
        if d2 <= 0.0 {
            return None;
        }
        let dist = d2.sqrt();
        let wi = to / dist;
        let f = self.cone.map_or(1.0, |c| c.falloff(-wi));
        if f == 0.0 {
            return None;
        }
        Some(LightSample {
            wi,
            dist,
            radiance: self.intensity * (f / d2),
            pdf: 1.0,
            delta: true,
            first_hit: None,
            own_primitive: None,
        })
    }

    /// Emitted power (luminance-weighted), for light selection.
    pub fn power(&self) -> f32 {
        let solid_angle = match self.cone {
            None => 4.0 * std::f32::consts::PI,
            Some(c) => 2.0 * std::f32::consts::PI * (1.0 - 0.5 * (c.cos_inner + c.cos_outer)),
        };
        solid_angle * super::area::luminance(self.intensity)
    }
}
