//! The sensor packet table: every packet id 7–58 with its size, signedness, name and unit, and
//! the group ids 0–6 and 100, 101, 106, 107 with their members and total sizes (Create OI
//! specification §"Sensor Packets"; Create 2 OI specification §"Sensor Packets" and its table of
//! packet groups).
//!
//! The Create answers packets 7–42 and groups 0–6; the Create 2 answers all of them. A few ids
//! mean different things on the two robots (14, 15, 17, 18, 24, 32, 33): the table carries both
//! names. Sizes and signedness are the same on both robots.
//!
//! Unsure, to check against the PDFs: whether packets 43 and 44 (encoder counts) are signed (the
//! table says signed, as the Create 2 specification's range −32768–32767 reads to me, but they
//! wrap around and some clients read them unsigned); whether packet 58 (stasis) has one bit or
//! two (the later Create 2 revision adds a "stasis disabled" bit 1). The groups 102–105 do not
//! exist as far as I know, so they are unknown ids here.

use serde::{Deserialize, Serialize};

use super::dialect::Dialect;
use super::error::OiError;
use super::value::Encoding;

/// The unit of a sensor packet's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Unit {
    /// No physical unit: a bitfield, a flag, a state code or a raw sensor signal.
    None,
    Millimetres,
    MillimetresPerSecond,
    Degrees,
    Millivolts,
    Milliamps,
    DegreesCelsius,
    MilliampHours,
    /// Raw wheel encoder counts.
    Counts,
}

impl Unit {
    /// The unit's symbol, empty for [`Unit::None`].
    pub fn symbol(self) -> &'static str {
        match self {
            Unit::None => "",
            Unit::Millimetres => "mm",
            Unit::MillimetresPerSecond => "mm/s",
            Unit::Degrees => "°",
            Unit::Millivolts => "mV",
            Unit::Milliamps => "mA",
            Unit::DegreesCelsius => "°C",
            Unit::MilliampHours => "mAh",
            Unit::Counts => "counts",
        }
    }
}

/// What a sensor packet's value means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PacketKind {
    /// A byte of independent bits (bumps, overcurrents, buttons, ...).
    Bits,
    /// 0 or 1.
    Flag,
    /// A small enumeration (charging state, OI mode).
    State,
    /// A code received over infrared (remote buttons, dock beams).
    Code,
    /// A number, in [`PacketInfo::unit`] (a raw signal where the unit is [`Unit::None`]).
    Quantity,
    /// A byte the robot sends but that carries nothing.
    Unused,
}

/// One sensor packet of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PacketInfo {
    pub id: u8,
    /// Its name in the Create 2 specification.
    pub name: &'static str,
    /// Its name in the Create specification (the same as `name` where the two agree).
    pub create_name: &'static str,
    pub encoding: Encoding,
    pub unit: Unit,
    pub kind: PacketKind,
}

impl PacketInfo {
    /// Bytes on the wire (1 or 2).
    pub fn size(&self) -> usize {
        self.encoding.size()
    }

    /// Whether its value is a two's-complement signed number.
    pub fn signed(&self) -> bool {
        self.encoding.signed()
    }

    /// The smallest value its encoding can carry.
    pub fn min(&self) -> i32 {
        self.encoding.min()
    }

    /// The largest value its encoding can carry.
    pub fn max(&self) -> i32 {
        self.encoding.max()
    }

    /// Whether the robot of this dialect answers it (the Create stops at 42).
    pub fn exists_in(&self, dialect: Dialect) -> bool {
        match dialect {
            Dialect::Create => self.id <= LAST_CREATE_PACKET,
            Dialect::Create2 => true,
        }
    }

    /// Its name on the robot of this dialect.
    pub fn name_in(&self, dialect: Dialect) -> &'static str {
        match dialect {
            Dialect::Create => self.create_name,
            Dialect::Create2 => self.name,
        }
    }
}

/// A group packet id: a contiguous run of single packets answered together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct GroupInfo {
    pub id: u8,
    /// First member packet id.
    pub first: u8,
    /// Last member packet id (inclusive).
    pub last: u8,
    /// Total bytes, as the specification states it.
    pub size: usize,
}

