//! `[record]`: what a run writes (predictions in the log, checkpoints, plots, monitors).

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::{DemonSpec, Result2, Validator};

/// `[record]`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordSpec {
    pub predictions: bool,
    /// Log the predictions of the evaluated demons only.
    pub only_evaluated: bool,
    pub flush_every: u64,
    pub checkpoints: usize,
    pub evaluate_at_most: usize,
    pub plots: bool,
    /// The demon compared with its best static weights (thesis Fig. 5.3).
    pub best_static: Option<usize>,
    /// `monitors_every`: the demons' RUPEE and UDE into `monitors.csv`.
    pub monitors: Option<super::monitors::MonitorRecord>,
}

impl Validator<'_> {
    /// `[record]`, its `best_static` resolved against the demons.
    pub(super) fn record(&self, raw: &RawRecord, demons: &[DemonSpec]) -> Result2<RecordSpec> {
        let positive = |key: &str, v: &Option<Spanned<i64>>, default: u64| -> Result2<u64> {
            v.as_ref()
                .map_or(Ok(default), |v| self.at_least_one(key, v))
        };
        let only_evaluated = match &raw.predictions_of {
            None => false,
            Some(v) => match v.get_ref().as_str() {
                "all" => false,
                "evaluated" => true,
                other => {
                    return Err(self.err(
                        v.span(),
                        Problem::not_allowed(
                            "predictions_of",
                            format!("`{other}`"),
                            "`all` or `evaluated`",
                        ),
                    ));
                }
            },
        };
        Ok(RecordSpec {
            predictions: raw.predictions.unwrap_or(true),
            only_evaluated,
            flush_every: positive("flush_every", &raw.flush_every, 1)?,
            checkpoints: positive("checkpoints", &raw.checkpoints, 10)? as usize,
            evaluate_at_most: positive("evaluate_at_most", &raw.evaluate_at_most, 256)? as usize,
            plots: raw.plots.unwrap_or(true),
            best_static: self.best_static(raw.best_static.as_ref(), demons)?,
            monitors: match &raw.monitors_every {
                None => {
                    if let Some(v) = &raw.monitors_shown {
                        return Err(self.err(
                            v.span(),
                            "`monitors_shown` needs `monitors_every = N` (a row every N ticks)",
                        ));
                    }
                    None
                }
                every => Some(super::monitors::MonitorRecord {
                    every: positive("monitors_every", every, 1)?,
                    shown: match &raw.monitors_shown {
                        None => 30,
                        shown => positive("monitors_shown", shown, 30)? as usize,
                    },
                }),
            },
        })
    }
}

impl Validator<'_> {
    /// `best_static`: a prediction demon whose returns the best static weights are fitted to.
    fn best_static(
        &self,
        name: Option<&Spanned<String>>,
        demons: &[DemonSpec],
    ) -> Result2<Option<usize>> {
        let Some(name) = name else {
            return Ok(None);
        };
        let k = self.demon_named(name, demons)?;
        if demons[k].kind.uses_state_action_features() {
            return Err(self.err(
                name.span(),
                "`best_static` fits state features to a demon's returns: it needs a prediction \
                 demon, not a GQ(λ) one",
            ));
        }
        Ok(Some(k))
    }
}

/// `[record]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRecord {
    /// Write every demon's prediction into the log (`pred:NAME` columns; default true).
    pub predictions: Option<bool>,
    /// Whose predictions: `"all"` demons (the default) or only the `"evaluated"` ones, which is
    /// all that `horde eval` needs and keeps the log of a large Horde small.
    pub predictions_of: Option<Spanned<String>>,
    /// Flush the log every this many rows (default 1: every row).
    pub flush_every: Option<Spanned<i64>>,
    /// Evaluation checkpoints, evenly spaced over the run (default 10).
    pub checkpoints: Option<Spanned<i64>>,
    /// Evaluate at most this many demons, evenly spaced by declaration order (default 256).
    pub evaluate_at_most: Option<Spanned<i64>>,
    /// Write PNG plots into the output directory (default true).
    pub plots: Option<bool>,
    /// A demon whose predictions are compared, after the run, with those of the best static
    /// weights for its returns (thesis Fig. 5.3): `best_static.png` and `summary.json`.
    pub best_static: Option<Spanned<String>>,
    /// Record the demons' RUPEE and UDE every this many ticks into `monitors.csv`.
    pub monitors_every: Option<Spanned<i64>>,
    /// How many monitored demons get their own columns in `monitors.csv` (default 30).
    pub monitors_shown: Option<Spanned<i64>>,
}
