//! The one error type of the robot seam, [`RobotError`]: a bad legend, action set or command, an
//! observation that does not fit its legend, and the failures of a robot while it runs. Every
//! message carries the offending value, so that a scenario's report can print it as it is.

use thiserror::Error;

/// Everything that can go wrong at the robot seam. Messages carry the offending value.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RobotError {
    #[error("a legend needs the name of its robot, and the name given is empty")]
    EmptyRobotName,
    #[error(
        "invalid channel name `{0}`: a name must be non-empty and made of ASCII letters, digits, `_`, `-` or `.`"
    )]
    InvalidChannelName(String),
    #[error("channel `{0}` is listed twice, so its name is ambiguous")]
    DuplicateChannel(String),
    #[error(
        "channel `{channel}` has range [{min}, {max}]: min and max must be finite and min < max"
    )]
    InvalidRange { channel: String, min: f64, max: f64 },
    #[error("channel `{channel}` is {kind} but has range [{min}, {max}]: {allowed}")]
    RangeDoesNotFitKind {
        channel: String,
        kind: &'static str,
        min: f64,
        max: f64,
        allowed: &'static str,
    },
    #[error("invalid cycle time {0} s: it must be finite and > 0")]
    InvalidCycle(f64),
    #[error("unknown channel `{name}` (known channels: {known})")]
    UnknownChannel { name: String, known: String },
    #[error(
        "the observation has {got} readings but the legend of `{robot}` has {expected} channels"
    )]
    WrongObservationLength {
        robot: String,
        expected: usize,
        got: usize,
    },
    #[error("channel `{channel}` reads {value}, which is not a finite number")]
    NonFiniteReading { channel: String, value: f64 },
    #[error("the observation's time is {0} s, which is not a finite number")]
    NonFiniteTime(f64),
    #[error(
        "an action set needs one command per name, but it has {names} names and {commands} commands"
    )]
    ActionCountMismatch { names: usize, commands: usize },
    #[error("action `{0}` is listed twice, so its name is ambiguous")]
    DuplicateAction(String),
    #[error("invalid action name `{0}`: it must be non-empty and contain no whitespace")]
    InvalidActionName(String),
    #[error(
        "action `{action}` maps to discrete action {index}: an action must map to a low-level command"
    )]
    NestedDiscrete { action: String, index: usize },
    #[error("a {mode} command holds {value}, which is not a finite number")]
    NonFiniteCommand { mode: &'static str, value: f64 },
    #[error("action {index} is out of range: the action set has {count} actions")]
    ActionOutOfRange { index: usize, count: usize },
    #[error("robot `{robot}` does not take {mode} commands (it takes: {supported})")]
    UnsupportedCommand {
        robot: String,
        mode: &'static str,
        supported: String,
    },
    #[error("a {mode} command for `{robot}` needs {expected} values, but it has {got}")]
    WrongCommandLength {
        robot: String,
        mode: &'static str,
        expected: usize,
        got: usize,
    },
    #[error("the observation stream ended after {steps} steps")]
    EndOfStream { steps: usize },
    #[error("robot `{robot}` failed: {message}")]
    Device { robot: String, message: String },
}
