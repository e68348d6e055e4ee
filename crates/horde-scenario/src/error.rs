//! The errors of the scenario room: [`ScenarioError`] for a scenario that cannot be read or is not
//! valid (always `file:line:col: what is wrong, what is allowed`), and [`RunError`] for what goes
//! wrong while a valid scenario runs.

use std::ops::Range;
use std::path::PathBuf;

use thiserror::Error;

use super::log::LogError;
use horde_core::HordeError;
use horde_robot::RobotError;

/// A scenario that cannot be read or is not valid. Nothing has been written when this is returned.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file's text is not a valid scenario; the position is that of the offending value.
    #[error("{origin}:{line}:{column}: {problem}")]
    Invalid {
        origin: String,
        line: usize,
        column: usize,
        /// Boxed: a scenario's errors are rare, its `Result`s everywhere.
        problem: Box<Problem>,
    },
    #[error("cannot read scenario `{path}`: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// What is wrong at one place of a scenario, and what is allowed there.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Problem {
    /// A key that its table does not have (serde's message, which lists the table's keys),
    /// with the nearest of them when one is near.
    #[error("unknown field `{key}`, expected {expected}{}", did_you_mean(nearest))]
    UnknownKey {
        key: String,
        expected: String,
        nearest: Option<String>,
    },
    /// A value that its closed set of names does not hold (serde's `unknown variant`).
    #[error(
        "unknown variant `{value}`, expected {expected}{}",
        did_you_mean(nearest)
    )]
    UnknownVariant {
        value: String,
        expected: String,
        nearest: Option<String>,
    },
    /// `kind = "…"` (or `event = "…"`) names none of its table's kinds.
    #[error("unknown {what} `{kind}`: allowed: {allowed}{}", did_you_mean(nearest))]
    UnknownKind {
        /// What the kind is of: `robot kind`, `generator`, `event`.
        what: &'static str,
        kind: String,
        allowed: String,
        nearest: Option<String>,
    },
    /// A key that only other kinds of its table take.
    #[error(
        "`{key}` does not apply to {table} `{kind}` ({}); `{key}` applies only to {}",
        takes_list(takes),
        kinds_list(tag, owners)
    )]
    KeyNotOfKind {
        /// The table, as its messages name it: `robot`, `generator`, `event`.
        table: &'static str,
        /// The key that picks the kind: `kind`, `event`.
        tag: &'static str,
        kind: &'static str,
        key: String,
        /// The keys this kind takes besides those of every kind.
        takes: &'static [&'static str],
        /// The kinds that take `key`.
        owners: Vec<&'static str>,
    },
    /// A value outside the range or the set its key allows.
    #[error("`{key}` = {value} is not allowed: {allowed}")]
    NotAllowed {
        key: String,
        value: String,
        allowed: String,
    },
    /// A name that the scenario or its robot does not declare: a channel, an action, a demon.
    #[error("unknown {what} `{name}`: {allowed}")]
    UnknownName {
        what: &'static str,
        name: String,
        /// What is declared, as a sentence (`the robot's channels are …`).
        allowed: String,
    },
    /// Any other rule of the format, stated with what it allows.
    #[error("{0}")]
    Rule(String),
}

impl From<String> for Problem {
    fn from(message: String) -> Self {
        Problem::Rule(message)
    }
}

impl From<&str> for Problem {
    fn from(message: &str) -> Self {
        Problem::Rule(message.to_owned())
    }
}

