//! The environment light: radiance arriving from every direction at infinity, constant or from
//! a lat-long HDR image (read through OpenImageIO), importance-sampled with a piecewise-constant
//! 2D distribution over the image, weighted by `sin θ` (pbrt-v4 §12.5.2).
//!
//! Mapping: `u = (π + atan2(x, −z)) / 2π`, `v = acos(y) / π` — the image's top row is +y (up),
//! its centre column looks along −z. A texel's radiance is constant over it (nearest lookup),
//! exactly matching the sampling density, so the estimator is unbiased wherever the map is
//! non-zero. With image density `p(u, v)`, the solid-angle density is `p / (2π² sin θ)`.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::image_io::Image;
use crate::sampling::warp::{square_to_uniform_sphere, square_to_uniform_sphere_pdf};
use crate::sampling::Distribution2D;

/// An environment light.
#[derive(Clone, Debug)]
pub struct EnvironmentLight {
    pub scale: Vec3,
    map: Option<EnvMap>,
}

#[derive(Clone, Debug)]
struct EnvMap {
    width: usize,
    height: usize,
    texels: Vec<Vec3>,
    distribution: Distribution2D,
    average: Vec3,
}

/// Why an image cannot be an environment map.
#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    /// The image has no R, G, B channels.
    #[error(transparent)]
    Channels(#[from] crate::image_io::ImageIoError),
    #[error("the image is empty")]
    Empty,
    #[error("the image has negative or non-finite pixels")]
    BadPixels,
    #[error("cannot build its sampling distribution: {0}")]
    Distribution(crate::sampling::distribution::DistributionError),
}

impl EnvironmentLight {
    /// Constant radiance from every direction.
    pub fn constant(radiance: Vec3) -> EnvironmentLight {
        EnvironmentLight { scale: radiance, map: None }
    }

    /// Radiance from a lat-long image (its R, G, B channels) times `scale`.
    pub fn from_image(image: &Image, scale: Vec3) -> Result<EnvironmentLight, EnvironmentError> {
        let rgb = image.rgb_pixels()?;
        let (width, height) = (image.width as usize, image.height as usize);
        if width == 0 || height == 0 {
            return Err(EnvironmentError::Empty);
        }
        let texels: Vec<Vec3> = rgb.iter().map(|p| Vec3::from_array(*p)).collect();
        if texels.iter().any(|t| !t.is_finite() || t.min_element() < 0.0) {
            return Err(EnvironmentError::BadPixels);
        }
        // Sampling weight: luminance × sin θ at the texel's centre.
        let weights: Vec<f32> = (0..height)
            .flat_map(|y| {
                let sin = (PI * (y as f32 + 0.5) / height as f32).sin();
                texels[y * width..(y + 1) * width]
                    .iter()
                    .map(move |t| super::area::luminance(*t).max(0.0) * sin)
            })
            .collect();
        let distribution =
            Distribution2D::new(&weights, width, height).map_err(EnvironmentError::Distribution)?;
        let mut average = Vec3::ZERO;
        let mut total = 0.0;
        for y in 0..height {
            let sin = (PI * (y as f32 + 0.5) / height as f32).sin();
            for x in 0..width {
                average += texels[y * width + x] * sin;
                total += sin;
            }
        }
        average /= total;
        Ok(EnvironmentLight { scale, map: Some(EnvMap { width, height, texels, distribution, average }) })
    }

    /// Radiance arriving along `w` (unit, pointing away from the scene).
    #[inline]
    pub fn emitted(&self, w: Vec3) -> Vec3 {
        match &self.map {
            None => self.scale,
            Some(m) => {
                let uv = direction_to_uv(w);
                let x = ((uv.x * m.width as f32) as usize).min(m.width - 1);
                let y = ((uv.y * m.height as f32) as usize).min(m.height - 1);
                m.texels[y * m.width + x] * self.scale
            }
        }
    }

    /// Samples a direction towards the environment.
    #[inline]
    pub fn sample(&self, u: Vec2) -> Option<LightSample> {
        let (wi, pdf) = match &self.map {
            None => {
                let w = square_to_uniform_sphere(u);
                (w, square_to_uniform_sphere_pdf(w))
            }
            Some(m) => {
                let (uv, pdf_uv) = m.distribution.sample(u);
                let sin = (PI * uv.y).sin();
                if pdf_uv <= 0.0 || sin <= 0.0 {
                    return None;
                }
                (uv_to_direction(uv), pdf_uv / (2.0 * PI * PI * sin))
            }
        };
        let radiance = self.emitted(wi);
        (pdf > 0.0 && radiance != Vec3::ZERO).then_some(LightSample {
            wi,
            dist: f32::INFINITY,
            radiance,
            pdf,
            delta: false,
            first_hit: None,
            own_primitive: None,
        })
    }

    /// Solid-angle density of sampling `w`.
    #[inline]
    pub fn pdf(&self, w: Vec3) -> f32 {
        match &self.map {
            None => square_to_uniform_sphere_pdf(w),
            Some(m) => {
                let uv = direction_to_uv(w);
                let sin = (PI * uv.y).sin();
                if sin <= 0.0 {
                    return 0.0;
                }
                m.distribution.pdf(uv) / (2.0 * PI * PI * sin)
            }
        }
    }

    /// Power through a disk of the scene's radius, for light selection (`π r² · π · L̄`).
    pub fn power(&self, scene_radius: f32) -> f32 {
        let average = self.map.as_ref().map_or(Vec3::ONE, |m| m.average) * self.scale;
        PI * PI * scene_radius * scene_radius * super::area::luminance(average)
    }
}

/// Lat-long coordinates of a unit direction (see the module doc).
#[inline]
pub fn direction_to_uv(w: Vec3) -> Vec2 {
    let u = (PI + w.x.atan2(-w.z)) / (2.0 * PI);
    let v = w.y.clamp(-1.0, 1.0).acos() / PI;
    Vec2::new(u.clamp(0.0, 1.0), v.clamp(0.0, 1.0))
}

/// The unit direction of lat-long coordinates (inverse of [`direction_to_uv`]).
#[inline]
pub fn uv_to_direction(uv: Vec2) -> Vec3 {
    let phi = uv.x * 2.0 * PI - PI;
    let theta = uv.y * PI;
    let (sin_t, cos_t) = theta.sin_cos();
    Vec3::new(sin_t * phi.sin(), cos_t, -sin_t * phi.cos())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uv_mapping_round_trips() {
        for w in [Vec3::Y, Vec3::NEG_Z, Vec3::X, Vec3::new(0.3, -0.5, 0.8).normalize()] {
            let back = uv_to_direction(direction_to_uv(w));
            assert!((back - w).length() < 1e-5 || w == Vec3::Y, "{w} → {back}");
        }
        assert!((direction_to_uv(Vec3::NEG_Z) - Vec2::new(0.5, 0.5)).length() < 1e-6);
    }
}
