//! A unidirectional path tracer with next-event estimation and MIS (pbrt-v4 §13.3–13.4; Veach
//! 1997 §8.2, §9.2). Depth counts path segments, the camera ray being the first, so
//! `max_depth = 2` is direct lighting only (the `direct` integrator).
//!
//! With `LightSampling::Area` or `SolidAngle`, every vertex samples one light for the direct
//! term and emission found by a continuation ray is not added again; with `Bsdf`, lights are
//! found only by BSDF sampling; with `Mis` (the default) both are kept, weighted by the power
//! heuristic. Emission found right after a specular (delta-lobe) sample always counts in full,
//! since light sampling cannot produce it; vertices whose BSDF is specular only skip next-event
//! estimation (its dimensions are still drawn). Russian roulette from the fourth segment on
//! keeps the estimator unbiased.
//!
//! The shading frame's `+z` is the shading normal on the geometric normal's (front) side, so
//! `wo.z < 0` when the ray arrives from the back; BSDFs are two-sided where they should be,
//! and dielectrics use the sign to tell entering from leaving (see [`ShadingPoint::accepts`]).
//!
//! Sampler dimensions per vertex, in order: light choice (1), light position (2), BSDF
//! direction (2), BSDF lobe (1), Russian roulette (1).

use glam::Vec3;

use super::nee::{emission_weight, escaped_radiance, sample_direct, ShadingPoint};
use crate::context::RenderContext;
use crate::film::PathSample;
use crate::geometry::{offset_origin, Frame, Ray};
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

impl PathTracer {
    /// Radiance along `ray`, with the first hit's AOVs.
    pub fn li(&self, mut ray: Ray, ctx: &RenderContext, sampler: &mut SamplerKind) -> PathSample {
        let strategy = self.light_sampling;
        let mut out = PathSample::default();
        let mut radiance = Vec3::ZERO;
        let mut throughput = Vec3::ONE;
        let mut segment = 1;
        // The previous vertex, the density of its BSDF sample, and whether it was a delta lobe
        // (for MIS on the emission that the sample finds).
        let mut prev = (ray.o, 0.0f32, false);
        // And its geometric normal (light selection at that vertex depended on it).
        let mut prev_ng = Vec3::ZERO;
        loop {
            let Some(hit) = ctx.intersect(&ray) else {
                // Delta bounces count in full, like camera rays.
                let bsdf_pdf = (segment > 1 && !prev.2).then_some(prev.1);
                radiance += throughput * escaped_radiance(ctx, strategy, ray.d.normalize(), bsdf_pdf);
                break;
            };
            let si = ctx.interaction(&ray, &hit);
            let material = ctx.material(hit.geom_id);
            let bsdf = material.bsdf_at(si.uv);
            let wo = -ray.d.normalize();

            // Emission: always on the camera ray and after a delta bounce; otherwise as the
            // strategy says.
            let le = material.emitted(si.ng, wo);
            if le != Vec3::ZERO {
                let w = if segment == 1 || prev.2 {
                    1.0
                } else {
                    emission_weight(ctx, strategy, prev.0, prev_ng, prev.1, &si)
                };
                radiance += throughput * le * w;
            }
            if segment == 1 {
                out.albedo = bsdf.albedo();
                out.normal = if si.ns.dot(wo) < 0.0 { -si.ns } else { si.ns };
                out.depth = hit.t * ray.d.length();
            }
            if segment + 1 > self.max_depth || bsdf.is_black() {
                break;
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

            // Next-event estimation (not at specular-only vertices; the numbers are drawn anyway).
            let u_light = sampler.next_1d();
            let u_pos = sampler.next_2d();
            if !bsdf.is_specular() {
                radiance += throughput * sample_direct(ctx, &bsdf, &sp, strategy, u_light, u_pos);
            }

            // Continue the path with a BSDF sample. With light sampling alone, a non-specular
            // vertex's next segment only matters if it can still shade (segment + 2 ≤ max depth).
            let u_bsdf = sampler.next_2d();
            let u_lobe = sampler.next_1d();
            let u_rr = sampler.next_1d();
            let finds_lights =
                bsdf.is_specular() || matches!(strategy, LightSampling::Bsdf | LightSampling::Mis);
            let needed = if finds_lights { segment + 1 } else { segment + 2 };
            if needed > self.max_depth {
                break;
            }
            let Some(bs) = bsdf.sample(sp.wo_local, u_lobe, u_bsdf) else { break };
            let wi = frame.to_world(bs.wi);
            if !sp.accepts(wi, bs.wi.z) {
                break;
            }
            throughput *= bs.f * (bs.wi.z.abs() / bs.pdf);
            segment += 1;
            if segment >= self.rr_depth {
                let p = throughput.max_element().min(1.0);
                if p <= 0.0 || u_rr >= p {
                    break;
                }
                throughput /= p;
            }
            prev = (si.p, bs.pdf, bs.is_specular);
            prev_ng = si.ng;
            ray = Ray::new(offset_origin(si.p, si.ng, wi), wi, ray.time);
        }
        out.radiance = match self.clamp {
            Some(c) if radiance.max_element() > c => radiance * (c / radiance.max_element()),
            _ => radiance,
        };
        out
    }
}
