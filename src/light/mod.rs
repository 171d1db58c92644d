//! Lights and light selection (pbrt-v4 ch. 12). The closed set of light types is an enum;
//! [`LightSet`] picks one light per shading point with probability proportional to power.
//!
//! | light | domain of its integral | sampling |
//! |---|---|---|
//! | [`AreaLight`] (emissive quads, boxes, spheres, meshes) | surface area | by area, or by solid angle (spherical rectangle / triangles) |
//! | [`LineLight`] (emissive capsule segments: thin cylinders) | the line | uniform by length, or uniform in the subtended angle |
//! | [`PointLight`] (point, spot) | a point (delta) | deterministic |
//! | [`DistantLight`] (delta directional, or a sun of angular extent) | a direction, or a cone of directions | deterministic, or uniform in the cone |
//! | [`EnvironmentLight`] (constant or HDR lat-long) | the sphere of directions | uniform, or by the image's 2D distribution |

pub mod area;
pub mod directional;
pub mod environment;
pub mod line;
pub mod point;

use glam::{Vec2, Vec3};

pub use area::{is_rectangle, keeps_spheres, AreaLight, EmitterShape, LightSampling, UnknownLightSampling};
pub use directional::DistantLight;
pub use environment::{EnvironmentError, EnvironmentLight};
pub use line::{LineLight, LineSampling};
pub use point::{PointLight, SpotCone};

use crate::geometry::Geometry;

/// A light sample seen from a reference point: the direction to the light, the distance to the
/// sampled point (∞ for lights at infinity), the radiance arriving along it, and the pdf in
/// solid angle (without the light-selection probability). For delta lights `pdf` is 1 and
/// `radiance` is the arriving irradiance-carrying term (e.g. `I/d²`).
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub wi: Vec3,
    pub dist: f32,
    pub radiance: Vec3,
    pub pdf: f32,
    pub delta: bool,
    /// When set, the sample is a direction only: it sees the light if the first surface along
    /// `wi` is this object (on its emitting side), and the radiance is then that surface's.
    pub first_hit: Option<u32>,
    /// When set, the sampled point lies on this `(object, primitive)`, a convex primitive
    /// that cannot hide its own front-facing point: the shadow ray (up to `dist`) is traced for
    /// its first hit, and the point counts as visible when there is none or it is this
    /// primitive. Line lights use it: Embree's round-curve hits on thin capsules lie up to
    /// ~5·10⁻⁴ off along grazing rays (measured), so a shadow ray that stops just short of the
    /// exact point would often hit the light itself.
    pub own_primitive: Option<(u32, u32)>,
}

/// The closed set of lights.
#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
    Line(LineLight),
    Point(PointLight),
    Distant(DistantLight),
    Environment(EnvironmentLight),
}

impl Light {
    /// Emitted power (a luminance-like scalar, for light selection); lights at infinity use
    /// the scene's bounding radius.
    pub fn power(&self, scene_radius: f32) -> f32 {
        match self {
            Light::Area(a) => a.power(),
            Light::Line(l) => l.power(),
            Light::Point(p) => p.power(),
            Light::Distant(d) => d.power(scene_radius),
            Light::Environment(e) => e.power(scene_radius),
        }
    }

    /// Whether the light is a delta light, which no ray can hit and only light sampling finds.
    pub fn is_delta(&self) -> bool {
        match self {
            Light::Point(_) => true,
            Light::Distant(d) => d.cos_half_angle.is_none(),
            Light::Area(_) | Light::Line(_) | Light::Environment(_) => false,
        }
    }

    /// Whether the light is at infinity (found by rays that escape the scene).
    pub fn is_infinite(&self) -> bool {
        matches!(self, Light::Distant(_) | Light::Environment(_))
    }

