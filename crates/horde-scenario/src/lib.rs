//! Scenarios: a TOML file names a robot, its behaviour, the features and the demons, what to
//! record and what to check; this module validates it ([`parse`]), builds the robot
//! ([`build_robot`]), runs the lockstep loop ([`run`]) and writes the log and reports
//! ([`report`]). It may use every other room of the crate (ARCHITECTURE.md).
//!
//! The pipeline follows fd/uv: serde reads the file into a raw mirror of the TOML (`Raw*`
//! structs, one file per table), which [`parse`] resolves into a validated [`Scenario`] — every
//! channel, action and demon name looked up, every number checked, the feature function and the
//! Horde built once — or a [`ScenarioError`] that reads `file:line:col: what is wrong, what is
//! allowed` (a mistyped name also says which valid one is nearest).
//! Nothing is written before a scenario is valid.

mod camera;
mod config;
mod control;
mod engine;
mod error;
mod excursions;
mod measures;
mod observers;
mod pictures;
pub mod plot;
pub mod policies;
mod robots;
mod runner;

mod action_event;
mod adaptive;
pub mod monitors;

pub mod demo;
pub mod log;
pub mod report;
pub mod reproduce;

pub use adaptive::UdeAdaptive;
pub use camera::CameraRobot;
pub use config::{
    Checks, ControlTest, DemonSpec, EventKind, Overrides, PredictionInput, RecordSpec, RobotFile,
    Scenario, ScheduledEvent, WorldEvent, parse, parse_reader, parse_str,
};
pub use control::{ControlSummary, EpisodeReport};
pub use engine::{
    Chosen, Engine, Learning, Observer, Parts, RUNAWAY, Start, StoredStream, Transition,
};
pub use error::{RunError, ScenarioError};
pub use excursions::{ExcursionScoring, ExcursionSpec};
pub use measures::{Measure, MeasureCheck, MeasureKind, Measures};
pub use observers::{Finish, RunEnd};
pub use pictures::{Painter, RenderSpec, SnapshotOptions, ViewKind, camera_of, snapshot};
pub use policies::{BehaviourSpec, WallFollower};
pub use report::RunReport;
pub use robots::{
    CameraSpec, LegendSource, Replay, ReplayRobot, RobotSpec, ScenarioRobot, SerialSpec,
    SerialTarget, SimView, SimulatedKind, build_robot,
};
pub use runner::{
    NoProgress, Progress, ProgressStatus, RunFile, RunOptions, RunOutcome, run, run_with_robot,
};
