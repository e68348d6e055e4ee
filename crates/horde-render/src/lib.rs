//! Headless rendering (ARCHITECTURE.md): pictures of the twin's pen and robots, for people
//! (snapshots and run videos with overlays, thesis Figs. 6.6–6.7) and for the Create's camera
//! (thesis §9.2: pixels as features).
//!
//! - [`Scene`] is the pen as triangles — floor regions coloured by surface, tape, walls, the
//!   lamp lit or dark, the dock, obstacles — plus robots drawn from their URDF visuals
//!   ([`RobotVisual`]) at their poses, built from a
//!   [`SceneDescription`](horde_robot::SceneDescription) that the simulator fills in.
//! - [`Renderer`] draws a scene with wgpu on whatever adapter there is, Mesa's software
//!   rasterisers included, into an [`image::RgbImage`]; [`View`] is a top-down orthographic
//!   view, a chase view, or a [`CameraPose`].
//! - `overlay` draws on the CPU into rendered images: a robot's trail, coloured by a demon's
//!   prediction, and prediction bars, through an [`RgbCanvas`] (an RGB buffer as an
//!   `embedded-graphics` draw target, which plots can draw on too); [`FrameWriter`] writes
//!   numbered PNGs and animated GIFs.
//! - [`PixelSampler`] picks camera pixels at random (seeded) and reads their colour channels,
//!   the raw inputs of the thesis's pixel features (§9: 100 random pixels × 16 bins).
//!
//! This room draws plain descriptions and knows nothing of the simulator; neither `sim` nor
//! `horde` knows it exists.

mod canvas;
mod error;
mod overlay;
mod pixels;
mod renderer;
mod scene;
mod video;
mod view;

pub use canvas::RgbCanvas;
pub use error::RenderError;
pub use overlay::{Bar, Overlay, TrailPoint, draw_bars, draw_trail, prediction_color};
pub use pixels::{PixelSampler, pixel_channel_name};
pub use renderer::{MAX_SIDE, Renderer};
pub use scene::{Part, RobotVisual, Scene, Vertex, palette};
pub use video::{FrameWriter, save_png};

pub use horde_robot::CameraPose;
use horde_robot::{Pose2, SceneDescription};
pub use view::{VIEW_NAMES, View, project};

/// How fast `renderer` draws `pen` with the Critterbot (turning a little each frame, the scene
/// rebuilt and the image read back every time) from `view`, at `width` × `height`, measured
/// for at least `seconds` and 5 frames: frames per second.
pub fn frames_per_second(
    renderer: &mut Renderer,
    pen: &SceneDescription,
    camera: bool,
    width: u32,
    height: u32,
    seconds: f64,
) -> Result<f64, RenderError> {
    let robot = RobotVisual::critterbot();
    let started = std::time::Instant::now();
    let mut frames = 0u32;
    while frames < 5 || started.elapsed().as_secs_f64() < seconds {
        let pose = Pose2::new(1.0, 1.0, 0.01 * f64::from(frames));
        let scene = Scene::pen(pen).with_robot(&robot, pose);
        let (view, w, h) = if camera {
            let c = CameraPose::critterbot_front(pose);
            (View::Camera(c), c.width, c.height)
        } else {
            let view = View::TopDown {
                size: pen.size,
                margin: 0.08,
            };
            (view, width, height)
        };
        std::hint::black_box(renderer.render(&scene, &view, w, h)?);
        frames += 1;
    }
    Ok(f64::from(frames) / started.elapsed().as_secs_f64())
}
