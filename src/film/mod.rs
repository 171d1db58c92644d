//! The film: per-pixel running mean and variance of the radiance samples (the library's one
//! Welford estimator, [`Estimator`], in f64), so every render also knows its own standard error.
//!
//! Each pixel is the plain mean of its own samples, each already weighted by the pixel filter's
//! importance-sampling weight ([`filter`]: `sign(f)·∫|f|/∫f`, exactly 1 for positive filters):
//! the estimate of the filtered pixel integral is unbiased and its variance is the sample
//! variance over the sample count.

pub mod filter;

use glam::Vec3;

pub use filter::{Filter, FilterKind, FilterSample};

use crate::image_io::Image;
use crate::sampling::Estimator;

/// What one camera sample measured: the radiance, and the first hit's albedo, shading normal
/// (world space, facing the camera) and distance, for AOVs (all zero when the ray escapes).
/// The film's input record: integrators produce it, the film only depends on this type.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PathSample {
    pub radiance: Vec3,
    pub albedo: Vec3,
    pub normal: Vec3,
    pub depth: f32,
}

/// Fractional bits of [`PixelStats::sum`]: samples are added as integers in units of 2^-48.
pub const FIXED_BITS: i32 = 48;

/// `x` in fixed point (units of 2^-[`FIXED_BITS`]), rounded: exact for |x| ≥ 2^-25 (an f32
/// holds 24 significant bits), saturating for |x| ≥ 2^79.
#[inline]
pub fn to_fixed(x: f32) -> i128 {
    (x as f64 * (FIXED_BITS as f64).exp2()).round() as i128
}

/// Streaming statistics of one pixel's samples.
///
/// `sum` adds the samples exactly, as fixed-point integers, so the pixel estimate
/// [`PixelStats::estimate`] depends only on the set of samples, never on the order they were
/// added or merged in: partial renders merge into exactly the single render. `moments` is the
/// library's one Welford estimator ([`Estimator`]: running mean and sum of squared
/// deviations, Chan's merge) for the variance, which is therefore order-independent only up
/// to f64 rounding.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    /// Welford's mean and M2 of the samples, per channel; its count is the pixel's.
    pub moments: Estimator<[f64; 3]>,
    /// Exact sum of the samples in units of 2^-[`FIXED_BITS`] (see [`to_fixed`]).
    pub sum: [i128; 3],
}

impl PixelStats {
    /// Adds one sample.
    #[inline]
    pub fn add(&mut self, v: Vec3) {
        for (s, x) in self.sum.iter_mut().zip(v.to_array()) {
            *s = s.saturating_add(to_fixed(x));
        }
        self.moments.add(v.as_dvec3().to_array());
    }

    /// Combines two sets of samples (Chan et al. 1979 parallel update).
    pub fn merge(&mut self, other: &PixelStats) {
        for (s, o) in self.sum.iter_mut().zip(other.sum) {
            *s = s.saturating_add(o);
        }
        self.moments.merge(&other.moments);
    }

    /// The number of samples.
    #[inline]
    pub fn count(&self) -> u32 {
        self.moments.count() as u32
    }

    /// Welford's running mean, per channel (equal to [`PixelStats::estimate`] up to f64
    /// rounding).
    #[inline]
    pub fn mean(&self) -> [f64; 3] {
        self.moments.mean()
    }

    /// The pixel estimate: the exact sum over the count, per channel (0 without samples).
    pub fn estimate(&self) -> [f64; 3] {
        let n = self.count();
        if n == 0 {
            return [0.0; 3];
        }
        self.sum.map(|s| s as f64 * (-FIXED_BITS as f64).exp2() / n as f64)
    }

    /// The unbiased sample variance of one sample, per channel.
    pub fn variance(&self) -> [f64; 3] {
        let n = self.count();
        if n < 2 {
            return [0.0; 3];
        }
        self.moments.m2().map(|m| m / (n - 1) as f64)
    }

    /// The variance of the pixel's mean (variance / count), per channel.
    pub fn mean_variance(&self) -> [f64; 3] {
        let n = self.count();
        if n == 0 {
            return [0.0; 3];
        }
        self.variance().map(|v| v / n as f64)
    }
}

/// Running means of one pixel's first-hit AOVs; the sample count is the pixel's
/// [`PixelStats::count`] (the same samples feed both).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AovStats {
    pub albedo: [f64; 3],
    pub normal: [f64; 3],
    pub depth: f64,
}

