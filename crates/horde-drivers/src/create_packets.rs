//! Between the Create's legend and its Open Interface packets (Create OI specification, "Sensor
//! Packets"; thesis §3.2): which packets a driver streams, how a packet's value fills the legend's
//! channels (one channel per bit of a bit-field packet), and back, for a virtual Create that
//! answers from an observation.
//!
//! Two kinds of channel are no packet: `BumpBoth` is both bumpers at once, and the measured wheel
//! velocities come from the odometry, `Distance` (mm) and `Angle` (degrees) over the time they
//! cover: `d_left = Distance − θ·b/2`, `d_right = Distance + θ·b/2` with θ in radians and the
//! wheel base b = [`CREATE_WHEEL_BASE_MM`] (the OI computes the angle from the same base).

use crate::oi::{SensorReading, packet_info};
use horde_robot::{ActionSet, Command, Legend, RobotError};

/// The packets a driver streams for the Create's legend, in packet order.
pub const CREATE_STREAM_PACKETS: [u8; 27] = [
    7, 8, 9, 10, 11, 12, 13, 14, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 34,
    35, 41, 42,
];

/// The distance between the Create's wheels, mm (the OI's angle is `(d_right − d_left) / 258`
/// radians).
pub const CREATE_WHEEL_BASE_MM: f64 = 258.0;

/// How one packet fills channels.
#[derive(Clone, Debug)]
enum Field {
    /// Each (bit, channel) pair: the channel reads 1 when the bit is set.
    Bits(Vec<(u8, usize)>),
    /// The packet's number is the channel's reading.
    Value(usize),
}

/// The channels of a legend that hold the Create's packets, looked up once.
#[derive(Clone, Debug)]
pub struct CreateChannels {
    fields: Vec<(u8, Field)>,
    pub(crate) bump_left: usize,
    pub(crate) bump_right: usize,
    pub(crate) bump_both: usize,
    pub(crate) distance: usize,
    pub(crate) angle: usize,
    pub(crate) left_velocity: usize,
    pub(crate) right_velocity: usize,
    pub(crate) requested_left: usize,
    pub(crate) requested_right: usize,
    pub(crate) oi_mode: usize,
    /// The channels whose reading 1 makes Safe mode stop the wheels: the wheel drops and cliffs.
    pub(crate) safety: Vec<usize>,
    len: usize,
}

impl CreateChannels {
    /// Looks up every channel of [`horde_robot::create_legend`] in `legend`; a legend that lacks
    /// one is [`RobotError::UnknownChannel`].
    pub fn new(legend: &Legend) -> Result<CreateChannels, RobotError> {
        let at = |name: &str| legend.channel_index(name);
        let bits = |pairs: &[(u8, &str)]| -> Result<Field, RobotError> {
            let mut out = Vec::with_capacity(pairs.len());
            for &(bit, name) in pairs {
                out.push((bit, at(name)?));
            }
            Ok(Field::Bits(out))
        };
        let value = |name: &str| at(name).map(Field::Value);
        let fields = vec![
            (
                7,
                bits(&[
                    (0, "BumpRight"),
                    (1, "BumpLeft"),
                    (2, "WheelDropRight"),
                    (3, "WheelDropLeft"),
                    (4, "WheelDropCaster"),
                ])?,
            ),
            (8, value("Wall")?),
            (9, value("CliffLeft")?),
            (10, value("CliffFrontLeft")?),
            (11, value("CliffFrontRight")?),
            (12, value("CliffRight")?),
            (13, value("VirtualWall")?),
            (
                14,
                bits(&[(3, "OvercurrentRightWheel"), (4, "OvercurrentLeftWheel")])?,
            ),
            (17, value("IRByte")?),
            (18, bits(&[(0, "ButtonPlay"), (2, "ButtonAdvance")])?),
            (19, value("Distance")?),
            (20, value("Angle")?),
            (21, value("ChargingState")?),
            (22, value("BatteryVoltage")?),
            (23, value("BatteryCurrent")?),
            (24, value("BatteryTemperature")?),
            (25, value("BatteryCharge")?),
            (26, value("BatteryCapacity")?),
            (27, value("WallSignal")?),
            (28, value("CliffLeftSignal")?),
            (29, value("CliffFrontLeftSignal")?),
            (30, value("CliffFrontRightSignal")?),
            (31, value("CliffRightSignal")?),
            (
                34,
                bits(&[(0, "ChargingSourceInternal"), (1, "ChargingSourceHomeBase")])?,
            ),
            (35, value("OIMode")?),
            (41, value("RequestedRightVelocity")?),
            (42, value("RequestedLeftVelocity")?),
        ];
        let safety = [
            "WheelDropRight",
            "WheelDropLeft",
            "WheelDropCaster",
            "CliffLeft",
            "CliffFrontLeft",
            "CliffFrontRight",
            "CliffRight",
        ]
        .iter()
        .map(|name| at(name))
        .collect::<Result<Vec<_>, _>>()?;
        Ok(CreateChannels {
            fields,
            bump_left: at("BumpLeft")?,
            bump_right: at("BumpRight")?,
            bump_both: at("BumpBoth")?,
            distance: at("Distance")?,
            angle: at("Angle")?,
            left_velocity: at("LeftWheelVelocity")?,
            right_velocity: at("RightWheelVelocity")?,
            requested_left: at("RequestedLeftVelocity")?,
            requested_right: at("RequestedRightVelocity")?,
            oi_mode: at("OIMode")?,
            safety,
            len: legend.len(),
        })
    }

