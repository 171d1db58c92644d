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

/// Embree's packet valid mask: −1 for an active lane, 0 for an inactive one, aligned as the
/// widest packet call requires (64 bytes for 16 lanes).
#[repr(C, align(64))]
struct ValidMask<const N: usize>([i32; N]);

/// `rtcIntersect4/8/16` and `rtcOccluded4/8/16` over at most `N` rays: the rays are written
/// into Embree's structure-of-arrays packet, lanes whose `valid` is false (or whose time is
/// outside the frame, as in [`crate::accel::Accel`]) are masked off, and each active lane's
/// result is read back exactly as `intersect1`/`occluded1` read theirs.
macro_rules! packet_queries {
    ($n:literal, $intersect:ident, $occluded:ident, $RayHit:ident, $Ray:ident, $rtc_i:ident, $rtc_o:ident) => {
        /// Fills lanes `0..rays.len()` of a zeroed packet ray and returns the valid mask.
        #[inline]
        fn fill_packet(r: &mut sys::$Ray, rays: &[Ray], valid: &[bool]) -> ValidMask<$n> {
            let mut mask = ValidMask([0i32; $n]);
            for (i, (ray, &v)) in rays.iter().zip(valid).enumerate() {
                if !v || !crate::accel::traceable_time(ray.time) {
                    continue;
                }
                mask.0[i] = -1;
                r.org_x[i] = ray.o.x;
                r.org_y[i] = ray.o.y;
                r.org_z[i] = ray.o.z;
                r.tnear[i] = ray.t_min;
                r.dir_x[i] = ray.d.x;
                r.dir_y[i] = ray.d.y;
                r.dir_z[i] = ray.d.z;
                r.time[i] = ray.time;
                r.tfar[i] = ray.t_max;
                r.mask[i] = u32::MAX;
            }
            mask
        }

        /// Closest hits of up to N rays in one packet call.
        pub fn $intersect(scene: &CommittedScene, rays: &[Ray], valid: &[bool], hits: &mut [Option<Hit>]) {
            debug_assert!(rays.len() <= $n && valid.len() == rays.len() && hits.len() == rays.len());
            // SAFETY: the packet struct holds only `f32`/`u32` arrays, for which all-zero bytes
            // are a valid value.
            let mut rh: sys::$RayHit = unsafe { std::mem::zeroed() };
            let mask = fill_packet(&mut rh.ray, rays, valid);
            rh.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; $n];
            for inst in rh.hit.instID.iter_mut() {
                *inst = [sys::RTC_INVALID_GEOMETRY_ID; $n];
            }
            if mask.0.iter().any(|&m| m != 0) {
                #[cfg(embree3)]
                {
                    let mut ctx = intersect_context();
                    // SAFETY: the scene is committed; `mask` and `rh` are aligned to the packet
                    // size (bindgen's `repr(align)` and `ValidMask`'s 64 bytes) and, like
                    // `ctx`, live across the call; inactive lanes are zeroed.
                    unsafe { sys::$rtc_i(mask.0.as_ptr(), scene.raw(), &mut ctx, &mut rh) };
                }
                #[cfg(embree4)]
                {
                    // SAFETY: as above; NULL arguments select Embree's defaults.
                    unsafe { sys::$rtc_i(mask.0.as_ptr(), scene.raw(), &mut rh, std::ptr::null_mut()) };
                }
            }
            for (i, hit) in hits.iter_mut().enumerate() {
                let geom = rh.hit.geomID[i];
                *hit = if mask.0[i] == 0 || geom == sys::RTC_INVALID_GEOMETRY_ID {
                    None
                } else {
                    let inst = rh.hit.instID[0][i];
                    Some(Hit {
                        t: rh.ray.tfar[i],
                        geom_id: if inst != sys::RTC_INVALID_GEOMETRY_ID { inst } else { geom },
                        prim_id: rh.hit.primID[i],
                        u: rh.hit.u[i],
                        v: rh.hit.v[i],
                    })
                };
            }
        }

        /// Occlusion of up to N rays in one packet call.
        pub fn $occluded(scene: &CommittedScene, rays: &[Ray], valid: &[bool], occluded: &mut [bool]) {
            debug_assert!(rays.len() <= $n && valid.len() == rays.len() && occluded.len() == rays.len());
            // SAFETY: as in the intersect query: plain `f32`/`u32` arrays.
            let mut r: sys::$Ray = unsafe { std::mem::zeroed() };
            let mask = fill_packet(&mut r, rays, valid);
            if mask.0.iter().any(|&m| m != 0) {
                #[cfg(embree3)]
                {
                    let mut ctx = intersect_context();
                    // SAFETY: as in the intersect query.
                    unsafe { sys::$rtc_o(mask.0.as_ptr(), scene.raw(), &mut ctx, &mut r) };
                }
                #[cfg(embree4)]
                {
                    // SAFETY: as in the intersect query.
                    unsafe { sys::$rtc_o(mask.0.as_ptr(), scene.raw(), &mut r, std::ptr::null_mut()) };
                }
            }
            for (i, o) in occluded.iter_mut().enumerate() {
                *o = mask.0[i] != 0 && r.tfar[i] == f32::NEG_INFINITY;
            }
        }
    };
}

/// Packets of 4 (SSE).
pub mod packet4 {
    use super::*;
    packet_queries!(4, intersect, occluded, RTCRayHit4, RTCRay4, rtcIntersect4, rtcOccluded4);
}

/// Packets of 8 (AVX, AVX2).
pub mod packet8 {
    use super::*;
    packet_queries!(8, intersect, occluded, RTCRayHit8, RTCRay8, rtcIntersect8, rtcOccluded8);
}

/// Packets of 16 (AVX-512).
pub mod packet16 {
    use super::*;
    packet_queries!(16, intersect, occluded, RTCRayHit16, RTCRay16, rtcIntersect16, rtcOccluded16);
}

const _: () = {
    assert!(std::mem::align_of::<sys::RTCRayHit4>() == 16 && std::mem::align_of::<sys::RTCRay4>() == 16);
    assert!(std::mem::align_of::<sys::RTCRayHit8>() == 32 && std::mem::align_of::<sys::RTCRay8>() == 32);
    assert!(std::mem::align_of::<sys::RTCRayHit16>() == 64 && std::mem::align_of::<sys::RTCRay16>() == 64);
};
