//! The Critterbot's drive motors: a permanent-magnet DC gear motor per wheel, its winding's
//! temperature, the firmware's overheating cut-out, and the wheel-velocity PID of the motor
//! controllers.
//!
//! Electrical (inductance neglected: L/R ≪ the 5 ms step): `V = R(T)·i + k·ω`, torque at the
//! wheel `τ = k·i`, with `k` the torque (= back-EMF) constant referred to the wheel through the
//! gearbox and `R(T) = R₂₀·(1 + 0.0039·(T − 20 °C))` (copper). Thermal, first order:
//! `C·dT/dt = P − (T − T_room)/R_th`, with `P = i²·R(T)` plus the gearbox's friction loss
//! `(τ_c + b·|ω|)·|ω|`, which heats the same housing. The cut-out disables every drive as soon as one
//! winding reaches `cutout` °C, and re-enables them when all have cooled to `reset` °C (the
//! hysteresis of the firmware; on the robot, under wall following, about every 8 min for about
//! 7 min — thesis §5.3). A disabled drive is an open circuit: no current, no braking.

use serde::{Deserialize, Serialize};

use super::error::{SimError, check_non_negative, check_positive};

/// Temperature coefficient of copper's resistance, 1/K.
const COPPER_ALPHA: f64 = 0.0039;

/// One motor type, referred to the wheel (through the gearbox).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorParams {
    /// Torque constant at the wheel, N·m/A (= back-EMF constant, V·s/rad).
    pub torque_constant: f64,
    /// Winding resistance at 20 °C, Ω.
    pub resistance: f64,
    /// The rotor's inertia seen at the wheel (times the gear ratio squared), kg·m².
    pub reflected_inertia: f64,
    /// Tyre slip stiffness: traction force per m/s of slip along the rim, N·s/m.
    pub slip_stiffness: f64,
    /// Below this wheel speed (rad/s) the gearbox's Coulomb friction fades out linearly, which
    /// keeps a stopped wheel from chattering.
    pub friction_smoothing: f64,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            torque_constant: 1.66,
            resistance: 30.0,
            reflected_inertia: 5e-4,
            slip_stiffness: 3000.0,
            friction_smoothing: 0.5,
        }
    }
}

/// The windings' thermal model and the firmware's cut-out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThermalParams {
    /// Whether the windings heat at all (off: they stay at room temperature, and never cut out).
    pub enabled: bool,
    /// Heat capacity of a winding and its housing, J/K.
    pub capacity: f64,
    /// Thermal resistance to the air, K/W.
    pub resistance: f64,
    /// A winding at or above this disables every drive, °C.
    pub cutout: f64,
    /// The drives come back when every winding is at or below this, °C.
    pub reset: f64,
}

impl Default for ThermalParams {
    fn default() -> Self {
        Self {
            enabled: true,
            capacity: 24.4,
            resistance: 32.0,
            cutout: 70.0,
            reset: 50.0,
        }
    }
}

/// The motor controllers' wheel-velocity PID (also under the X-Y-θ mode). The output is a
/// voltage request: `kff·s* + kp·e + ki·∫e + kd·ė`, `e = s* − s` in m/s at the rim, clamped to
/// ±`max_voltage` with the integral held while clamped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidParams {
    /// Feed-forward, V per m/s (about the back-EMF: k / wheel radius).
    pub kff: f64,
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
}

impl Default for PidParams {
    fn default() -> Self {
        Self {
            kff: 47.0,
            kp: 80.0,
            ki: 800.0,
            kd: 0.0,
        }
    }
}

impl MotorParams {
    /// Checks every field; the error names the first bad one.
    pub fn check(&self) -> Result<(), SimError> {
        check_positive("motor.torque_constant", self.torque_constant)?;
        check_positive("motor.resistance", self.resistance)?;
        check_non_negative("motor.reflected_inertia", self.reflected_inertia)?;
        check_positive("motor.slip_stiffness", self.slip_stiffness)?;
        check_positive("motor.friction_smoothing", self.friction_smoothing)
    }
}

impl ThermalParams {
    /// Checks every field; the error names the first bad one.
    pub fn check(&self) -> Result<(), SimError> {
        check_positive("thermal.capacity", self.capacity)?;
        check_positive("thermal.resistance", self.resistance)?;
        if !(self.cutout.is_finite() && self.reset.is_finite() && self.reset < self.cutout) {
            return Err(SimError::config(
                "thermal.reset",
                self.reset,
                &format!("it must be below thermal.cutout = {}", self.cutout),
            ));
        }
        Ok(())
    }
}

