//! The lockstep engine: the one place where a robot is advanced. Each tick `t`:
//!
//! 1. scheduled events of tick `t` happen (e.g. every weight negated, the lamp moved);
//! 2. the policy picks `A_t` from `S_t`, with its probability `μ(A_t|S_t)` and whether the
//!    transition is learned from ([`Policy`]);
//! 3. the observers see the choice with the robot still at `S_t` ([`Observer::chosen`]: row `t`
//!    of the log — `S_t`, `A_t`, `μ` and every prediction `V_t` —, pictures, measures);
//! 4. the robot carries out `A_t` for one control period and returns `S_{t+1}`;
//! 5. the features `x_{t+1}` are computed from `S_{t+1}` (and, for predictive features, the
//!    predictions `V_t`);
//! 6. the Horde learns from the transition `(x_t, A_t, x_{t+1})` (thesis §3.3), giving `V_{t+1}`;
//!    or, on a tick the policy does not learn from, its traces restart at `x_{t+1}`; a
//!    prediction that ran away is frozen ([`RUNAWAY`]);
//! 7. the policy and the observers see the [`Transition`] (e.g. `Z_{t+1}` and `γ_{t+1}` of the
//!    evaluated demons are recorded for the offline evaluation).
//!
//! In simulation and replay nothing depends on the wall clock, so the same scenario and seed give
//! the same log, byte for byte. The run loop that drives the engine ([`super::run`]) paces each
//! tick to the control period with `realtime`; a tick that overruns it is counted (the robot
//! keeps its last command).
//!
//! The same engine drives the main run, the further passes of `[training]` (over the stored
//! stream, [`StoredStream`]), the control test's episodes and the snapshots of `horde render`;
//! the last two with [`Learning::Frozen`].

use rand_chacha::ChaCha8Rng;

use super::config::{EventKind, Scenario};
use super::error::RunError;
use super::policies::{Choice, Policy, PolicyContext};
use super::robots::{Replay, ScenarioRobot};
use horde_core::features::FeatureFunction;
use horde_core::{DemonId, Fault, Horde, HordeError, Signals, SparseVec, Step};
use horde_robot::{ActionSet, Command, Legend, Observation, Robot, RobotError};

/// A demon whose prediction exceeds this many times the largest return its question allows
/// (`max|Z| / (1 − max γ)`, at least 1) has run away: the prediction is still finite but far
/// beyond anything the returns could justify (the GQ(λ) light-seeking demon with unbounded traces
/// reached 2·10¹³ against a bound of 10⁴). It is frozen and reported as diverged, so that its
/// predictions feed no other demon and `[checks] diverged_at_most` sees it.
pub const RUNAWAY: f64 = 1000.0;

/// Whether the Horde learns while the engine runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Learning {
    /// The Horde learns from the transitions the policy says to learn from (and restarts its
    /// traces on the others); scheduled weight negations happen; runaway predictions freeze.
    Online,
    /// The Horde only predicts (control tests, snapshots): no update, no event on it.
    Frozen,
}

/// Tick `t` once its action is chosen, with the robot still at `S_t`.
pub struct Chosen<'a> {
    pub t: u64,
    pub obs_t: &'a Observation,
    pub a_t: usize,
    pub mu_t: f64,
    pub x_t: &'a SparseVec,
    /// `V_t`, the prediction of every demon.
    pub v_t: &'a [f64],
    pub robot: &'a dyn ScenarioRobot,
    pub horde: &'a Horde,
}

/// One tick's transition `(S_t, A_t, S_{t+1})`, once the Horde has learned from it.
pub struct Transition<'a> {
    pub scenario: &'a Scenario,
    pub t: u64,
    pub obs_t: &'a Observation,
    pub a_t: usize,
    pub mu_t: f64,
    pub obs_tp1: &'a Observation,
    pub x_t: &'a SparseVec,
    pub x_tp1: &'a SparseVec,
    /// `V_t`, every demon's prediction before the update.
    pub v_t: &'a [f64],
    /// `V_{t+1}`, after it (NaN for a demon frozen on this tick).
    pub v_tp1: &'a [f64],
    /// Whether the Horde learned from it (else its traces restarted at `x_{t+1}`).
    pub learned: bool,
    /// The robot at `S_{t+1}`, and the Horde after the update.
    pub robot: &'a dyn ScenarioRobot,
    pub horde: &'a Horde,
}

