//! `kind = "wall_follower"`: a wall follower over channel names (thesis §5.3, written over any
//! robot's channels): back off when `front` reads at least `front_blocked`; else slide away when
//! `side` reads at least `too_close`; else slide towards the wall when `side` reads below
//! `too_far`; else go forward. With probability `epsilon` the action is uniformly random instead.
//! The simulator's own tests drive their robots with it too.

use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use toml::Spanned;

use super::probability_or;
use super::{Behaviour, BehaviourContext, Choice, Policy, PolicyContext, epsilon_greedy};
use crate::config::Scenario;
use crate::error::ScenarioError;
use horde_core::HordeError;
use horde_robot::{ActionSet, Legend, Observation};

/// A wall follower over channel names (thesis §5.3, written over any robot's channels): back
/// off when `front` reads at least `front_blocked`; else slide away when `side` reads at least
/// `too_close`; else slide towards the wall when `side` reads below `too_far`; else go forward.
/// With probability `epsilon` the action is uniformly random instead.
#[derive(Clone, Debug, PartialEq)]
pub struct WallFollower {
    pub front: usize,
    pub side: usize,
    pub front_blocked: f64,
    pub too_close: f64,
    pub too_far: f64,
    pub forward: usize,
    pub back_off: usize,
    pub toward: usize,
    pub away: usize,
    pub epsilon: f64,
}

impl WallFollower {
    /// The nexting experiment's right-hand wall follower on the Critterbot (thesis §5.3): back
    /// off (`backward`, which also turns slightly left) when the front IR distance `IRDistance0`
    /// reads above 60 counts (about 17 cm), slide left when the right-looking `IRDistance7`
    /// reads above 80 (about 15 cm from the wall), slide right when it reads below 40 (27 cm),
    /// else forward; 5 % of the actions uniformly random. Chosen by scanning: circuits of about a
    /// minute in the RLAI pen, no wall contact. `None` when the robot lacks one of the channels
    /// or actions.
    pub fn critterbot_right_hand(legend: &Legend, actions: &ActionSet) -> Option<Self> {
        // The rule reads "at least": the next float above a threshold makes it "above".
        Some(Self {
            front: legend.index_of("IRDistance0")?,
            side: legend.index_of("IRDistance7")?,
            front_blocked: 60f64.next_up(),
            too_close: 80f64.next_up(),
            too_far: 40.0,
            forward: actions.index_of("forward")?,
            back_off: actions.index_of("backward")?,
            toward: actions.index_of("slide_right")?,
            away: actions.index_of("slide_left")?,
            epsilon: 0.05,
        })
    }
}

/// `[behaviour]` of kind `wall_follower`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWallFollowerBehaviour {
    /// The rule, over channel names given here.
    wall_follower: Option<Spanned<RawWallFollower>>,
    /// The probability of a uniformly random action instead (default 0.05).
    epsilon: Option<Spanned<f64>>,
}

/// `[behaviour.wall_follower]`: the rule over channel and action names.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWallFollower {
    /// The channel that grows as an obstacle ahead comes near.
    front: Spanned<String>,
    /// The channel that grows as the followed wall comes near.
    side: Spanned<String>,
    /// Back off when `front` reads at least this.
    front_blocked: Spanned<f64>,
    /// Slide away when `side` reads at least this.
    too_close: Spanned<f64>,
    /// Slide towards the wall when `side` reads less than this.
    too_far: Spanned<f64>,
    forward: Spanned<String>,
    back_off: Spanned<String>,
    toward: Spanned<String>,
    away: Spanned<String>,
}

impl Behaviour for WallFollower {
    const KIND: &'static str = "wall_follower";
    const KEYS: &'static [&'static str] = &["wall_follower", "epsilon"];
    type Raw = RawWallFollowerBehaviour;

    fn validate(
        raw: RawWallFollowerBehaviour,
        cx: &BehaviourContext<'_>,
    ) -> Result<Self, ScenarioError> {
        let w = raw
            .wall_follower
            .ok_or_else(|| cx.missing("wall_follower"))?;
        let w = w.get_ref();
        let finite = |v: &Spanned<f64>| {
            if v.get_ref().is_finite() {
                Ok(*v.get_ref())
            } else {
                Err(cx.err(v.span(), "a threshold must be a finite number"))
            }
        };
        Ok(Self {
            front: cx.channel(&w.front)?,
            side: cx.channel(&w.side)?,
            front_blocked: finite(&w.front_blocked)?,
            too_close: finite(&w.too_close)?,
            too_far: finite(&w.too_far)?,
            forward: cx.action(&w.forward)?,
            back_off: cx.action(&w.back_off)?,
            toward: cx.action(&w.toward)?,
            away: cx.action(&w.away)?,
            epsilon: probability_or(cx, "epsilon", &raw.epsilon, 0.05, false)?,
        })
    }

    fn start<'s>(&'s self, scenario: &'s Scenario) -> Box<dyn Policy + 's> {
        Box::new(WallFollowerPolicy::new(
            self.clone(),
            scenario.actions.len(),
        ))
    }
}

