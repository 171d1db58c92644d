//! `strata merge`: combine partial renders (crop windows and/or sample-index ranges of the
//! same scene and seed) into the image one run would have given.
//!
//! Each part carries, per pixel, its sample count (`samples.Y`), the exact fixed-point sum of
//! its samples (`merge.*`, see `film::PixelStats::sum`), the sample variance and the
//! first-hit AOVs. Sums and counts add exactly, in any order, so the merged `R,G,B` (sum over
//! count) are bit-identical to a single run's. The variance is merged with Chan et al.'s
//! parallel update (in a fixed order: first sample index, then crop origin), within f32
//! rounding of a single run's; AOVs are count-weighted means, also within rounding.
//! cli/tests/production.rs checks all of it.
//!
//! Before adding anything, the parts must be pieces of one render (see [`super::part`]): the
//! same size and identity attributes, and no sample index of a pixel held twice (also through
//! merged files, which carry the union of their inputs' `strata:holds`). What no part holds
//! is listed (`--check` exits 1 on it; a merge writes it as a warning); cli/tests/farm.rs.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};

use super::part::{self, Block};
use strata::film::{Aov, Film};
use strata::image_io;

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Partial EXRs written by `strata render --crop …` and/or `--sample-range …` (or merged
    /// files).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The merged EXR (it can be merged again).
    #[arg(short, long, required_unless_present = "check")]
    pub output: Option<PathBuf>,
    /// Only check the parts: print what each holds and which pixel windows and sample ranges
    /// are missing; exit 0 only if they hold the whole frame (nothing is written).
    #[arg(long, conflicts_with = "output")]
    pub check: bool,
}

/// One part as read.
struct Part {
    path: PathBuf,
    film: Film,
    holds: Vec<Block>,
    attrs: Vec<(String, String)>,
    channels: Vec<String>,
}

impl Part {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }
}

fn read_part(path: &Path) -> anyhow::Result<Part> {
    let (image, attrs) = image_io::read_image_with(path)?;
    let film = Film::from_image(&image).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let holds = attrs.iter().find(|(k, _)| k == "strata:holds").map(|(_, v)| v.as_str());
    let holds = match holds.map(part::parse_holds) {
        Some(Some(h)) => h,
        Some(None) => bail!("{}: malformed strata:holds attribute", path.display()),
        None => bail!(
            "{}: no strata:holds attribute (not written by this version of `strata render --crop/--sample-range` or `strata merge`)",
            path.display()
        ),
    };
    Ok(Part { path: path.to_path_buf(), film, holds, attrs, channels: image.channels })
}

/// Refuses parts that are not pieces of one render: another size, identity attribute, or
/// samples that another part holds too. Returns the sample-index space `0..spp`.
fn check_parts(parts: &[Part]) -> anyhow::Result<u32> {
    let first = &parts[0];
    let (w, h) = (first.film.width, first.film.height);
    for p in parts {
        if (p.film.width, p.film.height) != (w, h) {
            bail!(
                "{}: is {}x{}, but {} is {w}x{h}",
                p.path.display(),
                p.film.width,
                p.film.height,
                first.path.display()
            );
        }
        for (key, what) in part::IDENTITY {
            let (a, b) = (first.attr(key), p.attr(key));
            if a != b {
                bail!(
                    "{} and {} differ in {what} ({key} {} vs {}): they are not parts of one render",
                    first.path.display(),
                    p.path.display(),
                    a.unwrap_or("missing"),
                    b.unwrap_or("missing")
                );
            }
        }
    }
    // The same samples twice would be counted twice: refuse overlapping parts, also a file
    // given twice or a merged file with one of its own parts.
    for (i, a) in parts.iter().enumerate() {
        for b in &parts[i + 1..] {
            for ba in &a.holds {
                if let Some(bb) = b.holds.iter().find(|bb| ba.overlaps(bb)) {
                    bail!(
                        "{} and {} overlap ({ba} and {bb}): their common samples would count twice",
                        a.path.display(),
                        b.path.display()
                    );
                }
            }
        }
    }
    let spp = first.attr("strata:target_spp").and_then(|s| s.parse().ok());
    let spp: u32 =
        spp.with_context(|| format!("{}: no valid strata:target_spp attribute", first.path.display()))?;
    if let Some(r) = first.attr("strata:resolution") {
        let res = part::parse_resolution(r)
            .with_context(|| format!("{}: strata:resolution", first.path.display()))?;
        if res != (w, h) {
            bail!("{}: strata:resolution says {r}, but the image is {w}x{h}", first.path.display());
        }
    }
    for p in parts {
        if let Some(b) = p.holds.iter().find(|b| b.window[2] > w || b.window[3] > h || b.samples.1 > spp) {
            bail!("{}: holds {b}, outside the {w}x{h} frame's samples 0..{spp}", p.path.display());
        }
    }
    Ok(spp)
}

