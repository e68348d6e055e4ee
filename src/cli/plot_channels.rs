//! `horde plot-channels LOG`: every channel of a log over a stretch of time (thesis Fig. 3.6),
//! drawn into a PNG by [`channels_plot`].

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use horde_twin::scenario::RobotFile;
use horde_twin::scenario::log::{LogData, ReadOptions};
use horde_twin::scenario::plot::channels_plot;

use super::choice::choice;

#[derive(Debug, clap::Args)]
pub struct PlotChannelsArgs {
    /// A run's `log.csv` (its `robot.json` beside it gives each channel's range), or any CSV
    /// with a `time` column.
    pub log: PathBuf,
    /// Start of the stretch, simulated seconds.
    #[arg(long, default_value_t = 0.0)]
    pub from: f64,
    /// Length of the stretch, seconds.
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// The PNG to write (default `channels.png` beside the log).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// What each channel's curve is scaled to.
    #[arg(long, default_value = "window", value_parser = choice::<Scale>("scale"))]
    pub scale: Scale,
}

/// What each channel's curve is scaled to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Scale {
    /// Its own window of readings, so that its variation shows.
    Window,
    /// Its legend range (`robot.json` beside the log); readings off the scale are clipped.
    Legend,
}

pub fn run(args: &PlotChannelsArgs) -> Result<ExitCode> {
    // Both errors already carry their cause in their message: printed without the chain.
    let data = LogData::read(&args.log, &ReadOptions::default())
        .map_err(|e| anyhow::Error::msg(e.to_string()))?;
    let legend = (args.scale == Scale::Legend)
        .then(|| args.log.parent())
        .flatten()
        .and_then(|dir| std::fs::read(dir.join("robot.json")).ok())
        .and_then(|bytes| serde_json::from_slice::<RobotFile>(&bytes).ok())
        .map(|f| f.legend);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.log.with_file_name("channels.png"));
    let rows = channels_plot(&data, legend.as_ref(), args.from, args.seconds, &out)
        .map_err(|e| anyhow::Error::msg(e.to_string()))?;
    println!("{}", out.display());
    tracing::info!("{rows} rows plotted");
    Ok(ExitCode::SUCCESS)
}
