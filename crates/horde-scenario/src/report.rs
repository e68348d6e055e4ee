//! Offline evaluation of a run and its reports (thesis §5.4): `summary.json`,
//! `metrics.csv` (the learning curves), `demons.csv` (one row per evaluated demon) and, when
//! enabled, PNG plots.
//!
//! For each evaluated demon the run records its predictions `V_t`, cumulants `Z_{t+1}` and
//! terminations `γ_{t+1}`; once the run is over the returns `G_t` are computed backwards with
//! [`horde::eval::returns`](horde_core::eval::returns), and only the prefix whose returns are
//! reliable ([`reliable_len`](horde_core::eval::reliable_len), the weight of the truncated
//! tail at most 1 %) is scored. The run is cut into `checkpoints` equal windows; at each:
//!
//! - `nmse` of a demon is the mean squared error `(V_t − G_t)²` over the window just ended,
//!   divided by the variance of its returns over the whole scored prefix — the fraction of the
//!   variance it does not explain at that point of learning (thesis Fig. 5.6);
//! - `nmse_cumulative` is [`horde::eval::nmse`](horde_core::eval::nmse) over every tick so
//!   far (the thesis's `NMSE(T)`).
//!
//! The median and the mean are over the demons whose NMSE is defined (returns not constant,
//! predictions finite). `[checks]` are judged on the last window.
//!
//! The cumulants and terminations are those of each demon's question, evaluated on the recorded
//! observations and features — with one approximation: a cumulant that reads another demon's
//! prediction (`cumulant = { prediction = "…" }`) is scored against that demon's *recorded*
//! prediction at `t+1`, made after its update of tick `t`, where the learner saw the one made
//! before it. The two differ by one update of the other demon's weights.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::config::{Overrides, Scenario};
use super::error::RunError;
use super::log::{LogData, ReadOptions};
use super::runner::{cumulant_and_gamma, prediction_inputs, write_file};
use horde_core::eval;
use horde_core::{DemonId, DemonStatus, SparseVec};

/// The weight of the truncated tail of a return beyond which it is not scored.
pub const RETURN_TOLERANCE: f64 = 0.01;

/// What the run recorded for one evaluated demon: `v[t] = V_t`, `z[t] = Z_{t+1}` and the
/// terminations `γ_{t+1}` — stored once when they are constant (the usual case), so a demon
/// costs 16 bytes a tick.
#[derive(Clone, Debug, Default)]
pub struct Series {
    /// The demon's index in the scenario.
    pub demon: usize,
    pub v: Vec<f64>,
    pub z: Vec<f64>,
    /// `γ_{t+1}` of each tick, empty while every one so far equals `first_gamma`.
    gamma: Vec<f64>,
    first_gamma: Option<f64>,
}

impl Series {
    pub fn with_capacity(demon: usize, n: usize) -> Self {
        Self {
            demon,
            v: Vec::with_capacity(n),
            z: Vec::with_capacity(n),
            gamma: Vec::new(),
            first_gamma: None,
        }
    }

    pub fn push(&mut self, v: f64, z: f64, gamma: f64) {
        self.v.push(v);
        self.z.push(z);
        match self.first_gamma {
            None => self.first_gamma = Some(gamma),
            Some(g) if self.gamma.is_empty() && g.to_bits() == gamma.to_bits() => {}
            Some(g) => {
                if self.gamma.is_empty() {
                    self.gamma = vec![g; self.v.len() - 1];
                }
                self.gamma.push(gamma);
            }
        }
    }

    /// `γ_{t+1}` of every tick.
    pub fn gammas(&self) -> Vec<f64> {
        if self.gamma.is_empty() {
            vec![self.first_gamma.unwrap_or(0.0); self.v.len()]
        } else {
            self.gamma.clone()
        }
    }
}

/// One checkpoint of the learning curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub tick: u64,
    pub seconds: f64,
    pub median_nmse: Option<f64>,
    pub mean_nmse: Option<f64>,
    pub median_nmse_cumulative: Option<f64>,
    pub mean_nmse_cumulative: Option<f64>,
    /// How many demons have a defined NMSE at this checkpoint.
    pub defined: usize,
}

/// One evaluated demon at the end of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DemonReport {
    pub name: String,
    pub final_nmse: Option<f64>,
    pub cumulative_nmse: Option<f64>,
    /// How many ticks were scored (the reliable prefix).
    pub scored_ticks: usize,
    /// The window NMSE at each checkpoint.
    pub curve: Vec<Option<f64>>,
}

