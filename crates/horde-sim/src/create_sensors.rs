//! The simulated Create's sensors, read every 15 ms packet (see [`SimCreate`]'s module docs
//! for what each one models): the bumper from the chassis's contacts, odometry from the
//! encoders, the side wall and cliff sensors, the Home Base's beacon codes, and the packet's
//! other channels, every one as the OI reports it.

use rand::Rng;
use rand_distr::StandardNormal;

use super::battery::ChargeState;
use super::chassis::wrap;
use super::create::SimCreate;
use super::world::PHYSICS_STEP;
use horde_robot::{ChannelKind, Legend, Observation, Pose2, RobotError};

/// Contacts within this angle either side of straight ahead press both bumpers, degrees.
pub const BUMPER_OVERLAP_DEG: f64 = 12.0;

/// The force that presses a bumper switch, N.
pub const BUMPER_FORCE: f64 = 1.0;

/// The bumper covers the front of the body up to this angle either side, degrees.
const BUMPER_HALF_ARC_DEG: f64 = 100.0;

/// The largest wall and cliff signal the robot reports (thesis Figs. 3.1–3.2: 0 to 255; the
/// OI's packets have room for 12 bits).
const SIGNAL_CEILING: f64 = 255.0;

/// The channel positions in the Create's legend, looked up once by name.
#[derive(Clone, Debug)]
pub(super) struct Channels {
    pub(super) bump_right: usize,
    pub(super) bump_left: usize,
    pub(super) bump_both: usize,
    pub(super) wheel_drop_right: usize,
    pub(super) wheel_drop_left: usize,
    pub(super) wheel_drop_caster: usize,
    pub(super) wall: usize,
    /// Left, front left, front right, right.
    pub(super) cliff: [usize; 4],
    pub(super) virtual_wall: usize,
    pub(super) overcurrent_left: usize,
    pub(super) overcurrent_right: usize,
    pub(super) ir_byte: usize,
    pub(super) button_play: usize,
    pub(super) button_advance: usize,
    pub(super) distance: usize,
    pub(super) angle: usize,
    pub(super) charging_state: usize,
    pub(super) battery_voltage: usize,
    pub(super) battery_current: usize,
    pub(super) battery_temperature: usize,
    pub(super) battery_charge: usize,
    pub(super) battery_capacity: usize,
    pub(super) wall_signal: usize,
    pub(super) cliff_signal: [usize; 4],
    pub(super) source_home_base: usize,
    pub(super) source_internal: usize,
    pub(super) oi_mode: usize,
    pub(super) requested_right: usize,
    pub(super) requested_left: usize,
    pub(super) left_velocity: usize,
    pub(super) right_velocity: usize,
}

impl Channels {
    pub(super) fn new(legend: &Legend) -> Result<Self, RobotError> {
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
pub(super) struct Packet {
    /// Whole millimetres and degrees, as the OI reports them.
    pub(super) distance: f64,
    pub(super) angle: f64,
    /// Mean rim speeds, left then right, m/s.
    pub(super) wheel_speed: [f64; 2],
    pub(super) bump_left: bool,
    pub(super) bump_right: bool,
}

impl SimCreate {
    /// Whether the bumper's left and right halves are pressed now: a contact on the front of the
    /// body that pushed back with at least [`BUMPER_FORCE`] during the last step (the contact
    /// solver's impulse), on the side its normal points to.
    pub(super) fn bumper_contacts(&self) -> [bool; 2] {
        let physics = self.chassis.world.physics();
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

    /// Ends a 15 ms packet: odometry from the encoders (nominal radius and track), whole
    /// millimetres and degrees with the remainders carried over; the bumpers pressed during it.
    pub(super) fn close_packet(&mut self) {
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
        let Some(dock) = &self.chassis.world.pen().data().dock else {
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
        let receiver = pose.point_to_world(self.model.ir_receiver.position);
        let (dx, dy) = (receiver[0] - emitter[0], receiver[1] - emitter[1]);
        let distance = (dx * dx + dy * dy).sqrt();
        let ahead = axis[0] * dx + axis[1] * dy;
        if ahead <= 0.0 || distance > b.buoy_range.max(b.force_field_range) {
            return [false; 3];
        }
        if !self
            .chassis
            .world
            .line_of_sight(receiver, emitter, Some(self.chassis.body))
        {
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
    pub(super) fn sample(&mut self) -> Observation {
        let pose = self.pose();
        let p = &self.config.create;
        let noise = p.noise.clone();
        let ch = &self.channels;
        let mut values = vec![0.0; self.legend.len()];
        let bit = |b: bool| if b { 1.0 } else { 0.0 };

        // The side wall sensor.
        let wall = &self.model.wall;
        let wall_clean = self
            .chassis
            .world
            .cast_ray(
                pose.point_to_world(wall.position),
                pose.direction_to_world(wall.direction),
                p.wall.range,
                Some(self.chassis.body),
            )
            .map_or(0.0, |(d, cos)| {
                p.wall.peak * cos * (1.0 - d / p.wall.range).max(0.0).powi(2)
            });
        // The cliff sensors.
        let cliff_clean: [(f64, bool); 4] = std::array::from_fn(|k| {
            let at = pose.point_to_world(self.model.cliff[k].position);
            if self.chassis.world.surface_at(at[0], at[1]).lifted {
                (p.cliff.ambient, true)
            } else {
                let reflectance = self.chassis.world.floor_reflectance(at[0], at[1]);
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
