//! The iRobot Create as the learner sees it (thesis §3.2, §6.2.2, §9): the legend of
//! its sensor packets, streamed every 15 ms, and its discrete actions as Drive Direct commands.
//!
//! Channels follow the iRobot Create Open Interface (OI) sensor packets, in packet-ID order, one
//! channel per bit of a bit-field packet, with the OI's units and ranges: a driver can fill an
//! observation straight from a parsed stream. Two kinds of channel are not OI packets: the
//! thesis's virtual `BumpBoth` (both bumpers pressed, thesis Fig. 3.1), and the measured wheel
//! velocities `LeftWheelVelocity`/`RightWheelVelocity` (the original Create's OI reports only
//! odometry: a driver derives them from `Distance`/`Angle`, and the simulator reports them
//! directly). The camera (Ch. 9) is not a channel: images travel beside observations.

use super::command::{ActionSet, Command};
use super::legend::{ChannelSpec, Legend};

/// The iRobot Create's body, wheels and sensor mounts: `urdf/create.urdf` (the simulator's
/// model and a renderer's looks both read it).
pub const CREATE_URDF: &str = include_str!("../../../urdf/create.urdf");

/// The Create's stream period: the OI sends a stream packet every 15 ms.
pub const CREATE_CYCLE_SECONDS: f64 = 0.015;

/// The largest wheel velocity the OI accepts, mm/s (0.5 m/s, thesis Fig. 3.1).
pub const CREATE_MAX_WHEEL_VELOCITY: f64 = 500.0;

/// Both wheels' velocity in [`create_actions`]' `forward` and `backward`, mm/s.
pub const CREATE_DRIVE_VELOCITY: f64 = 200.0;

/// Each wheel's velocity, in opposite directions, in [`create_actions`]' rotations, mm/s.
pub const CREATE_ROTATE_VELOCITY: f64 = 100.0;

/// The Create's legend: 37 channels every 15 ms (see the module docs).
pub fn create_legend() -> Legend {
    let signed16 = (-32768.0, 32767.0);
    let word = (0.0, 65535.0);
    let c = vec![
        // Packet 7, bumps and wheel drops: bits 0–4.
        ChannelSpec::binary("BumpRight"),
        ChannelSpec::binary("BumpLeft"),
        // The thesis's virtual sensor: both bumpers at once.
        ChannelSpec::binary("BumpBoth"),
        ChannelSpec::binary("WheelDropRight"),
        ChannelSpec::binary("WheelDropLeft"),
        ChannelSpec::binary("WheelDropCaster"),
        // Packet 8: the side wall sensor sees a wall (a threshold on WallSignal).
        ChannelSpec::binary("Wall"),
        // Packets 9–12: the four downward IR sensors see a drop-off.
        ChannelSpec::binary("CliffLeft"),
        ChannelSpec::binary("CliffFrontLeft"),
        ChannelSpec::binary("CliffFrontRight"),
        ChannelSpec::binary("CliffRight"),
        // Packet 13: a Virtual Wall beacon is seen.
        ChannelSpec::binary("VirtualWall"),
        // Packet 14, overcurrents: bits 4 (left wheel) and 3 (right wheel).
        ChannelSpec::binary("OvercurrentLeftWheel"),
        ChannelSpec::binary("OvercurrentRightWheel"),
        // Packet 17: the byte received by the omnidirectional IR receiver (the dock's beacon,
        // the remote's buttons; 255 when nothing is received).
        ChannelSpec::byte("IRByte", ""),
        // Packet 18, buttons: bits 0 (Play) and 2 (Advance).
        ChannelSpec::binary("ButtonPlay"),
        ChannelSpec::binary("ButtonAdvance"),
        // Packet 19: distance travelled since the last packet, mm, signed 16-bit (forward > 0).
        ChannelSpec::integer("Distance", "mm", signed16.0, signed16.1),
        // Packet 20: angle turned since the last packet, degrees, signed 16-bit
        // (counter-clockwise > 0).
        ChannelSpec::integer("Angle", "deg", signed16.0, signed16.1),
        // Packet 21: 0 not charging, 1 reconditioning, 2 full, 3 trickle, 4 waiting, 5 fault.
        ChannelSpec::integer("ChargingState", "", 0.0, 5.0),
        // Packet 22: battery voltage, mV, unsigned 16-bit.
        ChannelSpec::integer("BatteryVoltage", "mV", word.0, word.1),
        // Packet 23: battery current, mA, signed 16-bit (< 0 discharging); a load in the cargo
        // bay raises it when rotating (thesis §9).
        ChannelSpec::integer("BatteryCurrent", "mA", signed16.0, signed16.1),
        // Packet 24: battery temperature, °C, signed 8-bit.
        ChannelSpec::integer("BatteryTemperature", "degC", -128.0, 127.0),
        // Packets 25–26: battery charge and its estimated capacity, mAh, unsigned 16-bit.
        ChannelSpec::integer("BatteryCharge", "mAh", word.0, word.1),
        ChannelSpec::integer("BatteryCapacity", "mAh", word.0, word.1),
        // Packet 27: the side wall sensor's signal strength, 12-bit.
        ChannelSpec::integer("WallSignal", "raw", 0.0, 4095.0),
        // Packets 28–31: the cliff sensors' signal strengths, 12-bit (they also see the black
        // tape on the floor, thesis §6.2.2).
        ChannelSpec::integer("CliffLeftSignal", "raw", 0.0, 4095.0),
        ChannelSpec::integer("CliffFrontLeftSignal", "raw", 0.0, 4095.0),
        ChannelSpec::integer("CliffFrontRightSignal", "raw", 0.0, 4095.0),
        ChannelSpec::integer("CliffRightSignal", "raw", 0.0, 4095.0),
        // Packet 34, charging sources available: bits 1 (home base) and 0 (internal charger).
        ChannelSpec::binary("ChargingSourceHomeBase"),
        ChannelSpec::binary("ChargingSourceInternal"),
        // Packet 35: OI mode, 0 off, 1 passive, 2 safe, 3 full.
        ChannelSpec::integer("OIMode", "", 0.0, 3.0),
        // Packets 41–42: the wheel velocities last requested (Drive Direct), mm/s.
        ChannelSpec::integer(
            "RequestedRightVelocity",
            "mm/s",
            -CREATE_MAX_WHEEL_VELOCITY,
            CREATE_MAX_WHEEL_VELOCITY,
        ),
        ChannelSpec::integer(
            "RequestedLeftVelocity",
            "mm/s",
            -CREATE_MAX_WHEEL_VELOCITY,
            CREATE_MAX_WHEEL_VELOCITY,
        ),
        // Not OI packets: the measured wheel velocities, mm/s (see the module docs).
        ChannelSpec::continuous(
            "LeftWheelVelocity",
            "mm/s",
            -CREATE_MAX_WHEEL_VELOCITY,
            CREATE_MAX_WHEEL_VELOCITY,
        ),
        ChannelSpec::continuous(
            "RightWheelVelocity",
            "mm/s",
            -CREATE_MAX_WHEEL_VELOCITY,
            CREATE_MAX_WHEEL_VELOCITY,
        ),
    ];
    Legend::new("create", c, CREATE_CYCLE_SECONDS)
        .expect("the Create legend is valid (checked by its tests)")
}

