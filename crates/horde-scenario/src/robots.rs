//! Which robot a scenario drives, and the one place where a robot is built from its spec:
//! [`build_robot`]. A replay robot ([`ReplayRobot`]), the simulated Critterbot
//! (`horde_sim::SimCritterbot`) and the simulated Create (`horde_sim::SimCreate`) are built
//! here.

use std::sync::Arc;

use super::config::WorldEvent;
use super::log::LogData;
use horde_robot::{
    ActionSet, Command, Landmark, Legend, Observation, Robot, RobotError, ScriptedRobot,
    SimulatedRobot,
};
use horde_sim::Pose2;

/// A robot as a scenario drives it: a [`Robot`], plus the scripted changes of its world
/// (`[[events]]` such as `lamp_off`) and the ground truth that only a simulated robot has
/// ([`SimulatedRobot`]).
pub trait ScenarioRobot: Robot {
    /// The robot as a simulated one, where it is one.
    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        None
    }

    /// The robot as a simulated one, where it is one, to change its world.
    fn simulated_mut(&mut self) -> Option<&mut dyn SimulatedRobot> {
        None
    }

    /// Carries out a scripted change of the world, at the start of a tick.
    fn apply(&mut self, event: &WorldEvent) -> Result<(), RobotError> {
        match self.simulated_mut() {
            Some(robot) => robot.apply(event),
            None => Err(RobotError::Device {
                robot: self.legend().robot().to_owned(),
                message: format!("{event:?} changes a simulated world, and this robot is not one"),
            }),
        }
    }

    /// Where the robot is, in the world's frame (m, radians): ground truth that only a
    /// simulated robot knows, for reports (trajectories) and control tests. The learner never
    /// sees it.
    fn pose(&self) -> Option<Pose2> {
        self.simulated().map(|robot| robot.pose())
    }

    /// Picks the robot up and puts it down at `pose`, at rest (the start of a test episode).
    fn place(&mut self, pose: Pose2) -> Result<(), RobotError> {
        match self.simulated_mut() {
            Some(robot) => robot.place(pose),
            None => Err(RobotError::Device {
                robot: self.legend().robot().to_owned(),
                message: format!("cannot be put at {pose:?}: only a simulated robot can be placed"),
            }),
        }
    }

    /// The floor position of a landmark of the world (`lamp`, `dock`, `centre`), m.
    fn landmark(&self, name: &str) -> Option<[f64; 2]> {
        self.simulated()?.landmark(Landmark::from_name(name)?)
    }

    /// The simulated world and where the robot is in it, read-only, for pictures; `None` for a
    /// robot that is not simulated.
    fn sim_view(&self) -> Option<SimView<'_>> {
        None
    }
}

/// What a picture of a simulated robot needs: its world (the pen, the lamps now) and its pose.
#[derive(Clone, Copy, Debug)]
pub struct SimView<'a> {
    pub world: &'a horde_sim::World,
    pub pose: horde_sim::Pose2,
    /// Which simulated robot it is.
    pub kind: SimulatedKind,
    /// Its front camera, where it has one (the Create); the Critterbot gets a stand-in.
    pub camera: Option<horde_render::CameraPose>,
}

impl<'a> SimView<'a> {
    /// The view of `robot`, of kind `kind`, in `world`.
    fn of(robot: &dyn SimulatedRobot, world: &'a horde_sim::World, kind: SimulatedKind) -> Self {
        Self {
            world,
            pose: robot.pose(),
            kind,
            camera: robot.camera(),
        }
    }
}

impl ScenarioRobot for ScriptedRobot {}

/// A simulated robot of the digital twin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SimulatedKind {
    Critterbot,
    Create,
}

impl SimulatedKind {
    /// The kind's name in a scenario.
    pub fn name(self) -> &'static str {
        match self {
            SimulatedKind::Critterbot => "critterbot",
            SimulatedKind::Create => "create",
        }
    }
}

impl SimulatedKind {
    /// Whether the simulator has this robot: both the Critterbot and the Create are simulated.
    /// (A kind that is not would let a scenario validate everything else and then stop at its
    /// `kind`.)
    pub fn available(self) -> bool {
        matches!(self, SimulatedKind::Critterbot | SimulatedKind::Create)
    }
}

/// Where a replay's legend came from.
#[derive(Clone, Debug, PartialEq)]
pub enum LegendSource {
    /// Channels listed in the scenario.
    Scenario,
    /// A JSON file (a run's `robot.json`, or a bare legend).
    File(std::path::PathBuf),
    /// The CSV header, with each channel's range taken from its readings.
    Inferred,
    /// The simulated robot the scenario names (a log of that robot replayed in its place).
    Robot(String),
}

/// A recorded log, ready to replay: the legend and actions it is read with, and what each row
/// recorded.
#[derive(Debug)]
pub struct Replay {
    pub log: LogData,
    pub legend: Legend,
    pub actions: ActionSet,
    pub legend_source: LegendSource,
    /// For each channel of the legend, its column in the log.
    pub columns: Vec<usize>,
    /// The action index of each row (0 when the log records no action; unused on the last row).
    pub recorded_actions: Vec<usize>,
    /// `μ(A_t|S_t)` of each row, when the log records it.
    pub recorded_mu: Option<Vec<f64>>,
}

