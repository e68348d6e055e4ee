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
//! - [`RecoverToCentre`]: thesis §8.4.1's hand-coded recovery after each test excursion (its
//!   Algorithm 1), which "move[s] the robot back to the center of the pen" for at most two
//!   seconds, learning disabled: here from the distance sensors alone — away from the nearest
//!   wall, until every sensor reads clear or the time is up.
//!
//! A constant-action behaviour (thesis §8.4.1's target policies) needs no state of its own: a
//! scenario's `kind = "constant"` (`horde_scenario::BehaviourSpec::Constant`).

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::error::SimError;
use horde_robot::{ActionSet, Legend, Observation};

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

/// The recovery's sensors and actions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecoveryParams {
    /// Pairs of a distance channel (larger when a wall is nearer) and the action that moves the
    /// robot away from the side it looks at.
    pub sides: Vec<(String, String)>,
    /// In the open — recovered — when every side reads below this.
    pub clear_below: f64,
    /// The longest recovery, s (the thesis: two seconds).
    pub max_seconds: f64,
}

impl Default for RecoveryParams {
    fn default() -> Self {
        // The Critterbot's front, left, right and back-right IR distance sensors
        // (urdf/critterbot.urdf) with its holonomic actions; 30 counts is about 34 cm of clear
        // space with the default IR response.
        let side = |c: &str, a: &str| (c.to_owned(), a.to_owned());
        Self {
            sides: vec![
                side("IRDistance0", "backward"),
                side("IRDistance3", "slide_right"),
                side("IRDistance7", "slide_left"),
                side("IRDistance6", "forward"),
            ],
            clear_below: 30.0,
            max_seconds: 2.0,
        }
    }
}

/// Thesis §8.4.1's recovery to the centre of the pen, from the sensors alone: while some side
/// reads at least `clear_below`, take the action away from the side that reads highest (the
/// nearest wall); stop when every side is clear or after `max_seconds`. [`start`](Self::start)
/// begins a recovery; [`act`](Self::act) gives its next action, or `None` when it is over.
#[derive(Clone, Debug, PartialEq)]
pub struct RecoverToCentre {
    sides: Vec<(usize, usize)>,
    clear_below: f64,
    max_steps: u64,
    taken: u64,
}

impl RecoverToCentre {
    /// Resolves the channels in `legend` and the actions in `actions`; `control_period` (s)
    /// turns `max_seconds` into steps. Errors name what is missing or out of range.
    pub fn new(
        legend: &Legend,
        actions: &ActionSet,
        params: &RecoveryParams,
        control_period: f64,
    ) -> Result<Self, SimError> {
        if params.sides.is_empty() {
            return Err(SimError::config(
                "sides",
                "[]",
                "the recovery needs at least one (channel, action) pair",
            ));
        }
        let mut sides = Vec::with_capacity(params.sides.len());
        for (channel, action) in &params.sides {
            let c = legend.index_of(channel).ok_or_else(|| {
                SimError::config(
                    "sides",
                    format!("`{channel}`"),
                    "it must name a channel of the robot's legend",
                )
            })?;
            let a = actions.index_of(action).ok_or_else(|| {
                SimError::config(
                    "sides",
                    format!("`{action}`"),
                    &format!("it must name an action: {}", actions.names().join(", ")),
                )
            })?;
            sides.push((c, a));
        }
        if !params.clear_below.is_finite() {
            return Err(SimError::config(
                "clear_below",
                params.clear_below,
                "it must be finite",
            ));
        }
        if !(params.max_seconds.is_finite()
            && params.max_seconds > 0.0
            && control_period.is_finite()
            && control_period > 0.0)
        {
            return Err(SimError::config(
                "max_seconds",
                params.max_seconds,
                "it and the control period must be finite and > 0",
            ));
        }
        Ok(Self {
            sides,
            clear_below: params.clear_below,
            max_steps: (params.max_seconds / control_period).round().max(1.0) as u64,
            taken: 0,
        })
    }

    /// Begins a recovery.
    pub fn start(&mut self) {
        self.taken = 0;
    }

    /// The longest recovery, in steps.
    pub fn max_steps(&self) -> u64 {
        self.max_steps
    }

    /// The next action of the recovery, or `None` when it is over (every side clear, or the
    /// time up).
    pub fn act(&mut self, observation: &Observation) -> Option<usize> {
        if self.taken >= self.max_steps {
            return None;
        }
        let reading = |c: usize| observation.values.get(c).copied().unwrap_or(0.0);
        let (nearest, action) = self.sides.iter().map(|&(c, a)| (reading(c), a)).fold(
            (f64::NEG_INFINITY, 0),
            |best, side| {
                if side.0 > best.0 { side } else { best }
            },
        );
        if nearest < self.clear_below {
            return None;
        }
        self.taken += 1;
        Some(action)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use horde_robot::{critterbot_actions, critterbot_legend};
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

    #[test]
    fn the_recovery_drives_the_critterbot_off_a_wall_within_two_seconds() {
        use crate::{Pose2, SimConfig, SimCritterbot};
        use horde_robot::{Command, Robot};
        // 25 cm from the east wall, facing it.
        let mut bot =
            SimCritterbot::in_rlai_pen(SimConfig::ideal(1).starting_at(Pose2::new(1.75, 1.0, 0.0)))
                .unwrap();
        let mut recovery = RecoverToCentre::new(
            bot.legend(),
            bot.actions(),
            &RecoveryParams::default(),
            bot.config().control_period,
        )
        .unwrap();
        assert_eq!(recovery.max_steps(), 20);
        let centre_distance = |p: Pose2| ((p.x - 1.0).powi(2) + (p.y - 1.0).powi(2)).sqrt();
        let before = centre_distance(bot.pose());
        recovery.start();
        let mut obs = bot.observe().unwrap();
        let mut steps = 0;
        while let Some(a) = recovery.act(&obs) {
            assert_eq!(
                bot.actions().name(a),
                Some("backward"),
                "away from the wall ahead"
            );
            obs = bot.step(&Command::Discrete(a)).unwrap();
            steps += 1;
        }
        assert!(steps > 0 && steps <= 20, "{steps}");
        assert!(
            centre_distance(bot.pose()) < before - 0.1,
            "{:?}",
            bot.pose()
        );
        // In the open it has nothing to do.
        bot.set_pose(Pose2::new(1.0, 1.0, 0.0)).unwrap();
        recovery.start();
        assert_eq!(recovery.act(&bot.observe().unwrap()), None);
        // Bad names are errors that name them.
        let params = RecoveryParams {
            sides: vec![("IRDistance0".into(), "jump".into())],
            ..RecoveryParams::default()
        };
        let err = RecoverToCentre::new(bot.legend(), bot.actions(), &params, 0.1).unwrap_err();
        assert!(err.to_string().contains("jump"), "{err}");
    }
}
