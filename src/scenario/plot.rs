//! PNG plots of a run: `nmse.png`, the learning curves (the median demon's NMSE over time, with
//! a few demons beside it, as thesis Fig. 5.6), and `predictions.png`, predictions against the
//! returns computed afterwards for the first evaluated demons (as thesis Fig. 5.7).
//!
//! **Fonts.** The lines and grids are drawn by plotters into an RGB buffer, with plotters built
//! without its `ttf` feature (which would need the system's fontconfig and fonts through
//! font-kit). The text is drawn with the bitmap fonts built into `embedded-graphics`, onto the
//! same buffer, and the PNG is encoded by `image`: nothing here reads or needs a system font, so
//! the plots look the same on every machine.

use std::convert::Infallible;
use std::path::Path;

use embedded_graphics::Drawable;
use embedded_graphics::mono_font::MonoTextStyle;
use embedded_graphics::mono_font::ascii::{FONT_8X13, FONT_9X18_BOLD};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::{DrawTarget, OriginDimensions, Pixel, Point, Size};
use embedded_graphics::text::{Alignment, Baseline, Text, TextStyleBuilder};
use plotters::prelude::*;

use super::config::Scenario;
use super::error::RunError;
use super::report::{Evaluation, Series, evaluate_with, nice_ticks};
use crate::horde::eval;

const WIDTH: u32 = 960;
const HEIGHT: u32 = 540;

/// The colours of the individual demons' curves.
const PALETTE: [RGBColor; 4] = [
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

/// A line to draw: its points, colour, width and legend.
struct Curve {
    points: Vec<(f64, f64)>,
    color: RGBColor,
    width: u32,
    label: String,
}

/// Text placed after plotters is done with the buffer.
struct Label {
    at: (i32, i32),
    text: String,
    align: Alignment,
    baseline: Baseline,
    bold: bool,
}

fn label(at: (i32, i32), text: impl Into<String>, align: Alignment, baseline: Baseline) -> Label {
    Label {
        at,
        text: text.into(),
        align,
        baseline,
        bold: false,
    }
}

/// One panel: a title, axes with nice ticks, and curves.
struct Panel<'a> {
    title: String,
    x_label: &'a str,
    y_label: &'a str,
    curves: Vec<Curve>,
    y_range: (f64, f64),
    /// Start the x axis at 0 rather than at the first point.
    x_from_zero: bool,
}

fn draw_error(e: impl std::fmt::Display) -> RunError {
    RunError::Other(format!("cannot draw a plot: {e}"))
}

