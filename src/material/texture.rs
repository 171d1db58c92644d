//! Colour textures evaluated at a surface's `uv` (pbrt-v4 ch. 10, "Textures and Materials":
//! §10.4 image textures with bilinear lookup, §10.5 the checkerboard).
//!
//! Image textures are read through OpenImageIO ([`crate::image_io::read_image`]) once, at
//! scene load, and stored as linear RGB: 8-bit formats (PNG, JPEG) hold sRGB-encoded values and
//! are decoded with the sRGB curve (IEC 61966-2-1) here, float formats (EXR, HDR, TIFF) are
//! taken as linear. Lookups are bilinear between texel centres with repeat wrapping (glTF's
//! samplers may ask for clamp-to-edge or mirrored repeat per axis, [`Wrap`]);
//! `uv = (0, 0)` is the image's bottom-left corner (`v` up, rows stored top-down).

use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec3};

use crate::geometry::texel::bilinear_taps;
pub use crate::geometry::texel::Wrap;
use crate::image_io::{read_image, ImageIoError};

/// A colour that varies over a surface.
#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    Constant(Vec3),
    /// `a` on squares where `⌊u·scale⌋ + ⌊v·scale⌋` is even, `b` elsewhere.
    Checkerboard {
        a: Vec3,
        b: Vec3,
        scale: f32,
    },
    Image(Arc<ImageTexture>),
}

impl Texture {
    /// The colour at `uv`.
    #[inline]
    pub fn eval(&self, uv: Vec2) -> Vec3 {
        match self {
            Texture::Constant(c) => *c,
            Texture::Checkerboard { a, b, scale } => {
                let s = (uv * *scale).floor();
                if (s.x as i64 + s.y as i64).rem_euclid(2) == 0 {
                    *a
                } else {
                    *b
                }
            }
            Texture::Image(image) => image.lookup(uv),
        }
    }

    /// The mean colour: over one period of a checkerboard, over the texels of an image (what
    /// an emission texture's light is selected by).
    pub fn mean(&self) -> Vec3 {
        match self {
            Texture::Constant(c) => *c,
            Texture::Checkerboard { a, b, .. } => 0.5 * (*a + *b),
            Texture::Image(image) => {
                if image.texels.is_empty() {
                    return Vec3::ZERO;
                }
                let sum = image.texels.iter().fold(glam::DVec3::ZERO, |s, t| s + t.as_dvec3());
                (sum / image.texels.len() as f64).as_vec3()
            }
        }
    }

    /// The largest component the texture can return (for validation).
    pub fn max_component(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.max_element(),
            Texture::Checkerboard { a, b, .. } => a.max_element().max(b.max_element()),
            Texture::Image(image) => image.texels.iter().fold(0.0f32, |m, t| m.max(t.max_element())),
        }
    }

    /// The smallest component the texture can return (for validation).
    pub fn min_component(&self) -> f32 {
        match self {
            Texture::Constant(c) => c.min_element(),
            Texture::Checkerboard { a, b, .. } => a.min_element().min(b.min_element()),
            Texture::Image(image) => image.texels.iter().fold(f32::INFINITY, |m, t| m.min(t.min_element())),
        }
    }
}

/// The sRGB transfer function's inverse (encoded → linear).
#[inline]
pub fn srgb_to_linear(x: f32) -> f32 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear RGB texels, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageTexture {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
    /// Wrapping along `u` (columns) and `v` (rows).
    pub wrap: [Wrap; 2],
}

