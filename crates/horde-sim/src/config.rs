//! The simulated Critterbot's parameters: where it starts, how long a control period lasts,
//! its motors, thermal model, battery and PID, its sensors' response curves, and the noise and
//! realism switches. Everything has a default calibrated to the thesis's robot (the numbers the
//! thesis gives; this crate's choices where it is silent). [`SimConfig::check`] validates once;
//! [`SimConfig::ideal`] turns all noise and imperfections off, for tests.

use serde::{Deserialize, Serialize};

use super::battery::BatteryParams;
use super::create_config::CreateParams;
use super::error::SimError;
use super::motor::{MotorParams, PidParams, ThermalParams};

pub use horde_robot::Pose2;

/// Gaussian noise, one standard deviation per channel group, in the channel's unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseParams {
    /// IRDistance, counts.
    pub ir_distance: f64,
    /// Light, counts; plus `light_relative` of the reading.
    pub light: f64,
    pub light_relative: f64,
    /// IRLight, counts.
    pub ir_light: f64,
    /// Thermal, °C.
    pub thermal: f64,
    /// Magnetic, µT.
    pub magnetic: f64,
    /// Acceleration, g; plus `vibration` g per m/s of mean wheel rim speed.
    pub acceleration: f64,
    pub vibration: f64,
    /// RotationalVelocity, °/s.
    pub rotational_velocity: f64,
    /// MotorSpeed, m/s.
    pub motor_speed: f64,
    /// MotorCurrent, mA.
    pub motor_current: f64,
    /// MotorTemperature, °C.
    pub motor_temperature: f64,
    /// BusVoltage, V.
    pub bus_voltage: f64,
}

impl Default for NoiseParams {
    fn default() -> Self {
        Self {
            ir_distance: 1.5,
            light: 2.0,
            light_relative: 0.01,
            ir_light: 3.0,
            thermal: 0.3,
            magnetic: 0.4,
            acceleration: 0.015,
            vibration: 0.08,
            rotational_velocity: 0.8,
            motor_speed: 0.003,
            motor_current: 8.0,
            motor_temperature: 0.2,
            bus_voltage: 0.02,
        }
    }
}

impl NoiseParams {
    /// No noise at all.
    pub fn none() -> Self {
        Self {
            ir_distance: 0.0,
            light: 0.0,
            light_relative: 0.0,
            ir_light: 0.0,
            thermal: 0.0,
            magnetic: 0.0,
            acceleration: 0.0,
            vibration: 0.0,
            rotational_velocity: 0.0,
            motor_speed: 0.0,
            motor_current: 0.0,
            motor_temperature: 0.0,
            bus_voltage: 0.0,
        }
    }

    fn check(&self) -> Result<(), SimError> {
        let fields = [
            ("noise.ir_distance", self.ir_distance),
            ("noise.light", self.light),
            ("noise.light_relative", self.light_relative),
            ("noise.ir_light", self.ir_light),
            ("noise.thermal", self.thermal),
            ("noise.magnetic", self.magnetic),
            ("noise.acceleration", self.acceleration),
            ("noise.vibration", self.vibration),
            ("noise.rotational_velocity", self.rotational_velocity),
            ("noise.motor_speed", self.motor_speed),
            ("noise.motor_current", self.motor_current),
            ("noise.motor_temperature", self.motor_temperature),
            ("noise.bus_voltage", self.bus_voltage),
        ];
        for (field, v) in fields {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::config(
                    field,
                    v,
                    "a standard deviation is finite and ≥ 0",
                ));
            }
        }
        Ok(())
    }
}

/// The robot's imperfections other than noise, each drawn once from the seed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RealismParams {
    /// Standard deviation of each wheel's effective radius, as a fraction (3D-printed wheels
    /// warp: "slightly curved translational movements", thesis §3.3).
    pub wheel_radius_spread: f64,
    /// Standard deviation of the gyro's constant bias, °/s.
    pub gyro_bias: f64,
    /// The magnetometer's hard-iron offset (the robot's own steel and magnets), µT.
    pub magnetometer_offset: [f64; 3],
    /// Whether each reading is taken at a random instant within its 10 ms cycle (the sensor
    /// board polls in turn), so that the dock's 50 Hz pulse is caught at a random phase.
    /// Off: every reading at the cycle's end.
    pub sample_jitter: bool,
    /// The dock's pulse clock runs independently of the robot's: its rate is off by a fraction
    /// drawn from ±[½, 1]·this (an RC oscillator: ±0.5 %), its phase at a random offset.
    /// 0: exactly the pen's `pulse_hz`, on from a quarter of each period, so that readings at
    /// multiples of 10 ms catch it on at every other cycle and at every 100 ms.
    pub dock_clock_error: f64,
}

