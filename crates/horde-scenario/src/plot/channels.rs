//! `horde plot-channels`: every channel of a log over a stretch of time, one strip each (thesis
//! Fig. 3.6, "the sensorimotor data stream").

use std::path::Path;

use embedded_graphics::text::{Alignment, Baseline};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::super::error::RunError;
use super::super::log::LogData;
use super::super::report::nice_ticks;
use super::picture::{Font, Label, Picture, label, tick_text};
use super::{PALETTE, draw_error, write_error};
use horde_robot::Legend;

/// The height of one channel's strip, px.
const STRIP: u32 = 22;
/// Room left of the strips for the channels' names, px.
const LEFT: u32 = 190;
/// Room above the strips for the title, px.
const TOP: u32 = 40;
/// The picture's width, px.
const WIDTH: u32 = 1200;

/// A PNG of every channel of a log over a stretch of time (thesis Fig. 3.6, "the sensorimotor
/// data stream"): one strip per channel, stacked, each scaled to its legend's range when a
/// legend is given (values off the scale are clipped to the strip, as the thesis's thermal
/// readings are) and else to its own readings in the stretch, with the channel's name at the
/// left. Returns the number of rows drawn.
pub fn channels_plot(
    log: &LogData,
    legend: Option<&Legend>,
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
    let strips = Strips {
        log,
        legend,
        rows: &rows,
        t0: log.time[rows[0]],
        t1: log.time[*rows.last().expect("two rows")],
    };
    let channels = log.channel_names.len();
    let mut picture = Picture::new(WIDTH, TOP + STRIP * channels as u32 + 50);
    {
        let (root, labels) = picture.area();
        root.fill(&WHITE).map_err(draw_error)?;
        for c in 0..channels {
            strips.draw_strip(&root, c, labels)?;
        }
        strips.draw_time_axis(&root, labels)?;
        labels.push(strips.title());
        root.present().map_err(draw_error)?;
    }
    picture.save(path).map_err(|e| write_error(path, e))?;
    Ok(rows.len())
}

/// The stretch of a log drawn, one strip per channel.
struct Strips<'a> {
    log: &'a LogData,
    legend: Option<&'a Legend>,
    /// The log's rows in the stretch.
    rows: &'a [usize],
    /// The times of the first and the last of them, s.
    t0: f64,
    t1: f64,
}

type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

impl Strips<'_> {
    /// The x of time `t`, px.
    fn x_of(&self, t: f64) -> i32 {
        LEFT as i32 + ((t - self.t0) / (self.t1 - self.t0) * f64::from(WIDTH - LEFT - 20)) as i32
    }

    /// The range a channel's strip spans: its legend's, else its readings'.
    fn range(&self, name: &str, values: &[f64]) -> (f64, f64) {
        match self.legend.and_then(|l| l.channel(name).ok()) {
            Some(spec) if spec.max > spec.min => (spec.min, spec.max),
            _ => values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                }),
        }
    }

    /// Channel `c`'s strip: its band, its readings and its name.
    fn draw_strip(
        &self,
        root: &Area<'_>,
        c: usize,
        labels: &mut Vec<Label>,
    ) -> Result<(), RunError> {
        let name = &self.log.channel_names[c];
        let values: Vec<f64> = self.rows.iter().map(|&r| self.log.row(r)[c]).collect();
        let (lo, hi) = self.range(name, &values);
        let y_top = (TOP + STRIP * c as u32) as i32;
        let band = if c.is_multiple_of(2) {
            RGBColor(246, 246, 246)
        } else {
            WHITE
        };
        root.draw(&Rectangle::new(
            [
                (LEFT as i32, y_top),
                ((WIDTH - 20) as i32, y_top + STRIP as i32),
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
            y_top + STRIP as i32 - 3 - (f * f64::from(STRIP - 6)) as i32
        };
        let points: Vec<(i32, i32)> = self
            .rows
            .iter()
            .zip(&values)
            .filter(|(_, v)| v.is_finite())
            .map(|(&r, &v)| (self.x_of(self.log.time[r]), y_of(v)))
            .collect();
        root.draw(&PathElement::new(
            points,
            PALETTE[c % PALETTE.len()].stroke_width(1),
        ))
        .map_err(draw_error)?;
        labels.push(label(
            (LEFT as i32 - 8, y_top + STRIP as i32 / 2),
            name.clone(),
            Alignment::Right,
            Baseline::Middle,
        ));
        Ok(())
    }

    /// The time axis below the strips: ticks, their labels and its name.
    fn draw_time_axis(&self, root: &Area<'_>, labels: &mut Vec<Label>) -> Result<(), RunError> {
        let bottom = (TOP + STRIP * self.log.channel_names.len() as u32) as i32;
        for t in nice_ticks(self.t0, self.t1, 10) {
            let x = self.x_of(t);
            root.draw(&PathElement::new(vec![(x, bottom), (x, bottom + 5)], BLACK))
                .map_err(draw_error)?;
            labels.push(label(
                (x, bottom + 8),
                tick_text(t, 1),
                Alignment::Center,
                Baseline::Top,
            ));
        }
        labels.push(label(
            ((LEFT + WIDTH) as i32 / 2, bottom + 26),
            "time (s)",
            Alignment::Center,
            Baseline::Top,
        ));
        Ok(())
    }

    fn title(&self) -> Label {
        Label {
            font: Font::Bold,
            ..label(
                (WIDTH as i32 / 2, 10),
                format!(
                    "{} channels, {:.0} s to {:.0} s, each scaled to {}",
                    self.log.channel_names.len(),
                    self.t0,
                    self.t1,
                    if self.legend.is_some() {
                        "its legend range"
                    } else {
                        "its readings here"
                    }
                ),
                Alignment::Center,
                Baseline::Top,
            )
        }
    }
}
