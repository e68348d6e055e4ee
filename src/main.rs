//! `horde`: the command-line front of Horde twin.
//!
//! Exit codes: 0 success; 1 the command ran but a check it declares failed; 2 bad input.

use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};

use horde_twin::bench::{self as workload, Implementation, Measurement, Workload};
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
    /// Measure the reference and the fast Horde on nexting-shaped work, in the same run.
    ///
    /// Each measurement runs in its own process so that its peak memory is its own.
    Bench(BenchArgs),
}

#[derive(Debug, clap::Args)]
struct BenchArgs {
    /// Numbers of TD(λ) demons to measure, comma-separated.
    #[arg(long, value_delimiter = ',', default_values_t = [2160, 8000, 30000, 90000])]
    demons: Vec<usize>,
    /// Measure each configuration for at least this many seconds.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Numbers of GTD(λ) + RUPEE_vec demons on 300 Gibbs policies to measure, comma-separated
    /// (0 to skip).
    #[arg(long, value_delimiter = ',', default_values_t = [2500, 30000])]
    gtd_demons: Vec<usize>,
    /// Skip the reference above this many demons (it needs 100 kB per TD(λ) demon, 240 kB per
    /// GTD(λ) + RUPEE demon).
    #[arg(long, default_value_t = 90000)]
    reference_up_to: usize,
    /// Internal: measure one configuration and print it as JSON.
    #[arg(long, hide = true)]
    worker: Option<String>,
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
        Command::Bench(args) => bench(&args),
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

fn bench(args: &BenchArgs) -> Result<ExitCode> {
    if let Some(which) = &args.worker {
        return bench_worker(which, args);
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
