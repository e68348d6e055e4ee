//! `horde render SOURCE --at TICKS`: pictures of a simulated run (a run directory re-simulated
//! with its logged actions, or a scenario file with its behaviour) at given ticks.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use horde_twin::scenario::{self, SnapshotOptions, ViewKind};

use super::choice::choice;

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// A run's output directory, or a scenario file (TOML) with a simulated robot.
    pub source: PathBuf,
    /// The ticks to draw, comma-separated (tick t shows the robot as it observed S_t).
    #[arg(long, value_delimiter = ',', required = true)]
    pub at: Vec<u64>,
    /// The views, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "top", value_parser = choice::<View>("view"))]
    pub view: Vec<View>,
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

/// A view to draw, as the command line spells it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum View {
    /// The whole pen from above.
    Top,
    /// Behind and above the robot.
    Chase,
    /// The robot's front camera.
    Camera,
}

impl From<View> for ViewKind {
    fn from(view: View) -> Self {
        match view {
            View::Top => ViewKind::Top,
            View::Chase => ViewKind::Chase,
            View::Camera => ViewKind::Camera,
        }
    }
}

pub fn run(args: &RenderArgs) -> Result<ExitCode> {
    let options = SnapshotOptions {
        at: args.at.clone(),
        views: args.view.iter().map(|&v| v.into()).collect(),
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
