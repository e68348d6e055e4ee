//! The simulated iRobot Create behind the robot seam: each sensor responds to the pen as its
//! physics says (bumpers from contacts, cliff sensors over the tape, the side wall sensor, the
//! Home Base's beacon codes, odometry and its slip, wheel drops), the battery drains and charges
//! on the dock, a load in the cargo bay raises the current while rotating (thesis §9), and a
//! seed fixes the stream.

use horde_twin::robot::{Command, Legend, Observation, Robot, RobotError};
use horde_twin::sim::{CreateModel, Pen, Pose2, RLAI_PEN_TOML, SimConfig, SimCreate};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const FORWARD: Command = Command::Discrete(0);
const ROTATE_LEFT: Command = Command::Discrete(2);
const STOP: Command = Command::Discrete(4);

fn bot(config: SimConfig, pose: Pose2) -> SimCreate {
    SimCreate::in_rlai_pen(config.starting_at(pose)).unwrap()
}

fn read(legend: &Legend, obs: &Observation, name: &str) -> f64 {
    obs.get(legend, name).unwrap()
}

fn drive(left: f64, right: f64) -> Command {
    Command::DriveDirect { left, right }
}

#[test]
fn the_bumpers_fire_on_contact_with_a_wall_and_not_in_the_open() {
    // Head-on into the east wall: both bumpers (and BumpBoth) once the body touches it.
    let mut bot = bot(SimConfig::create_ideal(1), Pose2::new(1.2, 1.0, 0.0));
    let legend = bot.legend().clone();
    let mut first_bump = None;
    for _ in 0..400 {
        let obs = bot.step(&FORWARD).unwrap();
        let (left, right) = (
            read(&legend, &obs, "BumpLeft"),
            read(&legend, &obs, "BumpRight"),
        );
        if bot.pose().x < 2.0 - 0.165 - 0.01 {
            assert_eq!((left, right), (0.0, 0.0), "in the open at {:?}", bot.pose());
        } else if left == 1.0 {
            assert_eq!(right, 1.0, "head-on presses both");
            assert_eq!(read(&legend, &obs, "BumpBoth"), 1.0);
            first_bump.get_or_insert(bot.pose().x);
        }
    }
    let x = first_bump.expect("the bumper fired against the wall");
    assert!((x - (2.0 - 0.165)).abs() < 0.01, "{x}");
    // Pushing on against the wall: the wheels slip, the robot stays put.
    assert!((bot.pose().x - x).abs() < 0.005, "{:?}", bot.pose());

    // At 40° to the east wall, heading north-east: the contact is right of centre.
    let mut bot = SimCreate::in_rlai_pen(SimConfig::create_ideal(1).starting_at(Pose2::new(
        1.4,
        0.8,
        40f64.to_radians(),
    )))
    .unwrap();
    let mut seen = [false; 2];
    for _ in 0..220 {
        let obs = bot.step(&FORWARD).unwrap();
        seen[0] |= read(&legend, &obs, "BumpLeft") == 1.0;
        seen[1] |= read(&legend, &obs, "BumpRight") == 1.0;
    }
    assert_eq!(
        seen,
        [false, true],
        "only the right bumper: {:?}",
        bot.pose()
    );

    // Rotating in place in the middle of the pen never bumps.
    let mut bot = SimCreate::in_rlai_pen(SimConfig::create(3)).unwrap();
    bot.set_pose(Pose2::new(1.0, 1.0, 0.0)).unwrap();
    for _ in 0..200 {
        let obs = bot.step(&ROTATE_LEFT).unwrap();
        assert_eq!(read(&legend, &obs, "BumpLeft"), 0.0);
        assert_eq!(read(&legend, &obs, "BumpRight"), 0.0);
    }
}

