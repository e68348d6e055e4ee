//! The errors of the Open Interface codec. Every message carries the offending byte, value or
//! packet id, so a log line is enough to find the bad command or frame.

use thiserror::Error;

use super::dialect::Dialect;
use super::value::Encoding;

/// Everything that can go wrong while encoding or decoding Open Interface bytes.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum OiError {
    /// A command argument or sensor value lies outside what the specification allows.
    #[error("{field} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        field: &'static str,
        value: i64,
        allowed: &'static str,
    },
    /// The first byte of a command is not an opcode of this dialect.
    #[error("unknown opcode {opcode} for the {dialect} Open Interface")]
    UnknownOpcode { opcode: u8, dialect: Dialect },
    /// The command exists, but not on this robot.
    #[error("the {command} command (opcode {opcode}) does not exist on the {dialect}")]
    NotInDialect {
        command: &'static str,
        opcode: u8,
        dialect: Dialect,
    },
    /// A sensor packet id that is neither a packet nor a group of this dialect.
    #[error("unknown sensor packet id {0}")]
    UnknownPacket(u8),
    /// Fewer bytes than the thing being decoded needs.
    #[error("truncated {what}: needs {needed} bytes, {available} available")]
    Truncated {
        what: &'static str,
        needed: usize,
        available: usize,
    },
    /// A sensor value of the wrong width or signedness for its packet.
    #[error("sensor packet {id} holds {expected:?} values, not {found:?}")]
    ValueEncoding {
        id: u8,
        expected: Encoding,
        found: Encoding,
    },
    /// A sensor reply whose length does not match the packets requested.
    #[error("sensor reply of {found} bytes, but the packets requested make {expected}")]
    ReplyLength { expected: usize, found: usize },
    /// Readings whose ids are not those the requested packet ids expand into.
    #[error(
        "readings of packets {found:?} do not match the requested packets, which expand to {expected:?}"
    )]
    ReadingsMismatch { expected: Vec<u8>, found: Vec<u8> },
    /// A stream frame that does not start with the header byte 19.
    #[error("stream frame starts with {0}, not the header 19")]
    BadHeader(u8),
    /// A stream frame whose checksum byte is wrong.
    #[error("stream frame checksum is {found}, expected {expected}")]
    BadChecksum { expected: u8, found: u8 },
    /// A stream frame whose byte count disagrees with the sizes of the packets it names.
    #[error("stream frame declares {declared} bytes of packets, but its packet ids need {needed}")]
    LengthMismatch { declared: usize, needed: usize },
}
