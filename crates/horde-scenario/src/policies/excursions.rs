//! `kind = "excursions"`: thesis §8.4.1's Algorithm 1. A random behaviour with persistence,
//! learned from, interrupted by on-policy test excursions and a recovery, not learned from:
//! after a learned tick a test starts with probability `probability`, follows one of the test
//! policies (constant actions, picked uniformly) for `ticks` ticks, then the recovery
//! ([`RecoverToCentre`]) moves the robot away from the walls. The tests are scored by
//! [`ExcursionScoring`] (see [`crate::excursions`] for the measurement).

use std::path::Path;

use rand::Rng;
use serde::Deserialize;
use toml::Spanned;

use super::random::random_part;
use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext, RandomWithPersistence};
use crate::config::Scenario;
use crate::engine::Transition;
use crate::error::{RunError, ScenarioError};
use crate::excursions::ExcursionScoring;
pub use crate::excursions::ExcursionSpec;
use crate::report::RunReport;
use horde_core::{Horde, HordeError};
use horde_sim::{RecoverToCentre, RecoveryParams};

/// The thesis's test length (§8.4.1: `ln(10⁻⁵) / ln(0.8)`, rounded up).
pub const DEFAULT_TEST_TICKS: u64 = 50;
/// About 2000 tests in 103 200 learned ticks (§8.4.1: 400 tests of each of 5 policies).
pub const DEFAULT_PROBABILITY: f64 = 0.02;
/// The longest recovery, s (§8.4.1: "did not last longer than two seconds").
pub const DEFAULT_RECOVERY_SECONDS: f64 = 2.0;
/// The thesis's external sensors (§8.4.1): cumulant channels whose names start so.
pub const DEFAULT_EXTERNAL: [&str; 5] = ["Thermal", "IRLight", "IRDistance", "Mag", "Light"];
/// `[behaviour]` of kind `excursions`: the random behaviour's keys and `[behaviour.excursions]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawExcursionsBehaviour {
    /// The random behaviour's probability of repeating the previous action (default 0).
    persistence: Option<Spanned<f64>>,
    /// The random behaviour's actions (default: all).
    actions: Option<Vec<Spanned<String>>>,
    /// The tests and the recovery.
    excursions: Option<Spanned<RawExcursions>>,
}

/// `[behaviour.excursions]` as written.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawExcursions {
    /// The test policies, constant actions (default: the behaviour's actions).
    policies: Option<Vec<Spanned<String>>>,
    /// Ticks per test (default 50).
    ticks: Option<Spanned<i64>>,
    /// The probability that a test starts after a learned tick (default 0.02).
    probability: Option<Spanned<f64>>,
    /// The longest recovery after a test, s (default 2; 0: no recovery).
    recovery_seconds: Option<Spanned<f64>>,
    /// The recovery's (distance channel, action away from it) pairs (default: the simulated
    /// Critterbot's front, left, right and back IR distance sensors).
    recovery: Option<Vec<Spanned<RawSide>>>,
    /// The recovery is over when every side reads below this (default 30).
    clear_below: Option<Spanned<f64>>,
    /// Name prefixes of the external sensors, reported apart (default: the thesis's).
    external: Option<Vec<Spanned<String>>>,
}

/// `{ channel = "IRDistance0", action = "backward" }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSide {
    channel: Spanned<String>,
    action: Spanned<String>,
}

