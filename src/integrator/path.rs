//! A unidirectional path tracer with next-event estimation and MIS (pbrt-v4 §13.3–13.4; Veach
//! 1997 §8.2, §9.2). Depth counts path segments, the camera ray being the first, so
//! `max_depth = 2` is direct lighting only (the `direct` integrator).
//!
//! With `LightSampling::Area` or `SolidAngle`, every vertex samples one light for the direct
//! term and emission found by a continuation ray is not added again; with `Bsdf`, lights are
//! found only by BSDF sampling; with `Mis` (the default) both are kept, weighted by the power
//! heuristic. Emission found right after a specular (delta-lobe) sample always counts in full,
//! since light sampling cannot produce it; vertices whose BSDF is specular only skip next-event
//! estimation. Russian roulette from segment `rr_depth` on (default
//! [`super::DEFAULT_RR_DEPTH`]) keeps the estimator unbiased.
//!
//! The shading frame's `+z` is the shading normal on the geometric normal's (front) side, so
//! `wo.z < 0` when the ray arrives from the back; BSDFs are two-sided where they should be,
//! and dielectrics use the sign to tell entering from leaving (see [`ShadingPoint::accepts`]).
//!
//! Sampler dimensions per vertex, in order: light choice (1), light position (2), BSDF
//! direction (2), BSDF lobe (1), Russian roulette (1). Every vertex reserves all seven, so a
//! vertex's numbers never depend on what earlier vertices were; the ones a vertex does not read
//! (next-event estimation at a specular vertex, the direction of a delta lobe, the lobe choice
//! of a one-lobe BSDF, the roulette before its first segment) are skipped with
//! [`Sampler::skip`] rather than computed, and a path that ends draws nothing more.

use glam::Vec3;

use super::nee::{emission_weight, escaped_radiance, prepare_direct, DirectSample, ShadingPoint};
use crate::context::RenderContext;
use crate::film::PathSample;
use crate::geometry::{offset_origin, Frame, Hit, Ray};
use crate::light::LightSampling;
use crate::sampling::{Sampler, SamplerKind};

/// Path-tracer settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathTracer {
    /// Maximum path segments (camera ray = 1).
    pub max_depth: u32,
    /// The segment from which Russian roulette may end paths.
    pub rr_depth: u32,
    /// How direct light is estimated.
    pub light_sampling: LightSampling,
    /// If set, each sample's radiance is scaled down so no channel exceeds it (biased: it trades
    /// fireflies for energy; off by default).
    pub clamp: Option<f32>,
}

/// One path between its ray queries: the next ray, what the path has gathered, and the light
/// sample of its last vertex while that sample's shadow ray is untraced. The scalar
/// [`PathTracer::li`] keeps one; the packet render path keeps one per lane.
#[derive(Clone, Copy, Debug)]
pub struct PathState {
    /// The ray to trace next.
    pub ray: Ray,
    radiance: Vec3,
    throughput: Vec3,
    /// The product of `η'²` over the surfaces the path crossed: `throughput × eta_scale` is
    /// what Russian roulette judges, free of the `1/η'²` a refraction scales radiance by
    /// (pbrt-v4 §14.1.5's `etaScale`).
    eta_scale: f32,
    segment: u32,
    /// The previous vertex, the density of its BSDF sample, and whether it was a delta lobe
    /// (for MIS on the emission that the sample finds).
    prev: (Vec3, f32, bool),
    /// And its geometric normal (light selection at that vertex depended on it).
    prev_ng: Vec3,
    out: PathSample,
    /// The last vertex's light sample and the throughput it is weighted by, until its shadow
    /// ray is resolved.
    pending: Option<(Vec3, DirectSample)>,
}

impl PathState {
    /// The shadow ray [`PathState::resolve_shadow`] waits for, if any.
    #[inline]
    pub fn shadow_ray(&self) -> Option<Ray> {
        self.pending.and_then(|(_, d)| d.shadow)
    }

    /// Adds the pending light sample, given whether its shadow ray was occluded.
    #[inline]
    pub fn resolve_shadow(&mut self, occluded: bool) {
        if let Some((throughput, d)) = self.pending.take() {
            self.radiance += throughput * d.resolve(occluded);
        }
    }
}

impl PathTracer {
    /// Radiance along `ray`, with the first hit's AOVs: [`PathTracer::start`], then
    /// [`PathTracer::shade`] at each closest hit with its shadow ray resolved right after, then
    /// [`PathTracer::finish`].
    pub fn li(&self, ray: Ray, ctx: &RenderContext, sampler: &mut SamplerKind) -> PathSample {
        let mut st = self.start(ray);
        loop {
            let hit = ctx.intersect(&st.ray);
            let more = self.shade(&mut st, hit, ctx, sampler);
            if let Some(shadow) = st.shadow_ray() {
                st.resolve_shadow(ctx.occluded(&shadow));
            }
            if !more {
                break;
            }
        }
        self.finish(&st)
    }

    /// A path starting along the camera ray `ray`.
    #[inline]
    pub fn start(&self, ray: Ray) -> PathState {
        PathState {
            ray,
            radiance: Vec3::ZERO,
            throughput: Vec3::ONE,
            eta_scale: 1.0,
            segment: 1,
            prev: (ray.o, 0.0, false),
            prev_ng: Vec3::ZERO,
            out: PathSample::default(),
            pending: None,
        }
    }

