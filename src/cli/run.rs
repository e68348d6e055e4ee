//! `horde run SCENARIO`: one run of a scenario into its output directory, and what the run
//! commands share: the summary line, the declared checks and their exit code.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Result;
use horde_twin::scenario::report::CheckResult;
use horde_twin::scenario::{self, Overrides, RunOptions, Scenario};

use super::progress::RunBar;

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    #[command(flatten)]
    pub run: RunOverrides,
    /// Pace each tick to the control period, counting overruns (default: as fast as possible).
    #[arg(long)]
    pub realtime: bool,
}

/// What `horde run` and `horde replay` may change of a scenario, and where they write.
#[derive(Debug, clap::Args)]
pub struct RunOverrides {
    /// Run this many ticks (default: the scenario's length; for a replay, the whole log).
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Use this seed (default: the scenario's; for a replay, the seed of the run that wrote the
    /// log, from the `run.json` beside it, else the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The output directory (default `runs/NAME`, or `runs/NAME-replay` for a replay); it must
    /// not already hold files.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl RunOverrides {
    /// Parses `scenario` with these overrides (and `replay_log` in place of its robot), then
    /// runs it into `--out` or `runs/NAME` followed by `suffix`.
    pub fn run(
        &self,
        scenario: &Path,
        replay_log: Option<PathBuf>,
        suffix: &str,
        realtime: bool,
        quiet: bool,
    ) -> Result<ExitCode> {
        let overrides = Overrides {
            seed: self.seed,
            ticks: self.ticks,
            replay_log,
        };
        let s = scenario::parse(scenario, &overrides)?;
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}{suffix}", s.name)));
        execute(&s, out, realtime, quiet)
    }
}

pub fn run(args: &RunArgs, quiet: bool) -> Result<ExitCode> {
    args.run.run(&args.scenario, None, "", args.realtime, quiet)
}

/// Runs `s` into `out`, prints its summary (unless `quiet`) and judges its checks.
fn execute(s: &Scenario, out: PathBuf, realtime: bool, quiet: bool) -> Result<ExitCode> {
    tracing::info!("{}", s.describe());
    let options = RunOptions { out, realtime };
    let outcome = scenario::run(s, &options, &mut RunBar::new(quiet))?;
    let summary = &outcome.summary;
    if !quiet {
        println!(
            "{}: {} ticks ({:.1} s simulated) in {:.2} s, {:.0} ticks/s; {} demons ({} fast), {} diverged",
            summary.scenario,
            summary.ticks,
            summary.simulated_seconds,
            summary.wall_seconds,
            summary.ticks_per_second,
            summary.demons,
            summary.fast_demons,
            summary.diverged,
        );
        if let Some(last) = summary.checkpoints.last() {
            println!(
                "at the end: median NMSE {}, mean NMSE {} over {} evaluated demons",
                show(last.median_nmse),
                show(last.mean_nmse),
                last.defined
            );
        }
        if realtime {
            println!("overruns: {}", summary.overruns);
        }
        println!("wrote {}", outcome.out.display());
    }
    report_checks(&summary.checks, quiet)
}

/// A measure with four decimals, or `undefined`.
pub fn show(v: Option<f64>) -> String {
    v.map_or("undefined".to_owned(), |v| format!("{v:.4}"))
}

/// Prints each declared check (unless `quiet`); exit code 1 when one failed.
pub fn report_checks(checks: &[CheckResult], quiet: bool) -> Result<ExitCode> {
    for c in checks.iter().filter(|_| !quiet) {
        let verdict = if c.passed { "passed" } else { "FAILED" };
        println!(
            "check {}: {} against {} — {verdict}",
            c.check,
            show(c.value),
            c.limit
        );
    }
    if checks.iter().all(|c| c.passed) {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("horde: a check failed");
        Ok(ExitCode::from(1))
    }
}
