//! Fresnel reflectance and the reflect/refract helpers shared by the BSDFs (pbrt-v4 §9.3,
//! "Specular Reflection and Transmission"; the conductor formula is pbrt-v3 §8.2.1's real-arithmetic
//! form of the complex Fresnel equations).
//!
//! Conductors are described either physically, by a complex index of refraction `eta + i·k` per
//! RGB channel, or by an artist's colour with Schlick's approximation
//! `F(θ) = r0 + (1 − r0)(1 − cos θ)^5` (Schlick 1994, "An Inexpensive BRDF Model for
//! Physically-based Rendering"): `r0` is the normal-incidence reflectance and the edge goes to
//! white. An artist's colour of 1 is a perfect mirror (`F ≡ 1`).

use glam::Vec3;

/// Unpolarised Fresnel reflectance of a dielectric interface for light arriving with
/// `cos_i = cos θi` (negative: from the inside) and relative index `eta` (inside / outside).
/// Returns 1 on total internal reflection.
#[inline]
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let mut cos_i = cos_i.clamp(-1.0, 1.0);
    let mut eta = eta;
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
    }
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// Fresnel reflectance of a conductor with complex index `eta + i·k` (per channel) for
/// `cos_i ∈ [0, 1]` (pbrt-v3 `FrConductor`).
#[inline]
pub fn fresnel_conductor(cos_i: f32, eta: Vec3, k: Vec3) -> Vec3 {
    let c = cos_i.clamp(0.0, 1.0);
    let cos2 = c * c;
    let sin2 = 1.0 - cos2;
    let eta2 = eta * eta;
    let k2 = k * k;
    let t0 = eta2 - k2 - Vec3::splat(sin2);
    let a2_plus_b2 = (t0 * t0 + 4.0 * eta2 * k2).max(Vec3::ZERO).powf(0.5);
    let t1 = a2_plus_b2 + Vec3::splat(cos2);
    let a = (0.5 * (a2_plus_b2 + t0)).max(Vec3::ZERO).powf(0.5);
    let t2 = 2.0 * c * a;
    let rs = (t1 - t2) / (t1 + t2);
    let t3 = cos2 * a2_plus_b2 + Vec3::splat(sin2 * sin2);
    let t4 = t2 * sin2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    (0.5 * (rp + rs)).clamp(Vec3::ZERO, Vec3::ONE)
}

/// Schlick's approximation with normal-incidence reflectance `r0`.
#[inline]
pub fn fresnel_schlick(cos_i: f32, r0: Vec3) -> Vec3 {
    let m = (1.0 - cos_i.clamp(0.0, 1.0)).powi(5);
    r0 + (Vec3::ONE - r0) * m
}

/// How a conductor's Fresnel reflectance is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConductorFresnel {
    /// Complex index of refraction per RGB channel (relative to the outside medium).
    Complex { eta: Vec3, k: Vec3 },
    /// Schlick's approximation with the artist's normal-incidence colour `r0`.
    Schlick { r0: Vec3 },
}

impl ConductorFresnel {
    /// Reflectance for `cos_i = |cos θ|` of the incident direction to the (micro)normal.
    #[inline]
    pub fn eval(&self, cos_i: f32) -> Vec3 {
        match *self {
            ConductorFresnel::Complex { eta, k } => fresnel_conductor(cos_i, eta, k),
            ConductorFresnel::Schlick { r0 } => fresnel_schlick(cos_i, r0),
        }
    }

    /// Normal-incidence reflectance (for the albedo AOV).
    pub fn normal_reflectance(&self) -> Vec3 {
        self.eval(1.0)
    }
}

/// A named metal: RGB complex index of refraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metal {
    pub name: &'static str,
    pub eta: Vec3,
    pub k: Vec3,
}

/// Metal presets: RGB `(eta, k)` as commonly quoted for real-time and offline renderers,
/// the measured spectral data (Palik; Rakić et al. 1998, as tabulated in pbrt-v4's `spectra`)
/// evaluated near 650, 550 and 450 nm. An RGB approximation of a spectral quantity: the hue is
/// right, the saturation only approximately.
pub const METALS: [Metal; 4] = [
    Metal { name: "gold", eta: Vec3::new(0.18299, 0.42108, 1.3734), k: Vec3::new(3.4242, 2.3459, 1.7704) },
    Metal { name: "silver", eta: Vec3::new(0.15943, 0.14512, 0.13547), k: Vec3::new(3.9291, 3.1900, 2.3808) },
    Metal {
        name: "copper",
        eta: Vec3::new(0.27105, 0.67693, 1.31640),
        k: Vec3::new(3.60920, 2.62480, 2.29210),
    },
    Metal {
        name: "aluminium",
        eta: Vec3::new(1.65746, 0.88066, 0.52122),
        k: Vec3::new(9.22387, 6.26952, 4.83701),
    },
];

