//! From a scenario's text to a validated [`Scenario`]: parse with serde into the raw
//! [`schema`](super::schema), then resolve every name (channels, actions, demons), check every
//! number, and build the feature function and the Horde once to be sure they can be built. Every
//! error names the position of the offending value, `file:line:col: what is wrong, what is
//! allowed`, and is found before anything is written.

use std::collections::HashMap;
use std::io::Read;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Deserialize;
use toml::Spanned;

use super::behaviour::{BehaviourSpec, WallFollower};
use super::error::{ScenarioError, SourceText};
use super::log::{LogData, ReadOptions};
use super::robots::{
    CameraSpec, LegendSource, Replay, RobotSpec, SerialSpec, SerialTarget, SimulatedKind,
};
use super::schema::*;
use horde_core::features::{
    self, ChannelRange, FeatureFunction, FeatureSpec, PREDICTION_PREFIX, PassThrough, TilingGroup,
};
use horde_core::{
    Cumulant, DemonId, Expression, GibbsPolicy, Horde, HordeError, LearnerKind, LearnerParams,
    Question, SparseVec, StepSize, TargetPolicy, Termination,
};
use horde_render::PixelSampler;
use horde_robot::{
    ActionSet, ChannelKind, ChannelSpec, Command, Legend, create_actions, create_legend,
    critterbot_actions, critterbot_legend,
};

/// What the command line may change in a scenario.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    /// Replaces the scenario's seed.
    pub seed: Option<u64>,
    /// Replaces the scenario's length, in ticks.
    pub ticks: Option<u64>,
    /// Replaces the scenario's robot by a replay of this log (`horde replay LOG`): its legend is
    /// the `robot.json` beside it when there is one (a run directory), else the scenario's
    /// inline legend, else inferred from the log.
    pub replay_log: Option<PathBuf>,
}

/// One demon, resolved.
#[derive(Clone, Debug)]
pub struct DemonSpec {
    pub name: String,
    pub question: Question,
    pub kind: LearnerKind,
    pub params: LearnerParams,
    /// Monitored by RUPEE_vec with the thesis's robot settings (α_ĥ = 5α, β₀ = (1−λ)α₀/30).
    pub rupee: bool,
    /// Monitored by RUPEE_scalar instead (α_ĥ = 5α, β₀ = (1−λ)α₀/20).
    pub rupee_scalar: bool,
    /// Monitored by UDE with the thesis's settings (β₀ = 10α, ε = 10⁻³; α the step size per
    /// feature, α₀/‖x‖₁ for a normalised step size).
    pub ude: bool,
}

/// A demon's prediction fed back as a feature input (`prediction:NAME`).
#[derive(Clone, Debug)]
pub struct PredictionInput {
    pub demon: DemonId,
    pub range: ChannelRange,
}

/// A scripted change of the simulated world (it crosses the robot seam).
pub use horde_robot::WorldEvent;

/// What happens at a scheduled tick.
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// Negates every demon's weights (thesis §8.4.3: RUPEE should jump and fall again).
    NegateWeights,
    World(WorldEvent),
}

/// An event, at the start of tick `tick` (before its action is chosen).
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduledEvent {
    pub tick: u64,
    pub kind: EventKind,
}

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

/// `[checks]`, resolved: each is judged on the last checkpoint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Checks {
    pub median_nmse_at_most: Option<f64>,
    pub mean_nmse_at_most: Option<f64>,
    pub diverged_at_most: Option<usize>,
    pub ticks_per_second_at_least: Option<f64>,
    /// `[control_test]`: at least this many greedy-policy episodes reach the goal.
    pub control_successes_at_least: Option<usize>,
    /// `[control_test]`: at most this many behaviour episodes reach the goal.
    pub behaviour_successes_at_most: Option<usize>,
    /// `[checks.monitor_event]`: a monitor falls, jumps at an event and falls again.
    pub monitor_event: Option<super::monitors::MonitorEventCheck>,
    /// `[checks.action_after_event]`: an action is chosen more often after an event.
    pub action_after_event: Option<super::monitors::ActionEventCheck>,
}

/// A validated scenario: everything the runner needs, with every name resolved.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub name: String,
    pub description: Option<String>,
    /// The file it was read from, as given (for messages).
    pub origin: String,
    /// The TOML text, copied into the run directory.
    pub source: String,
    pub seed: u64,
    /// The number of ticks to run.
    pub ticks: u64,
    /// Seconds per tick.
    pub control_period: f64,
    pub robot: RobotSpec,
    pub legend: Legend,
    pub actions: ActionSet,
    pub behaviour: BehaviourSpec,
    pub features: FeatureSpec,
    pub prediction_inputs: Vec<PredictionInput>,
    pub demons: Vec<DemonSpec>,
    /// How many of the demons were made by `[[generate]]`.
    pub generated: usize,
    pub record: RecordSpec,
    pub events: Vec<ScheduledEvent>,
    pub checks: Checks,
    /// `[render]`: pictures of the run.
    pub render: Option<super::pictures::RenderSpec>,
    /// Passes over the stream (`[training]`; 1: learn online only).
    pub training_passes: u32,
    pub control_test: Option<ControlTest>,
    /// `[[measures]]` and the `[checks]` on them.
    pub measures: super::measures::Measures,
}

/// The landmarks of the simulated world that a `[control_test]` may aim for.
pub const LANDMARKS: [&str; 3] = ["lamp", "dock", "centre"];

/// `[control_test]`, resolved: after training, `episodes` episodes of `ticks` ticks from
/// `start` under the greedy policy of control demon `demon`, and as many under the behaviour.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlTest {
    /// The control demon's index.
    pub demon: usize,
    pub episodes: usize,
    pub ticks: u64,
    /// A landmark of [`LANDMARKS`].
    pub goal: String,
    pub radius: f64,
    /// The start position, m; `None`: the centre of the pen.
    pub start: Option<[f64; 2]>,
    pub heading_spread_deg: f64,
    pub compare_behaviour: bool,
    /// `(action, ticks)` of rest before each episode.
    pub rest: Option<(usize, u64)>,
}

/// The actions of a simulated robot spec.
fn self_actions(robot: &RobotSpec) -> ActionSet {
    match robot {
        RobotSpec::Simulated { actions, .. } => actions.clone(),
        RobotSpec::Replay(r) => r.actions.clone(),
        RobotSpec::Serial(_) => horde_robot::create_actions(),
    }
}

impl Scenario {
    /// The channel ranges the feature function is built over (the legend's, in its order).
    pub fn channel_ranges(&self) -> Vec<ChannelRange> {
        channel_ranges(&self.legend)
    }

    /// The feature function (valid: it was built once during validation).
    pub fn feature_function(&self) -> FeatureFunction {
        let predictions: Vec<ChannelRange> = self
            .prediction_inputs
            .iter()
            .map(|p| p.range.clone())
            .collect();
        self.features
            .build(&self.channel_ranges(), &predictions)
            .expect("the feature spec was built during validation")
    }

    /// A fresh Horde with every demon (valid: it was built once during validation). With more
    /// than one training pass every demon learns on the reference path, which has episodes
    /// ([`Horde::start_episode`]).
    pub fn build_horde(&self, n_features: usize) -> Horde {
        let active = self.feature_function().active_count();
        let mut horde = build_horde(&self.demons, n_features, self.actions.len(), active)
            .map_err(|(_, e)| e)
            .expect("the Horde was built during validation");
        if self.training_passes > 1 {
            horde.set_fast(false);
        }
        horde
    }

    /// The demons that are evaluated (at most `record.evaluate_at_most`, evenly spaced): those
    /// whose target policy is the behaviour, the only ones whose returns the run itself samples
    /// (an off-policy demon's question is about another policy: thesis §8.4.1 measures those on
    /// on-policy excursions).
    pub fn evaluated_demons(&self) -> Vec<usize> {
        let on_policy: Vec<usize> = (0..self.demons.len())
            .filter(|&k| matches!(self.demons[k].question.policy, TargetPolicy::Behaviour))
            .collect();
        let n = on_policy.len();
        let k = self.record.evaluate_at_most.min(n);
        if k == n {
            return on_policy;
        }
        let mut picked: Vec<usize> = (0..k).map(|i| on_policy[i * n / k]).collect();
        picked.dedup();
        picked
    }

    /// The replay, when the robot is one.
    pub fn replay(&self) -> Option<&Replay> {
        match &self.robot {
            RobotSpec::Replay(r) => Some(r),
            RobotSpec::Simulated { .. } | RobotSpec::Serial(_) => None,
        }
    }

    /// One line about the scenario, for `horde check`.
    pub fn describe(&self) -> String {
        let f = self.feature_function();
        let active = f
            .active_count()
            .map_or("a varying number".to_owned(), |a| a.to_string());
        let robot = match &self.robot {
            RobotSpec::Simulated { kind, .. } => format!("simulated {}", kind.name()),
            RobotSpec::Serial(spec) => format!("the Create on {}", spec.target.describe()),
            RobotSpec::Replay(r) => format!(
                "replay of {} ({} rows, legend {})",
                r.log.path.display(),
                r.log.len(),
                match &r.legend_source {
                    LegendSource::Scenario => "from the scenario".to_owned(),
                    LegendSource::File(p) => format!("from {}", p.display()),
                    LegendSource::Inferred => "inferred from the log".to_owned(),
                    LegendSource::Robot(name) => format!("of the {name}"),
                }
            ),
        };
        format!(
            "scenario `{}` is valid: {} demons ({} generated), {} features ({} active), {} \
             channels, {} actions, {} ticks of {} s, seed {}, {robot}",
            self.name,
            self.demons.len(),
            self.generated,
            f.n(),
            active,
            self.legend.len(),
            self.actions.len(),
            self.ticks,
            self.control_period,
            self.seed,
        )
    }
}

fn channel_ranges(legend: &Legend) -> Vec<ChannelRange> {
    legend
        .iter()
        .map(|c| ChannelRange::new(c.name.clone(), c.min, c.max))
        .collect()
}

/// Reads and validates the scenario file at `path`.
pub fn parse(path: &Path, overrides: &Overrides) -> Result<Scenario, ScenarioError> {
    parse_from(path, path.parent().unwrap_or(Path::new(".")), overrides)
}

/// Reads and validates the scenario file at `path`, its relative paths starting at `base_dir`
/// (a run directory's copy of a scenario: see
/// [`RunFile::parse_scenario`](super::runner::RunFile::parse_scenario)).
pub fn parse_from(
    path: &Path,
    base_dir: &Path,
    overrides: &Overrides,
) -> Result<Scenario, ScenarioError> {
    let file = std::fs::File::open(path).map_err(|source| ScenarioError::Read {
        path: path.to_owned(),
        source,
    })?;
    parse_reader(file, &path.display().to_string(), base_dir, overrides)
}

/// Reads and validates a scenario from `reader`; `origin` names it in messages and `base_dir` is
/// where its relative paths start.
pub fn parse_reader(
    mut reader: impl Read,
    origin: &str,
    base_dir: &Path,
    overrides: &Overrides,
) -> Result<Scenario, ScenarioError> {
    let mut text = String::new();
    reader
        .read_to_string(&mut text)
        .map_err(|source| ScenarioError::Read {
            path: PathBuf::from(origin),
            source,
        })?;
    parse_str(&text, origin, base_dir, overrides)
}

/// Validates a scenario held in a string (see [`parse_reader`]).
pub fn parse_str(
    text: &str,
    origin: &str,
    base_dir: &Path,
    overrides: &Overrides,
) -> Result<Scenario, ScenarioError> {
    let src = SourceText { origin, text };
    let raw: RawScenario = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        src.error(span, e.message().trim_end().replace('\n', "; "))
    })?;
    Validator {
        src,
        base_dir,
        overrides,
    }
    .scenario(raw)
}

type Result2<T> = Result<T, ScenarioError>;

pub(super) struct Validator<'a> {
    src: SourceText<'a>,
    base_dir: &'a Path,
    overrides: &'a Overrides,
}

/// A feature input name waiting for the demons to be known.
struct PendingPrediction {
    demon: String,
    span: Range<usize>,
}

/// The learner keys of one level (a demon, a generator, `[defaults]`).
#[derive(Clone, Copy, Default)]
struct LearnerLayer<'r> {
    learner: Option<&'r Spanned<LearnerKind>>,
    alpha: Option<&'r Spanned<f64>>,
    alpha_h: Option<&'r Spanned<f64>>,
    lambda: Option<&'r Spanned<f64>>,
    normalise: Option<bool>,
    lstd_epsilon: Option<&'r Spanned<f64>>,
    rupee: Option<bool>,
    ude: Option<bool>,
    trace_max: Option<&'r Spanned<f64>>,
    rupee_scalar: Option<bool>,
}

macro_rules! layer {
    ($r:expr) => {
        LearnerLayer {
            learner: $r.learner.as_ref(),
            alpha: $r.alpha.as_ref(),
            alpha_h: $r.alpha_h.as_ref(),
            lambda: $r.lambda.as_ref(),
            normalise: $r.normalise,
            lstd_epsilon: $r.lstd_epsilon.as_ref(),
            rupee: $r.rupee,
            ude: $r.ude,
            trace_max: $r.trace_max.as_ref(),
            rupee_scalar: $r.rupee_scalar,
        }
    };
}

/// A demon's learner with every key resolved; `kind_span` is where the kind was named.
struct ResolvedLearner {
    kind: LearnerKind,
    params: LearnerParams,
    rupee: bool,
    ude: bool,
    rupee_scalar: bool,
    kind_span: Option<Range<usize>>,
}

/// The built-in learner: TD(λ), α₀ = 0.1 per active feature, λ = 0.9 (the nexting settings).
const DEFAULT_ALPHA: f64 = 0.1;
const DEFAULT_LAMBDA: f64 = 0.9;

impl<'a> Validator<'a> {
    pub(super) fn err(&self, span: Range<usize>, message: impl Into<String>) -> ScenarioError {
        self.src.error(span, message)
    }

