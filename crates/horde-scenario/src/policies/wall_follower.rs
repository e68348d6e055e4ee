//! `kind = "wall_follower"`: a wall follower over channel names (thesis §5.3, written over any
//! robot's channels): back off when `front` reads at least `front_blocked`; else slide away when
//! `side` reads at least `too_close`; else slide towards the wall when `side` reads below
//! `too_far`; else go forward. With probability `epsilon` the action is uniformly random instead.
//! The simulator's own tests drive their robots with it too.

use rand_chacha::ChaCha8Rng;

use super::{Choice, Policy, PolicyContext, epsilon_greedy};
use crate::behaviour::WallFollower;
use horde_core::HordeError;
use horde_robot::Observation;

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
