//! `strata merge` as a render farm uses it, through the binary: what parts record
//! (`strata:holds`, the identity attributes), each refusal (another scene file or mesh, version,
//! seed, sampler, spp, resolution; overlaps, also through merged files and a file given twice)
//! as one line naming both files, `--check`'s list of missing blocks, and merges of merges.

use std::path::Path;

use strata::image_io::{self, Image};

use crate::cli::{ok, strata};
use crate::util;

/// Runs a merge that must fail; returns its one-line error, which names both `files`.
fn refused(args: &[&str], dir: &Path, files: [&str; 2], what: &str) -> String {
    let out = strata(args, dir);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} was accepted: {}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    for f in files {
        assert!(err.contains(f), "{err} does not name {f}");
    }
    assert!(err.contains(what), "{err} does not say '{what}'");
    assert!(!dir.join("out.exr").exists(), "a refused merge wrote out.exr");
    err
}

const SIZE: &str = "16x12";

/// Renders part `name` of `scene` (16x12, seed 1, 8 spp unless `extra` sets them).
fn part(dir: &Path, scene: &Path, name: &str, extra: &[&str]) {
    let mut args = vec!["render", scene.to_str().unwrap(), "--quiet", "-o", name];
    for (flag, value) in [("--resolution", SIZE), ("--spp", "8"), ("--seed", "1")] {
        if !extra.contains(&flag) {
            args.extend([flag, value]);
        }
    }
    args.extend(extra);
    ok(&strata(&args, dir));
}

fn attrs(path: &Path) -> Vec<(String, String)> {
    image_io::read_image_with(path).unwrap().1
}

fn attr(path: &Path, key: &str) -> String {
    let a = attrs(path);
    a.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone()).unwrap_or_else(|| panic!("no {key} in {a:?}"))
}

fn exact_channels(img: &Image) -> Vec<Vec<f32>> {
    let mut names = vec!["R".to_string(), "G".into(), "B".into(), "samples.Y".into()];
    for c in ["R", "G", "B"] {
        names.extend((0..4).map(|k| format!("merge.{c}{k}")));
    }
    let n = img.channels.len();
    names
        .iter()
        .map(|name| {
            let c = img.channel(name).unwrap_or_else(|| panic!("no {name}"));
            img.pixels.chunks_exact(n).map(|p| p[c]).collect()
        })
        .collect()
}

#[test]
fn merge_refuses_parts_of_other_renders_naming_both_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cornell = util::scene_path("cornell-box");
    part(d, &cornell, "a.exr", &["--sample-range", "0..4"]);
    // Each part below differs from a.exr in one thing only (and holds other samples).
    part(d, &cornell, "seed.exr", &["--sample-range", "4..8", "--seed", "2"]);
    part(d, &cornell, "sampler.exr", &["--sample-range", "4..8", "--sampler", "independent"]);
    part(d, &cornell, "spp.exr", &["--sample-range", "4..8", "--spp", "16"]);
    part(d, &cornell, "depth.exr", &["--sample-range", "4..8", "--max-depth", "3"]);
    part(d, &cornell, "res.exr", &["--sample-range", "4..8", "--resolution", "16x16"]);
    // The same scene with one more comment line: another scene file to a hash.
    let copy = d.join("copy");
    std::fs::create_dir(&copy).unwrap();
    let text = std::fs::read_to_string(&cornell).unwrap();
    std::fs::write(copy.join("scene.toml"), format!("{text}\n# edited\n")).unwrap();
    part(d, &copy.join("scene.toml"), "scene.exr", &["--sample-range", "4..8"]);
    for (file, what) in [
        ("seed.exr", "differ in seed"),
        ("sampler.exr", "differ in sampler"),
        ("spp.exr", "differ in samples per pixel"),
        ("depth.exr", "differ in render settings"),
        ("res.exr", "is 16x16, but a.exr is 16x12"),
        ("scene.exr", "differ in scene file and assets"),
    ] {
        refused(&["merge", "a.exr", file, "-o", "out.exr"], d, ["a.exr", file], what);
    }
    // The same render's other half merges; rewritten to claim another Strata version, not.
    part(d, &cornell, "b.exr", &["--sample-range", "4..8"]);
    ok(&strata(&["merge", "a.exr", "b.exr", "-o", "ab.exr"], d));
    let (img, mut a) = image_io::read_image_with(&d.join("b.exr")).unwrap();
    for (k, v) in a.iter_mut() {
        if k == "strata:version" {
            *v = "0.0.1".into();
        }
    }
    image_io::write_image_with(&d.join("old.exr"), &img, &a).unwrap();
    refused(
        &["merge", "a.exr", "old.exr", "-o", "out.exr"],
        d,
        ["a.exr", "old.exr"],
        "differ in Strata version",
    );
    // Without strata:holds (say, from before it existed): refused, not guessed.
    let (img, mut bare) = image_io::read_image_with(&d.join("a.exr")).unwrap();
    bare.retain(|(k, _)| k != "strata:holds");
    image_io::write_image_with(&d.join("bare.exr"), &img, &bare).unwrap();
    let out = strata(&["merge", "bare.exr", "-o", "out.exr"], d);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("no strata:holds"));
}

