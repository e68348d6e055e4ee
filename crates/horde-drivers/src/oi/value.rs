//! Sensor values: one packet's bytes (big-endian, high byte first, as both specifications send
//! two-byte values) decoded into a number of the packet's width and signedness, and encoded back,
//! plus the two enumerations the specifications define for packets 21 (charging state) and 35
//! (OI mode).

use serde::{Deserialize, Serialize};

use super::error::OiError;
use super::packets::packet_info;

/// How a sensor packet's value sits on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Encoding {
    U8,
    I8,
    /// Unsigned 16 bits, high byte first.
    U16,
    /// Signed 16 bits (two's complement), high byte first.
    I16,
}

impl Encoding {
    /// Bytes on the wire.
    pub const fn size(self) -> usize {
        match self {
            Encoding::U8 | Encoding::I8 => 1,
            Encoding::U16 | Encoding::I16 => 2,
        }
    }

    pub const fn signed(self) -> bool {
        matches!(self, Encoding::I8 | Encoding::I16)
    }

    /// The smallest value it carries.
    pub const fn min(self) -> i32 {
        match self {
            Encoding::U8 | Encoding::U16 => 0,
            Encoding::I8 => i8::MIN as i32,
            Encoding::I16 => i16::MIN as i32,
        }
    }

    /// The largest value it carries.
    pub const fn max(self) -> i32 {
        match self {
            Encoding::U8 => u8::MAX as i32,
            Encoding::I8 => i8::MAX as i32,
            Encoding::U16 => u16::MAX as i32,
            Encoding::I16 => i16::MAX as i32,
        }
    }

    fn allowed(self) -> &'static str {
        match self {
            Encoding::U8 => "0..=255",
            Encoding::I8 => "-128..=127",
            Encoding::U16 => "0..=65535",
            Encoding::I16 => "-32768..=32767",
        }
    }
}

/// One sensor packet's value, of the packet's width and signedness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SensorValue {
    U8(u8),
    I8(i8),
    U16(u16),
    I16(i16),
}

impl SensorValue {
    pub fn encoding(self) -> Encoding {
        match self {
            SensorValue::U8(_) => Encoding::U8,
            SensorValue::I8(_) => Encoding::I8,
            SensorValue::U16(_) => Encoding::U16,
            SensorValue::I16(_) => Encoding::I16,
        }
    }

    pub fn as_i32(self) -> i32 {
        match self {
            SensorValue::U8(v) => i32::from(v),
            SensorValue::I8(v) => i32::from(v),
            SensorValue::U16(v) => i32::from(v),
            SensorValue::I16(v) => i32::from(v),
        }
    }

    pub fn as_f64(self) -> f64 {
        f64::from(self.as_i32())
    }

    /// `value` as a value of `encoding`; `field` names it in the error if it does not fit.
    pub fn from_i32(
        encoding: Encoding,
        value: i32,
        field: &'static str,
    ) -> Result<SensorValue, OiError> {
        let out_of_range = || OiError::OutOfRange {
            field,
            value: i64::from(value),
            allowed: encoding.allowed(),
        };
        Ok(match encoding {
            Encoding::U8 => SensorValue::U8(u8::try_from(value).map_err(|_| out_of_range())?),
            Encoding::I8 => SensorValue::I8(i8::try_from(value).map_err(|_| out_of_range())?),
            Encoding::U16 => SensorValue::U16(u16::try_from(value).map_err(|_| out_of_range())?),
            Encoding::I16 => SensorValue::I16(i16::try_from(value).map_err(|_| out_of_range())?),
        })
    }

    /// Decodes the first `encoding.size()` bytes of `bytes`.
    pub fn decode(encoding: Encoding, bytes: &[u8]) -> Result<SensorValue, OiError> {
        let truncated = || OiError::Truncated {
            what: "sensor value",
            needed: encoding.size(),
            available: bytes.len(),
        };
        Ok(match encoding {
            Encoding::U8 => SensorValue::U8(*bytes.first().ok_or_else(truncated)?),
            Encoding::I8 => {
                SensorValue::I8(i8::from_be_bytes([*bytes.first().ok_or_else(truncated)?]))
            }
            Encoding::U16 => {
                SensorValue::U16(u16::from_be_bytes(two(bytes).ok_or_else(truncated)?))
            }
            Encoding::I16 => {
                SensorValue::I16(i16::from_be_bytes(two(bytes).ok_or_else(truncated)?))
            }
        })
    }

    /// Appends its bytes, high byte first.
    pub fn write(self, out: &mut Vec<u8>) {
        match self {
            SensorValue::U8(v) => out.push(v),
            SensorValue::I8(v) => out.extend_from_slice(&v.to_be_bytes()),
            SensorValue::U16(v) => out.extend_from_slice(&v.to_be_bytes()),
            SensorValue::I16(v) => out.extend_from_slice(&v.to_be_bytes()),
        }
    }
}

