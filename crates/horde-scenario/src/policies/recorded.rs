//! `kind = "recorded"`: the actions and probabilities of a log, row by row (a replay robot's
//! behaviour, and the passes over a run's stored stream).

use super::{Choice, Policy, PolicyContext};
use crate::config::Scenario;
use horde_core::HordeError;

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
