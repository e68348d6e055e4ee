//! The prediction experiments of thesis §6.1 and §6.2 (terminations, time to obstacle and to
//! stop, bump imminence), each through the `horde` binary on its
//! `-ci` scenario, with its qualitative result checked on the run just made from the numbers the
//! scenario's `[[measures]]` wrote into `summary.json`.

mod common;

use std::path::{Path, PathBuf};

use serde_json::Value;

use common::{code, horde, output_text, read_summary, root, stderr, stdout};

/// Runs `args`, asserts exit code 0 and returns the summary of `out`.
fn run(args: &[&str], out: &Path) -> Value {
    let o = horde(args);
    println!("{}", stdout(&o));
    assert_eq!(code(&o), 0, "{}", output_text(&o));
    read_summary(out)
}

/// Runs `scenarios/NAME.toml` into the directory `NAME` of a new temporary directory: that
/// directory (the run lasts as long as it), the run's directory and its summary.
fn run_ci(name: &str) -> (tempfile::TempDir, PathBuf, Value) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join(name);
    let scenario = format!("scenarios/{name}.toml");
    let summary = run(&["run", &scenario, "--out", out.to_str().unwrap()], &out);
    (tmp, out, summary)
}

/// [`run_ci`], and the measures `section` of its summary, printed.
fn run_ci_measures(name: &str, section: &str) -> (tempfile::TempDir, PathBuf, Value) {
    let (tmp, out, summary) = run_ci(name);
    let measures = summary[section].clone();
    println!("{}", serde_json::to_string_pretty(&measures).unwrap());
    (tmp, out, measures)
}

fn number(v: &Value, path: &str) -> f64 {
    let mut at = v;
    for key in path.split('.') {
        at = &at[key];
    }
    at.as_f64()
        .unwrap_or_else(|| panic!("`{path}` is not a number: {at}"))
}

/// The demons of the terminations experiment, as its measures name them.
const TERMINATION_DEMONS: [&str; 6] = [
    "power",
    "side_wall",
    "corner_light0",
    "corner_light1",
    "corner_light2",
    "corner_light3",
];

/// Thesis §6.1 on a recorded wall-following run, learned again from its log by the replay
/// robot: the power until Light3 saturates, the imminence of the side wall and the corner
/// lights. The thesis's demons explained 88 % of the power's variance and had NMSE 23 % (side
/// wall) and 6–11 % (corner lights) after 3 h 20 min; after 20 minutes each must explain at
/// least half of its target's variance in the second half of the run, and the power prediction
/// must fall during saturation, as the target does (Fig. 6.1: "it falls all the way to zero during
/// Light3 saturation"). The replay must learn exactly what the live run learned.
#[test]
fn terminations_ci_learns_the_three_questions_from_a_recorded_log() {
    let (tmp, live, live_summary) = run_ci("terminations-ci");
    let replayed = tmp.path().join("replayed");
    let log = live.join("log.csv");
    let summary = run(
        &[
            "replay",
            log.to_str().unwrap(),
            "--scenario",
            "scenarios/terminations-ci.toml",
            "--out",
            replayed.to_str().unwrap(),
        ],
        &replayed,
    );
    assert!(
        summary["robot"].as_str().unwrap().starts_with("replay"),
        "{}",
        summary["robot"]
    );
    let t = &summary["terminations"];
    println!("{}", serde_json::to_string_pretty(t).unwrap());
    // The replay learns exactly what the live run learned.
    assert_eq!(t, &live_summary["terminations"]);
    for part in TERMINATION_DEMONS {
        assert!(number(t, &format!("{part}.ticks")) > 1000.0, "{part}");
        assert!(
            replayed
                .join(format!("terminations-{}.png", part))
                .is_file()
        );
    }
    for part in TERMINATION_DEMONS {
        let nmse = number(t, &format!("{part}.nmse_second_half"));
        assert!(nmse <= 0.5, "{part}: NMSE {nmse} in the second half");
    }
    let during = number(t, "power_at_saturation.prediction_when");
    let outside = number(t, "power_at_saturation.prediction_versus");
    assert!(
        during < 0.5 * outside,
        "power prediction {during} while Light3 saturates, {outside} otherwise"
    );
}

