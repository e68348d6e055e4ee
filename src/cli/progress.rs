//! The progress bars: the library reports progress through its small traits
//! ([`Progress`] for a run, [`SweepProgress`] for a study's cells) and these draw them with
//! indicatif, hidden when stdout is not a terminal and with `-q`.

use std::io::IsTerminal;

use horde_twin::scenario::{Progress, ProgressStatus};
use horde_twin::study::SweepProgress;
use indicatif::{ProgressBar, ProgressStyle};

/// A bar drawn with `template` after the elapsed time and the bar itself, or a hidden one.
fn bar(quiet: bool, template: &str) -> ProgressBar {
    if quiet || !std::io::stdout().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} [{{elapsed_precise}}] {{bar:30}} {template}"
        ))
        .expect("a valid template")
        .progress_chars("=> "),
    );
    bar
}

/// A run's bar: ticks, ticks/s, simulated time and the running median error.
pub struct RunBar(ProgressBar);

impl RunBar {
    pub fn new(quiet: bool) -> Self {
        RunBar(bar(quiet, "{pos}/{len} ticks {msg}"))
    }
}

impl Progress for RunBar {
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

/// A study's bar: cells done of the shard's.
pub struct CellBar(ProgressBar);

impl CellBar {
    pub fn new(quiet: bool) -> Self {
        CellBar(bar(quiet, "{pos}/{len} cells"))
    }
}

impl SweepProgress for CellBar {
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
