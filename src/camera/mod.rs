//! Cameras map a film position (and later a lens position) and a time to a ray (pbrt-v4 ch. 5).

pub mod pinhole;

use glam::Vec2;

pub use pinhole::Pinhole;

use crate::accel::Ray;

/// The closed set of cameras.
#[derive(Clone, Debug, PartialEq)]
pub enum Camera {
    Pinhole(Pinhole),
}

impl Camera {
    /// The ray through raster position `film` (pixels, (0,0) at the top-left corner) at `time`.
    #[inline]
    pub fn generate_ray(&self, film: Vec2, time: f32) -> Ray {
        match self {
            Camera::Pinhole(c) => c.generate_ray(film, time),
        }
    }

    /// The same camera for a film of `width × height` pixels.
    pub fn resized(&self, width: u32, height: u32) -> Camera {
        match self {
            Camera::Pinhole(c) => Camera::Pinhole(c.resized(width, height)),
        }
    }
}
