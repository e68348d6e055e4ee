//! The [`Robot`] trait: the one seam between the learning loop and whatever produces
//! observations — the simulated Critterbot and Create, a log replay, the serial Create driver
//! (ARCHITECTURE.md, "The seams"). A scenario picks a robot by name and nothing else changes.

use super::command::{ActionSet, Command};
use super::error::RobotError;
use super::legend::Legend;
use super::observation::Observation;

/// A robot that the lockstep loop can drive: it names its channels, lists its discrete actions,
/// and turns one command into one cycle of motion and the observation that follows.
///
/// The loop calls [`observe`](Self::observe) once for the first tick, then
/// [`step`](Self::step) once per tick. In simulation a step advances the world by exactly one
/// control period, so a seed reproduces a run bit for bit. On a real robot a step runs against
/// the wall clock; a tick that overran its cycle kept the last command in force, and the robot
/// counts it in [`missed_cycles`](Self::missed_cycles).
///
/// Object safe, so a scenario can hold a `Box<dyn Robot>`; `Send`, so the loop can run on a
/// thread of its own.
pub trait Robot: Send {
    /// The robot's channels and cycle. Every observation it returns has one reading per channel.
    fn legend(&self) -> &Legend;

    /// The robot's discrete actions, which [`Command::Discrete`] indexes.
    fn actions(&self) -> &ActionSet;

    /// Applies `command` for one cycle and returns the observation at its end. A
    /// [`Command::Discrete`] is resolved through [`actions`](Self::actions) (out of range:
    /// [`RobotError::ActionOutOfRange`]); a mode the robot lacks is
    /// [`RobotError::UnsupportedCommand`].
    fn step(&mut self, command: &Command) -> Result<Observation, RobotError>;

    /// The current observation, without acting: what the first tick sees.
    fn observe(&mut self) -> Result<Observation, RobotError>;

    /// How many ticks overran their cycle (and so kept the previous command in force) since the
    /// robot started. Always 0 in lockstep simulation and replay.
    fn missed_cycles(&self) -> u64 {
        0
    }
}

/// Compile-time checks: `Robot` stays object safe, and a boxed robot can cross threads.
const _: () = {
    fn object_safe(_: &dyn Robot) {}
    fn send<T: Send + ?Sized>() {}
    fn boxed_is_send() {
        send::<Box<dyn Robot>>();
    }
    let _ = object_safe;
    let _ = boxed_is_send;
};
