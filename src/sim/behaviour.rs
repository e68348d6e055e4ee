//! Behaviours that need only the sensors: pure functions of the observation (and, for the
//! random one, the previous action) plus a random number generator, so the same seed drives
//! the same run.
//!
//! - [`RightWallFollower`]: the nexting experiment's policy (thesis §5.3; SPEC §6): forward by
//!   default; slide left when the right-facing IR distance reads above a threshold (too near),
//!   slide right when it reads below another (too far); backward — which also turns slightly
//!   left — when the front IR reads above a third (an obstacle ahead); and on 5 % of the steps
//!   an action drawn uniformly from all of them instead.
//! - [`RandomWithPersistence`]: a uniformly random action that repeats the previous one with a
//!   given probability (thesis §8.4.1's behaviour repeats with probability 0.5).

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::error::SimError;
use crate::robot::{ActionSet, Legend, Observation};

/// The wall follower's sensors and thresholds, in raw IRDistance counts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallFollowerParams {
    /// The forward-looking IR distance channel.
    pub front_channel: String,
    /// The right-looking IR distance channel.
    pub side_channel: String,
    /// Back off when the front reads above this.
    pub front_threshold: f64,
    /// Slide left when the side reads above this (too near the wall).
    pub near_threshold: f64,
    /// Slide right when the side reads below this (too far from the wall).
    pub far_threshold: f64,
    /// The fraction of steps on which a uniformly random action is taken instead.
    pub random_fraction: f64,
}

impl Default for WallFollowerParams {
    fn default() -> Self {
        // With the default IR response (`IrDistanceParams`): 60 ≈ 17 cm ahead of the front
        // sensor; the side sensor is kept between about 15 cm (80) and 27 cm (40) from the
        // wall. Chosen by scanning: circuits of about a minute, no wall contact.
        Self {
            front_channel: "IRDistance0".into(),
            side_channel: "IRDistance7".into(),
            front_threshold: 60.0,
            near_threshold: 80.0,
            far_threshold: 40.0,
            random_fraction: 0.05,
        }
    }
}

/// The thesis's right-hand wall follower over a robot's legend and action set.
#[derive(Clone, Debug, PartialEq)]
pub struct RightWallFollower {
    params: WallFollowerParams,
    front: usize,
    side: usize,
    forward: usize,
    backward: usize,
    slide_left: usize,
    slide_right: usize,
    actions: usize,
}

