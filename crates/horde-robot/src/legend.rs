//! What a robot's observation vector means: a [`Legend`] names each channel, in order, with a
//! [`ChannelSpec`] (unit, specified range, [`ChannelKind`]), and says how long one sensor cycle
//! lasts. A legend is validated once, when it is built or deserialised (unique names, finite
//! ranges with `min < max`, ranges that fit the kind, a positive cycle), and then checks the
//! observations of its robot ([`Legend::check`]) without ever panicking.

use std::collections::HashMap;
use std::fmt;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use super::error::RobotError;
use super::observation::Observation;

/// What values a channel takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ChannelKind {
    /// Any real number (a calibrated physical quantity).
    Continuous,
    /// Whole numbers (a raw ADC count, a signed register, a state code). Its range has whole
    /// bounds.
    Integer,
    /// `0` or `1` (a flag, a bit of a status byte). Its range is `[0, 1]`.
    Binary,
    /// A whole number in `0..=255` (an 8-bit register or reading). Its range lies in `[0, 255]`.
    Byte,
}

impl ChannelKind {
    /// The kind's name in lower case, as serde writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            ChannelKind::Continuous => "continuous",
            ChannelKind::Integer => "integer",
            ChannelKind::Binary => "binary",
            ChannelKind::Byte => "byte",
        }
    }

    /// `None` when `[min, max]` suits this kind, or else what is allowed. `min` and `max` are
    /// already known to be finite with `min < max`.
    fn range_problem(self, min: f64, max: f64) -> Option<&'static str> {
        let whole = |v: f64| v.fract() == 0.0;
        match self {
            ChannelKind::Continuous => None,
            ChannelKind::Integer => {
                (!(whole(min) && whole(max))).then_some("an integer channel needs whole bounds")
            }
            ChannelKind::Binary => {
                (!(min == 0.0 && max == 1.0)).then_some("a binary channel has range [0, 1]")
            }
            ChannelKind::Byte => (!(whole(min) && whole(max) && min >= 0.0 && max <= 255.0))
                .then_some("a byte channel needs whole bounds within [0, 255]"),
        }
    }
}

impl fmt::Display for ChannelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One observation channel: its name, its unit, the range its specification gives, and what
/// kind of values it takes.
///
/// `unit` is a short symbol (`"V"`, `"mA"`, `"deg/s"`, `"degC"`, `"uT"`, `"g"`, `"mm/s"`), or
/// `"raw"` for an uncalibrated sensor count, or `""` for a dimensionless flag or state code. The
/// range is what the sensor is specified to report; real readings may fall outside it (a
/// saturating amplifier, a glitch), which [`Legend::check`] allows and
/// [`Legend::out_of_range`] reports. Tile coders clamp to it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    pub name: String,
    pub unit: String,
    pub min: f64,
    pub max: f64,
    pub kind: ChannelKind,
}

impl ChannelSpec {
    /// A channel called `name`, measured in `unit`, specified over `[min, max]`.
    pub fn new(
        name: impl Into<String>,
        unit: impl Into<String>,
        min: f64,
        max: f64,
        kind: ChannelKind,
    ) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            min,
            max,
            kind,
        }
    }

    /// A real-valued channel.
    pub fn continuous(
        name: impl Into<String>,
        unit: impl Into<String>,
        min: f64,
        max: f64,
    ) -> Self {
        Self::new(name, unit, min, max, ChannelKind::Continuous)
    }

    /// A whole-number channel.
    pub fn integer(name: impl Into<String>, unit: impl Into<String>, min: f64, max: f64) -> Self {
        Self::new(name, unit, min, max, ChannelKind::Integer)
    }

    /// A dimensionless 0/1 flag.
    pub fn binary(name: impl Into<String>) -> Self {
        Self::new(name, "", 0.0, 1.0, ChannelKind::Binary)
    }

    /// An 8-bit reading over `0..=255`.
    pub fn byte(name: impl Into<String>, unit: impl Into<String>) -> Self {
        Self::new(name, unit, 0.0, 255.0, ChannelKind::Byte)
    }

    /// Whether `value` lies in `[min, max]` (`false` for NaN).
    pub fn contains(&self, value: f64) -> bool {
        self.min <= value && value <= self.max
    }

    /// `value` clamped to `[min, max]` (NaN stays NaN).
    pub fn clamp(&self, value: f64) -> f64 {
        value.clamp(self.min, self.max)
    }

    fn validate(&self) -> Result<(), RobotError> {
        let name_ok = !self.name.is_empty()
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if !name_ok {
            return Err(RobotError::InvalidChannelName(self.name.clone()));
        }
        if !(self.min.is_finite() && self.max.is_finite() && self.min < self.max) {
            return Err(RobotError::InvalidRange {
                channel: self.name.clone(),
                min: self.min,
                max: self.max,
            });
        }
        if let Some(allowed) = self.kind.range_problem(self.min, self.max) {
            return Err(RobotError::RangeDoesNotFitKind {
                channel: self.name.clone(),
                kind: self.kind.as_str(),
                min: self.min,
                max: self.max,
                allowed,
            });
        }
        Ok(())
    }
}