    fn scenario(&self, raw: RawScenario) -> Result2<Scenario> {
        let name = raw.name.as_ref().map_or_else(
            || {
                Path::new(self.src.origin)
                    .file_stem()
                    .map_or("scenario".to_owned(), |s| s.to_string_lossy().into_owned())
            },
            |n| n.get_ref().clone(),
        );
        if let Some(n) = &raw.name
            && (n.get_ref().is_empty() || n.get_ref().contains(['/', '\\']))
        {
            return Err(self.err(
                n.span(),
                "`name` must be non-empty and contain no `/` or `\\` (it names the run)",
            ));
        }
        // A replay of a run's log runs with that run's seed (its `run.json`), unless told.
        let run_seed = self
            .overrides
            .replay_log
            .as_ref()
            .and_then(|log| super::runner::RunFile::read(log.parent()?).ok())
            .map(|r| r.seed);
        let seed = match (self.overrides.seed.or(run_seed), &raw.seed) {
            (Some(s), _) => s,
            (None, Some(s)) => u64::try_from(*s.get_ref()).map_err(|_| {
                self.err(
                    s.span(),
                    format!("`seed` = {} is negative: a seed is ≥ 0", s.get_ref()),
                )
            })?,
            (None, None) => 0,
        };

        let robot = self.robot(&raw.robot, raw.control_period.as_ref(), seed)?;
        let (mut robot_spec, legend, actions, control_period) = robot;
        // A simulated run evaluated again (`horde eval`, `horde replay LOG`) replays its log: the
        // log holds the world it ran in, and `[world]` is not read.
        if let Some(world) = &raw.world
            && self.overrides.replay_log.is_none()
        {
            self.world(world, &mut robot_spec)?;
        }
        let replay = match &robot_spec {
            RobotSpec::Replay(r) => Some(Arc::clone(r)),
            RobotSpec::Simulated { .. } | RobotSpec::Serial(_) => None,
        };

        let ticks = self.length(
            raw.length.as_ref(),
            control_period,
            replay.as_deref(),
            &raw.robot,
        )?;
        // A log given on the command line (`horde replay`, `horde eval`) replaces the robot and
        // with it the behaviour: the actions are the log's, whatever drove the original run.
        let behaviour = if self.overrides.replay_log.is_some() {
            BehaviourSpec::Recorded
        } else {
            self.behaviour(
                raw.behaviour.as_ref(),
                &legend,
                &actions,
                replay.is_some(),
                &raw.robot,
            )?
        };

        let names: Vec<&str> = legend.names().collect();
        let (features, pending, ranges) = self.features(&raw.features, &legend)?;

        // Demons: explicit ones, then generated ones.
        let mut demons: Vec<DemonSpec> = Vec::new();
        let mut spans: Vec<Range<usize>> = Vec::new();
        let defaults = layer!(raw.defaults);
        let feature_n = {
            // The size of x does not depend on the prediction ranges.
            let mut unique: Vec<ChannelRange> = Vec::new();
            for p in &pending {
                if !unique.iter().any(|u| u.name == p.demon) {
                    unique.push(ChannelRange::new(p.demon.clone(), 0.0, 1.0));
                }
            }
            features
                .build(&channel_ranges(&legend), &unique)
                .map_err(|e| self.err(raw.features.span(), format!("invalid features: {e}")))?
                .n()
        };
        let ctx = DemonContext {
            names: &names,
            actions: &actions,
            n_features: feature_n,
            seed,
            has_mu: replay.as_ref().is_none_or(|r| r.recorded_mu.is_some()),
        };
        for d in &raw.demons {
            let spec = self.demon(d, &defaults, &ctx, &demons)?;
            demons.push(spec);
            spans.push(d.get_ref().name.span());
        }
        let explicit = demons.len();
        for g in &raw.generate {
            for spec in self.generate(g, &defaults, &ctx, &legend)? {
                demons.push(spec);
                spans.push(g.span());
            }
        }
        if demons.is_empty() {
            return Err(self.err(
                0..0,
                "the scenario declares no demons: add `[[demons]]` entries or `[[generate]]` rules",
            ));
        }

        // Prediction inputs of the features, now that the demons are known.
        let by_name: HashMap<&str, usize> = demons
            .iter()
            .enumerate()
            .map(|(i, d)| (d.name.as_str(), i))
            .collect();
        let mut prediction_inputs: Vec<PredictionInput> = Vec::new();
        for p in &pending {
            let Some(&id) = by_name.get(p.demon.as_str()) else {
                return Err(self.err(
                    p.span.clone(),
                    format!(
                        "feature input `{PREDICTION_PREFIX}{}` names no demon of this scenario",
                        p.demon
                    ),
                ));
            };
            if prediction_inputs.iter().any(|q| q.demon.0 == id) {
                continue;
            }
            let Some(&(_, min, max)) = ranges.iter().find(|r| r.0 == p.demon) else {
                return Err(self.err(
                    p.span.clone(),
                    format!(
                        "feature input `{PREDICTION_PREFIX}{}` needs a range: add \
                         `[[features.prediction_ranges]]` with `demon = \"{}\"`, `min` and `max`",
                        p.demon, p.demon
                    ),
                ));
            };
            prediction_inputs.push(PredictionInput {
                demon: DemonId(id),
                range: ChannelRange::new(p.demon.clone(), min, max),
            });
        }
        let prediction_ranges: Vec<ChannelRange> =
            prediction_inputs.iter().map(|p| p.range.clone()).collect();
        let function = features
            .build(&channel_ranges(&legend), &prediction_ranges)
            .map_err(|e| self.err(raw.features.span(), format!("invalid features: {e}")))?;

        if let Err((k, e)) = build_horde(
            &demons,
            function.n(),
            actions.len(),
            function.active_count(),
        ) {
            return Err(self.err(spans[k].clone(), format!("invalid demon: {e}")));
        }

        let mut behaviour = behaviour;
        if let BehaviourSpec::Greedy { demon, .. } = &mut behaviour {
            let name = raw
                .behaviour
                .as_ref()
                .and_then(|b| b.get_ref().demon.as_ref())
                .expect("a greedy behaviour names its demon");
            *demon = self.control_demon(name, &demons)?;
        }
        let training_passes = self.training(raw.training.as_ref())?;
        if training_passes > 1
            && let (BehaviourSpec::Excursions(_), Some(t)) = (&behaviour, &raw.training)
        {
            return Err(self.err(
                t.span(),
                "`[training]` passes > 1 cannot be combined with behaviour `excursions`: the \
                 further passes would learn from the tests and recoveries too",
            ));
        }
        let control_test = match &raw.control_test {
            Some(t) => Some(self.control_test(t, &demons, &robot_spec)?),
            None => None,
        };

        let mut record = self.record(&raw.record)?;
        if let Some(name) = &raw.record.best_static {
            let k = demons
                .iter()
                .position(|d| &d.name == name.get_ref())
                .ok_or_else(|| {
                    self.err(
                        name.span(),
                        format!(
                            "`best_static` names no demon of this scenario: `{}`",
                            name.get_ref()
                        ),
                    )
                })?;
            if demons[k].kind.uses_state_action_features() {
                return Err(self.err(
                    name.span(),
                    "`best_static` fits state features to a demon's returns: it needs a \
                     prediction demon, not a GQ(λ) one",
                ));
            }
            record.best_static = Some(k);
        }
        let events = self.events(&raw.events, control_period, ticks, replay.is_some())?;
        let mut checks = self.checks(&raw.checks)?;
        (checks.monitor_event, checks.action_after_event) =
            self.event_checks(&raw.checks, &events, &record, &demons, &actions, &behaviour)?;
        self.resolve_ude_adaptive(&raw, &mut behaviour, &demons)?;
        let measures = super::measures::resolve(
            &super::measures::Context {
                src: self.src,
                demons: &demons,
                legend: &legend,
                actions: &actions,
                simulated: matches!(robot_spec, RobotSpec::Simulated { .. }),
            },
            &raw.measures,
            raw.checks.measure_at_least.as_ref(),
            raw.checks.measure_at_most.as_ref(),
        )?;
        let render = match &raw.render {
            None => None,
            Some(r) => Some(self.render(r, &robot_spec, ticks, &demons)?),
        };

        if let RobotSpec::Simulated { kind, .. } = &robot_spec
            && !kind.available()
        {
            return Err(self.err(
                raw.robot.get_ref().kind.span(),
                format!(
                    "robot kind `{}` is not simulated yet (the rest of the scenario is valid); \
                     allowed now: `critterbot` (simulated) or `replay` (a recorded log)",
                    kind.name()
                ),
            ));
        }

        Ok(Scenario {
            name,
            description: raw.description.clone(),
            origin: self.src.origin.to_owned(),
            source: self.src.text.to_owned(),
            seed,
            ticks,
            control_period,
            robot: robot_spec,
            legend,
            actions,
            behaviour,
            features,
            prediction_inputs,
            generated: demons.len() - explicit,
            demons,
            record,
            events,
            checks,
            render,
            training_passes,
            control_test,
            measures,
        })
    }

    /// The index of control demon `name` (one learned by Greedy-GQ(λ)).
    fn control_demon(&self, name: &Spanned<String>, demons: &[DemonSpec]) -> Result2<usize> {
        let controls: Vec<&str> = demons
            .iter()
            .filter(|d| d.kind == LearnerKind::GreedyGq)
            .map(|d| d.name.as_str())
            .collect();
        let allowed = if controls.is_empty() {
            "this scenario declares none (a control demon has `learner = \"greedy_gq\"`)".to_owned()
        } else {
            format!("its control demons are `{}`", controls.join("`, `"))
        };
        match demons.iter().position(|d| &d.name == name.get_ref()) {
            Some(k) if demons[k].kind == LearnerKind::GreedyGq => Ok(k),
            Some(_) => Err(self.err(
                name.span(),
                format!(
                    "demon `{}` is not a control demon (learned by Greedy-GQ(λ)): {allowed}",
                    name.get_ref()
                ),
            )),
            None => Err(self.err(
                name.span(),
                format!("no demon `{}` is declared: {allowed}", name.get_ref()),
            )),
        }
    }

    /// `[training]`: the number of passes over the stream (default 1).
    fn training(&self, raw: Option<&Spanned<RawTraining>>) -> Result2<u32> {
        let Some(passes) = raw.and_then(|t| t.get_ref().passes.as_ref()) else {
            return Ok(1);
        };
        match u32::try_from(*passes.get_ref()) {
            Ok(p) if (1..=100).contains(&p) => Ok(p),
            _ => Err(self.err(
                passes.span(),
                format!(
                    "`passes` = {} is not allowed: it is a number of passes over the run's \
                     stream, 1 to 100",
                    passes.get_ref()
                ),
            )),
        }
    }