impl GroupInfo {
    /// Its member packet ids, in the order the robot sends them.
    pub fn members(&self) -> std::ops::RangeInclusive<u8> {
        self.first..=self.last
    }

    /// Whether the robot of this dialect answers it (the Create knows groups 0–6).
    pub fn exists_in(&self, dialect: Dialect) -> bool {
        match dialect {
            Dialect::Create => self.id <= 6,
            Dialect::Create2 => true,
        }
    }
}

/// The first single packet id.
pub const FIRST_PACKET: u8 = 7;
/// The last single packet id of the Create.
pub const LAST_CREATE_PACKET: u8 = 42;
/// The last single packet id of the Create 2.
pub const LAST_PACKET: u8 = 58;

/// The packets the Create calls otherwise than the Create 2.
const CREATE_NAMES: [(u8, &str); 6] = [
    (14, "low side driver and wheel overcurrents"),
    // Dirt detect on the Create 2 (0–255); unused on the Create.
    (15, "unused"),
    (17, "infrared byte"),
    (24, "battery temperature"),
    // Cargo bay digital inputs (bits 0–3, bit 4 the baud rate change pin) on the Create; one
    // unused byte on the Create 2.
    (32, "cargo bay digital inputs"),
    // Cargo bay analog signal (0–1023) on the Create; two unused bytes on the Create 2.
    (33, "cargo bay analog signal"),
];

/// Packet `id` as the Create 2 calls it, `name`, with its name on the Create from
/// [`CREATE_NAMES`] (the same where it is not listed there).
const fn packet(
    id: u8,
    name: &'static str,
    encoding: Encoding,
    unit: Unit,
    kind: PacketKind,
) -> PacketInfo {
    let mut create_name = name;
    let mut i = 0;
    while i < CREATE_NAMES.len() {
        if CREATE_NAMES[i].0 == id {
            create_name = CREATE_NAMES[i].1;
        }
        i += 1;
    }
    PacketInfo {
        id,
        name,
        create_name,
        encoding,
        unit,
        kind,
    }
}

use Encoding::{I8, I16, U8, U16};
use PacketKind::{Bits, Code, Flag, Quantity, State, Unused};

