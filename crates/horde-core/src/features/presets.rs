//! Named feature specs, and the ring-pair helper they are written with.

use super::{FeatureSpec, TilingGroup};

/// The names of the feature presets, for [`preset`].
pub const PRESETS: &[&str] = &["critterbot-nexting"];

/// The feature spec called `name` (one of [`PRESETS`]), or `None`.
pub fn preset(name: &str) -> Option<FeatureSpec> {
    match name {
        "critterbot-nexting" => Some(critterbot_nexting()),
        _ => None,
    }
}

/// The 53 Critterbot channels that the nexting experiment's tile coding reads (thesis
/// Table 5.1), in the robot's order. `Thermal4`–`Thermal7` are listed but not tile-coded.
pub const CRITTERBOT_CHANNELS: [&str; 53] = [
    "IRDistance0",
    "IRDistance1",
    "IRDistance2",
    "IRDistance3",
    "IRDistance4",
    "IRDistance5",
    "IRDistance6",
    "IRDistance7",
    "IRDistance8",
    "IRDistance9",
    "Light0",
    "Light1",
    "Light2",
    "Light3",
    "IRLight0",
    "IRLight1",
    "IRLight2",
    "IRLight3",
    "IRLight4",
    "IRLight5",
    "IRLight6",
    "IRLight7",
    "Thermal0",
    "Thermal1",
    "Thermal2",
    "Thermal3",
    "Thermal4",
    "Thermal5",
    "Thermal6",
    "Thermal7",
    "RotationalVelocity",
    "MagneticX",
    "MagneticY",
    "MagneticZ",
    "AccelerationX",
    "AccelerationY",
    "AccelerationZ",
    "MotorSpeed0",
    "MotorSpeed1",
    "MotorSpeed2",
    "MotorVoltage0",
    "MotorVoltage1",
    "MotorVoltage2",
    "MotorCurrent0",
    "MotorCurrent1",
    "MotorCurrent2",
    "MotorTemperature0",
    "MotorTemperature1",
    "MotorTemperature2",
    "LastMotorRequest0",
    "LastMotorRequest1",
    "LastMotorRequest2",
    "OverheatingFlag",
];

/// The pairs `({prefix}{i}, {prefix}{(i + step) mod count})` for `i = 0..count`, around a ring of
/// `count` sensors named `{prefix}0`, `{prefix}1`, …: `step = 1` gives the neighbours ("2D"
/// tilings of Table 5.1), `step = 2` the second neighbours ("2D+1"). A ring of `count` sensors
/// gives `count` pairs (for `count = 3`, step 1: `(0, 1), (1, 2), (2, 0)`). When `step` is a
/// multiple of `count` each pair repeats one sensor.
pub fn ring_pairs(prefix: &str, count: usize, step: usize) -> Vec<[String; 2]> {
    (0..count)
        .map(|i| {
            [
                format!("{prefix}{i}"),
                format!("{prefix}{}", (i + step) % count),
            ]
        })
        .collect()
}

/// The sensors of one row of Table 5.1.
enum Sensors {
    /// `{prefix}0 .. {prefix}{count − 1}`, a ring for the 2-D tilings.
    Ring(&'static str, usize),
    /// Channels with names of their own, tiled one at a time.
    Named(&'static [&'static str]),
}

/// The shape of the tilings of one row of Table 5.1.
enum Shape {
    /// One group per sensor.
    OneD,
    /// One group per pair of neighbours on the ring ("2D").
    Neighbours,
    /// One group per pair of second neighbours on the ring ("2D+1").
    SecondNeighbours,
}

/// Table 5.1 of the thesis, one row per tiling shape: sensors, shape, intervals, tilings.
const NEXTING_TABLE: &[(Sensors, Shape, usize, usize)] = {
    use Sensors::{Named, Ring};
    use Shape::{Neighbours, OneD, SecondNeighbours};
    &[
        (Ring("IRDistance", 10), OneD, 8, 8),
        (Ring("IRDistance", 10), OneD, 2, 4),
        (Ring("IRDistance", 10), Neighbours, 4, 4),
        (Ring("IRDistance", 10), SecondNeighbours, 4, 4),
        (Ring("Light", 4), OneD, 4, 8),
        (Ring("Light", 4), Neighbours, 4, 1),
        (Ring("IRLight", 8), OneD, 8, 6),
        (Ring("IRLight", 8), OneD, 4, 1),
        (Ring("IRLight", 8), Neighbours, 8, 1),
        (Ring("IRLight", 8), SecondNeighbours, 8, 1),
        // The thesis coded only the first four of the eight thermal sensors.
        (Ring("Thermal", 4), OneD, 8, 4),
        (Named(&["RotationalVelocity"]), OneD, 8, 8),
        (Named(&["MagneticX", "MagneticY", "MagneticZ"]), OneD, 8, 8),
        (
            Named(&["AccelerationX", "AccelerationY", "AccelerationZ"]),
            OneD,
            8,
            8,
        ),
        (Ring("MotorSpeed", 3), OneD, 8, 4),
        (Ring("MotorSpeed", 3), Neighbours, 8, 8),
        (Ring("MotorVoltage", 3), OneD, 8, 2),
        (Ring("MotorCurrent", 3), OneD, 8, 2),
        (Ring("MotorTemperature", 3), OneD, 4, 4),
        (Ring("LastMotorRequest", 3), OneD, 6, 4),
        (Named(&["OverheatingFlag"]), OneD, 2, 4),
    ]
};

