//! `kind = "constant"`: always the same action (μ = 1; thesis §8.4.1's target policies).

use serde::Deserialize;
use toml::Spanned;

use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext};
use crate::config::Scenario;
use crate::error::ScenarioError;
use horde_core::HordeError;

/// Always action `.0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Constant(pub usize);

impl Policy for Constant {
    fn choose(&mut self, _cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        Ok(Choice::learned((self.0, 1.0)))
    }
}

/// `[behaviour]` of kind `constant`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawConstant {
    /// The action.
    action: Option<Spanned<String>>,
}

impl Behaviour for Constant {
    const KIND: &'static str = "constant";
    const KEYS: &'static [&'static str] = &["action"];
    type Raw = RawConstant;

    fn validate(raw: RawConstant, cx: &BehaviourContext<'_>) -> Result<Self, ScenarioError> {
        let action = raw.action.ok_or_else(|| cx.missing("action"))?;
        Ok(Self(cx.action(&action)?))
    }

    fn start<'s>(&'s self, _: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(*self)
    }
}
