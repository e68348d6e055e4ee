//! `[[measures]]` and the `[checks] measure_at_least` / `measure_at_most` entries on them:
//! each measure's name, kind, demon and expressions resolved against the scenario (what the
//! measures compute is in the scenario room's `measures` module).

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::super::measures::{
    ACTION_PREFIX, Measure, MeasureCheck, MeasureKind, Measures, WALL_AHEAD, variable_names,
};
use super::checks::RawChecks;
use super::kinds::{Kind, Kinds};
use super::{DemonSpec, Result2, Validator};
use horde_core::Expression;
use horde_robot::{ActionSet, Legend};

/// The kinds of `[[measures]]` and the keys each takes (`when` and `plot_seconds` are every
/// kind's).
pub(super) const MEASURE_KINDS: Kinds = Kinds {
    table: "measure",
    what: "measure kind",
    tag: "kind",
    kinds: &[
        Kind {
            name: "nmse",
            about: "",
            keys: &[],
        },
        Kind {
            name: "condition",
            about: "",
            keys: &["versus"],
        },
        Kind {
            name: "segments",
            about: "",
            keys: &["early"],
        },
    ],
};

/// Keys of `summary.json` that a measure may not take as its name.
const RESERVED: [&str; 24] = [
    "scenario",
    "scenario_file",
    "seed",
    "robot",
    "ticks",
    "control_period",
    "simulated_seconds",
    "wall_seconds",
    "ticks_per_second",
    "demons",
    "fast_demons",
    "evaluated_demons",
    "diverged",
    "diverged_demons",
    "overruns",
    "missed_cycles",
    "log",
    "log_rows",
    "checkpoints",
    "checks",
    "passed",
    "control",
    "best_static",
    "measures",
];

/// `[[measures]]` as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMeasure {
    /// Its key in `summary.json`: `EXPERIMENT` or `EXPERIMENT.PART` (grouped under EXPERIMENT).
    pub name: Spanned<String>,
    /// `nmse`, `condition` or `segments`.
    pub kind: Spanned<String>,
    /// The demon it measures.
    pub demon: Spanned<String>,
    /// Only the ticks where this expression is non-zero (default: every scored tick).
    pub when: Option<Spanned<String>>,
    /// `condition`: the ticks to compare with.
    pub versus: Option<Spanned<String>>,
    /// `segments`: the fraction of each segment's selected ticks that is "early" (and as much
    /// is "late"); default 0.2.
    pub early: Option<Spanned<f64>>,
    /// Seconds of the run drawn in `NAME.png` for `nmse` and `condition` (default 60).
    pub plot_seconds: Option<Spanned<f64>>,
}

/// What the measures' names resolve against.
pub(super) struct MeasureContext<'a> {
    pub demons: &'a [DemonSpec],
    pub legend: &'a Legend,
    pub actions: &'a ActionSet,
    /// Whether the robot is simulated (it knows its pose).
    pub simulated: bool,
}

/// The names the measures' expressions read, and whether `truth.wall_ahead` is among them.
struct Variables {
    names: Vec<String>,
    simulated: bool,
}