/// Every single sensor packet, ids 7 to 58 in order (`SENSOR_PACKETS[i].id == 7 + i`), one row
/// each: its id, name (on the Create 2), encoding, unit and kind.
#[rustfmt::skip]
pub const SENSOR_PACKETS: [PacketInfo; 52] = [
    packet(7,  "bumps and wheel drops",          U8,  Unit::None,                 Bits),
    packet(8,  "wall",                           U8,  Unit::None,                 Flag),
    packet(9,  "cliff left",                     U8,  Unit::None,                 Flag),
    packet(10, "cliff front left",               U8,  Unit::None,                 Flag),
    packet(11, "cliff front right",              U8,  Unit::None,                 Flag),
    packet(12, "cliff right",                    U8,  Unit::None,                 Flag),
    packet(13, "virtual wall",                   U8,  Unit::None,                 Flag),
    packet(14, "wheel overcurrents",             U8,  Unit::None,                 Bits),
    packet(15, "dirt detect",                    U8,  Unit::None,                 Quantity),
    packet(16, "unused",                         U8,  Unit::None,                 Unused),
    packet(17, "infrared character omni",        U8,  Unit::None,                 Code),
    packet(18, "buttons",                        U8,  Unit::None,                 Bits),
    packet(19, "distance",                       I16, Unit::Millimetres,          Quantity),
    packet(20, "angle",                          I16, Unit::Degrees,              Quantity),
    packet(21, "charging state",                 U8,  Unit::None,                 State),
    packet(22, "voltage",                        U16, Unit::Millivolts,           Quantity),
    packet(23, "current",                        I16, Unit::Milliamps,            Quantity),
    packet(24, "temperature",                    I8,  Unit::DegreesCelsius,       Quantity),
    packet(25, "battery charge",                 U16, Unit::MilliampHours,        Quantity),
    packet(26, "battery capacity",               U16, Unit::MilliampHours,        Quantity),
    packet(27, "wall signal",                    U16, Unit::None,                 Quantity),
    packet(28, "cliff left signal",              U16, Unit::None,                 Quantity),
    packet(29, "cliff front left signal",        U16, Unit::None,                 Quantity),
    packet(30, "cliff front right signal",       U16, Unit::None,                 Quantity),
    packet(31, "cliff right signal",             U16, Unit::None,                 Quantity),
    packet(32, "unused",                         U8,  Unit::None,                 Bits),
    packet(33, "unused",                         U16, Unit::None,                 Quantity),
    packet(34, "charging sources available",     U8,  Unit::None,                 Bits),
    packet(35, "oi mode",                        U8,  Unit::None,                 State),
    packet(36, "song number",                    U8,  Unit::None,                 Quantity),
    packet(37, "song playing",                   U8,  Unit::None,                 Flag),
    packet(38, "number of stream packets",       U8,  Unit::None,                 Quantity),
    packet(39, "requested velocity",             I16, Unit::MillimetresPerSecond, Quantity),
    packet(40, "requested radius",               I16, Unit::Millimetres,          Quantity),
    packet(41, "requested right velocity",       I16, Unit::MillimetresPerSecond, Quantity),
    packet(42, "requested left velocity",        I16, Unit::MillimetresPerSecond, Quantity),
    // The Create 2 superset; the Create has no packets past 42.
    packet(43, "left encoder counts",            I16, Unit::Counts,               Quantity),
    packet(44, "right encoder counts",           I16, Unit::Counts,               Quantity),
    packet(45, "light bumper",                   U8,  Unit::None,                 Bits),
    packet(46, "light bump left signal",         U16, Unit::None,                 Quantity),
    packet(47, "light bump front left signal",   U16, Unit::None,                 Quantity),
    packet(48, "light bump center left signal",  U16, Unit::None,                 Quantity),
    packet(49, "light bump center right signal", U16, Unit::None,                 Quantity),
    packet(50, "light bump front right signal",  U16, Unit::None,                 Quantity),
    packet(51, "light bump right signal",        U16, Unit::None,                 Quantity),
    packet(52, "infrared character left",        U8,  Unit::None,                 Code),
    packet(53, "infrared character right",       U8,  Unit::None,                 Code),
    packet(54, "left motor current",             I16, Unit::Milliamps,            Quantity),
    packet(55, "right motor current",            I16, Unit::Milliamps,            Quantity),
    packet(56, "main brush motor current",       I16, Unit::Milliamps,            Quantity),
    packet(57, "side brush motor current",       I16, Unit::Milliamps,            Quantity),
    packet(58, "stasis",                         U8,  Unit::None,                 Bits),
];

/// Every group packet id, with its members and the total size the specification states.
pub const SENSOR_GROUPS: [GroupInfo; 11] = [
    GroupInfo {
        id: 0,
        first: 7,
        last: 26,
        size: 26,
    },
    GroupInfo {
        id: 1,
        first: 7,
        last: 16,
        size: 10,
    },
    GroupInfo {
        id: 2,
        first: 17,
        last: 20,
        size: 6,
    },
    GroupInfo {
        id: 3,
        first: 21,
        last: 26,
        size: 10,
    },
    GroupInfo {
        id: 4,
        first: 27,
        last: 34,
        size: 14,
    },
    GroupInfo {
        id: 5,
        first: 35,
        last: 42,
        size: 12,
    },
    GroupInfo {
        id: 6,
        first: 7,
        last: 42,
        size: 52,
    },
    GroupInfo {
        id: 100,
        first: 7,
        last: 58,
        size: 80,
    },
    GroupInfo {
        id: 101,
        first: 43,
        last: 58,
        size: 28,
    },
    GroupInfo {
        id: 106,
        first: 46,
        last: 51,
        size: 12,
    },
    GroupInfo {
        id: 107,
        first: 54,
        last: 58,
        size: 9,
    },
];

