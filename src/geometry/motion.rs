//! Motion over the shutter interval, defined once for both ray-tracing backends.
//!
//! The rules are Embree's (Embree 3/4 API reference, "Motion Blur"; pbrt-v4 §3.9.8 for the
//! animated-transform background), so the obvhs backend matches Embree exactly:
//!
//! * A geometry with `N` time steps spreads them uniformly over its time range `[t0, t1]`;
//!   between neighbouring steps everything is interpolated linearly.
//! * A geometry exists only for ray times in `[t0, t1)`: outside it (and at `t1` exactly) rays
//!   miss it.
//! * Instance keys are either affine matrices, interpolated entry by entry (a rotating object
//!   shrinks half-way between two keys), or quaternion decompositions `T · R · S`, where the
//!   translation `T` and the scale/skew/shift matrix `S` are interpolated linearly and the
//!   rotation `R` by spherical linear interpolation along the shorter arc.

use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A};

/// The time range over which a geometry exists and its time steps are spread.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeRange {
    pub start: f32,
    pub end: f32,
}

/// Why a time interval is not usable: times are fractions of the frame, `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TimeError {
    #[error("must lie within [0, 1]: times are fractions of the frame (0 = its start, 1 = its end)")]
    OutsideFrame,
    #[error("start must be before end")]
    Empty,
    #[error("open time is after close time")]
    Reversed,
}

/// Checks a shutter interval `[open, close]`: inside the frame `[0, 1]`, `open ≤ close` (an
/// instantaneous shutter is allowed). Both backends trace only ray times in `[0, 1]`, the
/// domain of Embree's time (Embree API reference, "rtcSetGeometryTimeRange", "RTCRay": "time
/// ... in the range [0, 1]").
pub fn check_shutter(open: f32, close: f32) -> Result<(), TimeError> {
    if !(in_frame(open) && in_frame(close)) {
        return Err(TimeError::OutsideFrame);
    }
    if open > close {
        return Err(TimeError::Reversed);
    }
    Ok(())
}

#[inline]
fn in_frame(t: f32) -> bool {
    (0.0..=1.0).contains(&t)
}

impl TimeRange {
    /// The whole shutter `[0, 1]`, Embree's default time range.
    pub const FULL: TimeRange = TimeRange { start: 0.0, end: 1.0 };

    /// A time range `[start, end)` inside the frame `[0, 1]`, with `start < end` (Embree asserts
    /// both for `rtcSetGeometryTimeRange`; the obvhs backend applies the same rule).
    pub fn new(start: f32, end: f32) -> Result<TimeRange, TimeError> {
        if !(in_frame(start) && in_frame(end)) {
            return Err(TimeError::OutsideFrame);
        }
        // Both are in the frame, so neither is NaN here.
        if start >= end {
            return Err(TimeError::Empty);
        }
        Ok(TimeRange { start, end })
    }

    /// Whether this range is one [`TimeRange::new`] accepts.
    pub fn check(&self) -> Result<(), TimeError> {
        TimeRange::new(self.start, self.end).map(|_| ())
    }

    /// Whether a ray at `time` can see a geometry with this range (`[start, end)`).
    ///
    /// The full range `[0, 1]` is closed at 1, as in Embree, where a geometry without an explicit
    /// time range exists at every time.
    #[inline]
    pub fn contains(&self, time: f32) -> bool {
        if *self == TimeRange::FULL {
            return true;
        }
        time >= self.start && time < self.end
    }

    /// Locates `time` among `steps` uniformly spaced steps: the segment index `i` and the
    /// fraction `f` so that the value is `lerp(step[i], step[i+1], f)`. With one step, `(0, 0)`.
    #[inline]
    pub fn segment(&self, time: f32, steps: usize) -> (usize, f32) {
        if steps <= 1 {
            return (0, 0.0);
        }
        let span = self.end - self.start;
        let local = if span > 0.0 { (time - self.start) / span } else { 0.0 };
        let x = local.clamp(0.0, 1.0) * (steps - 1) as f32;
        let i = (x.floor() as usize).min(steps - 2);
        (i, x - i as f32)
    }
}

