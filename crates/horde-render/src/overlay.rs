//! Overlays drawn on the CPU into a rendered image: the robot's trail, coloured by a demon's
//! prediction where it was made (thesis Fig. 6.6: the prediction as colour along the path), and
//! bars of chosen demons' predictions now (Fig. 6.7), with labels in the bitmap fonts built
//! into `embedded-graphics` (no system font is read, so every machine draws the same pixels).

use embedded_graphics::Drawable;
use embedded_graphics::mono_font::MonoTextStyle;
use embedded_graphics::mono_font::ascii::FONT_6X10;
use embedded_graphics::pixelcolor::Rgb888;
use embedded_graphics::prelude::{Point, Primitive, RgbColor, Size};
use embedded_graphics::primitives::{Line, PrimitiveStyle, Rectangle};
use embedded_graphics::text::{Baseline, Text};
use image::RgbImage;
use nalgebra::Matrix4;

use super::canvas::RgbCanvas;
use super::view::project;

/// One point of a trail: where the robot was, and the prediction it made there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailPoint {
    /// Pen frame, m.
    pub position: [f64; 2],
    pub value: Option<f64>,
}

/// One bar: a demon's name, its prediction now, and the range the bar spans.
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    pub label: String,
    pub value: f64,
    pub min: f64,
    pub max: f64,
}

/// What to draw over a frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overlay {
    pub trail: Vec<TrailPoint>,
    /// The range of the trail's values, mapped from blue (low) to red (high); `None`: the
    /// values' own range.
    pub trail_range: Option<(f64, f64)>,
    pub bars: Vec<Bar>,
    /// A line of text in the bottom-left corner (e.g. the tick).
    pub caption: Option<String>,
}

impl Overlay {
    /// Draws the overlay into `image`, which was rendered through `matrix`.
    pub fn draw(&self, image: &mut RgbImage, matrix: &Matrix4<f32>) {
        draw_trail(image, matrix, &self.trail, self.trail_range);
        draw_bars(image, &self.bars);
        if let Some(caption) = &self.caption {
            let h = image.height() as i32;
            let mut canvas = RgbCanvas::of_image(image);
            text(&mut canvas, caption, Point::new(4, h - 12));
        }
    }
}

fn text(canvas: &mut RgbCanvas<'_>, s: &str, at: Point) {
    let style = MonoTextStyle::new(&FONT_6X10, Rgb888::BLACK);
    let shadow = MonoTextStyle::new(&FONT_6X10, Rgb888::WHITE);
    let _ = Text::with_baseline(s, at + Point::new(1, 1), shadow, Baseline::Top).draw(canvas);
    let _ = Text::with_baseline(s, at, style, Baseline::Top).draw(canvas);
}

/// The colour of `value` in `[min, max]`: blue (low) through white to red (high).
pub fn prediction_color(value: f64, min: f64, max: f64) -> [u8; 3] {
    let t = if max > min && value.is_finite() {
        ((value - min) / (max - min)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let lerp = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    if t < 0.5 {
        let s = t * 2.0;
        [
            lerp(40.0, 245.0, s),
            lerp(70.0, 245.0, s),
            lerp(220.0, 245.0, s),
        ]
    } else {
        let s = (t - 0.5) * 2.0;
        [
            lerp(245.0, 215.0, s),
            lerp(245.0, 30.0, s),
            lerp(245.0, 30.0, s),
        ]
    }
}

/// Draws a trail through `trail`'s points, each segment coloured by its end's value (black
/// where there is none).
pub fn draw_trail(
    image: &mut RgbImage,
    matrix: &Matrix4<f32>,
    trail: &[TrailPoint],
    range: Option<(f64, f64)>,
) {
    let (w, h) = image.dimensions();
    let (min, max) = range.unwrap_or_else(|| {
        trail
            .iter()
            .filter_map(|p| p.value.filter(|v| v.is_finite()))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            })
    });
    let width = (w.min(h) / 200).max(1) + 1;
    let mut canvas = RgbCanvas::of_image(image);
    // Points far outside the image (near a perspective camera's plane) are left out, segment
    // by segment: they would only draw long lines from nowhere.
    let (fw, fh) = (w as f32, h as f32);
    let at = |p: &TrailPoint| {
        project(matrix, [p.position[0], p.position[1], 0.01], w, h)
            .filter(|[x, y]| (-fw..=2.0 * fw).contains(x) && (-fh..=2.0 * fh).contains(y))
            .map(|[x, y]| Point::new(x.round() as i32, y.round() as i32))
    };
    for pair in trail.windows(2) {
        let (Some(a), Some(b)) = (at(&pair[0]), at(&pair[1])) else {
            continue;
        };
        let color = match pair[1].value {
            Some(v) => {
                let [r, g, b] = prediction_color(v, min, max);
                Rgb888::new(r, g, b)
            }
            None => Rgb888::new(20, 20, 20),
        };
        let _ = Line::new(a, b)
            .into_styled(PrimitiveStyle::with_stroke(color, width))
            .draw(&mut canvas);
    }
}

