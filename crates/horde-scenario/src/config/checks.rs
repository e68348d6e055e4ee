//! `[checks]`: what a run must show to pass, judged on its last checkpoint, and the checks around
//! an event (a monitor that jumps and falls again, an action chosen more often).

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::super::monitors::{
    ActionEventCheck, MonitorEventCheck, MonitorKind, MonitorOf, WhileAboveCheck,
};
use super::{DemonSpec, RecordSpec, ScheduledEvent};
use super::{Result2, Validator};
use crate::policies::BehaviourSpec;
use horde_robot::ActionSet;

/// `[checks]`, resolved: each is judged on the last checkpoint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Checks {
    pub median_nmse_at_most: Option<f64>,
    pub mean_nmse_at_most: Option<f64>,
    pub diverged_at_most: Option<usize>,
    pub ticks_per_second_at_least: Option<f64>,
    /// `[control_test]`: at least this many greedy-policy episodes reach the goal.
    pub control_successes_at_least: Option<usize>,
    /// `[control_test]`: at most this many behaviour episodes reach the goal.
    pub behaviour_successes_at_most: Option<usize>,
    /// `[checks.monitor_event]`: a monitor falls, jumps at an event and falls again.
    pub monitor_event: Option<MonitorEventCheck>,
    /// `[checks.action_after_event]`: an action is chosen more often after an event.
    pub action_after_event: Option<ActionEventCheck>,
}

