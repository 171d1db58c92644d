//! A unidirectional path tracer with next-event estimation (pbrt-v4 §13.3–13.4; Veach 1997
//! §8.2). Depth counts path segments, the camera ray being the first, so `max_depth = 2` is
//! direct lighting only.
//!
//! Each vertex samples one light (chosen by power) by area for the direct term, then continues
//! with a BSDF sample; emission found by a continuation ray is not added again (it was counted
//! by next-event estimation), except on the camera ray. Russian roulette from the fourth
//! segment on keeps the estimator unbiased.
//!
//! Sampler dimensions per vertex, in order: light choice (1), light position (2), BSDF
//! direction (2), BSDF lobe (1), Russian roulette (1).

use glam::Vec3;

use super::PathSample;
use crate::accel::{Accel, Ray};
use crate::geometry::offset_origin;
use crate::light::Light;
use crate::material::Frame;
use crate::sampling::{Sampler, SamplerKind};
use crate::scene::Scene;

/// Path-tracer settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathTracer {
    /// Maximum path segments (camera ray = 1).
    pub max_depth: u32,
    /// The segment from which Russian roulette may end paths.
    pub rr_depth: u32,
}

impl PathTracer {
    /// A path tracer with `max_depth` segments and roulette from segment 4.
    pub fn new(max_depth: u32) -> Self {
        PathTracer { max_depth, rr_depth: 4 }
    }

    /// Radiance along `ray`, with the first hit's AOVs.
    pub fn li<A: Accel + ?Sized>(
        &self,
        mut ray: Ray,
        scene: &Scene,
        accel: &A,
        sampler: &mut SamplerKind,
    ) -> PathSample {
        let mut out = PathSample::default();
        let mut radiance = Vec3::ZERO;
        let mut throughput = Vec3::ONE;
        let mut segment = 1;
        while let Some(hit) = accel.intersect(&ray) {
            let si = scene.geometry.interaction(&ray, &hit);
            let material = scene.material(hit.geom_id);
            let wo = -ray.d.normalize();
            if segment == 1 {
                radiance += throughput * material.emitted(si.ng, wo);
                out.albedo = material.bsdf.albedo();
                out.normal = if si.ns.dot(wo) < 0.0 { -si.ns } else { si.ns };
                out.depth = hit.t * ray.d.length();
            }
            if segment + 1 > self.max_depth || material.bsdf.is_black() {
                break;
            }
            // Shade on the side the ray arrived from.
            let (ng, ns) = if si.ng.dot(wo) < 0.0 { (-si.ng, -si.ns) } else { (si.ng, si.ns) };
            let frame = Frame::from_normal(ns);
            let wo_local = frame.to_local(wo);

            // Next-event estimation: one light, sampled by area.
            let u_light = sampler.next_1d();
            let u_pos = sampler.next_2d();
            if let Some((index, p_light, u_tri)) = scene.lights.choose(u_light) {
                let Light::Area(light) = &scene.lights.lights[index];
                if let Some(ls) = light.sample(&scene.geometry, si.p, ray.time, u_tri, u_pos) {
                    let to_light = ls.p - si.p;
                    let wi = to_light.normalize();
                    if wi.dot(ng) > 0.0 {
                        let f = material.bsdf.eval(wo_local, frame.to_local(wi));
                        let cos = wi.dot(ns).abs();
                        if f != Vec3::ZERO && cos > 0.0 {
                            let origin = offset_origin(si.p, ng, wi);
                            let shadow = Ray {
                                o: origin,
                                d: ls.p - origin,
                                t_min: 0.0,
                                t_max: 1.0 - 1e-4,
                                time: ray.time,
                            };
                            if !accel.occluded(&shadow) {
                                radiance += throughput * f * ls.radiance * (cos / (ls.pdf * p_light));
                            }
                        }
                    }
                }
            }

            // Continue the path with a BSDF sample.
            let u_bsdf = sampler.next_2d();
            let _u_lobe = sampler.next_1d();
            let u_rr = sampler.next_1d();
            if segment + 2 > self.max_depth {
                break;
            }
            let Some(bs) = material.bsdf.sample(wo_local, u_bsdf) else { break };
            let wi = frame.to_world(bs.wi);
            if wi.dot(ng) <= 0.0 {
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
            ray = Ray::new(offset_origin(si.p, ng, wi), wi, ray.time);
        }
        out.radiance = radiance;
        out
    }
}
