//! Materials: a BSDF, an optional colour texture and an optional emission (pbrt-v4 ch. 9,
//! "Reflection Models", and ch. 10, "Textures and Materials").
//!
//! BSDFs work in a local shading frame where the normal is +z ([`Frame`]); the integrator
//! builds the frame from the shading normal on the geometric normal's (front) side, so a
//! dielectric knows `wo.z > 0` is outside. Closed sets are enums forwarding by `match`, so the
//! per-sample path dispatches statically. BSDFs are plain `Copy` data: a textured material is
//! resolved into a concrete [`Bsdf`] at each hit by [`Material::bsdf_at`], so evaluation needs
//! no `uv` and allocates nothing.
//!
//! Delta (specular) lobes — mirrors, smooth glass, the plastic coat — have no density: `eval`
//! and `pdf` return 0 for them and only `sample` produces them, with
//! [`BsdfSample::is_specular`] set. [`Bsdf::is_specular`] says a BSDF is delta only (next-event
//! estimation is pointless there). One BSDF per file: [`Diffuse`], [`Conductor`],
//! [`RoughConductor`], [`Dielectric`], [`RoughDielectric`], [`Plastic`], [`MetallicRoughness`]
//! (glTF 2.0's BRDF, scene type `pbr`), [`PbrTransmission`] (that BRDF mixed with a tinted rough
//! dielectric: glTF's `KHR_materials_transmission` and `KHR_materials_ior`); Fresnel terms in
//! [`fresnel`], textures in [`texture`]. Documented with measurements in `docs/materials.md`.

pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod metallic_roughness;
pub mod normal_map;
pub mod plastic;
pub mod rough_conductor;
pub mod rough_dielectric;
pub mod texture;
pub mod transmission;

use glam::{Vec2, Vec3};

pub use conductor::Conductor;
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use fresnel::ConductorFresnel;
pub use metallic_roughness::MetallicRoughness;
pub use normal_map::NormalMap;
pub use plastic::Plastic;
pub use rough_conductor::{roughness_to_alpha, RoughConductor, MIN_ALPHA};
pub use rough_dielectric::RoughDielectric;
pub use texture::{ImageTexture, Texture, Wrap};
pub use transmission::PbrTransmission;

/// A sampled BSDF direction: `f` is the BSDF value, `pdf` its solid-angle density — or, when
/// `is_specular`, the discrete probability of choosing that delta lobe, `f` then being the
/// lobe's weight divided by `|cos θi|` so that `f·|cos θi|/pdf` is the path throughput factor
/// either way.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    pub wi: Vec3,
    pub f: Vec3,
    pub pdf: f32,
    /// Whether `wi` came from a delta lobe (then `eval`/`pdf` at `wi` are 0 and light sampling
    /// cannot find this direction: emission hit next must be counted).
    pub is_specular: bool,
    /// For a direction through the surface, the relative index of refraction `η'` it crossed
    /// (`f` carries the radiance's `1/η'²`); 1 for a reflection. Russian roulette divides the
    /// `1/η'²` back out of the throughput it judges a path by (pbrt-v4's `etaScale`), so paths
    /// inside glass are not ended for a scaling that leaving the glass undoes.
    pub eta: f32,
}

/// The closed set of BSDFs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bsdf {
    Diffuse(Diffuse),
    Conductor(Conductor),
    RoughConductor(RoughConductor),
    Dielectric(Dielectric),
    RoughDielectric(RoughDielectric),
    Plastic(Plastic),
    MetallicRoughness(MetallicRoughness),
    PbrTransmission(PbrTransmission),
}