impl Transition<'_> {
    /// `Z_{t+1}` and `γ_{t+1}` of demon `k`.
    pub fn z_gamma(&self, k: usize) -> (f64, f64) {
        cumulant_and_gamma(
            self.scenario,
            k,
            &self.obs_tp1.values,
            self.x_tp1,
            self.v_tp1,
        )
    }
}

/// Something that watches the transitions and writes its part of the run's report.
pub trait Observer {
    /// Tick `t`'s action is chosen; the robot has not yet carried it out.
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        let _ = tick;
        Ok(())
    }
    /// Tick `t`'s transition has been learned from.
    fn transition(&mut self, transition: &Transition<'_>) -> Result<(), RunError> {
        let _ = transition;
        Ok(())
    }
}

impl Observer for Vec<Box<dyn Observer + '_>> {
    fn chosen(&mut self, tick: &Chosen<'_>) -> Result<(), RunError> {
        self.iter_mut().try_for_each(|o| o.chosen(tick))
    }
    fn transition(&mut self, transition: &Transition<'_>) -> Result<(), RunError> {
        self.iter_mut().try_for_each(|o| o.transition(transition))
    }
}

/// How an engine starts.
pub struct Start<'s> {
    pub learning: Learning,
    /// The predictions fed to the features of `S_0`: the Horde's (`false`: zero, a fresh run).
    pub predicted_start: bool,
    /// Whether the scenario's scheduled events happen (a weight negation only while learning).
    pub events: bool,
    /// Whether runaway predictions are frozen (see [`RUNAWAY`]).
    pub runaway: bool,
    /// Where a reading came from, for errors (e.g. " (log.csv line 57)"), by tick.
    pub at: Box<dyn Fn(u64) -> String + 's>,
}

impl<'s> Start<'s> {
    /// A run of `scenario` from its start: learning, fresh predictions, its events, the
    /// runaway check, replay lines in errors.
    pub fn run(scenario: &'s Scenario) -> Self {
        let replay = scenario.replay();
        Self {
            learning: Learning::Online,
            predicted_start: false,
            events: true,
            runaway: true,
            at: Box::new(move |row| line_of(replay, row)),
        }
    }

    /// A further pass over a stored stream: learning from the Horde as it is, no events.
    pub fn pass(at: impl Fn(u64) -> String + 's) -> Self {
        Self {
            learning: Learning::Online,
            predicted_start: true,
            events: false,
            runaway: false,
            at: Box::new(at),
        }
    }

    /// A frozen Horde, with the scenario's world events or without, errors located by `at`.
    pub fn frozen(events: bool, at: impl Fn(u64) -> String + 's) -> Self {
        Self {
            learning: Learning::Frozen,
            predicted_start: true,
            events,
            runaway: false,
            at: Box::new(at),
        }
    }
}

/// " (FILE line N)" of row `row` of a replayed log.
fn line_of(replay: Option<&Replay>, row: u64) -> String {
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
}

/// What an engine drives: the robot, the features, the Horde, the policy and its random
/// stream, for `scenario`.
pub struct Parts<'s, 'r> {
    pub scenario: &'s Scenario,
    pub robot: &'r mut dyn ScenarioRobot,
    pub features: &'r FeatureFunction,
    pub horde: &'r mut Horde,
    pub policy: Box<dyn Policy + 's>,
    pub rng: &'r mut ChaCha8Rng,
}

/// The robot, features, Horde and policy in lockstep (see the module docs).
pub struct Engine<'s, 'r> {
    parts: Parts<'s, 'r>,
    learning: Learning,
    at: Box<dyn Fn(u64) -> String + 's>,
    /// Each demon's runaway bound, where its question bounds its returns.
    runaway: Vec<(DemonId, f64)>,
    /// The next scheduled event (an index into the scenario's events; past them all when the
    /// engine plays none).
    next_event: usize,
    t: u64,
    obs_t: Observation,
    x_t: SparseVec,
    x_tp1: SparseVec,
    v_t: Vec<f64>,
}

