//! Area lights over emissive triangles (pbrt-v4 §12.2, §6.5.4). Three ways to sample a point
//! on the light from a shading point `p`, all returning the density in solid angle at `p`:
//!
//! * **area**: a triangle with probability ∝ its area, then a uniform point in it; the density
//!   `1/A` per area becomes `d² / (A·|cos θ_light|)` per steradian;
//! * **solid angle**: a rectangle (a quad with perpendicular edges, such as the Cornell box
//!   light) is sampled uniformly in the solid angle it subtends (Ureña et al. 2013); any other
//!   emitter picks a triangle ∝ area and samples its spherical triangle uniformly (Arvo 1995).
//!   When the solid angle is tiny (< 3·10⁻⁴ sr) its warp loses precision, so area sampling is
//!   used for it instead, as pbrt-v4 does; [`AreaLight::pdf`] follows the same rule, so MIS
//!   weights stay exact.
//!
//! A static emitter whose vertices all lie on one sphere (a `sphere` shape) is sampled by solid
//! angle differently: a direction uniform in the cone that the sphere subtends (pbrt-v4
//! §6.2.4), whose sample sees the light when the first surface along it is the emitter. The
//! tessellation is inscribed in the sphere, so the cone holds all of it, and the density
//! `1/Ω_cone` is exact for every direction that reaches the light.
//!
//! The light's triangles are taken at the shading point's time, so lights move with their
//! objects. Per-triangle densities treat the light as a set of surface points: a direction that
//! crosses two triangles of a closed emitter is two different points, each with its own density.

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::geometry::{Geometry, Placement};
use crate::sampling::spherical::{
    sample_spherical_rectangle, sample_spherical_triangle, spherical_rectangle_area, spherical_triangle_area,
};
use crate::sampling::warp::{square_to_uniform_cone, square_to_uniform_cone_pdf};

/// Below this solid angle (steradians) the spherical warps fall back to area sampling.
pub const MIN_SPHERICAL_SOLID_ANGLE: f32 = 3e-4;

/// How a light sample is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LightSampling {
    /// Uniform by area, converted to solid angle.
    Area,
    /// Uniform in the solid angle subtended (spherical rectangle / triangle).
    SolidAngle,
    /// No light sampling: only BSDF-sampled rays find the lights.
    Bsdf,
    /// Light (solid-angle) and BSDF sampling combined by the power heuristic.
    #[default]
    Mis,
}

impl LightSampling {
    /// Every strategy.
    pub const ALL: [LightSampling; 4] =
        [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Bsdf, LightSampling::Mis];
}

impl std::fmt::Display for LightSampling {
    /// The name used in scene files and on the command line.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            LightSampling::Area => "area",
            LightSampling::SolidAngle => "solid-angle",
            LightSampling::Bsdf => "bsdf",
            LightSampling::Mis => "mis",
        })
    }
}

/// A strategy name that is not one of [`LightSampling::ALL`].
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
#[error("unknown strategy '{0}' (known: area, solid-angle, bsdf, mis)")]
pub struct UnknownLightSampling(pub String);

impl std::str::FromStr for LightSampling {
    type Err = UnknownLightSampling;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        LightSampling::ALL
            .into_iter()
            .find(|l| l.to_string() == s)
            .ok_or_else(|| UnknownLightSampling(s.into()))
    }
}

/// An emissive object's triangles.
#[derive(Clone, Debug)]
pub struct AreaLight {
    /// The emitting object (index into `Geometry::objects`).
    pub object: u32,
    pub radiance: Vec3,
    pub two_sided: bool,
    /// Cumulative triangle areas (at time 0), normalised to end at 1.
    cdf: Vec<f32>,
    /// Total area at time 0.
    area: f32,
    /// Whether the emitter is one rectangle (triangles (v0,v1,v2), (v0,v2,v3), v1−v0 ⟂ v3−v0).
    rectangle: bool,
    /// Centre and radius when the (static) emitter's vertices all lie on one sphere.
    sphere: Option<(Vec3, f32)>,
}

