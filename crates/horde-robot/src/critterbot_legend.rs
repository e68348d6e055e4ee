//! The RLAI Critterbot as the learner sees it (thesis §3.3, §5.3, §6.3): the legend of
//! its 56 channels, read every 10 ms, and the discrete action sets of the experiments.
//!
//! The first 53 channels are the nexting experiment's (thesis Table 5.1), which the
//! `critterbot-nexting` feature preset reads by name; then the three power channels the robot
//! also reports (`BusVoltage`, `PowerSource`, `ChargeState`). Names follow RLPark's Critterbot
//! plugin (`IRDistance`, `IRLight`, `Light`, `Thermal`, …). Ranges are what each sensor is
//! specified to report; the thesis gives few numbers, so where it is silent the range is this
//! crate's choice, and the comment says so.
//!
//! The wheel layout and sign conventions shared by the commands and the simulator are
//! [`CRITTERBOT_WHEEL_ANGLES_DEG`]: motor `i`'s omni wheel sits at angle `φᵢ` around the body
//! centre, measured counter-clockwise from the forward (x) axis, and a positive value (volts or
//! m/s) drives its rim along the counter-clockwise tangent `(−sin φᵢ, cos φᵢ)`. Wheel 0 is at the
//! front, so it is the "slider" when the robot drives straight ahead (thesis Fig. 3.4: "one
//! wheel can act as a slider while the other two wheels rotate").

use super::command::{ActionSet, Command};
use super::legend::{ChannelSpec, Legend};

/// The Critterbot's body, wheels and sensor mounts: `urdf/critterbot.urdf` (the simulator's
/// model and a renderer's looks both read it).
pub const CRITTERBOT_URDF: &str = include_str!("../../../urdf/critterbot.urdf");

/// The Critterbot's sensor cycle: every reading is refreshed every 10 ms (thesis §3.3).
pub const CRITTERBOT_CYCLE_SECONDS: f64 = 0.01;

/// Where each motor's omni wheel sits, degrees counter-clockwise from the forward axis (see the
/// module docs for the sign of a positive command).
pub const CRITTERBOT_WHEEL_ANGLES_DEG: [f64; 3] = [0.0, 120.0, 240.0];

/// The largest motor voltage a command may ask for, V (RLPark's `CritterbotLabels.VoltageMax`).
pub const CRITTERBOT_MAX_VOLTAGE: f64 = 25.0;

/// The voltage of the translating wheels in the nexting actions, V (60 % of the maximum).
pub const CRITTERBOT_DRIVE_VOLTAGE: f64 = 15.0;

/// The voltage of every wheel in the nexting turn actions, V (40 % of the maximum).
pub const CRITTERBOT_TURN_VOLTAGE: f64 = 10.0;

/// The counter-clockwise voltage added to every wheel by the nexting `backward` action, so that
/// backing off also turns the robot slightly left (thesis §5.3).
pub const CRITTERBOT_BACKWARD_TURN_VOLTAGE: f64 = 3.0;

/// The translation speed of [`critterbot_xytheta_actions`], m/s.
pub const CRITTERBOT_TRANSLATION_SPEED: f64 = 0.25;

/// The turn rate of [`critterbot_xytheta_actions`], rad/s (about 57 °/s).
pub const CRITTERBOT_TURN_RATE: f64 = 1.0;

/// The wheel speed `v` of the light-seeking actions, m/s at the rim (thesis §6.3 used "10" in
/// the robot's own units).
pub const CRITTERBOT_LIGHT_SEEKING_WHEEL_SPEED: f64 = 0.2;

/// `prefix0.. prefix{count-1}`, each made by `spec(name)`.
fn ring(count: usize, prefix: &str, spec: impl Fn(String) -> ChannelSpec) -> Vec<ChannelSpec> {
    (0..count).map(|i| spec(format!("{prefix}{i}"))).collect()
}