    /// The sample the finished path `st` gives (its radiance clamped if the settings say so).
    #[inline]
    pub fn finish(&self, st: &PathState) -> PathSample {
        debug_assert!(st.pending.is_none(), "a shadow ray was left unresolved");
        let radiance = st.radiance;
        PathSample {
            radiance: match self.clamp {
                Some(c) if radiance.max_element() > c => radiance * (c / radiance.max_element()),
                _ => radiance,
            },
            ..st.out
        }
    }

    /// One vertex: `hit` is the closest hit of `st.ray` (`None`: the ray escaped). Adds the
    /// emission found, draws the vertex's sampler dimensions, prepares its light sample (whose
    /// shadow ray, [`PathState::shadow_ray`], the caller traces and hands to
    /// [`PathState::resolve_shadow`] before the next `shade` or `finish`) and samples the
    /// continuation. Returns whether the path goes on along the new `st.ray`.
    #[inline]
    pub fn shade(
        &self,
        st: &mut PathState,
        hit: Option<Hit>,
        ctx: &RenderContext,
        sampler: &mut SamplerKind,
    ) -> bool {
        let strategy = self.light_sampling;
        let ray = st.ray;
        let segment = st.segment;
        let Some(hit) = hit else {
            // Delta bounces count in full, like camera rays.
            let bsdf_pdf = (segment > 1 && !st.prev.2).then_some(st.prev.1);
            st.radiance += st.throughput * escaped_radiance(ctx, strategy, ray.d.normalize(), bsdf_pdf);
            return false;
        };
        let si = ctx.interaction(&ray, &hit);
        let material = ctx.material(hit.geom_id);
        let bsdf = material.bsdf_at_hit(si.uv, si.color);
        let wo = -ray.d.normalize();

        // Emission: always on the camera ray and after a delta bounce; otherwise as the
        // strategy says. (Not on the dark end caps of a line light.)
        let le = if si.emits { material.emitted(si.ng, wo, si.uv) } else { Vec3::ZERO };
        if le != Vec3::ZERO {
            let w = if segment == 1 || st.prev.2 {
                1.0
            } else {
                emission_weight(ctx, strategy, st.prev.0, st.prev_ng, st.prev.1, &si)
            };
            st.radiance += st.throughput * le * w;
        }
        if segment == 1 {
            st.out.albedo = bsdf.albedo();
            st.out.normal = if si.ns.dot(wo) < 0.0 { -si.ns } else { si.ns };
            st.out.depth = hit.t * ray.d.length();
        }
        if segment + 1 > self.max_depth || bsdf.is_black() {
            return false;
        }
        let frame = Frame::from_normal(si.ns);
        let sp = ShadingPoint {
            p: si.p,
            ng: si.ng,
            frame,
            wo_local: frame.to_local(wo),
            wo_ng: si.ng.dot(wo),
            transmissive: bsdf.is_transmissive(),
            time: ray.time,
        };

        // Next-event estimation (not at specular-only vertices, which skip its dimensions).
        // A sample without a shadow ray is added now, one with a shadow ray when it is resolved:
        // either way before anything else is added, so the sum is the same.
        if bsdf.is_specular() {
            sampler.skip(3);
        } else {
            let u_light = sampler.next_1d();
            let u_pos = sampler.next_2d();
            let d = prepare_direct(ctx, &bsdf, &sp, strategy, u_light, u_pos);
            if d.shadow.is_some() {
                st.pending = Some((st.throughput, d));
            } else {
                st.radiance += st.throughput * d.resolve(false);
            }
        }

        // Continue the path with a BSDF sample. With light sampling alone, a non-specular
        // vertex's next segment only matters if it can still shade (segment + 2 ≤ max depth).
        // A path that ends here needs no more numbers; a coordinate that the BSDF or the
        // roulette does not read is skipped, so every later one is where it always is.
        let finds_lights = bsdf.is_specular() || matches!(strategy, LightSampling::Bsdf | LightSampling::Mis);
        let needed = if finds_lights { segment + 1 } else { segment + 2 };
        if needed > self.max_depth {
            return false;
        }
        let u_bsdf = sampler.next_2d_if(bsdf.reads_direction_sample());
        let u_lobe = sampler.next_1d_if(bsdf.reads_lobe_sample());
        let Some(bs) = bsdf.sample(sp.wo_local, u_lobe, u_bsdf) else { return false };
        let wi = frame.to_world(bs.wi);
        if !sp.accepts(wi, bs.wi.z) {
            return false;
        }
        st.throughput *= bs.f * (bs.wi.z.abs() / bs.pdf);
        st.eta_scale *= bs.eta * bs.eta;
        st.segment += 1;
        if st.segment >= self.rr_depth {
            let u_rr = sampler.next_1d();
            let p = (st.throughput * st.eta_scale).max_element().min(1.0);
            if p <= 0.0 || u_rr >= p {
                return false;
            }
            st.throughput /= p;
        } else {
            sampler.skip(1);
        }
        st.prev = (si.p, bs.pdf, bs.is_specular);
        st.prev_ng = si.ng;
        st.ray = Ray::new(offset_origin(si.p, si.ng, wi), wi, ray.time);
        true
    }
}
