//! Uniform solid-angle sampling of spherical triangles and spherical rectangles.
//!
//! - Triangle: Arvo 1995, "Stratified Sampling of Spherical Triangles", SIGGRAPH; the inverse
//!   and the numerically careful form follow pbrt-v4 §6.5.4 (`SampleSphericalTriangle`,
//!   `InvertSphericalTriangleSample`).
//! - Rectangle: Ureña, Fajardo & King 2013, "An Area-Preserving Parametrization for Spherical
//!   Rectangles", EGSR; pbrt-v4 §6.5.4 (`SampleSphericalRectangle`). The inverse here uses the
//!   fact that `u0` is the solid-angle fraction of the sub-rectangle left of the point.
//!
//! Both return `None` for degenerate configurations (zero solid angle, point in the plane).

use std::f32::consts::PI;

use glam::{Vec2, Vec3};

/// A sampled direction and its density per steradian.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalSample {
    /// Unit direction from the reference point.
    pub w: Vec3,
    /// Density with respect to solid angle (`1 / Ω`).
    pub pdf: f32,
}

/// Angle between unit vectors, accurate near 0 and π.
#[inline]
fn angle_between(a: Vec3, b: Vec3) -> f32 {
    if a.dot(b) < 0.0 {
        PI - 2.0 * ((a + b).length() / 2.0).min(1.0).asin()
    } else {
        2.0 * ((b - a).length() / 2.0).min(1.0).asin()
    }
}

#[inline]
fn gram_schmidt(v: Vec3, w: Vec3) -> Vec3 {
    v - v.dot(w) * w
}

/// A triangle seen from a reference point, built once for its solid angle and its samples.
#[derive(Clone, Debug)]
pub struct SphericalTriangle {
    a: Vec3,
    b: Vec3,
    c: Vec3,
    n_ab: Vec3,
    alpha: f32,
    area: f32,
}

impl SphericalTriangle {
    /// Triangle `v` seen from `p`; `None` if it subtends no solid angle (degenerate, or `p` in
    /// its plane).
    pub fn new(v: [Vec3; 3], p: Vec3) -> Option<Self> {
        let a = (v[0] - p).try_normalize()?;
        let b = (v[1] - p).try_normalize()?;
        let c = (v[2] - p).try_normalize()?;
        let n_ab = a.cross(b).try_normalize()?;
        let n_bc = b.cross(c).try_normalize()?;
        let n_ca = c.cross(a).try_normalize()?;
        let alpha = angle_between(n_ab, -n_ca);
        let beta = angle_between(n_bc, -n_ab);
        let gamma = angle_between(n_ca, -n_bc);
        let area = alpha + beta + gamma - PI;
        (area > 0.0).then_some(SphericalTriangle { a, b, c, n_ab, alpha, area })
    }

    /// The solid angle Ω it subtends (steradians, > 0).
    #[inline]
    pub fn solid_angle(&self) -> f32 {
        self.area
    }

    /// A direction uniform within its solid angle (Arvo 1995), density `1/Ω`.
    pub fn sample(&self, u: Vec2) -> Option<SphericalSample> {
        let t = self;
        let (a, b, c) = (t.a, t.b, t.c);
        // Pick the sub-triangle area A' = u0·A and find the vertex c' on arc ac that bounds it.
        let ap_pi = PI + u.x * t.area;
        let (sin_alpha, cos_alpha) = t.alpha.sin_cos();
        let (sin_ap, cos_ap) = ap_pi.sin_cos();
        let sin_phi = sin_ap * cos_alpha - cos_ap * sin_alpha;
        let cos_phi = cos_ap * cos_alpha + sin_ap * sin_alpha;
        let k1 = cos_phi + cos_alpha;
        let k2 = sin_phi - sin_alpha * a.dot(b);
        let cos_bp = ((k2 + (k2 * cos_phi - k1 * sin_phi) * cos_alpha)
            / ((k2 * sin_phi + k1 * cos_phi) * sin_alpha))
            .clamp(-1.0, 1.0);
        let sin_bp = (1.0 - cos_bp * cos_bp).max(0.0).sqrt();
        let cp = cos_bp * a + sin_bp * gram_schmidt(c, a).try_normalize()?;
        // Sample uniformly along the arc from b to c' (in cos θ about b).
        let cos_theta = 1.0 - u.y * (1.0 - cp.dot(b));
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let w = cos_theta * b + sin_theta * gram_schmidt(cp, b).try_normalize()?;
        Some(SphericalSample { w: w.normalize(), pdf: 1.0 / t.area })
    }
}