/// The table entry of a single packet id (7–58), whatever the dialect.
pub fn packet_info(id: u8) -> Result<&'static PacketInfo, OiError> {
    id.checked_sub(FIRST_PACKET)
        .and_then(|i| SENSOR_PACKETS.get(usize::from(i)))
        .ok_or(OiError::UnknownPacket(id))
}

/// The table entry of a group packet id, whatever the dialect.
pub fn group_info(id: u8) -> Result<&'static GroupInfo, OiError> {
    SENSOR_GROUPS
        .iter()
        .find(|g| g.id == id)
        .ok_or(OiError::UnknownPacket(id))
}

/// A packet id as the robot of a dialect understands it: one packet or a group.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PacketId {
    Single(&'static PacketInfo),
    Group(&'static GroupInfo),
}

impl PacketId {
    /// Resolves `id` in `dialect`; ids the robot does not know are [`OiError::UnknownPacket`].
    pub fn resolve(id: u8, dialect: Dialect) -> Result<PacketId, OiError> {
        if let Ok(info) = packet_info(id) {
            if info.exists_in(dialect) {
                return Ok(PacketId::Single(info));
            }
        } else if let Ok(group) = group_info(id)
            && group.exists_in(dialect)
        {
            return Ok(PacketId::Group(group));
        }
        Err(OiError::UnknownPacket(id))
    }

    /// Bytes of its answer.
    pub fn size(&self) -> usize {
        match self {
            PacketId::Single(info) => info.size(),
            PacketId::Group(group) => group.size,
        }
    }

    /// The single packet ids its answer holds, in order.
    pub fn members(&self) -> std::ops::RangeInclusive<u8> {
        match self {
            PacketId::Single(info) => info.id..=info.id,
            PacketId::Group(group) => group.members(),
        }
    }
}

/// Bytes of the answer to packet id `id` (single or group) in `dialect`.
pub fn packet_size(id: u8, dialect: Dialect) -> Result<usize, OiError> {
    PacketId::resolve(id, dialect).map(|p| p.size())
}

/// Whether the robot of `dialect` answers packet id `id` (single or group).
pub fn is_known_packet(id: u8, dialect: Dialect) -> bool {
    PacketId::resolve(id, dialect).is_ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_in_id_order() {
        for (i, info) in SENSOR_PACKETS.iter().enumerate() {
            assert_eq!(usize::from(info.id), 7 + i);
            assert_eq!(packet_info(info.id).unwrap(), info);
        }
        assert_eq!(packet_info(6), Err(OiError::UnknownPacket(6)));
        assert_eq!(packet_info(59), Err(OiError::UnknownPacket(59)));
    }

    #[test]
    fn group_sizes_are_the_sums_of_their_members() {
        for group in &SENSOR_GROUPS {
            let sum: usize = group
                .members()
                .map(|id| packet_info(id).unwrap().size())
                .sum();
            assert_eq!(sum, group.size, "group {}", group.id);
        }
    }

    #[test]
    fn dialects_know_their_packets() {
        assert!(is_known_packet(42, Dialect::Create));
        assert!(!is_known_packet(43, Dialect::Create));
        assert!(is_known_packet(58, Dialect::Create2));
        assert!(is_known_packet(6, Dialect::Create));
        assert!(!is_known_packet(100, Dialect::Create));
        for id in [100, 101, 106, 107] {
            assert!(is_known_packet(id, Dialect::Create2));
        }
        for id in [59, 99, 102, 103, 104, 105, 108, 255] {
            assert_eq!(
                packet_size(id, Dialect::Create2),
                Err(OiError::UnknownPacket(id))
            );
        }
        assert_eq!(packet_size(6, Dialect::Create), Ok(52));
        assert_eq!(packet_size(100, Dialect::Create2), Ok(80));
        assert_eq!(
            packet_info(24).unwrap().name_in(Dialect::Create),
            "battery temperature"
        );
    }
}
