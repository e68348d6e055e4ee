//! `kind = "ude_adaptive"`: thesis §9.2's adaptive behaviour (Algorithm 2), the target policy of
//! the demon with the largest UDE when it is large enough (see [`crate::UdeAdaptive`]
//! for the rule and its state machine).

use serde::Deserialize;
use toml::Spanned;

use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext, RawPhase};
use crate::adaptive::AdaptiveState;
pub use crate::adaptive::UdeAdaptive;
use crate::config::Scenario;
use crate::error::ScenarioError;
use horde_core::{DemonId, HordeError, TargetPolicy};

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

/// `[behaviour]` of kind `ude_adaptive`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawUdeAdaptive {
    /// The demons whose target policies it follows (thesis §9.2, Algorithm 2).
    demons: Option<Vec<Spanned<String>>>,
    /// Follow the demon with the largest UDE when it is at least this (default 0.2).
    threshold: Option<Spanned<f64>>,
    /// How many consecutive steps one target policy is followed (default 120).
    steps: Option<Spanned<i64>>,
    /// For this many ticks first, the non-reactive behaviour (no UDE; default 0).
    non_reactive_ticks: Option<Spanned<i64>>,
    /// The bump channels: a reading ≥ 1 on any interrupts the policy followed.
    bump: Option<Vec<Spanned<String>>>,
    /// The sequence after a bump (stop, reverse, turn away).
    recover: Option<Vec<Spanned<RawPhase>>>,
}

impl Behaviour for UdeAdaptive {
    const KIND: &'static str = "ude_adaptive";
    const KEYS: &'static [&'static str] = &[
        "demons",
        "threshold",
        "steps",
        "non_reactive_ticks",
        "bump",
        "recover",
    ];
    type Raw = RawUdeAdaptive;

    fn validate(raw: RawUdeAdaptive, cx: &BehaviourContext<'_>) -> Result<Self, ScenarioError> {
        let names = raw.demons.as_deref().unwrap_or_default();
        if names.is_empty() {
            return Err(cx.err(
                cx.kind_span.clone(),
                "behaviour `ude_adaptive` needs `demons = [\"…\", …]`: the demons whose target \
                 policies it follows",
            ));
        }
        let threshold = match &raw.threshold {
            None => 0.2,
            Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => *v.get_ref(),
            Some(v) => {
                return Err(cx.err(
                    v.span(),
                    format!(
                        "`threshold` = {} is not allowed: a UDE level, finite and ≥ 0",
                        v.get_ref()
                    ),
                ));
            }
        };
        let bump = raw
            .bump
            .iter()
            .flatten()
            .map(|c| cx.channel(c))
            .collect::<Result<Vec<_>, _>>()?;
        let recover = raw
            .recover
            .iter()
            .flatten()
            .map(|p| recovery_phase(cx, p.get_ref()))
            .collect::<Result<Vec<_>, _>>()?;
        let (demons, actions) = followed_demons(cx, names)?;
        Ok(Self {
            demons,
            actions,
            threshold,
            steps: ticks(cx, "steps", &raw.steps, 120, 1)?,
            non_reactive_ticks: ticks(cx, "non_reactive_ticks", &raw.non_reactive_ticks, 0, 0)?,
            bump,
            recover,
        })
    }

    fn start<'s>(&'s self, _: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(UdeAdaptivePolicy::new(self.clone()))
    }
}

/// A count of ticks, at least `min`, or `default`.
fn ticks(
    cx: &BehaviourContext<'_>,
    key: &str,
    v: &Option<Spanned<i64>>,
    default: u64,
    min: i64,
) -> Result<u64, ScenarioError> {
    match v {
        None => Ok(default),
        Some(v) if *v.get_ref() >= min => Ok(*v.get_ref() as u64),
        Some(v) => Err(cx.err(
            v.span(),
            format!(
                "`{key}` = {} is not allowed: it must be ≥ {min} ticks",
                v.get_ref()
            ),
        )),
    }
}

/// A phase of `recover`: `(action, min ticks, max ticks)`.
fn recovery_phase(
    cx: &BehaviourContext<'_>,
    p: &RawPhase,
) -> Result<(usize, u64, u64), ScenarioError> {
    let n = p.ticks(cx)?;
    let n_max = match &p.ticks_max {
        None => n,
        Some(m) if *m.get_ref() >= n as i64 => *m.get_ref() as u64,
        Some(m) => {
            return Err(cx.err(
                m.span(),
                format!(
                    "`ticks_max` = {} is not allowed: it must be ≥ `ticks` = {n}",
                    m.get_ref()
                ),
            ));
        }
    };
    Ok((cx.action(&p.action)?, n, n_max))
}

/// The demons followed and the action of each one's target policy: each must exist, have a
/// constant target policy, and be monitored by UDE.
fn followed_demons(
    cx: &BehaviourContext<'_>,
    names: &[Spanned<String>],
) -> Result<(Vec<usize>, Vec<usize>), ScenarioError> {
    let (mut demons, mut actions) = (Vec::new(), Vec::new());
    for name in names {
        let k = cx
            .demons
            .iter()
            .position(|d| &d.name == name.get_ref())
            .ok_or_else(|| {
                cx.err(
                    name.span(),
                    format!("`{}` names no demon of this scenario", name.get_ref()),
                )
            })?;
        let TargetPolicy::Constant(a) = cx.demons[k].question.policy else {
            return Err(cx.err(
                name.span(),
                format!(
                    "demon `{}` needs a constant target policy (`policy = {{ constant = \
                     \"…\" }}`): the adaptive behaviour follows it by taking its action",
                    name.get_ref()
                ),
            ));
        };
        if !cx.demons[k].ude {
            return Err(cx.err(
                name.span(),
                format!(
                    "demon `{}` is not monitored by UDE: set `ude = true` on it",
                    name.get_ref()
                ),
            ));
        }
        if demons.contains(&k) {
            return Err(cx.err(
                name.span(),
                format!("demon `{}` is named twice", name.get_ref()),
            ));
        }
        demons.push(k);
        actions.push(a);
    }
    Ok((demons, actions))
}