/// Solid angle subtended by triangle `v` seen from `p` (0 if degenerate).
pub fn spherical_triangle_area(v: [Vec3; 3], p: Vec3) -> f32 {
    SphericalTriangle::new(v, p).map_or(0.0, |t| t.area)
}

/// Sample a direction from `p` uniformly within the solid angle of triangle `v` (Arvo 1995).
pub fn sample_spherical_triangle(v: [Vec3; 3], p: Vec3, u: Vec2) -> Option<SphericalSample> {
    SphericalTriangle::new(v, p)?.sample(u)
}

/// Density of [`sample_spherical_triangle`] for a direction inside the triangle (`1/Ω`).
///
/// The caller is responsible for checking that `w` actually points into the triangle.
pub fn spherical_triangle_pdf(v: [Vec3; 3], p: Vec3) -> f32 {
    let area = spherical_triangle_area(v, p);
    if area > 0.0 {
        1.0 / area
    } else {
        0.0
    }
}

/// The `u` that [`sample_spherical_triangle`] maps to direction `w`.
pub fn invert_spherical_triangle_sample(v: [Vec3; 3], p: Vec3, w: Vec3) -> Option<Vec2> {
    let t = SphericalTriangle::new(v, p)?;
    let (a, b, c) = (t.a, t.b, t.c);
    // c' is where the great circle through b and w meets arc ac.
    let mut cp = b.cross(w).cross(c.cross(a)).try_normalize()?;
    if cp.dot(a + c) < 0.0 {
        cp = -cp;
    }
    let u0 = if a.dot(cp) > 0.999_998_5 {
        0.0
    } else {
        let n_cpb = cp.cross(b).try_normalize()?;
        let n_acp = a.cross(cp).try_normalize()?;
        let ap = t.alpha + angle_between(t.n_ab, n_cpb) + angle_between(n_acp, -n_cpb) - PI;
        ap / t.area
    };
    let u1 = (1.0 - w.dot(b)) / (1.0 - cp.dot(b));
    Some(Vec2::new(u0.clamp(0.0, 1.0), u1.clamp(0.0, 1.0)))
}

/// A planar rectangle `corner + s·ex + t·ey`, `s, t ∈ [0, 1]`, seen from a reference point,
/// built once for its solid angle and its samples.
#[derive(Clone, Debug)]
pub struct SphericalRectangle {
    x_axis: Vec3,
    y_axis: Vec3,
    z_axis: Vec3,
    x0: f32,
    x1: f32,
    y0: f32,
    y1: f32,
    z0: f32,
    area: f32,
    b0: f32,
    b1: f32,
    k: f32,
}

/// `atan(y / x)` for `y ≥ 0` (any `x`), in `[0, π]`: Cephes' `atanf` (S. L. Moshier; range
/// reduction to |t| ≤ tan(π/8), then a degree-9 odd polynomial, relative error ≈ 2·10⁻⁷, as
/// exact as f32 allows) written inline, so the spherical rectangle's four corner angles cost
/// no library calls.
#[inline]
fn atan2_upper(y: f32, x: f32) -> f32 {
    const TAN_3PI_8: f32 = 2.414_213_6;
    const TAN_PI_8: f32 = 0.414_213_57;
    debug_assert!(y >= 0.0);
    // atan(y/|x|) in [0, π/2], then mirrored for x < 0.
    let ax = x.abs();
    let (base, t) = if y > TAN_3PI_8 * ax {
        (PI / 2.0, -ax / y)
    } else if y > TAN_PI_8 * ax {
        (PI / 4.0, (y - ax) / (y + ax))
    } else if ax > 0.0 {
        (0.0, y / ax)
    } else {
        (0.0, 0.0) // y = x = 0: no angle; callers never ask
    };
    let z = t * t;
    let a = base
        + ((((8.053_744_5e-2 * z - 1.387_768_6e-1) * z + 1.997_771_1e-1) * z - 3.333_295e-1) * z * t + t);
    if x < 0.0 {
        PI - a
    } else {
        a
    }
}