/// The wall follower over `n_actions` actions.
#[derive(Clone, Debug, PartialEq)]
pub struct WallFollowerPolicy {
    rule: WallFollower,
    n_actions: usize,
}

impl WallFollowerPolicy {
    pub fn new(rule: WallFollower, n_actions: usize) -> Self {
        Self { rule, n_actions }
    }

    /// The rule alone, without the random steps.
    pub fn rule(&self, obs: &Observation) -> usize {
        let (w, v) = (&self.rule, &obs.values);
        if v[w.front] >= w.front_blocked {
            w.back_off
        } else if v[w.side] >= w.too_close {
            w.away
        } else if v[w.side] < w.too_far {
            w.toward
        } else {
            w.forward
        }
    }

    /// The action for `obs` and its probability: the rule, or on `epsilon` of the calls a
    /// uniformly random action. Draws from `rng` once or twice per call.
    pub fn act(&self, obs: &Observation, rng: &mut ChaCha8Rng) -> (usize, f64) {
        epsilon_greedy(self.rule(obs), self.rule.epsilon, self.n_actions, rng)
    }
}

impl Policy for WallFollowerPolicy {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        Ok(Choice::learned(self.act(cx.obs, cx.rng)))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{choose, rng};
    use super::*;

    #[test]
    fn wall_follower_follows_its_rule() {
        let w = WallFollower {
            front: 0,
            side: 1,
            front_blocked: 200.0,
            too_close: 150.0,
            too_far: 50.0,
            forward: 0,
            back_off: 1,
            toward: 2,
            away: 3,
            epsilon: 0.0,
        };
        let mut b = WallFollowerPolicy::new(w, 4);
        let mut rng = rng(1);
        let mut pick = |f: f64, s: f64| choose(&mut b, 0, vec![f, s], &mut rng);
        assert_eq!(pick(250.0, 100.0), (1, 1.0));
        assert_eq!(pick(10.0, 160.0), (3, 1.0));
        assert_eq!(pick(10.0, 10.0), (2, 1.0));
        assert_eq!(pick(10.0, 100.0), (0, 1.0));
    }

    #[test]
    fn the_critterbot_right_hand_rule_follows_the_thesis() {
        use horde_robot::{critterbot_actions, critterbot_legend};
        let (legend, actions) = (critterbot_legend(), critterbot_actions());
        let obs = |front: f64, side: f64| {
            let mut v = vec![0.0; legend.len()];
            v[legend.index_of("IRDistance0").unwrap()] = front;
            v[legend.index_of("IRDistance7").unwrap()] = side;
            Observation::new(0.0, v)
        };
        let rule = WallFollower::critterbot_right_hand(&legend, &actions).unwrap();
        let f = WallFollowerPolicy::new(rule, actions.len());
        let name = |a: usize| actions.name(a).unwrap();
        assert_eq!(name(f.rule(&obs(10.0, 60.0))), "forward");
        assert_eq!(name(f.rule(&obs(10.0, 120.0))), "slide_left");
        assert_eq!(name(f.rule(&obs(10.0, 20.0))), "slide_right");
        assert_eq!(name(f.rule(&obs(200.0, 60.0))), "backward");
        assert_eq!(name(f.rule(&obs(200.0, 20.0))), "backward");
        // The thresholds themselves are not "above" them.
        assert_eq!(name(f.rule(&obs(60.0, 80.0))), "forward");
        assert_eq!(name(f.rule(&obs(10.0, 40.0))), "forward");
        // About 5 % random, uniformly over all seven.
        let mut rng = rng(1);
        let n = 100_000;
        let off = (0..n)
            .filter(|_| f.act(&obs(10.0, 60.0), &mut rng).0 != f.rule(&obs(10.0, 60.0)))
            .count();
        let expected = 0.05 * 6.0 / 7.0 * n as f64;
        assert!((off as f64 - expected).abs() < 0.1 * expected, "{off}");
        let mut short = legend.clone();
        short = horde_robot::Legend::new(
            "short",
            short
                .channels()
                .iter()
                .filter(|c| c.name != "IRDistance7")
                .cloned()
                .collect(),
            0.1,
        )
        .unwrap();
        assert_eq!(WallFollower::critterbot_right_hand(&short, &actions), None);
    }
}
