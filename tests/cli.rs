//! The `horde` binary, run as a user runs it: exit codes (0 ok, 1 a declared check failed,
//! 2 bad input), `file:line:col` messages for broken scenarios with nothing written, and the
//! files a run leaves behind.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{
    code, horde, horde_in, one_demon, output_text, pen_file_scenario, read_summary, root, run_into,
    stderr, stdout,
};

/// One run of the replay demo, shared by the tests of this file.
fn demo_run() -> &'static Path {
    static RUN: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, out) = RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("demo");
        let o = run_into("scenarios/replay-demo.toml", &out);
        assert_eq!(code(&o), 0, "{}", output_text(&o));
        (dir, out)
    });
    out
}

/// Each file of `scenarios/broken/`, the key its message must name, and what it must say.
const BROKEN: [(&str, &str, &str); 9] = [
    ("unknown-key.toml", "gama", "expected one of"),
    (
        "world-unknown-floor.toml",
        "floor",
        "allowed: carpet, lifted, wood",
    ),
    ("trace-max-on-td.toml", "trace_max", "`greedy_gq`"),
    ("gamma-out-of-range.toml", "gamma", "[0, 1]"),
    (
        "replay-world-event.toml",
        "lamp_off",
        "needs a simulated robot",
    ),
    ("unknown-channel.toml", "Light7", "channels are"),
    ("negative-alpha.toml", "alpha", "> 0"),
    ("missing-log.toml", "no-such-log.csv", "No such file"),
    ("malformed.toml", "table", "expected `]`"),
];

#[test]
fn broken_scenarios_exit_2_with_file_line_col_and_write_nothing() {
    let mut files: Vec<String> = std::fs::read_dir(root().join("scenarios/broken"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".toml"))
        .collect();
    files.sort();
    let mut listed: Vec<String> = BROKEN.iter().map(|b| b.0.to_owned()).collect();
    listed.sort();
    assert_eq!(files, listed, "every broken scenario is tested");

    let tmp = tempfile::tempdir().unwrap();
    for (file, key, allowed) in BROKEN {
        let path = format!("scenarios/broken/{file}");
        for command in ["check", "run"] {
            let out = tmp.path().join(format!("{command}-{file}"));
            let mut args = vec![command, path.as_str()];
            let out_arg = out.to_str().unwrap().to_owned();
            if command == "run" {
                args.extend(["--out", out_arg.as_str()]);
            }
            let o = horde(&args);
            let err = stderr(&o);
            assert_eq!(code(&o), 2, "{command} {file}: {err}");
            let prefix = format!("horde: {path}:");
            let rest = err
                .lines()
                .find_map(|l| l.strip_prefix(&prefix))
                .unwrap_or_else(|| panic!("{file}: no `{prefix}LINE:COL:` in {err}"));
            let mut parts = rest.splitn(3, ':');
            let line: usize = parts.next().unwrap().parse().expect("a line number");
            let col: usize = parts.next().unwrap().parse().expect("a column number");
            assert!(line > 1 && col >= 1, "{file}: {rest}");
            assert!(
                rest.contains(key),
                "{file}: the message names `{key}`: {rest}"
            );
            assert!(
                rest.contains(allowed),
                "{file}: the message says `{allowed}`: {rest}"
            );
            assert!(
                !out.exists(),
                "{file}: nothing is written for a broken scenario"
            );
        }
    }
}

#[test]
fn the_positions_point_at_the_offending_values() {
    let o = horde(&["check", "scenarios/broken/gamma-out-of-range.toml"]);
    let err = stderr(&o);
    let text =
        std::fs::read_to_string(root().join("scenarios/broken/gamma-out-of-range.toml")).unwrap();
    let (line, col) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("1.5").map(|c| (i + 1, c + 1)))
        .unwrap();
    assert!(
        err.contains(&format!(":{line}:{col}: `gamma` = 1.5")),
        "{err}"
    );
}

#[test]
fn check_describes_a_valid_scenario() {
    let o = horde(&["check", "scenarios/replay-demo.toml"]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("scenario `replay-demo` is valid: 28 demons (24 generated)"),
        "{out}"
    );
    assert!(out.contains("6000 ticks of 0.1 s"), "{out}");
}

