//! `strata assets DIR` (hidden): writes `strata.1` (clap_mangen) and the bash, zsh and fish
//! completions (clap_complete) generated from the clap definition, for the Debian package.
//! A subcommand rather than build.rs, because build.rs cannot see the CLI types without
//! compiling the whole library (and its C++ bridge) twice; the binary always has them.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::CommandFactory;
use clap_complete::Shell;

#[derive(Debug, clap::Args)]
pub struct AssetsArgs {
    /// Folder to write into (created if missing): strata.1, strata-<command>.1, strata.bash, _strata, strata.fish.
    pub dir: PathBuf,
}

pub fn run(args: &AssetsArgs) -> anyhow::Result<ExitCode> {
    std::fs::create_dir_all(&args.dir).with_context(|| format!("creating {}", args.dir.display()))?;
    let cmd = super::Cli::command();
    // strata.1 for the tool, and strata-<command>.1 for each visible command (as git does);
    // clap wants a static name, and this short-lived command leaks a few bytes once.
    let mut pages = vec![("strata.1".to_string(), cmd.clone())];
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
        let name = format!("strata-{}", sub.get_name());
        pages.push((format!("{name}.1"), sub.clone().name(&*String::leak(name.clone()))));
    }
    for (file, page) in pages {
        let mut out = Vec::new();
        clap_mangen::Man::new(page).render(&mut out)?;
        let path = args.dir.join(file);
        strata::fsutil::write_atomic(&path, &out).with_context(|| format!("writing {}", path.display()))?;
    }
    for (shell, file) in [(Shell::Bash, "strata.bash"), (Shell::Zsh, "_strata"), (Shell::Fish, "strata.fish")]
    {
        let mut out = Vec::new();
        clap_complete::generate(shell, &mut super::Cli::command(), "strata", &mut out);
        let path = args.dir.join(file);
        strata::fsutil::write_atomic(&path, &out).with_context(|| format!("writing {}", path.display()))?;
    }
    println!("wrote the man pages and completions to {}", args.dir.display());
    Ok(ExitCode::SUCCESS)
}
