//! Horde twin: the Horde architecture of general value functions learned online from a robot's
//! sensorimotor stream, and a digital twin of the robots it first ran on.
//!
//! This crate is the facade of the workspace: each room of the project is a crate of its own
//! (ARCHITECTURE.md draws who may depend on whom), re-exported here under its room's name so that
//! one dependency reaches all of them.
//!
//! - [`horde`] (`horde-core`) is the learning core. It depends on nothing but maths crates, so
//!   demons written against it run unchanged on logs, in simulation and on hardware.
//! - [`robot`] (`horde-robot`) is the seam every robot implements.
//! - [`sim`] (`horde-sim`) is the digital twin; [`render`] (`horde-render`) draws it headless.
//! - [`oi`] and [`drivers`] (`horde-drivers`) speak the iRobot Open Interface to a real Create or
//!   serve the twin as one.
//! - [`scenario`] (`horde-scenario`) reads scenarios and runs them; [`reproduce`] writes the
//!   reproduction table; [`study`] (`horde-study`) is the GTD(λ) study of thesis chapter 7.

pub use horde_core as horde;
pub use horde_core::bench;
pub use horde_drivers as drivers;
pub use horde_drivers::oi;
pub use horde_render as render;
pub use horde_robot as robot;
pub use horde_scenario as scenario;
pub use horde_scenario::reproduce;
pub use horde_sim as sim;
pub use horde_study as study;
