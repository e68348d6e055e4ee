//! The lockstep runner (DESIGN.md, "one lockstep tick"). Each tick `t`:
//!
//! 1. scheduled events of tick `t` happen (e.g. every weight negated);
//! 2. the behaviour picks `A_t` from `S_t`, with its probability `μ(A_t|S_t)`;
//! 3. row `t` of the log is written: `S_t`, `A_t`, `μ`, and every prediction `V_t`;
//! 4. the robot carries out `A_t` for one control period and returns `S_{t+1}`;
//! 5. the features `x_{t+1}` are computed from `S_{t+1}` (and, for predictive features, the
//!    predictions `V_t`);
//! 6. the Horde learns from the transition `(x_t, A_t, x_{t+1})`, giving `V_{t+1}`;
//! 7. for the evaluated demons, `Z_{t+1}` and `γ_{t+1}` are recorded for the offline evaluation.
//!
//! In simulation and replay nothing depends on the wall clock, so the same scenario and seed give
//! the same log, byte for byte. With `realtime`, each tick is paced to the control period; a tick
//! that overruns it is counted (the robot keeps its last command, SPEC §5).

use std::borrow::Cow;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::behaviour::{Behaviour, BehaviourSpec};
use super::config::{EventKind, RobotFile, Scenario};
use super::error::RunError;
use super::log::LogWriter;
use super::report::{self, Series, Summary};
use super::robots::{RobotSpec, ScenarioRobot, build_robot};
use horde_core::features::FeatureFunction;
use horde_core::{DemonId, Horde, Signals, SparseVec, Step, UnbiasedEma};
use horde_robot::Command;

/// A demon whose prediction exceeds this many times the largest return its question allows
/// (`max|Z| / (1 − max γ)`, at least 1) has run away: the prediction is still finite but far
/// beyond anything the returns could justify (the GQ(λ) light-seeking demon with unbounded traces
/// reached 2·10¹³ against a bound of 10⁴). It is frozen and reported as diverged, so that its
/// predictions feed no other demon and `[checks] diverged_at_most` sees it.
const RUNAWAY: f64 = 1000.0;

/// A run directory's `run.json`: the seed and length the run was started with (the command line
/// may have changed those of its `scenario.toml`), and where the scenario's relative paths (a
/// `[world] pen` file, a replay's `log`) start.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RunFile {
    pub scenario: String,
    pub seed: u64,
    pub ticks: u64,
    /// The directory of the scenario file the run was started from (absolute; absent for a
    /// scenario read from elsewhere, and in run directories written before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_dir: Option<PathBuf>,
}

impl RunFile {
    /// Reads `run_dir/run.json`.
    pub fn read(run_dir: &Path) -> std::io::Result<Self> {
        let bytes = std::fs::read(run_dir.join("run.json"))?;
        serde_json::from_slice(&bytes).map_err(std::io::Error::other)
    }

    /// Parses `run_dir/scenario.toml` with its relative paths taken from the scenario's own
    /// directory when that still exists (else from the run directory).
    pub fn parse_scenario(
        &self,
        run_dir: &Path,
        overrides: &super::Overrides,
    ) -> Result<super::Scenario, super::ScenarioError> {
        let path = run_dir.join("scenario.toml");
        match self.scenario_dir.as_deref().filter(|d| d.is_dir()) {
            Some(base) => super::config::parse_from(&path, base, overrides),
            None => super::parse(&path, overrides),
        }
    }
}

/// How a run reports its progress while it runs (the binary draws a progress bar with it).
pub trait Progress {
    /// The run starts; it will take `ticks` ticks.
    fn start(&mut self, ticks: u64) {
        let _ = ticks;
    }
    /// Every few ticks.
    fn update(&mut self, status: &ProgressStatus) {
        let _ = status;
    }
    /// The loop is over (the reports are being written).
    fn finish(&mut self) {}
}