/// The result of the offline evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub checkpoints: Vec<Checkpoint>,
    pub demons: Vec<DemonReport>,
}

/// A diverged demon, as the summary lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DivergedDemon {
    pub name: String,
    pub tick: u64,
    pub fault: String,
}

/// One declared check and how it went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CheckResult {
    pub check: String,
    pub limit: f64,
    pub value: Option<f64>,
    pub passed: bool,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub scenario: String,
    pub scenario_file: String,
    pub seed: u64,
    pub robot: String,
    pub ticks: u64,
    pub control_period: f64,
    pub simulated_seconds: f64,
    pub wall_seconds: f64,
    pub ticks_per_second: f64,
    pub demons: usize,
    pub fast_demons: usize,
    pub evaluated_demons: usize,
    pub diverged: usize,
    pub diverged_demons: Vec<DivergedDemon>,
    pub overruns: u64,
    pub missed_cycles: u64,
    pub log: String,
    pub log_rows: u64,
    pub checkpoints: Vec<Checkpoint>,
    pub checks: Vec<CheckResult>,
    pub passed: bool,
    /// The `[control_test]` episodes, when the scenario has them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub control: Option<super::control::ControlSummary>,
    /// `[record] best_static`: the demon against its best static weights.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub best_static: Option<BestStatic>,
    /// The `[[measures]]`, one object per experiment (e.g. `"time_to_stop": {…}`), at the top
    /// level of `summary.json`.
    #[serde(flatten)]
    pub experiments: std::collections::BTreeMap<String, serde_json::Value>,
    /// `[record] monitors_every`: the demons' RUPEE and UDE over the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub monitors: Option<super::monitors::MonitorSummary>,
    /// `[checks.action_after_event]`: how often an action was chosen around an event.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action_event: Option<super::monitors::ActionEvent>,
    /// Behaviour `excursions`: the tests' scores (thesis §8.4.1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub excursions: Option<serde_json::Value>,
}

/// A finished run, as its observers and the run loop filled it in: what `summary.json` and the
/// other reports are written from, once.
#[derive(Clone, Debug, Default)]
pub struct RunReport {
    /// The evaluated demons' predictions, cumulants and γ, tick by tick.
    pub series: Vec<Series>,
    pub ticks: u64,
    pub wall_seconds: f64,
    pub overruns: u64,
    pub missed_cycles: u64,
    pub log: PathBuf,
    pub log_rows: u64,
    pub robot: String,
    pub fast_demons: usize,
    pub diverged: Vec<(String, DemonStatus)>,
    pub control: Option<super::control::ControlSummary>,
    pub best_static: Option<BestStatic>,
    /// The `[[measures]]`' reports, by experiment, and the `[checks]` on them.
    pub experiments: std::collections::BTreeMap<String, serde_json::Value>,
    pub measure_checks: Vec<CheckResult>,
    /// The monitors' summary and the results of their checks.
    pub monitors: Option<(super::monitors::MonitorSummary, Vec<CheckResult>)>,
    /// `[checks.action_after_event]`, measured and judged.
    pub action_event: Option<(super::monitors::ActionEvent, Vec<CheckResult>)>,
    /// Behaviour `excursions`' scores.
    pub excursions: Option<serde_json::Value>,
    /// The run's transitions `(S_t, A_t, μ_t)`, for the further passes of `[training]` (not
    /// reported).
    pub stream: Option<Vec<(Vec<f64>, usize, f64)>>,
}

/// A demon's predictions against those of the best static weights for its returns, over the
/// scored part of the run (thesis Fig. 5.3: the learned 8 s Light3 prediction approaches the
/// best static one after about 90 minutes).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestStatic {
    pub demon: String,
    /// Ticks scored (the returns of the rest are truncated).
    pub scored_ticks: usize,
    /// CGLS iterations used to fit the static weights.
    pub iterations: usize,
    /// NMSE of the static weights' predictions over the whole scored run: the floor that any
    /// fixed weights over these features can reach.
    pub nmse_static: Option<f64>,
    /// NMSE of the learned predictions and of the static ones in the last evaluation window.
    pub nmse_learned_last_window: Option<f64>,
    pub nmse_static_last_window: Option<f64>,
}