impl Problem {
    /// `key = value` is not allowed; `allowed` says what is.
    pub(crate) fn not_allowed(
        key: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Problem {
        Problem::NotAllowed {
            key: key.to_owned(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// A message of the TOML reader, as a named problem where it is one serde names (an unknown
    /// key or variant: then with the nearest allowed name).
    pub(crate) fn from_toml(message: &str) -> Problem {
        let message = message.trim_end().replace('\n', "; ");
        let named = |prefix: &str| -> Option<(String, String, Option<String>)> {
            let rest = message.strip_prefix(prefix)?;
            let (name, expected) = rest.split_once("`, expected ")?;
            let names: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
            let nearest = nearest(name, names.iter().copied()).map(str::to_owned);
            Some((name.to_owned(), expected.to_owned(), nearest))
        };
        if let Some((key, expected, nearest)) = named("unknown field `") {
            Problem::UnknownKey {
                key,
                expected,
                nearest,
            }
        } else if let Some((value, expected, nearest)) = named("unknown variant `") {
            Problem::UnknownVariant {
                value,
                expected,
                nearest,
            }
        } else {
            Problem::Rule(message)
        }
    }
}

/// The candidate nearest to `word` (Jaro–Winkler similarity at least 0.8), if one is near
/// enough to be what was meant.
pub(crate) fn nearest<'c>(
    word: &str,
    candidates: impl IntoIterator<Item = &'c str>,
) -> Option<&'c str> {
    candidates
        .into_iter()
        .map(|c| (strsim::jaro_winkler(word, c), c))
        .filter(|&(score, _)| score >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

fn did_you_mean(nearest: &Option<String>) -> String {
    nearest
        .as_ref()
        .map_or_else(String::new, |n| format!("; did you mean `{n}`?"))
}

fn takes_list(takes: &[&str]) -> String {
    if takes.is_empty() {
        "it takes no other keys".to_owned()
    } else {
        format!("it takes `{}`", takes.join("`, `"))
    }
}

fn kinds_list(tag: &str, owners: &[&str]) -> String {
    format!("`{tag} = \"{}\"`", owners.join("\"` or `\""))
}

/// What goes wrong while a valid scenario runs (or while a run is evaluated).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RunError {
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    #[error(
        "the output directory `{0}` already exists and is not empty: choose another `--out` or remove it"
    )]
    OutputExists(PathBuf),
    #[error("cannot write `{path}`: {source}")]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Log(#[from] LogError),
    #[error("tick {tick}: the robot failed: {source}")]
    Robot { tick: u64, source: RobotError },
    #[error("tick {tick}{at}: {source}")]
    Horde {
        tick: u64,
        /// Where the reading came from, e.g. " (log.csv line 57)".
        at: String,
        source: HordeError,
    },
    #[error(transparent)]
    Render(#[from] horde_render::RenderError),
    /// The robot given to a run is not the one its scenario was validated against.
    #[error(
        "robot `{robot}` does not have the channels and actions the scenario was validated \
         against (the names or their order differ)"
    )]
    RobotMismatch { robot: String },
    /// A file the run wrote and reads back is not JSON.
    #[error("{} is not JSON: {source}", path.display())]
    NotJson {
        path: PathBuf,
        source: serde_json::Error,
    },
    /// The control test aims for (or starts at) a landmark that the robot's world lacks.
    #[error("the robot's world has no landmark `{landmark}` for the control test")]
    NoLandmark { landmark: String },
    /// What needs a simulated robot (its pose, its world) was given another.
    #[error("{what} needs a simulated robot")]
    NotSimulated { what: &'static str },
    /// A plot could not be drawn.
    #[error("cannot draw a plot: {message}")]
    Plot { message: String },
    /// A log has fewer than 2 rows in the window of time asked for.
    #[error("the log {} has fewer than 2 rows between {from} s and {to} s", log.display())]
    FewRows { log: PathBuf, from: f64, to: f64 },
    /// The best static weights of a demon's returns could not be fitted (thesis Fig. 5.3).
    #[error("fitting the best static weights: {0}")]
    BestStatic(HordeError),
    /// A run's log lacks the prediction of a demon that is evaluated.
    #[error(
        "{}: no column `pred:{demon}`: the run did not record that demon's prediction \
         (`[record] predictions = false`), so it cannot be evaluated from its log",
        log.display()
    )]
    PredictionNotRecorded { log: PathBuf, demon: String },
    /// A picture was asked for with neither a tick nor a view.
    #[error("nothing to draw: give at least one tick and one view")]
    NothingToDraw,
    /// A directory given as a run directory has no readable `run.json`.
    #[error("`{}` is not a run directory: cannot read its run.json: {message}", dir.display())]
    NotARunDirectory { dir: PathBuf, message: String },
    /// A replayed log has no world to draw.
    #[error(
        "`{}` drives a replayed log, which has no world to draw: render the run that recorded it",
        path.display()
    )]
    NoWorldToDraw { path: PathBuf },
    /// A picture at a tick past the end of the run.
    #[error("tick {tick} is past the end of `{}` ({ticks} ticks)", path.display())]
    TickPastEnd {
        path: PathBuf,
        tick: u64,
        ticks: u64,
    },
    /// `--demon` without a run directory, whose log holds the predictions.
    #[error("`--demon` colours the trail by a logged prediction: give a run directory")]
    DemonNeedsRun,
    /// A run's log without an action column.
    #[error("{}: the log records no actions", log.display())]
    NoActionsLogged { log: PathBuf },
    /// A run's log too short for the tick asked for.
    #[error("{}: the log has {rows} rows, so no tick {tick}", log.display())]
    LogTooShort {
        log: PathBuf,
        rows: usize,
        tick: u64,
    },
    /// A run's log records an action that the robot does not have.
    #[error("{}: unknown action `{action}`", log.display())]
    UnknownLoggedAction { log: PathBuf, action: String },
    /// `--demon` names a demon whose prediction the log does not hold.
    #[error("{}: no prediction of demon `{demon}` is logged (logged: {logged})", log.display())]
    PredictionNotLogged {
        log: PathBuf,
        demon: String,
        /// The demons it does hold, or `none`.
        logged: String,
    },
    /// `--out` names one file for several pictures.
    #[error(
        "`--out {}` names one PNG file, but {count} pictures are asked for: give a directory",
        out.display()
    )]
    OneFileForMany { out: PathBuf, count: usize },
    /// A greedy behaviour's actions come from its learning, so only its log replays them.
    #[error(
        "scenario `{scenario}` follows a control demon's greedy policy, which only its learning \
         can reproduce: run it, then render the run directory (its log's actions)"
    )]
    GreedyNotReplayable { scenario: String },
}