/// What [`Progress::update`] is told.
#[derive(Clone, Debug)]
pub struct ProgressStatus {
    pub tick: u64,
    pub ticks: u64,
    pub simulated_seconds: f64,
    /// Seconds of wall-clock time since the loop started.
    pub wall_seconds: f64,
    /// The median, over the evaluated demons, of a moving average of `|Z' + γ'V' − V|` (a TD
    /// error of the recorded predictions: the returns themselves are only known at the end).
    pub median_td_error: Option<f64>,
}

/// A [`Progress`] that reports nothing.
#[derive(Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The output directory: created, and must not already hold files.
    pub out: PathBuf,
    /// Pace each tick to the control period.
    pub realtime: bool,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    pub summary: Summary,
    pub out: PathBuf,
}

impl RunOutcome {
    /// Whether every declared check passed.
    pub fn passed(&self) -> bool {
        self.summary.passed
    }
}

/// Runs a validated scenario on the robot it names, writing the log and reports into
/// `options.out`.
pub fn run(
    scenario: &Scenario,
    options: &RunOptions,
    progress: &mut dyn Progress,
) -> Result<RunOutcome, RunError> {
    let mut robot = build_robot(&scenario.robot, scenario.seed)
        .map_err(|source| RunError::Robot { tick: 0, source })?;
    run_with_robot(scenario, robot.as_mut(), options, progress)
}

/// Creates `out` (and its parents), refusing a directory that already holds files.
fn prepare_out(out: &Path) -> Result<(), RunError> {
    if out.is_dir()
        && std::fs::read_dir(out)
            .map(|mut d| d.next().is_some())
            .unwrap_or(true)
    {
        return Err(RunError::OutputExists(out.to_owned()));
    }
    std::fs::create_dir_all(out).map_err(|source| RunError::Write {
        path: out.to_owned(),
        source,
    })
}

pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(bytes))
        .map_err(|source| RunError::Write {
            path: path.to_owned(),
            source,
        })
}

/// The inputs `prediction:NAME` of the feature function, read from `prediction`: a demon's
/// prediction that is not finite (it diverged) is fed as 0.
pub(crate) fn prediction_inputs(
    scenario: &Scenario,
    prediction: impl Fn(DemonId) -> f64,
) -> Vec<f64> {
    scenario
        .prediction_inputs
        .iter()
        .map(|p| {
            let v = prediction(p.demon);
            if v.is_finite() { v } else { 0.0 }
        })
        .collect()
}

/// `Z_{t+1}` and `γ_{t+1}` of demon `k` at observation `S_{t+1}`.
pub(crate) fn cumulant_and_gamma(
    scenario: &Scenario,
    k: usize,
    obs_tp1: &[f64],
    x_tp1: &SparseVec,
    predictions_tp1: &[f64],
) -> (f64, f64) {
    let signals = Signals {
        channels: obs_tp1,
        features: x_tp1,
        predictions: predictions_tp1,
    };
    let q = &scenario.demons[k].question;
    let gamma = q.termination.gamma(&signals);
    (q.cumulant.value(&signals, gamma), gamma)
}