/// Fits the best static weights to demon `series`'s returns over the features `rows` of the run,
/// writes `best_static.png` (the last minute of the scored run: return, learned and static
/// predictions) and returns the comparison. `None` when no tick can be scored.
pub fn best_static(
    scenario: &Scenario,
    rows: &eval::FeatureRows,
    series: &Series,
    out: &Path,
) -> Result<Option<BestStatic>, RunError> {
    let gammas = series.gammas();
    let g = eval::returns(&series.z, &gammas);
    let scored = eval::reliable_len(&gammas, RETURN_TOLERANCE).min(series.v.len());
    if scored < 2 {
        return Ok(None);
    }
    let g = &g[..scored];
    let (w, iterations) =
        eval::best_static_weights_cg(rows, g, 0.0, 1e-4, 200).map_err(RunError::BestStatic)?;
    let v_static: Vec<f64> = (0..scored).map(|t| rows.dot(t, &w)).collect();
    let v = &series.v[..scored];
    let window = (scored / scenario.record.checkpoints.max(1)).max(1);
    let var = variance(g);
    let window_nmse = |p: &[f64]| -> Option<f64> {
        let var = var.filter(|&v| v > 0.0)?;
        let k = scored - window;
        let mse = p[k..]
            .iter()
            .zip(&g[k..])
            .map(|(p, g)| (p - g).powi(2))
            .sum::<f64>()
            / window as f64;
        mse.is_finite().then_some(mse / var)
    };
    let report = BestStatic {
        demon: scenario.demons[series.demon].name.clone(),
        scored_ticks: scored,
        iterations,
        nmse_static: eval::nmse(&v_static, g),
        nmse_learned_last_window: window_nmse(v),
        nmse_static_last_window: window_nmse(&v_static),
    };
    if scenario.record.plots {
        super::plot::best_static_plot(
            scenario,
            &report,
            v,
            &v_static,
            g,
            &out.join("best_static.png"),
        )?;
    }
    Ok(Some(report))
}

/// The median of the finite values (sorts them in place); `None` when there are none.
pub fn median(values: &mut Vec<f64>) -> Option<f64> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    })
}

fn mean(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
}

fn variance(g: &[f64]) -> Option<f64> {
    let m = mean(g)?;
    Some(g.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / g.len() as f64)
}

/// The checkpoint ticks of a run of `ticks` ticks: `k · ticks / n` for `k = 1..=n`.
pub fn checkpoint_ticks(ticks: u64, n: usize) -> Vec<u64> {
    let n = (n as u64).clamp(1, ticks.max(1));
    let mut out: Vec<u64> = (1..=n).map(|k| k * ticks / n).collect();
    out.dedup();
    out
}

/// Evaluates the recorded series (see the [module documentation](self)) at the scenario's
/// checkpoints.
pub fn evaluate(
    scenario: &Scenario,
    series: &[Series],
    ticks: u64,
    control_period: f64,
) -> Evaluation {
    evaluate_with(
        scenario,
        series,
        ticks,
        control_period,
        scenario.record.checkpoints,
    )
}

/// [`evaluate`] with `checkpoints` windows.
pub fn evaluate_with(
    scenario: &Scenario,
    series: &[Series],
    ticks: u64,
    control_period: f64,
    checkpoints: usize,
) -> Evaluation {
    let at = checkpoint_ticks(ticks, checkpoints);
    let mut demons = Vec::with_capacity(series.len());
    for s in series {
        let gammas = s.gammas();
        let g = eval::returns(&s.z, &gammas);
        let scored = eval::reliable_len(&gammas, RETURN_TOLERANCE).min(s.v.len());
        let finite = s.v[..scored].iter().all(|v| v.is_finite());
        let var = variance(&g[..scored]).filter(|&v| v > 0.0 && finite);
        let mut curve = Vec::with_capacity(at.len());
        let mut cumulative_curve = Vec::with_capacity(at.len());
        let mut start = 0usize;
        for &end in &at {
            let end = (end as usize).min(scored);
            let window = var.and_then(|var| {
                (end > start).then(|| {
                    let mse = s.v[start..end]
                        .iter()
                        .zip(&g[start..end])
                        .map(|(v, g)| (v - g) * (v - g))
                        .sum::<f64>()
                        / (end - start) as f64;
                    mse / var
                })
            });
            let cumulative = if finite && end > 0 {
                eval::nmse(&s.v[..end], &g[..end])
            } else {
                None
            };
            curve.push(window);
            cumulative_curve.push(cumulative);
            start = start.max(end);
        }
        demons.push((
            DemonReport {
                name: scenario.demons[s.demon].name.clone(),
                final_nmse: curve.last().copied().flatten(),
                cumulative_nmse: cumulative_curve.last().copied().flatten(),
                scored_ticks: scored,
                curve,
            },
            cumulative_curve,
        ));
    }
    let checkpoints = at
        .iter()
        .enumerate()
        .map(|(k, &tick)| {
            let mut window: Vec<f64> = demons.iter().filter_map(|d| d.0.curve[k]).collect();
            let mut cumulative: Vec<f64> = demons.iter().filter_map(|d| d.1[k]).collect();
            let window_mean = mean(&window);
            let cumulative_mean = mean(&cumulative);
            let defined = window.len();
            Checkpoint {
                tick,
                seconds: tick as f64 * control_period,
                median_nmse: median(&mut window),
                mean_nmse: window_mean,
                median_nmse_cumulative: median(&mut cumulative),
                mean_nmse_cumulative: cumulative_mean,
                defined,
            }
        })
        .collect();
    Evaluation {
        checkpoints,
        demons: demons.into_iter().map(|d| d.0).collect(),
    }
}

