//! The robot seam: what a robot tells the learner about its observations, and what the learner
//! may tell it to do (DESIGN.md, "Key seams"; SPEC §5).
//!
//! A [`Robot`] names its channels in a [`Legend`] (a [`ChannelSpec`] per channel: unit, range,
//! kind; and the sensor cycle), lists its discrete actions in an [`ActionSet`] (each a low-level
//! [`Command`]), and turns one command into one cycle and the [`Observation`] that follows. The
//! legends and action sets of the two robots of the thesis are here: [`critterbot_legend`] with
//! [`critterbot_actions`] and [`critterbot_light_seeking_actions`], and [`create_legend`] with
//! [`create_actions`]. [`ScriptedRobot`] replays a fixed list of observations, for tests.
//!
//! This module depends on serde only: it knows nothing of learning (`horde`), physics (`sim`)
//! or serial ports (`oi`); they meet here.

mod command;
mod create;
mod critterbot;
mod error;
mod legend;
mod observation;
mod scripted;
mod seam;

pub use command::{ActionSet, Command};
pub use create::{
    CREATE_CYCLE_SECONDS, CREATE_DRIVE_VELOCITY, CREATE_MAX_WHEEL_VELOCITY, CREATE_ROTATE_VELOCITY,
    create_actions, create_legend,
};
pub use critterbot::{
    CRITTERBOT_BACKWARD_TURN_VOLTAGE, CRITTERBOT_CYCLE_SECONDS, CRITTERBOT_DRIVE_VOLTAGE,
    CRITTERBOT_LIGHT_SEEKING_WHEEL_SPEED, CRITTERBOT_MAX_VOLTAGE, CRITTERBOT_TRANSLATION_SPEED,
    CRITTERBOT_TURN_RATE, CRITTERBOT_TURN_VOLTAGE, CRITTERBOT_WHEEL_ANGLES_DEG, critterbot_actions,
    critterbot_legend, critterbot_light_seeking_actions, critterbot_xytheta_actions,
};
pub use error::RobotError;
pub use legend::{ChannelKind, ChannelSpec, Legend, OutOfRange};
pub use observation::Observation;
pub use scripted::ScriptedRobot;
pub use seam::Robot;
