//! Reading and writing images through OpenImageIO.
//!
//! EXR (and HDR, TIFF) files hold linear float pixels with named channels; PNG and JPEG hold
//! 8-bit sRGB, clamped to [0, 1] and encoded with the sRGB transfer function (IEC 61966-2-1).
//!
//! OpenImageIO only encodes and decodes memory; the file I/O is Rust's ([`crate::fsutil`]):
//! a read takes a bounded regular file (never a FIFO or a device, any path bytes), a write
//! goes through [`fsutil::write_atomic`] (temporary file, `fsync`, rename), so a full disk or a
//! crash never leaves a truncated image where a good one was, and every write error is
//! reported.

mod oiio;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::fsutil;

/// The most float values an image read may hold (16 GiB of pixels), checked before the pixels
/// are allocated.
pub const MAX_IMAGE_VALUES: u64 = 4 << 30;

/// An image: `channels.len()` interleaved float channels per pixel, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub channels: Vec<String>,
    pub pixels: Vec<f32>,
}

impl Image {
    /// A black RGB image.
    pub fn rgb(width: u32, height: u32) -> Self {
        Image {
            width,
            height,
            channels: ["R", "G", "B"].map(String::from).to_vec(),
            pixels: vec![0.0; width as usize * height as usize * 3],
        }
    }

    /// Index of the channel called `name`.
    pub fn channel(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c == name)
    }

    /// The value of channel `c` at pixel `(x, y)`.
    pub fn get(&self, x: u32, y: u32, c: usize) -> f32 {
        self.pixels[(y as usize * self.width as usize + x as usize) * self.channels.len() + c]
    }

    /// The R, G, B channels only (for 8-bit outputs and comparisons).
    pub fn rgb_pixels(&self) -> Result<Vec<[f32; 3]>, ImageIoError> {
        let idx = ["R", "G", "B"].map(|n| self.channel(n));
        let [Some(r), Some(g), Some(b)] = idx else {
            return Err(ImageIoError::MissingChannels { channels: self.channels.join(",") });
        };
        let n = self.channels.len();
        Ok(self.pixels.chunks_exact(n).map(|p| [p[r], p[g], p[b]]).collect())
    }
}

/// Errors reading or writing images.
#[derive(Debug, Error)]
pub enum ImageIoError {
    #[error("{path}: unsupported image extension (use .exr, .png, .jpg, .hdr or .tif)")]
    UnsupportedExtension { path: PathBuf },
    #[error("{path}: {message}")]
    Oiio { path: PathBuf, message: String },
    #[error("{path}: cannot read: {error}")]
    Read { path: PathBuf, error: std::io::Error },
    #[error("{path}: cannot write: {error}")]
    Write { path: PathBuf, error: std::io::Error },
    #[error("image has channels {channels}, expected R,G,B")]
    MissingChannels { channels: String },
    #[error("image buffer holds {got} values, expected {expected}")]
    BadBuffer { got: usize, expected: usize },
}

/// How an output file stores its pixels, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    /// Linear float, every channel.
    LinearFloat,
    /// 8-bit sRGB, RGB only.
    Srgb8,
}

fn encoding_for(path: &Path) -> Option<Encoding> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "exr" | "hdr" | "tif" | "tiff" | "pfm" => Some(Encoding::LinearFloat),
        "png" | "jpg" | "jpeg" => Some(Encoding::Srgb8),
        _ => None,
    }
}