impl Validator<'_> {
    /// Resolves `[[measures]]` and the `[checks]` on them (`measure_at_least`,
    /// `measure_at_most`).
    pub(super) fn measures(
        &self,
        cx: &MeasureContext<'_>,
        raw: &[Spanned<RawMeasure>],
        checks_on: &RawChecks,
    ) -> Result2<Measures> {
        let variables = Variables {
            names: variable_names(cx.legend, cx.actions),
            simulated: cx.simulated,
        };
        let mut list: Vec<Measure> = Vec::new();
        for (index, m) in raw.iter().enumerate() {
            let m = m.get_ref();
            self.measure_name(&m.name, &list)?;
            let kind = MEASURE_KINDS
                .get(m.kind.get_ref())
                .map_err(|p| self.err(m.kind.span(), p))?;
            let demon = self.measured_demon(m, cx.demons)?;
            let when = self.measure_when(m.when.as_ref(), &variables)?;
            self.check_kind_keys(&MEASURE_KINDS, kind, ("measures", Some(index)))?;
            let kind = match kind.name {
                "nmse" => MeasureKind::Nmse,
                "condition" => MeasureKind::Condition,
                _ => MeasureKind::Segments,
            };
            let versus = self.measure_when(m.versus.as_ref(), &variables)?;
            if kind == MeasureKind::Condition && (when.is_none() || versus.is_none()) {
                return Err(self.err(
                    m.kind.span(),
                    "a `condition` measure needs `when` and `versus` (the two sets of ticks it \
                     compares)",
                ));
            }
            list.push(Measure {
                name: m.name.get_ref().clone(),
                kind,
                demon,
                when,
                versus,
                early: self.early(m.early.as_ref())?,
                plot_seconds: self.plot_seconds(m.plot_seconds.as_ref())?,
            });
        }
        let mut checks = Vec::new();
        let tables = [
            (&checks_on.measure_at_least, true),
            (&checks_on.measure_at_most, false),
        ];
        for (table, at_least) in tables {
            for (path, limit) in table.iter().flatten() {
                checks.push(self.measure_check(&list, path, limit, at_least)?);
            }
        }
        Ok(Measures {
            list,
            checks,
            variables: variables.names.len(),
        })
    }

    /// A measure's name: one or two words, no key of `summary.json`, and unique (a group
    /// `NAME.PART` cannot also be a measure `NAME`).
    fn measure_name(&self, name: &Spanned<String>, before: &[Measure]) -> Result2<()> {
        let (span, name) = (name.span(), name.get_ref());
        if !valid_name(name) {
            return Err(self.err(
                span,
                format!(
                    "measure name `{name}` is not allowed: one or two dot-separated words of \
                     lower-case letters, digits and `_` (e.g. `terminations.power`)"
                ),
            ));
        }
        let group = name.split('.').next().unwrap_or(name);
        if RESERVED.contains(&group) {
            return Err(self.err(
                span,
                format!(
                    "measure name `{name}` clashes with a key of summary.json; reserved: {}",
                    RESERVED.join(", ")
                ),
            ));
        }
        let clash = before.iter().find(|o| {
            o.name == *name
                || (name.contains('.') != o.name.contains('.')
                    && o.name.split('.').next() == Some(group))
        });
        match clash {
            Some(o) => Err(self.err(
                span,
                format!(
                    "measure `{name}` clashes with measure `{}`: names are unique, and a group \
                     `{group}.PART` cannot also be a measure `{group}`",
                    o.name
                ),
            )),
            None => Ok(()),
        }
    }

    /// The index of the demon a measure names.
    fn measured_demon(&self, m: &RawMeasure, demons: &[DemonSpec]) -> Result2<usize> {
        demons
            .iter()
            .position(|d| d.name == *m.demon.get_ref())
            .ok_or_else(|| {
                self.err(
                    m.demon.span(),
                    format!(
                        "measure `{}` names no demon of this scenario: `{}`",
                        m.name.get_ref(),
                        m.demon.get_ref()
                    ),
                )
            })
    }

    /// `when` or `versus`: an expression over the channels, the action indicators and, on a
    /// simulated robot, `truth.wall_ahead`.
    fn measure_when(
        &self,
        text: Option<&Spanned<String>>,
        variables: &Variables,
    ) -> Result2<Option<Expression>> {
        let Some(text) = text else {
            return Ok(None);
        };
        let e = Expression::over_channels(text.get_ref(), &variables.names).map_err(|e| {
            self.err(
                text.span(),
                format!(
                    "invalid expression: {e} (besides the channels, `{ACTION_PREFIX}NAME` for \
                     each action and `{WALL_AHEAD}` on a simulated robot)"
                ),
            )
        })?;
        if !variables.simulated && text.get_ref().contains(WALL_AHEAD) {
            return Err(self.err(
                text.span(),
                format!(
                    "`{WALL_AHEAD}` is the simulator's ground truth: it needs a simulated robot \
                     (`kind = \"critterbot\"` or `\"create\"`)"
                ),
            ));
        }
        Ok(Some(e))
    }

    /// `early`, in (0, 0.5]; default 0.2.
    fn early(&self, early: Option<&Spanned<f64>>) -> Result2<f64> {
        match early {
            None => Ok(0.2),
            Some(e) if *e.get_ref() > 0.0 && *e.get_ref() <= 0.5 => Ok(*e.get_ref()),
            Some(e) => Err(self.err(
                e.span(),
                Problem::not_allowed("early", e.get_ref(), "it must be in (0, 0.5]"),
            )),
        }
    }

    /// `plot_seconds`, above 0; default 60.
    fn plot_seconds(&self, seconds: Option<&Spanned<f64>>) -> Result2<f64> {
        match seconds {
            None => Ok(60.0),
            Some(s) if s.get_ref().is_finite() && *s.get_ref() > 0.0 => Ok(*s.get_ref()),
            Some(s) => Err(self.err(
                s.span(),
                Problem::not_allowed("plot_seconds", s.get_ref(), "it must be > 0"),
            )),
        }
    }

    /// A `[checks] measure_at_least` (or `measure_at_most`) entry `"MEASURE.FIELD" = limit`.
    fn measure_check(
        &self,
        list: &[Measure],
        path: &str,
        limit: &Spanned<f64>,
        at_least: bool,
    ) -> Result2<MeasureCheck> {
        let key = if at_least {
            "measure_at_least"
        } else {
            "measure_at_most"
        };
        let found = list.iter().enumerate().find_map(|(k, m)| {
            let field = path.strip_prefix(m.name.as_str())?.strip_prefix('.')?;
            Some((k, field))
        });
        let Some((measure, field)) = found else {
            let declared: Vec<&str> = list.iter().map(|m| m.name.as_str()).collect();
            return Err(self.err(
                limit.span(),
                format!(
                    "`{key}` entry `{path}` names no measure: it is `MEASURE.FIELD`, and the \
                     measures are: {}",
                    if declared.is_empty() {
                        "none (declare `[[measures]]`)".to_owned()
                    } else {
                        declared.join(", ")
                    }
                ),
            ));
        };
        let fields = list[measure].kind.fields();
        if !fields.contains(&field) {
            return Err(self.err(
                limit.span(),
                format!(
                    "`{key}` entry `{path}`: a measure of this kind reports no `{field}`; \
                     allowed: {}",
                    fields.join(", ")
                ),
            ));
        }
        if !limit.get_ref().is_finite() {
            return Err(self.err(
                limit.span(),
                format!("`{key}` entry `{path}` must be a finite number"),
            ));
        }
        Ok(MeasureCheck {
            path: path.to_owned(),
            measure,
            field: field.to_owned(),
            limit: *limit.get_ref(),
            at_least,
        })
    }
}

fn valid_name(name: &str) -> bool {
    let parts: Vec<&str> = name.split('.').collect();
    parts.len() <= 2
        && parts.iter().all(|p| {
            !p.is_empty()
                && p.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measure_names_are_one_or_two_words() {
        assert!(valid_name("terminations.power"));
        assert!(valid_name("time_to_stop"));
        assert!(!valid_name("a.b.c"));
        assert!(!valid_name("Power"));
        assert!(!valid_name("a."));
    }
}
