//! PNG plots of a run: `nmse.png`, the learning curves (the median demon's NMSE over time, with
//! a few demons beside it, as thesis Fig. 5.6), and `predictions.png`, predictions against the
//! returns computed afterwards for the first evaluated demons (as thesis Fig. 5.7).
//!
//! **Fonts.** The lines and grids are drawn by plotters into an RGB buffer, with plotters built
//! without its `ttf` feature (which would need the system's fontconfig and fonts through
//! font-kit). The text is drawn with the bitmap fonts built into `embedded-graphics`, onto the
//! same buffer, and the PNG is encoded by `image`: nothing here reads or needs a system font, so
//! the plots look the same on every machine.
//!
//! `picture` holds what every plot is drawn with (and the study's figures too): the buffer and
//! its labels, a panel's chart, grid and legend lines. `panel` draws panels of curves (the run's,
//! the measures', the monitors' plots), `channels` a log's channels (thesis Fig. 3.6).

mod channels;
mod panel;
mod picture;

use std::path::Path;

use plotters::prelude::*;

use super::config::Scenario;
use super::error::RunError;
use super::report::{Evaluation, Series, evaluate_with};
use horde_core::eval;

pub use self::channels::channels_plot;
pub(crate) use self::panel::{Curve, Panel, draw};
pub use self::picture::{
    Chart, DrawResult, Font, Label, Picture, chart_on, draw_axes, draw_legend_line, label,
    name_axes, tick_text,
};

const WIDTH: u32 = 960;
const HEIGHT: u32 = 540;

/// The colours of the individual demons' curves.
pub(crate) const PALETTE: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
];

/// How many windows the plotted learning curves have (more than the summary's checkpoints).
const PLOT_WINDOWS: usize = 40;

/// How many ticks of predictions against returns are drawn.
const PREDICTION_TICKS: usize = 600;

/// Writes `nmse.png` and `predictions.png` into `out`.
pub fn write_plots(
    evaluation: &Evaluation,
    series: &[Series],
    scenario: &Scenario,
    out: &Path,
) -> Result<(), RunError> {
    if series.is_empty() || evaluation.checkpoints.is_empty() {
        return Ok(());
    }
    let ticks = series[0].v.len() as u64;
    let windows = PLOT_WINDOWS.max(scenario.record.checkpoints);
    let fine = evaluate_with(scenario, series, ticks, scenario.control_period, windows);
    nmse_plot(&fine, &out.join("nmse.png"), &scenario.name)?;
    predictions_plot(series, scenario, &out.join("predictions.png"))
}

fn draw_error(e: impl std::fmt::Display) -> RunError {
    RunError::Plot {
        message: e.to_string(),
    }
}

fn write_error(path: &Path, e: image::ImageError) -> RunError {
    RunError::Write {
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
    }
}

fn nmse_plot(fine: &Evaluation, path: &Path, name: &str) -> Result<(), RunError> {
    let median: Vec<(f64, f64)> = fine
        .checkpoints
        .iter()
        .filter_map(|c| c.median_nmse.map(|m| (c.seconds, m)))
        .collect();
    let mut curves = vec![Curve {
        points: median,
        color: BLACK,
        width: 3,
        label: "median over demons".into(),
    }];
    for (d, color) in fine.demons.iter().zip(PALETTE) {
        curves.push(Curve {
            points: fine
                .checkpoints
                .iter()
                .zip(&d.curve)
                .filter_map(|(c, v)| v.map(|v| (c.seconds, v)))
                .collect(),
            color,
            width: 1,
            label: d.name.clone(),
        });
    }
    // NMSE above 1.5 is worse than predicting the mean: the axis stops there.
    let top = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .fold(0.0_f64, f64::max)
        .clamp(0.1, 1.5);
    draw(
        &[Panel {
            title: format!("{name}: NMSE of each window (fraction of variance not explained)"),
            x_label: "time (s)",
            y_label: "NMSE",
            curves,
            y_range: (0.0, top * 1.05),
            x_from_zero: true,
            x_range: None,
        }],
        path,
    )
}

fn predictions_plot(series: &[Series], scenario: &Scenario, path: &Path) -> Result<(), RunError> {
    let mut panels = Vec::new();
    for s in series.iter().take(2) {
        let gammas = s.gammas();
        let g = eval::returns(&s.z, &gammas);
        let scored = eval::reliable_len(&gammas, super::report::RETURN_TOLERANCE).min(s.v.len());
        let start = scored.saturating_sub(PREDICTION_TICKS);
        let t = |k: usize| k as f64 * scenario.control_period;
        let v: Vec<(f64, f64)> = (start..scored)
            .filter(|&k| s.v[k].is_finite())
            .map(|k| (t(k), s.v[k]))
            .collect();
        let r: Vec<(f64, f64)> = (start..scored).map(|k| (t(k), g[k])).collect();
        let (lo, hi) = v
            .iter()
            .chain(&r)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.1), hi.max(p.1))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            continue;
        }
        let pad = ((hi - lo) * 0.05).max(1e-9);
        panels.push(Panel {
            title: format!(
                "{}: prediction against the return computed afterwards",
                scenario.demons[s.demon].name
            ),
            x_label: "time (s)",
            y_label: "value",
            curves: vec![
                Curve {
                    points: r,
                    color: BLACK,
                    width: 2,
                    label: "return G".into(),
                },
                Curve {
                    points: v,
                    color: PALETTE[0],
                    width: 2,
                    label: "prediction V".into(),
                },
            ],
            y_range: (lo - pad, hi + pad),
            x_from_zero: false,
            x_range: None,
        });
    }
    if panels.is_empty() {
        return Ok(());
    }
    draw(&panels, path)
}

/// `best_static.png` (thesis Fig. 5.3): over the last minute of the scored run, a demon's
/// return, its learned prediction and the prediction of the best static weights.
pub(crate) fn best_static_plot(
    scenario: &Scenario,
    report: &super::report::BestStatic,
    v: &[f64],
    v_static: &[f64],
    g: &[f64],
    path: &Path,
) -> Result<(), RunError> {
    let scored = g.len();
    let span = ((60.0 / scenario.control_period) as usize).clamp(10, scored);
    let start = scored - span;
    let t = |k: usize| k as f64 * scenario.control_period;
    let series = |p: &[f64]| -> Vec<(f64, f64)> {
        (start..scored)
            .filter(|&k| p[k].is_finite())
            .map(|k| (t(k), p[k]))
            .collect()
    };
    let curves = vec![
        Curve {
            points: series(g),
            color: BLACK,
            width: 2,
            label: "return G (computed afterwards)".into(),
        },
        Curve {
            points: series(v),
            color: PALETTE[0],
            width: 2,
            label: "learned prediction V".into(),
        },
        Curve {
            points: series(v_static),
            color: PALETTE[1],
            width: 2,
            label: "best static weights".into(),
        },
    ];
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return Ok(());
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    let fmt = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.3}"));
    draw(
        &[Panel {
            title: format!(
                "{}: learned NMSE {} vs best static {} (last window)",
                report.demon,
                fmt(report.nmse_learned_last_window),
                fmt(report.nmse_static_last_window)
            ),
            x_label: "time (s)",
            y_label: "value",
            curves,
            y_range: (lo - pad, hi + pad),
            x_from_zero: false,
            x_range: None,
        }],
        path,
    )
}
