//! The film: per-pixel exact sums and Welford variance of the radiance samples (64 bytes a
//! pixel, [`PixelStats`]), so every render also knows its own standard error; first-hit AOV
//! means only when they are asked for.
//!
//! Each pixel is the plain mean of its own samples, each already weighted by the pixel filter's
//! importance-sampling weight ([`filter`]: `sign(f)·∫|f|/∫f`, exactly 1 for positive filters):
//! the estimate of the filtered pixel integral is unbiased and its variance is the sample
//! variance over the sample count.

pub mod filter;

use glam::Vec3;

pub use filter::{Filter, FilterKind, FilterSample};

use crate::image_io::Image;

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

/// The exact sums' range: they are 96-bit integers (the `merge.*` channels carry 96 bits, so a
/// wider sum could not be merged exactly anyway), saturating at ±2^95 units, i.e. a pixel
/// total of ±2^47 ≈ 1.4e14.
pub const SUM_MAX: i128 = (1i128 << 95) - 1;

/// `x` in fixed point (units of 2^-[`FIXED_BITS`]), rounded: exact for |x| ≥ 2^-25 (an f32
/// holds 24 significant bits), saturating for |x| ≥ 2^79.
#[inline]
pub fn to_fixed(x: f32) -> i128 {
    let r = (x as f64 * (FIXED_BITS as f64).exp2()).round();
    // An integer-valued f64 inside i64 converts exactly either way; the i64 conversion is one
    // instruction, the i128 one a library call (every sample pays three).
    const TWO_63: f64 = (1u64 << 63) as f64;
    if r.abs() < TWO_63 {
        r as i64 as i128
    } else {
        r as i128
    }
}

/// `s as f64`, through `i64` when `s` fits there: the same value (both round to nearest, ties
/// to even), one instruction instead of a library call (a sample's `add` converts six sums).
#[inline]
fn to_f64(s: i128) -> f64 {
    // The wide conversion sits behind a call: inline, LLVM computes both and selects, so every
    // sum would pay the library call again.
    #[cold]
    #[inline(never)]
    fn wide(s: i128) -> f64 {
        s as f64
    }
    match i64::try_from(s) {
        Ok(v) => v as f64,
        Err(_) => wide(s),
    }
}

/// Streaming statistics of one pixel's samples, in 64 bytes: the count, the exact sum of the
/// samples per channel (a 96-bit fixed-point integer, split into a low `u64` and a high `i32`
/// so the struct packs without the 16-byte alignment of `i128`), and the sum of squared
/// deviations M2 per channel.
///
/// The sum adds the samples exactly, so the pixel estimate [`PixelStats::estimate`] depends
/// only on the set of samples, never on the order they were added or merged in: partial
/// renders merge into exactly the single render. M2 is Welford's update (Chan's for a merge)
/// with the running mean taken from the exact sum instead of a stored one, which saves
/// 24 bytes per pixel and makes the mean itself order-independent; M2 is order-independent
/// up to f64 rounding.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelStats {
    sum_lo: [u64; 3],
    sum_hi: [i32; 3],
    n: u32,
    m2: [f64; 3],
}

/// 2^-[`FIXED_BITS`].
const UNIT: f64 = 1.0 / (1u64 << FIXED_BITS) as f64;

impl PixelStats {
    /// The sum of channel `c` (units of 2^-[`FIXED_BITS`]).
    #[inline]
    fn sum_of(&self, c: usize) -> i128 {
        ((self.sum_hi[c] as i128) << 64) | self.sum_lo[c] as i128
    }

    /// Sets the sum of channel `c`, saturating at ±[`SUM_MAX`].
    #[inline]
    fn set_sum(&mut self, c: usize, s: i128) {
        let s = s.clamp(-SUM_MAX - 1, SUM_MAX);
        self.sum_lo[c] = s as u64;
        self.sum_hi[c] = (s >> 64) as i32;
    }

