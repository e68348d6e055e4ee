//! Scenarios through the library: each kind of invalid value is reported at its own position with
//! what is allowed; a user's own CSV replays with an inferred legend and pass-through features;
//! NaN readings and off-policy demons without μ are reported; scripted events, predictive
//! features and compositional demons run; the offline evaluation of a run directory gives the
//! run's numbers exactly.

mod common;

use std::path::{Path, PathBuf};

use common::root;
use horde_twin::scenario::{
    self, LegendSource, NoProgress, Overrides, RunError, RunOptions, Scenario, ScenarioError,
    report,
};

fn demo_log() -> PathBuf {
    root().join("scenarios/data/replay-demo.csv")
}

/// A replay scenario over the demo log: `top` holds top-level keys, `body` the tables.
fn text(top: &str, body: &str) -> String {
    format!(
        "{top}\n[robot]\nkind = \"replay\"\nlog = {:?}\n\n{body}",
        demo_log().to_str().unwrap()
    )
}

const FEATURES: &str = r#"
[features]
groups = [{ inputs = ["Light0"], intervals = 8, tilings = 4 }, { inputs = ["IRDistance0", "MotorSpeed0"], intervals = 4, tilings = 4 }]
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    scenario::parse_str(text, "t.toml", Path::new("."), &Overrides::default())
}

