//! `[behaviour]`: the policy that drives the robot.

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::super::behaviour::{BehaviourSpec, WallFollower};
use super::robot::RawRobot;
use super::{DemonSpec, RawScenario};
use super::{Result2, Validator};
use horde_core::TargetPolicy;
use horde_robot::{ActionSet, Legend};

impl Validator<'_> {
    pub(super) fn behaviour(
        &self,
        raw: Option<&Spanned<RawBehaviour>>,
        legend: &Legend,
        actions: &ActionSet,
        is_replay: bool,
        robot: &Spanned<RawRobot>,
    ) -> Result2<BehaviourSpec> {
        let Some(raw) = raw else {
            return if is_replay {
                Ok(BehaviourSpec::Recorded)
            } else {
                Err(self.err(
                    robot.span(),
                    "a simulated robot needs a `[behaviour]`: kind = `constant`, `random`, \
                     `scripted` or `wall_follower`",
                ))
            };
        };
        let b = raw.get_ref();
        let kind = b.kind.get_ref().as_str();
        let allowed: &[&str] = match kind {
            "recorded" => &[],
            "constant" => &["action"],
            "random" => &["persistence", "actions"],
            "scripted" => &["phases", "repeat"],
            "wall_follower" => &["wall_follower", "epsilon"],
            "greedy" => &["demon", "epsilon"],
            "excursions" => &["persistence", "actions", "excursions"],
            "ude_adaptive" => &[
                "demons",
                "threshold",
                "steps",
                "non_reactive_ticks",
                "bump",
                "recover",
            ],
            other => {
                return Err(self.err(
                    b.kind.span(),
                    format!(
                        "unknown behaviour kind `{other}`: allowed: `recorded`, `constant`, \
                         `random`, `scripted`, `wall_follower`, `greedy`, `excursions`, \
                         `ude_adaptive`"
                    ),
                ));
            }
        };
        let first = |v: &Option<Vec<Spanned<String>>>| {
            v.as_ref().and_then(|a| a.first()).map(Spanned::span)
        };
        let present: [(&str, Option<Range<usize>>); 15] = [
            ("demons", first(&b.demons)),
            ("threshold", b.threshold.as_ref().map(Spanned::span)),
            ("steps", b.steps.as_ref().map(Spanned::span)),
            (
                "non_reactive_ticks",
                b.non_reactive_ticks.as_ref().map(Spanned::span),
            ),
            ("bump", first(&b.bump)),
            (
                "recover",
                b.recover
                    .as_ref()
                    .and_then(|a| a.first())
                    .map(Spanned::span),
            ),
            ("action", b.action.as_ref().map(Spanned::span)),
            ("persistence", b.persistence.as_ref().map(Spanned::span)),
            (
                "actions",
                b.actions
                    .as_ref()
                    .and_then(|a| a.first())
                    .map(Spanned::span),
            ),
            (
                "phases",
                b.phases.as_ref().and_then(|a| a.first()).map(Spanned::span),
            ),
            ("repeat", b.repeat.map(|_| raw.span())),
            ("epsilon", b.epsilon.as_ref().map(Spanned::span)),
            ("wall_follower", b.wall_follower.as_ref().map(Spanned::span)),
            ("demon", b.demon.as_ref().map(Spanned::span)),
            ("excursions", b.excursions.as_ref().map(Spanned::span)),
        ];
        for (key, span) in present {
            if let Some(span) = span
                && !allowed.contains(&key)
            {
                return Err(self.err(
                    span,
                    format!(
                        "`{key}` does not apply to behaviour `{kind}`, which takes {}",
                        if allowed.is_empty() {
                            "no other keys".to_owned()
                        } else {
                            allowed
                                .iter()
                                .map(|k| format!("`{k}`"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        }
                    ),
                ));
            }
        }
        if is_replay && kind != "recorded" {
            return Err(self.err(
                b.kind.span(),
                format!(
                    "behaviour `{kind}` cannot drive a replay robot, whose actions are those of its \
                     log: use `kind = \"recorded\"` or leave `[behaviour]` out"
                ),
            ));
        }
        let missing =
            |key: &str| self.err(b.kind.span(), format!("behaviour `{kind}` needs `{key}`"));
        Ok(match kind {
            "recorded" => {
                return Err(self.err(
                    b.kind.span(),
                    "behaviour `recorded` replays a log's actions: it needs `kind = \"replay\"` in \
                     `[robot]`",
                ));
            }
            "constant" => BehaviourSpec::Constant(
                self.action(b.action.as_ref().ok_or_else(|| missing("action"))?, actions)?,
            ),
            "random" | "excursions" => {
                let persistence = match &b.persistence {
                    Some(p) => self.probability("persistence", p, true)?,
                    None => 0.0,
                };
                let list = match &b.actions {
                    Some(list) => list
                        .iter()
                        .map(|a| self.action(a, actions))
                        .collect::<Result2<Vec<_>>>()?,
                    None => (0..actions.len()).collect(),
                };
                if list.is_empty() {
                    return Err(self.err(
                        raw.span(),
                        format!("behaviour `{kind}` needs at least one action"),
                    ));
                }
                if kind == "excursions" {
                    BehaviourSpec::Excursions(super::excursions::spec(
                        &self.src,
                        b.kind.span(),
                        b.excursions.as_ref(),
                        legend,
                        actions,
                        list,
                        persistence,
                    )?)
                } else {
                    BehaviourSpec::Random {
                        actions: list,
                        persistence,
                    }
                }
            }
            "scripted" => {
                let phases = b.phases.as_ref().ok_or_else(|| missing("phases"))?;
                if phases.is_empty() {
                    return Err(missing("phases"));
                }
                let mut out = Vec::with_capacity(phases.len());
                for p in phases {
                    let p = p.get_ref();
                    let ticks = *p.ticks.get_ref();
                    if let Some(m) = &p.ticks_max {
                        return Err(self.err(
                            m.span(),
                            "`ticks_max` is not allowed in a scripted phase: a script plays \
                             fixed lengths (only `ude_adaptive`'s `recover` phases take a \
                             random length)",
                        ));
                    }
                    if ticks < 1 {
                        return Err(self.err(
                            p.ticks.span(),
                            format!(
                                "`ticks` = {ticks} is not allowed: a phase lasts at least 1 tick"
                            ),
                        ));
                    }
                    out.push((self.action(&p.action, actions)?, ticks as u64));
                }
                BehaviourSpec::Scripted {
                    phases: out,
                    repeat: b.repeat.unwrap_or(true),
                }
            }
            "wall_follower" => {
                let w = b
                    .wall_follower
                    .as_ref()
                    .ok_or_else(|| missing("wall_follower"))?;
                let w = w.get_ref();
                let finite = |v: &Spanned<f64>| {
                    if v.get_ref().is_finite() {
                        Ok(*v.get_ref())
                    } else {
                        Err(self.err(v.span(), "a threshold must be a finite number"))
                    }
                };
                BehaviourSpec::WallFollower(WallFollower {
                    front: self.channel(&w.front, legend)?,
                    side: self.channel(&w.side, legend)?,
                    front_blocked: finite(&w.front_blocked)?,
                    too_close: finite(&w.too_close)?,
                    too_far: finite(&w.too_far)?,
                    forward: self.action(&w.forward, actions)?,
                    back_off: self.action(&w.back_off, actions)?,
                    toward: self.action(&w.toward, actions)?,
                    away: self.action(&w.away, actions)?,
                    epsilon: match &b.epsilon {
                        Some(e) => self.probability("epsilon", e, false)?,
                        None => 0.05,
                    },
                })
            }
            "greedy" => {
                // The demon is resolved once the demons are known (`resolve_greedy`).
                b.demon.as_ref().ok_or_else(|| missing("demon"))?;
                BehaviourSpec::Greedy {
                    demon: usize::MAX,
                    epsilon: match &b.epsilon {
                        Some(e) => self.probability("epsilon", e, false)?,
                        None => 0.0,
                    },
                }
            }
            "ude_adaptive" => BehaviourSpec::UdeAdaptive(self.ude_adaptive(raw, legend, actions)?),
            _ => unreachable!("kinds are checked above"),
        })
    }

    /// `kind = "ude_adaptive"`, but for its demons (resolved by [`Self::resolve_ude_adaptive`]
    /// once they are known).
    pub(super) fn ude_adaptive(
        &self,
        raw: &Spanned<RawBehaviour>,
        legend: &Legend,
        actions: &ActionSet,
    ) -> Result2<super::adaptive::UdeAdaptive> {
        let b = raw.get_ref();
        let demons = b.demons.as_ref().map_or(0, Vec::len);
        if demons == 0 {
            return Err(self.err(
                b.kind.span(),
                "behaviour `ude_adaptive` needs `demons = [\"…\", …]`: the demons whose target \
                 policies it follows",
            ));
        }
        let threshold = match &b.threshold {
            None => 0.2,
            Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => *v.get_ref(),
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    format!(
                        "`threshold` = {} is not allowed: a UDE level, finite and ≥ 0",
                        v.get_ref()
                    ),
                ));
            }
        };
        let ticks = |key: &str, v: &Option<Spanned<i64>>, default: u64, min: i64| -> Result2<u64> {
            match v {
                None => Ok(default),
                Some(v) if *v.get_ref() >= min => Ok(*v.get_ref() as u64),
                Some(v) => Err(self.err(
                    v.span(),
                    format!(
                        "`{key}` = {} is not allowed: it must be ≥ {min} ticks",
                        v.get_ref()
                    ),
                )),
            }
        };
        let bump = b
            .bump
            .iter()
            .flatten()
            .map(|c| self.channel(c, legend))
            .collect::<Result2<Vec<_>>>()?;
        let mut recover = Vec::new();
        for p in b.recover.iter().flatten() {
            let p = p.get_ref();
            let n = *p.ticks.get_ref();
            if n < 1 {
                return Err(self.err(
                    p.ticks.span(),
                    format!("`ticks` = {n} is not allowed: a phase lasts at least 1 tick"),
                ));
            }
            let n_max = match &p.ticks_max {
                None => n,
                Some(m) if *m.get_ref() >= n => *m.get_ref(),
                Some(m) => {
                    return Err(self.err(
                        m.span(),
                        format!(
                            "`ticks_max` = {} is not allowed: it must be ≥ `ticks` = {n}",
                            m.get_ref()
                        ),
                    ));
                }
            };
            recover.push((self.action(&p.action, actions)?, n as u64, n_max as u64));
        }
        Ok(super::adaptive::UdeAdaptive {
            demons: Vec::new(),
            actions: Vec::new(),
            threshold,
            steps: ticks("steps", &b.steps, 120, 1)?,
            non_reactive_ticks: ticks("non_reactive_ticks", &b.non_reactive_ticks, 0, 0)?,
            bump,
            recover,
        })
    }

    /// The demons of a `ude_adaptive` behaviour: each must exist, have a constant target
    /// policy, and be monitored by UDE.
    pub(super) fn resolve_ude_adaptive(
        &self,
        raw: &RawScenario,
        behaviour: &mut BehaviourSpec,
        demons: &[DemonSpec],
    ) -> Result2<()> {
        let BehaviourSpec::UdeAdaptive(spec) = behaviour else {
            return Ok(());
        };
        let names = raw
            .behaviour
            .as_ref()
            .and_then(|b| b.get_ref().demons.as_ref())
            .expect("a ude_adaptive behaviour names its demons");
        for name in names {
            let k = demons
                .iter()
                .position(|d| &d.name == name.get_ref())
                .ok_or_else(|| {
                    self.err(
                        name.span(),
                        format!("`{}` names no demon of this scenario", name.get_ref()),
                    )
                })?;
            let TargetPolicy::Constant(a) = demons[k].question.policy else {
                return Err(self.err(
                    name.span(),
                    format!(
                        "demon `{}` needs a constant target policy (`policy = {{ constant = \
                         \"…\" }}`): the adaptive behaviour follows it by taking its action",
                        name.get_ref()
                    ),
                ));
            };
            if !demons[k].ude {
                return Err(self.err(
                    name.span(),
                    format!(
                        "demon `{}` is not monitored by UDE: set `ude = true` on it",
                        name.get_ref()
                    ),
                ));
            }
            if spec.demons.contains(&k) {
                return Err(self.err(
                    name.span(),
                    format!("demon `{}` is named twice", name.get_ref()),
                ));
            }
            spec.demons.push(k);
            spec.actions.push(a);
        }
        Ok(())
    }
}

