//! `horde demo-log OUT` (hidden): writes the deterministic log of
//! `scenarios/data/replay-demo.csv`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result};
use horde_twin::scenario::demo::{DEMO_SEED, DEMO_TICKS, demo_log};

#[derive(Debug, clap::Args)]
pub struct DemoLogArgs {
    /// Where to write it.
    pub out: PathBuf,
    #[arg(long, default_value_t = DEMO_TICKS)]
    pub ticks: usize,
    #[arg(long, default_value_t = DEMO_SEED)]
    pub seed: u64,
}

pub fn run(args: &DemoLogArgs) -> Result<ExitCode> {
    std::fs::write(&args.out, demo_log(args.ticks, args.seed))
        .with_context(|| format!("cannot write `{}`", args.out.display()))?;
    Ok(ExitCode::SUCCESS)
}
