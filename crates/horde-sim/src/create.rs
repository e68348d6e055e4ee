//! [`SimCreate`]: the iRobot Create in the pen, behind the [`Robot`] seam (thesis §3.2, §6.2.2,
//! §9; SPEC §5).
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
//! [`BatteryParams`]: super::BatteryParams
//! [`WallSensorParams`]: super::WallSensorParams
//! [`CliffSensorParams`]: super::CliffSensorParams
//! [`BeaconParams`]: super::BeaconParams

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::{ColliderHandle, MassProperties, QueryFilter, RigidBodyHandle};

use super::battery::{Battery, ChargeState};
use super::config::{Pose2, SimConfig};
use super::create_model::CreateModel;
use super::critterbot::{GRAVITY, wrap};
use super::drive::solve3;
use super::error::SimError;
use super::model::V3;
use super::motor::Pid;
use super::pen::Pen;
use super::world::{PHYSICS_STEP, World};
use horde_robot::{
    ActionSet, CREATE_CYCLE_SECONDS, CREATE_MAX_WHEEL_VELOCITY, ChannelKind, Command, Legend,
    Observation, Robot, RobotError, create_actions, create_legend,
};

/// Contacts within this angle either side of straight ahead press both bumpers, degrees.
pub const BUMPER_OVERLAP_DEG: f64 = 12.0;

/// The force that presses a bumper switch, N.
pub const BUMPER_FORCE: f64 = 1.0;

/// The bumper covers the front of the body up to this angle either side, degrees.
const BUMPER_HALF_ARC_DEG: f64 = 100.0;

/// The largest wall and cliff signal the robot reports (thesis Figs. 3.1–3.2: 0 to 255; the
/// OI's packets have room for 12 bits).
const SIGNAL_CEILING: f64 = 255.0;

/// The heaviest load the Create carries (iRobot: 20 lb), kg.
const MAX_CARGO: f64 = 9.0;

/// The camera image the renderer draws: 160 × 120 pixels.
const CAMERA_WIDTH: u32 = 160;
const CAMERA_HEIGHT: u32 = 120;
/// A webcam's vertical field of view, degrees.
const CAMERA_VERTICAL_FOV_DEG: f64 = 45.0;

/// Where the Create's camera is and where it looks, for a renderer: world frame (the pen's: x
/// east, y north, z up), metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    pub position: [f64; 3],
    /// The unit direction of the optical axis.
    pub forward: [f64; 3],
    /// The unit direction of the image's up, perpendicular to `forward`.
    pub up: [f64; 3],
    pub vertical_fov_deg: f64,
    pub width: u32,
    pub height: u32,
}

/// The channel positions in the Create's legend, looked up once by name.
#[derive(Clone, Debug)]
struct Channels {
    bump_right: usize,
    bump_left: usize,
    bump_both: usize,
    wheel_drop_right: usize,
    wheel_drop_left: usize,
    wheel_drop_caster: usize,
    wall: usize,
    /// Left, front left, front right, right.
    cliff: [usize; 4],
    virtual_wall: usize,
    overcurrent_left: usize,
    overcurrent_right: usize,
    ir_byte: usize,
    button_play: usize,
    button_advance: usize,
    distance: usize,
    angle: usize,
    charging_state: usize,
    battery_voltage: usize,
    battery_current: usize,
    battery_temperature: usize,
    battery_charge: usize,
    battery_capacity: usize,
    wall_signal: usize,
    cliff_signal: [usize; 4],
    source_home_base: usize,
    source_internal: usize,
    oi_mode: usize,
    requested_right: usize,
    requested_left: usize,
    left_velocity: usize,
    right_velocity: usize,
}

