//! The digital twin (ARCHITECTURE.md): the thesis's pen and the RLAI Critterbot in
//! it, simulated with rapier, behind the [`Robot`](horde_robot::Robot) seam.
//!
//! - [`Pen`] is the world as data (`assets/pen.toml`: walls, room light, lamps, the charging
//!   dock and its 50 Hz IR pulse, magnetic dipoles, tape, floor surfaces and regions,
//!   obstacles), validated once; [`World`] is that pen in rapier (Z up, gravity −Z,
//!   [`PHYSICS_STEP`] = 5 ms) with its lamps and room light switching at run time.
//! - [`CritterbotModel`] is the robot read from `urdf/critterbot.urdf` (through rapier3d-urdf
//!   and the urdf-rs it re-exports): the comma-shaped chassis, three omni wheels at the robot
//!   seam's angles, and every sensor's mount.
//! - [`SimCritterbot`] implements [`Robot`](horde_robot::Robot): per-wheel DC motors with
//!   back-EMF and a wheel-velocity PID (voltage, wheel-velocity, X-Y-θ and discrete commands),
//!   traction along each rim and free rollers across it, floor friction by region, winding
//!   temperatures with the firmware's overheating cut-out, a battery that sags and drains and
//!   charges on the dock, and all 56 channels of
//!   [`critterbot_legend`](horde_robot::critterbot_legend) from physical models (see
//!   `critterbot_sensors`). [`SimConfig`] holds every parameter; [`SimConfig::ideal`]
//!   switches noise and imperfections off. The same seed gives the same observation stream,
//!   bit for bit.
//! - [`CreateModel`] is the iRobot Create read from `urdf/create.urdf`: the round body with its
//!   cargo bay, two drive wheels on one axle, the caster, and the bumper, cliff, wall, beacon
//!   receiver and camera mounts. [`SimCreate`] implements [`Robot`](horde_robot::Robot) with
//!   [`create_legend`](horde_robot::create_legend): differential drive under Drive Direct with
//!   the firmware's velocity control, tyre slip, a cargo load that makes turning draw more
//!   current, bumpers from contacts, wheel drops, the side wall and cliff sensors (the tape),
//!   the Home Base's beacon codes, odometry, a battery that drains and charges on the dock, all
//!   in 15 ms packets; [`CameraPose`] is where its camera looks, for a renderer. Its parameters
//!   are [`SimConfig`]'s `create` table ([`CreateParams`]).
//! - Both robots stand on one `chassis` (the body in its world: pose, velocity, the overlap
//!   check, being put down elsewhere, the dock's contacts) and implement
//!   [`SimulatedRobot`](horde_robot::SimulatedRobot): the scripted world events, their pose,
//!   the pen's landmarks, and the scene a renderer draws ([`World::scene`], [`Pen::scene`]).
//! - [`RecoverToCentre`] (thesis §8.4.1) is the excursions' recovery, a behaviour that needs only
//!   the observation.
//!
//! This module knows nothing of learning (`horde`); it meets the learner only through the robot
//! seam.

mod battery;
mod behaviour;
mod chassis;
mod config;
mod create;
mod create_config;
mod create_model;
mod create_sensors;
mod critterbot;
mod critterbot_sensors;
mod drive;
mod error;
mod model;
mod motor;
mod pen;
mod seam;
mod world;

pub use battery::{BatteryParams, ChargeState};
pub use behaviour::{RecoverToCentre, RecoveryParams};
pub use config::{IrDistanceParams, NoiseParams, Pose2, RealismParams, SimConfig};
pub use create::SimCreate;
pub use create_config::{
    BeaconParams, CliffSensorParams, CreateNoiseParams, CreateParams, WallSensorParams,
};
pub use create_model::{CREATE_URDF, CameraMount, CreateModel, DriveWheel};
pub use create_sensors::{BUMPER_FORCE, BUMPER_OVERLAP_DEG};
pub use critterbot::SimCritterbot;
pub use error::SimError;
pub use model::{CRITTERBOT_URDF, ChassisModel, CritterbotModel, Mount, RobotModel, Wheel};
pub use motor::{MotorParams, PidParams, ThermalParams};
pub use pen::{
    DockData, EarthFieldData, FloorData, LampData, LampSwitch, MagnetData, ObstacleData, Pen,
    PenData, RLAI_PEN_TOML, RegionData, RoomData, RoomSwitch, SurfaceData, TapeData, WallData,
};
pub use world::{PHYSICS_STEP, World};

/// Where a camera is and where it looks, and a pose on the floor: the robot seam's.
pub use horde_robot::CameraPose;

/// Compile-time check: the simulated robots can cross threads.
const _: () = {
    fn send<T: Send>() {}
    let _ = send::<SimCritterbot>;
    let _ = send::<SimCreate>;
};
