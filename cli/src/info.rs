//! `strata info`: what this build of Strata runs on; `strata info FILE.glb`: what a glTF file
//! holds, as the importer reads it (issue 11; docs/gltf.md).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context};

use strata::accel::embree;
use strata::image_io;

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// A `.gltf`/`.glb` file to describe: its meshes, triangles, materials, cameras, lights,
    /// animations and the extensions Strata reads past.
    pub file: Option<PathBuf>,
}

pub fn run(args: &InfoArgs) -> anyhow::Result<ExitCode> {
    if let Some(file) = &args.file {
        return describe(file, args.json);
    }
    let e = embree::info()?;
    let oiio = image_io::oiio_version();
    let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    if args.json {
        let v = serde_json::json!({
            "strata": env!("CARGO_PKG_VERSION"),
            "embree": e,
            "openimageio": oiio,
            "threads": threads,
        });
        println!("{v}");
    } else {
        println!("strata       {}", env!("CARGO_PKG_VERSION"));
        println!(
            "embree       {} (library), built against {} headers (Embree {} API)",
            e.library_version, e.header_version, e.api
        );
        println!("embree isa   {} (native packets of {} rays)", e.isa, e.native_packet_width);
        println!("openimageio  {oiio}");
        println!("threads      {threads}");
    }
    Ok(ExitCode::SUCCESS)
}

/// `strata info FILE.glb`.
fn describe(path: &Path, json: bool) -> anyhow::Result<ExitCode> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("gltf" | "glb")) {
        bail!("{}: strata info describes .gltf and .glb files", path.display());
    }
    let s = strata::scene::gltf::summarize_gltf(path).with_context(|| path.display().to_string())?;
    if json {
        println!("{}", serde_json::to_string(&s)?);
        return Ok(ExitCode::SUCCESS);
    }
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            format!("{}: {}", v.len(), v.join(", "))
        }
    };
    println!("{}", path.display());
    println!("meshes       {} ({} triangles, {} vertices as imported)", s.meshes, s.triangles, s.vertices);
    println!("materials    {}", list(&s.materials));
    println!("cameras      {}", list(&s.cameras));
    println!("lights       {}", list(&s.lights));
    println!("emissive     {}", list(&s.emissive));
    let animations: Vec<String> = s
        .animations
        .iter()
        .map(|a| format!("{} {}–{} s, {} channels", a.name, a.start, a.end, a.channels))
        .collect();
    println!("animations   {}", list(&animations));
    println!("morphs       {}", list(&s.morph_targets));
    println!("skins        {}", list(&s.skins));
    println!("ignored      {}", list(&s.ignored_extensions));
    for w in &s.warnings {
        println!("warning      {w}");
    }
    Ok(ExitCode::SUCCESS)
}