/// Runs a validated scenario on `robot` (the robot [`run`] builds, or any other: tests drive a
/// [`ScriptedRobot`](horde_robot::ScriptedRobot)).
pub fn run_with_robot(
    scenario: &Scenario,
    robot: &mut dyn ScenarioRobot,
    options: &RunOptions,
    progress: &mut dyn Progress,
) -> Result<RunOutcome, RunError> {
    let out = &options.out;
    // The robot must be the one the scenario was validated against.
    if !robot.legend().names().eq(scenario.legend.names())
        || robot.actions().names() != scenario.actions.names()
    {
        return Err(RunError::Other(format!(
            "robot `{}` does not have the channels and actions the scenario was validated \
             against (the names or their order differ)",
            robot.legend().robot()
        )));
    }
    prepare_out(out)?;
    write_file(&out.join("scenario.toml"), scenario.source.as_bytes())?;
    // What the command line changed (`--seed`, `--ticks`), for `horde eval` of this directory.
    let run_file = RunFile {
        scenario: scenario.name.clone(),
        seed: scenario.seed,
        ticks: scenario.ticks,
        scenario_dir: Path::new(&scenario.origin)
            .parent()
            .map(|d| {
                if d.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    d
                }
            })
            .and_then(|d| d.canonicalize().ok()),
    };
    write_file(
        &out.join("run.json"),
        serde_json::to_string_pretty(&run_file)
            .expect("a run file serialises")
            .as_bytes(),
    )?;
    let robot_file = RobotFile {
        legend: robot.legend().clone(),
        actions: Some(robot.actions().clone()),
    };
    write_file(
        &out.join("robot.json"),
        serde_json::to_string_pretty(&robot_file)
            .expect("a legend serialises")
            .as_bytes(),
    )?;

    let features: FeatureFunction = scenario.feature_function();
    let mut horde: Horde = scenario.build_horde(features.n());
    // Test excursions (thesis §8.4.1): no learning during the tests and the recovery.
    let mut excursions = super::excursions::Excursions::new(scenario);
    if excursions.is_some() {
        horde.set_gaps(true);
    }
    let replay = scenario.replay();
    let mut behaviour = Behaviour::new(&scenario.behaviour, scenario.actions.len(), replay);
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
    let names: Vec<&str> = scenario.legend.names().collect();
    let evaluated = scenario.evaluated_demons();
    let logged_demons: Vec<usize> =
        match (scenario.record.predictions, scenario.record.only_evaluated) {
            (false, _) => Vec::new(),
            (true, true) => evaluated.clone(),
            (true, false) => (0..scenario.demons.len()).collect(),
        };
    let demon_names: Vec<&str> = logged_demons
        .iter()
        .map(|&k| scenario.demons[k].name.as_str())
        .collect();
    let logged: &[&str] = &demon_names;
    // The logged predictions of a tick: all of them, or the evaluated demons'.
    let all_logged = logged_demons.len() == scenario.demons.len();
    fn pick<'a>(predictions: &'a [f64], demons: &[usize], all: bool) -> Cow<'a, [f64]> {
        if demons.is_empty() {
            Cow::Borrowed(&[])
        } else if all {
            Cow::Borrowed(predictions)
        } else {
            demons.iter().map(|&k| predictions[k]).collect()
        }
    }
    let log_path = out.join("log.csv");
    let mut log = LogWriter::create(&log_path, &names, logged, scenario.record.flush_every)?;

    let ticks = scenario.ticks;
    let mut series: Vec<Series> = evaluated
        .iter()
        .map(|&k| Series::with_capacity(k, ticks as usize))
        .collect();
    let mut td_error: Vec<UnbiasedEma> = evaluated
        .iter()
        .map(|_| UnbiasedEma::new(0.01).expect("a valid rate"))
        .collect();

    let line_of = |row: u64| -> String {
        match replay {
            Some(r) if (row as usize) < r.log.len() => {
                format!(
                    " ({} line {})",
                    r.log.path.display(),
                    r.log.line(row as usize)
                )
            }
            _ => String::new(),
        }
    };
    let mut obs_t = robot
        .observe()
        .map_err(|source| RunError::Robot { tick: 0, source })?;
    let mut x_t = SparseVec::zeros(features.n());
    let mut x_tp1 = SparseVec::zeros(features.n());
    let inputs = prediction_inputs(scenario, |_| 0.0);
    features
        .encode(&obs_t.values, &inputs, &mut x_t)
        .map_err(|source| RunError::Horde {
            tick: 0,
            at: line_of(0),
            source,
        })?;
    let mut predictions = horde.predictions();
    let mut recorder = match &scenario.render {
        Some(spec) => Some(super::pictures::Recorder::new(scenario, spec, out)?),
        None => None,
    };
    let mut events = scenario.events.iter().peekable();
    let mut monitors = match &scenario.record.monitors {
        Some(spec) => Some(super::monitors::MonitorRecorder::new(scenario, spec, out)?),
        None => None,
    };
    // The actions taken, for `[checks.action_after_event]` and the UDE plot.
    let mut actions_taken: Vec<usize> = Vec::new();
    let keep_actions = scenario.checks.action_after_event.is_some();
    // And the UDE of `while_ude_of`'s demon as the behaviour saw it when it chose.
    let ude_of = scenario
        .checks
        .action_after_event
        .as_ref()
        .and_then(|c| c.while_above.as_ref())
        .map(|w| DemonId(w.demon));
    let mut ude_taken: Vec<f64> = Vec::new();
    // The features and the series of the demon compared with its best static weights.
    let mut best_static = scenario.record.best_static.map(|k| {
        (
            horde_core::eval::FeatureRows::new(features.n()),
            Series::with_capacity(k, ticks as usize),
        )
    });
    // The transitions of the run, kept for the further passes of `[training]`.
    let mut stream: Option<Vec<(Vec<f64>, usize, f64)>> =
        (scenario.training_passes > 1).then(|| Vec::with_capacity(ticks as usize + 1));
    // The series and conditions of the `[[measures]]`.
    let mut measuring = super::measures::Recorder::new(scenario);
    let started = Instant::now();
    let period = Duration::from_secs_f64(scenario.control_period);
    let mut overruns = 0u64;
    progress.start(ticks);
    let update_every = 64u64;

    // Each demon's runaway bound, where its question bounds its returns (see `RUNAWAY`).
    let runaway: Vec<(DemonId, f64)> = {
        let channels = scenario.legend.channels();
        let z_bound = |i: usize| {
            channels
                .get(i)
                .map(|c| c.min.abs().max(c.max.abs()))
                .filter(|b| b.is_finite())
        };
        scenario
            .demons
            .iter()
            .enumerate()
            .filter_map(|(k, d)| {
                let bound = d.question.return_bound(&z_bound)?;
                Some((DemonId(k), RUNAWAY * bound.max(1.0)))
            })
            .collect()
    };

    for t in 0..ticks {
        while let Some(e) = events.next_if(|e| e.tick == t) {
            match &e.kind {
                EventKind::NegateWeights => {
                    tracing::info!("tick {t}: negating every demon's weights");
                    horde.negate_weights();
                }
                EventKind::World(w) => {
                    tracing::info!("tick {t}: {w:?}");
                    robot
                        .apply(w)
                        .map_err(|source| RunError::Robot { tick: t, source })?;
                }
            }
        }
        if let Some(recorder) = &mut recorder {
            recorder.tick(t, false, robot, &predictions)?;
        }
        let greedy = match scenario.behaviour {
            BehaviourSpec::Greedy { demon, .. } => Some(
                horde
                    .greedy_action(DemonId(demon), &x_t)
                    .map_err(|source| RunError::Horde {
                        tick: t,
                        at: line_of(t),
                        source,
                    })?,
            ),
            _ => None,
        };
        if let BehaviourSpec::UdeAdaptive(spec) = &scenario.behaviour {
            let ude: Vec<f64> = spec
                .demons
                .iter()
                .map(|&k| horde.ude(DemonId(k)).unwrap_or(0.0))
                .collect();
            behaviour.set_ude(&ude);
        }
        let excursion = excursions
            .as_mut()
            .and_then(|e| e.choose(t, &obs_t, &predictions, &mut rng));
        let (a_t, mu_t) =
            excursion.unwrap_or_else(|| behaviour.choose(t, &obs_t, greedy, &mut rng));
        if keep_actions {
            actions_taken.push(a_t);
        }
        if let Some(id) = ude_of {
            ude_taken.push(horde.ude(id).unwrap_or(0.0));
        }
        if let Some(stream) = &mut stream {
            stream.push((obs_t.values.clone(), a_t, mu_t));
        }
        if let Some(m) = &mut measuring {
            let wall = robot
                .sim_view()
                .map(|v| super::measures::wall_ahead(v.pose, v.world.pen().size()));
            m.observe(scenario, &obs_t.values, a_t, wall);
        }
        let action_name = scenario.actions.name(a_t).unwrap_or("?");
        log.write_row(
            obs_t.time,
            &obs_t.values,
            Some((action_name, mu_t)),
            &pick(&predictions, &logged_demons, all_logged),
        )?;
        let obs_tp1 = robot
            .step(&Command::Discrete(a_t))
            .map_err(|source| RunError::Robot { tick: t, source })?;
        let inputs = prediction_inputs(scenario, |id| horde.prediction(id));
        features
            .encode(&obs_tp1.values, &inputs, &mut x_tp1)
            .map_err(|source| RunError::Horde {
                tick: t + 1,
                at: line_of(t + 1),
                source,
            })?;
        let learned = if excursions.as_ref().is_none_or(|e| e.learning()) {
            horde.step(&Step {
                x_t: &x_t,
                x_tp1: &x_tp1,
                obs_t: &obs_t.values,
                obs_tp1: &obs_tp1.values,
                a_t,
                mu_t,
            })
        } else {
            horde.restart_at(&x_tp1, &obs_tp1.values)
        };
        learned.map_err(|source| RunError::Horde {
            tick: t + 1,
            at: line_of(t + 1),
            source,
        })?;
        let mut predictions_tp1 = horde.predictions();
        for &(id, bound) in &runaway {
            let v = predictions_tp1[id.0];
            if v.abs() > bound {
                tracing::warn!(
                    "tick {}: demon `{}`'s prediction ran away to {v:.3e} (bound {bound:.3e}); \
                     it is frozen and reported as diverged",
                    t + 1,
                    horde.name(id)
                );
                horde.freeze(
                    id,
                    t + 1,
                    horde_core::Fault::Runaway {
                        prediction: v,
                        bound,
                    },
                );
                predictions_tp1[id.0] = f64::NAN;
            }
        }
        if let Some(m) = &mut monitors {
            m.record(t + 1, scenario.control_period, &horde)?;
        }
        if let Some(e) = &mut excursions {
            e.observe(t, |k| {
                cumulant_and_gamma(scenario, k, &obs_tp1.values, &x_tp1, &predictions_tp1)
            });
        }
        for (s, ema) in series.iter_mut().zip(&mut td_error) {
            let (z, gamma) =
                cumulant_and_gamma(scenario, s.demon, &obs_tp1.values, &x_tp1, &predictions_tp1);
            let v_t = predictions[s.demon];
            let v_tp1 = predictions_tp1[s.demon];
            s.push(v_t, z, gamma);
            let delta = z + gamma * v_tp1 - v_t;
            if delta.is_finite() {
                ema.update(delta.abs());
            }
        }
        if let Some((rows, s)) = &mut best_static {
            rows.push(&x_t).map_err(|source| RunError::Horde {
                tick: t,
                at: line_of(t),
                source,
            })?;
            let (z, gamma) =
                cumulant_and_gamma(scenario, s.demon, &obs_tp1.values, &x_tp1, &predictions_tp1);
            s.push(predictions[s.demon], z, gamma);
        }
        if let Some(m) = &mut measuring {
            m.learned(
                scenario,
                &obs_tp1.values,
                &x_tp1,
                &predictions,
                &predictions_tp1,
            );
        }
        predictions = predictions_tp1;
        obs_t = obs_tp1;
        std::mem::swap(&mut x_t, &mut x_tp1);

        if options.realtime {
            let deadline = period.mul_f64((t + 1) as f64);
            let elapsed = started.elapsed();
            if elapsed < deadline {
                std::thread::sleep(deadline - elapsed);
            } else {
                overruns += 1;
            }
        }
        if (t + 1) % update_every == 0 || t + 1 == ticks {
            let mut errors: Vec<f64> = td_error.iter().map(UnbiasedEma::value).collect();
            errors.retain(|e| e.is_finite());
            progress.update(&ProgressStatus {
                tick: t + 1,
                ticks,
                simulated_seconds: (t + 1) as f64 * scenario.control_period,
                wall_seconds: started.elapsed().as_secs_f64(),
                median_td_error: report::median(&mut errors),
            });
        }
    }
    log.write_row(
        obs_t.time,
        &obs_t.values,
        None,
        &pick(&predictions, &logged_demons, all_logged),
    )?;
    log.finish()?;
    if let Some(mut recorder) = recorder {
        recorder.tick(ticks, true, robot, &predictions)?;
        for path in recorder.finish() {
            tracing::info!("wrote {}", path.display());
        }
    }
    if let Some(mut stream) = stream {
        stream.push((obs_t.values.clone(), 0, 1.0));
        for pass in 2..=scenario.training_passes {
            tracing::info!("training pass {pass} of {}", scenario.training_passes);
            learn_again(scenario, &features, &mut horde, &stream, pass)?;
        }
    }
    let control = match &scenario.control_test {
        Some(test) => {
            let summary = super::control::run_control_test(
                scenario, test, robot, &mut horde, &features, &mut rng, out,
            )?;
            tracing::info!(
                "control test: the greedy policy reached the {} in {} of {} episodes{}",
                summary.goal,
                summary.greedy_successes,
                summary.episodes,
                summary
                    .behaviour_successes
                    .map_or(String::new(), |b| format!(", the behaviour in {b}"))
            );
            Some(summary)
        }
        None => None,
    };
    let best_static = match &best_static {
        Some((rows, s)) => report::best_static(scenario, rows, s, out)?,
        None => None,
    };
    let (experiments, measure_checks) = match measuring {
        Some(m) => m.finish(scenario, out)?,
        None => Default::default(),
    };
    let wall_seconds = started.elapsed().as_secs_f64();
    progress.finish();
    let ms_per_tick = 1000.0 * wall_seconds / ticks.max(1) as f64;
    let monitors = match monitors {
        Some(m) => Some(m.finish(scenario, ms_per_tick, &actions_taken, out)?),
        None => None,
    };
    let action_event = scenario
        .checks
        .action_after_event
        .as_ref()
        .map(|c| super::monitors::action_event(c, &actions_taken, &ude_taken));

    let facts = report::RunFacts {
        ticks,
        wall_seconds,
        overruns,
        missed_cycles: robot.missed_cycles(),
        log: log_path.clone(),
        log_rows: ticks + 1,
        robot: match &scenario.robot {
            RobotSpec::Simulated { kind, .. } => kind.name().to_owned(),
            RobotSpec::Replay(r) => format!("replay of {}", r.log.path.display()),
            RobotSpec::Serial(spec) => format!("create on {}", spec.target.describe()),
        },
        fast_demons: (0..horde.len())
            .filter(|&k| horde.is_fast(DemonId(k)))
            .count(),
        diverged: horde
            .diverged()
            .into_iter()
            .map(|id| (horde.name(id).to_owned(), horde.status(id)))
            .collect(),
        control,
        best_static,
        experiments,
        measure_checks,
        monitors,
        action_event,
    };
    let summary = report::write_reports(scenario, &series, &facts, out)?;
    if let Some(e) = &excursions {
        super::excursions::add_to_summary(out, e.finish(scenario, &horde, out)?)?;
    }
    Ok(RunOutcome {
        summary,
        out: out.clone(),
    })
}