#[test]
fn a_cliff_sensor_sees_the_tape_and_sets_no_cliff_bit() {
    // North towards the tape along the north wall (y = 1.9, 5 cm wide, reflectance 0.05).
    let mut bot = bot(
        SimConfig::create_ideal(1),
        Pose2::new(1.0, 1.5, 90f64.to_radians()),
    );
    let legend = bot.legend().clone();
    let mut obs = bot.observe().unwrap();
    let on_wood = read(&legend, &obs, "CliffFrontLeftSignal");
    assert!(on_wood > 150.0, "wood reads bright: {on_wood}");
    let mut lowest_front = f64::MAX;
    let mut side_when_front_low = None;
    while bot.time() < 3.0 {
        obs = bot.step(&drive(100.0, 100.0)).unwrap();
        let front = read(&legend, &obs, "CliffFrontLeftSignal");
        lowest_front = lowest_front.min(front);
        if front < 80.0 && side_when_front_low.is_none() {
            side_when_front_low = Some(read(&legend, &obs, "CliffLeftSignal"));
            // The front sensor is 0.134 m ahead of the axle: over the tape.
            let y = bot.pose().y + 0.1344;
            assert!((y - 1.9).abs() <= 0.03, "the front sensor at y = {y}");
        }
        for bit in [
            "CliffLeft",
            "CliffFrontLeft",
            "CliffFrontRight",
            "CliffRight",
        ] {
            assert_eq!(read(&legend, &obs, bit), 0.0, "tape is not a drop");
        }
    }
    assert!(lowest_front < 40.0, "{lowest_front}");
    // The side sensors, further back, were still over the wood then.
    assert!(side_when_front_low.unwrap() > 150.0);
}

#[test]
fn the_wall_signal_rises_near_the_right_wall() {
    // Heading east along the south wall: the side sensor looks at it from 0.139 m off the
    // centre line.
    let mut bot = bot(SimConfig::create_ideal(1), Pose2::new(1.0, 0.5, 0.0));
    let legend = bot.legend().clone();
    let mut last = -1.0;
    let mut readings = Vec::new();
    for gap_mm in [60.0, 45.0, 30.0, 20.0, 12.0, 6.0, 2.0] {
        // The gap between the body and the wall.
        let y = 0.165 + gap_mm / 1000.0;
        bot.set_pose(Pose2::new(1.0, y, 0.0)).unwrap();
        let obs = bot.step(&STOP).unwrap();
        let signal = read(&legend, &obs, "WallSignal");
        readings.push((gap_mm, signal, read(&legend, &obs, "Wall")));
        assert!(signal >= last, "{readings:?}");
        last = signal;
    }
    println!("gap mm, WallSignal, Wall: {readings:?}");
    assert_eq!(readings[0].1, 0.0, "out of range at 6 cm");
    assert!(readings.last().unwrap().1 > 150.0, "{readings:?}");
    assert_eq!(readings[0].2, 0.0);
    assert_eq!(readings.last().unwrap().2, 1.0, "the Wall bit");
    // The left side sees nothing: heading west, the wall is on the left.
    bot.set_pose(Pose2::new(1.0, 0.17, std::f64::consts::PI))
        .unwrap();
    let obs = bot.step(&STOP).unwrap();
    assert_eq!(read(&legend, &obs, "WallSignal"), 0.0);
}

#[test]
fn the_beacon_byte_shows_the_docks_codes_only_in_front_of_it() {
    // The Home Base is on the north wall at x = 1.7–2.0, facing south.
    let mut bot = bot(SimConfig::create_ideal(1), Pose2::new(1.8, 1.6, 1.0));
    let legend = bot.legend().clone();
    let byte_at = |bot: &mut SimCreate, pose: Pose2| -> f64 {
        bot.set_pose(pose).unwrap();
        let obs = bot.step(&STOP).unwrap();
        read(&legend, &obs, "IRByte")
    };
    // Facing the dock right in front of it, close: both buoys and the force field; facing
    // away (the receiver is omnidirectional, and now 0.26 m further off), both buoys.
    let north = std::f64::consts::FRAC_PI_2;
    assert_eq!(byte_at(&mut bot, Pose2::new(1.83, 1.6, north)), 254.0);
    assert_eq!(byte_at(&mut bot, Pose2::new(1.83, 1.6, -north)), 252.0);
    // In front, beyond the force field: both buoys.
    assert_eq!(byte_at(&mut bot, Pose2::new(1.83, 1.1, north)), 252.0);
    // Off to the west of its axis: the red buoy only; east of it (near): green and the force
    // field.
    assert_eq!(byte_at(&mut bot, Pose2::new(1.3, 1.3, 0.0)), 248.0);
    assert_eq!(byte_at(&mut bot, Pose2::new(1.8, 1.6, 0.0)), 246.0);
    // Far away in the south-west: nothing (255).
    assert_eq!(byte_at(&mut bot, Pose2::new(0.3, 0.3, 0.0)), 255.0);
    assert_eq!(byte_at(&mut bot, Pose2::new(0.4, 1.0, 0.0)), 255.0);
    // With noise, a few characters are missed but the codes stay the dock's.
    let mut noisy = SimCreate::in_rlai_pen(SimConfig::create(4)).unwrap();
    noisy.set_pose(Pose2::new(1.83, 1.1, north)).unwrap();
    let mut counts = std::collections::BTreeMap::new();
    for _ in 0..400 {
        let obs = noisy.step(&STOP).unwrap();
        *counts
            .entry(read(&legend, &obs, "IRByte") as u32)
            .or_insert(0) += 1;
    }
    assert_eq!(
        counts.keys().copied().collect::<Vec<_>>(),
        [252, 255],
        "{counts:?}"
    );
    assert!(counts[&255] < 40, "{counts:?}");
}