/// The sRGB transfer function (linear → encoded).
#[inline]
pub fn linear_to_srgb(x: f32) -> f32 {
    let x = if x.is_finite() { x.clamp(0.0, 1.0) } else { 0.0 };
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Writes `image` to `path`; the format follows the extension (see the module doc).
pub fn write_image(path: &Path, image: &Image) -> Result<(), ImageIoError> {
    write_image_with(path, image, &[])
}

/// Writes `image` with string metadata `attributes` (names should start with `strata:` so
/// [`read_image_with`] returns them; formats without metadata drop them).
pub fn write_image_with(
    path: &Path,
    image: &Image,
    attributes: &[(String, String)],
) -> Result<(), ImageIoError> {
    let expected = image.width as usize * image.height as usize * image.channels.len();
    if image.pixels.len() != expected {
        return Err(ImageIoError::BadBuffer { got: image.pixels.len(), expected });
    }
    let encoding =
        encoding_for(path).ok_or_else(|| ImageIoError::UnsupportedExtension { path: path.to_path_buf() })?;
    let (names, pixels, format, space) = match encoding {
        Encoding::LinearFloat => {
            let hdr_rgb_only = matches!(
                path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref(),
                Some("hdr" | "pfm")
            );
            if hdr_rgb_only {
                (rgb_names(), image.rgb_pixels()?.concat(), "float", "")
            } else {
                (image.channels.clone(), image.pixels.clone(), "float", "")
            }
        }
        Encoding::Srgb8 => {
            let rgb = image.rgb_pixels()?;
            let encoded = rgb.iter().flat_map(|p| p.map(linear_to_srgb)).collect();
            (rgb_names(), encoded, "uint8", "sRGB")
        }
    };
    encode_and_write(path, image.width, image.height, names, &pixels, format, space, attributes)
}

/// Encodes `pixels` (interleaved `names` channels) as `path`'s format with OpenImageIO, stored
/// as `format` in colour space `space`, and writes the bytes atomically.
#[allow(clippy::too_many_arguments)]
fn encode_and_write(
    path: &Path,
    width: u32,
    height: u32,
    names: Vec<String>,
    pixels: &[f32],
    format: &str,
    space: &str,
    attributes: &[(String, String)],
) -> Result<(), ImageIoError> {
    let bytes = oiio::ffi::oiio_encode(
        &format_name(path),
        width,
        height,
        &names,
        pixels,
        format,
        space,
        &attributes.iter().flat_map(|(k, v)| [k.clone(), v.clone()]).collect(),
    )
    .map_err(|e| ImageIoError::Oiio { path: path.to_path_buf(), message: clean(e.what()) })?;
    fsutil::write_atomic(path, bytes.as_slice())
        .map_err(|error| ImageIoError::Write { path: path.to_path_buf(), error })
}

/// Writes 8-bit pixels that are already sRGB-encoded (`rgb`: R, G, B bytes, row by row from
/// the top; a drawing, not a rendering) to a `.png` or `.jpg` `path`, atomically as
/// [`write_image`] does.
pub fn write_srgb8(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), ImageIoError> {
    let expected = width as usize * height as usize * 3;
    if rgb.len() != expected {
        return Err(ImageIoError::BadBuffer { got: rgb.len(), expected });
    }
    if encoding_for(path) != Some(Encoding::Srgb8) {
        return Err(ImageIoError::UnsupportedExtension { path: path.to_path_buf() });
    }
    // OpenImageIO quantises a float v to round(255·v), which gives back every byte b from b/255.
    let pixels: Vec<f32> = rgb.iter().map(|&b| f32::from(b) / 255.0).collect();
    encode_and_write(path, width, height, rgb_names(), &pixels, "uint8", "sRGB", &[])
}

/// Reads every channel of `path` as float.
pub fn read_image(path: &Path) -> Result<Image, ImageIoError> {
    read_image_with(path).map(|(image, _)| image)
}

/// Reads every channel of `path` as float, and its `strata:*` string attributes.
pub fn read_image_with(path: &Path) -> Result<(Image, Vec<(String, String)>), ImageIoError> {
    let bytes = fsutil::read_input(path, fsutil::MAX_IMAGE_BYTES)
        .map_err(|error| ImageIoError::Read { path: path.to_path_buf(), error })?;
    let data = oiio::ffi::oiio_decode(&format_name(path), &bytes, MAX_IMAGE_VALUES)
        .map_err(|e| ImageIoError::Oiio { path: path.to_path_buf(), message: clean(e.what()) })?;
    let attributes = data.attributes.chunks_exact(2).map(|kv| (kv[0].clone(), kv[1].clone())).collect();
    Ok((
        Image { width: data.width, height: data.height, channels: data.channel_names, pixels: data.pixels },
        attributes,
    ))
}

/// Decodes an image held in memory (e.g. embedded in a glTF file); `name`'s extension picks the
/// format and names the image in messages.
pub fn decode_image(name: &Path, bytes: &[u8]) -> Result<Image, ImageIoError> {
    let data = oiio::ffi::oiio_decode(&format_name(name), bytes, MAX_IMAGE_VALUES)
        .map_err(|e| ImageIoError::Oiio { path: name.to_path_buf(), message: clean(e.what()) })?;
    Ok(Image { width: data.width, height: data.height, channels: data.channel_names, pixels: data.pixels })
}

/// OpenImageIO's version, e.g. "2.4.7".
pub fn oiio_version() -> String {
    oiio::ffi::oiio_version()
}

fn rgb_names() -> Vec<String> {
    ["R", "G", "B"].map(String::from).to_vec()
}

/// The name OpenImageIO sees: only its extension matters (it picks the format) and it appears
/// in OpenImageIO's messages; OpenImageIO never opens it, so the real path may be any bytes.
fn format_name(path: &Path) -> String {
    match (path.file_name().and_then(|n| n.to_str()), path.extension().and_then(|e| e.to_str())) {
        (Some(name), Some(_)) => name.to_string(),
        (_, ext) => format!("image.{}", ext.unwrap_or("")),
    }
}

/// OIIO messages can span lines; keep the error to one.
fn clean(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_curve_endpoints() {
        assert_eq!(linear_to_srgb(0.0), 0.0);
        assert!((linear_to_srgb(1.0) - 1.0).abs() < 1e-6);
        assert!((linear_to_srgb(0.18) - 0.4613).abs() < 1e-3);
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
    }
}
