//! What a scenario asks of a simulated world, and what it gets back: the scripted
//! [`WorldEvent`]s it carries out, the [`Pose2`] of a robot on the floor, the [`Landmark`]s a
//! control test aims for, where a robot's [`CameraPose`] looks, and the [`SimulatedRobot`]
//! trait that a simulated robot implements to offer all of them (thesis §8.4: the lamp switched
//! off, §9: a load added to the Create).
//!
//! The learner never sees any of this: it is ground truth, for reports, pictures and control
//! tests. A robot that is not simulated (a replay, a serial driver) simply does not implement
//! [`SimulatedRobot`].

use serde::{Deserialize, Serialize};

use super::error::RobotError;
use super::scene::SceneDescription;
use super::seam::Robot;

/// A pose on the floor: m, m, rad counter-clockwise from east.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose2 {
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// A point of the robot's base frame (x forward, y left, z up) in the world frame.
    pub fn point_to_world(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.theta.sin_cos();
        [
            self.x + c * p[0] - s * p[1],
            self.y + s * p[0] + c * p[1],
            p[2],
        ]
    }

    /// A direction of the robot's base frame in the world frame.
    pub fn direction_to_world(&self, d: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.theta.sin_cos();
        [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
    }
}

/// A scripted change of the simulated world.
#[derive(Clone, Debug, PartialEq)]
pub enum WorldEvent {
    LampOff,
    LampOn,
    AddLoad,
    RemoveLoad,
    ChangeFloor(String),
    /// A fully charged battery is put in.
    ReplaceBattery,
}

/// A place in a simulated world that a policy may aim for, or a report may measure from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Landmark {
    /// The first lamp, on the floor under it.
    Lamp,
    /// The charging dock's contact plate.
    Dock,
    /// The middle of the pen.
    Centre,
}

impl Landmark {
    /// Every landmark.
    pub const ALL: [Landmark; 3] = [Landmark::Lamp, Landmark::Dock, Landmark::Centre];

    /// Its name in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            Landmark::Lamp => "lamp",
            Landmark::Dock => "dock",
            Landmark::Centre => "centre",
        }
    }

    /// The landmark called `name`, if there is one.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }
}

/// A camera in the world frame (x east, y north, z up, metres): where it is, where it looks,
/// which way is up in its image, and its vertical field of view; `width` × `height` pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    pub position: [f64; 3],
    /// The unit direction of the optical axis.
    pub forward: [f64; 3],
    /// The unit direction of the image's up, perpendicular to `forward`.
    pub up: [f64; 3],
    pub vertical_fov_deg: f64,
    pub width: u32,
    pub height: u32,
}

impl CameraPose {
    /// A camera mounted on a robot at `pose`: `mount` is its position in the robot's base
    /// frame (x forward, y left, z up from the floor), looking forward and `pitch_deg` down.
    pub fn on_robot(pose: Pose2, mount: [f64; 3], pitch_deg: f64, width: u32, height: u32) -> Self {
        let (s, c) = pose.theta.sin_cos();
        let (sp, cp) = pitch_deg.to_radians().sin_cos();
        Self {
            position: [
                pose.x + c * mount[0] - s * mount[1],
                pose.y + s * mount[0] + c * mount[1],
                mount[2],
            ],
            forward: [c * cp, s * cp, -sp],
            up: [c * sp, s * sp, cp],
            vertical_fov_deg: 45.0,
            width,
            height,
        }
    }

    /// A front camera for the Critterbot, which had none (the Create's is its
    /// [`SimulatedRobot::camera`]): 160 × 120 pixels like the Create's, from the front of the
    /// body, 0.2 m up, looking forward and 5° down.
    pub fn critterbot_front(pose: Pose2) -> Self {
        Self::on_robot(pose, [0.165, 0.0, 0.2], 5.0, 160, 120)
    }
}

/// What a scenario asks of a simulated robot beyond the [`Robot`] seam: to carry out the
/// scripted changes of its world, and to tell the ground truth that reports, pictures and
/// control tests need.
pub trait SimulatedRobot: Robot {
    /// Carries out a scripted change of the world, at the start of a tick. Errors: an event
    /// this robot cannot carry out (a load on a robot without a cargo bay), or a world without
    /// what it names (a lamp, a floor surface).
    fn apply(&mut self, event: &WorldEvent) -> Result<(), RobotError>;

    /// Where the robot is, in the world's frame.
    fn pose(&self) -> Pose2;

    /// Picks the robot up and puts it down at `pose`, at rest (the start of a test episode).
    /// Errors: it would overlap something there.
    fn place(&mut self, pose: Pose2) -> Result<(), RobotError>;

    /// Where `landmark` is on the floor plan, m; `None` where the world has none.
    fn landmark(&self, landmark: Landmark) -> Option<[f64; 2]>;

    /// The inner floor, m: x then y.
    fn floor_size(&self) -> [f64; 2];

    /// Its front camera, where it has one.
    fn camera(&self) -> Option<CameraPose> {
        None
    }

    /// What a picture of the world shows now: the pen, its lamps as they are, and this robot
    /// at its pose.
    fn scene(&self) -> SceneDescription;
}
