//! `[training]`: how many passes the demons learn over the run's stream (thesis §6.3).

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::{Result2, Validator};

impl Validator<'_> {
    /// `[training]`: the number of passes over the stream (default 1).
    pub(super) fn training(&self, raw: Option<&Spanned<RawTraining>>) -> Result2<u32> {
        let Some(passes) = raw.and_then(|t| t.get_ref().passes.as_ref()) else {
            return Ok(1);
        };
        match u32::try_from(*passes.get_ref()) {
            Ok(p) if (1..=100).contains(&p) => Ok(p),
            _ => Err(self.err(
                passes.span(),
                Problem::not_allowed(
                    "passes",
                    passes.get_ref(),
                    "it is a number of passes over the run's \
                     stream, 1 to 100",
                ),
            )),
        }
    }
}

/// `[training]`: how the demons learn from the run's stream.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTraining {
    /// Passes over the recorded stream: the live run is the first; each further pass learns
    /// from the same transitions again, as a new episode (thesis §6.3: two passes).
    pub passes: Option<Spanned<i64>>,
}
