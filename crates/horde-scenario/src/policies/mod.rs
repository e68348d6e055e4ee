//! Behaviour policies μ: how the engine picks the action `A_t` of each tick, with its
//! probability `μ(A_t|S_t)` (which off-policy demons divide by, thesis §4.4) and whether the
//! transition is learned from.
//!
//! Each policy is a small state machine over what its [`PolicyContext`] shows it (the
//! observation, the features, the predictions, the Horde) and a seeded random stream, so a seed
//! reproduces its choices exactly. Each `kind` of `[behaviour]` is one file here implementing
//! [`Policy`], built from its validated [`BehaviourSpec`] by one line of [`build`], the
//! registry of kinds. (The keys of `[behaviour]` are still validated by the scenario parser,
//! except `[behaviour.excursions]`, which [`excursions`] validates.)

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

pub use constant::Constant;
pub use excursions::{
    DEFAULT_EXTERNAL, DEFAULT_PROBABILITY, DEFAULT_RECOVERY_SECONDS, DEFAULT_TEST_TICKS,
    ExcursionPolicy,
};
pub(crate) use excursions::{RawExcursions, excursion_spec};
pub use greedy::Greedy;
pub use random::RandomWithPersistence;
pub use recorded::Recorded;
pub use scripted::Scripted;
pub use ude_adaptive::UdeAdaptivePolicy;
pub use wall_follower::WallFollowerPolicy;

use super::behaviour::BehaviourSpec;
use super::config::Scenario;
use super::engine::Transition;
use super::error::RunError;
use super::report::RunReport;
use horde_core::{Horde, HordeError, SparseVec};
use horde_robot::Observation;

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

/// The policy of `scenario`'s behaviour, at its start: the registry of behaviour kinds.
pub fn build(scenario: &Scenario) -> Box<dyn Policy + '_> {
    let n_actions = scenario.actions.len();
    match &scenario.behaviour {
        BehaviourSpec::Recorded => Box::new(Recorded::of_replay(scenario)),
        BehaviourSpec::Constant(a) => Box::new(Constant(*a)),
        BehaviourSpec::Random {
            actions,
            persistence,
        } => Box::new(RandomWithPersistence::new(actions.clone(), *persistence)),
        BehaviourSpec::Scripted { phases, repeat } => Box::new(Scripted::new(phases, *repeat)),
        BehaviourSpec::WallFollower(w) => Box::new(WallFollowerPolicy::new(w.clone(), n_actions)),
        BehaviourSpec::Greedy { demon, epsilon } => {
            Box::new(Greedy::new(*demon, *epsilon, n_actions))
        }
        BehaviourSpec::Excursions(spec) => Box::new(ExcursionPolicy::new(scenario, spec)),
        BehaviourSpec::UdeAdaptive(spec) => Box::new(UdeAdaptivePolicy::new(spec.clone())),
    }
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