impl Behaviour for ExcursionSpec {
    const KIND: &'static str = "excursions";
    const KEYS: &'static [&'static str] = &["persistence", "actions", "excursions"];
    type Raw = RawExcursionsBehaviour;

    fn validate(
        raw: RawExcursionsBehaviour,
        cx: &BehaviourContext<'_>,
    ) -> Result<Self, ScenarioError> {
        let (actions, persistence) = random_part(cx, &raw.actions, &raw.persistence)?;
        let (e, span) = match &raw.excursions {
            Some(r) => (r.get_ref(), r.span()),
            None => (&RawExcursions::default(), cx.kind_span.clone()),
        };
        let policies = match &e.policies {
            Some(list) => list
                .iter()
                .map(|a| cx.action(a))
                .collect::<Result<Vec<_>, _>>()?,
            None => actions.clone(),
        };
        if policies.is_empty() {
            return Err(cx.err(span, "`policies` must name at least one test policy"));
        }
        let (ticks, probability, seconds) = test_numbers(cx, e)?;
        Ok(Self {
            actions,
            persistence,
            policies,
            ticks,
            probability,
            recovery: recovery(cx, e, span, seconds)?,
            external: match &e.external {
                Some(list) => list.iter().map(|s| s.get_ref().clone()).collect(),
                None => DEFAULT_EXTERNAL.iter().map(|s| (*s).to_owned()).collect(),
            },
        })
    }

    fn start<'s>(&'s self, scenario: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(ExcursionPolicy::new(scenario, self))
    }
}

/// A test's length, the probability that one starts, and the longest recovery (s).
fn test_numbers(
    cx: &BehaviourContext<'_>,
    e: &RawExcursions,
) -> Result<(u64, f64, f64), ScenarioError> {
    let ticks = match &e.ticks {
        Some(t) if *t.get_ref() >= 1 => *t.get_ref() as u64,
        Some(t) => {
            return Err(cx.err(
                t.span(),
                format!(
                    "`ticks` = {} is not allowed: a test lasts at least 1 tick (the thesis: 50)",
                    t.get_ref()
                ),
            ));
        }
        None => DEFAULT_TEST_TICKS,
    };
    let probability = match &e.probability {
        Some(p) if *p.get_ref() > 0.0 && *p.get_ref() <= 1.0 => *p.get_ref(),
        Some(p) => {
            return Err(cx.err(
                p.span(),
                format!(
                    "`probability` = {} is not allowed: the chance that a test starts after a \
                     learned tick is in (0, 1] (the thesis: about 0.02)",
                    p.get_ref()
                ),
            ));
        }
        None => DEFAULT_PROBABILITY,
    };
    let seconds = match &e.recovery_seconds {
        Some(s) if s.get_ref().is_finite() && *s.get_ref() >= 0.0 => *s.get_ref(),
        Some(s) => {
            return Err(cx.err(
                s.span(),
                format!(
                    "`recovery_seconds` = {} is not allowed: it is ≥ 0 s (0: no recovery; the \
                     thesis: 2)",
                    s.get_ref()
                ),
            ));
        }
        None => DEFAULT_RECOVERY_SECONDS,
    };
    Ok((ticks, probability, seconds))
}

/// The recovery of `[behaviour.excursions]` (`None` with `recovery_seconds = 0`): its sides
/// resolved and the recovery built once, to check it fits the robot.
fn recovery(
    cx: &BehaviourContext<'_>,
    e: &RawExcursions,
    span: std::ops::Range<usize>,
    seconds: f64,
) -> Result<Option<RecoveryParams>, ScenarioError> {
    let mut params = RecoveryParams {
        max_seconds: seconds,
        ..RecoveryParams::default()
    };
    if let Some(sides) = &e.recovery {
        params.sides = Vec::with_capacity(sides.len());
        for side in sides {
            let s = side.get_ref();
            cx.channel(&s.channel)?;
            cx.action(&s.action)?;
            params
                .sides
                .push((s.channel.get_ref().clone(), s.action.get_ref().clone()));
        }
    }
    if let Some(c) = &e.clear_below {
        if !c.get_ref().is_finite() {
            return Err(cx.err(c.span(), "`clear_below` must be a finite number"));
        }
        params.clear_below = *c.get_ref();
    }
    if seconds <= 0.0 {
        return Ok(None);
    }
    // The defaults name the Critterbot's sensors and actions: another robot names its own.
    RecoverToCentre::new(cx.legend, cx.actions, &params, 0.1).map_err(|err| {
        let at = e
            .recovery
            .as_ref()
            .and_then(|s| s.first())
            .map_or(span.clone(), Spanned::span);
        cx.err(
            at,
            format!(
                "the recovery after each test cannot be built: {err}; give `recovery = \
                 [{{ channel = \"…\", action = \"…\" }}, …]` (a distance channel that grows \
                 near a wall and the action away from it) or `recovery_seconds = 0`"
            ),
        )
    })?;
    Ok(Some(params))
}

