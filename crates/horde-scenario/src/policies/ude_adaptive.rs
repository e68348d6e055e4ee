//! `kind = "ude_adaptive"`: thesis §9.2's adaptive behaviour (Algorithm 2), the target policy of
//! the demon with the largest UDE when it is large enough (see [`crate::UdeAdaptive`]
//! for the rule and its state machine).

use super::{Choice, Policy, PolicyContext};
use crate::adaptive::{AdaptiveState, UdeAdaptive};
use horde_core::{DemonId, HordeError};

/// The adaptive behaviour while it runs: it reads its demons' UDE from the Horde each tick.
#[derive(Clone, Debug)]
pub struct UdeAdaptivePolicy {
    spec: UdeAdaptive,
    state: AdaptiveState,
    ude: Vec<f64>,
}

impl UdeAdaptivePolicy {
    pub fn new(spec: UdeAdaptive) -> Self {
        Self {
            spec,
            state: AdaptiveState::default(),
            ude: Vec::new(),
        }
    }
}

impl Policy for UdeAdaptivePolicy {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        self.ude.clear();
        self.ude.extend(
            self.spec
                .demons
                .iter()
                .map(|&k| cx.horde.ude(DemonId(k)).unwrap_or(0.0)),
        );
        self.state.set_ude(&self.ude);
        Ok(Choice::learned(
            self.state.choose(&self.spec, cx.tick, cx.obs, cx.rng),
        ))
    }
}
