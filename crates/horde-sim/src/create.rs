//! [`SimCreate`]: the iRobot Create in the pen, behind the [`Robot`] seam (thesis §3.2, §6.2.2,
//! §9).
//!
//! One [`Robot::step`] applies a Drive Direct command (or a discrete action of
//! [`create_actions`]) for one control period, a multiple of the OI's 15 ms stream period, and
//! returns the observation of the last 15 ms packet. Each 5 ms physics step:
//!
//! - **Drive**: the firmware's velocity controller (a PID per wheel, [`PidParams`], its set
//!   point ramping to the request at `max_acceleration`) turns the requested wheel velocity into
//!   a motor voltage, limited by the battery's. Each wheel is a
//!   DC gear motor, `V = R·i + k·ω`, torque `k·i`, with its gearbox's friction; its tyre pushes
//!   the chassis through traction `F = c·(r·ω − v_rim)` up to `μ·N` (then it slips), and resists
//!   sliding sideways the same way. The caster rolls with a little resistance, and turning meets
//!   the tyres' and caster's scrub, `μ·W·scrub_arm`, so a load in the cargo bay (which raises
//!   every normal force) raises the motor current while the robot rotates (thesis §9). Wheels,
//!   chassis and traction are solved together by backward Euler (a 3×3 system in the chassis
//!   velocity, with an active set for the slipping wheels), as the Critterbot's omni drive is
//!   ([`super::drive`]); rapier applies the result and the walls push back.
//! - **Power**: the pack ([`BatteryParams`]) sags and drains with the motors' power and the
//!   electronics, charges on the dock, and warms with `i²·R`.
//!
//! The sensors of each 15 ms packet:
//!
//! - **Bumps**: the chassis's contacts with walls, the dock or obstacles during the packet that
//!   push with at least [`BUMPER_FORCE`], on the front of the body: left of
//!   −[`BUMPER_OVERLAP_DEG`] presses the left bumper, right of +[`BUMPER_OVERLAP_DEG`] the right
//!   one (a head-on contact presses both, and `BumpBoth`);
//! - **Wheel drops**: a wheel or the caster over a `lifted` surface (the robot held up);
//! - **WallSignal**/**Wall**: a ray cast from the side sensor, [`WallSensorParams`];
//! - **Cliff\*Signal**: the floor's reflectance under each cliff sensor (the black tape reads
//!   low), [`CliffSensorParams`]; the cliff bits only where the floor is not there (lifted);
//! - **IRByte**: the Home Base's red and green buoys and force field, [`BeaconParams`], as the
//!   OI encodes them (`240 | 8·red | 4·green | 2·force field`; 255 when nothing is received);
//! - **Distance**/**Angle**: odometry from the wheel encoders over the packet (nominal wheel
//!   radius and track, so wheel slip and the realism's radius spread show as odometry error),
//!   whole millimetres and degrees with the rounding remainder carried to the next packet;
//! - **Left/RightWheelVelocity**: the encoders' mean rim speed over the packet;
//! - the battery's voltage, current, temperature, charge and capacity, the charger's state and
//!   source, the overcurrent bits, the requested velocities, the OI mode (full).
//!
//! [`PidParams`]: super::PidParams
//! [`BUMPER_FORCE`]: super::BUMPER_FORCE
//! [`BUMPER_OVERLAP_DEG`]: super::BUMPER_OVERLAP_DEG
//! [`BatteryParams`]: super::BatteryParams
//! [`WallSensorParams`]: super::WallSensorParams
//! [`CliffSensorParams`]: super::CliffSensorParams
//! [`BeaconParams`]: super::BeaconParams

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rapier3d::math::Vector;
use rapier3d::prelude::{ColliderHandle, MassProperties, RigidBodyHandle};

use super::battery::{Battery, BatteryParams, ChargeState, motor_power};
use super::chassis::{Chassis, GRAVITY};
use super::config::{Pose2, SimConfig};
use super::create_model::CreateModel;
use super::create_sensors::{Channels, Packet};
use super::drive::solve3;
use super::error::SimError;
use super::model::V3;
use super::motor::Pid;
use super::pen::Pen;
use super::world::{PHYSICS_STEP, World};
use horde_robot::{
    ActionSet, CREATE_CYCLE_SECONDS, CREATE_MAX_WHEEL_VELOCITY, CameraPose, Command, Legend,
    Observation, Robot, RobotError, create_actions, create_legend,
};

