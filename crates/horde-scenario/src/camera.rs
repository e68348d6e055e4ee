//! The front camera as observation channels (thesis §9.2): a simulated
//! robot wrapped so that every observation ends with the colour channels of a fixed set of
//! random camera pixels, rendered from the robot's pose each tick. The channels are ordinary
//! legend channels (`Camera.r042c117.R`, 0–255), so they are logged, replayed and tile-coded
//! (`[features] camera_bins = 16`) like any sensor, and the learning core never sees an image.

use super::config::WorldEvent;
use super::pictures::Painter;
use super::robots::{ScenarioRobot, SimView};
use horde_render::PixelSampler;
use horde_robot::{ActionSet, ChannelSpec, Command, Legend, Observation, Robot, RobotError};

/// A simulated robot whose observations carry camera pixels.
pub struct CameraRobot {
    inner: Box<dyn ScenarioRobot>,
    painter: Painter,
    sampler: PixelSampler,
    legend: Legend,
}

impl std::fmt::Debug for CameraRobot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraRobot")
            .field("robot", &self.legend.robot())
            .field("pixels", &self.sampler.pixels().len())
            .finish_non_exhaustive()
    }
}

/// The legend of `legend` with the channels of `sampler`'s pixels after its own.
pub fn with_camera_channels(legend: &Legend, sampler: &PixelSampler) -> Legend {
    let mut channels = legend.channels().to_vec();
    channels.extend(
        sampler
            .channel_names()
            .into_iter()
            .map(|name| ChannelSpec::integer(name, "", 0.0, 255.0)),
    );
    Legend::new(legend.robot(), channels, legend.cycle_seconds())
        .expect("pixel channels are named uniquely, apart from every sensor's")
}

impl CameraRobot {
    /// Wraps a simulated robot. Errors: it is not simulated, or no graphics adapter.
    pub fn new(inner: Box<dyn ScenarioRobot>, sampler: PixelSampler) -> Result<Self, RobotError> {
        let robot = inner.legend().robot().to_owned();
        let device = |message: String| RobotError::Device {
            robot: robot.clone(),
            message,
        };
        if inner.sim_view().is_none() {
            return Err(device("a camera needs a simulated robot".into()));
        }
        let painter = Painter::new().map_err(|e| device(format!("its camera: {e}")))?;
        let legend = with_camera_channels(inner.legend(), &sampler);
        Ok(Self {
            inner,
            painter,
            sampler,
            legend,
        })
    }

    fn with_pixels(&mut self, mut obs: Observation) -> Result<Observation, RobotError> {
        let device = |message: String| RobotError::Device {
            robot: self.legend.robot().to_owned(),
            message,
        };
        let sim = self
            .inner
            .sim_view()
            .ok_or_else(|| device("the robot is no longer simulated".into()))?;
        let image = self
            .painter
            .camera(&sim)
            .map_err(|e| device(format!("its camera: {e}")))?;
        self.sampler
            .read(&image, &mut obs.values)
            .map_err(|e| device(format!("its camera: {e}")))?;
        Ok(obs)
    }
}

impl Robot for CameraRobot {
    fn legend(&self) -> &Legend {
        &self.legend
    }

    fn actions(&self) -> &ActionSet {
        self.inner.actions()
    }

    fn step(&mut self, command: &Command) -> Result<Observation, RobotError> {
        let obs = self.inner.step(command)?;
        self.with_pixels(obs)
    }

    fn observe(&mut self) -> Result<Observation, RobotError> {
        let obs = self.inner.observe()?;
        self.with_pixels(obs)
    }

    fn missed_cycles(&self) -> u64 {
        self.inner.missed_cycles()
    }
}

impl ScenarioRobot for CameraRobot {
    fn apply(&mut self, event: &WorldEvent) -> Result<(), RobotError> {
        self.inner.apply(event)
    }

    fn sim_view(&self) -> Option<SimView<'_>> {
        self.inner.sim_view()
    }

    fn pose(&self) -> Option<horde_sim::Pose2> {
        self.inner.pose()
    }

    fn place(&mut self, pose: horde_sim::Pose2) -> Result<(), RobotError> {
        self.inner.place(pose)
    }

    fn landmark(&self, name: &str) -> Option<[f64; 2]> {
        self.inner.landmark(name)
    }
}