/// Asserts that `text` fails at the first occurrence of `needle` (after `after`, when given),
/// with a message containing every one of `says`.
fn fails_at(text: &str, needle: &str, says: &[&str]) {
    let err = parse(text)
        .expect_err("the scenario is invalid")
        .to_string();
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` in the text"));
    let line = text[..at].matches('\n').count() + 1;
    let col = text[..at].rsplit('\n').next().unwrap().chars().count() + 1;
    let prefix = format!("t.toml:{line}:{col}: ");
    assert!(err.starts_with(&prefix), "expected `{prefix}…`, got: {err}");
    for s in says {
        assert!(err.contains(s), "`{s}` in: {err}");
    }
}

fn demon(body: &str) -> String {
    text("", &format!("{FEATURES}\n[[demons]]\n{body}\n"))
}

#[test]
fn every_semantic_error_points_at_its_value() {
    fails_at(
        &demon("name = \"d\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.9\nlambda = 1.2"),
        "1.2",
        &["`lambda` = 1.2", "[0, 1]"],
    );
    fails_at(
        &demon("name = \"d\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.9\nalpha_h = -1.0"),
        "-1.0",
        &["`alpha_h`", "≥ 0"],
    );
    fails_at(
        &demon("name = \"d\"\ncumulant = { feature = 9999 }\ngamma = 0.9"),
        "9999",
        &["feature 9999 does not exist", "0 to"],
    );
    fails_at(
        &demon("name = \"d\"\ncumulant = { expression = \"Light0 + * 2\" }\ngamma = 0.9"),
        "* 2",
        &["invalid expression"],
    );
    fails_at(
        &demon(
            "name = \"d\"\ncumulant = { channel = \"Light0\" }\ntermination = { event = { when = \"Bump >= 1\", otherwise = 1.01 } }",
        ),
        "1.01",
        &["`otherwise` = 1.01", "[0, 1]"],
    );
    fails_at(
        &demon("name = \"d\"\ncumulant = { prediction = \"later\" }\ngamma = 0.5"),
        "\"later\"",
        &["no demon `later` is declared before this one"],
    );
    fails_at(
        &demon(
            "name = \"d\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.5\npolicy = { constant = \"fly\" }\nlearner = \"gtd\"",
        ),
        "\"fly\"",
        &["unknown action `fly`", "forward, backward, stop"],
    );
    fails_at(
        &demon(
            "name = \"d\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.5\npolicy = { constant = \"stop\" }\nlearner = \"td\"",
        ),
        "\"td\"",
        &["learner `td` is on-policy only", "gtd"],
    );
    fails_at(
        &demon("name = \"d\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.5\nlearner = \"tdd\""),
        "\"tdd\"",
        &["unknown variant `tdd`", "td"],
    );
    fails_at(
        &demon(
            "name = \"d\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.5\npolicy = { gibbs = { parameters = 100000 } }\nlearner = \"gtd\"",
        ),
        "100000",
        &["a Gibbs policy has 1 to"],
    );
    fails_at(
        &demon("name = \"two words\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.5"),
        "\"two words\"",
        &["no whitespace"],
    );
}

#[test]
fn a_mistyped_name_suggests_the_nearest_valid_one() {
    // A key of a table (serde's list of keys is kept).
    fails_at(
        &demon("name = \"d\"\ncumulant = { channel = \"Light0\" }\ngama = 0.9"),
        "gama",
        &[
            "unknown field `gama`",
            "expected one of",
            "did you mean `gamma`?",
        ],
    );
    // A value of a closed set.
    fails_at(
        &demon(
            "name = \"d\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.5\nlearner = \"gtdd\"",
        ),
        "\"gtdd\"",
        &["unknown variant `gtdd`", "did you mean `gtd`?"],
    );
    // A kind of a table.
    fails_at(
        &text(
            "",
            &format!("{FEATURES}\n[[generate]]\nkind = \"every_sensors\"\ngammas = [0.5]\n"),
        ),
        "\"every_sensors\"",
        &[
            "unknown generator `every_sensors`",
            "did you mean `every_sensor`?",
        ],
    );
    // Nothing near: no suggestion.
    let err = parse(&demon(
        "name = \"d\"\ncumulant = { channel = \"Light0\" }\nzzzz = 0.9",
    ))
    .expect_err("an unknown key")
    .to_string();
    assert!(err.contains("unknown field `zzzz`"), "{err}");
    assert!(!err.contains("did you mean"), "{err}");
}

#[test]
fn a_key_of_another_kind_names_the_kinds_that_take_it() {
    fails_at(
        &text(
            "",
            &format!(
                "{FEATURES}\n[[generate]]\nkind = \"every_sensor\"\ngammas = [0.5]\nseed = 3\n"
            ),
        ),
        "3\n",
        &[
            "`seed` does not apply to generator `every_sensor` (it takes `channels`)",
            "`seed` applies only to `kind = \"random_features\"` or `\"gibbs_policies\"`",
        ],
    );
    fails_at(
        &text("", &format!("{FEATURES}\n[[demons]]\nname = \"d\"\ncumulant = {{ constant = 1.0 }}\ngamma = 0.5\n"))
            .replace("kind = \"replay\"", "kind = \"replay\"\nport = \"/dev/ttyUSB0\""),
        "\"/dev/ttyUSB0\"",
        &["`port` does not apply to robot `replay`", "`kind = \"create-serial\"`"],
    );
    fails_at(
        &text(
            "",
            &format!(
                "{FEATURES}\n[[demons]]\nname = \"d\"\ncumulant = {{ constant = 1.0 }}\ngamma = 0.5\n\n[[events]]\ntick = 1\nevent = \"negate_weights\"\nfloor = \"wood\"\n"
            ),
        ),
        "\"wood\"",
        &["`floor` applies only to `event = \"change_floor\"`"],
    );
}