impl Channels {
    fn new(legend: &Legend) -> Result<Self, RobotError> {
        let i = |name: &str| legend.channel_index(name);
        let four = |suffix: &str| -> Result<[usize; 4], RobotError> {
            Ok([
                i(&format!("CliffLeft{suffix}"))?,
                i(&format!("CliffFrontLeft{suffix}"))?,
                i(&format!("CliffFrontRight{suffix}"))?,
                i(&format!("CliffRight{suffix}"))?,
            ])
        };
        Ok(Self {
            bump_right: i("BumpRight")?,
            bump_left: i("BumpLeft")?,
            bump_both: i("BumpBoth")?,
            wheel_drop_right: i("WheelDropRight")?,
            wheel_drop_left: i("WheelDropLeft")?,
            wheel_drop_caster: i("WheelDropCaster")?,
            wall: i("Wall")?,
            cliff: four("")?,
            virtual_wall: i("VirtualWall")?,
            overcurrent_left: i("OvercurrentLeftWheel")?,
            overcurrent_right: i("OvercurrentRightWheel")?,
            ir_byte: i("IRByte")?,
            button_play: i("ButtonPlay")?,
            button_advance: i("ButtonAdvance")?,
            distance: i("Distance")?,
            angle: i("Angle")?,
            charging_state: i("ChargingState")?,
            battery_voltage: i("BatteryVoltage")?,
            battery_current: i("BatteryCurrent")?,
            battery_temperature: i("BatteryTemperature")?,
            battery_charge: i("BatteryCharge")?,
            battery_capacity: i("BatteryCapacity")?,
            wall_signal: i("WallSignal")?,
            cliff_signal: four("Signal")?,
            source_home_base: i("ChargingSourceHomeBase")?,
            source_internal: i("ChargingSourceInternal")?,
            oi_mode: i("OIMode")?,
            requested_right: i("RequestedRightVelocity")?,
            requested_left: i("RequestedLeftVelocity")?,
            left_velocity: i("LeftWheelVelocity")?,
            right_velocity: i("RightWheelVelocity")?,
        })
    }
}

/// What the encoders and bumper saw over one 15 ms packet.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Packet {
    /// Whole millimetres and degrees, as the OI reports them.
    distance: f64,
    angle: f64,
    /// Mean rim speeds, left then right, m/s.
    wheel_speed: [f64; 2],
    bump_left: bool,
    bump_right: bool,
}

/// The simulated iRobot Create: a [`Robot`] in a [`World`].
pub struct SimCreate {
    legend: Legend,
    actions: ActionSet,
    config: SimConfig,
    world: World,
    model: CreateModel,
    body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
    channels: Channels,
    /// Each wheel's effective rim radius (with the realism spread), m.
    radii: [f64; 2],
    /// kg in the cargo bay.
    cargo: f64,
    /// The chassis's own mass properties (the URDF's, which rapier-urdf hands the body as its
    /// additional mass, the colliders having no density); a load is added to them.
    chassis_mass: MassProperties,
    /// Physics steps so far.
    steps: u64,
    steps_per_control: u64,
    steps_per_cycle: u64,
    /// The requested wheel velocities (Drive Direct), left then right, mm/s.
    target: [f64; 2],
    /// The controller's set points, ramping towards `target`, m/s.
    setpoint: [f64; 2],
    /// Wheel speeds, rad/s; motor currents (signed), A; applied voltages, V.
    omega: [f64; 2],
    current: [f64; 2],
    applied: [f64; 2],
    pids: [Pid; 2],
    battery: Battery,
    /// The pack's temperature, °C.
    battery_temperature: f64,
    docked: bool,
    /// Over the packet in progress: wheel rotation (rad), and whether each bumper was pressed.
    turned: [f64; 2],
    pressed: [bool; 2],
    /// The odometry's rounding remainders, mm and degrees.
    residual: [f64; 2],
    /// The last complete packet.
    packet: Packet,
    /// Which of left wheel, right wheel, caster are over a lifted floor.
    dropped: [bool; 3],
    rng: ChaCha8Rng,
}