/// Dead reckoning from the Distance and Angle packets.
struct DeadReckoning {
    x: f64,
    y: f64,
    theta: f64,
    travelled: f64,
}

impl DeadReckoning {
    fn new(start: Pose2) -> Self {
        Self {
            x: start.x,
            y: start.y,
            theta: start.theta,
            travelled: 0.0,
        }
    }

    fn add(&mut self, legend: &Legend, obs: &Observation) {
        let d = read(legend, obs, "Distance") / 1000.0;
        let a = read(legend, obs, "Angle").to_radians();
        let mid = self.theta + a / 2.0;
        self.x += d * mid.cos();
        self.y += d * mid.sin();
        self.theta += a;
        self.travelled += d;
    }
}

#[test]
fn odometry_integrates_to_the_true_displacement_and_slips_on_ice() {
    let start = Pose2::new(0.6, 0.6, 0.3);
    let mut bot = bot(SimConfig::create_ideal(1), start);
    let legend = bot.legend().clone();
    let mut odometry = DeadReckoning::new(start);
    // Forward, a left turn of about 90°, forward, an arc.
    let plan = [
        (drive(200.0, 200.0), 200),
        (ROTATE_LEFT, 140),
        (drive(250.0, 250.0), 150),
        (drive(150.0, 300.0), 150),
        (STOP, 30),
    ];
    for (command, ticks) in &plan {
        for _ in 0..*ticks {
            let obs = bot.step(command).unwrap();
            odometry.add(&legend, &obs);
        }
    }
    let truth = bot.pose();
    let error = ((odometry.x - truth.x).powi(2) + (odometry.y - truth.y).powi(2)).sqrt();
    let heading_error = (odometry.theta - truth.theta + std::f64::consts::PI)
        .rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI;
    println!(
        "odometry ({:.3}, {:.3}, {:.3}) vs truth {truth:?}: {error:.4} m, {:.2}°",
        odometry.x,
        odometry.y,
        odometry.theta,
        heading_error.to_degrees()
    );
    assert!(
        ((truth.x - start.x).powi(2) + (truth.y - start.y).powi(2)).sqrt() > 0.8,
        "it went somewhere"
    );
    // Stated tolerance on wood, without noise: the tyres creep under traction (about 1 % at
    // these forces, more while turning against the scrub), so 4 % of the path for the position
    // and 2 % of the angle turned, plus 1°, for the heading.
    let path = odometry.travelled;
    assert!(error < 0.04 * path, "{error} m over {path} m");
    let turned = std::f64::consts::FRAC_PI_2 + 150.0 * 0.015 * 0.15 / 0.258;
    assert!(
        heading_error.abs() < 0.02 * turned + 1f64.to_radians(),
        "{heading_error}"
    );

    // On ice the wheels spin up faster than the robot: hard starts and stops at full speed.
    let ice = RLAI_PEN_TOML.replace(
        "[surface.carpet]",
        "[surface.ice]\nfriction = 0.06\nrolling_resistance = 0.005\nlateral_resistance = 0.01\nreflectance = 0.6\n\n[surface.carpet]",
    );
    let pen = Pen::parse(&ice, "ice pen").unwrap();
    let slip = |floor: Option<&str>| -> (f64, f64) {
        let start = Pose2::new(0.5, 1.0, 0.0);
        let mut bot = SimCreate::new(
            pen.clone(),
            CreateModel::create(),
            SimConfig::create_ideal(1).starting_at(start),
        )
        .unwrap();
        bot.world_mut().set_floor(floor).unwrap();
        let mut odometry = DeadReckoning::new(start);
        for k in 0..240 {
            let v = if (k / 40) % 2 == 0 { 500.0 } else { -500.0 };
            let obs = bot.step(&drive(v, v)).unwrap();
            odometry.add(&legend, &obs);
        }
        let truth = bot.pose();
        let error = ((odometry.x - truth.x).powi(2) + (odometry.y - truth.y).powi(2)).sqrt();
        (error, odometry.travelled)
    };
    let (wood_error, _) = slip(None);
    let (ice_error, _) = slip(Some("ice"));
    println!("stop-and-go odometry error: wood {wood_error:.4} m, ice {ice_error:.4} m");
    assert!(wood_error < 0.01, "{wood_error}");
    assert!(ice_error > 0.05, "the wheels slipped: {ice_error}");
}

