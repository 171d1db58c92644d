//! Analytic disks with motion: centres and radii per time step, one normal per disk (Embree's
//! `RTC_GEOMETRY_TYPE_ORIENTED_DISC_POINT`, a point with a radius and a normal), the ray–disk
//! test the obvhs backend uses, and the surface parametrisation both backends share (pbrt-v4
//! §6.4, "Disks").
//!
//! # Hit semantics (both backends)
//!
//! A disk is the set of points `q` of the plane through its centre `c` with unit normal `n`
//! with `|q − c| < r`. A ray hits it at `t = (c − o)·n / (d·n)` when `d·n ≠ 0`, the point
//! `o + t·d` lies strictly inside the rim, and `t_min < t ≤ t_max` (the triangles' rule). A
//! disk is seen from both sides, as triangles are. `Hit::prim_id` is the disk's index in its
//! [`Disks`]; `Hit::u` and `Hit::v` are not used (the obvhs backend sets them to 0; Embree's
//! are ignored): the surface is computed from `t` alone by [`super::Geometry::interaction`], in
//! the disk's object space at the ray's time:
//!
//! * `n` is both the geometric and the shading normal, whichever side the ray came from (the
//!   disk's front, as a triangle's `ng` is its front), taken to world space by the inverse
//!   transpose of the instance transform; the side a ray sees is the sign of `n·d`, and a
//!   one-sided emitter emits on the front;
//! * the point is projected onto the disk's plane, `p = c + (q − n (q·n))` with `q = o + t·d − c`,
//!   which removes the error of `t` along the normal;
//! * `uv = (φ / 2π, 1 − ρ / r)` (pbrt-v4's disk with no inner radius): `ρ = |p − c|` and `φ ∈
//!   [0, 2π)` the angle of `p − c` from the first axis `s` of `Frame::from_normal(n)` towards its
//!   second `t`, so `v = 1` at the centre and `0` on the rim.
//!
//! # The intersection test
//!
//! [`intersect_disk`] is pbrt-v4's (§6.4.2) in the disk's own frame: the plane is intersected
//! from the origin relative to the centre, `f = o − c`, so `t = −f·n / d·n` and the in-plane
//! offset `f + t·d` are computed from quantities of the disk's size rather than from absolute
//! coordinates; the rim test compares `|f + t·d|²` with `r²`. Embree's oriented-disc
//! intersector computes the same `t` and tests `|o + t·d − c|² < r²`; the A/B tests
//! (`tests/disks.rs`) measure the two against each other.

use glam::{Vec2, Vec3, Vec4};

use super::frame::Frame;
use super::motion::TimeRange;

/// Index of a disk set in `Geometry::disks`.
pub type DisksId = u32;

/// A set of disks in object space with one `(centre, radius)` array per time step:
/// `steps[s][i] = (x, y, z, r)` (Embree's `RTC_FORMAT_FLOAT4` point layout), and one unit
/// normal per disk, the same at every step. Steps are spread uniformly over the owning object's
/// time range, and centres and radii are interpolated linearly between them (translating and
/// scaling disks; instance motion keys rotate them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disks {
    pub steps: Vec<Vec<Vec4>>,
    /// The unit normal (front side) of each disk.
    pub normals: Vec<Vec3>,
}

impl Disks {
    /// Static disks (one time step).
    pub fn new(disks: Vec<Vec4>, normals: Vec<Vec3>) -> Self {
        Disks { steps: vec![disks], normals }
    }

    /// One static disk (`normal` is normalised).
    pub fn one(centre: Vec3, normal: Vec3, radius: f32) -> Self {
        Disks::new(vec![centre.extend(radius)], vec![normal.normalize()])
    }

    /// Number of time steps.
    pub fn steps(&self) -> usize {
        self.steps.len()
    }

    /// Number of disks.
    pub fn len(&self) -> usize {
        self.steps.first().map_or(0, Vec::len)
    }

    /// Whether there are no disks.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Centre, unit normal and radius of disk `prim` at `time`.
    #[inline]
    pub fn disk_at(&self, prim: u32, range: &TimeRange, time: f32) -> (Vec3, Vec3, f32) {
        let s = if self.steps.len() == 1 {
            self.steps[0][prim as usize]
        } else {
            let (step, f) = range.segment(time, self.steps.len());
            self.steps[step][prim as usize].lerp(self.steps[step + 1][prim as usize], f)
        };
        (s.truncate(), self.normals[prim as usize], s.w)
    }