/// The heaviest load the Create carries (iRobot: 20 lb), kg.
const MAX_CARGO: f64 = 9.0;

/// The camera image the renderer draws: 160 × 120 pixels.
const CAMERA_WIDTH: u32 = 160;
const CAMERA_HEIGHT: u32 = 120;
/// A webcam's vertical field of view, degrees.
const CAMERA_VERTICAL_FOV_DEG: f64 = 45.0;

/// The simulated iRobot Create: a [`Robot`] in a [`World`].
pub struct SimCreate {
    pub(super) legend: Legend,
    pub(super) actions: ActionSet,
    pub(super) config: SimConfig,
    /// The body in its world, and the physics steps so far.
    pub(super) chassis: Chassis,
    pub(super) model: CreateModel,
    pub(super) colliders: Vec<ColliderHandle>,
    pub(super) channels: Channels,
    /// Each wheel's effective rim radius (with the realism spread), m.
    pub(super) radii: [f64; 2],
    /// kg in the cargo bay.
    pub(super) cargo: f64,
    /// The chassis's own mass properties (the URDF's, which rapier-urdf hands the body as its
    /// additional mass, the colliders having no density); a load is added to them.
    pub(super) chassis_mass: MassProperties,
    pub(super) steps_per_control: u64,
    pub(super) steps_per_cycle: u64,
    /// The requested wheel velocities (Drive Direct), left then right, mm/s.
    pub(super) target: [f64; 2],
    /// The controller's set points, ramping towards `target`, m/s.
    pub(super) setpoint: [f64; 2],
    /// Wheel speeds, rad/s; motor currents (signed), A; applied voltages, V.
    pub(super) omega: [f64; 2],
    pub(super) current: [f64; 2],
    pub(super) applied: [f64; 2],
    pub(super) pids: [Pid; 2],
    pub(super) battery: Battery,
    /// The pack's temperature, °C.
    pub(super) battery_temperature: f64,
    pub(super) docked: bool,
    /// Over the packet in progress: wheel rotation (rad), and whether each bumper was pressed.
    pub(super) turned: [f64; 2],
    pub(super) pressed: [bool; 2],
    /// The odometry's rounding remainders, mm and degrees.
    pub(super) residual: [f64; 2],
    /// The last complete packet.
    pub(super) packet: Packet,
    /// Which of left wheel, right wheel, caster are over a lifted floor.
    pub(super) dropped: [bool; 3],
    pub(super) rng: ChaCha8Rng,
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl SimCreate {
    /// The bundled Create (`urdf/create.urdf`) in the bundled pen (`assets/pen.toml`).
    pub fn in_rlai_pen(config: SimConfig) -> Result<Self, SimError> {
        Self::new(Pen::rlai(), CreateModel::create(), config)
    }

    /// `model` in `pen`, configured by `config` (its `create` table and the shared fields).
    /// Errors: a bad parameter (named; the control period must be a multiple of 15 ms), or a
    /// start pose where the body overlaps a wall, the dock or an obstacle.
    pub fn new(pen: Pen, model: CreateModel, config: SimConfig) -> Result<Self, SimError> {
        config.check_for_create()?;
        let legend = create_legend();
        let channels = Channels::new(&legend).expect("the Create legend has every channel");
        let (mut chassis, colliders) = Chassis::new(pen, &model.chassis, config.start);
        let room = chassis.room_temperature();
        let chassis_mass = {
            let physics = chassis.world.physics_mut();
            let rb = &mut physics.bodies[chassis.body];
            rb.recompute_mass_properties_from_colliders(&physics.colliders);
            rb.mass_properties().local_mprops
        };

        let mut realism_rng = ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed_c4ea_7e00);
        let spread = config.realism.wheel_radius_spread;
        let radii = model.wheels.map(|w| {
            let z: f64 = realism_rng.sample(StandardNormal);
            w.radius * (1.0 + spread * z).max(0.5)
        });

        let steps_per_control = (config.control_period / PHYSICS_STEP).round() as u64;
        let steps_per_cycle = (CREATE_CYCLE_SECONDS / PHYSICS_STEP).round() as u64;
        let mut robot = Self {
            legend,
            actions: create_actions(),
            chassis,
            colliders,
            channels,
            radii,
            cargo: 0.0,
            chassis_mass,
            steps_per_control,
            steps_per_cycle,
            target: [0.0; 2],
            setpoint: [0.0; 2],
            omega: [0.0; 2],
            current: [0.0; 2],
            applied: [0.0; 2],
            pids: [Pid::default(); 2],
            battery: Battery::new(&config.create.battery),
            battery_temperature: room,
            docked: false,
            turned: [0.0; 2],
            pressed: [false; 2],
            residual: [0.0; 2],
            packet: Packet::default(),
            dropped: [false; 3],
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            model,
            config,
        };
        robot.chassis.check_clear()?;
        robot.docked = robot.chassis.contacts_on_dock(&robot.model.charge_contacts);
        robot.dropped = robot.supports_lifted();
        Ok(robot)
    }