impl std::fmt::Debug for SimCreate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimCreate")
            .field("time", &self.time())
            .field("pose", &self.pose())
            .field("cargo", &self.cargo)
            .field("world", &self.world)
            .finish_non_exhaustive()
    }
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
        let mut world = World::new(pen);
        let room = world.pen().data().room.temperature;

        let mut body = model.body().clone();
        body.set_position(pose_to_rapier(config.start), false);
        let handle = world.physics_mut().insert_body(body);
        let colliders = model
            .colliders()
            .iter()
            .map(|c| world.physics_mut().insert_collider(c.clone(), Some(handle)))
            .collect();
        world.physics_mut().detect_collisions(&(), &());
        let chassis_mass = {
            let physics = world.physics_mut();
            let rb = &mut physics.bodies[handle];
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
            world,
            body: handle,
            colliders,
            channels,
            radii,
            cargo: 0.0,
            chassis_mass,
            steps: 0,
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
        robot.check_clear()?;
        robot.docked = robot.contacts_on_dock();
        robot.dropped = robot.supports_lifted();
        Ok(robot)
    }

    /// Errors when the body overlaps anything fixed.
    fn check_clear(&self) -> Result<(), SimError> {
        let physics = self.world.physics();
        let query = physics
            .query_pipeline_with_filter(QueryFilter::default().exclude_rigid_body(self.body));
        for &ch in &self.colliders {
            let c = &physics.colliders[ch];
            if query
                .intersect_shape(*c.position(), c.shape())
                .next()
                .is_some()
            {
                let p = self.pose();
                return Err(SimError::config(
                    "start",
                    format!("({:.3}, {:.3}, {:.3} rad)", p.x, p.y, p.theta),
                    "the robot there overlaps a wall, the dock or an obstacle",
                ));
            }
        }
        Ok(())
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The pen, its rapier world, lamps and room light.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The pen's changeable state: lamps, room light, floor (see [`World`]).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The robot's body, wheels and sensor mounts.
    pub fn model(&self) -> &CreateModel {
        &self.model
    }

    /// The chassis's rapier handle in [`world`](Self::world)'s physics.
    pub fn body_handle(&self) -> RigidBodyHandle {
        self.body
    }

    /// Simulated seconds since the start.
    pub fn time(&self) -> f64 {
        self.steps as f64 * PHYSICS_STEP
    }

    /// Where the robot is: the base frame's origin (the middle of the axle) on the floor, and
    /// its heading. Ground truth, for tests, reports and the renderer; the learner never sees it.
    pub fn pose(&self) -> Pose2 {
        let body = &self.world.physics().bodies[self.body];
        let t = body.translation();
        let forward = *body.rotation() * Vector::X;
        Pose2::new(
            f64::from(t.x),
            f64::from(t.y),
            f64::from(forward.y).atan2(f64::from(forward.x)),
        )
    }

    /// The chassis's velocity: world-frame m/s of the base origin and rad/s.
    pub fn velocity(&self) -> [f64; 3] {
        let body = &self.world.physics().bodies[self.body];
        let v = body.velocity_at_point(body.translation());
        [f64::from(v.x), f64::from(v.y), f64::from(body.angvel().z)]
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
        let before = self.pose();
        let place = |world: &mut World, body: RigidBodyHandle, p: Pose2| {
            let rb = &mut world.physics_mut().bodies[body];
            rb.set_position(pose_to_rapier(p), true);
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
            world.physics_mut().detect_collisions(&(), &());
        };
        place(&mut self.world, self.body, pose);
        if let Err(e) = self.check_clear() {
            place(&mut self.world, self.body, before);
            return Err(e);
        }
        self.omega = [0.0; 2];
        self.setpoint = [0.0; 2];
        self.pids = [Pid::default(); 2];
        self.docked = self.contacts_on_dock();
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
        let physics = self.world.physics_mut();
        let rb = &mut physics.bodies[self.body];
        rb.set_additional_mass_properties(props, true);
        rb.recompute_mass_properties_from_colliders(&physics.colliders);
        Ok(())
    }

    /// Where the camera is and where it looks now (see [`CameraPose`]).
    pub fn camera_pose(&self) -> CameraPose {
        let pose = self.pose();
        let c = &self.model.camera;
        CameraPose {
            position: to_world(&pose, c.position),
            forward: dir_to_world(&pose, c.forward),
            up: dir_to_world(&pose, c.up),
            vertical_fov_deg: CAMERA_VERTICAL_FOV_DEG,
            width: CAMERA_WIDTH,
            height: CAMERA_HEIGHT,
        }
    }

    /// Puts a fully charged pack in (a person swapping the battery during a long run).
    pub fn replace_battery(&mut self) {
        let params = super::battery::BatteryParams {
            initial_charge: 1.0,
            ..self.config.create.battery.clone()
        };
        self.battery = Battery::new(&params);
    }

    /// The battery's state of charge, 0…1.
    pub fn battery_charge(&self) -> f64 {
        self.battery.charge
    }

    /// The charger's state.
    pub fn charge_state(&self) -> ChargeState {
        self.battery.state
    }

    /// Whether the charging contacts touch the dock's.
    pub fn is_docked(&self) -> bool {
        self.docked
    }

    /// The wheel motors' currents, left then right, A (signed: > 0 driving forward).
    pub fn motor_currents(&self) -> [f64; 2] {
        self.current
    }

    /// The mass, centre of mass (base frame) and yaw inertia of body and cargo together.
    fn mass_properties(&self) -> (f64, V3, f64) {
        let m = &self.model;
        let total = m.mass + self.cargo;
        let c =
            [0, 1, 2].map(|k| (m.mass * m.center_of_mass[k] + self.cargo * m.cargo_bay[k]) / total);
        let d2 = |p: V3| (p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2);
        let inertia = m.yaw_inertia
            + m.mass * d2(m.center_of_mass)
            + self.cargo * d2(m.cargo_bay)
            + cargo_own_inertia(self.cargo);
        (total, c, inertia)
    }

    /// Which of left wheel, right wheel and caster stand over a lifted floor.
    fn supports_lifted(&self) -> [bool; 3] {
        let pose = self.pose();
        let m = &self.model;
        [m.wheels[0].contact, m.wheels[1].contact, m.caster].map(|p| {
            let at = to_world(&pose, p);
            self.world.surface_at(at[0], at[1]).lifted
        })
    }

    /// Whether the charging contacts touch the dock's plate, facing it.
    fn contacts_on_dock(&self) -> bool {
        let Some(dock) = &self.world.pen().data().dock else {
            return false;
        };
        let pose = self.pose();
        let p = to_world(&pose, self.model.charge_contacts.position);
        let h = dir_to_world(&pose, self.model.charge_contacts.direction);
        let f = dock.facing.to_radians();
        let (fx, fy) = (f.cos(), f.sin());
        let (dx, dy) = (p[0] - dock.position[0], p[1] - dock.position[1]);
        let along = dx * fx + dy * fy;
        let across = -dx * fy + dy * fx;
        let facing = -(h[0] * fx + h[1] * fy);
        (-0.01..=0.03).contains(&along)
            && across.abs() <= (dock.width / 2.0 - 0.03).max(0.01)
            && facing >= 30f64.to_radians().cos()
    }

    /// Whether the bumper's left and right halves are pressed now: a contact on the front of the
    /// body that pushed back with at least [`BUMPER_FORCE`] during the last step (the contact
    /// solver's impulse), on the side its normal points to.
    fn bumper_contacts(&self) -> [bool; 2] {
        let physics = self.world.physics();
        let pose = self.pose();
        let mut pressed = [false; 2];
        let overlap = BUMPER_OVERLAP_DEG.to_radians();
        let half_arc = BUMPER_HALF_ARC_DEG.to_radians();
        let least = (BUMPER_FORCE * PHYSICS_STEP) as f32;
        for &ch in &self.colliders {
            for pair in physics.contact_pairs_with(ch) {
                // The normal points from collider 1 to collider 2: outwards from the body
                // when the body is collider 1.
                let sign = if pair.collider1 == ch { 1.0 } else { -1.0 };
                for manifold in pair.solver_manifolds() {
                    let impulse: f32 = manifold.points.iter().map(|p| p.data.impulse).sum();
                    if impulse < least {
                        continue;
                    }
                    let n = manifold.data.normal;
                    let (nx, ny) = (sign * f64::from(n.x), sign * f64::from(n.y));
                    if nx.hypot(ny) < 0.5 {
                        // The floor, or something pressing from above.
                        continue;
                    }
                    let bearing = wrap(ny.atan2(nx) - pose.theta);
                    if bearing.abs() > half_arc {
                        continue;
                    }
                    if bearing > -overlap {
                        pressed[0] = true;
                    }
                    if bearing < overlap {
                        pressed[1] = true;
                    }
                }
            }
        }
        pressed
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

    /// One 5 ms physics step (see the module docs).
    #[allow(clippy::needless_range_loop)]
    fn physics_step(&mut self) {
        let dt = PHYSICS_STEP;
        let p = &self.config.create;
        let motor = &p.motor;
        let pose = self.pose();
        let (total, com, inertia) = self.mass_properties();
        let u0 = {
            let body = &self.world.physics().bodies[self.body];
            let v = body.linvel();
            let (s, c) = pose.theta.sin_cos();
            let (vx, vy) = (f64::from(v.x), f64::from(v.y));
            [
                c * vx + s * vy,
                -s * vx + c * vy,
                f64::from(body.angvel().z),
            ]
        };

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
            let at = to_world(&pose, supports[k]);
            self.world.surface_at(at[0], at[1]).clone()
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

        {
            let body = &mut self.world.physics_mut().bodies[self.body];
            body.reset_forces(true);
            body.reset_torques(true);
            if self.dropped.iter().all(|&d| d) {
                // Held in the air: the body goes nowhere.
                body.set_linvel(Vector::ZERO, true);
                body.set_angvel(Vector::ZERO, true);
            } else {
                let (s, cs) = pose.theta.sin_cos();
                let f = [0, 1, 2].map(|r| mass[r] * (u[r] - u0[r]) / dt);
                body.add_force(
                    Vector::new(
                        (cs * f[0] - s * f[1]) as f32,
                        (s * f[0] + cs * f[1]) as f32,
                        0.0,
                    ),
                    true,
                );
                body.add_torque(Vector::new(0.0, 0.0, f[2] as f32), true);
            }
        }
        self.world.step();
        self.omega = omega;

        // Power and the pack's temperature.
        let power: f64 = (0..2)
            .map(|i| (self.applied[i] * self.current[i]).max(0.0))
            .sum();
        self.docked = self.contacts_on_dock();
        self.battery.advance(&p.battery, power, self.docked, dt);
        let room = self.world.pen().data().room.temperature;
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
        self.steps += 1;
        self.world.advance_environment(self.time(), dt);
        if self.steps.is_multiple_of(self.steps_per_cycle) {
            self.close_packet();
        }
    }

    /// Ends a 15 ms packet: odometry from the encoders (nominal radius and track), whole
    /// millimetres and degrees with the remainders carried over; the bumpers pressed during it.
    fn close_packet(&mut self) {
        let m = &self.model;
        let s = [0, 1].map(|i| m.wheels[i].radius * self.turned[i]);
        let distance = 1000.0 * 0.5 * (s[0] + s[1]) + self.residual[0];
        let angle = ((s[1] - s[0]) / m.track).to_degrees() + self.residual[1];
        // (+ 0.0: a rounded −0.3 reads 0, not −0.)
        let (distance_mm, angle_deg) = (distance.round() + 0.0, angle.round() + 0.0);
        self.residual = [distance - distance_mm, angle - angle_deg];
        let span = self.steps_per_cycle as f64 * PHYSICS_STEP;
        self.packet = Packet {
            distance: distance_mm,
            angle: angle_deg,
            wheel_speed: s.map(|x| x / span),
            bump_left: self.pressed[0],
            bump_right: self.pressed[1],
        };
        self.turned = [0.0; 2];
        self.pressed = [false; 2];
    }

    /// The Home Base's beacon as the receiver decodes it now: red buoy, green buoy, force field.
    fn beacon(&self, pose: &Pose2) -> [bool; 3] {
        let Some(dock) = &self.world.pen().data().dock else {
            return [false; 3];
        };
        let b = &self.config.create.beacon;
        let f = dock.facing.to_radians();
        let axis = [f.cos(), f.sin()];
        let emitter = [
            dock.position[0] + 0.005 * axis[0],
            dock.position[1] + 0.005 * axis[1],
            dock.emitter_height,
        ];
        let receiver = to_world(pose, self.model.ir_receiver.position);
        let (dx, dy) = (receiver[0] - emitter[0], receiver[1] - emitter[1]);
        let distance = (dx * dx + dy * dy).sqrt();
        let ahead = axis[0] * dx + axis[1] * dy;
        if ahead <= 0.0 || distance > b.buoy_range.max(b.force_field_range) {
            return [false; 3];
        }
        if !self.world.line_of_sight(receiver, emitter, Some(self.body)) {
            return [false; 3];
        }
        // Counter-clockwise from the dock's axis: the robot facing the dock has it on its right.
        let bearing = (axis[0] * dy - axis[1] * dx).atan2(ahead).to_degrees();
        let in_buoy = distance <= b.buoy_range;
        [
            in_buoy && (-b.buoy_half_angle..=b.overlap).contains(&bearing),
            in_buoy && (-b.overlap..=b.buoy_half_angle).contains(&bearing),
            distance <= b.force_field_range,
        ]
    }

    /// The observation of the last complete packet.
    fn sample(&mut self) -> Observation {
        let pose = self.pose();
        let p = &self.config.create;
        let noise = p.noise.clone();
        let ch = &self.channels;
        let mut values = vec![0.0; self.legend.len()];
        let bit = |b: bool| if b { 1.0 } else { 0.0 };

        // The side wall sensor.
        let wall = &self.model.wall;
        let wall_clean = self
            .world
            .cast_ray(
                to_world(&pose, wall.position),
                dir_to_world(&pose, wall.direction),
                p.wall.range,
                Some(self.body),
            )
            .map_or(0.0, |(d, cos)| {
                p.wall.peak * cos * (1.0 - d / p.wall.range).max(0.0).powi(2)
            });
        // The cliff sensors.
        let cliff_clean: [(f64, bool); 4] = std::array::from_fn(|k| {
            let at = to_world(&pose, self.model.cliff[k].position);
            if self.world.surface_at(at[0], at[1]).lifted {
                (p.cliff.ambient, true)
            } else {
                let reflectance = self.world.floor_reflectance(at[0], at[1]);
                (p.cliff.white * reflectance + p.cliff.ambient, false)
            }
        });
        let [red, green, force_field] = self.beacon(&pose);
        let packet = self.packet;

        let rng = &mut self.rng;
        let mut normal = |sd: f64| -> f64 {
            if sd == 0.0 {
                0.0
            } else {
                let z: f64 = rng.sample(StandardNormal);
                sd * z
            }
        };
        let wall_signal = (wall_clean + normal(noise.wall_signal)).clamp(0.0, SIGNAL_CEILING);
        values[ch.wall_signal] = wall_signal;
        values[ch.wall] = bit(wall_signal.round() >= p.wall.threshold);
        for k in 0..4 {
            values[ch.cliff_signal[k]] =
                (cliff_clean[k].0 + normal(noise.cliff_signal)).min(SIGNAL_CEILING);
            values[ch.cliff[k]] = bit(cliff_clean[k].1);
        }
        values[ch.left_velocity] = 1000.0 * packet.wheel_speed[0] + normal(noise.wheel_velocity);
        values[ch.right_velocity] = 1000.0 * packet.wheel_speed[1] + normal(noise.wheel_velocity);
        values[ch.battery_voltage] =
            1000.0 * self.battery.bus_voltage + normal(noise.battery_voltage);
        values[ch.battery_current] = 1000.0 * self.battery.current + normal(noise.battery_current);
        let missed = noise.beacon_miss > 0.0 && rng.random::<f64>() < noise.beacon_miss;
        values[ch.ir_byte] = if missed || !(red || green || force_field) {
            255.0
        } else {
            f64::from(
                240 | (u8::from(red) << 3) | (u8::from(green) << 2) | (u8::from(force_field) << 1),
            )
        };

        values[ch.bump_left] = bit(packet.bump_left);
        values[ch.bump_right] = bit(packet.bump_right);
        values[ch.bump_both] = bit(packet.bump_left && packet.bump_right);
        values[ch.wheel_drop_left] = bit(self.dropped[0]);
        values[ch.wheel_drop_right] = bit(self.dropped[1]);
        values[ch.wheel_drop_caster] = bit(self.dropped[2]);
        values[ch.virtual_wall] = 0.0;
        values[ch.overcurrent_left] = bit(self.current[0].abs() >= p.overcurrent);
        values[ch.overcurrent_right] = bit(self.current[1].abs() >= p.overcurrent);
        values[ch.button_play] = 0.0;
        values[ch.button_advance] = 0.0;
        values[ch.distance] = packet.distance;
        values[ch.angle] = packet.angle;
        // The OI's charging states: 0 not charging, 2 full charging, 3 trickle, 4 waiting.
        values[ch.charging_state] = match self.battery.state {
            ChargeState::NotCharging => 0.0,
            ChargeState::Charging => 2.0,
            ChargeState::ToppingOff => 3.0,
            ChargeState::Charged => 4.0,
        };
        values[ch.battery_temperature] = self.battery_temperature;
        let capacity = 1000.0 * p.battery.capacity;
        values[ch.battery_charge] = capacity * self.battery.charge;
        values[ch.battery_capacity] = capacity;
        values[ch.source_home_base] = bit(self.docked);
        values[ch.source_internal] = 0.0;
        // Full mode: the learner drives, and the firmware's safety reflexes are off.
        values[ch.oi_mode] = 3.0;
        values[ch.requested_left] = self.target[0];
        values[ch.requested_right] = self.target[1];

        for (v, spec) in values.iter_mut().zip(self.legend.channels()) {
            if spec.kind != ChannelKind::Continuous {
                *v = v.round();
            }
            *v = spec.clamp(*v);
        }
        Observation::new(self.time(), values)
    }
}

/// A box of `kg` in the bay (about 15 × 20 cm): its own moment of inertia, kg·m².
fn cargo_own_inertia(kg: f64) -> f64 {
    kg * (0.15f64.powi(2) + 0.20f64.powi(2)) / 12.0
}

fn pose_to_rapier(pose: Pose2) -> Pose {
    Pose::from_parts(
        Vector::new(pose.x as f32, pose.y as f32, 0.0),
        Rotation::from_rotation_z(pose.theta as f32),
    )
}

/// A base-frame point in the world, at `pose`.
fn to_world(pose: &Pose2, p: V3) -> V3 {
    let (s, c) = pose.theta.sin_cos();
    [
        pose.x + c * p[0] - s * p[1],
        pose.y + s * p[0] + c * p[1],
        p[2],
    ]
}

/// A base-frame direction in the world, at `pose`.
fn dir_to_world(pose: &Pose2, d: V3) -> V3 {
    let (s, c) = pose.theta.sin_cos();
    [c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]]
}

impl Robot for SimCreate {
    fn legend(&self) -> &Legend {
        &self.legend
    }

    fn actions(&self) -> &ActionSet {
        &self.actions
    }

    fn step(&mut self, command: &Command) -> Result<Observation, RobotError> {
        self.target = self.target_of(command)?;
        for _ in 0..self.steps_per_control {
            self.physics_step();
        }
        Ok(self.sample())
    }

    fn observe(&mut self) -> Result<Observation, RobotError> {
        Ok(self.sample())
    }
}

/// Compile-time check: the simulated robot can cross threads.
const _: () = {
    fn send<T: Send>() {}
    let _ = send::<SimCreate>;
};
