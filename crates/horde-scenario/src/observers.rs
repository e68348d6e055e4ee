//! What a run records of its transitions: each [`Observer`] sees every tick the engine plays
//! and, when the run is over ([`Finish::finish`]), writes its files and its part of the typed
//! [`RunReport`] that `summary.json` is written from once.
//!
//! - [`LogObserver`]: `log.csv`, one row per tick (`S_t`, `A_t`, `μ`, the logged `V_t`);
//! - [`Evaluation`]: the evaluated demons' `V_t`, `Z_{t+1}`, `γ_{t+1}` for the offline evaluation
//!   (thesis §3.4's returns are only known at the end), and a moving average of their TD error
//!   for the progress bar;
//! - [`KeptActions`]: the actions (and a demon's UDE) for `[checks.action_after_event]`;
//! - [`StreamKeeper`]: the transitions, for the further passes of `[training]`;
//! - [`BestStaticRows`]: the features and series of `[record] best_static`'s demon;
//! - the pictures ([`Recorder`]), the monitors ([`MonitorRecorder`]) and the `[[measures]]`
//!   ([`MeasureRecorder`]), whose recorders live in their own modules.

use std::borrow::Cow;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::config::Scenario;
use super::engine::{Chosen, Observer, Transition};
use super::error::RunError;
use super::log::LogWriter;
use super::measures::Recorder as MeasureRecorder;
use super::monitors::MonitorRecorder;
use super::pictures::Recorder;
use super::report::{self, RunReport, Series};
use super::robots::ScenarioRobot;
use horde_core::{DemonId, Horde, UnbiasedEma, eval::FeatureRows};
use horde_robot::Observation;

/// The state the run ends in, for the observers' last word.
pub struct RunEnd<'a> {
    pub scenario: &'a Scenario,
    /// `T`, the number of ticks played.
    pub t: u64,
    /// `S_T` and `V_T`.
    pub obs: &'a Observation,
    pub v: &'a [f64],
    pub robot: &'a dyn ScenarioRobot,
    pub horde: &'a Horde,
    pub out: &'a Path,
    /// Wall-clock milliseconds per tick of the loop.
    pub ms_per_tick: f64,
}

/// An observer that writes its part of the report when the run is over.
pub trait Finish: Observer {
    fn finish(&mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError>;
}

/// The observers of a run, in the order they see each tick.
pub struct RunObservers<'s> {
    pub evaluation: Evaluation,
    pub others: Vec<Box<dyn Finish + 's>>,
}

impl<'s> RunObservers<'s> {
    /// Every observer `scenario` asks for, over `n_features` features, writing into `out`.
    pub fn new(scenario: &'s Scenario, n_features: usize, out: &Path) -> Result<Self, RunError> {
        let mut others: Vec<Box<dyn Finish + 's>> =
            vec![Box::new(LogObserver::new(scenario, out)?)];
        if let Some(spec) = &scenario.render {
            others.push(Box::new(Recorder::new(scenario, spec, out)?));
        }
        if let Some(spec) = &scenario.record.monitors {
            others.push(Box::new(Monitoring {
                recorder: MonitorRecorder::new(scenario, spec, out)?,
                kept: KeptActions::new(scenario),
            }));
        }
        if let Some(k) = scenario.record.best_static {
            others.push(Box::new(BestStaticRows::new(scenario, n_features, k)));
        }
        if let Some(recorder) = MeasureRecorder::new(scenario) {
            others.push(Box::new(Measuring {
                recorder: Some(recorder),
                scenario,
            }));
        }
        if scenario.checks.action_after_event.is_some() {
            others.push(Box::new(KeptActions::new(scenario)));
        }
        if scenario.training_passes > 1 {
            others.push(Box::new(StreamKeeper::new(scenario.ticks)));
        }
        Ok(Self {
            evaluation: Evaluation::new(scenario),
            others,
        })
    }

    /// Every observer's last word.
    pub fn finish(mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError> {
        for o in &mut self.others {
            o.finish(end, report)?;
        }
        report.series = self.evaluation.series;
        Ok(())
    }
}

impl Observer for RunObservers<'_> {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        self.others.iter_mut().try_for_each(|o| o.chosen(tick))
    }
    fn transition(&mut self, transition: &Transition<'_>) -> Result<(), RunError> {
        self.evaluation.transition(transition)?;
        self.others
            .iter_mut()
            .try_for_each(|o| o.transition(transition))
    }
}

/// `log.csv`.
pub struct LogObserver<'s> {
    scenario: &'s Scenario,
    writer: Option<LogWriter<BufWriter<std::fs::File>>>,
    path: PathBuf,
    /// The demons whose predictions are logged, and whether they are all of them.
    logged: Vec<usize>,
    all: bool,
}

