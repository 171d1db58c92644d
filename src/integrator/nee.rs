//! Next-event estimation and multiple importance sampling, shared by every integrator that
//! samples lights (Veach 1997 §9.2; pbrt-v4 §13.4; Tungsten's `TraceBase`).
//!
//! At a shading point the direct light is estimated with one light sample (a light chosen by
//! power, a point on it by area or by solid angle) and, for MIS, weighted by the power
//! heuristic against the density with which BSDF sampling would have found the same point;
//! [`emission_weight`] is the matching weight for a BSDF-sampled ray that hits a light.

use glam::{Vec2, Vec3};

use crate::context::RenderContext;
use crate::geometry::{offset_origin, Frame, Ray, SurfaceInteraction};
use crate::light::{Light, LightSampling};
use crate::material::Bsdf;
use crate::sampling::power_heuristic;

/// The shading point as the estimators see it.
#[derive(Clone, Copy, Debug)]
pub struct ShadingPoint {
    pub p: Vec3,
    /// Geometric normal (the front side).
    pub ng: Vec3,
    /// The shading frame (its `n` is the shading normal, on the front side).
    pub frame: Frame,
    /// Direction towards the previous vertex, local to `frame`.
    pub wo_local: Vec3,
    /// `ng · wo`: negative when the path arrived from the back.
    pub wo_ng: f32,
    /// Whether the BSDF transmits (then both sides are allowed).
    pub transmissive: bool,
    pub time: f32,
}

impl ShadingPoint {
    /// Whether direction `wi` (world; `wi_local_z` in the shading frame) may carry light here:
    /// geometric and shading normals agree on its side, and a BSDF that does not transmit
    /// only sees the side the path arrived from.
    #[inline]
    pub fn accepts(&self, wi: Vec3, wi_local_z: f32) -> bool {
        let gi = wi.dot(self.ng);
        gi * wi_local_z > 0.0 && (self.transmissive || gi * self.wo_ng > 0.0)
    }
}

/// How far short of a sampled light point a shadow ray stops, as a fraction of the distance
/// (the ray runs `t ∈ [0, 1 − ε]` along `origin → point`), so the light's own surface is not
/// counted as its occluder.
pub const SHADOW_EPSILON: f32 = 1e-4;

/// The light strategy that MIS pairs with BSDF sampling.
pub const MIS_LIGHT_STRATEGY: LightSampling = LightSampling::SolidAngle;

/// One light sample's direct light before its shadow test: `value` is the contribution if
/// nothing blocks `shadow` (zero, and no ray, when the sample contributes nothing anyway).
/// Splitting the test off lets the packet render path trace the shadow rays of many paths in
/// one batch; [`sample_direct`] is this followed by the test.
#[derive(Clone, Copy, Debug)]
pub struct DirectSample {
    pub value: Vec3,
    pub shadow: Option<Ray>,
}

impl DirectSample {
    const ZERO: DirectSample = DirectSample { value: Vec3::ZERO, shadow: None };

    /// The contribution given whether `shadow` was found occluded.
    #[inline]
    pub fn resolve(&self, occluded: bool) -> Vec3 {
        if occluded {
            Vec3::ZERO
        } else {
            self.value
        }
    }
}

/// Direct light at `sp` from one light sample, with the MIS weight when `strategy` is `Mis`.
/// Uses `u_light` to choose the light (and, remapped, the triangle) and `u_pos` for the point.
#[inline]
pub fn sample_direct(
    ctx: &RenderContext,
    bsdf: &Bsdf,
    sp: &ShadingPoint,
    strategy: LightSampling,
    u_light: f32,
    u_pos: Vec2,
) -> Vec3 {
    let d = prepare_direct(ctx, bsdf, sp, strategy, u_light, u_pos);
    d.resolve(d.shadow.is_some_and(|s| ctx.occluded(&s)))
}

