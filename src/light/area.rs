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
//! A static `sphere` emitter is sampled by solid angle differently: a direction uniform in the
//! cone that the sphere subtends (pbrt-v4 §6.2.4), whose sample sees the light when the first
//! surface along it is the emitter. The tessellation is inscribed in the sphere, so the cone
//! holds all of it, and the density `1/Ω_cone` is exact for every direction that reaches the
//! light.
//!
//! Which of these applies is decided once per shading point by [`AreaLight`]'s `technique`,
//! which both [`AreaLight::sample`] and [`AreaLight::pdf`] use, so the density a BSDF-sampled
//! hit is given for MIS is the one the light sampler would have used. What the emitter is comes
//! from the loader ([`EmitterShape`]), which knows the shape it tessellated; nothing here
//! guesses it from the vertices.
//!
//! The light's triangles are taken at the shading point's time, so lights move with their
//! objects. Per-triangle densities treat the light as a set of surface points: a direction that
//! crosses two triangles of a closed emitter is two different points, each with its own density.

use glam::{Vec2, Vec3};

use super::LightSample;
use crate::geometry::{Geometry, Placement};
use crate::sampling::spherical::{SphericalRectangle, SphericalTriangle};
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

/// What an emitter is, as the loader knows it from the shape it tessellated. It selects the
/// sampling techniques ([`AreaLight`]); a shape whose mesh or motion cannot be sampled as that
/// shape is passed as [`EmitterShape::Mesh`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EmitterShape {
    /// A `quad` whose corners form a rectangle ([`is_rectangle`]) at every time, as the two
    /// triangles (v0,v1,v2), (v0,v2,v3): sampled as one spherical rectangle.
    Rectangle,
    /// A static, world-space tessellated `sphere` (not moving, not deforming, scaled uniformly)
    /// with this centre and radius (the tessellation is inscribed in it): sampled by the cone
    /// it subtends.
    Sphere { centre: Vec3, radius: f32 },
    /// A `disk`'s triangle fan: sampled triangle by triangle.
    Disk,
    /// A `tube`'s facets: sampled triangle by triangle.
    Tube,
    /// Any other emitter (box, OBJ mesh, a quad that is no rectangle, a moving sphere):
    /// sampled triangle by triangle.
    Mesh,
}

/// Whether quad corners `v0 v1 v2 v3` (triangles (v0,v1,v2), (v0,v2,v3)) form a rectangle:
/// `v1 − v0 ⟂ v2 − v1` and `v3 = v0 + (v2 − v1)`, each to a relative 10⁻⁵ (corners written with
/// a few decimals, or rotated, are not exact in `f32`).
pub fn is_rectangle(v: [Vec3; 4]) -> bool {
    let (ex, ey) = (v[1] - v[0], v[2] - v[1]);
    let scale = ex.length() * ey.length();
    ex.dot(ey).abs() <= 1e-5 * scale && (v[3] - (v[0] + ey)).length() <= 1e-5 * scale.sqrt()
}

/// How the emitter's samples are drawn, fixed at construction from its [`EmitterShape`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Sampled {
    /// One spherical rectangle (triangle 0 gives the corner and the edges).
    Rectangle,
    /// The cone around the sphere with this centre and radius.
    Sphere { centre: Vec3, radius: f32 },
    /// Triangle by triangle.
    Triangles,
}

/// The technique for one shading point and strategy, chosen by [`AreaLight::technique`] for
/// both [`AreaLight::sample`] and [`AreaLight::pdf`].
#[derive(Clone, Debug)]
enum Technique {
    /// Uniform in the cone around a sphere emitter.
    Cone { axis: Vec3, cos_max: f32 },
    /// Uniform in the rectangle's solid angle (at least [`MIN_SPHERICAL_SOLID_ANGLE`]).
    Rectangle { rect: SphericalRectangle, corner: Vec3, normal: Vec3 },
    /// A triangle ∝ area, then uniform in its solid angle where that is at least
    /// [`MIN_SPHERICAL_SOLID_ANGLE`] ([`spherical_triangle`]), else uniform by area.
    Triangles,
    /// A triangle ∝ area, then uniform by area.
    Area,
}

/// The spherical triangle of `tri` seen from `p` when it is large enough for the spherical warp.
#[inline]
fn spherical_triangle(tri: [Vec3; 3], p: Vec3) -> Option<SphericalTriangle> {
    SphericalTriangle::new(tri, p).filter(|t| t.solid_angle() >= MIN_SPHERICAL_SOLID_ANGLE)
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
    /// The sampling the emitter's shape allows.
    sampled: Sampled,
}

