//! The thesis's experiments on the demons' own monitors, run as a user runs them (the `horde`
//! binary on the `-ci` scenarios) and judged on what each run recorded:
//!
//! - RUPEE at scale (thesis §8.4.2–8.4.3, Figs. 8.4–8.5): off-policy GTD(λ) demons about random
//!   Gibbs policies, each monitored by RUPEE_vec; every weight is negated half way, and the median
//!   RUPEE falls, jumps at the negation and falls again;
//! - UDE and adaptive behaviour (§9.2, Algorithm 2, Figs. 9.5–9.6): a load is put on the
//!   simulated Create, the rotation demon's UDE jumps, and the adaptive behaviour rotates more.

mod common;

use std::path::Path;

use common::{code, output_text, read_summary, root, stderr};

/// Runs `scenarios/NAME.toml` into `out` and returns its exit code and output.
fn run(name: &str, out: &Path) -> (i32, String) {
    let o = common::run_into(root().join(format!("scenarios/{name}.toml")), out);
    (code(&o), output_text(&o))
}

/// `monitors.csv`: its header and its rows of numbers (empty cells as NaN).
fn monitors(out: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(out.join("monitors.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

/// The mean of `column` over the rows whose tick lies in `ticks`.
fn mean_over(rows: &[Vec<f64>], column: usize, ticks: std::ops::Range<f64>) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| ticks.contains(&r[0]) && r[column].is_finite())
        .map(|r| r[column])
        .collect();
    assert!(!v.is_empty(), "no rows in {ticks:?}");
    v.iter().sum::<f64>() / v.len() as f64
}

/// Thesis §8.4.3 (Fig. 8.5) with §8.4.2's reset (Fig. 8.4): the median RUPEE over 300 GTD(λ)
/// demons about 30 Gibbs policies falls during the first five minutes, jumps when every weight is
/// negated, and falls again. Measured here on `monitors.csv` itself (not only on the scenario's
/// own check): the mean over the minute before the negation is at most 70 % of the early peak,
/// the peak in the minute after is at least twice it, and the last minute is below that peak.
#[test]
fn rupee_falls_jumps_when_the_weights_are_negated_and_falls_again() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("rupee-scale-ci");
    let (code, text) = run("rupee-scale-ci", &out);
    println!("{text}");
    let s = read_summary(&out);
    assert_eq!(code, 0, "{text}\n{:#}", s["checks"]);
    assert_eq!(s["demons"], 300);
    assert_eq!(
        s["fast_demons"], 300,
        "every GTD(λ) + RUPEE demon on the fast path"
    );
    assert_eq!(s["diverged"], 0);
    assert_eq!(s["monitors"]["rupee_demons"], 300);
    println!("monitors: {:#}", s["monitors"]);

    let (header, rows) = monitors(&out);
    assert_eq!(&header[..3], ["tick", "time", "rupee_median"]);
    assert_eq!(
        header.iter().filter(|h| h.starts_with("rupee:")).count(),
        30
    );
    let ticks = s["ticks"].as_f64().unwrap();
    assert_eq!(rows.len() as f64, ticks / 20.0);
    let event = &s["monitors"]["event"];
    let (e, w) = (
        event["event_tick"].as_f64().unwrap(),
        event["window"].as_f64().unwrap(),
    );
    let median = 2;
    let peak_before = rows
        .iter()
        .filter(|r| r[0] <= e - w)
        .map(|r| r[median])
        .fold(f64::MIN, f64::max);
    let before = mean_over(&rows, median, e - w + 1.0..e + 1.0);
    let peak_after = rows
        .iter()
        .filter(|r| r[0] > e && r[0] <= e + w)
        .map(|r| r[median])
        .fold(f64::MIN, f64::max);
    let end = mean_over(&rows, median, ticks - w + 1.0..ticks + 1.0);
    println!(
        "median RUPEE: early peak {peak_before:.4}, before the negation {before:.4}, just after \
         {peak_after:.4}, at the end {end:.4}"
    );
    assert!(before <= 0.7 * peak_before, "RUPEE did not fall");
    assert!(peak_after >= 2.0 * before, "RUPEE did not jump");
    assert!(end <= 0.7 * peak_after, "RUPEE did not fall again");
    // The run's own numbers agree with these.
    assert!((event["before"].as_f64().unwrap() - before).abs() <= 1e-9 * before.abs().max(1.0));
    assert!(out.join("rupee.png").is_file());
}