/// The tile coding of the Critterbot nexting experiment (SPEC §4, thesis Table 5.1): 456 tilings
/// over the [`CRITTERBOT_CHANNELS`] plus a bias feature, so `n = 6065` features of which exactly
/// 457 are active. Ranges come from the channel list given to [`FeatureSpec::build`].
pub fn critterbot_nexting() -> FeatureSpec {
    let mut groups = Vec::new();
    for (sensors, shape, intervals, tilings) in NEXTING_TABLE {
        let (intervals, tilings) = (*intervals, *tilings);
        let step = match shape {
            Shape::OneD => {
                let names: Vec<String> = match sensors {
                    Sensors::Ring(prefix, count) => {
                        (0..*count).map(|i| format!("{prefix}{i}")).collect()
                    }
                    Sensors::Named(names) => names.iter().map(|s| s.to_string()).collect(),
                };
                groups.extend(
                    names
                        .into_iter()
                        .map(|name| TilingGroup::new([name], intervals, tilings)),
                );
                continue;
            }
            Shape::Neighbours => 1,
            Shape::SecondNeighbours => 2,
        };
        let Sensors::Ring(prefix, count) = sensors else {
            unreachable!("2-D rows of the table are rings");
        };
        groups.extend(
            ring_pairs(prefix, *count, step)
                .into_iter()
                .map(|pair| TilingGroup::new(pair, intervals, tilings)),
        );
    }
    FeatureSpec {
        groups,
        pass_through: Vec::new(),
        bias: true,
    }
}

#[cfg(test)]
mod tests {
    use super::super::ChannelRange;
    use super::*;

    #[test]
    fn ring_pairs_wrap_around() {
        let pairs = |step| -> Vec<[String; 2]> { ring_pairs("M", 3, step) };
        let expect = |v: [[&str; 2]; 3]| v.map(|p| p.map(String::from)).to_vec();
        assert_eq!(pairs(1), expect([["M0", "M1"], ["M1", "M2"], ["M2", "M0"]]));
        assert_eq!(pairs(2), expect([["M0", "M2"], ["M1", "M0"], ["M2", "M1"]]));
        assert_eq!(
            ring_pairs("IRDistance", 10, 2)[9],
            ["IRDistance9", "IRDistance1"]
        );
    }

    #[test]
    fn nexting_preset_matches_table_5_1() {
        let spec = preset("critterbot-nexting").unwrap();
        assert_eq!(spec, critterbot_nexting());
        assert!(preset("nexting").is_none());
        let tilings: usize = spec.groups.iter().map(|g| g.tilings).sum();
        assert_eq!(tilings, 456);
        let tiles: usize = spec
            .groups
            .iter()
            .map(|g| g.intervals.pow(g.inputs.len() as u32) * g.tilings)
            .sum();
        assert_eq!(tiles, 6064);
        // Every input is a Critterbot channel; Thermal4..7 are the only ones left out.
        let mut unused: Vec<&str> = CRITTERBOT_CHANNELS.to_vec();
        for name in spec.groups.iter().flat_map(|g| &g.inputs) {
            assert!(CRITTERBOT_CHANNELS.contains(&name.as_str()), "{name}");
            unused.retain(|c| c != name);
        }
        assert_eq!(unused, ["Thermal4", "Thermal5", "Thermal6", "Thermal7"]);

        let legend: Vec<ChannelRange> = CRITTERBOT_CHANNELS
            .iter()
            .map(|&c| ChannelRange::new(c, -1.0, 1.0))
            .collect();
        let f = spec.build(&legend, &[]).unwrap();
        assert_eq!((f.n(), f.active_count()), (6065, Some(457)));
    }
}