impl Default for RealismParams {
    fn default() -> Self {
        Self {
            wheel_radius_spread: 0.01,
            gyro_bias: 0.5,
            magnetometer_offset: [4.0, -3.0, 6.0],
            sample_jitter: true,
            dock_clock_error: 0.005,
        }
    }
}

impl RealismParams {
    /// A perfect robot: identical wheels, no bias, no offset, readings at the cycle's end.
    pub fn ideal() -> Self {
        Self {
            wheel_radius_spread: 0.0,
            gyro_bias: 0.0,
            magnetometer_offset: [0.0; 3],
            sample_jitter: false,
            dock_clock_error: 0.0,
        }
    }

    fn check(&self) -> Result<(), SimError> {
        if !(self.wheel_radius_spread.is_finite() && (0.0..0.2).contains(&self.wheel_radius_spread))
        {
            return Err(SimError::config(
                "realism.wheel_radius_spread",
                self.wheel_radius_spread,
                "it must lie in [0, 0.2)",
            ));
        }
        if !(self.dock_clock_error.is_finite() && (0.0..0.5).contains(&self.dock_clock_error)) {
            return Err(SimError::config(
                "realism.dock_clock_error",
                self.dock_clock_error,
                "it must lie in [0, 0.5)",
            ));
        }
        if !(self.gyro_bias.is_finite() && self.gyro_bias >= 0.0) {
            return Err(SimError::config(
                "realism.gyro_bias",
                self.gyro_bias,
                "it must be finite and ≥ 0",
            ));
        }
        for (k, v) in self.magnetometer_offset.iter().enumerate() {
            if !v.is_finite() {
                return Err(SimError::config(
                    format!("realism.magnetometer_offset[{k}]"),
                    v,
                    "it must be finite",
                ));
            }
        }
        Ok(())
    }
}

/// The IR distance sensors' response (a Sharp-style triangulating ranger): raw =
/// `floor + scale·(1/(d + offset) − 1/(range + offset))` for a surface at `d` ≤ `range` m seen
/// at an incidence whose cosine is at least `min_cosine`; `floor` otherwise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IrDistanceParams {
    pub scale: f64,
    pub offset: f64,
    pub range: f64,
    pub floor: f64,
    pub min_cosine: f64,
}

impl Default for IrDistanceParams {
    fn default() -> Self {
        Self {
            scale: 14.0,
            offset: 0.02,
            range: 0.8,
            floor: 8.0,
            min_cosine: 0.15,
        }
    }
}

impl IrDistanceParams {
    /// The noise-free reading for a surface at `distance` m (`None`: nothing in range).
    pub fn reading(&self, distance: Option<f64>) -> f64 {
        match distance {
            Some(d) if d <= self.range => {
                self.floor
                    + self.scale * (1.0 / (d + self.offset) - 1.0 / (self.range + self.offset))
            }
            _ => self.floor,
        }
    }

    fn check(&self) -> Result<(), SimError> {
        for (field, v) in [
            ("ir_distance.scale", self.scale),
            ("ir_distance.offset", self.offset),
            ("ir_distance.range", self.range),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::config(field, v, "it must be finite and > 0"));
            }
        }
        if !(self.floor.is_finite() && self.floor >= 0.0) {
            return Err(SimError::config(
                "ir_distance.floor",
                self.floor,
                "it must be ≥ 0",
            ));
        }
        if !(0.0..1.0).contains(&self.min_cosine) {
            return Err(SimError::config(
                "ir_distance.min_cosine",
                self.min_cosine,
                "it must lie in [0, 1)",
            ));
        }
        Ok(())
    }
}