impl AreaLight {
    /// The light of `object` in `geometry`, or `None` if it has no area.
    pub fn new(geometry: &Geometry, object: u32, radiance: Vec3, two_sided: bool) -> Option<AreaLight> {
        let mesh = &geometry.meshes[geometry.objects[object as usize].mesh as usize];
        let mut acc = 0.0f64;
        let mut cdf = Vec::with_capacity(mesh.len());
        for prim in 0..mesh.len() as u32 {
            acc += triangle_area(geometry.world_triangle(object, prim, 0.0)) as f64;
            cdf.push(acc as f32);
        }
        if acc <= 0.0 {
            return None;
        }
        let area = acc as f32;
        for c in &mut cdf {
            *c /= area;
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        let rectangle = mesh.len() == 2 && mesh.indices == [[0, 1, 2], [0, 2, 3]] && {
            let [v0, v1, v2] = geometry.world_triangle(object, 0, 0.0);
            let (ex, ey) = (v1 - v0, v2 - v1);
            let scale = ex.length() * ey.length();
            ex.dot(ey).abs() <= 1e-5 * scale
                && (geometry.world_triangle(object, 1, 0.0)[2] - (v0 + ey)).length() <= 1e-5 * scale.sqrt()
        };
        let sphere = circumsphere(geometry, object);
        Some(AreaLight { object, radiance, two_sided, cdf, area, rectangle, sphere })
    }

    /// Emitted power for light selection: `π · A · L` (per side), luminance-weighted.
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        std::f32::consts::PI * self.area * sides * luminance(self.radiance)
    }

    /// Whether the emitter is sampled as one spherical rectangle.
    pub fn is_rectangle(&self) -> bool {
        self.rectangle
    }

    /// The cone from `p` that holds the sphere emitter: its axis, `cos θ_max` and distance to
    /// the centre; `None` when the emitter is no sphere or `p` is not well outside it.
    #[inline]
    fn cone(&self, p: Vec3) -> Option<(Vec3, f32)> {
        let (c, r) = self.sphere?;
        let d = (c - p).length();
        if d <= r * 1.001 {
            return None;
        }
        let sin = r / d;
        Some(((c - p) / d, (1.0 - sin * sin).max(0.0).sqrt()))
    }

    /// Probability of picking triangle `prim` by area.
    #[inline]
    fn triangle_probability(&self, prim: usize) -> f32 {
        self.cdf[prim] - if prim == 0 { 0.0 } else { self.cdf[prim - 1] }
    }

    /// The rectangle's corner and edges at `time`.
    #[inline]
    fn rectangle_at(&self, geometry: &Geometry, time: f32) -> (Vec3, Vec3, Vec3) {
        let [v0, v1, v2] = geometry.world_triangle(self.object, 0, time);
        (v0, v1 - v0, v2 - v1)
    }

    /// Samples a point on the light seen from `p` at `time` with `strategy` (`Area` or
    /// `SolidAngle`; the others sample by solid angle). `u_tri` picks the triangle, `u` the
    /// point. `None` when the sample carries no light (behind a one-sided light, degenerate).
    #[inline]
    pub fn sample(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        strategy: LightSampling,
        u_tri: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        if strategy != LightSampling::Area {
            if let Some((axis, cos_max)) = self.cone(p) {
                let local = square_to_uniform_cone(u, cos_max);
                let pdf = square_to_uniform_cone_pdf(local, cos_max);
                let wi = crate::geometry::Frame::from_normal(axis).to_world(local);
                return Some(LightSample {
                    wi,
                    dist: f32::INFINITY,
                    radiance: self.radiance,
                    pdf,
                    delta: false,
                    first_hit: Some(self.object),
                });
            }
        }
        if strategy != LightSampling::Area && self.rectangle {
            let (corner, ex, ey) = self.rectangle_at(geometry, time);
            // The sample's density is 1/Ω: its solid angle decides between the two warps.
            match sample_spherical_rectangle(p, corner, ex, ey, u) {
                Some(s) if s.pdf * MIN_SPHERICAL_SOLID_ANGLE <= 1.0 => {
                    let n = ex.cross(ey).normalize();
                    let q = intersect_plane(p, s.w, corner, n)?;
                    return self.finish(p, q, n, |_| s.pdf);
                }
                _ => return self.sample_area(geometry, p, time, u_tri, u),
            }
        }
        let prim = self.cdf.partition_point(|&c| c <= u_tri).min(self.cdf.len() - 1);
        let p_tri = self.triangle_probability(prim);
        let tri = geometry.world_triangle(self.object, prim as u32, time);
        if strategy != LightSampling::Area {
            let omega = spherical_triangle_area(tri, p);
            if omega >= MIN_SPHERICAL_SOLID_ANGLE {
                let s = sample_spherical_triangle(tri, p, u)?;
                let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
                let q = intersect_plane(p, s.w, tri[0], n)?;
                return self.finish(p, q, n, |_| p_tri * s.pdf);
            }
        }
        self.sample_triangle_area(p, tri, p_tri, u)
    }

    /// Area sampling over all triangles.
    #[inline]
    fn sample_area(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        u_tri: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        let prim = self.cdf.partition_point(|&c| c <= u_tri).min(self.cdf.len() - 1);
        let tri = geometry.world_triangle(self.object, prim as u32, time);
        self.sample_triangle_area(p, tri, self.triangle_probability(prim), u)
    }

