//! `kind = "scripted"`: phases of `(action, ticks)`, in order, then again from the first when
//! `repeat` (else the last action holds). μ = 1.

use serde::Deserialize;
use toml::Spanned;

use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext, RawPhase};
use crate::config::Scenario;
use crate::error::ScenarioError;
use horde_core::HordeError;

/// A script of phases.
#[derive(Clone, Debug, PartialEq)]
pub struct Scripted {
    phases: Vec<(usize, u64)>,
    repeat: bool,
}

impl Scripted {
    /// At least one phase.
    pub fn new(phases: &[(usize, u64)], repeat: bool) -> Self {
        assert!(!phases.is_empty(), "a script has at least one phase");
        Self {
            phases: phases.to_vec(),
            repeat,
        }
    }

    /// The action of tick `tick`.
    pub fn action(&self, tick: u64) -> usize {
        let total: u64 = self.phases.iter().map(|p| p.1).sum();
        let mut t = if self.repeat { tick % total } else { tick };
        for &(a, ticks) in &self.phases {
            if t < ticks {
                return a;
            }
            t -= ticks;
        }
        self.phases.last().expect("at least one phase").0
    }
}

impl Policy for Scripted {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        Ok(Choice::learned((self.action(cx.tick), 1.0)))
    }
}

/// `[behaviour]` of kind `scripted`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScripted {
    /// The phases, played in order.
    phases: Option<Vec<Spanned<RawPhase>>>,
    /// Start again after the last phase (default true).
    repeat: Option<bool>,
}

impl Behaviour for Scripted {
    const KIND: &'static str = "scripted";
    const KEYS: &'static [&'static str] = &["phases", "repeat"];
    type Raw = RawScripted;

    fn validate(raw: RawScripted, cx: &BehaviourContext<'_>) -> Result<Self, ScenarioError> {
        let phases = raw.phases.unwrap_or_default();
        if phases.is_empty() {
            return Err(cx.missing("phases"));
        }
        let mut out = Vec::with_capacity(phases.len());
        for p in &phases {
            let p = p.get_ref();
            if let Some(m) = &p.ticks_max {
                return Err(cx.err(
                    m.span(),
                    "`ticks_max` is not allowed in a scripted phase: a script plays fixed \
                     lengths (only `ude_adaptive`'s `recover` phases take a random length)",
                ));
            }
            let ticks = p.ticks(cx)?;
            out.push((cx.action(&p.action)?, ticks));
        }
        Ok(Self::new(&out, raw.repeat.unwrap_or(true)))
    }

    fn start<'s>(&'s self, _: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripted_phases_repeat_or_hold() {
        let s = Scripted::new(&[(2, 2), (0, 1)], true);
        let got: Vec<usize> = (0..6).map(|t| s.action(t)).collect();
        assert_eq!(got, [2, 2, 0, 2, 2, 0]);
        let s = Scripted::new(&[(2, 2), (0, 1)], false);
        let got: Vec<usize> = (0..6).map(|t| s.action(t)).collect();
        assert_eq!(got, [2, 2, 0, 0, 0, 0]);
    }
}
