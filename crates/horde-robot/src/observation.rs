//! One tick's readings: an [`Observation`] is a timestamp and one `f64` per channel of the
//! robot's [`Legend`](super::Legend), in the legend's order. It carries no names of its own, so
//! it costs one allocation per tick; the legend gives the readings their meaning.

use serde::{Deserialize, Serialize};

use super::error::RobotError;
use super::legend::Legend;

/// The readings of every channel at one instant.
///
/// `time` is in seconds since the robot started (the first observation of a run need not be at
/// 0: a log may start part-way). `values[i]` is the reading of the legend's channel `i`. An
/// observation is only meaningful next to its legend; [`Legend::check`] says whether they fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observation {
    pub time: f64,
    pub values: Vec<f64>,
}

impl Observation {
    /// The readings `values` taken at `time` seconds.
    pub fn new(time: f64, values: Vec<f64>) -> Self {
        Self { time, values }
    }

    /// The reading of channel `name` of `legend`. Errors: the name is unknown (the message lists
    /// the known names), or this observation is too short to hold that channel.
    pub fn get(&self, legend: &Legend, name: &str) -> Result<f64, RobotError> {
        let index = legend.channel_index(name)?;
        self.values
            .get(index)
            .copied()
            .ok_or_else(|| RobotError::WrongObservationLength {
                robot: legend.robot().to_owned(),
                expected: legend.len(),
                got: self.values.len(),
            })
    }

    /// The number of readings.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether there are no readings.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ChannelSpec;

    #[test]
    fn get_by_name() {
        let legend = Legend::new(
            "toy",
            vec![
                ChannelSpec::continuous("A", "", 0.0, 1.0),
                ChannelSpec::continuous("B", "", 0.0, 1.0),
            ],
            0.01,
        )
        .unwrap();
        let obs = Observation::new(0.5, vec![0.25, 0.75]);
        assert_eq!(obs.get(&legend, "B").unwrap(), 0.75);
        assert_eq!(obs.len(), 2);
        assert!(!obs.is_empty());
        let err = obs.get(&legend, "C").unwrap_err();
        assert!(err.to_string().contains("known channels: A, B"), "{err}");
        let short = Observation::new(0.5, vec![0.25]);
        assert!(matches!(
            short.get(&legend, "B"),
            Err(RobotError::WrongObservationLength {
                expected: 2,
                got: 1,
                ..
            })
        ));
    }

    #[test]
    fn serde_round_trip() {
        let obs = Observation::new(1.25, vec![0.0, -3.5, 1e9]);
        let json = serde_json::to_string(&obs).unwrap();
        assert_eq!(json, r#"{"time":1.25,"values":[0.0,-3.5,1000000000.0]}"#);
        assert_eq!(serde_json::from_str::<Observation>(&json).unwrap(), obs);
    }
}
