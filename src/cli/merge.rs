//! `strata merge`: combine partial renders (crop windows and/or sample-index ranges of the
//! same scene and seed) into the image one run would have given.
//!
//! Each part carries, per pixel, its sample count (`samples.Y`), the exact fixed-point sum of
//! its samples (`merge.*`, see `film::PixelStats::sum`), the sample variance and the
//! first-hit AOVs. Sums and counts add exactly, in any order, so the merged `R,G,B` (sum over
//! count) are bit-identical to a single run's. The variance is merged with Chan et al.'s
//! parallel update (in a fixed order: first sample index, then crop origin), within f32
//! rounding of a single run's; AOVs are count-weighted means, also within rounding.
//! tests/production.rs checks all of it.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};

use strata::film::{Aov, Film};
use strata::image_io;

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Partial EXRs written by `strata render --crop …` and/or `--sample-range …`.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The merged EXR (it can be merged again).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// One part as read.
struct Part {
    path: PathBuf,
    film: Film,
    range: Option<(u32, u32)>,
    crop: Option<[u32; 4]>,
    seed: Option<String>,
    channels: Vec<String>,
}

fn attr<'a>(attrs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn read_part(path: &Path) -> anyhow::Result<Part> {
    let (image, attrs) = image_io::read_image_with(path)?;
    let film = Film::from_image(&image).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let range = attr(&attrs, "strata:sample_range").and_then(|r| {
        let (a, b) = r.split_once("..")?;
        Some((a.parse().ok()?, b.parse().ok()?))
    });
    let crop = attr(&attrs, "strata:crop").and_then(|c| {
        let v: Vec<u32> = c.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        <[u32; 4]>::try_from(v).ok()
    });
    Ok(Part {
        path: path.to_path_buf(),
        film,
        range,
        crop,
        seed: attr(&attrs, "strata:seed").map(String::from),
        channels: image.channels,
    })
}

pub fn run(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    common_check(&args.output)?;
    let inputs: Vec<&Path> = args.parts.iter().map(PathBuf::as_path).collect();
    super::common::check_not_inputs(std::slice::from_ref(&args.output), &inputs)?;
    let mut parts = Vec::with_capacity(args.parts.len());
    for p in &args.parts {
        parts.push(read_part(p).context("reading a part")?);
    }
    let (w, h) = (parts[0].film.width, parts[0].film.height);
    for p in &parts {
        if (p.film.width, p.film.height) != (w, h) {
            bail!(
                "{}: is {}x{}, but {} is {w}x{h}",
                p.path.display(),
                p.film.width,
                p.film.height,
                parts[0].path.display()
            );
        }
        if p.seed != parts[0].seed {
            bail!("{}: rendered with another seed than {}", p.path.display(), parts[0].path.display());
        }
    }
    // The same samples twice would be counted twice: refuse overlapping parts.
    for (i, a) in parts.iter().enumerate() {
        for b in &parts[i + 1..] {
            if let (Some(ra), Some(rb), Some(ca), Some(cb)) = (a.range, b.range, a.crop, b.crop) {
                let ranges = ra.0 < rb.1 && rb.0 < ra.1;
                let crops = ca[0] < cb[2] && cb[0] < ca[2] && ca[1] < cb[3] && cb[1] < ca[3];
                if ranges && crops {
                    bail!(
                        "{} and {} overlap (samples {}..{} and {}..{} of overlapping windows)",
                        a.path.display(),
                        b.path.display(),
                        ra.0,
                        ra.1,
                        rb.0,
                        rb.1
                    );
                }
            }
        }
    }
    // A fixed order, whatever the command line's: first sample index, then the crop origin.
    parts.sort_by_key(|p| (p.range.map_or(0, |r| r.0), p.crop.map_or((0, 0), |c| (c[1], c[0]))));
    let mut film = Film::new(w, h);
    for p in &parts {
        film.merge(&p.film);
    }
    let has = |name: &str| parts[0].channels.iter().any(|c| c == name);
    let mut aovs = vec![Aov::Merge];
    for (aov, probe) in [
        (Aov::Albedo, "albedo.R"),
        (Aov::Normal, "normal.X"),
        (Aov::Depth, "depth.Z"),
        (Aov::Stderr, "stderr.R"),
    ] {
        if has(probe) {
            aovs.push(aov);
        }
    }
    let image = film.to_image_with(&aovs);
    let counts = film.pixels.iter().map(|p| p.count());
    let (lo, hi) = counts.fold((u32::MAX, 0), |(lo, hi), c| (lo.min(c), hi.max(c)));
    let mut attrs = vec![
        ("strata:merged_parts".to_string(), parts.len().to_string()),
        ("strata:spp".to_string(), lo.to_string()),
    ];
    if let Some(seed) = &parts[0].seed {
        attrs.push(("strata:seed".to_string(), seed.clone()));
    }
    image_io::write_image_with(&args.output, &image, &attrs)?;
    println!(
        "merged {} parts ({w}x{h}, {lo}..{hi} samples per pixel) -> {}",
        parts.len(),
        args.output.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn common_check(out: &Path) -> anyhow::Result<()> {
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("exr") {
        bail!("{}: merge writes OpenEXR (use a .exr name)", out.display());
    }
    super::common::check_outputs(&[out.to_path_buf()])
}