impl Replay {
    /// The observation of row `row`.
    pub fn observation(&self, row: usize) -> Observation {
        let values = self.log.row(row);
        Observation::new(
            self.log.time[row],
            self.columns.iter().map(|&c| values[c]).collect(),
        )
    }
}

/// What a scenario says about its robot, validated.
#[derive(Clone, Debug)]
pub enum RobotSpec {
    /// A simulated robot, advanced one control period per tick.
    Simulated {
        kind: SimulatedKind,
        control_period: f64,
        /// The discrete actions the robot is driven with (its built-in set, or one chosen by
        /// `action_set`).
        actions: ActionSet,
        /// The front camera's pixels as extra channels (`[robot.camera]`).
        camera: Option<CameraSpec>,
        /// The pen (`[world]`); `None` is the bundled one, `assets/pen.toml`.
        pen: Option<Arc<horde_sim::Pen>>,
    },
    /// A log, replayed row by row.
    Replay(Arc<Replay>),
    /// The iRobot Create through its serial driver (`kind = "create-serial"`): a real robot, or
    /// the twin's virtual Create on a pseudo-terminal or a socket.
    Serial(SerialSpec),
}

/// Where a `create-serial` robot is, and how it is driven.
#[derive(Clone, Debug, PartialEq)]
pub struct SerialSpec {
    pub target: SerialTarget,
    pub mode: horde_drivers::DriveMode,
    pub control_period: f64,
}

/// A serial port or a TCP address.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SerialTarget {
    Port { path: String, baud: u32 },
    Tcp(String),
}

impl SerialTarget {
    /// The link the driver opens.
    pub fn link(&self) -> std::io::Result<Box<dyn horde_drivers::Link>> {
        Ok(match self {
            SerialTarget::Port { path, baud } => {
                Box::new(horde_drivers::SerialLink::new(path.clone(), *baud))
            }
            SerialTarget::Tcp(addr) => Box::new(horde_drivers::TcpLink::new(addr)?),
        })
    }

    /// In words, for messages.
    pub fn describe(&self) -> String {
        match self {
            SerialTarget::Port { path, baud } => format!("serial port {path} at {baud} baud"),
            SerialTarget::Tcp(addr) => format!("tcp {addr}"),
        }
    }
}

/// A robot on the other end of a cable carries out no world events: the default refusal.
impl ScenarioRobot for horde_drivers::CreateDriver {}

/// The kinematic Create has no lamps, loads or floors to change.
impl ScenarioRobot for horde_drivers::KinematicCreate {}

/// Opens the serial driver a scenario names.
fn build_serial(spec: &SerialSpec) -> Result<Box<dyn ScenarioRobot>, RobotError> {
    let device = |message: String| RobotError::Device {
        robot: "create".into(),
        message,
    };
    let link = spec
        .target
        .link()
        .map_err(|e| device(format!("{}: {e}", spec.target.describe())))?;
    let options = horde_drivers::CreateDriverOptions {
        mode: spec.mode,
        control_period: spec.control_period,
        ..horde_drivers::CreateDriverOptions::default()
    };
    let driver =
        horde_drivers::CreateDriver::connect(link, options).map_err(|e| device(e.to_string()))?;
    Ok(Box::new(driver))
}

/// `[robot.camera]`, resolved: which pixels of the front camera join the observation.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraSpec {
    pub sampler: horde_render::PixelSampler,
}

/// Builds the robot a scenario names. `seed` seeds whatever is random in a simulated world.
///
/// This is the seam where the simulator plugs in. A simulated robot
/// - implements [`Robot`] with the legend and actions of `horde_robot::critterbot_legend()` /
///   `critterbot_actions()` (or `create_legend()` / `create_actions()`), every observation one
///   reading per legend channel, its time in simulated seconds;
/// - advances the world by exactly `control_period` seconds per [`Robot::step`] (physics
///   sub-steps inside), so that learning and physics never drift apart;
/// - is deterministic given `seed`: the same seed and commands give the same observations, bit
///   for bit;
/// - implements [`ScenarioRobot::apply`] for the scripted [`WorldEvent`]s (lamp off/on, a load
///   added/removed, the floor changed).
///
/// and [`SimulatedKind::available`] says which kinds the simulator has.
pub fn build_robot(spec: &RobotSpec, seed: u64) -> Result<Box<dyn ScenarioRobot>, RobotError> {
    match spec {
        RobotSpec::Simulated {
            kind: SimulatedKind::Critterbot,
            control_period,
            actions,
            camera,
            pen,
        } => {
            let config = horde_sim::SimConfig {
                control_period: *control_period,
                ..horde_sim::SimConfig::with_seed(seed)
            };
            let pen = pen.as_deref().cloned().unwrap_or_else(horde_sim::Pen::rlai);
            let model = horde_sim::CritterbotModel::critterbot();
            let robot = horde_sim::SimCritterbot::new(pen, model, config)
                .map_err(|e| RobotError::Device {
                    robot: "critterbot".into(),
                    message: e.to_string(),
                })?
                .with_actions(actions.clone());
            with_camera(Box::new(robot), camera)
        }
        RobotSpec::Simulated {
            kind: SimulatedKind::Create,
            control_period,
            camera,
            pen,
            ..
        } => {
            let config = horde_sim::SimConfig {
                control_period: *control_period,
                ..horde_sim::SimConfig::create(seed)
            };
            let pen = pen.as_deref().cloned().unwrap_or_else(horde_sim::Pen::rlai);
            let model = horde_sim::CreateModel::create();
            let robot =
                horde_sim::SimCreate::new(pen, model, config).map_err(|e| RobotError::Device {
                    robot: "create".into(),
                    message: e.to_string(),
                })?;
            with_camera(Box::new(robot), camera)
        }
        RobotSpec::Replay(replay) => Ok(Box::new(ReplayRobot::new(Arc::clone(replay)))),
        RobotSpec::Serial(spec) => build_serial(spec),
    }
}

