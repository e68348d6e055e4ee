//! Pixel features' raw inputs (thesis §9.2): `N` pixels of the camera
//! image drawn at random once (seeded), each read as three channels `R`, `G`, `B` in 0–255.
//! Named `Camera.r042c117.R` (row 42, column 117), they join the robot's observation like any
//! sensor, so they are logged and replayed; the feature function then bins each one into 16
//! one-hot tiles (one tiling of 16 intervals), which is the thesis's "100 random pixels × 16
//! bins" per colour channel.

use image::RgbImage;
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_chacha::ChaCha8Rng;

use super::error::RenderError;

/// The colour channels of a pixel, in the order they are read.
pub const COLOR_CHANNELS: [&str; 3] = ["R", "G", "B"];

/// The observation channel of colour channel `color` (`"R"`, `"G"` or `"B"`) of the pixel at
/// `row`, `column`: `Camera.r042c117.R`.
pub fn pixel_channel_name(row: u32, column: u32, color: &str) -> String {
    format!("Camera.r{row:03}c{column:03}.{color}")
}

/// A fixed set of pixels of a `width` × `height` image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PixelSampler {
    width: u32,
    height: u32,
    /// (row, column), in the order drawn.
    pixels: Vec<(u32, u32)>,
}

impl PixelSampler {
    /// Draws `count` distinct pixels of a `width` × `height` image with `seed`.
    pub fn new(count: usize, width: u32, height: u32, seed: u64) -> Result<Self, RenderError> {
        let total = width as usize * height as usize;
        if count == 0 || count > total {
            return Err(RenderError::Invalid(format!(
                "{count} pixels of a {width} × {height} image: pick between 1 and {total}"
            )));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pixels = sample(&mut rng, total, count)
            .into_iter()
            .map(|i| ((i / width as usize) as u32, (i % width as usize) as u32))
            .collect();
        Ok(Self {
            width,
            height,
            pixels,
        })
    }

    /// The pixels, (row, column).
    pub fn pixels(&self) -> &[(u32, u32)] {
        &self.pixels
    }

    /// The number of channels: three per pixel.
    pub fn channels(&self) -> usize {
        3 * self.pixels.len()
    }

    /// The channels' names, pixel by pixel, `R`, `G`, `B` each.
    pub fn channel_names(&self) -> Vec<String> {
        self.pixels
            .iter()
            .flat_map(|&(r, c)| COLOR_CHANNELS.map(|color| pixel_channel_name(r, c, color)))
            .collect()
    }

    /// Appends the pixels' channels of `image` to `out`, 0–255 each. Errors: an image of
    /// another size.
    pub fn read(&self, image: &RgbImage, out: &mut Vec<f64>) -> Result<(), RenderError> {
        if image.dimensions() != (self.width, self.height) {
            return Err(RenderError::Invalid(format!(
                "the pixels were drawn for a {} × {} image, not {} × {}",
                self.width,
                self.height,
                image.width(),
                image.height()
            )));
        }
        for &(r, c) in &self.pixels {
            let p = image.get_pixel(c, r);
            out.extend(p.0.iter().map(|&v| f64::from(v)));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_are_distinct_reproducible_and_named_by_place() {
        let a = PixelSampler::new(100, 160, 120, 7).unwrap();
        let b = PixelSampler::new(100, 160, 120, 7).unwrap();
        let c = PixelSampler::new(100, 160, 120, 8).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let mut seen = a.pixels().to_vec();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 100);
        assert!(a.pixels().iter().all(|&(r, c)| r < 120 && c < 160));
        let names = a.channel_names();
        assert_eq!(names.len(), 300);
        let (r, c) = a.pixels()[0];
        assert_eq!(names[1], format!("Camera.r{r:03}c{c:03}.G"));
        let mut image = RgbImage::new(160, 120);
        image.put_pixel(c, r, image::Rgb([10, 20, 30]));
        let mut out = Vec::new();
        a.read(&image, &mut out).unwrap();
        assert_eq!(&out[..3], &[10.0, 20.0, 30.0]);
        assert!(a.read(&RgbImage::new(10, 10), &mut out).is_err());
        assert!(PixelSampler::new(0, 160, 120, 1).is_err());
        assert!(PixelSampler::new(5, 2, 2, 1).is_err());
    }
}