    /// Picks the robot up and puts it down at `pose`, at rest. Errors: it would overlap
    /// something there (it is then put back).
    pub fn set_pose(&mut self, pose: Pose2) -> Result<(), SimError> {
        for (field, v) in [
            ("pose.x", pose.x),
            ("pose.y", pose.y),
            ("pose.theta", pose.theta),
        ] {
            if !v.is_finite() {
                return Err(SimError::config(field, v, "it must be finite"));
            }
        }
        self.chassis.set_pose(pose)?;
        self.omega = [0.0; 2];
        self.setpoint = [0.0; 2];
        self.pids = [Pid::default(); 2];
        self.docked = self.chassis.contacts_on_dock(&self.model.charge_contacts);
        self.dropped = self.supports_lifted();
        Ok(())
    }

    /// The load in the cargo bay, kg.
    pub fn cargo_mass(&self) -> f64 {
        self.cargo
    }

    /// Puts `kg` in the cargo bay (0 empties it): the chassis gets heavier, every wheel and the
    /// caster carry more, and turning scrubs harder. Errors: not in [0, 9] kg (the Create's
    /// payload).
    pub fn set_cargo_mass(&mut self, kg: f64) -> Result<(), SimError> {
        if !(kg.is_finite() && (0.0..=MAX_CARGO).contains(&kg)) {
            return Err(SimError::config(
                "cargo mass",
                kg,
                &format!("it must lie in [0, {MAX_CARGO}] kg (the Create's payload)"),
            ));
        }
        self.cargo = kg;
        let bay = self.model.cargo_bay;
        let own = cargo_own_inertia(kg);
        let load = MassProperties::new(
            Vector::new(bay[0] as f32, bay[1] as f32, bay[2] as f32),
            kg as f32,
            Vector::new(own as f32, own as f32, own as f32),
        );
        let props = if kg > 0.0 {
            self.chassis_mass + load
        } else {
            self.chassis_mass
        };
        let physics = self.chassis.world.physics_mut();
        let rb = &mut physics.bodies[self.chassis.body];
        rb.set_additional_mass_properties(props, true);
        rb.recompute_mass_properties_from_colliders(&physics.colliders);
        Ok(())
    }

    /// Where the camera is and where it looks now (see [`CameraPose`]).
    pub fn camera_pose(&self) -> CameraPose {
        let pose = self.pose();
        let c = &self.model.camera;
        CameraPose {
            position: pose.point_to_world(c.position),
            forward: pose.direction_to_world(c.forward),
            up: pose.direction_to_world(c.up),
            vertical_fov_deg: CAMERA_VERTICAL_FOV_DEG,
            width: CAMERA_WIDTH,
            height: CAMERA_HEIGHT,
        }
    }

    /// The wheel motors' currents, left then right, A (signed: > 0 driving forward).
    pub fn motor_currents(&self) -> [f64; 2] {
        self.current
    }

    /// The mass, centre of mass (base frame) and yaw inertia of body and cargo together.
    fn mass_properties(&self) -> (f64, V3, f64) {
        let (m, body) = (&self.model, &self.model.chassis);
        let total = body.mass + self.cargo;
        let c = [0, 1, 2]
            .map(|k| (body.mass * body.center_of_mass[k] + self.cargo * m.cargo_bay[k]) / total);
        let d2 = |p: V3| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
        let inertia = body.yaw_inertia
            + body.mass * d2(body.center_of_mass)
            + self.cargo * d2(m.cargo_bay)
            + cargo_own_inertia(self.cargo);
        (total, c, inertia)
    }

    /// Which of left wheel, right wheel and caster stand over a lifted floor.
    fn supports_lifted(&self) -> [bool; 3] {
        let pose = self.pose();
        let m = &self.model;
        [m.wheels[0].contact, m.wheels[1].contact, m.caster].map(|p| {
            let at = pose.point_to_world(p);
            self.chassis.world.surface_at(at[0], at[1]).lifted
        })
    }

