//! `kind = "random"`: a uniformly random action among `actions`, except that with probability
//! `persistence` the previous action is repeated (thesis §8.4.1 uses 0.5).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use serde::Deserialize;
use toml::Spanned;

use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext, probability_or};
use crate::config::Scenario;
use crate::error::ScenarioError;
use horde_core::HordeError;

/// A random behaviour with persistence.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomWithPersistence {
    actions: Vec<usize>,
    persistence: f64,
    previous: Option<usize>,
}

impl RandomWithPersistence {
    pub fn new(actions: Vec<usize>, persistence: f64) -> Self {
        Self {
            actions,
            persistence,
            previous: None,
        }
    }

    /// The next action and its probability.
    pub fn next(&mut self, rng: &mut ChaCha8Rng) -> (usize, f64) {
        let chosen = random_with_persistence(&self.actions, self.persistence, self.previous, rng);
        self.previous = Some(chosen.0);
        chosen
    }
}

impl Policy for RandomWithPersistence {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        Ok(Choice::learned(self.next(cx.rng)))
    }
}

/// `[behaviour]` of kind `random`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRandom {
    /// The probability of repeating the previous action (default 0).
    persistence: Option<Spanned<f64>>,
    /// The actions drawn from (default: all).
    actions: Option<Vec<Spanned<String>>>,
}

impl Behaviour for RandomWithPersistence {
    const KIND: &'static str = "random";
    const KEYS: &'static [&'static str] = &["persistence", "actions"];
    type Raw = RawRandom;

    fn validate(raw: RawRandom, cx: &BehaviourContext<'_>) -> Result<Self, ScenarioError> {
        let (actions, persistence) = random_part(cx, &raw.actions, &raw.persistence)?;
        Ok(Self::new(actions, persistence))
    }

    fn start<'s>(&'s self, _: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(Self::new(self.actions.clone(), self.persistence))
    }
}

/// The actions (default: all of the robot's) and the persistence (default 0) of a random
/// behaviour, which `excursions` also has.
pub(crate) fn random_part(
    cx: &BehaviourContext<'_>,
    actions: &Option<Vec<Spanned<String>>>,
    persistence: &Option<Spanned<f64>>,
) -> Result<(Vec<usize>, f64), ScenarioError> {
    let persistence = probability_or(cx, "persistence", persistence, 0.0, true)?;
    let list = match actions {
        Some(list) => list
            .iter()
            .map(|a| cx.action(a))
            .collect::<Result<Vec<_>, _>>()?,
        None => (0..cx.actions.len()).collect(),
    };
    if list.is_empty() {
        return Err(cx.err(
            cx.table_span.clone(),
            format!("behaviour `{}` needs at least one action", cx.kind),
        ));
    }
    Ok((list, persistence))
}

/// A uniformly random one of `actions`, except that with probability `persistence` the
/// `previous` action is repeated (when it is one of them), and the probability of the action
/// picked.
fn random_with_persistence(
    actions: &[usize],
    persistence: f64,
    previous: Option<usize>,
    rng: &mut ChaCha8Rng,
) -> (usize, f64) {
    let k = actions.len() as f64;
    let repeat = previous
        .filter(|p| actions.contains(p))
        .filter(|_| rng.random::<f64>() < persistence);
    let a = repeat.unwrap_or_else(|| actions[rng.random_range(0..actions.len())]);
    // An action listed more than once is drawn as often as it is listed.
    let copies = actions.iter().filter(|&&b| b == a).count() as f64;
    let fresh = (1.0 - persistence) * copies / k;
    let mu = match previous.filter(|p| actions.contains(p)) {
        Some(p) if p == a => persistence + fresh,
        Some(_) => fresh,
        None => copies / k,
    };
    (a, mu)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{choose, rng};
    use super::*;

    #[test]
    fn random_with_persistence_reports_its_probabilities() {
        let mut b = RandomWithPersistence::new(vec![0, 1, 2], 0.5);
        let mut rng = rng(1);
        let (first, mu) = choose(&mut b, 0, vec![], &mut rng);
        assert!(first < 3);
        assert_eq!(mu, 1.0 / 3.0);
        let mut previous = first;
        let mut repeats = 0;
        for t in 1..3000 {
            let (a, mu) = choose(&mut b, t, vec![], &mut rng);
            if a == previous {
                repeats += 1;
                assert!((mu - (0.5 + 0.5 / 3.0)).abs() < 1e-12);
            } else {
                assert!((mu - 0.5 / 3.0).abs() < 1e-12);
            }
            previous = a;
        }
        // P(repeat) = 0.5 + 0.5/3 = 2/3.
        let rate = repeats as f64 / 2999.0;
        assert!((rate - 2.0 / 3.0).abs() < 0.03, "{rate}");
    }

    #[test]
    fn an_action_listed_twice_is_drawn_and_reported_twice_as_often() {
        let mut b = RandomWithPersistence::new(vec![0, 0, 1], 0.5);
        let mut rng = rng(3);
        let (a, mu) = choose(&mut b, 0, vec![], &mut rng);
        assert_eq!(mu, if a == 0 { 2.0 / 3.0 } else { 1.0 / 3.0 });
        let mut previous = a;
        for t in 1..200 {
            let (a, mu) = choose(&mut b, t, vec![], &mut rng);
            let fresh = 0.5 * if a == 0 { 2.0 } else { 1.0 } / 3.0;
            let expected = if a == previous { 0.5 + fresh } else { fresh };
            assert!((mu - expected).abs() < 1e-12, "tick {t}: μ = {mu}");
            previous = a;
        }
    }
}
