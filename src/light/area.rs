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
//!   weights stay exact. A rectangle is also sampled uniformly by area from points far enough
//!   that area sampling's weight `|cos θ_l|/r²` varies over it by at most a factor 2
//!   ([`AREA_SAMPLING_MAX_SPREAD`]: then area sampling's second moment is at most 12.5 % above
//!   the solid-angle one, by the Kantorovich inequality), since it costs a fraction of the
//!   spherical rectangle's setup and trigonometry.
//!
//! An analytic `sphere` emitter (`geometry::sphere`) is sampled by solid angle exactly: a
//! direction uniform in the cone the sphere subtends from `p` (pbrt-v4 §6.2.4), then the point
//! where that direction first meets the sphere, so the sample is an ordinary point with a
//! shadow ray and the density `1/Ω_cone` is the true one for every point the cone reaches
//! (the visible cap). `1 − cos θ_max` is computed as `sin²θ_max / (1 + cos θ_max)`, without
//! the cancellation of `1 − cos` for small or distant spheres. From inside a sphere, and for
//! the `area` strategy, a point is uniform on the sphere's surface (`d² / (A·|cos θ_light|)`).
//! A set of several spheres picks one ∝ area first, like triangles. Spheres are taken at the
//! shading point's time (moving and scaling spheres, similarity instances).
//!
//! An analytic `disk` emitter (`geometry::disk`) is sampled uniformly by area for every
//! strategy: a disk ∝ area, then a uniform point of it (the concentric map), density `1/(π r²)`
//! per area, `d² / (π r² |cos θ_light|)` per steradian; [`AreaLight::pdf`] gives the same for
//! MIS. (A disk's exact solid-angle sampling has no closed-form warp; area sampling is exact,
//! only noisier close to the disk.) Disks are taken at the shading point's time.
//!
//! A static tessellated `icosphere` emitter is sampled by solid angle with the cone of the
//! sphere it is inscribed in, whose sample sees the light when the first surface along it is
//! the emitter: the cone holds all of the tessellation, so the density `1/Ω_cone` is exact for
//! every direction that reaches the light.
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

use super::tree::{Cone, LightBounds};
use super::LightSample;
use crate::geometry::sphere::intersect_sphere;
use crate::geometry::{Geometry, InstanceMotion, Placement, Shape};
use crate::material::Texture;
use crate::sampling::spherical::{RectangleFrame, SphericalRectangle, SphericalTriangle};
use crate::sampling::warp::{square_to_uniform_cone, square_to_uniform_cone_pdf};

/// Below this solid angle (steradians) the spherical warps fall back to area sampling.
pub const MIN_SPHERICAL_SOLID_ANGLE: f32 = 3e-4;

/// Solid-angle sampling (alone or in MIS) samples a rectangle uniformly by area instead from
/// points where area sampling's weight `G = |cos θ_l| / r² = h / r³` (`h` the distance to the
/// rectangle's plane) varies over it by at most this factor `s`
/// ([`RectangleFrame::distance_spread_squared`]). By the Kantorovich inequality,
/// `E[G]·E[1/G] ≤ (1 + s)² / 4s` for `G ∈ [m, s·m]`, so for a light whose integrand is otherwise
/// even the second moment of area sampling is at most `(1 + 2)² / 8 = 1.125` times the
/// solid-angle one at `s = 2`: 12.5 % at worst, about what the spherical rectangle's setup and
/// trigonometry cost (the Cornell box renders 12–14 % faster with every rectangle sampled by
/// area in MIS: docs/benchmarks.md). Chosen on that bound before measuring what it gains.
pub const AREA_SAMPLING_MAX_SPREAD: f32 = 2.0;

/// [`AREA_SAMPLING_MAX_SPREAD`]^(2/3): the bound on `(r_max / r_min)²`.
const AREA_SAMPLING_MAX_DISTANCE_SPREAD_SQUARED: f32 = 1.587_401;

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
    /// A static, world-space tessellated `icosphere` (not moving, not deforming, scaled uniformly)
    /// with this centre and radius (the tessellation is inscribed in it): sampled by the cone
    /// it subtends.
    Sphere { centre: Vec3, radius: f32 },
    /// A `disk-mesh`'s triangle fan: sampled triangle by triangle (an analytic `disk` is sampled as
    /// a disk whatever this says).
    Disk,
    /// A `tube`'s facets: sampled triangle by triangle.
    Tube,
    /// Any other emitter (box, OBJ mesh, a quad that is no rectangle, a moving sphere):
    /// sampled triangle by triangle.
    Mesh,
    /// A `line`'s capsule segments: a [`super::LineLight`], with the technique its scene
    /// fixed, if any.
    Line(Option<super::LineSampling>),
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
    /// One spherical rectangle (triangle 0 gives the corner and the edges); `fixed` holds its
    /// frame and normal when the light does not move (world space, one time step), so the
    /// shading point's rectangle starts from it instead of the triangle.
    Rectangle { fixed: Option<(RectangleFrame, Vec3)> },
    /// The cone around the sphere with this centre and radius.
    Sphere { centre: Vec3, radius: f32 },
    /// Triangle by triangle.
    Triangles,
    /// Analytic spheres, one ∝ area, then by its cone or its area ([`sphere_technique`]).
    Spheres,
    /// Analytic disks, one ∝ area, then uniformly by area.
    Disks,
}