/// The Critterbot's legend: 56 channels every 10 ms. The first 53 are the nexting experiment's
/// (thesis Table 5.1).
pub fn critterbot_legend() -> Legend {
    let mut c = Vec::with_capacity(56);
    // IR reflectance distance ×10 around the body: raw 8-bit readings, larger when nearer; the
    // front one is "near its max when the robot was pressed against the wall" (thesis Fig. 3.5d).
    c.extend(ring(10, "IRDistance", |n| ChannelSpec::byte(n, "raw")));
    // Ambient light ×4: raw counts of a 10-bit ADC. Light3 "saturates" near the lamp (thesis
    // §5.4, §6.1) — at 1023; "greater than 200" faces the brightest corner (Fig. 3.5a).
    c.extend(ring(4, "Light", |n| {
        ChannelSpec::integer(n, "raw", 0.0, 1023.0)
    }));
    // IR light ×8 (ring): raw counts of the same 10-bit ADC; the dock's 50 Hz pulse makes
    // "humps" as the robot passes it (thesis §3.3, Fig. 5.11). The range is this crate's choice.
    c.extend(ring(8, "IRLight", |n| {
        ChannelSpec::integer(n, "raw", 0.0, 1023.0)
    }));
    // Thermal ×8: the temperature of what each thermopile sees, °C. The thesis gives no scale
    // ("well off the scale" of Fig. 3.6); [0, 100] spans a room (≈ 20 °C), a person (≈ 34 °C)
    // and a warm lamp shade. This crate's choice.
    c.extend(ring(8, "Thermal", |n| {
        ChannelSpec::continuous(n, "degC", 0.0, 100.0)
    }));
    // Yaw-rate gyro: ±300 °/s, the full scale of the single-axis MEMS rate gyros of the
    // Critterbot's era; rotations in the pen are well under it. This crate's choice.
    c.push(ChannelSpec::continuous(
        "RotationalVelocity",
        "deg/s",
        -300.0,
        300.0,
    ));
    // Three-axis magnetometer, µT: the Earth's field is 25–65 µT, and the cable under one corner
    // of the pen adds a local anomaly; ±100 µT holds both. This crate's choice.
    for axis in ["X", "Y", "Z"] {
        c.push(ChannelSpec::continuous(
            format!("Magnetic{axis}"),
            "uT",
            -100.0,
            100.0,
        ));
    }
    // Three-axis accelerometer, g: ±2 g, the usual full scale; Z reads about +1 at rest, and a
    // wall impact gives "large negative accelerations" that saturate it (thesis Fig. 3.5e).
    for axis in ["X", "Y", "Z"] {
        c.push(ChannelSpec::continuous(
            format!("Acceleration{axis}"),
            "g",
            -2.0,
            2.0,
        ));
    }
    // Wheel rim speed, m/s, signed as in CRITTERBOT_WHEEL_ANGLES_DEG. Commands ask for a few
    // tenths of a m/s; ±1 m/s leaves room for spin-ups. This crate's choice.
    c.extend(ring(3, "MotorSpeed", |n| {
        ChannelSpec::continuous(n, "m/s", -1.0, 1.0)
    }));
    // The voltage the motor controller applies, V: ±25 V (RLPark's VoltageMax); 0 while the
    // motor is shut down for overheating.
    c.extend(ring(3, "MotorVoltage", |n| {
        ChannelSpec::continuous(n, "V", -CRITTERBOT_MAX_VOLTAGE, CRITTERBOT_MAX_VOLTAGE)
    }));
    // Motor current magnitude, mA. The thesis's motor power Σ|V·I| "tended to vary between 1000
    // and 3000" (§6.1), so a running motor draws a few hundred mA; [0, 2000] leaves room for a
    // stall against the wall. This crate's choice.
    c.extend(ring(3, "MotorCurrent", |n| {
        ChannelSpec::continuous(n, "mA", 0.0, 2000.0)
    }));
    // Motor temperature, °C: from room temperature to past the overheating cut-out (the motors
    // shut down about every 8 min under the nexting load). This crate's choice.
    c.extend(ring(3, "MotorTemperature", |n| {
        ChannelSpec::continuous(n, "degC", 0.0, 100.0)
    }));
    // The last drive request to each motor, as a voltage: the command itself in voltage mode,
    // the PID's request in the velocity modes. It differs from MotorVoltage when the motor is
    // cut out for overheating.
    c.extend(ring(3, "LastMotorRequest", |n| {
        ChannelSpec::continuous(n, "V", -CRITTERBOT_MAX_VOLTAGE, CRITTERBOT_MAX_VOLTAGE)
    }));
    // 1 while any motor is shut down for overheating (thesis §5.3; Table 5.1 codes it 1D×2).
    c.push(ChannelSpec::binary("OverheatingFlag"));
    // The power bus, V: [0, 30] covers a 24 V pack from flat to charging. This crate's choice.
    c.push(ChannelSpec::continuous("BusVoltage", "V", 0.0, 30.0));
    // Where the power comes from: 0 the batteries, 1 the charger (the robot keeps reporting while
    // docked, thesis §3.3).
    c.push(ChannelSpec::integer("PowerSource", "", 0.0, 1.0));
    // Charger state: 0 not charging, 1 charging, 2 topping off, 3 charged. This crate's coding.
    c.push(ChannelSpec::integer("ChargeState", "", 0.0, 3.0));
    Legend::new("critterbot", c, CRITTERBOT_CYCLE_SECONDS)
        .expect("the Critterbot legend is valid (checked by its tests)")
}

