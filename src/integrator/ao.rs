//! Ambient occlusion: the cosine-weighted fraction of the hemisphere above the first hit that
//! is open within a distance (pbrt-v4 §13.1's `AOIntegrator`). With cosine sampling the
//! estimator is simply the visibility of one sampled direction, so the pixel value is the
//! fraction `(1/π) ∫ V(ω) cos θ dω` in [0, 1].

use glam::Vec3;

use crate::context::RenderContext;
use crate::film::PathSample;
use crate::geometry::{offset_origin, Frame, Ray};
use crate::sampling::warp::square_to_cosine_hemisphere;
use crate::sampling::{Sampler, SamplerKind};

/// Ambient-occlusion settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AmbientOcclusion {
    /// Occluders farther than this do not count (∞ by default).
    pub max_distance: f32,
}

impl AmbientOcclusion {
    /// The open fraction at the first hit along `ray` (0 where the ray escapes).
    pub fn li(&self, ray: Ray, ctx: &RenderContext, sampler: &mut SamplerKind) -> PathSample {
        let mut out = PathSample::default();
        let Some(hit) = ctx.intersect(&ray) else { return out };
        let si = ctx.interaction(&ray, &hit);
        let wo = -ray.d.normalize();
        let (ng, ns) = if si.ng.dot(wo) < 0.0 { (-si.ng, -si.ns) } else { (si.ng, si.ns) };
        // The albedo of the textured BSDF at the hit, as the path tracer reports it.
        out.albedo = ctx.material(hit.geom_id).bsdf_at_hit(si.uv, si.color).albedo();
        out.normal = ns;
        out.depth = hit.t * ray.d.length();
        // The same dimension layout as the path tracer's first vertex: skip the light's three.
        sampler.skip(3);
        let wi = Frame::from_normal(ns).to_world(square_to_cosine_hemisphere(sampler.next_2d()));
        if wi.dot(ng) > 0.0 {
            let probe =
                Ray { t_max: self.max_distance, ..Ray::new(offset_origin(si.p, ng, wi), wi, ray.time) };
            if !ctx.occluded(&probe) {
                out.radiance = Vec3::ONE;
            }
        }
        out
    }
}
