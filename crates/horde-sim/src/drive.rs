//! The omni drive at wheel level: three DC-motor-driven wheels pushing the chassis through tyre
//! traction along their rims, their rollers rolling freely (with a little resistance) across.
//!
//! Unknowns over one step `dt`: the chassis velocity `u = (vx, vy, ω)` (body frame, at the
//! centre of mass) and the wheel speeds `ωᵢ`. Backward Euler, with the wheel's Coulomb friction,
//! rolling and roller resistance taken as secant dampers at the old velocities (exact at the old
//! speed, never reversing a motion within a step):
//!
//! - wheel `i`: `J_w (ωᵢ' − ωᵢ)/dt = k(Vᵢ − kωᵢ')/R − rFᵢ − (τ_c/√(ωᵢ²+ε²) + b) ωᵢ'`;
//! - traction: `Fᵢ = c (r ωᵢ' − Jᵢ·u')`, limited to `|Fᵢ| ≤ μNᵢ` (then the wheel slips);
//! - rollers: `Lᵢ·u'` damped by `h_i = C_lat Nᵢ / √((Lᵢ·u)² + ε²)`;
//! - chassis: `M (u' − u)/dt = Σ Fᵢ Jᵢᵀ − Σ hᵢ (Lᵢ·u') Lᵢᵀ`,
//!
//! with `Jᵢ = (tᵢ, (pᵢ − c) × tᵢ)` and `Lᵢ = (nᵢ, (pᵢ − c) × nᵢ)` the rim and roller directions at
//! the contact `pᵢ`. Eliminating `ωᵢ'` leaves a 3×3 symmetric system in `u'`; wheels whose
//! traction would exceed the friction limit are pinned at it and the system is solved again
//! (an active set, at most three rounds). The caller applies `M (u' − u)/dt` to the rapier body
//! as a force and torque, so rapier's integrator reproduces `u'` where no contact intervenes,
//! and the wall contacts act on top.

use super::model::CritterbotModel;
use super::motor::MotorParams;

/// What one wheel sees during the step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WheelInput {
    /// The voltage across the motor, V (ignored when not `enabled`).
    pub voltage: f64,
    /// False: the driver is off (open circuit: no current, no back-EMF braking).
    pub enabled: bool,
    /// The winding's resistance now, Ω.
    pub resistance: f64,
    /// The wheel's normal load, N (0 when lifted).
    pub load: f64,
    /// The floor's friction coefficient.
    pub friction: f64,
    /// Rolling resistance, N per N of load.
    pub rolling: f64,
    /// Roller (lateral) resistance, N per N of load.
    pub lateral: f64,
    /// The effective rim radius, m.
    pub radius: f64,
}

/// The solution of one step.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct DriveOutput {
    /// Wheel speeds at the end of the step, rad/s.
    pub omega: [f64; 3],
    /// Motor currents (signed), A.
    pub current: [f64; 3],
    /// The chassis velocity the wheels alone would give, body frame `(vx, vy, ω)` (what
    /// rapier reaches unless a contact intervenes; the tests integrate with it).
    #[cfg_attr(not(test), allow(dead_code))]
    pub velocity: [f64; 3],
    /// The force and torque to apply over the step, body frame `(fx, fy, τz)`, at the centre
    /// of mass.
    pub wrench: [f64; 3],
    /// Whether each wheel slipped at the friction limit.
    pub slipping: [bool; 3],
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Solves `a x = b` for a symmetric positive definite 3×3 `a` (Cholesky).
pub(crate) fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let l00 = a[0][0].sqrt();
    let l10 = a[1][0] / l00;
    let l20 = a[2][0] / l00;
    let l11 = (a[1][1] - l10 * l10).sqrt();
    let l21 = (a[2][1] - l20 * l10) / l11;
    let l22 = (a[2][2] - l20 * l20 - l21 * l21).sqrt();
    let y0 = b[0] / l00;
    let y1 = (b[1] - l10 * y0) / l11;
    let y2 = (b[2] - l20 * y0 - l21 * y1) / l22;
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    [x0, x1, x2]
}

/// The rows `Jᵢ` (rim) and `Lᵢ` (rollers) of each wheel about the centre of mass.
pub(crate) fn jacobians(model: &CritterbotModel) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
    let c = model.chassis.center_of_mass;
    let row = |p: [f64; 3], d: [f64; 3]| {
        let (rx, ry) = (p[0] - c[0], p[1] - c[1]);
        [d[0], d[1], rx * d[1] - ry * d[0]]
    };
    let j = model.wheels.map(|w| row(w.contact, w.drive));
    let l = model.wheels.map(|w| row(w.contact, w.lateral));
    (j, l)
}