/// About `n` round tick values (1, 2 or 5 times a power of ten apart) within `[lo, hi]`.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Judges the declared checks on the last checkpoint.
pub fn judge(
    scenario: &Scenario,
    evaluation: &Evaluation,
    diverged: usize,
    ticks_per_second: Option<f64>,
) -> Vec<CheckResult> {
    let last = evaluation.checkpoints.last();
    let c = &scenario.checks;
    let mut out = Vec::new();
    let mut at_most = |check: &str, limit: Option<f64>, value: Option<f64>| {
        if let Some(limit) = limit {
            out.push(CheckResult {
                check: check.to_owned(),
                limit,
                value,
                passed: value.is_some_and(|v| v <= limit),
            });
        }
    };
    at_most(
        "median_nmse_at_most",
        c.median_nmse_at_most,
        last.and_then(|l| l.median_nmse),
    );
    at_most(
        "mean_nmse_at_most",
        c.mean_nmse_at_most,
        last.and_then(|l| l.mean_nmse),
    );
    at_most(
        "diverged_at_most",
        c.diverged_at_most.map(|d| d as f64),
        Some(diverged as f64),
    );
    if let (Some(limit), Some(tps)) = (c.ticks_per_second_at_least, ticks_per_second) {
        out.push(CheckResult {
            check: "ticks_per_second_at_least".into(),
            limit,
            value: Some(tps),
            passed: tps >= limit,
        });
    }
    out
}

/// Judges the checks of a `[control_test]`: a check on episodes that did not run fails.
pub fn judge_control(
    scenario: &Scenario,
    control: Option<&super::control::ControlSummary>,
) -> Vec<CheckResult> {
    let c = &scenario.checks;
    let mut out = Vec::new();
    if let Some(limit) = c.control_successes_at_least {
        let value = control.map(|s| s.greedy_successes as f64);
        out.push(CheckResult {
            check: "control_successes_at_least".into(),
            limit: limit as f64,
            value,
            passed: value.is_some_and(|v| v >= limit as f64),
        });
    }
    if let Some(limit) = c.behaviour_successes_at_most {
        let value = control.and_then(|s| s.behaviour_successes.map(|b| b as f64));
        out.push(CheckResult {
            check: "behaviour_successes_at_most".into(),
            limit: limit as f64,
            value,
            passed: value.is_some_and(|v| v <= limit as f64),
        });
    }
    out
}

