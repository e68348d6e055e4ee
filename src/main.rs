//! `horde`: the command-line front of Horde twin.
//!
//! Exit codes: 0 success; 1 the command ran but a check it declares failed; 2 bad input.

use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};

use horde_twin::horde::LearnerKind;
use horde_twin::horde::features::{self, ChannelRange};

#[derive(Debug, Parser)]
#[command(
    name = "horde",
    version,
    about = "The Horde architecture: thousands of general value functions learned online from a robot's sensorimotor stream"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List what is built in: feature presets and learners.
    List {
        /// `presets` or `learners`; both when omitted.
        what: Option<String>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            let code = if err.use_stderr() { 2 } else { 0 };
            let _ = err.print();
            return ExitCode::from(code);
        }
    };
    match run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("horde: {err:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::List { what } => list(what.as_deref()),
    }
}

fn list(what: Option<&str>) -> Result<ExitCode> {
    let (presets, learners) = match what {
        None => (true, true),
        Some("presets") => (true, false),
        Some("learners") => (false, true),
        Some(other) => anyhow::bail!("cannot list `{other}`: choose `presets` or `learners`"),
    };
    if presets {
        println!("feature presets:");
        for name in features::PRESETS {
            let spec = features::preset(name).expect("listed presets exist");
            // The sizes do not depend on the ranges; any valid ones will do here.
            let channels: Vec<ChannelRange> = features::CRITTERBOT_CHANNELS
                .iter()
                .map(|c| ChannelRange::new(*c, 0.0, 1.0))
                .collect();
            let f = spec.build(&channels, &[])?;
            let active = f
                .active_count()
                .map_or("varies".to_owned(), |a| a.to_string());
            println!("  {name:<20} n = {}, active = {active}", f.n());
        }
    }
    if learners {
        println!("learners:");
        for kind in LearnerKind::ALL {
            println!("  {:<16} {}", kind.to_string(), kind.paper_name());
        }
    }
    Ok(ExitCode::SUCCESS)
}