#[test]
fn robot_behaviour_features_and_events_are_checked_too() {
    fails_at(
        &text(
            "",
            &format!("{FEATURES}\n[[demons]]\nname = \"d\"\ncumulant = {{ constant = 1.0 }}\ngamma = 0.5\n")
                .replace("", ""),
        )
        .replace("kind = \"replay\"", "kind = \"roomba\""),
        "\"roomba\"",
        &["unknown robot kind `roomba`", "`critterbot`, `create`", "`replay`"],
    );
    let ok_demon = "\n[[demons]]\nname = \"d\"\ncumulant = { constant = 1.0 }\ngamma = 0.5\n";
    fails_at(
        &text(
            "",
            &format!("[behaviour]\nkind = \"random\"\n{FEATURES}{ok_demon}"),
        ),
        "\"random\"",
        &["cannot drive a replay robot", "recorded"],
    );
    fails_at(
        &text(
            "",
            &format!("[behaviour]\nkind = \"constant\"\npersistence = 0.5\n{FEATURES}{ok_demon}"),
        ),
        "0.5\n",
        &[
            "`persistence` does not apply to behaviour `constant`",
            "`action`",
        ],
    );
    fails_at(
        &text(
            "",
            &format!("{FEATURES}{ok_demon}\n[[events]]\ntick = 10\nevent = \"lamp_off\"\n"),
        ),
        "\"lamp_off\"",
        &["needs a simulated robot", "negate_weights"],
    );
    fails_at(
        &text(
            "",
            &format!(
                "{FEATURES}{ok_demon}\n[[events]]\ntick = 1000000\nevent = \"negate_weights\"\n"
            ),
        ),
        "1000000",
        &["past the end of the run"],
    );
    fails_at(
        &text(
            "",
            &format!("{FEATURES}{ok_demon}\n[[events]]\ntick = 1\nevent = \"explode\"\n"),
        ),
        "\"explode\"",
        &["unknown event `explode`", "negate_weights"],
    );
    fails_at(
        &text(
            "",
            &format!("[features]\npreset = \"critterbot-nexting\"\n{ok_demon}"),
        ),
        "\"critterbot-nexting\"",
        &["reads channel `IRDistance2`, which this robot does not have"],
    );
    fails_at(
        &text("", &format!("[features]\npreset = \"mystery\"\n{ok_demon}")),
        "\"mystery\"",
        &["unknown feature preset `mystery`", "critterbot-nexting"],
    );
    fails_at(
        &text(
            "",
            &format!(
                "[features]\ngroups = [{{ inputs = [\"Light0\"], intervals = 0, tilings = 4 }}]\n{ok_demon}"
            ),
        ),
        "0, tilings",
        &["`intervals` = 0", "≥ 1"],
    );
    fails_at(
        &text("seed = -3", &format!("{FEATURES}{ok_demon}")),
        "-3",
        &["`seed` = -3 is negative"],
    );
    fails_at(
        &text("control_period = 0.5", &format!("{FEATURES}{ok_demon}")),
        "0.5",
        &["does not match the log, whose rows are 0.1 s apart"],
    );
    fails_at(
        &text(
            "",
            &format!("{FEATURES}\n[[generate]]\nkind = \"every_sensor\"\ngammas = [0.5, 2.0]\n"),
        ),
        "2.0",
        &["`gammas` = 2", "[0, 1]"],
    );
    fails_at(
        &text(
            "",
            &format!(
                "{FEATURES}\n[[generate]]\nkind = \"every_sensor\"\ngammas = [0.5]\ncount = 3\n"
            ),
        ),
        "3\n",
        &["`count` does not apply to generator `every_sensor`"],
    );
    fails_at(
        &text(
            "",
            &format!("{FEATURES}\n[[generate]]\nkind = \"everything\"\ngammas = [0.5]\n"),
        ),
        "\"everything\"",
        &[
            "unknown generator",
            "every_sensor",
            "random_features",
            "every_policy",
        ],
    );
}

#[test]
fn a_simulated_robot_validates_the_rest_against_its_legend() {
    let sim = |body: &str| {
        format!(
            "length = {{ ticks = 100 }}\n[robot]\nkind = \"critterbot\"\n[behaviour]\nkind = \"random\"\npersistence = 0.5\n[features]\npreset = \"critterbot-nexting\"\n{body}"
        )
    };
    // A channel the Critterbot does not have is found before the simulator is asked for.
    fails_at(
        &sim("[[demons]]\nname = \"d\"\ncumulant = { channel = \"Bump\" }\ngamma = 0.5\n"),
        "\"Bump\"",
        &["unknown channel `Bump`", "Light3"],
    );
    fails_at(
        &sim("[[demons]]\nname = \"d\"\ncumulant = { channel = \"Light3\" }\ngamma = 0.5\n")
            .replace(
                "kind = \"critterbot\"",
                "kind = \"critterbot\"\nlog = \"x.csv\"",
            ),
        "\"x.csv\"",
        &["`log` applies only to `kind = \"replay\"`"],
    );
    fails_at(
        &sim("[[demons]]\nname = \"d\"\ncumulant = { channel = \"Light3\" }\ngamma = 0.5\n")
            .replace("kind = \"random\"", "kind = \"greedy\"")
            .replace("persistence = 0.5\n", ""),
        "\"greedy\"",
        &["behaviour `greedy` needs `demon`"],
    );
}

