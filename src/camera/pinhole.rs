//! The pinhole camera: a look-at frame and a vertical field of view (pbrt-v4 §5.2).
//!
//! Raster position `(x, y)` maps to `sx = 2x/w − 1` (right), `sy = 1 − 2y/h` (up), and the ray
//! direction is `f + sx·aspect·tan(fov/2)·r + sy·tan(fov/2)·u` with `f = normalize(target −
//! origin)`, `r = normalize(f × up)`, `u = r × f` — the convention of the Cornell box
//! specification shared with other renderers.

use glam::{Vec2, Vec3};

use crate::accel::Ray;

/// A pinhole camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Pinhole {
    pub origin: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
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
        let forward = (target - origin).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        if !(fov_deg > 0.0 && fov_deg < 180.0) || width == 0 || height == 0 {
            return None;
        }
        Some(Pinhole {
            origin,
            forward,
            right,
            up,
            tan_half: (fov_deg.to_radians() * 0.5).tan(),
            aspect: width as f32 / height as f32,
            width: width as f32,
            height: height as f32,
        })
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

    /// The ray through raster position `film` at `time` (unnormalised direction is fine for
    /// the backends, but we normalise so `t` is a distance).
    #[inline]
    pub fn generate_ray(&self, film: Vec2, time: f32) -> Ray {
        let sx = 2.0 * film.x / self.width - 1.0;
        let sy = 1.0 - 2.0 * film.y / self.height;
        let d =
            self.forward + self.right * (sx * self.aspect * self.tan_half) + self.up * (sy * self.tan_half);
        Ray::new(self.origin, d.normalize(), time)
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
