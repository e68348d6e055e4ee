//! The Critterbot's sensor models: one reading per channel of
//! [`critterbot_legend`](horde_robot::critterbot_legend), in its units, taken at the end of a
//! 10 ms sensor cycle.
//!
//! - **IRDistance** ×10: a ray cast (rapier's query pipeline) along each sensor's axis to the
//!   first wall, dock or obstacle; a Sharp-style response `floor + scale·(1/(d+offset) −
//!   1/(range+offset))` (larger when nearer, saturating at 255 against the skin), nothing
//!   returned at glancing incidence or beyond range.
//! - **Light** ×4: room light plus each lit lamp's `intensity·cosθ/d²` (θ between the sensor's
//!   axis and the lamp, inverse-square fall-off), if the lamp is in line of sight; a 10-bit ADC.
//! - **IRLight** ×8: room infrared, each lit lamp's infrared, and the dock's emitter while its
//!   50 Hz square pulse is on at the sampling instant, with its beam pattern — only in line of
//!   sight.
//! - **Thermal** ×8: room temperature, raised towards each lamp shade's temperature by the
//!   fraction of the view it fills, `min(1, area·cosθ/d²)`.
//! - **Magnetic** ×3: the pen's field (Earth plus dipoles) at the sensor, rotated into the body
//!   frame, plus the robot's hard-iron offset.
//! - **Acceleration** ×3: the specific force over the last cycle, `(Δv/Δt − g)` in the body
//!   frame in g (so Z reads +1 at rest and a wall impact saturates X or Y), plus motor
//!   vibration.
//! - **RotationalVelocity**: the mean yaw rate over the last cycle, °/s, plus the gyro's bias.
//! - **Motor** ×3 each: rim speed (encoder), applied voltage, current magnitude, winding
//!   temperature, the last drive request, and the overheating flag; **BusVoltage**,
//!   **PowerSource**, **ChargeState** from the battery and dock.
//!
//! Light, IRLight and Thermal share one occlusion ray per source from the centre of the top
//! plate, where those sensors sit. Whole-number channels are rounded, and every reading is
//! clamped to its channel's range, as the robot's ADCs do.

use super::chassis::GRAVITY;
use super::critterbot::SimCritterbot;
use super::model::V3;
use horde_robot::{ChannelKind, Observation};

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// A point source seen from the robot's top plate.
struct Source {
    position: V3,
    /// Light counts, IRLight counts (steady), IRLight counts (pulsed), at 1 m head-on.
    light: f64,
    infrared: f64,
    pulsed: f64,
    /// The emitter's axis, for a beam; `None` for an isotropic lamp.
    beam: Option<(V3, f64)>,
    /// Thermal: the temperature excess over the room, °C, and the radiating area, m².
    heat: f64,
    area: f64,
    visible: bool,
}

