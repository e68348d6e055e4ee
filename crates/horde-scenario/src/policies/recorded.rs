//! `kind = "recorded"`: the actions and probabilities of a log, row by row (a replay robot's
//! behaviour, and the passes over a run's stored stream).

use serde::Deserialize;

use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext};
use crate::config::Scenario;
use crate::error::ScenarioError;
use horde_core::HordeError;

/// `kind = "recorded"`: the behaviour of a replay robot's log, which holds the actions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FromLog;

/// `recorded` takes no keys.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRecorded {}

impl Behaviour for FromLog {
    const KIND: &'static str = "recorded";
    const KEYS: &'static [&'static str] = &[];
    type Raw = RawRecorded;

    fn validate(_: RawRecorded, cx: &BehaviourContext<'_>) -> Result<Self, ScenarioError> {
        if cx.is_replay {
            Ok(FromLog)
        } else {
            Err(cx.err(
                cx.kind_span.clone(),
                "behaviour `recorded` replays a log's actions: it needs `kind = \"replay\"` in \
                 `[robot]`",
            ))
        }
    }

    fn start<'s>(&'s self, scenario: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(Recorded::of_replay(scenario))
    }
}

/// Row `t`'s action and μ (1 where none was recorded).
#[derive(Clone, Debug, PartialEq)]
pub struct Recorded {
    actions: Vec<usize>,
    mu: Option<Vec<f64>>,
}

impl Recorded {
    pub fn new(actions: Vec<usize>, mu: Option<Vec<f64>>) -> Self {
        Self { actions, mu }
    }

    /// The recorded behaviour of `scenario`'s replay robot.
    pub fn of_replay(scenario: &Scenario) -> Self {
        let replay = scenario
            .replay()
            .expect("a recorded behaviour has a replay robot");
        Self::new(replay.recorded_actions.clone(), replay.recorded_mu.clone())
    }
}

impl Policy for Recorded {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        let t = cx.tick as usize;
        let mu = self.mu.as_ref().map_or(1.0, |m| m[t]);
        Ok(Choice::learned((self.actions[t], mu)))
    }
}