/// [`sample_direct`] without its shadow test: the contribution and the shadow ray to test.
/// (A direction-only light sample's probe ray, which needs the closest hit, is traced here.)
#[inline]
pub fn prepare_direct(
    ctx: &RenderContext,
    bsdf: &Bsdf,
    sp: &ShadingPoint,
    strategy: LightSampling,
    u_light: f32,
    u_pos: Vec2,
) -> DirectSample {
    let light_strategy = if strategy == LightSampling::Mis { MIS_LIGHT_STRATEGY } else { strategy };
    let Some((index, p_light, u_tri)) = ctx.world.lights.choose(u_light, sp.p, sp.ng) else {
        return DirectSample::ZERO;
    };
    let light = &ctx.world.lights.lights[index];
    // With BSDF sampling alone, only delta lights (which no ray can hit) are sampled here.
    if strategy == LightSampling::Bsdf && !light.is_delta() {
        return DirectSample::ZERO;
    }
    let Some(ls) = light.sample(&ctx.world.geometry, sp.p, sp.time, light_strategy, u_tri, u_pos) else {
        return DirectSample::ZERO;
    };
    let wi = ls.wi;
    let wi_local = sp.frame.to_local(wi);
    if !sp.accepts(wi, wi_local.z) {
        return DirectSample::ZERO;
    }
    let f = bsdf.eval(sp.wo_local, wi_local);
    let cos = wi_local.z.abs();
    if f == Vec3::ZERO || cos == 0.0 {
        return DirectSample::ZERO;
    }
    let origin = offset_origin(sp.p, sp.ng, wi);
    let mut radiance = ls.radiance;
    if let Some(object) = ls.first_hit {
        // A direction-only sample: it sees the light where the first surface is the light.
        let probe = Ray::new(origin, wi, sp.time);
        let Some(hit) = ctx.intersect(&probe) else { return DirectSample::ZERO };
        if hit.geom_id != object {
            return DirectSample::ZERO;
        }
        let at = ctx.interaction(&probe, &hit);
        radiance = ctx.material(object).emitted(at.ng, -wi, at.uv);
        if radiance == Vec3::ZERO {
            return DirectSample::ZERO;
        }
    }
    let shadow = if ls.first_hit.is_some() {
        None
    } else if ls.dist.is_finite() {
        Some(Ray {
            o: origin,
            d: sp.p + wi * ls.dist - origin,
            t_min: 0.0,
            t_max: 1.0 - SHADOW_EPSILON,
            time: sp.time,
        })
    } else {
        Some(Ray::new(origin, wi, sp.time))
    };
    // A sample on a capsule may see that capsule itself first (`LightSample::own_primitive`):
    // its shadow test needs the closest hit, so it is traced here, and no shadow ray is left
    // for the caller (the packet path batches only the plain occlusion tests).
    let shadow = match (ls.own_primitive, shadow) {
        (Some(own), Some(s)) => {
            if ctx.intersect(&s).is_some_and(|h| (h.geom_id, h.prim_id) != own) {
                return DirectSample::ZERO;
            }
            None
        }
        (_, shadow) => shadow,
    };
    let pdf_light = ls.pdf * p_light;
    let weight = if strategy == LightSampling::Mis && !ls.delta {
        power_heuristic(1, pdf_light, 1, bsdf.pdf(sp.wo_local, wi_local))
    } else {
        1.0
    };
    DirectSample { value: f * radiance * (cos * weight / pdf_light), shadow }
}

/// The weight of emission found at `hit` by a BSDF-sampled ray from `prev` (geometric normal
/// `prev_ng`, as [`sample_direct`] saw it there; sampled with solid-angle density `bsdf_pdf`):
/// 1 unless MIS is on, or 0 when next-event estimation alone accounts for lights.
#[inline]
pub fn emission_weight(
    ctx: &RenderContext,
    strategy: LightSampling,
    prev: Vec3,
    prev_ng: Vec3,
    bsdf_pdf: f32,
    hit: &SurfaceInteraction,
) -> f32 {
    match strategy {
        LightSampling::Bsdf => 1.0,
        LightSampling::Area | LightSampling::SolidAngle => 0.0,
        LightSampling::Mis => {
            let Some(index) = ctx.world.lights.light_of(hit.object, hit.prim) else { return 1.0 };
            let g = &ctx.world.geometry;
            let pdf = match &ctx.world.lights.lights[index] {
                Light::Area(l) => l.pdf(g, prev, hit.time, MIS_LIGHT_STRATEGY, hit.prim, hit.p),
                Light::Line(l) => l.pdf(g, prev, hit.time, MIS_LIGHT_STRATEGY, hit.prim, hit.p),
                _ => return 1.0,
            };
            let pdf_light = ctx.world.lights.pmf(index, prev, prev_ng) * pdf;
            power_heuristic(1, bsdf_pdf, 1, pdf_light)
        }
    }
}

/// Radiance from the lights at infinity along the escaped direction `w`, weighted for the
/// strategy: in full on camera rays (`bsdf_pdf = None`) and with BSDF sampling alone, by the
/// power heuristic with MIS, not at all when next-event estimation alone accounts for lights.
#[inline]
pub fn escaped_radiance(
    ctx: &RenderContext,
    strategy: LightSampling,
    w: Vec3,
    bsdf_pdf: Option<f32>,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for &index in &ctx.world.lights.infinite {
        let (le, pdf) = ctx.world.lights.lights[index].infinite_emission(w);
        if le == Vec3::ZERO {
            continue;
        }
        let weight = match (bsdf_pdf, strategy) {
            (None, _) | (_, LightSampling::Bsdf) => 1.0,
            (Some(_), LightSampling::Area | LightSampling::SolidAngle) => 0.0,
            (Some(b), LightSampling::Mis) => {
                power_heuristic(1, b, 1, ctx.world.lights.infinite_pmf(index) * pdf)
            }
        };
        sum += le * weight;
    }
    sum
}