impl AovStats {
    /// Adds one sample; `n` is the pixel's sample count including this one.
    #[inline]
    fn add(&mut self, s: &PathSample, n: u32) {
        let inv = 1.0 / n as f64;
        for c in 0..3 {
            self.albedo[c] += (s.albedo[c] as f64 - self.albedo[c]) * inv;
            self.normal[c] += (s.normal[c] as f64 - self.normal[c]) * inv;
        }
        self.depth += (s.depth as f64 - self.depth) * inv;
    }

    /// Combines with `other` (`na`, `nb` samples): the count-weighted mean.
    fn merge(&mut self, other: &AovStats, na: u32, nb: u32) {
        if nb == 0 {
            return;
        }
        let w = nb as f64 / (na as f64 + nb as f64);
        for c in 0..3 {
            self.albedo[c] += (other.albedo[c] - self.albedo[c]) * w;
            self.normal[c] += (other.normal[c] - self.normal[c]) * w;
        }
        self.depth += (other.depth - self.depth) * w;
    }
}

/// The extra outputs `--aov` can ask for, written as `layer.channel` EXR channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aov {
    /// First-hit albedo: `albedo.R`, `albedo.G`, `albedo.B`.
    Albedo,
    /// First-hit shading normal (world space, facing the camera): `normal.X`, `normal.Y`, `normal.Z`.
    Normal,
    /// First-hit distance along the camera ray (0 where the ray escapes): `depth.Z`.
    Depth,
    /// Samples taken in the pixel (a heat map under adaptive sampling): `samples.Y`.
    Samples,
    /// Sample variance of one radiance sample: `variance.R`, `variance.G`, `variance.B`.
    Variance,
    /// Standard error of the pixel mean, sqrt(variance / samples): `stderr.R`, `stderr.G`, `stderr.B`.
    Stderr,
    /// Everything `strata merge` needs to combine partial renders exactly: `samples.Y`,
    /// `variance.*`, and the exact sample sums as four 24-bit pieces per channel
    /// (`merge.R0` … `merge.B3`, least significant first; see [`PixelStats::sum`]).
    Merge,
}

impl Aov {
    /// Every AOV.
    pub const ALL: [Aov; 7] =
        [Aov::Albedo, Aov::Normal, Aov::Depth, Aov::Samples, Aov::Variance, Aov::Stderr, Aov::Merge];

    /// The EXR channel names this AOV adds.
    pub fn channels(self) -> &'static [&'static str] {
        match self {
            Aov::Albedo => &["albedo.R", "albedo.G", "albedo.B"],
            Aov::Normal => &["normal.X", "normal.Y", "normal.Z"],
            Aov::Depth => &["depth.Z"],
            Aov::Samples => &["samples.Y"],
            Aov::Variance => &["variance.R", "variance.G", "variance.B"],
            Aov::Stderr => &["stderr.R", "stderr.G", "stderr.B"],
            Aov::Merge => &[
                "merge.R0", "merge.R1", "merge.R2", "merge.R3", "merge.G0", "merge.G1", "merge.G2",
                "merge.G3", "merge.B0", "merge.B1", "merge.B2", "merge.B3",
            ],
        }
    }
}

impl std::fmt::Display for Aov {
    /// The name `--aov` takes.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            Aov::Albedo => "albedo",
            Aov::Normal => "normal",
            Aov::Depth => "depth",
            Aov::Samples => "samples",
            Aov::Variance => "variance",
            Aov::Stderr => "stderr",
            Aov::Merge => "merge",
        })
    }
}

/// An AOV name that is not one of [`Aov::ALL`].
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
#[error("unknown AOV '{0}' (use albedo, normal, depth, samples, variance, stderr, merge or all)")]
pub struct UnknownAov(pub String);

impl std::str::FromStr for Aov {
    type Err = UnknownAov;
    /// Case-insensitive, as the command line has always taken it.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Aov::ALL
            .into_iter()
            .find(|a| a.to_string().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownAov(s.into()))
    }
}

/// Why an image cannot be read back into a [`Film`].
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum FilmError {
    #[error("no '{0}' channel (render parts with --crop, --sample-range or --aov merge)")]
    MissingChannel(String),
    #[error("pixel {pixel}: sample count {count} is not a whole number")]
    SampleCount { pixel: usize, count: f32 },
    #[error("pixel {pixel}: bad merge.* values")]
    MergeValues { pixel: usize },
}

