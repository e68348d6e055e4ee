//! [`SimCritterbot`]: the Critterbot in its pen, behind the [`Robot`] seam.
//!
//! One [`Robot::step`] applies the command for one control period (the configuration's, e.g.
//! 100 ms = 20 physics steps of 5 ms) and returns the observation of the last 10 ms sensor
//! cycle. Each physics step: the drive mode turns the command into a voltage request per
//! motor (voltage mode: the command itself; wheel-velocity and X-Y-θ modes: the PID), the
//! overheating cut-out and the bus voltage limit it to the applied voltage, the omni drive
//! ([`super::drive`]) solves wheels and chassis together and hands rapier a force and torque,
//! rapier steps (the walls push back), and the windings, battery, dock contacts and the pen's
//! lamps move on. The sensor models are in [`super::critterbot_sensors`].

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rapier3d::prelude::RigidBodyHandle;

use super::battery::{Battery, BatteryParams, ChargeState, motor_power};
use super::chassis::{Chassis, GRAVITY, wrap};
use super::config::{Pose2, SimConfig};
use super::drive::{self, WheelInput};
use super::error::SimError;
use super::model::CritterbotModel;
use super::motor::{self, Pid, Thermal};
use super::pen::Pen;
use super::world::{PHYSICS_STEP, World};
use horde_robot::{
    ActionSet, CRITTERBOT_CYCLE_SECONDS, CRITTERBOT_MAX_VOLTAGE, Command, Legend, Observation,
    Robot, RobotError, critterbot_actions, critterbot_legend,
};

/// What the motors are asked to do this control period.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Drive {
    /// Voltage mode, V.
    Voltages([f64; 3]),
    /// Wheel-velocity mode (and X-Y-θ, through the inverse kinematics): rim speeds, m/s.
    WheelSpeeds([f64; 3]),
}

/// The channel positions in the legend, looked up once by name.
#[derive(Clone, Debug)]
pub(super) struct Channels {
    pub ir_distance: [usize; 10],
    pub light: [usize; 4],
    pub ir_light: [usize; 8],
    pub thermal: [usize; 8],
    pub rotational_velocity: usize,
    pub magnetic: [usize; 3],
    pub acceleration: [usize; 3],
    pub motor_speed: [usize; 3],
    pub motor_voltage: [usize; 3],
    pub motor_current: [usize; 3],
    pub motor_temperature: [usize; 3],
    pub last_motor_request: [usize; 3],
    pub overheating: usize,
    pub bus_voltage: usize,
    pub power_source: usize,
    pub charge_state: usize,
}

impl Channels {
    fn new(legend: &Legend) -> Result<Self, RobotError> {
        fn ring<const N: usize>(legend: &Legend, prefix: &str) -> Result<[usize; N], RobotError> {
            let mut out = [0; N];
            for (i, slot) in out.iter_mut().enumerate() {
                *slot = legend.channel_index(&format!("{prefix}{i}"))?;
            }
            Ok(out)
        }
        let axes = |prefix: &str| -> Result<[usize; 3], RobotError> {
            Ok([
                legend.channel_index(&format!("{prefix}X"))?,
                legend.channel_index(&format!("{prefix}Y"))?,
                legend.channel_index(&format!("{prefix}Z"))?,
            ])
        };
        Ok(Self {
            ir_distance: ring(legend, "IRDistance")?,
            light: ring(legend, "Light")?,
            ir_light: ring(legend, "IRLight")?,
            thermal: ring(legend, "Thermal")?,
            rotational_velocity: legend.channel_index("RotationalVelocity")?,
            magnetic: axes("Magnetic")?,
            acceleration: axes("Acceleration")?,
            motor_speed: ring(legend, "MotorSpeed")?,
            motor_voltage: ring(legend, "MotorVoltage")?,
            motor_current: ring(legend, "MotorCurrent")?,
            motor_temperature: ring(legend, "MotorTemperature")?,
            last_motor_request: ring(legend, "LastMotorRequest")?,
            overheating: legend.channel_index("OverheatingFlag")?,
            bus_voltage: legend.channel_index("BusVoltage")?,
            power_source: legend.channel_index("PowerSource")?,
            charge_state: legend.channel_index("ChargeState")?,
        })
    }
}

