//! What a render or merge result holds, and what it was rendered from: the `strata:*` EXR
//! attributes `strata render` writes and `strata merge` checks (docs/render-farm.md).
//!
//! A file *holds* a set of blocks, each a pixel window times a range of sample indices
//! (`strata:holds`, e.g. `0 0 64 32 0..16, 0 32 64 64 0..8`). A part holds one block; a merged
//! file holds the union of its inputs' blocks, so merging it again with one of its own parts
//! is refused as an overlap. Files merge only if their *identity* attributes agree: the
//! Strata version, the SHA-256 of the scene file and of every file it loaded, the seed,
//! sampler, sample-index space (`strata:target_spp`), resolution and render settings.

use std::fs::File;
use std::path::Path;

use anyhow::{bail, Context};
use sha2::{Digest, Sha256};

use strata::world::World;

/// A pixel window `[x0, x1) x [y0, y1)` times the sample indices `s0..s1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Block {
    pub samples: (u32, u32),
    pub window: [u32; 4],
}

impl Block {
    /// True when the two blocks share a pixel *and* a sample index.
    pub fn overlaps(&self, o: &Block) -> bool {
        let [ax0, ay0, ax1, ay1] = self.window;
        let [bx0, by0, bx1, by1] = o.window;
        self.samples.0 < o.samples.1
            && o.samples.0 < self.samples.1
            && ax0 < bx1
            && bx0 < ax1
            && ay0 < by1
            && by0 < ay1
    }
}

impl std::fmt::Display for Block {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x0, y0, x1, y1] = self.window;
        write!(f, "pixels {x0} {y0} {x1} {y1}, samples {}..{}", self.samples.0, self.samples.1)
    }
}

/// `strata:holds` text of `blocks`.
pub fn format_holds(blocks: &[Block]) -> String {
    let one = |b: &Block| {
        let [x0, y0, x1, y1] = b.window;
        format!("{x0} {y0} {x1} {y1} {}..{}", b.samples.0, b.samples.1)
    };
    blocks.iter().map(one).collect::<Vec<_>>().join(", ")
}

/// Parses `strata:holds` (None if malformed).
pub fn parse_holds(text: &str) -> Option<Vec<Block>> {
    text.split(',')
        .map(|b| {
            let v: Vec<&str> = b.split_whitespace().collect();
            let [x0, y0, x1, y1, r] = v.as_slice() else { return None };
            let (a, e) = r.split_once("..")?;
            let window = [x0.parse().ok()?, y0.parse().ok()?, x1.parse().ok()?, y1.parse().ok()?];
            let samples = (a.parse().ok()?, e.parse().ok()?);
            (window[0] < window[2] && window[1] < window[3] && samples.0 < samples.1)
                .then_some(Block { samples, window })
        })
        .collect()
}

/// The identity attributes: files merge only if these agree. (key, what it means in a message).
pub const IDENTITY: [(&str, &str); 8] = [
    ("strata:version", "Strata version"),
    ("strata:inputs", "scene file and assets (SHA-256)"),
    ("strata:seed", "seed"),
    ("strata:sampler", "sampler"),
    ("strata:target_spp", "samples per pixel"),
    ("strata:resolution", "resolution"),
    ("strata:settings", "render settings"),
    ("strata:adaptive", "adaptive-sampling settings"),
];

/// SHA-256 over the scene file and every file it loaded (each file's digest, in load order,
/// duplicates once), as `sha256:HEX`; the names are not hashed, so a copied scene folder
/// matches its original.
pub fn input_hash(world: &World) -> anyhow::Result<String> {
    let mut all = Sha256::new();
    let mut seen = Vec::new();
    for path in std::iter::once(&world.path).chain(&world.files) {
        if seen.contains(&path) {
            continue;
        }
        seen.push(path);
        all.update(file_digest(path).with_context(|| format!("hashing {}", path.display()))?);
    }
    Ok(format!("sha256:{:x}", all.finalize()))
}

fn file_digest(path: &Path) -> std::io::Result<[u8; 32]> {
    let mut h = Sha256::new();
    std::io::copy(&mut File::open(path)?, &mut h)?;
    Ok(h.finalize().into())
}

