//! The bare Embree loop of `strata bench`: rays already in Embree's own `RTCRayHit` layout,
//! traced with `rtcIntersect1` and nothing else, so the benchmark can print what Strata's
//! wrapper (the `Accel` call, the conversion from [`Ray`] and back to [`Hit`]) costs on top of
//! Embree itself (issue 10: "a bare loop that calls Embree directly on the same rays").
#![allow(unsafe_code)] // reason: this module calls Embree's C API directly.

use super::query::{rtc_ray, IntersectContext};
use super::sys;
use super::EmbreeAccel;
use crate::accel::Ray;

/// Rays converted to `RTCRayHit` once, before any timing.
pub struct BareRays {
    rays: Vec<sys::RTCRayHit>,
}

impl BareRays {
    /// `rays` in Embree's layout, each with no hit yet.
    pub fn new(rays: &[Ray]) -> BareRays {
        let rays = rays
            .iter()
            .map(|r| {
                let mut rh = sys::RTCRayHit { ray: rtc_ray(r), hit: sys::RTCHit::default() };
                rh.hit.geomID = sys::RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID.fill(sys::RTC_INVALID_GEOMETRY_ID);
                rh
            })
            .collect();
        BareRays { rays }
    }

    /// How many rays there are.
    pub fn len(&self) -> usize {
        self.rays.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rays.is_empty()
    }

    /// Traces rays `start..end` of the set with `rtcIntersect1`, each from a fresh copy (the
    /// call overwrites `tfar` and the hit), and returns how many hit something.
    pub fn count_hits(&self, accel: &EmbreeAccel, start: usize, end: usize) -> usize {
        let scene = accel.top().raw();
        let mut ctx = IntersectContext::new();
        let mut hits = 0;
        for ray in &self.rays[start..end] {
            let mut rh = *ray;
            // SAFETY: the scene is committed (an `EmbreeAccel` holds only committed scenes) and
            // outlives the call; `rh` and the context are valid, aligned bindgen structs on the
            // stack for the whole call.
            unsafe { ctx.intersect1(scene, &mut rh) };
            hits += usize::from(rh.hit.geomID != sys::RTC_INVALID_GEOMETRY_ID);
        }
        hits
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::accel::Accel;
    use crate::geometry::{shapes, Geometry, Object, Placement, TimeRange};

    /// The bare loop traces the same rays to the same answers as the `Accel` call: on a sphere,
    /// rays from a grid of origins, of which some miss.
    #[test]
    fn the_bare_loop_finds_the_hits_the_wrapper_finds() {
        let geometry = Geometry {
            meshes: vec![shapes::sphere(Vec3::ZERO, 1.0, 3)].into(),
            objects: vec![Object::mesh(0, Placement::World, TimeRange::FULL)],
            ..Default::default()
        };
        let accel = EmbreeAccel::build(&geometry).unwrap();
        let rays: Vec<Ray> = (0..400)
            .map(|i| {
                let (x, y) = ((i % 20) as f32 / 19.0 * 3.0 - 1.5, (i / 20) as f32 / 19.0 * 3.0 - 1.5);
                Ray::new(Vec3::new(x, y, 3.0), Vec3::NEG_Z, 0.0)
            })
            .collect();
        let expected = rays.iter().filter(|r| accel.intersect(r).is_some()).count();
        let bare = BareRays::new(&rays);
        assert_eq!(bare.len(), 400);
        assert!(
            expected > 100 && expected < 300,
            "{expected} of 400 rays hit: the test needs hits and misses"
        );
        assert_eq!(bare.count_hits(&accel, 0, 400), expected);
        assert_eq!(bare.count_hits(&accel, 0, 200) + bare.count_hits(&accel, 200, 400), expected);
    }
}