/// Embree's `RTCQuaternionDecomposition`: the transform `T · R · S` with
/// `S = [[sx, skew_xy, skew_xz, shift_x], [0, sy, skew_yz, shift_y], [0, 0, sz, shift_z]]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuatDecomposition {
    pub scale: Vec3,
    /// `(xy, xz, yz)` skew entries of `S`.
    pub skew: Vec3,
    /// Translation applied before the rotation (the pivot offset).
    pub shift: Vec3,
    pub rotation: Quat,
    pub translation: Vec3,
}

impl Default for QuatDecomposition {
    fn default() -> Self {
        QuatDecomposition {
            scale: Vec3::ONE,
            skew: Vec3::ZERO,
            shift: Vec3::ZERO,
            rotation: Quat::IDENTITY,
            translation: Vec3::ZERO,
        }
    }
}

impl QuatDecomposition {
    /// Translation · rotation · scale about the origin, the common case.
    pub fn from_trs(translation: Vec3, rotation: Quat, scale: Vec3) -> Self {
        QuatDecomposition { scale, rotation, translation, ..Default::default() }
    }

    /// Whether it keeps angles: a uniform scale (`sx = sy = sz`) and no skew. Interpolating two
    /// such keys (slerp of the rotations, lerp of the rest) keeps angles at every time too.
    pub fn is_similarity(&self) -> bool {
        self.scale.x == self.scale.y && self.scale.y == self.scale.z && self.skew == Vec3::ZERO
    }

    /// The `S` part as an affine matrix.
    pub fn scale_skew_shift(&self) -> Affine3A {
        let s = self.scale;
        let k = self.skew;
        // Columns of the upper-left 3×3 of S.
        let m =
            Mat3A::from_cols(Vec3A::new(s.x, 0.0, 0.0), Vec3A::new(k.x, s.y, 0.0), Vec3A::new(k.y, k.z, s.z));
        Affine3A { matrix3: m, translation: self.shift.into() }
    }

    /// The full affine transform `T · R · S`.
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_translation(self.translation)
            * Affine3A::from_quat(self.rotation.normalize())
            * self.scale_skew_shift()
    }

    /// Interpolates two decompositions as Embree does: `S` and `T` linearly, `R` by slerp.
    pub fn interpolate(&self, other: &QuatDecomposition, f: f32) -> QuatDecomposition {
        QuatDecomposition {
            scale: self.scale.lerp(other.scale, f),
            skew: self.skew.lerp(other.skew, f),
            shift: self.shift.lerp(other.shift, f),
            rotation: slerp_shortest(self.rotation.normalize(), other.rotation.normalize(), f),
            translation: self.translation.lerp(other.translation, f),
        }
    }
}

/// Spherical linear interpolation along the shorter arc.
pub fn slerp_shortest(a: Quat, b: Quat, f: f32) -> Quat {
    let b = if a.dot(b) < 0.0 { -b } else { b };
    let cos = a.dot(b).min(1.0);
    if cos > 0.9995 {
        // Nearly parallel: normalised lerp is exact to float precision.
        return a.lerp(b, f).normalize();
    }
    let theta = cos.acos();
    let sin = theta.sin();
    let wa = ((1.0 - f) * theta).sin() / sin;
    let wb = (f * theta).sin() / sin;
    Quat::from_xyzw(wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z, wa * a.w + wb * b.w)
        .normalize()
}

/// Linear interpolation of two affine matrices, entry by entry (Embree's matrix motion).
pub fn lerp_affine(a: &Affine3A, b: &Affine3A, f: f32) -> Affine3A {
    Affine3A {
        matrix3: Mat3A::from_cols(
            a.matrix3.x_axis.lerp(b.matrix3.x_axis, f),
            a.matrix3.y_axis.lerp(b.matrix3.y_axis, f),
            a.matrix3.z_axis.lerp(b.matrix3.z_axis, f),
        ),
        translation: a.translation.lerp(b.translation, f),
    }
}

/// How an instance is placed in the world over the shutter.
#[derive(Clone, Debug, PartialEq)]
pub enum InstanceMotion {
    /// One transform for all times.
    Static(Affine3A),
    /// Matrix keys spread uniformly over the time range, interpolated linearly.
    Matrices(Vec<Affine3A>),
    /// Quaternion-decomposition keys spread uniformly over the time range.
    Quaternions(Vec<QuatDecomposition>),
}

