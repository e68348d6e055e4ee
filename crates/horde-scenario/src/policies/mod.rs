//! Behaviour policies μ: how the engine picks the action `A_t` of each tick, with its
//! probability `μ(A_t|S_t)` (which off-policy demons divide by, thesis §4.4) and whether the
//! transition is learned from.
//!
//! Each policy is a small state machine over what its [`PolicyContext`] shows it (the
//! observation, the features, the predictions, the Horde) and a seeded random stream, so a seed
//! reproduces its choices exactly.
//!
//! Each `kind` of `[behaviour]` is one file here: a type implementing [`Behaviour`] (its name,
//! its keys, their validation, the policy it starts) and a type implementing [`Policy`] (often
//! the same). Its `mod` line and one line of `behaviours!` below register it: that line adds
//! the kind's variant to [`BehaviourSpec`] and its name and keys to the kinds a scenario may use.
//! Nothing else in the crate lists the kinds.

#[macro_use]
mod registry;

mod constant;
mod excursions;
mod greedy;
mod random;
mod recorded;
mod scripted;
mod ude_adaptive;
mod wall_follower;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use toml::Spanned;

use super::config::Scenario;
use super::engine::Transition;
use super::error::{RunError, ScenarioError};
use super::report::RunReport;
pub(crate) use crate::config::BehaviourContext;
use horde_core::{Horde, HordeError, SparseVec};
use horde_robot::Observation;

behaviours! {
    /// The actions and probabilities recorded in a replayed log.
    Recorded(recorded::FromLog),
    /// Always the same action (μ = 1).
    Constant(constant::Constant),
    /// A uniformly random action, the previous one repeated with probability `persistence`.
    Random(random::RandomWithPersistence),
    /// Phases of `(action, ticks)`, in order, repeated or held at the end. μ = 1.
    Scripted(scripted::Scripted),
    /// A wall follower over channel names (thesis §5.3).
    WallFollower(wall_follower::WallFollower),
    /// The ε-greedy policy of a control demon (thesis §6.3).
    Greedy(greedy::Greedy),
    /// Random behaviour interrupted by on-policy test excursions (thesis §8.4.1, Algorithm 1).
    Excursions(excursions::ExcursionSpec),
    /// The demon with the largest UDE, followed (thesis §9.2, Algorithm 2).
    UdeAdaptive(ude_adaptive::UdeAdaptive),
}

pub use constant::Constant;
pub use excursions::{
    DEFAULT_EXTERNAL, DEFAULT_PROBABILITY, DEFAULT_RECOVERY_SECONDS, DEFAULT_TEST_TICKS,
    ExcursionPolicy,
};
pub use greedy::Greedy;
pub use random::RandomWithPersistence;
pub use recorded::{FromLog, Recorded};
pub use scripted::Scripted;
pub use ude_adaptive::UdeAdaptivePolicy;
pub use wall_follower::{WallFollower, WallFollowerPolicy};

/// One `kind` of `[behaviour]`: its name, the keys it takes, their validation, and the policy it
/// starts. The validated value is the kind's variant of [`BehaviourSpec`].
pub(crate) trait Behaviour: Sized {
    /// `kind = "…"`.
    const KIND: &'static str;
    /// Its keys besides `kind`: a key that only other kinds take is refused by name.
    const KEYS: &'static [&'static str];
    /// `[behaviour]`'s keys as this kind reads them (without `kind`; unknown keys refused).
    type Raw: serde::de::DeserializeOwned;

    /// Resolves the kind's keys against the robot and the demons (`cx`).
    fn validate(raw: Self::Raw, cx: &BehaviourContext<'_>) -> Result<Self, ScenarioError>;

    /// The policy that drives the robot from the first tick of a run of `scenario`.
    fn start<'s>(&'s self, scenario: &'s Scenario) -> Box<dyn Policy + 's>;
}

/// One phase of a scripted sequence (`[[behaviour.phases]]`, `[[behaviour.recover]]`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPhase {
    pub action: Spanned<String>,
    pub ticks: Spanned<i64>,
    /// `ude_adaptive`'s `recover` only: the phase lasts a uniformly random number of ticks from
    /// `ticks` to this, drawn each time it plays (thesis §9.2: "rotating clockwise
    /// (probabilistic duration)").
    pub ticks_max: Option<Spanned<i64>>,
}