    /// `[control_test]`, resolved against the demons and the robot.
    fn control_test(
        &self,
        raw: &Spanned<RawControlTest>,
        demons: &[DemonSpec],
        robot: &RobotSpec,
    ) -> Result2<ControlTest> {
        let t = raw.get_ref();
        if !matches!(robot, RobotSpec::Simulated { .. }) {
            return Err(self.err(
                raw.span(),
                "`[control_test]` puts a simulated robot at its start pose for each episode: it \
                 needs a simulated `[robot]` (`critterbot`), not a replay",
            ));
        }
        let demon = self.control_demon(&t.demon, demons)?;
        let positive = |key: &str, v: &Spanned<i64>, max: i64| -> Result2<u64> {
            let x = *v.get_ref();
            if (1..=max).contains(&x) {
                Ok(x as u64)
            } else {
                Err(self.err(
                    v.span(),
                    format!("`{key}` = {x} is not allowed: it must be 1 to {max}"),
                ))
            }
        };
        let episodes = positive("episodes", &t.episodes, 1000)? as usize;
        let ticks = positive("ticks", &t.ticks, 1_000_000)?;
        let goal = t.goal.get_ref().clone();
        if !LANDMARKS.contains(&goal.as_str()) {
            return Err(self.err(
                t.goal.span(),
                format!(
                    "unknown goal `{goal}`: allowed landmarks are `{}`",
                    LANDMARKS.join("`, `")
                ),
            ));
        }
        let radius = *t.radius.get_ref();
        if !(radius.is_finite() && radius > 0.0) {
            return Err(self.err(
                t.radius.span(),
                format!("`radius` = {radius} is not allowed: a distance in m, > 0"),
            ));
        }
        let start = match &t.start {
            Some(s) => {
                let [x, y] = *s.get_ref();
                if !(x.is_finite() && y.is_finite()) {
                    return Err(self.err(s.span(), "`start` must be two finite numbers [x, y], m"));
                }
                Some([x, y])
            }
            None => None,
        };
        let heading_spread_deg = match &t.heading_spread_deg {
            Some(v) if v.get_ref().is_finite() && (0.0..=360.0).contains(v.get_ref()) => {
                *v.get_ref()
            }
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    format!(
                        "`heading_spread_deg` = {} is not allowed: degrees, 0 to 360",
                        v.get_ref()
                    ),
                ));
            }
            None => 60.0,
        };
        let rest = match &t.rest {
            Some(r) => {
                let r = r.get_ref();
                let actions = &self_actions(robot);
                Some((
                    self.action(&r.action, actions)?,
                    positive("ticks", &r.ticks, 1_000_000)?,
                ))
            }
            None => None,
        };
        Ok(ControlTest {
            demon,
            episodes,
            ticks,
            rest,
            goal,
            radius,
            start,
            heading_spread_deg,
            compare_behaviour: t.compare_behaviour.unwrap_or(true),
        })
    }

    // ---------------------------------------------------------------- robot

    /// `[world]`: the pen a simulated robot runs in, and this scenario's changes to it.
    fn world(&self, raw: &Spanned<RawWorld>, robot: &mut RobotSpec) -> Result2<()> {
        let w = raw.get_ref();
        let RobotSpec::Simulated { pen, .. } = robot else {
            return Err(self.err(
                raw.span(),
                "`[world]` applies only to a simulated robot (`kind = \"critterbot\"` or \
                 `\"create\"`): a log or a real robot brings its own world",
            ));
        };
        let mut data = match &w.pen {
            None => horde_sim::Pen::rlai().data().clone(),
            Some(file) => {
                let path = self.base_dir.join(file.get_ref());
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    self.err(
                        file.span(),
                        format!("cannot read the pen file `{}`: {e}", path.display()),
                    )
                })?;
                horde_sim::PenData::parse(&text, &path.display().to_string())
                    .map_err(|e| self.err(file.span(), format!("a bad pen file: {e}")))?
            }
        };
        if let Some(floor) = &w.floor {
            if !data.surface.contains_key(floor.get_ref()) {
                let known: Vec<&str> = data.surface.keys().map(String::as_str).collect();
                return Err(self.err(
                    floor.span(),
                    format!(
                        "`floor` = \"{}\" is not a surface of the pen: allowed: {}",
                        floor.get_ref(),
                        known.join(", ")
                    ),
                ));
            }
            data.floor.surface = floor.get_ref().clone();
            data.floor.region.clear();
        }
        if let Some(light) = &w.room_light {
            let v = *light.get_ref();
            if !(v.is_finite() && v >= 0.0) {
                return Err(self.err(
                    light.span(),
                    format!("`room_light` = {v} is not allowed: Light counts, ≥ 0"),
                ));
            }
            data.room.light = v;
        }
        for raw_lamp in &w.lamp {
            let l = raw_lamp.get_ref();
            let names: Vec<String> = data.lamp.iter().map(|d| d.name.clone()).collect();
            let Some(lamp) = data.lamp.iter_mut().find(|d| &d.name == l.name.get_ref()) else {
                return Err(self.err(
                    l.name.span(),
                    format!(
                        "`name` = \"{}\" names no lamp of the pen: its lamps are {}",
                        l.name.get_ref(),
                        if names.is_empty() {
                            "none".to_owned()
                        } else {
                            names.join(", ")
                        }
                    ),
                ));
            };
            if let Some(i) = &l.intensity {
                let v = *i.get_ref();
                if !(v.is_finite() && v >= 0.0) {
                    return Err(self.err(
                        i.span(),
                        format!(
                            "`intensity` = {v} is not allowed: Light counts head-on at 1 m, ≥ 0"
                        ),
                    ));
                }
                lamp.intensity = v;
            }
            if let Some(p) = &l.position {
                let [x, y] = *p.get_ref();
                let size = data.size;
                if !(x > 0.0 && x < size[0] && y > 0.0 && y < size[1]) {
                    return Err(self.err(
                        p.span(),
                        format!(
                            "`position` = [{x}, {y}] is outside the pen: allowed 0 < x < {}, \
                             0 < y < {} (m)",
                            size[0], size[1]
                        ),
                    ));
                }
                lamp.position[0] = x;
                lamp.position[1] = y;
            }
            if let Some(on) = l.on {
                lamp.on = on;
            }
        }
        let checked = data
            .check()
            .map_err(|e| self.err(raw.span(), format!("the pen this `[world]` makes: {e}")))?;
        *pen = Some(Arc::new(checked));
        Ok(())
    }

    fn robot(
        &self,
        raw: &Spanned<RawRobot>,
        control_period: Option<&Spanned<f64>>,
        seed: u64,
    ) -> Result2<(RobotSpec, Legend, ActionSet, f64)> {
        let r = raw.get_ref();
        let kind = r.kind.get_ref().as_str();
        let simulated = match kind {
            "critterbot" => Some(SimulatedKind::Critterbot),
            "create" | "create-serial" => Some(SimulatedKind::Create),
            "replay" => None,
            other => {
                return Err(self.err(
                    r.kind.span(),
                    format!(
                        "unknown robot kind `{other}`: allowed: `critterbot`, `create` (simulated), \
                         `create-serial` (the Create's serial driver), `replay` (a recorded log)"
                    ),
                ));
            }
        };
        if let Some(log) = &self.overrides.replay_log {
            return self.replay(raw, log.clone(), None, control_period, simulated);
        }
        let serial_only: [(&str, Option<Range<usize>>); 4] = [
            ("port", r.port.as_ref().map(Spanned::span)),
            ("baud", r.baud.as_ref().map(Spanned::span)),
            ("tcp", r.tcp.as_ref().map(Spanned::span)),
            ("mode", r.mode.as_ref().map(Spanned::span)),
        ];
        if kind != "create-serial" {
            for (key, span) in &serial_only {
                if let Some(span) = span {
                    return Err(self.err(
                        span.clone(),
                        format!(
                            "`{key}` applies only to `kind = \"create-serial\"` (the serial \
                             driver of the Create)"
                        ),
                    ));
                }
            }
        }
        match simulated {
            Some(sim) => {
                let replay_only: [(&str, Option<Range<usize>>); 8] = [
                    ("log", r.log.as_ref().map(Spanned::span)),
                    ("time_column", r.time_column.as_ref().map(Spanned::span)),
                    ("action_column", r.action_column.as_ref().map(Spanned::span)),
                    ("mu_column", r.mu_column.as_ref().map(Spanned::span)),
                    ("legend", r.legend.as_ref().map(Spanned::span)),
                    (
                        "channels",
                        r.channels
                            .as_ref()
                            .and_then(|c| c.first())
                            .map(Spanned::span),
                    ),
                    (
                        "actions",
                        r.actions
                            .as_ref()
                            .and_then(|c| c.first())
                            .map(Spanned::span),
                    ),
                    ("", None),
                ];
                for (key, span) in replay_only {
                    if let Some(span) = span {
                        return Err(self.err(
                            span,
                            format!(
                                "`{key}` applies only to `kind = \"replay\"`: a simulated robot \
                                 has its own legend and actions"
                            ),
                        ));
                    }
                }
                let (legend, actions, default_period) = match sim {
                    SimulatedKind::Critterbot => (critterbot_legend(), critterbot_actions(), 0.1),
                    SimulatedKind::Create => (create_legend(), create_actions(), 0.03),
                };
                let actions = match (&r.action_set, sim) {
                    (None, _) => actions,
                    (Some(set), SimulatedKind::Critterbot) => match set.get_ref().as_str() {
                        "nexting" => critterbot_actions(),
                        "light-seeking" => horde_robot::critterbot_light_seeking_actions(),
                        "xytheta" => horde_robot::critterbot_xytheta_actions(),
                        other => {
                            return Err(self.err(
                                set.span(),
                                format!(
                                    "unknown `action_set` `{other}`: the Critterbot's are \
                                     `nexting` (7 voltage actions, the default), `light-seeking` \
                                     (27 wheel-velocity actions) and `xytheta`"
                                ),
                            ));
                        }
                    },
                    (Some(set), other) => {
                        return Err(self.err(
                            set.span(),
                            format!(
                                "`action_set` applies to the simulated Critterbot only; the {} \
                                 has one action set",
                                other.name()
                            ),
                        ));
                    }
                };
                let period = match control_period {
                    // A real robot's learning step: 30 ms by default, as in thesis §9.
                    None if kind == "create-serial" => 0.03,
                    Some(p) => {
                        let v = *p.get_ref();
                        if !(v.is_finite() && v >= legend.cycle_seconds()) {
                            return Err(self.err(
                                p.span(),
                                format!(
                                    "`control_period` = {v} s is not allowed: it must be at least \
                                     the robot's sensor cycle, {} s",
                                    legend.cycle_seconds()
                                ),
                            ));
                        }
                        // The simulator steps whole sensor cycles.
                        let cycles = v / legend.cycle_seconds();
                        if (cycles - cycles.round()).abs() > 1e-6 {
                            return Err(self.err(
                                p.span(),
                                format!(
                                    "`control_period` = {v} s is not allowed: the simulated {} \
                                     steps whole sensor cycles of {} s, so it must be a multiple \
                                     of that",
                                    sim.name(),
                                    legend.cycle_seconds()
                                ),
                            ));
                        }
                        v
                    }
                    None => default_period,
                };
                if kind == "create-serial" {
                    let spec = self.serial(raw, period)?;
                    return Ok((RobotSpec::Serial(spec), legend, actions, period));
                }
                let camera = match &r.camera {
                    None => None,
                    Some(c) => {
                        let c = c.get_ref();
                        let n = *c.pixels.get_ref();
                        let seed = c.seed.map_or(seed, |s| s as u64);
                        let sampler = usize::try_from(n)
                            .ok()
                            .and_then(|n| PixelSampler::new(n, 160, 120, seed).ok())
                            .ok_or_else(|| {
                                self.err(
                                    c.pixels.span(),
                                    format!(
                                        "`pixels` = {n} is not allowed: the camera has 160 × 120 \
                                         pixels, so pick 1..=19200"
                                    ),
                                )
                            })?;
                        Some(CameraSpec { sampler })
                    }
                };
                let legend = match &camera {
                    None => legend,
                    Some(c) => super::camera::with_camera_channels(&legend, &c.sampler),
                };
                Ok((
                    RobotSpec::Simulated {
                        kind: sim,
                        control_period: period,
                        actions: actions.clone(),
                        camera,
                        pen: None,
                    },
                    legend,
                    actions,
                    period,
                ))
            }
            None => {
                if let Some(set) = &r.action_set {
                    return Err(self.err(
                        set.span(),
                        "`action_set` applies to a simulated Critterbot: a replay's actions are \
                         those of its log (`actions = [...]` names them)",
                    ));
                }
                if let Some(c) = &r.camera {
                    return Err(self.err(
                        c.span(),
                        "`[robot.camera]` applies only to a simulated robot: a replayed log \
                         brings its camera channels with it",
                    ));
                }
                let Some(log) = &r.log else {
                    return Err(self.err(
                        raw.span(),
                        "a replay robot needs `log = \"PATH\"`, a CSV relative to the scenario's \
                         folder",
                    ));
                };
                let path = self.base_dir.join(log.get_ref());
                self.replay(raw, path, Some(log.span()), control_period, None)
            }
        }
    }

    /// `kind = "create-serial"`: `port` (with `baud`) or `tcp`, and `mode`.
    fn serial(&self, raw: &Spanned<RawRobot>, control_period: f64) -> Result2<SerialSpec> {
        let r = raw.get_ref();
        let target = match (&r.port, &r.tcp) {
            (Some(port), None) => {
                let baud = match &r.baud {
                    None => 57_600,
                    Some(b) => {
                        let v = *b.get_ref();
                        let allowed = horde_drivers::oi::BaudRate::ALL.map(|b| b.bits_per_second());
                        match u32::try_from(v) {
                            Ok(v) if allowed.contains(&v) => v,
                            _ => {
                                return Err(self.err(
                                    b.span(),
                                    format!(
                                        "`baud` = {v} is not a rate of the Open Interface: \
                                         allowed {}",
                                        allowed.map(|a| a.to_string()).join(", ")
                                    ),
                                ));
                            }
                        }
                    }
                };
                if port.get_ref().trim().is_empty() {
                    return Err(self.err(port.span(), "`port` is empty: name a serial port"));
                }
                SerialTarget::Port {
                    path: port.get_ref().clone(),
                    baud,
                }
            }
            (None, Some(tcp)) => {
                if let Some(b) = &r.baud {
                    return Err(self.err(
                        b.span(),
                        "`baud` applies to a serial `port`, not to a `tcp` address",
                    ));
                }
                let addr = tcp.get_ref();
                let valid = addr
                    .rsplit_once(':')
                    .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok());
                if !valid {
                    return Err(self.err(
                        tcp.span(),
                        format!("`tcp` = \"{addr}\" is not an address: write HOST:PORT, e.g. \"127.0.0.1:5000\""),
                    ));
                }
                SerialTarget::Tcp(addr.clone())
            }
            (Some(_), Some(tcp)) => {
                return Err(self.err(
                    tcp.span(),
                    "`port` and `tcp` both given: a `create-serial` robot is on one of them",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    raw.span(),
                    "a `create-serial` robot needs `port = \"/dev/ttyUSB0\"` (and optionally \
                     `baud`) or `tcp = \"HOST:PORT\"`",
                ));
            }
        };
        let mode = match r.mode.as_ref().map(|m| (m, m.get_ref().as_str())) {
            None | Some((_, "safe")) => horde_drivers::DriveMode::Safe,
            Some((_, "full")) => horde_drivers::DriveMode::Full,
            Some((m, other)) => {
                return Err(self.err(
                    m.span(),
                    format!("unknown OI mode `{other}`: allowed `safe`, `full`"),
                ));
            }
        };
        Ok(SerialSpec {
            target,
            mode,
            control_period,
        })
    }

    fn replay(
        &self,
        raw: &Spanned<RawRobot>,
        path: PathBuf,
        log_span: Option<Range<usize>>,
        control_period: Option<&Spanned<f64>>,
        simulated: Option<SimulatedKind>,
    ) -> Result2<(RobotSpec, Legend, ActionSet, f64)> {
        let r = raw.get_ref();
        let at = log_span.clone().unwrap_or(r.kind.span());
        let options = ReadOptions {
            time_column: r
                .time_column
                .as_ref()
                .map_or(super::log::TIME_COLUMN.to_owned(), |t| t.get_ref().clone()),
            action_column: r.action_column.as_ref().map(|a| a.get_ref().clone()),
            mu_column: r.mu_column.as_ref().map(|a| a.get_ref().clone()),
            keep_predictions: false,
        };
        let log = LogData::read(&path, &options).map_err(|e| {
            self.err(
                at.clone(),
                format!(
                    "{e} (`log` must name a readable CSV with a header line, relative to the \
                     scenario's folder)"
                ),
            )
        })?;
        if log.len() < 2 {
            return Err(self.err(
                at,
                format!(
                    "log `{}` has {} full rows: a replay needs at least 2",
                    path.display(),
                    log.len()
                ),
            ));
        }
        if let Some(t) = &log.truncated {
            tracing::warn!(
                "{}:{}: the last line is cut short ({} bytes, no line end: a killed run?); it is \
                 left out, and the {} full rows before it are replayed",
                path.display(),
                t.line,
                t.bytes,
                log.len()
            );
        }
        if let Some(first) = log.non_finite.first() {
            tracing::warn!(
                "{}:{}: channel `{}` reads {} ({} non-finite readings in the log); a run stops \
                 there if a feature or a question reads it",
                path.display(),
                first.line,
                first.column,
                first.value,
                log.non_finite_count
            );
        }
        let period = log.median_period().unwrap_or(0.0);
        if !(period.is_finite() && period > 0.0) {
            return Err(self.err(
                at,
                format!(
                    "log `{}`: the time column does not advance (median step {period} s): each row \
                     is one tick, with its time in seconds",
                    path.display()
                ),
            ));
        }
        if let Some(p) = control_period {
            let v = *p.get_ref();
            if v.is_nan() || (v - period).abs() > 1e-6 * period.max(v.abs()) {
                return Err(self.err(
                    p.span(),
                    format!(
                        "`control_period` = {v} s does not match the log, whose rows are {period} \
                         s apart: a replay runs at its log's period (leave `control_period` out)"
                    ),
                ));
            }
        }

        // The legend and actions.
        let beside = path.parent().map(|d| d.join("robot.json"));
        let file: Option<(PathBuf, Option<Range<usize>>)> = match &r.legend {
            Some(l) if self.overrides.replay_log.is_none() => {
                Some((self.base_dir.join(l.get_ref()), Some(l.span())))
            }
            _ => beside.filter(|b| b.is_file()).map(|b| (b, None)),
        };
        let (legend, file_actions, source) = if let (Some((file, span)), true) = (
            &file,
            self.overrides.replay_log.is_some() || r.channels.is_none(),
        ) {
            let at = span.clone().unwrap_or(at.clone());
            let text = std::fs::read_to_string(file).map_err(|e| {
                self.err(
                    at.clone(),
                    format!("cannot read legend `{}`: {e}", file.display()),
                )
            })?;
            let robot: RobotFile = serde_json::from_str::<RobotFile>(&text)
                .or_else(|_| {
                    serde_json::from_str::<Legend>(&text).map(|legend| RobotFile {
                        legend,
                        actions: None,
                    })
                })
                .map_err(|e| {
                    self.err(
                        at.clone(),
                        format!(
                            "legend `{}` is neither a robot.json (`{{\"legend\": …, \"actions\": …}}`) \
                             nor a legend: {e}",
                            file.display()
                        ),
                    )
                })?;
            (
                robot.legend,
                robot.actions,
                LegendSource::File(file.clone()),
            )
        } else if let Some(kind) = simulated {
            let legend = match kind {
                SimulatedKind::Critterbot => critterbot_legend(),
                SimulatedKind::Create => create_legend(),
            };
            (legend, None, LegendSource::Robot(kind.name().to_owned()))
        } else if let Some(channels) = &r.channels {
            let mut specs = Vec::with_capacity(channels.len());
            for c in channels {
                let c = c.get_ref();
                let kind = c
                    .kind
                    .as_ref()
                    .map_or(ChannelKind::Continuous, |k| *k.get_ref());
                let spec = ChannelSpec::new(
                    c.name.get_ref().clone(),
                    c.unit.clone(),
                    *c.min.get_ref(),
                    *c.max.get_ref(),
                    kind,
                );
                let reserved = [
                    super::log::TIME_COLUMN,
                    super::log::ACTION_COLUMN,
                    super::log::MU_COLUMN,
                ];
                if reserved.contains(&spec.name.as_str())
                    || spec.name.starts_with(super::log::PREDICTION_COLUMN_PREFIX)
                {
                    return Err(self.err(
                        c.name.span(),
                        format!(
                            "channel name `{}` is reserved for a run log's own columns (`time`, \
                             `action`, `mu`, `pred:NAME`)",
                            spec.name
                        ),
                    ));
                }
                if log.channel_index(&spec.name).is_none() {
                    return Err(self.err(
                        c.name.span(),
                        format!(
                            "the log has no column `{}` (its channel columns: {})",
                            spec.name,
                            log.channel_names.join(", ")
                        ),
                    ));
                }
                if let Err(e) = Legend::new("replay", vec![spec.clone()], period) {
                    return Err(self.err(c.min.span(), format!("invalid channel: {e}")));
                }
                specs.push(spec);
            }
            let legend = Legend::new("replay", specs, period)
                .map_err(|e| self.err(channels[0].span(), format!("invalid channels: {e}")))?;
            (legend, None, LegendSource::Scenario)
        } else {
            let mut specs = Vec::with_capacity(log.channel_names.len());
            for (i, name) in log.channel_names.iter().enumerate() {
                let (lo, hi) = log.observed_range(i).unwrap_or((0.0, 1.0));
                let (lo, hi) = if lo < hi {
                    (lo, hi)
                } else {
                    (lo - 0.5, hi + 0.5)
                };
                specs.push(ChannelSpec::continuous(name.clone(), "", lo, hi));
            }
            let legend = Legend::new(
                simulated.map_or("replay", SimulatedKind::name),
                specs,
                period,
            )
            .map_err(|e| {
                self.err(
                    at.clone(),
                    format!("cannot infer a legend from log `{}`: {e}", path.display()),
                )
            })?;
            (legend, None, LegendSource::Inferred)
        };
        let mut columns = Vec::with_capacity(legend.len());
        for name in legend.names() {
            columns.push(log.channel_index(name).ok_or_else(|| {
                self.err(
                    at.clone(),
                    format!(
                        "log `{}` has no column `{name}`, which its legend lists",
                        path.display()
                    ),
                )
            })?);
        }

        let placeholder = || Command::Voltages(Vec::new());
        // The actions: the scenario's list, a robot.json's (which wins for a run's log given on
        // the command line), a simulated robot's own, or else the log's action column.
        let listed = match &r.actions {
            Some(list) => {
                let names: Vec<String> = list.iter().map(|a| a.get_ref().clone()).collect();
                Some(
                    ActionSet::new(names.clone(), names.iter().map(|_| placeholder()).collect())
                        .map_err(|e| self.err(list[0].span(), format!("invalid `actions`: {e}")))?,
                )
            }
            None => None,
        };
        let own = simulated.map(|k| match k {
            SimulatedKind::Critterbot => critterbot_actions(),
            SimulatedKind::Create => create_actions(),
        });
        let chosen = if self.overrides.replay_log.is_some() {
            file_actions.or(listed).or(own)
        } else {
            listed.or(file_actions).or(own)
        };
        let actions = if let Some(actions) = chosen {
            actions
        } else if let Some(recorded) = &log.actions {
            let mut names: Vec<String> = Vec::new();
            for a in recorded.iter().filter(|a| !a.is_empty()) {
                if !names.contains(a) {
                    names.push(a.clone());
                }
            }
            ActionSet::new(names.clone(), names.iter().map(|_| placeholder()).collect())
                .map_err(|e| self.err(at.clone(), format!("invalid actions in the log: {e}")))?
        } else {
            ActionSet::from_pairs([("none", placeholder())]).expect("a valid action set")
        };
        let recorded_actions = match &log.actions {
            Some(recorded) => {
                let mut indices = Vec::with_capacity(recorded.len());
                for (row, a) in recorded.iter().enumerate() {
                    if a.is_empty() {
                        indices.push(0);
                        continue;
                    }
                    indices.push(actions.index_of(a).ok_or_else(|| {
                        self.err(
                            at.clone(),
                            format!(
                                "{}:{}: the log records action `{a}`, which is not one of the \
                                 robot's actions ({})",
                                path.display(),
                                log.line(row),
                                actions.names().join(", ")
                            ),
                        )
                    })?);
                }
                indices
            }
            None => vec![0; log.len()],
        };
        if let Some(mu) = &log.mu
            && let Some(row) = (0..log.len() - 1).find(|&t| !(mu[t] > 0.0 && mu[t] <= 1.0))
        {
            return Err(self.err(
                at,
                format!(
                    "{}:{}: mu = {} is not a probability in (0, 1]",
                    path.display(),
                    log.line(row),
                    mu[row]
                ),
            ));
        }
        let recorded_mu = log.mu.clone();
        let replay = Replay {
            log,
            legend: legend.clone(),
            actions: actions.clone(),
            legend_source: source,
            columns,
            recorded_actions,
            recorded_mu,
        };
        Ok((RobotSpec::Replay(Arc::new(replay)), legend, actions, period))
    }

    // ---------------------------------------------------------------- length

    fn length(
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
                            format!("`ticks` = {v} is not allowed: a run has at least 1 tick"),
                        ));
                    }
                    v as u64
                }
                RawLength::Seconds(s) => {
                    let v = *s.get_ref();
                    if !(v.is_finite() && v >= period) {
                        return Err(self.err(
                            s.span(),
                            format!(
                                "`seconds` = {v} is not allowed: a run lasts at least one control \
                                 period ({period} s)"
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

    // ---------------------------------------------------------------- behaviour

    fn action(&self, name: &Spanned<String>, actions: &ActionSet) -> Result2<usize> {
        actions.index_of(name.get_ref()).ok_or_else(|| {
            self.err(
                name.span(),
                format!(
                    "unknown action `{}`: the robot's actions are {}",
                    name.get_ref(),
                    actions.names().join(", ")
                ),
            )
        })
    }

    fn channel(&self, name: &Spanned<String>, legend: &Legend) -> Result2<usize> {
        legend.index_of(name.get_ref()).ok_or_else(|| {
            self.err(
                name.span(),
                format!(
                    "unknown channel `{}`: the robot's channels are {}",
                    name.get_ref(),
                    legend.names().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    }

    fn probability(&self, key: &str, v: &Spanned<f64>, strict_upper: bool) -> Result2<f64> {
        let x = *v.get_ref();
        let ok = if strict_upper {
            (0.0..1.0).contains(&x)
        } else {
            (0.0..=1.0).contains(&x)
        };
        if ok {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                format!(
                    "`{key}` = {x} is not allowed: it is a probability in [0, 1{}",
                    if strict_upper { ")" } else { "]" }
                ),
            ))
        }
    }

    fn behaviour(
        &self,
        raw: Option<&Spanned<RawBehaviour>>,
        legend: &Legend,
        actions: &ActionSet,
        is_replay: bool,
        robot: &Spanned<RawRobot>,
    ) -> Result2<BehaviourSpec> {
        let Some(raw) = raw else {
            return if is_replay {
                Ok(BehaviourSpec::Recorded)
            } else {
                Err(self.err(
                    robot.span(),
                    "a simulated robot needs a `[behaviour]`: kind = `constant`, `random`, \
                     `scripted` or `wall_follower`",
                ))
            };
        };
        let b = raw.get_ref();
        let kind = b.kind.get_ref().as_str();
        let allowed: &[&str] = match kind {
            "recorded" => &[],
            "constant" => &["action"],
            "random" => &["persistence", "actions"],
            "scripted" => &["phases", "repeat"],
            "wall_follower" => &["wall_follower", "epsilon"],
            "greedy" => &["demon", "epsilon"],
            "excursions" => &["persistence", "actions", "excursions"],
            "ude_adaptive" => &[
                "demons",
                "threshold",
                "steps",
                "non_reactive_ticks",
                "bump",
                "recover",
            ],
            other => {
                return Err(self.err(
                    b.kind.span(),
                    format!(
                        "unknown behaviour kind `{other}`: allowed: `recorded`, `constant`, \
                         `random`, `scripted`, `wall_follower`, `greedy`, `excursions`, \
                         `ude_adaptive`"
                    ),
                ));
            }
        };
        let first = |v: &Option<Vec<Spanned<String>>>| {
            v.as_ref().and_then(|a| a.first()).map(Spanned::span)
        };
        let present: [(&str, Option<Range<usize>>); 15] = [
            ("demons", first(&b.demons)),
            ("threshold", b.threshold.as_ref().map(Spanned::span)),
            ("steps", b.steps.as_ref().map(Spanned::span)),
            (
                "non_reactive_ticks",
                b.non_reactive_ticks.as_ref().map(Spanned::span),
            ),
            ("bump", first(&b.bump)),
            (
                "recover",
                b.recover
                    .as_ref()
                    .and_then(|a| a.first())
                    .map(Spanned::span),
            ),
            ("action", b.action.as_ref().map(Spanned::span)),
            ("persistence", b.persistence.as_ref().map(Spanned::span)),
            (
                "actions",
                b.actions
                    .as_ref()
                    .and_then(|a| a.first())
                    .map(Spanned::span),
            ),
            (
                "phases",
                b.phases.as_ref().and_then(|a| a.first()).map(Spanned::span),
            ),
            ("repeat", b.repeat.map(|_| raw.span())),
            ("epsilon", b.epsilon.as_ref().map(Spanned::span)),
            ("wall_follower", b.wall_follower.as_ref().map(Spanned::span)),
            ("demon", b.demon.as_ref().map(Spanned::span)),
            ("excursions", b.excursions.as_ref().map(Spanned::span)),
        ];
        for (key, span) in present {
            if let Some(span) = span
                && !allowed.contains(&key)
            {
                return Err(self.err(
                    span,
                    format!(
                        "`{key}` does not apply to behaviour `{kind}`, which takes {}",
                        if allowed.is_empty() {
                            "no other keys".to_owned()
                        } else {
                            allowed
                                .iter()
                                .map(|k| format!("`{k}`"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        }
                    ),
                ));
            }
        }
        if is_replay && kind != "recorded" {
            return Err(self.err(
                b.kind.span(),
                format!(
                    "behaviour `{kind}` cannot drive a replay robot, whose actions are those of its \
                     log: use `kind = \"recorded\"` or leave `[behaviour]` out"
                ),
            ));
        }
        let missing =
            |key: &str| self.err(b.kind.span(), format!("behaviour `{kind}` needs `{key}`"));
        Ok(match kind {
            "recorded" => {
                return Err(self.err(
                    b.kind.span(),
                    "behaviour `recorded` replays a log's actions: it needs `kind = \"replay\"` in \
                     `[robot]`",
                ));
            }
            "constant" => BehaviourSpec::Constant(
                self.action(b.action.as_ref().ok_or_else(|| missing("action"))?, actions)?,
            ),
            "random" | "excursions" => {
                let persistence = match &b.persistence {
                    Some(p) => self.probability("persistence", p, true)?,
                    None => 0.0,
                };
                let list = match &b.actions {
                    Some(list) => list
                        .iter()
                        .map(|a| self.action(a, actions))
                        .collect::<Result2<Vec<_>>>()?,
                    None => (0..actions.len()).collect(),
                };
                if list.is_empty() {
                    return Err(self.err(
                        raw.span(),
                        format!("behaviour `{kind}` needs at least one action"),
                    ));
                }
                if kind == "excursions" {
                    BehaviourSpec::Excursions(super::excursions::spec(
                        &self.src,
                        b.kind.span(),
                        b.excursions.as_ref(),
                        legend,
                        actions,
                        list,
                        persistence,
                    )?)
                } else {
                    BehaviourSpec::Random {
                        actions: list,
                        persistence,
                    }
                }
            }
            "scripted" => {
                let phases = b.phases.as_ref().ok_or_else(|| missing("phases"))?;
                if phases.is_empty() {
                    return Err(missing("phases"));
                }
                let mut out = Vec::with_capacity(phases.len());
                for p in phases {
                    let p = p.get_ref();
                    let ticks = *p.ticks.get_ref();
                    if let Some(m) = &p.ticks_max {
                        return Err(self.err(
                            m.span(),
                            "`ticks_max` is not allowed in a scripted phase: a script plays \
                             fixed lengths (only `ude_adaptive`'s `recover` phases take a \
                             random length)",
                        ));
                    }
                    if ticks < 1 {
                        return Err(self.err(
                            p.ticks.span(),
                            format!(
                                "`ticks` = {ticks} is not allowed: a phase lasts at least 1 tick"
                            ),
                        ));
                    }
                    out.push((self.action(&p.action, actions)?, ticks as u64));
                }
                BehaviourSpec::Scripted {
                    phases: out,
                    repeat: b.repeat.unwrap_or(true),
                }
            }
            "wall_follower" => {
                let w = b
                    .wall_follower
                    .as_ref()
                    .ok_or_else(|| missing("wall_follower"))?;
                let w = w.get_ref();
                let finite = |v: &Spanned<f64>| {
                    if v.get_ref().is_finite() {
                        Ok(*v.get_ref())
                    } else {
                        Err(self.err(v.span(), "a threshold must be a finite number"))
                    }
                };
                BehaviourSpec::WallFollower(WallFollower {
                    front: self.channel(&w.front, legend)?,
                    side: self.channel(&w.side, legend)?,
                    front_blocked: finite(&w.front_blocked)?,
                    too_close: finite(&w.too_close)?,
                    too_far: finite(&w.too_far)?,
                    forward: self.action(&w.forward, actions)?,
                    back_off: self.action(&w.back_off, actions)?,
                    toward: self.action(&w.toward, actions)?,
                    away: self.action(&w.away, actions)?,
                    epsilon: match &b.epsilon {
                        Some(e) => self.probability("epsilon", e, false)?,
                        None => 0.05,
                    },
                })
            }
            "greedy" => {
                // The demon is resolved once the demons are known (`resolve_greedy`).
                b.demon.as_ref().ok_or_else(|| missing("demon"))?;
                BehaviourSpec::Greedy {
                    demon: usize::MAX,
                    epsilon: match &b.epsilon {
                        Some(e) => self.probability("epsilon", e, false)?,
                        None => 0.0,
                    },
                }
            }
            "ude_adaptive" => BehaviourSpec::UdeAdaptive(self.ude_adaptive(raw, legend, actions)?),
            _ => unreachable!("kinds are checked above"),
        })
    }

    // ---------------------------------------------------------------- features

    /// The feature spec, the `prediction:NAME` inputs to resolve once the demons are known, and
    /// the ranges given for them.
    #[allow(clippy::type_complexity)]
    fn features(
        &self,
        raw: &Spanned<RawFeatures>,
        legend: &Legend,
    ) -> Result2<(FeatureSpec, Vec<PendingPrediction>, Vec<(String, f64, f64)>)> {
        let f = raw.get_ref();
        let mut pending = Vec::new();
        let mut check_input = |name: &Spanned<String>| -> Result2<()> {
            if let Some(demon) = name.get_ref().strip_prefix(PREDICTION_PREFIX) {
                pending.push(PendingPrediction {
                    demon: demon.to_owned(),
                    span: name.span(),
                });
                Ok(())
            } else {
                self.channel(name, legend).map(|_| ())
            }
        };
        let spec = if let Some(preset) = &f.preset {
            let explicit = f.groups.is_some() || f.pass_through.is_some() || f.bias.is_some();
            if explicit {
                return Err(self.err(
                    preset.span(),
                    "`preset` stands for a whole feature spec: give either `preset` or \
                     `groups`/`pass_through`/`bias`, not both",
                ));
            }
            let spec = features::preset(preset.get_ref()).ok_or_else(|| {
                self.err(
                    preset.span(),
                    format!(
                        "unknown feature preset `{}`: allowed: {}",
                        preset.get_ref(),
                        features::PRESETS.join(", ")
                    ),
                )
            })?;
            if let Err(HordeError::UnknownChannel { name, .. }) =
                spec.build(&channel_ranges(legend), &[])
            {
                return Err(self.err(
                    preset.span(),
                    format!(
                        "preset `{}` reads channel `{name}`, which this robot does not have (its \
                         channels: {})",
                        preset.get_ref(),
                        legend.names().collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
            spec
        } else {
            let mut groups = Vec::new();
            for g in f.groups.iter().flatten() {
                let g = g.get_ref();
                for input in &g.inputs {
                    check_input(input)?;
                }
                let positive = |key: &str, v: &Spanned<i64>| {
                    usize::try_from(*v.get_ref())
                        .ok()
                        .filter(|&n| n >= 1)
                        .ok_or_else(|| {
                            self.err(
                                v.span(),
                                format!("`{key}` = {} is not allowed: it must be ≥ 1", v.get_ref()),
                            )
                        })
                };
                groups.push(TilingGroup::new(
                    g.inputs.iter().map(|i| i.get_ref().clone()),
                    positive("intervals", &g.intervals)?,
                    positive("tilings", &g.tilings)?,
                ));
            }
            let mut pass_through = Vec::new();
            for p in f.pass_through.iter().flatten() {
                let p = p.get_ref();
                for c in &p.channels {
                    check_input(c)?;
                }
                pass_through.push(PassThrough {
                    channels: p.channels.iter().map(|c| c.get_ref().clone()).collect(),
                    kind: p.kind,
                });
            }
            FeatureSpec {
                groups,
                pass_through,
                bias: f.bias.unwrap_or(true),
            }
        };
        let mut spec = spec;
        if let Some(bins) = &f.camera_bins {
            let b = usize::try_from(*bins.get_ref())
                .ok()
                .filter(|b| (2..=256).contains(b))
                .ok_or_else(|| {
                    self.err(
                        bins.span(),
                        format!(
                            "`camera_bins` = {} is not allowed: it must lie in 2..=256 (the thesis \
                             uses 16)",
                            bins.get_ref()
                        ),
                    )
                })?;
            let pixels: Vec<&str> = legend
                .names()
                .filter(|n| n.starts_with("Camera."))
                .collect();
            if pixels.is_empty() {
                return Err(self.err(
                    bins.span(),
                    "`camera_bins` bins the camera's pixel channels, and this robot has none: add \
                     `[robot.camera]` with `pixels = N`",
                ));
            }
            for name in pixels {
                spec.groups.push(TilingGroup::new([name.to_owned()], b, 1));
            }
        }
        let mut ranges = Vec::new();
        for r in f.prediction_ranges.iter().flatten() {
            let r = r.get_ref();
            let (lo, hi) = (*r.min.get_ref(), *r.max.get_ref());
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(self.err(
                    r.min.span(),
                    format!("range [{lo}, {hi}] is not allowed: min and max must be finite with min < max"),
                ));
            }
            ranges.push((r.demon.get_ref().clone(), lo, hi));
        }
        Ok((spec, pending, ranges))
    }

    // ---------------------------------------------------------------- demons

    fn learner(
        &self,
        item: &LearnerLayer<'_>,
        defaults: &LearnerLayer<'_>,
    ) -> Result2<ResolvedLearner> {
        let kind_span = item.learner.or(defaults.learner).map(Spanned::span);
        let kind = item
            .learner
            .or(defaults.learner)
            .map_or(LearnerKind::Td, |k| *k.get_ref());
        let normalise = item.normalise.or(defaults.normalise).unwrap_or(true);
        let step = |v: f64| {
            if normalise {
                StepSize::PerActiveFeature(v)
            } else {
                StepSize::Constant(v)
            }
        };
        let alpha = match item.alpha.or(defaults.alpha) {
            Some(a) => {
                let v = *a.get_ref();
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.err(
                        a.span(),
                        format!("`alpha` = {v} is not allowed: a step size must be finite and > 0"),
                    ));
                }
                v
            }
            None => DEFAULT_ALPHA,
        };
        let alpha_h = match item.alpha_h.or(defaults.alpha_h) {
            Some(a) => {
                let v = *a.get_ref();
                if !(v.is_finite() && v >= 0.0) {
                    return Err(self.err(
                        a.span(),
                        format!(
                            "`alpha_h` = {v} is not allowed: a secondary step size must be finite \
                             and ≥ 0"
                        ),
                    ));
                }
                v
            }
            None => 0.0,
        };
        let lambda = match item.lambda.or(defaults.lambda) {
            Some(l) => {
                let v = *l.get_ref();
                if !(0.0..=1.0).contains(&v) {
                    return Err(self.err(
                        l.span(),
                        format!("`lambda` = {v} is not allowed: λ must lie in [0, 1]"),
                    ));
                }
                v
            }
            None => DEFAULT_LAMBDA,
        };
        let mut params = LearnerParams::new(step(alpha), lambda).with_alpha_h(step(alpha_h));
        if let Some(e) = item.lstd_epsilon.or(defaults.lstd_epsilon) {
            let v = *e.get_ref();
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(
                    e.span(),
                    format!("`lstd_epsilon` = {v} is not allowed: it must be finite and > 0"),
                ));
            }
            params.lstd_epsilon = v;
        }
        if let Some(m) = item.trace_max.or(defaults.trace_max) {
            let v = *m.get_ref();
            if !matches!(kind, LearnerKind::Gq | LearnerKind::GreedyGq) {
                return Err(self.err(
                    m.span(),
                    "`trace_max` applies to `gq` and `greedy_gq` (bounded traces)",
                ));
            }
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(
                    m.span(),
                    format!("`trace_max` = {v} is not allowed: it must be finite and > 0"),
                ));
            }
            params.trace_max = Some(v);
        }
        Ok(ResolvedLearner {
            kind,
            params,
            rupee: item.rupee.or(defaults.rupee).unwrap_or(false),
            ude: item.ude.or(defaults.ude).unwrap_or(false),
            rupee_scalar: item.rupee_scalar.or(defaults.rupee_scalar).unwrap_or(false),
            kind_span,
        })
    }

    fn gamma(&self, key: &str, v: &Spanned<f64>) -> Result2<f64> {
        let g = *v.get_ref();
        if (0.0..=1.0).contains(&g) {
            Ok(g)
        } else {
            Err(self.err(
                v.span(),
                format!("`{key}` = {g} is not allowed: γ must lie in [0, 1]"),
            ))
        }
    }

    fn expression(&self, text: &Spanned<String>, names: &[&str]) -> Result2<Expression> {
        Expression::over_channels(text.get_ref(), names).map_err(|e| match e {
            HordeError::InvalidExpression {
                column, message, ..
            } => {
                // The span starts at the opening quote.
                let at = text.span().start + 1 + column.saturating_sub(1);
                self.err(at..at, format!("invalid expression: {message}"))
            }
            other => self.err(text.span(), format!("invalid expression: {other}")),
        })
    }

    fn cumulant(
        &self,
        raw: &Spanned<RawCumulant>,
        ctx: &DemonContext<'_>,
        earlier: &[DemonSpec],
    ) -> Result2<Cumulant> {
        Ok(match raw.get_ref() {
            RawCumulant::Channel(name) => Cumulant::Channel(
                ctx.names
                    .iter()
                    .position(|n| n == name.get_ref())
                    .ok_or_else(|| {
                        self.err(
                            name.span(),
                            format!(
                                "unknown channel `{}`: the robot's channels are {}",
                                name.get_ref(),
                                ctx.names.join(", ")
                            ),
                        )
                    })?,
            ),
            RawCumulant::Feature(i) => {
                let v = *i.get_ref();
                match usize::try_from(v).ok().filter(|&k| k < ctx.n_features) {
                    Some(k) => Cumulant::Feature(k),
                    None => {
                        return Err(self.err(
                            i.span(),
                            format!(
                                "feature {v} does not exist: features are numbered 0 to {}",
                                ctx.n_features - 1
                            ),
                        ));
                    }
                }
            }
            RawCumulant::Constant(c) => {
                if !c.get_ref().is_finite() {
                    return Err(self.err(c.span(), "a constant cumulant must be finite"));
                }
                Cumulant::Constant(*c.get_ref())
            }
            RawCumulant::Expression(e) => Cumulant::Expression(self.expression(e, ctx.names)?),
            RawCumulant::Outcome(inner) => {
                Cumulant::Outcome(Box::new(self.cumulant(inner, ctx, earlier)?))
            }
            RawCumulant::Prediction(name) => {
                let id = earlier
                    .iter()
                    .position(|d| &d.name == name.get_ref())
                    .ok_or_else(|| {
                        self.err(
                            name.span(),
                            format!(
                                "no demon `{}` is declared before this one: a prediction cumulant \
                                 reads an earlier demon",
                                name.get_ref()
                            ),
                        )
                    })?;
                Cumulant::Prediction(DemonId(id))
            }
        })
    }

    fn termination(&self, raw: &Spanned<RawTermination>, names: &[&str]) -> Result2<Termination> {
        Ok(match raw.get_ref() {
            RawTermination::Constant(g) => Termination::Constant(self.gamma("constant", g)?),
            RawTermination::Event {
                when,
                during,
                otherwise,
            } => Termination::Event {
                when: self.expression(when, names)?,
                during: during
                    .as_ref()
                    .map_or(Ok(0.0), |d| self.gamma("during", d))?,
                otherwise: self.gamma("otherwise", otherwise)?,
            },
            RawTermination::Soft {
                when,
                during,
                otherwise,
            } => Termination::Event {
                when: self.expression(when, names)?,
                during: self.gamma("during", during)?,
                otherwise: self.gamma("otherwise", otherwise)?,
            },
            RawTermination::Function(e) => Termination::Function(self.expression(e, names)?),
        })
    }

    fn demon(
        &self,
        raw: &Spanned<RawDemon>,
        defaults: &LearnerLayer<'_>,
        ctx: &DemonContext<'_>,
        earlier: &[DemonSpec],
    ) -> Result2<DemonSpec> {
        let d = raw.get_ref();
        let name = d.name.get_ref();
        if name.is_empty() || name.contains(|c: char| c.is_whitespace() || c == ',' || c == '"') {
            return Err(self.err(
                d.name.span(),
                format!(
                    "demon name `{name}` is not allowed: a name is non-empty, with no whitespace, \
                     commas or quotes (it becomes the log column `pred:{name}`)"
                ),
            ));
        }
        if earlier.iter().any(|e| &e.name == name) {
            return Err(self.err(
                d.name.span(),
                format!("a demon called `{name}` is already declared: names are unique"),
            ));
        }
        let ResolvedLearner {
            kind,
            params,
            rupee,
            ude,
            rupee_scalar,
            kind_span,
        } = self.learner(&layer!(d), defaults)?;
        let cumulant = self.cumulant(&d.cumulant, ctx, earlier)?;
        let termination = match (&d.gamma, &d.termination) {
            (Some(g), None) => Termination::Constant(self.gamma("gamma", g)?),
            (None, Some(t)) => self.termination(t, ctx.names)?,
            (Some(g), Some(_)) => {
                return Err(self.err(
                    g.span(),
                    "give either `gamma` (a constant) or `termination`, not both",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    d.name.span(),
                    format!("demon `{name}` needs `gamma = γ` or a `termination`"),
                ));
            }
        };
        let own_id = DemonId(earlier.len());
        let policy = match &d.policy {
            None if kind == LearnerKind::GreedyGq => TargetPolicy::Greedy(own_id),
            None => TargetPolicy::Behaviour,
            Some(p) => self.policy(p, ctx, earlier, own_id, kind)?,
        };
        self.check_policy_fits(
            &policy,
            kind,
            kind_span.unwrap_or(d.name.span()),
            d.policy.as_ref().map(Spanned::span),
            ctx,
        )?;
        Ok(DemonSpec {
            name: name.clone(),
            question: Question {
                cumulant,
                termination,
                policy,
            },
            kind,
            params,
            rupee,
            ude,
            rupee_scalar,
        })
    }

    fn check_policy_fits(
        &self,
        policy: &TargetPolicy,
        kind: LearnerKind,
        kind_span: Range<usize>,
        policy_span: Option<Range<usize>>,
        ctx: &DemonContext<'_>,
    ) -> Result2<()> {
        let on_policy_only = matches!(kind, LearnerKind::Td | LearnerKind::TrueOnlineTd);
        if on_policy_only && !policy.is_behaviour() {
            return Err(self.err(
                kind_span,
                format!(
                    "learner `{kind}` is on-policy only: with a target policy other than the \
                     behaviour use `gtd`, `htd`, `gq` or `off_policy_td`"
                ),
            ));
        }
        if !policy.is_behaviour() && !ctx.has_mu {
            return Err(self.err(
                policy_span.unwrap_or(kind_span),
                "an off-policy demon needs the behaviour's probabilities, and the replayed log has \
                 no `mu` column: only `policy = \"behaviour\"` demons can learn from it",
            ));
        }
        Ok(())
    }

    fn policy(
        &self,
        raw: &Spanned<RawPolicy>,
        ctx: &DemonContext<'_>,
        earlier: &[DemonSpec],
        own_id: DemonId,
        kind: LearnerKind,
    ) -> Result2<TargetPolicy> {
        Ok(match raw.get_ref() {
            RawPolicy::Behaviour => TargetPolicy::Behaviour,
            RawPolicy::Constant(a) => TargetPolicy::Constant(self.action(a, ctx.actions)?),
            RawPolicy::Gibbs { seed, parameters } => {
                let n = ctx.n_features * ctx.actions.len().max(1);
                let k = usize::try_from(*parameters.get_ref())
                    .ok()
                    .filter(|&k| k >= 1 && k <= n)
                    .ok_or_else(|| {
                        self.err(
                            parameters.span(),
                            format!(
                                "`parameters` = {} is not allowed: a Gibbs policy has 1 to {n} \
                                 parameters (features × actions)",
                                parameters.get_ref()
                            ),
                        )
                    })?;
                let seed = seed.map_or(ctx.seed.wrapping_add(own_id.0 as u64), |s| s as u64);
                TargetPolicy::Gibbs(random_gibbs(n, k, seed))
            }
            RawPolicy::Greedy(name) => {
                if kind == LearnerKind::GreedyGq && name.get_ref().is_empty() {
                    TargetPolicy::Greedy(own_id)
                } else {
                    let id = earlier
                        .iter()
                        .position(|d| &d.name == name.get_ref())
                        .filter(|&i| earlier[i].kind == LearnerKind::GreedyGq)
                        .ok_or_else(|| {
                            self.err(
                                name.span(),
                                format!(
                                    "no control demon (`learner = \"greedy_gq\"`) `{}` is declared \
                                     before this one",
                                    name.get_ref()
                                ),
                            )
                        })?;
                    TargetPolicy::Greedy(DemonId(id))
                }
            }
        })
    }

    fn generate(
        &self,
        raw: &Spanned<RawGenerator>,
        defaults: &LearnerLayer<'_>,
        ctx: &DemonContext<'_>,
        legend: &Legend,
    ) -> Result2<Vec<DemonSpec>> {
        let g = raw.get_ref();
        let kind_name = g.kind.get_ref().as_str();
        let allowed: &[&str] = match kind_name {
            "every_sensor" => &["channels"],
            "random_features" => &["count", "seed", "include_bias"],
            "every_policy" => &["channels", "policies"],
            "gibbs_policies" => &["channels", "count", "seed", "policy_count", "parameters"],
            other => {
                return Err(self.err(
                    g.kind.span(),
                    format!(
                        "unknown generator `{other}`: allowed: `every_sensor` (each channel × γ), \
                         `random_features` (N random features × γ), `every_policy` (each \
                         constant-action policy × channel × γ), `gibbs_policies` (N unique random \
                         combinations of a random Gibbs policy, a channel and a γ)"
                    ),
                ));
            }
        };
        let present: [(&str, Option<Range<usize>>); 7] = [
            ("policy_count", g.policy_count.as_ref().map(Spanned::span)),
            ("parameters", g.parameters.as_ref().map(Spanned::span)),
            (
                "channels",
                g.channels
                    .as_ref()
                    .and_then(|c| c.first())
                    .map(Spanned::span),
            ),
            ("count", g.count.as_ref().map(Spanned::span)),
            ("seed", g.seed.map(|_| raw.span())),
            ("include_bias", g.include_bias.map(|_| raw.span())),
            (
                "policies",
                g.policies
                    .as_ref()
                    .and_then(|c| c.first())
                    .map(Spanned::span),
            ),
        ];
        for (key, span) in present {
            if let Some(span) = span
                && !allowed.contains(&key)
            {
                return Err(self.err(
                    span,
                    format!("`{key}` does not apply to generator `{kind_name}`"),
                ));
            }
        }
        let gammas = g
            .gammas
            .get_ref()
            .iter()
            .map(|v| self.gamma("gammas", v))
            .collect::<Result2<Vec<f64>>>()?;
        if gammas.is_empty() {
            return Err(self.err(g.gammas.span(), "`gammas` needs at least one γ"));
        }
        let learner_layer = layer!(g);
        let ResolvedLearner {
            mut kind,
            params,
            rupee,
            ude,
            rupee_scalar,
            kind_span,
        } = self.learner(&learner_layer, defaults)?;
        if matches!(kind_name, "every_policy" | "gibbs_policies")
            && g.learner.is_none()
            && matches!(kind, LearnerKind::Td | LearnerKind::TrueOnlineTd)
        {
            // Off-policy questions need an off-policy learner: GTD(λ) unless one is named here.
            kind = LearnerKind::Gtd;
        }
        let channels: Vec<usize> = match &g.channels {
            Some(list) => list
                .iter()
                .map(|c| self.channel(c, legend))
                .collect::<Result2<_>>()?,
            None => (0..legend.len()).collect(),
        };
        let make = |name: String, cumulant: Cumulant, gamma: f64, policy: TargetPolicy| DemonSpec {
            name,
            question: Question {
                cumulant,
                termination: Termination::Constant(gamma),
                policy,
            },
            kind,
            params,
            rupee,
            ude,
            rupee_scalar,
        };
        let mut out = Vec::new();
        match kind_name {
            "every_sensor" => {
                for &c in &channels {
                    for &gamma in &gammas {
                        out.push(make(
                            format!("{}@{gamma:?}", ctx.names[c]),
                            Cumulant::Channel(c),
                            gamma,
                            TargetPolicy::Behaviour,
                        ));
                    }
                }
            }
            "random_features" => {
                let count = g.count.as_ref().ok_or_else(|| {
                    self.err(g.kind.span(), "generator `random_features` needs `count`")
                })?;
                let pool = if g.include_bias.unwrap_or(false) {
                    ctx.n_features
                } else {
                    // The bias, when there is one, is the last feature.
                    ctx.n_features.saturating_sub(1).max(1)
                };
                let k = usize::try_from(*count.get_ref())
                    .ok()
                    .filter(|&k| k >= 1 && k <= pool)
                    .ok_or_else(|| {
                        self.err(
                            count.span(),
                            format!(
                                "`count` = {} is not allowed: draw 1 to {pool} distinct features",
                                count.get_ref()
                            ),
                        )
                    })?;
                let seed = g.seed.map_or(ctx.seed, |s| s as u64);
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let mut picked = sample(&mut rng, pool, k).into_vec();
                picked.sort_unstable();
                for &f in &picked {
                    for &gamma in &gammas {
                        out.push(make(
                            format!("x{f}@{gamma:?}"),
                            Cumulant::Feature(f),
                            gamma,
                            TargetPolicy::Behaviour,
                        ));
                    }
                }
            }
            "every_policy" => {
                let policies: Vec<usize> = match &g.policies {
                    Some(list) => list
                        .iter()
                        .map(|a| self.action(a, ctx.actions))
                        .collect::<Result2<_>>()?,
                    None => (0..ctx.actions.len()).collect(),
                };
                self.check_policy_fits(
                    &TargetPolicy::Constant(0),
                    kind,
                    kind_span.unwrap_or(g.kind.span()),
                    Some(g.kind.span()),
                    ctx,
                )?;
                for &a in &policies {
                    for &c in &channels {
                        for &gamma in &gammas {
                            out.push(make(
                                format!(
                                    "{}:{}@{gamma:?}",
                                    ctx.actions.name(a).unwrap_or("?"),
                                    ctx.names[c]
                                ),
                                Cumulant::Channel(c),
                                gamma,
                                TargetPolicy::Constant(a),
                            ));
                        }
                    }
                }
            }
            "gibbs_policies" => {
                self.check_policy_fits(
                    &TargetPolicy::Constant(0),
                    kind,
                    kind_span.unwrap_or(g.kind.span()),
                    Some(g.kind.span()),
                    ctx,
                )?;
                for (name, cumulant, gamma, policy) in
                    self.gibbs_demons(raw, &channels, &gammas, ctx)?
                {
                    out.push(make(name, cumulant, gamma, policy));
                }
            }
            _ => unreachable!("kinds are checked above"),
        }
        Ok(out)
    }

    // ---------------------------------------------------------------- the rest

    fn record(&self, raw: &RawRecord) -> Result2<RecordSpec> {
        let positive = |key: &str, v: &Option<Spanned<i64>>, default: u64| -> Result2<u64> {
            match v {
                None => Ok(default),
                Some(v) => u64::try_from(*v.get_ref())
                    .ok()
                    .filter(|&n| n >= 1)
                    .ok_or_else(|| {
                        self.err(
                            v.span(),
                            format!("`{key}` = {} is not allowed: it must be ≥ 1", v.get_ref()),
                        )
                    }),
            }
        };
        let only_evaluated = match &raw.predictions_of {
            None => false,
            Some(v) => match v.get_ref().as_str() {
                "all" => false,
                "evaluated" => true,
                other => {
                    return Err(self.err(
                        v.span(),
                        format!(
                            "`predictions_of` = `{other}` is not allowed: `all` or `evaluated`"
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
            best_static: None,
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

    fn events(
        &self,
        raw: &[Spanned<RawEvent>],
        period: f64,
        ticks: u64,
        is_replay: bool,
    ) -> Result2<Vec<ScheduledEvent>> {
        let mut out = Vec::with_capacity(raw.len());
        for e in raw {
            let ev = e.get_ref();
            let tick = match (&ev.tick, &ev.seconds) {
                (Some(t), None) => u64::try_from(*t.get_ref()).map_err(|_| {
                    self.err(
                        t.span(),
                        format!("`tick` = {} is not allowed: it must be ≥ 0", t.get_ref()),
                    )
                })?,
                (None, Some(s)) => {
                    let v = *s.get_ref();
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(self.err(
                            s.span(),
                            format!("`seconds` = {v} is not allowed: it must be ≥ 0"),
                        ));
                    }
                    (v / period).round() as u64
                }
                _ => {
                    return Err(self.err(
                        e.span(),
                        "an event needs exactly one of `tick = N` and `seconds = S`",
                    ));
                }
            };
            if tick >= ticks {
                return Err(self.err(
                    ev.tick.as_ref().map_or_else(|| e.span(), Spanned::span),
                    format!("the event at tick {tick} is past the end of the run ({ticks} ticks)"),
                ));
            }
            let name = ev.event.get_ref().as_str();
            let world = match name {
                "negate_weights" => None,
                "lamp_off" => Some(WorldEvent::LampOff),
                "lamp_on" => Some(WorldEvent::LampOn),
                "add_load" => Some(WorldEvent::AddLoad),
                "remove_load" => Some(WorldEvent::RemoveLoad),
                "replace_battery" => Some(WorldEvent::ReplaceBattery),
                "change_floor" => {
                    let floor = ev.floor.as_ref().ok_or_else(|| {
                        self.err(
                            ev.event.span(),
                            "`change_floor` needs `floor = \"wood\"`, `\"carpet\"` or `\"lifted\"`",
                        )
                    })?;
                    if !matches!(floor.get_ref().as_str(), "wood" | "carpet" | "lifted") {
                        return Err(self.err(
                            floor.span(),
                            format!(
                                "unknown floor `{}`: allowed: `wood`, `carpet`, `lifted` (the \
                                 robot held up in the air)",
                                floor.get_ref()
                            ),
                        ));
                    }
                    Some(WorldEvent::ChangeFloor(floor.get_ref().clone()))
                }
                other => {
                    return Err(self.err(
                        ev.event.span(),
                        format!(
                            "unknown event `{other}`: allowed: `negate_weights`, and in simulation \
                             `lamp_off`, `lamp_on`, `add_load`, `remove_load`, `change_floor`, \
                             `replace_battery`"
                        ),
                    ));
                }
            };
            if let (Some(f), false) = (&ev.floor, name == "change_floor") {
                return Err(self.err(
                    f.span(),
                    "`floor` applies only to `event = \"change_floor\"`",
                ));
            }
            if world.is_some() && is_replay && self.overrides.replay_log.is_none() {
                return Err(self.err(
                    ev.event.span(),
                    format!(
                        "event `{name}` changes the simulated world, so it needs a simulated robot \
                         (`kind = \"critterbot\"` or `\"create\"`); a replay can only \
                         `negate_weights`"
                    ),
                ));
            }
            out.push(ScheduledEvent {
                tick,
                kind: world.map_or(EventKind::NegateWeights, EventKind::World),
            });
        }
        out.sort_by_key(|e| e.tick);
        Ok(out)
    }

    fn render(
        &self,
        raw: &Spanned<RawRender>,
        robot: &RobotSpec,
        ticks: u64,
        demons: &[DemonSpec],
    ) -> Result2<super::pictures::RenderSpec> {
        use super::pictures::{RenderSpec, ViewKind};
        if !matches!(robot, RobotSpec::Simulated { .. }) {
            return Err(self.err(
                raw.span(),
                "`[render]` draws a simulated robot's world, and a replayed log has none: \
                 render the run that recorded it (`horde render RUN_DIR`)",
            ));
        }
        let r = raw.get_ref();
        let count = |key: &str, v: &Option<Spanned<i64>>, min: i64, max: i64| -> Result2<u64> {
            match v {
                None => Ok(0),
                Some(v) => {
                    let n = *v.get_ref();
                    if (min..=max).contains(&n) {
                        Ok(n as u64)
                    } else {
                        Err(self.err(
                            v.span(),
                            format!("`{key}` = {n} is not allowed: it must lie in {min}..={max}"),
                        ))
                    }
                }
            }
        };
        let view = match &r.view {
            None => ViewKind::Top,
            Some(v) => ViewKind::parse(v.get_ref()).ok_or_else(|| {
                self.err(
                    v.span(),
                    format!(
                        "unknown view `{}`: allowed: {}",
                        v.get_ref(),
                        horde_render::VIEW_NAMES.join(", ")
                    ),
                )
            })?,
        };
        let max_side = i64::from(horde_render::MAX_SIDE);
        let (width, height) = match &r.size {
            None => (480, 480),
            Some(size) => match size.get_ref().as_slice() {
                [w, h] => {
                    let side = |v: &Spanned<i64>| -> Result2<u32> {
                        let n = *v.get_ref();
                        if (16..=max_side).contains(&n) {
                            Ok(n as u32)
                        } else {
                            Err(self.err(
                                v.span(),
                                format!(
                                    "an image side of {n} pixels is not allowed: it must lie in \
                                     16..={max_side}"
                                ),
                            ))
                        }
                    };
                    (side(w)?, side(h)?)
                }
                _ => {
                    return Err(self.err(
                        size.span(),
                        "`size` is `[width, height]` in pixels, e.g. `[640, 480]`",
                    ));
                }
            },
        };
        let every = count("every", &r.every, 1, i64::MAX)?;
        let camera_every = count("camera_every", &r.camera_every, 1, i64::MAX)?;
        let delay_ms = match &r.delay_ms {
            None => 100,
            d => count("delay_ms", d, 10, 60_000)? as u32,
        };
        let mut at = Vec::new();
        for t in r.at.iter().flatten() {
            let n = *t.get_ref();
            if !(0..=ticks as i64).contains(&n) {
                return Err(self.err(
                    t.span(),
                    format!("tick {n} is not allowed: the run has ticks 0..={ticks}"),
                ));
            }
            at.push(n as u64);
        }
        let demon = |name: &Spanned<String>| -> Result2<usize> {
            demons
                .iter()
                .position(|d| &d.name == name.get_ref())
                .ok_or_else(|| {
                    self.err(
                        name.span(),
                        format!("`{}` names no demon of this scenario", name.get_ref()),
                    )
                })
        };
        let trail_demon = r.trail_demon.as_ref().map(demon).transpose()?;
        let bars = r
            .bars
            .iter()
            .flatten()
            .map(demon)
            .collect::<Result2<Vec<_>>>()?;
        if every == 0 && at.is_empty() && camera_every == 0 {
            return Err(self.err(
                raw.span(),
                "`[render]` draws nothing: give `every = N` (a video frame every N ticks), \
                 `at = [ticks]` (pictures) or `camera_every = N` (camera frames)",
            ));
        }
        Ok(RenderSpec {
            view,
            width,
            height,
            every,
            gif: r.gif.unwrap_or(true),
            frames: r.frames.unwrap_or(false),
            delay_ms,
            at,
            camera_every,
            trail: r.trail.unwrap_or(true),
            trail_demon,
            bars,
        })
    }

    fn checks(&self, raw: &RawChecks) -> Result2<Checks> {
        let non_negative = |key: &str, v: &Option<Spanned<f64>>| -> Result2<Option<f64>> {
            match v {
                None => Ok(None),
                Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => Ok(Some(*v.get_ref())),
                Some(v) => Err(self.err(
                    v.span(),
                    format!(
                        "`{key}` = {} is not allowed: it must be finite and ≥ 0",
                        v.get_ref()
                    ),
                )),
            }
        };
        let count = |key: &str, v: &Option<Spanned<i64>>| -> Result2<Option<usize>> {
            match v {
                None => Ok(None),
                Some(v) => usize::try_from(*v.get_ref()).map(Some).map_err(|_| {
                    self.err(
                        v.span(),
                        format!("`{key}` = {} is not allowed: it must be ≥ 0", v.get_ref()),
                    )
                }),
            }
        };
        Ok(Checks {
            median_nmse_at_most: non_negative("median_nmse_at_most", &raw.median_nmse_at_most)?,
            mean_nmse_at_most: non_negative("mean_nmse_at_most", &raw.mean_nmse_at_most)?,
            ticks_per_second_at_least: non_negative(
                "ticks_per_second_at_least",
                &raw.ticks_per_second_at_least,
            )?,
            diverged_at_most: count("diverged_at_most", &raw.diverged_at_most)?,
            control_successes_at_least: count(
                "control_successes_at_least",
                &raw.control_successes_at_least,
            )?,
            behaviour_successes_at_most: count(
                "behaviour_successes_at_most",
                &raw.behaviour_successes_at_most,
            )?,
            monitor_event: None,
            action_after_event: None,
        })
    }
}

/// What a demon's names resolve against.
pub(super) struct DemonContext<'a> {
    names: &'a [&'a str],
    actions: &'a ActionSet,
    n_features: usize,
    seed: u64,
    /// Whether the behaviour's probabilities are known (a replayed log may lack them).
    has_mu: bool,
}

impl Validator<'_> {
    /// The demons of a `gibbs_policies` generator (thesis §8.4.3): `policy_count` random Gibbs
    /// policies of `parameters` N(0, 1) parameters each, and `count` distinct combinations of
    /// one of them, a channel and a γ, drawn at random with the generator's seed. Each is named
    /// `gibbsP:CHANNEL@γ`, P the policy's index.
    fn gibbs_demons(
        &self,
        raw: &Spanned<RawGenerator>,
        channels: &[usize],
        gammas: &[f64],
        ctx: &DemonContext<'_>,
    ) -> Result2<Vec<(String, Cumulant, f64, TargetPolicy)>> {
        let g = raw.get_ref();
        let needs = |key: &str| {
            self.err(
                g.kind.span(),
                format!("generator `gibbs_policies` needs `{key}`"),
            )
        };
        let within = |key: &str, v: &Spanned<i64>, max: usize, what: &str| -> Result2<usize> {
            usize::try_from(*v.get_ref())
                .ok()
                .filter(|&k| k >= 1 && k <= max)
                .ok_or_else(|| {
                    self.err(
                        v.span(),
                        format!(
                            "`{key}` = {} is not allowed: it must lie in 1..={max} ({what})",
                            v.get_ref()
                        ),
                    )
                })
        };
        let n = ctx.n_features * ctx.actions.len().max(1);
        let policy_count = within(
            "policy_count",
            g.policy_count
                .as_ref()
                .ok_or_else(|| needs("policy_count"))?,
            100_000,
            "random policies",
        )?;
        let parameters = within(
            "parameters",
            g.parameters.as_ref().ok_or_else(|| needs("parameters"))?,
            n,
            "features × actions",
        )?;
        let combinations = policy_count * channels.len() * gammas.len();
        let count = within(
            "count",
            g.count.as_ref().ok_or_else(|| needs("count"))?,
            combinations,
            "the distinct combinations of policy, channel and γ",
        )?;
        let seed = g.seed.map_or(ctx.seed, |s| s as u64);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let policies: Vec<TargetPolicy> = (0..policy_count)
            .map(|_| TargetPolicy::Gibbs(random_gibbs(n, parameters, rng.random::<u64>())))
            .collect();
        // Distinct combinations, in the order drawn (the thesis's "unique demons").
        let picked = sample(&mut rng, combinations, count).into_vec();
        Ok(picked
            .into_iter()
            .map(|i| {
                let p = i / (channels.len() * gammas.len());
                let c = channels[(i / gammas.len()) % channels.len()];
                let gamma = gammas[i % gammas.len()];
                (
                    format!("gibbs{p}:{}@{gamma:?}", ctx.names[c]),
                    Cumulant::Channel(c),
                    gamma,
                    policies[p].clone(),
                )
            })
            .collect())
    }
}

impl Validator<'_> {
    /// The scheduled event a check names (`event = "…"`, default the first event), and its name.
    fn checked_event(
        &self,
        name: Option<&Spanned<String>>,
        table: Range<usize>,
        events: &[ScheduledEvent],
    ) -> Result2<(String, u64)> {
        let found = events
            .iter()
            .find(|e| name.is_none_or(|n| super::monitors::event_name(&e.kind) == n.get_ref()));
        match (found, name) {
            (Some(e), _) => Ok((super::monitors::event_name(&e.kind).to_owned(), e.tick)),
            (None, Some(n)) => Err(self.err(
                n.span(),
                format!(
                    "the scenario schedules no `{}` event: add one in `[[events]]`",
                    n.get_ref()
                ),
            )),
            (None, None) => Err(self.err(
                table,
                "this check compares the run before and after an event, and the scenario \
                 schedules none: add one in `[[events]]`",
            )),
        }
    }

    fn window(&self, v: &Spanned<i64>) -> Result2<u64> {
        u64::try_from(*v.get_ref())
            .ok()
            .filter(|&w| w >= 1)
            .ok_or_else(|| {
                self.err(
                    v.span(),
                    format!(
                        "`window` = {} is not allowed: it is at least 1 tick",
                        v.get_ref()
                    ),
                )
            })
    }

    /// `[checks.monitor_event]` and `[checks.action_after_event]`, once the events, the demons,
    /// `[record]` and the behaviour are known.
    fn event_checks(
        &self,
        raw: &RawChecks,
        events: &[ScheduledEvent],
        record: &RecordSpec,
        demons: &[DemonSpec],
        actions: &ActionSet,
        behaviour: &BehaviourSpec,
    ) -> Result2<(
        Option<super::monitors::MonitorEventCheck>,
        Option<super::monitors::ActionEventCheck>,
    )> {
        use super::monitors::{ActionEventCheck, MonitorEventCheck, MonitorKind, MonitorOf};
        let (mut monitor_event, mut action_after_event) = (None, None);
        if let Some(m) = &raw.monitor_event {
            let c = m.get_ref();
            if record.monitors.is_none() {
                return Err(self.err(
                    m.span(),
                    "`[checks.monitor_event]` judges the recorded monitors: it needs \
                     `[record] monitors_every = N`",
                ));
            }
            let monitor = match c.monitor.get_ref().as_str() {
                "rupee" => MonitorKind::Rupee,
                "ude" => MonitorKind::Ude,
                other => {
                    return Err(self.err(
                        c.monitor.span(),
                        format!("unknown monitor `{other}`: allowed: `rupee`, `ude`"),
                    ));
                }
            };
            let monitored = |d: &DemonSpec| match monitor {
                MonitorKind::Rupee => d.rupee || d.rupee_scalar,
                MonitorKind::Ude => d.ude,
            };
            if !demons.iter().any(monitored) {
                return Err(self.err(
                    c.monitor.span(),
                    format!(
                        "no demon is monitored by `{}`: set `{} = true` on demons or generators",
                        monitor.name(),
                        monitor.name()
                    ),
                ));
            }
            let (of, of_name) = match &c.of {
                None => (MonitorOf::Median, "median".to_owned()),
                Some(v) => match v.get_ref().as_str() {
                    "median" => (MonitorOf::Median, "median".to_owned()),
                    "mean" => (MonitorOf::Mean, "mean".to_owned()),
                    name => match demons.iter().position(|d| d.name == name) {
                        Some(k) if monitored(&demons[k]) => (MonitorOf::Demon(k), name.to_owned()),
                        _ => {
                            return Err(self.err(
                                v.span(),
                                format!(
                                    "`of` = `{name}` is not allowed: `median`, `mean`, or the \
                                     name of a demon with `{} = true`",
                                    monitor.name()
                                ),
                            ));
                        }
                    },
                },
            };
            let (event, event_tick) = self.checked_event(c.event.as_ref(), m.span(), events)?;
            let fraction = |v: &Spanned<f64>| -> Result2<f64> {
                let x = *v.get_ref();
                if x > 0.0 && x < 1.0 {
                    Ok(x)
                } else {
                    Err(self.err(
                        v.span(),
                        format!("`falls_by_at_least` = {x} is not allowed: it lies in (0, 1)"),
                    ))
                }
            };
            let factor = |v: &Spanned<f64>| -> Result2<f64> {
                let x = *v.get_ref();
                if x.is_finite() && x > 0.0 {
                    Ok(x)
                } else {
                    Err(self.err(
                        v.span(),
                        format!(
                            "`jumps_by_at_least` = {x} is not allowed: it must be finite and > 0"
                        ),
                    ))
                }
            };
            if c.falls_by_at_least.is_none() && c.jumps_by_at_least.is_none() {
                return Err(self.err(
                    m.span(),
                    "`[checks.monitor_event]` checks nothing: give `falls_by_at_least` and/or \
                     `jumps_by_at_least`",
                ));
            }
            monitor_event = Some(MonitorEventCheck {
                monitor,
                of,
                of_name,
                event,
                event_tick,
                window: self.window(&c.window)?,
                falls_by_at_least: c.falls_by_at_least.as_ref().map(fraction).transpose()?,
                jumps_by_at_least: c.jumps_by_at_least.as_ref().map(factor).transpose()?,
            });
        }
        if let Some(a) = &raw.action_after_event {
            let c = a.get_ref();
            let (event, event_tick) = self.checked_event(c.event.as_ref(), a.span(), events)?;
            let ratio_at_least = match &c.ratio_at_least {
                None => None,
                Some(v) if v.get_ref().is_finite() && *v.get_ref() > 0.0 => Some(*v.get_ref()),
                Some(v) => {
                    return Err(self.err(
                        v.span(),
                        format!(
                            "`ratio_at_least` = {} is not allowed: it must be finite and > 0",
                            v.get_ref()
                        ),
                    ));
                }
            };
            let while_above = self.while_above(c, a.span(), behaviour, demons)?;
            if ratio_at_least.is_none() && while_above.is_none() {
                return Err(self.err(
                    a.span(),
                    "`[checks.action_after_event]` checks nothing: give `ratio_at_least` and/or \
                     `while_ude_of` with `run_at_least`",
                ));
            }
            action_after_event = Some(ActionEventCheck {
                action: self.action(&c.action, actions)?,
                action_name: c.action.get_ref().clone(),
                event,
                event_tick,
                window: self.window(&c.window)?,
                window_before: match &c.window_before {
                    Some(w) => self.window(w)?,
                    None => self.window(&c.window)?,
                },
                ratio_at_least,
                while_above,
            });
        }
        Ok((monitor_event, action_after_event))
    }

    /// `[checks.action_after_event]`'s `while_ude_of`, `above` and `run_at_least`: all three or
    /// none (`above` defaults to the `ude_adaptive` behaviour's threshold).
    fn while_above(
        &self,
        c: &super::schema::RawActionEvent,
        span: Range<usize>,
        behaviour: &BehaviourSpec,
        demons: &[DemonSpec],
    ) -> Result2<Option<super::monitors::WhileAboveCheck>> {
        let Some(of) = &c.while_ude_of else {
            if let Some(v) = c
                .above
                .as_ref()
                .map(Spanned::span)
                .or_else(|| c.run_at_least.as_ref().map(Spanned::span))
            {
                return Err(self.err(
                    v,
                    "`above` and `run_at_least` need `while_ude_of = \"DEMON\"`",
                ));
            }
            return Ok(None);
        };
        let name = of.get_ref();
        let demon = match demons.iter().position(|d| &d.name == name) {
            Some(k) if demons[k].ude => k,
            _ => {
                return Err(self.err(
                    of.span(),
                    format!(
                        "`while_ude_of` = `{name}` is not allowed: the name of a demon with \
                         `ude = true`"
                    ),
                ));
            }
        };
        let above = match &c.above {
            Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => *v.get_ref(),
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    format!(
                        "`above` = {} is not allowed: a UDE level, finite and ≥ 0",
                        v.get_ref()
                    ),
                ));
            }
            None => match behaviour {
                BehaviourSpec::UdeAdaptive(a) => a.threshold,
                _ => {
                    return Err(self.err(
                        of.span(),
                        "`while_ude_of` needs `above = LEVEL` (or a `ude_adaptive` behaviour, \
                         whose `threshold` it takes)",
                    ));
                }
            },
        };
        let run_at_least = match &c.run_at_least {
            Some(v) if *v.get_ref() >= 1 => *v.get_ref() as u64,
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    format!(
                        "`run_at_least` = {} is not allowed: it is at least 1 tick",
                        v.get_ref()
                    ),
                ));
            }
            None => {
                return Err(self.err(span, "`while_ude_of` needs `run_at_least = TICKS`"));
            }
        };
        Ok(Some(super::monitors::WhileAboveCheck {
            demon,
            demon_name: name.clone(),
            above,
            run_at_least,
        }))
    }
}

impl Validator<'_> {
    /// `kind = "ude_adaptive"`, but for its demons (resolved by [`Self::resolve_ude_adaptive`]
    /// once they are known).
    fn ude_adaptive(
        &self,
        raw: &Spanned<RawBehaviour>,
        legend: &Legend,
        actions: &ActionSet,
    ) -> Result2<super::adaptive::UdeAdaptive> {
        let b = raw.get_ref();
        let demons = b.demons.as_ref().map_or(0, Vec::len);
        if demons == 0 {
            return Err(self.err(
                b.kind.span(),
                "behaviour `ude_adaptive` needs `demons = [\"…\", …]`: the demons whose target \
                 policies it follows",
            ));
        }
        let threshold = match &b.threshold {
            None => 0.2,
            Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => *v.get_ref(),
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    format!(
                        "`threshold` = {} is not allowed: a UDE level, finite and ≥ 0",
                        v.get_ref()
                    ),
                ));
            }
        };
        let ticks = |key: &str, v: &Option<Spanned<i64>>, default: u64, min: i64| -> Result2<u64> {
            match v {
                None => Ok(default),
                Some(v) if *v.get_ref() >= min => Ok(*v.get_ref() as u64),
                Some(v) => Err(self.err(
                    v.span(),
                    format!(
                        "`{key}` = {} is not allowed: it must be ≥ {min} ticks",
                        v.get_ref()
                    ),
                )),
            }
        };
        let bump = b
            .bump
            .iter()
            .flatten()
            .map(|c| self.channel(c, legend))
            .collect::<Result2<Vec<_>>>()?;
        let mut recover = Vec::new();
        for p in b.recover.iter().flatten() {
            let p = p.get_ref();
            let n = *p.ticks.get_ref();
            if n < 1 {
                return Err(self.err(
                    p.ticks.span(),
                    format!("`ticks` = {n} is not allowed: a phase lasts at least 1 tick"),
                ));
            }
            let n_max = match &p.ticks_max {
                None => n,
                Some(m) if *m.get_ref() >= n => *m.get_ref(),
                Some(m) => {
                    return Err(self.err(
                        m.span(),
                        format!(
                            "`ticks_max` = {} is not allowed: it must be ≥ `ticks` = {n}",
                            m.get_ref()
                        ),
                    ));
                }
            };
            recover.push((self.action(&p.action, actions)?, n as u64, n_max as u64));
        }
        Ok(super::adaptive::UdeAdaptive {
            demons: Vec::new(),
            actions: Vec::new(),
            threshold,
            steps: ticks("steps", &b.steps, 120, 1)?,
            non_reactive_ticks: ticks("non_reactive_ticks", &b.non_reactive_ticks, 0, 0)?,
            bump,
            recover,
        })
    }

    /// The demons of a `ude_adaptive` behaviour: each must exist, have a constant target
    /// policy, and be monitored by UDE.
    fn resolve_ude_adaptive(
        &self,
        raw: &RawScenario,
        behaviour: &mut BehaviourSpec,
        demons: &[DemonSpec],
    ) -> Result2<()> {
        let BehaviourSpec::UdeAdaptive(spec) = behaviour else {
            return Ok(());
        };
        let names = raw
            .behaviour
            .as_ref()
            .and_then(|b| b.get_ref().demons.as_ref())
            .expect("a ude_adaptive behaviour names its demons");
        for name in names {
            let k = demons
                .iter()
                .position(|d| &d.name == name.get_ref())
                .ok_or_else(|| {
                    self.err(
                        name.span(),
                        format!("`{}` names no demon of this scenario", name.get_ref()),
                    )
                })?;
            let TargetPolicy::Constant(a) = demons[k].question.policy else {
                return Err(self.err(
                    name.span(),
                    format!(
                        "demon `{}` needs a constant target policy (`policy = {{ constant = \
                         \"…\" }}`): the adaptive behaviour follows it by taking its action",
                        name.get_ref()
                    ),
                ));
            };
            if !demons[k].ude {
                return Err(self.err(
                    name.span(),
                    format!(
                        "demon `{}` is not monitored by UDE: set `ude = true` on it",
                        name.get_ref()
                    ),
                ));
            }
            if spec.demons.contains(&k) {
                return Err(self.err(
                    name.span(),
                    format!("demon `{}` is named twice", name.get_ref()),
                ));
            }
            spec.demons.push(k);
            spec.actions.push(a);
        }
        Ok(())
    }
}

