//! `strata info`: what this build of Strata runs on.

use std::process::ExitCode;

use strata::accel::embree;
use strata::image_io;

#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: &InfoArgs) -> anyhow::Result<ExitCode> {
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