#[test]
fn behaviour_kinds_and_their_keys_come_from_the_registry() {
    let sim = |behaviour: &str| {
        format!(
            "length = {{ ticks = 100 }}\n[robot]\nkind = \"critterbot\"\n[behaviour]\n{behaviour}\n[features]\npreset = \"critterbot-nexting\"\n[[demons]]\nname = \"d\"\ncumulant = {{ channel = \"Light3\" }}\ngamma = 0.5\n"
        )
    };
    // A misspelt kind: every registered kind is listed, with the nearest.
    fails_at(
        &sim("kind = \"randon\""),
        "\"randon\"",
        &[
            "unknown behaviour kind `randon`",
            "`wall_follower`",
            "`ude_adaptive`",
            "did you mean `random`?",
        ],
    );
    // A key of another kind names the kinds that take it.
    fails_at(
        &sim("kind = \"random\"\nepsilon = 0.1"),
        "0.1",
        &[
            "`epsilon` does not apply to behaviour `random`",
            "\"wall_follower\"",
            "\"greedy\"",
        ],
    );
    // A key no kind takes is refused by the kind's own keys, with the nearest.
    fails_at(
        &sim("kind = \"random\"\npersistance = 0.5"),
        "persistance",
        &["persistance", "persistence"],
    );
    // A kind's keys are validated against the robot: an action the Critterbot does not have.
    fails_at(
        &sim("kind = \"constant\"\naction = \"jump\""),
        "\"jump\"",
        &["unknown action `jump`", "forward"],
    );
    // A demon named by the behaviour resolves against the scenario's demons.
    fails_at(
        &sim("kind = \"greedy\"\ndemon = \"d\""),
        "\"d\"\n",
        &["demon `d` is not a control demon"],
    );
}

fn run(s: &Scenario, out: &Path) -> Result<scenario::RunOutcome, RunError> {
    scenario::run(
        s,
        &RunOptions {
            out: out.to_owned(),
            realtime: false,
        },
        &mut NoProgress,
    )
}

#[test]
fn a_users_own_csv_replays_with_an_inferred_legend_and_pass_through_features() {
    let tmp = tempfile::tempdir().unwrap();
    // Two binary feature columns of the user's own, a target that they announce one row ahead
    // (row k's target is 2·f0 + f1 of row k − 1), no actions.
    let mut csv = String::from("t,f0,f1,target\n");
    let mut target = 0.0;
    for k in 0..400 {
        let f0 = u8::from(k % 10 < 5);
        let f1 = u8::from(k % 4 == 0);
        csv += &format!("{},{f0},{f1},{target}\n", k as f64 * 0.05);
        target = 2.0 * f64::from(f0) + f64::from(f1);
    }
    std::fs::write(tmp.path().join("mine.csv"), csv).unwrap();
    let toml = r#"
[robot]
kind = "replay"
log = "mine.csv"
time_column = "t"

[features]
pass_through = [{ channels = ["f0", "f1"], kind = "binary" }]

[[demons]]
name = "next-target"
cumulant = { channel = "target" }
gamma = 0.0
alpha = 0.5
lambda = 0.0
"#;
    let s = scenario::parse_str(toml, "mine.toml", tmp.path(), &Overrides::default()).unwrap();
    let replay = s.replay().unwrap();
    assert_eq!(replay.legend_source, LegendSource::Inferred);
    let target = s.legend.channel("target").unwrap();
    assert_eq!(
        (target.min, target.max),
        (0.0, 3.0),
        "the range is the readings'"
    );
    assert_eq!(s.control_period, 0.05);
    assert_eq!(s.actions.names(), ["none"]);
    assert_eq!(s.ticks, 399);
    let outcome = run(&s, &tmp.path().join("out")).unwrap();
    let last = outcome.summary.checkpoints.last().unwrap();
    // The next target is a linear function of the features: learnt almost exactly.
    assert!(last.median_nmse.unwrap() < 0.01, "{last:?}");

    // Off-policy demons need the behaviour's probabilities, which this log lacks.
    let off = toml.replace(
        "alpha = 0.5",
        "alpha = 0.5\npolicy = { constant = \"none\" }\nlearner = \"gtd\"",
    );
    let err = scenario::parse_str(&off, "mine.toml", tmp.path(), &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("no `mu` column"), "{err}");
}