impl SimCritterbot {
    /// The observation at the end of the last sensor cycle.
    pub(super) fn sample(&mut self) -> Observation {
        // The instant within the cycle at which the pulsed IR is caught.
        let jitter = if self.config.realism.sample_jitter {
            self.uniform()
        } else {
            0.0
        };
        let time = self.time();
        let pose = self.pose();
        let world = &self.chassis.world;
        let data = world.pen().data();
        let model = &self.model;
        let room_t = data.room.temperature;
        let mut values = vec![0.0; self.legend.len()];
        let ch = &self.channels;
        let noise_p = self.config.noise.clone();

        let at = |p: V3| pose.point_to_world(p);
        let dir = |d: V3| pose.direction_to_world(d);

        // IR distance.
        let ir = &self.config.ir_distance;
        let mut ir_clean = [0.0; 10];
        for (k, m) in model.ir_distance.iter().enumerate() {
            let hit = world.cast_ray(
                at(m.position),
                dir(m.direction),
                ir.range,
                Some(self.chassis.body),
            );
            let distance = hit.and_then(|(d, cos)| (cos >= ir.min_cosine).then_some(d));
            ir_clean[k] = ir.reading(distance);
        }

        // The point sources: lamps, then the dock.
        let top = at([0.0, 0.0, model.light[0].position[2] + 0.01]);
        let sample_time = time - jitter * horde_robot::CRITTERBOT_CYCLE_SECONDS;
        let mut sources = Vec::with_capacity(data.lamp.len() + 1);
        for (i, lamp) in data.lamp.iter().enumerate() {
            let on = world.lamp_on(i);
            let heat = world.lamp_shade_temperature(i).unwrap_or(room_t) - room_t;
            if !on && heat.abs() < 0.05 {
                continue;
            }
            sources.push(Source {
                position: lamp.position,
                light: if on { lamp.intensity } else { 0.0 },
                infrared: if on { lamp.infrared } else { 0.0 },
                pulsed: 0.0,
                beam: None,
                heat,
                area: lamp.radiating_area,
                visible: world.line_of_sight(top, lamp.position, Some(self.chassis.body)),
            });
        }
        if let Some(dock) = &data.dock {
            let phase =
                (sample_time * dock.pulse_hz * self.dock_rate + self.dock_phase).rem_euclid(1.0);
            if phase < 0.5 && dock.intensity > 0.0 {
                let f = dock.facing.to_radians();
                let axis = [f.cos(), f.sin(), 0.0];
                let position = [
                    dock.position[0] + 0.005 * axis[0],
                    dock.position[1] + 0.005 * axis[1],
                    dock.emitter_height,
                ];
                sources.push(Source {
                    position,
                    light: 0.0,
                    infrared: 0.0,
                    pulsed: dock.intensity,
                    beam: Some((axis, dock.beam_half_angle.to_radians())),
                    heat: 0.0,
                    area: 0.0,
                    visible: world.line_of_sight(top, position, Some(self.chassis.body)),
                });
            }
        }
        // Incidence factor `cosθ/d²` of `source` on a sensor mounted at `m`, and d².
        let incidence = |m: &super::model::Mount, s: &Source| -> (f64, f64) {
            let p = at(m.position);
            let to = sub(s.position, p);
            let d2 = dot(to, to).max(1e-4);
            let cos = dot(dir(m.direction), to) / d2.sqrt();
            (cos.max(0.0) / d2, d2)
        };
        let beam = |s: &Source, p: V3| -> f64 {
            match s.beam {
                None => 1.0,
                Some((axis, half)) => {
                    let from = sub(p, s.position);
                    let off = (dot(axis, from) / norm(from).max(1e-6))
                        .clamp(-1.0, 1.0)
                        .acos();
                    if off >= half {
                        0.0
                    } else {
                        let x = std::f64::consts::FRAC_PI_2 * off / half;
                        x.cos() * x.cos()
                    }
                }
            }
        };

        let mut light_clean = [world.room_light(); 4];
        for (k, m) in model.light.iter().enumerate() {
            for s in sources.iter().filter(|s| s.visible && s.light > 0.0) {
                light_clean[k] += s.light * incidence(m, s).0;
            }
        }
        let mut ir_light_clean = [data.room.infrared; 8];
        for (k, m) in model.ir_light.iter().enumerate() {
            for s in sources.iter().filter(|s| s.visible) {
                let (f, _) = incidence(m, s);
                ir_light_clean[k] += f * (s.infrared + s.pulsed * beam(s, at(m.position)));
            }
        }
        let mut thermal_clean = [room_t; 8];
        for (k, m) in model.thermal.iter().enumerate() {
            for s in sources.iter().filter(|s| s.visible && s.heat != 0.0) {
                thermal_clean[k] += s.heat * (s.area * incidence(m, s).0).min(1.0);
            }
        }

        // Magnetometer.
        let b = world.pen().magnetic_field(at(model.magnetometer.position));
        let (sn, cs) = pose.theta.sin_cos();
        let offset = self.config.realism.magnetometer_offset;
        let magnetic = [
            cs * b[0] + sn * b[1] + offset[0],
            -sn * b[0] + cs * b[1] + offset[1],
            b[2] + offset[2],
        ];

        // Inertial sensors over the last cycle.
        let first = self.history[0];
        let last = *self.history.last().expect("non-empty history");
        let span = (self.history.len() - 1) as f64 * super::world::PHYSICS_STEP;
        let ax = (last.velocity[0] - first.velocity[0]) / span;
        let ay = (last.velocity[1] - first.velocity[1]) / span;
        let accel = [
            (cs * ax + sn * ay) / GRAVITY,
            (-sn * ax + cs * ay) / GRAVITY,
            1.0,
        ];
        let yaw_rate = (last.heading - first.heading) / span;
        let mean_rim: f64 = (0..3)
            .map(|i| (self.omega[i] * self.radii[i]).abs())
            .sum::<f64>()
            / 3.0;

        // Fill in, with noise.
        let rng = &mut self.rng;
        let mut normal = |sd: f64| -> f64 {
            if sd == 0.0 {
                0.0
            } else {
                use rand::Rng;
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                sd * z
            }
        };
        for k in 0..10 {
            values[ch.ir_distance[k]] = ir_clean[k] + normal(noise_p.ir_distance);
        }
        for k in 0..4 {
            let v = light_clean[k];
            values[ch.light[k]] = v + normal(noise_p.light + noise_p.light_relative * v);
        }
        for k in 0..8 {
            values[ch.ir_light[k]] = ir_light_clean[k] + normal(noise_p.ir_light);
            values[ch.thermal[k]] = thermal_clean[k] + normal(noise_p.thermal);
        }
        values[ch.rotational_velocity] =
            yaw_rate.to_degrees() + self.gyro_bias + normal(noise_p.rotational_velocity);
        let accel_sd = noise_p.acceleration + noise_p.vibration * mean_rim;
        for k in 0..3 {
            values[ch.magnetic[k]] = magnetic[k] + normal(noise_p.magnetic);
            values[ch.acceleration[k]] = accel[k] + normal(accel_sd);
        }
        for i in 0..3 {
            values[ch.motor_speed[i]] = self.omega[i] * self.radii[i] + normal(noise_p.motor_speed);
            values[ch.motor_voltage[i]] = self.applied[i];
            values[ch.motor_current[i]] =
                (self.current[i].abs() * 1000.0 + normal(noise_p.motor_current)).max(0.0);
            values[ch.motor_temperature[i]] =
                self.thermal.temperatures[i] + normal(noise_p.motor_temperature);
            values[ch.last_motor_request[i]] = self.request[i];
        }
        values[ch.overheating] = if self.thermal.shut_down { 1.0 } else { 0.0 };
        values[ch.bus_voltage] = self.battery.bus_voltage + normal(noise_p.bus_voltage);
        values[ch.power_source] = if self.battery.on_charger { 1.0 } else { 0.0 };
        values[ch.charge_state] = self.battery.state as u8 as f64;

        for (v, spec) in values.iter_mut().zip(self.legend.channels()) {
            if spec.kind != ChannelKind::Continuous {
                *v = v.round();
            }
            *v = spec.clamp(*v);
        }
        Observation::new(time, values)
    }
}
