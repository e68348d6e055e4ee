//! A kinematic Create: the iRobot Create as a disc in a square pen, with no physics — wheels
//! that turn at once at the velocity commanded, bumpers that press when the disc touches a wall
//! (and stop it going further), a right-hand wall sensor, and a battery that drains with the
//! wheels' speed. It is what the virtual OI port serves when no physics model of the Create is
//! asked for, and what the driver tests drive: small, deterministic (no randomness at all), and
//! fast.
//!
//! The robot frame is x forward, y to the left, θ counter-clockwise. The pen spans
//! `[−side/2, side/2]` on both axes; the robot starts at its centre facing +x.

use horde_robot::{
    ActionSet, CREATE_CYCLE_SECONDS, CREATE_MAX_WHEEL_VELOCITY, Command, Legend, Observation,
    Pose2, Robot, RobotError, create_actions, create_legend,
};

use super::create_packets::{CREATE_WHEEL_BASE_MM, CreateChannels, drive_direct_of};

/// The Create's radius, m.
pub const CREATE_RADIUS: f64 = 0.17;

/// See the module docs.
#[derive(Clone, Debug)]
pub struct KinematicCreate {
    legend: Legend,
    actions: ActionSet,
    channels: CreateChannels,
    period: f64,
    side: f64,
    pose: Pose2,
    time: f64,
    /// The wheels (left, right) of the last step, mm/s.
    wheels: (f64, f64),
    /// Odometry of the last step.
    distance_mm: f64,
    angle_deg: f64,
    charge_mah: f64,
}

impl KinematicCreate {
    /// A robot at the centre of a pen `side` metres wide, stepping `period` seconds (at least
    /// the Create's 15 ms).
    pub fn new(period: f64, side: f64) -> Result<KinematicCreate, RobotError> {
        if !(period.is_finite() && period >= CREATE_CYCLE_SECONDS) {
            return Err(RobotError::InvalidCycle(period));
        }
        if !(side.is_finite() && side > 4.0 * CREATE_RADIUS) {
            return Err(RobotError::Device {
                robot: "create".into(),
                message: format!(
                    "a pen {side} m wide does not fit the robot: it must be over {} m",
                    4.0 * CREATE_RADIUS
                ),
            });
        }
        let legend = create_legend();
        let channels = CreateChannels::new(&legend)?;
        Ok(KinematicCreate {
            legend,
            actions: create_actions(),
            channels,
            period,
            side,
            pose: Pose2 {
                x: 0.0,
                y: 0.0,
                theta: 0.0,
            },
            time: 0.0,
            wheels: (0.0, 0.0),
            distance_mm: 0.0,
            angle_deg: 0.0,
            charge_mah: 2500.0,
        })
    }

    /// A 15 ms robot in a 2 m pen.
    pub fn in_small_pen() -> KinematicCreate {
        KinematicCreate::new(CREATE_CYCLE_SECONDS, 2.0).expect("valid defaults")
    }

    pub fn pose(&self) -> Pose2 {
        self.pose
    }

    /// The walls the disc at `(x, y)` touches, as the directions (world angle) of the contact.
    fn contacts(&self, x: f64, y: f64) -> Vec<f64> {
        let h = self.side / 2.0 - CREATE_RADIUS;
        let mut out = Vec::new();
        if x >= h {
            out.push(0.0);
        }
        if x <= -h {
            out.push(std::f64::consts::PI);
        }
        if y >= h {
            out.push(std::f64::consts::FRAC_PI_2);
        }
        if y <= -h {
            out.push(-std::f64::consts::FRAC_PI_2);
        }
        out
    }

    /// Which bumpers (left, right) the contacts press: a contact within 90° of the heading
    /// presses the bumper on its side, both within 15° of straight ahead.
    fn bumpers(&self) -> (bool, bool) {
        let (mut left, mut right) = (false, false);
        for direction in self.contacts(self.pose.x, self.pose.y) {
            let relative = wrap(direction - self.pose.theta);
            if relative.abs() < std::f64::consts::FRAC_PI_2 {
                let both = relative.abs() < 15f64.to_radians();
                left |= both || relative > 0.0;
                right |= both || relative < 0.0;
            }
        }
        (left, right)
    }

    /// The distance from the robot's right side to the wall beside it, m, along the robot's −y.
    fn right_wall_distance(&self) -> f64 {
        let direction = self.pose.theta - std::f64::consts::FRAC_PI_2;
        let (dx, dy) = (direction.cos(), direction.sin());
        let half = self.side / 2.0;
        let mut best = f64::INFINITY;
        for (d, p) in [(dx, self.pose.x), (dy, self.pose.y)] {
            if d > 1e-9 {
                best = best.min((half - p) / d);
            } else if d < -1e-9 {
                best = best.min((-half - p) / d);
            }
        }
        (best - CREATE_RADIUS).max(0.0)
    }