/// A reading outside its channel's specified range, from [`Legend::out_of_range`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfRange<'a> {
    /// The channel's position in the legend (and in the observation).
    pub index: usize,
    pub channel: &'a ChannelSpec,
    pub value: f64,
}

/// The serialised form of a [`Legend`], validated by `TryFrom` on the way in.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LegendData {
    robot: String,
    channels: Vec<ChannelSpec>,
    cycle_seconds: f64,
}

/// The channels of one robot's observations, in order, and its sensor cycle.
///
/// Built only through [`Legend::new`] (or deserialised, which runs the same checks), so every
/// `Legend` has a non-empty robot name, unique valid channel names, finite ranges with
/// `min < max` that fit each channel's kind, and a finite cycle > 0.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "LegendData", into = "LegendData")]
pub struct Legend {
    robot: String,
    channels: Vec<ChannelSpec>,
    cycle_seconds: f64,
    index: HashMap<String, usize>,
}

impl PartialEq for Legend {
    fn eq(&self, other: &Self) -> bool {
        self.robot == other.robot
            && self.channels == other.channels
            && self.cycle_seconds == other.cycle_seconds
    }
}

impl TryFrom<LegendData> for Legend {
    type Error = RobotError;

    fn try_from(data: LegendData) -> Result<Self, RobotError> {
        Legend::new(data.robot, data.channels, data.cycle_seconds)
    }
}

impl From<Legend> for LegendData {
    fn from(legend: Legend) -> Self {
        LegendData {
            robot: legend.robot,
            channels: legend.channels,
            cycle_seconds: legend.cycle_seconds,
        }
    }
}

impl Legend {
    /// The legend of robot `robot`: `channels` in observation order, one sensor cycle every
    /// `cycle_seconds` seconds. Errors name the first bad value: an empty robot name, a bad or
    /// repeated channel name, a range that is not finite with `min < max` or does not fit its
    /// kind, a cycle that is not finite and > 0.
    pub fn new(
        robot: impl Into<String>,
        channels: Vec<ChannelSpec>,
        cycle_seconds: f64,
    ) -> Result<Self, RobotError> {
        let robot = robot.into();
        if robot.trim().is_empty() {
            return Err(RobotError::EmptyRobotName);
        }
        if !(cycle_seconds.is_finite() && cycle_seconds > 0.0) {
            return Err(RobotError::InvalidCycle(cycle_seconds));
        }
        let mut index = HashMap::with_capacity(channels.len());
        for (i, channel) in channels.iter().enumerate() {
            channel.validate()?;
            if index.insert(channel.name.clone(), i).is_some() {
                return Err(RobotError::DuplicateChannel(channel.name.clone()));
            }
        }
        Ok(Self {
            robot,
            channels,
            cycle_seconds,
            index,
        })
    }

    /// The robot's name (`"critterbot"`, `"create"`, …).
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// The channels, in observation order.
    pub fn channels(&self) -> &[ChannelSpec] {
        &self.channels
    }

    /// The number of channels: the length of every observation.
    pub fn len(&self) -> usize {
        self.channels.len()
    }