/// The four interior angles γ0..γ3 of the spherical rectangle of `[x0,x1]×[y0,y1]` at height
/// `z0 < 0`, at the corners (x0,y0), (x1,y0), (x1,y1), (x0,y1) (Ureña et al.'s order: the
/// angle between the planes through the origin and the two edges at that corner).
///
/// With `vij` the corner vectors, the edge planes' normals `v00 × v10`, … are in closed form
/// `n0 ∝ (0, z0, −y0)`, `n1 ∝ (−z0, 0, x1)`, `n2 ∝ (0, −z0, y1)`, `n3 ∝ (z0, 0, −x0)`. So
/// γ0 = ∠(−n0, n1) has `cos ∝ y0·x1` and `sin ∝ |z0|·|v10|`, with the same positive factor
/// `1/(|n0| |n1|)`: γ0 = atan2(|z0|·|v10|, y0·x1), and likewise around. atan2 is well
/// conditioned at every angle, unlike the acos of the dot product.
#[inline]
fn rectangle_angles(x0: f32, x1: f32, y0: f32, y1: f32, z0: f32) -> [f32; 4] {
    let z = z0.abs();
    let z2 = z0 * z0;
    let len = |x: f32, y: f32| (x * x + y * y + z2).sqrt();
    [
        atan2_upper(z * len(x1, y0), y0 * x1),
        atan2_upper(z * len(x1, y1), -x1 * y1),
        atan2_upper(z * len(x0, y1), x0 * y1),
        atan2_upper(z * len(x0, y0), -x0 * y0),
    ]
}

/// Solid angle of the axis-aligned rectangle `[x0,x1]×[y0,y1]` at height `z0 < 0`: the
/// spherical excess γ0 + γ1 + γ2 + γ3 − 2π.
#[inline]
fn rectangle_solid_angle(x0: f32, x1: f32, y0: f32, y1: f32, z0: f32) -> f32 {
    let g = rectangle_angles(x0, x1, y0, y1, z0);
    g[0] + g[1] + g[2] + g[3] - 2.0 * PI
}

/// The part of a [`SphericalRectangle`] that does not depend on the point it is seen from:
/// the rectangle `corner + [0,1]·ex + [0,1]·ey` as its corner, unit edge directions and edge
/// lengths. A light that does not move keeps one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectangleFrame {
    corner: Vec3,
    x_axis: Vec3,
    y_axis: Vec3,
    /// `x_axis × y_axis`.
    z_axis: Vec3,
    exl: f32,
    eyl: f32,
}

impl RectangleFrame {
    /// The corner `[0, 0]`.
    #[inline]
    pub fn corner(&self) -> Vec3 {
        self.corner
    }

    /// The frame of `corner + [0,1]·ex + [0,1]·ey` (`ex ⟂ ey`); `None` if an edge is degenerate.
    #[inline]
    pub fn new(corner: Vec3, ex: Vec3, ey: Vec3) -> Option<Self> {
        let (exl, eyl) = (ex.length(), ey.length());
        let x_axis = (ex / exl).try_normalize()?;
        let y_axis = (ey / eyl).try_normalize()?;
        Some(RectangleFrame { corner, x_axis, y_axis, z_axis: x_axis.cross(y_axis), exl, eyl })
    }

    /// The rectangle's area.
    #[inline]
    pub fn area(&self) -> f32 {
        self.exl * self.eyl
    }

