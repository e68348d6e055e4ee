//! The robot seam (`horde_twin::robot`) from the outside: the two robots' legends and action
//! sets, observation checks, `Box<dyn Robot>`, serde round trips, and a property test that
//! `Legend::check` never panics.

use std::collections::HashSet;

use horde_twin::bench::NEXTING_CHANNELS;
use horde_twin::robot::{
    ActionSet, ChannelKind, ChannelSpec, Command, Legend, Observation, Robot, RobotError,
    ScriptedRobot, create_actions, create_legend, critterbot_actions, critterbot_legend,
    critterbot_light_seeking_actions, critterbot_xytheta_actions,
};
use proptest::prelude::*;

#[test]
fn critterbot_legend_starts_with_the_nexting_channels() {
    let legend = critterbot_legend();
    let names: Vec<&str> = legend.names().collect();
    // The nexting channels, as the benchmarks' synthetic stream names them.
    assert_eq!(names[..53], NEXTING_CHANNELS);
    assert_eq!(names[53..], ["BusVoltage", "PowerSource", "ChargeState"]);
    assert_eq!(legend.cycle_seconds(), 0.01);
    for channel in &legend {
        assert!(!channel.unit.contains(' '), "{}", channel.name);
    }
    assert_eq!(
        legend.channel("OverheatingFlag").unwrap().kind,
        ChannelKind::Binary
    );
}

#[test]
fn create_legend_has_the_open_interface_channels() {
    let legend = create_legend();
    assert_eq!(legend.cycle_seconds(), 0.015);
    let spec = |name| legend.channel(name).unwrap().clone();
    assert_eq!(spec("Distance").unit, "mm");
    assert_eq!((spec("Angle").min, spec("Angle").max), (-32768.0, 32767.0));
    assert_eq!(spec("WallSignal").max, 4095.0);
    assert_eq!(spec("CliffRightSignal").max, 4095.0);
    assert_eq!(spec("BatteryVoltage").max, 65535.0);
    assert_eq!(spec("BatteryTemperature").min, -128.0);
    assert_eq!(spec("ChargingState").max, 5.0);
    assert_eq!(spec("IRByte").kind, ChannelKind::Byte);
    assert_eq!(spec("BumpLeft").kind, ChannelKind::Binary);
    assert_eq!(spec("RightWheelVelocity").unit, "mm/s");
}

#[test]
fn lookups_and_validation_errors_name_the_value() {
    let legend = critterbot_legend();
    assert_eq!(legend.index_of("Light3"), Some(13));
    let err = legend.channel_index("Light9").unwrap_err();
    let message = err.to_string();
    assert!(message.starts_with("unknown channel `Light9` (known channels: IRDistance0,"));
    assert!(message.contains("ChargeState)"), "{message}");

    let dup = vec![
        ChannelSpec::binary("BumpLeft"),
        ChannelSpec::binary("BumpLeft"),
    ];
    let err = Legend::new("create", dup, 0.015).unwrap_err();
    assert_eq!(
        err.to_string(),
        "channel `BumpLeft` is listed twice, so its name is ambiguous"
    );
    let bad = vec![ChannelSpec::continuous("Light0", "raw", 1023.0, 0.0)];
    let err = Legend::new("critterbot", bad, 0.01).unwrap_err();
    assert_eq!(
        err.to_string(),
        "channel `Light0` has range [1023, 0]: min and max must be finite and min < max"
    );
    let err = Legend::new("critterbot", vec![], -0.01).unwrap_err();
    assert_eq!(err, RobotError::InvalidCycle(-0.01));
}

#[test]
fn observation_checks_report_nan_by_channel_name() {
    let legend = critterbot_legend();
    let mut values = vec![0.0; legend.len()];
    let obs = Observation::new(0.0, values.clone());
    assert!(legend.check(&obs).is_ok());
    assert_eq!(obs.get(&legend, "MagneticZ").unwrap(), 0.0);

    values[legend.index_of("MotorCurrent1").unwrap()] = f64::NAN;
    let err = legend.check(&Observation::new(0.0, values)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "channel `MotorCurrent1` reads NaN, which is not a finite number"
    );
    let err = legend
        .check(&Observation::new(0.0, vec![0.0; 53]))
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "the observation has 53 readings but the legend of `critterbot` has 56 channels"
    );

    // Out of range is allowed, and can be asked for.
    let mut values = vec![0.0; legend.len()];
    values[legend.index_of("Light3").unwrap()] = 2000.0;
    let obs = Observation::new(1.0, values);
    assert!(legend.check(&obs).is_ok());
    let out = legend.out_of_range(&obs);
    let names: Vec<&str> = out.iter().map(|o| o.channel.name.as_str()).collect();
    // Zero lies inside every Critterbot range, so only Light3 is reported.
    assert_eq!(names, ["Light3"]);
    assert_eq!(out[0].value, 2000.0);
}