impl<'s, 'r> Engine<'s, 'r> {
    /// Observes `S_0` and computes `x_0`.
    pub fn start(parts: Parts<'s, 'r>, start: Start<'s>) -> Result<Self, RunError> {
        let (scenario, features) = (parts.scenario, parts.features);
        let obs_t = parts
            .robot
            .observe()
            .map_err(|source| RunError::Robot { tick: 0, source })?;
        let mut x_t = SparseVec::zeros(features.n());
        let inputs = if start.predicted_start {
            prediction_inputs(scenario, |id| parts.horde.prediction(id))
        } else {
            prediction_inputs(scenario, |_| 0.0)
        };
        features
            .encode(&obs_t.values, &inputs, &mut x_t)
            .map_err(|source| RunError::Horde {
                tick: 0,
                at: (start.at)(0),
                source,
            })?;
        let runaway = if start.runaway {
            runaway_bounds(scenario)
        } else {
            Vec::new()
        };
        Ok(Self {
            v_t: parts.horde.predictions(),
            x_tp1: SparseVec::zeros(features.n()),
            learning: start.learning,
            at: start.at,
            runaway,
            next_event: if start.events {
                0
            } else {
                scenario.events.len()
            },
            t: 0,
            obs_t,
            x_t,
            parts,
        })
    }

    /// The tick about to be played.
    pub fn t(&self) -> u64 {
        self.t
    }

    /// `S_t`.
    pub fn observation(&self) -> &Observation {
        &self.obs_t
    }

    /// `V_t`.
    pub fn predictions(&self) -> &[f64] {
        &self.v_t
    }

    /// The robot, as it is now.
    pub fn robot(&self) -> &dyn ScenarioRobot {
        &*self.parts.robot
    }

    /// The Horde, as it is now.
    pub fn horde(&self) -> &Horde {
        self.parts.horde
    }

    /// The policy, once the engine is no longer needed.
    pub fn into_policy(self) -> Box<dyn Policy + 's> {
        self.parts.policy
    }

    fn horde_error(&self, tick: u64, source: HordeError) -> RunError {
        RunError::Horde {
            tick,
            at: (self.at)(tick),
            source,
        }
    }

    /// The events scheduled for tick `t`.
    fn events(&mut self, t: u64) -> Result<(), RunError> {
        let events = &self.parts.scenario.events;
        while let Some(e) = events.get(self.next_event).filter(|e| e.tick == t) {
            self.next_event += 1;
            match &e.kind {
                EventKind::NegateWeights => {
                    if self.learning == Learning::Online {
                        tracing::info!("tick {t}: negating every demon's weights");
                        self.parts.horde.negate_weights();
                    }
                }
                EventKind::World(w) => {
                    tracing::info!("tick {t}: {w:?}");
                    self.parts
                        .robot
                        .apply(w)
                        .map_err(|source| RunError::Robot { tick: t, source })?;
                }
            }
        }
        Ok(())
    }

    /// Plays tick `t` (see the module docs); `observers` see it.
    pub fn tick(&mut self, observers: &mut [&mut dyn Observer]) -> Result<(), RunError> {
        let t = self.t;
        self.events(t)?;
        let Choice { action, mu, learn } = self
            .parts
            .policy
            .choose(&mut PolicyContext {
                tick: t,
                obs: &self.obs_t,
                x_t: &self.x_t,
                predictions: &self.v_t,
                horde: &mut *self.parts.horde,
                rng: &mut *self.parts.rng,
            })
            .map_err(|e| self.horde_error(t, e))?;
        let chosen = Chosen {
            t,
            obs_t: &self.obs_t,
            a_t: action,
            mu_t: mu,
            x_t: &self.x_t,
            v_t: &self.v_t,
            robot: &*self.parts.robot,
            horde: &*self.parts.horde,
        };
        for o in observers.iter_mut() {
            o.chosen(&chosen)?;
        }
        let obs_tp1 = self
            .parts
            .robot
            .step(&Command::Discrete(action))
            .map_err(|source| RunError::Robot { tick: t, source })?;
        let inputs = prediction_inputs(self.parts.scenario, |id| self.parts.horde.prediction(id));
        self.parts
            .features
            .encode(&obs_tp1.values, &inputs, &mut self.x_tp1)
            .map_err(|e| self.horde_error(t + 1, e))?;
        let learned = self.learn(action, mu, learn, &obs_tp1)?;
        let mut v_tp1 = self.parts.horde.predictions();
        self.freeze_runaways(t + 1, &mut v_tp1);
        let transition = Transition {
            scenario: self.parts.scenario,
            t,
            obs_t: &self.obs_t,
            a_t: action,
            mu_t: mu,
            obs_tp1: &obs_tp1,
            x_t: &self.x_t,
            x_tp1: &self.x_tp1,
            v_t: &self.v_t,
            v_tp1: &v_tp1,
            learned,
            robot: &*self.parts.robot,
            horde: &*self.parts.horde,
        };
        self.parts.policy.observe(&transition);
        for o in observers.iter_mut() {
            o.transition(&transition)?;
        }
        self.v_t = v_tp1;
        self.obs_t = obs_tp1;
        std::mem::swap(&mut self.x_t, &mut self.x_tp1);
        self.t += 1;
        Ok(())
    }

    /// Step 6: the Horde learns from `(x_t, A_t, x_{t+1})`, or restarts its traces at `x_{t+1}`.
    fn learn(
        &mut self,
        a_t: usize,
        mu_t: f64,
        learn: bool,
        obs_tp1: &Observation,
    ) -> Result<bool, RunError> {
        let result = match (self.learning, learn) {
            (Learning::Frozen, _) => return Ok(false),
            (Learning::Online, true) => self.parts.horde.step(&Step {
                x_t: &self.x_t,
                x_tp1: &self.x_tp1,
                obs_t: &self.obs_t.values,
                obs_tp1: &obs_tp1.values,
                a_t,
                mu_t,
            }),
            (Learning::Online, false) => self.parts.horde.restart_at(&self.x_tp1, &obs_tp1.values),
        };
        result.map_err(|e| self.horde_error(self.t + 1, e))?;
        Ok(learn)
    }

    /// Freezes every demon whose prediction `V_{t+1}` ran away (see [`RUNAWAY`]).
    fn freeze_runaways(&mut self, tick: u64, v_tp1: &mut [f64]) {
        for &(id, bound) in &self.runaway {
            let v = v_tp1[id.0];
            if v.abs() > bound {
                tracing::warn!(
                    "tick {tick}: demon `{}`'s prediction ran away to {v:.3e} (bound {bound:.3e}); \
                     it is frozen and reported as diverged",
                    self.parts.horde.name(id)
                );
                self.parts.horde.freeze(
                    id,
                    tick,
                    Fault::Runaway {
                        prediction: v,
                        bound,
                    },
                );
                v_tp1[id.0] = f64::NAN;
            }
        }
    }

    /// Holds `action` for `ticks` ticks with nothing observed or learned (a control test's
    /// robot resting before its episode).
    pub fn hold(robot: &mut dyn ScenarioRobot, action: usize, ticks: u64) -> Result<(), RunError> {
        for _ in 0..ticks {
            robot
                .step(&Command::Discrete(action))
                .map_err(|source| RunError::Robot { tick: 0, source })?;
        }
        Ok(())
    }
}

