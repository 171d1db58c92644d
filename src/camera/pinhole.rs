//! The pinhole camera: a look-at frame and a vertical field of view (pbrt-v4 §5.2).
//!
//! Raster position `(x, y)` maps to `sx = 2x/w − 1` (right), `sy = 1 − 2y/h` (up), and the ray
//! direction is `f + sx·aspect·tan(fov/2)·r + sy·tan(fov/2)·u` with `f = normalize(target −
//! origin)`, `r = normalize(f × up)`, `u = r × f` — the convention of the Cornell box
//! specification shared with other renderers. In camera space (looking down −z) that is the
//! direction `(sx·aspect·tan(fov/2), sy·tan(fov/2), −1)`, rotated by the camera's motion at
//! the ray's time.

use glam::{Vec2, Vec3};

use super::motion::{CameraKey, CameraMotion};
use crate::geometry::Ray;

/// A pinhole camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinhole {
    pub motion: CameraMotion,
    /// `tan(fov/2)` vertically.
    tan_half: f32,
    aspect: f32,
    width: f32,
    height: f32,
}

impl Pinhole {
    /// A camera at `origin` looking at `target`, with vertical field of view `fov_deg` degrees,
    /// for a film of `width × height` pixels. `None` if the frame is degenerate.
    pub fn look_at(
        origin: Vec3,
        target: Vec3,
        up: Vec3,
        fov_deg: f32,
        width: u32,
        height: u32,
    ) -> Option<Pinhole> {
        let key = CameraKey::look_at(0.0, origin, target, up)?;
        Pinhole::new(CameraMotion::fixed(key), fov_deg, width, height)
    }

    /// A camera moving along `motion`. `None` if the fov is not in (0°, 180°) or the film empty.
    pub fn new(motion: CameraMotion, fov_deg: f32, width: u32, height: u32) -> Option<Pinhole> {
        if !(fov_deg > 0.0 && fov_deg < 180.0) || width == 0 || height == 0 {
            return None;
        }
        Some(Pinhole {
            motion,
            tan_half: (fov_deg.to_radians() * 0.5).tan(),
            aspect: width as f32 / height as f32,
            width: width as f32,
            height: height as f32,
        })
    }

    /// `tan(fov/2)` of the vertical field of view.
    pub fn tan_half_fov(&self) -> f32 {
        self.tan_half
    }

    /// Film height in pixels.
    pub fn height(&self) -> f32 {
        self.height
    }

    /// The same camera for a film of `width × height` pixels (same vertical field of view).
    pub fn resized(&self, width: u32, height: u32) -> Pinhole {
        Pinhole {
            aspect: width as f32 / height as f32,
            width: width as f32,
            height: height as f32,
            ..self.clone()
        }
    }

    /// The camera-space direction through raster position `film` (its z is −1).
    #[inline]
    pub fn camera_direction(&self, film: Vec2) -> Vec3 {
        let s = super::screen(film, self.width, self.height);
        Vec3::new(s.x * self.aspect * self.tan_half, s.y * self.tan_half, -1.0)
    }

    /// The ray through raster position `film` at `time` (direction normalised, so `t` is a
    /// distance).
    #[inline]
    pub fn generate_ray(&self, film: Vec2, time: f32) -> Ray {
        let (r, o) = self.motion.at(time);
        Ray::new(o, (r * self.camera_direction(film)).normalize(), time)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_and_corners() {
        let c = Pinhole::look_at(Vec3::new(0.0, 0.0, 3.9), Vec3::ZERO, Vec3::Y, 90.0, 100, 100).unwrap();
        let centre = c.generate_ray(Vec2::new(50.0, 50.0), 0.0);
        assert!((centre.d - Vec3::NEG_Z).length() < 1e-6);
        // Top-left corner: left, up, at 45° in both (tan 45° = 1).
        let tl = c.generate_ray(Vec2::ZERO, 0.0).d;
        let expected = Vec3::new(-1.0, 1.0, -1.0).normalize();
        assert!((tl - expected).length() < 1e-6, "{tl}");
    }
}