impl InstanceMotion {
    /// Number of time steps (keys).
    pub fn steps(&self) -> usize {
        match self {
            InstanceMotion::Static(_) => 1,
            InstanceMotion::Matrices(m) => m.len(),
            InstanceMotion::Quaternions(q) => q.len(),
        }
    }

    /// Key `k` as an affine transform.
    pub fn key(&self, k: usize) -> Affine3A {
        match self {
            InstanceMotion::Static(m) => *m,
            InstanceMotion::Matrices(keys) => keys[k],
            InstanceMotion::Quaternions(keys) => keys[k].to_affine(),
        }
    }

    /// The object-to-world transform at `time`.
    pub fn at(&self, range: &TimeRange, time: f32) -> Affine3A {
        match self {
            InstanceMotion::Static(m) => *m,
            InstanceMotion::Matrices(keys) => {
                let (i, f) = range.segment(time, keys.len());
                if keys.len() == 1 {
                    keys[0]
                } else {
                    lerp_affine(&keys[i], &keys[i + 1], f)
                }
            }
            InstanceMotion::Quaternions(keys) => {
                let (i, f) = range.segment(time, keys.len());
                if keys.len() == 1 {
                    keys[0].to_affine()
                } else {
                    keys[i].interpolate(&keys[i + 1], f).to_affine()
                }
            }
        }
    }

    /// A conservative world-space box of the object-space box `[lo, hi]` over the whole motion.
    ///
    /// Matrix motion is affine in time, so the keys' boxes bound it. Quaternion motion rotates;
    /// for each key pair the point `T(t) + R(t)·S(t)·p` stays within `max |S·p|` of the
    /// segment between the two translations.
    pub fn world_bounds(&self, lo: Vec3, hi: Vec3) -> (Vec3, Vec3) {
        let corners = box_corners(lo, hi);
        let mut wlo = Vec3::splat(f32::INFINITY);
        let mut whi = Vec3::splat(f32::NEG_INFINITY);
        match self {
            InstanceMotion::Static(m) => {
                for c in corners {
                    let p = m.transform_point3(c);
                    wlo = wlo.min(p);
                    whi = whi.max(p);
                }
            }
            InstanceMotion::Matrices(keys) => {
                for m in keys {
                    for c in corners {
                        let p = m.transform_point3(c);
                        wlo = wlo.min(p);
                        whi = whi.max(p);
                    }
                }
            }
            InstanceMotion::Quaternions(keys) => {
                let radius = keys
                    .iter()
                    .flat_map(|k| {
                        let s = k.scale_skew_shift();
                        corners.map(|c| s.transform_point3(c).length())
                    })
                    .fold(0.0f32, f32::max);
                for k in keys {
                    wlo = wlo.min(k.translation - Vec3::splat(radius));
                    whi = whi.max(k.translation + Vec3::splat(radius));
                }
            }
        }
        (wlo, whi)
    }
}

/// Most time steps a geometry may have (Embree's `RTC_MAX_TIME_STEP_COUNT` is 129).
pub const MAX_TIME_STEPS: usize = 129;

/// How keys at arbitrary times were mapped to uniform time steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resampling {
    /// Uniform time steps over the range (segments + 1).
    pub steps: usize,
    /// Whether every key time inside the range lies on a step, so that the uniform steps
    /// reproduce the keyed motion exactly.
    pub exact: bool,
}

/// Chooses uniform time steps over `range` for keys at `times` (sorted, any spacing).
///
/// Rule: the smallest segment count `n ≤ 128` such that every key time inside the range and
/// the range ends land on the grid `start + k·span/n` (within 2·10⁻⁵ of a step, relative to the
/// step width — key times that are rational with a denominator dividing `n`, such as 0, 0.3,
/// 0.45, 1 with `n = 20`). Piecewise-linear motion between keys is then represented exactly by
/// Embree's linear interpolation between neighbouring steps (a slerp restricted to a sub-arc is
/// the slerp between the sub-arc's ends). Otherwise the full 128 segments are used
/// (`exact = false`): the error is confined to the steps that straddle a key, and is at most
/// `h/4 ·` the jump in velocity at that key, with `h = span/128`.
pub fn resample_times(times: &[f32], range: &TimeRange) -> Resampling {
    let span = (range.end - range.start) as f64;
    let inner: Vec<f64> = times
        .iter()
        .map(|&t| (t as f64 - range.start as f64) / span)
        .filter(|&x| x > 0.0 && x < 1.0)
        .collect();
    let max_segments = MAX_TIME_STEPS - 1;
    for n in 1..=max_segments {
        let on_grid = inner.iter().all(|&x| {
            let g = x * n as f64;
            (g - g.round()).abs() < 2e-5
        });
        if on_grid {
            return Resampling { steps: n + 1, exact: true };
        }
    }
    Resampling { steps: max_segments + 1, exact: false }
}

