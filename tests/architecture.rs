//! The module picture of ARCHITECTURE.md, checked on the source: the library uses none of the
//! command line's crates, and the layers import only downwards.

use std::path::Path;

use crate::util;

/// Every `.rs` file under `dir`, with its code (comment lines left out).
fn sources(dir: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            // Code only: comments and docs may name any module.
            let text = std::fs::read_to_string(&path).unwrap();
            let code: Vec<&str> = text.lines().filter(|l| !l.trim_start().starts_with("//")).collect();
            out.push((path.display().to_string(), code.join("\n")));
        }
    }
    out
}

/// The library's files: everything under `src/` except the binary (`main.rs`, `cli/`).
fn library() -> Vec<(String, String)> {
    let src = util::root().join("src");
    sources(&src)
        .into_iter()
        .filter(|(p, _)| {
            let rel = Path::new(p).strip_prefix(&src).unwrap();
            !(rel.starts_with("cli") || rel == Path::new("main.rs"))
        })
        .collect()
}

#[test]
fn library_uses_no_cli_crates() {
    let files = library();
    assert!(files.len() > 40, "found only {} library files", files.len());
    for (path, text) in &files {
        for krate in ["clap", "clap_complete", "clap_mangen", "anyhow", "indicatif", "ctrlc", "plotters"] {
            for pattern in [format!("{krate}::"), format!("use {krate}")] {
                assert!(!text.contains(&pattern), "{path} uses `{krate}` ({pattern})");
            }
        }
    }
    let lib = std::fs::read_to_string(util::root().join("src/lib.rs")).unwrap();
    assert!(!lib.contains("mod cli"), "the command line is a module of the binary, not of the library");
}

#[test]
fn layers_import_only_downwards() {
    let src = util::root().join("src");
    for (path, text) in library() {
        let rel = Path::new(&path).strip_prefix(&src).unwrap().to_path_buf();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        let forbidden: &[&str] = match top.as_str() {
            "geometry" => {
                &["crate::accel", "crate::scene", "crate::material", "crate::integrator", "crate::render"]
            }
            "film" => &["crate::integrator", "crate::scene", "crate::render"],
            "world" | "context" | "integrator" | "render" => &["crate::scene"],
            "accel" | "material" | "light" | "camera" | "sampling" | "stats" => {
                &["crate::scene", "crate::render", "crate::integrator"]
            }
            _ => &[],
        };
        for f in forbidden {
            assert!(!text.contains(f), "{path} ({top}) imports {f}");
        }
    }
}
