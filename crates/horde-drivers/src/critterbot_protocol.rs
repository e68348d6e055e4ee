//! The Critterbot's wire protocol, and where its driver plugs in (thesis §3.3; RLPark's
//! `critterbot.environment.CritterbotConnection`, public).
//!
//! RLPark talks to the Critterbot's on-board computer through "Disco", a TCP protocol of named
//! "drops" in little-endian order. Each packet is the drop's name (an `i32` length and its
//! bytes), an `i32` data size, then the drop's fields in a fixed order:
//!
//! - `CritterStateDrop` (robot → client, every 10 ms): data source, time, power source, charge
//!   state, bus voltage, 3 battery voltages, per motor (×3) command, speed, current and
//!   temperature, acceleration x/y/z, magnetic field x/y/z, rotational velocity, 10 IR
//!   distances, 8 IR lights, 4 lights, 8 thermal sensors, 32 bump sensors, error flags, cycle
//!   time, monitor state.
//! - `CritterControlDrop` (client → robot): motor mode (wheel space, x-y-θ or voltage), three
//!   velocity commands, LED mode, 16 LED colours.
//!
//! What public material leaves open is the width of every field (RLPark's integer, time and
//! colour drops; the robot's `CritterStateDrop` size is asserted against a class of a separate
//! library that is not in the sources found), so a byte-exact driver cannot be written from it
//! without guessing; none is implemented here.
//!
//! **The adapter point.** A Critterbot driver implements [`Robot`](horde_robot::Robot) with
//! [`critterbot_legend`](horde_robot::critterbot_legend) and
//! [`critterbot_actions`](horde_robot::critterbot_actions): it opens a
//! [`Link`](super::Link) (a [`TcpLink`](super::TcpLink) to the robot's Disco port), decodes each
//! state drop into an [`Observation`](horde_robot::Observation) in legend order, and encodes the
//! learner's [`Command::WheelVelocities`](horde_robot::Command::WheelVelocities),
//! [`Command::XYTheta`](horde_robot::Command::XYTheta) or
//! [`Command::Voltages`](horde_robot::Command::Voltages) as a control drop. The
//! [`CritterbotWire`] trait is that codec; with it, the worker, watchdog, reconnection and
//! cycle-time rule of [`CreateDriver`](super::CreateDriver) carry over unchanged.

use horde_robot::{Command, Observation, RobotError};

/// The codec a Critterbot driver needs (see the module docs): frames of bytes to observations,
/// commands to frames.
pub trait CritterbotWire: Send {
    /// Consumes bytes as they arrive; returns the observations they completed.
    fn push(&mut self, bytes: &[u8]) -> Vec<Result<Observation, RobotError>>;

    /// The bytes that send `command` (a wheel-velocity, x-y-θ or voltage command).
    fn encode(&self, command: &Command) -> Result<Vec<u8>, RobotError>;
}