    /// The point at `u ∈ [0, 1)²` of the rectangle (uniform by area for uniform `u`).
    #[inline]
    pub fn point(&self, u: Vec2) -> Vec3 {
        self.corner + self.x_axis * (u.x * self.exl) + self.y_axis * (u.y * self.eyl)
    }

    /// `(r_max / r_min)²` seen from `p`: the squared ratio of the farthest to the nearest
    /// distance from `p` to a point of the rectangle (huge or infinite from a point on it). Area
    /// sampling's weight `|cos θ_l| / r² = h / r³` (`h` the distance to the rectangle's plane)
    /// varies over the rectangle by at most this to the power 3/2.
    #[inline]
    pub fn distance_spread_squared(&self, p: Vec3) -> f32 {
        let d = p - self.corner;
        let (x, y) = (d.dot(self.x_axis), d.dot(self.y_axis));
        let z = d.dot(self.z_axis);
        let (near_x, near_y) = (x - x.clamp(0.0, self.exl), y - y.clamp(0.0, self.eyl));
        let (far_x, far_y) = (x.abs().max((x - self.exl).abs()), y.abs().max((y - self.eyl).abs()));
        let near2 = near_x * near_x + near_y * near_y + z * z;
        let far2 = far_x * far_x + far_y * far_y + z * z;
        if near2 > 0.0 {
            far2 / near2
        } else {
            f32::INFINITY
        }
    }
}

impl SphericalRectangle {
    /// The rectangle `corner + [0,1]·ex + [0,1]·ey` (`ex ⟂ ey`) seen from `p`; `None` if it
    /// subtends (almost) no solid angle.
    #[inline]
    pub fn new(p: Vec3, corner: Vec3, ex: Vec3, ey: Vec3) -> Option<Self> {
        Self::from_frame(p, &RectangleFrame::new(corner, ex, ey)?)
    }

    /// [`SphericalRectangle::new`] from a precomputed [`RectangleFrame`].
    #[inline]
    pub fn from_frame(p: Vec3, frame: &RectangleFrame) -> Option<Self> {
        let RectangleFrame { corner, x_axis, y_axis, mut z_axis, exl, eyl } = *frame;
        let d = corner - p;
        let mut z0 = d.dot(z_axis);
        if z0 > 0.0 {
            z_axis = -z_axis;
            z0 = -z0;
        }
        if z0 >= -1e-7 {
            return None;
        }
        let (x0, y0) = (d.dot(x_axis), d.dot(y_axis));
        let (x1, y1) = (x0 + exl, y0 + eyl);
        let g = rectangle_angles(x0, x1, y0, y1, z0);
        let area = g[0] + g[1] + g[2] + g[3] - 2.0 * PI;
        // b0 = n0.z and b1 = n2.z of the unit edge-plane normals (rectangle_angles).
        (area > 1e-7).then(|| SphericalRectangle {
            x_axis,
            y_axis,
            z_axis,
            x0,
            x1,
            y0,
            y1,
            z0,
            area,
            b0: -y0 / (y0 * y0 + z0 * z0).sqrt(),
            b1: y1 / (y1 * y1 + z0 * z0).sqrt(),
            k: g[2] + g[3],
        })
    }

    /// The solid angle Ω it subtends (steradians, > 0).
    #[inline]
    pub fn solid_angle(&self) -> f32 {
        self.area
    }

