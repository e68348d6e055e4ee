//! Headless rendering (DESIGN.md, "Rooms"): pictures of the twin's pen and robots, for people
//! (snapshots and run videos with overlays, thesis Figs. 6.6–6.7) and for the Create's camera
//! (SPEC §6, the UDE row: pixels as features).
//!
//! - [`Scene`] is the pen as triangles — floor regions coloured by surface, tape, walls, the
//!   lamp lit or dark, the dock, obstacles — plus robots drawn from their URDF visuals
//!   ([`RobotVisual`]) at their poses.
//! - [`Renderer`] draws a scene with wgpu on whatever adapter there is, Mesa's software
//!   rasterisers included, into an [`image::RgbImage`]; [`View`] is a top-down orthographic
//!   view, a chase view, or a [`CameraPose`].
//! - `overlay` draws on the CPU into rendered images: a robot's trail, coloured by a demon's
//!   prediction, and prediction bars; [`FrameWriter`] writes numbered PNGs and animated GIFs.
//! - [`PixelSampler`] picks camera pixels at random (seeded) and reads their colour channels,
//!   the raw inputs of the thesis's pixel features (§9: 100 random pixels × 16 bins).
//!
//! This room reads the simulator's state and never changes it; neither `sim` nor `horde` knows
//! it exists.

mod error;
mod overlay;
mod pixels;
mod renderer;
mod scene;
mod video;
mod view;

pub use error::RenderError;
pub use overlay::{Bar, Overlay, TrailPoint, draw_bars, draw_trail, prediction_color};
pub use pixels::{PixelSampler, pixel_channel_name};
pub use renderer::{MAX_SIDE, Renderer};
pub use scene::{Part, RobotVisual, Scene, Vertex, palette};
pub use video::{FrameWriter, save_png};
pub use view::{CameraPose, VIEW_NAMES, View, project};