/// The part of `[0, w) x [0, h) x samples` that `blocks` do not hold, as blocks: coordinates
/// are cut at every block edge, and uncovered cells are joined along the sample axis, then
/// along x, then along y (so a missing band or range is reported as one block).
pub fn missing(blocks: &[Block], (w, h): (u32, u32), samples: (u32, u32)) -> Vec<Block> {
    let cuts = |lo: u32, hi: u32, f: &dyn Fn(&Block) -> [u32; 2]| {
        let mut v = vec![lo, hi];
        v.extend(blocks.iter().flat_map(f).map(|c| c.clamp(lo, hi)));
        v.sort_unstable();
        v.dedup();
        v
    };
    let xs = cuts(0, w, &|b| [b.window[0], b.window[2]]);
    let ys = cuts(0, h, &|b| [b.window[1], b.window[3]]);
    let ss = cuts(samples.0, samples.1, &|b| [b.samples.0, b.samples.1]);
    // Per y row, per x column: the missing sample ranges (joined).
    let mut rows: Vec<Span<Vec<Span<Gaps>>>> = Vec::new();
    for y in ys.windows(2) {
        let mut cols: Vec<Span<Gaps>> = Vec::new();
        for x in xs.windows(2) {
            let mut gaps: Vec<(u32, u32)> = Vec::new();
            for s in ss.windows(2) {
                let cell = Block { samples: (s[0], s[1]), window: [x[0], y[0], x[1], y[1]] };
                if blocks.iter().any(|b| b.overlaps(&cell)) {
                    continue;
                }
                match gaps.last_mut() {
                    Some(g) if g.1 == s[0] => g.1 = s[1],
                    _ => gaps.push((s[0], s[1])),
                }
            }
            match cols.last_mut() {
                Some(c) if c.1 == x[0] && c.2 == gaps => c.1 = x[1],
                _ => cols.push((x[0], x[1], gaps)),
            }
        }
        match rows.last_mut() {
            Some(r) if r.1 == y[0] && r.2 == cols => r.1 = y[1],
            _ => rows.push((y[0], y[1], cols)),
        }
    }
    let mut out = Vec::new();
    for (y0, y1, cols) in rows {
        for (x0, x1, gaps) in cols {
            out.extend(gaps.into_iter().map(|samples| Block { samples, window: [x0, y0, x1, y1] }));
        }
    }
    out
}

/// An interval `[.0, .1)` of one axis and what lies in it.
type Span<T> = (u32, u32, T);
/// Missing sample ranges.
type Gaps = Vec<(u32, u32)>;

/// Sorts blocks and joins those of one window with adjacent sample ranges.
pub fn coalesce(mut blocks: Vec<Block>) -> Vec<Block> {
    blocks.sort_by_key(|b| (b.window[1], b.window[0], b.window[3], b.window[2], b.samples));
    let mut out: Vec<Block> = Vec::with_capacity(blocks.len());
    for b in blocks {
        match out.last_mut() {
            Some(l) if l.window == b.window && l.samples.1 == b.samples.0 => l.samples.1 = b.samples.1,
            _ => out.push(b),
        }
    }
    out
}

/// Parses a `strata:resolution` value, `WxH`.
pub fn parse_resolution(text: &str) -> anyhow::Result<(u32, u32)> {
    let (w, h) = text.split_once('x').context("expected WxH")?;
    match (w.parse(), h.parse()) {
        (Ok(w), Ok(h)) => Ok((w, h)),
        _ => bail!("expected WxH, got '{text}'"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(window: [u32; 4], s: (u32, u32)) -> Block {
        Block { samples: s, window }
    }

    #[test]
    fn holds_round_trip_and_overlap() {
        let v = vec![b([0, 0, 8, 4], (0, 4)), b([0, 4, 8, 8], (2, 6))];
        assert_eq!(parse_holds(&format_holds(&v)), Some(v.clone()));
        assert!(parse_holds("0 0 8 4 4..4").is_none() && parse_holds("0 0 8 0..4").is_none());
        assert!(!v[0].overlaps(&v[1]));
        assert!(v[0].overlaps(&b([7, 3, 9, 9], (3, 5))));
        assert!(!v[0].overlaps(&b([0, 0, 8, 4], (4, 8))));
    }

    #[test]
    fn missing_reports_joined_gaps() {
        let full = (8, 8);
        // Four sample ranges, the third absent: one block, the whole frame.
        let v = [b([0, 0, 8, 8], (0, 4)), b([0, 0, 8, 8], (4, 8)), b([0, 0, 8, 8], (12, 16))];
        assert_eq!(missing(&v, full, (0, 16)), vec![b([0, 0, 8, 8], (8, 12))]);
        // Two bands, the second cut short at sample 3.
        let v = [b([0, 0, 8, 4], (0, 16)), b([0, 4, 8, 8], (0, 3))];
        assert_eq!(missing(&v, full, (0, 16)), vec![b([0, 4, 8, 8], (3, 16))]);
        assert!(missing(&[b([0, 0, 8, 8], (0, 16))], full, (0, 16)).is_empty());
        assert_eq!(
            coalesce(vec![b([0, 0, 8, 8], (4, 8)), b([0, 0, 8, 8], (0, 4))]),
            vec![b([0, 0, 8, 8], (0, 8))]
        );
    }
}