    /// How many readings an observation of the legend holds.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the legend has no channels (never, for a Create legend).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    fn field(&self, id: u8) -> Option<&Field> {
        self.fields.iter().find(|(i, _)| *i == id).map(|(_, f)| f)
    }

    /// Writes the channels that packet `reading` fills into `values` (legend order). A packet
    /// that no channel holds (15, 16, 32, 33, 36–40) changes nothing.
    pub fn apply(&self, reading: &SensorReading, values: &mut [f64]) {
        let number = reading.value.as_i32();
        match self.field(reading.id) {
            Some(Field::Bits(bits)) => {
                for &(bit, channel) in bits {
                    values[channel] = f64::from((number >> bit) & 1);
                }
            }
            Some(Field::Value(channel)) => values[*channel] = f64::from(number),
            None => {}
        }
    }

    /// Sets `BumpBoth` from the two bumpers.
    pub fn derive_bump_both(&self, values: &mut [f64]) {
        values[self.bump_both] =
            f64::from(values[self.bump_left] >= 0.5 && values[self.bump_right] >= 0.5);
    }

    /// The measured wheel velocities (mm/s, left and right) that odometry of `distance_mm` and
    /// `angle_deg` over `seconds` means.
    pub fn wheel_velocities(distance_mm: f64, angle_deg: f64, seconds: f64) -> (f64, f64) {
        if seconds <= 0.0 {
            return (0.0, 0.0);
        }
        let half_turn = angle_deg.to_radians() * CREATE_WHEEL_BASE_MM / 2.0;
        (
            (distance_mm - half_turn) / seconds,
            (distance_mm + half_turn) / seconds,
        )
    }

    /// The number packet `id` carries for the readings `values` (legend order), rounded and
    /// clamped to the packet's encoding. A packet of the Create that no channel holds reads 0,
    /// except 39 (the requested velocity: the mean of the two wheels' requests) and 40 (the
    /// requested radius: straight).
    pub fn packet_number(&self, id: u8, values: &[f64]) -> i32 {
        let number = match self.field(id) {
            Some(Field::Bits(bits)) => bits
                .iter()
                .filter(|(_, channel)| values[*channel] >= 0.5)
                .fold(0, |acc, (bit, _)| acc | (1 << bit)),
            Some(Field::Value(channel)) => round(values[*channel]),
            None => match id {
                39 => round((values[self.requested_left] + values[self.requested_right]) / 2.0),
                40 => i32::from(i16::MAX),
                _ => 0,
            },
        };
        match packet_info(id) {
            Ok(info) => number.clamp(info.min(), info.max()),
            Err(_) => 0,
        }
    }

    /// The reading of single packet `id` for `values`; `None` for an id that is no single packet.
    pub fn reading(&self, id: u8, values: &[f64]) -> Option<SensorReading> {
        SensorReading::new(id, self.packet_number(id, values)).ok()
    }
}