/// The preset called `name`.
pub fn metal(name: &str) -> Option<Metal> {
    METALS.iter().copied().find(|m| m.name == name)
}

/// Mirror `wo` about the normal `n` (both pointing away from the surface).
#[inline]
pub fn reflect(wo: Vec3, n: Vec3) -> Vec3 {
    -wo + 2.0 * wo.dot(n) * n
}

/// Refract `wi` through the interface with normal `n` and relative index `eta` (the side `n`
/// points into is the outside; pbrt-v4 `Refract`). Returns the refracted direction and the
/// relative index `etap` actually used (`eta` when entering, `1/eta` when leaving), or `None`
/// on total internal reflection.
#[inline]
pub fn refract(wi: Vec3, n: Vec3, eta: f32) -> Option<(Vec3, f32)> {
    let mut cos_i = n.dot(wi);
    let (mut eta, mut n) = (eta, n);
    if cos_i < 0.0 {
        eta = 1.0 / eta;
        cos_i = -cos_i;
        n = -n;
    }
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = sin2_i / (eta * eta);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some((-wi / eta + (cos_i / eta - cos_t) * n, eta))
}

/// `v` mirrored through the surface plane (`z → −z`).
#[inline]
pub fn flip_z(v: Vec3) -> Vec3 {
    Vec3::new(v.x, v.y, -v.z)
}

/// The hemispherical average of a dielectric's Fresnel reflectance,
/// `F_dr = ∫ F(cos θ, eta) 2 cos θ d(cos θ)` (light arriving from the outside for `eta > 1`;
/// pass `1/eta` for the inside). Midpoint rule in `cos²θ`, 4096 points, f64: used once per
/// material at load time.
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    let n = 4096;
    let mut sum = 0.0f64;
    for i in 0..n {
        // u = cos²θ is uniform under the 2 cos θ d(cos θ) measure.
        let u = (i as f64 + 0.5) / n as f64;
        sum += fresnel_dielectric(u.sqrt() as f32, eta) as f64;
    }
    (sum / n as f64) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_fresnel_known_values() {
        // Normal incidence: ((η − 1)/(η + 1))².
        assert!((fresnel_dielectric(1.0, 1.5) - 0.04).abs() < 1e-6);
        // Grazing: 1.
        assert!((fresnel_dielectric(0.0, 1.5) - 1.0).abs() < 1e-6);
        // From inside, beyond the critical angle asin(1/1.5) ≈ 41.8°: total internal reflection.
        assert_eq!(fresnel_dielectric(-(50f32.to_radians().cos()), 1.5), 1.0);
        // Same reflectance from both sides at matched angles (Snell pairs).
        let ci = 0.8f32;
        let ct = (1.0 - (1.0 - ci * ci) / (1.5 * 1.5)).sqrt();
        assert!((fresnel_dielectric(ci, 1.5) - fresnel_dielectric(-ct, 1.5)).abs() < 1e-5);
    }

    #[test]
    fn conductor_with_zero_k_is_a_dielectric() {
        for c in [0.05f32, 0.3, 0.7, 1.0] {
            let f = fresnel_conductor(c, Vec3::splat(1.5), Vec3::ZERO);
            assert!((f.x - fresnel_dielectric(c, 1.5)).abs() < 1e-5, "{c}: {f}");
        }
        // Normal incidence: ((η−1)² + k²)/((η+1)² + k²).
        let (eta, k) = (Vec3::new(0.2, 0.4, 1.4), Vec3::new(3.4, 2.3, 1.8));
        let want = ((eta - 1.0) * (eta - 1.0) + k * k) / ((eta + 1.0) * (eta + 1.0) + k * k);
        assert!((fresnel_conductor(1.0, eta, k) - want).abs().max_element() < 1e-5);
    }

    #[test]
    fn refraction_obeys_snell() {
        let wi = Vec3::new(0.6, 0.0, 0.8);
        let (wt, etap) = refract(wi, Vec3::Z, 1.5).unwrap();
        assert_eq!(etap, 1.5);
        assert!((wt.length() - 1.0).abs() < 1e-6 && wt.z < 0.0);
        assert!((wi.x - 1.5 * -wt.x).abs() < 1e-6, "sin θi = η sin θt");
        assert!(refract(Vec3::new(0.9, 0.0, -0.435_89), Vec3::Z, 1.5).is_none(), "TIR");
    }

    #[test]
    fn diffuse_fresnel_reflectance_of_glass() {
        // d'Eon & Irving 2011 fit: F_dr(1.5) ≈ 0.0918 (external); internal 1 − (1 − F_ext)/η².
        let ext = fresnel_diffuse_reflectance(1.5);
        assert!((ext - 0.0918).abs() < 2e-3, "{ext}");
        let int = fresnel_diffuse_reflectance(1.0 / 1.5);
        assert!((int - (1.0 - (1.0 - ext) / 2.25)).abs() < 1e-3, "{int}");
    }
}
