//! The orthographic camera (pbrt-v4 §5.2.1): parallel rays along the view direction from a
//! rectangle `height` scene units high (width from the film's aspect ratio) centred on the eye.

use glam::{Vec2, Vec3};

use super::motion::CameraMotion;
use crate::geometry::Ray;

/// An orthographic camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Orthographic {
    pub motion: CameraMotion,
    /// Half the view height in scene units.
    half_height: f32,
    aspect: f32,
    width: f32,
    height: f32,
}

impl Orthographic {
    /// `None` unless `view_height > 0` and the film is non-empty.
    pub fn new(motion: CameraMotion, view_height: f32, width: u32, height: u32) -> Option<Orthographic> {
        if view_height.is_nan() || view_height <= 0.0 || width == 0 || height == 0 {
            return None;
        }
        Some(Orthographic {
            motion,
            half_height: 0.5 * view_height,
            aspect: width as f32 / height as f32,
            width: width as f32,
            height: height as f32,
        })
    }

    /// The same camera for a film of `width × height` pixels (same view height).
    pub fn resized(&self, width: u32, height: u32) -> Orthographic {
        Orthographic {
            aspect: width as f32 / height as f32,
            width: width as f32,
            height: height as f32,
            ..self.clone()
        }
    }

    /// The ray through raster position `film` at `time`.
    #[inline]
    pub fn generate_ray(&self, film: Vec2, time: f32) -> Ray {
        let s = super::screen(film, self.width, self.height);
        let p = Vec3::new(s.x * self.aspect * self.half_height, s.y * self.half_height, 0.0);
        let (r, o) = self.motion.at(time);
        Ray::new(o + r * p, r * Vec3::NEG_Z, time)
    }
}
