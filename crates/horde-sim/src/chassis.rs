//! What the two simulated robots share: a [`Chassis`], one rigid body on the floor of a
//! [`World`] with its colliders, that knows where it is ([`Chassis::pose`]), how fast it goes,
//! whether it overlaps anything fixed, how to be picked up and put down elsewhere, and whether
//! its charging contacts touch the dock. The Critterbot's omni drive and the Create's
//! differential drive push it around; each robot's sensors read it.

use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::prelude::{Collider, ColliderHandle, QueryFilter, RigidBody, RigidBodyHandle};

use super::config::Pose2;
use super::error::SimError;
use super::model::Mount;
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
    /// Puts `body` with its `colliders` into `world` at `start`; returns the chassis and the
    /// colliders' handles. Whether it overlaps anything there is [`check_clear`]'s to say.
    ///
    /// [`check_clear`]: Self::check_clear
    pub fn new(
        mut world: World,
        mut body: RigidBody,
        colliders: &[Collider],
        start: Pose2,
    ) -> (Self, Vec<ColliderHandle>) {
        body.set_position(pose_to_rapier(start), false);
        let handle = world.physics_mut().insert_body(body);
        let colliders = colliders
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