    /// The wheel velocities `command` asks for, mm/s, left then right. Errors: a mode the
    /// Create does not take.
    fn target_of(&self, command: &Command) -> Result<[f64; 2], RobotError> {
        let command = self.actions.resolve(command)?;
        command.check()?;
        match command {
            Command::DriveDirect { left, right } => Ok([*left, *right]
                .map(|v| v.clamp(-CREATE_MAX_WHEEL_VELOCITY, CREATE_MAX_WHEEL_VELOCITY))),
            other => Err(RobotError::UnsupportedCommand {
                robot: "create".into(),
                mode: other.mode(),
                supported: "drive_direct, discrete".into(),
            }),
        }
    }

    /// One control period under `command`.
    fn run_command(&mut self, command: &Command) -> Result<(), RobotError> {
        self.target = self.target_of(command)?;
        for _ in 0..self.steps_per_control {
            self.physics_step();
        }
        Ok(())
    }

    /// One 5 ms physics step (see the module docs).
    #[allow(clippy::needless_range_loop)]
    fn physics_step(&mut self) {
        let dt = PHYSICS_STEP;
        let p = &self.config.create;
        let motor = &p.motor;
        let pose = self.pose();
        let (total, com, inertia) = self.mass_properties();
        let u0 = self.chassis.local_velocity(&pose);

        // The firmware's velocity controller, limited by the pack.
        let bus = self.battery.bus_voltage;
        let ramp = p.max_acceleration * dt;
        for i in 0..2 {
            let target = self.target[i] / 1000.0;
            self.setpoint[i] += (target - self.setpoint[i]).clamp(-ramp, ramp);
            let speed = self.omega[i] * self.radii[i];
            let request = self.pids[i].update(&p.pid, self.setpoint[i], speed, dt, bus);
            self.applied[i] = request.clamp(-bus, bus);
        }

        // Static loads: Σ N = W, Σ N·x = W·x_c, Σ N·y = W·y_c over the wheels and the caster.
        let weight = total * GRAVITY;
        let m = &self.model;
        let axle = m.wheels[0].contact[0];
        let n_caster = (weight * (com[0] - axle) / (m.caster[0] - axle)).clamp(0.0, weight);
        let on_wheels = weight - n_caster;
        let n_left = (0.5 * on_wheels + weight * com[1] / m.track).clamp(0.0, on_wheels);
        let mut loads = [n_left, on_wheels - n_left, n_caster];
        self.dropped = self.supports_lifted();
        let supports = [m.wheels[0].contact, m.wheels[1].contact, m.caster];
        let surfaces: [_; 3] = std::array::from_fn(|k| {
            let at = pose.point_to_world(supports[k]);
            self.chassis.world.surface_at(at[0], at[1]).clone()
        });
        for k in 0..3 {
            if surfaces[k].lifted {
                loads[k] = 0.0;
            }
        }

        // Rows about the centre of mass, body frame: rim J (along x), tyre side L (along y),
        // caster Kx, Ky.
        let row_x = |q: V3| [1.0, 0.0, -(q[1] - com[1])];
        let row_y = |q: V3| [0.0, 1.0, q[0] - com[0]];
        let j = [row_x(supports[0]), row_x(supports[1])];
        let l = [row_y(supports[0]), row_y(supports[1])];
        let kc = [row_x(supports[2]), row_y(supports[2])];
        const EPS_V: f64 = 0.01;
        const EPS_W: f64 = 0.05;

        // Per wheel, gripping: ω' = (a + c·r·J·u')/D, F = f0 − g·J·u'.
        let c = motor.slip_stiffness;
        let k = motor.torque_constant;
        let resistance = motor.resistance;
        let mut a = [0.0; 2];
        let mut d_free = [0.0; 2];
        let mut f0 = [0.0; 2];
        let mut g = [0.0; 2];
        let mut limit = [0.0; 2];
        for i in 0..2 {
            let w = &m.wheels[i];
            let r = self.radii[i];
            let jw = w.inertia + motor.reflected_inertia;
            let coulomb = w.friction + r * surfaces[i].rolling_resistance * loads[i];
            let secant = coulomb
                / (self.omega[i] * self.omega[i] + motor.friction_smoothing.powi(2)).sqrt()
                + w.damping;
            a[i] = jw * self.omega[i] / dt + k * self.applied[i] / resistance;
            d_free[i] = jw / dt + k * k / resistance + secant;
            let d = d_free[i] + c * r * r;
            f0[i] = c * r * a[i] / d;
            g[i] = c * (1.0 - c * r * r / d);
            limit[i] = surfaces[i].friction * loads[i];
        }
        // Dampers at the old velocity: the tyres sideways (stiff up to the friction limit),
        // the caster's rolling, the scrub of turning.
        let h_side: [f64; 2] = std::array::from_fn(|i| {
            let v = dot(l[i], u0).abs();
            p.lateral_stiffness.min(limit[i] / v.max(1e-9))
        });
        let vc = [dot(kc[0], u0), dot(kc[1], u0)];
        let h_caster = surfaces[2].rolling_resistance * loads[2]
            / (vc[0] * vc[0] + vc[1] * vc[1] + EPS_V * EPS_V).sqrt();
        let grip = (surfaces[0].friction * loads[0] + surfaces[1].friction * loads[1])
            + surfaces[2].friction * loads[2];
        let h_scrub = grip * p.scrub_arm / (u0[2] * u0[2] + EPS_W * EPS_W).sqrt();

        let mass = [total, total, inertia];
        let mut pinned: [Option<f64>; 2] =
            std::array::from_fn(|i| (limit[i] <= 0.0).then_some(0.0));
        let mut u = u0;
        for _round in 0..3 {
            let mut am = [[0.0; 3]; 3];
            let mut b = [0.0; 3];
            for r in 0..3 {
                am[r][r] = mass[r] / dt;
                b[r] = mass[r] * u0[r] / dt;
            }
            am[2][2] += h_scrub;
            let mut add = |row: [f64; 3], h: f64| {
                for r in 0..3 {
                    for s in 0..3 {
                        am[r][s] += h * row[r] * row[s];
                    }
                }
            };
            for i in 0..2 {
                add(l[i], h_side[i]);
                if pinned[i].is_none() {
                    add(j[i], g[i]);
                }
            }
            add(kc[0], h_caster);
            add(kc[1], h_caster);
            for i in 0..2 {
                let force = pinned[i].unwrap_or(f0[i]);
                for r in 0..3 {
                    b[r] += force * j[i][r];
                }
            }
            u = solve3(am, b);
            let mut changed = false;
            for i in 0..2 {
                if pinned[i].is_none() {
                    let f = f0[i] - g[i] * dot(j[i], u);
                    if f.abs() > limit[i] {
                        pinned[i] = Some(limit[i].copysign(f));
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let mut omega = [0.0; 2];
        for i in 0..2 {
            let r = self.radii[i];
            omega[i] = match pinned[i] {
                None => (a[i] + c * r * dot(j[i], u)) / (d_free[i] + c * r * r),
                Some(f) => (a[i] - r * f) / d_free[i],
            };
            self.current[i] = (self.applied[i] - k * omega[i]) / resistance;
        }

        let wrench = [0, 1, 2].map(|r| mass[r] * (u[r] - u0[r]) / dt);
        let held = self.dropped.iter().all(|&d| d);
        self.chassis.push_and_step(pose.theta, wrench, held);
        self.omega = omega;

        // Power and the pack's temperature.
        let power = motor_power(&self.applied, &self.current);
        self.docked = self.chassis.contacts_on_dock(&self.model.charge_contacts);
        self.battery.advance(&p.battery, power, self.docked, dt);
        let room = self.chassis.room_temperature();
        let heat = self.battery.current.powi(2) * p.battery.internal_resistance;
        let target = room + heat * p.battery_thermal_resistance;
        let decay = (-dt / (p.battery_heat_capacity * p.battery_thermal_resistance)).exp();
        self.battery_temperature = target + (self.battery_temperature - target) * decay;

        // The packet in progress.
        for i in 0..2 {
            self.turned[i] += self.omega[i] * dt;
        }
        let pressed = self.bumper_contacts();
        self.pressed[0] |= pressed[0];
        self.pressed[1] |= pressed[1];
        self.chassis.finish_step();
        if self.chassis.steps.is_multiple_of(self.steps_per_cycle) {
            self.close_packet();
        }
    }
}

/// A box of `kg` in the bay (about 15 × 20 cm): its own moment of inertia, kg·m².
fn cargo_own_inertia(kg: f64) -> f64 {
    kg * (0.15f64.powi(2) + 0.20f64.powi(2)) / 12.0
}

super::chassis::sim_robot!(
    SimCreate,
    CreateModel,
    origin: "the middle of the axle",
    battery: config.create.battery,
    debug: [cargo]
);
