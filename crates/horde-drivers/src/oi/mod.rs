//! The iRobot Open Interface codec: commands, sensor packets, sensor replies and stream frames,
//! encoded to bytes and decoded from them, for the iRobot Create (Open Interface specification,
//! 2006) and the Create 2 / Roomba 600 (Open Interface specification, 2015).
//!
//! It depends on nothing but std, serde and thiserror: the serial driver and the virtual OI port
//! build on it, and the learning core never sees it.
//!
//! - [`Command`]: every command of both robots, [`Command::encode`] / [`Command::decode`] under
//!   a [`Dialect`], arguments checked against the specification.
//! - [`SENSOR_PACKETS`], [`SENSOR_GROUPS`]: the packet table; [`SensorReading`] /
//!   [`SensorValue`] decode and encode one packet's bytes.
//! - [`decode_sensor_reply`] / [`encode_sensor_reply`]: replies to Sensors and Query List.
//! - [`StreamParser`]: the incremental parser of stream frames; [`encode_stream_frame`].

/// Enumerations the Open Interface sends as one byte: for each, `ALL` lists its values in code
/// order and `TryFrom<u8>` reads one, an unknown code being [`OiError::OutOfRange`] for `field`.
macro_rules! byte_code_enum {
    ($(
        $(#[$meta:meta])*
        pub enum $name:ident (field: $field:literal, allowed: $allowed:literal) {
            $($variant:ident = $code:literal,)+
        }
    )+) => {$(
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum $name {
            $($variant = $code,)+
        }

        impl $name {
            /// Every value, in code order.
            pub const ALL: [$name; [$($code),+].len()] = [$($name::$variant),+];
        }

        impl TryFrom<u8> for $name {
            type Error = OiError;

            fn try_from(code: u8) -> Result<Self, OiError> {
                match code {
                    $($code => Ok($name::$variant),)+
                    _ => Err(OiError::OutOfRange {
                        field: $field,
                        value: i64::from(code),
                        allowed: $allowed,
                    }),
                }
            }
        }
    )+};
}

mod command;
mod dialect;
mod error;
mod packets;
mod reply;
mod stream;
mod value;

pub use command::{BaudRate, Command, DriveRadius, MAX_SCRIPT_LEN, Note, ScheduleTime};
pub use dialect::Dialect;
pub use error::OiError;
pub use packets::{
    FIRST_PACKET, GroupInfo, LAST_CREATE_PACKET, LAST_PACKET, PacketId, PacketInfo, PacketKind,
    SENSOR_GROUPS, SENSOR_PACKETS, Unit, group_info, is_known_packet, packet_info, packet_size,
};
pub use reply::{decode_sensor_reply, encode_sensor_reply, expand_packet_ids, sensor_reply_len};
pub use stream::{
    ChecksumAcceptance, ChecksumRule, Frame, MAX_FRAME_LEN, ParseEvent, STREAM_HEADER,
    StreamParser, decode_stream_frame, encode_stream_frame, encode_stream_frame_with_ids,
};
pub use value::{ChargingState, Encoding, OiMode, SensorReading, SensorValue};