impl AreaLight {
    /// The light of `object` in `geometry`, which the loader made from a `shape`; `None` if it
    /// has no area. A `shape` the object's mesh or placement does not fit (a rectangle that is
    /// not two triangles (0,1,2), (0,2,3); a sphere that moves or is instanced) is sampled as a
    /// mesh.
    pub fn new(
        geometry: &Geometry,
        object: u32,
        shape: EmitterShape,
        radiance: Vec3,
        two_sided: bool,
    ) -> Option<AreaLight> {
        let o = &geometry.objects[object as usize];
        let mesh = &geometry.meshes[o.mesh as usize];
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
        let sampled = match shape {
            EmitterShape::Rectangle if mesh.indices == [[0, 1, 2], [0, 2, 3]] => Sampled::Rectangle,
            EmitterShape::Sphere { centre, radius }
                if o.placement == Placement::World && mesh.steps() == 1 && radius > 0.0 =>
            {
                Sampled::Sphere { centre, radius }
            }
            _ => Sampled::Triangles,
        };
        Some(AreaLight { object, radiance, two_sided, cdf, area, sampled })
    }

    /// Emitted power for light selection: `π · A · L` (per side), luminance-weighted.
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        std::f32::consts::PI * self.area * sides * luminance(self.radiance)
    }

    /// Whether the emitter is sampled as one spherical rectangle.
    pub fn is_rectangle(&self) -> bool {
        self.sampled == Sampled::Rectangle
    }

    /// Whether the emitter is sampled by the cone of its sphere (from points outside it).
    pub fn is_sphere(&self) -> bool {
        matches!(self.sampled, Sampled::Sphere { .. })
    }

    /// The one decision both [`AreaLight::sample`] and [`AreaLight::pdf`] follow: how `strategy`
    /// samples this light from `p` at `time`.
    #[inline]
    fn technique(&self, geometry: &Geometry, p: Vec3, time: f32, strategy: LightSampling) -> Technique {
        if strategy == LightSampling::Area {
            return Technique::Area;
        }
        match self.sampled {
            Sampled::Sphere { centre, radius } => {
                // From inside or right at the sphere the cone is no use: its triangles.
                let d = (centre - p).length();
                if d <= radius * 1.001 {
                    return Technique::Triangles;
                }
                let sin = radius / d;
                Technique::Cone { axis: (centre - p) / d, cos_max: (1.0 - sin * sin).max(0.0).sqrt() }
            }
            Sampled::Rectangle => {
                let [v0, v1, v2] = geometry.world_triangle(self.object, 0, time);
                let (ex, ey) = (v1 - v0, v2 - v1);
                // Its warp loses precision below the minimum solid angle: area sampling then.
                match SphericalRectangle::new(p, v0, ex, ey) {
                    Some(rect) if rect.solid_angle() >= MIN_SPHERICAL_SOLID_ANGLE => {
                        Technique::Rectangle { rect, corner: v0, normal: ex.cross(ey).normalize() }
                    }
                    _ => Technique::Area,
                }
            }
            Sampled::Triangles => Technique::Triangles,
        }
    }

    /// Probability of picking triangle `prim` by area.
    #[inline]
    fn triangle_probability(&self, prim: usize) -> f32 {
        self.cdf[prim] - if prim == 0 { 0.0 } else { self.cdf[prim - 1] }
    }

    /// The triangle `u_tri` picks (∝ area), with its probability.
    #[inline]
    fn pick_triangle(&self, u_tri: f32) -> (u32, f32) {
        let prim = self.cdf.partition_point(|&c| c <= u_tri).min(self.cdf.len() - 1);
        (prim as u32, self.triangle_probability(prim))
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
        match self.technique(geometry, p, time, strategy) {
            Technique::Cone { axis, cos_max } => {
                let local = square_to_uniform_cone(u, cos_max);
                let pdf = square_to_uniform_cone_pdf(local, cos_max);
                let wi = crate::geometry::Frame::from_normal(axis).to_world(local);
                Some(LightSample {
                    wi,
                    dist: f32::INFINITY,
                    radiance: self.radiance,
                    pdf,
                    delta: false,
                    first_hit: Some(self.object),
                })
            }
            Technique::Rectangle { rect, corner, normal } => {
                let s = rect.sample(u)?;
                let q = intersect_plane(p, s.w, corner, normal)?;
                self.finish(p, q, normal, |_| s.pdf)
            }
            Technique::Triangles => {
                let (prim, p_tri) = self.pick_triangle(u_tri);
                let tri = geometry.world_triangle(self.object, prim, time);
                match spherical_triangle(tri, p) {
                    Some(t) => {
                        let s = t.sample(u)?;
                        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
                        let q = intersect_plane(p, s.w, tri[0], n)?;
                        self.finish(p, q, n, |_| p_tri * s.pdf)
                    }
                    None => self.sample_triangle_area(p, tri, p_tri, u),
                }
            }
            Technique::Area => {
                let (prim, p_tri) = self.pick_triangle(u_tri);
                let tri = geometry.world_triangle(self.object, prim, time);
                self.sample_triangle_area(p, tri, p_tri, u)
            }
        }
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
        let p_tri = self.triangle_probability(prim as usize);
        let area_pdf = || p_tri / triangle_area(tri) * dist2 / cos;
        match self.technique(geometry, p, time, strategy) {
            Technique::Cone { cos_max, .. } => 1.0 / (std::f32::consts::TAU * (1.0 - cos_max)),
            Technique::Rectangle { rect, .. } => 1.0 / rect.solid_angle(),
            Technique::Triangles => match spherical_triangle(tri, p) {
                Some(t) => p_tri / t.solid_angle(),
                None => area_pdf(),
            },
            Technique::Area => area_pdf(),
        }
    }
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

