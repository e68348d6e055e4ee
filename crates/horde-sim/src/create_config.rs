//! The simulated Create's own parameters, [`CreateParams`] (the `create` table of a
//! [`SimConfig`](super::SimConfig)): its gear motors and their velocity controller, its
//! battery, the traction and scrub of its tyres and caster, the response curves of its wall,
//! cliff and beacon sensors, the mass of the thesis's load, and its noise. Defaults are
//! calibrated to iRobot's published figures where there are any (0.5 m/s, a 14.4 V NiMH pack
//! of about 3 A·h, 15 ms packets) and are this crate's choices elsewhere; the doc of each field
//! says which.

use serde::{Deserialize, Serialize};

use super::battery::BatteryParams;
use super::error::{SimError, check_non_negative, check_positive};
use super::motor::{MotorParams, PidParams};

/// The side wall sensor (OI packet 27): a short-range reflective IR sensor ("approximately two
/// inch range", 0–255, thesis Fig. 3.1). A wall at `d` m along its axis seen at incidence
/// cosine `c` reads `peak·c·(1 − d/range)²`, 0 beyond `range`; the `Wall` bit is set at
/// `threshold` and above.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallSensorParams {
    pub range: f64,
    pub peak: f64,
    pub threshold: f64,
}

impl Default for WallSensorParams {
    fn default() -> Self {
        // About 5 cm of range beyond the bumper, as on the robot.
        Self {
            range: 0.06,
            peak: 255.0,
            threshold: 40.0,
        }
    }
}

/// The four downward cliff sensors (OI packets 28–31): the IR light reflected by the floor,
/// `white·reflectance + ambient` counts, up to 255 (the robot's readings, thesis Fig. 3.2; the
/// black tape reads low, §6.2.2). With the robot lifted off the floor they see nothing but
/// `ambient`, and their cliff bits (packets 9–12) are set; tape on the floor is not a drop and
/// sets no bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CliffSensorParams {
    /// Counts over a white floor (reflectance 1), before the 255 ceiling.
    pub white: f64,
    /// Counts with nothing under the sensor.
    pub ambient: f64,
}

impl Default for CliffSensorParams {
    fn default() -> Self {
        // Wood (0.55) reads about 210, carpet (0.35) about 140, the tape (0.05) about 24.
        Self {
            white: 375.0,
            ambient: 5.0,
        }
    }
}

/// The Home Base's IR beacon, as the Create's omnidirectional receiver decodes it (OI packet
/// 17): a red buoy beam on the left of the dock's axis (as the robot facing the dock sees it)
/// and a green buoy on the right, overlapping by `overlap` degrees either side of the axis,
/// each reaching `buoy_range` m within `buoy_half_angle` of the axis; and a force field all
/// round its front within `force_field_range` m. Seen only in line of sight.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeaconParams {
    pub buoy_range: f64,
    /// Degrees.
    pub buoy_half_angle: f64,
    /// Degrees.
    pub overlap: f64,
    pub force_field_range: f64,
}

impl Default for BeaconParams {
    fn default() -> Self {
        // The real base reaches a few metres in open space; in the small pen the beams are
        // taken to fade by 1.5 m so that the far half of the pen sees nothing.
        Self {
            buoy_range: 1.5,
            buoy_half_angle: 60.0,
            overlap: 8.0,
            force_field_range: 0.45,
        }
    }
}

/// The Create's measurement noise (standard deviations in the channel's unit), and how often
/// its IR receiver misses a beacon character.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CreateNoiseParams {
    /// WallSignal, counts.
    pub wall_signal: f64,
    /// Cliff*Signal, counts.
    pub cliff_signal: f64,
    /// Left/RightWheelVelocity, mm/s.
    pub wheel_velocity: f64,
    /// BatteryVoltage, mV.
    pub battery_voltage: f64,
    /// BatteryCurrent, mA.
    pub battery_current: f64,
    /// The probability that a cycle's beacon character is lost (IRByte reads 255).
    pub beacon_miss: f64,
}

impl Default for CreateNoiseParams {
    fn default() -> Self {
        Self {
            wall_signal: 2.0,
            cliff_signal: 3.0,
            wheel_velocity: 4.0,
            battery_voltage: 20.0,
            battery_current: 15.0,
            beacon_miss: 0.03,
        }
    }
}

impl CreateNoiseParams {
    /// No noise at all.
    pub fn none() -> Self {
        Self {
            wall_signal: 0.0,
            cliff_signal: 0.0,
            wheel_velocity: 0.0,
            battery_voltage: 0.0,
            battery_current: 0.0,
            beacon_miss: 0.0,
        }
    }

    fn check(&self) -> Result<(), SimError> {
        for (field, v) in [
            ("create.noise.wall_signal", self.wall_signal),
            ("create.noise.cliff_signal", self.cliff_signal),
            ("create.noise.wheel_velocity", self.wheel_velocity),
            ("create.noise.battery_voltage", self.battery_voltage),
            ("create.noise.battery_current", self.battery_current),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::config(
                    field,
                    v,
                    "a standard deviation is finite and ≥ 0",
                ));
            }
        }
        if !(0.0..=1.0).contains(&self.beacon_miss) {
            return Err(SimError::config(
                "create.noise.beacon_miss",
                self.beacon_miss,
                "a probability lies in [0, 1]",
            ));
        }
        Ok(())
    }
}