/// `[v0, v1, v2]` as a voltage command.
fn volts(v: [f64; 3]) -> Command {
    Command::Voltages(v.to_vec())
}

/// The seven actions of the nexting experiment (thesis §5.3), in the thesis's order, as voltage
/// commands: `forward`, `backward`, `slide_right`, `slide_left`, `turn_right`, `turn_left`,
/// `stop`. With `D` = [`CRITTERBOT_DRIVE_VOLTAGE`], `T` = [`CRITTERBOT_TURN_VOLTAGE`] and `b` =
/// [`CRITTERBOT_BACKWARD_TURN_VOLTAGE`], and the wheel layout of the module docs:
///
/// | action | motor 0, 1, 2 (V) | motion |
/// |---|---|---|
/// | forward | 0, −D, D | +x, wheel 0 slides |
/// | backward | b, D + b, −D + b | −x, turning slightly left |
/// | slide_right | −D, D/2, D/2 | −y |
/// | slide_left | D, −D/2, −D/2 | +y |
/// | turn_right | −T, −T, −T | clockwise |
/// | turn_left | T, T, T | counter-clockwise |
/// | stop | 0, 0, 0 | coasts to rest |
pub fn critterbot_actions() -> ActionSet {
    let (d, t, b) = (
        CRITTERBOT_DRIVE_VOLTAGE,
        CRITTERBOT_TURN_VOLTAGE,
        CRITTERBOT_BACKWARD_TURN_VOLTAGE,
    );
    ActionSet::from_pairs([
        ("forward", volts([0.0, -d, d])),
        ("backward", volts([b, d + b, -d + b])),
        ("slide_right", volts([-d, d / 2.0, d / 2.0])),
        ("slide_left", volts([d, -d / 2.0, -d / 2.0])),
        ("turn_right", volts([-t, -t, -t])),
        ("turn_left", volts([t, t, t])),
        ("stop", volts([0.0, 0.0, 0.0])),
    ])
    .expect("the Critterbot actions are valid (checked by their tests)")
}

/// The same seven actions in robot-velocity (X-Y-θ) mode, for scenarios that want speeds rather
/// than voltages: translations at [`CRITTERBOT_TRANSLATION_SPEED`], turns at
/// [`CRITTERBOT_TURN_RATE`], and `backward` turning left at a fifth of that rate.
pub fn critterbot_xytheta_actions() -> ActionSet {
    let (s, w) = (CRITTERBOT_TRANSLATION_SPEED, CRITTERBOT_TURN_RATE);
    let xyt = |x, y, theta| Command::XYTheta { x, y, theta };
    ActionSet::from_pairs([
        ("forward", xyt(s, 0.0, 0.0)),
        ("backward", xyt(-s, 0.0, w / 5.0)),
        ("slide_right", xyt(0.0, -s, 0.0)),
        ("slide_left", xyt(0.0, s, 0.0)),
        ("turn_right", xyt(0.0, 0.0, -w)),
        ("turn_left", xyt(0.0, 0.0, w)),
        ("stop", xyt(0.0, 0.0, 0.0)),
    ])
    .expect("the Critterbot X-Y-θ actions are valid (checked by their tests)")
}