/// Pass `pass` of `[training]`: the demons learn from the recorded transitions of the run
/// again, as a new episode (thesis §6.3: "two passes over the training set").
fn learn_again(
    scenario: &Scenario,
    features: &FeatureFunction,
    horde: &mut Horde,
    stream: &[(Vec<f64>, usize, f64)],
    pass: u32,
) -> Result<(), RunError> {
    let at = |t: usize| format!(" (training pass {pass}, row {t} of the stream)");
    let horde_error = |t: usize, source| RunError::Horde {
        tick: t as u64,
        at: at(t),
        source,
    };
    horde.start_episode().map_err(|e| horde_error(0, e))?;
    let mut x_t = SparseVec::zeros(features.n());
    let mut x_tp1 = SparseVec::zeros(features.n());
    let inputs = prediction_inputs(scenario, |id| horde.prediction(id));
    features
        .encode(&stream[0].0, &inputs, &mut x_t)
        .map_err(|e| horde_error(0, e))?;
    for t in 0..stream.len() - 1 {
        let (obs_t, a_t, mu_t) = &stream[t];
        let obs_tp1 = &stream[t + 1].0;
        let inputs = prediction_inputs(scenario, |id| horde.prediction(id));
        features
            .encode(obs_tp1, &inputs, &mut x_tp1)
            .map_err(|e| horde_error(t + 1, e))?;
        horde
            .step(&Step {
                x_t: &x_t,
                x_tp1: &x_tp1,
                obs_t,
                obs_tp1,
                a_t: *a_t,
                mu_t: *mu_t,
            })
            .map_err(|e| horde_error(t + 1, e))?;
        std::mem::swap(&mut x_t, &mut x_tp1);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Overrides, parse_str};
    use horde_robot::{ActionSet, ChannelSpec, Legend, Observation, ScriptedRobot};

    /// A replay scenario over a small log, whose behaviour is then swapped for a random one, to
    /// drive a scripted robot.
    fn scenario(dir: &Path) -> Scenario {
        let log = dir.join("tiny.csv");
        let mut text = String::from("time,a,b,action,mu\n");
        for t in 0..50 {
            let a = (t % 7) as f64 / 7.0;
            text += &format!("{},{a},{},go,1\n", t as f64 / 10.0, 1.0 - a);
        }
        std::fs::write(&log, text).unwrap();
        let toml = r#"
seed = 3
[robot]
kind = "replay"
log = "tiny.csv"
actions = ["go", "stop"]
[features]
groups = [{ inputs = ["a"], intervals = 4, tilings = 2 }, { inputs = ["b"], intervals = 4, tilings = 2 }]
[[generate]]
kind = "every_sensor"
gammas = [0.0, 0.5]
[[generate]]
kind = "every_policy"
gammas = [0.5]
alpha_h = 0.01
"#;
        let mut s = parse_str(toml, "t.toml", dir, &Overrides::default()).unwrap();
        s.behaviour = BehaviourSpec::Random {
            actions: vec![0, 1],
            persistence: 0.5,
        };
        s.robot = RobotSpec::Simulated {
            kind: crate::SimulatedKind::Critterbot,
            control_period: 0.1,
            actions: s.actions.clone(),
            camera: None,
            pen: None,
        };
        s
    }

    fn scripted(s: &Scenario) -> ScriptedRobot {
        let legend = Legend::new(
            "toy",
            vec![
                ChannelSpec::continuous("a", "", 0.0, 1.0),
                ChannelSpec::continuous("b", "", 0.0, 1.0),
            ],
            0.1,
        )
        .unwrap();
        let actions: ActionSet = s.actions.clone();
        let obs = (0..=s.ticks)
            .map(|t| {
                let a = (t % 5) as f64 / 5.0;
                Observation::new(t as f64 / 10.0, vec![a, 1.0 - a])
            })
            .collect();
        ScriptedRobot::new(legend, actions, obs)
    }

    #[test]
    fn a_random_behaviour_is_reproduced_by_its_seed() {
        let dir = std::env::temp_dir().join(format!("horde-runner-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let s = scenario(&dir);
        let run = |name: &str, seed: u64| {
            let mut s = s.clone();
            s.seed = seed;
            let mut robot = scripted(&s);
            let options = RunOptions {
                out: dir.join(name),
                realtime: false,
            };
            run_with_robot(&s, &mut robot, &options, &mut NoProgress).unwrap();
            let commands = robot.commands().to_vec();
            (
                std::fs::read(dir.join(name).join("log.csv")).unwrap(),
                commands,
            )
        };
        let (a, ca) = run("a", 1);
        let (b, cb) = run("b", 1);
        let (c, _) = run("c", 2);
        assert_eq!(a, b);
        assert_eq!(ca, cb);
        assert_ne!(a, c, "another seed picks other actions");
        assert_eq!(ca.len(), s.ticks as usize);
        // Both actions are used, and the rows record μ of a persistent random choice.
        let text = String::from_utf8(a).unwrap();
        assert!(text.contains(",go,") && text.contains(",stop,"));
        assert!(text.contains(",0.25,") || text.contains(",0.75,"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