    /// A direction uniform within its solid angle (Ureña et al. 2013), density `1/Ω`.
    pub fn sample(&self, u: Vec2) -> Option<SphericalSample> {
        let r = self;
        // Sample the x coordinate so the sub-rectangle [x0, xu] has solid angle u0·Ω.
        let au = u.x * r.area - r.k;
        let (sin_au, cos_au) = au.sin_cos();
        // The paper's fu = n / sin(au) with n = cos(au)·b0 − b1, cu = sign(fu) / √(fu² + b0²)
        // and xu = −cu·z0 / √(1 − cu²), folded into one square root and one division:
        // xu = −z0 · sign(n) · sin(au) / √(n² − (1 − b0²) sin²(au)).
        let n = cos_au * r.b0 - r.b1;
        let den2 = n * n - (1.0 - r.b0 * r.b0) * sin_au * sin_au;
        let xu = (-r.z0 * sin_au.copysign(sin_au * n) / den2.max(f32::MIN_POSITIVE).sqrt()).clamp(r.x0, r.x1);
        // Sample y uniformly in the projected height along that column.
        let dd2 = xu * xu + r.z0 * r.z0;
        let dd = dd2.sqrt();
        let h0 = r.y0 / (dd2 + r.y0 * r.y0).sqrt();
        let h1 = r.y1 / (dd2 + r.y1 * r.y1).sqrt();
        let hv = h0 + u.y * (h1 - h0);
        let hv2 = hv * hv;
        let yv = if hv2 < 1.0 - 1e-6 { (hv * dd) / (1.0 - hv2).sqrt() } else { r.y1 };
        let w = r.to_world(Vec3::new(xu, yv.clamp(r.y0, r.y1), r.z0)).try_normalize()?;
        Some(SphericalSample { w, pdf: 1.0 / r.area })
    }

    fn to_world(&self, l: Vec3) -> Vec3 {
        l.x * self.x_axis + l.y * self.y_axis + l.z * self.z_axis
    }

    fn to_local(&self, w: Vec3) -> Vec3 {
        Vec3::new(w.dot(self.x_axis), w.dot(self.y_axis), w.dot(self.z_axis))
    }
}

/// Solid angle of the rectangle `corner + [0,1]·ex + [0,1]·ey` (ex ⟂ ey) seen from `p`.
pub fn spherical_rectangle_area(p: Vec3, corner: Vec3, ex: Vec3, ey: Vec3) -> f32 {
    SphericalRectangle::new(p, corner, ex, ey).map_or(0.0, |r| r.area)
}

/// Sample a direction from `p` uniformly within the solid angle of the rectangle
/// `corner + s·ex + t·ey` with perpendicular edges `ex ⟂ ey` (Ureña et al. 2013).
pub fn sample_spherical_rectangle(
    p: Vec3,
    corner: Vec3,
    ex: Vec3,
    ey: Vec3,
    u: Vec2,
) -> Option<SphericalSample> {
    SphericalRectangle::new(p, corner, ex, ey)?.sample(u)
}

/// Density of [`sample_spherical_rectangle`] for a direction inside the rectangle (`1/Ω`).
pub fn spherical_rectangle_pdf(p: Vec3, corner: Vec3, ex: Vec3, ey: Vec3) -> f32 {
    let area = spherical_rectangle_area(p, corner, ex, ey);
    if area > 0.0 {
        1.0 / area
    } else {
        0.0
    }
}