/// Draws `bars` as a panel in the top-left corner: a label, and a bar filled from `min` to the
/// value in the value's colour.
pub fn draw_bars(image: &mut RgbImage, bars: &[Bar]) {
    if bars.is_empty() {
        return;
    }
    let mut canvas = RgbCanvas::of_image(image);
    let (x0, bar_w, row_h) = (4, 80, 22);
    for (i, bar) in bars.iter().enumerate() {
        let y = 4 + i as i32 * row_h;
        text(
            &mut canvas,
            &format!("{} {:.3}", bar.label, bar.value),
            Point::new(x0, y),
        );
        let frame = Rectangle::new(Point::new(x0, y + 11), Size::new(bar_w + 2, 8));
        let _ = frame
            .into_styled(PrimitiveStyle::with_fill(Rgb888::new(30, 30, 30)))
            .draw(&mut canvas);
        let t = if bar.max > bar.min && bar.value.is_finite() {
            ((bar.value - bar.min) / (bar.max - bar.min)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let [r, g, b] = prediction_color(bar.value, bar.min, bar.max);
        let filled = (t * f64::from(bar_w)).round() as u32;
        if filled > 0 {
            let _ = Rectangle::new(Point::new(x0 + 1, y + 12), Size::new(filled, 6))
                .into_styled(PrimitiveStyle::with_fill(Rgb888::new(r, g, b)))
                .draw(&mut canvas);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::View;

    #[test]
    fn a_trail_is_drawn_where_the_robot_went_in_the_colour_of_its_prediction() {
        let view = View::TopDown {
            size: [2.0, 2.0],
            margin: 0.0,
        };
        let m = view.matrix(100, 100).unwrap();
        let mut image = RgbImage::new(100, 100);
        let trail = [
            TrailPoint {
                position: [0.5, 1.0],
                value: Some(0.0),
            },
            TrailPoint {
                position: [1.5, 1.0],
                value: Some(1.0),
            },
        ];
        draw_trail(&mut image, &m, &trail, Some((0.0, 1.0)));
        // The middle of the pen, on the line, is red (the high end); a corner is untouched.
        let p = image.get_pixel(50, 50).0;
        assert_eq!(p, prediction_color(1.0, 0.0, 1.0), "{p:?}");
        assert_eq!(image.get_pixel(5, 5).0, [0, 0, 0]);
        assert!(prediction_color(0.0, 0.0, 1.0)[2] > 200, "low is blue");
    }

    #[test]
    fn a_trail_through_a_perspective_camera_leaves_out_what_it_cannot_draw() {
        let pose = horde_robot::Pose2::new(1.0, 1.0, 0.0);
        let m = View::Chase { pose }.matrix(64, 48).unwrap();
        let mut image = RgbImage::new(64, 48);
        // Behind the camera, under it, in front of it: no panic, and the visible part is drawn.
        let trail: Vec<TrailPoint> = [-2.0, 0.1, 0.101, 1.2, 1.5]
            .iter()
            .map(|&x| TrailPoint {
                position: [x, 1.0],
                value: None,
            })
            .collect();
        draw_trail(&mut image, &m, &trail, None);
        assert!(image.pixels().any(|p| p.0 != [0, 0, 0]));
    }
}