    /// The mean of channel `c` from the exact sum (0 without samples).
    #[inline]
    fn mean_of(&self, c: usize) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            to_f64(self.sum_of(c)) * UNIT / self.n as f64
        }
    }

    /// Exact sum of the samples in units of 2^-[`FIXED_BITS`] (see [`to_fixed`]), per
    /// channel, saturating at ±[`SUM_MAX`].
    pub fn sum(&self) -> [i128; 3] {
        [0, 1, 2].map(|c| self.sum_of(c))
    }

    /// Welford's sum of squared deviations from the mean, per channel.
    pub fn m2(&self) -> [f64; 3] {
        self.m2
    }

    /// A pixel of `count` samples with exact sums `sum` and squared deviations `m2`.
    pub fn from_parts(count: u32, sum: [i128; 3], m2: [f64; 3]) -> PixelStats {
        let mut p = PixelStats { n: count, m2, ..PixelStats::default() };
        for (c, s) in sum.into_iter().enumerate() {
            p.set_sum(c, s);
        }
        p
    }

    /// Adds one sample.
    #[inline]
    pub fn add(&mut self, v: Vec3) {
        let first = self.n == 0;
        let old = [0, 1, 2].map(|c| self.mean_of(c));
        for (c, x) in v.to_array().into_iter().enumerate() {
            self.set_sum(c, self.sum_of(c).saturating_add(to_fixed(x)));
        }
        self.n = self.n.saturating_add(1);
        if first {
            return;
        }
        for (c, x) in v.to_array().into_iter().enumerate() {
            let x = x as f64;
            self.m2[c] += (x - old[c]) * (x - self.mean_of(c));
        }
    }

    /// Combines two sets of samples (Chan et al. 1979 parallel update).
    pub fn merge(&mut self, other: &PixelStats) {
        let (na, nb) = (self.n as f64, other.n as f64);
        if other.n == 0 {
            return;
        }
        for c in 0..3 {
            let delta = other.mean_of(c) - self.mean_of(c);
            self.set_sum(c, self.sum_of(c).saturating_add(other.sum_of(c)));
            self.m2[c] += other.m2[c] + delta * delta * na * nb / (na + nb);
        }
        self.n = self.n.saturating_add(other.n);
    }

    /// The number of samples.
    #[inline]
    pub fn count(&self) -> u32 {
        self.n
    }

    /// The mean, per channel: the exact sum over the count, as [`PixelStats::estimate`].
    #[inline]
    pub fn mean(&self) -> [f64; 3] {
        self.estimate()
    }

    /// The pixel estimate: the exact sum over the count, per channel (0 without samples).
    pub fn estimate(&self) -> [f64; 3] {
        [0, 1, 2].map(|c| self.mean_of(c))
    }

    /// The unbiased sample variance of one sample, per channel.
    pub fn variance(&self) -> [f64; 3] {
        let n = self.count();
        if n < 2 {
            return [0.0; 3];
        }
        self.m2.map(|m| m.max(0.0) / (n - 1) as f64)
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

    /// Whether writing `aovs` needs the first-hit statistics (albedo, normal or depth), which
    /// the film keeps only then ([`Film::with_aovs`]).
    pub fn needs_first_hit(aovs: &[Aov]) -> bool {
        aovs.iter().any(|a| matches!(a, Aov::Albedo | Aov::Normal | Aov::Depth))
    }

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
    /// First-hit AOV means, one per pixel, or empty when the film keeps none
    /// ([`Film::with_aovs`]; they cost [`AOV_BYTES_PER_PIXEL`]).
    pub aovs: Vec<AovStats>,
}

/// Bytes of radiance statistics the film keeps per pixel.
pub const BYTES_PER_PIXEL: u64 = std::mem::size_of::<PixelStats>() as u64;

/// Bytes per pixel of the first-hit AOV statistics, kept only when albedo, normal or depth is
/// asked for ([`Aov::needs_first_hit`]).
pub const AOV_BYTES_PER_PIXEL: u64 = std::mem::size_of::<AovStats>() as u64;

/// About how many bytes rendering a `width` x `height` film takes at its peak, before any
/// geometry: the film, the pass buffers (together one more film's statistics), a pilot film
/// under adaptive sampling (radiance statistics only), and the output image of `channels` f32
/// channels; `first_hit` when the first-hit AOVs are kept.
pub fn peak_bytes(width: u32, height: u32, adaptive: bool, first_hit: bool, channels: usize) -> u64 {
    let pixels = width as u64 * height as u64;
    let film = BYTES_PER_PIXEL + if first_hit { AOV_BYTES_PER_PIXEL } else { 0 };
    let pilot = if adaptive { BYTES_PER_PIXEL + 4 } else { 0 };
    pixels * (2 * film + pilot + 4 * channels as u64)
}

impl Film {
    /// An empty film of radiance statistics only.
    pub fn new(width: u32, height: u32) -> Film {
        let n = width as usize * height as usize;
        Film { width, height, pixels: vec![PixelStats::default(); n], aovs: Vec::new() }
    }

    /// An empty film that also keeps the first-hit AOVs (albedo, normal, depth).
    pub fn with_aovs(width: u32, height: u32) -> Film {
        let mut f = Film::new(width, height);
        f.aovs = vec![AovStats::default(); f.pixels.len()];
        f
    }

    /// Whether the film keeps the first-hit AOVs.
    pub fn has_aovs(&self) -> bool {
        !self.aovs.is_empty()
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
        add_sample(&mut self.pixels[index], self.aovs.get_mut(index), sample)
    }

