//! Area lights over emissive triangles, sampled uniformly by area and converted to solid angle
//! (pbrt-v4 §12.2 and §6.5.4; the area-to-solid-angle Jacobian is `r² / |cos θ_light|`).
//!
//! A quad is two triangles; choosing a triangle with probability proportional to its area and
//! then a uniform point in it is exactly uniform sampling of the quad's area. The light's
//! triangles are evaluated at the shading point's time, so lights move with their objects.

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::geometry::Geometry;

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
        Some(AreaLight { object, radiance, two_sided, cdf, area })
    }

    /// Emitted power for light selection: `π · A · L` (one side), luminance-weighted.
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        std::f32::consts::PI * self.area * sides * luminance(self.radiance)
    }

    /// Samples a point uniformly on the light's area at `time`, seen from `p`, using one
    /// number to pick the triangle and two for the point in it.
    #[inline]
    pub fn sample(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        u_tri: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        let prim = self.cdf.partition_point(|&c| c <= u_tri).min(self.cdf.len() - 1);
        let p_tri = self.cdf[prim] - if prim == 0 { 0.0 } else { self.cdf[prim - 1] };
        let tri = geometry.world_triangle(self.object, prim as u32, time);
        let area = triangle_area(tri);
        if area <= 0.0 || p_tri <= 0.0 {
            return None;
        }
        // Uniform point in the triangle (pbrt-v4's SampleUniformTriangle, Heitz 2019 variant).
        let (b0, b1) = if u.x < u.y {
            let b0 = u.x / 2.0;
            (b0, u.y - b0)
        } else {
            let b1 = u.y / 2.0;
            (u.x - b1, b1)
        };
        let q = tri[0] * b0 + tri[1] * b1 + tri[2] * (1.0 - b0 - b1);
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
        let to_light = q - p;
        let dist2 = to_light.length_squared();
        if dist2 <= 0.0 {
            return None;
        }
        let wi = to_light / dist2.sqrt();
        let cos_light = n.dot(-wi);
        let facing = self.two_sided || cos_light > 0.0;
        if !facing || cos_light == 0.0 {
            return None;
        }
        let pdf_area = p_tri / area;
        Some(LightSample { p: q, n, radiance: self.radiance, pdf: pdf_area * dist2 / cos_light.abs() })
    }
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