/// The mean battery current (mA, discharging < 0) over `ticks` of `command`, after a second to
/// settle.
fn mean_current(bot: &mut SimCreate, command: &Command, ticks: usize) -> f64 {
    let legend = bot.legend().clone();
    for _ in 0..66 {
        bot.step(command).unwrap();
    }
    let mut sum = 0.0;
    for _ in 0..ticks {
        sum += read(&legend, &bot.step(command).unwrap(), "BatteryCurrent");
    }
    sum / ticks as f64
}

#[test]
fn the_loaded_create_draws_more_current_while_rotating() {
    let centre = Pose2::new(1.0, 1.0, 0.0);
    let mut empty = bot(SimConfig::create(5), centre);
    let mut loaded = bot(SimConfig::create(5), centre);
    loaded.set_cargo_mass(2.27).unwrap();
    let rotating = [
        mean_current(&mut empty, &ROTATE_LEFT, 200),
        mean_current(&mut loaded, &ROTATE_LEFT, 200),
    ];
    let mut empty = bot(SimConfig::create(5), Pose2::new(0.4, 1.0, 0.0));
    let mut loaded = bot(SimConfig::create(5), Pose2::new(0.4, 1.0, 0.0));
    loaded.set_cargo_mass(2.27).unwrap();
    let straight = [
        mean_current(&mut empty, &FORWARD, 100),
        mean_current(&mut loaded, &FORWARD, 100),
    ];
    println!("battery current, mA: rotating {rotating:?}, driving straight {straight:?}");
    let rotating_rise = rotating[0] - rotating[1];
    let straight_rise = straight[0] - straight[1];
    assert!(rotating_rise > 50.0, "{rotating:?}");
    // The load shows mostly in turning (the scrub), much less in rolling straight.
    assert!(
        rotating_rise > 2.0 * straight_rise,
        "{rotating:?} {straight:?}"
    );
    // Rapier's body carries the load too.
    let mass = |bot: &SimCreate| f64::from(bot.world().physics().bodies[bot.body_handle()].mass());
    assert!(
        (mass(&loaded) - (3.6 + 2.27)).abs() < 1e-3,
        "{}",
        mass(&loaded)
    );
    // And it comes off again.
    loaded.set_cargo_mass(0.0).unwrap();
    assert!((mass(&loaded) - 3.6).abs() < 1e-3, "{}", mass(&loaded));
    assert!(loaded.set_cargo_mass(-1.0).is_err());
    assert!(loaded.set_cargo_mass(f64::NAN).is_err());
    assert!(loaded.set_cargo_mass(50.0).is_err());
}

#[test]
fn the_battery_drains_and_charges_on_the_dock() {
    let mut config = SimConfig::create_ideal(1);
    config.create.battery.initial_charge = 0.5;
    // Facing the dock (north wall, x = 1.7–2.0), 10 cm short of it.
    let mut bot = bot(config, Pose2::new(1.8, 1.70, 90f64.to_radians()));
    let legend = bot.legend().clone();
    let obs = bot.observe().unwrap();
    let charge0 = read(&legend, &obs, "BatteryCharge");
    assert_eq!(read(&legend, &obs, "BatteryCapacity"), 3000.0);
    assert!((charge0 - 1500.0).abs() < 1.0, "{charge0}");
    // Drive into the dock; then sit on it.
    let mut obs = obs;
    let mut drained = None;
    for _ in 0..100 {
        if !bot.is_docked() {
            drained = Some(bot.battery_charge());
        }
        obs = bot.step(&drive(100.0, 100.0)).unwrap();
    }
    assert!(bot.is_docked(), "{:?}", bot.pose());
    let drained = drained.unwrap();
    assert!(drained < 0.5, "driving drained it: {drained}");
    assert!(read(&legend, &obs, "BatteryCurrent") > 0.0);
    let docked_charge = read(&legend, &obs, "BatteryCharge");
    for _ in 0..2000 {
        obs = bot.step(&STOP).unwrap();
    }
    assert_eq!(read(&legend, &obs, "ChargingSourceHomeBase"), 1.0);
    assert_eq!(read(&legend, &obs, "ChargingState"), 2.0, "full charging");
    assert!(read(&legend, &obs, "BatteryCurrent") > 1000.0);
    // 30 s at 1.5 A: 12.5 mAh.
    let gained = read(&legend, &obs, "BatteryCharge") - docked_charge;
    assert!((gained - 12.5).abs() < 1.5, "{gained}");
    // Off the dock, it drains again.
    bot.set_pose(Pose2::new(1.0, 1.0, 0.0)).unwrap();
    let before = bot.battery_charge();
    for _ in 0..200 {
        obs = bot.step(&FORWARD).unwrap();
    }
    assert!(bot.battery_charge() < before);
    assert_eq!(read(&legend, &obs, "ChargingState"), 0.0);
    assert!(read(&legend, &obs, "BatteryCurrent") < -100.0);
    let voltage = read(&legend, &obs, "BatteryVoltage");
    assert!((13_000.0..17_000.0).contains(&voltage), "{voltage}");
}

