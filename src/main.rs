//! `horde`: the command-line front of Horde twin.
//!
//! Exit codes: 0 success; 1 the command ran but a check it declares failed; 2 bad input.

mod cli;

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};

use cli::{
    BenchArgs, Cli, Command, RenderArgs, ReplayArgs, ReproduceArgs, RunArgs, StudyCommand,
    StudyGtdArgs,
};
use horde_twin::bench::{self as workload, Implementation, Measurement, Workload};
use horde_twin::horde::LearnerKind;
use horde_twin::horde::features::{self, ChannelRange};
use horde_twin::robot::{create_actions, create_legend, critterbot_actions, critterbot_legend};
use horde_twin::scenario::{self, Overrides, Progress, ProgressStatus, RunOptions, Scenario};
use horde_twin::study;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(err) => {
            let code = if err.use_stderr() { 2 } else { 0 };
            let _ = err.print();
            return ExitCode::from(code);
        }
    };
    install_tracing(cli.verbose, cli.quiet);
    match run(cli) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("horde: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// Messages go to stderr: warnings by default, errors only with `-q`, more with each `-v`;
/// `RUST_LOG` overrides.
fn install_tracing(verbose: u8, quiet: bool) {
    let level = match (quiet, verbose) {
        (true, _) => "error",
        (false, 0) => "warn",
        (false, 1) => "info",
        (false, 2) => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .without_time()
        .with_ansi(std::io::stderr().is_terminal())
        .init();
}

fn run(cli: Cli) -> Result<ExitCode> {
    let quiet = cli.quiet;
    match cli.command {
        Command::Run(args) => run_scenario(&args, quiet),
        Command::Check { scenario } => check(&scenario),
        Command::Replay(args) => replay(&args, quiet),
        Command::Eval { run_dir } => eval(&run_dir, quiet),
        Command::List { what } => list(what.as_deref()),
        Command::Render(args) => render(&args),
        Command::Bench(args) => bench(&args),
        Command::PlotChannels {
            log,
            from,
            seconds,
            out,
            scale,
        } => plot_channels(&log, from, seconds, out, scale == "legend"),
        Command::Study(StudyCommand::Gtd(args)) => study_gtd(&args, quiet),
        Command::Study(StudyCommand::Merge { dirs, out }) => study_merge(&dirs, out, quiet),
        Command::Twin(args) => twin(&args),
        Command::Reproduce(args) => reproduce(&args, quiet),
        Command::DemoLog { out, ticks, seed } => {
            std::fs::write(&out, scenario::demo::demo_log(ticks, seed))
                .with_context(|| format!("cannot write `{}`", out.display()))?;
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// The progress bar: ticks, ticks/s, simulated time and the running median error. Hidden when
/// stdout is not a terminal, and with `-q`.
struct Bar(ProgressBar);

impl Bar {
    fn new(quiet: bool) -> Self {
        if quiet || !std::io::stdout().is_terminal() {
            return Bar(ProgressBar::hidden());
        }
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} ticks {msg}",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        Bar(bar)
    }
}

impl Progress for Bar {
    fn start(&mut self, ticks: u64) {
        self.0.set_length(ticks);
    }

    fn update(&mut self, status: &ProgressStatus) {
        self.0.set_position(status.tick);
        let error = status
            .median_td_error
            .map_or("-".to_owned(), |e| format!("{e:.4}"));
        let rate = status.tick as f64 / status.wall_seconds.max(1e-9);
        self.0.set_message(format!(
            "{rate:.0}/s, sim {:.1} s, median |δ| {error}",
            status.simulated_seconds
        ));
    }

    fn finish(&mut self) {
        self.0.finish_and_clear();
    }
}

fn load(path: &Path, overrides: &Overrides) -> Result<Scenario> {
    Ok(scenario::parse(path, overrides)?)
}

fn check(path: &Path) -> Result<ExitCode> {
    let s = load(path, &Overrides::default())?;
    println!("{}", s.describe());
    Ok(ExitCode::SUCCESS)
}

fn run_scenario(args: &RunArgs, quiet: bool) -> Result<ExitCode> {
    let overrides = Overrides {
        seed: args.seed,
        ticks: args.ticks,
        replay_log: None,
    };
    let s = load(&args.scenario, &overrides)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&s.name));
    execute(&s, out, args.realtime, quiet)
}

fn replay(args: &ReplayArgs, quiet: bool) -> Result<ExitCode> {
    let overrides = Overrides {
        seed: args.seed,
        ticks: args.ticks,
        replay_log: Some(args.log.clone()),
    };
    let s = load(&args.scenario, &overrides)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(format!("{}-replay", s.name)));
    execute(&s, out, false, quiet)
}

fn execute(s: &Scenario, out: PathBuf, realtime: bool, quiet: bool) -> Result<ExitCode> {
    tracing::info!("{}", s.describe());
    let options = RunOptions { out, realtime };
    let mut bar = Bar::new(quiet);
    let outcome = scenario::run(s, &options, &mut bar)?;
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

fn show(v: Option<f64>) -> String {
    v.map_or("undefined".to_owned(), |v| format!("{v:.4}"))
}

/// Prints each declared check (unless `quiet`); exit code 1 when one failed.
fn report_checks(checks: &[scenario::report::CheckResult], quiet: bool) -> Result<ExitCode> {
    for c in checks.iter().filter(|_| !quiet) {
        let verdict = if c.passed { "passed" } else { "FAILED" };
        let value = c
            .value
            .map_or("undefined".to_owned(), |v| format!("{v:.4}"));
        println!("check {}: {value} against {} — {verdict}", c.check, c.limit);
    }
    if checks.iter().all(|c| c.passed) {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!("horde: a check failed");
        Ok(ExitCode::from(1))
    }
}

fn eval(run_dir: &Path, quiet: bool) -> Result<ExitCode> {
    let e = scenario::report::evaluate_run_dir(run_dir)?;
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

fn render(args: &RenderArgs) -> Result<ExitCode> {
    let views = args
        .view
        .iter()
        .map(|v| {
            scenario::ViewKind::parse(v)
                .with_context(|| format!("unknown view `{v}`: choose `top`, `chase` or `camera`"))
        })
        .collect::<Result<Vec<_>>>()?;
    let options = scenario::SnapshotOptions {
        at: args.at.clone(),
        views,
        width: args.width,
        height: args.height,
        trail: args.trail || args.demon.is_some(),
        demon: args.demon.clone(),
        out: args.out.clone(),
    };
    for path in scenario::snapshot(&args.source, &options)? {
        println!("{}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn list(what: Option<&str>) -> Result<ExitCode> {
    let (robots, presets, learners) = match what {
        None => (true, true, true),
        Some("robots") => (true, false, false),
        Some("presets") => (false, true, false),
        Some("learners") => (false, false, true),
        Some("critterbot") | Some("create") => {
            list_robot(what.expect("matched"));
            return Ok(ExitCode::SUCCESS);
        }
        Some("replay") => {
            println!(
                "replay: a recorded CSV log (a time column, one column per channel, optional \
                 `action` and `mu`); its channels are the log's columns, with the legend given in \
                 the scenario, read from a robot.json, or inferred from the readings"
            );
            return Ok(ExitCode::SUCCESS);
        }
        Some(other) => anyhow::bail!(
            "cannot list `{other}`: choose `robots`, `presets`, `learners`, or a robot \
             (`critterbot`, `create`, `replay`)"
        ),
    };
    if robots {
        println!("robots:");
        println!(
            "  {:<20} {} channels, {} actions (simulated)",
            "critterbot",
            critterbot_legend().len(),
            critterbot_actions().len()
        );
        println!(
            "  {:<20} {} channels, {} actions (simulated)",
            "create",
            create_legend().len(),
            create_actions().len()
        );
        println!(
            "  {:<20} the Create through its serial driver (`port` or `tcp`)",
            "create-serial"
        );
        println!("  {:<20} a recorded CSV log", "replay");
    }
    if presets {
        println!("feature presets:");
        for name in features::PRESETS {
            let spec = features::preset(name).expect("listed presets exist");
            // The presets read the Critterbot's channels; the sizes do not depend on the ranges.
            let channels: Vec<ChannelRange> = critterbot_legend()
                .names()
                .map(|c| ChannelRange::new(c, 0.0, 1.0))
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

fn list_robot(name: &str) {
    let (legend, actions) = match name {
        "critterbot" => (critterbot_legend(), critterbot_actions()),
        _ => (create_legend(), create_actions()),
    };
    println!(
        "{name}: {} channels, a sensor cycle of {} s",
        legend.len(),
        legend.cycle_seconds()
    );
    println!(
        "  {:<22} {:<6} {:>10} {:>10}  kind",
        "channel", "unit", "min", "max"
    );
    for c in legend.iter() {
        println!(
            "  {:<22} {:<6} {:>10} {:>10}  {}",
            c.name, c.unit, c.min, c.max, c.kind
        );
    }
    println!("actions:");
    for (i, a) in actions.names().iter().enumerate() {
        println!("  {i:<3} {a}");
    }
}

fn plot_channels(
    log: &Path,
    from: f64,
    seconds: f64,
    out: Option<PathBuf>,
    legend_scale: bool,
) -> Result<ExitCode> {
    use horde_twin::scenario::log::{LogData, ReadOptions};
    let data = match LogData::read(log, &ReadOptions::default()) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("horde: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let legend = legend_scale
        .then(|| log.parent())
        .flatten()
        .and_then(|dir| std::fs::read(dir.join("robot.json")).ok())
        .and_then(|bytes| serde_json::from_slice::<horde_twin::scenario::RobotFile>(&bytes).ok())
        .map(|f| f.legend);
    let out = out.unwrap_or_else(|| log.with_file_name("channels.png"));
    match horde_twin::scenario::plot::channels_plot(&data, legend.as_ref(), from, seconds, &out) {
        Ok(rows) => {
            println!("{}", out.display());
            tracing::info!("{rows} rows plotted");
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            eprintln!("horde: {e}");
            Ok(ExitCode::from(2))
        }
    }
}

fn bench(args: &BenchArgs) -> Result<ExitCode> {
    if let Some(which) = &args.worker {
        return bench_worker(which, args);
    }
    if args.render {
        let mut renderer = horde_twin::render::Renderer::new()?;
        println!("renderer on {}", renderer.adapter());
        for (label, camera, w, h) in [
            ("top-down snapshot", false, 640, 480),
            ("camera frame", true, 160, 120),
        ] {
            let fps = horde_twin::render::frames_per_second(
                &mut renderer,
                &horde_twin::sim::Pen::rlai().scene(),
                camera,
                w,
                h,
                args.seconds,
            )?;
            println!(
                "  {label:<18} {w:>4} × {h:<4} {fps:>8.1} frames/s ({:.2} ms a frame)",
                1e3 / fps
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let exe = std::env::current_exe()?;
    let run_worker = |workload: &str, implementation: &str, demons: usize| -> Result<Measurement> {
        let out = std::process::Command::new(&exe)
            .args(["bench", "--worker", &format!("{workload}/{implementation}")])
            .args([
                "--demons",
                &demons.to_string(),
                "--seconds",
                &args.seconds.to_string(),
            ])
            .output()?;
        anyhow::ensure!(
            out.status.success(),
            "the {implementation} measurement of {demons} {workload} demons failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        Ok(serde_json::from_slice(&out.stdout)?)
    };
    let gib = |m: &Measurement| {
        m.peak_rss_bytes.map_or("?".to_owned(), |b| {
            format!("{:.2} GiB", b as f64 / (1u64 << 30) as f64)
        })
    };
    let sections = [
        (
            "td",
            &args.demons,
            "nexting-shaped TD(λ): 6065 features, 457 active, λ = 0.9, γ ∈ {0, 0.8, 0.95, 0.9875}",
        ),
        (
            "gtd",
            &args.gtd_demons,
            "GTD(λ) + RUPEE_vec, 300 Gibbs target policies, γ ∈ {0, 0.5, 0.8, 0.95}, μ = 1/7",
        ),
        (
            "opm",
            &args.off_policy_many,
            "off-policy many (thesis §8.4.1; 2.2 ms for 749 demons): GTD(λ), 5 constant-action \
             policies × 49 sensors × γ ∈ {0, 0.5, 0.8}, RUPEE_vec on γ = 0.8, μ = 1/7",
        ),
        (
            "gtd-scalar",
            &args.gtd_scalar_demons,
            "GTD(λ) + RUPEE_scalar, 300 Gibbs target policies, γ ∈ {0, 0.5, 0.8, 0.95}, μ = 1/7",
        ),
    ];
    for (workload, sizes, title) in sections {
        // `--gtd-demons 0` (or an empty list) skips a section.
        let sizes: Vec<usize> = sizes.iter().copied().filter(|&d| d > 0).collect();
        if sizes.is_empty() {
            continue;
        }
        println!("{title}; {threads} threads");
        println!(
            "{:>7}  {:>9} {:>11} {:>9}  {:>8} {:>8} {:>8} {:>11} {:>9} {:>9}  {:>6}",
            "demons",
            "ref ms",
            "ref upd/s",
            "ref peak",
            "fast ms",
            "mean",
            "p99",
            "fast upd/s",
            "fast peak",
            "state",
            "ratio"
        );
        for &demons in &sizes {
            let reference = (demons <= args.reference_up_to)
                .then(|| run_worker(workload, "reference", demons))
                .transpose()?;
            let fast = run_worker(workload, "fast", demons)?;
            let (r_ms, r_ups, r_peak, ratio) = match &reference {
                Some(r) => (
                    format!("{:.2}", r.median_ms_per_tick),
                    format!("{:.3e}", r.demon_updates_per_second),
                    gib(r),
                    format!("{:.1}x", r.median_ms_per_tick / fast.median_ms_per_tick),
                ),
                None => ("-".into(), "-".into(), "-".into(), "-".into()),
            };
            let state = fast.state_bytes.map_or("?".to_owned(), |b| {
                format!("{:.2} GiB", b as f64 / (1u64 << 30) as f64)
            });
            println!(
                "{demons:>7}  {r_ms:>9} {r_ups:>11} {r_peak:>9}  {:>8.2} {:>8.2} {:>8.2} {:>11.3e} {:>9} {state:>9}  {ratio:>6}",
                fast.median_ms_per_tick,
                fast.mean_ms_per_tick,
                fast.p99_ms_per_tick,
                fast.demon_updates_per_second,
                gib(&fast),
            );
        }
    }
    println!(
        "(ms = median tick; ratio = reference median / fast median; peak = the measuring \
         process's peak resident memory; state = the fast path's allocated learning state. The \
         reference also scans every weight for finiteness each tick, about a sixth of its TD(λ) \
         memory traffic, and evaluates each demon's Gibbs policy itself.)"
    );
    let bandwidth = workload::memory_bandwidth(1 << 30, 2.0);
    println!(
        "memory bandwidth, random 256-byte rows read and written back over 1 GiB: {:.1} GB/s",
        bandwidth / 1e9
    );
    if let Some(&most) = args.demons.iter().filter(|&&d| d > 0).max() {
        let bytes = 2.0 * 457.0 * 4.0 * most as f64;
        println!(
            "a fast TD(λ) tick moves at least 2 × 457 × 4 bytes per demon (its active rows, read \
             and written back): {:.0} MB at {most} demons, {:.1} ms at that bandwidth",
            bytes / 1e6,
            bytes / bandwidth * 1e3
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Measures one configuration, `WORKLOAD/IMPLEMENTATION`, and prints it as JSON.
fn bench_worker(which: &str, args: &BenchArgs) -> Result<ExitCode> {
    let (workload, implementation) = which
        .split_once('/')
        .context("--worker takes WORKLOAD/IMPLEMENTATION")?;
    let workload = match workload {
        "td" => Workload::NextingTd,
        "gtd" => Workload::GibbsGtdRupee,
        "opm" => Workload::ConstantGtd,
        "gtd-scalar" => Workload::GibbsGtdRupeeScalar,
        other => anyhow::bail!("unknown workload `{other}`"),
    };
    let implementation = match implementation {
        "reference" => Implementation::Reference,
        "fast" => Implementation::Fast,
        other => anyhow::bail!("unknown implementation `{other}`"),
    };
    let demons = *args.demons.first().context("--worker needs --demons N")?;
    let (warmup, min_ticks, max_ticks) = match implementation {
        Implementation::Reference => (3, 5, 200),
        Implementation::Fast => (1000, 30, 5000),
    };
    let m = workload::measure(
        workload,
        implementation,
        demons,
        warmup,
        min_ticks,
        max_ticks,
        args.seconds,
    )?;
    println!("{}", serde_json::to_string(&m)?);
    Ok(ExitCode::SUCCESS)
}

/// The progress bar of a study's cells. Hidden when stdout is not a terminal, and with `-q`.
struct CellBar(ProgressBar);

impl CellBar {
    fn new(quiet: bool) -> Self {
        if quiet || !std::io::stdout().is_terminal() {
            return CellBar(ProgressBar::hidden());
        }
        let bar = ProgressBar::new(0);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} cells",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        CellBar(bar)
    }
}

impl study::SweepProgress for CellBar {
    fn start(&self, cells: usize) {
        self.0.set_length(cells as u64);
    }
    fn cell_done(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

fn study_gtd(args: &StudyGtdArgs, quiet: bool) -> Result<ExitCode> {
    let config = if args.quick {
        study::GtdStudyConfig::quick()
    } else {
        study::GtdStudyConfig::full()
    };
    let out = args.out.clone().unwrap_or_else(|| {
        let mut name = format!("study-gtd{}", if args.quick { "-quick" } else { "" });
        if !args.shard.is_whole() {
            name += &format!("-shard-{}-of-{}", args.shard.index(), args.shard.count());
        }
        PathBuf::from("runs").join(name)
    });
    let started = std::time::Instant::now();
    let summary = study::run_gtd(config, args.shard, &out, &CellBar::new(quiet))?;
    let seconds = started.elapsed().as_secs_f64();
    if !quiet {
        match summary {
            Some(s) => print!("{}", study::table(&s)),
            None => println!(
                "shard {} done; merge all {} shards with `horde study merge DIR...`",
                args.shard,
                args.shard.count()
            ),
        }
        println!(
            "{:.1} s on {} threads; wrote {}",
            seconds,
            rayon::current_num_threads(),
            out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn study_merge(dirs: &[PathBuf], out: Option<PathBuf>, quiet: bool) -> Result<ExitCode> {
    let out = out.unwrap_or_else(|| PathBuf::from("runs").join("study-gtd"));
    let summary = study::merge_gtd(dirs, &out)?;
    if !quiet {
        print!("{}", study::table(&summary));
        println!(
            "merged {} shard directories into {}",
            dirs.len(),
            out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// A boxed robot, for the virtual port.
struct Boxed(Box<dyn horde_twin::robot::Robot>);

impl horde_twin::robot::Robot for Boxed {
    fn legend(&self) -> &horde_twin::robot::Legend {
        self.0.legend()
    }
    fn actions(&self) -> &horde_twin::robot::ActionSet {
        self.0.actions()
    }
    fn step(
        &mut self,
        command: &horde_twin::robot::Command,
    ) -> Result<horde_twin::robot::Observation, horde_twin::robot::RobotError> {
        self.0.step(command)
    }
    fn observe(&mut self) -> Result<horde_twin::robot::Observation, horde_twin::robot::RobotError> {
        self.0.observe()
    }
    fn missed_cycles(&self) -> u64 {
        self.0.missed_cycles()
    }
}

/// `horde twin create --oi-pty | --oi-tcp ADDR`.
fn twin(args: &cli::TwinArgs) -> Result<ExitCode> {
    use horde_twin::drivers::{KinematicCreate, VirtualCreate, VirtualCreateOptions};
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    if args.robot != "create" {
        bail!(
            "`horde twin {}`: only `create` is served (the Critterbot's wire protocol is not \
             implemented; see the `drivers::critterbot` docs)",
            args.robot
        );
    }
    if !horde_twin::oi::BaudRate::ALL
        .iter()
        .any(|b| b.bits_per_second() == args.baud)
    {
        bail!("--baud {} is not a rate of the Open Interface", args.baud);
    }
    let robot: Boxed = match args.model.as_str() {
        "kinematic" => Boxed(Box::new(KinematicCreate::in_small_pen())),
        "sim" => Boxed(Box::new(
            horde_twin::sim::SimCreate::in_rlai_pen(horde_twin::sim::SimConfig::create(args.seed))
                .context("cannot build the simulated Create")?,
        )),
        other => bail!("--model {other}: allowed `kinematic`, `sim`"),
    };
    let options = VirtualCreateOptions {
        baud: args.baud,
        wait_after_hangup: args.oi_pty,
        ..VirtualCreateOptions::default()
    };
    let mut twin = VirtualCreate::new(robot, options)?;
    let stop = Arc::new(AtomicBool::new(false));
    if let Some(seconds) = args.seconds {
        if !(seconds.is_finite() && seconds > 0.0) {
            bail!("--seconds {seconds}: it must be a positive number");
        }
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs_f64(seconds));
            stop.store(true, Ordering::SeqCst);
        });
    }
    let mut out = std::io::stdout();
    if args.oi_pty {
        let (mut master, slave) =
            serialport::TTYPort::pair().context("cannot open a pseudo-terminal")?;
        let path =
            serialport::SerialPort::name(&slave).context("the pseudo-terminal has no path")?;
        // The client opens the path itself; until it does, the twin waits.
        drop(slave);
        writeln!(out, "{path}")?;
        out.flush()?;
        tracing::info!("serving the virtual Create on {path} at {} baud", args.baud);
        twin.serve(&mut master, &stop)?;
    } else {
        let spec = args.oi_tcp.as_deref().unwrap_or_default();
        let addr = if spec.contains(':') {
            spec.to_owned()
        } else {
            format!("127.0.0.1:{spec}")
        };
        let listener = std::net::TcpListener::bind(&addr)
            .with_context(|| format!("cannot listen on {addr}"))?;
        writeln!(out, "{}", listener.local_addr()?)?;
        out.flush()?;
        twin.serve_listener(&listener, &stop)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `horde reproduce`: runs each experiment as its row's command (this binary, so that the row's
/// command is exactly what ran), then fills the table from each run's `summary.json`.
fn reproduce(args: &ReproduceArgs, quiet: bool) -> Result<ExitCode> {
    use horde_twin::reproduce::{Row, Table, fill, markdown};
    let table = Table::from_file(&args.table)?;
    let suffix = if args.quick { "-quick" } else { "" };
    let runs = args
        .runs
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/reproduce{suffix}")));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("REPRODUCTION{suffix}.md")));
    let known: Vec<String> = table.experiment.iter().map(|e| e.dir_name()).collect();
    for name in &args.only {
        if !known.contains(name) {
            bail!(
                "`--only {name}`: no such experiment in `{}`; allowed: {}",
                args.table.display(),
                known.join(", ")
            );
        }
    }
    let exe = std::env::current_exe().context("cannot find this program to run experiments")?;
    let markdown_dir = out.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut rows = Vec::new();
    let mut failed_checks = Vec::new();
    for e in &table.experiment {
        // A row that reads another row's run (`from`) runs nothing itself.
        let owner = e
            .from
            .as_ref()
            .and_then(|f| table.experiment.iter().find(|o| &o.dir_name() == f));
        let dir = runs.join(owner.unwrap_or(e).dir_name());
        let arguments = owner.unwrap_or(e).arguments(args.quick, &dir);
        let command = format!("horde {}", arguments.join(" "));
        let selected =
            owner.is_none() && (args.only.is_empty() || args.only.contains(&e.dir_name()));
        let timing = dir.join("reproduce.json");
        if selected && !args.no_run {
            if dir.exists() {
                std::fs::remove_dir_all(&dir)
                    .with_context(|| format!("cannot clear `{}`", dir.display()))?;
            }
            if let Some(parent) = dir.parent() {
                std::fs::create_dir_all(parent)
                    .with_context(|| format!("cannot create `{}`", parent.display()))?;
            }
            if !quiet {
                eprintln!("== {}: {command}", e.name);
            }
            let started = std::time::Instant::now();
            let mut child = std::process::Command::new(&exe);
            child.args(&arguments);
            if quiet {
                child.arg("-q");
            }
            let status = child
                .status()
                .with_context(|| format!("cannot start `{command}`"))?;
            let seconds = started.elapsed().as_secs_f64();
            match status.code() {
                Some(0) => {}
                Some(1) => failed_checks.push(e.name.clone()),
                _ => bail!("experiment `{}`: `{command}` failed ({status})", e.name),
            }
            std::fs::write(
                &timing,
                serde_json::to_string_pretty(&serde_json::json!({
                    "command": command,
                    "wall_seconds": seconds,
                    "exit_code": status.code(),
                }))?,
            )?;
        }
        let summary_path = dir.join("summary.json");
        let Ok(text) = std::fs::read_to_string(&summary_path) else {
            if args.partial {
                rows.push(Row {
                    experiment: e.clone(),
                    twin: format!(
                        "not run yet (`horde reproduce --only {}`{})",
                        owner.unwrap_or(e).dir_name(),
                        if args.quick { " --quick" } else { "" }
                    ),
                    plot: None,
                    command,
                    wall_seconds: f64::NAN,
                });
                continue;
            }
            bail!(
                "experiment `{}`: no `{}`: run it (`horde reproduce --only {}`{})",
                e.name,
                summary_path.display(),
                e.dir_name(),
                if args.quick { " --quick" } else { "" }
            );
        };
        let summary: serde_json::Value = serde_json::from_str(&text)
            .with_context(|| format!("`{}` is not JSON", summary_path.display()))?;
        let timing: serde_json::Value = std::fs::read_to_string(&timing)
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        let mut twin = fill(&e.name, &e.twin, &summary)?;
        if summary["passed"] == serde_json::Value::Bool(false) {
            let failed: Vec<&str> = summary["checks"]
                .as_array()
                .into_iter()
                .flatten()
                .filter(|c| c["passed"] == serde_json::Value::Bool(false))
                .filter_map(|c| c["check"].as_str())
                .collect();
            twin.push_str(&format!(
                " — **the run failed its check{} {}**",
                if failed.len() == 1 { "" } else { "s" },
                failed.join(", ")
            ));
        }
        let plot = match &e.plot {
            None => None,
            Some(p) => {
                let path = dir.join(p);
                if !path.exists() {
                    bail!(
                        "experiment `{}`: its run wrote no `{}`",
                        e.name,
                        path.display()
                    );
                }
                // The plot is copied beside the Markdown, so that the table and its pictures
                // can be committed together (run directories are not).
                let folder = format!("reproduction{suffix}");
                let name = format!(
                    "{}-{}",
                    e.dir_name(),
                    path.file_name()
                        .map_or_else(|| "plot.png".into(), |f| f.to_string_lossy().into_owned(),)
                );
                let copy_dir = markdown_dir.join(&folder);
                std::fs::create_dir_all(&copy_dir)
                    .with_context(|| format!("cannot create `{}`", copy_dir.display()))?;
                std::fs::copy(&path, copy_dir.join(&name))
                    .with_context(|| format!("cannot copy `{}`", path.display()))?;
                Some(PathBuf::from(folder).join(name))
            }
        };
        rows.push(Row {
            experiment: e.clone(),
            twin,
            plot,
            command: timing["command"].as_str().unwrap_or(&command).to_owned(),
            wall_seconds: timing["wall_seconds"].as_f64().unwrap_or(f64::NAN),
        });
    }
    let md = markdown(&table, &rows, args.quick);
    std::fs::write(&out, md).with_context(|| format!("cannot write `{}`", out.display()))?;
    println!("wrote {} ({} experiments)", out.display(), rows.len());
    if failed_checks.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "horde: these experiments ran but failed a check they declare: {}",
            failed_checks.join(", ")
        );
        Ok(ExitCode::from(1))
    }
}