/// Writes `summary.json`, `metrics.csv`, `demons.csv` and the plots of a finished run.
pub fn write_reports(
    scenario: &Scenario,
    facts: &RunReport,
    out: &Path,
) -> Result<Summary, RunError> {
    let series = &facts.series;
    let evaluation = evaluate(scenario, series, facts.ticks, scenario.control_period);
    let ticks_per_second = facts.ticks as f64 / facts.wall_seconds.max(1e-9);
    let mut checks = judge(
        scenario,
        &evaluation,
        facts.diverged.len(),
        Some(ticks_per_second),
    );
    checks.extend(judge_control(scenario, facts.control.as_ref()));
    checks.extend(facts.measure_checks.iter().cloned());
    if let Some((_, monitor_checks)) = &facts.monitors {
        checks.extend(monitor_checks.iter().cloned());
    }
    if let Some((_, action_checks)) = &facts.action_event {
        checks.extend(action_checks.iter().cloned());
    }
    let summary = Summary {
        scenario: scenario.name.clone(),
        scenario_file: scenario.origin.clone(),
        seed: scenario.seed,
        robot: facts.robot.clone(),
        ticks: facts.ticks,
        control_period: scenario.control_period,
        simulated_seconds: facts.ticks as f64 * scenario.control_period,
        wall_seconds: facts.wall_seconds,
        ticks_per_second,
        demons: scenario.demons.len(),
        fast_demons: facts.fast_demons,
        evaluated_demons: series.len(),
        diverged: facts.diverged.len(),
        diverged_demons: facts
            .diverged
            .iter()
            .map(|(name, status)| match status {
                DemonStatus::Diverged { tick, fault } => DivergedDemon {
                    name: name.clone(),
                    tick: *tick,
                    fault: fault.to_string(),
                },
                DemonStatus::Learning => DivergedDemon {
                    name: name.clone(),
                    tick: 0,
                    fault: String::new(),
                },
            })
            .collect(),
        overruns: facts.overruns,
        missed_cycles: facts.missed_cycles,
        log: facts.log.display().to_string(),
        log_rows: facts.log_rows,
        checkpoints: evaluation.checkpoints.clone(),
        passed: checks.iter().all(|c| c.passed),
        checks,
        control: facts.control.clone(),
        best_static: facts.best_static.clone(),
        experiments: facts.experiments.clone(),
        monitors: facts.monitors.as_ref().map(|m| m.0.clone()),
        action_event: facts.action_event.as_ref().map(|a| a.0.clone()),
        excursions: facts.excursions.clone(),
    };
    write_file(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&summary)
            .expect("a summary serialises")
            .as_bytes(),
    )?;
    write_metrics(&evaluation, &out.join("metrics.csv"))?;
    write_demons(&evaluation, &out.join("demons.csv"))?;
    if scenario.record.plots {
        super::plot::write_plots(&evaluation, series, scenario, out)?;
    }
    Ok(summary)
}

fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), super::log::format_number)
}

/// How many demons' curves `metrics.csv` carries beside the aggregates.
const CURVES_IN_METRICS: usize = 4;

fn write_metrics(evaluation: &Evaluation, path: &Path) -> Result<(), RunError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let few: Vec<&DemonReport> = evaluation.demons.iter().take(CURVES_IN_METRICS).collect();
    let mut header: Vec<String> = [
        "tick",
        "seconds",
        "median_nmse",
        "mean_nmse",
        "median_nmse_cumulative",
        "mean_nmse_cumulative",
        "defined",
    ]
    .map(String::from)
    .to_vec();
    header.extend(few.iter().map(|d| format!("nmse:{}", d.name)));
    w.write_record(&header).expect("writing to memory");
    for (k, c) in evaluation.checkpoints.iter().enumerate() {
        let mut row = vec![
            c.tick.to_string(),
            super::log::format_number(c.seconds),
            cell(c.median_nmse),
            cell(c.mean_nmse),
            cell(c.median_nmse_cumulative),
            cell(c.mean_nmse_cumulative),
            c.defined.to_string(),
        ];
        row.extend(few.iter().map(|d| cell(d.curve[k])));
        w.write_record(&row).expect("writing to memory");
    }
    write_file(path, &w.into_inner().expect("writing to memory"))
}

fn write_demons(evaluation: &Evaluation, path: &Path) -> Result<(), RunError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["demon", "final_nmse", "cumulative_nmse", "scored_ticks"])
        .expect("writing to memory");
    for d in &evaluation.demons {
        w.write_record([
            d.name.clone(),
            cell(d.final_nmse),
            cell(d.cumulative_nmse),
            d.scored_ticks.to_string(),
        ])
        .expect("writing to memory");
    }
    write_file(path, &w.into_inner().expect("writing to memory"))
}

/// The evaluation of a run directory, recomputed from its log (`horde eval RUN_DIR`).
#[derive(Clone, Debug)]
pub struct RunEvaluation {
    pub scenario: Scenario,
    pub evaluation: Evaluation,
    pub checks: Vec<CheckResult>,
    /// The log's last line, when it was cut short.
    pub truncated_line: Option<u64>,
    pub ticks: u64,
}

