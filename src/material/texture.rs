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

/// How texel indices outside the image wrap (OpenGL's, as glTF's samplers name them).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// `REPEAT`: the image tiles.
    #[default]
    Repeat,
    /// `CLAMP_TO_EDGE`: the edge texels extend.
    Clamp,
    /// `MIRRORED_REPEAT`: the image tiles, every other copy mirrored.
    Mirror,
}

impl Wrap {
    /// Texel index `i` of an axis of `n` texels wrapped into `0..n`.
    #[inline]
    fn index(self, i: i64, n: i64) -> usize {
        (match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let p = i.rem_euclid(2 * n);
                if p < n {
                    p
                } else {
                    2 * n - 1 - p
                }
            }
        }) as usize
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

    #[inline]
    fn texel(&self, x: i64, y: i64) -> Vec3 {
        let x = self.wrap[0].index(x, self.width as i64);
        let y = self.wrap[1].index(y, self.height as i64);
        self.texels[y * self.width as usize + x]
    }

    /// Bilinear lookup with the texture's wrapping; texel `(i, j)`'s centre is at
    /// `uv = ((i + ½)/w, 1 − (j + ½)/h)`.
    #[inline]
    pub fn lookup(&self, uv: Vec2) -> Vec3 {
        if self.texels.is_empty() {
            return Vec3::ZERO;
        }
        let x = uv.x * self.width as f32 - 0.5;
        let y = (1.0 - uv.y) * self.height as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.texel(x0, y0).lerp(self.texel(x0 + 1, y0), fx);
        let bottom = self.texel(x0, y0 + 1).lerp(self.texel(x0 + 1, y0 + 1), fx);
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