/// A run directory's `robot.json`: the legend and actions a log was recorded with.
#[derive(Debug, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub legend: Legend,
    pub actions: Option<ActionSet>,
}

/// A random Gibbs policy with `k` N(0, 1) parameters over `n` state-action features.
pub(super) fn random_gibbs(n: usize, k: usize, seed: u64) -> GibbsPolicy {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut idx = sample(&mut rng, n, k).into_vec();
    idx.sort_unstable();
    let pairs: Vec<(usize, f64)> = idx
        .into_iter()
        .map(|i| (i, rng.sample::<f64, _>(StandardNormal)))
        .collect();
    GibbsPolicy {
        theta: SparseVec::from_pairs(n, pairs).expect("distinct indices below n"),
    }
}

/// Builds a Horde with `demons` over feature vectors with `active` active features (when that
/// is fixed); on error, the index of the demon at fault.
fn build_horde(
    demons: &[DemonSpec],
    n_features: usize,
    n_actions: usize,
    active: Option<usize>,
) -> Result<Horde, (usize, HordeError)> {
    let mut horde = Horde::new(n_features, n_actions);
    for (k, d) in demons.iter().enumerate() {
        let id = horde
            .add(d.name.clone(), d.question.clone(), d.kind, &d.params)
            .map_err(|e| (k, e))?;
        if d.rupee_scalar {
            let beta_0 = (1.0 - d.params.lambda) * alpha_0(&d.params) / 20.0;
            horde
                .monitor_rupee_scalar(id, d.params.alpha.scaled(5.0), beta_0)
                .map_err(|e| (k, e))?;
        } else if d.rupee {
            let beta_0 = (1.0 - d.params.lambda) * alpha_0(&d.params) / 30.0;
            horde
                .monitor_rupee(id, d.params.alpha.scaled(5.0), beta_0)
                .map_err(|e| (k, e))?;
        }
        if d.ude {
            horde
                .monitor_ude(id, ude_beta_0(&d.params, active), 1e-3)
                .map_err(|e| (k, e))?;
        }
    }
    Ok(horde)
}