/// Recomputes the evaluation of a run from `run_dir/log.csv` (with its predictions) and
/// `run_dir/scenario.toml`: the same numbers as the run's summary, since the log holds every
/// prediction as the run made it.
pub fn evaluate_run_dir(run_dir: &Path) -> Result<RunEvaluation, RunError> {
    let log_path = run_dir.join("log.csv");
    let log = LogData::read(
        &log_path,
        &ReadOptions {
            keep_predictions: true,
            ..ReadOptions::default()
        },
    )?;
    // The run's length is its log's, and its seed the one it ran with (a `--ticks` or `--seed`
    // given to the run is not in its scenario).
    let run_file = super::runner::RunFile::read(run_dir).ok();
    let overrides = Overrides {
        replay_log: Some(log_path.clone()),
        ticks: Some(log.len().saturating_sub(1).max(1) as u64),
        seed: run_file.as_ref().map(|r| r.seed),
    };
    let scenario = match &run_file {
        Some(r) => r.parse_scenario(run_dir, &overrides)?,
        None => super::config::parse(&run_dir.join("scenario.toml"), &overrides)?,
    };
    let replay = scenario.replay().expect("evaluated as a replay");
    // The log may hold every demon's prediction or only the evaluated demons' (`[record]
    // predictions_of = "evaluated"`); a demon without a column reads NaN.
    let columns: Vec<Option<usize>> = scenario
        .demons
        .iter()
        .map(|d| log.prediction_names.iter().position(|p| *p == d.name))
        .collect();
    if let Some(&k) = scenario
        .evaluated_demons()
        .iter()
        .find(|&&k| columns[k].is_none())
    {
        return Err(RunError::PredictionNotRecorded {
            log: log_path.clone(),
            demon: scenario.demons[k].name.clone(),
        });
    }
    let features = scenario.feature_function();
    let ticks = scenario.ticks;
    let evaluated = scenario.evaluated_demons();
    let mut series: Vec<Series> = evaluated
        .iter()
        .map(|&k| Series::with_capacity(k, ticks as usize))
        .collect();
    let mut x_tp1 = SparseVec::zeros(features.n());
    let preds = |row: usize| -> Vec<f64> {
        let p = log.predictions(row);
        columns
            .iter()
            .map(|c| c.map_or(f64::NAN, |c| p[c]))
            .collect()
    };
    let mut predictions_t = preds(0);
    for t in 0..ticks as usize {
        let obs_tp1 = replay.observation(t + 1);
        let inputs = prediction_inputs(&scenario, |id: DemonId| predictions_t[id.0]);
        features
            .encode(&obs_tp1.values, &inputs, &mut x_tp1)
            .map_err(|source| RunError::Horde {
                tick: t as u64 + 1,
                at: format!(" ({} line {})", log_path.display(), log.line(t + 1)),
                source,
            })?;
        let predictions_tp1 = preds(t + 1);
        for s in &mut series {
            let (z, gamma) = cumulant_and_gamma(
                &scenario,
                s.demon,
                &obs_tp1.values,
                &x_tp1,
                &predictions_tp1,
            );
            s.push(predictions_t[s.demon], z, gamma);
        }
        predictions_t = predictions_tp1;
    }
    let evaluation = evaluate(&scenario, &series, ticks, scenario.control_period);
    let diverged = (0..scenario.demons.len())
        .filter(|&k| columns[k].is_some() && !predictions_t[k].is_finite())
        .count();
    let checks = judge(&scenario, &evaluation, diverged, None);
    Ok(RunEvaluation {
        truncated_line: log.truncated.as_ref().map(|t| t.line),
        scenario,
        evaluation,
        checks,
        ticks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_checkpoints() {
        assert_eq!(median(&mut vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut vec![4.0, 1.0, f64::NAN, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&mut vec![]), None);
        assert_eq!(checkpoint_ticks(100, 4), [25, 50, 75, 100]);
        assert_eq!(checkpoint_ticks(3, 10), [1, 2, 3]);
        assert_eq!(
            nice_ticks(0.0, 1.0, 5),
            [0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(
            nice_ticks(0.0, 600.0, 8),
            [0.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0]
        );
        assert!(nice_ticks(1.0, 1.0, 5).is_empty());
    }

    #[test]
    fn a_series_stores_a_constant_termination_once() {
        let mut s = Series::with_capacity(0, 4);
        s.push(0.0, 1.0, 0.5);
        s.push(0.0, 1.0, 0.5);
        assert_eq!(s.gammas(), [0.5, 0.5]);
        assert!(s.gamma.is_empty());
        s.push(0.0, 1.0, 0.0);
        s.push(0.0, 1.0, 0.5);
        assert_eq!(s.gammas(), [0.5, 0.5, 0.0, 0.5]);
    }
}
