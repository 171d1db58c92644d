//! Line lights: emissive capsule segments (`geometry::segment`) whose emitter is the thin
//! cylinder of radius `r` around each segment, with uniform radiance `L` (the material's
//! `emission`; the end caps are dark). The light's integral is over the **line**: three
//! estimators, chosen by the scene's `light_sampling` (or, for one light, its shape's
//! `sampling` key), sample it.
//!
//! # Radiance and power
//!
//! Users give the cylinder's radiance `L`. A length element `dl` of the cylinder seen at
//! angle `α` to its axis shows the projected area `2r·sin α·dl`, so its intensity per length is
//! `2r L sin α`, and its power per length is `Φ' = 2πr · πL = 2π² r L` (its area per length
//! times the Lambertian exitance `πL`). A light of power `Φ'` per length has
//! `L = Φ' / (2π² r)`. [`LineLight::power`] is `2π² r ℓ L` (luminance), for light selection.
//!
//! # Irradiance
//!
//! At a point `p` with normal `n_p`, with `ρ(l)` the distance to the axis point `a + l·ŵ`,
//! `θ` the angle between `n_p` and the direction to it, the thin-cylinder irradiance is
//!
//! `E = ∫₀^ℓ L · 2r sin α(l) · cos θ(l) / ρ(l)² dl`                                      (1)
//!
//! Put `h` = the distance from `p` to the segment's line, `l₀` = the foot of the perpendicular,
//! and `φ = atan((l − l₀)/h)` the angle along the segment seen from `p` (Nishita, Okamura,
//! Nakamae 1985, "Shading models for point and linear sources", ACM TOG 4(2); Picott 1992,
//! "Extensions of the linear and area lighting models", IEEE CG&A 12(2)). Then `ρ = h / cos φ`,
//! `sin α = h/ρ = cos φ`, `dl = h dφ / cos² φ`, so `dl / ρ² = dφ / h`: the line's `1/ρ²` falloff
//! is exactly the density of a uniform angle. Where the whole segment is above the horizon of
//! `n_p`, (1) has the closed form in the endpoint angles `φ₀, φ₁`
//!
//! `E = (r L / h²) [A (φ + ½ sin 2φ) − B h cos² φ]_{φ₀}^{φ₁}`, `A = n_p · (foot − p)`, `B = n_p · ŵ`,
//!
//! which `tests/line_lights.rs` derives and checks the estimators against.
//!
//! # The estimators
//!
//! A light sample is a point `q` on the cylinder's side that faces `p`: a segment is picked
//! with probability ∝ its length, then a coordinate `l` along it with density `p_l(l)`, then a
//! position across the visible part of the cylinder. From `p` at distance `h > r` from the axis
//! the side points with outward normal `n` and `n·e > r/h` are the visible ones (`e` the unit
//! vector from the axis towards `p`, perpendicular to it; the same arc for every `l`: the
//! cylinder is straight). Writing `n = cos ψ e + sin ψ (ŵ × e)`, the visible arc is
//! `|ψ| < β = acos(r/h)`; `sin ψ` is drawn uniformly in `[−sin β, sin β]` (uniform in the
//! projected width), so `p(ψ) = cos ψ / (2 sin β)`. The surface element is `dA = r dψ dl`, so
//!
//! `p_A(q) = P_seg · p_l(l) · cos ψ / (2 r sin β)`,  `p_ω(q) = p_A(q) ρ_q² / cos θ_q`
//!
//! (`ρ_q = |q − p|`, `θ_q` the angle between `n` and `p − q`). The estimate `L cos θ / p_ω` is
//! `2 r L (cos θ cos θ_q / cos ψ) sin β / (ρ_q² p_l)`, which for `r ≪ h` is the 1D estimator
//! `L 2r sin α cos θ / (ρ² p_l)` of (1). Both techniques below differ only in `p_l`:
//!
//! * **length** (`light_sampling = "area"`, or `sampling = "length"`): `l` uniform,
//!   `p_l = 1/ℓ` — the 1D line domain itself;
//! * **angle** (`"solid-angle"` and `"mis"`, or `sampling = "angle"`): `φ` uniform in
//!   `[φ₀, φ₁]`, `l = l₀ + h tan φ`, so `p_l = (dφ/dl) / Δφ = h / (Δφ (h² + (l − l₀)²))`
//!   (`Δφ = φ₁ − φ₀`). It removes the `1/ρ²` of (1) exactly (pbrt-style change of variables;
//!   the "solid-angle" analogue for lines), leaving only `cos θ · sin α` to vary. Below
//!   `Δφ` = [`MIN_LINE_ANGLE`] the angles lose precision in f32 and length sampling is used,
//!   by both `sample` and `pdf`;
//! * **BSDF** (`"bsdf"`): no light sample; BSDF rays that hit the cylinder find its radiance.
//!
//! With `"mis"`, the angle technique and BSDF sampling are combined by the power heuristic.
//! [`LineLight::pdf`] inverts the sample at a point `q` hit by a BSDF ray (its `l` from the
//! projection onto the axis, its `ψ` from `n · e`) and evaluates the same `p_ω`, so the MIS
//! weights use the density the light sampler would have had. Points the sampler cannot
//! produce (the caps, which do not emit, and the side facing away) have density 0.

