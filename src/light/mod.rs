//! Lights and light selection (pbrt-v4 ch. 12). The closed set of light types is an enum;
//! [`LightSet`] picks one light per shading point with probability proportional to power.

pub mod area;

use glam::Vec3;

pub use area::{AreaLight, LightSampling};

/// A light sample seen from a reference point: the point on the light, its normal, the
/// radiance it sends towards the reference point, and the pdf of the sample in solid angle
/// at the reference point (including the light-selection probability).
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    pub p: Vec3,
    pub n: Vec3,
    pub radiance: Vec3,
    pub pdf: f32,
}

/// The closed set of lights.
#[derive(Clone, Debug)]
pub enum Light {
    Area(AreaLight),
}

impl Light {
    /// Total emitted power (a luminance-like scalar, for light selection).
    pub fn power(&self) -> f32 {
        match self {
            Light::Area(a) => a.power(),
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
}

impl LightSet {
    /// Lights chosen with probability proportional to their power; `objects` is the scene's
    /// object count (for [`LightSet::light_of`]).
    pub fn new(lights: Vec<Light>, objects: usize) -> LightSet {
        let mut of_object = vec![None; objects];
        for (i, l) in lights.iter().enumerate() {
            let Light::Area(a) = l;
            if let Some(slot) = of_object.get_mut(a.object as usize) {
                *slot = Some(i as u32);
            }
        }
        let powers: Vec<f32> = lights.iter().map(|l| l.power().max(0.0)).collect();
        let total: f32 = powers.iter().sum();
        let probabilities: Vec<f32> = if total > 0.0 {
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
        LightSet { lights, probabilities, cdf, of_object }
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
