//! The command line: clap parses the raw arguments into [`Cli`], and each subcommand's file
//! resolves them (a scenario path becomes a validated `Scenario`), runs the library and prints
//! what it found. A subcommand's file holds its arguments and its `run`; what is not
//! command-line handling lives in the library.

mod bench;
mod check;
mod choice;
mod demo_log;
mod eval;
mod list;
mod plot_channels;
mod progress;
mod render;
mod replay;
mod reproduce;
mod run;
mod study;
mod twin;

use std::process::ExitCode;

use clap::{ArgAction, Parser, Subcommand};

#[derive(Debug, Parser)]
#[command(
    name = "horde",
    version,
    about = "The Horde architecture: thousands of general value functions learned online from a robot's sensorimotor stream",
    after_help = "Exit codes: 0 success; 1 the command ran but a check that the scenario declares failed; 2 bad input (an invalid scenario, a missing or corrupt log, a bad argument)."
)]
pub struct Cli {
    /// More messages on stderr (-v: progress notes, -vv: debugging). `RUST_LOG` overrides.
    #[arg(short, long, action = ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Only errors on stderr, and no progress bar.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario: the lockstep loop of robot, features, Horde and behaviour; writes the log
    /// and reports into the output directory.
    Run(run::RunArgs),
    /// Validate a scenario without running it (nothing is written).
    Check(check::CheckArgs),
    /// Learn from a recorded log with a scenario's features and demons.
    Replay(replay::ReplayArgs),
    /// Evaluate a finished run offline from its log: NMSE against the returns computed backwards.
    Eval(eval::EvalArgs),
    /// List what is built in: robots (or one robot's channels), feature presets, learners.
    List(list::ListArgs),
    /// Plot every channel of a log over a stretch of time (thesis Fig. 3.6) into a PNG.
    PlotChannels(plot_channels::PlotChannelsArgs),
    /// Draw a simulated run at given ticks: the pen from above, a chase view behind the robot,
    /// or its front camera. Prints the path of each PNG it writes.
    ///
    /// A run directory is re-simulated with the actions its log recorded (and its seed); a
    /// scenario file with its behaviour and seed. No learning is redone.
    Render(render::RenderArgs),
    /// Measure the reference and the fast Horde on nexting-shaped work, in the same run.
    ///
    /// Each measurement runs in its own process so that its peak memory is its own.
    Bench(bench::BenchArgs),
    /// Parameter studies: the GTD(λ) study of thesis chapter 7, whole or one shard of it, and
    /// the merge of shards.
    #[command(subcommand)]
    Study(study::StudyCommand),
    /// Serve the twin as a real robot over its wire protocol: `horde twin create --oi-pty` (a
    /// pseudo-terminal, its path printed on stdout) or `--oi-tcp PORT` (TCP on 127.0.0.1, or
    /// `HOST:PORT`). Any Open Interface client, `kind = "create-serial"` scenarios included,
    /// then drives it as the robot; it runs in real time until interrupted.
    Twin(twin::TwinArgs),
    /// Run every experiment of `reproduction.toml` (or some) and write `REPRODUCTION.md`: a row
    /// per experiment with the thesis's result, the twin's, a plot and the command.
    Reproduce(reproduce::ReproduceArgs),
    /// Write the demo log of `scenarios/data/replay-demo.csv` (deterministic).
    #[command(hide = true)]
    DemoLog(demo_log::DemoLogArgs),
}

impl Cli {
    /// Runs the subcommand; `Ok(1)` when it ran but a check it declares failed, `Err` for bad
    /// input.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let quiet = self.quiet;
        match self.command {
            Command::Run(args) => run::run(&args, quiet),
            Command::Check(args) => check::run(&args),
            Command::Replay(args) => replay::run(&args, quiet),
            Command::Eval(args) => eval::run(&args, quiet),
            Command::List(args) => list::run(&args),
            Command::PlotChannels(args) => plot_channels::run(&args),
            Command::Render(args) => render::run(&args),
            Command::Bench(args) => bench::run(&args),
            Command::Study(command) => study::run(&command, quiet),
            Command::Twin(args) => twin::run(&args),
            Command::Reproduce(args) => reproduce::run(&args, quiet),
            Command::DemoLog(args) => demo_log::run(&args),
        }
    }
}