/// The wheel velocities (left, right, mm/s) that `command` asks `robot` for: a Drive Direct
/// command, or a discrete action of `actions` that is one. Errors: an action out of range, a
/// value that is not finite, another mode.
pub(crate) fn drive_direct_of(
    actions: &ActionSet,
    command: &Command,
    robot: &str,
) -> Result<(f64, f64), RobotError> {
    let command = actions.resolve(command)?;
    command.check()?;
    match *command {
        Command::DriveDirect { left, right } => Ok((left, right)),
        _ => Err(RobotError::UnsupportedCommand {
            robot: robot.to_owned(),
            mode: command.mode(),
            supported: "drive_direct".into(),
        }),
    }
}

fn round(value: f64) -> i32 {
    if value.is_finite() {
        value
            .round()
            .clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use horde_robot::create_legend;

    #[test]
    fn packets_round_trip_through_the_channels() {
        let legend = create_legend();
        let channels = CreateChannels::new(&legend).unwrap();
        let mut values = vec![0.0; legend.len()];
        values[legend.index_of("BumpLeft").unwrap()] = 1.0;
        values[legend.index_of("WheelDropCaster").unwrap()] = 1.0;
        values[legend.index_of("Distance").unwrap()] = -12.4;
        values[legend.index_of("BatteryVoltage").unwrap()] = 70000.0;
        values[legend.index_of("ChargingSourceHomeBase").unwrap()] = 1.0;
        let bumps = channels.reading(7, &values).unwrap();
        assert_eq!(bumps.value.as_i32(), 0b1_0010);
        assert_eq!(channels.packet_number(19, &values), -12);
        assert_eq!(channels.packet_number(22, &values), 65535, "clamped");
        assert_eq!(channels.packet_number(34, &values), 0b10);
        let mut back = vec![0.0; legend.len()];
        for id in CREATE_STREAM_PACKETS {
            channels.apply(&channels.reading(id, &values).unwrap(), &mut back);
        }
        assert_eq!(back[legend.index_of("BumpLeft").unwrap()], 1.0);
        assert_eq!(back[legend.index_of("BumpRight").unwrap()], 0.0);
        assert_eq!(back[legend.index_of("WheelDropCaster").unwrap()], 1.0);
        assert_eq!(back[legend.index_of("Distance").unwrap()], -12.0);
        assert_eq!(
            back[legend.index_of("ChargingSourceHomeBase").unwrap()],
            1.0
        );
        assert_eq!(
            back[legend.index_of("ChargingSourceInternal").unwrap()],
            0.0
        );
    }

    #[test]
    fn odometry_gives_wheel_velocities() {
        // 3 mm straight in 15 ms: 200 mm/s on both wheels.
        let (l, r) = CreateChannels::wheel_velocities(3.0, 0.0, 0.015);
        assert!((l - 200.0).abs() < 1e-9 && (r - 200.0).abs() < 1e-9);
        // Turning in place counter-clockwise: the right wheel forward.
        let (l, r) = CreateChannels::wheel_velocities(0.0, 10.0, 0.1);
        assert!(l < 0.0 && r > 0.0 && (l + r).abs() < 1e-9);
        let expected = 10f64.to_radians() * 129.0 / 0.1;
        assert!((r - expected).abs() < 1e-9);
    }

    #[test]
    fn a_legend_without_the_create_channels_is_refused() {
        let legend = horde_robot::critterbot_legend();
        assert!(matches!(
            CreateChannels::new(&legend),
            Err(RobotError::UnknownChannel { .. })
        ));
    }
}
