//! What a robot is told to do for one cycle: a [`Command`] in one of the drive modes of the two
//! robots, or a [`Command::Discrete`] index into the robot's [`ActionSet`], which maps each
//! discrete action of the learner to a low-level command (thesis §5.3: "each action caused a
//! different set of voltage commands to be sent to the three motors").
//!
//! The modes (thesis §3.2–3.3, Fig. 3.4):
//!
//! | mode | robot | values |
//! |---|---|---|
//! | [`Command::WheelVelocities`] | Critterbot (wheel-velocity mode, PID) | m/s at each wheel's rim, motors 0, 1, 2 |
//! | [`Command::XYTheta`] | Critterbot (robot-velocity mode, PID) | m/s forward, m/s left, rad/s counter-clockwise |
//! | [`Command::Voltages`] | Critterbot (voltage mode, no controller) | V per motor, motors 0, 1, 2 |
//! | [`Command::DriveDirect`] | iRobot Create (Open Interface opcode 145) | mm/s per wheel, −500 to 500 |
//!
//! The robot frame is x forward, y to the left, θ counter-clockwise seen from above. A robot that
//! is handed a mode it lacks answers [`RobotError::UnsupportedCommand`]; one with the wrong
//! number of values, [`RobotError::WrongCommandLength`].

use std::collections::HashSet;

use serde::{Deserialize, Serialize};

use super::error::RobotError;

/// One cycle's command.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Command {
    /// Discrete action `a` of the robot's [`ActionSet`], resolved by
    /// [`ActionSet::resolve`].
    #[serde(rename = "discrete")]
    Discrete(usize),
    /// A target rim speed for each wheel, m/s, reached by the motor controllers' PID.
    #[serde(rename = "wheel_velocities")]
    WheelVelocities(Vec<f64>),
    /// A target robot velocity in the robot frame: `x` forward (m/s), `y` to the left (m/s),
    /// `theta` counter-clockwise (rad/s), reached by PID.
    #[serde(rename = "xy_theta")]
    XYTheta { x: f64, y: f64, theta: f64 },
    /// The voltage applied to each motor, V: the lowest level of control, with no controller in
    /// between (only the overheating cut-out).
    #[serde(rename = "voltages")]
    Voltages(Vec<f64>),
    /// The iRobot Create's Drive Direct: the left and right wheel velocities, mm/s (the Open
    /// Interface takes −500 to 500).
    #[serde(rename = "drive_direct")]
    DriveDirect { left: f64, right: f64 },
}

impl Command {
    /// The mode's name, as serde writes it: `discrete`, `wheel_velocities`, `xy_theta`,
    /// `voltages` or `drive_direct`.
    pub fn mode(&self) -> &'static str {
        match self {
            Command::Discrete(_) => "discrete",
            Command::WheelVelocities(_) => "wheel_velocities",
            Command::XYTheta { .. } => "xy_theta",
            Command::Voltages(_) => "voltages",
            Command::DriveDirect { .. } => "drive_direct",
        }
    }

    /// The numbers the command holds (empty for [`Command::Discrete`]).
    pub fn values(&self) -> Vec<f64> {
        match self {
            Command::Discrete(_) => Vec::new(),
            Command::WheelVelocities(v) | Command::Voltages(v) => v.clone(),
            Command::XYTheta { x, y, theta } => vec![*x, *y, *theta],
            Command::DriveDirect { left, right } => vec![*left, *right],
        }
    }

    /// Checks that every number the command holds is finite; the error names the first one
    /// that is not.
    pub fn check(&self) -> Result<(), RobotError> {
        match self.values().into_iter().find(|v| !v.is_finite()) {
            Some(value) => Err(RobotError::NonFiniteCommand {
                mode: self.mode(),
                value,
            }),
            None => Ok(()),
        }
    }
}

/// The serialised form of an [`ActionSet`], validated by `TryFrom` on the way in.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ActionSetData {
    names: Vec<String>,
    commands: Vec<Command>,
}

/// The discrete actions of a learner: action `a` is called `names[a]` and sends `commands[a]`.
///
/// Every name is unique, non-empty and free of whitespace; every command is low-level (never
/// [`Command::Discrete`]) with finite values. Whether the robot accepts the mode is the robot's
/// concern, at [`Robot::step`](super::Robot::step).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ActionSetData", into = "ActionSetData")]
pub struct ActionSet {
    names: Vec<String>,
    commands: Vec<Command>,
}

impl TryFrom<ActionSetData> for ActionSet {
    type Error = RobotError;

    fn try_from(data: ActionSetData) -> Result<Self, RobotError> {
        ActionSet::new(data.names, data.commands)
    }
}

impl From<ActionSet> for ActionSetData {
    fn from(set: ActionSet) -> Self {
        ActionSetData {
            names: set.names,
            commands: set.commands,
        }
    }
}

impl ActionSet {
    /// Action `a` called `names[a]`, sending `commands[a]`. Errors: the lengths differ, a name
    /// is empty, has whitespace or repeats, a command is discrete or holds a non-finite number.
    pub fn new(names: Vec<String>, commands: Vec<Command>) -> Result<Self, RobotError> {
        if names.len() != commands.len() {
            return Err(RobotError::ActionCountMismatch {
                names: names.len(),
                commands: commands.len(),
            });
        }
        let mut seen = HashSet::with_capacity(names.len());
        for (name, command) in names.iter().zip(&commands) {
            if name.is_empty() || name.chars().any(char::is_whitespace) {
                return Err(RobotError::InvalidActionName(name.clone()));
            }
            if !seen.insert(name.as_str()) {
                return Err(RobotError::DuplicateAction(name.clone()));
            }
            if let Command::Discrete(index) = command {
                return Err(RobotError::NestedDiscrete {
                    action: name.clone(),
                    index: *index,
                });
            }
            command.check()?;
        }
        Ok(Self { names, commands })
    }

