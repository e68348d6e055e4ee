//! [`RgbCanvas`]: a buffer of 8-bit RGB pixels, row by row, as an `embedded-graphics` draw
//! target, so that lines, rectangles and text in its bitmap fonts can be drawn into a rendered
//! image or a plot. Pixels outside the buffer are left out.

use std::convert::Infallible;

use embedded_graphics::pixelcolor::{Rgb888, RgbColor};
use embedded_graphics::prelude::{DrawTarget, OriginDimensions, Pixel, Size};
use image::RgbImage;

/// A `width` × `height` buffer of RGB pixels (3 bytes each, row by row from the top left) to
/// draw on.
#[derive(Debug)]
pub struct RgbCanvas<'a> {
    buf: &'a mut [u8],
    width: u32,
    height: u32,
}

impl<'a> RgbCanvas<'a> {
    /// Draws into `buf`, `width` × `height` pixels. Panics when `buf` is shorter than that.
    pub fn new(buf: &'a mut [u8], width: u32, height: u32) -> Self {
        assert!(
            buf.len() >= 3 * width as usize * height as usize,
            "a {width} × {height} canvas needs {} bytes, not {}",
            3 * width as usize * height as usize,
            buf.len()
        );
        Self { buf, width, height }
    }

    /// Draws into `image`.
    pub fn of_image(image: &'a mut RgbImage) -> Self {
        let (width, height) = image.dimensions();
        Self::new(image, width, height)
    }
}

impl OriginDimensions for RgbCanvas<'_> {
    fn size(&self) -> Size {
        Size::new(self.width, self.height)
    }
}

impl DrawTarget for RgbCanvas<'_> {
    type Color = Rgb888;
    type Error = Infallible;

    fn draw_iter<I>(&mut self, pixels: I) -> Result<(), Infallible>
    where
        I: IntoIterator<Item = Pixel<Rgb888>>,
    {
        for Pixel(p, c) in pixels {
            if p.x >= 0 && p.y >= 0 && (p.x as u32) < self.width && (p.y as u32) < self.height {
                let i = 3 * (p.y as usize * self.width as usize + p.x as usize);
                self.buf[i..i + 3].copy_from_slice(&[c.r(), c.g(), c.b()]);
            }
        }
        Ok(())
    }
}