/// UDE's averaging constant, `β₀ = 10α` (thesis §9.1) with `α` the demon's step size: `α₀`
/// divided by the number of active features when the step size is normalised by it (and that
/// number is fixed), else `α₀`; at most 1.
fn ude_beta_0(p: &LearnerParams, active: Option<usize>) -> f64 {
    let alpha = match (p.alpha, active) {
        (StepSize::PerActiveFeature(a), Some(n)) if n > 0 => a / n as f64,
        (StepSize::Constant(a) | StepSize::PerActiveFeature(a), _) => a,
    };
    (10.0 * alpha).min(1.0)
}

fn alpha_0(p: &LearnerParams) -> f64 {
    match p.alpha {
        StepSize::Constant(a) | StepSize::PerActiveFeature(a) => a,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The annotated example of `scenarios/README.md` uses only keys the schema knows.
    #[test]
    fn the_documented_format_is_the_schema() {
        let readme = include_str!("../../../scenarios/README.md");
        let start = readme.find("```toml\n").expect("a toml block") + "```toml\n".len();
        let end = start + readme[start..].find("```").expect("its end");
        let parsed: Result<RawScenario, _> = toml::from_str(&readme[start..end]);
        assert!(parsed.is_ok(), "{}", parsed.unwrap_err());
    }
}
