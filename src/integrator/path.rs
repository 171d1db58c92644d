//! A unidirectional path tracer with next-event estimation (pbrt-v4 §13.3–13.4; Veach 1997
//! §8.2). Depth counts path segments, the camera ray being the first, so `max_depth = 2` is
//! direct lighting only.
//!
//! Each vertex samples one light (chosen by power) by area for the direct term, then continues
//! with a BSDF sample; emission found by a continuation ray is not added again (it was counted
//! by next-event estimation), except on the camera ray and after a specular (delta-lobe)
//! sample, which light sampling cannot produce. Vertices whose BSDF is specular only skip
//! next-event estimation (its dimensions are still drawn). Russian roulette from the fourth
//! segment on keeps the estimator unbiased.
//!
//! The shading frame's `+z` is the shading normal on the geometric normal's (front) side, so
//! `wo.z < 0` when the ray arrives from the back; BSDFs are two-sided where they should be,
//! and dielectrics use the sign to tell entering from leaving. A direction is accepted only if
//! the geometric and shading normals agree on its side (and, for non-transmissive BSDFs, it
//! is on the side the ray arrived from).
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
        let mut specular_bounce = false;
        while let Some(hit) = accel.intersect(&ray) {
            let si = scene.geometry.interaction(&ray, &hit);
            let material = scene.material(hit.geom_id);
            let bsdf = material.bsdf_at(si.uv);
            let wo = -ray.d.normalize();
            if segment == 1 || specular_bounce {
                radiance += throughput * material.emitted(si.ng, wo);
            }
            if segment == 1 {
                out.albedo = bsdf.albedo();
                out.normal = if si.ns.dot(wo) < 0.0 { -si.ns } else { si.ns };
                out.depth = hit.t * ray.d.length();
            }
            if segment + 1 > self.max_depth || bsdf.is_black() {
                break;
            }
            // Shade in the front side's frame; `wo_ng` says which side the ray arrived from.
            let ng = si.ng;
            let frame = Frame::from_normal(si.ns);
            let wo_local = frame.to_local(wo);
            let wo_ng = ng.dot(wo);
            let transmissive = bsdf.is_transmissive();
            let side_ok = |wi: Vec3, wi_local_z: f32| {
                let gi = wi.dot(ng);
                gi * wi_local_z > 0.0 && (transmissive || gi * wo_ng > 0.0)
            };

            // Next-event estimation: one light, sampled by area.
            let u_light = sampler.next_1d();
            let u_pos = sampler.next_2d();
            let choice = if bsdf.is_specular() { None } else { scene.lights.choose(u_light) };
            if let Some((index, p_light, u_tri)) = choice {
                let Light::Area(light) = &scene.lights.lights[index];
                if let Some(ls) = light.sample(&scene.geometry, si.p, ray.time, u_tri, u_pos) {
                    let to_light = ls.p - si.p;
                    let wi = to_light.normalize();
                    let wi_local = frame.to_local(wi);
                    if side_ok(wi, wi_local.z) {
                        let f = bsdf.eval(wo_local, wi_local);
                        let cos = wi_local.z.abs();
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
            let u_lobe = sampler.next_1d();
            let u_rr = sampler.next_1d();
            if segment + 2 > self.max_depth {
                break;
            }
            let Some(bs) = bsdf.sample(wo_local, u_lobe, u_bsdf) else { break };
            let wi = frame.to_world(bs.wi);
            if !side_ok(wi, bs.wi.z) {
                break;
            }
            throughput *= bs.f * (bs.wi.z.abs() / bs.pdf);
            specular_bounce = bs.is_specular;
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
