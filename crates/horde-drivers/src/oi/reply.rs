//! Replies to Sensors (142) and Query List (149): the data bytes of the packets requested, in
//! the order requested, with no header and no checksum (Create OI specification §"Sensors" and
//! §"Query List"; Create 2 OI specification, same sections). A group id answers all its members
//! in id order. The reply's length is therefore known from the ids requested.

use super::dialect::Dialect;
use super::error::OiError;
use super::packets::{PacketId, packet_info};
use super::value::SensorReading;

/// The single packet ids that the requested ids (single packets or groups) answer, in order.
pub fn expand_packet_ids(requested: &[u8], dialect: Dialect) -> Result<Vec<u8>, OiError> {
    let mut ids = Vec::with_capacity(requested.len());
    for &id in requested {
        ids.extend(PacketId::resolve(id, dialect)?.members());
    }
    Ok(ids)
}

/// Bytes of the reply to a Sensors or Query List request for `requested`.
pub fn sensor_reply_len(requested: &[u8], dialect: Dialect) -> Result<usize, OiError> {
    requested
        .iter()
        .map(|&id| PacketId::resolve(id, dialect).map(|p| p.size()))
        .sum()
}

/// Decodes the reply to a Sensors or Query List request for `requested`: one reading per single
/// packet, groups expanded. `bytes` must be exactly the reply.
pub fn decode_sensor_reply(
    requested: &[u8],
    bytes: &[u8],
    dialect: Dialect,
) -> Result<Vec<SensorReading>, OiError> {
    let expected = sensor_reply_len(requested, dialect)?;
    if bytes.len() != expected {
        return Err(OiError::ReplyLength {
            expected,
            found: bytes.len(),
        });
    }
    let ids = expand_packet_ids(requested, dialect)?;
    let mut readings = Vec::with_capacity(ids.len());
    let mut at = 0;
    for id in ids {
        let size = packet_info(id)?.size();
        let data = bytes.get(at..at + size).ok_or(OiError::ReplyLength {
            expected,
            found: bytes.len(),
        })?;
        readings.push(SensorReading::decode(id, data)?);
        at += size;
    }
    Ok(readings)
}

/// Encodes the reply to a Sensors or Query List request for `requested` (what a virtual robot
/// sends back). `readings` must hold exactly the single packets `requested` expands to, in order.
pub fn encode_sensor_reply(
    requested: &[u8],
    readings: &[SensorReading],
    dialect: Dialect,
) -> Result<Vec<u8>, OiError> {
    let expected = expand_packet_ids(requested, dialect)?;
    check_readings(&expected, readings)?;
    let mut out = Vec::with_capacity(sensor_reply_len(requested, dialect)?);
    for reading in readings {
        reading.write(&mut out)?;
    }
    Ok(out)
}

/// Checks that `readings` are of the packets `expected`, in order.
pub(super) fn check_readings(expected: &[u8], readings: &[SensorReading]) -> Result<(), OiError> {
    if expected.iter().copied().ne(readings.iter().map(|r| r.id)) {
        return Err(OiError::ReadingsMismatch {
            expected: expected.to_vec(),
            found: readings.iter().map(|r| r.id).collect(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oi::SensorValue;

    #[test]
    fn query_list_of_29_and_13() {
        // The reply to [149] [2] [29] [13]: packet 29 (two bytes) then packet 13 (one byte).
        let readings = decode_sensor_reply(&[29, 13], &[2, 25, 0], Dialect::Create).unwrap();
        assert_eq!(
            readings,
            [
                SensorReading {
                    id: 29,
                    value: SensorValue::U16(537)
                },
                SensorReading {
                    id: 13,
                    value: SensorValue::U8(0)
                },
            ]
        );
        assert_eq!(
            encode_sensor_reply(&[29, 13], &readings, Dialect::Create).unwrap(),
            [2, 25, 0]
        );
    }

    #[test]
    fn groups_expand_in_order() {
        assert_eq!(
            expand_packet_ids(&[2], Dialect::Create).unwrap(),
            [17, 18, 19, 20]
        );
        assert_eq!(sensor_reply_len(&[0], Dialect::Create).unwrap(), 26);
        assert_eq!(sensor_reply_len(&[100, 7], Dialect::Create2).unwrap(), 81);
        assert_eq!(
            sensor_reply_len(&[100], Dialect::Create),
            Err(OiError::UnknownPacket(100))
        );
        let bytes: Vec<u8> = (0..6).collect();
        let readings = decode_sensor_reply(&[2], &bytes, Dialect::Create).unwrap();
        assert_eq!(
            readings[2],
            SensorReading {
                id: 19,
                value: SensorValue::I16(0x0203)
            }
        );
        assert_eq!(
            readings[3],
            SensorReading {
                id: 20,
                value: SensorValue::I16(0x0405)
            }
        );
    }

    #[test]
    fn wrong_lengths_and_readings_are_errors() {
        assert_eq!(
            decode_sensor_reply(&[29, 13], &[2, 25], Dialect::Create),
            Err(OiError::ReplyLength {
                expected: 3,
                found: 2
            })
        );
        let reading = SensorReading::new(13, 1).unwrap();
        assert!(matches!(
            encode_sensor_reply(&[29, 13], &[reading], Dialect::Create),
            Err(OiError::ReadingsMismatch { .. })
        ));
    }
}
