//! Materials: a BSDF and an optional emission (pbrt-v4 ch. 9, "Reflection Models").
//!
//! BSDFs work in a local shading frame where the normal is +z ([`Frame`]); closed sets are
//! enums forwarding by `match`, so the per-sample path dispatches statically.

pub mod diffuse;

use glam::{Vec2, Vec3};

pub use diffuse::Diffuse;

/// An orthonormal frame around a normal (Duff et al. 2017, "Building an Orthonormal Basis,
/// Revisited").
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub s: Vec3,
    pub t: Vec3,
    pub n: Vec3,
}

impl Frame {
    /// The frame with `n` as its z axis.
    #[inline]
    pub fn from_normal(n: Vec3) -> Frame {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { s, t, n }
    }

    /// World → local.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local → world.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// A sampled BSDF direction: `f` is the BSDF value, `pdf` its solid-angle density.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    pub f: Vec3,
    pub pdf: f32,
}

/// The closed set of BSDFs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bsdf {
    Diffuse(Diffuse),
}

impl Bsdf {
    /// BSDF value for local directions `wo`, `wi`.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match self {
            Bsdf::Diffuse(d) => d.eval(wo, wi),
        }
    }

    /// Solid-angle pdf of sampling `wi` given `wo`.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Diffuse(d) => d.pdf(wo, wi),
        }
    }

    /// Samples `wi` given `wo` from two uniform numbers.
    #[inline]
    pub fn sample(&self, wo: Vec3, u: Vec2) -> Option<BsdfSample> {
        match self {
            Bsdf::Diffuse(d) => d.sample(wo, u),
        }
    }

    /// The BSDF's reflectance colour, for the albedo AOV.
    pub fn albedo(&self) -> Vec3 {
        match self {
            Bsdf::Diffuse(d) => d.albedo,
        }
    }

    /// Whether the BSDF reflects nothing (then paths end at it).
    pub fn is_black(&self) -> bool {
        match self {
            Bsdf::Diffuse(d) => d.albedo == Vec3::ZERO,
        }
    }
}

/// A surface's material: how it scatters and what it emits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub bsdf: Bsdf,
    /// Emitted radiance (linear RGB); zero for non-emitters.
    pub emission: Vec3,
    /// Whether the surface emits from its back side too (the front is the geometric normal's).
    pub two_sided: bool,
}

impl Material {
    /// Radiance emitted towards `w` (pointing away from the surface) by a surface with
    /// geometric normal `ng`.
    #[inline]
    pub fn emitted(&self, ng: Vec3, w: Vec3) -> Vec3 {
        if self.emission == Vec3::ZERO || (!self.two_sided && ng.dot(w) <= 0.0) {
            Vec3::ZERO
        } else {
            self.emission
        }
    }

    /// Whether the material emits light.
    pub fn is_emissive(&self) -> bool {
        self.emission != Vec3::ZERO
    }
}