impl Validator<'_> {
    /// `[checks]`, with the checks around an event resolved against the events, `[record]`, the
    /// demons, the actions and the behaviour.
    pub(super) fn checks(
        &self,
        raw: &RawChecks,
        events: &[ScheduledEvent],
        record: &RecordSpec,
        demons: &[DemonSpec],
        actions: &ActionSet,
        behaviour: &BehaviourSpec,
    ) -> Result2<Checks> {
        let non_negative = |key: &str, v: &Option<Spanned<f64>>| -> Result2<Option<f64>> {
            match v {
                None => Ok(None),
                Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => Ok(Some(*v.get_ref())),
                Some(v) => Err(self.err(
                    v.span(),
                    Problem::not_allowed(key, v.get_ref(), "it must be finite and ≥ 0"),
                )),
            }
        };
        let count = |key: &str, v: &Option<Spanned<i64>>| -> Result2<Option<usize>> {
            match v {
                None => Ok(None),
                Some(v) => usize::try_from(*v.get_ref()).map(Some).map_err(|_| {
                    self.err(
                        v.span(),
                        Problem::not_allowed(key, v.get_ref(), "it must be ≥ 0"),
                    )
                }),
            }
        };
        Ok(Checks {
            median_nmse_at_most: non_negative("median_nmse_at_most", &raw.median_nmse_at_most)?,
            mean_nmse_at_most: non_negative("mean_nmse_at_most", &raw.mean_nmse_at_most)?,
            ticks_per_second_at_least: non_negative(
                "ticks_per_second_at_least",
                &raw.ticks_per_second_at_least,
            )?,
            diverged_at_most: count("diverged_at_most", &raw.diverged_at_most)?,
            control_successes_at_least: count(
                "control_successes_at_least",
                &raw.control_successes_at_least,
            )?,
            behaviour_successes_at_most: count(
                "behaviour_successes_at_most",
                &raw.behaviour_successes_at_most,
            )?,
            monitor_event: raw
                .monitor_event
                .as_ref()
                .map(|m| self.monitor_event(m, events, record, demons))
                .transpose()?,
            action_after_event: raw
                .action_after_event
                .as_ref()
                .map(|a| self.action_after_event(a, events, demons, actions, behaviour))
                .transpose()?,
        })
    }

    /// The scheduled event a check names (`event = "…"`, default the first event), and its name.
    pub(super) fn checked_event(
        &self,
        name: Option<&Spanned<String>>,
        table: Range<usize>,
        events: &[ScheduledEvent],
    ) -> Result2<(String, u64)> {
        let found = events
            .iter()
            .find(|e| name.is_none_or(|n| super::monitors::event_name(&e.kind) == n.get_ref()));
        match (found, name) {
            (Some(e), _) => Ok((super::monitors::event_name(&e.kind).to_owned(), e.tick)),
            (None, Some(n)) => Err(self.err(
                n.span(),
                format!(
                    "the scenario schedules no `{}` event: add one in `[[events]]`",
                    n.get_ref()
                ),
            )),
            (None, None) => Err(self.err(
                table,
                "this check compares the run before and after an event, and the scenario \
                 schedules none: add one in `[[events]]`",
            )),
        }
    }

    pub(super) fn window(&self, v: &Spanned<i64>) -> Result2<u64> {
        u64::try_from(*v.get_ref())
            .ok()
            .filter(|&w| w >= 1)
            .ok_or_else(|| {
                self.err(
                    v.span(),
                    Problem::not_allowed("window", v.get_ref(), "it is at least 1 tick"),
                )
            })
    }

    /// `[checks.monitor_event]`, once the events, the demons and `[record]` are known.
    fn monitor_event(
        &self,
        m: &Spanned<RawMonitorEvent>,
        events: &[ScheduledEvent],
        record: &RecordSpec,
        demons: &[DemonSpec],
    ) -> Result2<MonitorEventCheck> {
        let c = m.get_ref();
        if record.monitors.is_none() {
            return Err(self.err(
                m.span(),
                "`[checks.monitor_event]` judges the recorded monitors: it needs \
                 `[record] monitors_every = N`",
            ));
        }
        let monitor = match c.monitor.get_ref().as_str() {
            "rupee" => MonitorKind::Rupee,
            "ude" => MonitorKind::Ude,
            other => {
                return Err(self.err(
                    c.monitor.span(),
                    format!("unknown monitor `{other}`: allowed: `rupee`, `ude`"),
                ));
            }
        };
        let monitored = |d: &DemonSpec| match monitor {
            MonitorKind::Rupee => d.rupee || d.rupee_scalar,
            MonitorKind::Ude => d.ude,
        };
        if !demons.iter().any(monitored) {
            return Err(self.err(
                c.monitor.span(),
                format!(
                    "no demon is monitored by `{}`: set `{} = true` on demons or generators",
                    monitor.name(),
                    monitor.name()
                ),
            ));
        }
        let (of, of_name) = match &c.of {
            None => (MonitorOf::Median, "median".to_owned()),
            Some(v) => match v.get_ref().as_str() {
                "median" => (MonitorOf::Median, "median".to_owned()),
                "mean" => (MonitorOf::Mean, "mean".to_owned()),
                name => match demons.iter().position(|d| d.name == name) {
                    Some(k) if monitored(&demons[k]) => (MonitorOf::Demon(k), name.to_owned()),
                    _ => {
                        return Err(self.err(
                            v.span(),
                            Problem::not_allowed(
                                "of",
                                format!("`{name}`"),
                                format!(
                                    "`median`, `mean`, or the \
                                 name of a demon with `{} = true`",
                                    monitor.name()
                                ),
                            ),
                        ));
                    }
                },
            },
        };
        let (event, event_tick) = self.checked_event(c.event.as_ref(), m.span(), events)?;
        let fraction = |v: &Spanned<f64>| -> Result2<f64> {
            let x = *v.get_ref();
            if x > 0.0 && x < 1.0 {
                Ok(x)
            } else {
                Err(self.err(
                    v.span(),
                    Problem::not_allowed("falls_by_at_least", x, "it lies in (0, 1)"),
                ))
            }
        };
        let factor = |v: &Spanned<f64>| -> Result2<f64> {
            let x = *v.get_ref();
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err(self.err(
                    v.span(),
                    Problem::not_allowed("jumps_by_at_least", x, "it must be finite and > 0"),
                ))
            }
        };
        if c.falls_by_at_least.is_none() && c.jumps_by_at_least.is_none() {
            return Err(self.err(
                m.span(),
                "`[checks.monitor_event]` checks nothing: give `falls_by_at_least` and/or \
                 `jumps_by_at_least`",
            ));
        }
        Ok(MonitorEventCheck {
            monitor,
            of,
            of_name,
            event,
            event_tick,
            window: self.window(&c.window)?,
            falls_by_at_least: c.falls_by_at_least.as_ref().map(fraction).transpose()?,
            jumps_by_at_least: c.jumps_by_at_least.as_ref().map(factor).transpose()?,
        })
    }

    /// `[checks.action_after_event]`, once the events, the demons, the actions and the
    /// behaviour are known.
    fn action_after_event(
        &self,
        a: &Spanned<RawActionEvent>,
        events: &[ScheduledEvent],
        demons: &[DemonSpec],
        actions: &ActionSet,
        behaviour: &BehaviourSpec,
    ) -> Result2<ActionEventCheck> {
        let c = a.get_ref();
        let (event, event_tick) = self.checked_event(c.event.as_ref(), a.span(), events)?;
        let ratio_at_least = match &c.ratio_at_least {
            None => None,
            Some(v) if v.get_ref().is_finite() && *v.get_ref() > 0.0 => Some(*v.get_ref()),
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    Problem::not_allowed(
                        "ratio_at_least",
                        v.get_ref(),
                        "it must be finite and > 0",
                    ),
                ));
            }
        };
        let while_above = self.while_above(c, a.span(), behaviour, demons)?;
        if ratio_at_least.is_none() && while_above.is_none() {
            return Err(self.err(
                a.span(),
                "`[checks.action_after_event]` checks nothing: give `ratio_at_least` and/or \
                 `while_ude_of` with `run_at_least`",
            ));
        }
        Ok(ActionEventCheck {
            action: self.action(&c.action, actions)?,
            action_name: c.action.get_ref().clone(),
            event,
            event_tick,
            window: self.window(&c.window)?,
            window_before: match &c.window_before {
                Some(w) => self.window(w)?,
                None => self.window(&c.window)?,
            },
            ratio_at_least,
            while_above,
        })
    }

    /// `[checks.action_after_event]`'s `while_ude_of`, `above` and `run_at_least`: all three or
    /// none (`above` defaults to the `ude_adaptive` behaviour's threshold).
    pub(super) fn while_above(
        &self,
        c: &RawActionEvent,
        span: Range<usize>,
        behaviour: &BehaviourSpec,
        demons: &[DemonSpec],
    ) -> Result2<Option<WhileAboveCheck>> {
        let Some(of) = &c.while_ude_of else {
            if let Some(v) = c
                .above
                .as_ref()
                .map(Spanned::span)
                .or_else(|| c.run_at_least.as_ref().map(Spanned::span))
            {
                return Err(self.err(
                    v,
                    "`above` and `run_at_least` need `while_ude_of = \"DEMON\"`",
                ));
            }
            return Ok(None);
        };
        let name = of.get_ref();
        let demon = match demons.iter().position(|d| &d.name == name) {
            Some(k) if demons[k].ude => k,
            _ => {
                return Err(self.err(
                    of.span(),
                    Problem::not_allowed(
                        "while_ude_of",
                        format!("`{name}`"),
                        "the name of a demon with \
                         `ude = true`",
                    ),
                ));
            }
        };
        let above = match &c.above {
            Some(v) if v.get_ref().is_finite() && *v.get_ref() >= 0.0 => *v.get_ref(),
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    Problem::not_allowed("above", v.get_ref(), "a UDE level, finite and ≥ 0"),
                ));
            }
            None => match behaviour {
                BehaviourSpec::UdeAdaptive(a) => a.threshold,
                _ => {
                    return Err(self.err(
                        of.span(),
                        "`while_ude_of` needs `above = LEVEL` (or a `ude_adaptive` behaviour, \
                         whose `threshold` it takes)",
                    ));
                }
            },
        };
        let run_at_least = match &c.run_at_least {
            Some(v) if *v.get_ref() >= 1 => *v.get_ref() as u64,
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    Problem::not_allowed("run_at_least", v.get_ref(), "it is at least 1 tick"),
                ));
            }
            None => {
                return Err(self.err(span, "`while_ude_of` needs `run_at_least = TICKS`"));
            }
        };
        Ok(Some(WhileAboveCheck {
            demon,
            demon_name: name.clone(),
            above,
            run_at_least,
        }))
    }
}

