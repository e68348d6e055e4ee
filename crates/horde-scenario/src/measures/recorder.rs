//! What a run keeps for its measures while it goes, and the measures computed from it at the end.

use std::collections::BTreeMap;
use std::path::Path;

use super::super::config::Scenario;
use super::super::error::RunError;
use super::super::plot::draw;
use super::super::report::{CheckResult, Series};
use super::scores::{self, Data};
use super::{Measure, MeasureCheck, MeasureKind, segments};
use horde_core::{Expression, SparseVec};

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
            let (z, gamma) = super::super::runner::cumulant_and_gamma(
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
                MeasureKind::Nmse => scores::nmse(scenario, m, &data),
                MeasureKind::Condition => scores::condition(scenario, m, &data),
                MeasureKind::Segments => segments::segments(scenario, m, &data),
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
            .map(|c| judge(c, &reports))
            .collect();
        Ok((group(&scenario.measures.list, reports), checks))
    }
}

/// A check on a measure's number.
fn judge(c: &MeasureCheck, reports: &[serde_json::Value]) -> CheckResult {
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
}

/// The reports under their names in `summary.json`: `EXPERIMENT.PART` grouped under
/// `EXPERIMENT`.
fn group(list: &[Measure], reports: Vec<serde_json::Value>) -> BTreeMap<String, serde_json::Value> {
    let mut grouped: BTreeMap<String, serde_json::Value> = BTreeMap::new();
    for (m, value) in list.iter().zip(reports) {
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
    grouped
}
