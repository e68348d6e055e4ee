//! `horde bench`: the reference and the fast Horde measured on the same nexting-shaped work,
//! each configuration in a process of its own, as a table; or the renderer's frame rates.

use std::process::ExitCode;

use anyhow::{Context, Result};
use horde_twin::bench::{self as workload, Configuration, Implementation, Measurement, Workload};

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
    /// Internal: measure one configuration, `WORKLOAD/IMPLEMENTATION` (with the first of
    /// `--demons`), and print it as JSON.
    #[arg(long, hide = true, value_parser = worker)]
    pub worker: Option<Worker>,
}

/// What a measuring process measures.
#[derive(Clone, Copy, Debug)]
pub struct Worker {
    workload: Workload,
    implementation: Implementation,
}

fn worker(text: &str) -> Result<Worker, String> {
    let (workload, implementation) = text
        .split_once('/')
        .ok_or("it takes WORKLOAD/IMPLEMENTATION")?;
    Ok(Worker {
        workload: Workload::from_name(workload)
            .ok_or_else(|| format!("unknown workload `{workload}`"))?,
        implementation: Implementation::from_name(implementation)
            .ok_or_else(|| format!("unknown implementation `{implementation}`"))?,
    })
}

pub fn run(args: &BenchArgs) -> Result<ExitCode> {
    if let Some(worker) = args.worker {
        let configuration = Configuration {
            workload: worker.workload,
            implementation: worker.implementation,
            demons: *args.demons.first().context("--worker needs --demons N")?,
            seconds: args.seconds,
        };
        println!("{}", serde_json::to_string(&configuration.measure()?)?);
        return Ok(ExitCode::SUCCESS);
    }
    if args.render {
        return render(args.seconds);
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let horde = std::env::current_exe()?;
    for workload in Workload::ALL {
        let sizes = match workload {
            Workload::NextingTd => &args.demons,
            Workload::GibbsGtdRupee => &args.gtd_demons,
            Workload::ConstantGtd => &args.off_policy_many,
            Workload::GibbsGtdRupeeScalar => &args.gtd_scalar_demons,
        };
        // `--gtd-demons 0` (or an empty list) skips a section.
        let sizes: Vec<usize> = sizes.iter().copied().filter(|&d| d > 0).collect();
        if sizes.is_empty() {
            continue;
        }
        println!("{}; {threads} threads", workload.title());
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
        for demons in sizes {
            let configuration = |implementation| Configuration {
                workload,
                implementation,
                demons,
                seconds: args.seconds,
            };
            let reference = (demons <= args.reference_up_to)
                .then(|| configuration(Implementation::Reference).measure_in_process(&horde))
                .transpose()?;
            let fast = configuration(Implementation::Fast).measure_in_process(&horde)?;
            print_row(demons, reference.as_ref(), &fast);
        }
    }
    print_bandwidth(&args.demons);
    Ok(ExitCode::SUCCESS)
}

/// Gibibytes with two decimals, or `?`.
fn gib(bytes: Option<u64>) -> String {
    bytes.map_or("?".to_owned(), |b| {
        format!("{:.2} GiB", b as f64 / (1u64 << 30) as f64)
    })
}

/// A row of the table: the reference (when measured), the fast path and their ratio.
fn print_row(demons: usize, reference: Option<&Measurement>, fast: &Measurement) {
    let (r_ms, r_ups, r_peak, ratio) = match reference {
        Some(r) => (
            format!("{:.2}", r.median_ms_per_tick),
            format!("{:.3e}", r.demon_updates_per_second),
            gib(r.peak_rss_bytes),
            format!("{:.1}x", r.median_ms_per_tick / fast.median_ms_per_tick),
        ),
        None => ("-".into(), "-".into(), "-".into(), "-".into()),
    };
    let state = gib(fast.state_bytes.map(|b| b as u64));
    println!(
        "{demons:>7}  {r_ms:>9} {r_ups:>11} {r_peak:>9}  {:>8.2} {:>8.2} {:>8.2} {:>11.3e} {:>9} {state:>9}  {ratio:>6}",
        fast.median_ms_per_tick,
        fast.mean_ms_per_tick,
        fast.p99_ms_per_tick,
        fast.demon_updates_per_second,
        gib(fast.peak_rss_bytes),
    );
}

/// The table's legend, the machine's memory bandwidth, and the least a fast TD(λ) tick of the
/// most `demons` must move.
fn print_bandwidth(demons: &[usize]) {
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
    if let Some(&most) = demons.iter().filter(|&&d| d > 0).max() {
        let bytes = 2.0 * 457.0 * 4.0 * most as f64;
        println!(
            "a fast TD(λ) tick moves at least 2 × 457 × 4 bytes per demon (its active rows, read \
             and written back): {:.0} MB at {most} demons, {:.1} ms at that bandwidth",
            bytes / 1e6,
            bytes / bandwidth * 1e3
        );
    }
}

/// `horde bench --render`: frames per second of the two kinds of picture.
fn render(seconds: f64) -> Result<ExitCode> {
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
            seconds,
        )?;
        println!(
            "  {label:<18} {w:>4} × {h:<4} {fps:>8.1} frames/s ({:.2} ms a frame)",
            1e3 / fps
        );
    }
    Ok(ExitCode::SUCCESS)
}