/// `[checks]`, judged at the end of the run (the last checkpoint).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawChecks {
    pub median_nmse_at_most: Option<Spanned<f64>>,
    pub mean_nmse_at_most: Option<Spanned<f64>>,
    pub diverged_at_most: Option<Spanned<i64>>,
    pub ticks_per_second_at_least: Option<Spanned<f64>>,
    /// `[control_test]`: episodes of the greedy policy that reach the goal.
    pub control_successes_at_least: Option<Spanned<i64>>,
    /// `[control_test]`: episodes of the behaviour that reach the goal.
    pub behaviour_successes_at_most: Option<Spanned<i64>>,
    /// `[[measures]]`: `"MEASURE.FIELD" = limit`, the number at least the limit.
    pub measure_at_least: Option<std::collections::BTreeMap<String, Spanned<f64>>>,
    /// `[[measures]]`: `"MEASURE.FIELD" = limit`, the number at most the limit.
    pub measure_at_most: Option<std::collections::BTreeMap<String, Spanned<f64>>>,
    /// A monitor (RUPEE or UDE) falls, jumps at an event and falls again.
    pub monitor_event: Option<Spanned<RawMonitorEvent>>,
    /// An action is chosen more often just after an event than just before it.
    pub action_after_event: Option<Spanned<RawActionEvent>>,
}

