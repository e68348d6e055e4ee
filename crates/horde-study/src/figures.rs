//! The study's PNG figures: Fig. 7.4 (chain learning curves of the four `h` variants), Fig. 7.6
//! (Baird learning curves, log-scaled steps and RMSPBE) and Fig. 7.7 (heat maps of the mean
//! RMSPBE over α × η, one per λ).
//!
//! As in the scenario plots, lines and cells are drawn by plotters (built without fonts) into an
//! RGB buffer and the text by `embedded-graphics`' built-in bitmap fonts; `image` encodes the
//! PNG. Nothing reads a system font, so a figure is the same bytes on every machine.

use std::path::Path;

use embedded_graphics::text::{Alignment, Baseline};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::StudyError;
use super::report::{Curve, HeatMap};
use horde_scenario::plot::{
    DrawResult, Font, Label, Picture, chart_on, draw_axes, draw_legend_line, label, name_axes,
    tick_text,
};
use horde_scenario::report::nice_ticks;

const PALETTE: [RGBColor; 5] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];

/// Writes `picture` to `path`, its labels spelled in the built-in fonts' letters.
fn save(mut picture: Picture, path: &Path) -> Result<(), StudyError> {
    for l in &mut picture.labels {
        l.text = ascii(&l.text);
    }
    picture.save(path).map_err(|e| draw_error(path, e))
}

/// The text with the Greek letters and signs the built-in fonts lack spelled out.
fn ascii(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            'α' => out.push_str("alpha"),
            'η' => out.push_str("eta"),
            'λ' => out.push_str("lambda"),
            'μ' => out.push_str("mu"),
            'π' => out.push_str("pi"),
            'γ' => out.push_str("gamma"),
            '₀' => out.push('0'),
            '×' => out.push('x'),
            '–' | '−' => out.push('-'),
            c if c.is_ascii() => out.push(c),
            _ => out.push('?'),
        }
    }
    out
}

fn draw_error(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Draw {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

/// Three significant digits at most, for the heat maps' narrow columns.
fn short(v: f64) -> String {
    if v >= 10.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

/// One panel of learning curves. With `log_x` / `log_y` the axis is `log10` of the value and
/// its ticks are powers of ten; points that cannot be shown (non-positive on a log axis, or a
/// diverged `None`) are drawn at the top edge (for `None`) or skipped.
struct LinePanel<'a> {
    title: String,
    x_label: &'a str,
    y_label: &'a str,
    curves: &'a [Curve],
    log_x: bool,
    log_y: bool,
    /// Curves drawn wider, to show under a later curve that coincides with them.
    wide: &'a [usize],
}

const PANEL_WIDTH: u32 = 960;

impl LinePanel<'_> {
    fn fx(&self, x: f64) -> f64 {
        if self.log_x { x.log10() } else { x }
    }

    fn fy(&self, y: f64) -> f64 {
        if self.log_y { y.log10() } else { y }
    }

    /// Whether a value can be shown on the y axis.
    fn shown(&self, y: f64) -> bool {
        y.is_finite() && !(self.log_y && y <= 0.0)
    }

    /// The x and y ranges of the panel's chart.
    fn axes(&self) -> ((f64, f64), (f64, f64)) {
        let xs = self
            .curves
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .filter(|&x| !(self.log_x && x <= 0.0))
            .map(|x| self.fx(x));
        let (x_min, x_max) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
        let ys = self
            .curves
            .iter()
            .flat_map(|c| c.points.iter().filter_map(|p| p.1))
            .filter(|&y| self.shown(y))
            .map(|y| self.fy(y));
        let (mut y_min, mut y_max) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
            (lo.min(y), hi.max(y))
        });
        let (x_min, x_max) = if x_min < x_max {
            (x_min, x_max)
        } else {
            (0.0, 1.0)
        };
        if y_min >= y_max {
            (y_min, y_max) = (0.0, 1.0);
        }
        if self.log_y {
            // Whole decades, at most ten of them up from the lowest value: above that, a curve
            // has diverged and runs along the top edge.
            y_min = y_min.floor();
            y_max = y_max.ceil().min(y_min + 10.0);
        } else {
            y_min = y_min.min(0.0);
            y_max *= 1.05;
        }
        ((x_min, x_max), (y_min, y_max))
    }

    /// A curve's points as drawn: a diverged point at the top edge, those that cannot be shown
    /// left out.
    fn drawn(&self, c: &Curve, (y_min, y_max): (f64, f64)) -> Vec<(f64, f64)> {
        c.points
            .iter()
            .filter(|p| !(self.log_x && p.0 <= 0.0))
            .filter_map(|&(x, y)| match y {
                // A diverged point is drawn at the top edge.
                None => Some((self.fx(x), y_max)),
                Some(y) if y.is_infinite() => Some((self.fx(x), y_max)),
                Some(y) if self.shown(y) => Some((self.fx(x), self.fy(y).clamp(y_min, y_max))),
                Some(_) => None,
            })
            .collect()
    }
}