    /// Merges `other` (same size) into this film, pixel by pixel. The first-hit AOVs are kept
    /// if either film has them (a film without them counts as all zero, as an image without
    /// the AOV channels reads).
    pub fn merge(&mut self, other: &Film) {
        assert_eq!((self.width, self.height), (other.width, other.height), "films of different sizes");
        if other.has_aovs() && !self.has_aovs() {
            self.aovs = vec![AovStats::default(); self.pixels.len()];
        }
        let none = AovStats::default();
        for i in 0..self.pixels.len() {
            let (na, nb) = (self.pixels[i].count(), other.pixels[i].count());
            if let Some(a) = self.aovs.get_mut(i) {
                a.merge(other.aovs.get(i).unwrap_or(&none), na, nb);
            }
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
        let none = AovStats::default();
        for (i, p) in self.pixels.iter().enumerate() {
            let a = self.aovs.get(i).unwrap_or(&none);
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
                        for s in p.sum() {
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
        let first_hit = albedo.iter().chain(&normal).chain(&[depth]).any(Option::is_some);
        let mut film = if first_hit {
            Film::with_aovs(image.width, image.height)
        } else {
            Film::new(image.width, image.height)
        };
        let nc = image.channels.len();
        for (i, px) in image.pixels.chunks_exact(nc).enumerate() {
            let n = px[count];
            if !(n >= 0.0 && n.fract() == 0.0 && n < 16_777_216.0) {
                return Err(FilmError::SampleCount { pixel: i, count: n });
            }
            let n = n as u32;
            let (mut sum, mut m2) = ([0i128; 3], [0.0; 3]);
            for c in 0..3 {
                sum[c] = join_sum(pieces[c].map(|k| px[k])).ok_or(FilmError::MergeValues { pixel: i })?;
                m2[c] = if n >= 2 { px[var[c]] as f64 * (n - 1) as f64 } else { 0.0 };
            }
            film.pixels[i] = PixelStats::from_parts(n, sum, m2);
            let Some(a) = film.aovs.get_mut(i) else { continue };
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
    let s = s.clamp(-SUM_MAX - 1, SUM_MAX);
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

/// Adds `sample` to one pixel's statistics and AOVs (if kept), unless its radiance is NaN or infinite
/// (then returns false and changes nothing).
#[inline]
pub fn add_sample(stats: &mut PixelStats, aov: Option<&mut AovStats>, sample: &PathSample) -> bool {
    if !sample.radiance.is_finite() {
        return false;
    }
    stats.add(sample.radiance);
    if let Some(a) = aov {
        a.add(sample, stats.count());
    }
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
        assert_eq!(fwd.sum(), rev.sum());
        assert_eq!(fwd.sum(), split.sum());
        assert_eq!(fwd.estimate(), split.estimate());
        for s in [0i128, 1, -1, 123_456_789_012_345_678, -(1 << 90), (1 << 95) - 1] {
            assert_eq!(join_sum(split_sum(s)), Some(s));
        }
        assert_eq!(join_sum([0.5, 0.0, 0.0, 0.0]), None);
    }

    /// The i64 shortcut converts every sum to the f64 the i128 conversion gives, at the
    /// edges of i64 and on values that round (ties included).
    #[test]
    fn sums_convert_to_f64_as_i128_does() {
        let edge = [i64::MAX as i128, i64::MIN as i128, i64::MAX as i128 + 1, i64::MIN as i128 - 1];
        let ties = [(1i128 << 53) + 1, (1 << 53) + 3, (1 << 60) + (1 << 7), (1 << 62) + (3 << 8) + 1];
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut values: Vec<i128> =
            edge.into_iter().chain(ties).chain([0, 1, -1, SUM_MAX, -SUM_MAX - 1]).collect();
        for _ in 0..10_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = ((x as i128) << 32) >> (x % 64);
            values.extend([v, -v, v >> 40]);
        }
        for v in values {
            assert_eq!(to_f64(v).to_bits(), (v as f64).to_bits(), "{v}");
        }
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

    /// Issue 10's film target: at most 64 bytes of statistics per pixel at default AOVs.
    #[test]
    fn a_pixel_costs_64_bytes_and_aovs_only_when_asked() {
        assert_eq!(std::mem::size_of::<PixelStats>(), 64);
        assert_eq!(BYTES_PER_PIXEL, 64);
        assert!(!Film::new(8, 8).has_aovs());
        assert_eq!(Film::with_aovs(8, 8).aovs.len(), 64);
        assert!(!Aov::needs_first_hit(&[Aov::Merge, Aov::Variance, Aov::Samples, Aov::Stderr]));
        assert!(Aov::needs_first_hit(&[Aov::Depth]));
    }

    #[test]
    fn sums_saturate_at_96_bits_in_both_directions_and_round_trip() {
        let mut p = PixelStats::default();
        for _ in 0..3 {
            p.add(Vec3::new(1e30, -1e30, 1.0));
        }
        assert_eq!(p.sum(), [SUM_MAX, -SUM_MAX - 1, 3 << FIXED_BITS]);
        for s in p.sum() {
            assert_eq!(join_sum(split_sum(s)), Some(s));
        }
        let q = PixelStats::from_parts(3, p.sum(), p.m2());
        assert_eq!(q, p);
        // Carries between the two words of a sum, both ways.
        let mut c = PixelStats::from_parts(1, [(1 << 64) - 1, -(1 << 64), 0], [0.0; 3]);
        c.merge(&PixelStats::from_parts(1, [1, -1, 0], [0.0; 3]));
        assert_eq!(c.sum(), [1 << 64, -(1 << 64) - 1, 0]);
    }

    #[test]
    fn a_constant_pixel_has_zero_variance() {
        let mut p = PixelStats::default();
        (0..1000).for_each(|_| p.add(Vec3::new(0.1, 17.0, 3.0e-7)));
        assert_eq!(p.variance(), [0.0; 3]);
    }
}