/// The value of keys `values` at `times` (sorted, strictly increasing) at `time`: held before
/// the first and after the last, `interp(a, b, f)` in between.
pub fn eval_keys<T: Copy>(times: &[f32], values: &[T], time: f32, interp: impl Fn(&T, &T, f32) -> T) -> T {
    debug_assert_eq!(times.len(), values.len());
    let n = times.len();
    if n == 1 || time <= times[0] {
        return values[0];
    }
    if time >= times[n - 1] {
        return values[n - 1];
    }
    let i = times.windows(2).position(|w| time < w[1]).unwrap_or(n - 2);
    let f = (time - times[i]) / (times[i + 1] - times[i]);
    interp(&values[i], &values[i + 1], f)
}

/// The times of `steps` uniform steps over `range`.
pub fn step_times(range: &TimeRange, steps: usize) -> Vec<f32> {
    if steps == 1 {
        return vec![range.start];
    }
    (0..steps)
        .map(|k| {
            let x = k as f64 / (steps - 1) as f64;
            (range.start as f64 + x * (range.end - range.start) as f64) as f32
        })
        .collect()
}

impl InstanceMotion {
    /// Instance motion for keys at arbitrary `times` (strictly increasing), resampled onto
    /// uniform time steps over `range` by [`resample_times`]'s rule.
    pub fn from_timed_keys(
        times: &[f32],
        keys: &InstanceMotion,
        range: &TimeRange,
    ) -> (InstanceMotion, Resampling) {
        let r = resample_times(times, range);
        let at = step_times(range, r.steps);
        let motion = match keys {
            InstanceMotion::Static(m) => InstanceMotion::Static(*m),
            InstanceMotion::Matrices(k) => {
                InstanceMotion::Matrices(at.iter().map(|&t| eval_keys(times, k, t, lerp_affine)).collect())
            }
            InstanceMotion::Quaternions(k) => InstanceMotion::Quaternions(
                at.iter().map(|&t| eval_keys(times, k, t, |a, b, f| a.interpolate(b, f))).collect(),
            ),
        };
        (motion, r)
    }
}

/// Vertex positions per time step for a mesh whose vertices move at constant `velocities`
/// (scene units per unit time, one per vertex, or one for all): positions `p + v·t` at the
/// two ends of `range` (exact: the motion is linear). `positions` are the vertices at time 0.
pub fn velocity_steps(positions: &[Vec3], velocities: &[Vec3], range: &TimeRange) -> Vec<Vec<Vec3>> {
    let v = |i: usize| if velocities.len() == 1 { velocities[0] } else { velocities[i] };
    [range.start, range.end]
        .iter()
        .map(|&t| positions.iter().enumerate().map(|(i, p)| *p + v(i) * t).collect())
        .collect()
}

