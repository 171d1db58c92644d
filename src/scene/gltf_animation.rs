//! glTF 2.0 node animation, evaluated at a time: the curves of the spec's section 3.11
//! ("Animations") with the interpolations of its Appendix C ("Animation Sampler
//! Interpolation Modes", <https://registry.khronos.org/glTF/specs/2.0/glTF-2.0.html>), and the
//! rule that turns a node's animated world transform over the shutter into Strata's rigid
//! quaternion motion keys (and an animated camera node's poses into camera keys, by the same
//! search for the fewest uniform segments: pbrt-v4 §3.9.8's keyframed camera transforms).
//!
//! - `STEP`: the value of the last key at or before `t`.
//! - `LINEAR`: translation and scale interpolated linearly; rotation (unit quaternions) by
//!   spherical linear interpolation along the shorter arc.
//! - `CUBICSPLINE`: per key an in-tangent `a`, a value `v` and an out-tangent `b`; between keys
//!   `k` and `k + 1`, with `td = t_{k+1} − t_k` and `s = (t − t_k) / td`, the cubic Hermite
//!   spline `p(s) = (2s³ − 3s² + 1)·v_k + td·(s³ − 2s² + s)·b_k + (−2s³ + 3s²)·v_{k+1} +
//!   td·(s³ − s²)·a_{k+1}`; a rotation is normalised afterwards.
//!
//! Before the first key a curve holds its first value, after the last its last (the spec
//! leaves this to the implementation; holding is what every viewer does).

use glam::{Mat3, Mat4, Quat, Vec3, Vec4};

use crate::geometry::motion::{slerp_shortest, step_times};
use crate::geometry::{QuatDecomposition, TimeRange};

/// A sampler's `interpolation`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Step,
    CubicSpline,
}

/// What a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    Translation,
    /// A unit quaternion `(x, y, z, w)`.
    Rotation,
    Scale,
}

/// One animation channel's curve: key times in seconds and values (`xyz` for translation and
/// scale, `w = 0`; `xyzw` for rotation). For `CUBICSPLINE`, three values per key: in-tangent,
/// value, out-tangent.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub property: Property,
    pub interpolation: Interpolation,
    times: Vec<f32>,
    values: Vec<Vec4>,
}

/// Why a curve cannot be used; `Input` and `Output` name the sampler's accessor at fault.
#[derive(Clone, Debug, PartialEq)]
pub enum CurveError {
    Input(String),
    Output(String),
}

