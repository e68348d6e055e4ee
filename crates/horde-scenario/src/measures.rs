//! `[[measures]]`: numbers about one demon, computed from a run once it is over, for the
//! experiments of thesis §6.1–6.2 (terminations, time-to-obstacle, time-to-stop, bump
//! imminence). Each measure reads the demon's predictions `V_t` and its returns `G_t`
//! (computed backwards from the recorded `Z_{t+1}` and `γ_{t+1}`, as the rest of the evaluation
//! does) on the ticks where an expression holds, and reports under its name in `summary.json`;
//! `[checks] measure_at_least` and `measure_at_most` judge any number it reports. Three kinds:
//!
//! - `nmse`: the demon's normalised mean squared error over the selected ticks (thesis Figs.
//!   6.1–6.3: "the predictions captured approximately 88 % of the variance");
//! - `condition`: the mean prediction (and return) where `when` holds against where `versus`
//!   holds (thesis Figs. 6.6–6.7: the bump prediction is high near the wall, low away from it);
//! - `segments`: the run cut at its world events (a floor change, a lamp switched off); in each
//!   segment the prediction and the return on the selected ticks early and late in the segment
//!   (thesis Fig. 6.5: the time-to-stop prediction re-adapts after each change of floor).
//!
//! The expressions read the observation `S_t`, plus `action.NAME` (1 when `A_t` is that action)
//! and, on a simulated robot, `truth.wall_ahead`: the ground-truth distance (m) from the robot's
//! centre to the pen's wall straight ahead. The learner never sees either; they only select the
//! ticks a measure looks at.
//!
//! Each measure also draws `NAME.png` in the run directory (a dot in the name becomes `-`).

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::Path;

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::config::{DemonSpec, EventKind, Scenario, ScheduledEvent, WorldEvent};
use super::error::{RunError, ScenarioError, SourceText};
use super::plot::{Curve, PALETTE, Panel, draw};
use super::report::{CheckResult, RETURN_TOLERANCE, Series};
use horde_core::Expression;
use horde_core::SparseVec;
use horde_core::eval;
use horde_robot::{ActionSet, Legend};
use horde_sim::Pose2;

/// The variable of the ground-truth distance to the wall ahead (simulated robots only).
pub const WALL_AHEAD: &str = "truth.wall_ahead";

/// The colour of the returns in the plots.
const GREY: plotters::style::RGBColor = plotters::style::RGBColor(120, 120, 120);

/// The prefix of the action indicators.
pub const ACTION_PREFIX: &str = "action.";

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
pub(crate) struct RawMeasure {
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

/// What a measure computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeasureKind {
    Nmse,
    Condition,
    Segments,
}

impl MeasureKind {
    const NAMES: &'static str = "`nmse`, `condition`, `segments`";

    fn by_name(name: &str) -> Option<Self> {
        match name {
            "nmse" => Some(Self::Nmse),
            "condition" => Some(Self::Condition),
            "segments" => Some(Self::Segments),
            _ => None,
        }
    }

    /// The numbers a measure of this kind reports, which `[checks]` may judge.
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            Self::Nmse => &[
                "nmse",
                "variance_explained",
                "nmse_second_half",
                "ticks",
                "mean_prediction",
                "mean_return",
            ],
            Self::Condition => &[
                "prediction_when",
                "prediction_versus",
                "return_when",
                "return_versus",
                "difference",
                "ticks_when",
                "ticks_versus",
            ],
            Self::Segments => &[
                "worst_late_level_error",
                "min_adaptation",
                "min_early_over_late_error",
                "segments_count",
            ],
        }
    }
}

/// One resolved `[[measures]]` entry.
#[derive(Clone, Debug)]
pub struct Measure {
    /// As written, e.g. `terminations.power`.
    pub name: String,
    pub kind: MeasureKind,
    /// The demon's index in the scenario.
    pub demon: usize,
    pub when: Option<Expression>,
    pub versus: Option<Expression>,
    pub early: f64,
    pub plot_seconds: f64,
}