    /// A uniform point in `tri` (picked with probability `p_tri`), density in solid angle.
    #[inline]
    fn sample_triangle_area(&self, p: Vec3, tri: [Vec3; 3], p_tri: f32, u: Vec2) -> Option<LightSample> {
        let area = triangle_area(tri);
        if area <= 0.0 || p_tri <= 0.0 {
            return None;
        }
        let b = crate::sampling::warp::square_to_uniform_triangle(u);
        let q = tri[0] * b.x + tri[1] * b.y + tri[2] * (1.0 - b.x - b.y);
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
        self.finish(p, q, n, |(d2, cos)| p_tri / area * d2 / cos)
    }

    /// The sample towards `q` (normal `n`), with its solid-angle density from `pdf((d², |cos|))`.
    #[inline]
    fn finish(&self, p: Vec3, q: Vec3, n: Vec3, pdf: impl Fn((f32, f32)) -> f32) -> Option<LightSample> {
        let to_light = q - p;
        let dist2 = to_light.length_squared();
        if dist2 <= 0.0 {
            return None;
        }
        let cos_light = n.dot(-to_light) / dist2.sqrt();
        if cos_light == 0.0 || (!self.two_sided && cos_light < 0.0) {
            return None;
        }
        let pdf = pdf((dist2, cos_light.abs()));
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        let dist = dist2.sqrt();
        Some(LightSample {
            wi: to_light / dist,
            dist,
            radiance: self.radiance,
            pdf,
            delta: false,
            first_hit: None,
        })
    }

    /// The solid-angle density at `p` with which `strategy` would have sampled the point `q`
    /// on triangle `prim` at `time` (what MIS needs when a BSDF ray hits the light).
    #[inline]
    pub fn pdf(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        strategy: LightSampling,
        prim: u32,
        q: Vec3,
    ) -> f32 {
        let tri = geometry.world_triangle(self.object, prim, time);
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
        let to_light = q - p;
        let dist2 = to_light.length_squared();
        let cos = (n.dot(to_light) / dist2.sqrt()).abs();
        if dist2 <= 0.0 || cos == 0.0 {
            return 0.0;
        }
        let area_pdf = |p_tri: f32, area: f32| p_tri / area * dist2 / cos;
        if strategy != LightSampling::Area {
            if let Some((_, cos_max)) = self.cone(p) {
                return 1.0 / (std::f32::consts::TAU * (1.0 - cos_max));
            }
        }
        if strategy != LightSampling::Area && self.rectangle {
            let (corner, ex, ey) = self.rectangle_at(geometry, time);
            let omega = spherical_rectangle_area(p, corner, ex, ey);
            if omega >= MIN_SPHERICAL_SOLID_ANGLE {
                return 1.0 / omega;
            }
        }
        let p_tri = self.triangle_probability(prim as usize);
        if strategy != LightSampling::Area && !self.rectangle {
            let omega = spherical_triangle_area(tri, p);
            if omega >= MIN_SPHERICAL_SOLID_ANGLE {
                return p_tri / omega;
            }
        }
        area_pdf(p_tri, triangle_area(tri))
    }
}

/// The sphere through every vertex of a static, world-space emitter, if there is one: the
/// vertices' centroid as centre, all within 10⁻⁴ (relative) of one radius, at least 20 triangles.
fn circumsphere(geometry: &Geometry, object: u32) -> Option<(Vec3, f32)> {
    let o = &geometry.objects[object as usize];
    let mesh = &geometry.meshes[o.mesh as usize];
    if o.placement != Placement::World || mesh.steps() != 1 || mesh.len() < 20 {
        return None;
    }
    let v = &mesh.positions[0];
    let centre = v.iter().fold(Vec3::ZERO, |a, p| a + *p) / v.len() as f32;
    let radius = v.iter().map(|p| (*p - centre).length()).sum::<f32>() / v.len() as f32;
    let round = radius > 0.0 && v.iter().all(|p| ((*p - centre).length() - radius).abs() <= 1e-4 * radius);
    round.then_some((centre, radius))
}

/// Where the ray `p + t·w` meets the plane through `o` with normal `n` (t > 0).
#[inline]
fn intersect_plane(p: Vec3, w: Vec3, o: Vec3, n: Vec3) -> Option<Vec3> {
    let denom = n.dot(w);
    if denom == 0.0 {
        return None;
    }
    let t = n.dot(o - p) / denom;
    (t > 0.0).then(|| p + w * t)
}

/// Area of a triangle.
#[inline]
pub fn triangle_area(t: [Vec3; 3]) -> f32 {
    0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length()
}

/// Rec. 709 luminance.
#[inline]
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}
