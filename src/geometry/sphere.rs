//! Analytic spheres with motion: centres and radii per time step (Embree's
//! `RTC_GEOMETRY_TYPE_SPHERE_POINT`, a point with a radius), the ray–sphere test the obvhs
//! backend uses, and the surface parametrisation both backends share (pbrt-v4 §6.2).
//!
//! # Hit semantics (both backends)
//!
//! A ray hits a sphere at every parameter `t` with `|o + t·d − c| = r`: from outside at the
//! nearer of the two roots, from inside at the farther one. A root is accepted for
//! `t_min < t ≤ t_max`, the triangles' rule. `Hit::prim_id` is the sphere's index in its
//! [`Spheres`]; `Hit::u` and `Hit::v` are not used for spheres (the obvhs backend sets them to 0;
//! Embree's are ignored): the surface is computed from `t` alone by
//! [`super::Geometry::interaction`], in the sphere's object space at the ray's time:
//!
//! * `n = normalize(p − c)` is both the geometric and the shading normal (outward), taken to
//!   world space by the inverse transpose of the instance transform;
//! * the point is re-projected onto the sphere, `p = c + r·n`, which removes the error of `t`
//!   (pbrt-v4 §6.8.5);
//! * `uv = (φ / 2π, θ / π)` with `θ = acos(n_y) ∈ [0, π]` from the `+y` pole and
//!   `φ = atan2(n_z, n_x) ∈ [0, 2π)`.
//!
//! # The intersection test
//!
//! [`intersect_sphere`] is the formulation of Haines, Günther and Akenine-Möller ("Precision
//! Improvements for Ray/Sphere Intersection", Ray Tracing Gems, ch. 7, 2019), which pbrt-v4
//! also uses (§6.2.2): the discriminant is computed from the squared distance of the centre to
//! the ray's line, `r² − |f − (f·d / d·d) d|²` with `f = o − c`, instead of `b² − 4ac`, which
//! cancels catastrophically for small spheres far from the origin; the two roots come from the
//! numerically stable quadratic formula (`q = −(b + sign(b)·√Δ)/2`, roots `c/q` and `q/a`).
//! Embree's own sphere intersector also works from the distance to the line; the A/B tests
//! (`tests/accel_agreement.rs`) measure the two against each other.

use glam::{Vec2, Vec3, Vec4};

use super::motion::TimeRange;

/// Index of a sphere set in `Geometry::spheres`.
pub type SpheresId = u32;

/// A set of spheres in object space with one `(centre, radius)` array per time step:
/// `steps[s][i] = (x, y, z, r)` (Embree's `RTC_FORMAT_FLOAT4` sphere-point layout). Steps are
/// spread uniformly over the owning object's time range, and centres and radii are interpolated
/// linearly between them (translating and scaling spheres).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Spheres {
    pub steps: Vec<Vec<Vec4>>,
}

impl Spheres {
    /// Static spheres (one time step).
    pub fn new(spheres: Vec<Vec4>) -> Self {
        Spheres { steps: vec![spheres] }
    }

    /// One static sphere.
    pub fn one(centre: Vec3, radius: f32) -> Self {
        Spheres::new(vec![centre.extend(radius)])
    }

    /// Number of time steps.
    pub fn steps(&self) -> usize {
        self.steps.len()
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.steps.first().map_or(0, Vec::len)
    }

    /// Whether there are no spheres.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Centre and radius of sphere `prim` at `time`.
    #[inline]
    pub fn sphere_at(&self, prim: u32, range: &TimeRange, time: f32) -> (Vec3, f32) {
        let s = if self.steps.len() == 1 {
            self.steps[0][prim as usize]
        } else {
            let (step, f) = range.segment(time, self.steps.len());
            self.steps[step][prim as usize].lerp(self.steps[step + 1][prim as usize], f)
        };
        (s.truncate(), s.w)
    }

    /// Object-space box of sphere `prim` over all time steps (the spheres between two steps
    /// lie in the union of the boxes at the steps: centre and radius are linear in time).
    pub fn sphere_bounds(&self, prim: u32) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for step in &self.steps {
            let s = step[prim as usize];
            lo = lo.min(s.truncate() - s.w);
            hi = hi.max(s.truncate() + s.w);
        }
        (lo, hi)
    }

    /// Object-space box of all spheres over all time steps.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for i in 0..self.len() as u32 {
            let (a, b) = self.sphere_bounds(i);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        (lo, hi)
    }
}

