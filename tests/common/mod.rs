//! What the integration tests share: running the `horde` binary as a user runs it, from the
//! repository's root or another directory, and reading what it printed.
//!
//! Each test file that needs it says `mod common;`; not every file uses every helper.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository's root, where `scenarios/` and `tests/golden/` are.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `horde ARGS`, run from the repository's root.
pub fn horde(args: &[&str]) -> Output {
    horde_in(&root(), args)
}

/// `horde ARGS`, run from `dir`, with no `RUST_LOG` from the caller's environment.
pub fn horde_in(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_horde"))
        .args(args)
        .current_dir(dir)
        .env_remove("RUST_LOG")
        .output()
        .expect("the horde binary runs")
}

/// What the command printed on standard error.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// What the command printed on standard output.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Both, for a failure message.
pub fn output_text(o: &Output) -> String {
    format!("{}{}", stdout(o), stderr(o))
}

/// The exit code (the command was not killed by a signal).
pub fn code(o: &Output) -> i32 {
    o.status.code().expect("an exit code")
}

/// `horde run SCENARIO --out OUT`, run from the repository's root.
pub fn run_into(scenario: impl AsRef<Path>, out: &Path) -> Output {
    horde(&[
        "run",
        scenario.as_ref().to_str().expect("a UTF-8 path"),
        "--out",
        out.to_str().expect("a UTF-8 path"),
    ])
}

/// The `summary.json` of the run directory `dir`.
pub fn read_summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("a summary.json");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// `[features]` of one tiling group over `channel` and one on-policy demon predicting it with
/// γ = 0.5: the smallest learning part of a scenario.
pub fn one_demon(name: &str, channel: &str) -> String {
    format!(
        "[features]\ngroups = [{{ inputs = [\"{channel}\"], intervals = 4, tilings = 2 }}]\n\
         [[demons]]\nname = \"{name}\"\ncumulant = {{ channel = \"{channel}\" }}\ngamma = 0.5\n"
    )
}

/// A Critterbot scenario, `dir/scenarios/world.toml`, whose `[world]` reads the pen file
/// `my-pen.toml` beside it (a copy of `assets/pen.toml`): random behaviour, one demon, `world`
/// after the pen's line and `rest` at the end.
pub fn pen_file_scenario(dir: &Path, ticks: u64, world: &str, rest: &str) -> PathBuf {
    let scenarios = dir.join("scenarios");
    std::fs::create_dir_all(&scenarios).unwrap();
    std::fs::copy(
        root().join("assets/pen.toml"),
        scenarios.join("my-pen.toml"),
    )
    .unwrap();
    let path = scenarios.join("world.toml");
    let text = format!(
        "length = {{ ticks = {ticks} }}\n[robot]\nkind = \"critterbot\"\n[behaviour]\n\
         kind = \"random\"\npersistence = 0.5\n[world]\npen = \"my-pen.toml\"\n{world}{}{rest}",
        one_demon("light", "Light0")
    );
    std::fs::write(&path, text).unwrap();
    path
}