/// Draws the panels stacked vertically into one PNG.
fn draw(panels: &[Panel<'_>], path: &Path) -> Result<(), RunError> {
    let height = HEIGHT * panels.len() as u32;
    let mut buf = vec![255u8; (WIDTH * height * 3) as usize];
    let mut labels: Vec<Label> = Vec::new();
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (k, (panel, area)) in panels.iter().zip(&areas).enumerate() {
            let y0 = (k as u32 * HEIGHT) as i32;
            let x_max = panel
                .curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.0))
                .fold(f64::NEG_INFINITY, f64::max);
            let x_min = panel
                .curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.0))
                .fold(f64::INFINITY, f64::min);
            let x_min = if panel.x_from_zero { 0.0 } else { x_min };
            let (x_min, x_max) = if x_min < x_max {
                (x_min, x_max)
            } else {
                (0.0, 1.0)
            };
            let (y_min, y_max) = panel.y_range;
            let mut chart = ChartBuilder::on(area)
                .margin_top(44)
                .margin_bottom(56)
                .margin_left(90)
                .margin_right(24)
                .build_cartesian_2d(x_min..x_max, y_min..y_max)
                .map_err(draw_error)?;
            let grid = RGBColor(225, 225, 225);
            let xt = nice_ticks(x_min, x_max, 8);
            let yt = nice_ticks(y_min, y_max, 6);
            for &x in &xt {
                chart
                    .draw_series(LineSeries::new([(x, y_min), (x, y_max)], grid))
                    .map_err(draw_error)?;
                let (px, py) = chart.backend_coord(&(x, y_min));
                labels.push(label(
                    (px, py + 6),
                    tick_text(x),
                    Alignment::Center,
                    Baseline::Top,
                ));
            }
            for &y in &yt {
                chart
                    .draw_series(LineSeries::new([(x_min, y), (x_max, y)], grid))
                    .map_err(draw_error)?;
                let (px, py) = chart.backend_coord(&(x_min, y));
                labels.push(label(
                    (px - 8, py),
                    tick_text(y),
                    Alignment::Right,
                    Baseline::Middle,
                ));
            }
            let frame = [
                (x_min, y_min),
                (x_max, y_min),
                (x_max, y_max),
                (x_min, y_max),
                (x_min, y_min),
            ];
            chart
                .draw_series(LineSeries::new(frame, BLACK))
                .map_err(draw_error)?;
            for c in &panel.curves {
                let clipped = c.points.iter().map(|&(x, y)| (x, y.clamp(y_min, y_max)));
                chart
                    .draw_series(LineSeries::new(clipped, c.color.stroke_width(c.width)))
                    .map_err(draw_error)?;
            }
            // The legend, top right, one line per curve.
            let (right, top) = chart.backend_coord(&(x_max, y_max));
            for (i, c) in panel.curves.iter().enumerate() {
                let y = top + 14 + 16 * i as i32;
                let x = right - 240;
                root.draw(&PathElement::new(
                    vec![(x, y), (x + 24, y)],
                    c.color.stroke_width(c.width.max(2)),
                ))
                .map_err(draw_error)?;
                labels.push(label(
                    (x + 30, y),
                    c.label.clone(),
                    Alignment::Left,
                    Baseline::Middle,
                ));
            }
            let (left, bottom) = chart.backend_coord(&(x_min, y_min));
            labels.push(Label {
                bold: true,
                ..label(
                    ((WIDTH / 2) as i32, y0 + 12),
                    panel.title.clone(),
                    Alignment::Center,
                    Baseline::Top,
                )
            });
            labels.push(label(
                ((left + right) / 2, bottom + 28),
                panel.x_label,
                Alignment::Center,
                Baseline::Top,
            ));
            labels.push(label(
                (left - 8, top - 20),
                panel.y_label,
                Alignment::Left,
                Baseline::Bottom,
            ));
        }
        root.present().map_err(draw_error)?;
    }
    let mut canvas = Canvas {
        buf: &mut buf,
        width: WIDTH,
        height,
    };
    for l in &labels {
        let font = if l.bold { &FONT_9X18_BOLD } else { &FONT_8X13 };
        let style = MonoTextStyle::new(font, Rgb888::new(0, 0, 0));
        let layout = TextStyleBuilder::new()
            .alignment(l.align)
            .baseline(l.baseline)
            .build();
        let _ = Text::with_text_style(&l.text, Point::new(l.at.0, l.at.1), style, layout)
            .draw(&mut canvas);
    }
    image::save_buffer(path, &buf, WIDTH, height, image::ExtendedColorType::Rgb8).map_err(|e| {
        RunError::Write {
            path: path.to_owned(),
            source: std::io::Error::other(e.to_string()),
        }
    })
}

/// A tick label: short, without trailing zeros.
fn tick_text(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() >= 1e5 || v.abs() < 1e-3 {
        return format!("{v:.1e}");
    }
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}

/// An RGB buffer as an `embedded-graphics` draw target, to put text on a plot.
struct Canvas<'a> {
    buf: &'a mut [u8],
    width: u32,
    height: u32,
}

impl OriginDimensions for Canvas<'_> {
    fn size(&self) -> Size {
        Size::new(self.width, self.height)
    }
}

impl DrawTarget for Canvas<'_> {
    type Color = Rgb888;
    type Error = Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Infallible>
    where
        I: IntoIterator<Item = Pixel<Rgb888>>,
    {
        use embedded_graphics::pixelcolor::RgbColor as _;
        for Pixel(p, c) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < self.width && (p.y as u32) < self.height {
                let i = 3 * (p.y as usize * self.width as usize + p.x as usize);
                self.buf[i..i + 3].copy_from_slice(&[c.r(), c.g(), c.b()]);
            }
        }
        Ok(())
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
        });
    }
    if panels.is_empty() {
        return Ok(());
    }
    draw(&panels, path)
}
