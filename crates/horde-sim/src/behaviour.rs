//! Thesis §8.4.1's hand-coded recovery after each test excursion (its Algorithm 1),
//! [`RecoverToCentre`], which "move[s] the robot back to the center of the pen" for at most two
//! seconds, learning disabled: here from the distance sensors alone — away from the nearest
//! wall, until every sensor reads clear or the time is up. A pure function of the observation,
//! so the same seed drives the same run.
//!
//! The behaviours that drive a whole run (the thesis's right-hand wall follower, the random one
//! with persistence, …) are the scenario's policies (`horde_scenario::policies`); the
//! simulator's own tests and benchmarks use those.

use serde::{Deserialize, Serialize};

use super::error::SimError;
use horde_robot::{ActionSet, Legend, Observation};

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
