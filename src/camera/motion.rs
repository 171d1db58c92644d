//! Camera motion: keyframed camera-to-world transforms at arbitrary times (pbrt-v4 §3.9.8).
//!
//! A key is a rigid transform (rotation as a quaternion, translation = the eye) at a time.
//! Between two keys the rotation is interpolated by spherical linear interpolation along the
//! shorter arc and the eye linearly; before the first key and after the last the camera holds
//! still. The camera is evaluated directly at each ray's time — no time-step grid is involved,
//! so any number of keys at any times is represented exactly.

use glam::{Affine3A, Mat3, Quat, Vec3};

use crate::geometry::motion::slerp_shortest;

/// One keyframe of the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraKey {
    pub time: f32,
    /// Camera-to-world rotation (camera looks down −z with +y up).
    pub rotation: Quat,
    /// The eye position.
    pub position: Vec3,
}

impl CameraKey {
    /// The key for an eye at `from` looking at `to`; `None` if the frame is degenerate.
    pub fn look_at(time: f32, from: Vec3, to: Vec3, up: Vec3) -> Option<CameraKey> {
        let forward = (to - from).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        let rotation = Quat::from_mat3(&Mat3::from_cols(right, up, -forward)).normalize();
        Some(CameraKey { time, rotation, position: from })
    }
}

/// The camera's transform over the shutter: one or more keys sorted by time.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraMotion {
    keys: Vec<CameraKey>,
}

impl CameraMotion {
    /// A camera that does not move.
    pub fn fixed(key: CameraKey) -> CameraMotion {
        CameraMotion { keys: vec![key] }
    }

    /// Keys at strictly increasing times; `None` if empty or out of order.
    pub fn keyed(keys: Vec<CameraKey>) -> Option<CameraMotion> {
        if keys.is_empty() || keys.windows(2).any(|w| w[0].time >= w[1].time || w[1].time.is_nan()) {
            return None;
        }
        Some(CameraMotion { keys })
    }

    /// The keys.
    pub fn keys(&self) -> &[CameraKey] {
        &self.keys
    }

    /// Whether the camera moves at all.
    pub fn is_moving(&self) -> bool {
        self.keys.len() > 1
    }

    /// Rotation and eye position at `time`.
    #[inline]
    pub fn at(&self, time: f32) -> (Quat, Vec3) {
        let k = &self.keys;
        if k.len() == 1 || time <= k[0].time {
            return (k[0].rotation, k[0].position);
        }
        let last = k[k.len() - 1];
        if time >= last.time {
            return (last.rotation, last.position);
        }
        // The segment containing `time` (few keys: a linear scan is fastest).
        let i = k.windows(2).position(|w| time < w[1].time).unwrap_or(k.len() - 2);
        let (a, b) = (k[i], k[i + 1]);
        let f = (time - a.time) / (b.time - a.time);
        (slerp_shortest(a.rotation, b.rotation, f), a.position.lerp(b.position, f))
    }

    /// The camera-to-world transform at `time`.
    pub fn transform(&self, time: f32) -> Affine3A {
        let (r, p) = self.at(time);
        Affine3A::from_rotation_translation(r, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_frame_and_interpolation() {
        let a = CameraKey::look_at(0.0, Vec3::ZERO, Vec3::NEG_Z, Vec3::Y).unwrap();
        assert!((a.rotation * Vec3::NEG_Z - Vec3::NEG_Z).length() < 1e-6);
        let b = CameraKey::look_at(0.5, Vec3::X, Vec3::X + Vec3::NEG_X, Vec3::Y).unwrap();
        let m = CameraMotion::keyed(vec![a, b]).unwrap();
        let (r, p) = m.at(0.25);
        assert!((p - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-6);
        // Half-way between looking down −z and down −x: 45°.
        let d = r * Vec3::NEG_Z;
        assert!((d - Vec3::new(-1.0, 0.0, -1.0).normalize()).length() < 1e-5, "{d}");
        assert_eq!(m.at(0.9).1, Vec3::X);
        assert!(CameraMotion::keyed(vec![b, a]).is_none());
    }
}
