//! Line segments with a radius — capsules — with motion: two endpoints `(x, y, z, r)` per
//! segment and time step (Embree's `RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE` with its
//! `RTC_FORMAT_FLOAT4` vertex layout), the ray–capsule test the obvhs backend uses, and the
//! surface parametrisation both backends share. They are what a line light (`light::line`)
//! emits from.
//!
//! # Shape
//!
//! Segment `k` of a [`Segments`] set joins vertices `2k` and `2k + 1`; both carry the same
//! radius `r` (the loader and `accel::validate` refuse anything else), so the shape is a
//! capsule: the cylinder of radius `r` around the segment `a → b`, closed by the two
//! hemispheres of radius `r` around `a` and `b`. That is exactly Embree's round linear curve
//! for a segment with no neighbours (Embree API reference, "RTC_GEOMETRY_TYPE_*_CURVE": a
//! round linear segment is a cone between two spheres, here with equal radii; neighbourhood
//! is taken from the index buffer, and the segments' start indices `0, 2, 4, …` never share a
//! vertex, so every segment keeps both end caps).
//!
//! # Hit semantics (both backends)
//!
//! A hit is any `t` with `o + t·d` on the capsule's boundary, accepted for
//! `t_min < t ≤ t_max` (the triangles' rule): from outside at the nearer boundary point, from
//! inside at the farther. `Hit::prim_id` is the segment's index; `Hit::u`, `Hit::v` are not
//! used (the obvhs backend sets them to 0; Embree's curve parameters are ignored): the surface
//! is computed from `t` alone by [`super::Geometry::interaction`], in object space at the ray's
//! time. With `s = (p − a)·â` the point's coordinate along the axis (`â = (b − a)/ℓ`) and
//! `c = a + clamp(s, 0, ℓ)·â` the nearest point of the segment:
//!
//! * `n = normalize(p − c)` is the geometric and the shading normal (outward);
//! * the point is re-projected onto the surface, `p = c + r·n`;
//! * `uv = (clamp(s/ℓ, 0, 1), φ/2π)`, `φ ∈ [0, 2π)` the angle of `n` around the axis in the
//!   frame [`super::Frame::from_normal`]`(â)` (from its `s` towards its `t` axis);
//! * `SurfaceInteraction::emits` is false on the end caps (`s < 0` or `s > ℓ`): a line light
//!   is the thin cylinder, and its caps are dark.
//!
//! # The intersection test
//!
//! [`intersect_capsule`] tests the three pieces of the boundary separately and keeps the
//! closest accepted root: the infinite cylinder (roots whose axis coordinate lies in `[0, ℓ]`)
//! and the spheres at `a` (roots with `s ≤ 0`) and `b` (`s ≥ ℓ`). Each quadratic is solved as
//! the sphere test is (`geometry::sphere`, Haines et al., Ray Tracing Gems ch. 7): the
//! cylinder's in the plane perpendicular to the axis, with the discriminant taken from the
//! squared distance of the axis to the ray's line in that plane (no `b² − 4ac` cancellation),
//! and the stable quadratic formula for the roots. Because every boundary point belongs to
//! exactly one piece (up to the seams, where both give the same `t`), rays from inside see the
//! far wall, and `t_min` past the near root selects the far one, as for spheres.

use glam::{Vec2, Vec3, Vec4};

use super::motion::TimeRange;
use super::Frame;

/// Index of a segment set in `Geometry::segments`.
pub type SegmentsId = u32;

/// A set of capsule segments in object space with one vertex array per time step:
/// `steps[s][2k]` and `steps[s][2k + 1]` are the ends `(x, y, z, r)` of segment `k` (equal
/// radii). Steps are spread uniformly over the owning object's time range, and vertices are
/// interpolated linearly between them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Segments {
    pub steps: Vec<Vec<Vec4>>,
}

impl Segments {
    /// Static segments (one time step): `(from, to, radius)` each.
    pub fn new(segments: &[(Vec3, Vec3, f32)]) -> Self {
        Segments { steps: vec![segments.iter().flat_map(|&(a, b, r)| [a.extend(r), b.extend(r)]).collect()] }
    }

    /// One static segment.
    pub fn one(from: Vec3, to: Vec3, radius: f32) -> Self {
        Segments::new(&[(from, to, radius)])
    }

    /// Number of time steps.
    pub fn steps(&self) -> usize {
        self.steps.len()
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.steps.first().map_or(0, Vec::len) / 2
    }

    /// Whether there are no segments.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Ends and radius of segment `prim` at `time`.
    #[inline]
    pub fn segment_at(&self, prim: u32, range: &TimeRange, time: f32) -> (Vec3, Vec3, f32) {
        let i = 2 * prim as usize;
        let (a, b) = if self.steps.len() == 1 {
            (self.steps[0][i], self.steps[0][i + 1])
        } else {
            let (step, f) = range.segment(time, self.steps.len());
            let (s0, s1) = (&self.steps[step], &self.steps[step + 1]);
            (s0[i].lerp(s1[i], f), s0[i + 1].lerp(s1[i + 1], f))
        };
        (a.truncate(), b.truncate(), a.w)
    }

