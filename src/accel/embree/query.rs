//! Single-ray queries, and the one place where Embree 3 and Embree 4 differ for Strata:
//! Embree 3 takes an `RTCIntersectContext` before the ray, Embree 4 an optional
//! `RTCIntersectArguments` / `RTCOccludedArguments` after it (Embree 4 "Upgrading from
//! Embree 3"). Layouts are never hard-coded: the structs come from bindgen, and their
//! inline initialisers are reproduced here from `Default` plus field assignment.
#![allow(unsafe_code)] // reason: this module wraps Embree's C API.

use super::scene::CommittedScene;
use super::sys;
use crate::accel::{Hit, Ray};

/// The `RTCRay` for `ray`, with all mask bits set (Embree 4's default geometry mask is 1).
#[inline]
pub(super) fn rtc_ray(ray: &Ray) -> sys::RTCRay {
    sys::RTCRay {
        org_x: ray.o.x,
        org_y: ray.o.y,
        org_z: ray.o.z,
        tnear: ray.t_min,
        dir_x: ray.d.x,
        dir_y: ray.d.y,
        dir_z: ray.d.z,
        time: ray.time,
        tfar: ray.t_max,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

/// `rtcInitIntersectContext`, an inline function bindgen skips.
#[cfg(embree3)]
#[inline]
fn intersect_context() -> sys::RTCIntersectContext {
    let mut ctx =
        sys::RTCIntersectContext { flags: sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT, ..Default::default() };
    ctx.filter = None;
    ctx.instID.fill(sys::RTC_INVALID_GEOMETRY_ID);
    ctx
}

/// The closest hit, with the object id taken from the instance level when there is one.
#[inline]
pub fn intersect1(scene: &CommittedScene, ray: &Ray) -> Option<Hit> {
    let mut rh = sys::RTCRayHit { ray: rtc_ray(ray), hit: sys::RTCHit::default() };
    rh.hit.geomID = sys::RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID.fill(sys::RTC_INVALID_GEOMETRY_ID);
    #[cfg(embree3)]
    {
        let mut ctx = intersect_context();
        // SAFETY: the scene is committed; `ctx` and `rh` are valid, properly aligned
        // bindgen structs that live across the call.
        unsafe { sys::rtcIntersect1(scene.raw(), &mut ctx, &mut rh) };
    }
    #[cfg(embree4)]
    {
        // SAFETY: the scene is committed; `rh` is a valid aligned struct; NULL arguments
        // select Embree's defaults.
        unsafe { sys::rtcIntersect1(scene.raw(), &mut rh, std::ptr::null_mut()) };
    }
    if rh.hit.geomID == sys::RTC_INVALID_GEOMETRY_ID {
        return None;
    }
    let inst = rh.hit.instID[0];
    Some(Hit {
        t: rh.ray.tfar,
        geom_id: if inst != sys::RTC_INVALID_GEOMETRY_ID { inst } else { rh.hit.geomID },
        prim_id: rh.hit.primID,
        u: rh.hit.u,
        v: rh.hit.v,
    })
}

/// Whether anything blocks the ray (Embree sets `tfar` to −∞ on a hit).
#[inline]
pub fn occluded1(scene: &CommittedScene, ray: &Ray) -> bool {
    let mut r = rtc_ray(ray);
    #[cfg(embree3)]
    {
        let mut ctx = intersect_context();
        // SAFETY: as in `intersect1`.
        unsafe { sys::rtcOccluded1(scene.raw(), &mut ctx, &mut r) };
    }
    #[cfg(embree4)]
    {
        // SAFETY: as in `intersect1`.
        unsafe { sys::rtcOccluded1(scene.raw(), &mut r, std::ptr::null_mut()) };
    }
    r.tfar == f32::NEG_INFINITY
}

/// What `rtcIntersect1` takes besides the scene and the ray: an `RTCIntersectContext` in
/// Embree 3, nothing (NULL arguments, Embree's defaults) in Embree 4. For callers that hold
/// rays in Embree's own layout (the bare loop of [`super::bare`]).
pub(super) struct IntersectContext {
    #[cfg(embree3)]
    ctx: sys::RTCIntersectContext,
}

impl IntersectContext {
    pub(super) fn new() -> IntersectContext {
        IntersectContext {
            #[cfg(embree3)]
            ctx: intersect_context(),
        }
    }

    /// `rtcIntersect1` on `rh`.
    ///
    /// # Safety
    /// `scene` must be a committed scene that outlives the call.
    #[inline]
    pub(super) unsafe fn intersect1(&mut self, scene: sys::RTCScene, rh: &mut sys::RTCRayHit) {
        #[cfg(embree3)]
        // SAFETY: `scene` is committed (the caller's contract); the context and `rh` are valid,
        // aligned bindgen structs borrowed for the whole call.
        unsafe {
            sys::rtcIntersect1(scene, &mut self.ctx, rh)
        };
        #[cfg(embree4)]
        // SAFETY: as above; NULL arguments select Embree's defaults.
        unsafe {
            sys::rtcIntersect1(scene, rh, std::ptr::null_mut())
        };
    }
}

// The structs Strata fills must match the headers it was built against: checked at compile time.
const _: () = {
    assert!(std::mem::size_of::<sys::RTCRay>() == 48);
    assert!(std::mem::align_of::<sys::RTCRayHit>() == 16);
    assert!(std::mem::size_of::<sys::RTCHit>() >= 32);
    assert!(std::mem::size_of::<sys::RTCRayHit>().is_multiple_of(16));
};