    /// Object-space box of disk `prim` over all time steps: at each step the disk's exact box,
    /// `c ± r·√(1 − n_i²)` per axis (the disks between two steps lie in the union of the boxes
    /// at the steps: centre and radius are linear in time, the normal fixed).
    pub fn disk_bounds(&self, prim: u32) -> (Vec3, Vec3) {
        let n = self.normals[prim as usize];
        let extent = (Vec3::ONE - n * n).max(Vec3::ZERO);
        let extent = Vec3::new(extent.x.sqrt(), extent.y.sqrt(), extent.z.sqrt());
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for step in &self.steps {
            let s = step[prim as usize];
            // A relative ulp-sized margin so that rounding never puts the rim outside.
            let e = extent * s.w * (1.0 + 1e-6) + Vec3::splat(s.w * 1e-7);
            lo = lo.min(s.truncate() - e);
            hi = hi.max(s.truncate() + e);
        }
        (lo, hi)
    }

    /// Object-space box of all disks over all time steps.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for i in 0..self.len() as u32 {
            let (a, b) = self.disk_bounds(i);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        (lo, hi)
    }
}

/// The ray–disk test (module doc): `t` of the point where `o + t·d` crosses the disk `(c, n,
/// r)`, if it is strictly inside the rim and `t_min < t ≤ t_max`. `d` need not be normalised;
/// `n` must be a unit vector.
#[inline]
pub fn intersect_disk(o: Vec3, d: Vec3, c: Vec3, n: Vec3, r: f32, t_min: f32, t_max: f32) -> Option<f32> {
    let denom = d.dot(n);
    if denom == 0.0 {
        return None;
    }
    let f = o - c;
    let t = -f.dot(n) / denom;
    // NaN fails both comparisons.
    if !(t > t_min && t <= t_max) {
        return None;
    }
    let q = f + d * t;
    (q.length_squared() < r * r).then_some(t)
}

