//! `[control_test]`: after training, episodes under a control demon's greedy policy, and as many
//! under the behaviour, from a start pose of the simulated world (thesis §6.3, Fig. 6.8).

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::super::robots::RobotSpec;
use super::DemonSpec;
use super::{Result2, Validator};
use horde_robot::ActionSet;

/// The landmarks of the simulated world that a `[control_test]` may aim for.
pub const LANDMARKS: [&str; 3] = ["lamp", "dock", "centre"];

/// `[control_test]`, resolved: after training, `episodes` episodes of `ticks` ticks from
/// `start` under the greedy policy of control demon `demon`, and as many under the behaviour.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlTest {
    /// The control demon's index.
    pub demon: usize,
    pub episodes: usize,
    pub ticks: u64,
    /// A landmark of [`LANDMARKS`].
    pub goal: String,
    pub radius: f64,
    /// The start position, m; `None`: the centre of the pen.
    pub start: Option<[f64; 2]>,
    pub heading_spread_deg: f64,
    pub compare_behaviour: bool,
    /// `(action, ticks)` of rest before each episode.
    pub rest: Option<(usize, u64)>,
}

/// The actions of a simulated robot spec.
fn self_actions(robot: &RobotSpec) -> ActionSet {
    match robot {
        RobotSpec::Simulated { actions, .. } => actions.clone(),
        RobotSpec::Replay(r) => r.actions.clone(),
        RobotSpec::Serial(_) => horde_robot::create_actions(),
    }
}

impl Validator<'_> {
    /// `[control_test]`, resolved against the demons and the robot.
    pub(super) fn control_test(
        &self,
        raw: &Spanned<RawControlTest>,
        demons: &[DemonSpec],
        robot: &RobotSpec,
    ) -> Result2<ControlTest> {
        let t = raw.get_ref();
        if !matches!(robot, RobotSpec::Simulated { .. }) {
            return Err(self.err(
                raw.span(),
                "`[control_test]` puts a simulated robot at its start pose for each episode: it \
                 needs a simulated `[robot]` (`critterbot`), not a replay",
            ));
        }
        let demon = self.control_demon(&t.demon, demons)?;
        let positive = |key: &str, v: &Spanned<i64>, max: i64| -> Result2<u64> {
            let x = *v.get_ref();
            if (1..=max).contains(&x) {
                Ok(x as u64)
            } else {
                Err(self.err(
                    v.span(),
                    Problem::not_allowed(key, x, format!("it must be 1 to {max}")),
                ))
            }
        };
        let episodes = positive("episodes", &t.episodes, 1000)? as usize;
        let ticks = positive("ticks", &t.ticks, 1_000_000)?;
        let goal = t.goal.get_ref().clone();
        if !LANDMARKS.contains(&goal.as_str()) {
            return Err(self.err(
                t.goal.span(),
                format!(
                    "unknown goal `{goal}`: allowed landmarks are `{}`",
                    LANDMARKS.join("`, `")
                ),
            ));
        }
        let radius = *t.radius.get_ref();
        if !(radius.is_finite() && radius > 0.0) {
            return Err(self.err(
                t.radius.span(),
                Problem::not_allowed("radius", radius, "a distance in m, > 0"),
            ));
        }
        let start = match &t.start {
            Some(s) => {
                let [x, y] = *s.get_ref();
                if !(x.is_finite() && y.is_finite()) {
                    return Err(self.err(s.span(), "`start` must be two finite numbers [x, y], m"));
                }
                Some([x, y])
            }
            None => None,
        };
        let heading_spread_deg = match &t.heading_spread_deg {
            Some(v) if v.get_ref().is_finite() && (0.0..=360.0).contains(v.get_ref()) => {
                *v.get_ref()
            }
            Some(v) => {
                return Err(self.err(
                    v.span(),
                    Problem::not_allowed("heading_spread_deg", v.get_ref(), "degrees, 0 to 360"),
                ));
            }
            None => 60.0,
        };
        let rest = match &t.rest {
            Some(r) => {
                let r = r.get_ref();
                let actions = &self_actions(robot);
                Some((
                    self.action(&r.action, actions)?,
                    positive("ticks", &r.ticks, 1_000_000)?,
                ))
            }
            None => None,
        };
        Ok(ControlTest {
            demon,
            episodes,
            ticks,
            rest,
            goal,
            radius,
            start,
            heading_spread_deg,
            compare_behaviour: t.compare_behaviour.unwrap_or(true),
        })
    }
}

/// `[control_test]`: after training, episodes under a control demon's greedy policy, and the
/// same episodes under the behaviour for comparison (thesis §6.3, Fig. 6.8).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawControlTest {
    /// The control demon (`learner = "greedy_gq"`) whose greedy policy drives.
    pub demon: Spanned<String>,
    /// How many episodes of each policy.
    pub episodes: Spanned<i64>,
    /// Ticks per episode.
    pub ticks: Spanned<i64>,
    /// A landmark of the simulated world that the policy should reach (`lamp`, `dock`).
    pub goal: Spanned<String>,
    /// An episode succeeds when the robot is within this distance of the goal, m, for the
    /// whole last quarter of the episode.
    pub radius: Spanned<f64>,
    /// Where each episode starts, m (default: the centre of the pen).
    pub start: Option<Spanned<[f64; 2]>>,
    /// The spread of the start headings, degrees, centred on facing away from the goal
    /// (default 60: from 30° left of "away" to 30° right of it).
    pub heading_spread_deg: Option<Spanned<f64>>,
    /// Also run the episodes under the scenario's behaviour (default true).
    pub compare_behaviour: Option<bool>,
    /// Before each episode the robot rests at the start under this action for this many
    /// ticks, unrecorded (motors that overheated in the last episode cool down, as a robot
    /// carried back to the centre by hand does).
    pub rest: Option<Spanned<RawRest>>,
}

/// `rest = { action = "000", ticks = 1200 }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRest {
    pub action: Spanned<String>,
    pub ticks: Spanned<i64>,
}
