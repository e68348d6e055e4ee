use std::path::PathBuf;

use thiserror::Error;

use horde_core::HordeError;

/// Everything that can go wrong in a sweep: bad arguments, unreadable or inconsistent shard
/// directories, and failures to write the results. Messages carry the offending value.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum StudyError {
    #[error("invalid shard `{0}`: write it as i/N with 1 ≤ i ≤ N, e.g. 2/8")]
    InvalidShard(String),
    #[error("invalid study configuration: {0}")]
    InvalidConfig(String),
    #[error("cannot read or write `{path}`: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("`{path}` line {line}: {message}")]
    Corrupt {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("`{path}` belongs to another sweep: {message}")]
    Mismatch { path: PathBuf, message: String },
    #[error("cell {cell} appears twice: in `{first}` and in `{second}`")]
    DuplicateCell {
        cell: usize,
        first: PathBuf,
        second: PathBuf,
    },
    #[error("{missing} of {total} cells are missing (the first: {first:?}); merge every shard")]
    MissingCells {
        missing: usize,
        total: usize,
        first: Vec<usize>,
    },
    #[error("the output directory `{0}` already holds files; choose another or empty it")]
    OutputNotEmpty(PathBuf),
    #[error("cannot draw `{path}`: {message}")]
    Draw { path: PathBuf, message: String },
    #[error(transparent)]
    Horde(#[from] HordeError),
}

impl StudyError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        StudyError::Io {
            path: path.into(),
            source,
        }
    }
}
