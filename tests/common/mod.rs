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