fn two(bytes: &[u8]) -> Option<[u8; 2]> {
    match bytes {
        [high, low, ..] => Some([*high, *low]),
        _ => None,
    }
}

/// One single sensor packet (id 7–58) and its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SensorReading {
    pub id: u8,
    pub value: SensorValue,
}

impl SensorReading {
    /// The reading of packet `id` with the number `value`, which must fit the packet's encoding.
    pub fn new(id: u8, value: i32) -> Result<SensorReading, OiError> {
        let info = packet_info(id)?;
        Ok(SensorReading {
            id,
            value: SensorValue::from_i32(info.encoding, value, info.name)?,
        })
    }

    /// Decodes packet `id` from the first bytes of `bytes`.
    pub fn decode(id: u8, bytes: &[u8]) -> Result<SensorReading, OiError> {
        let info = packet_info(id)?;
        Ok(SensorReading {
            id,
            value: SensorValue::decode(info.encoding, bytes)?,
        })
    }

    /// Appends its bytes; fails where the id is unknown or the value has the wrong encoding (on
    /// failure nothing is appended).
    pub fn write(&self, out: &mut Vec<u8>) -> Result<(), OiError> {
        let info = packet_info(self.id)?;
        if info.encoding != self.value.encoding() {
            return Err(OiError::ValueEncoding {
                id: self.id,
                expected: info.encoding,
                found: self.value.encoding(),
            });
        }
        self.value.write(out);
        Ok(())
    }

    /// Its bytes.
    pub fn encode(&self) -> Result<Vec<u8>, OiError> {
        let mut out = Vec::with_capacity(2);
        self.write(&mut out)?;
        Ok(out)
    }
}

byte_code_enum! {
    /// Packet 21, the charging state.
    pub enum ChargingState (field: "charging state", allowed: "0..=5") {
        NotCharging = 0,
        Reconditioning = 1,
        FullCharging = 2,
        TrickleCharging = 3,
        Waiting = 4,
        ChargingFault = 5,
    }

    /// Packet 35, the Open Interface mode.
    pub enum OiMode (field: "oi mode", allowed: "0..=3") {
        Off = 0,
        Passive = 1,
        Safe = 2,
        Full = 3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oi::SENSOR_PACKETS;

    #[test]
    fn every_packet_round_trips_at_its_extremes() {
        for info in &SENSOR_PACKETS {
            for v in [info.min(), info.max(), 0, 1] {
                let reading = SensorReading::new(info.id, v).unwrap();
                let bytes = reading.encode().unwrap();
                assert_eq!(bytes.len(), info.size());
                assert_eq!(SensorReading::decode(info.id, &bytes).unwrap(), reading);
                assert_eq!(reading.value.as_i32(), v);
            }
            let too_big = SensorReading::new(info.id, info.max() + 1);
            assert!(
                matches!(too_big, Err(OiError::OutOfRange { field, .. }) if field == info.name)
            );
        }
    }

    #[test]
    fn two_byte_values_are_big_endian() {
        assert_eq!(
            SensorReading::new(19, -200).unwrap().encode().unwrap(),
            [0xFF, 0x38]
        );
        assert_eq!(
            SensorReading::new(22, 0x1234).unwrap().encode().unwrap(),
            [0x12, 0x34]
        );
        assert_eq!(
            SensorReading::decode(24, &[0xF6]).unwrap().value,
            SensorValue::I8(-10)
        );
    }

    #[test]
    fn wrong_encoding_and_short_input_are_errors() {
        let wrong = SensorReading {
            id: 19,
            value: SensorValue::U8(3),
        };
        assert_eq!(
            wrong.encode(),
            Err(OiError::ValueEncoding {
                id: 19,
                expected: Encoding::I16,
                found: Encoding::U8
            })
        );
        assert!(matches!(
            SensorReading::decode(22, &[1]),
            Err(OiError::Truncated {
                needed: 2,
                available: 1,
                ..
            })
        ));
        assert_eq!(SensorReading::new(59, 0), Err(OiError::UnknownPacket(59)));
    }

    #[test]
    fn enumerations_decode() {
        assert_eq!(ChargingState::try_from(5), Ok(ChargingState::ChargingFault));
        assert!(ChargingState::try_from(6).is_err());
        assert_eq!(OiMode::try_from(2), Ok(OiMode::Safe));
        assert!(matches!(
            OiMode::try_from(4),
            Err(OiError::OutOfRange { value: 4, .. })
        ));
    }
}
