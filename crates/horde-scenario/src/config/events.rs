//! `[[events]]`: scripted changes at given ticks (negated weights, and in simulation the lamp, a
//! load, the floor, the battery).

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::kinds::{Kind, Kinds};
use super::{Result2, Validator};

/// A scripted change of the simulated world (it crosses the robot seam).
pub use horde_robot::WorldEvent;

/// What happens at a scheduled tick.
#[derive(Clone, Debug, PartialEq)]
pub enum EventKind {
    /// Negates every demon's weights (thesis §8.4.3: RUPEE should jump and fall again).
    NegateWeights,
    World(WorldEvent),
}

/// An event, at the start of tick `tick` (before its action is chosen).
#[derive(Clone, Debug, PartialEq)]
pub struct ScheduledEvent {
    pub tick: u64,
    pub kind: EventKind,
}

impl Validator<'_> {
    pub(super) fn events(
        &self,
        raw: &[Spanned<RawEvent>],
        period: f64,
        ticks: u64,
        is_replay: bool,
    ) -> Result2<Vec<ScheduledEvent>> {
        let mut out = Vec::with_capacity(raw.len());
        for (index, e) in raw.iter().enumerate() {
            let ev = e.get_ref();
            let tick = match (&ev.tick, &ev.seconds) {
                (Some(t), None) => u64::try_from(*t.get_ref()).map_err(|_| {
                    self.err(
                        t.span(),
                        Problem::not_allowed("tick", t.get_ref(), "it must be ≥ 0"),
                    )
                })?,
                (None, Some(s)) => {
                    let v = *s.get_ref();
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(self.err(
                            s.span(),
                            Problem::not_allowed("seconds", v, "it must be ≥ 0"),
                        ));
                    }
                    (v / period).round() as u64
                }
                _ => {
                    return Err(self.err(
                        e.span(),
                        "an event needs exactly one of `tick = N` and `seconds = S`",
                    ));
                }
            };
            if tick >= ticks {
                return Err(self.err(
                    ev.tick.as_ref().map_or_else(|| e.span(), Spanned::span),
                    format!("the event at tick {tick} is past the end of the run ({ticks} ticks)"),
                ));
            }
            let name = ev.event.get_ref().as_str();
            let world = self.world_event(ev, index)?;
            if world.is_some() && is_replay && self.overrides.replay_log.is_none() {
                return Err(self.err(
                    ev.event.span(),
                    format!(
                        "event `{name}` changes the simulated world, so it needs a simulated robot \
                         (`kind = \"critterbot\"` or `\"create\"`); a replay can only \
                         `negate_weights`"
                    ),
                ));
            }
            out.push(ScheduledEvent {
                tick,
                kind: world.map_or(EventKind::NegateWeights, EventKind::World),
            });
        }
        out.sort_by_key(|e| e.tick);
        Ok(out)
    }
}

/// The events of `[[events]]`, by `event = "…"`, and the keys each takes.
pub(super) const EVENT_KINDS: Kinds = Kinds {
    table: "event",
    what: "event",
    tag: "event",
    kinds: &[
        Kind {
            name: "negate_weights",
            about: "every demon's weights, negated",
            keys: &[],
        },
        Kind {
            name: "lamp_off",
            about: "in simulation",
            keys: &[],
        },
        Kind {
            name: "lamp_on",
            about: "in simulation",
            keys: &[],
        },
        Kind {
            name: "add_load",
            about: "in simulation",
            keys: &[],
        },
        Kind {
            name: "remove_load",
            about: "in simulation",
            keys: &[],
        },
        Kind {
            name: "change_floor",
            about: "in simulation, to `floor`",
            keys: &["floor"],
        },
        Kind {
            name: "replace_battery",
            about: "in simulation",
            keys: &[],
        },
    ],
};

/// The floors `change_floor` may change to.
const FLOORS: [&str; 3] = ["wood", "carpet", "lifted"];

impl Validator<'_> {
    /// What the `index`-th event does to the simulated world (`None`: it negates the weights).
    fn world_event(&self, ev: &RawEvent, index: usize) -> Result2<Option<WorldEvent>> {
        let kind = EVENT_KINDS
            .get(ev.event.get_ref())
            .map_err(|p| self.err(ev.event.span(), p))?;
        self.check_kind_keys(&EVENT_KINDS, kind, ("events", Some(index)))?;
        Ok(match kind.name {
            "negate_weights" => None,
            "lamp_off" => Some(WorldEvent::LampOff),
            "lamp_on" => Some(WorldEvent::LampOn),
            "add_load" => Some(WorldEvent::AddLoad),
            "remove_load" => Some(WorldEvent::RemoveLoad),
            "replace_battery" => Some(WorldEvent::ReplaceBattery),
            "change_floor" => {
                let floor = ev.floor.as_ref().ok_or_else(|| {
                    self.err(
                        ev.event.span(),
                        format!(
                            "`change_floor` needs `floor = \"{}\"`",
                            FLOORS.join("\"`, `\"")
                        ),
                    )
                })?;
                if !FLOORS.contains(&floor.get_ref().as_str()) {
                    return Err(self.err(
                        floor.span(),
                        Problem::UnknownName {
                            what: "floor",
                            name: floor.get_ref().clone(),
                            allowed: "allowed: `wood`, `carpet`, `lifted` (the robot held up in \
                                      the air)"
                                .to_owned(),
                        },
                    ));
                }
                Some(WorldEvent::ChangeFloor(floor.get_ref().clone()))
            }
            _ => unreachable!("the events are those of EVENT_KINDS"),
        })
    }
}

/// One `[[events]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEvent {
    pub tick: Option<Spanned<i64>>,
    pub seconds: Option<Spanned<f64>>,
    /// `negate_weights`, `lamp_off`, `lamp_on`, `add_load`, `remove_load`, `change_floor`.
    pub event: Spanned<String>,
    /// `change_floor`: the new floor.
    pub floor: Option<Spanned<String>>,
}