/// The eight corners of a box.
pub fn box_corners(lo: Vec3, hi: Vec3) -> [Vec3; 8] {
    std::array::from_fn(|i| {
        Vec3::new(
            if i & 4 != 0 { hi.x } else { lo.x },
            if i & 2 != 0 { hi.y } else { lo.y },
            if i & 1 != 0 { hi.z } else { lo.z },
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_spreads_steps_uniformly() {
        let r = TimeRange { start: 0.2, end: 0.6 };
        assert_eq!(r.segment(0.2, 3), (0, 0.0));
        let (i, f) = r.segment(0.5, 3);
        assert_eq!(i, 1);
        assert!((f - 0.5).abs() < 1e-5);
        assert_eq!(r.segment(0.6, 3), (1, 1.0));
        assert!(r.contains(0.2) && !r.contains(0.6) && !r.contains(0.1));
        assert!(TimeRange::FULL.contains(1.0));
    }

    #[test]
    fn quaternion_motion_keeps_lengths_matrix_motion_shrinks() {
        let a = QuatDecomposition::default();
        let b = QuatDecomposition {
            rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
            ..Default::default()
        };
        let q = InstanceMotion::Quaternions(vec![a, b]);
        let m = InstanceMotion::Matrices(vec![a.to_affine(), b.to_affine()]);
        let p = Vec3::X;
        let half_q = q.at(&TimeRange::FULL, 0.5).transform_point3(p);
        let half_m = m.at(&TimeRange::FULL, 0.5).transform_point3(p);
        assert!((half_q.length() - 1.0).abs() < 1e-5);
        assert!((half_m.length() - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5);
        // 45° rotation half-way.
        assert!((half_q - Vec3::new(0.5f32.sqrt(), 0.5f32.sqrt(), 0.0)).length() < 1e-5);
    }

    #[test]
    fn quaternion_bounds_contain_the_motion() {
        let keys = vec![
            QuatDecomposition::from_trs(Vec3::ZERO, Quat::IDENTITY, Vec3::ONE),
            QuatDecomposition::from_trs(
                Vec3::new(2.0, 0.0, 0.0),
                Quat::from_rotation_y(2.5),
                Vec3::splat(2.0),
            ),
        ];
        let motion = InstanceMotion::Quaternions(keys);
        let (lo, hi) = motion.world_bounds(Vec3::splat(-1.0), Vec3::splat(1.0));
        for k in 0..=100 {
            let m = motion.at(&TimeRange::FULL, k as f32 / 100.0);
            for c in box_corners(Vec3::splat(-1.0), Vec3::splat(1.0)) {
                let p = m.transform_point3(c);
                assert!(p.cmpge(lo - 1e-4).all() && p.cmple(hi + 1e-4).all());
            }
        }
    }

    #[test]
    fn timed_keys_resample_exactly_on_a_common_grid() {
        let r = TimeRange::FULL;
        assert_eq!(resample_times(&[0.0, 1.0], &r), Resampling { steps: 2, exact: true });
        assert_eq!(resample_times(&[0.0, 0.3, 0.45, 1.0], &r), Resampling { steps: 21, exact: true });
        assert_eq!(resample_times(&[0.0, 1.0 / 3.0], &r), Resampling { steps: 4, exact: true });
        assert!(!resample_times(&[0.0, 0.5377, 1.0], &r).exact);
        // Keyed translation 0 → 1 at t = 0.3, then back to 0.5 at t = 1: the resampled uniform
        // steps reproduce it at every time.
        let times = [0.0, 0.3, 1.0];
        let keys = InstanceMotion::Quaternions(
            [0.0, 1.0, 0.5]
                .map(|x| {
                    QuatDecomposition::from_trs(
                        Vec3::new(x, 0.0, 0.0),
                        Quat::from_rotation_z(x * 2.0),
                        Vec3::ONE,
                    )
                })
                .to_vec(),
        );
        let (m, res) = InstanceMotion::from_timed_keys(&times, &keys, &r);
        assert_eq!(res, Resampling { steps: 11, exact: true });
        let InstanceMotion::Quaternions(k) = &keys else { unreachable!() };
        for i in 0..=200 {
            let t = i as f32 / 200.0;
            let want = eval_keys(&times, k, t, |a, b, f| a.interpolate(b, f)).to_affine();
            let got = m.at(&r, t);
            let p = Vec3::new(0.3, 0.7, 0.1);
            assert!((want.transform_point3(p) - got.transform_point3(p)).length() < 1e-5, "t = {t}");
        }
    }

    #[test]
    fn velocity_steps_are_linear() {
        let s = velocity_steps(&[Vec3::ZERO, Vec3::X], &[Vec3::Y], &TimeRange { start: 0.0, end: 0.5 });
        assert_eq!(s[1], vec![Vec3::new(0.0, 0.5, 0.0), Vec3::new(1.0, 0.5, 0.0)]);
    }
}
