//! The thin-lens camera (pbrt-v4 §5.2.3): a pinhole camera whose rays start on an aperture of
//! radius `R` centred on the eye and pass through the point where the pinhole ray meets the
//! plane of focus at distance `d` (camera-space `z = −d`). A point at depth `z` is spread over a
//! disk (or the aperture's polygon) of diameter `2R·|z − d|/z` on the plane of focus, i.e.
//! `c = 2R·|z − d|/z · h / (2 d tan(fov/2))` pixels for a film `h` pixels high — the classic
//! circle of confusion `A·f·|z − d| / (z·(d − f))` on the sensor, in pixels.

use glam::{Vec2, Vec3};

use super::aperture::Aperture;
use super::pinhole::Pinhole;
use crate::geometry::Ray;

/// A thin-lens camera.
#[derive(Clone, Debug, PartialEq)]
pub struct ThinLens {
    pub pinhole: Pinhole,
    pub aperture: Aperture,
    /// Distance from the lens to the plane in focus, along the view direction.
    pub focus_distance: f32,
}

impl ThinLens {
    /// `None` unless the radius is ≥ 0 and the focus distance > 0.
    pub fn new(pinhole: Pinhole, aperture: Aperture, focus_distance: f32) -> Option<ThinLens> {
        if !(aperture.radius >= 0.0 && focus_distance > 0.0) {
            return None;
        }
        Some(ThinLens { pinhole, aperture, focus_distance })
    }

    /// The same camera for a film of `width × height` pixels.
    pub fn resized(&self, width: u32, height: u32) -> ThinLens {
        ThinLens { pinhole: self.pinhole.resized(width, height), ..self.clone() }
    }

    /// Diameter in pixels of the blur of a point at depth `z` (along the view direction).
    pub fn circle_of_confusion(&self, z: f32) -> f32 {
        let d = self.focus_distance;
        2.0 * self.aperture.radius * (z - d).abs() / z * self.pinhole.height()
            / (2.0 * d * self.pinhole.tan_half_fov())
    }

    /// The ray through raster position `film`, lens sample `lens`, at `time`.
    #[inline]
    pub fn generate_ray(&self, film: Vec2, lens: Vec2, time: f32) -> Ray {
        let dir = self.pinhole.camera_direction(film);
        let focus = dir * self.focus_distance; // dir.z = −1
        let l = self.aperture.sample(lens);
        let origin = Vec3::new(l.x, l.y, 0.0);
        let (r, o) = self.pinhole.motion.at(time);
        Ray::new(o + r * origin, (r * (focus - origin)).normalize(), time)
    }
}
