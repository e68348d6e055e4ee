//! What the two simulated robots share: a [`Chassis`], one rigid body on the floor of a
//! [`World`] with its colliders, that knows where it is ([`Chassis::pose`]), how fast it goes,
//! whether it overlaps anything fixed, how to be picked up and put down elsewhere, and whether
//! its charging contacts touch the dock. The Critterbot's omni drive and the Create's
//! differential drive push it around; each robot's sensors read it.

use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::{ColliderHandle, QueryFilter, RigidBody, RigidBodyHandle};

use super::config::Pose2;
use super::error::SimError;
use super::model::{ChassisModel, Mount};
use super::pen::Pen;
use super::world::{PHYSICS_STEP, World};

/// Standard gravity, m/s².
pub(crate) const GRAVITY: f64 = 9.80665;

/// Wraps an angle into (−π, π].
pub(super) fn wrap(angle: f64) -> f64 {
    let a = angle.rem_euclid(std::f64::consts::TAU);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else {
        a
    }
}

/// A robot's body in its world: the world (which it owns, with the pen), the body's rapier
/// handle, and the physics steps taken so far.
#[derive(Debug)]
pub(super) struct Chassis {
    pub world: World,
    pub body: RigidBodyHandle,
    /// Physics steps so far.
    pub steps: u64,
}

/// `pose` as a rapier position on the floor.
fn pose_to_rapier(pose: Pose2) -> Pose {
    Pose::from_parts(
        Vector::new(pose.x as f32, pose.y as f32, 0.0),
        Rotation::from_rotation_z(pose.theta as f32),
    )
}

impl Chassis {
    /// Puts `model`'s body with its colliders into a world of `pen` at `start`; returns the
    /// chassis and the colliders' handles. Whether it overlaps anything there is
    /// [`check_clear`]'s to say.
    ///
    /// [`check_clear`]: Self::check_clear
    pub fn new(pen: Pen, model: &ChassisModel, start: Pose2) -> (Self, Vec<ColliderHandle>) {
        let mut world = World::new(pen);
        let mut body = model.body().clone();
        body.set_position(pose_to_rapier(start), false);
        let handle = world.physics_mut().insert_body(body);
        let colliders = model
            .colliders()
            .iter()
            .map(|c| world.physics_mut().insert_collider(c.clone(), Some(handle)))
            .collect();
        world.physics_mut().detect_collisions(&(), &());
        let chassis = Self {
            world,
            body: handle,
            steps: 0,
        };
        (chassis, colliders)
    }

    /// The room's temperature now, °C.
    pub fn room_temperature(&self) -> f64 {
        self.world.pen().data().room.temperature
    }

    /// Simulated seconds since the start.
    pub fn time(&self) -> f64 {
        self.steps as f64 * PHYSICS_STEP
    }

    /// The rigid body.
    pub fn rigid_body(&self) -> &RigidBody {
        &self.world.physics().bodies[self.body]
    }

    /// The rigid body, to push.
    pub fn rigid_body_mut(&mut self) -> &mut RigidBody {
        &mut self.world.physics_mut().bodies[self.body]
    }

    /// Where the body is: its base frame's origin on the floor, and its heading.
    pub fn pose(&self) -> Pose2 {
        let body = self.rigid_body();
        let t = body.translation();
        let forward = *body.rotation() * Vector::X;
        Pose2::new(
            f64::from(t.x),
            f64::from(t.y),
            f64::from(forward.y).atan2(f64::from(forward.x)),
        )
    }

    /// The body's velocity: world-frame m/s of the base origin and rad/s.
    pub fn velocity(&self) -> [f64; 3] {
        let body = self.rigid_body();
        let v = body.velocity_at_point(body.translation());
        [f64::from(v.x), f64::from(v.y), f64::from(body.angvel().z)]
    }

    /// The body's velocity in its own frame at heading `pose.theta`: forward and leftward m/s
    /// of its centre of mass, and rad/s.
    pub fn local_velocity(&self, pose: &Pose2) -> [f64; 3] {
        let body = self.rigid_body();
        let v = body.linvel();
        let (s, c) = pose.theta.sin_cos();
        let (vx, vy) = (f64::from(v.x), f64::from(v.y));
        [
            c * vx + s * vy,
            -s * vx + c * vy,
            f64::from(body.angvel().z),
        ]
    }

    /// One physics step of the world with the body pushed by `wrench` (forward and leftward
    /// force, N, and torque, N·m, in the body frame at heading `theta`), or, `held` in the
    /// air, going nowhere.
    pub fn push_and_step(&mut self, theta: f64, wrench: [f64; 3], held: bool) {
        let body = self.rigid_body_mut();
        body.reset_forces(true);
        body.reset_torques(true);
        if held {
            body.set_linvel(Vector::ZERO, true);
            body.set_angvel(Vector::ZERO, true);
        } else {
            let (s, c) = theta.sin_cos();
            let [fx, fy, tz] = wrench;
            body.add_force(
                Vector::new((c * fx - s * fy) as f32, (s * fx + c * fy) as f32, 0.0),
                true,
            );
            body.add_torque(Vector::new(0.0, 0.0, tz as f32), true);
        }
        self.world.step();
    }

