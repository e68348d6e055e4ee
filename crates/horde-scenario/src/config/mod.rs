//! From a scenario's text to a validated [`Scenario`]. serde first reads the file into raw
//! structs that mirror the TOML one to one (`Raw*`, each beside the code that resolves its
//! table), with `deny_unknown_fields` everywhere and [`Spanned`] around every value that is
//! checked after parsing; then every name is resolved (channels, actions, demons), every number
//! checked, and the feature function and the Horde built once to be sure they can be built.
//! Every error names the position of the offending value, `file:line:col: what is wrong, what is
//! allowed`, and is found before anything is written.
//!
//! Raw enums are externally tagged (`cumulant = { channel = "Light3" }`) and never `untagged` or
//! `flatten`ed: those buffer the input and lose both the spans and serde's "expected one of"
//! messages.
//!
//! One file per table: `robot` (with `replay` and the serial driver), `world`, `length`,
//! `behaviour`, `features`, `learner` (`[defaults]` and the learner keys of demons and
//! generators), `demons` (cumulant, termination, target policy), `generators`, `record`,
//! `events`, `render`, `checks`, `measures`, `training` and `control_test`; `build` builds the
//! Horde.

mod behaviour;
mod build;
mod checks;
mod control_test;
mod demons;
mod events;
mod features;
mod generators;
mod kinds;
pub(crate) use behaviour::BehaviourContext;
pub(crate) use kinds::{Kind, Kinds};
mod learner;
mod length;
mod measures;
mod names;
mod record;
mod render;
mod replay;
mod robot;
mod training;
mod world;

use std::io::Read;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use serde::Deserialize;
use toml::Spanned;
use toml::de::DeTable;

// The scenario room's other modules, by the names the table files use (`super::monitors`).
use super::{camera, log, monitors, pictures, runner};

use super::error::{Problem, ScenarioError, SourceText};
use super::policies::{BehaviourSpec, FromLog};
use super::robots::{LegendSource, Replay, RobotSpec};
use horde_core::features::{ChannelRange, FeatureFunction, FeatureSpec};
use horde_core::{Horde, TargetPolicy};
use horde_robot::{ActionSet, Legend};

use self::behaviour::RawBehaviour;
use self::build::build_horde;
use self::checks::RawChecks;
use self::control_test::RawControlTest;
use self::demons::{DemonContext, RawDemon};
use self::events::RawEvent;
use self::features::RawFeatures;
use self::generators::RawGenerator;
use self::learner::RawLearner;
use self::length::RawLength;
use self::measures::{MeasureContext, RawMeasure};
use self::record::RawRecord;
use self::render::RawRender;
use self::robot::RawRobot;
use self::training::RawTraining;
use self::world::RawWorld;

pub use self::checks::Checks;
pub use self::control_test::ControlTest;
pub use self::demons::DemonSpec;
pub use self::events::{EventKind, ScheduledEvent, WorldEvent};
pub use self::features::PredictionInput;
pub use self::record::RecordSpec;
pub use self::replay::RobotFile;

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

/// The Horde that validation built, shared by the clones of a scenario until one run takes it.
#[derive(Clone, Debug, Default)]
struct FreshHorde(Arc<Mutex<Option<Horde>>>);

impl FreshHorde {
    fn new(horde: Horde) -> Self {
        Self(Arc::new(Mutex::new(Some(horde))))
    }

    fn take(&self) -> Option<Horde> {
        self.0.lock().map_or(None, |mut h| h.take())
    }
}

/// A validated scenario: everything the runner needs, with every name resolved, and the feature
/// function and the Horde built.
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
    /// The feature function, built from `features` during validation.
    function: FeatureFunction,
    /// The Horde validation built, until a run takes it.
    fresh_horde: FreshHorde,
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

impl Scenario {
    /// The channel ranges the feature function is built over (the legend's, in its order).
    pub fn channel_ranges(&self) -> Vec<ChannelRange> {
        channel_ranges(&self.legend)
    }

    /// The feature function, as validation built it.
    pub fn feature_function(&self) -> FeatureFunction {
        self.function.clone()
    }