impl Curve {
    /// Checks and builds a curve: at least one key (two for `CUBICSPLINE`, as the spec
    /// requires), strictly increasing finite times, one value per key (three for
    /// `CUBICSPLINE`), finite values.
    pub fn new(
        property: Property,
        interpolation: Interpolation,
        times: Vec<f32>,
        values: Vec<Vec4>,
    ) -> Result<Curve, CurveError> {
        check_times(&times, interpolation)?;
        let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        if values.len() != per_key * times.len() {
            return Err(CurveError::Output(format!(
                "has {} values for {} keys ({per_key} per key with {interpolation:?})",
                values.len(),
                times.len()
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(CurveError::Output(format!("value {i} is not finite")));
        }
        if property == Property::Rotation {
            // Tangents may have any length; the key values must be rotations.
            let keys = values.iter().skip(per_key / 2).step_by(per_key);
            if let Some(i) = keys.clone().position(|v| v.length() < 1e-6) {
                return Err(CurveError::Output(format!("rotation {i} is not a unit quaternion (length 0)")));
            }
        }
        Ok(Curve { property, interpolation, times, values })
    }

    /// The first and last key times, seconds.
    pub fn time_range(&self) -> (f32, f32) {
        (self.times[0], self.times[self.times.len() - 1])
    }

    /// Value `v` of key `k` (the middle of the three values for `CUBICSPLINE`).
    fn value(&self, k: usize) -> Vec4 {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * k + 1],
            _ => self.values[k],
        }
    }

    /// The curve at time `t` (seconds), held outside its keys (see the module doc). A rotation
    /// comes out normalised.
    pub fn eval(&self, t: f32) -> Vec4 {
        let n = self.times.len();
        let v = if n == 1 || t.is_nan() || t <= self.times[0] {
            self.value(0)
        } else if t >= self.times[n - 1] {
            self.value(n - 1)
        } else {
            // The segment [t_k, t_{k+1}) that holds t.
            let k = self.times.partition_point(|&x| x <= t) - 1;
            let td = self.times[k + 1] - self.times[k];
            let s = (t - self.times[k]) / td;
            match self.interpolation {
                Interpolation::Step => self.value(k),
                Interpolation::Linear => match self.property {
                    Property::Rotation => {
                        let (a, b) = (quat(self.value(k)), quat(self.value(k + 1)));
                        Vec4::from(slerp_shortest(a, b, s))
                    }
                    _ => self.value(k).lerp(self.value(k + 1), s),
                },
                Interpolation::CubicSpline => {
                    let (s2, s3) = (s * s, s * s * s);
                    let (vk, bk) = (self.values[3 * k + 1], self.values[3 * k + 2]);
                    let (ak1, vk1) = (self.values[3 * (k + 1)], self.values[3 * (k + 1) + 1]);
                    (2.0 * s3 - 3.0 * s2 + 1.0) * vk
                        + td * (s3 - 2.0 * s2 + s) * bk
                        + (-2.0 * s3 + 3.0 * s2) * vk1
                        + td * (s3 - s2) * ak1
                }
            }
        };
        match self.property {
            Property::Rotation => v.normalize_or(Vec4::W),
            _ => v,
        }
    }
}

/// Checks a sampler's key times: at least one key (two for `CUBICSPLINE`, as the spec
/// requires), finite, strictly increasing.
pub(super) fn check_times(times: &[f32], interpolation: Interpolation) -> Result<(), CurveError> {
    if times.is_empty() {
        return Err(CurveError::Input("has no keys".into()));
    }
    if let Some(i) = times.iter().position(|t| !t.is_finite()) {
        return Err(CurveError::Input(format!("time {i} is not finite")));
    }
    if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
        return Err(CurveError::Input(format!(
            "times must strictly increase (key {} at {} s, key {} at {} s)",
            i,
            times[i],
            i + 1,
            times[i + 1]
        )));
    }
    if interpolation == Interpolation::CubicSpline && times.len() < 2 {
        return Err(CurveError::Input("CUBICSPLINE needs at least two keys".into()));
    }
    Ok(())
}

/// A `weights` channel's curve: per key one weight per morph target (for `CUBICSPLINE`, per
/// key the targets' in-tangents, then their values, then their out-tangents: the spec's
/// layout, Appendix C), each weight interpolated on its own as a scalar `LINEAR` / `STEP` /
/// `CUBICSPLINE` curve with the module doc's formulas.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightCurve {
    pub interpolation: Interpolation,
    times: Vec<f32>,
    values: Vec<f32>,
    targets: usize,
}

