//! The one error type of the simulator, [`SimError`]: bad pen data, a bad robot description, a
//! bad configuration. Every message names the offending field and carries its value, so that a
//! scenario's report can print it as it is.

use std::path::Path;

use thiserror::Error;

/// Everything that can go wrong while building a simulated world or robot.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// The pen's TOML did not parse or did not fit the schema (an unknown or missing field, a
    /// wrong type); the message is the parser's, with line, column and key.
    #[error("{source_name}: {message}")]
    PenSyntax {
        source_name: String,
        message: String,
    },
    /// A pen field parsed but holds a value the simulator cannot use.
    #[error("pen field `{field}` is {value}: {allowed}")]
    InvalidPen {
        field: String,
        value: String,
        allowed: String,
    },
    /// The robot's URDF did not parse, or lacks a part the simulator needs.
    #[error("robot description {source_name}: {message}")]
    Urdf {
        source_name: String,
        message: String,
    },
    /// A simulator parameter holds a value it cannot use.
    #[error("simulator parameter `{field}` is {value}: {allowed}")]
    InvalidConfig {
        field: String,
        value: String,
        allowed: String,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
}

impl SimError {
    pub(crate) fn pen(field: impl Into<String>, value: impl ToString, allowed: &str) -> Self {
        SimError::InvalidPen {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.to_owned(),
        }
    }

    pub(crate) fn config(field: impl Into<String>, value: impl ToString, allowed: &str) -> Self {
        SimError::InvalidConfig {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.to_owned(),
        }
    }

    pub(crate) fn urdf(source_name: &str, message: impl Into<String>) -> Self {
        SimError::Urdf {
            source_name: source_name.to_owned(),
            message: message.into(),
        }
    }
}

/// `Ok` when parameter `field` is a finite number > 0.
pub(crate) fn check_positive(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::config(field, v, "it must be a finite number > 0"))
    }
}

/// `Ok` when parameter `field` is a finite number ≥ 0.
pub(crate) fn check_non_negative(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::config(field, v, "it must be a finite number ≥ 0"))
    }
}

/// `Ok` when parameter `field` lies in [0, 1].
pub(crate) fn check_fraction(field: &str, v: f64) -> Result<(), SimError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(SimError::config(field, v, "it must lie in [0, 1]"))
    }
}

/// The text of the file at `path`, and its name for messages.
pub(crate) fn read_text(path: &Path) -> Result<(String, String), SimError> {
    let name = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((text, name)),
        Err(e) => Err(SimError::Io {
            path: name,
            message: e.to_string(),
        }),
    }
}
