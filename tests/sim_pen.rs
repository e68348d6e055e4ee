//! The pen as data (`assets/pen.toml`): it parses, builds a rapier world, and bad data is an
//! error that names the field; floor regions change what the wheels feel.

use horde_twin::robot::{Command, Robot};
use horde_twin::sim::{
    CritterbotModel, Pen, Pose2, RLAI_PEN_TOML, SimConfig, SimCritterbot, SimError, World,
};

fn pen_with(edit: impl Fn(String) -> String) -> Result<Pen, SimError> {
    Pen::parse(&edit(RLAI_PEN_TOML.to_owned()), "test.toml")
}

#[test]
fn the_bundled_pen_builds_a_world_whose_walls_rays_hit() {
    let world = World::new(Pen::rlai());
    // From the centre, 0.12 m up: the east wall is 1 m away, the north wall 1 m, and the dock
    // panel on the north wall is 3 cm nearer at x = 1.85.
    let east = world
        .cast_ray([1.0, 1.0, 0.12], [1.0, 0.0, 0.0], 5.0, None)
        .unwrap();
    assert!(
        (east.0 - 1.0).abs() < 1e-4 && (east.1 - 1.0).abs() < 1e-6,
        "{east:?}"
    );
    let north = world
        .cast_ray([1.0, 1.0, 0.12], [0.0, 1.0, 0.0], 5.0, None)
        .unwrap();
    assert!((north.0 - 1.0).abs() < 1e-4, "{north:?}");
    let dock = world
        .cast_ray([1.85, 1.0, 0.12], [0.0, 1.0, 0.0], 5.0, None)
        .unwrap();
    assert!((dock.0 - 0.97).abs() < 1e-4, "{dock:?}");
    // A glancing ray sees the wall with a small incidence cosine.
    let s = 0.2f64;
    let glancing = world
        .cast_ray([1.0, 1.0, 0.12], [s.cos(), s.sin(), 0.0], 5.0, None)
        .unwrap();
    assert!((glancing.1 - s.cos()).abs() < 1e-4, "{glancing:?}");
    // The lamp is in sight from the middle of the pen.
    let lamp = Pen::rlai().data().lamp[0].position;
    assert!(world.line_of_sight([1.0, 1.0, 0.3], lamp, None));
    assert!(world.lamp_on(0));
    assert_eq!(world.room_light(), 40.0);
}

#[test]
fn bad_data_is_an_error_that_names_the_field() {
    let cases: [(&str, &str, &str); 7] = [
        ("intensity = 100.0", "intensity = -1.0", "lamp[0].intensity"),
        (
            "position = [0.03, 0.55, 0.15]",
            "position = [2.5, 0.55, 0.15]",
            "lamp[0].position[0]",
        ),
        (
            "surface = \"wood\"\n",
            "surface = \"tiles\"\n",
            "floor.surface",
        ),
        (
            "beam_half_angle = 70.0",
            "beam_half_angle = 270.0",
            "dock.beam_half_angle",
        ),
        (
            "reflectance = 0.05",
            "reflectance = 1.5",
            "tape[0].reflectance",
        ),
        (
            "friction = 0.9",
            "friction = -0.9",
            "surface.carpet.friction",
        ),
        ("size = [2.0, 2.0]", "size = [2.0, 0.0]", "size[1]"),
    ];
    for (from, to, field) in cases {
        assert!(RLAI_PEN_TOML.contains(from), "{from}");
        let err = pen_with(|s| s.replacen(from, to, 1)).unwrap_err();
        assert!(
            matches!(&err, SimError::InvalidPen { field: f, .. } if f == field),
            "{to}: {err}"
        );
        assert!(err.to_string().contains(field), "{err}");
    }
    // The unknown surface lists the ones defined.
    let err =
        pen_with(|s| s.replacen("surface = \"wood\"\n", "surface = \"tiles\"\n", 1)).unwrap_err();
    assert!(
        err.to_string().contains("defined: carpet, lifted, wood"),
        "{err}"
    );
    // A region naming an unknown surface, and one with min ≥ max.
    let region = |body: &str| {
        pen_with(|s| {
            s.replacen(
                "surface = \"wood\"\n",
                &format!("surface = \"wood\"\n{body}"),
                1,
            )
        })
    };
    let err = region("[[floor.region]]\nsurface = \"ice\"\nmin = [0.0, 0.0]\nmax = [1.0, 1.0]\n")
        .unwrap_err();
    assert!(err.to_string().contains("floor.region[0].surface"), "{err}");
    let err =
        region("[[floor.region]]\nsurface = \"carpet\"\nmin = [1.0, 0.0]\nmax = [0.5, 1.0]\n")
            .unwrap_err();
    assert!(err.to_string().contains("floor.region[0].max[0]"), "{err}");
    // Switches out of time order.
    let err = pen_with(|s| {
        s.replacen(
            "on = true\n",
            "on = true\n[[lamp.switch]]\nat = 5.0\non = false\n[[lamp.switch]]\nat = 2.0\non = true\n",
            1,
        )
    })
    .unwrap_err();
    assert!(err.to_string().contains("lamp[0].switch[1].at"), "{err}");
    // Schema errors come from the TOML parser, with the key and the line.
    let err = pen_with(|s| s.replacen("pulse_hz = 50.0", "pulse_hz = 50.0\nblink = true", 1))
        .unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, SimError::PenSyntax { .. }), "{text}");
    assert!(
        text.starts_with("test.toml: ") && text.contains("blink") && text.contains("line"),
        "{text}"
    );
    let err = pen_with(|s| s.replacen("pulse_hz = 50.0", "pulse_hz = \"fast\"", 1)).unwrap_err();
    assert!(err.to_string().contains("pulse_hz"), "{err}");
    let err = Pen::from_file("/nonexistent/pen.toml").unwrap_err();
    assert!(err.to_string().contains("/nonexistent/pen.toml"), "{err}");
}