#[test]
fn the_wheels_drop_on_the_lifted_floor() {
    let mut bot = bot(SimConfig::create_ideal(1), Pose2::new(1.0, 1.0, 0.0));
    let legend = bot.legend().clone();
    let obs = bot.step(&FORWARD).unwrap();
    for name in [
        "WheelDropLeft",
        "WheelDropRight",
        "WheelDropCaster",
        "CliffLeft",
    ] {
        assert_eq!(read(&legend, &obs, name), 0.0, "{name}");
    }
    bot.world_mut().set_floor(Some("lifted")).unwrap();
    let held = bot.pose();
    let mut obs = obs;
    for _ in 0..60 {
        obs = bot.step(&FORWARD).unwrap();
    }
    for name in [
        "WheelDropLeft",
        "WheelDropRight",
        "WheelDropCaster",
        "CliffLeft",
        "CliffFrontLeft",
        "CliffFrontRight",
        "CliffRight",
    ] {
        assert_eq!(read(&legend, &obs, name), 1.0, "{name}");
    }
    // The wheels spin freely at the commanded speed; the body stays in the air where it was.
    let v = read(&legend, &obs, "LeftWheelVelocity");
    assert!((v - 200.0).abs() < 10.0, "{v}");
    assert!(read(&legend, &obs, "Distance") > 0.0);
    let moved = (bot.pose().x - held.x).abs();
    assert!(moved < 0.01, "{moved}");
    bot.world_mut().set_floor(None).unwrap();
    let obs = bot.step(&FORWARD).unwrap();
    assert_eq!(read(&legend, &obs, "WheelDropLeft"), 0.0);
    assert_eq!(read(&legend, &obs, "CliffLeft"), 0.0);
}

fn random_run(config: SimConfig, ticks: usize) -> Vec<Observation> {
    let mut bot = SimCreate::in_rlai_pen(config).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut out = vec![bot.observe().unwrap()];
    let mut action = 0;
    for _ in 0..ticks {
        if rng.random::<f64>() < 0.1 {
            action = rng.random_range(0..5);
        }
        out.push(bot.step(&Command::Discrete(action)).unwrap());
    }
    out
}