/// The chassis's state after one physics step, for the inertial sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Kinematics {
    /// Velocity of the centre of mass, world frame, m/s.
    pub velocity: [f64; 2],
    /// Heading, rad, unwrapped (continuous over turns).
    pub heading: f64,
}

/// The simulated Critterbot: a [`Robot`] in a [`World`].
pub struct SimCritterbot {
    pub(super) legend: Legend,
    actions: ActionSet,
    pub(super) config: SimConfig,
    /// The body in its world, and the physics steps so far.
    pub(super) chassis: Chassis,
    pub(super) model: CritterbotModel,
    pub(super) channels: Channels,
    rows: ([[f64; 3]; 3], [[f64; 3]; 3]),
    loads: [f64; 3],
    /// Each wheel's effective rim radius (with the realism spread), m.
    pub(super) radii: [f64; 3],
    pub(super) gyro_bias: f64,
    /// The dock's pulse clock: its rate relative to nominal, and its phase at t = 0 (cycles).
    pub(super) dock_rate: f64,
    pub(super) dock_phase: f64,
    steps_per_control: u64,
    pub(super) steps_per_cycle: usize,
    /// Wheel speeds, rad/s.
    pub(super) omega: [f64; 3],
    /// Motor currents (signed), A.
    pub(super) current: [f64; 3],
    /// Applied and requested voltages, V.
    pub(super) applied: [f64; 3],
    pub(super) request: [f64; 3],
    pids: [Pid; 3],
    pub(super) thermal: Thermal,
    pub(super) battery: Battery,
    pub(super) docked: bool,
    /// The last `steps_per_cycle + 1` kinematic states, oldest first.
    pub(super) history: Vec<Kinematics>,
    pub(super) rng: ChaCha8Rng,
}

impl SimCritterbot {
    /// The bundled Critterbot (`urdf/critterbot.urdf`) in the bundled pen (`assets/pen.toml`).
    pub fn in_rlai_pen(config: SimConfig) -> Result<Self, SimError> {
        Self::new(Pen::rlai(), CritterbotModel::critterbot(), config)
    }

    /// `model` in `pen`, configured by `config`. Errors: a bad parameter (named), or a start
    /// pose where the body overlaps a wall, the dock or an obstacle.
    pub fn new(pen: Pen, model: CritterbotModel, config: SimConfig) -> Result<Self, SimError> {
        config.check()?;
        let legend = critterbot_legend();
        let channels = Channels::new(&legend).expect("the Critterbot legend has every channel");
        let (chassis, _) = Chassis::new(pen, &model.chassis, config.start);
        let room = chassis.room_temperature();

        // Static wheel loads: Σ Nᵢ = m g, Σ Nᵢ pᵢ = m g c (the centre of mass over the
        // support triangle).
        let loads = {
            let p = model.wheels.map(|w| w.contact);
            let c = model.chassis.center_of_mass;
            let weight = model.chassis.mass * GRAVITY;
            let a = [
                [1.0, 1.0, 1.0],
                [p[0][0], p[1][0], p[2][0]],
                [p[0][1], p[1][1], p[2][1]],
            ];
            let b = [weight, weight * c[0], weight * c[1]];
            solve_general3(a, b)
        };
        if loads.iter().any(|&n| !(n.is_finite() && n > 0.0)) {
            return Err(SimError::config(
                "model.center_of_mass",
                format!("{:?}", model.chassis.center_of_mass),
                "the centre of mass must lie over the wheels' support triangle",
            ));
        }

        let mut realism_rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed_0fc0_ffee);
        let mut normal = |sd: f64| -> f64 {
            let z: f64 = realism_rng.sample(StandardNormal);
            sd * z
        };
        let spread = config.realism.wheel_radius_spread;
        let radii = model
            .wheels
            .map(|w| w.radius * (1.0 + normal(spread)).max(0.5));
        let gyro_bias = normal(config.realism.gyro_bias);
        let (dock_rate, dock_phase) = if config.realism.dock_clock_error > 0.0 {
            let e = config.realism.dock_clock_error * (0.5 + 0.5 * realism_rng.random::<f64>());
            let sign = if realism_rng.random::<bool>() {
                1.0
            } else {
                -1.0
            };
            (1.0 + sign * e, realism_rng.random::<f64>())
        } else {
            (1.0, 0.25)
        };