use glam::{Vec2, Vec3};

use super::area::luminance;
use super::{LightSample, LightSampling};
use crate::geometry::{Geometry, Shape};

/// Below this subtended angle (radians) angle sampling falls back to length sampling.
pub const MIN_LINE_ANGLE: f32 = 1e-4;

/// How a line light draws its coordinate along the segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LineSampling {
    /// Uniform in length.
    Length,
    /// Uniform in the angle the segment subtends.
    Angle,
}

impl std::str::FromStr for LineSampling {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "length" => Ok(LineSampling::Length),
            "angle" => Ok(LineSampling::Angle),
            other => Err(format!("unknown line sampling '{other}' (known: length, angle)")),
        }
    }
}

/// An emissive segment set seen as thin cylinders (module doc).
#[derive(Clone, Debug)]
pub struct LineLight {
    /// The emitting object (index into `Geometry::objects`; a segment object).
    pub object: u32,
    pub radiance: Vec3,
    /// The technique for every light-sampling strategy, if the scene fixed one for this light.
    pub sampling: Option<LineSampling>,
    /// Cumulative segment lengths (at time 0), normalised to end at 1.
    cdf: Vec<f32>,
    /// Total cylinder area `Σ 2π r ℓ` at time 0.
    area: f32,
}

/// The segment `a → b` of radius `r` as seen from `p`.
#[derive(Clone, Copy, Debug)]
struct View {
    a: Vec3,
    w: Vec3,
    len: f32,
    r: f32,
    /// Unit vector from the axis towards `p`, perpendicular to it.
    e: Vec3,
    /// Distance from `p` to the axis's line.
    h: f32,
    /// Coordinate of the foot of the perpendicular from `p`.
    l0: f32,
    /// `sin β`, β the half-width of the visible arc.
    sin_beta: f32,
}

impl View {
    /// `None` when `p` is inside the infinite cylinder (no point of the side faces it).
    #[inline]
    fn new(a: Vec3, b: Vec3, r: f32, p: Vec3) -> Option<View> {
        let axis = b - a;
        let len = axis.length();
        if len <= 0.0 {
            return None;
        }
        let w = axis / len;
        let f = p - a;
        let l0 = f.dot(w);
        let perp = f - w * l0;
        let h = perp.length();
        if h.is_nan() || h <= r {
            return None;
        }
        let c = r / h;
        let sin_beta = ((1.0 - c) * (1.0 + c)).sqrt();
        Some(View { a, w, len, r, e: perp / h, h, l0, sin_beta })
    }

    /// The technique along the segment: `Some((φ₀, Δφ))` for angle sampling, `None` for length.
    #[inline]
    fn angles(&self, sampling: LineSampling) -> Option<(f32, f32)> {
        if sampling == LineSampling::Length {
            return None;
        }
        let phi0 = (-self.l0).atan2(self.h);
        let phi1 = (self.len - self.l0).atan2(self.h);
        let dphi = phi1 - phi0;
        (dphi >= MIN_LINE_ANGLE && dphi.is_finite()).then_some((phi0, dphi))
    }

    /// The density of the coordinate `l` along the segment.
    #[inline]
    fn p_l(&self, angles: Option<(f32, f32)>, l: f32) -> f32 {
        match angles {
            None => 1.0 / self.len,
            Some((_, dphi)) => {
                let x = l - self.l0;
                self.h / (dphi * (self.h * self.h + x * x))
            }
        }
    }

    /// The solid-angle density at `p` of the side point `q` with normal `n`, coordinate `l`
    /// and `cos ψ = n·e`, or 0 where the sampler cannot produce it.
    #[inline]
    fn pdf(&self, p: Vec3, angles: Option<(f32, f32)>, q: Vec3, n: Vec3, l: f32, cos_psi: f32) -> f32 {
        let to_q = q - p;
        let d2 = to_q.length_squared();
        let cos_q = -n.dot(to_q) / d2.sqrt();
        if !(cos_q > 0.0 && cos_psi * self.h > self.r && (0.0..=self.len).contains(&l)) {
            return 0.0;
        }
        self.p_l(angles, l) * cos_psi / (2.0 * self.r * self.sin_beta) * d2 / cos_q
    }
}

