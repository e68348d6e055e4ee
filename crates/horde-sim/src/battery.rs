//! The Critterbot's power: a battery pack with a state of charge, an open-circuit voltage that
//! falls with it, and an internal resistance that makes the bus sag under load; and the charger
//! it meets on the dock (thesis §3.3: "the robot does not sleep during charging", and "can run
//! for six to eight hours continuously").
//!
//! Discharging: `V_bus = OCV(soc) − R·I`, `I = I_electronics + Σ max(0, Vᵢ·iᵢ)/(η·V_bus)` (the
//! motor drivers draw their motors' power from the bus). On the dock the charger carries the load
//! and charges at constant current up to `taper_from`, then with a current that falls linearly
//! to zero at full ("topping off"), then holds ("charged"); `V_bus = OCV + R·I_charge`.

use serde::{Deserialize, Serialize};

use super::error::{SimError, check_fraction, check_positive};

/// The pack and the charger.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BatteryParams {
    /// Capacity, A·h.
    pub capacity: f64,
    /// State of charge at the start, 0…1.
    pub initial_charge: f64,
    /// Open-circuit voltage when full, V.
    pub full_voltage: f64,
    /// Open-circuit voltage at the bottom of the linear part (near empty), V.
    pub empty_voltage: f64,
    /// Internal resistance, Ω.
    pub internal_resistance: f64,
    /// What the electronics draw (computers, sensors, radio), A.
    pub electronics_current: f64,
    /// The motor drivers' efficiency, 0…1.
    pub driver_efficiency: f64,
    /// The charger's constant current, A.
    pub charge_current: f64,
    /// The state of charge from which the charger tapers off, 0…1.
    pub taper_from: f64,
}

impl Default for BatteryParams {
    fn default() -> Self {
        Self {
            capacity: 4.0,
            initial_charge: 1.0,
            full_voltage: 26.0,
            empty_voltage: 22.0,
            internal_resistance: 0.4,
            electronics_current: 0.45,
            driver_efficiency: 0.85,
            charge_current: 1.5,
            taper_from: 0.9,
        }
    }
}

impl BatteryParams {
    /// Checks every field; the error names the first bad one.
    pub fn check(&self) -> Result<(), SimError> {
        check_positive("battery.capacity", self.capacity)?;
        check_fraction("battery.initial_charge", self.initial_charge)?;
        check_positive("battery.empty_voltage", self.empty_voltage)?;
        if !(self.full_voltage.is_finite() && self.full_voltage > self.empty_voltage) {
            return Err(SimError::config(
                "battery.full_voltage",
                self.full_voltage,
                &format!(
                    "it must exceed battery.empty_voltage = {}",
                    self.empty_voltage
                ),
            ));
        }
        check_positive("battery.internal_resistance", self.internal_resistance)?;
        if !(self.electronics_current.is_finite() && self.electronics_current >= 0.0) {
            return Err(SimError::config(
                "battery.electronics_current",
                self.electronics_current,
                "it must be a finite number ≥ 0",
            ));
        }
        check_positive("battery.driver_efficiency", self.driver_efficiency)?;
        check_fraction("battery.driver_efficiency", self.driver_efficiency)?;
        check_positive("battery.charge_current", self.charge_current)?;
        check_fraction("battery.taper_from", self.taper_from)
    }
}

/// The charger's state, as the `ChargeState` channel codes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChargeState {
    NotCharging = 0,
    Charging = 1,
    ToppingOff = 2,
    Charged = 3,
}

/// The pack's state.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Battery {
    /// State of charge, 0…1.
    pub charge: f64,
    /// The last bus voltage, V.
    pub bus_voltage: f64,
    /// The pack's last current, A: > 0 charging, < 0 discharging.
    pub current: f64,
    pub on_charger: bool,
    pub state: ChargeState,
}

impl Battery {
    pub fn new(params: &BatteryParams) -> Self {
        let mut b = Self {
            charge: params.initial_charge,
            bus_voltage: 0.0,
            current: 0.0,
            on_charger: false,
            state: ChargeState::NotCharging,
        };
        b.bus_voltage = b.open_circuit_voltage(params);
        b
    }

    /// The open-circuit voltage: linear in the charge, with a knee near empty.
    pub fn open_circuit_voltage(&self, params: &BatteryParams) -> f64 {
        let s = self.charge.clamp(0.0, 1.0);
        params.empty_voltage + (params.full_voltage - params.empty_voltage) * s
            - 1.5 * (-s / 0.05).exp()
    }

    /// Advances `dt` seconds with the motors drawing `motor_power` W (Σ max(0, V·i)) and the
    /// robot `docked` or not.
    pub fn advance(&mut self, params: &BatteryParams, motor_power: f64, docked: bool, dt: f64) {
        let ocv = self.open_circuit_voltage(params);
        let coulombs = params.capacity * 3600.0;
        self.on_charger = docked;
        if docked {
            let current = if self.charge < params.taper_from {
                self.state = ChargeState::Charging;
                params.charge_current
            } else if self.charge < 0.995 {
                self.state = ChargeState::ToppingOff;
                params.charge_current * (1.0 - self.charge) / (1.0 - params.taper_from).max(1e-6)
            } else {
                self.state = ChargeState::Charged;
                0.0
            };
            self.charge = (self.charge + current * dt / coulombs).min(1.0);
            self.bus_voltage = ocv + params.internal_resistance * current;
            self.current = current;
        } else {
            self.state = ChargeState::NotCharging;
            // The bus current solves I = I_e + P/(η·(OCV − R·I)); one fixed-point pass from the
            // last bus voltage is exact to well under a millivolt at these loads.
            let v = self.bus_voltage.max(0.5 * ocv);
            let current = params.electronics_current + motor_power / (params.driver_efficiency * v);
            self.charge = (self.charge - current * dt / coulombs).max(0.0);
            self.bus_voltage = (ocv - params.internal_resistance * current).max(0.0);
            self.current = -current;
        }
    }
}

/// The electrical power the motors draw from the pack, W: each motor's `V·i` when it drives
/// (none flows back when it brakes).
pub(super) fn motor_power(applied: &[f64], current: &[f64]) -> f64 {
    applied
        .iter()
        .zip(current)
        .map(|(v, i)| (v * i).max(0.0))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drains_sags_and_charges() {
        let p = BatteryParams::default();
        let mut b = Battery::new(&p);
        let rest = b.bus_voltage;
        b.advance(&p, 0.0, false, 0.005);
        let idle = b.bus_voltage;
        b.advance(&p, 40.0, false, 0.005);
        assert!(
            b.bus_voltage < idle - 0.3 && idle < rest,
            "{rest} {idle} {}",
            b.bus_voltage
        );
        // The electronics alone empty the pack in capacity / current hours.
        let before = b.charge;
        for _ in 0..720_000 {
            b.advance(&p, 0.0, false, 0.005);
        }
        let hours = (before - b.charge) * p.capacity / p.electronics_current;
        assert!((hours - 1.0).abs() < 0.01, "{hours}");
        let low = b.charge;
        for _ in 0..2000 {
            b.advance(&p, 0.0, true, 0.005);
        }
        assert!(b.charge > low && b.on_charger && b.state == ChargeState::Charging);
        b.charge = 0.95;
        b.advance(&p, 0.0, true, 0.005);
        assert_eq!(b.state, ChargeState::ToppingOff);
        b.charge = 1.0;
        b.advance(&p, 0.0, true, 0.005);
        assert_eq!(b.state, ChargeState::Charged);
    }
}