    fn observation(&self) -> Observation {
        let c = &self.channels;
        let legend = &self.legend;
        let mut values = vec![0.0; legend.len()];
        let set = |values: &mut Vec<f64>, name: &str, v: f64| {
            if let Some(i) = legend.index_of(name) {
                values[i] = v;
            }
        };
        let (left, right) = self.bumpers();
        set(&mut values, "BumpLeft", f64::from(left));
        set(&mut values, "BumpRight", f64::from(right));
        let wall = self.right_wall_distance();
        set(&mut values, "Wall", f64::from(wall < 0.05));
        set(
            &mut values,
            "WallSignal",
            (4095.0 * (-wall / 0.05).exp()).round(),
        );
        for name in [
            "CliffLeftSignal",
            "CliffFrontLeftSignal",
            "CliffFrontRightSignal",
            "CliffRightSignal",
        ] {
            set(&mut values, name, 1200.0);
        }
        set(&mut values, "IRByte", 255.0);
        set(&mut values, "Distance", self.distance_mm);
        set(&mut values, "Angle", self.angle_deg);
        let current = -(150.0 + 0.6 * (self.wheels.0.abs() + self.wheels.1.abs()));
        set(&mut values, "BatteryVoltage", 16000.0);
        set(&mut values, "BatteryCurrent", current.round());
        set(&mut values, "BatteryTemperature", 25.0);
        set(&mut values, "BatteryCharge", self.charge_mah.round());
        set(&mut values, "BatteryCapacity", 2700.0);
        set(&mut values, "OIMode", 3.0);
        set(&mut values, "RequestedLeftVelocity", self.wheels.0);
        set(&mut values, "RequestedRightVelocity", self.wheels.1);
        c.derive_bump_both(&mut values);
        values[c.left_velocity] = self.wheels.0;
        values[c.right_velocity] = self.wheels.1;
        Observation::new(self.time, values)
    }
}

fn wrap(angle: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    (angle + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI
}

impl Robot for KinematicCreate {
    fn legend(&self) -> &Legend {
        &self.legend
    }

    fn actions(&self) -> &ActionSet {
        &self.actions
    }

    fn step(&mut self, command: &Command) -> Result<Observation, RobotError> {
        let (left, right) = drive_direct_of(&self.actions, command, "create")?;
        let clamp = |v: f64| v.clamp(-CREATE_MAX_WHEEL_VELOCITY, CREATE_MAX_WHEEL_VELOCITY);
        let (left, right) = (clamp(left), clamp(right));
        let dt = self.period;
        let v = (left + right) / 2.0 / 1000.0; // m/s
        let omega = (right - left) / CREATE_WHEEL_BASE_MM; // rad/s
        let theta = wrap(self.pose.theta + omega * dt);
        let heading = (self.pose.theta + theta) / 2.0;
        let (mut x, mut y) = (
            self.pose.x + v * dt * heading.cos(),
            self.pose.y + v * dt * heading.sin(),
        );
        // A wall stops the disc: keep it inside, and lose the motion into the wall.
        let h = self.side / 2.0 - CREATE_RADIUS;
        x = x.clamp(-h, h);
        y = y.clamp(-h, h);
        let moved = ((x - self.pose.x).powi(2) + (y - self.pose.y).powi(2)).sqrt();
        let forward = (x - self.pose.x) * heading.cos() + (y - self.pose.y) * heading.sin();
        self.distance_mm = moved.copysign(forward) * 1000.0;
        self.angle_deg = wrap(theta - self.pose.theta).to_degrees();
        self.pose = Pose2 { x, y, theta };
        self.wheels = (left, right);
        let current_ma = 150.0 + 0.6 * (left.abs() + right.abs());
        self.charge_mah = (self.charge_mah - current_ma * dt / 3600.0).max(0.0);
        self.time += dt;
        Ok(self.observation())
    }

    fn observe(&mut self) -> Result<Observation, RobotError> {
        Ok(self.observation())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn driving_forward_ends_at_the_wall_with_both_bumpers() {
        let mut robot = KinematicCreate::in_small_pen();
        let forward = Command::Discrete(robot.actions().index_of("forward").unwrap());
        let legend = robot.legend().clone();
        let mut first = None;
        for t in 0..400 {
            let obs = robot.step(&forward).unwrap();
            if obs.get(&legend, "BumpBoth").unwrap() == 1.0 && first.is_none() {
                first = Some(t);
            }
        }
        // 0.83 m to the wall at 0.2 m/s: about 277 steps of 15 ms.
        let first = first.expect("the robot reaches the wall");
        assert!((270..=285).contains(&first), "{first}");
        assert!((robot.pose().x - (1.0 - CREATE_RADIUS)).abs() < 1e-9);
        let obs = robot.step(&forward).unwrap();
        assert_eq!(obs.get(&legend, "Distance").unwrap(), 0.0);
        // Backing off releases the bumpers.
        let backward = Command::Discrete(robot.actions().index_of("backward").unwrap());
        let obs = robot.step(&backward).unwrap();
        assert!(obs.get(&legend, "Distance").unwrap() < 0.0);
        assert_eq!(obs.get(&legend, "BumpBoth").unwrap(), 0.0);
    }

    #[test]
    fn rotating_turns_by_the_wheel_base() {
        let mut robot = KinematicCreate::in_small_pen();
        let left = Command::Discrete(robot.actions().index_of("rotate_left").unwrap());
        let obs = robot.step(&left).unwrap();
        // 200 mm/s of wheel difference over 258 mm for 15 ms.
        let expected = (200.0 / 258.0 * 0.015f64).to_degrees();
        let angle = obs.get(robot.legend(), "Angle").unwrap();
        assert!((angle - expected).abs() < 1e-9, "{angle}");
        assert!(robot.pose().theta > 0.0);
    }
}