#[test]
fn a_replay_run_writes_its_log_summary_and_metrics() {
    let out = demo_run();
    for file in [
        "log.csv",
        "summary.json",
        "metrics.csv",
        "demons.csv",
        "scenario.toml",
        "robot.json",
        "nmse.png",
        "predictions.png",
    ] {
        assert!(out.join(file).is_file(), "{file} is written");
    }
    let summary = read_summary(out);
    for key in [
        "scenario",
        "seed",
        "ticks",
        "wall_seconds",
        "ticks_per_second",
        "demons",
        "diverged",
        "checkpoints",
    ] {
        assert!(summary.get(key).is_some(), "summary.json has `{key}`");
    }
    assert_eq!(summary["scenario"], "replay-demo");
    assert_eq!(summary["seed"], 7);
    assert_eq!(summary["ticks"], 6000);
    assert_eq!(summary["demons"], 28);
    assert_eq!(summary["diverged"], 0);
    assert_eq!(summary["passed"], true);
    let checkpoints = summary["checkpoints"].as_array().unwrap();
    assert_eq!(checkpoints.len(), 10);
    assert!(
        checkpoints[0].get("median_nmse").is_some() && checkpoints[0].get("mean_nmse").is_some()
    );

    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("time,Light0,Light1,"), "{header}");
    assert!(
        header.contains(",action,mu,pred:light-before-bump,"),
        "{header}"
    );
    assert!(header.contains(",pred:Light0@0.0,"), "{header}");
    assert_eq!(
        log.lines().count(),
        1 + 6001,
        "a header, 6000 ticks and the final observation"
    );
    assert!(
        log.lines().last().unwrap().contains(",,,"),
        "the final row has no action"
    );

    for png in ["nmse.png", "predictions.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{png} is a PNG");
    }

    let metrics = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert!(
        metrics.starts_with("tick,seconds,median_nmse,mean_nmse,"),
        "{metrics}"
    );
    assert_eq!(metrics.lines().count(), 11);
}

/// The replay demo's demons learn: the median demon explains a large share of the variance of
/// its returns by the end, and far more than at the first checkpoint.
///
/// Measured (seed 7, 6000 ticks): the last window's median NMSE is 0.13 (the first window's
/// 0.67). The thesis's nexting demons reached a median NMSE of 0.2 at the end of their run
/// (80 % of the variance explained, §5.4); the toy corridor is simpler than the pen, so we hold
/// the demo to that figure, 0.2, and to at least a halving from the first checkpoint. A demo that
/// stopped learning (e.g. features that no longer see the sensors) fails both.
#[test]
fn learning_on_the_replay_demo_explains_most_of_the_variance() {
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(demo_run().join("summary.json")).unwrap()).unwrap();
    let checkpoints = summary["checkpoints"].as_array().unwrap();
    let median = |k: usize| checkpoints[k]["median_nmse"].as_f64().unwrap();
    let (first, last) = (median(0), median(checkpoints.len() - 1));
    println!("median NMSE: first window {first:.3}, last window {last:.3}");
    assert!(
        last <= 0.2,
        "the median demon explains ≥ 80 % of the variance: NMSE {last}"
    );
    assert!(
        first >= 2.0 * last,
        "learning halves the median NMSE: {first} → {last}"
    );
    let cumulative = checkpoints.last().unwrap()["median_nmse_cumulative"]
        .as_f64()
        .unwrap();
    assert!(cumulative < 0.5, "over the whole run: {cumulative}");
}

