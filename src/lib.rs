//! Horde twin: the Horde architecture of general value functions learned online from a robot's
//! sensorimotor stream.
//!
//! The [`horde`] module is the learning core. It depends on nothing but maths crates, so demons
//! written against it run unchanged on logs, in simulation and on hardware.

pub mod bench;
pub mod drivers;
pub mod horde;
pub mod oi;
pub mod render;
pub mod reproduce;
pub mod robot;
pub mod scenario;
pub mod sim;
pub mod study;