/// `[checks.monitor_event]`: how a recorded monitor behaves around an event (thesis §8.4.3:
/// RUPEE falls, jumps when the weights are negated, and falls again).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMonitorEvent {
    /// `rupee` or `ude`.
    pub monitor: Spanned<String>,
    /// `median` (default) or `mean` over the monitored demons, or one demon's name.
    pub of: Option<Spanned<String>>,
    /// The first event of this kind (default: the first event of the scenario).
    pub event: Option<Spanned<String>>,
    /// Ticks compared on each side of the event.
    pub window: Spanned<i64>,
    /// The level before the event is at most `1 − f` of the peak before it, and the level at
    /// the end at most `1 − f` of the peak after it.
    pub falls_by_at_least: Option<Spanned<f64>>,
    /// The peak just after the event is at least `k` times the level just before it.
    pub jumps_by_at_least: Option<Spanned<f64>>,
}

/// `[checks.action_after_event]`: the fraction of ticks choosing `action` in the `window`
/// ticks after the event against the `window_before` ticks before it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawActionEvent {
    pub action: Spanned<String>,
    /// The first event of this kind (default: the first event of the scenario).
    pub event: Option<Spanned<String>>,
    pub window: Spanned<i64>,
    /// Ticks before the event compared (default `window`).
    pub window_before: Option<Spanned<i64>>,
    /// The fraction after is at least `k` times the fraction before.
    pub ratio_at_least: Option<Spanned<f64>>,
    /// A demon monitored by UDE: the unbroken run of the action during which its UDE first
    /// reaches `above` at or after the event lasts at least `run_at_least` ticks and ends with
    /// the UDE below `above` again (thesis §9.2: the adaptive behaviour rotates until the
    /// rotation demon's UDE subsides).
    pub while_ude_of: Option<Spanned<String>>,
    /// The UDE level (default: the `ude_adaptive` behaviour's `threshold`).
    pub above: Option<Spanned<f64>>,
    pub run_at_least: Option<Spanned<i64>>,
}