        let steps_per_control = (config.control_period / PHYSICS_STEP).round() as u64;
        let steps_per_cycle = (CRITTERBOT_CYCLE_SECONDS / PHYSICS_STEP).round() as usize;
        let mut robot = Self {
            rows: drive::jacobians(&model),
            legend,
            actions: critterbot_actions(),
            chassis,
            channels,
            loads,
            radii,
            gyro_bias,
            dock_rate,
            dock_phase,
            steps_per_control,
            steps_per_cycle,
            omega: [0.0; 3],
            current: [0.0; 3],
            applied: [0.0; 3],
            request: [0.0; 3],
            pids: [Pid::default(); 3],
            thermal: Thermal::new(room),
            battery: Battery::new(&config.battery),
            docked: false,
            history: Vec::with_capacity(steps_per_cycle + 1),
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            model,
            config,
        };
        robot.chassis.check_clear()?;
        robot.reset_history();
        robot.docked = robot.chassis.contacts_on_dock(&robot.model.charge_contacts);
        Ok(robot)
    }

    /// The same robot with another action set for [`Command::Discrete`] (e.g.
    /// [`critterbot_xytheta_actions`](horde_robot::critterbot_xytheta_actions)).
    pub fn with_actions(mut self, actions: ActionSet) -> Self {
        self.actions = actions;
        self
    }

    fn reset_history(&mut self) {
        let k = self.kinematics(self.pose().theta);
        self.history.clear();
        self.history.resize(self.steps_per_cycle + 1, k);
    }

    fn kinematics(&self, heading: f64) -> Kinematics {
        let v = self.chassis.rigid_body().linvel();
        Kinematics {
            velocity: [f64::from(v.x), f64::from(v.y)],
            heading,
        }
    }

    /// Picks the robot up and puts it down at `pose`, at rest. Errors: it would overlap
    /// something there (it is then put back).
    pub fn set_pose(&mut self, pose: Pose2) -> Result<(), SimError> {
        self.chassis.set_pose(pose)?;
        self.omega = [0.0; 3];
        self.reset_history();
        self.docked = self.chassis.contacts_on_dock(&self.model.charge_contacts);
        Ok(())
    }

    /// The windings' temperatures, °C.
    pub fn motor_temperatures(&self) -> [f64; 3] {
        self.thermal.temperatures
    }

    /// Whether the overheating cut-out has the drives disabled.
    pub fn overheated(&self) -> bool {
        self.thermal.shut_down
    }

    /// The low-level drive that `command` asks for. Errors: a mode or length the Critterbot
    /// does not take.
    fn drive_of(&self, command: &Command) -> Result<Drive, RobotError> {
        let command = self.actions.resolve(command)?;
        command.check()?;
        let three = |mode: &'static str, v: &[f64]| -> Result<[f64; 3], RobotError> {
            v.try_into().map_err(|_| RobotError::WrongCommandLength {
                robot: "critterbot".into(),
                mode,
                expected: 3,
                got: v.len(),
            })
        };
        match command {
            Command::Voltages(v) => Ok(Drive::Voltages(three("voltages", v)?)),
            Command::WheelVelocities(v) => Ok(Drive::WheelSpeeds(three("wheel_velocities", v)?)),
            Command::XYTheta { x, y, theta } => {
                // The firmware's inverse kinematics about the body centre:
                // sᵢ = tᵢ·(x, y) + (pᵢ × tᵢ)·θ.
                Ok(Drive::WheelSpeeds(self.model.wheels.map(|w| {
                    w.drive[0] * x
                        + w.drive[1] * y
                        + (w.contact[0] * w.drive[1] - w.contact[1] * w.drive[0]) * theta
                })))
            }
            other => Err(RobotError::UnsupportedCommand {
                robot: "critterbot".into(),
                mode: other.mode(),
                supported: "voltages, wheel_velocities, xy_theta, discrete".into(),
            }),
        }
    }

    /// One control period under `command`.
    fn run_command(&mut self, command: &Command) -> Result<(), RobotError> {
        let drive = self.drive_of(command)?;
        for _ in 0..self.steps_per_control {
            self.physics_step(drive);
        }
        Ok(())
    }

    /// One 5 ms physics step under `drive`.
    fn physics_step(&mut self, drive: Drive) {
        let dt = PHYSICS_STEP;
        let pose = self.pose();
        let u0 = self.chassis.local_velocity(&pose);

        // Requests.
        match drive {
            Drive::Voltages(v) => {
                self.request = v.map(|v| v.clamp(-CRITTERBOT_MAX_VOLTAGE, CRITTERBOT_MAX_VOLTAGE));
                for pid in &mut self.pids {
                    pid.reset();
                }
            }
            Drive::WheelSpeeds(target) => {
                for (i, &target) in target.iter().enumerate() {
                    let speed = self.omega[i] * self.radii[i];
                    self.request[i] = if self.thermal.shut_down {
                        // The controller is idle while the drives are off.
                        self.pids[i].reset();
                        self.config.pid.kff * target
                    } else {
                        self.pids[i].update(
                            &self.config.pid,
                            target,
                            speed,
                            dt,
                            CRITTERBOT_MAX_VOLTAGE,
                        )
                    }
                    .clamp(-CRITTERBOT_MAX_VOLTAGE, CRITTERBOT_MAX_VOLTAGE);
                }
            }
        }
        let enabled = !self.thermal.shut_down;
        let bus = self.battery.bus_voltage;
        self.applied = if enabled {
            self.request.map(|v| v.clamp(-bus, bus))
        } else {
            [0.0; 3]
        };

        // The wheels and the floor under them.
        let mut lifted = 0;
        let inputs: [WheelInput; 3] = std::array::from_fn(|i| {
            let at = pose.point_to_world(self.model.wheels[i].contact);
            let surface = self.chassis.world.surface_at(at[0], at[1]);
            let load = if surface.lifted {
                lifted += 1;
                0.0
            } else {
                self.loads[i]
            };
            WheelInput {
                voltage: self.applied[i],
                enabled,
                resistance: motor::resistance_at(&self.config.motor, self.thermal.temperatures[i]),
                load,
                friction: surface.friction,
                rolling: surface.rolling_resistance,
                lateral: surface.lateral_resistance,
                radius: self.radii[i],
            }
        });
        let out = drive::solve(
            &self.model,
            &self.config.motor,
            &self.rows,
            u0,
            self.omega,
            &inputs,
            dt,
        );
        self.chassis
            .push_and_step(pose.theta, out.wrench, lifted == 3);
        self.omega = out.omega;
        self.current = out.current;

        let room = self.chassis.room_temperature();
        let heat: [f64; 3] = std::array::from_fn(|i| {
            let w = &self.model.wheels[i];
            let speed = self.omega[i].abs();
            self.current[i] * self.current[i] * inputs[i].resistance
                + (w.friction + w.damping * speed) * speed
        });
        self.thermal.advance(&self.config.thermal, room, heat, dt);
        let power = motor_power(&self.applied, &self.current);
        self.docked = self.chassis.contacts_on_dock(&self.model.charge_contacts);
        self.battery
            .advance(&self.config.battery, power, self.docked, dt);
        self.chassis.finish_step();

        let last = self.history.last().map_or(pose.theta, |k| k.heading);
        let theta = self.pose().theta;
        let k = self.kinematics(last + wrap(theta - last));
        self.history.rotate_left(1);
        *self.history.last_mut().expect("non-empty history") = k;
    }

    /// A uniform draw in [0, 1).
    pub(super) fn uniform(&mut self) -> f64 {
        self.rng.random::<f64>()
    }
}

/// Solves a general 3×3 system by Cramer's rule.
fn solve_general3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    std::array::from_fn(|k| {
        let mut m = a;
        for r in 0..3 {
            m[r][k] = b[r];
        }
        det(m) / d
    })
}

super::chassis::sim_robot!(
    SimCritterbot,
    CritterbotModel,
    origin: "the body's centre",
    battery: config.battery,
    debug: []
);