    /// Counts a physics step done, and moves the pen's lamps and room light on to the new time.
    pub fn finish_step(&mut self) {
        self.steps += 1;
        let time = self.time();
        self.world.advance_environment(time, PHYSICS_STEP);
    }

    /// Errors when the body overlaps anything fixed.
    pub fn check_clear(&self) -> Result<(), SimError> {
        let physics = self.world.physics();
        let query = physics
            .query_pipeline_with_filter(QueryFilter::default().exclude_rigid_body(self.body));
        for &ch in self.rigid_body().colliders() {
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

    /// Picks the body up and puts it down at `pose`, at rest. Errors: it would overlap
    /// something there (it is then put back where it was).
    pub fn set_pose(&mut self, pose: Pose2) -> Result<(), SimError> {
        let before = self.pose();
        self.put(pose);
        if let Err(e) = self.check_clear() {
            self.put(before);
            return Err(e);
        }
        Ok(())
    }

    /// Puts the body at `pose`, at rest, and updates the contacts.
    fn put(&mut self, pose: Pose2) {
        let rb = self.rigid_body_mut();
        rb.set_position(pose_to_rapier(pose), true);
        rb.set_linvel(Vector::ZERO, true);
        rb.set_angvel(Vector::ZERO, true);
        self.world.physics_mut().detect_collisions(&(), &());
    }

    /// Whether the charging `contacts` (a base-frame mount) touch the dock's plate, facing it.
    pub fn contacts_on_dock(&self, contacts: &Mount) -> bool {
        let Some(dock) = &self.world.pen().data().dock else {
            return false;
        };
        let pose = self.pose();
        let p = pose.point_to_world(contacts.position);
        let h = pose.direction_to_world(contacts.direction);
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
}

/// What the two simulated robots write the same way around their [`Chassis`], inside their
/// module (`$robot`, its `$model` type, what its base origin is, the path of its battery
/// parameters in its configuration, and further fields for its `Debug`): the accessors of the
/// body, world, battery and dock, `Debug`, and the [`Robot`](horde_robot::Robot) seam, whose
/// `step` runs the robot's own `run_command` and then samples.
macro_rules! sim_robot {
    (
        $robot:ident,
        $model:ty,
        origin: $origin:literal,
        battery: $($battery:ident).+,
        debug: [$($field:ident),*]
    ) => {
        impl std::fmt::Debug for $robot {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($robot))
                    .field("time", &self.time())
                    .field("pose", &self.pose())
                    $(.field(stringify!($field), &self.$field))*
                    .field("world", &self.chassis.world)
                    .finish_non_exhaustive()
            }
        }

        impl $robot {
            /// The configuration it was built with.
            pub fn config(&self) -> &SimConfig {
                &self.config
            }

            /// The pen, its rapier world, lamps and room light.
            pub fn world(&self) -> &World {
                &self.chassis.world
            }

            /// The pen's changeable state: lamps, room light, floor (see [`World`]).
            pub fn world_mut(&mut self) -> &mut World {
                &mut self.chassis.world
            }

            /// The robot's body, wheels and sensor mounts.
            pub fn model(&self) -> &$model {
                &self.model
            }

            /// The chassis's rapier handle in [`world`](Self::world)'s physics.
            pub fn body_handle(&self) -> RigidBodyHandle {
                self.chassis.body
            }

            /// Simulated seconds since the start.
            pub fn time(&self) -> f64 {
                self.chassis.time()
            }

            #[doc = concat!(
                "Where the robot is: the base frame's origin (", $origin, ") on the floor, and its ",
                "heading. Ground truth, for tests, reports and the renderer; the learner never ",
                "sees it."
            )]
            pub fn pose(&self) -> Pose2 {
                self.chassis.pose()
            }

            /// The chassis's velocity: world-frame m/s of the base origin and rad/s.
            pub fn velocity(&self) -> [f64; 3] {
                self.chassis.velocity()
            }

            /// Puts a fully charged pack in (a person swapping the battery during a long run, as
            /// the thesis's 8.5-hour training set of §6.3 needed: a pack lasts 6–8 hours).
            pub fn replace_battery(&mut self) {
                let params = BatteryParams {
                    initial_charge: 1.0,
                    ..self.$($battery).+.clone()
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
        }

        impl Robot for $robot {
            fn legend(&self) -> &Legend {
                &self.legend
            }

            fn actions(&self) -> &ActionSet {
                &self.actions
            }

            fn step(&mut self, command: &Command) -> Result<Observation, RobotError> {
                self.run_command(command)?;
                Ok(self.sample())
            }

            fn observe(&mut self) -> Result<Observation, RobotError> {
                Ok(self.sample())
            }
        }
    };
}
pub(super) use sim_robot;
