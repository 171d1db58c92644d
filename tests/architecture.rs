//! The module picture of ARCHITECTURE.md, checked on the source and the manifests: the library
//! package depends on none of the command line's crates (they are the `strata-cli` package's,
//! in `cli/`), and the layers import only downwards.

use std::path::Path;
use std::process::Command;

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

/// The crates only the command line uses (and criterion, the benchmark harness, which has one).
const CLI_CRATES: [&str; 10] = [
    "clap",
    "clap_builder",
    "clap_complete",
    "clap_mangen",
    "anyhow",
    "indicatif",
    "ctrlc",
    "plotters",
    "sha2",
    "criterion",
];

/// The library's files: everything under `src/` (the binary is `cli/src/`).
fn library() -> Vec<(String, String)> {
    sources(&util::root().join("src"))
}

#[test]
fn library_uses_no_cli_crates() {
    let files = library();
    assert!(files.len() > 40, "found only {} library files", files.len());
    for (path, text) in &files {
        for krate in CLI_CRATES {
            for pattern in [format!("{krate}::"), format!("use {krate}")] {
                assert!(!text.contains(&pattern), "{path} uses `{krate}` ({pattern})");
            }
        }
    }
    let root = util::root();
    assert!(
        !root.join("src/main.rs").exists() && !root.join("src/cli/mod.rs").exists(),
        "the binary is cli/, not src/"
    );
    let lib = std::fs::read_to_string(root.join("src/lib.rs")).unwrap();
    assert!(
        !lib.contains("mod cli"),
        "the command line is the binary package's, not a module of the library"
    );
}

/// `cargo tree -p <package>`: every package it depends on, directly or not, for building,
/// using and testing it.
fn dependencies(package: &str) -> Vec<String> {
    // The cargo running these tests; --offline: the lock file already resolves everything.
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--offline", "-p", package, "-e", "normal,build,dev", "--prefix", "none"])
        .args(["--format", "{p}", "--manifest-path"])
        .arg(util::root().join("Cargo.toml"))
        .output()
        .expect("runs cargo tree");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "cargo tree failed: {}", String::from_utf8_lossy(&out.stderr));
    stdout.lines().filter_map(|l| l.split_whitespace().next()).map(str::to_string).collect()
}

#[test]
fn library_package_depends_on_no_cli_crates() {
    let lib = dependencies("strata");
    assert!(lib.iter().any(|p| p == "glam"), "unexpected cargo tree output: {lib:?}");
    assert!(!lib.iter().any(|p| p == "strata-cli"), "the library depends on the binary's package");
    for krate in CLI_CRATES {
        assert!(!lib.iter().any(|p| p == krate), "the library package depends on `{krate}`: {lib:?}");
    }
    // The same query does see them where they are.
    let bin = dependencies("strata-cli");
    assert!(bin.iter().any(|p| p == "clap") && bin.iter().any(|p| p == "strata"), "{bin:?}");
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