/// Each demon's runaway bound, where its question bounds its returns (see [`RUNAWAY`]).
fn runaway_bounds(scenario: &Scenario) -> Vec<(DemonId, f64)> {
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

/// The transitions of a run, kept for the further passes of `[training]`: `(S_t, A_t, μ_t)` of
/// every tick, and `S_T` last (with action 0). Played back as a robot, so that the engine
/// drives the passes too.
#[derive(Debug)]
pub struct StoredStream {
    legend: Legend,
    actions: ActionSet,
    rows: Vec<(Vec<f64>, usize, f64)>,
    next: usize,
}

impl StoredStream {
    pub fn new(legend: Legend, actions: ActionSet, rows: Vec<(Vec<f64>, usize, f64)>) -> Self {
        Self {
            legend,
            actions,
            rows,
            next: 0,
        }
    }

    /// Back to the first row, for another pass.
    pub fn rewind(&mut self) {
        self.next = 0;
    }

    /// Transitions in the stream.
    pub fn transitions(&self) -> u64 {
        self.rows.len().saturating_sub(1) as u64
    }

    /// The recorded action and μ of each row.
    pub fn recorded(&self) -> (Vec<usize>, Vec<f64>) {
        self.rows.iter().map(|r| (r.1, r.2)).unzip()
    }

    fn row(&self, k: usize) -> Result<Observation, RobotError> {
        let (values, _, _) = self.rows.get(k).ok_or_else(|| RobotError::Device {
            robot: self.legend.robot().to_owned(),
            message: format!("the stored stream has only {} rows", self.rows.len()),
        })?;
        Ok(Observation::new(k as f64, values.clone()))
    }
}

impl Robot for StoredStream {
    fn legend(&self) -> &Legend {
        &self.legend
    }
    fn actions(&self) -> &ActionSet {
        &self.actions
    }
    fn step(&mut self, _command: &Command) -> Result<Observation, RobotError> {
        self.next += 1;
        self.row(self.next)
    }
    fn observe(&mut self) -> Result<Observation, RobotError> {
        self.row(self.next)
    }
}

impl ScenarioRobot for StoredStream {}