/// Everything a simulated robot needs besides its pen and its URDF: the shared fields (seed,
/// control period, start, realism), the Critterbot's (noise, motors, thermal model, battery,
/// PID, IR distance response) and, in `create`, the Create's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    /// Seeds the noise and the realism draws: the same seed gives the same stream, bit for bit.
    pub seed: u64,
    /// How long one [`Robot::step`](horde_robot::Robot::step) lasts, s: a positive multiple of
    /// the robot's sensor cycle, 10 ms on the Critterbot (0.1 in the nexting experiment), 15 ms
    /// on the Create (0.03 in the UDE experiment).
    pub control_period: f64,
    /// Where the robot starts.
    pub start: Pose2,
    pub noise: NoiseParams,
    pub realism: RealismParams,
    pub motor: MotorParams,
    pub thermal: ThermalParams,
    pub battery: BatteryParams,
    pub pid: PidParams,
    pub ir_distance: IrDistanceParams,
    /// The simulated Create's own parameters.
    pub create: CreateParams,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            seed: 0,
            control_period: 0.1,
            // Near the south wall, heading east: the wall is on the right.
            start: Pose2::new(1.0, 0.3, 0.0),
            noise: NoiseParams::default(),
            realism: RealismParams::default(),
            motor: MotorParams::default(),
            thermal: ThermalParams::default(),
            battery: BatteryParams::default(),
            pid: PidParams::default(),
            ir_distance: IrDistanceParams::default(),
            create: CreateParams::default(),
        }
    }
}

impl SimConfig {
    /// The defaults with `seed`.
    pub fn with_seed(seed: u64) -> Self {
        Self {
            seed,
            ..Self::default()
        }
    }

    /// No noise, no imperfections, and motors that never overheat: the simulator at its most
    /// repeatable, for tests that check one model at a time.
    pub fn ideal(seed: u64) -> Self {
        Self {
            seed,
            noise: NoiseParams::none(),
            realism: RealismParams::ideal(),
            thermal: ThermalParams {
                enabled: false,
                ..ThermalParams::default()
            },
            create: CreateParams::ideal(),
            ..Self::default()
        }
    }

    /// The defaults for the Create with `seed`: one 15 ms sensor cycle per control period.
    pub fn create(seed: u64) -> Self {
        Self {
            control_period: horde_robot::CREATE_CYCLE_SECONDS,
            ..Self::with_seed(seed)
        }
    }

    /// [`ideal`](Self::ideal) for the Create: one 15 ms sensor cycle per control period.
    pub fn create_ideal(seed: u64) -> Self {
        Self {
            control_period: horde_robot::CREATE_CYCLE_SECONDS,
            ..Self::ideal(seed)
        }
    }

    /// The same configuration starting at `start`.
    pub fn starting_at(mut self, start: Pose2) -> Self {
        self.start = start;
        self
    }

    /// Checks every parameter for the Critterbot; the error names the first bad field.
    pub fn check(&self) -> Result<(), SimError> {
        self.check_control_period(horde_robot::CRITTERBOT_CYCLE_SECONDS, "Critterbot")?;
        self.check_common()
    }

    /// Checks every parameter for the Create (its control period a multiple of 15 ms).
    pub fn check_for_create(&self) -> Result<(), SimError> {
        self.check_control_period(horde_robot::CREATE_CYCLE_SECONDS, "Create")?;
        self.check_common()?;
        self.create.check()
    }

    fn check_control_period(&self, cycle: f64, robot: &str) -> Result<(), SimError> {
        let cycles = self.control_period / cycle;
        if !(self.control_period.is_finite()
            && cycles >= 0.999
            && (cycles - cycles.round()).abs() < 1e-6)
        {
            return Err(SimError::config(
                "control_period",
                self.control_period,
                &format!(
                    "it must be a positive multiple of the {robot}'s {} ms sensor cycle",
                    (cycle * 1000.0).round()
                ),
            ));
        }
        Ok(())
    }

    fn check_common(&self) -> Result<(), SimError> {
        for (field, v) in [
            ("start.x", self.start.x),
            ("start.y", self.start.y),
            ("start.theta", self.start.theta),
        ] {
            if !v.is_finite() {
                return Err(SimError::config(field, v, "it must be finite"));
            }
        }
        self.noise.check()?;
        self.realism.check()?;
        self.motor.check()?;
        self.thermal.check()?;
        self.battery.check()?;
        self.pid.check()?;
        self.ir_distance.check()
    }
}