    /// Object-space box of segment `prim` over all time steps (a capsule lies in the box of
    /// its two end spheres; between steps the ends move linearly, so the union of the boxes at
    /// the steps bounds every time).
    pub fn segment_bounds(&self, prim: u32) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for step in &self.steps {
            for v in &step[2 * prim as usize..2 * prim as usize + 2] {
                lo = lo.min(v.truncate() - v.w);
                hi = hi.max(v.truncate() + v.w);
            }
        }
        (lo, hi)
    }

    /// Object-space box of all segments over all time steps.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for i in 0..self.len() as u32 {
            let (a, b) = self.segment_bounds(i);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        (lo, hi)
    }
}

/// The two roots `t0 ≤ t1` of `|f + t·d|² = r²` (`a = d·d > 0`), by the sphere test's
/// formulation, or `None` if the line misses.
#[inline]
fn roots(f: Vec3, d: Vec3, a: f32, r: f32) -> Option<(f32, f32)> {
    let b = -f.dot(d);
    let l = f + d * (b / a);
    let disc = r * r - l.length_squared();
    if disc < 0.0 {
        return None;
    }
    let c = f.length_squared() - r * r;
    let q = b + (a * disc).sqrt().copysign(b);
    if q == 0.0 {
        return Some((0.0, 0.0));
    }
    let (x, y) = (c / q, q / a);
    Some(if x <= y { (x, y) } else { (y, x) })
}