/// Thesis §6.2.1, Fig. 6.5: the time-to-stop prediction, learned off-policy by GQ(λ), re-adapts
/// after each change of floor (carpet → in the air → wood). Measured on visits to a region of
/// high wheel speed while stopping: after each change the prediction's error early in the new
/// floor's segment (its first 10 % of visits) is at least 1.5 times its error late in it (the
/// last 10 %), and from one floor to the next the late prediction moved, in the right direction,
/// at least half as far as the true time to stop did. (With the thesis's λ = 0.1 and a coarse
/// tiling the twin's prediction settles about 20–30 % below the true time on carpet and wood,
/// so its level is printed, not checked.)
#[test]
fn time_to_stop_ci_readapts_after_each_change_of_floor() {
    let (_tmp, out, t) = run_ci_measures("time-to-stop-ci", "time_to_stop");
    let segments = t["segments"].as_array().unwrap();
    assert_eq!(segments.len(), 3);
    for s in segments {
        assert!(number(s, "ticks") >= 20.0, "{s}");
    }
    // The floors really differ: the true time to stop changes by at least 20 % at each change.
    for w in segments.windows(2) {
        let (a, b) = (number(&w[0], "return_late"), number(&w[1], "return_late"));
        assert!(
            (b - a).abs() >= 0.2 * a.min(b),
            "time to stop {a} then {b} steps"
        );
    }
    let early_over_late = number(&t, "min_early_over_late_error");
    let adaptation = number(&t, "min_adaptation");
    println!(
        "worst late level error {:.2}, adaptation {adaptation:.2}, early/late error \
         {early_over_late:.2}",
        number(&t, "worst_late_level_error")
    );
    assert!(
        early_over_late >= 1.5,
        "early / late error {early_over_late}"
    );
    assert!(adaptation >= 0.5, "adaptation {adaptation}");
    assert!(out.join("time_to_stop.png").is_file());
}

/// Thesis §6.2.1, Fig. 6.4: a GQ(λ) demon, π = always forward, predicts the time until the
/// front IR sees the wall while a scripted behaviour drives at it and backs off. The whole
/// scenario is short (10 simulated minutes), so CI runs it as it is: in the second half the
/// prediction must explain at least 75 % of the variance of the time to the wall on the forward
/// ticks, and it must be shorter near the wall than in the middle of the pen, as the time is.
#[test]
fn time_to_obstacle_prediction_tracks_the_time_to_the_wall() {
    let (_tmp, out, t) = run_ci_measures("time-to-obstacle", "time_to_obstacle");
    let second_half = number(&t, "all.nmse_second_half");
    assert!(second_half <= 0.25, "NMSE in the second half {second_half}");
    let (near, middle) = (
        number(&t, "near.mean_prediction"),
        number(&t, "middle.mean_prediction"),
    );
    assert!(
        number(&t, "near.mean_return") < number(&t, "middle.mean_return"),
        "the returns themselves are shorter near the wall"
    );
    assert!(
        near < middle,
        "mean prediction near the wall {near}, in the middle {middle}"
    );
    assert!(out.join("time_to_obstacle-all.png").is_file());
}

/// Thesis §6.2.2, Figs. 6.6–6.7: the bump-imminence prediction of the simulated Create is high
/// when the wall is close ahead and low when it is far: its mean prediction within 0.3 m of the
/// wall (the simulator's ground truth, from the robot's centre) exceeds its mean more than 0.8 m
/// from it by at least half of what the true returns' means differ by, and the same for the
/// demon of both bumpers.
#[test]
fn bump_prediction_rises_near_the_wall_and_falls_away_from_it() {
    let (_tmp, out, b) = run_ci_measures("create-bump-ci", "bump_imminence");
    for part in ["bump", "both"] {
        assert!(number(&b, &format!("{part}.ticks_when")) >= 50.0);
        assert!(number(&b, &format!("{part}.ticks_versus")) >= 50.0);
        let near = number(&b, &format!("{part}.prediction_when"));
        let far = number(&b, &format!("{part}.prediction_versus"));
        let truth = number(&b, &format!("{part}.return_when"))
            - number(&b, &format!("{part}.return_versus"));
        assert!(truth > 0.1, "{part}: the returns differ by {truth} only");
        assert!(
            near - far >= 0.5 * truth,
            "{part}: mean prediction {near} near the wall, {far} far from it (returns differ \
             by {truth})"
        );
        assert!(out.join(format!("bump_imminence-{part}.png")).is_file());
    }
}

