//! Rays and the preliminary hit every backend returns (pbrt-v4 §3.1.4 `Ray`; Mitsuba 3's
//! `PreliminaryIntersection`): a leaf module, so the backends in `accel` and the surface code
//! in `geometry` depend on it, never on each other.

use glam::Vec3;

/// A ray `o + t·d` for `t` in `[t_min, t_max]`, at shutter time `time`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub o: Vec3,
    pub d: Vec3,
    pub t_min: f32,
    pub t_max: f32,
    pub time: f32,
}

impl Ray {
    /// A ray from `o` along `d` with `t` in `[0, ∞)` at `time`.
    #[inline]
    pub fn new(o: Vec3, d: Vec3, time: f32) -> Self {
        Ray { o, d, t_min: 0.0, t_max: f32::INFINITY, time }
    }

    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + self.d * t
    }
}

/// The closest hit along a ray: distance, object (index into `Geometry::objects`), triangle,
/// and the barycentrics of the hit point (`p = (1−u−v)·v0 + u·v1 + v·v2`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    pub geom_id: u32,
    pub prim_id: u32,
    pub u: f32,
    pub v: f32,
}