    /// A Horde with every demon, at the start of learning: the first call takes the one that
    /// validation built, later ones (a second run of the same scenario) build another the same
    /// way. With more than one training pass every demon learns on the reference path, which
    /// has episodes ([`Horde::start_episode`]).
    pub fn fresh_horde(&self) -> Horde {
        let prebuilt = self
            .fresh_horde
            .take()
            .filter(|h| h.len() == self.demons.len());
        let mut horde = prebuilt.unwrap_or_else(|| {
            build_horde(
                &self.demons,
                self.function.n(),
                self.actions.len(),
                self.function.active_count(),
            )
            .map_err(|(_, e)| e)
            .expect("the Horde was built during validation")
        });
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
    let toml_error = |e: toml::de::Error| {
        let span = e.span().unwrap_or(0..0);
        src.error(span, Problem::from_toml(e.message()))
    };
    let raw: RawScenario = toml::from_str(text).map_err(toml_error)?;
    // The same text as a table of spanned keys, for the keys that belong to one kind or another.
    let doc = DeTable::parse(text).map_err(toml_error)?;
    Validator {
        src,
        base_dir,
        overrides,
        doc: doc.get_ref(),
    }
    .scenario(raw)
}

type Result2<T> = Result<T, ScenarioError>;

/// Resolves a scenario's raw tables; each table's file adds the methods for its table.
pub(super) struct Validator<'a> {
    src: SourceText<'a>,
    base_dir: &'a Path,
    overrides: &'a Overrides,
    /// The document's tables with the spans of their keys' values.
    doc: &'a DeTable<'a>,
}

