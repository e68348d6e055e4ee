//! The simulated Critterbot behind the robot seam: each sensor model responds to the world as
//! the real robot's did (thesis §3.3–3.4, Fig. 3.5), the drive modes do what they say, the
//! motors overheat and recover, the battery drains and charges, and a seed fixes the stream.

use std::f64::consts::{FRAC_PI_2, PI};

use horde_twin::robot::{Command, Legend, Observation, Robot, RobotError};
use horde_twin::scenario::WallFollower;
use horde_twin::scenario::policies::{RandomWithPersistence, WallFollowerPolicy};
use horde_twin::sim::{
    ChargeState, CritterbotModel, Pen, Pose2, RLAI_PEN_TOML, SimConfig, SimCritterbot,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const FORWARD: Command = Command::Discrete(0);
const BACKWARD: Command = Command::Discrete(1);
const TURN_LEFT: Command = Command::Discrete(5);
const STOP: Command = Command::Discrete(6);

fn bot(config: SimConfig, pose: Pose2) -> SimCritterbot {
    SimCritterbot::in_rlai_pen(config.starting_at(pose)).unwrap()
}

fn read(legend: &Legend, obs: &Observation, name: &str) -> f64 {
    obs.get(legend, name).unwrap()
}

#[test]
fn ir_distance_rises_as_the_robot_nears_a_wall() {
    for config in [SimConfig::ideal(1), SimConfig::with_seed(1)] {
        let noisy = config.noise.ir_distance > 0.0;
        let mut bot = bot(config, Pose2::new(0.8, 1.0, 0.0));
        let legend = bot.legend().clone();
        let mut readings = Vec::new();
        let mut tail = Vec::new();
        let mut obs = bot.observe().unwrap();
        // Forward towards the east wall until the body touches it (x = 2 − 0.16).
        while bot.pose().x < 1.83 && bot.time() < 10.0 {
            readings.push((2.0 - bot.pose().x, read(&legend, &obs, "IRDistance0")));
            tail.push(read(&legend, &obs, "IRDistance5"));
            obs = bot.step(&FORWARD).unwrap();
        }
        let last = read(&legend, &obs, "IRDistance0");
        println!("IRDistance0 vs distance to the wall (noisy: {noisy}):");
        for (d, r) in readings.iter().step_by(4) {
            println!("  {d:.2} m: {r}");
        }
        println!("  touching: {last}");
        assert!(readings.len() > 20);
        assert!(readings[0].1 < 20.0, "far from the wall: {:?}", readings[0]);
        assert!(last >= 240.0, "against the wall: {last}");
        // Rises all the way (noise allows a few counts back).
        let slack = if noisy { 6.0 } else { 0.0 };
        for w in readings.windows(2) {
            assert!(w[1].1 >= w[0].1 - slack, "{w:?}");
        }
        // The thesis's side-wall event: within 12 cm of the skin, the reading is high.
        let at_12cm = readings
            .iter()
            .find(|(d, _)| *d - 0.16 < 0.12)
            .map(|r| r.1)
            .unwrap();
        assert!(at_12cm > 60.0, "{at_12cm}");
        // The tail sensor looks back into the empty pen throughout.
        assert!(tail.iter().all(|&r| r < 20.0), "{tail:?}");
    }
}

#[test]
fn light_peaks_facing_the_lamp_and_drops_when_it_is_switched_off() {
    // The lamp is at (0.03, 0.55, 0.15); the robot 0.6 m east of it, turned in 16 steps.
    let mut bot = bot(SimConfig::ideal(2), Pose2::new(0.65, 0.55, 0.0));
    let legend = bot.legend().clone();
    let mut best = (0.0, f64::MIN);
    let mut worst = f64::MAX;
    for k in 0..16 {
        let theta = k as f64 * PI / 8.0;
        bot.set_pose(Pose2::new(0.65, 0.55, theta)).unwrap();
        let obs = bot.observe().unwrap();
        let l0 = read(&legend, &obs, "Light0");
        if l0 > best.1 {
            best = (theta, l0);
        }
        worst = worst.min(l0);
    }
    println!(
        "Light0: peak {:.0} at {:.0}°, lowest {worst:.0}",
        best.1,
        best.0.to_degrees()
    );
    assert!(
        (best.0 - PI).abs() < 1e-9,
        "the front sensor peaks facing west, at the lamp"
    );
    assert!(best.1 > 200.0 && worst == 40.0, "{best:?} {worst}");
    // Facing it: the front sensor sees it, the back one only the room; Light3 (right) sees it
    // when the lamp is on the right.
    bot.set_pose(Pose2::new(0.65, 0.55, PI)).unwrap();
    let on = bot.observe().unwrap();
    assert_eq!(read(&legend, &on, "Light2"), 40.0);
    bot.set_pose(Pose2::new(0.3, 0.55, FRAC_PI_2)).unwrap();
    let passing = bot.observe().unwrap();
    assert!(
        read(&legend, &passing, "Light1") > 300.0,
        "Light1 faces left, west"
    );
    bot.set_pose(Pose2::new(0.3, 0.55, -FRAC_PI_2)).unwrap();
    let passing = bot.observe().unwrap();
    assert_eq!(
        read(&legend, &passing, "Light3"),
        1023.0,
        "Light3 saturates passing the lamp on the right"
    );
    // Inverse square: twice as far, about a quarter of the lamp's share.
    bot.set_pose(Pose2::new(1.25, 0.55, PI)).unwrap();
    let far = read(&legend, &bot.observe().unwrap(), "Light0") - 40.0;
    bot.set_pose(Pose2::new(0.65, 0.55, PI)).unwrap();
    let near = read(&legend, &bot.observe().unwrap(), "Light0") - 40.0;
    let ratio = near / far;
    assert!(ratio > 3.0 && ratio < 5.5, "{near} / {far}");
    // Switched off: the room light alone; the room light off too: darker still.
    bot.world_mut().set_lamp(0, false).unwrap();
    let off = read(&legend, &bot.observe().unwrap(), "Light0");
    bot.world_mut().set_room_light(3.0).unwrap();
    let dark = read(&legend, &bot.observe().unwrap(), "Light0");
    println!(
        "Light0 facing the lamp at 0.6 m: {:.0} on, {off} off, {dark} in the dark",
        near + 40.0
    );
    assert!(off == 40.0 && dark == 3.0);
    assert!(bot.world_mut().set_lamp(3, true).is_err());
}

#[test]
fn light_needs_a_line_of_sight() {
    // A box between the robot and the lamp.
    let text =
        format!("{RLAI_PEN_TOML}\n[[obstacle]]\ncenter = [0.35, 0.55]\nsize = [0.05, 0.3, 0.4]\n");
    let pen = Pen::parse(&text, "occluded").unwrap();
    let config = SimConfig::ideal(3).starting_at(Pose2::new(0.65, 0.55, PI));
    let mut bot = SimCritterbot::new(pen, CritterbotModel::critterbot(), config).unwrap();
    let obs = bot.observe().unwrap();
    assert_eq!(read(bot.legend(), &obs, "Light0"), 40.0);
    // And the IR distance sees the box.
    assert!(read(bot.legend(), &obs, "IRDistance0") > 40.0);
}

/// IRLight0 (the front IR light sensor) over `n` 100 ms steps at `pose`, standing still.
fn ir_light_front(pen: Pen, pose: Pose2, n: usize) -> Vec<f64> {
    let config = SimConfig::with_seed(4).starting_at(pose);
    let mut bot = SimCritterbot::new(pen, CritterbotModel::critterbot(), config).unwrap();
    let legend = bot.legend().clone();
    (0..n)
        .map(|_| read(&legend, &bot.step(&STOP).unwrap(), "IRLight0"))
        .collect()
}

#[test]
fn ir_light_sensors_see_the_dock_pulsing_only_when_facing_it() {
    // The dock's emitter is at (1.85, 1.97), facing south.
    let facing = ir_light_front(Pen::rlai(), Pose2::new(1.7, 1.1, FRAC_PI_2), 400);
    let away = ir_light_front(Pen::rlai(), Pose2::new(1.7, 1.1, -FRAC_PI_2), 400);
    let room = 15.0;
    let pulses = facing.iter().filter(|&&r| r > room + 100.0).count();
    let dark = facing.iter().filter(|&&r| r < room + 30.0).count();
    let max = facing.iter().cloned().fold(f64::MIN, f64::max);
    println!(
        "IRLight0 facing the dock: {pulses} of 400 readings lit (max {max}), {dark} dark; facing away: max {}",
        away.iter().cloned().fold(f64::MIN, f64::max)
    );
    // The 50 Hz pulse, caught at a random instant of each 10 ms cycle: on about half the time.
    assert!(pulses > 150 && dark > 150, "{pulses} {dark}");
    assert!(away.iter().all(|&r| r < room + 30.0), "{away:?}");
    // Behind a box, facing it all the same: no pulse.
    let text =
        format!("{RLAI_PEN_TOML}\n[[obstacle]]\ncenter = [1.7, 1.5]\nsize = [0.4, 0.05, 0.4]\n");
    let blocked = ir_light_front(
        Pen::parse(&text, "blocked").unwrap(),
        Pose2::new(1.7, 1.1, FRAC_PI_2),
        200,
    );
    assert!(blocked.iter().all(|&r| r < room + 30.0), "{blocked:?}");
}

#[test]
fn the_magnetometer_turns_with_heading_and_shows_the_anomaly_in_its_corner() {
    let mut bot = bot(SimConfig::ideal(5), Pose2::new(0.6, 1.4, 0.0));
    let legend = bot.legend().clone();
    let field = |bot: &mut SimCritterbot| {
        let o = bot.observe().unwrap();
        ["MagneticX", "MagneticY", "MagneticZ"].map(|n| read(&legend, &o, n))
    };
    // Far from the dipole: the Earth's 13 µT north (+y) horizontal, 56 µT down, in the body
    // frame: at heading θ the body sees north at angle 90° − θ.
    for k in 0..8 {
        let theta = k as f64 * PI / 4.0;
        bot.set_pose(Pose2::new(0.6, 1.4, theta)).unwrap();
        let [bx, by, bz] = field(&mut bot);
        let angle = by.atan2(bx);
        let expected = FRAC_PI_2 - theta;
        let off = (angle - expected + 3.0 * PI).rem_euclid(2.0 * PI) - PI;
        assert!(off.abs() < 0.1, "heading {theta}: ({bx}, {by}) at {angle}");
        assert!(((bx * bx + by * by).sqrt() - 13.0).abs() < 1.0 && (bz + 56.0).abs() < 1.0);
    }
    // Over the south-east corner, the cable's dipole dominates the vertical field.
    bot.set_pose(Pose2::new(1.75, 0.25, 0.0)).unwrap();
    let corner = field(&mut bot);
    println!(
        "magnetometer in the open: ~(0, 13, -56) µT at heading 0; in the SE corner: {corner:?}"
    );
    assert!(corner[2] + 56.0 > 15.0, "{corner:?}");
}

#[test]
fn the_accelerometer_spikes_on_impact_with_a_wall() {
    let mut config = SimConfig::ideal(6);
    config.control_period = 0.01;
    let mut bot = bot(config, Pose2::new(1.3, 1.0, 0.0));
    let legend = bot.legend().clone();
    let mut cruise_max: f64 = 0.0;
    let mut impact_min: f64 = 0.0;
    let mut impact_at = None;
    for k in 0..400 {
        let obs = bot
            .step(&Command::Voltages(vec![0.0, -25.0, 25.0]))
            .unwrap();
        let ax = read(&legend, &obs, "AccelerationX");
        assert!((read(&legend, &obs, "AccelerationZ") - 1.0).abs() < 1e-9);
        if k > 50 && bot.pose().x < 1.8 {
            cruise_max = cruise_max.max(ax.abs());
        }
        if ax < impact_min {
            impact_min = ax;
            impact_at = Some(bot.pose().x);
        }
    }
    println!(
        "AccelerationX: cruising |a| ≤ {cruise_max:.3} g, impact {impact_min:.2} g at x = {impact_at:?}"
    );
    assert!(cruise_max < 0.05, "{cruise_max}");
    assert!(impact_min < -1.0, "{impact_min}");
    assert!(impact_at.unwrap() > 1.8);
}

#[test]
fn the_gyro_reads_the_turn_rate() {
    let mut bot = bot(SimConfig::ideal(7), Pose2::new(1.0, 1.0, 0.0));
    let legend = bot.legend().clone();
    let mut obs = bot.observe().unwrap();
    for _ in 0..10 {
        obs = bot.step(&TURN_LEFT).unwrap();
    }
    let rate = read(&legend, &obs, "RotationalVelocity");
    let truth = bot.velocity()[2].to_degrees();
    assert!(
        rate > 45.0 && (rate - truth).abs() < 2.0,
        "{rate} vs {truth}"
    );
    let obs = bot.step(&Command::Discrete(4)).unwrap();
    assert!(read(&legend, &obs, "RotationalVelocity") < 0.0);
}

#[test]
fn motors_overheat_under_a_sustained_stall_shut_down_and_recover() {
    // Full voltage forward against the east wall: the wheels slip at the traction limit.
    let mut config = SimConfig::ideal(8);
    config.thermal.enabled = true;
    let mut bot = bot(config, Pose2::new(1.8, 1.0, 0.0));
    let legend = bot.legend().clone();
    let push = Command::Voltages(vec![0.0, -25.0, 25.0]);
    let mut cut = None;
    let mut back = None;
    let mut stalled_current: f64 = 0.0;
    for k in 0..12_000 {
        let obs = bot.step(&push).unwrap();
        let flag = read(&legend, &obs, "OverheatingFlag");
        if k == 100 {
            stalled_current = read(&legend, &obs, "MotorCurrent2");
        }
        if cut.is_none() && flag == 1.0 {
            cut = Some(obs.time);
        }
        if cut.is_some() && back.is_none() {
            if flag == 1.0 {
                // Shut down: nothing applied, no current, the request still reported.
                assert_eq!(read(&legend, &obs, "MotorVoltage2"), 0.0);
                assert_eq!(read(&legend, &obs, "MotorCurrent2"), 0.0);
                assert_eq!(read(&legend, &obs, "LastMotorRequest2"), 25.0);
            } else {
                back = Some(obs.time);
                // Back on at the reset level (50 °C), a few physics steps ago.
                let t = bot.motor_temperatures();
                assert!(t.iter().all(|&t| t <= 50.5), "{t:?}");
            }
        }
        if back.is_some() {
            break;
        }
    }
    let (cut, back) = (cut.expect("it overheats"), back.expect("it recovers"));
    println!(
        "stalled against the wall at 25 V: {stalled_current:.0} mA; cut out after {:.1} min, back after {:.1} min more",
        cut / 60.0,
        (back - cut) / 60.0
    );
    assert!(stalled_current > 250.0, "{stalled_current}");
    assert!(cut < 6.0 * 60.0, "{cut}");
    assert!(((back - cut) / 60.0 - 7.0).abs() < 1.0, "{back} {cut}");
    // With the thermal model off, it never cuts out.
    let mut cool = bot_at_wall_without_thermal();
    for _ in 0..3000 {
        let obs = cool.step(&push).unwrap();
        assert_eq!(obs.values[legend.index_of("OverheatingFlag").unwrap()], 0.0);
    }
}

fn bot_at_wall_without_thermal() -> SimCritterbot {
    bot(SimConfig::ideal(8), Pose2::new(1.8, 1.0, 0.0))
}

#[test]
fn the_battery_drains_sags_under_load_and_charges_on_the_dock() {
    let mut config = SimConfig::ideal(9);
    config.battery.initial_charge = 0.6;
    let mut bot = bot(config, Pose2::new(1.0, 1.0, 0.0));
    let legend = bot.legend().clone();
    let idle = read(&legend, &bot.step(&STOP).unwrap(), "BusVoltage");
    let mut turning = 0.0;
    for _ in 0..20 {
        turning = read(&legend, &bot.step(&TURN_LEFT).unwrap(), "BusVoltage");
    }
    bot.set_pose(Pose2::new(1.8, 1.0, 0.0)).unwrap();
    let mut pushing = 0.0;
    for _ in 0..20 {
        pushing = read(
            &legend,
            &bot.step(&Command::Voltages(vec![0.0, -25.0, 25.0]))
                .unwrap(),
            "BusVoltage",
        );
    }
    println!(
        "BusVoltage: {idle:.3} V idle, {turning:.3} V turning, {pushing:.3} V pushing a wall at 25 V"
    );
    assert!(
        turning < idle && pushing < turning - 0.1,
        "{idle} {turning} {pushing}"
    );
    bot.set_pose(Pose2::new(1.0, 1.0, 0.0)).unwrap();
    let start = bot.battery_charge();
    for _ in 0..6000 {
        bot.step(&TURN_LEFT).unwrap();
    }
    let used = start - bot.battery_charge();
    // Ten minutes of turning: about 1/40 of a 6–8 h charge.
    let hours = 10.0 / 60.0 / used;
    println!(
        "10 min turning used {:.2} % of the charge: {hours:.1} h on a charge",
        100.0 * used
    );
    assert!(hours > 5.0 && hours < 9.0, "{hours}");
    assert_eq!(bot.charge_state(), ChargeState::NotCharging);

    // Drive into the dock (contacts at the front) and stop there: it charges, and the robot
    // keeps reporting. (Pushing on would slew it off the contacts, as against any wall.)
    bot.set_pose(Pose2::new(1.82, 1.5, FRAC_PI_2)).unwrap();
    let mut obs = drive_onto_the_dock(&mut bot);
    assert_eq!(read(&legend, &obs, "PowerSource"), 1.0);
    assert_eq!(
        read(&legend, &obs, "ChargeState"),
        1.0,
        "{}",
        bot.battery_charge()
    );
    let docked_at = bot.battery_charge();
    for _ in 0..600 {
        obs = bot.step(&STOP).unwrap();
    }
    assert!(bot.battery_charge() > docked_at, "charging");
    assert!(
        read(&legend, &obs, "BusVoltage") > idle,
        "the charger lifts the bus"
    );
    // Backing away ends it.
    for _ in 0..10 {
        obs = bot.step(&BACKWARD).unwrap();
    }
    assert_eq!(read(&legend, &obs, "PowerSource"), 0.0);
    assert_eq!(read(&legend, &obs, "ChargeState"), 0.0);
}

/// Forward until the contacts touch the dock's (at most 5 s), then one step at rest.
fn drive_onto_the_dock(bot: &mut SimCritterbot) -> Observation {
    for _ in 0..50 {
        bot.step(&FORWARD).unwrap();
        if bot.is_docked() {
            break;
        }
    }
    assert!(bot.is_docked(), "{:?}", bot.pose());
    bot.step(&STOP).unwrap()
}

#[test]
fn a_full_charge_tops_off_and_holds() {
    let mut config = SimConfig::ideal(10);
    config.battery.initial_charge = 0.899;
    let mut bot = bot(config, Pose2::new(1.82, 1.75, FRAC_PI_2));
    let legend = bot.legend().clone();
    let mut states = Vec::new();
    let mut obs = drive_onto_the_dock(&mut bot);
    for _ in 0..60 {
        for _ in 0..600 {
            obs = bot.step(&STOP).unwrap();
        }
        let s = read(&legend, &obs, "ChargeState");
        if states.last() != Some(&s) {
            states.push(s);
        }
    }
    assert_eq!(states, [2.0, 3.0], "topping off, then charged");
}

#[test]
fn the_drive_modes_reach_their_targets_and_bad_commands_are_refused() {
    let mut bot = bot(SimConfig::ideal(11), Pose2::new(1.0, 1.0, 0.0));
    let legend = bot.legend().clone();
    // Wheel-velocity PID.
    let mut obs = bot.observe().unwrap();
    for _ in 0..10 {
        obs = bot
            .step(&Command::WheelVelocities(vec![0.1, 0.1, 0.1]))
            .unwrap();
    }
    for i in 0..3 {
        let s = read(&legend, &obs, &format!("MotorSpeed{i}"));
        assert!((s - 0.1).abs() < 0.005, "wheel {i}: {s}");
        let req = read(&legend, &obs, &format!("LastMotorRequest{i}"));
        assert_eq!(req, read(&legend, &obs, &format!("MotorVoltage{i}")));
    }
    // X-Y-θ: 0.2 m/s to the left, for 2 s.
    bot.set_pose(Pose2::new(1.0, 0.6, 0.0)).unwrap();
    let xy = Command::XYTheta {
        x: 0.0,
        y: 0.2,
        theta: 0.0,
    };
    for _ in 0..20 {
        bot.step(&xy).unwrap();
    }
    let p = bot.pose();
    assert!(
        (p.y - 0.6 - 0.4).abs() < 0.03 && (p.x - 1.0).abs() < 0.02,
        "{p:?}"
    );
    assert!(p.theta.abs() < 0.05, "{p:?}");
    // Turning at 1 rad/s for 1 s.
    let spin = Command::XYTheta {
        x: 0.0,
        y: 0.0,
        theta: 1.0,
    };
    let before = bot.pose().theta;
    for _ in 0..10 {
        bot.step(&spin).unwrap();
    }
    let turned = bot.pose().theta - before;
    assert!((turned - 1.0).abs() < 0.08, "{turned}");
    // Refusals.
    assert!(matches!(
        bot.step(&Command::DriveDirect {
            left: 1.0,
            right: 1.0
        }),
        Err(RobotError::UnsupportedCommand { .. })
    ));
    assert!(matches!(
        bot.step(&Command::Voltages(vec![1.0])),
        Err(RobotError::WrongCommandLength {
            expected: 3,
            got: 1,
            ..
        })
    ));
    assert!(matches!(
        bot.step(&Command::Discrete(7)),
        Err(RobotError::ActionOutOfRange { index: 7, count: 7 })
    ));
    assert!(
        bot.step(&Command::Voltages(vec![f64::NAN, 0.0, 0.0]))
            .is_err()
    );
    // Requests above the maximum are clipped to it.
    let obs = bot.step(&Command::Voltages(vec![40.0, 0.0, 0.0])).unwrap();
    assert_eq!(read(&legend, &obs, "LastMotorRequest0"), 25.0);
    assert!(read(&legend, &obs, "MotorVoltage0") <= read(&legend, &obs, "BusVoltage") + 0.1);
}

#[test]
fn every_reading_is_finite_and_within_its_channel_range() {
    let mut bot = bot(SimConfig::with_seed(12), Pose2::new(1.0, 0.3, 0.0));
    let legend = bot.legend().clone();
    let mut behaviour = RandomWithPersistence::new((0..bot.actions().len()).collect(), 0.9);
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let mut seen_moving = false;
    for _ in 0..3000 {
        let (a, _) = behaviour.next(&mut rng);
        let obs = bot.step(&Command::Discrete(a)).unwrap();
        legend.check(&obs).unwrap();
        assert!(
            legend.out_of_range(&obs).is_empty(),
            "{:?}",
            legend.out_of_range(&obs)
        );
        seen_moving |= read(&legend, &obs, "MotorSpeed1").abs() > 0.1;
    }
    assert!(seen_moving);
    assert!((bot.time() - 300.0).abs() < 1e-9);
}

#[test]
fn a_start_inside_a_wall_is_refused() {
    let err =
        SimCritterbot::in_rlai_pen(SimConfig::ideal(0).starting_at(Pose2::new(0.05, 1.0, 0.0)))
            .unwrap_err();
    assert!(err.to_string().contains("start"), "{err}");
    let mut config = SimConfig::ideal(0);
    config.control_period = 0.015;
    let err = SimCritterbot::in_rlai_pen(config).unwrap_err();
    assert!(err.to_string().contains("control_period"), "{err}");
    let mut bot = bot(SimConfig::ideal(0), Pose2::new(1.0, 1.0, 0.0));
    assert!(bot.set_pose(Pose2::new(1.95, 1.0, 0.0)).is_err());
    assert_eq!(bot.pose(), Pose2::new(1.0, 1.0, 0.0));
}

/// The first `steps` observations of the wall follower from `seed` (noise and realism on).
fn stream(seed: u64, steps: usize) -> Vec<Observation> {
    let mut bot = SimCritterbot::in_rlai_pen(SimConfig::with_seed(seed)).unwrap();
    let follower = WallFollowerPolicy::new(
        WallFollower::critterbot_right_hand(bot.legend(), bot.actions()).unwrap(),
        bot.actions().len(),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = bot.observe().unwrap();
    let mut out = vec![obs.clone()];
    for _ in 0..steps {
        let (a, _) = follower.act(&obs, &mut rng);
        obs = bot.step(&Command::Discrete(a)).unwrap();
        out.push(obs.clone());
    }
    out
}

#[test]
fn the_same_seed_gives_the_same_stream_bit_for_bit() {
    let bits = |s: &[Observation]| -> Vec<u64> {
        s.iter()
            .flat_map(|o| std::iter::once(o.time).chain(o.values.iter().copied()))
            .map(f64::to_bits)
            .collect()
    };
    let a = stream(42, 3000);
    let b = stream(42, 3000);
    assert_eq!(bits(&a), bits(&b));
    let c = stream(43, 3000);
    assert_ne!(bits(&a), bits(&c));
}