/// `robot`, with its front camera's pixels as extra channels when the scenario asks for them.
fn with_camera(
    robot: Box<dyn ScenarioRobot>,
    camera: &Option<CameraSpec>,
) -> Result<Box<dyn ScenarioRobot>, RobotError> {
    match camera {
        None => Ok(robot),
        Some(camera) => Ok(Box::new(super::camera::CameraRobot::new(
            robot,
            camera.sampler.clone(),
        )?)),
    }
}

/// A [`Robot`] over a recorded log: [`observe`](Robot::observe) gives the first row, each
/// [`step`](Robot::step) the next. The actions were taken when the log was recorded, so a step
/// accepts only the recorded action of its row (a runner that sends another has a bug, and is
/// told so); a step past the last row is [`RobotError::EndOfStream`].
#[derive(Debug)]
pub struct ReplayRobot {
    replay: Arc<Replay>,
    position: usize,
}

impl ReplayRobot {
    pub fn new(replay: Arc<Replay>) -> Self {
        Self {
            replay,
            position: 0,
        }
    }
}

/// A replay cannot change the world it recorded: the default refusal.
/// A replay stands in for a simulated robot when a simulated run is evaluated again (`horde eval
/// RUN_DIR`, `horde replay LOG`): the world events of its scenario happened in the run, and the
/// log already holds their effects, so they change nothing here. (A scenario that is a replay
/// itself cannot schedule them: see `[[events]]`.)
impl ScenarioRobot for ReplayRobot {
    fn apply(&mut self, _event: &WorldEvent) -> Result<(), RobotError> {
        Ok(())
    }
}

impl Robot for ReplayRobot {
    fn legend(&self) -> &Legend {
        &self.replay.legend
    }

    fn actions(&self) -> &ActionSet {
        &self.replay.actions
    }

    fn step(&mut self, command: &Command) -> Result<Observation, RobotError> {
        let replay = &self.replay;
        replay.actions.resolve(command)?;
        if let Command::Discrete(a) = command
            && replay.log.actions.is_some()
            && *a != replay.recorded_actions[self.position]
        {
            return Err(RobotError::Device {
                robot: replay.legend.robot().to_owned(),
                message: format!(
                    "row {} of the log recorded action {} but the loop sent action {a}",
                    self.position, replay.recorded_actions[self.position]
                ),
            });
        }
        let next = self.position + 1;
        if next >= replay.log.len() {
            return Err(RobotError::EndOfStream {
                steps: self.position,
            });
        }
        self.position = next;
        Ok(replay.observation(next))
    }

    fn observe(&mut self) -> Result<Observation, RobotError> {
        if self.replay.log.is_empty() {
            return Err(RobotError::EndOfStream { steps: 0 });
        }
        Ok(self.replay.observation(self.position))
    }
}

/// The simulated Critterbot carries out the world events of a scenario.
impl ScenarioRobot for horde_sim::SimCritterbot {
    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        Some(self)
    }

    fn simulated_mut(&mut self) -> Option<&mut dyn SimulatedRobot> {
        Some(self)
    }

    fn sim_view(&self) -> Option<SimView<'_>> {
        Some(SimView::of(self, self.world(), SimulatedKind::Critterbot))
    }
}

/// The simulated Create carries out the world events of a scenario, its load included.
impl ScenarioRobot for horde_sim::SimCreate {
    fn simulated(&self) -> Option<&dyn SimulatedRobot> {
        Some(self)
    }

    fn simulated_mut(&mut self) -> Option<&mut dyn SimulatedRobot> {
        Some(self)
    }

    fn sim_view(&self) -> Option<SimView<'_>> {
        Some(SimView::of(self, self.world(), SimulatedKind::Create))
    }
}
