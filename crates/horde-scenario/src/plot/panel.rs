//! Panels of curves stacked into one PNG: what the run's plots, the measures' plots, the
//! monitors' and the excursions' plots are drawn as.

use std::path::Path;

use embedded_graphics::text::{Alignment, Baseline};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::error::RunError;
use super::super::report::nice_ticks;
use super::picture::{
    Chart, DrawResult, Font, Label, Picture, chart_on, draw_axes, draw_legend_line, label,
    name_axes, tick_text,
};
use super::{HEIGHT, WIDTH, draw_error, write_error};

/// A line to draw: its points, colour, width and legend (no legend line when empty).
pub(crate) struct Curve {
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub width: u32,
    pub label: String,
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

impl Panel<'_> {
    /// The x axis: `x_range`, else the points' extent (from 0 with `x_from_zero`); (0, 1) when
    /// that is empty.
    fn x_axis(&self) -> (f64, f64) {
        let xs = || {
            self.curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.0))
        };
        let x_max = xs().fold(f64::NEG_INFINITY, f64::max);
        let x_min = xs().fold(f64::INFINITY, f64::min);
        let x_min = if self.x_from_zero { 0.0 } else { x_min };
        let (x_min, x_max) = self.x_range.unwrap_or((x_min, x_max));
        if x_min < x_max {
            (x_min, x_max)
        } else {
            (0.0, 1.0)
        }
    }
}

/// Draws the panels stacked vertically into one PNG.
pub(crate) fn draw(panels: &[Panel<'_>], path: &Path) -> Result<(), RunError> {
    let mut picture = Picture::new(WIDTH, HEIGHT * panels.len() as u32);
    {
        let (root, labels) = picture.area();
        root.fill(&WHITE).map_err(draw_error)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (k, (panel, area)) in panels.iter().zip(&areas).enumerate() {
            let y0 = (k as u32 * HEIGHT) as i32;
            draw_panel(&root, area, panel, y0, labels)?;
        }
        root.present().map_err(draw_error)?;
    }
    picture.save(path).map_err(|e| write_error(path, e))
}

type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// One panel in `area`, `y0` px from the top of the picture `root`.
fn draw_panel(
    root: &Area<'_>,
    area: &Area<'_>,
    panel: &Panel<'_>,
    y0: i32,
    labels: &mut Vec<Label>,
) -> Result<(), RunError> {
    let (x_min, x_max) = panel.x_axis();
    let (y_min, y_max) = panel.y_range;
    let mut chart = chart_on(area, x_min..x_max, y_min..y_max).map_err(draw_error)?;
    let ticks = |lo: f64, hi: f64, n: usize| -> Vec<(f64, String)> {
        nice_ticks(lo, hi, n)
            .into_iter()
            .map(|v| (v, tick_text(v, 1)))
            .collect()
    };
    draw_axes(
        &mut chart,
        ticks(x_min, x_max, 8),
        ticks(y_min, y_max, 6),
        labels,
    )
    .map_err(draw_error)?;
    for c in &panel.curves {
        draw_curve(&mut chart, c).map_err(draw_error)?;
    }
    draw_legend(root, &chart, panel, labels)?;
    // The title is centred, unless that would run it into the y label on the same line (8 px
    // per character of FONT_8X13, 9 of the title's FONT_9X18_BOLD): then it starts after the
    // label.
    let (left, _) = chart.backend_coord(&(x_min, y_min));
    let y_label_end = left - 8 + 8 * panel.y_label.chars().count() as i32;
    let half_title = 9 * panel.title.chars().count() as i32 / 2;
    let title_x = ((WIDTH / 2) as i32).max(y_label_end + 16 + half_title);
    labels.push(Label {
        font: Font::Bold,
        ..label(
            (title_x, y0 + 12),
            panel.title.clone(),
            Alignment::Center,
            Baseline::Top,
        )
    });
    name_axes(&chart, (panel.x_label, panel.y_label), 20, labels);
    Ok(())
}

/// A curve, clipped to the chart's y range.
fn draw_curve<DB: DrawingBackend>(chart: &mut Chart<'_, DB>, c: &Curve) -> DrawResult<(), DB> {
    let y = chart.y_range();
    // Points that land on the pixel of the one before are dropped, and a wide line is drawn
    // one segment at a time: plotters joins the segments of a wide polyline with mitres,
    // which become spikes across the chart where the line doubles back (a robot dithering at
    // a wall).
    let mut last_pixel = None;
    let clipped: Vec<(f64, f64)> = c
        .points
        .iter()
        .map(|&(px, py)| (px, py.clamp(y.start, y.end)))
        .filter(|p| {
            let pixel = chart.backend_coord(p);
            let fresh = last_pixel != Some(pixel);
            last_pixel = Some(pixel);
            fresh
        })
        .collect();
    let style = c.color.stroke_width(c.width);
    if c.width <= 1 {
        chart.draw_series(LineSeries::new(clipped, style))?;
    } else {
        chart.draw_series(
            clipped
                .windows(2)
                .map(|w| PathElement::new(vec![w[0], w[1]], style)),
        )?;
    }
    Ok(())
}

/// The legend, top right, one line per labelled curve.
fn draw_legend(
    root: &Area<'_>,
    chart: &Chart<'_, BitMapBackend<'_>>,
    panel: &Panel<'_>,
    labels: &mut Vec<Label>,
) -> Result<(), RunError> {
    let (x, y) = (chart.x_range(), chart.y_range());
    let (right, top) = chart.backend_coord(&(x.end, y.end));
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
        let at = (legend_x, top + 14 + 16 * i as i32);
        let style = c.color.stroke_width(c.width.max(2));
        draw_legend_line(root, at, style, c.label.clone(), labels).map_err(draw_error)?;
    }
    Ok(())
}