/// A rectangle of pixel statistics, row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<PixelStats>,
    /// First-hit AOV means, one per pixel.
    pub aovs: Vec<AovStats>,
}

/// Bytes of statistics the film keeps per pixel (radiance and first-hit AOVs).
pub const BYTES_PER_PIXEL: u64 = (std::mem::size_of::<PixelStats>() + std::mem::size_of::<AovStats>()) as u64;

/// About how many bytes rendering a `width` x `height` film takes at its peak, before any
/// geometry: the film, the pass buffers (together one more film's statistics), a pilot film
/// under adaptive sampling, and the output image of `channels` f32 channels.
pub fn peak_bytes(width: u32, height: u32, adaptive: bool, channels: usize) -> u64 {
    let pixels = width as u64 * height as u64;
    let films = if adaptive { 3 } else { 2 };
    pixels * (films * BYTES_PER_PIXEL + 4 * channels as u64)
}

impl Film {
    /// An empty film.
    pub fn new(width: u32, height: u32) -> Film {
        let n = width as usize * height as usize;
        Film { width, height, pixels: vec![PixelStats::default(); n], aovs: vec![AovStats::default(); n] }
    }

    /// The statistics of pixel `(x, y)`.
    #[inline]
    pub fn pixel(&self, x: u32, y: u32) -> &PixelStats {
        &self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Adds one sample to pixel `index` (row-major); returns false, leaving the pixel as it
    /// was, when the radiance is NaN or infinite.
    #[inline]
    pub fn add(&mut self, index: usize, sample: &PathSample) -> bool {
        add_sample(&mut self.pixels[index], &mut self.aovs[index], sample)
    }

    /// Merges `other` (same size) into this film, pixel by pixel.
    pub fn merge(&mut self, other: &Film) {
        assert_eq!((self.width, self.height), (other.width, other.height), "films of different sizes");
        for i in 0..self.pixels.len() {
            let (na, nb) = (self.pixels[i].count(), other.pixels[i].count());
            self.aovs[i].merge(&other.aovs[i], na, nb);
            self.pixels[i].merge(&other.pixels[i]);
        }
    }

    /// The pixel means as an RGB image.
    pub fn to_image(&self) -> Image {
        self.to_image_with(&[])
    }

    /// The AOV layers [`Film::to_image_with`] writes for `aovs`, in order, each once; `merge`
    /// brings the `samples` and `variance` layers it needs.
    fn layers(aovs: &[Aov]) -> Vec<Aov> {
        let mut list: Vec<Aov> = Vec::new();
        for &a in aovs {
            // `merge` needs the count and the variance too.
            let needs: &[Aov] =
                if a == Aov::Merge { &[Aov::Samples, Aov::Variance, Aov::Merge] } else { &[a] };
            for &n in needs {
                if !list.contains(&n) {
                    list.push(n);
                }
            }
        }
        list
    }

    /// The channels [`Film::to_image_with`] writes for `aovs`: `R`, `G`, `B`, then those of each
    /// layer (see [`Aov::channels`]).
    pub fn channel_names(aovs: &[Aov]) -> Vec<String> {
        let mut names: Vec<String> = ["R", "G", "B"].map(String::from).to_vec();
        for a in Film::layers(aovs) {
            names.extend(a.channels().iter().map(|c| c.to_string()));
        }
        names
    }

    /// How many channels [`Film::to_image_with`] writes for `aovs`.
    pub fn channel_count(aovs: &[Aov]) -> usize {
        Film::channel_names(aovs).len()
    }

    /// The pixel means (`R`, `G`, `B`) followed by the channels of each AOV in `aovs` (see
    /// [`Film::channel_names`]), as f32.
    pub fn to_image_with(&self, aovs: &[Aov]) -> Image {
        let (names, list) = (Film::channel_names(aovs), Film::layers(aovs));
        let nc = names.len();
        let mut pixels = Vec::with_capacity(self.pixels.len() * nc);
        for (p, a) in self.pixels.iter().zip(&self.aovs) {
            pixels.extend(p.estimate().map(|m| m as f32));
            for aov in &list {
                match aov {
                    Aov::Albedo => pixels.extend(a.albedo.map(|v| v as f32)),
                    Aov::Normal => pixels.extend(a.normal.map(|v| v as f32)),
                    Aov::Depth => pixels.push(a.depth as f32),
                    Aov::Samples => pixels.push(p.count() as f32),
                    Aov::Variance => pixels.extend(p.variance().map(|v| v as f32)),
                    Aov::Stderr => pixels.extend(p.mean_variance().map(|v| v.sqrt() as f32)),
                    Aov::Merge => {
                        for s in p.sum {
                            pixels.extend(split_sum(s));
                        }
                    }
                }
            }
        }
        Image { width: self.width, height: self.height, channels: names, pixels }
    }

    /// Rebuilds a film from an image written with [`Aov::Merge`] (`samples.Y`, `variance.*`,
    /// `merge.*`); AOV layers present in the image are read too. The exact inverse of
    /// [`Film::to_image_with`] for the counts and sums, up to f32 rounding for the variance and
    /// the AOVs.
    pub fn from_image(image: &Image) -> Result<Film, FilmError> {
        let ch = |n: &str| image.channel(n);
        let need = |n: &str| ch(n).ok_or_else(|| FilmError::MissingChannel(n.to_string()));
        let count = need("samples.Y")?;
        let var = [need("variance.R")?, need("variance.G")?, need("variance.B")?];
        let mut pieces = [[0usize; 4]; 3];
        for (c, name) in ["R", "G", "B"].into_iter().enumerate() {
            for (k, piece) in pieces[c].iter_mut().enumerate() {
                *piece = need(&format!("merge.{name}{k}"))?;
            }
        }
        let albedo = [ch("albedo.R"), ch("albedo.G"), ch("albedo.B")];
        let normal = [ch("normal.X"), ch("normal.Y"), ch("normal.Z")];
        let depth = ch("depth.Z");
        let mut film = Film::new(image.width, image.height);
        let nc = image.channels.len();
        for (i, px) in image.pixels.chunks_exact(nc).enumerate() {
            let n = px[count];
            if !(n >= 0.0 && n.fract() == 0.0 && n < 16_777_216.0) {
                return Err(FilmError::SampleCount { pixel: i, count: n });
            }
            let n = n as u32;
            let p = &mut film.pixels[i];
            let mut m2 = [0.0; 3];
            for c in 0..3 {
                p.sum[c] = join_sum(pieces[c].map(|k| px[k])).ok_or(FilmError::MergeValues { pixel: i })?;
                m2[c] = if n >= 2 { px[var[c]] as f64 * (n - 1) as f64 } else { 0.0 };
            }
            // Images hold no running mean: the exact estimate (count first) stands in for it.
            p.moments = Estimator::from_parts(n as u64, [0.0; 3], m2);
            p.moments = Estimator::from_parts(n as u64, p.estimate(), m2);
            let a = &mut film.aovs[i];
            for c in 0..3 {
                a.albedo[c] = albedo[c].map_or(0.0, |k| px[k] as f64);
                a.normal[c] = normal[c].map_or(0.0, |k| px[k] as f64);
            }
            a.depth = depth.map_or(0.0, |k| px[k] as f64);
        }
        Ok(film)
    }

    /// The mean over all pixels and channels, and per channel.
    pub fn mean(&self) -> (f64, [f64; 3]) {
        let mut sum = [0.0f64; 3];
        for p in &self.pixels {
            for (s, m) in sum.iter_mut().zip(p.mean()) {
                *s += m;
            }
        }
        let n = self.pixels.len().max(1) as f64;
        let per = sum.map(|s| s / n);
        ((per[0] + per[1] + per[2]) / 3.0, per)
    }
}

/// An exact sum as four f32 pieces of 24 bits (the last one signed), least significant first.
fn split_sum(s: i128) -> [f32; 4] {
    let s = s.clamp(-(1i128 << 95), (1i128 << 95) - 1);
    [(s & 0xFF_FFFF) as f32, ((s >> 24) & 0xFF_FFFF) as f32, ((s >> 48) & 0xFF_FFFF) as f32, (s >> 72) as f32]
}

/// The inverse of [`split_sum`]; `None` unless every piece is a whole number in range.
fn join_sum(p: [f32; 4]) -> Option<i128> {
    let whole = |v: f32, lo: f32| v.fract() == 0.0 && v >= lo && v < 16_777_216.0;
    if !(whole(p[0], 0.0) && whole(p[1], 0.0) && whole(p[2], 0.0) && whole(p[3], -16_777_216.0)) {
        return None;
    }
    Some(((p[3] as i128) << 72) | ((p[2] as i128) << 48) | ((p[1] as i128) << 24) | p[0] as i128)
}

/// Adds `sample` to one pixel's statistics and AOVs, unless its radiance is NaN or infinite
/// (then returns false and changes nothing).
#[inline]
pub fn add_sample(stats: &mut PixelStats, aov: &mut AovStats, sample: &PathSample) -> bool {
    if !sample.radiance.is_finite() {
        return false;
    }
    stats.add(sample.radiance);
    aov.add(sample, stats.count());
    true
}

/// The relative standard error that adaptive sampling drives down: the RMS over channels of
/// the mean's standard error, over the channel-mean brightness or `floor`, whichever is larger
/// (docs/production.md, "Adaptive sampling").
pub fn relative_error(p: &PixelStats, floor: f64) -> f64 {
    if p.count() < 2 {
        return f64::INFINITY;
    }
    let v = p.mean_variance();
    let rms = ((v[0] + v[1] + v[2]) / 3.0).sqrt();
    let m = p.mean();
    rms / ((m[0] + m[1] + m[2]) / 3.0).max(floor)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_matches_two_pass_and_merges() {
        let xs: Vec<f32> = (0..100).map(|i| ((i * 37) % 11) as f32 * 0.3 + 1e3).collect();
        let mut all = PixelStats::default();
        let (mut a, mut b) = (PixelStats::default(), PixelStats::default());
        for (i, &x) in xs.iter().enumerate() {
            all.add(Vec3::splat(x));
            if i < 40 {
                a.add(Vec3::splat(x))
            } else {
                b.add(Vec3::splat(x))
            }
        }
        a.merge(&b);
        let mean = xs.iter().map(|&x| x as f64).sum::<f64>() / 100.0;
        let var = xs.iter().map(|&x| (x as f64 - mean).powi(2)).sum::<f64>() / 99.0;
        assert!((all.mean()[0] - mean).abs() < 1e-9);
        assert!((all.variance()[0] - var).abs() < 1e-9);
        assert!((a.mean()[0] - mean).abs() < 1e-9 && (a.variance()[0] - var).abs() < 1e-9);
        assert_eq!(a.count(), 100);
    }

    #[test]
    fn sums_are_exact_in_any_order_and_survive_f32_pieces() {
        let xs = [0.1f32, 3.0e-3, 7.5, 1e-9, 123.456, 0.333_333_3, 2.0e4];
        let (mut fwd, mut rev, mut split) =
            (PixelStats::default(), PixelStats::default(), PixelStats::default());
        xs.iter().for_each(|&x| fwd.add(Vec3::splat(x)));
        xs.iter().rev().for_each(|&x| rev.add(Vec3::splat(x)));
        let mut tail = PixelStats::default();
        xs[..3].iter().for_each(|&x| split.add(Vec3::splat(x)));
        xs[3..].iter().for_each(|&x| tail.add(Vec3::splat(x)));
        split.merge(&tail);
        assert_eq!(fwd.sum, rev.sum);
        assert_eq!(fwd.sum, split.sum);
        assert_eq!(fwd.estimate(), split.estimate());
        for s in [0i128, 1, -1, 123_456_789_012_345_678, -(1 << 90), (1 << 95) - 1] {
            assert_eq!(join_sum(split_sum(s)), Some(s));
        }
        assert_eq!(join_sum([0.5, 0.0, 0.0, 0.0]), None);
    }

    #[test]
    fn channel_names_are_the_channels_of_the_image() {
        let film = Film::new(2, 1);
        for aovs in
            [&[][..], &[Aov::Depth], &[Aov::Merge, Aov::Albedo], &[Aov::Variance, Aov::Merge, Aov::Samples]]
        {
            let image = film.to_image_with(aovs);
            assert_eq!(Film::channel_names(aovs), image.channels, "{aovs:?}");
            assert_eq!(Film::channel_count(aovs) * 2, image.pixels.len(), "{aovs:?}");
        }
        let merge = Film::channel_names(&[Aov::Merge]);
        assert_eq!(merge.len(), 3 + 1 + 3 + 12, "{merge:?}");
    }
}