#[test]
fn a_nan_reading_stops_the_run_at_its_line_only_when_it_is_read() {
    let tmp = tempfile::tempdir().unwrap();
    let mut csv = String::from("time,a,unused,b\n");
    for k in 0..20 {
        let a = if k == 7 {
            "NaN".to_owned()
        } else {
            format!("{}", k % 3)
        };
        let unused = if k == 3 { "" } else { "1" };
        csv += &format!("{},{a},{unused},{}\n", k as f64 * 0.1, k % 2);
    }
    std::fs::write(tmp.path().join("nan.csv"), &csv).unwrap();
    let toml = |channel: &str| {
        format!(
            "[robot]\nkind = \"replay\"\nlog = \"nan.csv\"\n[features]\ngroups = [{{ inputs = [\"{channel}\"], intervals = 4, tilings = 1 }}]\n[[demons]]\nname = \"d\"\ncumulant = {{ constant = 1.0 }}\ngamma = 0.5\n"
        )
    };
    let parse = |channel: &str| {
        scenario::parse_str(
            &toml(channel),
            "nan.toml",
            tmp.path(),
            &Overrides::default(),
        )
        .unwrap()
    };
    // Row 7 is on line 9 (the header is line 1); the empty cell of row 3 is a NaN on line 5.
    let s = parse("a");
    assert_eq!(s.replay().unwrap().log.non_finite_count, 2);
    let err = run(&s, &tmp.path().join("a")).unwrap_err().to_string();
    assert!(err.contains("nan.csv line 9"), "{err}");
    assert!(err.contains("channel `a` reads NaN"), "{err}");
    let err = run(&parse("unused"), &tmp.path().join("unused"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("nan.csv line 5") && err.contains("`unused`"),
        "{err}"
    );
    // NaNs in channels that nothing reads do not matter.
    run(&parse("b"), &tmp.path().join("b")).unwrap();
}

/// The demo scenario with extras: a prediction tile-coded into the features, a compositional
/// demon, and every weight negated half way.
fn rich(ticks: u64) -> String {
    text(
        &format!("seed = 5\nlength = {{ ticks = {ticks} }}"),
        r#"
[features]
groups = [
  { inputs = ["Light0"], intervals = 8, tilings = 4 },
  { inputs = ["IRDistance0", "MotorSpeed0"], intervals = 4, tilings = 4 },
  { inputs = ["prediction:light"], intervals = 4, tilings = 2 },
]
prediction_ranges = [{ demon = "light", min = 0.0, max = 1023.0 }]

[[demons]]
name = "light"
cumulant = { channel = "Light0" }
gamma = 0.0

[[demons]]
name = "light-later"
cumulant = { prediction = "light" }
gamma = 0.5

[[demons]]
name = "front-if-stopped"
cumulant = { channel = "IRDistance0" }
gamma = 0.5
policy = { constant = "stop" }
learner = "htd"
alpha_h = 0.01
ude = true

[[events]]
tick = 300
event = "negate_weights"
"#,
    )
}

#[test]
fn predictive_features_compositional_demons_and_events_run_and_replay_exactly() {
    let tmp = tempfile::tempdir().unwrap();
    let s = parse(&rich(600)).unwrap();
    assert_eq!(s.prediction_inputs.len(), 1);
    let out = tmp.path().join("run");
    let outcome = run(&s, &out).unwrap();
    assert_eq!(outcome.summary.demons, 3);
    assert_eq!(outcome.summary.diverged, 0);
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let rows: Vec<Vec<&str>> = log.lines().map(|l| l.split(',').collect()).collect();
    let col = rows[0].iter().position(|h| *h == "pred:light").unwrap();
    // rows[0] is the header, so row r of the log is rows[r + 1].
    let at = |row: usize| rows[row + 1][col].parse::<f64>().unwrap();
    // Row r holds V_r; the weights are negated at the start of tick 300, so V_301 is the first
    // prediction made with them: the light's prediction (hundreds) changes sign.
    assert!(at(300) > 50.0 && at(301) < 0.0, "{} {}", at(300), at(301));

    // A replay of this log reproduces it, predictive features and the event included.
    let overrides = Overrides {
        replay_log: Some(out.join("log.csv")),
        ..Overrides::default()
    };
    let again = scenario::parse_str(&rich(600), "t.toml", Path::new("."), &overrides).unwrap();
    assert!(matches!(
        again.replay().unwrap().legend_source,
        LegendSource::File(_)
    ));
    let out2 = tmp.path().join("again");
    run(&again, &out2).unwrap();
    assert!(
        std::fs::read(out.join("log.csv")).unwrap() == std::fs::read(out2.join("log.csv")).unwrap()
    );
}

#[test]
fn the_evaluation_of_a_run_directory_is_the_runs_own_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let s = parse(&rich(900)).unwrap();
    let out = tmp.path().join("run");
    let outcome = run(&s, &out).unwrap();
    let e = report::evaluate_run_dir(&out).unwrap();
    assert_eq!(e.ticks, 900);
    assert_eq!(e.evaluation.checkpoints, outcome.summary.checkpoints);
    assert_eq!(e.truncated_line, None);
}

