//! `[[measures]]`: numbers about one demon, computed from a run once it is over, for the
//! experiments of thesis §6.1–6.2 (terminations, time-to-obstacle, time-to-stop, bump
//! imminence). Each measure reads the demon's predictions `V_t` and its returns `G_t`
//! (computed backwards from the recorded `Z_{t+1}` and `γ_{t+1}`, as the rest of the evaluation
//! does) on the ticks where an expression holds, and reports under its name in `summary.json`;
//! `[checks] measure_at_least` and `measure_at_most` judge any number it reports. Three kinds:
//!
//! - `nmse`: the demon's normalised mean squared error over the selected ticks (thesis Figs.
//!   6.1–6.3: "the predictions captured approximately 88 % of the variance");
//! - `condition`: the mean prediction (and return) where `when` holds against where `versus`
//!   holds (thesis Figs. 6.6–6.7: the bump prediction is high near the wall, low away from it);
//! - `segments`: the run cut at its world events (a floor change, a lamp switched off); in each
//!   segment the prediction and the return on the selected ticks early and late in the segment
//!   (thesis Fig. 6.5: the time-to-stop prediction re-adapts after each change of floor).
//!
//! The expressions read the observation `S_t`, plus `action.NAME` (1 when `A_t` is that action)
//! and, on a simulated robot, `truth.wall_ahead`: the ground-truth distance (m) from the robot's
//! centre to the pen's wall straight ahead. The learner never sees either; they only select the
//! ticks a measure looks at.
//!
//! Each measure also draws `NAME.png` in the run directory (a dot in the name becomes `-`).
//!
//! The table is resolved with the rest of the scenario (`config::measures`); here the
//! [`Recorder`] keeps what the measures read while the run goes, `scores` computes the `nmse`
//! and `condition` measures and `segments` the `segments` measures once it is over.

mod recorder;
mod scores;
mod segments;

use horde_core::Expression;
use horde_robot::{ActionSet, Legend};
use horde_sim::Pose2;

pub(crate) use self::recorder::Recorder;

/// The variable of the ground-truth distance to the wall ahead (simulated robots only).
pub const WALL_AHEAD: &str = "truth.wall_ahead";

/// The colour of the returns in the plots.
const GREY: plotters::style::RGBColor = plotters::style::RGBColor(120, 120, 120);

/// The prefix of the action indicators.
pub const ACTION_PREFIX: &str = "action.";

/// What a measure computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasureKind {
    Nmse,
    Condition,
    Segments,
}

impl MeasureKind {
    /// The numbers a measure of this kind reports, which `[checks]` may judge.
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            Self::Nmse => &[
                "nmse",
                "variance_explained",
                "nmse_second_half",
                "ticks",
                "mean_prediction",
                "mean_return",
            ],
            Self::Condition => &[
                "prediction_when",
                "prediction_versus",
                "return_when",
                "return_versus",
                "difference",
                "ticks_when",
                "ticks_versus",
            ],
            Self::Segments => &[
                "worst_late_level_error",
                "min_adaptation",
                "min_early_over_late_error",
                "segments_count",
            ],
        }
    }
}

/// One resolved `[[measures]]` entry.
#[derive(Clone, Debug)]
pub struct Measure {
    /// As written, e.g. `terminations.power`.
    pub name: String,
    pub kind: MeasureKind,
    /// The demon's index in the scenario.
    pub demon: usize,
    pub when: Option<Expression>,
    pub versus: Option<Expression>,
    pub early: f64,
    pub plot_seconds: f64,
}

/// A `[checks] measure_at_least` / `measure_at_most` entry.
#[derive(Clone, Debug)]
pub struct MeasureCheck {
    /// `MEASURE.FIELD`, as written.
    pub path: String,
    pub measure: usize,
    pub field: String,
    pub limit: f64,
    /// `measure_at_least` (else at most).
    pub at_least: bool,
}

/// The scenario's measures and the checks on them.
#[derive(Clone, Debug, Default)]
pub struct Measures {
    pub list: Vec<Measure>,
    pub checks: Vec<MeasureCheck>,
    /// The names the expressions read: the legend's channels, then the action indicators, then
    /// [`WALL_AHEAD`].
    pub(crate) variables: usize,
}

impl Measures {
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
}
/// The names the measures' expressions read, in the order the [`Recorder`] fills them: the
/// legend's channels, then the action indicators, then [`WALL_AHEAD`].
pub(crate) fn variable_names(legend: &Legend, actions: &ActionSet) -> Vec<String> {
    let mut names: Vec<String> = legend.names().map(str::to_owned).collect();
    names.extend(
        actions
            .names()
            .iter()
            .map(|a| format!("{ACTION_PREFIX}{a}")),
    );
    names.push(WALL_AHEAD.to_owned());
    names
}
/// The distance from `pose` along its heading to the edge of the floor `[0, w] × [0, h]`, m.
pub fn wall_ahead(pose: Pose2, size: [f64; 2]) -> f64 {
    let (s, c) = pose.theta.sin_cos();
    let mut best = f64::INFINITY;
    for (p, d, hi) in [(pose.x, c, size[0]), (pose.y, s, size[1])] {
        if d > 1e-12 {
            best = best.min((hi - p) / d);
        } else if d < -1e-12 {
            best = best.min(-p / d);
        }
    }
    best.max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wall_ahead_is_the_distance_to_the_floors_edge_along_the_heading() {
        let size = [2.0, 2.0];
        assert!((wall_ahead(Pose2::new(1.0, 0.5, 0.0), size) - 1.0).abs() < 1e-12);
        assert!((wall_ahead(Pose2::new(1.5, 0.5, std::f64::consts::PI), size) - 1.5).abs() < 1e-9);
        let diagonal = wall_ahead(Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_4), size);
        assert!((diagonal - 2f64.sqrt()).abs() < 1e-9);
        assert!(
            (wall_ahead(Pose2::new(1.0, 1.8, std::f64::consts::FRAC_PI_2), size) - 0.2).abs()
                < 1e-9
        );
    }
}
