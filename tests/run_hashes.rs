//! Behaviour is unchanged: every CI scenario and the replay demo, run by the `horde` binary as a
//! user runs them, write the same bytes they wrote when `tests/golden/run-hashes.txt` was
//! recorded. The runs are deterministic (the same scenario and seed give the same log, bit for
//! bit), so a restructuring of the code can prove that it changed no run: the SHA-256 of
//! `log.csv`, of every other CSV and JSON file a run writes, and of `summary.json` with its
//! wall-clock figures and output paths taken out, must all match.
//!
//! A change that is meant to alter a run's numbers updates the file in the same commit and says
//! why. `HORDE_WRITE_HASHES=FILE cargo test --test run_hashes` writes the hashes the runs gave to
//! `FILE` (this test still fails on a mismatch), to be read and copied over the golden file.

mod common;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use common::{code, horde, output_text, root};
use sha2::{Digest, Sha256};

const GOLDEN: &str = "tests/golden/run-hashes.txt";

/// Files a run writes that depend on the wall clock or on where it ran, left out of the hashes:
/// pictures (drawn by whatever GPU or software rasteriser the machine has) and `run.json` (the
/// scenario's absolute directory).
fn hashed(name: &str) -> bool {
    let skipped = [".png", ".gif"];
    name != "run.json" && !skipped.iter().any(|ext| name.ends_with(ext))
}

/// `summary.json` without what differs between two runs of the same scenario: the wall-clock
/// figures, and the output directory inside the paths it names.
fn normalised_summary(text: &str, out: &Path) -> String {
    fn strip(value: &mut serde_json::Value, out: &str) {
        const WALL_CLOCK: [&str; 3] = ["wall_seconds", "ticks_per_second", "ms_per_tick"];
        match value {
            serde_json::Value::Object(map) => {
                map.retain(|k, _| !WALL_CLOCK.contains(&k.as_str()));
                map.values_mut().for_each(|v| strip(v, out));
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(|v| strip(v, out)),
            serde_json::Value::String(s) => *s = s.replace(out, "OUT"),
            _ => {}
        }
    }
    let mut value: serde_json::Value = serde_json::from_str(text).expect("summary.json is JSON");
    strip(&mut value, out.to_str().expect("a UTF-8 path"));
    serde_json::to_string_pretty(&value).expect("JSON serialises")
}

/// The SHA-256 of each hashed file of the run directory `out`, by file name.
fn hashes_of(out: &Path) -> BTreeMap<String, String> {
    let mut hashes = BTreeMap::new();
    for entry in std::fs::read_dir(out).expect("the run directory exists") {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_str().unwrap().to_owned();
        if !path.is_file() || !hashed(&name) {
            continue;
        }
        let bytes = std::fs::read(&path).unwrap();
        let bytes = if name == "summary.json" {
            normalised_summary(std::str::from_utf8(&bytes).unwrap(), out).into_bytes()
        } else {
            bytes
        };
        hashes.insert(name, format!("{:x}", Sha256::digest(&bytes)));
    }
    hashes
}

/// The golden hashes of `scenario`: lines `SCENARIO FILE SHA256`.
fn golden(scenario: &str) -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(root().join(GOLDEN)).expect("the golden hashes exist");
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .filter_map(|l| {
            let mut parts = l.split_whitespace();
            let (s, file, hash) = (parts.next()?, parts.next()?, parts.next()?);
            (s == scenario).then(|| (file.to_owned(), hash.to_owned()))
        })
        .collect()
}

/// Runs `scenarios/NAME.toml` and compares the hashes of what it wrote with the golden ones.
fn assert_unchanged(name: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join(name);
    let scenario = format!("scenarios/{name}.toml");
    let o = horde(&["run", &scenario, "--out", out.to_str().unwrap(), "-q"]);
    assert!(
        code(&o) == 0 || code(&o) == 1,
        "`horde run {scenario}` failed:\n{}",
        output_text(&o)
    );
    let actual = hashes_of(&out);
    if let Some(file) = std::env::var_os("HORDE_WRITE_HASHES") {
        let mut lines = String::new();
        for (f, h) in &actual {
            writeln!(lines, "{name} {f} {h}").unwrap();
        }
        // One append of the whole block, so that tests running in parallel don't mix lines.
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&file)
            .and_then(|mut f| f.write_all(lines.as_bytes()))
            .unwrap();
    }
    let expected = golden(name);
    assert!(!expected.is_empty(), "{GOLDEN} has no hashes for `{name}`");
    assert_eq!(
        actual, expected,
        "`horde run {scenario}` wrote other bytes than the recorded run (left: now, right: \
         {GOLDEN})"
    );
}

#[test]
fn replay_demo_is_unchanged() {
    assert_unchanged("replay-demo");
}

#[test]
fn nexting_ci_is_unchanged() {
    assert_unchanged("nexting-ci");
}

#[test]
fn light_seeking_ci_is_unchanged() {
    assert_unchanged("light-seeking-ci");
}

#[test]
fn create_bump_ci_is_unchanged() {
    assert_unchanged("create-bump-ci");
}

#[test]
fn off_policy_many_ci_is_unchanged() {
    assert_unchanged("off-policy-many-ci");
}

#[test]
fn rupee_scale_ci_is_unchanged() {
    assert_unchanged("rupee-scale-ci");
}

#[test]
fn terminations_ci_is_unchanged() {
    assert_unchanged("terminations-ci");
}

#[test]
fn time_to_stop_ci_is_unchanged() {
    assert_unchanged("time-to-stop-ci");
}

#[test]
fn time_to_obstacle_is_unchanged() {
    assert_unchanged("time-to-obstacle");
}

#[test]
fn ude_behaviour_ci_is_unchanged() {
    assert_unchanged("ude-behaviour-ci");
}