#[cfg(test)]
mod tests {
    use glam::UVec2;

    use super::*;
    use crate::accel::{bvh::BvhAccel, Accel, Ray};
    use crate::geometry::shapes;
    use crate::geometry::{Object, TimeRange, TriangleMesh};
    use crate::sampling::{Sampler, SamplerConfig, SamplerType};

    fn one_object(mesh: TriangleMesh) -> Geometry {
        Geometry {
            meshes: vec![mesh],
            objects: vec![Object { mesh: 0, placement: Placement::World, time_range: TimeRange::FULL }],
        }
    }

    /// For every sample a technique draws whose point is the first surface along its direction,
    /// `pdf` at that point is the density `sample` returned: both follow one `technique`.
    /// Returns how many samples were compared.
    fn assert_sample_pdf_agree(name: &str, light: &AreaLight, geometry: &Geometry, p: Vec3) -> u32 {
        let accel = BvhAccel::build(geometry).unwrap();
        let mut sampler = SamplerConfig::new(SamplerType::Independent, 1, 11).build();
        let mut compared = 0;
        for strategy in [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Mis] {
            for i in 0..2000 {
                sampler.start_pixel_sample(UVec2::ZERO, i);
                let (u_tri, u) = (sampler.next_1d(), sampler.next_2d());
                let Some(s) = light.sample(geometry, p, 0.0, strategy, u_tri, u) else { continue };
                let Some(hit) = accel.intersect(&Ray::new(p, s.wi, 0.0)) else { continue };
                // Per-triangle densities hold for the sampled point only: skip samples whose
                // point is hidden behind another triangle of the emitter.
                let per_triangle = matches!(
                    light.technique(geometry, p, 0.0, strategy),
                    Technique::Triangles | Technique::Area
                );
                if per_triangle && hit.prim_id != light.pick_triangle(u_tri).0 {
                    continue;
                }
                let q = p + s.wi * hit.t;
                let pdf = light.pdf(geometry, p, 0.0, strategy, hit.prim_id, q);
                let rel = (pdf - s.pdf).abs() / s.pdf;
                assert!(rel < 2e-3, "{name}, {strategy:?} from {p}: sample pdf {} but pdf() {pdf}", s.pdf);
                compared += 1;
            }
        }
        compared
    }

