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
use horde_core::eval;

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

/// A line to draw: its points, colour, width and legend (no legend line when empty).
pub(crate) struct Curve {
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub width: u32,
    pub label: String,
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
pub(crate) struct Panel<'a> {
    pub title: String,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub curves: Vec<Curve>,
    pub y_range: (f64, f64),
    /// Start the x axis at 0 rather than at the first point.
    pub x_from_zero: bool,
    /// A fixed x axis (default: the points' extent).
    pub x_range: Option<(f64, f64)>,
}

fn draw_error(e: impl std::fmt::Display) -> RunError {
    RunError::Plot {
        message: e.to_string(),
    }
}

/// Draws the panels stacked vertically into one PNG.
pub(crate) fn draw(panels: &[Panel<'_>], path: &Path) -> Result<(), RunError> {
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
            let (x_min, x_max) = panel.x_range.unwrap_or((x_min, x_max));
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
                // Points that land on the pixel of the one before are dropped, and a wide line
                // is drawn one segment at a time: plotters joins the segments of a wide
                // polyline with mitres, which become spikes across the chart where the line
                // doubles back (a robot dithering at a wall).
                let mut last_pixel = None;
                let clipped: Vec<(f64, f64)> = c
                    .points
                    .iter()
                    .map(|&(x, y)| (x, y.clamp(y_min, y_max)))
                    .filter(|p| {
                        let pixel = chart.backend_coord(p);
                        let fresh = last_pixel != Some(pixel);
                        last_pixel = Some(pixel);
                        fresh
                    })
                    .collect();
                let style = c.color.stroke_width(c.width);
                if c.width <= 1 {
                    chart
                        .draw_series(LineSeries::new(clipped, style))
                        .map_err(draw_error)?;
                } else {
                    chart
                        .draw_series(
                            clipped
                                .windows(2)
                                .map(|w| PathElement::new(vec![w[0], w[1]], style)),
                        )
                        .map_err(draw_error)?;
                }
            }
            // The legend, top right, one line per labelled curve.
            let (right, top) = chart.backend_coord(&(x_max, y_max));
            // Wide enough for the longest label (8 px per character of FONT_8X13).
            let longest = panel
                .curves
                .iter()
                .map(|c| c.label.chars().count())
                .max()
                .unwrap_or(0) as i32;
            let legend_x = (right - 40 - 8 * longest).max(100);
            for (i, c) in panel
                .curves
                .iter()
                .filter(|c| !c.label.is_empty())
                .enumerate()
            {
                let y = top + 14 + 16 * i as i32;
                let x = legend_x;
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
            // The title is centred, unless that would run it into the y label on the same line
            // (8 px per character of FONT_8X13, 9 of the title's FONT_9X18_BOLD): then it
            // starts after the label.
            let y_label_end = left - 8 + 8 * panel.y_label.chars().count() as i32;
            let half_title = 9 * panel.title.chars().count() as i32 / 2;
            let title_x = ((WIDTH / 2) as i32).max(y_label_end + 16 + half_title);
            labels.push(Label {
                bold: true,
                ..label(
                    (title_x, y0 + 12),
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
    write_png(&mut buf, WIDTH, height, &labels, path)
}

/// Puts `labels` on an RGB buffer that plotters has drawn, and writes it as a PNG.
fn write_png(
    buf: &mut [u8],
    width: u32,
    height: u32,
    labels: &[Label],
    path: &Path,
) -> Result<(), RunError> {
    let mut canvas = Canvas { buf, width, height };
    for l in labels {
        let font = if l.bold { &FONT_9X18_BOLD } else { &FONT_8X13 };
        let style = MonoTextStyle::new(font, Rgb888::new(0, 0, 0));
        let layout = TextStyleBuilder::new()
            .alignment(l.align)
            .baseline(l.baseline)
            .build();
        let _ = Text::with_text_style(&l.text, Point::new(l.at.0, l.at.1), style, layout)
            .draw(&mut canvas);
    }
    image::save_buffer(
        path,
        canvas.buf,
        width,
        height,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| RunError::Write {
        path: path.to_owned(),
        source: std::io::Error::other(e.to_string()),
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

/// An RGB buffer (`width × height` pixels, 3 bytes each, row by row) as an `embedded-graphics`
/// draw target, to put text on a picture that plotters has drawn; pixels outside it are dropped.
pub struct Canvas<'a> {
    pub buf: &'a mut [u8],
    pub width: u32,
    pub height: u32,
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

/// A PNG of every channel of a log over a stretch of time (thesis Fig. 3.6, "the sensorimotor
/// data stream"): one strip per channel, stacked, each scaled to its legend's range when a
/// legend is given (values off the scale are clipped to the strip, as the thesis's thermal
/// readings are) and else to its own readings in the stretch, with the channel's name at the
/// left. Returns the number of rows drawn.
pub fn channels_plot(
    log: &crate::log::LogData,
    legend: Option<&horde_robot::Legend>,
    from_seconds: f64,
    seconds: f64,
    path: &Path,
) -> Result<usize, RunError> {
    let rows: Vec<usize> = (0..log.len())
        .filter(|&r| log.time[r] >= from_seconds && log.time[r] <= from_seconds + seconds)
        .collect();
    if rows.len() < 2 {
        return Err(RunError::FewRows {
            log: log.path.clone(),
            from: from_seconds,
            to: from_seconds + seconds,
        });
    }
    let channels = log.channel_names.len();
    let strip = 22u32;
    let left = 190u32;
    let top = 40u32;
    let width = 1200u32;
    let height = top + strip * channels as u32 + 50;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    let mut labels: Vec<Label> = Vec::new();
    let (t0, t1) = (log.time[rows[0]], log.time[*rows.last().expect("two rows")]);
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let x_of =
            |t: f64| left as i32 + ((t - t0) / (t1 - t0) * f64::from(width - left - 20)) as i32;
        for c in 0..channels {
            let name = &log.channel_names[c];
            let values: Vec<f64> = rows.iter().map(|&r| log.row(r)[c]).collect();
            let (lo, hi) = match legend.and_then(|l| l.channel(name).ok()) {
                Some(spec) if spec.max > spec.min => (spec.min, spec.max),
                _ => values
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                        (lo.min(v), hi.max(v))
                    }),
            };
            let y_top = (top + strip * c as u32) as i32;
            let band = if c % 2 == 0 {
                RGBColor(246, 246, 246)
            } else {
                WHITE
            };
            root.draw(&Rectangle::new(
                [
                    (left as i32, y_top),
                    ((width - 20) as i32, y_top + strip as i32),
                ],
                band.filled(),
            ))
            .map_err(draw_error)?;
            let y_of = |v: f64| {
                let f = if hi > lo {
                    ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                y_top + strip as i32 - 3 - (f * f64::from(strip - 6)) as i32
            };
            let points: Vec<(i32, i32)> = rows
                .iter()
                .zip(&values)
                .filter(|(_, v)| v.is_finite())
                .map(|(&r, &v)| (x_of(log.time[r]), y_of(v)))
                .collect();
            root.draw(&PathElement::new(
                points,
                PALETTE[c % PALETTE.len()].stroke_width(1),
            ))
            .map_err(draw_error)?;
            labels.push(label(
                (left as i32 - 8, y_top + strip as i32 / 2),
                name.clone(),
                Alignment::Right,
                Baseline::Middle,
            ));
        }
        let bottom = (top + strip * channels as u32) as i32;
        for t in nice_ticks(t0, t1, 10) {
            let x = x_of(t);
            root.draw(&PathElement::new(vec![(x, bottom), (x, bottom + 5)], BLACK))
                .map_err(draw_error)?;
            labels.push(label(
                (x, bottom + 8),
                tick_text(t),
                Alignment::Center,
                Baseline::Top,
            ));
        }
        labels.push(label(
            ((left + width) as i32 / 2, bottom + 26),
            "time (s)",
            Alignment::Center,
            Baseline::Top,
        ));
        labels.push(Label {
            bold: true,
            ..label(
                (width as i32 / 2, 10),
                format!(
                    "{} channels, {:.0} s to {:.0} s, each scaled to {}",
                    channels,
                    t0,
                    t1,
                    if legend.is_some() {
                        "its legend range"
                    } else {
                        "its readings here"
                    }
                ),
                Alignment::Center,
                Baseline::Top,
            )
        });
        root.present().map_err(draw_error)?;
    }
    write_png(&mut buf, width, height, &labels, path)?;
    Ok(rows.len())
}
