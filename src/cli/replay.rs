//! `horde replay LOG --scenario FILE`: a scenario's features and demons learn from a recorded
//! log in place of its robot.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;

use super::run::RunOverrides;

#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The log to learn from: a run's `log.csv`, or any CSV with a time column and named channels.
    pub log: PathBuf,
    /// The scenario whose features and demons learn (its robot is replaced by the log).
    #[arg(long)]
    pub scenario: PathBuf,
    #[command(flatten)]
    pub run: RunOverrides,
}

pub fn run(args: &ReplayArgs, quiet: bool) -> Result<ExitCode> {
    let log = Some(args.log.clone());
    args.run.run(&args.scenario, log, "-replay", false, quiet)
}
