//! [`ScriptedRobot`]: a robot without physics that replays a fixed list of observations, for
//! tests of the seam and of scenario code that needs a robot but no world. It records the
//! commands it is given, so a test can check what a policy sent. Log replay proper (reading a
//! recorded run from disk, with its own legend and timing) comes with the scenario runner.

use super::command::{ActionSet, Command};
use super::error::RobotError;
use super::legend::Legend;
use super::observation::Observation;
use super::seam::Robot;

/// Replays `observations` in order: [`observe`](Robot::observe) gives the current one (the
/// first, before any step), each [`step`](Robot::step) moves to the next and gives it, and a
/// step past the last is [`RobotError::EndOfStream`].
///
/// The observations are not checked against the legend, so that a test can feed the loop a
/// faulty reading on purpose; call [`Legend::check`] where that matters.
#[derive(Clone, Debug)]
pub struct ScriptedRobot {
    legend: Legend,
    actions: ActionSet,
    observations: Vec<Observation>,
    position: usize,
    commands: Vec<Command>,
    missed_cycles: u64,
}

impl ScriptedRobot {
    /// A robot with `legend` and `actions` that replays `observations`.
    pub fn new(legend: Legend, actions: ActionSet, observations: Vec<Observation>) -> Self {
        Self {
            legend,
            actions,
            observations,
            position: 0,
            commands: Vec::new(),
            missed_cycles: 0,
        }
    }

    /// The commands accepted so far, one per completed step, as they were given (a
    /// [`Command::Discrete`] stays discrete).
    pub fn commands(&self) -> &[Command] {
        &self.commands
    }

    /// The number of steps taken.
    pub fn steps(&self) -> usize {
        self.position
    }

    /// The number of steps left before the end of the stream.
    pub fn remaining(&self) -> usize {
        self.observations.len().saturating_sub(self.position + 1)
    }

    /// Sets what [`missed_cycles`](Robot::missed_cycles) reports, to test how a loop handles
    /// overruns.
    pub fn set_missed_cycles(&mut self, missed: u64) {
        self.missed_cycles = missed;
    }
}

impl Robot for ScriptedRobot {
    fn legend(&self) -> &Legend {
        &self.legend
    }

    fn actions(&self) -> &ActionSet {
        &self.actions
    }

    /// Resolves `command` (so a bad discrete action is an error, as on a real robot), then
    /// moves to the next observation. A refused command is not recorded and moves nothing.
    fn step(&mut self, command: &Command) -> Result<Observation, RobotError> {
        self.actions.resolve(command)?.check()?;
        let next = self.position + 1;
        let observation = self
            .observations
            .get(next)
            .cloned()
            .ok_or(RobotError::EndOfStream {
                steps: self.position,
            })?;
        self.position = next;
        self.commands.push(command.clone());
        Ok(observation)
    }

    fn observe(&mut self) -> Result<Observation, RobotError> {
        self.observations
            .get(self.position)
            .cloned()
            .ok_or(RobotError::EndOfStream { steps: 0 })
    }

    fn missed_cycles(&self) -> u64 {
        self.missed_cycles
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ChannelSpec;

    fn robot(n: usize) -> ScriptedRobot {
        let legend = Legend::new(
            "toy",
            vec![ChannelSpec::continuous("x", "", 0.0, 10.0)],
            0.1,
        )
        .unwrap();
        let actions = ActionSet::from_pairs([(
            "go",
            Command::DriveDirect {
                left: 1.0,
                right: 1.0,
            },
        )])
        .unwrap();
        let observations = (0..n)
            .map(|i| Observation::new(i as f64 * 0.1, vec![i as f64]))
            .collect();
        ScriptedRobot::new(legend, actions, observations)
    }

    #[test]
    fn replays_in_order_and_records_commands() {
        let mut r = robot(3);
        assert_eq!(r.observe().unwrap().values, [0.0]);
        assert_eq!(
            r.observe().unwrap().values,
            [0.0],
            "observe does not advance"
        );
        assert_eq!(r.remaining(), 2);
        assert_eq!(r.step(&Command::Discrete(0)).unwrap().values, [1.0]);
        let raw = Command::DriveDirect {
            left: 5.0,
            right: -5.0,
        };
        assert_eq!(r.step(&raw).unwrap().values, [2.0]);
        assert_eq!(r.observe().unwrap().values, [2.0]);
        assert_eq!(r.commands(), [Command::Discrete(0), raw]);
        assert_eq!(r.steps(), 2);
        assert_eq!(r.remaining(), 0);
        assert_eq!(
            r.step(&Command::Discrete(0)),
            Err(RobotError::EndOfStream { steps: 2 })
        );
        assert_eq!(r.commands().len(), 2);
    }

    #[test]
    fn refuses_bad_commands_without_moving() {
        let mut r = robot(3);
        assert_eq!(
            r.step(&Command::Discrete(1)),
            Err(RobotError::ActionOutOfRange { index: 1, count: 1 })
        );
        assert!(matches!(
            r.step(&Command::Voltages(vec![f64::NAN])),
            Err(RobotError::NonFiniteCommand {
                mode: "voltages",
                ..
            })
        ));
        assert_eq!(r.steps(), 0);
        assert!(r.commands().is_empty());
    }

    #[test]
    fn empty_script_and_missed_cycles() {
        let mut r = robot(0);
        assert_eq!(r.observe(), Err(RobotError::EndOfStream { steps: 0 }));
        assert_eq!(
            r.step(&Command::Discrete(0)),
            Err(RobotError::EndOfStream { steps: 0 })
        );
        assert_eq!(r.remaining(), 0);
        assert_eq!(r.missed_cycles(), 0);
        r.set_missed_cycles(4);
        assert_eq!(r.missed_cycles(), 4);
    }
}