/// A scenario's text, to turn byte spans into `file:line:col` errors.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SourceText<'a> {
    pub origin: &'a str,
    pub text: &'a str,
}

impl SourceText<'_> {
    /// The 1-based line and column (in characters) of byte offset `at`.
    pub fn position(&self, at: usize) -> (usize, usize) {
        let at = at.min(self.text.len());
        let before = &self.text[..floor_char_boundary(self.text, at)];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        (line, column)
    }

    /// An error at `span`.
    pub fn error(&self, span: Range<usize>, problem: impl Into<Problem>) -> ScenarioError {
        let (line, column) = self.position(span.start);
        ScenarioError::Invalid {
            origin: self.origin.to_owned(),
            line,
            column,
            problem: Box::new(problem.into()),
        }
    }
}

fn floor_char_boundary(s: &str, mut at: usize) -> usize {
    while !s.is_char_boundary(at) {
        at -= 1;
    }
    at
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_are_one_based_lines_and_character_columns() {
        let s = SourceText {
            origin: "x.toml",
            text: "a = 1\nγγ = 2\n",
        };
        assert_eq!(s.position(0), (1, 1));
        assert_eq!(s.position(4), (1, 5));
        assert_eq!(s.position(6), (2, 1));
        // After two two-byte characters and a space.
        assert_eq!(s.position(11), (2, 4));
        let e = s.error(6..7, "bad");
        assert_eq!(e.to_string(), "x.toml:2:1: bad");
    }
}