/// The ray–capsule test (module doc): the smallest `t` in `(t_min, t_max]` with `o + t·d` on
/// the boundary of the capsule of radius `r` around `a → b`. `d` need not be normalised.
#[inline]
pub fn intersect_capsule(o: Vec3, d: Vec3, a: Vec3, b: Vec3, r: f32, t_min: f32, t_max: f32) -> Option<f32> {
    let axis = b - a;
    let len = axis.length();
    if d.length_squared() == 0.0 || len == 0.0 {
        return None;
    }
    let w = axis / len;
    let f = o - a;
    let (fs, ds) = (f.dot(w), d.dot(w));
    let mut best = None::<f32>;
    let mut keep = |t: f32, ok: bool| {
        if ok && t > t_min && t <= t_max && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    // The cylinder, in the plane perpendicular to the axis.
    let (fp, dp) = (f - w * fs, d - w * ds);
    let ap = dp.length_squared();
    if ap > 0.0 {
        if let Some((t0, t1)) = roots(fp, dp, ap, r) {
            for t in [t0, t1] {
                let s = fs + t * ds;
                keep(t, (0.0..=len).contains(&s));
            }
        }
    }
    // The end spheres, each where it is outside the cylinder's slab.
    let a2 = d.length_squared();
    if let Some((t0, t1)) = roots(f, d, a2, r) {
        for t in [t0, t1] {
            keep(t, fs + t * ds <= 0.0);
        }
    }
    if let Some((t0, t1)) = roots(o - b, d, a2, r) {
        for t in [t0, t1] {
            keep(t, fs + t * ds >= len);
        }
    }
    best
}

/// The surface of the capsule `a → b` (radius `r`) at a point `p` near it (module doc):
/// the re-projected point, the outward normal, `uv`, and whether the point is on the
/// cylinder (not on a cap).
#[inline]
pub fn capsule_surface(p: Vec3, a: Vec3, b: Vec3, r: f32) -> (Vec3, Vec3, Vec2, bool) {
    let axis = b - a;
    let len = axis.length();
    let w = if len > 0.0 { axis / len } else { Vec3::Z };
    let s = (p - a).dot(w);
    let c = a + w * s.clamp(0.0, len);
    let mut n = (p - c).normalize_or_zero();
    if n == Vec3::ZERO {
        n = Frame::from_normal(w).s;
    }
    let frame = Frame::from_normal(w);
    let mut phi = n.dot(frame.t).atan2(n.dot(frame.s));
    if phi < 0.0 {
        phi += std::f32::consts::TAU;
    }
    let u = if len > 0.0 { (s / len).clamp(0.0, 1.0) } else { 0.0 };
    let v = (phi / std::f32::consts::TAU).min(1.0 - f32::EPSILON / 2.0);
    (c + n * r, n, Vec2::new(u, v), (0.0..=len).contains(&s))
}

#[cfg(test)]
mod tests {
    use super::*;

    const A: Vec3 = Vec3::new(-1.0, 0.0, -5.0);
    const B: Vec3 = Vec3::new(1.0, 0.0, -5.0);

    #[test]
    fn hits_side_caps_and_inside() {
        let inf = f32::INFINITY;
        // The side, from outside: r = 0.5 in front of the axis at z = −5.
        let t = intersect_capsule(Vec3::ZERO, Vec3::NEG_Z, A, B, 0.5, 0.0, inf).unwrap();
        assert!((t - 4.5).abs() < 1e-6, "{t}");
        // Unnormalised direction: t scales.
        let t = intersect_capsule(Vec3::ZERO, Vec3::NEG_Z * 2.0, A, B, 0.5, 0.0, inf).unwrap();
        assert!((t - 2.25).abs() < 1e-6, "{t}");
        // A cap, from beyond the end along the axis: the sphere around B, at x = 1.5.
        let t = intersect_capsule(Vec3::new(5.0, 0.0, -5.0), Vec3::NEG_X, A, B, 0.5, 0.0, inf).unwrap();
        assert!((t - 3.5).abs() < 1e-6, "{t}");
        // Along the axis from inside: the far cap.
        let t = intersect_capsule(Vec3::new(0.0, 0.0, -5.0), Vec3::X, A, B, 0.5, 0.0, inf).unwrap();
        assert!((t - 1.5).abs() < 1e-6, "{t}");
        // From inside across: the far wall.
        let t = intersect_capsule(Vec3::new(0.0, 0.0, -5.0), Vec3::Y, A, B, 0.5, 0.0, inf).unwrap();
        assert!((t - 0.5).abs() < 1e-6, "{t}");
        // t_min past the near wall selects the far one; beyond t_max, past the side, behind.
        let t = intersect_capsule(Vec3::ZERO, Vec3::NEG_Z, A, B, 0.5, 4.6, inf).unwrap();
        assert!((t - 5.5).abs() < 1e-5, "{t}");
        assert!(intersect_capsule(Vec3::ZERO, Vec3::NEG_Z, A, B, 0.5, 0.0, 4.4).is_none());
        assert!(intersect_capsule(Vec3::new(1.6, 0.0, 0.0), Vec3::NEG_Z, A, B, 0.5, 0.0, inf).is_none());
        assert!(intersect_capsule(Vec3::ZERO, Vec3::Z, A, B, 0.5, 0.0, inf).is_none());
        // Just inside the rounded end: the cap, not the (clipped) cylinder.
        let t = intersect_capsule(Vec3::new(1.3, 0.0, 0.0), Vec3::NEG_Z, A, B, 0.5, 0.0, inf).unwrap();
        assert!((t - (5.0 - 0.4)).abs() < 1e-5, "{t}");
    }

    /// A thin capsule far from the ray origin is hit to f32 precision across its width.
    #[test]
    fn thin_far_capsule_is_hit_accurately() {
        let (a, b) = (Vec3::new(-1.0, 0.0, -1.0e3), Vec3::new(1.0, 0.0, -1.0e3));
        let r = 1.0e-3;
        for k in 0..100 {
            let y = r * 0.99 * (k as f32 / 50.0 - 1.0);
            let o = Vec3::new(0.3, y, 0.0);
            let t = intersect_capsule(o, Vec3::NEG_Z, a, b, r, 0.0, f32::INFINITY).expect("missed");
            let exact = 1.0e3 - ((r as f64).powi(2) - (y as f64).powi(2)).sqrt();
            assert!(((t as f64 - exact) / exact).abs() < 1e-6, "y = {y}: t = {t}, exact {exact}");
        }
    }

    #[test]
    fn surface_parametrisation() {
        let (p, n, uv, side) = capsule_surface(Vec3::new(0.0, 0.0, -4.4), A, B, 0.5);
        assert!(side && (p - Vec3::new(0.0, 0.0, -4.5)).length() < 1e-6 && (n - Vec3::Z).length() < 1e-6);
        assert!((uv.x - 0.5).abs() < 1e-6, "{uv}");
        let (_, n, uv, side) = capsule_surface(Vec3::new(1.5, 0.0, -5.0), A, B, 0.5);
        assert!(!side && (n - Vec3::X).length() < 1e-6 && uv.x == 1.0);
        // φ goes once round the axis.
        let frame = Frame::from_normal(Vec3::X);
        let at = |phi: f32| {
            let n = frame.s * phi.cos() + frame.t * phi.sin();
            capsule_surface(Vec3::new(0.0, 0.0, -5.0) + n * 0.7, A, B, 0.5).2.y
        };
        assert!(at(0.0).abs() < 1e-6 && (at(std::f32::consts::PI) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn motion_and_bounds() {
        let s = Segments {
            steps: vec![
                vec![Vec4::new(0.0, 0.0, 0.0, 0.1), Vec4::new(1.0, 0.0, 0.0, 0.1)],
                vec![Vec4::new(0.0, 2.0, 0.0, 0.1), Vec4::new(1.0, 2.0, 0.0, 0.1)],
            ],
        };
        let (a, b, r) = s.segment_at(0, &TimeRange::FULL, 0.25);
        assert!(
            (a - Vec3::new(0.0, 0.5, 0.0)).length() < 1e-6 && (b - Vec3::new(1.0, 0.5, 0.0)).length() < 1e-6
        );
        assert_eq!(r, 0.1);
        assert_eq!(s.len(), 1);
        let (lo, hi) = s.bounds();
        assert!(
            (lo - Vec3::new(-0.1, -0.1, -0.1)).length() < 1e-6
                && (hi - Vec3::new(1.1, 2.1, 0.1)).length() < 1e-6
        );
    }
}