impl PidParams {
    /// Checks every field; the error names the first bad one.
    pub fn check(&self) -> Result<(), SimError> {
        check_non_negative("pid.kff", self.kff)?;
        check_non_negative("pid.kp", self.kp)?;
        check_non_negative("pid.ki", self.ki)?;
        check_non_negative("pid.kd", self.kd)
    }
}

/// The winding resistance at `temperature` °C.
pub(crate) fn resistance_at(params: &MotorParams, temperature: f64) -> f64 {
    params.resistance * (1.0 + COPPER_ALPHA * (temperature - 20.0)).max(0.5)
}

/// The three windings' temperatures and the cut-out's state.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Thermal {
    pub temperatures: [f64; 3],
    pub shut_down: bool,
}

impl Thermal {
    pub fn new(room: f64) -> Self {
        Self {
            temperatures: [room; 3],
            shut_down: false,
        }
    }

    /// Advances `dt` seconds with `heat` W dissipated in each motor, then applies the cut-out
    /// rule.
    pub fn advance(&mut self, params: &ThermalParams, room: f64, heat: [f64; 3], dt: f64) {
        if !params.enabled {
            self.temperatures = [room; 3];
            self.shut_down = false;
            return;
        }
        // Exact for a constant input over the step: T → T∞ + (T − T∞)·e^(−dt/τ).
        let decay = (-dt / (params.capacity * params.resistance)).exp();
        for (t, p) in self.temperatures.iter_mut().zip(heat) {
            let target = room + p * params.resistance;
            *t = target + (*t - target) * decay;
        }
        if self.shut_down {
            if self.temperatures.iter().all(|&t| t <= params.reset) {
                self.shut_down = false;
            }
        } else if self.temperatures.iter().any(|&t| t >= params.cutout) {
            self.shut_down = true;
        }
    }
}

/// One wheel's PID state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Pid {
    integral: f64,
    last_error: Option<f64>,
}

impl Pid {
    /// The voltage request for target rim speed `target` when the wheel runs at `speed` (m/s),
    /// one step of `dt` s, clamped to ±`max_voltage`.
    pub fn update(
        &mut self,
        params: &PidParams,
        target: f64,
        speed: f64,
        dt: f64,
        max_voltage: f64,
    ) -> f64 {
        let error = target - speed;
        let derivative = self.last_error.map_or(0.0, |e| (error - e) / dt);
        self.last_error = Some(error);
        let integral = self.integral + error * dt;
        let raw =
            params.kff * target + params.kp * error + params.ki * integral + params.kd * derivative;
        let clamped = raw.clamp(-max_voltage, max_voltage);
        // Anti-windup: integrate only while the output is not pinned in the error's direction.
        if raw == clamped || (raw > clamped) != (error > 0.0) {
            self.integral = integral;
        }
        clamped
    }

    pub fn reset(&mut self) {
        *self = Pid::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hot_winding_cuts_out_every_drive_until_all_cool() {
        let params = ThermalParams::default();
        let mut thermal = Thermal::new(22.0);
        let mut cut_at = None;
        for step in 0..200_000 {
            thermal.advance(&params, 22.0, [3.0, 0.0, 0.0], 0.005);
            if thermal.shut_down {
                cut_at = Some(step);
                break;
            }
        }
        assert!(cut_at.is_some());
        assert!(thermal.temperatures[0] >= params.cutout);
        // Cooling: still shut down just below the cut-out, back on at the reset level.
        let mut back_at = None;
        for step in 0..400_000 {
            thermal.advance(&params, 22.0, [0.0; 3], 0.005);
            if !thermal.shut_down {
                back_at = Some(step);
                break;
            }
            assert!(thermal.temperatures[0] > params.reset);
        }
        let cool_s = back_at.unwrap() as f64 * 0.005;
        // τ·ln((70−22)/(50−22)) = 780 s · 0.539 ≈ 7 min.
        assert!((cool_s - 420.0).abs() < 10.0, "{cool_s}");
    }

    #[test]
    fn pid_tracks_a_first_order_plant_and_does_not_wind_up() {
        let params = PidParams::default();
        let mut pid = Pid::default();
        let mut s = 0.0;
        for _ in 0..400 {
            let v = pid.update(&params, 0.2, s, 0.005, 25.0);
            // s' = (0.0165·V − s)/0.02 with a friction offset.
            s += 0.005 * (0.0165 * v - 0.02 - s) / 0.02;
        }
        assert!((s - 0.2).abs() < 0.005, "{s}");
        let mut pinned = Pid::default();
        for _ in 0..1000 {
            assert_eq!(pinned.update(&params, 5.0, 0.0, 0.005, 25.0), 25.0);
        }
        // Released, it comes off the rail at once instead of unwinding a huge integral.
        assert!(pinned.update(&params, 0.0, 0.0, 0.005, 25.0) < 25.0);
    }
}