#[test]
fn parse_reads_a_file_and_names_it_in_messages() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("bad.toml");
    std::fs::write(&path, "seed = \"seven\"\n").unwrap();
    let err = scenario::parse(&path, &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(&format!("{}:1:8: ", path.display())),
        "{err}"
    );
    let err = scenario::parse(&tmp.path().join("none.toml"), &Overrides::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("cannot read scenario"), "{err}");
}

#[test]
fn the_nexting_scenario_is_valid() {
    let path = root().join("scenarios/nexting.toml");
    let s = scenario::parse(&path, &Overrides::default()).unwrap();
    assert_eq!(s.demons.len(), 2160);
}

#[test]
fn a_log_without_robot_json_replays_with_the_scenarios_legend_and_actions() {
    let tmp = tempfile::tempdir().unwrap();
    let copy = tmp.path().join("elsewhere.csv");
    std::fs::copy(demo_log(), &copy).unwrap();
    let root = root();
    let overrides = Overrides {
        replay_log: Some(copy),
        ..Overrides::default()
    };
    let s = scenario::parse(&root.join("scenarios/replay-demo.toml"), &overrides).unwrap();
    let replay = s.replay().unwrap();
    assert_eq!(replay.legend_source, LegendSource::Scenario);
    assert_eq!(s.legend.channel("Light0").unwrap().max, 1023.0);
    assert_eq!(s.actions.names(), ["forward", "backward", "stop"]);
    assert_eq!(s.ticks, 6000);
}

#[test]
fn a_run_without_recorded_predictions_cannot_be_evaluated_from_its_log() {
    let tmp = tempfile::tempdir().unwrap();
    let s = parse(&text(
        "length = { ticks = 50 }",
        &format!(
            "{FEATURES}\n[[demons]]\nname = \"d\"\ncumulant = {{ channel = \"Light0\" }}\ngamma = 0.5\n[record]\npredictions = false\nplots = false\n"
        ),
    ))
    .unwrap();
    let out = tmp.path().join("run");
    run(&s, &out).unwrap();
    let header = std::fs::read_to_string(out.join("log.csv")).unwrap();
    assert!(!header.lines().next().unwrap().contains("pred:"));
    assert!(!out.join("nmse.png").exists());
    let err = report::evaluate_run_dir(&out).unwrap_err().to_string();
    assert!(err.contains("no column `pred:d`"), "{err}");
    assert!(err.contains("predictions = false"), "{err}");
}
