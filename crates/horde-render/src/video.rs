//! Run videos: frames written as numbered PNGs (`frame-000120.png`, by tick) and/or one
//! animated GIF (the image crate's encoder, each frame shown for a fixed delay).

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, RgbImage};

use super::error::RenderError;

/// Writes `image` to `path` as a PNG.
pub fn save_png(image: &RgbImage, path: &Path) -> Result<(), RenderError> {
    image.save(path).map_err(|e| RenderError::Write {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Collects a run's frames: a PNG per frame in `dir` when asked, and an animated GIF.
pub struct FrameWriter {
    dir: PathBuf,
    pngs: bool,
    gif: Option<(PathBuf, GifEncoder<BufWriter<File>>)>,
    delay_ms: u32,
    written: Vec<PathBuf>,
}

impl std::fmt::Debug for FrameWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameWriter")
            .field("dir", &self.dir)
            .field("pngs", &self.pngs)
            .field("gif", &self.gif.as_ref().map(|g| &g.0))
            .finish_non_exhaustive()
    }
}

impl FrameWriter {
    /// Frames into `dir` (which must exist): numbered PNGs when `pngs`; each GIF frame (see
    /// [`with_gif`](Self::with_gif)) shows for `delay_ms`.
    pub fn new(dir: &Path, pngs: bool, delay_ms: u32) -> Self {
        Self {
            dir: dir.to_owned(),
            pngs,
            gif: None,
            delay_ms,
            written: Vec::new(),
        }
    }

    /// Also writes the frames as an animated GIF at `path`, looping forever.
    pub fn with_gif(mut self, path: &Path) -> Result<Self, RenderError> {
        let error = |e: &dyn std::fmt::Display| RenderError::Write {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let file = File::create(path).map_err(|e| error(&e))?;
        let mut encoder = GifEncoder::new_with_speed(BufWriter::new(file), 10);
        encoder
            .set_repeat(Repeat::Infinite)
            .map_err(|e| error(&e))?;
        self.gif = Some((path.to_owned(), encoder));
        Ok(self)
    }

    /// Adds the frame of tick `tick`.
    pub fn push(&mut self, tick: u64, image: &RgbImage) -> Result<(), RenderError> {
        if self.pngs {
            let path = self.dir.join(format!("frame-{tick:06}.png"));
            save_png(image, &path)?;
            self.written.push(path);
        }
        if let Some((path, encoder)) = &mut self.gif {
            let rgba = image::DynamicImage::ImageRgb8(image.clone()).into_rgba8();
            let frame = Frame::from_parts(rgba, 0, 0, Delay::from_numer_denom_ms(self.delay_ms, 1));
            encoder
                .encode_frame(frame)
                .map_err(|e| RenderError::Write {
                    path: path.display().to_string(),
                    message: e.to_string(),
                })?;
        }
        Ok(())
    }

    /// Finishes the GIF; returns every file written.
    pub fn finish(mut self) -> Vec<PathBuf> {
        if let Some((path, encoder)) = self.gif.take() {
            drop(encoder);
            self.written.push(path);
        }
        self.written
    }
}