impl RightWallFollower {
    /// Resolves the channels in `legend` and the actions `forward`, `backward`, `slide_left`,
    /// `slide_right` in `actions`. Errors name what is missing or out of range.
    pub fn new(
        legend: &Legend,
        actions: &ActionSet,
        params: WallFollowerParams,
    ) -> Result<Self, SimError> {
        let channel = |field: &str, name: &str| {
            legend.index_of(name).ok_or_else(|| {
                SimError::config(
                    field,
                    format!("`{name}`"),
                    "it must name a channel of the robot's legend",
                )
            })
        };
        let action = |name: &str| {
            actions.index_of(name).ok_or_else(|| {
                SimError::config(
                    "actions",
                    format!("[{}]", actions.names().join(", ")),
                    &format!("the wall follower needs an action called `{name}`"),
                )
            })
        };
        if !(params.front_threshold.is_finite()
            && params.near_threshold.is_finite()
            && params.far_threshold.is_finite()
            && params.far_threshold < params.near_threshold)
        {
            return Err(SimError::config(
                "far_threshold",
                params.far_threshold,
                &format!(
                    "it must be finite and below near_threshold = {}",
                    params.near_threshold
                ),
            ));
        }
        if !(0.0..=1.0).contains(&params.random_fraction) {
            return Err(SimError::config(
                "random_fraction",
                params.random_fraction,
                "it must lie in [0, 1]",
            ));
        }
        Ok(Self {
            front: channel("front_channel", &params.front_channel)?,
            side: channel("side_channel", &params.side_channel)?,
            forward: action("forward")?,
            backward: action("backward")?,
            slide_left: action("slide_left")?,
            slide_right: action("slide_right")?,
            actions: actions.len(),
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &WallFollowerParams {
        &self.params
    }

    /// The rule alone, without the random steps.
    pub fn rule(&self, observation: &Observation) -> usize {
        let front = observation.values.get(self.front).copied().unwrap_or(0.0);
        let side = observation.values.get(self.side).copied().unwrap_or(0.0);
        if front > self.params.front_threshold {
            self.backward
        } else if side > self.params.near_threshold {
            self.slide_left
        } else if side < self.params.far_threshold {
            self.slide_right
        } else {
            self.forward
        }
    }

    /// The action for `observation`: the rule, or on `random_fraction` of the calls a uniformly
    /// random action. Draws from `rng` exactly once or twice per call.
    pub fn act<R: Rng + ?Sized>(&self, observation: &Observation, rng: &mut R) -> usize {
        if rng.random::<f64>() < self.params.random_fraction {
            rng.random_range(0..self.actions)
        } else {
            self.rule(observation)
        }
    }
}

/// A uniformly random action, repeating the previous one with probability
/// `repeat_probability`.
#[derive(Clone, Debug, PartialEq)]
pub struct RandomWithPersistence {
    actions: usize,
    repeat_probability: f64,
}

impl RandomWithPersistence {
    /// Errors: no actions, or a probability outside [0, 1].
    pub fn new(actions: usize, repeat_probability: f64) -> Result<Self, SimError> {
        if actions == 0 {
            return Err(SimError::config(
                "actions",
                0,
                "there must be at least one action",
            ));
        }
        if !(0.0..=1.0).contains(&repeat_probability) {
            return Err(SimError::config(
                "repeat_probability",
                repeat_probability,
                "it must lie in [0, 1]",
            ));
        }
        Ok(Self {
            actions,
            repeat_probability,
        })
    }

    /// The next action after `previous` (`None` at the start).
    pub fn act<R: Rng + ?Sized>(&self, previous: Option<usize>, rng: &mut R) -> usize {
        match previous {
            Some(a) if a < self.actions && rng.random::<f64>() < self.repeat_probability => a,
            _ => rng.random_range(0..self.actions),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{critterbot_actions, critterbot_legend};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn obs(front: f64, side: f64) -> Observation {
        let legend = critterbot_legend();
        let mut v = vec![0.0; legend.len()];
        v[legend.index_of("IRDistance0").unwrap()] = front;
        v[legend.index_of("IRDistance7").unwrap()] = side;
        Observation::new(0.0, v)
    }

    #[test]
    fn the_rule_follows_the_thesis() {
        let actions = critterbot_actions();
        let f = RightWallFollower::new(
            &critterbot_legend(),
            &actions,
            WallFollowerParams::default(),
        )
        .unwrap();
        let name = |a: usize| actions.name(a).unwrap();
        assert_eq!(name(f.rule(&obs(10.0, 60.0))), "forward");
        assert_eq!(name(f.rule(&obs(10.0, 120.0))), "slide_left");
        assert_eq!(name(f.rule(&obs(10.0, 20.0))), "slide_right");
        assert_eq!(name(f.rule(&obs(200.0, 60.0))), "backward");
        assert_eq!(name(f.rule(&obs(200.0, 20.0))), "backward");
        // About 5 % random, uniformly over all seven.
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 100_000;
        let off = (0..n)
            .filter(|_| f.act(&obs(10.0, 60.0), &mut rng) != f.rule(&obs(10.0, 60.0)))
            .count();
        let expected = 0.05 * 6.0 / 7.0 * n as f64;
        assert!((off as f64 - expected).abs() < 0.1 * expected, "{off}");
        let err = RightWallFollower::new(
            &critterbot_legend(),
            &actions,
            WallFollowerParams {
                side_channel: "IRDistance12".into(),
                ..WallFollowerParams::default()
            },
        )
        .unwrap_err();
        assert!(err.to_string().contains("IRDistance12"), "{err}");
    }

    #[test]
    fn persistence_repeats_at_the_given_rate() {
        let b = RandomWithPersistence::new(7, 0.5).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut last = None;
        let mut repeats = 0;
        let n = 20_000;
        for _ in 0..n {
            let a = b.act(last, &mut rng);
            assert!(a < 7);
            if Some(a) == last {
                repeats += 1;
            }
            last = Some(a);
        }
        // P(repeat) = 0.5 + 0.5/7.
        let p = repeats as f64 / n as f64;
        assert!((p - (0.5 + 0.5 / 7.0)).abs() < 0.02, "{p}");
        assert!(RandomWithPersistence::new(0, 0.5).is_err());
        assert!(RandomWithPersistence::new(3, 1.5).is_err());
    }
}