/// A mistake in `[[measures]]` or in the checks on them is refused with exit code 2, the
/// position of the offending value and what is allowed, and nothing is written.
#[test]
fn bad_measures_are_refused_with_file_line_col() {
    let base = std::fs::read_to_string(root().join("scenarios/time-to-stop-ci.toml")).unwrap();
    let measure = "[[measures]]\nname = \"time_to_stop\"\nkind = \"segments\"\ndemon = \"time-to-stop\"\nwhen = \"action.stop && abs(MotorSpeed0) > 0.12\"\nearly = 0.1\n";
    assert!(
        base.contains(measure),
        "the CI scenario's measure as the cases expect it"
    );
    let cases: [(&str, &str, &str); 7] = [
        (
            "kind = \"segments\"",
            "kind = \"median\"",
            "allowed: `nmse`, `condition`, `segments`",
        ),
        (
            "demon = \"time-to-stop\"\nwhen",
            "demon = \"nobody\"\nwhen",
            "names no demon",
        ),
        (
            "abs(MotorSpeed0) > 0.12\"",
            "abs(MotorSpeed9) > 0.12\"",
            "MotorSpeed9",
        ),
        ("early = 0.1", "early = 0.9", "(0, 0.5]"),
        (
            "name = \"time_to_stop\"",
            "name = \"Time-To-Stop\"",
            "lower-case",
        ),
        (
            "name = \"time_to_stop\"",
            "name = \"checks\"",
            "clashes with a key of summary.json",
        ),
        (
            "\"time_to_stop.min_adaptation\" = 0.5",
            "\"time_to_stop.adaptation\" = 0.5",
            "allowed: worst_late_level_error, min_adaptation",
        ),
    ];
    let tmp = tempfile::tempdir().unwrap();
    for (k, (from, to, message)) in cases.iter().enumerate() {
        let scenario = base.replacen(from, to, 1);
        assert_ne!(scenario, base, "case {k}");
        let file = tmp.path().join(format!("bad-{k}.toml"));
        std::fs::write(&file, &scenario).unwrap();
        let out = tmp.path().join(format!("out-{k}"));
        let o = common::run_into(&file, &out);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        // The line of the changed value: the first that differs from the base's.
        let line = scenario
            .lines()
            .zip(base.lines())
            .position(|(a, b)| a != b)
            .unwrap()
            + 1;
        assert!(
            err.contains(&format!("bad-{k}.toml:{line}:")),
            "case {k}: line {line} in {err}"
        );
        assert!(err.contains(message), "case {k}: {err}");
        assert!(!out.exists(), "case {k}: nothing is written");
    }
    // A ground-truth variable needs a simulated robot.
    let replay = std::fs::read_to_string(root().join("scenarios/replay-demo.toml")).unwrap()
        + "\n[[measures]]\nname = \"near\"\nkind = \"condition\"\ndemon = \"power\"\nwhen = \"truth.wall_ahead < 0.3\"\nversus = \"Bump >= 1\"\n";
    let csv = root().join("scenarios/data/replay-demo.csv");
    let file = tmp.path().join("bad-replay.toml");
    std::fs::write(
        &file,
        replay.replace(
            "\"data/replay-demo.csv\"",
            &format!("{:?}", csv.to_str().unwrap()),
        ),
    )
    .unwrap();
    let o = horde(&["check", file.to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("needs a simulated robot"), "{err}");
}