#[test]
fn action_resolution() {
    let set = critterbot_actions();
    assert_eq!(set.len(), 7);
    let err = set.resolve(&Command::Discrete(7)).unwrap_err();
    assert_eq!(err, RobotError::ActionOutOfRange { index: 7, count: 7 });
    assert_eq!(
        err.to_string(),
        "action 7 is out of range: the action set has 7 actions"
    );
    assert_eq!(set.name(6), Some("stop"));
    assert_eq!(
        set.resolve(&Command::Discrete(6)).unwrap(),
        &Command::Voltages(vec![0.0; 3])
    );
    let raw = Command::XYTheta {
        x: 0.1,
        y: 0.0,
        theta: 0.0,
    };
    assert_eq!(set.resolve(&raw).unwrap(), &raw);

    let create = create_actions();
    let names: Vec<&str> = create.names().iter().map(String::as_str).collect();
    assert_eq!(
        names,
        ["forward", "backward", "rotate_left", "rotate_right", "stop"]
    );
    assert_eq!(critterbot_xytheta_actions().len(), 7);
}

#[test]
fn light_seeking_actions_cover_every_wheel_combination() {
    let set = critterbot_light_seeking_actions();
    assert_eq!(set.len(), 27);
    let mut seen = HashSet::new();
    let mut levels = HashSet::new();
    for command in set.commands() {
        let Command::WheelVelocities(v) = command else {
            panic!("{command:?} is not a wheel-velocity command");
        };
        assert_eq!(v.len(), 3);
        for x in v {
            levels.insert(x.to_bits());
        }
        // Sign pattern of the three wheels.
        let pattern: Vec<i8> = v
            .iter()
            .map(|x| x.partial_cmp(&0.0).unwrap() as i8)
            .collect();
        assert!(seen.insert(pattern), "{command:?} repeats");
    }
    assert_eq!(seen.len(), 27, "all of {{+v, 0, −v}}³");
    assert_eq!(levels.len(), 3, "the same three levels on every wheel");
    let names: HashSet<&String> = set.names().iter().collect();
    assert_eq!(names.len(), 27);
}

#[test]
fn boxed_scripted_robot() {
    let legend = create_legend();
    let observations: Vec<Observation> = (0..4)
        .map(|i| Observation::new(i as f64 * 0.015, vec![i as f64; legend.len()]))
        .collect();
    let mut robot: Box<dyn Robot> = Box::new(ScriptedRobot::new(
        legend.clone(),
        create_actions(),
        observations,
    ));
    assert_eq!(robot.legend().robot(), "create");
    assert_eq!(robot.actions().len(), 5);
    let first = robot.observe().unwrap();
    assert_eq!(first.time, 0.0);
    for i in 1..4 {
        let obs = robot.step(&Command::Discrete(i % 5)).unwrap();
        assert!(robot.legend().check(&obs).is_ok());
        assert_eq!(obs.get(robot.legend(), "Wall").unwrap(), i as f64);
    }
    assert!(matches!(
        robot.step(&Command::Discrete(0)),
        Err(RobotError::EndOfStream { steps: 3 })
    ));
    assert_eq!(robot.missed_cycles(), 0);
    // A boxed robot can move to another thread.
    let handle = std::thread::spawn(move || robot.legend().len());
    assert_eq!(handle.join().unwrap(), legend.len());
}

#[test]
fn serde_round_trips() {
    for legend in [critterbot_legend(), create_legend()] {
        let json = serde_json::to_string(&legend).unwrap();
        let back: Legend = serde_json::from_str(&json).unwrap();
        assert_eq!(back, legend);
        assert_eq!(back.index_of("BumpLeft"), legend.index_of("BumpLeft"));
    }
    let commands = [
        Command::Discrete(3),
        Command::WheelVelocities(vec![0.2, 0.0, -0.2]),
        Command::XYTheta {
            x: 0.25,
            y: -0.1,
            theta: 1.0,
        },
        Command::Voltages(vec![15.0, -7.5, -7.5]),
        Command::DriveDirect {
            left: -200.0,
            right: 200.0,
        },
    ];
    for command in commands {
        let json = serde_json::to_string(&command).unwrap();
        assert_eq!(
            serde_json::from_str::<Command>(&json).unwrap(),
            command,
            "{json}"
        );
    }
    let set = critterbot_light_seeking_actions();
    let json = serde_json::to_string(&set).unwrap();
    assert_eq!(serde_json::from_str::<ActionSet>(&json).unwrap(), set);
    // Validation on the way in: a bad range in JSON is refused with the value.
    let json = r#"{"robot":"toy","channels":[{"name":"a","unit":"","min":1.0,"max":0.0,"kind":"continuous"}],"cycle_seconds":0.1}"#;
    let err = serde_json::from_str::<Legend>(json).unwrap_err();
    assert!(err.to_string().contains("range [1, 0]"), "{err}");
}

proptest! {
    /// `Legend::check` and `Legend::out_of_range` never panic, whatever the length and the
    /// readings (NaN and infinities included), and `check` accepts exactly the observations
    /// with a finite time, the right length and finite readings.
    #[test]
    fn check_never_panics(
        time in any::<f64>(),
        values in prop::collection::vec(any::<f64>(), 0..80),
    ) {
        let legend = critterbot_legend();
        let obs = Observation::new(time, values);
        let fits = time.is_finite()
            && obs.values.len() == legend.len()
            && obs.values.iter().all(|v| v.is_finite());
        prop_assert_eq!(legend.check(&obs).is_ok(), fits);
        let out = legend.out_of_range(&obs);
        prop_assert!(out.len() <= legend.len().min(obs.values.len()));
        for o in out {
            prop_assert!(!o.channel.contains(o.value));
        }
    }
}