#[test]
fn replaying_a_runs_log_reproduces_its_predictions_bit_for_bit() {
    let run = demo_run();
    let tmp = tempfile::tempdir().unwrap();
    let again = tmp.path().join("again");
    let o = horde(&[
        "replay",
        run.join("log.csv").to_str().unwrap(),
        "--scenario",
        "scenarios/replay-demo.toml",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let a = std::fs::read(run.join("log.csv")).unwrap();
    let b = std::fs::read(again.join("log.csv")).unwrap();
    assert!(
        a == b,
        "the replay's log (readings, actions, μ and every prediction) is the run's"
    );
}

#[test]
fn eval_of_a_run_directory_gives_the_runs_numbers() {
    let run = demo_run();
    let o = horde(&["eval", run.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    let summary = read_summary(run);
    let last = summary["checkpoints"].as_array().unwrap().last().unwrap()["median_nmse"]
        .as_f64()
        .unwrap();
    assert!(out.contains(&format!("{last:.4}")), "{out}");
    assert!(out.contains("check median_nmse_at_most"), "{out}");
}

#[test]
fn a_killed_run_is_readable_up_to_its_last_full_row_and_the_cut_is_reported() {
    let run = demo_run();
    let tmp = tempfile::tempdir().unwrap();
    let killed = tmp.path().join("killed");
    std::fs::create_dir(&killed).unwrap();
    for f in ["scenario.toml", "robot.json"] {
        std::fs::copy(run.join(f), killed.join(f)).unwrap();
    }
    // Keep the header and 3000 full rows, then half of the next line.
    let log = std::fs::read_to_string(run.join("log.csv")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let mut cut: String = lines[..3001].iter().map(|l| format!("{l}\n")).collect();
    cut.push_str(&lines[3001][..lines[3001].len() / 2]);
    std::fs::write(killed.join("log.csv"), &cut).unwrap();

    let o = horde(&["eval", killed.to_str().unwrap()]);
    assert!(matches!(code(&o), 0 | 1), "{}", stderr(&o));
    let (out, err) = (stdout(&o), stderr(&o));
    assert!(
        err.contains("log.csv:3002: the last line is cut short"),
        "{err}"
    );
    assert!(
        out.contains("line 3002 is cut short: evaluated the 2999 ticks"),
        "{out}"
    );

    // A replay of the cut log learns from the full rows, and reports the cut too.
    let again = tmp.path().join("again");
    let o = horde(&[
        "replay",
        killed.join("log.csv").to_str().unwrap(),
        "--scenario",
        "scenarios/replay-demo.toml",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert!(matches!(code(&o), 0 | 1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("3002: the last line is cut short"),
        "{}",
        stderr(&o)
    );
    let summary = read_summary(&again);
    assert_eq!(summary["ticks"], 2999);
    // Its rows are the original run's rows, predictions included, up to the cut.
    let replayed = std::fs::read_to_string(again.join("log.csv")).unwrap();
    let replayed: Vec<&str> = replayed.lines().collect();
    assert_eq!(replayed[..3000], lines[..3000]);
}

/// A replay scenario over the demo log: `top` holds the top-level keys, `body` the tables.
fn write_scenario(dir: &Path, name: &str, top: &str, body: &str) -> PathBuf {
    let log = root().join("scenarios/data/replay-demo.csv");
    let text = format!(
        "{top}\n[robot]\nkind = \"replay\"\nlog = {:?}\n\n{body}",
        log.to_str().unwrap()
    );
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A demon whose prediction runs away while staying finite (a step size far too large:
/// α(1 − γ) = 5, so its prediction overshoots by about 4× each tick) is frozen and reported long
/// before it would overflow, and the demon beside it learns as if it were alone.
#[test]
fn a_runaway_prediction_is_reported_as_diverged_and_spares_the_others() {
    let tmp = tempfile::tempdir().unwrap();
    let demons = |wild: bool| {
        let mut body = String::from(
            "[features]\ngroups = [{ inputs = [\"Light0\"], intervals = 8, tilings = 4 }]\n\
             [[demons]]\nname = \"calm\"\ncumulant = { channel = \"Light0\" }\ngamma = 0.9\n\
             lambda = 0.0\n",
        );
        if wild {
            body.push_str(
                "[[demons]]\nname = \"wild\"\ncumulant = { channel = \"Light0\" }\n\
                 gamma = 0.9\nlambda = 0.0\nalpha = 50.0\n",
            );
        }
        body
    };
    let mut logs = Vec::new();
    for wild in [true, false] {
        let name = if wild { "wild.toml" } else { "calm.toml" };
        let path = write_scenario(tmp.path(), name, "length = { ticks = 800 }", &demons(wild));
        let out = tmp.path().join(name.replace(".toml", ""));
        let o = run_into(&path, &out);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        let summary: serde_json::Value = read_summary(&out);
        if wild {
            assert_eq!(summary["diverged"], 1, "{:#}", summary["diverged_demons"]);
            let d = &summary["diverged_demons"][0];
            assert_eq!(d["name"], "wild");
            assert!(d["fault"].as_str().unwrap().contains("ran away"), "{d:#}");
            // Overflow would take about 500 ticks; the bound (1000 × 1023 / 0.1) a few.
            assert!(d["tick"].as_u64().unwrap() < 100, "{d:#}");
        } else {
            assert_eq!(summary["diverged"], 0);
        }
        let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
        let header: Vec<&str> = log.lines().next().unwrap().split(',').collect();
        let calm = header.iter().position(|h| *h == "pred:calm").unwrap();
        let column: Vec<String> = log
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(calm).unwrap().to_owned())
            .collect();
        logs.push(column);
    }
    assert_eq!(logs[0], logs[1], "the calm demon's predictions are its own");
}

#[test]
fn a_failed_check_gives_exit_code_1_and_still_writes_the_reports() {
    let tmp = tempfile::tempdir().unwrap();
    let path = write_scenario(
        tmp.path(),
        "strict.toml",
        "length = { ticks = 500 }",
        r#"
[features]
groups = [{ inputs = ["Light0"], intervals = 8, tilings = 4 }]
[[generate]]
kind = "every_sensor"
gammas = [0.9]
[checks]
median_nmse_at_most = 0.0001
"#,
    );
    let out = tmp.path().join("out");
    let o = run_into(&path, &out);
    assert_eq!(code(&o), 1, "{}", output_text(&o));
    assert!(
        stdout(&o).contains("check median_nmse_at_most"),
        "{}",
        stdout(&o)
    );
    assert!(stdout(&o).contains("FAILED"), "{}", stdout(&o));
    let summary = read_summary(&out);
    assert_eq!(summary["passed"], false);
    assert_eq!(summary["ticks"], 500);
}

#[test]
fn the_same_seed_gives_the_same_log_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    // Seed-dependent demons: random features, and a random Gibbs target policy.
    let path = tmp.path().join("seeded.toml");
    let log = root().join("scenarios/data/replay-demo.csv");
    std::fs::write(
        &path,
        format!(
            r#"seed = 11
length = {{ ticks = 800 }}
[robot]
kind = "replay"
log = {log:?}
[features]
groups = [{{ inputs = ["Light0"], intervals = 8, tilings = 4 }}, {{ inputs = ["IRDistance0", "MotorSpeed0"], intervals = 4, tilings = 4 }}]
[[generate]]
kind = "random_features"
count = 12
gammas = [0.0, 0.9]
[[demons]]
name = "gibbs-light"
cumulant = {{ channel = "Light0" }}
gamma = 0.8
policy = {{ gibbs = {{ parameters = 20 }} }}
learner = "gtd"
alpha_h = 0.01
"#
        ),
    )
    .unwrap();
    let run = |name: &str, seed: &str| {
        let out = tmp.path().join(name);
        let o = horde(&[
            "run",
            path.to_str().unwrap(),
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code(&o), 0, "{}", stderr(&o));
        std::fs::read(out.join("log.csv")).unwrap()
    };
    let a = run("a", "11");
    let b = run("b", "11");
    let c = run("c", "12");
    assert!(a == b, "same scenario, same seed: the same bytes");
    assert!(
        a != c,
        "another seed draws other features and another policy"
    );
    let header = |log: &[u8]| {
        String::from_utf8_lossy(log)
            .lines()
            .next()
            .unwrap()
            .to_owned()
    };
    assert_ne!(
        header(&a),
        header(&c),
        "other random features, other demon names"
    );

    // A replay of the seed-12 run's log takes that run's seed from its run.json.
    let again = tmp.path().join("c-again");
    let o = horde(&[
        "replay",
        tmp.path().join("c/log.csv").to_str().unwrap(),
        "--scenario",
        path.to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(std::fs::read(again.join("log.csv")).unwrap() == c);
    // And the offline evaluation of that run directory finds its demons.
    let o = horde(&["eval", tmp.path().join("c").to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
}

/// A scenario on the simulated Create, random behaviour and one demon, ticking every `period`.
fn create_scenario(dir: &Path, period: &str) -> PathBuf {
    let path = dir.join("create.toml");
    let text = format!(
        "length = {{ ticks = 100 }}\ncontrol_period = {period}\n[robot]\nkind = \"create\"\n\
         [behaviour]\nkind = \"random\"\npersistence = 0.5\n{}",
        one_demon("voltage", "BatteryVoltage")
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_simulated_create_runs_a_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let path = create_scenario(tmp.path(), "0.03");
    let out = tmp.path().join("out");
    let o = run_into(&path, &out);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    assert_eq!(log.lines().count(), 102, "a header and 101 rows");
}

/// A run directory evaluates again (`horde eval`) when its scenario has a `[world]` with a pen
/// file beside the scenario and world events: the pen is found from the scenario's own
/// directory, and the world and its events, which the log already holds, are not replayed.
#[test]
fn eval_of_a_run_with_a_pen_file_and_world_events_replays_its_log() {
    let tmp = tempfile::tempdir().unwrap();
    let path = pen_file_scenario(
        tmp.path(),
        300,
        "[[world.lamp]]\nname = \"lamp\"\nintensity = 300.0\n",
        "[[events]]\ntick = 100\nevent = \"lamp_off\"\n[record]\ncheckpoints = 3\n",
    );
    let out = tmp.path().join("run");
    let o = run_into(&path, &out);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    // Evaluated from a directory where `my-pen.toml` is not.
    let o = horde_in(tmp.path(), &["eval", out.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let summary = read_summary(&out);
    let last = summary["checkpoints"].as_array().unwrap().last().unwrap()["median_nmse"]
        .as_f64()
        .unwrap();
    assert!(stdout(&o).contains(&format!("{last:.4}")), "{}", stdout(&o));
    // (A scenario that is a replay itself still cannot schedule world events:
    // `scenarios/broken/replay-world-event.toml`.)
}

#[test]
fn a_create_period_off_its_15_ms_cycle_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let path = create_scenario(tmp.path(), "0.02");
    let out = tmp.path().join("out");
    let o = run_into(&path, &out);
    assert_eq!(code(&o), 2);
    let err = stderr(&o);
    assert!(
        err.contains("create.toml:2:18: `control_period` = 0.02 s is not allowed"),
        "{err}"
    );
    assert!(err.contains("whole sensor cycles of 0.015 s"), "{err}");
    assert!(!out.exists());
}

/// CI's nexting run (thesis §5.3–5.4, Fig. 5.6): 2160 TD(λ) demons for 10 simulated
/// minutes of wall following on the simulated Critterbot. The scenario's own check requires the
/// median demon to explain at least half of its target's variance at the end (exit 1 if not);
/// the thesis's robot reached 71 % after 30 minutes.
#[test]
fn nexting_ci_learns_on_the_simulated_critterbot() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("nexting-ci");
    let o = run_into("scenarios/nexting-ci.toml", &out);
    println!("{}", stdout(&o));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let summary = read_summary(&out);
    assert_eq!(summary["demons"], 2160);
    assert_eq!(summary["fast_demons"], 2160);
    assert_eq!(summary["diverged"], 0);
    let last = summary["checkpoints"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    let median = last["median_nmse"].as_f64().unwrap();
    let first = summary["checkpoints"][0]["median_nmse"].as_f64().unwrap();
    println!("median NMSE: first window {first:.3}, last window {median:.3}");
    assert!(
        median <= 0.5 && median < first,
        "median NMSE {median} (first window {first})"
    );
}

/// CI's light-seeking run (thesis §6.3 and Fig. 6.8): a Greedy-GQ(λ)
/// control demon learns off-policy from 8000 steps of random behaviour on the simulated
/// Critterbot, then its greedy policy drives eight episodes from the centre facing away from the
/// lamp, and random behaviour drives the same eight. The thesis's policy reached the light and
/// stayed in 8 of 8 runs: here at least 7 of 8 must (the issue's bar), random behaviour at most 3,
/// and the greedy policy must collect clearly more light (twice the mean Light0). The verdicts in
/// `summary.json` must also be those of the recorded trajectories.
#[test]
fn light_seeking_ci_reaches_the_lamp_and_random_behaviour_does_not() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("light-seeking-ci");
    let o = run_into("scenarios/light-seeking-ci.toml", &out);
    println!("{}", stdout(&o));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let summary = read_summary(&out);
    let control = &summary["control"];
    let greedy = control["greedy_successes"].as_u64().unwrap();
    let random = control["behaviour_successes"].as_u64().unwrap();
    println!(
        "greedy policy {greedy} of 8 (thesis: 8 of 8), random behaviour {random} of 8; mean \
         cumulant {} against {}",
        control["greedy_mean_cumulant"], control["behaviour_mean_cumulant"]
    );
    assert!(greedy >= 7, "greedy policy {greedy} of 8: {control}");
    assert!(random <= 3, "{control}");
    let (greedy_light, random_light) = (
        control["greedy_mean_cumulant"].as_f64().unwrap(),
        control["behaviour_mean_cumulant"].as_f64().unwrap(),
    );
    assert!(
        greedy_light >= 2.0 * random_light,
        "mean Light0/1023 {greedy_light} under the greedy policy, {random_light} at random"
    );
    assert_eq!(control["runs"].as_array().unwrap().len(), 16);
    assert_eq!(summary["diverged"], 0);
    // The same verdict from the recorded trajectories: the last quarter of each episode within
    // the radius of the lamp.
    let radius = control["radius"].as_f64().unwrap();
    let text = std::fs::read_to_string(out.join("episodes.csv")).unwrap();
    let mut distances: std::collections::BTreeMap<(String, u64), Vec<f64>> = Default::default();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        distances
            .entry((f[0].to_owned(), f[1].parse().unwrap()))
            .or_default()
            .push(f[7].parse().unwrap());
    }
    let reached = |policy: &str| {
        distances
            .iter()
            .filter(|((p, _), d)| {
                p == policy
                    && d[d.len() - d.len().div_ceil(4)..]
                        .iter()
                        .all(|&x| x <= radius)
            })
            .count() as u64
    };
    assert_eq!(distances.len(), 16);
    assert!(distances.values().all(|d| d.len() == 120));
    assert_eq!(reached("greedy"), greedy);
    assert_eq!(reached("behaviour"), random);
    assert!(out.join("control.png").is_file());
}

/// CI's bump-imminence run (thesis §6.2.2): the simulated Create drives forward and
/// backward at random for 2 simulated minutes, bumping into the east wall now and then, while
/// four GTD(λ) demons learn how imminent a bump is under the forward policy.
#[test]
fn create_bump_ci_runs_on_the_simulated_create() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("create-bump-ci");
    let o = run_into("scenarios/create-bump-ci.toml", &out);
    println!("{}", stdout(&o));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let summary = read_summary(&out);
    assert_eq!(summary["robot"], "create");
    assert_eq!(summary["demons"], 4);
    assert_eq!(summary["diverged"], 0);
    assert_eq!(summary["ticks"], 4000);
    // The bumpers fired: the log has bump rows, and the bump demon's predictions rose.
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (bump, pred) = (column("BumpLeft"), column("pred:bump"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let bumps = rows.iter().filter(|r| r[bump].parse() == Ok(1.0)).count();
    let highest = rows
        .iter()
        .filter_map(|r| r[pred].parse::<f64>().ok())
        .fold(f64::MIN, f64::max);
    assert!(bumps > 10, "{bumps} bump rows");
    assert!(highest > 0.5, "the bump prediction peaked at {highest}");
}

#[test]
fn an_output_directory_with_files_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("keep.txt"), "mine").unwrap();
    let o = horde(&[
        "run",
        "scenarios/replay-demo.toml",
        "--ticks",
        "10",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    assert!(
        stderr(&o).contains("already exists and is not empty"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
}

#[test]
fn list_shows_robots_channels_presets_and_learners() {
    let o = horde(&["list"]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    for want in [
        "robots:",
        "critterbot",
        "replay",
        "feature presets:",
        "critterbot-nexting",
        "learners:",
        "gtd",
    ] {
        assert!(out.contains(want), "`{want}` in {out}");
    }
    let o = horde(&["list", "critterbot"]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    assert!(out.contains("Light3"), "{out}");
    assert!(out.contains("MotorCurrent0"), "{out}");
    assert!(out.contains("mA"), "{out}");
    assert!(out.contains("forward"), "{out}");
    let o = horde(&["list", "presets"]);
    assert!(
        stdout(&o).contains("critterbot-nexting   n = 6065, active = 457"),
        "{}",
        stdout(&o)
    );
    let o = horde(&["list", "nonsense"]);
    assert_eq!(code(&o), 2);
}

#[test]
fn the_committed_demo_log_is_what_demo_log_writes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo.csv");
    let o = horde(&["demo-log", out.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let made = std::fs::read(&out).unwrap();
    let committed = std::fs::read(root().join("scenarios/data/replay-demo.csv")).unwrap();
    assert!(
        made == committed,
        "scenarios/data/replay-demo.csv is reproducible"
    );
    assert!(committed.len() < 1 << 20, "and small");
}

#[test]
fn realtime_paces_the_ticks_to_the_control_period() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rt");
    let started = std::time::Instant::now();
    let o = horde(&[
        "run",
        "scenarios/replay-demo.toml",
        "--ticks",
        "5",
        "--realtime",
        "--out",
        out.to_str().unwrap(),
    ]);
    let took = started.elapsed().as_secs_f64();
    assert!(matches!(code(&o), 0 | 1), "{}", stderr(&o));
    assert!(took >= 0.5, "5 ticks of 0.1 s take at least 0.5 s: {took}");
    assert!(stdout(&o).contains("overruns: "), "{}", stdout(&o));
    let summary = read_summary(&out);
    assert_eq!(summary["ticks"], 5);
    assert!(summary["overruns"].as_u64().unwrap() <= 5);
}

/// `horde reproduce` runs a row's command, fills the row from that run's `summary.json`, copies
/// its plot beside the Markdown, and refuses a row whose value the run did not write.
#[test]
fn reproduce_fills_rows_from_the_runs_it_made() {
    let tmp = tempfile::tempdir().unwrap();
    let table = tmp.path().join("table.toml");
    let runs = tmp.path().join("runs");
    let md = tmp.path().join("R.md");
    std::fs::write(
        &table,
        r#"
preamble = "A test table."
[[experiment]]
name = "Replay demo"
section = "none"
thesis = "none"
run = ["run", "scenarios/replay-demo.toml"]
twin = "{demons:int} demons, median NMSE {checkpoints[-1].median_nmse:4}"
plot = "nmse.png"

[[experiment]]
name = "Replay demo again"
section = "none"
thesis = "none"
from = "replay-demo"
twin = "{ticks:int} ticks"
"#,
    )
    .unwrap();
    let args = |extra: &[&str]| {
        let mut a = vec![
            "reproduce",
            "--table",
            table.to_str().unwrap(),
            "--runs",
            runs.to_str().unwrap(),
            "--out",
            md.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        a.into_iter().map(str::to_owned).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        horde(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let o = run(&["-q"]);
    assert_eq!(code(&o), 0, "{}", output_text(&o));
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(runs.join("replay-demo/summary.json")).unwrap(),
    )
    .unwrap();
    let text = std::fs::read_to_string(&md).unwrap();
    let median = summary["checkpoints"].as_array().unwrap().last().unwrap()["median_nmse"]
        .as_f64()
        .unwrap();
    let demons = summary["demons"].as_u64().unwrap();
    let ticks = summary["ticks"].as_u64().unwrap();
    assert!(text.contains("A test table."), "{text}");
    // Four significant digits.
    let decimals = (3 - median.abs().log10().floor() as i32).max(0) as usize;
    let shown = format!("{median:.decimals$}");
    assert!(
        text.contains(&format!("{demons} demons, median NMSE {shown}")),
        "{text}"
    );
    assert!(text.contains(&format!("| {ticks} ticks |")), "{text}");
    assert!(
        text.contains("horde run scenarios/replay-demo.toml --out"),
        "{text}"
    );
    assert!(
        tmp.path()
            .join("reproduction/replay-demo-nmse.png")
            .is_file(),
        "the plot is copied beside the Markdown"
    );

    // A row asking for a value the run did not write stops the table, naming it.
    let bad = std::fs::read_to_string(&table)
        .unwrap()
        .replace("{ticks:int} ticks", "{no_such.value}");
    std::fs::write(&table, bad).unwrap();
    let o = run(&["--no-run"]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("no_such.value"), "{}", stderr(&o));
    let o = run(&["--only", "nope"]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("replay-demo"), "{}", stderr(&o));
}
