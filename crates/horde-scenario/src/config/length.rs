//! `length`: how many ticks a run lasts (a replay's log bounds it).

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::super::robots::Replay;
use super::robot::RawRobot;
use super::{Result2, Validator};

impl Validator<'_> {
    pub(super) fn length(
        &self,
        raw: Option<&Spanned<RawLength>>,
        period: f64,
        replay: Option<&Replay>,
        robot: &Spanned<RawRobot>,
    ) -> Result2<u64> {
        let asked = match (self.overrides.ticks, raw) {
            (Some(t), _) => Some(t),
            (None, Some(l)) => Some(match l.get_ref() {
                RawLength::Ticks(t) => {
                    let v = *t.get_ref();
                    if v < 1 {
                        return Err(self.err(
                            t.span(),
                            Problem::not_allowed("ticks", v, "a run has at least 1 tick"),
                        ));
                    }
                    v as u64
                }
                RawLength::Seconds(s) => {
                    let v = *s.get_ref();
                    if !(v.is_finite() && v >= period) {
                        return Err(self.err(
                            s.span(),
                            Problem::not_allowed(
                                "seconds",
                                v,
                                format!(
                                    "a run lasts at least one control \
                                 period ({period} s)"
                                ),
                            ),
                        ));
                    }
                    (v / period).round() as u64
                }
            }),
            (None, None) => None,
        };
        if self.overrides.ticks == Some(0) {
            return Err(self.err(0..0, "`--ticks 0`: a run has at least 1 tick"));
        }
        match replay {
            Some(r) => {
                let available = r.log.len() as u64 - 1;
                Ok(match asked {
                    Some(t) if t > available => {
                        tracing::warn!(
                            "the scenario asks for {t} ticks but log `{}` holds {available}: \
                             running {available}",
                            r.log.path.display()
                        );
                        available
                    }
                    Some(t) => t,
                    None => available,
                })
            }
            None => asked.ok_or_else(|| {
                self.err(
                    robot.span(),
                    "a simulated robot needs `length = { ticks = N }` or `length = { seconds = S }`",
                )
            }),
        }
    }
}

/// `length = { ticks = 3000 }` or `length = { seconds = 300.0 }`.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum RawLength {
    Ticks(Spanned<i64>),
    Seconds(Spanned<f64>),
}
