//! The robot seam: what a robot tells the learner about its observations, and what the learner
//! may tell it to do (ARCHITECTURE.md, "The seams").
//!
//! A [`Robot`] names its channels in a [`Legend`] (a [`ChannelSpec`] per channel: unit, range,
//! kind; and the sensor cycle), lists its discrete actions in an [`ActionSet`] (each a low-level
//! [`Command`]), and turns one command into one cycle and the [`Observation`] that follows. The
//! legends and action sets of the two robots of the thesis are here: [`critterbot_legend`] with
//! [`critterbot_actions`] and [`critterbot_light_seeking_actions`], and [`create_legend`] with
//! [`create_actions`]. [`ScriptedRobot`] replays a fixed list of observations, for tests.
//!
//! What crosses from a scenario into a simulated world is here too: the scripted
//! [`WorldEvent`]s, a robot's [`Pose2`], the [`Landmark`]s, a [`CameraPose`], and the
//! [`SimulatedRobot`] trait that offers them; and a [`SceneDescription`], the plain data a
//! renderer draws a simulated world from.
//!
//! This module depends on serde only: it knows nothing of learning (`horde`), physics (`sim`)
//! or serial ports (`oi`); they meet here.

mod command;
mod create_legend;
mod critterbot_legend;
mod error;
mod legend;
mod observation;
mod scene;
mod scripted;
mod seam;
mod world;

pub use command::{ActionSet, Command};
pub use create_legend::{
    CREATE_CYCLE_SECONDS, CREATE_DRIVE_VELOCITY, CREATE_MAX_WHEEL_VELOCITY, CREATE_ROTATE_VELOCITY,
    CREATE_URDF, create_actions, create_legend,
};
pub use critterbot_legend::{
    CRITTERBOT_BACKWARD_TURN_VOLTAGE, CRITTERBOT_CYCLE_SECONDS, CRITTERBOT_DRIVE_VOLTAGE,
    CRITTERBOT_LIGHT_SEEKING_WHEEL_SPEED, CRITTERBOT_MAX_VOLTAGE, CRITTERBOT_TRANSLATION_SPEED,
    CRITTERBOT_TURN_RATE, CRITTERBOT_TURN_VOLTAGE, CRITTERBOT_URDF, CRITTERBOT_WHEEL_ANGLES_DEG,
    critterbot_actions, critterbot_legend, critterbot_light_seeking_actions,
    critterbot_xytheta_actions,
};
pub use error::RobotError;
pub use legend::{ChannelKind, ChannelSpec, Legend, OutOfRange};
pub use observation::Observation;
pub use scene::{
    DockLook, FloorPatch, LampLook, ObstacleLook, PlacedRobot, RobotBody, SceneDescription,
    SurfaceLook, TapeStrip, Walls,
};
pub use scripted::ScriptedRobot;
pub use seam::Robot;
pub use world::{CameraPose, Landmark, Pose2, SimulatedRobot, WorldEvent};