/// Everything the simulated Create needs besides its pen, its URDF and the shared
/// [`SimConfig`](super::SimConfig) fields (seed, control period, start, realism).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CreateParams {
    /// The drive motors, referred to the wheel (see [`MotorParams`]); `slip_stiffness` is the
    /// tyres' along the rim.
    pub motor: MotorParams,
    /// The tyres' stiffness across the rim, N·s/m (up to the friction limit).
    pub lateral_stiffness: f64,
    /// The firmware's wheel-velocity controller under Drive Direct (m/s at the rim → V).
    pub pid: PidParams,
    /// The controller ramps each wheel's set point towards the requested velocity at most this
    /// fast, m/s².
    pub max_acceleration: f64,
    pub battery: BatteryParams,
    /// The lever arm of the tyres' and caster's scrub when the robot turns, m: turning meets
    /// a friction torque `friction · weight · scrub_arm`, so a load raises the motors' current
    /// while rotating (thesis §9).
    pub scrub_arm: f64,
    /// A wheel motor's current at or above this sets its overcurrent bit, A.
    pub overcurrent: f64,
    /// The mass of the thesis's load (5 lb), put in the cargo bay by a scenario's `add_load`, kg.
    pub load_mass: f64,
    /// The pack's temperature: its heat capacity (J/K) and thermal resistance to the air (K/W).
    pub battery_heat_capacity: f64,
    pub battery_thermal_resistance: f64,
    pub wall: WallSensorParams,
    pub cliff: CliffSensorParams,
    pub beacon: BeaconParams,
    pub noise: CreateNoiseParams,
}

impl Default for CreateParams {
    fn default() -> Self {
        Self {
            // k/r = 24 V per m/s at the rim: about 0.6 m/s unloaded at 14.4 V.
            motor: MotorParams {
                torque_constant: 0.86,
                resistance: 6.0,
                reflected_inertia: 2e-4,
                slip_stiffness: 2000.0,
                friction_smoothing: 0.5,
            },
            lateral_stiffness: 4000.0,
            pid: PidParams {
                kff: 24.0,
                kp: 40.0,
                ki: 400.0,
                kd: 0.0,
            },
            max_acceleration: 1.0,
            // A 12-cell NiMH pack, 14.4 V nominal, 3 A·h; the Create's own electronics draw
            // about 0.2 A; its charger about 1.5 A.
            battery: BatteryParams {
                capacity: 3.0,
                initial_charge: 1.0,
                full_voltage: 16.8,
                empty_voltage: 13.6,
                internal_resistance: 0.15,
                electronics_current: 0.2,
                driver_efficiency: 0.85,
                charge_current: 1.5,
                taper_from: 0.9,
            },
            scrub_arm: 0.03,
            overcurrent: 1.0,
            load_mass: 2.27,
            battery_heat_capacity: 900.0,
            battery_thermal_resistance: 4.0,
            wall: WallSensorParams::default(),
            cliff: CliffSensorParams::default(),
            beacon: BeaconParams::default(),
            noise: CreateNoiseParams::default(),
        }
    }
}

impl CreateParams {
    /// The defaults without noise.
    pub fn ideal() -> Self {
        Self {
            noise: CreateNoiseParams::none(),
            ..Self::default()
        }
    }

    /// Checks every parameter; the error names the first bad field.
    pub fn check(&self) -> Result<(), SimError> {
        self.motor.check().map_err(|e| prefix(e, "create."))?;
        self.pid.check().map_err(|e| prefix(e, "create."))?;
        self.battery.check().map_err(|e| prefix(e, "create."))?;
        check_positive("create.lateral_stiffness", self.lateral_stiffness)?;
        check_positive("create.max_acceleration", self.max_acceleration)?;
        check_non_negative("create.scrub_arm", self.scrub_arm)?;
        check_positive("create.overcurrent", self.overcurrent)?;
        check_non_negative("create.load_mass", self.load_mass)?;
        check_positive("create.battery_heat_capacity", self.battery_heat_capacity)?;
        check_positive(
            "create.battery_thermal_resistance",
            self.battery_thermal_resistance,
        )?;
        check_positive("create.wall.range", self.wall.range)?;
        check_non_negative("create.wall.peak", self.wall.peak)?;
        check_non_negative("create.wall.threshold", self.wall.threshold)?;
        check_non_negative("create.cliff.white", self.cliff.white)?;
        check_non_negative("create.cliff.ambient", self.cliff.ambient)?;
        check_non_negative("create.beacon.buoy_range", self.beacon.buoy_range)?;
        check_non_negative(
            "create.beacon.force_field_range",
            self.beacon.force_field_range,
        )?;
        for (field, v) in [
            ("create.beacon.buoy_half_angle", self.beacon.buoy_half_angle),
            ("create.beacon.overlap", self.beacon.overlap),
        ] {
            if !(v.is_finite() && (0.0..=180.0).contains(&v)) {
                return Err(SimError::config(field, v, "it must lie in [0°, 180°]"));
            }
        }
        self.noise.check()
    }
}

/// The same error with its field's name prefixed (`motor.resistance` → `create.motor.resistance`).
fn prefix(e: SimError, p: &str) -> SimError {
    match e {
        SimError::InvalidConfig {
            field,
            value,
            allowed,
        } => SimError::InvalidConfig {
            field: format!("{p}{field}"),
            value,
            allowed,
        },
        other => other,
    }
}