/// How one analytic sphere is sampled from a point, decided by [`sphere_technique`] for both
/// sampling and density.
#[derive(Clone, Copy, Debug)]
enum SphereTechnique {
    /// Uniform in the cone it subtends: axis towards the centre, `1 − cos θ_max`.
    Cone { axis: Vec3, one_minus_cos: f32 },
    /// Uniform on its surface.
    Area,
}

/// The technique for the sphere `(c, r)` seen from `p`: its cone from outside (unless the
/// strategy is `area`), its surface from inside or on it, or when the cone is too thin for f32
/// (`1 − cos θ_max` = 0).
#[inline]
fn sphere_technique(c: Vec3, r: f32, p: Vec3, strategy: LightSampling) -> SphereTechnique {
    let to_c = c - p;
    let d2 = to_c.length_squared();
    if strategy == LightSampling::Area || d2 <= r * r {
        return SphereTechnique::Area;
    }
    let sin2 = r * r / d2;
    let one_minus_cos = sin2 / (1.0 + (1.0 - sin2).max(0.0).sqrt());
    if one_minus_cos.is_nan() || one_minus_cos <= 0.0 {
        return SphereTechnique::Area;
    }
    SphereTechnique::Cone { axis: to_c / d2.sqrt(), one_minus_cos }
}

/// Whether `placement` keeps a sphere a sphere at every time (world space, or instance keys
/// that are similarities and interpolate as such): what sampling an analytic sphere light
/// needs.
pub fn keeps_spheres(placement: &Placement) -> bool {
    fn similar(m: &glam::Affine3A) -> bool {
        let (x, y, z) = (m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis);
        let s = x.length();
        let tol = 1e-5 * s * s;
        (y.length() - s).abs() <= 1e-5 * s
            && (z.length() - s).abs() <= 1e-5 * s
            && x.dot(y).abs() <= tol
            && x.dot(z).abs() <= tol
            && y.dot(z).abs() <= tol
    }
    match placement {
        Placement::World => true,
        Placement::Instance(motion) => match &**motion {
            InstanceMotion::Static(m) => similar(m),
            InstanceMotion::Quaternions(keys) => keys.iter().all(|k| k.is_similarity()),
            // Matrices interpolate entry by entry: only keys that differ by a translation stay similar.
            InstanceMotion::Matrices(keys) => keys.iter().all(|k| similar(k) && k.matrix3 == keys[0].matrix3),
        },
    }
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
    /// Uniform by area over the rectangle `frame` (normal `normal`), from a point far enough
    /// for it ([`AREA_SAMPLING_MAX_SPREAD`]).
    RectangleArea { frame: RectangleFrame, normal: Vec3 },
}

/// The frame and unit normal of the rectangle whose triangle 0 is `[v0, v1, v2]` (corner
/// `v0`, edges `v1 − v0` and `v2 − v1`); `None` if an edge is degenerate.
#[inline]
fn rectangle_of([v0, v1, v2]: [Vec3; 3]) -> Option<(RectangleFrame, Vec3)> {
    let (ex, ey) = (v1 - v0, v2 - v1);
    Some((RectangleFrame::new(v0, ex, ey)?, ex.cross(ey).normalize()))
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
    /// Cumulative triangle (or sphere) areas (at time 0), normalised to end at 1.
    cdf: Vec<f32>,
    /// Total area at time 0.
    area: f32,
    /// The sampling the emitter's shape allows.
    sampled: Sampled,
    /// The object's primitive that the light's first one is: 0 for a light of a whole
    /// object, the triangle's index for a light of one triangle ([`AreaLight::split`]).
    first_prim: u32,
    /// Whether this is one triangle of an emissive mesh split into a light per triangle.
    pub single_triangle: bool,
    /// An emission texture: the radiance at a point is `radiance · texture(uv)`
    /// ([`AreaLight::with_texture`]), with its mean colour for the light's power.
    texture: Option<(Texture, Vec3)>,
}