/// `[behaviour]`: `kind` picks the policy; the other keys belong to one kind or another.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBehaviour {
    pub kind: Spanned<String>,
    /// `constant`: the action.
    pub action: Option<Spanned<String>>,
    /// `random`: the probability of repeating the previous action.
    pub persistence: Option<Spanned<f64>>,
    /// `random`: the actions drawn from (default: all).
    pub actions: Option<Vec<Spanned<String>>>,
    /// `scripted`: the phases, played in order.
    pub phases: Option<Vec<Spanned<RawPhase>>>,
    /// `scripted`: start again after the last phase (default true).
    pub repeat: Option<bool>,
    /// `wall_follower`, `greedy`: the probability of a uniformly random action instead.
    pub epsilon: Option<Spanned<f64>>,
    /// `wall_follower`: the rule, over channel names given here.
    pub wall_follower: Option<Spanned<RawWallFollower>>,
    /// `greedy`: the control demon.
    pub demon: Option<Spanned<String>>,
    /// `excursions`: the tests and the recovery (`[behaviour.excursions]`).
    pub excursions: Option<Spanned<super::excursions::RawExcursions>>,
    /// `ude_adaptive`: the demons whose target policies it follows (thesis §9.2, Algorithm 2).
    pub demons: Option<Vec<Spanned<String>>>,
    /// `ude_adaptive`: follow the demon with the largest UDE when it is at least this.
    pub threshold: Option<Spanned<f64>>,
    /// `ude_adaptive`: how many consecutive steps one target policy is followed.
    pub steps: Option<Spanned<i64>>,
    /// `ude_adaptive`: for this many ticks first, the non-reactive behaviour (no UDE).
    pub non_reactive_ticks: Option<Spanned<i64>>,
    /// `ude_adaptive`: the bump channels: a reading ≥ 1 on any interrupts the policy followed.
    pub bump: Option<Vec<Spanned<String>>>,
    /// `ude_adaptive`: the sequence after a bump (stop, reverse, turn away).
    pub recover: Option<Vec<Spanned<RawPhase>>>,
}

/// One phase of a scripted behaviour.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPhase {
    pub action: Spanned<String>,
    pub ticks: Spanned<i64>,
    /// `ude_adaptive`'s `recover` only: the phase lasts a uniformly random number of ticks from
    /// `ticks` to this, drawn each time it plays (thesis §9.2: "rotating clockwise
    /// (probabilistic duration)").
    pub ticks_max: Option<Spanned<i64>>,
}

/// A wall follower written over channel names (thesis §5.3, generalised).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawWallFollower {
    /// The channel that grows as an obstacle ahead comes near.
    pub front: Spanned<String>,
    /// The channel that grows as the followed wall comes near.
    pub side: Spanned<String>,
    /// Back off when `front` reads at least this.
    pub front_blocked: Spanned<f64>,
    /// Slide away when `side` reads at least this.
    pub too_close: Spanned<f64>,
    /// Slide towards the wall when `side` reads less than this.
    pub too_far: Spanned<f64>,
    pub forward: Spanned<String>,
    pub back_off: Spanned<String>,
    pub toward: Spanned<String>,
    pub away: Spanned<String>,
}