/// The 27 actions of the light-seeking experiment (thesis §6.3): each wheel at `+v`, `0` or
/// `−v` ([`CRITTERBOT_LIGHT_SEEKING_WHEEL_SPEED`]) in wheel-velocity mode. Action
/// `9·i₀ + 3·i₁ + i₂` sets wheel `k` to level `iₖ` of `[+v, 0, −v]`, so action 0 is all `+v` and
/// action 26 all `−v`, as the thesis lists them; its name spells the levels, e.g. `"+0-"`.
pub fn critterbot_light_seeking_actions() -> ActionSet {
    let v = CRITTERBOT_LIGHT_SEEKING_WHEEL_SPEED;
    let levels = [('+', v), ('0', 0.0), ('-', -v)];
    let mut pairs = Vec::with_capacity(27);
    for a in levels {
        for b in levels {
            for c in levels {
                let name: String = [a.0, b.0, c.0].into_iter().collect();
                pairs.push((name, Command::WheelVelocities(vec![a.1, b.1, c.1])));
            }
        }
    }
    ActionSet::from_pairs(pairs).expect("the light-seeking actions are valid")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The robot velocity (vx, vy, R·ω) that wheel rim speeds `s` produce with the layout of
    /// [`CRITTERBOT_WHEEL_ANGLES_DEG`]: `sᵢ = −sin φᵢ vx + cos φᵢ vy + Rω`, inverted.
    fn body_motion(s: &[f64]) -> [f64; 3] {
        let phi = CRITTERBOT_WHEEL_ANGLES_DEG.map(f64::to_radians);
        // For three wheels 120° apart the matrix's columns are orthogonal with squared norms
        // 3/2, 3/2 and 3, so its inverse is its transpose with rows scaled by their inverses.
        let vx = phi.iter().zip(s).map(|(p, s)| -p.sin() * s).sum::<f64>() * 2.0 / 3.0;
        let vy = phi.iter().zip(s).map(|(p, s)| p.cos() * s).sum::<f64>() * 2.0 / 3.0;
        let rw = s.iter().sum::<f64>() / 3.0;
        [vx, vy, rw]
    }

    #[test]
    fn legend_is_valid_with_56_channels() {
        let legend = critterbot_legend();
        assert_eq!(legend.len(), 56);
        assert_eq!(legend.robot(), "critterbot");
        assert_eq!(legend.cycle_seconds(), 0.01);
        let tail: Vec<_> = legend.names().skip(53).collect();
        assert_eq!(tail, ["BusVoltage", "PowerSource", "ChargeState"]);
        assert_eq!(legend.channel("Light3").unwrap().max, 1023.0);
        assert_eq!(legend.channel("IRDistance9").unwrap().max, 255.0);
    }

    #[test]
    fn nexting_voltages_move_the_robot_as_named() {
        let set = critterbot_actions();
        let names: Vec<_> = set.names().iter().map(String::as_str).collect();
        assert_eq!(
            names,
            [
                "forward",
                "backward",
                "slide_right",
                "slide_left",
                "turn_right",
                "turn_left",
                "stop"
            ]
        );
        let motion = |name: &str| match set.command(set.index_of(name).unwrap()).unwrap() {
            Command::Voltages(v) => {
                assert!(v.iter().all(|v| v.abs() <= CRITTERBOT_MAX_VOLTAGE));
                body_motion(v)
            }
            other => panic!("{other:?}"),
        };
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        let [x, y, w] = motion("forward");
        assert!(x > 0.0 && close(y, 0.0) && close(w, 0.0));
        let [x, y, w] = motion("backward");
        assert!(x < 0.0 && close(y, 0.0) && w > 0.0 && w < 0.25 * x.abs());
        let [x, y, w] = motion("slide_left");
        assert!(close(x, 0.0) && y > 0.0 && close(w, 0.0));
        let [x, y, w] = motion("slide_right");
        assert!(close(x, 0.0) && y < 0.0 && close(w, 0.0));
        let [x, y, w] = motion("turn_left");
        assert!(close(x, 0.0) && close(y, 0.0) && w > 0.0);
        let [x, y, w] = motion("turn_right");
        assert!(close(x, 0.0) && close(y, 0.0) && w < 0.0);
        assert_eq!(motion("stop"), [0.0, 0.0, 0.0]);
        // Driving straight ahead, wheel 0 (at the front) is the slider.
        assert_eq!(
            set.command(0),
            Some(&Command::Voltages(vec![
                0.0,
                -CRITTERBOT_DRIVE_VOLTAGE,
                CRITTERBOT_DRIVE_VOLTAGE
            ]))
        );
    }

    #[test]
    fn xytheta_actions_share_the_names() {
        let a = critterbot_actions();
        let b = critterbot_xytheta_actions();
        assert_eq!(a.names(), b.names());
        assert!(b.commands().iter().all(|c| c.mode() == "xy_theta"));
    }

    #[test]
    fn light_seeking_order_matches_the_thesis() {
        let set = critterbot_light_seeking_actions();
        let v = CRITTERBOT_LIGHT_SEEKING_WHEEL_SPEED;
        assert_eq!(set.name(0), Some("+++"));
        assert_eq!(
            set.command(0),
            Some(&Command::WheelVelocities(vec![v, v, v]))
        );
        assert_eq!(set.name(1), Some("++0"));
        assert_eq!(set.name(13), Some("000"));
        assert_eq!(set.name(26), Some("---"));
    }
}