/// The robot driven forward for `seconds` from the pen's south-west quarter, in `pen`.
fn forward_distance(pen: Pen, seconds: f64) -> (f64, [f64; 3]) {
    let config = SimConfig::ideal(0).starting_at(Pose2::new(0.4, 1.0, 0.0));
    let mut bot = SimCritterbot::new(pen, CritterbotModel::critterbot(), config).unwrap();
    let mut obs = bot.observe().unwrap();
    for _ in 0..(seconds * 10.0) as usize {
        obs = bot.step(&Command::Discrete(0)).unwrap();
    }
    let speeds = [obs.values[37], obs.values[38], obs.values[39]];
    (bot.pose().x - 0.4, speeds)
}

#[test]
fn floor_regions_change_traction_and_lifted_wheels_spin_in_the_air() {
    let region = |surface: &str| {
        pen_with(|s| {
            s.replacen(
                "surface = \"wood\"\n",
                &format!(
                    "surface = \"wood\"\n[[floor.region]]\nsurface = \"{surface}\"\nmin = [0.0, 0.0]\nmax = [1.2, 2.0]\n"
                ),
                1,
            )
        })
        .unwrap()
    };
    let pen = region("carpet");
    assert_eq!(
        pen.surface_index_at(0.5, 0.5),
        pen.surface_index("carpet").unwrap()
    );
    assert_eq!(
        pen.surface_index_at(1.5, 0.5),
        pen.surface_index("wood").unwrap()
    );
    let (wood, _) = forward_distance(Pen::rlai(), 2.0);
    let (carpet, _) = forward_distance(pen, 2.0);
    println!("2 s forward: {wood:.3} m on wood, {carpet:.3} m on carpet");
    assert!(wood > 0.45, "{wood}");
    assert!(carpet < 0.97 * wood, "carpet {carpet} vs wood {wood}");
    // Lifted: the wheels spin at about their free speed and the body does not move.
    let (lifted, speeds) = forward_distance(region("lifted"), 2.0);
    assert!(lifted.abs() < 1e-6, "{lifted}");
    assert!(speeds[2] > 0.25 && speeds[1] < -0.25, "{speeds:?}");
    // And swapping the whole floor at run time.
    let mut bot =
        SimCritterbot::in_rlai_pen(SimConfig::ideal(0).starting_at(Pose2::new(0.4, 1.0, 0.0)))
            .unwrap();
    bot.world_mut().set_floor(Some("lifted")).unwrap();
    for _ in 0..10 {
        bot.step(&Command::Discrete(0)).unwrap();
    }
    assert!((bot.pose().x - 0.4).abs() < 1e-6);
    let err = bot.world_mut().set_floor(Some("ice")).unwrap_err();
    assert!(err.to_string().contains("carpet, lifted, wood"), "{err}");
    bot.world_mut().set_floor(None).unwrap();
    for _ in 0..10 {
        bot.step(&Command::Discrete(0)).unwrap();
    }
    assert!(bot.pose().x - 0.4 > 0.15);
}

#[test]
fn scripted_switches_turn_the_lamp_and_room_light_off() {
    let pen = pen_with(|s| {
        s.replacen(
            "on = true\n",
            "on = true\n[[lamp.switch]]\nat = 1.0\non = false\n",
            1,
        )
        .replacen(
            "infrared = 15.0\n",
            "infrared = 15.0\n[[room.switch]]\nat = 2.0\nlight = 5.0\n",
            1,
        )
    })
    .unwrap();
    let config = SimConfig::ideal(0).starting_at(Pose2::new(0.5, 0.55, std::f64::consts::PI));
    let mut bot = SimCritterbot::new(pen, CritterbotModel::critterbot(), config).unwrap();
    let stop = Command::Discrete(6);
    let light0 = |o: &horde_twin::robot::Observation| o.values[10];
    let lit = light0(&bot.step(&stop).unwrap());
    for _ in 0..10 {
        bot.step(&stop).unwrap();
    }
    let dark = light0(&bot.step(&stop).unwrap());
    assert!(!bot.world().lamp_on(0));
    for _ in 0..10 {
        bot.step(&stop).unwrap();
    }
    let night = light0(&bot.step(&stop).unwrap());
    println!("Light0 facing the lamp: {lit} lit, {dark} off, {night} with the room light off");
    assert!(
        lit > 400.0 && dark == 40.0 && night == 5.0,
        "{lit} {dark} {night}"
    );
}