/// One backward-Euler step of the drive (see the module docs). `u0`: the chassis velocity now
/// (body frame, at the centre of mass); `omega0`: the wheel speeds now.
#[allow(clippy::needless_range_loop)]
pub(crate) fn solve(
    model: &CritterbotModel,
    motor: &MotorParams,
    rows: &([[f64; 3]; 3], [[f64; 3]; 3]),
    u0: [f64; 3],
    omega0: [f64; 3],
    inputs: &[WheelInput; 3],
    dt: f64,
) -> DriveOutput {
    let (j, l) = rows;
    let m = [
        model.chassis.mass,
        model.chassis.mass,
        model.chassis.yaw_inertia,
    ];
    let k = motor.torque_constant;
    let c = motor.slip_stiffness;
    let eps_w = motor.friction_smoothing;
    const EPS_V: f64 = 0.01;

    // Per wheel: ω' = (a + c r J·u')/d when gripping; the constants of that line.
    let mut a = [0.0; 3];
    let mut d = [0.0; 3];
    for i in 0..3 {
        let w = &model.wheels[i];
        let inp = &inputs[i];
        let jw = w.inertia + motor.reflected_inertia;
        let coulomb = w.friction + inp.radius * inp.rolling * inp.load;
        let secant = coulomb / (omega0[i] * omega0[i] + eps_w * eps_w).sqrt() + w.damping;
        let (drive, electrical) = if inp.enabled {
            (k * inp.voltage / inp.resistance, k * k / inp.resistance)
        } else {
            (0.0, 0.0)
        };
        a[i] = jw * omega0[i] / dt + drive;
        d[i] = jw / dt + electrical + secant;
    }
    // Roller dampers.
    let h: [f64; 3] = std::array::from_fn(|i| {
        let v = dot3(l[i], u0);
        inputs[i].lateral * inputs[i].load / (v * v + EPS_V * EPS_V).sqrt()
    });

    // None: gripping; Some(f): pinned at traction f.
    let mut pinned: [Option<f64>; 3] = std::array::from_fn(|i| {
        let limit = inputs[i].friction * inputs[i].load;
        (limit <= 0.0).then_some(0.0)
    });
    let mut u = u0;
    let mut force = [0.0; 3];
    for _round in 0..4 {
        let mut lhs = [[0.0; 3]; 3];
        let mut rhs = [0.0; 3];
        for r in 0..3 {
            lhs[r][r] = m[r] / dt;
            rhs[r] = m[r] / dt * u0[r];
        }
        // F = f − g J·u'.
        let mut f = [0.0; 3];
        let mut g = [0.0; 3];
        for i in 0..3 {
            let r = inputs[i].radius;
            match pinned[i] {
                Some(p) => f[i] = p,
                None => {
                    let dd = d[i] + c * r * r;
                    f[i] = c * r * a[i] / dd;
                    g[i] = c * (1.0 - c * r * r / dd);
                }
            }
            for p in 0..3 {
                rhs[p] += f[i] * j[i][p];
                for q in 0..3 {
                    lhs[p][q] += g[i] * j[i][p] * j[i][q] + h[i] * l[i][p] * l[i][q];
                }
            }
        }
        u = solve3(lhs, rhs);
        let mut changed = false;
        for i in 0..3 {
            force[i] = f[i] - g[i] * dot3(j[i], u);
            let limit = inputs[i].friction * inputs[i].load;
            if pinned[i].is_none() && force[i].abs() > limit {
                pinned[i] = Some(limit.copysign(force[i]));
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }

    let mut out = DriveOutput {
        velocity: u,
        ..DriveOutput::default()
    };
    for i in 0..3 {
        let r = inputs[i].radius;
        out.omega[i] = match pinned[i] {
            Some(p) => (a[i] - r * p) / d[i],
            None => (a[i] + c * r * dot3(j[i], u)) / (d[i] + c * r * r),
        };
        out.slipping[i] = pinned[i].is_some() && inputs[i].load > 0.0;
        out.current[i] = if inputs[i].enabled {
            (inputs[i].voltage - k * out.omega[i]) / inputs[i].resistance
        } else {
            0.0
        };
    }
    for r in 0..3 {
        out.wrench[r] = m[r] * (u[r] - u0[r]) / dt;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(v: [f64; 3], friction: f64) -> [WheelInput; 3] {
        v.map(|voltage| WheelInput {
            voltage,
            enabled: true,
            resistance: 12.5,
            load: 6.0 * 9.81 / 3.0,
            friction,
            rolling: 0.015,
            lateral: 0.03,
            radius: 0.035,
        })
    }

    fn run(v: [f64; 3], friction: f64, steps: usize) -> DriveOutput {
        let model = CritterbotModel::critterbot();
        let motor = MotorParams::default();
        let rows = jacobians(&model);
        let mut u = [0.0; 3];
        let mut w = [0.0; 3];
        let mut out = DriveOutput::default();
        for _ in 0..steps {
            out = solve(&model, &motor, &rows, u, w, &inputs(v, friction), 0.005);
            u = out.velocity;
            w = out.omega;
        }
        out
    }

    #[test]
    fn forward_voltages_drive_forward_at_a_few_tenths_of_a_metre_per_second() {
        let out = run([0.0, -15.0, 15.0], 0.6, 400);
        let [vx, vy, w] = out.velocity;
        assert!(vx > 0.15 && vx < 0.4, "{:?}", out.velocity);
        // The centre of mass is a little off the wheels' centre, so a small turn is allowed.
        assert!(vy.abs() < 0.02 && w.abs() < 0.2, "{:?}", out.velocity);
        assert!(
            out.current[1].abs() > 0.1 && out.current[1].abs() < 0.6,
            "{:?}",
            out.current
        );
        assert!(!out.slipping.iter().any(|&s| s));
    }

    #[test]
    fn turn_voltages_spin_the_robot_counter_clockwise() {
        let out = run([10.0; 3], 0.6, 400);
        assert!(out.velocity[2] > 1.0, "{:?}", out.velocity);
    }

    #[test]
    fn without_traction_the_wheels_spin_free_and_the_body_stays() {
        let out = run([0.0, -15.0, 15.0], 0.0, 400);
        assert!(out.velocity.iter().all(|v| v.abs() < 1e-12));
        // Free speed: k(V − kω)/R = friction → ω close to V/k.
        assert!(out.omega[2] > 6.0, "{:?}", out.omega);
    }
}