impl LineLight {
    /// The light of segment object `object` with `radiance`; `None` if it is no segment object
    /// or has no length.
    pub fn new(
        geometry: &Geometry,
        object: u32,
        radiance: Vec3,
        sampling: Option<LineSampling>,
    ) -> Option<LineLight> {
        let o = &geometry.objects[object as usize];
        let Shape::Segments(_) = o.shape else { return None };
        if !super::keeps_spheres(&o.placement) {
            return None; // the loader refuses these: a capsule must stay a capsule
        }
        let mut acc = 0.0f64;
        let mut area = 0.0f64;
        let mut cdf = Vec::new();
        for prim in 0..geometry.shape_len(o.shape) as u32 {
            let (a, b, r) = geometry.world_segment(object, prim, 0.0)?;
            let len = (b - a).length() as f64;
            acc += len;
            area += std::f64::consts::TAU * r as f64 * len;
            cdf.push(acc as f32);
        }
        if acc <= 0.0 {
            return None;
        }
        for c in &mut cdf {
            *c /= acc as f32;
        }
        if let Some(last) = cdf.last_mut() {
            *last = 1.0;
        }
        Some(LineLight { object, radiance, sampling, cdf, area: area as f32 })
    }

    /// Emitted power for light selection: `π · A · L` with `A = 2π r ℓ` (module doc).
    pub fn power(&self) -> f32 {
        std::f32::consts::PI * self.area * luminance(self.radiance)
    }

    /// The technique `strategy` (the light strategy: area or solid-angle) uses for this light.
    #[inline]
    pub fn technique(&self, strategy: LightSampling) -> LineSampling {
        self.sampling.unwrap_or(match strategy {
            LightSampling::Area => LineSampling::Length,
            _ => LineSampling::Angle,
        })
    }

    /// Probability of picking segment `prim`.
    #[inline]
    fn segment_probability(&self, prim: usize) -> f32 {
        self.cdf[prim] - if prim == 0 { 0.0 } else { self.cdf[prim - 1] }
    }

    /// Samples a point on the light's cylinders seen from `p` at `time` (module doc): `u_prim`
    /// picks the segment, `u.x` the coordinate along it, `u.y` the position across.
    #[inline]
    pub fn sample(
        &self,
        geometry: &Geometry,
        p: Vec3,
        time: f32,
        strategy: LightSampling,
        u_prim: f32,
        u: Vec2,
    ) -> Option<LightSample> {
        let prim = self.cdf.partition_point(|&c| c <= u_prim).min(self.cdf.len() - 1);
        let p_prim = self.segment_probability(prim);
        let (a, b, r) = geometry.world_segment(self.object, prim as u32, time)?;
        let view = View::new(a, b, r, p)?;
        let angles = view.angles(self.technique(strategy));
        let l = match angles {
            None => u.x * view.len,
            Some((phi0, dphi)) => (view.l0 + view.h * (phi0 + u.x * dphi).tan()).clamp(0.0, view.len),
        };
        let sin_psi = (2.0 * u.y - 1.0) * view.sin_beta;
        let cos_psi = ((1.0 - sin_psi) * (1.0 + sin_psi)).max(0.0).sqrt();
        let n = view.e * cos_psi + view.w.cross(view.e) * sin_psi;
        let q = view.a + view.w * l + n * r;
        let pdf = p_prim * view.pdf(p, angles, q, n, l, cos_psi);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return None;
        }
        let to_q = q - p;
        let dist = to_q.length();
        Some(LightSample {
            wi: to_q / dist,
            dist,
            radiance: self.radiance,
            pdf,
            delta: false,
            first_hit: None,
            own_primitive: Some((self.object, prim as u32)),
        })
    }

    /// The solid-angle density at `p` with which `strategy` would have sampled the point `q`
    /// of segment `prim` at `time` (for MIS when a BSDF ray hits the light).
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
        let Some((a, b, r)) = geometry.world_segment(self.object, prim, time) else { return 0.0 };
        let Some(view) = View::new(a, b, r, p) else { return 0.0 };
        let l = (q - a).dot(view.w);
        let n = (q - (a + view.w * l)).normalize_or_zero();
        let angles = view.angles(self.technique(strategy));
        self.segment_probability(prim as usize) * view.pdf(p, angles, q, n, l, n.dot(view.e))
    }
}

#[cfg(test)]
mod tests {
    use glam::UVec2;