impl WeightCurve {
    /// Checks and builds the curve of `targets` weights: the times as for [`Curve::new`],
    /// `targets` values per key (three times that for `CUBICSPLINE`), finite.
    pub fn new(
        interpolation: Interpolation,
        times: Vec<f32>,
        values: Vec<f32>,
        targets: usize,
    ) -> Result<WeightCurve, CurveError> {
        check_times(&times, interpolation)?;
        let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
        if targets == 0 || values.len() != per_key * targets * times.len() {
            return Err(CurveError::Output(format!(
                "has {} values for {} keys of {targets} morph targets ({per_key} per key and target with {interpolation:?})",
                values.len(),
                times.len()
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(CurveError::Output(format!("value {i} is not finite")));
        }
        Ok(WeightCurve { interpolation, times, values, targets })
    }

    /// How many weights each key holds.
    pub fn targets(&self) -> usize {
        self.targets
    }

    /// The weights of key `k` (the values, not the tangents, for `CUBICSPLINE`).
    fn key(&self, k: usize) -> &[f32] {
        let n = self.targets;
        match self.interpolation {
            Interpolation::CubicSpline => &self.values[3 * k * n + n..3 * k * n + 2 * n],
            _ => &self.values[k * n..(k + 1) * n],
        }
    }

    /// The weights at time `t` (seconds) into `out` (one per target), held outside the keys.
    pub fn eval(&self, t: f32, out: &mut [f32]) {
        let n = self.times.len();
        if n == 1 || t.is_nan() || t <= self.times[0] {
            out.copy_from_slice(self.key(0));
            return;
        }
        if t >= self.times[n - 1] {
            out.copy_from_slice(self.key(n - 1));
            return;
        }
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let td = self.times[k + 1] - self.times[k];
        let s = (t - self.times[k]) / td;
        match self.interpolation {
            Interpolation::Step => out.copy_from_slice(self.key(k)),
            Interpolation::Linear => {
                for ((o, a), b) in out.iter_mut().zip(self.key(k)).zip(self.key(k + 1)) {
                    *o = a + (b - a) * s;
                }
            }
            Interpolation::CubicSpline => {
                let m = self.targets;
                let (s2, s3) = (s * s, s * s * s);
                let (h00, h10, h01, h11) =
                    (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
                let (k0, k1) = (3 * k * m, 3 * (k + 1) * m);
                for (i, o) in out.iter_mut().enumerate() {
                    let (vk, bk) = (self.values[k0 + m + i], self.values[k0 + 2 * m + i]);
                    let (ak1, vk1) = (self.values[k1 + i], self.values[k1 + m + i]);
                    *o = h00 * vk + td * h10 * bk + h01 * vk1 + td * h11 * ak1;
                }
            }
        }
    }
}

fn quat(v: Vec4) -> Quat {
    Quat::from_vec4(v).normalize()
}

/// The animated channels of one node (any may be absent: the node's own value is used).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeCurves {
    pub translation: Option<Curve>,
    pub rotation: Option<Curve>,
    pub scale: Option<Curve>,
}

impl NodeCurves {
    /// The slot of `property`.
    pub fn slot(&mut self, property: Property) -> &mut Option<Curve> {
        match property {
            Property::Translation => &mut self.translation,
            Property::Rotation => &mut self.rotation,
            Property::Scale => &mut self.scale,
        }
    }

    /// The node's local transform `T · R · S` at time `t` (seconds), each part from its curve
    /// where animated, else from the node's own `(translation, rotation, scale)`.
    pub fn local(&self, rest: (Vec3, Quat, Vec3), t: f32) -> Mat4 {
        let (mut tr, mut r, mut s) = rest;
        if let Some(c) = &self.translation {
            tr = c.eval(t).truncate();
        }
        if let Some(c) = &self.rotation {
            r = Quat::from_vec4(c.eval(t));
        }
        if let Some(c) = &self.scale {
            s = c.eval(t).truncate();
        }
        Mat4::from_scale_rotation_translation(s, r, tr)
    }
}

/// The frame window an animated glTF file is rendered over: Strata's frame time `x ∈ [0, 1]`
/// is the file's time `start + x · length` seconds (docs/gltf.md, "Animation").
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    /// When the shutter opens, seconds.
    pub start: f64,
    /// How long it stays open, seconds (0: a still frame at `start`).
    pub length: f64,
    /// The one animation that plays, by name (or `animations[i]`); `None`: all of them, at
    /// once.
    pub animation: Option<std::sync::Arc<str>>,
}

impl Window {
    /// The default: time 0, a half-frame shutter at 24 frames per second (a 180° shutter).
    pub const DEFAULT: Window = Window { start: 0.0, length: 0.5 / 24.0, animation: None };

    /// The window of a `gltf` shape's keys (`None`: absent): `time` or `frame / fps` opens the
    /// shutter (default 0), `shutter_frames / fps` or `shutter_seconds` is how long it stays
    /// open (default half a frame), `fps` defaults to 24. A bad combination or value is
    /// `Err((key, message))`.
    pub fn from_keys(
        time: Option<f64>,
        frame: Option<f64>,
        fps: Option<f64>,
        shutter_frames: Option<f64>,
        shutter_seconds: Option<f64>,
    ) -> Result<Window, (&'static str, &'static str)> {
        let rate = fps.unwrap_or(24.0);
        if rate <= 0.0 {
            return Err(("fps", "must be positive"));
        }
        let start = match (time, frame) {
            (Some(_), Some(_)) => return Err(("frame", "give `time` or `frame`, not both")),
            (Some(t), None) => t,
            (None, Some(_)) if fps.is_none() => return Err(("fps", "`frame` needs `fps`")),
            (None, Some(f)) => f / rate,
            (None, None) => 0.0,
        };
        let (length, key) = match (shutter_frames, shutter_seconds) {
            (Some(_), Some(_)) => {
                return Err(("shutter_seconds", "give `shutter_frames` or `shutter_seconds`, not both"))
            }
            (Some(f), None) => (f / rate, "shutter_frames"),
            (None, Some(s)) => (s, "shutter_seconds"),
            (None, None) => (0.5 / rate, "shutter_frames"),
        };
        if length < 0.0 {
            return Err((key, "must not be negative"));
        }
        Ok(Window { start, length, animation: None })
    }

    /// The same window playing only the animation `name` (`None`: all of them).
    pub fn with_animation(self, name: Option<&str>) -> Window {
        Window { animation: name.map(std::sync::Arc::from), ..self }
    }

    /// The file's time in seconds at Strata frame time `x`.
    pub fn seconds(&self, x: f32) -> f32 {
        (self.start + x as f64 * self.length) as f32
    }
}

/// Segment counts tried, fewest first, for a node's motion keys (the last is Embree's limit).
pub(super) const SEGMENT_COUNTS: [usize; 8] = [1, 2, 4, 8, 16, 32, 64, 128];

/// Largest distance between the resampled and the true position of a corner of the node's
/// box, relative to the box's world diagonal, that a segment count may leave.
pub const MOTION_TOLERANCE: f32 = 1e-3;

/// The Strata times of the reference samples over `range`: 129 uniform steps (128 segments),
/// at which [`motion_keys`] and [`camera_keys`] evaluate the true motion.
pub fn reference_times(range: &TimeRange) -> Vec<f32> {
    step_times(range, SEGMENT_COUNTS[SEGMENT_COUNTS.len() - 1] + 1)
}

/// The keys of the fewest uniform segments `n` of [`SEGMENT_COUNTS`] that fit: the samples
/// `samples` at the [`reference_times`] every `128 / n`-th, taken if `fits(j, a, b, f)` holds
/// for every reference sample `j`, `a → b` being the keys of the segment that holds it and
/// `f` its fraction of that segment; 128 segments if none fits.
fn fewest_segments<K: Copy>(samples: &[K], fits: impl Fn(usize, &K, &K, f32) -> bool) -> Vec<K> {
    let max = SEGMENT_COUNTS[SEGMENT_COUNTS.len() - 1];
    debug_assert_eq!(samples.len(), max + 1);
    for &n in &SEGMENT_COUNTS {
        let stride = max / n;
        let keys: Vec<K> = (0..=n).map(|k| samples[k * stride]).collect();
        let fit = (0..=max).all(|j| {
            let (k, f) = ((j / stride).min(n - 1), (j % stride) as f32 / stride as f32);
            let f = if j == max { 1.0 } else { f };
            fits(j, &keys[k], &keys[k + 1], f)
        });
        if fit || n == max {
            return keys;
        }
    }
    unreachable!("the last segment count is always taken")
}

/// The motion keys of a node whose world transform at Strata time `x` is `world(x)`, over the
/// time range `range`, for the object-space box `(lo, hi)`: `None` if the transform is the
/// same at every reference time (the node is then baked as a still one), else keys at uniform
/// steps over `range`.
///
/// Rule: the transform is evaluated at the 129 [`reference_times`] (128 segments); the keys
/// are the fewest segments `n` of 1, 2, 4, …, 128 whose interpolation (slerp of the rotation,
/// lerp of scale, skew and translation, as both backends interpolate) puts every corner of the
/// box within [`MOTION_TOLERANCE`] of the box's diagonal of where the true transform puts it at
/// every reference time. A translation that is linear over the window, or a rotation about the
/// node's own origin at constant speed, needs one segment (two keys); a curve that bends, or a
/// child turning about a parent, gets more. A `STEP` jump inside the window cannot be met and
/// gets 128.
pub fn motion_keys(
    world: impl Fn(f32) -> Mat4,
    range: &TimeRange,
    (lo, hi): (Vec3, Vec3),
) -> Option<Vec<QuatDecomposition>> {
    let reference: Vec<Mat4> = reference_times(range).into_iter().map(world).collect();
    if reference.iter().all(|m| *m == reference[0]) {
        return None;
    }
    let corners = crate::geometry::motion::box_corners(lo, hi);
    let decomposed: Vec<QuatDecomposition> = reference.iter().map(decompose).collect();
    let diagonal = |m: &Mat4| (m.transform_point3(hi) - m.transform_point3(lo)).length();
    let scale = reference.iter().map(diagonal).fold(0.0f32, f32::max).max(1e-12);
    let keys = fewest_segments(&decomposed, |j, a, b, f| {
        let (a, m) = (a.interpolate(b, f).to_affine(), &reference[j]);
        corners
            .iter()
            .all(|&p| (a.transform_point3(p) - m.transform_point3(p)).length() <= MOTION_TOLERANCE * scale)
    });
    Some(continuous(keys))
}

/// A camera's pose: its camera-to-world rotation and its eye.
pub type Pose = (Quat, Vec3);

/// The motion keys of a camera whose pose at the [`reference_times`] `times` is `poses`:
/// `None` if it is the same at every one (a still camera), else `(time, pose)` at uniform steps.
///
/// Rule: as [`motion_keys`], the fewest segments `n` of 1, 2, 4, …, 128 whose interpolation
/// (slerp of the rotation along the shorter arc, lerp of the eye, as
/// [`crate::camera::CameraMotion`] interpolates) is, at every reference time, within
/// [`MOTION_TOLERANCE`] of the true pose, relative to how far the camera moves: the rotation
/// within that fraction of the largest angle the camera turns from its pose at the first
/// reference time, the eye within that fraction of the largest distance it travels from
/// there (each plus a floor for `f32` rounding: 10⁻⁶ rad, 10⁻⁶ of the eye's largest distance
/// from the origin). So a blur streak of `L` pixels is drawn within `L/1000` pixels of where
/// the true path puts it. A linear dolly, or a pan about the eye at constant speed, needs one
/// segment (two keys); an orbit about a turning parent, or a bending curve, more.
pub fn camera_keys(times: &[f32], poses: &[Pose]) -> Option<Vec<(f32, Pose)>> {
    if poses.iter().all(|p| *p == poses[0]) {
        return None;
    }
    let (r0, p0) = poses[0];
    let turn = poses.iter().map(|(r, _)| angle(r0, *r)).fold(0.0f32, f32::max);
    let travel = poses.iter().map(|(_, p)| (*p - p0).length()).fold(0.0f32, f32::max);
    let reach = poses.iter().map(|(_, p)| p.length()).fold(0.0f32, f32::max);
    let (tol_angle, tol_eye) = (MOTION_TOLERANCE * turn + 1e-6, MOTION_TOLERANCE * travel + 1e-6 * reach);
    let samples: Vec<(f32, Pose)> = times.iter().copied().zip(poses.iter().copied()).collect();
    Some(fewest_segments(&samples, |j, (_, (ra, pa)), (_, (rb, pb)), f| {
        let (r, p) = poses[j];
        angle(slerp_shortest(*ra, *rb, f), r) <= tol_angle && (pa.lerp(*pb, f) - p).length() <= tol_eye
    }))
}

/// The angle of the rotation from `a` to `b`, radians (from the half-angle's sine and cosine,
/// accurate for small angles too, where `acos` of the dot product is not).
fn angle(a: Quat, b: Quat) -> f32 {
    let d = a.conjugate() * b;
    2.0 * d.xyz().length().atan2(d.w.abs())
}

/// `keys` with each rotation's sign chosen nearest its predecessor's (`q` and `−q` are the same
/// rotation, but a backend that interpolates the components without flipping would turn the
/// long way round between them).
pub fn continuous(mut keys: Vec<QuatDecomposition>) -> Vec<QuatDecomposition> {
    for k in 1..keys.len() {
        if keys[k].rotation.dot(keys[k - 1].rotation) < 0.0 {
            keys[k].rotation = -keys[k].rotation;
        }
    }
    keys
}

/// `m` as Embree's quaternion decomposition `T · R · S` exactly, for any affine `m` with an
/// invertible linear part: `R · S` is the QR decomposition of the linear part (Gram–Schmidt on
/// its columns), so a parent's non-uniform scale under a rotation comes out as skew, not lost;
/// a mirroring `m` gets a negative `sz`.
pub fn decompose(m: &Mat4) -> QuatDecomposition {
    let l = Mat3::from_mat4(*m);
    let (c0, c1, c2) = (l.x_axis, l.y_axis, l.z_axis);
    let u00 = c0.length();
    let q0 = c0 / u00;
    let u01 = q0.dot(c1);
    let r1 = c1 - u01 * q0;
    let u11 = r1.length();
    let q1 = r1 / u11;
    let (u02, u12) = (q0.dot(c2), q1.dot(c2));
    let r2 = c2 - u02 * q0 - u12 * q1;
    let mut u22 = r2.length();
    let mut q2 = r2 / u22;
    if q0.cross(q1).dot(q2) < 0.0 {
        q2 = -q2;
        u22 = -u22;
    }
    QuatDecomposition {
        scale: Vec3::new(u00, u11, u22),
        skew: Vec3::new(u01, u02, u12),
        shift: Vec3::ZERO,
        rotation: Quat::from_mat3(&Mat3::from_cols(q0, q1, q2)).normalize(),
        translation: m.w_axis.truncate(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::FRAC_PI_2;

    fn v3(x: f32, y: f32, z: f32) -> Vec4 {
        Vec4::new(x, y, z, 0.0)
    }

    #[test]
    fn linear_translation_is_the_lerp_and_holds_outside_the_keys() {
        let c = Curve::new(
            Property::Translation,
            Interpolation::Linear,
            vec![1.0, 3.0],
            vec![v3(0.0, 0.0, 0.0), v3(4.0, -2.0, 8.0)],
        )
        .unwrap();
        assert_eq!(c.eval(2.0), v3(2.0, -1.0, 4.0));
        assert_eq!(c.eval(1.5), v3(1.0, -0.5, 2.0));
        assert_eq!(c.eval(0.0), v3(0.0, 0.0, 0.0));
        assert_eq!(c.eval(9.0), v3(4.0, -2.0, 8.0));
    }

    #[test]
    fn step_holds_the_last_key() {
        let c = Curve::new(
            Property::Scale,
            Interpolation::Step,
            vec![0.0, 1.0, 2.0],
            vec![v3(1.0, 1.0, 1.0), v3(2.0, 2.0, 2.0), v3(3.0, 3.0, 3.0)],
        )
        .unwrap();
        assert_eq!(c.eval(0.999), v3(1.0, 1.0, 1.0));
        assert_eq!(c.eval(1.0), v3(2.0, 2.0, 2.0));
        assert_eq!(c.eval(1.5), v3(2.0, 2.0, 2.0));
        assert_eq!(c.eval(5.0), v3(3.0, 3.0, 3.0));
    }

    #[test]
    fn linear_rotation_at_the_midpoint_of_90_degrees_is_45_degrees() {
        let half = (FRAC_PI_2 / 2.0).sin();
        let c = Curve::new(
            Property::Rotation,
            Interpolation::Linear,
            vec![0.0, 2.0],
            vec![Vec4::W, Vec4::new(0.0, 0.0, half, (FRAC_PI_2 / 2.0).cos())],
        )
        .unwrap();
        // Closed form: rotation by 45° about z, (0, 0, sin 22.5°, cos 22.5°).
        let want =
            Vec4::new(0.0, 0.0, (std::f32::consts::PI / 8.0).sin(), (std::f32::consts::PI / 8.0).cos());
        assert!((c.eval(1.0) - want).abs().max_element() < 1e-6, "{}", c.eval(1.0));
        // At a quarter: 22.5°.
        let q = c.eval(0.5);
        let want =
            Vec4::new(0.0, 0.0, (std::f32::consts::PI / 16.0).sin(), (std::f32::consts::PI / 16.0).cos());
        assert!((q - want).abs().max_element() < 1e-6, "{q}");
    }

    #[test]
    fn linear_rotation_takes_the_shorter_arc() {
        // 0° and 270° about z written as −(270°): the short way is −90°, so the middle is −45°.
        let a = Vec4::W;
        let q270 = Quat::from_rotation_z(1.5 * std::f32::consts::PI);
        let c =
            Curve::new(Property::Rotation, Interpolation::Linear, vec![0.0, 1.0], vec![a, Vec4::from(q270)])
                .unwrap();
        let mid = Quat::from_vec4(c.eval(0.5));
        let want = Quat::from_rotation_z(-std::f32::consts::FRAC_PI_4);
        assert!(mid.dot(want).abs() > 1.0 - 1e-6, "{mid}");
    }

    #[test]
    fn cubic_spline_is_the_hermite_curve_with_tangents_scaled_by_the_interval() {
        // Keys (t, a, v, b): (0, _, 0, 1) and (2, 3, 4, _) on x. With td = 2 at s = 1/2:
        // h00 = 1/2, h10 = 1/8, h01 = 1/2, h11 = −1/8 → 0/2 + 2·1/8·1 + 4/2 − 2·1/8·3 = 1.5.
        let c = Curve::new(
            Property::Translation,
            Interpolation::CubicSpline,
            vec![0.0, 2.0],
            vec![
                v3(9.0, 0.0, 0.0),
                v3(0.0, 0.0, 0.0),
                v3(1.0, 0.0, 0.0),
                v3(3.0, 0.0, 0.0),
                v3(4.0, 0.0, 0.0),
                v3(9.0, 0.0, 0.0),
            ],
        )
        .unwrap();
        assert!((c.eval(1.0).x - 1.5).abs() < 1e-6, "{}", c.eval(1.0));
        // s = 1/4: h00 = 27/32, h10 = 9/64, h01 = 5/32, h11 = −3/64 → 2·9/64 + 4·5/32 − 2·3/64·3.
        let want = 2.0 * 9.0 / 64.0 + 4.0 * 5.0 / 32.0 - 2.0 * 3.0 / 64.0 * 3.0;
        assert!((c.eval(0.5).x - want).abs() < 1e-6, "{} vs {want}", c.eval(0.5));
        // The keys themselves, and held outside them.
        assert_eq!(c.eval(0.0).x, 0.0);
        assert_eq!(c.eval(2.0).x, 4.0);
        assert_eq!(c.eval(-1.0).x, 0.0);
        assert_eq!(c.eval(3.0).x, 4.0);
    }

    #[test]
    fn a_cubic_rotation_is_normalised() {
        let q = Vec4::from(Quat::from_rotation_y(1.0));
        let c = Curve::new(
            Property::Rotation,
            Interpolation::CubicSpline,
            vec![0.0, 1.0],
            vec![Vec4::ZERO, Vec4::W, Vec4::ZERO, Vec4::ZERO, q, Vec4::ZERO],
        )
        .unwrap();
        assert!((c.eval(0.3).length() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn bad_curves_name_the_accessor_at_fault() {
        let lin = Interpolation::Linear;
        let t = Property::Translation;
        assert!(matches!(Curve::new(t, lin, vec![0.0, 0.0], vec![Vec4::ZERO; 2]), Err(CurveError::Input(_))));
        assert!(matches!(
            Curve::new(t, lin, vec![0.0, 1.0], vec![Vec4::ZERO; 3]),
            Err(CurveError::Output(_))
        ));
        let cubic = Interpolation::CubicSpline;
        assert!(matches!(
            Curve::new(t, cubic, vec![0.0, 1.0], vec![Vec4::ZERO; 2]),
            Err(CurveError::Output(_))
        ));
        assert!(matches!(Curve::new(t, cubic, vec![0.0], vec![Vec4::ZERO; 3]), Err(CurveError::Input(_))));
    }

    #[test]
    fn decompose_is_exact_for_a_sheared_parent_times_a_rotation() {
        let m = Mat4::from_scale(Vec3::new(2.0, 1.0, 0.5))
            * Mat4::from_rotation_z(0.7)
            * Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let d = decompose(&m);
        let a = d.to_affine();
        for p in [Vec3::X, Vec3::Y, Vec3::Z, Vec3::new(1.0, -2.0, 3.0)] {
            assert!((a.transform_point3(p) - m.transform_point3(p)).length() < 1e-5);
        }
        let mirror = Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0)) * Mat4::from_rotation_x(0.3);
        let a = decompose(&mirror).to_affine();
        assert!((a.transform_point3(Vec3::ONE) - mirror.transform_point3(Vec3::ONE)).length() < 1e-5);
    }

    #[test]
    fn linear_translation_needs_two_keys_and_an_orbit_more() {
        let range = TimeRange::FULL;
        let bounds = (Vec3::splat(-0.1), Vec3::splat(0.1));
        let keys = motion_keys(|x| Mat4::from_translation(Vec3::new(x, 0.0, 0.0)), &range, bounds).unwrap();
        assert_eq!(keys.len(), 2);
        // A node 1 away from a parent that turns 90°: its origin moves on an arc.
        let orbit = |x: f32| Mat4::from_rotation_z(x * FRAC_PI_2) * Mat4::from_translation(Vec3::X);
        let keys = motion_keys(orbit, &range, bounds).unwrap();
        assert!(keys.len() > 2, "{}", keys.len());
        assert!(motion_keys(|_| Mat4::IDENTITY, &range, bounds).is_none());
    }

    #[test]
    fn a_dolly_and_a_pan_need_two_camera_keys_and_an_orbit_follows_its_arc() {
        let range = TimeRange { start: 0.0, end: 1.0 };
        let times = reference_times(&range);
        let keys_of = |pose: &dyn Fn(f32) -> Pose| {
            let poses: Vec<Pose> = times.iter().map(|&x| pose(x)).collect();
            camera_keys(&times, &poses)
        };
        assert!(keys_of(&|_| (Quat::IDENTITY, Vec3::ONE)).is_none(), "a still camera has no keys");
        let dolly = keys_of(&|x| (Quat::IDENTITY, Vec3::new(3.0 * x, 1.0, 0.0))).unwrap();
        assert_eq!(dolly.iter().map(|k| k.0).collect::<Vec<_>>(), [0.0, 1.0]);
        let pan = keys_of(&|x| (Quat::from_rotation_y(x * FRAC_PI_2), Vec3::Y)).unwrap();
        assert_eq!(pan.len(), 2, "a pan about the eye at constant speed is one slerp");
        // An eye 5 from a pivot turning 90°: the chord of n segments sags 5·(1 − cos(π/4n))
        // below the arc, under 10⁻³ of the travel 5√2 first at n = 16 (5.9·10⁻³ < 7.1·10⁻³;
        // n = 8 sags 2.4·10⁻²).
        let orbit = |x: f32| {
            let r = Quat::from_rotation_y(x * FRAC_PI_2);
            (r, r * Vec3::new(0.0, 0.0, 5.0))
        };
        let keys = keys_of(&orbit).unwrap();
        assert_eq!(keys.len(), 17);
        for (k, (t, (r, p))) in keys.iter().enumerate() {
            assert_eq!(*t, k as f32 / 16.0);
            assert_eq!((*r, *p), orbit(*t), "the keys are the true poses at their times");
        }
    }

    #[test]
    fn weight_curves_interpolate_each_target_with_the_spec_layout() {
        // Two targets, keys at 0 and 2 s: LINEAR (0, 1) → (1, 3); at 0.5 s, s = 1/4.
        let c = WeightCurve::new(Interpolation::Linear, vec![0.0, 2.0], vec![0.0, 1.0, 1.0, 3.0], 2).unwrap();
        let mut w = [0.0; 2];
        c.eval(0.5, &mut w);
        assert_eq!(w, [0.25, 1.5]);
        c.eval(-1.0, &mut w);
        assert_eq!(w, [0.0, 1.0]);
        c.eval(5.0, &mut w);
        assert_eq!(w, [1.0, 3.0]);
        let c = WeightCurve::new(Interpolation::Step, vec![0.0, 2.0], vec![0.0, 1.0, 1.0, 3.0], 2).unwrap();
        c.eval(1.999, &mut w);
        assert_eq!(w, [0.0, 1.0]);
        // CUBICSPLINE, per key [a0 a1 | v0 v1 | b0 b1]: target 0 goes 0 → 4 with out-tangent 1
        // and in-tangent 3 (the translation test's curve: 1.5 at s = 1/2 with td = 2), target 1
        // holds 2 with zero tangents.
        let values = vec![9.0, 9.0, 0.0, 2.0, 1.0, 0.0, 3.0, 0.0, 4.0, 2.0, 9.0, 9.0];
        let c = WeightCurve::new(Interpolation::CubicSpline, vec![0.0, 2.0], values, 2).unwrap();
        c.eval(1.0, &mut w);
        assert!((w[0] - 1.5).abs() < 1e-6 && (w[1] - 2.0).abs() < 1e-6, "{w:?}");
        // s = 1/4: 2·9/64·1 + 4·5/32 − 2·3/64·3.
        c.eval(0.5, &mut w);
        let want = 2.0 * 9.0 / 64.0 + 4.0 * 5.0 / 32.0 - 2.0 * 3.0 / 64.0 * 3.0;
        assert!((w[0] - want).abs() < 1e-6, "{w:?} vs {want}");
        // Counts: 3 values for 2 keys of 2 targets.
        assert!(matches!(
            WeightCurve::new(Interpolation::Linear, vec![0.0, 1.0], vec![0.0; 3], 2),
            Err(CurveError::Output(_))
        ));
    }
}