    /// Samples the light from `p` at `time` (`strategy` matters for area and line lights only).
    #[inline]
    pub fn sample(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        strategy: LightSampling,
        u_tri: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        match self {
            Light::Area(a) => a.sample(geometry, p, time, strategy, u_tri, u),
            Light::Line(l) => l.sample(geometry, p, time, strategy, u_tri, u),
            Light::Point(l) => l.sample(p),
            Light::Distant(d) => d.sample(u),
            Light::Environment(e) => e.sample(u),
        }
    }

    /// For a light at infinity: the radiance arriving along `w` and the solid-angle density of
    /// sampling `w`.
    #[inline]
    pub fn infinite_emission(&self, w: Vec3) -> (Vec3, f32) {
        match self {
            Light::Distant(d) => (d.emitted(w), d.pdf(w)),
            Light::Environment(e) => (e.emitted(w), e.pdf(w)),
            _ => (Vec3::ZERO, 0.0),
        }
    }
}

/// All lights of a scene and a discrete distribution to choose among them.
#[derive(Clone, Debug, Default)]
pub struct LightSet {
    pub lights: Vec<Light>,
    /// Probability of choosing each light.
    pub probabilities: Vec<f32>,
    cdf: Vec<f32>,
    /// The light index of each emissive object (by object index).
    of_object: Vec<Option<u32>>,
    /// Indices of the lights at infinity.
    pub infinite: Vec<usize>,
}

impl LightSet {
    /// Lights chosen with probability proportional to their power; `objects` is the scene's
    /// object count (for [`LightSet::light_of`]), `scene_radius` sizes lights at infinity.
    pub fn new(lights: Vec<Light>, objects: usize, scene_radius: f32) -> LightSet {
        LightSet::with_selection(lights, objects, scene_radius, true)
    }

    /// As [`LightSet::new`], choosing by power or (`by_power = false`) uniformly.
    pub fn with_selection(lights: Vec<Light>, objects: usize, scene_radius: f32, by_power: bool) -> LightSet {
        let mut of_object = vec![None; objects];
        for (i, l) in lights.iter().enumerate() {
            let object = match l {
                Light::Area(a) => a.object,
                Light::Line(l) => l.object,
                _ => continue,
            };
            if let Some(slot) = of_object.get_mut(object as usize) {
                *slot = Some(i as u32);
            }
        }
        let infinite = lights.iter().enumerate().filter(|(_, l)| l.is_infinite()).map(|(i, _)| i).collect();
        let powers: Vec<f32> =
            lights.iter().map(|l| if by_power { l.power(scene_radius).max(0.0) } else { 1.0 }).collect();
        let total: f32 = powers.iter().sum();
        let probabilities: Vec<f32> = if total > 0.0 && total.is_finite() {
            powers.iter().map(|p| p / total).collect()
        } else {
            vec![1.0 / lights.len().max(1) as f32; lights.len()]
        };
        let mut acc = 0.0;
        let mut cdf: Vec<f32> = probabilities
            .iter()
            .map(|p| {
                acc += p;
                acc
            })
            .collect();
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        LightSet { lights, probabilities, cdf, of_object, infinite }
    }

    /// The light that `object` is, if it emits.
    #[inline]
    pub fn light_of(&self, object: u32) -> Option<usize> {
        self.of_object.get(object as usize).copied().flatten().map(|i| i as usize)
    }

    /// Whether there is nothing to sample.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// Picks a light with `u` in [0, 1): its index, its probability, and `u` remapped to
    /// [0, 1) within the chosen light's interval, so it can be used again (pbrt-v4 §A.1).
    #[inline]
    pub fn choose(&self, u: f32) -> Option<(usize, f32, f32)> {
        if self.lights.is_empty() {
            return None;
        }
        let i = self.cdf.partition_point(|&c| c <= u).min(self.lights.len() - 1);
        let p = self.probabilities[i];
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let remapped = if p > 0.0 { ((u - lo) / p).clamp(0.0, 1.0 - f32::EPSILON) } else { 0.0 };
        Some((i, p, remapped))
    }
}