    use super::*;
    use crate::accel::{bvh::BvhAccel, Accel, Ray};
    use crate::geometry::{Object, Placement, Segments, TimeRange};
    use crate::sampling::{Sampler, SamplerConfig, SamplerType};

    /// Every sample's density equals `pdf` at the point its ray hits first, for both
    /// techniques, near (angle sampling) and far (beyond [`MIN_LINE_ANGLE`]: length), for a
    /// set of two segments and a moving segment at several times.
    #[test]
    fn sample_and_pdf_agree() {
        let sets = [
            Segments::new(&[
                (Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, 1.2, 0.0), 0.05),
                (Vec3::new(0.0, 1.5, -1.0), Vec3::new(0.3, 1.5, 1.0), 0.02),
            ]),
            Segments {
                steps: vec![
                    vec![Vec3::new(-1.0, 1.0, 0.0).extend(0.1), Vec3::new(1.0, 1.0, 0.0).extend(0.1)],
                    vec![Vec3::new(-1.0, 2.0, 0.5).extend(0.1), Vec3::new(1.5, 1.0, 0.0).extend(0.1)],
                ],
            },
        ];
        for (k, set) in sets.into_iter().enumerate() {
            let geometry = Geometry {
                segments: vec![set],
                disks: Vec::new(),
                objects: vec![Object::segments(0, Placement::World, TimeRange::FULL)],
                ..Default::default()
            };
            let accel = BvhAccel::build(&geometry).unwrap();
            let mut sampler = SamplerConfig::new(SamplerType::Independent, 1, 13).build();
            let mut compared = 0;
            for sampling in [LineSampling::Length, LineSampling::Angle] {
                let light = LineLight::new(&geometry, 0, Vec3::ONE, Some(sampling)).unwrap();
                for p in [Vec3::new(0.2, 0.0, 0.1), Vec3::new(0.9, 1.1, 0.3), Vec3::new(3e4, -6e4, 4e4)] {
                    for time in [0.0, 0.4] {
                        for i in 0..1000 {
                            sampler.start_pixel_sample(UVec2::ZERO, i);
                            let (u_prim, u) = (sampler.next_1d(), sampler.next_2d());
                            let Some(s) = light.sample(&geometry, p, time, LightSampling::Mis, u_prim, u)
                            else {
                                continue;
                            };
                            let Some(hit) = accel.intersect(&Ray::new(p, s.wi, time)) else { continue };
                            // The far point fixes the hit point only to |p|·ε: compare the near ones.
                            if p.length() > 100.0 || (hit.t - s.dist).abs() > 1e-4 * s.dist {
                                continue;
                            }
                            let q = p + s.wi * hit.t;
                            let pdf = light.pdf(&geometry, p, time, LightSampling::Mis, hit.prim_id, q);
                            let rel = (pdf - s.pdf).abs() / s.pdf;
                            // Grazing points (cos θ_q → 0) amplify the rounding of q.
                            let to_q = (q - p).normalize();
                            let si = geometry.interaction(&Ray::new(p, s.wi, time), &hit);
                            if si.ng.dot(-to_q) < 0.05 {
                                continue;
                            }
                            assert!(
                                rel < 2e-3,
                                "set {k}, {sampling:?} from {p} at {time}: {} vs {pdf}",
                                s.pdf
                            );
                            compared += 1;
                        }
                    }
                }
            }
            assert!(compared > 4000, "set {k}: only {compared} compared");
        }
    }

    #[test]
    fn techniques_follow_the_strategy_and_the_angle() {
        let geometry = Geometry {
            segments: vec![Segments::one(Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), 0.01)],
            disks: Vec::new(),
            objects: vec![Object::segments(0, Placement::World, TimeRange::FULL)],
            ..Default::default()
        };
        let light = LineLight::new(&geometry, 0, Vec3::ONE, None).unwrap();
        assert_eq!(light.technique(LightSampling::Area), LineSampling::Length);
        assert_eq!(light.technique(LightSampling::Mis), LineSampling::Angle);
        let v = View::new(Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), 0.01, Vec3::ZERO).unwrap();
        assert!(v.angles(LineSampling::Angle).is_some());
        let far =
            View::new(Vec3::new(-1.0, 1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), 0.01, Vec3::new(0.0, 1e5, 0.0));
        assert!(far.unwrap().angles(LineSampling::Angle).is_none(), "2e-5 rad is below the minimum");
        // Inside the infinite cylinder nothing faces the point.
        assert!(View::new(Vec3::ZERO, Vec3::X, 0.1, Vec3::new(2.0, 0.05, 0.0)).is_none());
        assert!((light.power() - 2.0 * std::f32::consts::PI.powi(2) * 0.01 * 2.0).abs() < 1e-5);
    }
}