/// The point and `(u, v)` of the disk `(c, n, r)` nearest to `p` (`p` projected onto its
/// plane; module doc).
#[inline]
pub fn disk_surface(p: Vec3, c: Vec3, n: Vec3, r: f32) -> (Vec3, Vec2) {
    let q = p - c;
    let q = q - n * q.dot(n);
    let frame = Frame::from_normal(n);
    let mut phi = q.dot(frame.t).atan2(q.dot(frame.s));
    if phi < 0.0 {
        phi += std::f32::consts::TAU;
    }
    let u = (phi / std::f32::consts::TAU).min(1.0 - f32::EPSILON / 2.0);
    let v = (1.0 - q.length() / r).clamp(0.0, 1.0);
    (c + q, Vec2::new(u, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_the_rim_from_both_sides() {
        let (c, n) = (Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        let t = intersect_disk(Vec3::ZERO, Vec3::NEG_Z, c, n, 1.0, 0.0, f32::INFINITY).unwrap();
        assert!((t - 5.0).abs() < 1e-6, "{t}");
        // From behind (the back side), and with an unnormalised direction.
        let t =
            intersect_disk(Vec3::new(0.5, 0.0, -10.0), Vec3::Z * 2.0, c, n, 1.0, 0.0, f32::INFINITY).unwrap();
        assert!((t - 2.5).abs() < 1e-6, "{t}");
        // Outside the rim, parallel, behind the origin, beyond t_max, at t_min.
        assert!(intersect_disk(Vec3::new(1.01, 0.0, 0.0), Vec3::NEG_Z, c, n, 1.0, 0.0, 10.0).is_none());
        assert!(intersect_disk(Vec3::new(0.0, 0.0, -5.0), Vec3::X, c, n, 1.0, 0.0, 10.0).is_none());
        assert!(intersect_disk(Vec3::ZERO, Vec3::Z, c, n, 1.0, 0.0, f32::INFINITY).is_none());
        assert!(intersect_disk(Vec3::ZERO, Vec3::NEG_Z, c, n, 1.0, 0.0, 4.9).is_none());
        assert!(intersect_disk(Vec3::ZERO, Vec3::NEG_Z, c, n, 1.0, 5.0, 10.0).is_none());
    }

    /// A small disk far from the origin of the coordinates, hit near its rim: inside or
    /// outside as the exact answer (f64, for the f32 ray as given) says, for every ray that
    /// passes farther than 10⁻³ r from the rim (10⁻⁵ absolute, a sixth of an ulp of the
    /// coordinates: `o + t·d − c` computed in f32 would misjudge many of them).
    #[test]
    fn small_far_disk_edges_are_exact() {
        let c = Vec3::new(1.0e3, 2.0e3, -1.0e3);
        let n = Vec3::new(1.0, 2.0, 2.0).normalize();
        let r = 1.0e-2;
        let frame = Frame::from_normal(n);
        let mut checked = 0;
        for k in 0..256 {
            let a = k as f32 / 256.0 * std::f32::consts::TAU;
            let dir = frame.s * a.cos() + frame.t * a.sin();
            for j in 0..40 {
                let rho = r * (0.99 + 0.0005 * j as f32);
                let target = c + dir * rho;
                let o = target + n * 3.0 + frame.s * 0.5;
                let d = target - o;
                // The exact crossing of this f32 ray with the plane, in f64.
                let (o64, d64, c64, n64) = (o.as_dvec3(), d.as_dvec3(), c.as_dvec3(), n.as_dvec3());
                let t = (c64 - o64).dot(n64) / d64.dot(n64);
                let exact = (o64 + d64 * t - c64).length();
                if (exact - r as f64).abs() < 1e-3 * r as f64 {
                    continue;
                }
                let hit = intersect_disk(o, d, c, n, r, 0.0, f32::INFINITY);
                assert_eq!(hit.is_some(), exact < r as f64, "angle {a}, ρ = {rho}: exact {exact}");
                if let Some(t_hit) = hit {
                    assert!((t_hit as f64 - t).abs() < 1e-5, "t = {t_hit} vs {t}");
                }
                checked += 1;
            }
        }
        assert!(checked > 8000, "only {checked} rays checked");
    }

    #[test]
    fn uv_parametrisation() {
        let (c, n, r) = (Vec3::new(1.0, 2.0, 3.0), Vec3::Y, 2.0);
        let f = Frame::from_normal(n);
        let (p, uv) = disk_surface(c + f.s * 1.0 + n * 1e-3, c, n, r);
        assert!(
            (p - (c + f.s)).length() < 1e-6 && uv.x.abs() < 1e-6 && (uv.y - 0.5).abs() < 1e-6,
            "{p} {uv}"
        );
        let (_, uv) = disk_surface(c + f.t * 2.0, c, n, r);
        assert!((uv.x - 0.25).abs() < 1e-6 && uv.y.abs() < 1e-6, "{uv}");
        let (_, uv) = disk_surface(c - f.t * 0.5, c, n, r);
        assert!((uv.x - 0.75).abs() < 1e-6 && (uv.y - 0.75).abs() < 1e-6, "{uv}");
        assert!(disk_surface(c + f.s - f.t * 1e-9, c, n, r).1.x < 1.0);
    }

    #[test]
    fn bounds_are_tight_and_follow_motion() {
        let d = Disks {
            steps: vec![vec![Vec4::new(0.0, 0.0, 0.0, 1.0)], vec![Vec4::new(2.0, 0.0, 0.0, 3.0)]],
            normals: vec![Vec3::Y],
        };
        let (c, n, r) = d.disk_at(0, &TimeRange::FULL, 0.25);
        assert!((c - Vec3::new(0.5, 0.0, 0.0)).length() < 1e-6 && n == Vec3::Y && (r - 1.5).abs() < 1e-6);
        let (lo, hi) = d.bounds();
        assert!((lo - Vec3::new(-1.0, 0.0, -3.0)).abs().max_element() < 1e-5, "{lo}");
        assert!((hi - Vec3::new(5.0, 0.0, 3.0)).abs().max_element() < 1e-5, "{hi}");
        assert!(lo.y < 0.0 && hi.y > 0.0, "a flat box still has some thickness");
    }
}
