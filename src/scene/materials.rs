//! `[materials.NAME]` → [`Material`]: the BSDF its `type` selects (models and validation in
//! `docs/materials.md`), its colour or texture, and its emission.

use glam::{Vec2, Vec3};

use super::format::{BsdfSpec, ColourSpec, ConductorSpec, Finite, MaterialSpec};
use super::{Builder, SceneError};
use crate::material::fresnel::{metal, METALS};
use crate::material::{
    roughness_to_alpha, Bsdf, Conductor, ConductorFresnel, Dielectric, Diffuse, ImageTexture, Material,
    MetallicRoughness, MetallicRoughnessTexture, Plastic, RoughConductor, RoughDielectric, Texture,
    MIN_ALPHA,
};

impl Builder<'_> {
    /// One material, validated.
    pub(super) fn material(&self, m: &MaterialSpec, key: &str) -> Result<Material, SceneError> {
        let roughness = |r: Option<Finite>| match r {
            None => Ok(0.0),
            Some(r) if (0.0..=1.0).contains(&r.0) => Ok(r.0),
            Some(_) => Err(self.invalid(format!("{key}.roughness"), "must be in [0, 1]")),
        };
        let ior = |x: Option<Finite>| match x {
            None => Ok(1.5),
            Some(x) if x.0 > 0.0 => Ok(x.0),
            Some(_) => Err(self.invalid(format!("{key}.ior"), "must be positive")),
        };

        let mut texture = None;
        let mut metallic_roughness = None;
        let bsdf = match &m.bsdf {
            BsdfSpec::Diffuse(d) => {
                let (albedo, tex) = self.albedo(d.albedo.as_ref(), key)?;
                texture = tex;
                Bsdf::Diffuse(Diffuse { albedo })
            }
            BsdfSpec::Plastic(p) => {
                let ior = ior(p.ior)?;
                let (albedo, tex) = self.albedo(p.albedo.as_ref(), key)?;
                texture = tex;
                Bsdf::Plastic(Plastic::new(albedo, ior))
            }
            BsdfSpec::Conductor(c) => {
                let alpha = roughness_to_alpha(roughness(c.roughness)?);
                let (fresnel, tex) = self.conductor_fresnel(c, key)?;
                texture = tex;
                if alpha < MIN_ALPHA {
                    Bsdf::Conductor(Conductor { fresnel })
                } else {
                    Bsdf::RoughConductor(RoughConductor { fresnel, alpha: Vec2::splat(alpha) })
                }
            }
            BsdfSpec::Pbr(p) => {
                let (base_color, tex) = match &p.base_color {
                    None => (Vec3::ONE, None),
                    Some(c) => self.colour(c, &format!("{key}.base_color"))?,
                };
                texture = tex;
                let metallic = match p.metallic {
                    None => 1.0,
                    Some(m) if (0.0..=1.0).contains(&m.0) => m.0,
                    Some(_) => return Err(self.invalid(format!("{key}.metallic"), "must be in [0, 1]")),
                };
                let roughness = match p.roughness {
                    None => 1.0,
                    r => roughness(r)?,
                };
                if let Some(file) = &p.metallic_roughness {
                    let path = self.base.join(file);
                    self.loaded.borrow_mut().push(path.clone());
                    let tkey = format!("{key}.metallic_roughness");
                    let image = crate::image_io::read_image(&path)
                        .and_then(|i| ImageTexture::from_image(&i, false))
                        .map_err(|e| self.image_error(tkey.clone(), &path, &e))?;
                    if image.texels.is_empty() {
                        return Err(self.invalid(tkey, "the image is empty"));
                    }
                    let texture = Texture::Image(std::sync::Arc::new(image));
                    let (lo, hi) = (texture.min_component(), texture.max_component());
                    if !(lo >= 0.0 && hi <= 1.0) {
                        return Err(self.invalid(
                            tkey,
                            format!("each texel must be in [0, 1] (this image spans {lo} to {hi})"),
                        ));
                    }
                    metallic_roughness = Some(MetallicRoughnessTexture { texture, metallic, roughness });
                }
                Bsdf::MetallicRoughness(MetallicRoughness::new(base_color, metallic, roughness))
            }
            BsdfSpec::Dielectric(d) => {
                let alpha = roughness_to_alpha(roughness(d.roughness)?);
                let eta = ior(d.ior)?;
                if alpha < MIN_ALPHA {
                    Bsdf::Dielectric(Dielectric { eta })
                } else {
                    Bsdf::RoughDielectric(RoughDielectric { eta, alpha: Vec2::splat(alpha) })
                }
            }
        };

        let emission = m.emission.map(|e| e.0).unwrap_or(Vec3::ZERO);
        if emission.min_element() < 0.0 {
            return Err(self.invalid(format!("{key}.emission"), "must not be negative"));
        }
        let material = Material::with_texture(bsdf, texture).emitting(emission, m.two_sided);
        Ok(match metallic_roughness {
            Some(t) => material.with_metallic_roughness(t),
            None => material,
        })
    }

    /// A diffuse layer's albedo (0.5 grey by default).
    fn albedo(&self, c: Option<&ColourSpec>, key: &str) -> Result<(Vec3, Option<Texture>), SceneError> {
        match c {
            None => Ok((Vec3::splat(0.5), None)),
            Some(c) => self.colour(c, &format!("{key}.albedo")),
        }
    }

    /// A conductor's Fresnel term: exactly one of an artist's colour, a preset, or `eta`
    /// with `k`.
    fn conductor_fresnel(
        &self,
        c: &ConductorSpec,
        key: &str,
    ) -> Result<(ConductorFresnel, Option<Texture>), SceneError> {
        Ok(match (&c.reflectance, &c.metal, c.eta, c.k) {
            (Some(r), None, None, None) => {
                let (r0, tex) = self.colour(r, &format!("{key}.reflectance"))?;
                (ConductorFresnel::Schlick { r0 }, tex)
            }
            (None, Some(name), None, None) => {
                let preset = metal(name).ok_or_else(|| {
                    let known: Vec<_> = METALS.iter().map(|m| m.name).collect();
                    self.invalid(
                        format!("{key}.metal"),
                        format!("unknown metal '{name}' (known: {})", known.join(", ")),
                    )
                })?;
                (ConductorFresnel::Complex { eta: preset.eta, k: preset.k }, None)
            }
            (None, None, Some(eta), Some(k)) => {
                let (eta, k) = (eta.rgb(), k.rgb());
                if eta.min_element() <= 0.0 {
                    return Err(self.invalid(format!("{key}.eta"), "each component must be positive"));
                }
                if k.min_element() < 0.0 {
                    return Err(self.invalid(format!("{key}.k"), "must not be negative"));
                }
                (ConductorFresnel::Complex { eta, k }, None)
            }
            (None, None, Some(_), None) | (None, None, None, Some(_)) => {
                return Err(self.invalid(key.to_string(), "a conductor needs both eta and k"))
            }
            _ => {
                return Err(self.invalid(
                    key.to_string(),
                    "a conductor takes exactly one of: reflectance (an artist's colour), \
                     metal (a preset), or eta and k (complex index of refraction)",
                ))
            }
        })
    }

    /// A colour key: its constant value, or a placeholder and the texture that replaces it at
    /// every hit. Every value the colour can take must be in [0, 1].
    pub(super) fn colour(&self, c: &ColourSpec, key: &str) -> Result<(Vec3, Option<Texture>), SceneError> {
        let texture = match c {
            ColourSpec::Constant(c) => Texture::Constant(c.rgb()),
            ColourSpec::Checker(checker) => {
                if checker.scale.0 <= 0.0 {
                    return Err(self.invalid(format!("{key}.checker.scale"), "must be positive"));
                }
                Texture::Checkerboard { a: checker.a.rgb(), b: checker.b.rgb(), scale: checker.scale.0 }
            }
            ColourSpec::Texture(texture) => {
                let path = self.base.join(texture);
                self.loaded.borrow_mut().push(path.clone());
                let image = ImageTexture::load(&path)
                    .map_err(|e| self.image_error(format!("{key}.texture"), &path, &e))?;
                if image.texels.is_empty() {
                    return Err(self.invalid(format!("{key}.texture"), "the image is empty"));
                }
                Texture::Image(std::sync::Arc::new(image))
            }
        };
        let (lo, hi) = (texture.min_component(), texture.max_component());
        if !(lo >= 0.0 && hi <= 1.0) {
            return Err(self.invalid(
                key.to_string(),
                format!("each component must be in [0, 1] (this colour spans {lo} to {hi})"),
            ));
        }
        Ok(match texture {
            Texture::Constant(v) => (v, None),
            t => (Vec3::splat(0.5), Some(t)),
        })
    }
}