/// Thesis §9.2 (Figs. 9.5–9.6): on the simulated Create the rotation demon's UDE jumps when the
/// 5 lb load goes in (its peak in the minute after the load at least twice its mean in the minute
/// before), and the adaptive behaviour of Algorithm 2 rotates until it subsides: the UDE first
/// reaches the 0.2 threshold during a rotation that lasts at least two of the behaviour's
/// 120-step picks and ends with the UDE below 0.2 again.
#[test]
fn the_rotation_demons_ude_jumps_with_the_load_and_the_robot_rotates() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ude-behaviour-ci");
    let (code, text) = run("ude-behaviour-ci", &out);
    println!("{text}");
    let s = read_summary(&out);
    assert_eq!(code, 0, "{text}\n{:#}", s["checks"]);
    assert_eq!(s["robot"], "create");
    assert_eq!(s["diverged"], 0);
    println!(
        "monitors: {:#}\naction: {:#}",
        s["monitors"], s["action_event"]
    );

    let (header, rows) = monitors(&out);
    let rotate = header.iter().position(|h| h == "ude:rotate").unwrap();
    let load = s["monitors"]["event"]["event_tick"].as_f64().unwrap();
    let window = s["monitors"]["event"]["window"].as_f64().unwrap();
    let before = mean_over(&rows, rotate, load - window + 1.0..load + 1.0);
    let peak_after = rows
        .iter()
        .filter(|r| r[0] > load && r[0] <= load + window)
        .map(|r| r[rotate])
        .fold(f64::MIN, f64::max);
    println!("rotation demon's UDE: {before:.3} before the load, peak {peak_after:.3} after");
    assert!(peak_after >= 2.0 * before, "the UDE did not jump");

    // The fraction of ticks rotating, from the log's actions.
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let mut lines = log.lines();
    let action = lines
        .next()
        .unwrap()
        .split(',')
        .position(|h| h == "action")
        .unwrap();
    let actions: Vec<String> = lines
        .map(|l| l.split(',').nth(action).unwrap().to_owned())
        .collect();
    // The rotation that the UDE sustains, from the log's actions and monitors.csv.
    let w = &s["action_event"]["while_above"];
    println!("while above: {w:#}");
    let load = load as usize;
    let from = load
        + w["run_from"]
            .as_u64()
            .expect("the UDE reached the threshold") as usize;
    let ticks = w["run_ticks"].as_u64().unwrap() as usize;
    let rotating = |t: usize| actions[t] == "rotate_left";
    assert!(
        (from..from + ticks).all(rotating),
        "not one unbroken rotation"
    );
    assert!(!rotating(from - 1) && !rotating(from + ticks));
    assert!(
        ticks >= 240,
        "the rotation lasted {ticks} ticks, not two picks"
    );
    // monitors.csv's row at tick t is written after tick t − 1's update.
    let row_ude = |lo: usize, hi: usize| -> Vec<f64> {
        rows.iter()
            .filter(|r| r[0] as usize > lo && r[0] as usize <= hi)
            .map(|r| r[rotate])
            .collect()
    };
    assert!(
        row_ude(load, from).iter().all(|&u| u < 0.2),
        "the UDE reached the threshold before this rotation"
    );
    let during = row_ude(from, from + ticks);
    assert!(during.iter().any(|&u| u >= 0.2), "{during:?}");
    assert!(
        w["ude_after_run"].as_f64().unwrap() < 0.2,
        "the rotation stopped before the UDE subsided"
    );
    assert!(out.join("ude.png").is_file());
}

/// The new keys are checked like every other: a bad value is refused with exit code 2 and a
/// `file:line:col` message naming it and what is allowed, before anything is written.
#[test]
fn bad_monitor_behaviour_and_generator_keys_are_refused_with_their_position() {
    let tmp = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("scenarios/ude-behaviour-ci.toml")).unwrap();
    let rupee = std::fs::read_to_string(root().join("scenarios/rupee-scale-ci.toml")).unwrap();
    let cases = [
        (
            &base,
            "monitor = \"ude\"",
            "monitor = \"rmse\"",
            "`rupee`, `ude`",
        ),
        (
            &base,
            "of = \"rotate\"",
            "of = \"spin\"",
            "`median`, `mean`",
        ),
        (
            &base,
            "monitor = \"ude\"",
            "monitor = \"ude\"\nevent = \"lamp_off\"",
            "schedules no `lamp_off`",
        ),
        (
            &base,
            "threshold = 0.2",
            "threshold = -1.0",
            "finite and ≥ 0",
        ),
        (
            &base,
            "name = \"rotate\"\ncumulant = { channel = \"BatteryCurrent\" }\npolicy = { constant = \"rotate_left\" }",
            "name = \"rotate\"\ncumulant = { channel = \"BatteryCurrent\" }",
            "constant target policy",
        ),
        (
            &base,
            "ticks = 40, ticks_max = 120",
            "ticks = 40, ticks_max = 10",
            "must be ≥ `ticks` = 40",
        ),
        (&base, "monitors_every = 10 ", "monitors_every = 0 ", "≥ 1"),
        (&base, "window = 800", "window = 0", "at least 1 tick"),
        (
            &base,
            "while_ude_of = \"rotate\"",
            "while_ude_of = \"spin\"",
            "a demon with `ude = true`",
        ),
        (
            &base,
            "run_at_least = 240",
            "run_at_least = 0",
            "`run_at_least` = 0 is not allowed",
        ),
        (
            &rupee,
            "count = 300",
            "count = 999999",
            "distinct combinations",
        ),
        (
            &rupee,
            "parameters = 50",
            "parameters = 0",
            "features × actions",
        ),
    ];
    for (k, (text, from, to, allowed)) in cases.into_iter().enumerate() {
        assert!(text.contains(from), "case {k}: `{from}` is in the scenario");
        let path = tmp.path().join(format!("case-{k}.toml"));
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        let out = tmp.path().join(format!("out-{k}"));
        let o = common::run_into(&path, &out);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "case {k}: {err}");
        let position = format!("case-{k}.toml:");
        assert!(err.contains(&position), "case {k}: {err}");
        assert!(err.contains(allowed), "case {k}: {err}");
        assert!(!out.exists(), "case {k}: nothing is written");
    }
}