    /// The action set of `(name, command)` pairs, in order (see [`new`](Self::new)).
    pub fn from_pairs<S: Into<String>>(
        pairs: impl IntoIterator<Item = (S, Command)>,
    ) -> Result<Self, RobotError> {
        let (names, commands) = pairs.into_iter().map(|(n, c)| (n.into(), c)).unzip();
        Self::new(names, commands)
    }

    /// The number of actions.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether there are no actions (a robot driven only by low-level commands).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// The name of action `a`, or `None`.
    pub fn name(&self, a: usize) -> Option<&str> {
        self.names.get(a).map(String::as_str)
    }

    /// The command action `a` sends, or `None`.
    pub fn command(&self, a: usize) -> Option<&Command> {
        self.commands.get(a)
    }

    /// The index of the action called `name`, or `None`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The names, in action order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The commands, in action order.
    pub fn commands(&self) -> &[Command] {
        &self.commands
    }

    /// The low-level command that `command` stands for: a [`Command::Discrete`] becomes its
    /// action's command (an index out of range is an error naming the index and the count); any
    /// other command is itself. Borrowed, so the hot loop allocates nothing.
    pub fn resolve<'a>(&'a self, command: &'a Command) -> Result<&'a Command, RobotError> {
        match command {
            Command::Discrete(index) => {
                self.commands
                    .get(*index)
                    .ok_or(RobotError::ActionOutOfRange {
                        index: *index,
                        count: self.commands.len(),
                    })
            }
            other => Ok(other),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three() -> ActionSet {
        ActionSet::from_pairs([
            (
                "go",
                Command::DriveDirect {
                    left: 100.0,
                    right: 100.0,
                },
            ),
            (
                "spin",
                Command::XYTheta {
                    x: 0.0,
                    y: 0.0,
                    theta: 1.0,
                },
            ),
            ("stop", Command::Voltages(vec![0.0; 3])),
        ])
        .unwrap()
    }

    #[test]
    fn lookups() {
        let set = three();
        assert_eq!(set.len(), 3);
        assert!(!set.is_empty());
        assert_eq!(set.name(1), Some("spin"));
        assert_eq!(set.name(3), None);
        assert_eq!(set.index_of("stop"), Some(2));
        assert_eq!(set.command(2), Some(&Command::Voltages(vec![0.0; 3])));
        assert_eq!(set.names().len(), set.commands().len());
    }

    #[test]
    fn resolve_discrete_and_pass_low_level_through() {
        let set = three();
        assert_eq!(
            set.resolve(&Command::Discrete(0)).unwrap(),
            set.command(0).unwrap()
        );
        let raw = Command::WheelVelocities(vec![0.1, 0.2, 0.3]);
        assert_eq!(set.resolve(&raw).unwrap(), &raw);
        let err = set.resolve(&Command::Discrete(3)).unwrap_err();
        assert_eq!(err, RobotError::ActionOutOfRange { index: 3, count: 3 });
        assert_eq!(
            err.to_string(),
            "action 3 is out of range: the action set has 3 actions"
        );
    }

    #[test]
    fn validation_names_the_bad_value() {
        let stop = || Command::Voltages(vec![0.0; 3]);
        let err = ActionSet::new(vec!["a".into()], vec![]).unwrap_err();
        assert_eq!(
            err,
            RobotError::ActionCountMismatch {
                names: 1,
                commands: 0
            }
        );
        let err = ActionSet::from_pairs([("a", stop()), ("a", stop())]).unwrap_err();
        assert_eq!(err, RobotError::DuplicateAction("a".into()));
        for bad in ["", "turn left"] {
            let err = ActionSet::from_pairs([(bad, stop())]).unwrap_err();
            assert_eq!(err, RobotError::InvalidActionName(bad.into()));
        }
        let err = ActionSet::from_pairs([("a", Command::Discrete(4))]).unwrap_err();
        assert!(err.to_string().contains("discrete action 4"), "{err}");
        let err =
            ActionSet::from_pairs([("a", Command::Voltages(vec![1.0, f64::NAN]))]).unwrap_err();
        assert!(
            err.to_string().contains("voltages command holds NaN"),
            "{err}"
        );
        assert!(ActionSet::new(vec![], vec![]).unwrap().is_empty());
    }

    #[test]
    fn command_values_and_check() {
        let c = Command::XYTheta {
            x: 1.0,
            y: 2.0,
            theta: f64::INFINITY,
        };
        assert_eq!(c.mode(), "xy_theta");
        assert_eq!(c.values()[..2], [1.0, 2.0]);
        assert_eq!(
            c.check(),
            Err(RobotError::NonFiniteCommand {
                mode: "xy_theta",
                value: f64::INFINITY
            })
        );
        assert!(Command::Discrete(9).check().is_ok());
        assert!(Command::Discrete(9).values().is_empty());
    }

    #[test]
    fn serde_forms() {
        let json = serde_json::to_string(&Command::DriveDirect {
            left: -1.0,
            right: 2.0,
        })
        .unwrap();
        assert_eq!(json, r#"{"drive_direct":{"left":-1.0,"right":2.0}}"#);
        assert_eq!(
            serde_json::to_string(&Command::Discrete(2)).unwrap(),
            r#"{"discrete":2}"#
        );
        let set = three();
        let json = serde_json::to_string(&set).unwrap();
        assert_eq!(serde_json::from_str::<ActionSet>(&json).unwrap(), set);
        let bad = json.replace("\"spin\"", "\"go\"");
        let err = serde_json::from_str::<ActionSet>(&bad).unwrap_err();
        assert!(err.to_string().contains("`go` is listed twice"), "{err}");
    }
}