/// An axis's ticks with their labels: powers of ten on a log axis (the values are `log10`).
fn axis_ticks(lo: f64, hi: f64, log: bool, n: usize) -> Vec<(f64, String)> {
    if log {
        (lo.ceil() as i32..=hi.floor() as i32)
            .map(|e| (f64::from(e), format!("1e{e}")))
            .collect()
    } else {
        nice_ticks(lo, hi, n)
            .into_iter()
            .map(|v| (v, tick_text(v, 0)))
            .collect()
    }
}

fn draw_line_panels(
    panels: &[LinePanel<'_>],
    panel_height: u32,
    path: &Path,
) -> Result<(), StudyError> {
    let height = panel_height * panels.len() as u32;
    let mut picture = Picture::new(PANEL_WIDTH, height);
    {
        let (root, labels) = picture.area();
        root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
        let areas = root.split_evenly((panels.len(), 1));
        for (k, (panel, area)) in panels.iter().zip(&areas).enumerate() {
            let y0 = (k as u32 * panel_height) as i32;
            draw_line_panel(&root, area, panel, y0, labels).map_err(|e| draw_error(path, e))?;
        }
        root.present().map_err(|e| draw_error(path, e))?;
    }
    save(picture, path)
}

/// One panel of learning curves in `area`, `y0` px from the top of the picture `root`.
fn draw_line_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    area: &DrawingArea<DB, Shift>,
    panel: &LinePanel<'_>,
    y0: i32,
    labels: &mut Vec<Label>,
) -> DrawResult<(), DB> {
    let ((x_min, x_max), (y_min, y_max)) = panel.axes();
    let mut chart = chart_on(area, x_min..x_max, y_min..y_max)?;
    draw_axes(
        &mut chart,
        axis_ticks(x_min, x_max, panel.log_x, 8),
        axis_ticks(y_min, y_max, panel.log_y, 6),
        labels,
    )?;
    for (i, (c, color)) in panel.curves.iter().zip(PALETTE.iter().cycle()).enumerate() {
        let width = if panel.wide.contains(&i) { 6 } else { 2 };
        let points = panel.drawn(c, (y_min, y_max));
        chart.draw_series(LineSeries::new(points, color.stroke_width(width)))?;
    }
    let (right, top) = chart.backend_coord(&(x_max, y_max));
    for (i, (c, color)) in panel.curves.iter().zip(PALETTE.iter().cycle()).enumerate() {
        let at = (right - 420, top + 14 + 16 * i as i32);
        draw_legend_line(root, at, color.stroke_width(3), c.label.clone(), labels)?;
    }
    labels.push(Label {
        font: Font::Bold,
        ..label(
            ((PANEL_WIDTH / 2) as i32, y0 + 6),
            panel.title.clone(),
            Alignment::Center,
            Baseline::Top,
        )
    });
    name_axes(&chart, (panel.x_label, panel.y_label), 4, labels);
    Ok(())
}