/// The ray–sphere test (module doc): the smallest root `t` of `|o + t·d − c| = r` with
/// `t_min < t ≤ t_max`, if any. `d` need not be normalised.
#[inline]
pub fn intersect_sphere(o: Vec3, d: Vec3, centre: Vec3, radius: f32, t_min: f32, t_max: f32) -> Option<f32> {
    let f = o - centre;
    let a = d.length_squared();
    if a == 0.0 {
        return None;
    }
    let b = -f.dot(d); // −b/2 of the textbook quadratic
    let r2 = radius * radius;
    // Squared distance from the centre to the ray's line, without cancellation.
    let l = f + d * (b / a);
    let disc = r2 - l.length_squared(); // the discriminant / (4a)
    if disc < 0.0 {
        return None;
    }
    let c = f.length_squared() - r2;
    let q = b + (a * disc).sqrt().copysign(b);
    let (t0, t1) = if q == 0.0 {
        (0.0, 0.0)
    } else {
        let (x, y) = (c / q, q / a);
        if x <= y {
            (x, y)
        } else {
            (y, x)
        }
    };
    if t0 > t_min && t0 <= t_max {
        Some(t0)
    } else if t1 > t_min && t1 <= t_max {
        Some(t1)
    } else {
        None
    }
}

/// The `(u, v)` of the outward unit normal `n` of a sphere in its object space (module doc).
#[inline]
pub fn sphere_uv(n: Vec3) -> Vec2 {
    let mut phi = n.z.atan2(n.x);
    if phi < 0.0 {
        phi += std::f32::consts::TAU;
    }
    let u = (phi / std::f32::consts::TAU).min(1.0 - f32::EPSILON / 2.0);
    Vec2::new(u, n.y.clamp(-1.0, 1.0).acos() / std::f32::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_from_outside_and_inside() {
        let c = Vec3::new(0.0, 0.0, -5.0);
        let t = intersect_sphere(Vec3::ZERO, Vec3::NEG_Z, c, 1.0, 0.0, f32::INFINITY).unwrap();
        assert!((t - 4.0).abs() < 1e-6, "{t}");
        // Unnormalised direction: t scales.
        let t = intersect_sphere(Vec3::ZERO, Vec3::NEG_Z * 2.0, c, 1.0, 0.0, f32::INFINITY).unwrap();
        assert!((t - 2.0).abs() < 1e-6, "{t}");
        // From inside: the far root.
        let t = intersect_sphere(c, Vec3::X, c, 1.0, 0.0, f32::INFINITY).unwrap();
        assert!((t - 1.0).abs() < 1e-6, "{t}");
        // Behind, beyond t_max, and past the side.
        assert!(intersect_sphere(Vec3::ZERO, Vec3::Z, c, 1.0, 0.0, f32::INFINITY).is_none());
        assert!(intersect_sphere(Vec3::ZERO, Vec3::NEG_Z, c, 1.0, 0.0, 3.9).is_none());
        assert!(intersect_sphere(Vec3::new(1.01, 0.0, 0.0), Vec3::NEG_Z, c, 1.0, 0.0, 10.0).is_none());
        // Past the near root, t_min selects the far one.
        let t = intersect_sphere(Vec3::ZERO, Vec3::NEG_Z, c, 1.0, 4.5, f32::INFINITY).unwrap();
        assert!((t - 6.0).abs() < 1e-5, "{t}");
    }

    /// The case the formulation is for: a small sphere far from the ray origin, hit to f32
    /// precision across its whole disk (compared with the exact distance in f64).
    #[test]
    fn small_far_sphere_is_hit_accurately() {
        let c = Vec3::new(0.0, 0.0, -1.0e4);
        let r = 1.0e-2;
        for k in 0..100 {
            let x = r * 0.99 * (k as f32 / 100.0);
            let o = Vec3::new(x, 0.0, 0.0);
            let t = intersect_sphere(o, Vec3::NEG_Z, c, r, 0.0, f32::INFINITY).expect("missed");
            let exact = 1.0e4 - ((r as f64).powi(2) - (x as f64).powi(2)).sqrt();
            assert!(((t as f64 - exact) / exact).abs() < 1e-6, "x = {x}: t = {t}, exact {exact}");
        }
    }

    #[test]
    fn uv_parametrisation() {
        assert!((sphere_uv(Vec3::Y).y).abs() < 1e-6);
        assert!((sphere_uv(Vec3::NEG_Y).y - 1.0).abs() < 1e-6);
        let e = sphere_uv(Vec3::X);
        assert!(e.x.abs() < 1e-6 && (e.y - 0.5).abs() < 1e-6, "{e}");
        assert!((sphere_uv(Vec3::Z).x - 0.25).abs() < 1e-6);
        assert!((sphere_uv(Vec3::NEG_Z).x - 0.75).abs() < 1e-6);
        assert!(sphere_uv(Vec3::new(1.0, 0.0, -1e-9).normalize()).x < 1.0);
    }

    #[test]
    fn motion_interpolates_centre_and_radius() {
        let s =
            Spheres { steps: vec![vec![Vec4::new(0.0, 0.0, 0.0, 1.0)], vec![Vec4::new(2.0, 0.0, 0.0, 3.0)]] };
        let (c, r) = s.sphere_at(0, &TimeRange::FULL, 0.25);
        assert!((c - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-6 && (r - 1.5).abs() < 1e-6);
        assert_eq!(s.bounds(), (Vec3::new(-1.0, -3.0, -3.0), Vec3::new(5.0, 3.0, 3.0)));
    }
}
