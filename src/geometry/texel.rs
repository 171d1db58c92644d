//! Texel addressing shared by every image lookup: the wrap modes of glTF's samplers (OpenGL's
//! `REPEAT`, `CLAMP_TO_EDGE`, `MIRRORED_REPEAT`) and the four texels and weights of a bilinear
//! lookup between texel centres (pbrt-v4 §10.4.3, "Image Texture Evaluation"). Colour textures
//! (`material::texture`) and alpha masks ([`super::alpha`]) both address their texels here, so
//! a mask's coverage lines up with its colour texel for texel.

use glam::Vec2;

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
    pub fn index(self, i: i64, n: i64) -> usize {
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

/// The bilinear lookup at `uv` of a `width × height` image stored row by row from the top
/// (`uv = (0, 0)` its bottom-left corner; texel `(i, j)`'s centre at
/// `((i + ½)/w, 1 − (j + ½)/h)`): the indices of the top-left, top-right, bottom-left and
/// bottom-right texels (wrapped by `wrap`, along `u` then `v`) and the weights `(fx, fy)` of
/// the right and the bottom ones. The image must not be empty.
#[inline]
pub fn bilinear_taps(width: u32, height: u32, wrap: [Wrap; 2], uv: Vec2) -> ([usize; 4], f32, f32) {
    let x = uv.x * width as f32 - 0.5;
    let y = (1.0 - uv.y) * height as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let (w, h) = (width as i64, height as i64);
    let at = |x: i64, y: i64| wrap[1].index(y, h) * width as usize + wrap[0].index(x, w);
    ([at(x0, y0), at(x0 + 1, y0), at(x0, y0 + 1), at(x0 + 1, y0 + 1)], fx, fy)
}