/// The Create's discrete actions (thesis §6.2.2, §9), as Drive Direct commands: `forward` and
/// `backward` at [`CREATE_DRIVE_VELOCITY`] on both wheels; `rotate_left` (counter-clockwise)
/// and `rotate_right` (clockwise) in place at [`CREATE_ROTATE_VELOCITY`]; `stop`.
pub fn create_actions() -> ActionSet {
    let (d, r) = (CREATE_DRIVE_VELOCITY, CREATE_ROTATE_VELOCITY);
    let drive = |left, right| Command::DriveDirect { left, right };
    ActionSet::from_pairs([
        ("forward", drive(d, d)),
        ("backward", drive(-d, -d)),
        ("rotate_left", drive(-r, r)),
        ("rotate_right", drive(r, -r)),
        ("stop", drive(0.0, 0.0)),
    ])
    .expect("the Create actions are valid (checked by their tests)")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ChannelKind;

    #[test]
    fn legend_is_valid() {
        let legend = create_legend();
        assert_eq!(legend.robot(), "create");
        assert_eq!(legend.len(), 37);
        assert_eq!(legend.cycle_seconds(), 0.015);
        for name in [
            "BumpRight",
            "BumpLeft",
            "WheelDropLeft",
            "Wall",
            "CliffLeft",
            "IRByte",
            "Distance",
            "Angle",
            "BatteryVoltage",
            "BatteryCurrent",
            "BatteryCharge",
            "BatteryCapacity",
            "WallSignal",
            "CliffLeftSignal",
            "LeftWheelVelocity",
            "RightWheelVelocity",
        ] {
            assert!(legend.index_of(name).is_some(), "{name}");
        }
        let current = legend.channel("BatteryCurrent").unwrap();
        assert_eq!((current.min, current.max), (-32768.0, 32767.0));
        assert_eq!(legend.channel("IRByte").unwrap().kind, ChannelKind::Byte);
    }

    #[test]
    fn actions_stay_within_the_oi_limits() {
        let set = create_actions();
        assert_eq!(set.len(), 5);
        for c in set.commands() {
            assert_eq!(c.mode(), "drive_direct");
            assert!(
                c.values()
                    .iter()
                    .all(|v| v.abs() <= CREATE_MAX_WHEEL_VELOCITY)
            );
        }
        // Counter-clockwise: the right wheel runs forward.
        assert_eq!(
            set.command(set.index_of("rotate_left").unwrap()),
            Some(&Command::DriveDirect {
                left: -100.0,
                right: 100.0
            })
        );
    }
}