#[test]
fn assets_the_scene_loads_are_part_of_its_identity() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let src = util::scene_path("motion-blur");
    let copy = d.join("motion");
    std::fs::create_dir(&copy).unwrap();
    for f in ["scene.toml", "flag-0.obj", "flag-1.obj", "flag-2.obj"] {
        std::fs::copy(src.parent().unwrap().join(f), copy.join(f)).unwrap();
    }
    let scene = copy.join("scene.toml");
    part(d, &scene, "a.exr", &["--sample-range", "0..4"]);
    // The copy holds the same bytes as the original: the same identity.
    part(d, &src, "orig.exr", &["--sample-range", "0..4"]);
    assert_eq!(attr(&d.join("a.exr"), "strata:inputs"), attr(&d.join("orig.exr"), "strata:inputs"));
    // One mesh edited (a comment only): another identity, refused.
    let mesh = std::fs::read_to_string(copy.join("flag-2.obj")).unwrap();
    std::fs::write(copy.join("flag-2.obj"), format!("# edited\n{mesh}")).unwrap();
    part(d, &scene, "b.exr", &["--sample-range", "4..8"]);
    let what = "differ in scene file and assets";
    refused(&["merge", "a.exr", "b.exr", "-o", "out.exr"], d, ["a.exr", "b.exr"], what);
    refused(&["merge", "b.exr", "orig.exr", "-o", "out.exr"], d, ["b.exr", "orig.exr"], what);
}