impl Bsdf {
    /// BSDF value for local directions `wo`, `wi` (non-delta lobes only).
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match self {
            Bsdf::Diffuse(b) => b.eval(wo, wi),
            Bsdf::Conductor(b) => b.eval(wo, wi),
            Bsdf::RoughConductor(b) => b.eval(wo, wi),
            Bsdf::Dielectric(b) => b.eval(wo, wi),
            Bsdf::RoughDielectric(b) => b.eval(wo, wi),
            Bsdf::Plastic(b) => b.eval(wo, wi),
            Bsdf::MetallicRoughness(b) => b.eval(wo, wi),
            Bsdf::PbrTransmission(b) => b.eval(wo, wi),
        }
    }

    /// Solid-angle pdf of sampling `wi` given `wo` (non-delta lobes only).
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Bsdf::Diffuse(b) => b.pdf(wo, wi),
            Bsdf::Conductor(b) => b.pdf(wo, wi),
            Bsdf::RoughConductor(b) => b.pdf(wo, wi),
            Bsdf::Dielectric(b) => b.pdf(wo, wi),
            Bsdf::RoughDielectric(b) => b.pdf(wo, wi),
            Bsdf::Plastic(b) => b.pdf(wo, wi),
            Bsdf::MetallicRoughness(b) => b.pdf(wo, wi),
            Bsdf::PbrTransmission(b) => b.pdf(wo, wi),
        }
    }

    /// Samples `wi` given `wo`: `u_lobe` chooses among lobes (reflection / transmission,
    /// coat / base), `u` the direction within the lobe.
    #[inline]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match self {
            Bsdf::Diffuse(b) => b.sample(wo, u_lobe, u),
            Bsdf::Conductor(b) => b.sample(wo, u_lobe, u),
            Bsdf::RoughConductor(b) => b.sample(wo, u_lobe, u),
            Bsdf::Dielectric(b) => b.sample(wo, u_lobe, u),
            Bsdf::RoughDielectric(b) => b.sample(wo, u_lobe, u),
            Bsdf::Plastic(b) => b.sample(wo, u_lobe, u),
            Bsdf::MetallicRoughness(b) => b.sample(wo, u_lobe, u),
            Bsdf::PbrTransmission(b) => b.sample(wo, u_lobe, u),
        }
    }

    /// Whether [`Bsdf::sample`] reads `u_lobe` (it chooses among lobes). The path tracer
    /// reserves the coordinate either way and skips computing it when it is not read.
    #[inline]
    pub fn reads_lobe_sample(&self) -> bool {
        !matches!(self, Bsdf::Diffuse(_) | Bsdf::Conductor(_) | Bsdf::RoughConductor(_))
    }

    /// Whether [`Bsdf::sample`] reads `u` (a lobe with a spread of directions; the smooth
    /// mirror and glass reflect and refract in one direction each).
    #[inline]
    pub fn reads_direction_sample(&self) -> bool {
        !self.is_specular()
    }

    /// Whether every lobe is a delta (mirror, smooth glass): `eval` and `pdf` are 0 everywhere,
    /// so next-event estimation contributes nothing and can be skipped.
    #[inline]
    pub fn is_specular(&self) -> bool {
        matches!(self, Bsdf::Conductor(_) | Bsdf::Dielectric(_))
    }

    /// Whether the BSDF transmits (directions below the surface can be sampled).
    #[inline]
    pub fn is_transmissive(&self) -> bool {
        matches!(self, Bsdf::Dielectric(_) | Bsdf::RoughDielectric(_) | Bsdf::PbrTransmission(_))
    }

    /// The BSDF's reflectance colour, for the albedo AOV (normal-incidence reflectance for
    /// conductors, white for dielectrics, the base colour for `pbr`).
    pub fn albedo(&self) -> Vec3 {
        match self {
            Bsdf::Diffuse(b) => b.albedo,
            Bsdf::Conductor(b) => b.fresnel.normal_reflectance(),
            Bsdf::RoughConductor(b) => b.fresnel.normal_reflectance(),
            Bsdf::Dielectric(_) | Bsdf::RoughDielectric(_) => Vec3::ONE,
            Bsdf::Plastic(b) => b.albedo,
            Bsdf::MetallicRoughness(b) => b.base_color,
            Bsdf::PbrTransmission(b) => b.base_color,
        }
    }

    /// Whether the BSDF reflects nothing (then paths end at it). Only a black diffuse surface:
    /// a Schlick conductor of colour 0 still reflects at grazing angles, plastic has its coat.
    pub fn is_black(&self) -> bool {
        matches!(self, Bsdf::Diffuse(d) if d.albedo == Vec3::ZERO)
    }

    /// The same BSDF with its colour parameter replaced by `c` (diffuse and plastic albedo,
    /// a conductor's artist colour, the `pbr` base colour); BSDFs without a colour are returned unchanged.
    #[inline]
    pub fn with_colour(self, c: Vec3) -> Bsdf {
        match self {
            Bsdf::Diffuse(_) => Bsdf::Diffuse(Diffuse { albedo: c }),
            Bsdf::Plastic(p) => Bsdf::Plastic(Plastic { albedo: c, ..p }),
            Bsdf::MetallicRoughness(m) => Bsdf::MetallicRoughness(MetallicRoughness { base_color: c, ..m }),
            Bsdf::PbrTransmission(p) => Bsdf::PbrTransmission(PbrTransmission { base_color: c, ..p }),
            Bsdf::Conductor(Conductor { fresnel: ConductorFresnel::Schlick { .. } }) => {
                Bsdf::Conductor(Conductor { fresnel: ConductorFresnel::Schlick { r0: c } })
            }
            Bsdf::RoughConductor(r @ RoughConductor { fresnel: ConductorFresnel::Schlick { .. }, .. }) => {
                Bsdf::RoughConductor(RoughConductor { fresnel: ConductorFresnel::Schlick { r0: c }, ..r })
            }
            other => other,
        }
    }
}

