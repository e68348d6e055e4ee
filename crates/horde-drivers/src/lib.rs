//! Real robots through the [`Robot`](horde_robot::Robot) trait, and the twin as a real robot
//! (ARCHITECTURE.md, "The seams").
//!
//! - [`CreateDriver`]: the iRobot Create over its Open Interface on a serial port or a socket,
//!   with a watchdog, reconnection and the cycle-time rule.
//! - [`VirtualCreate`]: any robot with the Create's legend served over the Open Interface, at the
//!   robot's 15 ms cycle and the cable's baud rate — the twin as a virtual Create.
//! - [`KinematicCreate`]: a small kinematic Create, for the tests and for the virtual port when
//!   no physics is wanted.
//! - [`Transport`] and [`Link`]: the byte streams they run over ([`SerialLink`], [`TcpLink`]).
//! - [`critterbot_protocol`]: the Critterbot's wire protocol and where its driver plugs in
//!   (also at its older path, `critterbot`).
//!
//! This room depends on `oi`, `robot` and the serialport crate; it knows nothing of learning or
//! physics.

pub mod oi;

mod create_driver;
mod create_packets;
pub mod critterbot_protocol;
mod error;
mod kinematic;
mod transport;
mod virtual_create;

pub use create_driver::{
    CreateDriver, CreateDriverOptions, DriveMode, LinkEvent, LinkReport, describe_parse_event,
};
pub use create_packets::{CREATE_STREAM_PACKETS, CREATE_WHEEL_BASE_MM, CreateChannels};
/// The Critterbot's wire protocol, at its older path.
pub use critterbot_protocol as critterbot;
pub use error::DriverError;
/// A [`KinematicCreate`]'s pose: the robot seam's, metres and radians.
pub use horde_robot::Pose2 as Pose;
pub use kinematic::{CREATE_RADIUS, KinematicCreate};
pub use transport::{Link, SerialLink, TcpLink, Transport, is_timeout};
pub use virtual_create::{
    ServeEnd, VirtualCreate, VirtualCreateOptions, VirtualStatus, drive_wheels,
};
