//! `[behaviour]`: the policy that drives the robot. This file only dispatches: the keys of each
//! `kind` and their validation live with its policy, in [`crate::policies`], and reach the
//! scenario's names (channels, actions, demons) through a [`BehaviourContext`].

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::kinds;
use super::robot::RawRobot;
use super::{DemonSpec, Result2, Validator};
use crate::error::{Problem, ScenarioError};
use crate::policies::{BEHAVIOUR_KINDS, Behaviour, BehaviourSpec, FromLog};
use horde_robot::{ActionSet, Legend};

impl Validator<'_> {
    /// The behaviour of `raw`, validated once the robot and the demons are known. A replay
    /// robot's behaviour is its log's (`kind = "recorded"`, or no `[behaviour]` at all).
    pub(super) fn behaviour(
        &self,
        raw: Option<&Spanned<RawBehaviour>>,
        names: (&Legend, &ActionSet, &[DemonSpec]),
        is_replay: bool,
        robot: &Spanned<RawRobot>,
    ) -> Result2<BehaviourSpec> {
        let Some(raw) = raw else {
            return if is_replay {
                Ok(BehaviourSpec::Recorded(FromLog))
            } else {
                Err(self.err(
                    robot.span(),
                    format!(
                        "a simulated robot needs a `[behaviour]`: kind = {}",
                        BEHAVIOUR_KINDS.allowed()
                    ),
                ))
            };
        };
        let tag = &raw.get_ref().kind;
        let kind = BEHAVIOUR_KINDS
            .get(tag.get_ref())
            .map_err(|p| self.err(tag.span(), p))?;
        self.check_kind_keys(&BEHAVIOUR_KINDS, kind, ("behaviour", None))?;
        if is_replay && kind.name != FromLog::KIND {
            return Err(self.err(
                tag.span(),
                format!(
                    "behaviour `{}` cannot drive a replay robot, whose actions are those of its \
                     log: use `kind = \"recorded\"` or leave `[behaviour]` out",
                    kind.name
                ),
            ));
        }
        let (legend, actions, demons) = names;
        let cx = BehaviourContext {
            validator: self,
            kind: kind.name,
            kind_span: tag.span(),
            table_span: raw.span(),
            legend,
            actions,
            demons,
            is_replay,
        };
        BehaviourSpec::validate(&cx)
    }

    /// `[behaviour]` as written, without its `kind`, for the kind's own raw keys.
    fn behaviour_table(&self) -> Spanned<DeTable<'_>> {
        match kinds::value_of(self.doc, "behaviour") {
            Some(v) => match v.get_ref() {
                DeValue::Table(t) => {
                    let keys = t.iter().filter(|(k, _)| k.get_ref() != "kind");
                    let t: DeTable<'_> = keys.map(|(k, v)| (k.clone(), v.clone())).collect();
                    Spanned::new(v.span(), t)
                }
                _ => Spanned::new(v.span(), DeTable::new()),
            },
            None => Spanned::new(0..0, DeTable::new()),
        }
    }
}

/// What a behaviour kind sees while it validates its keys: the robot's channels and actions, the
/// scenario's demons, and where to point its messages.
pub(crate) struct BehaviourContext<'a> {
    validator: &'a Validator<'a>,
    /// The kind being validated.
    pub kind: &'static str,
    /// `kind = "…"`, where messages about the behaviour as a whole point.
    pub kind_span: Range<usize>,
    /// The whole `[behaviour]` table.
    pub table_span: Range<usize>,
    pub legend: &'a Legend,
    pub actions: &'a ActionSet,
    pub demons: &'a [DemonSpec],
    pub is_replay: bool,
}

impl BehaviourContext<'_> {
    /// Reads `[behaviour]` as kind `B`'s raw keys and validates them.
    pub fn read<B: Behaviour>(&self) -> Result<B, ScenarioError> {
        let table = self.validator.behaviour_table();
        let raw = B::Raw::deserialize(toml::de::Deserializer::from(table)).map_err(|e| {
            self.err(
                e.span().unwrap_or(self.table_span.clone()),
                Problem::from_toml(e.message()),
            )
        })?;
        B::validate(raw, self)
    }

    pub fn err(&self, span: Range<usize>, problem: impl Into<Problem>) -> ScenarioError {
        self.validator.err(span, problem)
    }

    /// "behaviour `KIND` needs `KEY`", at the kind.
    pub fn missing(&self, key: &str) -> ScenarioError {
        self.err(
            self.kind_span.clone(),
            format!("behaviour `{}` needs `{key}`", self.kind),
        )
    }

    /// Action `name`'s index.
    pub fn action(&self, name: &Spanned<String>) -> Result<usize, ScenarioError> {
        self.validator.action(name, self.actions)
    }

    /// Channel `name`'s index.
    pub fn channel(&self, name: &Spanned<String>) -> Result<usize, ScenarioError> {
        self.validator.channel(name, self.legend)
    }

    /// A probability in [0, 1] (in [0, 1) with `strict_upper`).
    pub fn probability(
        &self,
        key: &str,
        v: &Spanned<f64>,
        strict_upper: bool,
    ) -> Result<f64, ScenarioError> {
        self.validator.probability(key, v, strict_upper)
    }

    /// Control demon `name`'s index (a demon learned by Greedy-GQ(λ)).
    pub fn control_demon(&self, name: &Spanned<String>) -> Result<usize, ScenarioError> {
        self.validator.control_demon(name, self.demons)
    }
}

/// `[behaviour]` as the scenario reads it: the kind alone; the kind reads the other keys itself
/// ([`BehaviourContext::read`]).
#[derive(Debug, Deserialize)]
pub(super) struct RawBehaviour {
    pub kind: Spanned<String>,
}
