//! Cameras map a film position, a lens position and a time to a ray (pbrt-v4 ch. 5).
//!
//! Every camera is a projection in camera space (looking down −z, +y up, +x right) followed by
//! a camera-to-world transform that may move over the shutter ([`CameraMotion`]). The three
//! sample domains are: the film position (raster pixels, from the pixel filter), the lens
//! position (the unit square, warped to the aperture) and the time (already in shutter units).
//! `docs/camera.md` describes the parametrisations.

pub mod aperture;
pub mod motion;
pub mod orthographic;
pub mod pinhole;
pub mod thin_lens;

use glam::Vec2;

pub use aperture::{Aperture, ApertureShape};
pub use motion::{CameraKey, CameraMotion};
pub use orthographic::Orthographic;
pub use pinhole::Pinhole;
pub use thin_lens::ThinLens;

use crate::geometry::Ray;

/// The closed set of cameras.
#[derive(Clone, Debug, PartialEq)]
pub enum Camera {
    Pinhole(Pinhole),
    ThinLens(ThinLens),
    Orthographic(Orthographic),
}

impl Camera {
    /// The ray through raster position `film` (pixels, (0,0) at the top-left corner), lens
    /// sample `lens` in `[0, 1)²` (ignored by cameras without an aperture) at `time`.
    #[inline]
    pub fn generate_ray(&self, film: Vec2, lens: Vec2, time: f32) -> Ray {
        match self {
            Camera::Pinhole(c) => c.generate_ray(film, time),
            Camera::ThinLens(c) => c.generate_ray(film, lens, time),
            Camera::Orthographic(c) => c.generate_ray(film, time),
        }
    }

    /// Whether [`Camera::generate_ray`] reads its lens sample (only a camera with an aperture).
    #[inline]
    pub fn reads_lens_sample(&self) -> bool {
        matches!(self, Camera::ThinLens(_))
    }

    /// The same camera for a film of `width × height` pixels.
    pub fn resized(&self, width: u32, height: u32) -> Camera {
        match self {
            Camera::Pinhole(c) => Camera::Pinhole(c.resized(width, height)),
            Camera::ThinLens(c) => Camera::ThinLens(c.resized(width, height)),
            Camera::Orthographic(c) => Camera::Orthographic(c.resized(width, height)),
        }
    }

    /// The camera's motion over the shutter.
    pub fn motion(&self) -> &CameraMotion {
        match self {
            Camera::Pinhole(c) => &c.motion,
            Camera::ThinLens(c) => &c.pinhole.motion,
            Camera::Orthographic(c) => &c.motion,
        }
    }
}

/// Screen coordinates `(sx, sy) ∈ [−1, 1]²` of raster position `film` (y up).
#[inline]
pub(crate) fn screen(film: Vec2, width: f32, height: f32) -> Vec2 {
    Vec2::new(2.0 * film.x / width - 1.0, 1.0 - 2.0 * film.y / height)
}
