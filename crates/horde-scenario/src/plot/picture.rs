//! What every plot and figure is drawn with: a [`Picture`] (an RGB buffer that plotters draws the
//! lines into, and the [`Label`]s put on it afterwards in `embedded-graphics`' bitmap fonts),
//! the chart of a panel with its margins, its grid, tick labels and frame, and legend lines.

use std::ops::Range;
use std::path::Path;

use embedded_graphics::Drawable;
use embedded_graphics::mono_font::MonoTextStyle;
use embedded_graphics::mono_font::ascii::{FONT_6X10, FONT_8X13, FONT_9X18_BOLD};
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::Point;
use embedded_graphics::text::{Alignment, Baseline, Text, TextStyleBuilder};
use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use horde_render::RgbCanvas;

/// A panel's chart: two linear axes of `f64`.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// What drawing on `DB` may fail with.
pub type DrawResult<T, DB> = Result<T, DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// The bitmap fonts of the labels.
#[derive(Clone, Copy, Debug)]
pub enum Font {
    /// 6 × 10 px.
    Small,
    /// 8 × 13 px.
    Normal,
    /// 9 × 18 px, bold: titles.
    Bold,
}

/// Text placed on a picture after plotters is done with its buffer.
#[derive(Clone, Debug)]
pub struct Label {
    pub at: (i32, i32),
    pub text: String,
    pub align: Alignment,
    pub baseline: Baseline,
    pub font: Font,
}

/// A label in the normal font.
pub fn label(
    at: (i32, i32),
    text: impl Into<String>,
    align: Alignment,
    baseline: Baseline,
) -> Label {
    Label {
        at,
        text: text.into(),
        align,
        baseline,
        font: Font::Normal,
    }
}

/// A white RGB buffer (`width × height` pixels, 3 bytes each, row by row) with the labels to
/// put on it, written out as a PNG.
pub struct Picture {
    pub buf: Vec<u8>,
    pub width: u32,
    pub height: u32,
    pub labels: Vec<Label>,
}

impl Picture {
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            buf: vec![255u8; (width * height * 3) as usize],
            width,
            height,
            labels: Vec::new(),
        }
    }

    /// The buffer as plotters' drawing area, and the labels to put on it once that is done.
    pub fn area(&mut self) -> (DrawingArea<BitMapBackend<'_>, Shift>, &mut Vec<Label>) {
        let root = BitMapBackend::with_buffer(&mut self.buf, (self.width, self.height))
            .into_drawing_area();
        (root, &mut self.labels)
    }

    /// Puts the labels on the buffer and writes it to `path` as a PNG.
    pub fn save(mut self, path: &Path) -> image::ImageResult<()> {
        let mut canvas = RgbCanvas::new(&mut self.buf, self.width, self.height);
        for l in &self.labels {
            let font = match l.font {
                Font::Small => &FONT_6X10,
                Font::Normal => &FONT_8X13,
                Font::Bold => &FONT_9X18_BOLD,
            };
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
            &self.buf,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
        )
    }
}

/// The chart of a panel drawn in `area`, with room around it for the title, the axes' names
/// and the tick labels.
pub fn chart_on<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    x: Range<f64>,
    y: Range<f64>,
) -> DrawResult<Chart<'_, DB>, DB> {
    ChartBuilder::on(area)
        .margin_top(44)
        .margin_bottom(56)
        .margin_left(90)
        .margin_right(24)
        .build_cartesian_2d(x, y)
}

/// A grid line at each of the ticks, each tick's label below the x axis or left of the y axis,
/// and the frame of the chart.
pub fn draw_axes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_ticks: Vec<(f64, String)>,
    y_ticks: Vec<(f64, String)>,
    labels: &mut Vec<Label>,
) -> DrawResult<(), DB> {
    let (
        Range {
            start: x_min,
            end: x_max,
        },
        Range {
            start: y_min,
            end: y_max,
        },
    ) = (chart.x_range(), chart.y_range());
    let grid = RGBColor(225, 225, 225);
    for (x, text) in x_ticks {
        chart.draw_series(LineSeries::new([(x, y_min), (x, y_max)], grid))?;
        let (px, py) = chart.backend_coord(&(x, y_min));
        labels.push(label((px, py + 6), text, Alignment::Center, Baseline::Top));
    }
    for (y, text) in y_ticks {
        chart.draw_series(LineSeries::new([(x_min, y), (x_max, y)], grid))?;
        let (px, py) = chart.backend_coord(&(x_min, y));
        labels.push(label(
            (px - 8, py),
            text,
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
    chart.draw_series(LineSeries::new(frame, BLACK))?;
    Ok(())
}

/// The axes' names: the x axis's centred below its tick labels, the y axis's above the chart's
/// top left corner, `y_rise` px up.
pub fn name_axes<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    (x_name, y_name): (&str, &str),
    y_rise: i32,
    labels: &mut Vec<Label>,
) {
    let (x, y) = (chart.x_range(), chart.y_range());
    let (left, bottom) = chart.backend_coord(&(x.start, y.start));
    let (right, top) = chart.backend_coord(&(x.end, y.end));
    labels.push(label(
        ((left + right) / 2, bottom + 28),
        x_name,
        Alignment::Center,
        Baseline::Top,
    ));
    labels.push(label(
        (left - 8, top - y_rise),
        y_name,
        Alignment::Left,
        Baseline::Bottom,
    ));
}

/// One line of a legend at `(x, y)`: a short stroke in `style`, and `text` after it.
pub fn draw_legend_line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    style: ShapeStyle,
    text: String,
    labels: &mut Vec<Label>,
) -> DrawResult<(), DB> {
    root.draw(&PathElement::new(vec![(x, y), (x + 24, y)], style))?;
    labels.push(label((x + 30, y), text, Alignment::Left, Baseline::Middle));
    Ok(())
}

/// A tick label: short, without trailing zeros; `exponent_digits` digits after the point in
/// the scientific notation of very large or very small values.
pub fn tick_text(v: f64, exponent_digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if v.abs() >= 1e5 || v.abs() < 1e-3 {
        return format!("{v:.exponent_digits$e}");
    }
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_owned()
}