/// glTF's `metallicRoughnessTexture` with its factors: at each hit `metallic = metallic · B`
/// and `roughness = roughness · G` (the texture linear, channels in [0, 1]).
#[derive(Clone, Debug, PartialEq)]
pub struct MetallicRoughnessTexture {
    pub texture: Texture,
    pub metallic: f32,
    pub roughness: f32,
}

/// A surface's material: how it scatters and what it emits.
///
/// The BSDF is reachable only through [`Material::bsdf_at`]: a textured material's stored BSDF
/// has no meaningful colour of its own (the texture replaces it at every hit), so nothing can
/// read it by mistake.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The BSDF (its colour parameter is the texture's, at the hit, when `texture` is set).
    bsdf: Bsdf,
    /// A texture for the BSDF's colour parameter (see [`Bsdf::with_colour`]).
    texture: Option<Texture>,
    /// For a [`MetallicRoughness`] BSDF: metallic and roughness from a texture (glTF's
    /// `metallicRoughnessTexture`).
    metallic_roughness: Option<MetallicRoughnessTexture>,
    /// Emitted radiance (linear RGB); zero for non-emitters. With `emission_texture`, the
    /// scale of the texture's value.
    pub emission: Vec3,
    /// Emitted radiance varying over the surface: `emission · texture(uv)` (glTF's
    /// `emissiveTexture`).
    emission_texture: Option<Texture>,
    /// Whether the surface emits from its back side too (the front is the geometric normal's).
    pub two_sided: bool,
    /// A tangent-space normal map (glTF's `normalTexture`), perturbing the shading normal
    /// where the mesh has tangents ([`crate::context::RenderContext::interaction`]).
    normal_map: Option<NormalMap>,
    /// For a [`PbrTransmission`] BSDF: a texture whose red channel multiplies its transmission
    /// (glTF's `KHR_materials_transmission.transmissionTexture`, linear).
    transmission_texture: Option<Texture>,
}

impl Material {
    /// An untextured, non-emissive material.
    pub fn new(bsdf: Bsdf) -> Self {
        Material::with_texture(bsdf, None)
    }

    /// A non-emissive material whose BSDF colour comes from `texture` at each hit (when set;
    /// `bsdf`'s own colour is then never used).
    pub fn with_texture(bsdf: Bsdf, texture: Option<Texture>) -> Self {
        Material {
            bsdf,
            texture,
            metallic_roughness: None,
            emission: Vec3::ZERO,
            emission_texture: None,
            two_sided: false,
            normal_map: None,
            transmission_texture: None,
        }
    }

    /// The same material with metallic and roughness from `t` (a [`MetallicRoughness`] BSDF's
    /// own values are then never used).
    pub fn with_metallic_roughness(self, t: MetallicRoughnessTexture) -> Self {
        Material { metallic_roughness: Some(t), ..self }
    }

    /// The metallic-roughness texture, if any.
    pub fn metallic_roughness(&self) -> Option<&MetallicRoughnessTexture> {
        self.metallic_roughness.as_ref()
    }

    /// The same material emitting `emission` (from the front, or both sides if `two_sided`).
    pub fn emitting(self, emission: Vec3, two_sided: bool) -> Self {
        Material { emission, two_sided, ..self }
    }