impl RawPhase {
    /// `ticks`, at least 1.
    pub fn ticks(&self, cx: &BehaviourContext<'_>) -> Result<u64, ScenarioError> {
        let ticks = *self.ticks.get_ref();
        if ticks < 1 {
            return Err(cx.err(
                self.ticks.span(),
                format!("`ticks` = {ticks} is not allowed: a phase lasts at least 1 tick"),
            ));
        }
        Ok(ticks as u64)
    }
}

/// `key`, a probability, or `default` when it is not given.
pub(crate) fn probability_or(
    cx: &BehaviourContext<'_>,
    key: &str,
    v: &Option<Spanned<f64>>,
    default: f64,
    strict_upper: bool,
) -> Result<f64, ScenarioError> {
    match v {
        Some(v) => cx.probability(key, v, strict_upper),
        None => Ok(default),
    }
}

/// What a policy does at one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    /// `A_t`.
    pub action: usize,
    /// `μ(A_t|S_t)`.
    pub mu: f64,
    /// Whether the Horde learns from this tick's transition.
    pub learn: bool,
}

impl Choice {
    /// `action` with probability `mu`, learned from.
    pub fn learned((action, mu): (usize, f64)) -> Self {
        Self {
            action,
            mu,
            learn: true,
        }
    }
}

/// What a policy may look at when it chooses.
pub struct PolicyContext<'a> {
    pub tick: u64,
    /// `S_t`.
    pub obs: &'a Observation,
    /// `x_t`.
    pub x_t: &'a SparseVec,
    /// `V_t`, every demon's prediction.
    pub predictions: &'a [f64],
    /// The Horde (mutable only because a greedy action reuses its scratch space).
    pub horde: &'a mut Horde,
    pub rng: &'a mut ChaCha8Rng,
}

/// A behaviour policy while it runs.
pub trait Policy {
    /// `A_t`, `μ(A_t|S_t)` and whether to learn.
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError>;

    /// Sees the transition its choice led to.
    fn observe(&mut self, transition: &Transition<'_>) {
        let _ = transition;
    }

    /// Whether some of its ticks are not learned from (the Horde then expects gaps).
    fn skips_learning(&self) -> bool {
        false
    }

    /// The run is over: writes what the policy measured (files in `out`, its part of the
    /// report).
    fn finish(
        &mut self,
        horde: &Horde,
        out: &std::path::Path,
        report: &mut RunReport,
    ) -> Result<(), RunError> {
        let _ = (horde, out, report);
        Ok(())
    }
}

/// The policy of `scenario`'s behaviour, at its start.
pub fn build(scenario: &Scenario) -> Box<dyn Policy + '_> {
    scenario.behaviour.start(scenario)
}

/// `rule`, or with probability `epsilon` a uniformly random one of `n_actions` actions, and
/// the probability of the action picked.
pub(crate) fn epsilon_greedy(
    rule: usize,
    epsilon: f64,
    n_actions: usize,
    rng: &mut ChaCha8Rng,
) -> (usize, f64) {
    let n_actions = n_actions.max(1);
    let uniform = epsilon / n_actions as f64;
    let a = if rng.random::<f64>() < epsilon {
        rng.random_range(0..n_actions)
    } else {
        rule
    };
    let mu = if a == rule {
        1.0 - epsilon + uniform
    } else {
        uniform
    };
    (a, mu)
}

#[cfg(test)]
pub(crate) mod test_support {
    use rand::SeedableRng;

    use super::*;

    /// Asks `policy` for tick `tick`'s action from observation `values`, with an empty Horde.
    pub fn choose(
        policy: &mut dyn Policy,
        tick: u64,
        values: Vec<f64>,
        rng: &mut ChaCha8Rng,
    ) -> (usize, f64) {
        let mut horde = Horde::new(1, 4);
        let obs = Observation::new(0.0, values);
        let x = SparseVec::zeros(1);
        let c = policy
            .choose(&mut PolicyContext {
                tick,
                obs: &obs,
                x_t: &x,
                predictions: &[],
                horde: &mut horde,
                rng,
            })
            .unwrap();
        (c.action, c.mu)
    }

    pub fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }
}
