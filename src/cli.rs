//! The command line, as clap parses it: raw arguments only. `main.rs` resolves them (a scenario
//! path becomes a validated `Scenario`) and runs the command.

use std::path::PathBuf;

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
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a scenario: the lockstep loop of robot, features, Horde and behaviour; writes the log
    /// and reports into the output directory.
    Run(RunArgs),
    /// Validate a scenario without running it (nothing is written).
    Check {
        /// The scenario file (TOML).
        scenario: PathBuf,
    },
    /// Learn from a recorded log with a scenario's features and demons.
    Replay(ReplayArgs),
    /// Evaluate a finished run offline from its log: NMSE against the returns computed backwards.
    Eval {
        /// A run's output directory (with `log.csv` and `scenario.toml`).
        run_dir: PathBuf,
    },
    /// List what is built in: robots (or one robot's channels), feature presets, learners.
    List {
        /// `robots`, `presets`, `learners`, or a robot (`critterbot`, `create`) for its channels
        /// and actions; everything when omitted.
        what: Option<String>,
    },
    /// Plot every channel of a log over a stretch of time (thesis Fig. 3.6) into a PNG.
    PlotChannels {
        /// A run's `log.csv` (its `robot.json` beside it gives each channel's range), or any CSV
        /// with a `time` column.
        log: PathBuf,
        /// Start of the stretch, simulated seconds.
        #[arg(long, default_value_t = 0.0)]
        from: f64,
        /// Length of the stretch, seconds.
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// The PNG to write (default `channels.png` beside the log).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Scale each channel to its own `window` of readings (its variation shows), or to its
        /// `legend` range (`robot.json` beside the log; readings off the scale are clipped).
        #[arg(long, default_value = "window", value_parser = ["window", "legend"])]
        scale: String,
    },
    /// Draw a simulated run at given ticks: the pen from above, a chase view behind the robot,
    /// or its front camera. Prints the path of each PNG it writes.
    ///
    /// A run directory is re-simulated with the actions its log recorded (and its seed); a
    /// scenario file with its behaviour and seed. No learning is redone.
    Render(RenderArgs),
    /// Measure the reference and the fast Horde on nexting-shaped work, in the same run.
    ///
    /// Each measurement runs in its own process so that its peak memory is its own.
    Bench(BenchArgs),
    /// Parameter studies: the GTD(λ) study of thesis chapter 7, whole or one shard of it, and
    /// the merge of shards.
    #[command(subcommand)]
    Study(StudyCommand),
    /// Serve the twin as a real robot over its wire protocol: `horde twin create --oi-pty` (a
    /// pseudo-terminal, its path printed on stdout) or `--oi-tcp PORT` (TCP on 127.0.0.1, or
    /// `HOST:PORT`). Any Open Interface client, `kind = "create-serial"` scenarios included,
    /// then drives it as the robot; it runs in real time until interrupted.
    Twin(TwinArgs),
    /// Run every experiment of `reproduction.toml` (or some) and write `REPRODUCTION.md`: a row
    /// per experiment with the thesis's result, the twin's, a plot and the command.
    Reproduce(ReproduceArgs),
    /// Write the demo log of `scenarios/data/replay-demo.csv` (deterministic).
    #[command(hide = true)]
    DemoLog {
        /// Where to write it.
        out: PathBuf,
        #[arg(long, default_value_t = horde_twin::scenario::demo::DEMO_TICKS)]
        ticks: usize,
        #[arg(long, default_value_t = horde_twin::scenario::demo::DEMO_SEED)]
        seed: u64,
    },
}

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Run this many ticks instead of the scenario's length.
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Use this seed instead of the scenario's.
    #[arg(long)]
    pub seed: Option<u64>,
    /// The output directory (default `runs/NAME`); it must not already hold files.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Pace each tick to the control period, counting overruns (default: as fast as possible).
    #[arg(long)]
    pub realtime: bool,
}

#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The log to learn from: a run's `log.csv`, or any CSV with a time column and named channels.
    pub log: PathBuf,
    /// The scenario whose features and demons learn (its robot is replaced by the log).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Learn from this many ticks only (default: the whole log).
    #[arg(long)]
    pub ticks: Option<u64>,
    /// Use this seed (default: the seed of the run that wrote the log, from the `run.json`
    /// beside it, else the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The output directory (default `runs/NAME-replay`); it must not already hold files.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Numbers of TD(λ) demons to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [2160, 8000, 30000, 90000])]
    pub demons: Vec<usize>,
    /// Measure each configuration for at least this many seconds.
    #[arg(long, default_value_t = 3.0)]
    pub seconds: f64,
    /// Numbers of GTD(λ) + RUPEE_vec demons on 300 Gibbs policies to measure, comma-separated
    /// (0 to skip).
    #[arg(long, value_delimiter = ',', default_values_t = [2500, 30000])]
    pub gtd_demons: Vec<usize>,
    /// Numbers of thesis §8.4.1 "off-policy many" GTD(λ) demons (5 constant-action policies ×
    /// 49 sensors × 3 γ = 735) to measure, comma-separated (0 to skip).
    #[arg(long, value_delimiter = ',', default_values_t = [735])]
    pub off_policy_many: Vec<usize>,
    /// Skip the reference above this many demons (it needs 100 kB per TD(λ) demon, 240 kB per
    /// GTD(λ) + RUPEE demon).
    #[arg(long, default_value_t = 90000)]
    pub reference_up_to: usize,
    /// Numbers of GTD(λ) + RUPEE_scalar demons on 300 Gibbs policies to measure, comma-separated
    /// (0 to skip; thesis §8.4.3: 3000 demons in 78 ms a step).
    #[arg(long, value_delimiter = ',', default_values_t = [3000])]
    pub gtd_scalar_demons: Vec<usize>,
    /// Measure the renderer instead: frames per second of 640 × 480 top-down snapshots and of
    /// 160 × 120 camera frames, on the adapter it finds.
    #[arg(long)]
    pub render: bool,
    /// Internal: measure one configuration and print it as JSON.
    #[arg(long, hide = true)]
    pub worker: Option<String>,
}