#[test]
fn the_same_seed_gives_the_same_stream_bit_for_bit() {
    let config = |seed| SimConfig {
        control_period: 0.03,
        ..SimConfig::with_seed(seed)
    };
    let a = random_run(config(7), 500);
    let b = random_run(config(7), 500);
    let bits = |run: &[Observation]| -> Vec<u64> {
        run.iter()
            .flat_map(|o| std::iter::once(o.time).chain(o.values.iter().copied()))
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    let c = random_run(config(8), 500);
    assert_ne!(bits(&a), bits(&c), "another seed, other noise");
    // Without noise, other seeds differ only by the realism draws (the wheel radii).
    let d = random_run(SimConfig::create_ideal(7), 300);
    let e = random_run(SimConfig::create_ideal(8), 300);
    assert_eq!(bits(&d), bits(&e), "ideal: nothing random left");
}

#[test]
fn bad_configurations_and_commands_are_clear_errors() {
    // The default control period (0.1 s, the Critterbot's) is not a multiple of 15 ms.
    let err = SimCreate::in_rlai_pen(SimConfig::with_seed(1)).unwrap_err();
    assert!(
        err.to_string()
            .contains("multiple of the Create's 15 ms sensor cycle"),
        "{err}"
    );
    let mut config = SimConfig::create(1);
    config.create.wall.range = -1.0;
    let err = SimCreate::in_rlai_pen(config).unwrap_err();
    assert!(err.to_string().contains("create.wall.range"), "{err}");
    let err = SimCreate::in_rlai_pen(SimConfig::create(1).starting_at(Pose2::new(0.05, 1.0, 0.0)))
        .unwrap_err();
    assert!(err.to_string().contains("overlaps a wall"), "{err}");

    let mut bot = SimCreate::in_rlai_pen(SimConfig::create(1)).unwrap();
    let err = bot.step(&Command::Voltages(vec![1.0, 1.0])).unwrap_err();
    assert!(
        matches!(err, RobotError::UnsupportedCommand { .. }),
        "{err}"
    );
    assert!(bot.step(&Command::Discrete(5)).is_err());
    assert!(bot.step(&drive(f64::NAN, 0.0)).is_err());
    assert!(bot.set_pose(Pose2::new(f64::INFINITY, 1.0, 0.0)).is_err());
    // Beyond the OI's ±500 mm/s the request is clamped.
    let legend = bot.legend().clone();
    let obs = bot.step(&drive(900.0, -900.0)).unwrap();
    assert_eq!(read(&legend, &obs, "RequestedLeftVelocity"), 500.0);
    assert_eq!(read(&legend, &obs, "RequestedRightVelocity"), -500.0);
}

#[test]
fn the_camera_looks_forward_and_down_from_the_robot() {
    let mut bot = bot(
        SimConfig::create_ideal(1),
        Pose2::new(1.0, 1.0, 90f64.to_radians()),
    );
    let c = bot.camera_pose();
    assert_eq!((c.width, c.height), (160, 120));
    assert!(c.vertical_fov_deg > 30.0 && c.vertical_fov_deg < 70.0);
    // Facing north: it looks along +y, tilted 15° down, from above the body.
    assert!(c.forward[1] > 0.95 && c.forward[2] < -0.2, "{c:?}");
    assert!(c.position[2] > 0.15 && c.position[2] < 0.3, "{c:?}");
    let dot: f64 = (0..3).map(|k| c.forward[k] * c.up[k]).sum();
    assert!(dot.abs() < 1e-9 && c.up[2] > 0.9, "{c:?}");
    for _ in 0..60 {
        bot.step(&FORWARD).unwrap();
    }
    let moved = bot.camera_pose();
    assert!(moved.position[1] > c.position[1] + 0.1, "it rides along");
}

#[test]
fn a_scenario_builds_the_create_and_its_events_load_and_unload_it() {
    use horde_twin::scenario::{RobotSpec, SimulatedKind, WorldEvent, build_robot};
    assert!(SimulatedKind::Create.available());
    let spec = RobotSpec::Simulated {
        kind: SimulatedKind::Create,
        control_period: 0.03,
        actions: horde_twin::robot::create_actions(),
        camera: None,
        pen: None,
    };
    let mut robot = build_robot(&spec, 3).unwrap();
    assert_eq!(robot.legend().robot(), "create");
    let legend = robot.legend().clone();
    let current = |robot: &mut Box<dyn horde_twin::scenario::ScenarioRobot>| {
        let mut sum = 0.0;
        for _ in 0..150 {
            sum += read(
                &legend,
                &robot.step(&ROTATE_LEFT).unwrap(),
                "BatteryCurrent",
            );
        }
        sum / 150.0
    };
    let empty = current(&mut robot);
    robot.apply(&WorldEvent::AddLoad).unwrap();
    let loaded = current(&mut robot);
    robot.apply(&WorldEvent::RemoveLoad).unwrap();
    let unloaded = current(&mut robot);
    println!("rotating, mA: empty {empty:.0}, loaded {loaded:.0}, unloaded {unloaded:.0}");
    assert!(loaded < empty - 30.0 && unloaded > loaded + 30.0);
    robot.apply(&WorldEvent::LampOff).unwrap();
    robot
        .apply(&WorldEvent::ChangeFloor("carpet".into()))
        .unwrap();
    assert!(
        robot
            .apply(&WorldEvent::ChangeFloor("lava".into()))
            .is_err()
    );
    // A control period off the 15 ms cycle is refused with the reason.
    let spec = RobotSpec::Simulated {
        kind: SimulatedKind::Create,
        control_period: 0.02,
        actions: horde_twin::robot::create_actions(),
        camera: None,
        pen: None,
    };
    let err = build_robot(&spec, 3).err().unwrap();
    assert!(err.to_string().contains("15 ms"), "{err}");
}
