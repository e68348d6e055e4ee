//! `horde check SCENARIO`: validates a scenario and describes it, writing nothing.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use horde_twin::scenario::{self, Overrides};

#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
}

pub fn run(args: &CheckArgs) -> Result<ExitCode> {
    let s = scenario::parse(&args.scenario, &Overrides::default())?;
    println!("{}", s.describe());
    Ok(ExitCode::SUCCESS)
}