#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// The GTD(λ) study of thesis chapter 7: the chain sweeps (Tables 7.1 and 7.3, Fig. 7.4) and
    /// Baird's counterexample (Figs. 7.6 and 7.7). Writes CSV, JSON and PNG files and prints
    /// the headline numbers.
    Gtd(StudyGtdArgs),
    /// Merge the shard directories of one study, checking that every cell is present exactly
    /// once, and write its results as an unsharded run does.
    Merge {
        /// The shard directories (`horde study gtd --shard i/N --out DIR`).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The output directory (default `runs/study-gtd`); it must not already hold files.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// The table of experiments.
    #[arg(long, default_value = "reproduction.toml")]
    pub table: PathBuf,
    /// Run the short versions (minutes instead of hours); the Markdown says so.
    #[arg(long)]
    pub quick: bool,
    /// Where each experiment's run directory goes (default `runs/reproduce`, or
    /// `runs/reproduce-quick` with `--quick`); an experiment's directory is replaced.
    #[arg(long)]
    pub runs: Option<PathBuf>,
    /// The Markdown file to write (default `REPRODUCTION.md`, or `REPRODUCTION-quick.md` with
    /// `--quick`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Only these experiments (by directory name, e.g. `nexting`; repeatable). Rows of the
    /// others are filled from their earlier runs if those exist.
    #[arg(long)]
    pub only: Vec<String>,
    /// Run nothing: fill the table from the runs already in `--runs`.
    #[arg(long)]
    pub no_run: bool,
    /// Write the rows of experiments that have no run yet as "not run yet" instead of stopping.
    #[arg(long)]
    pub partial: bool,
}

#[derive(Debug, clap::Args)]
pub struct StudyGtdArgs {
    /// The quick version: thinned grids and fewer runs, the same qualitative results.
    #[arg(long)]
    pub quick: bool,
    /// The output directory (default `runs/study-gtd`, `runs/study-gtd-quick` with `--quick`,
    /// and `-shard-I-of-N` after it for a shard); it must not already hold files.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N, the cells k with k mod N = I − 1 (e.g. `--shard 3/8`, or
    /// `--shard $SLURM_ARRAY_TASK_ID/8` in a Slurm job array `--array=1-8`); join the shards
    /// with `horde study merge`. The cells of a shard run on all cores (`RAYON_NUM_THREADS`
    /// sets how many).
    #[arg(long, default_value = "1/1")]
    pub shard: horde_twin::study::Shard,
}

#[derive(Debug, clap::Args)]
pub struct TwinArgs {
    /// The robot to serve: `create` (the iRobot Create's Open Interface).
    pub robot: String,
    /// Serve on a new pseudo-terminal and print its path.
    #[arg(long, conflicts_with = "oi_tcp", required_unless_present = "oi_tcp")]
    pub oi_pty: bool,
    /// Serve on TCP: `PORT` (bound to 127.0.0.1) or `HOST:PORT`.
    #[arg(long, value_name = "ADDR")]
    pub oi_tcp: Option<String>,
    /// The baud rate whose pace the output keeps.
    #[arg(long, default_value_t = 57600)]
    pub baud: u32,
    /// The robot behind the port: `sim` (the simulated Create in the RLAI pen) or `kinematic`
    /// (a disc in a 2 m pen, no physics).
    #[arg(long, default_value = "sim")]
    pub model: String,
    /// Seeds the simulated world (`--model sim`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Stop after this many seconds (default: serve until interrupted).
    #[arg(long)]
    pub seconds: Option<f64>,
}

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// A run's output directory, or a scenario file (TOML) with a simulated robot.
    pub source: PathBuf,
    /// The ticks to draw, comma-separated (tick t shows the robot as it observed S_t).
    #[arg(long, value_delimiter = ',', required = true)]
    pub at: Vec<u64>,
    /// The views, comma-separated: `top`, `chase`, `camera`.
    #[arg(long, value_delimiter = ',', default_value = "top")]
    pub view: Vec<String>,
    /// Image width in pixels (the camera view is always its camera's 160 × 120).
    #[arg(long, default_value_t = 640)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 640)]
    pub height: u32,
    /// Draw the robot's path from tick 0.
    #[arg(long)]
    pub trail: bool,
    /// Colour the trail by this demon's logged prediction (a run directory); implies --trail.
    #[arg(long)]
    pub demon: Option<String>,
    /// A directory for the PNGs, or a `.png` file for a single picture (default:
    /// `RUN_DIR/snapshots/`, or `snapshots/` for a scenario file).
    #[arg(long)]
    pub out: Option<PathBuf>,
}