impl<'s> LogObserver<'s> {
    pub fn new(scenario: &'s Scenario, out: &Path) -> Result<Self, RunError> {
        let logged: Vec<usize> = match (scenario.record.predictions, scenario.record.only_evaluated)
        {
            (false, _) => Vec::new(),
            (true, true) => scenario.evaluated_demons(),
            (true, false) => (0..scenario.demons.len()).collect(),
        };
        let names: Vec<&str> = scenario.legend.names().collect();
        let demon_names: Vec<&str> = logged
            .iter()
            .map(|&k| scenario.demons[k].name.as_str())
            .collect();
        let path = out.join("log.csv");
        let writer = LogWriter::create(&path, &names, &demon_names, scenario.record.flush_every)?;
        Ok(Self {
            scenario,
            writer: Some(writer),
            path,
            all: logged.len() == scenario.demons.len(),
            logged,
        })
    }

    /// The logged predictions of a tick: all of them, or the evaluated demons'.
    fn pick<'a>(&self, predictions: &'a [f64]) -> Cow<'a, [f64]> {
        if self.logged.is_empty() {
            Cow::Borrowed(&[])
        } else if self.all {
            Cow::Borrowed(predictions)
        } else {
            self.logged.iter().map(|&k| predictions[k]).collect()
        }
    }

    fn row(
        &mut self,
        obs: &Observation,
        action: Option<(&str, f64)>,
        v: &[f64],
    ) -> Result<(), RunError> {
        let predictions = self.pick(v);
        let writer = self
            .writer
            .as_mut()
            .expect("the log is open until the run ends");
        writer.write_row(obs.time, &obs.values, action, &predictions)?;
        Ok(())
    }
}

impl Observer for LogObserver<'_> {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        let name = self.scenario.actions.name(tick.a_t).unwrap_or("?");
        self.row(tick.obs_t, Some((name, tick.mu_t)), tick.v_t)
    }
}

impl Finish for LogObserver<'_> {
    fn finish(&mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError> {
        self.row(end.obs, None, end.v)?;
        if let Some(writer) = self.writer.take() {
            writer.finish()?;
        }
        report.log = self.path.clone();
        report.log_rows = end.t + 1;
        Ok(())
    }
}

/// The evaluated demons' series, and a moving average of each one's TD error
/// `|Z' + γ'V' − V|` for the progress bar.
pub struct Evaluation {
    series: Vec<Series>,
    td_error: Vec<UnbiasedEma>,
}

impl Evaluation {
    pub fn new(scenario: &Scenario) -> Self {
        let evaluated = scenario.evaluated_demons();
        Self {
            series: evaluated
                .iter()
                .map(|&k| Series::with_capacity(k, scenario.ticks as usize))
                .collect(),
            td_error: evaluated
                .iter()
                .map(|_| UnbiasedEma::new(0.01).expect("a valid rate"))
                .collect(),
        }
    }

    /// The median over the evaluated demons of their TD error's moving average.
    pub fn median_td_error(&self) -> Option<f64> {
        let mut errors: Vec<f64> = self.td_error.iter().map(UnbiasedEma::value).collect();
        errors.retain(|e| e.is_finite());
        report::median(&mut errors)
    }
}

impl Observer for Evaluation {
    fn transition(&mut self, tr: &Transition<'_>) -> Result<(), RunError> {
        for (s, ema) in self.series.iter_mut().zip(&mut self.td_error) {
            let (z, gamma) = tr.z_gamma(s.demon);
            let v_t = tr.v_t[s.demon];
            let v_tp1 = tr.v_tp1[s.demon];
            s.push(v_t, z, gamma);
            let delta = z + gamma * v_tp1 - v_t;
            if delta.is_finite() {
                ema.update(delta.abs());
            }
        }
        Ok(())
    }
}

/// The actions taken, for `[checks.action_after_event]` and the UDE plot, and the UDE of
/// `while_ude_of`'s demon as the behaviour saw it when it chose.
pub struct KeptActions {
    keep: bool,
    actions: Vec<usize>,
    ude_of: Option<DemonId>,
    ude: Vec<f64>,
}

impl KeptActions {
    pub fn new(scenario: &Scenario) -> Self {
        let check = scenario.checks.action_after_event.as_ref();
        Self {
            keep: check.is_some(),
            actions: Vec::new(),
            ude_of: check
                .and_then(|c| c.while_above.as_ref())
                .map(|w| DemonId(w.demon)),
            ude: Vec::new(),
        }
    }
}

impl Observer for KeptActions {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        if self.keep {
            self.actions.push(tick.a_t);
        }
        if let Some(id) = self.ude_of {
            self.ude.push(tick.horde.ude(id).unwrap_or(0.0));
        }
        Ok(())
    }
}