    /// Whether the legend has no channels.
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }

    /// The channels, in observation order.
    pub fn iter(&self) -> std::slice::Iter<'_, ChannelSpec> {
        self.channels.iter()
    }

    /// The channel names, in observation order.
    pub fn names(&self) -> impl ExactSizeIterator<Item = &str> + '_ {
        self.channels.iter().map(|c| c.name.as_str())
    }

    /// The length of one sensor cycle, in seconds.
    pub fn cycle_seconds(&self) -> f64 {
        self.cycle_seconds
    }

    /// The length of one sensor cycle.
    pub fn cycle(&self) -> Duration {
        Duration::from_secs_f64(self.cycle_seconds)
    }

    /// The position of channel `name`, or `None`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }

    /// The position of channel `name`, or an error that lists the known names.
    pub fn channel_index(&self, name: &str) -> Result<usize, RobotError> {
        self.index_of(name)
            .ok_or_else(|| RobotError::UnknownChannel {
                name: name.to_owned(),
                known: self.names().collect::<Vec<_>>().join(", "),
            })
    }

    /// The spec of channel `name`, or an error that lists the known names.
    pub fn channel(&self, name: &str) -> Result<&ChannelSpec, RobotError> {
        self.channel_index(name).map(|i| &self.channels[i])
    }

    /// The spec of the channel at position `index`, or `None`.
    pub fn get(&self, index: usize) -> Option<&ChannelSpec> {
        self.channels.get(index)
    }

    /// Checks that `observation` fits this legend: a finite time, one reading per channel, and
    /// every reading finite. The error names the first problem (the channel, for a NaN or
    /// infinite reading). Readings outside a channel's range are allowed: see
    /// [`out_of_range`](Self::out_of_range). Never panics.
    pub fn check(&self, observation: &Observation) -> Result<(), RobotError> {
        if !observation.time.is_finite() {
            return Err(RobotError::NonFiniteTime(observation.time));
        }
        if observation.values.len() != self.channels.len() {
            return Err(RobotError::WrongObservationLength {
                robot: self.robot.clone(),
                expected: self.channels.len(),
                got: observation.values.len(),
            });
        }
        for (channel, &value) in self.channels.iter().zip(&observation.values) {
            if !value.is_finite() {
                return Err(RobotError::NonFiniteReading {
                    channel: channel.name.clone(),
                    value,
                });
            }
        }
        Ok(())
    }

    /// The readings of `observation` that lie outside their channel's range (NaN included), in
    /// channel order. Only the readings that have a channel are looked at, so an observation of
    /// the wrong length is not an error here (that is [`check`](Self::check)'s job).
    pub fn out_of_range<'a>(&'a self, observation: &Observation) -> Vec<OutOfRange<'a>> {
        self.channels
            .iter()
            .zip(&observation.values)
            .enumerate()
            .filter(|(_, (channel, value))| !channel.contains(**value))
            .map(|(index, (channel, &value))| OutOfRange {
                index,
                channel,
                value,
            })
            .collect()
    }

    /// An observation at `time` with `values`, checked against this legend.
    pub fn observation(&self, time: f64, values: Vec<f64>) -> Result<Observation, RobotError> {
        let observation = Observation::new(time, values);
        self.check(&observation)?;
        Ok(observation)
    }
}

impl<'a> IntoIterator for &'a Legend {
    type Item = &'a ChannelSpec;
    type IntoIter = std::slice::Iter<'a, ChannelSpec>;

    fn into_iter(self) -> Self::IntoIter {
        self.channels.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two() -> Legend {
        Legend::new(
            "toy",
            vec![
                ChannelSpec::continuous("Speed", "m/s", -1.0, 1.0),
                ChannelSpec::binary("Bump"),
            ],
            0.1,
        )
        .unwrap()
    }

    #[test]
    fn lookups_by_name_and_position() {
        let legend = two();
        assert_eq!(legend.len(), 2);
        assert!(!legend.is_empty());
        assert_eq!(legend.index_of("Bump"), Some(1));
        assert_eq!(legend.index_of("bump"), None);
        assert_eq!(legend.channel("Speed").unwrap().unit, "m/s");
        assert_eq!(legend.get(1).unwrap().kind, ChannelKind::Binary);
        assert_eq!(legend.names().collect::<Vec<_>>(), ["Speed", "Bump"]);
        assert_eq!(legend.iter().count(), 2);
        assert_eq!((&legend).into_iter().count(), 2);
        assert_eq!(legend.cycle(), Duration::from_millis(100));
        let err = legend.channel_index("Light").unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown channel `Light` (known channels: Speed, Bump)"
        );
    }

    #[test]
    fn validation_names_the_bad_value() {
        let c = |name: &str, min, max| ChannelSpec::continuous(name, "", min, max);
        let err = Legend::new("toy", vec![c("a", 0.0, 1.0), c("a", 0.0, 2.0)], 0.1).unwrap_err();
        assert_eq!(err, RobotError::DuplicateChannel("a".into()));
        assert!(err.to_string().contains("`a`"));

        let err = Legend::new("toy", vec![c("a", 2.0, 1.0)], 0.1).unwrap_err();
        assert!(err.to_string().contains("[2, 1]"), "{err}");
        let err = Legend::new("toy", vec![c("a", 1.0, 1.0)], 0.1).unwrap_err();
        assert!(matches!(err, RobotError::InvalidRange { .. }));
        let err = Legend::new("toy", vec![c("a", f64::NEG_INFINITY, 1.0)], 0.1).unwrap_err();
        assert!(err.to_string().contains("-inf"), "{err}");
        let err = Legend::new("toy", vec![c("a", f64::NAN, 1.0)], 0.1).unwrap_err();
        assert!(err.to_string().contains("NaN"), "{err}");

        for cycle in [0.0, -0.01, f64::NAN, f64::INFINITY] {
            let err = Legend::new("toy", vec![], cycle).unwrap_err();
            assert!(err.to_string().contains(&cycle.to_string()), "{err}");
        }
        assert_eq!(
            Legend::new(" ", vec![], 0.1).unwrap_err(),
            RobotError::EmptyRobotName
        );
        for bad in ["", "has space", "comma,", "quote\""] {
            let err = Legend::new("toy", vec![c(bad, 0.0, 1.0)], 0.1).unwrap_err();
            assert_eq!(err, RobotError::InvalidChannelName(bad.into()));
        }
    }

