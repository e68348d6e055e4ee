//! The errors of the drivers and the virtual ports. Messages name the link, so a report says
//! which cable or socket failed.

use std::time::Duration;

use thiserror::Error;

use crate::oi::OiError;
use horde_robot::RobotError;

/// Everything that can go wrong while opening a driver or serving a virtual robot.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum DriverError {
    #[error("{link}: {source}")]
    Io {
        link: String,
        #[source]
        source: std::io::Error,
    },
    #[error("no robot answered on {link} within {:.1} s: {reason}", waited.as_secs_f64())]
    NoRobot {
        link: String,
        waited: Duration,
        reason: String,
    },
    #[error("invalid driver option: {0}")]
    Option(String),
    #[error("open interface: {0}")]
    Oi(#[from] OiError),
    #[error("the robot behind the virtual port failed: {0}")]
    Robot(#[from] RobotError),
}
