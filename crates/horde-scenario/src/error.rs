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
    #[error("{origin}:{line}:{column}: {message}")]
    Invalid {
        origin: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("cannot read scenario `{path}`: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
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
    #[error("{0}")]
    Other(String),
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
    pub fn error(&self, span: Range<usize>, message: impl Into<String>) -> ScenarioError {
        let (line, column) = self.position(span.start);
        ScenarioError::Invalid {
            origin: self.origin.to_owned(),
            line,
            column,
            message: message.into(),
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