/// What the policy is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// The random behaviour, learned from; `learned` once it has taken a tick since the last
    /// test (a test starts only after a learned tick, as in Algorithm 1).
    Behaviour {
        learned: bool,
    },
    /// Test policy `action`, `left` more ticks after this one.
    Test {
        action: usize,
        left: u64,
    },
    Recovery,
}

/// The excursions behaviour while it runs.
#[derive(Debug)]
pub struct ExcursionPolicy<'s> {
    scenario: &'s Scenario,
    spec: ExcursionSpec,
    random: RandomWithPersistence,
    recovery: Option<RecoverToCentre>,
    phase: Phase,
    scoring: ExcursionScoring,
}

impl<'s> ExcursionPolicy<'s> {
    pub fn new(scenario: &'s Scenario, spec: &ExcursionSpec) -> Self {
        let recovery = spec.recovery.as_ref().map(|params| {
            RecoverToCentre::new(
                &scenario.legend,
                &scenario.actions,
                params,
                scenario.control_period,
            )
            .expect("the recovery was built during validation")
        });
        Self {
            scenario,
            spec: spec.clone(),
            random: RandomWithPersistence::new(spec.actions.clone(), spec.persistence),
            recovery,
            phase: Phase::Behaviour { learned: false },
            scoring: ExcursionScoring::new(scenario, spec),
        }
    }

    /// A test or recovery action (μ = 1, not learned from).
    fn excursion(action: usize) -> Choice {
        Choice {
            action,
            mu: 1.0,
            learn: false,
        }
    }
}

impl Policy for ExcursionPolicy<'_> {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        if self.phase == Phase::Recovery {
            match self.recovery.as_mut().and_then(|r| r.act(cx.obs)) {
                Some(a) => {
                    self.scoring.recovery_ticks += 1;
                    return Ok(Self::excursion(a));
                }
                None => self.phase = Phase::Behaviour { learned: false },
            }
        }
        if self.phase == (Phase::Behaviour { learned: true })
            && cx.rng.random::<f64>() < self.spec.probability
        {
            let action = self.spec.policies[cx.rng.random_range(0..self.spec.policies.len())];
            self.scoring.start(cx.tick, action, cx.predictions);
            self.phase = Phase::Test {
                action,
                left: self.spec.ticks,
            };
        }
        if let Phase::Test { action, left } = self.phase {
            self.phase = if left > 1 {
                Phase::Test {
                    action,
                    left: left - 1,
                }
            } else {
                if let Some(r) = &mut self.recovery {
                    r.start();
                }
                Phase::Recovery
            };
            self.scoring.test_ticks += 1;
            return Ok(Self::excursion(action));
        }
        self.phase = Phase::Behaviour { learned: true };
        self.scoring.learned_ticks += 1;
        Ok(Choice::learned(self.random.next(cx.rng)))
    }

    fn observe(&mut self, transition: &Transition<'_>) {
        self.scoring
            .observe(transition.t, |k| transition.z_gamma(k));
    }

    fn skips_learning(&self) -> bool {
        true
    }

    fn finish(
        &mut self,
        horde: &Horde,
        out: &Path,
        report: &mut RunReport,
    ) -> Result<(), RunError> {
        report.excursions = Some(self.scoring.finish(self.scenario, horde, out)?);
        Ok(())
    }
}