/// A `[checks] measure_at_least` / `measure_at_most` entry.
#[derive(Clone, Debug)]
pub struct MeasureCheck {
    /// `MEASURE.FIELD`, as written.
    pub path: String,
    pub measure: usize,
    pub field: String,
    pub limit: f64,
    /// `measure_at_least` (else at most).
    pub at_least: bool,
}

/// The scenario's measures and the checks on them.
#[derive(Clone, Debug, Default)]
pub struct Measures {
    pub list: Vec<Measure>,
    pub checks: Vec<MeasureCheck>,
    /// The names the expressions read: the legend's channels, then the action indicators, then
    /// [`WALL_AHEAD`].
    variables: usize,
}

impl Measures {
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
}

/// What the measures' names resolve against.
pub(crate) struct Context<'a> {
    pub src: SourceText<'a>,
    pub demons: &'a [DemonSpec],
    pub legend: &'a Legend,
    pub actions: &'a ActionSet,
    /// Whether the robot is simulated (it knows its pose).
    pub simulated: bool,
}

fn variable_names(legend: &Legend, actions: &ActionSet) -> Vec<String> {
    let mut names: Vec<String> = legend.names().map(str::to_owned).collect();
    names.extend(
        actions
            .names()
            .iter()
            .map(|a| format!("{ACTION_PREFIX}{a}")),
    );
    names.push(WALL_AHEAD.to_owned());
    names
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

/// Resolves `[[measures]]` and the `[checks]` on them.
pub(crate) fn resolve(
    cx: &Context<'_>,
    raw: &[Spanned<RawMeasure>],
    at_least: Option<&BTreeMap<String, Spanned<f64>>>,
    at_most: Option<&BTreeMap<String, Spanned<f64>>>,
) -> Result<Measures, ScenarioError> {
    let err = |span: Range<usize>, message: String| cx.src.error(span, message);
    let names = variable_names(cx.legend, cx.actions);
    let expression = |text: &Spanned<String>| -> Result<Expression, ScenarioError> {
        let e = Expression::over_channels(text.get_ref(), &names).map_err(|e| {
            err(
                text.span(),
                format!(
                    "invalid expression: {e} (besides the channels, `{ACTION_PREFIX}NAME` for \
                     each action and `{WALL_AHEAD}` on a simulated robot)"
                ),
            )
        })?;
        if !cx.simulated && text.get_ref().contains(WALL_AHEAD) {
            return Err(err(
                text.span(),
                format!(
                    "`{WALL_AHEAD}` is the simulator's ground truth: it needs a simulated robot \
                     (`kind = \"critterbot\"` or `\"create\"`)"
                ),
            ));
        }
        Ok(e)
    };
    let mut list: Vec<Measure> = Vec::new();
    for m in raw {
        let m = m.get_ref();
        let name = m.name.get_ref();
        if !valid_name(name) {
            return Err(err(
                m.name.span(),
                format!(
                    "measure name `{name}` is not allowed: one or two dot-separated words of \
                     lower-case letters, digits and `_` (e.g. `terminations.power`)"
                ),
            ));
        }
        let group = name.split('.').next().unwrap_or(name);
        if RESERVED.contains(&group) {
            return Err(err(
                m.name.span(),
                format!(
                    "measure name `{name}` clashes with a key of summary.json; reserved: {}",
                    RESERVED.join(", ")
                ),
            ));
        }
        let clash = list.iter().find(|o| {
            o.name == *name
                || (name.contains('.') != o.name.contains('.')
                    && o.name.split('.').next() == Some(group))
        });
        if let Some(o) = clash {
            return Err(err(
                m.name.span(),
                format!(
                    "measure `{name}` clashes with measure `{}`: names are unique, and a group \
                     `{group}.PART` cannot also be a measure `{group}`",
                    o.name
                ),
            ));
        }
        let kind = MeasureKind::by_name(m.kind.get_ref()).ok_or_else(|| {
            err(
                m.kind.span(),
                format!(
                    "unknown measure kind `{}`: allowed: {}",
                    m.kind.get_ref(),
                    MeasureKind::NAMES
                ),
            )
        })?;
        let demon = cx
            .demons
            .iter()
            .position(|d| d.name == *m.demon.get_ref())
            .ok_or_else(|| {
                err(
                    m.demon.span(),
                    format!(
                        "measure `{name}` names no demon of this scenario: `{}`",
                        m.demon.get_ref()
                    ),
                )
            })?;
        let when = m.when.as_ref().map(expression).transpose()?;
        let versus = match (&m.versus, kind) {
            (Some(v), MeasureKind::Condition) => Some(expression(v)?),
            (Some(v), _) => {
                return Err(err(
                    v.span(),
                    "`versus` applies only to `kind = \"condition\"`".to_owned(),
                ));
            }
            (None, MeasureKind::Condition) => {
                return Err(err(
                    m.kind.span(),
                    "a `condition` measure needs `when` and `versus` (the two sets of ticks it \
                     compares)"
                        .to_owned(),
                ));
            }
            (None, _) => None,
        };
        if kind == MeasureKind::Condition && when.is_none() {
            return Err(err(
                m.kind.span(),
                "a `condition` measure needs `when` and `versus` (the two sets of ticks it \
                 compares)"
                    .to_owned(),
            ));
        }
        let early = match &m.early {
            None => 0.2,
            Some(e) if kind != MeasureKind::Segments => {
                return Err(err(
                    e.span(),
                    "`early` applies only to `kind = \"segments\"`".to_owned(),
                ));
            }
            Some(e) if *e.get_ref() > 0.0 && *e.get_ref() <= 0.5 => *e.get_ref(),
            Some(e) => {
                return Err(err(
                    e.span(),
                    format!(
                        "`early` = {} is not allowed: it must be in (0, 0.5]",
                        e.get_ref()
                    ),
                ));
            }
        };
        let plot_seconds = match &m.plot_seconds {
            None => 60.0,
            Some(s) if s.get_ref().is_finite() && *s.get_ref() > 0.0 => *s.get_ref(),
            Some(s) => {
                return Err(err(
                    s.span(),
                    format!(
                        "`plot_seconds` = {} is not allowed: it must be > 0",
                        s.get_ref()
                    ),
                ));
            }
        };
        list.push(Measure {
            name: name.clone(),
            kind,
            demon,
            when,
            versus,
            early,
            plot_seconds,
        });
    }
    let mut checks = Vec::new();
    for (table, at_least) in [(at_least, true), (at_most, false)] {
        let key = if at_least {
            "measure_at_least"
        } else {
            "measure_at_most"
        };
        for (path, limit) in table.into_iter().flatten() {
            let found = list.iter().enumerate().find_map(|(k, m)| {
                let field = path.strip_prefix(m.name.as_str())?.strip_prefix('.')?;
                Some((k, field))
            });
            let Some((measure, field)) = found else {
                let declared: Vec<&str> = list.iter().map(|m| m.name.as_str()).collect();
                return Err(err(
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
                return Err(err(
                    limit.span(),
                    format!(
                        "`{key}` entry `{path}`: a measure of this kind reports no `{field}`; \
                         allowed: {}",
                        fields.join(", ")
                    ),
                ));
            }
            if !limit.get_ref().is_finite() {
                return Err(err(
                    limit.span(),
                    format!("`{key}` entry `{path}` must be a finite number"),
                ));
            }
            checks.push(MeasureCheck {
                path: path.clone(),
                measure,
                field: field.to_owned(),
                limit: *limit.get_ref(),
                at_least,
            });
        }
    }
    Ok(Measures {
        list,
        checks,
        variables: names.len(),
    })
}

/// The distance from `pose` along its heading to the edge of the floor `[0, w] × [0, h]`, m.
pub fn wall_ahead(pose: Pose2, size: [f64; 2]) -> f64 {
    let (s, c) = pose.theta.sin_cos();
    let mut best = f64::INFINITY;
    for (p, d, hi) in [(pose.x, c, size[0]), (pose.y, s, size[1])] {
        if d > 1e-12 {
            best = best.min((hi - p) / d);
        } else if d < -1e-12 {
            best = best.min(-p / d);
        }
    }
    best.max(0.0)
}

/// What the run keeps for its measures: each measured demon's series, and for each measure
/// whether `when` and `versus` held at each tick.
pub(crate) struct Recorder {
    /// The measured demons and their series.
    series: Vec<Series>,
    when: Vec<Vec<bool>>,
    versus: Vec<Vec<bool>>,
    values: Vec<f64>,
}

impl Recorder {
    /// `None` when the scenario has no measures.
    pub fn new(scenario: &Scenario) -> Option<Self> {
        let m = &scenario.measures;
        if m.is_empty() {
            return None;
        }
        let mut demons: Vec<usize> = m.list.iter().map(|m| m.demon).collect();
        demons.sort_unstable();
        demons.dedup();
        let n = scenario.ticks as usize;
        Some(Self {
            series: demons
                .into_iter()
                .map(|k| Series::with_capacity(k, n))
                .collect(),
            when: vec![Vec::with_capacity(n); m.list.len()],
            versus: vec![Vec::with_capacity(n); m.list.len()],
            values: vec![0.0; m.variables],
        })
    }

    /// Tick `t`, before the robot acts: the expressions on `S_t`, `A_t` and the pose.
    pub fn observe(
        &mut self,
        scenario: &Scenario,
        obs_t: &[f64],
        a_t: usize,
        wall_ahead: Option<f64>,
    ) {
        let n = obs_t.len();
        self.values[..n].copy_from_slice(obs_t);
        for (k, v) in self.values[n..n + scenario.actions.len()]
            .iter_mut()
            .enumerate()
        {
            *v = if k == a_t { 1.0 } else { 0.0 };
        }
        *self.values.last_mut().expect("the wall variable") = wall_ahead.unwrap_or(f64::NAN);
        for (k, m) in scenario.measures.list.iter().enumerate() {
            let holds =
                |e: &Option<Expression>| e.as_ref().is_none_or(|e| e.eval(&self.values) != 0.0);
            self.when[k].push(holds(&m.when));
            if m.versus.is_some() {
                self.versus[k].push(holds(&m.versus));
            }
        }
    }

    /// Tick `t`, after learning: `V_t`, `Z_{t+1}` and `γ_{t+1}` of each measured demon.
    pub fn learned(
        &mut self,
        scenario: &Scenario,
        obs_tp1: &[f64],
        x_tp1: &SparseVec,
        predictions_t: &[f64],
        predictions_tp1: &[f64],
    ) {
        for s in &mut self.series {
            let (z, gamma) = super::runner::cumulant_and_gamma(
                scenario,
                s.demon,
                obs_tp1,
                x_tp1,
                predictions_tp1,
            );
            s.push(predictions_t[s.demon], z, gamma);
        }
    }

    /// Computes every measure, draws its plot into `out` and judges the checks on them.
    pub fn finish(
        self,
        scenario: &Scenario,
        out: &Path,
    ) -> Result<(BTreeMap<String, serde_json::Value>, Vec<CheckResult>), RunError> {
        let mut reports: Vec<serde_json::Value> = Vec::new();
        for (k, m) in scenario.measures.list.iter().enumerate() {
            let s = self
                .series
                .iter()
                .find(|s| s.demon == m.demon)
                .expect("every measured demon has a series");
            let data = Data::new(s, &self.when[k], &self.versus[k]);
            let (value, panel) = match m.kind {
                MeasureKind::Nmse => nmse(scenario, m, &data),
                MeasureKind::Condition => condition(scenario, m, &data),
                MeasureKind::Segments => segments(scenario, m, &data),
            };
            if scenario.record.plots {
                draw(
                    &[panel],
                    &out.join(format!("{}.png", m.name.replace('.', "-"))),
                )?;
            }
            reports.push(value);
        }
        let checks = scenario
            .measures
            .checks
            .iter()
            .map(|c| {
                let value = reports[c.measure].get(&c.field).and_then(|v| v.as_f64());
                CheckResult {
                    check: format!(
                        "{} {}",
                        if c.at_least {
                            "measure_at_least"
                        } else {
                            "measure_at_most"
                        },
                        c.path
                    ),
                    limit: c.limit,
                    value,
                    passed: value.is_some_and(|v| {
                        if c.at_least {
                            v >= c.limit
                        } else {
                            v <= c.limit
                        }
                    }),
                }
            })
            .collect();
        let mut grouped: BTreeMap<String, serde_json::Value> = BTreeMap::new();
        for (m, value) in scenario.measures.list.iter().zip(reports) {
            match m.name.split_once('.') {
                None => {
                    grouped.insert(m.name.clone(), value);
                }
                Some((group, part)) => {
                    let entry = grouped
                        .entry(group.to_owned())
                        .or_insert_with(|| serde_json::Value::Object(Default::default()));
                    if let serde_json::Value::Object(map) = entry {
                        map.insert(part.to_owned(), value);
                    }
                }
            }
        }
        Ok((grouped, checks))
    }
}

/// A measured demon's scored ticks.
struct Data<'a> {
    v: &'a [f64],
    g: Vec<f64>,
    /// Ticks whose returns are reliable.
    scored: usize,
    when: &'a [bool],
    versus: &'a [bool],
}

impl<'a> Data<'a> {
    fn new(s: &'a Series, when: &'a [bool], versus: &'a [bool]) -> Self {
        let gammas = s.gammas();
        let g = eval::returns(&s.z, &gammas);
        let scored = eval::reliable_len(&gammas, RETURN_TOLERANCE)
            .min(s.v.len())
            .min(when.len());
        Self {
            v: &s.v,
            g,
            scored,
            when,
            versus,
        }
    }

    /// The scored ticks in `range` where `when` holds and the prediction is finite.
    fn selected(&self, range: Range<usize>) -> Vec<usize> {
        range
            .filter(|&t| t < self.scored && self.when[t] && self.v[t].is_finite())
            .collect()
    }
}

fn mean_of(ticks: &[usize], x: impl Fn(usize) -> f64) -> Option<f64> {
    (!ticks.is_empty()).then(|| ticks.iter().map(|&t| x(t)).sum::<f64>() / ticks.len() as f64)
}

/// `Σ(V − G)² / n` over `ticks`, divided by `var`.
fn nmse_over(d: &Data<'_>, ticks: &[usize], var: Option<f64>) -> Option<f64> {
    let var = var.filter(|&v| v > 0.0)?;
    mean_of(ticks, |t| (d.v[t] - d.g[t]).powi(2)).map(|mse| mse / var)
}

fn variance_over(d: &Data<'_>, ticks: &[usize]) -> Option<f64> {
    let m = mean_of(ticks, |t| d.g[t])?;
    mean_of(ticks, |t| (d.g[t] - m).powi(2))
}

/// `measures.NAME` of a `nmse` measure.
#[derive(Debug, Serialize)]
struct NmseReport {
    demon: String,
    when: Option<String>,
    /// Selected scored ticks.
    ticks: usize,
    /// Over every selected tick.
    nmse: Option<f64>,
    /// `1 − nmse`.
    variance_explained: Option<f64>,
    /// Over the selected ticks of the second half of the run (normalised by the variance of
    /// the returns over every selected tick).
    nmse_second_half: Option<f64>,
    mean_prediction: Option<f64>,
    mean_return: Option<f64>,
}

fn nmse(scenario: &Scenario, m: &Measure, d: &Data<'_>) -> (serde_json::Value, Panel<'static>) {
    let ticks = d.selected(0..d.scored);
    let var = variance_over(d, &ticks);
    let half = d.v.len() / 2;
    let second: Vec<usize> = ticks.iter().copied().filter(|&t| t >= half).collect();
    let nmse = nmse_over(d, &ticks, var);
    let report = NmseReport {
        demon: scenario.demons[m.demon].name.clone(),
        when: m.when.as_ref().map(|e| e.text().to_owned()),
        ticks: ticks.len(),
        nmse,
        variance_explained: nmse.map(|n| 1.0 - n),
        nmse_second_half: nmse_over(d, &second, var),
        mean_prediction: mean_of(&ticks, |t| d.v[t]),
        mean_return: mean_of(&ticks, |t| d.g[t]),
    };
    let title = format!(
        "{}: {}, NMSE {} over the run",
        m.name,
        report.demon,
        percent(report.nmse)
    );
    let panel = time_panel(scenario, m, d, title, None);
    (
        serde_json::to_value(&report).expect("a report serialises"),
        panel,
    )
}

fn percent(x: Option<f64>) -> String {
    x.map_or("undefined".to_owned(), |x| format!("{:.0} %", 100.0 * x))
}

/// `measures.NAME` of a `condition` measure.
#[derive(Debug, Serialize)]
struct ConditionReport {
    demon: String,
    when: String,
    versus: String,
    ticks_when: usize,
    ticks_versus: usize,
    prediction_when: Option<f64>,
    prediction_versus: Option<f64>,
    return_when: Option<f64>,
    return_versus: Option<f64>,
    /// `prediction_when − prediction_versus`.
    difference: Option<f64>,
}

fn condition(
    scenario: &Scenario,
    m: &Measure,
    d: &Data<'_>,
) -> (serde_json::Value, Panel<'static>) {
    let when = d.selected(0..d.scored);
    let versus: Vec<usize> = (0..d.scored)
        .filter(|&t| d.versus[t] && d.v[t].is_finite())
        .collect();
    let p_when = mean_of(&when, |t| d.v[t]);
    let p_versus = mean_of(&versus, |t| d.v[t]);
    let report = ConditionReport {
        demon: scenario.demons[m.demon].name.clone(),
        when: m
            .when
            .as_ref()
            .map_or(String::new(), |e| e.text().to_owned()),
        versus: m
            .versus
            .as_ref()
            .map_or(String::new(), |e| e.text().to_owned()),
        ticks_when: when.len(),
        ticks_versus: versus.len(),
        prediction_when: p_when,
        prediction_versus: p_versus,
        return_when: mean_of(&when, |t| d.g[t]),
        return_versus: mean_of(&versus, |t| d.g[t]),
        difference: p_when.zip(p_versus).map(|(a, b)| a - b),
    };
    let fmt = |x: Option<f64>| x.map_or("-".to_owned(), |x| format!("{x:.3}"));
    let title = format!(
        "{}: mean {} {} when, {} versus",
        m.name,
        report.demon,
        fmt(p_when),
        fmt(p_versus),
    );
    let panel = time_panel(scenario, m, d, title, Some(d.versus));
    (
        serde_json::to_value(&report).expect("a report serialises"),
        panel,
    )
}

/// The last `plot_seconds` of the scored run: the return (thin), the prediction (bold), and
/// where `when` (and `versus`) hold, as bands at the bottom (thesis Figs. 6.1–6.3).
fn time_panel(
    scenario: &Scenario,
    m: &Measure,
    d: &Data<'_>,
    title: String,
    versus: Option<&[bool]>,
) -> Panel<'static> {
    let dt = scenario.control_period;
    let span = ((m.plot_seconds / dt) as usize).clamp(2, d.scored.max(2));
    let start = d.scored.saturating_sub(span);
    let range = start..d.scored;
    let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
    let (lo, hi) = range
        .clone()
        .flat_map(|t| [finite(d.v[t]), d.g[t]])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    let (lo, hi) = if lo < hi { (lo, hi) } else { (0.0, 1.0) };
    let pad = 0.08 * (hi - lo);
    let band = |mask: &[bool], level: f64| -> Vec<(f64, f64)> {
        range
            .clone()
            .map(|t| {
                let y = if mask.get(t).copied().unwrap_or(false) {
                    level
                } else {
                    lo - pad
                };
                (t as f64 * dt, y)
            })
            .collect()
    };
    let mut curves = vec![
        Curve {
            points: range.clone().map(|t| (t as f64 * dt, d.g[t])).collect(),
            color: GREY,
            width: 1,
            label: "return G".into(),
        },
        Curve {
            points: range.clone().map(|t| (t as f64 * dt, d.v[t])).collect(),
            color: PALETTE[0],
            width: 2,
            label: "prediction V".into(),
        },
    ];
    if m.when.is_some() {
        curves.push(Curve {
            points: band(d.when, lo - pad * 0.5),
            color: PALETTE[2],
            width: 1,
            label: "when".into(),
        });
    }
    if let Some(versus) = versus {
        curves.push(Curve {
            points: band(versus, lo - pad * 0.75),
            color: PALETTE[1],
            width: 1,
            label: "versus".into(),
        });
    }
    Panel {
        title,
        x_label: "time (s)",
        y_label: "V and G",
        curves,
        y_range: (lo - pad, hi + pad),
        x_from_zero: false,
        x_range: None,
    }
}

/// One segment of a `segments` measure.
#[derive(Debug, Serialize)]
struct SegmentReport {
    /// The first tick of the segment.
    start_tick: u64,
    /// The world event that began it (`start` for the first), e.g. `change_floor carpet`.
    after: String,
    /// Selected scored ticks in the segment.
    ticks: usize,
    /// Mean prediction, return and `|V − G|` over the first `early` fraction of those ticks.
    prediction_early: Option<f64>,
    return_early: Option<f64>,
    error_early: Option<f64>,
    /// The same over the last `early` fraction.
    prediction_late: Option<f64>,
    return_late: Option<f64>,
    error_late: Option<f64>,
}

/// `measures.NAME` of a `segments` measure.
#[derive(Debug, Serialize)]
struct SegmentsReport {
    demon: String,
    when: Option<String>,
    early: f64,
    segments: Vec<SegmentReport>,
    segments_count: usize,
    /// The largest, over segments, of `|prediction_late − return_late| / |return_late|`: how far
    /// the prediction is, at the end of each segment, from that segment's true level.
    worst_late_level_error: Option<f64>,
    /// The smallest, over the changes, of `Δprediction_late / Δreturn_late` between a segment and
    /// the one before: 1 when the prediction moved as far as the truth did.
    min_adaptation: Option<f64>,
    /// The smallest, over the segments after a change, of `error_early / error_late`: above 1
    /// when the prediction was worse just after the change than at the end of the segment.
    min_early_over_late_error: Option<f64>,
}

fn event_name(e: &ScheduledEvent) -> String {
    match &e.kind {
        EventKind::NegateWeights => "negate_weights".into(),
        EventKind::World(WorldEvent::ChangeFloor(f)) => format!("change_floor {f}"),
        EventKind::World(w) => format!("{w:?}"),
    }
}

fn segments(scenario: &Scenario, m: &Measure, d: &Data<'_>) -> (serde_json::Value, Panel<'static>) {
    let n = d.v.len();
    let mut bounds: Vec<(usize, String)> = vec![(0, "start".into())];
    for e in &scenario.events {
        if matches!(e.kind, EventKind::World(_)) {
            let tick = e.tick as usize;
            let last = bounds.len() - 1;
            if bounds[last].0 == tick {
                bounds[last].1 = if bounds[last].1 == "start" {
                    event_name(e)
                } else {
                    format!("{}, {}", bounds[last].1, event_name(e))
                };
            } else {
                bounds.push((tick, event_name(e)));
            }
        }
    }
    let mut reports = Vec::new();
    let mut visits: Vec<usize> = Vec::new();
    let mut visit_bounds: Vec<usize> = Vec::new();
    for (k, (start, after)) in bounds.iter().enumerate() {
        let end = bounds.get(k + 1).map_or(n, |b| b.0);
        let ticks = d.selected(*start..end);
        let part = ((ticks.len() as f64 * m.early).ceil() as usize).min(ticks.len());
        let early = &ticks[..part];
        let late = &ticks[ticks.len() - part..];
        reports.push(SegmentReport {
            start_tick: *start as u64,
            after: after.clone(),
            ticks: ticks.len(),
            prediction_early: mean_of(early, |t| d.v[t]),
            return_early: mean_of(early, |t| d.g[t]),
            error_early: mean_of(early, |t| (d.v[t] - d.g[t]).abs()),
            prediction_late: mean_of(late, |t| d.v[t]),
            return_late: mean_of(late, |t| d.g[t]),
            error_late: mean_of(late, |t| (d.v[t] - d.g[t]).abs()),
        });
        if k > 0 {
            visit_bounds.push(visits.len());
        }
        visits.extend(ticks);
    }
    let fold_max = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, None) => a,
        (None, b) => b,
    };
    let fold_min = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    };
    let worst_late_level_error = reports
        .iter()
        .map(|s| {
            let (p, g) = (s.prediction_late?, s.return_late?);
            (g.abs() > 1e-12).then(|| (p - g).abs() / g.abs())
        })
        .fold(None, fold_max);
    let min_adaptation = reports
        .windows(2)
        .map(|w| {
            let dp = w[1].prediction_late? - w[0].prediction_late?;
            let dg = w[1].return_late? - w[0].return_late?;
            (dg.abs() > 1e-12).then(|| dp / dg)
        })
        .fold(None, fold_min);
    let min_early_over_late_error = reports
        .iter()
        .skip(1)
        .map(|s| {
            let (e, l) = (s.error_early?, s.error_late?);
            (l > 1e-12).then(|| e / l)
        })
        .fold(None, fold_min);
    let report = SegmentsReport {
        demon: scenario.demons[m.demon].name.clone(),
        when: m.when.as_ref().map(|e| e.text().to_owned()),
        early: m.early,
        segments_count: reports.len(),
        segments: reports,
        worst_late_level_error,
        min_adaptation,
        min_early_over_late_error,
    };
    // Thesis Fig. 6.5: the prediction (bold) and the return (thin) on each visit, the changes
    // marked by vertical lines.
    let (lo, hi) = visits
        .iter()
        .flat_map(|&t| [d.v[t], d.g[t]])
        .fold((0.0f64, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    let hi = if hi > lo { hi } else { lo + 1.0 };
    let pad = 0.08 * (hi - lo);
    let mut curves = vec![
        Curve {
            points: visits
                .iter()
                .enumerate()
                .map(|(i, &t)| (i as f64, d.g[t]))
                .collect(),
            color: GREY,
            width: 1,
            label: "return G (from that visit)".into(),
        },
        Curve {
            points: visits
                .iter()
                .enumerate()
                .map(|(i, &t)| (i as f64, d.v[t]))
                .collect(),
            color: PALETTE[0],
            width: 2,
            label: "prediction".into(),
        },
    ];
    for (k, &b) in visit_bounds.iter().enumerate() {
        curves.push(Curve {
            points: vec![(b as f64, lo - pad), (b as f64, hi + pad)],
            color: PALETTE[1],
            width: 1,
            label: if k == 0 {
                "world changed".into()
            } else {
                String::new()
            },
        });
    }
    let title = format!(
        "{}: {} on each visit ({})",
        m.name,
        report.demon,
        report
            .segments
            .iter()
            .map(|s| s.after.trim_start_matches("change_floor "))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let panel = Panel {
        title,
        x_label: "visit",
        y_label: "V and G",
        curves,
        y_range: (lo - pad, hi + pad),
        x_from_zero: true,
        x_range: None,
    };
    (
        serde_json::to_value(&report).expect("a report serialises"),
        panel,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wall_ahead_is_the_distance_to_the_floors_edge_along_the_heading() {
        let size = [2.0, 2.0];
        assert!((wall_ahead(Pose2::new(1.0, 0.5, 0.0), size) - 1.0).abs() < 1e-12);
        assert!((wall_ahead(Pose2::new(1.5, 0.5, std::f64::consts::PI), size) - 1.5).abs() < 1e-9);
        let diagonal = wall_ahead(Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_4), size);
        assert!((diagonal - 2f64.sqrt()).abs() < 1e-9);
        assert!(
            (wall_ahead(Pose2::new(1.0, 1.8, std::f64::consts::FRAC_PI_2), size) - 0.2).abs()
                < 1e-9
        );
    }

    #[test]
    fn measure_names_are_one_or_two_words() {
        assert!(valid_name("terminations.power"));
        assert!(valid_name("time_to_stop"));
        assert!(!valid_name("a.b.c"));
        assert!(!valid_name("Power"));
        assert!(!valid_name("a."));
    }
}