#[test]
fn overlaps_are_refused_also_through_merged_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cornell = util::scene_path("cornell-box");
    let s = cornell.to_str().unwrap();
    for (name, range) in [("p0.exr", "0..2"), ("p1.exr", "2..5"), ("p2.exr", "5..8"), ("late.exr", "4..6")] {
        part(d, &cornell, name, &["--sample-range", range]);
    }
    let over = "their common samples would count twice";
    refused(&["merge", "p0.exr", "p0.exr", "-o", "out.exr"], d, ["p0.exr", "p0.exr"], over);
    refused(&["merge", "p1.exr", "late.exr", "-o", "out.exr"], d, ["p1.exr", "late.exr"], over);
    ok(&strata(&["merge", "p0.exr", "p1.exr", "-o", "m01.exr"], d));
    assert_eq!(attr(&d.join("m01.exr"), "strata:holds"), "0 0 16 12 0..5");
    // The merged file with one of its own parts, and with itself (8 distinct samples must not
    // become 12 or 16).
    refused(&["merge", "m01.exr", "p1.exr", "-o", "out.exr"], d, ["m01.exr", "p1.exr"], over);
    refused(&["merge", "m01.exr", "m01.exr", "-o", "out.exr"], d, ["m01.exr", "m01.exr"], over);
    refused(&["merge", "p2.exr", "m01.exr", "-o", "m01.exr"], d, ["m01.exr", "m01.exr"], "is the input");
    // A merge of a merge is the single render, bit for bit, and holds every sample once.
    ok(&strata(&["merge", "p2.exr", "m01.exr", "-o", "all.exr"], d));
    let all = d.join("all.exr");
    assert_eq!(attr(&all, "strata:holds"), "0 0 16 12 0..8");
    assert_eq!((attr(&all, "strata:spp").as_str(), attr(&all, "strata:complete").as_str()), ("8", "true"));
    assert_eq!(attr(&all, "strata:sample_range"), "0..8");
    let single =
        ["render", s, "--resolution", SIZE, "--spp", "8", "--seed", "1", "--quiet", "--aov", "merge"];
    ok(&strata(&[&single[..], &["-o", "single.exr"]].concat(), d));
    let (a, _) = image_io::read_image_with(&all).unwrap();
    let (b, _) = image_io::read_image_with(&d.join("single.exr")).unwrap();
    assert_eq!(exact_channels(&a), exact_channels(&b));
    refused(&["merge", "all.exr", "late.exr", "-o", "out.exr"], d, ["all.exr", "late.exr"], over);
}

#[test]
fn check_lists_exactly_the_missing_windows_and_sample_ranges() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cornell = util::scene_path("cornell-box");
    // Sample ranges 0..2 and 5..8 of the whole frame; rows 0..6 of 2..5 only.
    part(d, &cornell, "p0.exr", &["--sample-range", "0..2"]);
    part(d, &cornell, "p2.exr", &["--sample-range", "5..8"]);
    part(d, &cornell, "top.exr", &["--sample-range", "2..5", "--crop", "0", "0", "16", "6"]);
    let out = strata(&["merge", "--check", "p0.exr", "top.exr", "p2.exr"], d);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    let missing: Vec<&str> = stdout.lines().filter(|l| l.starts_with("missing:")).collect();
    assert_eq!(missing, ["missing: pixels 0 6 16 12, samples 2..5"], "{stdout}");
    assert!(stdout.contains("top.exr: 0 0 16 6 2..5"), "{stdout}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("incomplete"));
    assert!(!d.join("frame.exr").exists());
    // Two gaps: a sample range of the whole frame and a window.
    let out = strata(&["merge", "--check", "top.exr"], d);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let missing: Vec<&str> = stdout.lines().filter(|l| l.starts_with("missing:")).collect();
    assert_eq!(
        missing,
        [
            "missing: pixels 0 0 16 6, samples 0..2",
            "missing: pixels 0 0 16 6, samples 5..8",
            "missing: pixels 0 6 16 12, samples 0..8"
        ],
        "{stdout}"
    );
    // The missing part, rendered, completes the set.
    part(d, &cornell, "bottom.exr", &["--sample-range", "2..5", "--crop", "0", "6", "16", "12"]);
    let out = ok(&strata(&["merge", "--check", "p0.exr", "top.exr", "p2.exr", "bottom.exr"], d));
    assert!(out.contains("complete: 4 files hold samples 0..8 of all 16x12 pixels"), "{out}");
    // A merge of an incomplete set writes what there is, marked, with a warning.
    let out = ok(&strata(&["merge", "p0.exr", "top.exr", "-o", "preview.exr"], d));
    assert!(out.contains("warning: the parts do not hold the whole frame"), "{out}");
    assert_eq!(attr(&d.join("preview.exr"), "strata:complete"), "false");
    assert_eq!(attr(&d.join("preview.exr"), "strata:holds"), "0 0 16 6 2..5, 0 0 16 12 0..2");
}