    #[test]
    fn ranges_must_fit_the_kind() {
        let bad = [
            ChannelSpec::new("b", "", 0.0, 2.0, ChannelKind::Binary),
            ChannelSpec::new("y", "", 0.0, 256.0, ChannelKind::Byte),
            ChannelSpec::new("y", "", -1.0, 255.0, ChannelKind::Byte),
            ChannelSpec::new("i", "", 0.0, 1.5, ChannelKind::Integer),
        ];
        for spec in bad {
            let err = Legend::new("toy", vec![spec.clone()], 0.1).unwrap_err();
            assert!(
                matches!(&err, RobotError::RangeDoesNotFitKind { channel, .. } if *channel == spec.name),
                "{err}"
            );
            assert!(err.to_string().contains(spec.kind.as_str()), "{err}");
        }
        let good = ChannelSpec::new("y", "raw", 0.0, 100.0, ChannelKind::Byte);
        assert!(Legend::new("toy", vec![good], 0.1).is_ok());
    }

    #[test]
    fn check_reports_by_channel_name() {
        let legend = two();
        assert!(legend.check(&Observation::new(0.0, vec![0.5, 1.0])).is_ok());
        // Out of range is allowed by `check`.
        assert!(legend.check(&Observation::new(0.0, vec![7.0, 1.0])).is_ok());
        let err = legend
            .check(&Observation::new(0.0, vec![0.5, f64::NAN]))
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "channel `Bump` reads NaN, which is not a finite number"
        );
        let err = legend
            .check(&Observation::new(0.0, vec![f64::INFINITY, 0.0]))
            .unwrap_err();
        assert!(err.to_string().contains("`Speed` reads inf"), "{err}");
        let err = legend.check(&Observation::new(0.0, vec![0.5])).unwrap_err();
        assert_eq!(
            err,
            RobotError::WrongObservationLength {
                robot: "toy".into(),
                expected: 2,
                got: 1
            }
        );
        let err = legend
            .check(&Observation::new(f64::NAN, vec![0.5, 0.0]))
            .unwrap_err();
        assert!(matches!(err, RobotError::NonFiniteTime(t) if t.is_nan()));
        assert!(legend.observation(0.1, vec![0.0, 0.0]).is_ok());
        assert!(legend.observation(0.1, vec![0.0]).is_err());
    }

    #[test]
    fn out_of_range_lists_each_reading_outside() {
        let legend = two();
        let obs = Observation::new(0.0, vec![1.5, f64::NAN]);
        let out = legend.out_of_range(&obs);
        assert_eq!(out.len(), 2);
        assert_eq!((out[0].index, out[0].channel.name.as_str()), (0, "Speed"));
        assert_eq!(out[0].value, 1.5);
        assert!(out[1].value.is_nan());
        assert!(
            legend
                .out_of_range(&Observation::new(0.0, vec![1.0, 0.0]))
                .is_empty()
        );
        // Too short or too long: only readings with a channel count.
        assert_eq!(
            legend
                .out_of_range(&Observation::new(0.0, vec![-2.0]))
                .len(),
            1
        );
        assert!(
            legend
                .out_of_range(&Observation::new(0.0, vec![0.0, 0.0, 99.0]))
                .is_empty()
        );
    }

    #[test]
    fn serde_validates_on_the_way_in() {
        let legend = two();
        let json = serde_json::to_string(&legend).unwrap();
        assert!(json.contains("\"cycle_seconds\":0.1"), "{json}");
        assert!(json.contains("\"kind\":\"binary\""), "{json}");
        let back: Legend = serde_json::from_str(&json).unwrap();
        assert_eq!(back, legend);
        assert_eq!(back.index_of("Bump"), Some(1));

        let dup = json.replace("\"Speed\"", "\"Bump\"");
        let err = serde_json::from_str::<Legend>(&dup).unwrap_err();
        assert!(err.to_string().contains("`Bump` is listed twice"), "{err}");
    }

    #[test]
    fn spec_helpers() {
        let spec = ChannelSpec::continuous("x", "", -1.0, 1.0);
        assert!(spec.contains(1.0) && !spec.contains(1.01) && !spec.contains(f64::NAN));
        assert_eq!(spec.clamp(3.0), 1.0);
        assert_eq!(spec.clamp(-3.0), -1.0);
        assert_eq!(ChannelSpec::byte("y", "raw").max, 255.0);
        assert_eq!(ChannelKind::Integer.to_string(), "integer");
    }
}