impl ImageTexture {
    /// Reads `path` (see the module doc for colour handling). Grey images (one channel) are
    /// replicated to RGB; alpha is ignored.
    pub fn load(path: &Path) -> Result<ImageTexture, ImageIoError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        let srgb = matches!(ext.as_str(), "png" | "jpg" | "jpeg");
        ImageTexture::from_image(&read_image(path)?, srgb)
    }

    /// The texels of a decoded image, sRGB-decoded when `srgb` (grey replicated to RGB, alpha
    /// ignored, as for [`Self::load`]); repeat wrapping.
    pub fn from_image(image: &crate::image_io::Image, srgb: bool) -> Result<ImageTexture, ImageIoError> {
        let n = image.channels.len();
        let texels: Vec<Vec3> = match image.rgb_pixels() {
            Ok(rgb) => rgb.into_iter().map(Vec3::from_array).collect(),
            Err(e) if n != 1 => return Err(e),
            Err(_) => image.pixels.iter().map(|&g| Vec3::splat(g)).collect(),
        };
        let texels = if srgb {
            texels.into_iter().map(|t| Vec3::from_array(t.to_array().map(srgb_to_linear))).collect()
        } else {
            texels
        };
        Ok(ImageTexture { width: image.width, height: image.height, texels, wrap: [Wrap::Repeat; 2] })
    }

    /// Bilinear lookup with the texture's wrapping; texel `(i, j)`'s centre is at
    /// `uv = ((i + ½)/w, 1 − (j + ½)/h)` ([`bilinear_taps`]).
    #[inline]
    pub fn lookup(&self, uv: Vec2) -> Vec3 {
        if self.texels.is_empty() {
            return Vec3::ZERO;
        }
        let ([a, b, c, d], fx, fy) = bilinear_taps(self.width, self.height, self.wrap, uv);
        let t = &self.texels;
        let top = t[a].lerp(t[b], fx);
        let bottom = t[c].lerp(t[d], fx);
        top.lerp(bottom, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checkerboard_squares() {
        let t = Texture::Checkerboard { a: Vec3::ONE, b: Vec3::ZERO, scale: 4.0 };
        assert_eq!(t.eval(Vec2::new(0.1, 0.1)), Vec3::ONE);
        assert_eq!(t.eval(Vec2::new(0.3, 0.1)), Vec3::ZERO);
        assert_eq!(t.eval(Vec2::new(0.3, 0.3)), Vec3::ONE);
        assert_eq!(t.eval(Vec2::new(-0.1, 0.1)), Vec3::ZERO, "negative uv continue the pattern");
        assert_eq!(t.max_component(), 1.0);
    }

    #[test]
    fn bilinear_repeat() {
        // 2×1: red on the left, blue on the right.
        let mut t =
            ImageTexture { width: 2, height: 1, texels: vec![Vec3::X, Vec3::Z], wrap: [Wrap::Repeat; 2] };
        assert!((t.lookup(Vec2::new(0.25, 0.5)) - Vec3::X).length() < 1e-6, "texel centre");
        assert!((t.lookup(Vec2::new(0.5, 0.5)) - Vec3::new(0.5, 0.0, 0.5)).length() < 1e-6);
        // At u = 0 the left texel blends with the wrapped-around right one.
        assert!((t.lookup(Vec2::new(0.0, 0.5)) - Vec3::new(0.5, 0.0, 0.5)).length() < 1e-6);
        assert!((t.lookup(Vec2::new(1.25, 0.5)) - Vec3::X).length() < 1e-6, "repeat");
        t.wrap[0] = Wrap::Clamp;
        assert!((t.lookup(Vec2::new(0.0, 0.5)) - Vec3::X).length() < 1e-6, "clamp: the edge extends");
        assert!((t.lookup(Vec2::new(1.9, 0.5)) - Vec3::Z).length() < 1e-6, "clamp");
        t.wrap[0] = Wrap::Mirror;
        // Texels …, 1, 0 | 0, 1 | 1, 0, …: u = 0 is between two copies of the left texel.
        assert!((t.lookup(Vec2::new(0.0, 0.5)) - Vec3::X).length() < 1e-6, "mirror");
        assert!((t.lookup(Vec2::new(1.25, 0.5)) - Vec3::Z).length() < 1e-6, "mirror: the copy is reversed");
    }

    #[test]
    fn srgb_decoding() {
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-6);
        let x = 0.18;
        assert!((srgb_to_linear(crate::image_io::linear_to_srgb(x)) - x).abs() < 1e-5);
    }
}
