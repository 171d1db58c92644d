//! The `strata` binary (package `strata-cli`), the command line of the `strata` library:
//! raw flags are parsed (`clap`) and validated into settings before anything runs, and every
//! failure becomes one `strata: error: …` line and a non-zero exit. `clap`, `anyhow`,
//! `indicatif`, `ctrlc`, `plotters` and `sha2` are dependencies of this package only.

mod ab;
mod assets;
mod bench;
mod common;
mod converge;
mod info;
mod integrate;
mod merge;
mod names;
mod part;
mod plot;
mod render;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Strata: a Monte Carlo renderer (Embree or obvhs for rays, OpenImageIO for images).
#[derive(Debug, Parser)]
#[command(name = "strata", version, about, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to one or more images (EXR, PNG, JPEG, HDR, TIFF by extension).
    Render(render::RenderArgs),
    /// Render a scene with both backends from the same samples and compare the images.
    Ab(ab::AbArgs),
    /// Print the Embree and OpenImageIO versions, the ISA and the thread count.
    Info(info::InfoArgs),
    /// Integrate built-in functions with known values by each sampling strategy and show the
    /// error against N (the Monte Carlo core at work).
    Integrate(integrate::IntegrateArgs),
    /// Measure rays/s of both backends on a ~1M-triangle mesh, and their build times.
    Bench(bench::BenchArgs),
    /// Render at spp = 1, 2, 4, … and report RMSE / relative MSE against a reference, the
    /// fitted log-log slope, JSON and a plot.
    Converge(converge::ConvergeArgs),
    /// Combine partial renders (crop windows, sample ranges) into the full image.
    Merge(merge::MergeArgs),
    /// Write the man page and shell completions generated from this command line (packaging).
    #[command(hide = true)]
    Assets(assets::AssetsArgs),
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("strata: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Runs the parsed command line.
fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Render(args) => render::run(&args),
        Command::Ab(args) => ab::run(&args),
        Command::Info(args) => info::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Integrate(args) => integrate::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Converge(args) => converge::run(&args),
        Command::Assets(args) => assets::run(&args),
    }
}