impl Finish for KeptActions {
    fn finish(&mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError> {
        report.action_event = end
            .scenario
            .checks
            .action_after_event
            .as_ref()
            .map(|c| super::monitors::action_event(c, &self.actions, &self.ude));
        Ok(())
    }
}

/// The monitors (`[record] monitors_every`), with the actions taken (drawn on the UDE plot
/// when they are kept).
pub struct Monitoring {
    recorder: MonitorRecorder,
    kept: KeptActions,
}

impl Observer for Monitoring {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        if self.kept.keep {
            self.kept.actions.push(tick.a_t);
        }
        Ok(())
    }
    fn transition(&mut self, tr: &Transition<'_>) -> Result<(), RunError> {
        self.recorder
            .record(tr.t + 1, tr.scenario.control_period, tr.horde)
    }
}

impl Finish for Monitoring {
    fn finish(&mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError> {
        report.monitors = Some(self.recorder.finish(
            end.scenario,
            end.ms_per_tick,
            &self.kept.actions,
            end.out,
        )?);
        Ok(())
    }
}

/// `[record] best_static`: the features of every tick and the demon's series.
pub struct BestStaticRows {
    rows: FeatureRows,
    series: Series,
}

impl BestStaticRows {
    pub fn new(scenario: &Scenario, n_features: usize, demon: usize) -> Self {
        Self {
            rows: FeatureRows::new(n_features),
            series: Series::with_capacity(demon, scenario.ticks as usize),
        }
    }
}

impl Observer for BestStaticRows {
    fn transition(&mut self, tr: &Transition<'_>) -> Result<(), RunError> {
        self.rows.push(tr.x_t).map_err(|source| RunError::Horde {
            tick: tr.t,
            at: String::new(),
            source,
        })?;
        let (z, gamma) = tr.z_gamma(self.series.demon);
        self.series.push(tr.v_t[self.series.demon], z, gamma);
        Ok(())
    }
}

impl Finish for BestStaticRows {
    fn finish(&mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError> {
        report.best_static = report::best_static(end.scenario, &self.rows, &self.series, end.out)?;
        Ok(())
    }
}

/// The `[[measures]]`.
pub struct Measuring<'s> {
    /// Until the run ends.
    recorder: Option<MeasureRecorder>,
    scenario: &'s Scenario,
}

impl Measuring<'_> {
    fn recorder(&mut self) -> &mut MeasureRecorder {
        self.recorder
            .as_mut()
            .expect("the measures are recorded until the run ends")
    }
}

impl Observer for Measuring<'_> {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        let wall = tick
            .robot
            .sim_view()
            .map(|v| super::measures::wall_ahead(v.pose, v.world.pen().size()));
        let scenario = self.scenario;
        self.recorder()
            .observe(scenario, &tick.obs_t.values, tick.a_t, wall);
        Ok(())
    }
    fn transition(&mut self, tr: &Transition<'_>) -> Result<(), RunError> {
        let scenario = self.scenario;
        self.recorder()
            .learned(scenario, &tr.obs_tp1.values, tr.x_tp1, tr.v_t, tr.v_tp1);
        Ok(())
    }
}

impl Finish for Measuring<'_> {
    fn finish(&mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError> {
        if let Some(recorder) = self.recorder.take() {
            (report.experiments, report.measure_checks) = recorder.finish(end.scenario, end.out)?;
        }
        Ok(())
    }
}

/// The pictures of `[render]`.
impl Observer for Recorder {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        self.tick(tick.t, false, tick.robot, tick.v_t)
    }
}

impl Finish for Recorder {
    fn finish(&mut self, end: &RunEnd<'_>, _report: &mut RunReport) -> Result<(), RunError> {
        self.tick(end.t, true, end.robot, end.v)?;
        for path in Recorder::finish(self) {
            tracing::info!("wrote {}", path.display());
        }
        Ok(())
    }
}

/// The transitions of the run, kept for the further passes of `[training]`.
pub struct StreamKeeper {
    rows: Vec<(Vec<f64>, usize, f64)>,
}

impl StreamKeeper {
    pub fn new(ticks: u64) -> Self {
        Self {
            rows: Vec::with_capacity(ticks as usize + 1),
        }
    }
}

impl Observer for StreamKeeper {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        self.rows
            .push((tick.obs_t.values.clone(), tick.a_t, tick.mu_t));
        Ok(())
    }
}

impl Finish for StreamKeeper {
    fn finish(&mut self, end: &RunEnd<'_>, report: &mut RunReport) -> Result<(), RunError> {
        let mut rows = std::mem::take(&mut self.rows);
        rows.push((end.obs.values.clone(), 0, 1.0));
        report.stream = Some(rows);
        Ok(())
    }
}