impl AreaLight {
    /// The light of `object` in `geometry`, which the loader made from a `shape`; `None` if it
    /// has no area, or if it is an analytic sphere whose placement does not keep it a sphere
    /// ([`keeps_spheres`]; the loader refuses those). A `shape` the object's mesh or placement
    /// does not fit (a rectangle that is not two triangles (0,1,2), (0,2,3); an icosphere that
    /// moves or is instanced) is sampled as a mesh; `shape` is ignored for analytic spheres.
    pub fn new(
        geometry: &Geometry,
        object: u32,
        shape: EmitterShape,
        radiance: Vec3,
        two_sided: bool,
    ) -> Option<AreaLight> {
        let o = &geometry.objects[object as usize];
        if matches!(o.shape, Shape::Segments(_)) {
            return None; // a line light (`light::line`)
        }
        let analytic = matches!(o.shape, Shape::Spheres(_) | Shape::Disks(_));
        if analytic && !keeps_spheres(&o.placement) {
            return None;
        }
        let prims = geometry.shape_len(o.shape);
        let mut acc = 0.0f64;
        let mut cdf = Vec::with_capacity(prims);
        for prim in 0..prims as u32 {
            acc += match (geometry.world_sphere(object, prim, 0.0), geometry.world_disk(object, prim, 0.0)) {
                (Some((_, r)), _) => 4.0 * std::f64::consts::PI * (r as f64).powi(2),
                (None, Some((_, _, r))) => std::f64::consts::PI * (r as f64).powi(2),
                (None, None) => triangle_area(geometry.world_triangle(object, prim, 0.0)) as f64,
            };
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
        let sampled = match (o.shape, shape) {
            (Shape::Spheres(_), _) => Sampled::Spheres,
            (Shape::Disks(_), _) => Sampled::Disks,
            (Shape::Mesh(m), EmitterShape::Rectangle)
                if geometry.meshes.get(m).triangles().eq([[0, 1, 2], [0, 2, 3]]) =>
            {
                let still = o.placement == Placement::World && geometry.meshes.get(m).steps() == 1;
                let fixed = still.then(|| rectangle_of(geometry.world_triangle(object, 0, 0.0))).flatten();
                Sampled::Rectangle { fixed }
            }
            (Shape::Mesh(m), EmitterShape::Sphere { centre, radius })
                if o.placement == Placement::World && geometry.meshes.get(m).steps() == 1 && radius > 0.0 =>
            {
                Sampled::Sphere { centre, radius }
            }
            _ => Sampled::Triangles,
        };
        Some(AreaLight {
            object,
            radiance,
            two_sided,
            cdf,
            area,
            sampled,
            first_prim: 0,
            single_triangle: false,
            texture: None,
        })
    }

    /// The same light with radiance `radiance · texture(uv)` at the point of texture
    /// coordinates `uv` (a glTF `emissiveTexture`), as [`crate::material::Material::emitted`]
    /// gives a ray that hits it, so MIS weighs the same value both ways. The light is then
    /// sampled triangle by triangle (the point's triangle gives its `uv`), and its power for
    /// light selection uses the texture's mean colour ([`Texture::mean`]). For mesh emitters
    /// (the loader gives emission textures to glTF meshes only).
    pub fn with_texture(self, texture: Texture) -> AreaLight {
        debug_assert!(!matches!(self.sampled, Sampled::Spheres | Sampled::Disks));
        let mean = texture.mean();
        AreaLight { texture: Some((texture, mean)), sampled: Sampled::Triangles, ..self }
    }

    /// Emitted power for light selection: `π · A · L` (per side), luminance-weighted; `L` with
    /// an emission texture's mean colour.
    pub fn power(&self) -> f32 {
        let sides = if self.two_sided { 2.0 } else { 1.0 };
        let radiance = match &self.texture {
            None => self.radiance,
            Some((_, mean)) => self.radiance * *mean,
        };
        std::f32::consts::PI * self.area * sides * luminance(radiance)
    }

    /// The light split into one light per triangle, for the light tree (an emissive mesh of
    /// thousands of triangles is thousands of lights to it); `None` when the light is not a
    /// mesh sampled triangle by triangle, or has one triangle. Triangle `k` becomes the light
    /// at index `k` of the result, so a hit's primitive finds its light directly.
    pub fn split(&self, geometry: &Geometry) -> Option<Vec<AreaLight>> {
        if !matches!(self.sampled, Sampled::Triangles) || self.cdf.len() < 2 || self.single_triangle {
            return None;
        }
        Some(
            (0..self.cdf.len() as u32)
                .map(|prim| AreaLight {
                    object: self.object,
                    radiance: self.radiance,
                    two_sided: self.two_sided,
                    cdf: vec![1.0],
                    area: triangle_area(geometry.world_triangle(self.object, prim, 0.0)),
                    sampled: Sampled::Triangles,
                    first_prim: prim,
                    single_triangle: true,
                    texture: self.texture.clone(),
                })
                .collect(),
        )
    }

    /// What the light tree knows of this light ([`super::tree`]): a box around its primitives
    /// over the whole motion, its power, and the cone of its triangles' normals when the object
    /// neither moves nor deforms (otherwise, and for spheres, every direction).
    pub fn bounds(&self, geometry: &Geometry) -> LightBounds {
        let o = &geometry.objects[self.object as usize];
        let prims = self.first_prim..self.first_prim + self.cdf.len() as u32;
        let (lo, hi) = match (o.shape, &o.placement) {
            // A triangle of a world-space mesh stays within the hull of its vertices at every
            // time step (positions are interpolated linearly between steps).
            (Shape::Mesh(m), Placement::World) if self.single_triangle => {
                let mesh = geometry.meshes.get(m);
                let tri = mesh.triangle(self.first_prim);
                mesh.position_steps()
                    .flat_map(|step| tri.map(|i| step[i as usize]))
                    .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
            }
            _ => geometry.object_bounds(self.object),
        };
        let fixed = match o.shape {
            Shape::Mesh(m) => o.placement == Placement::World && geometry.meshes.get(m).steps() == 1,
            Shape::Disks(d) => o.placement == Placement::World && geometry.disks[d as usize].steps() == 1,
            Shape::Spheres(_) | Shape::Segments(_) => false,
        };
        let normals = if fixed && !self.is_sphere() {
            // Normals scaled by area (a disk's normal is fixed, so it may move and scale).
            let normal = |prim: u32| match geometry.world_disk(self.object, prim, 0.0) {
                Some((_, n, r)) => n * (std::f32::consts::PI * r * r),
                None => {
                    let t = geometry.world_triangle(self.object, prim, 0.0);
                    (t[1] - t[0]).cross(t[2] - t[0])
                }
            };
            // The area-weighted mean normal as the axis, and the widest normal around it.
            let w = prims.clone().map(normal).sum::<Vec3>().normalize_or_zero();
            if w == Vec3::ZERO {
                Cone::ALL
            } else {
                let cos = prims
                    .map(|prim| normal(prim).normalize_or_zero())
                    .filter(|n| *n != Vec3::ZERO)
                    .fold(1.0f32, |c, n| c.min(n.dot(w)));
                // A little slack for the rounding of the normals.
                Cone { w, cos_theta: (cos - 1e-4).max(-1.0) }
            }
        } else {
            Cone::ALL
        };
        LightBounds { lo, hi, phi: self.power(), normals, cos_theta_e: 0.0, two_sided: self.two_sided }
    }

    /// Whether the emitter is sampled as one spherical rectangle.
    pub fn is_rectangle(&self) -> bool {
        matches!(self.sampled, Sampled::Rectangle { .. })
    }

    /// Whether the emitter is sampled by the cone of its sphere (from points outside it): an
    /// icosphere's circumscribed sphere, or analytic spheres.
    pub fn is_sphere(&self) -> bool {
        matches!(self.sampled, Sampled::Sphere { .. } | Sampled::Spheres)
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
            Sampled::Rectangle { fixed } => {
                let Some((frame, normal)) =
                    fixed.or_else(|| rectangle_of(geometry.world_triangle(self.object, 0, time)))
                else {
                    return Technique::Area;
                };
                // Far away, area sampling is nearly as good and cheaper (AREA_SAMPLING_MAX_SPREAD).
                if frame.distance_spread_squared(p) <= AREA_SAMPLING_MAX_DISTANCE_SPREAD_SQUARED {
                    return Technique::RectangleArea { frame, normal };
                }
                // Its warp loses precision below the minimum solid angle: area sampling then.
                match SphericalRectangle::from_frame(p, &frame) {
                    Some(rect) if rect.solid_angle() >= MIN_SPHERICAL_SOLID_ANGLE => {
                        Technique::Rectangle { rect, corner: frame.corner(), normal }
                    }
                    _ => Technique::Area,
                }
            }
            Sampled::Triangles => Technique::Triangles,
            Sampled::Spheres => unreachable!("analytic spheres are sampled by sphere_technique"),
            Sampled::Disks => unreachable!("analytic disks are sampled by sample_disk"),
        }
    }

