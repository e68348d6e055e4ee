//! `horde eval RUN_DIR`: a finished run evaluated offline from its log, checkpoint by
//! checkpoint, and its declared checks judged again.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use horde_twin::scenario::report::evaluate_run_dir;

use super::run::{report_checks, show};

#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// A run's output directory (with `log.csv` and `scenario.toml`).
    pub run_dir: PathBuf,
}

pub fn run(args: &EvalArgs, quiet: bool) -> Result<ExitCode> {
    let e = evaluate_run_dir(&args.run_dir)?;
    if let Some(line) = e.truncated_line {
        println!(
            "the log's line {line} is cut short: evaluated the {} ticks before it",
            e.ticks
        );
    }
    println!(
        "{}: {} ticks, {} demons evaluated",
        e.scenario.name,
        e.ticks,
        e.evaluation.demons.len()
    );
    println!(
        "{:>8} {:>10} {:>12} {:>12} {:>8}",
        "tick", "seconds", "median NMSE", "mean NMSE", "defined"
    );
    for c in &e.evaluation.checkpoints {
        println!(
            "{:>8} {:>10.1} {:>12} {:>12} {:>8}",
            c.tick,
            c.seconds,
            show(c.median_nmse),
            show(c.mean_nmse),
            c.defined
        );
    }
    report_checks(&e.checks, quiet)
}