pub fn run(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    if let Some(out) = &args.output {
        common_check(out)?;
        let inputs: Vec<&Path> = args.parts.iter().map(PathBuf::as_path).collect();
        super::common::check_not_inputs(std::slice::from_ref(out), &inputs)?;
    }
    let mut parts = Vec::with_capacity(args.parts.len());
    for p in &args.parts {
        parts.push(read_part(p).context("reading a part")?);
    }
    let spp = check_parts(&parts)?;
    let (w, h) = (parts[0].film.width, parts[0].film.height);
    let all: Vec<Block> = parts.iter().flat_map(|p| p.holds.iter().copied()).collect();
    let missing = part::missing(&all, (w, h), (0, spp));
    let Some(output) = &args.output else {
        for p in &parts {
            println!("{}: {}", p.path.display(), part::format_holds(&p.holds));
        }
        if missing.is_empty() {
            println!("complete: {} files hold samples 0..{spp} of all {w}x{h} pixels", parts.len());
            return Ok(ExitCode::SUCCESS);
        }
        for m in &missing {
            println!("missing: {m}");
        }
        eprintln!(
            "strata: error: incomplete: {} block(s) of the {w}x{h} frame's samples 0..{spp} are missing (listed above)",
            missing.len()
        );
        return Ok(ExitCode::FAILURE);
    };
    // A fixed order, whatever the command line's: first sample index, then the crop origin.
    parts.sort_by_key(|p| p.holds.iter().map(|b| (b.samples.0, b.window[1], b.window[0])).min());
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
    let holds = part::coalesce(all);
    let invalid: u64 =
        parts.iter().filter_map(|p| p.attr("strata:invalid_samples")?.parse::<u64>().ok()).sum();
    let mut attrs = vec![
        ("strata:merged_parts".to_string(), parts.len().to_string()),
        ("strata:spp".to_string(), lo.to_string()),
        ("strata:holds".to_string(), part::format_holds(&holds)),
        ("strata:complete".to_string(), missing.is_empty().to_string()),
        ("strata:invalid_samples".to_string(), invalid.to_string()),
    ];
    if let [b] = holds.as_slice() {
        let [x0, y0, x1, y1] = b.window;
        attrs.push(("strata:sample_range".to_string(), format!("{}..{}", b.samples.0, b.samples.1)));
        attrs.push(("strata:crop".to_string(), format!("{x0} {y0} {x1} {y1}")));
    }
    for key in part::IDENTITY.iter().map(|(k, _)| *k).chain(["strata:scene"]) {
        if let Some(v) = parts[0].attr(key) {
            attrs.push((key.to_string(), v.to_string()));
        }
    }
    image_io::write_image_with(output, &image, &attrs)?;
    println!("merged {} parts ({w}x{h}, {lo}..{hi} samples per pixel) -> {}", parts.len(), output.display());
    if !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(Block::to_string).collect();
        eprintln!(
            "strata: warning: the parts do not hold the whole frame (samples 0..{spp}); missing: {}",
            list.join("; ")
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn common_check(out: &Path) -> anyhow::Result<()> {
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("exr") {
        bail!("{}: merge writes OpenEXR (use a .exr name)", out.display());
    }
    super::common::check_outputs(&[out.to_path_buf()])
}