    /// Probability of picking the object's triangle `prim` by area (0 if it is not this
    /// light's).
    #[inline]
    fn triangle_probability(&self, prim: usize) -> f32 {
        let Some(k) = prim.checked_sub(self.first_prim as usize).filter(|&k| k < self.cdf.len()) else {
            return 0.0;
        };
        self.cdf[k] - if k == 0 { 0.0 } else { self.cdf[k - 1] }
    }

    /// The object's triangle `u_tri` picks (∝ area), with its probability.
    #[inline]
    fn pick_triangle(&self, u_tri: f32) -> (u32, f32) {
        let k = self.cdf.partition_point(|&c| c <= u_tri).min(self.cdf.len() - 1);
        let prim = self.first_prim as usize + k;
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
        if matches!(self.sampled, Sampled::Spheres) {
            return self.sample_sphere(geometry, p, time, strategy, u_tri, u);
        }
        if matches!(self.sampled, Sampled::Disks) {
            return self.sample_disk(geometry, p, time, u_tri, u);
        }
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
                    own_primitive: None,
                })
            }
            Technique::Rectangle { rect, corner, normal } => {
                let s = rect.sample(u)?;
                let q = intersect_plane(p, s.w, corner, normal)?;
                self.finish(p, q, normal, |_| s.pdf)
            }
            Technique::RectangleArea { frame, normal } => {
                let area = frame.area();
                self.finish(p, frame.point(u), normal, |(d2, cos)| d2 / (area * cos))
            }
            Technique::Triangles => {
                let (prim, p_tri) = self.pick_triangle(u_tri);
                let tri = geometry.world_triangle(self.object, prim, time);
                match spherical_triangle(tri, p) {
                    Some(t) => {
                        let s = t.sample(u)?;
                        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
                        let q = intersect_plane(p, s.w, tri[0], n)?;
                        let ls = self.finish(p, q, n, |_| p_tri * s.pdf)?;
                        Some(self.textured(ls, geometry, prim, barycentrics(tri, q)))
                    }
                    None => self.sample_triangle_area(geometry, prim, p, tri, p_tri, u),
                }
            }
            Technique::Area => {
                let (prim, p_tri) = self.pick_triangle(u_tri);
                let tri = geometry.world_triangle(self.object, prim, time);
                self.sample_triangle_area(geometry, prim, p, tri, p_tri, u)
            }
        }
    }

    /// [`AreaLight::sample`] for analytic spheres.
    #[inline]
    fn sample_sphere(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        strategy: LightSampling,
        u_prim: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        let (prim, p_prim) = self.pick_triangle(u_prim);
        let (c, r) = geometry.world_sphere(self.object, prim, time)?;
        match sphere_technique(c, r, p, strategy) {
            SphereTechnique::Cone { axis, one_minus_cos } => {
                // Uniform in the cone: cos θ = 1 − w with w uniform in [0, 1 − cos θ_max].
                let w = u.x * one_minus_cos;
                let sin = (w * (2.0 - w)).max(0.0).sqrt();
                let (sp, cp) = (std::f32::consts::TAU * u.y).sin_cos();
                let wi = crate::geometry::Frame::from_normal(axis)
                    .to_world(Vec3::new(sin * cp, sin * sp, 1.0 - w))
                    .normalize();
                // The first point of the sphere along it (at the rim, where rounding can miss
                // it, the tangent point).
                let t = intersect_sphere(p, wi, c, r, 0.0, f32::INFINITY).unwrap_or_else(|| (c - p).dot(wi));
                let q = c + (p + wi * t - c).normalize_or_zero() * r;
                let pdf = p_prim / (std::f32::consts::TAU * one_minus_cos);
                self.finish(p, q, (q - c) / r, |_| pdf)
            }
            SphereTechnique::Area => {
                let n = crate::sampling::warp::square_to_uniform_sphere(u);
                let area = 4.0 * std::f32::consts::PI * r * r;
                self.finish(p, c + n * r, n, |(d2, cos)| p_prim / area * d2 / cos)
            }
        }
    }

    /// [`AreaLight::pdf`] for analytic spheres.
    #[inline]
    fn pdf_sphere(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        strategy: LightSampling,
        prim: u32,
        q: Vec3,
    ) -> f32 {
        let Some((c, r)) = geometry.world_sphere(self.object, prim, time) else { return 0.0 };
        let p_prim = self.triangle_probability(prim as usize);
        match sphere_technique(c, r, p, strategy) {
            SphereTechnique::Cone { one_minus_cos, .. } => p_prim / (std::f32::consts::TAU * one_minus_cos),
            SphereTechnique::Area => {
                let to_light = q - p;
                let dist2 = to_light.length_squared();
                let n = (q - c).normalize_or_zero();
                let cos = (n.dot(to_light) / dist2.sqrt()).abs();
                if dist2 <= 0.0 || cos == 0.0 {
                    return 0.0;
                }
                p_prim / (4.0 * std::f32::consts::PI * r * r) * dist2 / cos
            }
        }
    }

    /// [`AreaLight::sample`] for analytic disks: one ∝ area, then a uniform point of it.
    #[inline]
    fn sample_disk(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        u_prim: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        let (prim, p_prim) = self.pick_triangle(u_prim);
        let (c, n, r) = geometry.world_disk(self.object, prim, time)?;
        let area = std::f32::consts::PI * r * r;
        if area.is_nan() || area <= 0.0 || p_prim <= 0.0 {
            return None;
        }
        let d = crate::sampling::warp::square_to_uniform_disk_concentric(u) * r;
        let frame = crate::geometry::Frame::from_normal(n);
        let q = c + frame.s * d.x + frame.t * d.y;
        self.finish(p, q, n, |(d2, cos)| p_prim / area * d2 / cos)
    }

    /// [`AreaLight::pdf`] for analytic disks: the density of [`AreaLight::sample_disk`] at `q`.
    #[inline]
    fn pdf_disk(&self, geometry: &Geometry, p: Vec3, time: f32, prim: u32, q: Vec3) -> f32 {
        let Some((_, n, r)) = geometry.world_disk(self.object, prim, time) else { return 0.0 };
        let to_light = q - p;
        let dist2 = to_light.length_squared();
        let cos = (n.dot(to_light) / dist2.sqrt()).abs();
        if dist2 <= 0.0 || cos == 0.0 || !cos.is_finite() {
            return 0.0;
        }
        self.triangle_probability(prim as usize) / (std::f32::consts::PI * r * r) * dist2 / cos
    }

    /// A uniform point in `tri`, the object's triangle `prim` (picked with probability
    /// `p_tri`), density in solid angle.
    #[inline]
    fn sample_triangle_area(
        &self,
        geometry: &Geometry,
        prim: u32,
        p: Vec3,
        tri: [Vec3; 3],
        p_tri: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        let area = triangle_area(tri);
        if area <= 0.0 || p_tri <= 0.0 {
            return None;
        }
        let b = crate::sampling::warp::square_to_uniform_triangle(u);
        let q = tri[0] * b.x + tri[1] * b.y + tri[2] * (1.0 - b.x - b.y);
        let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
        let ls = self.finish(p, q, n, |(d2, cos)| p_tri / area * d2 / cos)?;
        // `q = v0·b.x + v1·b.y + v2·(1 − b.x − b.y)`: barycentrics (u, v) = (b.y, 1 − b.x − b.y).
        Some(self.textured(ls, geometry, prim, (b.y, 1.0 - b.x - b.y)))
    }

    /// `ls`, a sample of the point at barycentrics `(u, v)` of the object's triangle `prim`,
    /// with the emission texture's value there (unchanged without a texture).
    #[inline]
    fn textured(
        &self,
        mut ls: LightSample,
        geometry: &Geometry,
        prim: u32,
        (u, v): (f32, f32),
    ) -> LightSample {
        if let Some((texture, _)) = &self.texture {
            if let Shape::Mesh(m) = geometry.objects[self.object as usize].shape {
                ls.radiance = self.radiance * texture.eval(geometry.meshes.get(m).uv_at(prim, u, v));
            }
        }
        ls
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
            own_primitive: None,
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
        if matches!(self.sampled, Sampled::Spheres) {
            return self.pdf_sphere(geometry, p, time, strategy, prim, q);
        }
        if matches!(self.sampled, Sampled::Disks) {
            return self.pdf_disk(geometry, p, time, prim, q);
        }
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
            Technique::RectangleArea { frame, .. } => dist2 / (frame.area() * cos),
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

/// The barycentrics `(u, v)` of `q` in `tri` (`q ≈ v0·(1 − u − v) + v1·u + v2·v`, projected
/// onto the triangle's plane), clamped into the triangle.
#[inline]
fn barycentrics(tri: [Vec3; 3], q: Vec3) -> (f32, f32) {
    let (e1, e2, d) = (tri[1] - tri[0], tri[2] - tri[0], q - tri[0]);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let den = d11 * d22 - d12 * d12;
    if den.is_nan() || den <= 0.0 {
        return (0.0, 0.0);
    }
    let u = ((d22 * d1 - d12 * d2) / den).max(0.0);
    let v = ((d11 * d2 - d12 * d1) / den).max(0.0);
    let s = u + v;
    if s > 1.0 {
        (u / s, v / s)
    } else {
        (u, v)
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
            spheres: Vec::new(),
            segments: Vec::new(),
            disks: Vec::new(),
            meshes: vec![mesh].into(),
            objects: vec![Object::mesh(0, Placement::World, TimeRange::FULL)],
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
                let per_triangle = match light.sampled {
                    Sampled::Spheres => false,
                    // A disk of a set may hide another.
                    Sampled::Disks => true,
                    _ => matches!(
                        light.technique(geometry, p, 0.0, strategy),
                        Technique::Triangles | Technique::Area
                    ),
                };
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
        // warps' minimum, so area sampling takes over) and, for the sphere, inside. The
        // rectangle is sampled by its solid angle from the first point (distance spread 1.69)
        // and uniformly by area from the others (about 1, 1.40, 1.07; AREA_SAMPLING_MAX_SPREAD).
        let points = [
            Vec3::new(0.2, 0.0, 0.1),
            Vec3::new(30.0, -60.0, 40.0),
            Vec3::new(0.1, 2.1, 0.0),
            Vec3::new(0.1, -2.0, 0.2),
        ];
        for (name, mesh, shape) in cases {
            let geometry = one_object(mesh);
            let light = AreaLight::new(&geometry, 0, shape, Vec3::ONE, true).unwrap();
            assert_eq!(light.is_rectangle(), name == "rectangle", "{name}");
            assert_eq!(light.is_sphere(), name == "sphere", "{name}");
            if name == "rectangle" {
                let t = |p| light.technique(&geometry, p, 0.0, LightSampling::SolidAngle);
                assert!(matches!(t(points[0]), Technique::Rectangle { .. }));
                assert!(points[1..].iter().all(|&p| matches!(t(p), Technique::RectangleArea { .. })));
            }
            let compared: u32 =
                points.iter().map(|&p| assert_sample_pdf_agree(name, &light, &geometry, p)).sum();
            assert!(compared > 3000, "{name}: only {compared} samples compared");
        }
    }

    /// Analytic disks: the density of every sample equals `pdf` at the point its ray hits
    /// first, from near, far and beside, for every strategy, for a disk that moves and grows
    /// over time steps and for a set of three disks (picked ∝ area); one-sided disks give no
    /// samples from behind.
    #[test]
    fn analytic_disk_sample_and_pdf_agree() {
        use crate::geometry::Disks;
        use glam::Vec4;
        let sets = [
            Disks::one(Vec3::new(0.0, 2.0, 0.0), Vec3::NEG_Y, 0.5),
            Disks {
                steps: vec![vec![Vec4::new(0.0, 2.0, 0.0, 0.5)], vec![Vec4::new(0.5, 2.5, 0.0, 0.8)]],
                normals: vec![Vec3::NEG_Y],
            },
            Disks::new(
                vec![
                    Vec4::new(0.0, 2.0, 0.0, 0.5),
                    Vec4::new(1.5, 2.0, 0.0, 0.2),
                    Vec4::new(-1.5, 2.5, 0.5, 0.3),
                ],
                vec![Vec3::NEG_Y, Vec3::new(-1.0, -1.0, 0.0).normalize(), Vec3::X],
            ),
        ];
        for (k, set) in sets.into_iter().enumerate() {
            let geometry = Geometry {
                disks: vec![set],
                objects: vec![Object::disks(0, Placement::World, TimeRange::FULL)],
                ..Default::default()
            };
            let light = AreaLight::new(&geometry, 0, EmitterShape::Mesh, Vec3::ONE, true).unwrap();
            assert!(!light.is_sphere() && !light.is_rectangle());
            let points = [Vec3::new(0.2, 0.0, 0.1), Vec3::new(30.0, -60.0, 40.0), Vec3::new(3.0, 2.2, 0.0)];
            let compared: u32 = points
                .iter()
                .map(|&p| assert_sample_pdf_agree(&format!("disks {k}"), &light, &geometry, p))
                .sum();
            assert!(compared > 3000, "disks {k}: only {compared} samples compared");
        }
        // One-sided, facing down: nothing from above.
        let geometry = Geometry {
            disks: vec![Disks::one(Vec3::new(0.0, 2.0, 0.0), Vec3::NEG_Y, 0.5)],
            objects: vec![Object::disks(0, Placement::World, TimeRange::FULL)],
            ..Default::default()
        };
        let light = AreaLight::new(&geometry, 0, EmitterShape::Mesh, Vec3::ONE, false).unwrap();
        assert!((light.power() - std::f32::consts::PI * std::f32::consts::PI * 0.25).abs() < 1e-5);
        for i in 0..100 {
            let u = Vec2::new((i as f32 + 0.5) / 100.0, 0.37);
            let above = Vec3::new(0.0, 3.0, 0.0);
            assert!(light.sample(&geometry, above, 0.0, LightSampling::Area, 0.5, u).is_none());
            assert!(light.sample(&geometry, Vec3::ZERO, 0.0, LightSampling::Area, 0.5, u).is_some());
        }
    }

    /// Analytic spheres: the density of every sample equals `pdf` at the point its ray hits
    /// first, from near, far (a cone of 10⁻⁶ sr), inside (area sampling), for every strategy,
    /// for a sphere that moves and grows over time steps (at several times) and for a set of
    /// three spheres (picked ∝ area); and cone samples always reach the sphere.
    #[test]
    fn analytic_sphere_sample_and_pdf_agree() {
        use crate::geometry::Spheres;
        use glam::Vec4;
        let sets = [
            Spheres::one(Vec3::new(0.0, 2.0, 0.0), 0.5),
            Spheres { steps: vec![vec![Vec4::new(0.0, 2.0, 0.0, 0.5)], vec![Vec4::new(0.5, 2.5, 0.0, 0.8)]] },
            Spheres::new(vec![
                Vec4::new(0.0, 2.0, 0.0, 0.5),
                Vec4::new(1.5, 2.0, 0.0, 0.2),
                Vec4::new(-1.5, 2.5, 0.5, 0.3),
            ]),
        ];
        for (k, set) in sets.into_iter().enumerate() {
            let geometry = Geometry {
                spheres: vec![set],
                objects: vec![Object::spheres(0, Placement::World, TimeRange::FULL)],
                ..Default::default()
            };
            let light = AreaLight::new(&geometry, 0, EmitterShape::Mesh, Vec3::ONE, true).unwrap();
            assert!(light.is_sphere());
            let accel = BvhAccel::build(&geometry).unwrap();
            let mut sampler = SamplerConfig::new(SamplerType::Independent, 1, 5).build();
            let points =
                [Vec3::new(0.2, 0.0, 0.1), Vec3::new(300.0, -600.0, 400.0), Vec3::new(0.1, 2.1, 0.0)];
            let mut compared = 0;
            for p in points {
                for time in [0.0, 0.3, 0.9] {
                    for strategy in [LightSampling::Area, LightSampling::SolidAngle, LightSampling::Mis] {
                        for i in 0..500 {
                            sampler.start_pixel_sample(UVec2::ZERO, i);
                            let (u_prim, u) = (sampler.next_1d(), sampler.next_2d());
                            let Some(s) = light.sample(&geometry, p, time, strategy, u_prim, u) else {
                                continue;
                            };
                            assert!(s.dist.is_finite() && s.first_hit.is_none());
                            let hit = accel.intersect(&Ray::new(p, s.wi, time));
                            // From the near point (far from the rim's rounding): every cone
                            // sample reaches the sphere where the sample says.
                            let near = strategy != LightSampling::Area && p == points[0];
                            if near && k != 2 {
                                let hit = hit.expect("a cone sample missed the sphere");
                                let rel = (hit.t - s.dist).abs() / s.dist;
                                assert!(
                                    rel < 1e-4,
                                    "case {k}: cone sample at {} but the ray hits at {}",
                                    s.dist,
                                    hit.t
                                );
                            }
                            // Area samples on the far side are hidden: compare the visible ones.
                            let Some(hit) = hit else { continue };
                            if (hit.t - s.dist).abs() > 1e-4 * s.dist
                                || hit.prim_id != light.pick_triangle(u_prim).0
                            {
                                continue;
                            }
                            let q = p + s.wi * hit.t;
                            // Area densities go as 1/cos θ_light, and the f32 point `p + t·wi`
                            // fixes cos θ_light only to about |p|·ε / r: from 1500 radii (the far
                            // point) that is 10⁻³, too coarse to compare area densities with
                            // (the cone's is constant); near, grazing samples are skipped.
                            let (c, r) = geometry.world_sphere(0, hit.prim_id, time).unwrap();
                            let far_area = strategy == LightSampling::Area && p == points[1];
                            if far_area || ((q - c) / r).dot(s.wi).abs() < 0.05 {
                                continue;
                            }
                            let pdf = light.pdf(&geometry, p, time, strategy, hit.prim_id, q);
                            let rel = (pdf - s.pdf).abs() / s.pdf;
                            assert!(
                                rel < 2e-3,
                                "case {k}, {strategy:?} from {p} at {time}: sample pdf {} but pdf() {pdf}",
                                s.pdf
                            );
                            compared += 1;
                        }
                    }
                }
            }
            assert!(compared > 5000, "case {k}: only {compared} samples compared");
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
        // By the spread of distances (RectangleFrame::distance_spread_squared) against
        // 2^(2/3) = 1.587: from 0.5 below the light's centre (nearest 0.5, farthest corner
        // √(0.25 + 0.5² + 0.35²)) it is 2.49, the spherical rectangle; from the origin, 1 below,
        // 1.3725, and from far away about 1: uniform by area over the rectangle.
        let near = Vec3::new(0.0, 0.5, 0.0);
        assert!(matches!(t(near, LightSampling::SolidAngle), Technique::Rectangle { .. }));
        assert!(matches!(t(near, LightSampling::Mis), Technique::Rectangle { .. }));
        assert!(matches!(t(near, LightSampling::Area), Technique::Area));
        assert!(matches!(t(Vec3::ZERO, LightSampling::SolidAngle), Technique::RectangleArea { .. }));
        assert!(matches!(t(Vec3::ZERO, LightSampling::Area), Technique::Area));
        assert!(matches!(
            t(Vec3::new(30.0, -60.0, 40.0), LightSampling::SolidAngle),
            Technique::RectangleArea { .. }
        ));
        assert!(
            (AREA_SAMPLING_MAX_SPREAD.powf(2.0 / 3.0) - AREA_SAMPLING_MAX_DISTANCE_SPREAD_SQUARED).abs()
                < 1e-6
        );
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

    /// `barycentrics` inverts `v0·(1 − u − v) + v1·u + v2·v`, and clamps points off the
    /// triangle onto it.
    #[test]
    fn barycentrics_invert_the_interpolation() {
        let tri = [Vec3::new(0.3, 1.0, -0.2), Vec3::new(2.0, 1.5, 0.1), Vec3::new(-0.4, 0.2, 1.7)];
        for (u, v) in [(0.2f32, 0.3f32), (0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.45, 0.55), (0.01, 0.9)] {
            let q = tri[0] * (1.0 - u - v) + tri[1] * u + tri[2] * v;
            let (bu, bv) = barycentrics(tri, q);
            assert!((bu - u).abs() < 1e-5 && (bv - v).abs() < 1e-5, "({u}, {v}) gave ({bu}, {bv})");
        }
        let (bu, bv) = barycentrics(tri, tri[0] * -1.0 + tri[1] * 1.5 + tri[2] * 0.5);
        assert!(bu >= 0.0 && bv >= 0.0 && (bu + bv - 1.0).abs() < 1e-5, "({bu}, {bv})");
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