/// Fig. 7.4: one panel per chain instance, RMSPBE against episodes.
pub fn fig_7_4(instances: &[(String, Vec<Curve>)], path: &Path) -> Result<(), StudyError> {
    let panels: Vec<LinePanel<'_>> = instances
        .iter()
        .map(|(title, curves)| LinePanel {
            title: format!("Fig. 7.4, chain {title}: GTD(λ) with four kinds of h"),
            x_label: "episode",
            y_label: "RMSPBE (mean over runs)",
            curves,
            log_x: false,
            log_y: false,
            // The MSPBE-tuned curve, which the α_h = 0 curve covers when α_h is tiny.
            wide: &[0],
        })
        .collect();
    draw_line_panels(&panels, 400, path)
}

/// Fig. 7.6: Baird learning curves, log steps, log RMSPBE; the curves of `wide` are drawn
/// wider (GTD(0) with `α_h = 0`, which off-policy TD(0) covers step for step).
pub fn fig_7_6(curves: &[Curve], wide: &[usize], path: &Path) -> Result<(), StudyError> {
    draw_line_panels(
        &[LinePanel {
            title:
                "Fig. 7.6, Baird's counterexample: RMSPBE of each step (top edge: off the scale)"
                    .into(),
            x_label: "step",
            y_label: "RMSPBE (mean over runs)",
            curves,
            log_x: true,
            log_y: true,
            wide,
        }],
        540,
        path,
    )
}

/// The heat maps' colour for `t ∈ [0, 1]` (0: low RMSPBE): black, dark red, red, orange,
/// yellow, pale yellow, as the thesis's "dark red (near black) regions correspond to low
/// RMSPBE, and lighter colors indicate large RMSPBE".
fn heat(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 6] = [
        (0.0, [10.0, 0.0, 0.0]),
        (0.2, [120.0, 0.0, 0.0]),
        (0.45, [220.0, 30.0, 10.0]),
        (0.7, [250.0, 150.0, 20.0]),
        (0.9, [255.0, 230.0, 90.0]),
        (1.0, [255.0, 250.0, 200.0]),
    ];
    let t = t.clamp(0.0, 1.0);
    let k = STOPS
        .iter()
        .rposition(|s| s.0 <= t)
        .unwrap_or(0)
        .min(STOPS.len() - 2);
    let (t0, c0) = STOPS[k];
    let (t1, c1) = STOPS[k + 1];
    let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
    let mix = |i: usize| (c0[i] + u * (c1[i] - c0[i])).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// Fig. 7.7: one heat map per λ, α down the rows (largest on top), η across. The colour is
