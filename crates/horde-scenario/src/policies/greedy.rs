//! `kind = "greedy"`: the greedy policy of a control demon (thesis §6.3), with a uniformly
//! random action instead with probability `epsilon`.

use serde::Deserialize;
use toml::Spanned;

use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext};
use super::{epsilon_greedy, probability_or};
use crate::config::Scenario;
use crate::error::ScenarioError;
use horde_core::{DemonId, HordeError};

/// ε-greedy in the learned action values of control demon `demon`.
#[derive(Clone, Debug, PartialEq)]
pub struct Greedy {
    demon: DemonId,
    /// `None`: the greedy action always, with nothing drawn.
    epsilon: Option<f64>,
    n_actions: usize,
}

impl Greedy {
    /// Demon `demon` (its index in the scenario) over `n_actions` actions.
    pub fn new(demon: usize, epsilon: f64, n_actions: usize) -> Self {
        Self {
            demon: DemonId(demon),
            epsilon: Some(epsilon),
            n_actions,
        }
    }

    /// The greedy action always (μ = 1), drawing no random number: the policy a control test
    /// measures.
    pub fn without_exploration(demon: usize) -> Self {
        Self {
            demon: DemonId(demon),
            epsilon: None,
            n_actions: 1,
        }
    }
}

impl Policy for Greedy {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        let rule = cx.horde.greedy_action(self.demon, cx.x_t)?;
        Ok(Choice::learned(match self.epsilon {
            Some(epsilon) => epsilon_greedy(rule, epsilon, self.n_actions, cx.rng),
            None => (rule, 1.0),
        }))
    }
}

/// `[behaviour]` of kind `greedy`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGreedy {
    /// The control demon.
    demon: Option<Spanned<String>>,
    /// The probability of a uniformly random action instead (default 0).
    epsilon: Option<Spanned<f64>>,
}

impl Behaviour for Greedy {
    const KIND: &'static str = "greedy";
    const KEYS: &'static [&'static str] = &["demon", "epsilon"];
    type Raw = RawGreedy;

    fn validate(raw: RawGreedy, cx: &BehaviourContext<'_>) -> Result<Self, ScenarioError> {
        let demon = raw.demon.ok_or_else(|| cx.missing("demon"))?;
        let epsilon = probability_or(cx, "epsilon", &raw.epsilon, 0.0, false)?;
        Ok(Self::new(
            cx.control_demon(&demon)?,
            epsilon,
            cx.actions.len(),
        ))
    }

    fn start<'s>(&'s self, _: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(self.clone())
    }
}