    #[test]
    fn technique_matches_between_sample_and_pdf_for_every_shape() {
        let rect = [
            Vec3::new(-0.5, 1.0, -0.35),
            Vec3::new(0.5, 1.0, -0.35),
            Vec3::new(0.5, 1.0, 0.35),
            Vec3::new(-0.5, 1.0, 0.35),
        ];
        let cases: Vec<(&str, TriangleMesh, EmitterShape)> = vec![
            ("rectangle", shapes::quad(&rect), EmitterShape::Rectangle),
            (
                "sphere",
                shapes::sphere(Vec3::new(0.0, 2.0, 0.0), 0.5, 3),
                EmitterShape::Sphere { centre: Vec3::new(0.0, 2.0, 0.0), radius: 0.5 },
            ),
            ("disk", shapes::disk(Vec3::new(0.0, 1.0, 0.0), Vec3::NEG_Y, 0.7, 64), EmitterShape::Disk),
            (
                "tube",
                shapes::tube(Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), 0.05, 16),
                EmitterShape::Tube,
            ),
            ("box", shapes::unit_box(), EmitterShape::Mesh),
        ];
        // Near, far (the rectangle's and triangles' solid angles fall below the spherical
        // warps' minimum, so area sampling takes over) and, for the sphere, inside.
        let points = [Vec3::new(0.2, 0.0, 0.1), Vec3::new(30.0, -60.0, 40.0), Vec3::new(0.1, 2.1, 0.0)];
        for (name, mesh, shape) in cases {
            let geometry = one_object(mesh);
            let light = AreaLight::new(&geometry, 0, shape, Vec3::ONE, true).unwrap();
            assert_eq!(light.is_rectangle(), name == "rectangle", "{name}");
            assert_eq!(light.is_sphere(), name == "sphere", "{name}");
            let compared: u32 =
                points.iter().map(|&p| assert_sample_pdf_agree(name, &light, &geometry, p)).sum();
            assert!(compared > 3000, "{name}: only {compared} samples compared");
        }
    }

    /// The techniques switch where the test above expects: spherical rectangle near, area far;
    /// cone outside a sphere, its triangles inside.
    #[test]
    fn technique_follows_the_solid_angle_and_the_position() {
        let rect = [
            Vec3::new(-0.5, 1.0, -0.35),
            Vec3::new(0.5, 1.0, -0.35),
            Vec3::new(0.5, 1.0, 0.35),
            Vec3::new(-0.5, 1.0, 0.35),
        ];
        let g = one_object(shapes::quad(&rect));
        let light = AreaLight::new(&g, 0, EmitterShape::Rectangle, Vec3::ONE, false).unwrap();
        let t = |p, s| light.technique(&g, p, 0.0, s);
        assert!(matches!(t(Vec3::ZERO, LightSampling::SolidAngle), Technique::Rectangle { .. }));
        assert!(matches!(t(Vec3::ZERO, LightSampling::Area), Technique::Area));
        assert!(matches!(t(Vec3::new(30.0, -60.0, 40.0), LightSampling::SolidAngle), Technique::Area));
        let centre = Vec3::new(0.0, 2.0, 0.0);
        let g = one_object(shapes::sphere(centre, 0.5, 2));
        let light =
            AreaLight::new(&g, 0, EmitterShape::Sphere { centre, radius: 0.5 }, Vec3::ONE, false).unwrap();
        let t = |p, s| light.technique(&g, p, 0.0, s);
        assert!(matches!(t(Vec3::ZERO, LightSampling::Mis), Technique::Cone { .. }));
        assert!(matches!(t(centre, LightSampling::Mis), Technique::Triangles));
    }

    /// A shape the mesh cannot be is sampled as a mesh: no rectangle of three triangles.
    #[test]
    fn a_shape_that_does_not_fit_the_mesh_is_sampled_as_a_mesh() {
        let g = one_object(shapes::disk(Vec3::ZERO, Vec3::Y, 1.0, 8));
        let light = AreaLight::new(&g, 0, EmitterShape::Rectangle, Vec3::ONE, false).unwrap();
        assert!(!light.is_rectangle());
    }

    #[test]
    fn rectangles_are_told_from_other_quads() {
        let r = [
            Vec3::new(-0.2580, 1.0, -0.5031),
            Vec3::new(0.6080, 1.0, -0.0031),
            Vec3::new(0.2580, 1.0, 0.6031),
            Vec3::new(-0.6080, 1.0, 0.1031),
        ];
        assert!(is_rectangle(r), "a rotated rectangle written to 4 decimals");
        let parallelogram = [
            Vec3::new(-0.5, 1.0, -0.3),
            Vec3::new(0.5, 1.2, -0.3),
            Vec3::new(0.9, 1.4, 0.4),
            Vec3::new(-0.1, 1.2, 0.4),
        ];
        assert!(!is_rectangle(parallelogram));
        let kite = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.2, 0.0)];
        assert!(!is_rectangle(kite));
    }
}