/// `log10` of the mean RMSPBE between the lowest value of all maps and 100 × the initial
/// RMSPBE; white: a run diverged or the mean is above that.
pub fn fig_7_7(maps: &[HeatMap], path: &Path) -> Result<(), StudyError> {
    let (map_w, map_h) = (300i32, 400i32);
    let (left, top, gap) = (110i32, 70i32, 40i32);
    let width = (left + maps.len() as i32 * (map_w + gap) + 60) as u32;
    let height = (top + map_h + 110) as u32;
    let mut picture = Picture::new(width, height);
    let lo = maps
        .iter()
        .flat_map(|m| m.values.iter().flatten().flatten().copied())
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min)
        .log10();
    let initial = maps.first().map_or(1.0, |m| m.initial_rmspbe);
    let hi = (100.0 * initial).log10();
    let lo = if lo.is_finite() && lo < hi {
        lo
    } else {
        hi - 1.0
    };
    {
        let (root, labels) = picture.area();
        root.fill(&WHITE).map_err(|e| draw_error(path, e))?;
        for (m, map) in maps.iter().enumerate() {
            let x0 = left + m as i32 * (map_w + gap);
            let rows = map.alphas.len().max(1) as i32;
            let cols = map.etas.len().max(1) as i32;
            // Rows in order of decreasing α from the top.
            let mut order: Vec<usize> = (0..map.alphas.len()).collect();
            order.sort_by(|&a, &b| map.alphas[b].total_cmp(&map.alphas[a]));
            for (r, &i) in order.iter().enumerate() {
                for j in 0..map.etas.len() {
                    let (cx0, cy0) = (x0 + j as i32 * map_w / cols, top + r as i32 * map_h / rows);
                    let (cx1, cy1) = (
                        x0 + (j as i32 + 1) * map_w / cols,
                        top + (r as i32 + 1) * map_h / rows,
                    );
                    let color = match map.values[i][j] {
                        Some(v) if v > 0.0 && v.log10() <= hi => heat((v.log10() - lo) / (hi - lo)),
                        Some(v) if v <= 0.0 => heat(0.0),
                        _ => WHITE,
                    };
                    root.draw(&Rectangle::new([(cx0, cy0), (cx1, cy1)], color.filled()))
                        .map_err(|e| draw_error(path, e))?;
                }
                if r % 2 == 0 || rows <= 10 {
                    labels.push(Label {
                        font: Font::Small,
                        ..label(
                            (x0 - 4, top + r as i32 * map_h / rows + map_h / rows / 2),
                            format!("{:.1e}", map.alphas[i]),
                            Alignment::Right,
                            Baseline::Middle,
                        )
                    });
                }
            }
            for j in 0..map.etas.len() {
                if j % 2 == 0 || cols <= 8 {
                    labels.push(Label {
                        font: Font::Small,
                        ..label(
                            (
                                x0 + j as i32 * map_w / cols + map_w / cols / 2,
                                top + map_h + 4,
                            ),
                            short(map.etas[j]),
                            Alignment::Center,
                            Baseline::Top,
                        )
                    });
                }
            }
            root.draw(&Rectangle::new(
                [(x0, top), (x0 + map_w, top + map_h)],
                BLACK.stroke_width(1),
            ))
            .map_err(|e| draw_error(path, e))?;
            labels.push(Label {
                font: Font::Bold,
                ..label(
                    (x0 + map_w / 2, top - 28),
                    format!("GTD(λ = {})", map.lambda),
                    Alignment::Center,
                    Baseline::Bottom,
                )
            });
            labels.push(label(
                (x0 + map_w / 2, top + map_h + 20),
                "η = α_h / α",
                Alignment::Center,
                Baseline::Top,
            ));
        }
        labels.push(label((8, top - 14), "α", Alignment::Left, Baseline::Bottom));
        // The colour bar.
        let bar_y = top + map_h + 58;
        let bar_x0 = left;
        let bar_w = (maps.len() as i32 * (map_w + gap) - gap).max(200);
        for p in 0..bar_w {
            let t = p as f64 / bar_w as f64;
            root.draw(&Rectangle::new(
                [(bar_x0 + p, bar_y), (bar_x0 + p + 1, bar_y + 16)],
                heat(t).filled(),
            ))
            .map_err(|e| draw_error(path, e))?;
        }
        root.present().map_err(|e| draw_error(path, e))?;
        labels.push(label(
            (bar_x0, bar_y + 20),
            format!("{:.1e}", 10f64.powf(lo)),
            Alignment::Left,
            Baseline::Top,
        ));
        labels.push(label(
            (bar_x0 + bar_w, bar_y + 20),
            format!("{:.1e}; white: a run diverged or above", 10f64.powf(hi)),
            Alignment::Right,
            Baseline::Top,
        ));
        labels.push(label(
            (bar_x0 + bar_w / 2, bar_y - 4),
            "mean RMSPBE over the steps (log colour scale)",
            Alignment::Center,
            Baseline::Bottom,
        ));
    }
    picture.labels.push(Label {
        font: Font::Bold,
        ..label(
            (width as i32 / 2, 8),
            "Fig. 7.7, Baird's counterexample: mean RMSPBE of GTD(λ)",
            Alignment::Center,
            Baseline::Top,
        )
    });
    save(picture, path)
}
