//! Finds the system's Embree (4 or 3), generates its bindings with bindgen, and builds the
//! OpenImageIO `cxx` bridge. Every failure names the Debian package to install.

use std::env;
use std::path::{Path, PathBuf};

/// Where Embree's headers and library are, and which major version they are.
struct Embree {
    include_dir: PathBuf,
    lib_dir: Option<PathBuf>,
    major: u32,
    version: String,
}

const HINT: &str = "install it with `sudo scripts/install-deps` (Debian package libembree-dev), \
                    or set EMBREE_DIR, or EMBREE_INCLUDE_DIR and EMBREE_LIB_DIR";

fn main() {
    let embree = find_embree().unwrap_or_else(|e| fail(&format!("Embree not found: {e}; {HINT}")));
    link_embree(&embree);
    generate_bindings(&embree);
    build_oiio_bridge();
    println!("cargo::rustc-check-cfg=cfg(embree3)");
    println!("cargo::rustc-check-cfg=cfg(embree4)");
    println!("cargo::rustc-cfg=embree{}", embree.major);
    println!("cargo::rustc-env=STRATA_EMBREE_HEADER_VERSION={}", embree.version);
    println!("cargo::rerun-if-changed=build.rs");
}

/// Stops the build with one actionable line.
fn fail(message: &str) -> ! {
    eprintln!("error: {message}");
    println!("cargo::error={message}");
    std::process::exit(1);
}

fn env_path(name: &str) -> Option<PathBuf> {
    println!("cargo::rerun-if-env-changed={name}");
    env::var_os(name).map(PathBuf::from)
}

/// Env overrides, then pkg-config, then the system include directories (Embree 4 first).
fn find_embree() -> Result<Embree, String> {
    if let Some(dir) = env_path("EMBREE_DIR") {
        return from_include(&dir.join("include"), Some(dir.join("lib")));
    }
    if let Some(inc) = env_path("EMBREE_INCLUDE_DIR") {
        return from_include(&inc, env_path("EMBREE_LIB_DIR"));
    }
    for name in ["embree4", "embree3"] {
        if let Ok(lib) = pkg_config::Config::new().cargo_metadata(false).probe(name) {
            for inc in &lib.include_paths {
                if let Ok(e) = from_include(inc, lib.link_paths.first().cloned()) {
                    return Ok(e);
                }
            }
        }
    }
    for inc in ["/usr/include", "/usr/local/include", "/opt/homebrew/include"] {
        if let Ok(e) = from_include(Path::new(inc), None) {
            return Ok(e);
        }
    }
    Err("no embree4/rtcore.h or embree3/rtcore.h in the include paths".into())
}

/// Reads the version from `rtcore_config.h` under `include/embree{4,3}/`.
fn from_include(include: &Path, lib_dir: Option<PathBuf>) -> Result<Embree, String> {
    for major in [4, 3] {
        let config = include.join(format!("embree{major}/rtcore_config.h"));
        let Ok(text) = std::fs::read_to_string(&config) else {
            continue;
        };
        println!("cargo::rerun-if-changed={}", config.display());
        let version = text
            .lines()
            .find_map(|l| l.trim().strip_prefix("#define RTC_VERSION_STRING"))
            .map(|v| v.trim().trim_matches('"').to_string())
            .ok_or_else(|| format!("{} has no RTC_VERSION_STRING", config.display()))?;
        let found: u32 = version.split('.').next().and_then(|m| m.parse().ok()).unwrap_or(0);
        if found != major {
            return Err(format!("{} says version {version}", config.display()));
        }
        return Ok(Embree { include_dir: include.to_path_buf(), lib_dir, major, version });
    }
    Err(format!("no Embree headers under {}", include.display()))
}

fn link_embree(embree: &Embree) {
    if let Some(dir) = &embree.lib_dir {
        println!("cargo::rustc-link-search=native={}", dir.display());
        // Libraries outside the loader's path (EMBREE_DIR) are found at run time through rpath.
        if !dir.starts_with("/usr/lib") {
            println!("cargo::rustc-link-arg=-Wl,-rpath,{}", dir.display());
        }
    }
    println!("cargo::rustc-link-lib=dylib=embree{}", embree.major);
}

/// bindgen over the system header, limited to Embree's `rtc*` / `RTC*` names.
fn generate_bindings(embree: &Embree) {
    let header = embree.include_dir.join(format!("embree{}/rtcore.h", embree.major));
    let bindings = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .clang_arg(format!("-I{}", embree.include_dir.display()))
        .allowlist_function("rtc.*")
        .allowlist_type("RTC.*")
        .allowlist_var("RTC.*")
        .default_enum_style(bindgen::EnumVariation::Consts)
        .prepend_enum_name(false)
        .derive_default(true)
        .layout_tests(true)
        .generate()
        .unwrap_or_else(|e| {
            fail(&format!(
                "bindgen failed on {}: {e}; it needs libclang (Debian package libclang-dev)",
                header.display()
            ))
        });
    let out = PathBuf::from(env::var("OUT_DIR").unwrap()).join("embree_sys.rs");
    bindings.write_to_file(&out).unwrap_or_else(|e| fail(&format!("cannot write {}: {e}", out.display())));
}

/// The C++ half of the OpenImageIO bridge, compiled against pkg-config's OpenImageIO.
fn build_oiio_bridge() {
    // The OpenImageIO libraries are linked after the bridge (below), not here: under
    // `-Wl,--as-needed` GNU ld keeps a shared library only if something *before* it on the
    // command line needs it, and the crate's own test binary takes `-lstrata_oiio` in the order
    // this script emits it (seen on Debian 13's rustc-web, which links with ld.bfd).
    let oiio = pkg_config::Config::new().cargo_metadata(false).probe("OpenImageIO").unwrap_or_else(|e| {
        fail(&format!(
            "OpenImageIO not found by pkg-config ({e}); install Debian package libopenimageio-dev \
             (scripts/install-deps does)"
        ))
    });
    let mut build = cxx_build::bridge("src/image_io/oiio.rs");
    build.file("cpp/oiio_bridge.cpp").std("c++17").flag_if_supported("-Wno-deprecated-declarations");
    for inc in &oiio.include_paths {
        build.include(inc);
    }
    build.include("cpp");
    build.compile("strata_oiio");
    for dir in &oiio.link_paths {
        println!("cargo::rustc-link-search=native={}", dir.display());
    }
    for lib in &oiio.libs {
        println!("cargo::rustc-link-lib=dylib={lib}");
    }
    println!("cargo::rustc-env=STRATA_OIIO_VERSION={}", oiio.version);
    println!("cargo::rerun-if-changed=src/image_io/oiio.rs");
    println!("cargo::rerun-if-changed=cpp/oiio_bridge.cpp");
    println!("cargo::rerun-if-changed=cpp/oiio_bridge.h");
}