    /// The same material with its emission `emission · texture(uv)` at each point (`emission`
    /// as [`Material::emitting`] set it).
    pub fn with_emission_texture(self, texture: Texture) -> Self {
        Material { emission_texture: Some(texture), ..self }
    }

    /// The emission texture, if any (its value times [`Material::emission`] is the radiance).
    pub fn emission_texture(&self) -> Option<&Texture> {
        self.emission_texture.as_ref()
    }

    /// The same material with normal map `map`.
    pub fn with_normal_map(self, map: NormalMap) -> Self {
        Material { normal_map: Some(map), ..self }
    }

    /// The same material with its [`PbrTransmission`]'s transmission multiplied by the red
    /// channel of `texture` at each hit.
    pub fn with_transmission_texture(self, texture: Texture) -> Self {
        Material { transmission_texture: Some(texture), ..self }
    }

    /// The transmission texture, if any.
    pub fn transmission_texture(&self) -> Option<&Texture> {
        self.transmission_texture.as_ref()
    }

    /// The normal map, if any.
    #[inline]
    pub fn normal_map(&self) -> Option<&NormalMap> {
        self.normal_map.as_ref()
    }

    /// The colour texture, if any.
    pub fn texture(&self) -> Option<&Texture> {
        self.texture.as_ref()
    }

    /// The concrete BSDF at texture coordinates `uv` (the texture resolved).
    #[inline]
    pub fn bsdf_at(&self, uv: Vec2) -> Bsdf {
        let bsdf = match &self.texture {
            None => self.bsdf,
            Some(t) => self.bsdf.with_colour(t.eval(uv)),
        };
        let bsdf = match (&self.metallic_roughness, bsdf) {
            (Some(p), Bsdf::MetallicRoughness(m)) => {
                let t = p.texture.eval(uv);
                Bsdf::MetallicRoughness(MetallicRoughness::new(
                    m.base_color,
                    p.metallic * t.z,
                    p.roughness * t.y,
                ))
            }
            (Some(p), Bsdf::PbrTransmission(m)) => {
                let t = p.texture.eval(uv);
                Bsdf::PbrTransmission(PbrTransmission::new(
                    m.base_color,
                    p.metallic * t.z,
                    p.roughness * t.y,
                    m.transmission,
                    m.eta,
                ))
            }
            _ => bsdf,
        };
        match (&self.transmission_texture, bsdf) {
            (Some(t), Bsdf::PbrTransmission(b)) => {
                Bsdf::PbrTransmission(PbrTransmission { transmission: b.transmission * t.eval(uv).x, ..b })
            }
            (_, b) => b,
        }
    }

    /// The concrete BSDF at a hit with texture coordinates `uv` and vertex colour `color`
    /// (1 where the mesh has none): the colour multiplies a [`MetallicRoughness`] base colour
    /// (glTF's `COLOR_0`); other BSDFs ignore it.
    #[inline]
    pub fn bsdf_at_hit(&self, uv: Vec2, color: Vec3) -> Bsdf {
        match self.bsdf_at(uv) {
            Bsdf::MetallicRoughness(m) if color != Vec3::ONE => {
                Bsdf::MetallicRoughness(MetallicRoughness { base_color: m.base_color * color, ..m })
            }
            Bsdf::PbrTransmission(m) if color != Vec3::ONE => {
                Bsdf::PbrTransmission(PbrTransmission { base_color: m.base_color * color, ..m })
            }
            b => b,
        }
    }

    /// Radiance emitted towards `w` (pointing away from the surface) by a surface with
    /// geometric normal `ng` at texture coordinates `uv`.
    #[inline]
    pub fn emitted(&self, ng: Vec3, w: Vec3, uv: Vec2) -> Vec3 {
        if self.emission == Vec3::ZERO || (!self.two_sided && ng.dot(w) <= 0.0) {
            Vec3::ZERO
        } else {
            match &self.emission_texture {
                None => self.emission,
                Some(t) => self.emission * t.eval(uv),
            }
        }
    }

    /// Whether the material emits light.
    pub fn is_emissive(&self) -> bool {
        self.emission != Vec3::ZERO
    }
}