impl Validator<'_> {
    pub(super) fn err(&self, span: Range<usize>, problem: impl Into<Problem>) -> ScenarioError {
        self.src.error(span, problem)
    }

    /// Refuses a key of the table `name` (its `index`-th entry, in an array of tables) that
    /// `kind` does not take and another of `kinds` does.
    fn check_kind_keys(
        &self,
        kinds: &Kinds,
        kind: &Kind,
        (name, index): (&str, Option<usize>),
    ) -> Result2<()> {
        match kinds.misplaced_key(kind, kinds::keys_of(self.doc, name, index)) {
            Some((span, problem)) => Err(self.err(span, problem)),
            None => Ok(()),
        }
    }

    /// The top-level walk: each table in the order its names are needed.
    fn scenario(&self, raw: RawScenario) -> Result2<Scenario> {
        let name = self.name(&raw)?;
        let seed = self.seed(&raw)?;
        let (mut robot, legend, actions, control_period) =
            self.robot(&raw.robot, raw.control_period.as_ref(), seed)?;
        // A simulated run evaluated again (`horde eval`, `horde replay LOG`) replays its log: the
        // log holds the world it ran in, and `[world]` is not read.
        if let Some(world) = &raw.world
            && self.overrides.replay_log.is_none()
        {
            self.world(world, &mut robot)?;
        }
        let replay = match &robot {
            RobotSpec::Replay(r) => Some(Arc::clone(r)),
            RobotSpec::Simulated { .. } | RobotSpec::Serial(_) => None,
        };
        let ticks = self.length(
            raw.length.as_ref(),
            control_period,
            replay.as_deref(),
            &raw.robot,
        )?;
        let has_mu = replay.as_ref().is_none_or(|r| r.recorded_mu.is_some());
        let horde = self.horde(&raw, &legend, &actions, seed, has_mu)?;
        let demons = &horde.demons;
        // A log given on the command line (`horde replay`, `horde eval`) replaces the robot and
        // with it the behaviour: the actions are the log's, whatever drove the original run.
        let behaviour = if self.overrides.replay_log.is_some() {
            BehaviourSpec::Recorded(FromLog)
        } else {
            self.behaviour(
                raw.behaviour.as_ref(),
                (&legend, &actions, demons),
                replay.is_some(),
                &raw.robot,
            )?
        };
        let training_passes = self.training_passes(&raw, &behaviour)?;
        let control_test = match &raw.control_test {
            Some(t) => Some(self.control_test(t, demons, &robot)?),
            None => None,
        };
        let record = self.record(&raw.record, demons)?;
        let events = self.events(&raw.events, control_period, ticks, replay.is_some())?;
        let checks = self.checks(&raw.checks, &events, &record, demons, &actions, &behaviour)?;
        let measures = self.measures(
            &MeasureContext {
                demons,
                legend: &legend,
                actions: &actions,
                simulated: matches!(robot, RobotSpec::Simulated { .. }),
            },
            &raw.measures,
            &raw.checks,
        )?;
        let render = match &raw.render {
            None => None,
            Some(r) => Some(self.render(r, &robot, ticks, demons)?),
        };
        self.simulated_yet(&robot, &raw.robot)?;
        Ok(Scenario {
            name,
            description: raw.description.clone(),
            origin: self.src.origin.to_owned(),
            source: self.src.text.to_owned(),
            seed,
            ticks,
            control_period,
            robot,
            legend,
            actions,
            behaviour,
            features: horde.features,
            function: horde.function,
            fresh_horde: FreshHorde::new(horde.horde),
            prediction_inputs: horde.prediction_inputs,
            generated: horde.demons.len() - horde.explicit,
            demons: horde.demons,
            record,
            events,
            checks,
            render,
            training_passes,
            control_test,
            measures,
        })
    }

    /// `name`, by default the file's stem.
    fn name(&self, raw: &RawScenario) -> Result2<String> {
        let Some(n) = &raw.name else {
            return Ok(Path::new(self.src.origin)
                .file_stem()
                .map_or("scenario".to_owned(), |s| s.to_string_lossy().into_owned()));
        };
        if n.get_ref().is_empty() || n.get_ref().contains(['/', '\\']) {
            return Err(self.err(
                n.span(),
                "`name` must be non-empty and contain no `/` or `\\` (it names the run)",
            ));
        }
        Ok(n.get_ref().clone())
    }

    /// `seed`, unless the command line gives one; a replay of a run's log runs with that run's
    /// seed (its `run.json`), unless told.
    fn seed(&self, raw: &RawScenario) -> Result2<u64> {
        let run_seed = self
            .overrides
            .replay_log
            .as_ref()
            .and_then(|log| runner::RunFile::read(log.parent()?).ok())
            .map(|r| r.seed);
        Ok(match (self.overrides.seed.or(run_seed), &raw.seed) {
            (Some(s), _) => s,
            (None, Some(s)) => u64::try_from(*s.get_ref()).map_err(|_| {
                self.err(
                    s.span(),
                    format!("`seed` = {} is negative: a seed is ≥ 0", s.get_ref()),
                )
            })?,
            (None, None) => 0,
        })
    }

    /// `[features]`, `[[demons]]` and `[[generate]]`: the features, with the demons'
    /// predictions they read, and the demons, checked by building the Horde once.
    fn horde(
        &self,
        raw: &RawScenario,
        legend: &Legend,
        actions: &ActionSet,
        seed: u64,
        has_mu: bool,
    ) -> Result2<ResolvedHorde> {
        let names: Vec<&str> = legend.names().collect();
        let (features, pending, ranges) = self.features(&raw.features, legend)?;
        let feature_n = {
            // The size of x does not depend on the prediction ranges.
            let mut unique: Vec<ChannelRange> = Vec::new();
            for p in &pending {
                if !unique.iter().any(|u| u.name == p.demon) {
                    unique.push(ChannelRange::new(p.demon.clone(), 0.0, 1.0));
                }
            }
            features
                .build(&channel_ranges(legend), &unique)
                .map_err(|e| self.err(raw.features.span(), format!("invalid features: {e}")))?
                .n()
        };
        let ctx = DemonContext {
            names: &names,
            actions,
            n_features: feature_n,
            seed,
            has_mu,
        };
        let (demons, spans, explicit) = self.demons(raw, &ctx, legend)?;
        let prediction_inputs = self.prediction_inputs(&pending, &ranges, &demons)?;
        let prediction_ranges: Vec<ChannelRange> =
            prediction_inputs.iter().map(|p| p.range.clone()).collect();
        let function = features
            .build(&channel_ranges(legend), &prediction_ranges)
            .map_err(|e| self.err(raw.features.span(), format!("invalid features: {e}")))?;
        let horde = build_horde(
            &demons,
            function.n(),
            actions.len(),
            function.active_count(),
        )
        .map_err(|(k, e)| self.err(spans[k].clone(), format!("invalid demon: {e}")))?;
        Ok(ResolvedHorde {
            features,
            function,
            horde,
            prediction_inputs,
            demons,
            explicit,
        })
    }

    /// The demons, explicit ones then generated ones, with the span each was declared at, and
    /// how many are explicit.
    fn demons(
        &self,
        raw: &RawScenario,
        ctx: &DemonContext<'_>,
        legend: &Legend,
    ) -> Result2<(Vec<DemonSpec>, Vec<Range<usize>>, usize)> {
        let mut demons: Vec<DemonSpec> = Vec::new();
        let mut spans: Vec<Range<usize>> = Vec::new();
        let defaults = raw.defaults.learner_layer();
        for d in &raw.demons {
            let spec = self.demon(d, &defaults, ctx, &demons)?;
            demons.push(spec);
            spans.push(d.get_ref().name.span());
        }
        let explicit = demons.len();
        for (index, g) in raw.generate.iter().enumerate() {
            for spec in self.generate(g, index, &defaults, ctx, legend)? {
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
        Ok((demons, spans, explicit))
    }

    /// `[training]`'s passes, which the `excursions` behaviour cannot take more of than one.
    fn training_passes(&self, raw: &RawScenario, behaviour: &BehaviourSpec) -> Result2<u32> {
        let passes = self.training(raw.training.as_ref())?;
        if passes > 1
            && let (BehaviourSpec::Excursions(_), Some(t)) = (behaviour, &raw.training)
        {
            return Err(self.err(
                t.span(),
                "`[training]` passes > 1 cannot be combined with behaviour `excursions`: the \
                 further passes would learn from the tests and recoveries too",
            ));
        }
        Ok(passes)
    }

    /// The robot kinds that validate but do not run yet; checked last, so that the rest of
    /// the scenario is known to be valid.
    fn simulated_yet(&self, robot: &RobotSpec, raw: &Spanned<RawRobot>) -> Result2<()> {
        if let RobotSpec::Simulated { kind, .. } = robot
            && !kind.available()
        {
            return Err(self.err(
                raw.get_ref().kind.span(),
                format!(
                    "robot kind `{}` is not simulated yet (the rest of the scenario is valid); \
                     allowed now: `critterbot` (simulated) or `replay` (a recorded log)",
                    kind.name()
                ),
            ));
        }
        Ok(())
    }
}

/// `[features]`, `[[demons]]` and `[[generate]]`, resolved.
struct ResolvedHorde {
    features: FeatureSpec,
    function: FeatureFunction,
    horde: Horde,
    prediction_inputs: Vec<PredictionInput>,
    demons: Vec<DemonSpec>,
    /// How many of the demons are `[[demons]]` entries (the rest are generated).
    explicit: usize,
}

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScenario {
    pub name: Option<Spanned<String>>,
    pub description: Option<String>,
    pub seed: Option<Spanned<i64>>,
    pub length: Option<Spanned<RawLength>>,
    pub control_period: Option<Spanned<f64>>,
    pub robot: Spanned<RawRobot>,
    pub behaviour: Option<Spanned<RawBehaviour>>,
    pub features: Spanned<RawFeatures>,
    #[serde(default)]
    pub defaults: RawLearner,
    #[serde(default)]
    pub demons: Vec<Spanned<RawDemon>>,
    #[serde(default)]
    pub generate: Vec<Spanned<RawGenerator>>,
    #[serde(default)]
    pub record: RawRecord,
    #[serde(default)]
    pub events: Vec<Spanned<RawEvent>>,
    #[serde(default)]
    pub checks: RawChecks,
    pub render: Option<Spanned<RawRender>>,
    pub training: Option<Spanned<RawTraining>>,
    pub control_test: Option<Spanned<RawControlTest>>,
    pub world: Option<Spanned<RawWorld>>,
    /// `[[measures]]`: numbers about a demon computed after the run.
    #[serde(default)]
    pub measures: Vec<Spanned<RawMeasure>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The annotated example of `scenarios/README.md` uses only keys the schema knows.
    #[test]
    fn the_documented_format_is_the_schema() {
        let readme = include_str!("../../../../scenarios/README.md");
        let start = readme.find("```toml\n").expect("a toml block") + "```toml\n".len();
        let end = start + readme[start..].find("```").expect("its end");
        let parsed: Result<RawScenario, _> = toml::from_str(&readme[start..end]);
        assert!(parsed.is_ok(), "{}", parsed.unwrap_err());
    }
}