/// The `u` that [`sample_spherical_rectangle`] maps to direction `w` (which must hit the
/// rectangle).
pub fn invert_spherical_rectangle_sample(p: Vec3, corner: Vec3, ex: Vec3, ey: Vec3, w: Vec3) -> Option<Vec2> {
    let r = SphericalRectangle::new(p, corner, ex, ey)?;
    let l = r.to_local(w);
    if l.z >= 0.0 {
        return None;
    }
    // Intersect with the plane z = z0.
    let hit = l * (r.z0 / l.z);
    let xu = hit.x.clamp(r.x0, r.x1);
    let yv = hit.y.clamp(r.y0, r.y1);
    let u0 = if xu <= r.x0 { 0.0 } else { rectangle_solid_angle(r.x0, xu, r.y0, r.y1, r.z0) / r.area };
    let dd = (xu * xu + r.z0 * r.z0).sqrt();
    let h0 = r.y0 / (dd * dd + r.y0 * r.y0).sqrt();
    let h1 = r.y1 / (dd * dd + r.y1 * r.y1).sqrt();
    let hv = yv / (dd * dd + yv * yv).sqrt();
    let u1 = (hv - h0) / (h1 - h0);
    Some(Vec2::new(u0.clamp(0.0, 1.0), u1.clamp(0.0, 1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [Vec3; 3] {
        [Vec3::new(-0.5, -0.3, 1.0), Vec3::new(0.7, -0.2, 1.2), Vec3::new(0.1, 0.8, 0.9)]
    }

    #[test]
    fn triangle_samples_hit_the_triangle_and_invert() {
        let (v, p) = (tri(), Vec3::new(0.05, 0.1, -0.2));
        let n = (v[1] - v[0]).cross(v[2] - v[0]);
        for i in 0..20 {
            for j in 0..20 {
                let u = Vec2::new((i as f32 + 0.5) / 20.0, (j as f32 + 0.5) / 20.0);
                let s = sample_spherical_triangle(v, p, u).unwrap();
                // Ray-plane hit, then inside-triangle test with barycentric signs.
                let t = (v[0] - p).dot(n) / s.w.dot(n);
                let x = p + t * s.w;
                let inside = (0..3).all(|k| (v[(k + 1) % 3] - v[k]).cross(x - v[k]).dot(n) >= -1e-4);
                assert!(t > 0.0 && inside, "u={u} misses");
                let back = invert_spherical_triangle_sample(v, p, s.w).unwrap();
                assert!((back - u).abs().max_element() < 2e-3, "{u} -> {back}");
            }
        }
    }

    #[test]
    fn rectangle_samples_hit_the_rectangle_and_invert() {
        let (corner, ex, ey) =
            (Vec3::new(-0.4, -0.3, 1.0), Vec3::new(1.1, 0.0, 0.2), Vec3::new(0.0, 0.8, 0.0));
        let p = Vec3::new(0.3, -0.2, -0.1);
        let n = ex.cross(ey);
        for i in 0..20 {
            for j in 0..20 {
                let u = Vec2::new((i as f32 + 0.5) / 20.0, (j as f32 + 0.5) / 20.0);
                let s = sample_spherical_rectangle(p, corner, ex, ey, u).unwrap();
                let t = (corner - p).dot(n) / s.w.dot(n);
                let x = p + t * s.w - corner;
                let (a, b) = (x.dot(ex) / ex.length_squared(), x.dot(ey) / ey.length_squared());
                assert!(t > 0.0 && (-1e-3..=1.001).contains(&a) && (-1e-3..=1.001).contains(&b));
                let back = invert_spherical_rectangle_sample(p, corner, ex, ey, s.w).unwrap();
                assert!((back - u).abs().max_element() < 2e-3, "{u} -> {back}");
            }
        }
    }

    /// The distance spread against the extremes of a dense grid of the rectangle's points, in
    /// f64, from points beside, above, off a corner and far from it.
    #[test]
    fn the_distance_spread_is_the_grids_farthest_over_nearest_squared() {
        let (corner, ex, ey) =
            (Vec3::new(-0.4, -0.3, 1.0), Vec3::new(1.1, 0.0, 0.2), Vec3::new(0.0, 0.8, 0.0));
        let frame = RectangleFrame::new(corner, ex, ey).unwrap();
        let points = [
            Vec3::new(0.3, -0.2, -0.1),
            Vec3::new(0.1, 0.1, 3.0),
            Vec3::new(-2.0, -1.5, 0.4),
            Vec3::new(20.0, -30.0, 10.0),
        ];
        for p in points {
            let (mut near, mut far) = (f64::INFINITY, 0.0f64);
            let n = 400;
            for i in 0..=n {
                for j in 0..=n {
                    let q = corner.as_dvec3()
                        + ex.as_dvec3() * (i as f64 / n as f64)
                        + ey.as_dvec3() * (j as f64 / n as f64);
                    let d2 = (q - p.as_dvec3()).length_squared();
                    (near, far) = (near.min(d2), far.max(d2));
                }
            }
            let want = far / near;
            let got = frame.distance_spread_squared(p) as f64;
            // The grid's nearest point is at most half a cell (1.4 / 400) from the true one.
            assert!((got - want).abs() < 1e-3 * want, "from {p}: {got}, grid {want}");
        }
        // On the rectangle: no nearest distance (up to rounding).
        assert!(frame.distance_spread_squared(corner + 0.5 * ex + 0.25 * ey) > 1e6);
    }

    /// The inline arctangent against f64's over every quadrant the corner angles use (y ≥ 0).
    #[test]
    fn inline_atan2_is_as_exact_as_f32() {
        let mut worst = 0.0f64;
        for i in 0..=400 {
            for j in -400..=400 {
                let (y, x) = ((i as f32 / 40.0).powi(3), (j as f32 / 40.0).powi(3));
                if x == 0.0 && y == 0.0 {
                    continue;
                }
                let err = (atan2_upper(y, x) as f64 - (y as f64).atan2(x as f64)).abs();
                worst = worst.max(err);
            }
        }
        assert!(worst < 4e-7, "worst error {worst}");
    }

    /// Solid angle of the triangle `a b c` seen from the origin in f64 (Van Oosterom & Strackee
    /// 1983): tan(Ω/2) = |a·(b×c)| / (abc + (a·b)c + (a·c)b + (b·c)a), a formula independent of
    /// the corner angles the code sums.
    fn triangle_solid_angle_f64(a: glam::DVec3, b: glam::DVec3, c: glam::DVec3) -> f64 {
        let (la, lb, lc) = (a.length(), b.length(), c.length());
        let num = a.dot(b.cross(c)).abs();
        let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
        2.0 * num.atan2(den)
    }

    /// Rectangles of every shape and place seen from points all around: the solid angle (the
    /// sum of the inline corner angles) against two f64 Van Oosterom–Strackee triangles of the
    /// same rectangle in its local frame (`x0 … z0`, as f32 holds them), within f32's rounding
    /// of four angles near π (2·10⁻⁶ sr) plus 10⁻⁵ relative. (The frame's own rounding, in
    /// code this does not test, moves Ω by more where the point is within 10⁻³ of an edge.)
    #[test]
    fn rectangle_solid_angle_matches_an_independent_f64_formula() {
        let mut x = 0x9e37_79b9_u32;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x as f32 / u32::MAX as f32
        };
        let mut compared = 0;
        for _ in 0..20_000 {
            let corner = Vec3::new(next() * 4.0 - 2.0, next() * 4.0 - 2.0, next() * 4.0 - 2.0);
            let ex = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize() * (0.05 + 2.0 * next());
            let ey = ex.normalize().any_orthonormal_vector() * (0.05 + 2.0 * next());
            let ey = glam::Quat::from_axis_angle(ex.normalize(), next() * std::f32::consts::TAU) * ey;
            let p = Vec3::new(next() * 3.0 - 1.5, next() * 3.0 - 1.5, next() * 3.0 - 1.5);
            let Some(r) = SphericalRectangle::new(p, corner, ex, ey) else { continue };
            let v = |x: f32, y: f32| glam::DVec3::new(x as f64, y as f64, r.z0 as f64);
            let truth = triangle_solid_angle_f64(v(r.x0, r.y0), v(r.x1, r.y0), v(r.x1, r.y1))
                + triangle_solid_angle_f64(v(r.x0, r.y0), v(r.x1, r.y1), v(r.x0, r.y1));
            let err = (r.solid_angle() as f64 - truth).abs();
            assert!(err <= 2e-6 + 1e-5 * truth, "Ω {} vs {truth} (p {p}, corner {corner})", r.solid_angle());
            compared += 1;
        }
        assert!(compared > 15_000, "only {compared}");
    }

    #[test]
    fn solid_angles_match_closed_forms() {
        // A centred a×b rectangle at distance d: Ω = 4·asin(ab / √((a²+4d²)(b²+4d²))).
        let omega = spherical_rectangle_area(
            Vec3::ZERO,
            Vec3::new(-0.5, -0.5, 1.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        );
        assert!((omega - 4.0 * (1.0f32 / 5.0).asin()).abs() < 1e-4, "{omega}");
        // Octant triangle: Ω = 4π/8.
        let o = spherical_triangle_area([Vec3::X, Vec3::Y, Vec3::Z], Vec3::ZERO);
        assert!((o - PI / 2.0).abs() < 1e-5);
    }
}
