//! Stream frames (Create OI specification §"Stream"; Create 2 OI specification §"Stream"): after
//! a Stream command (148) the robot sends, every 15 ms,
//! `19, n, [packet id, data...]..., checksum`, where `n` counts the ids and data bytes and the
//! checksum makes the low byte of the sum of every byte of the frame zero.
//!
//! The specifications include the header 19 in that sum ([`ChecksumRule::IncludingHeader`]);
//! some clients in the wild leave it out ([`ChecksumRule::ExcludingHeader`]). The
//! [`StreamParser`] accepts one rule or either, and says which one a frame satisfied. A group id
//! in a frame is followed by the whole group's data; a [`Frame`] lists the ids as they came and
//! the readings with groups expanded.
//!
//! Resynchronisation: the parser keeps every byte it has not yet explained. At a 19 it waits for
//! the whole candidate frame (at most 258 bytes), then accepts it only if its checksum holds;
//! otherwise it reports the candidate (as [`ParseEvent::BadChecksum`] where its ids and length
//! are consistent, else as garbage) and rescans from the byte after that 19. So a stray 19 in
//! noise costs at most one frame's delay and never a frame, and a 19 inside the data of a frame
//! it has accepted is never looked at.

use serde::{Deserialize, Serialize};

use super::dialect::Dialect;
use super::error::OiError;
use super::packets::PacketId;
use super::reply::check_readings;
use super::value::SensorReading;

/// The first byte of every stream frame.
pub const STREAM_HEADER: u8 = 19;

/// The longest stream frame: header, `n` = 255, 255 bytes, checksum.
pub const MAX_FRAME_LEN: usize = 258;

/// Which bytes the checksum of a stream frame covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ChecksumRule {
    /// The specifications' rule: header 19, `n`, ids, data and checksum sum to 0 mod 256.
    IncludingHeader,
    /// The same sum without the header byte.
    ExcludingHeader,
}

impl ChecksumRule {
    /// The checksum byte for a frame `19, n, payload...` under this rule; `body` is
    /// `n, payload...` (without header and checksum).
    pub fn checksum(self, body: &[u8]) -> u8 {
        let sum = body.iter().fold(0u8, |s, &b| s.wrapping_add(b));
        let sum = match self {
            ChecksumRule::IncludingHeader => sum.wrapping_add(STREAM_HEADER),
            ChecksumRule::ExcludingHeader => sum,
        };
        sum.wrapping_neg()
    }
}

/// Which checksum rules a parser accepts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ChecksumAcceptance {
    Only(ChecksumRule),
    /// Either rule; a frame says which one it satisfied (never both: they differ by 19).
    Either,
}

impl ChecksumAcceptance {
    /// The rule that the complete frame `frame` (header to checksum) satisfies, if accepted.
    fn matches(self, frame: &[u8]) -> Option<ChecksumRule> {
        let (&found, body) = frame.get(1..)?.split_last()?;
        let accepts = |rule: ChecksumRule| match self {
            ChecksumAcceptance::Only(only) => only == rule,
            ChecksumAcceptance::Either => true,
        };
        [ChecksumRule::IncludingHeader, ChecksumRule::ExcludingHeader]
            .into_iter()
            .find(|&rule| accepts(rule) && rule.checksum(body) == found)
    }

    /// The rule whose checksum a bad frame reports as expected.
    fn reported(self) -> ChecksumRule {
        match self {
            ChecksumAcceptance::Only(rule) => rule,
            ChecksumAcceptance::Either => ChecksumRule::IncludingHeader,
        }
    }
}

/// One accepted stream frame.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Frame {
    /// The packet ids as they appear in the frame (groups not expanded).
    pub ids: Vec<u8>,
    /// One reading per single packet, groups expanded, in order.
    pub readings: Vec<SensorReading>,
    /// The checksum rule the frame satisfied.
    pub checksum_rule: ChecksumRule,
}

/// What the parser found in the bytes pushed into it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParseEvent {
    Frame(Frame),
    /// A frame whose ids and length are consistent but whose checksum is wrong (`expected`
    /// under the accepted rule, or [`ChecksumRule::IncludingHeader`] when either is accepted).
    BadChecksum {
        expected: u8,
        found: u8,
    },
    /// A frame with a valid checksum naming a packet id this dialect does not know.
    UnknownPacket(u8),
    /// A frame with a valid checksum whose ids need more bytes than its `n` declares.
    LengthMismatch {
        declared: usize,
        needed: usize,
    },
    /// At [`StreamParser::finish`]: a frame cut off, `available` of its `expected` bytes.
    Truncated {
        expected: usize,
        available: usize,
    },
    /// Bytes that belong to no frame.
    Garbage {
        skipped: usize,
    },
}

/// How the packet ids and data of a frame's payload fit together.
enum Payload {
    Fits {
        ids: Vec<u8>,
        readings: Vec<SensorReading>,
    },
    Unknown(u8),
    Overruns {
        needed: usize,
    },
    /// Only for a prefix of the payload: no contradiction so far.
    Incomplete,
}

/// Walks the ids and data of a payload that declares `declared` bytes, of which `payload` holds
/// the first (all of them for a complete frame).
fn walk(payload: &[u8], declared: usize, dialect: Dialect) -> Payload {
    let mut ids = Vec::new();
    let mut readings = Vec::new();
    let mut at = 0;
    while at < declared {
        let Some(&id) = payload.get(at) else {
            return Payload::Incomplete;
        };
        let Ok(packet) = PacketId::resolve(id, dialect) else {
            return Payload::Unknown(id);
        };
        let end = at + 1 + packet.size();
        if end > declared {
            return Payload::Overruns { needed: end };
        }
        let Some(mut data) = payload.get(at + 1..end) else {
            return Payload::Incomplete;
        };
        ids.push(id);
        for member in packet.members() {
            let Ok(reading) = SensorReading::decode(member, data) else {
                // Unreachable: the table gives every member of a known id a size, and the group
                // sizes are the sums of their members' (a unit test checks it).
                return Payload::Unknown(member);
            };
            data = data
                .get(reading.value.encoding().size()..)
                .unwrap_or_default();
            readings.push(reading);
        }
        at = end;
    }
    Payload::Fits { ids, readings }
}

/// Decodes one complete stream frame (header to checksum, nothing after it).
pub fn decode_stream_frame(
    bytes: &[u8],
    acceptance: ChecksumAcceptance,
    dialect: Dialect,
) -> Result<Frame, OiError> {
    let truncated = |needed| OiError::Truncated {
        what: "stream frame",
        needed,
        available: bytes.len(),
    };
    let &header = bytes.first().ok_or(truncated(3))?;
    if header != STREAM_HEADER {
        return Err(OiError::BadHeader(header));
    }
    let declared = usize::from(*bytes.get(1).ok_or(truncated(3))?);
    if bytes.len() != declared + 3 {
        return Err(truncated(declared + 3));
    }
    let (&found, body) = bytes[1..].split_last().ok_or(truncated(3))?;
    let Some(checksum_rule) = acceptance.matches(bytes) else {
        return Err(OiError::BadChecksum {
            expected: acceptance.reported().checksum(body),
            found,
        });
    };
    match walk(&body[1..], declared, dialect) {
        Payload::Fits { ids, readings } => Ok(Frame {
            ids,
            readings,
            checksum_rule,
        }),
        Payload::Unknown(id) => Err(OiError::UnknownPacket(id)),
        Payload::Overruns { needed } => Err(OiError::LengthMismatch { declared, needed }),
        // The payload is complete, so the walk cannot run out of bytes.
        Payload::Incomplete => Err(truncated(declared + 3)),
    }
}

/// Encodes a stream frame of single packets (ids 7–58), one per reading, in order.
pub fn encode_stream_frame(
    readings: &[SensorReading],
    rule: ChecksumRule,
) -> Result<Vec<u8>, OiError> {
    let mut out = vec![STREAM_HEADER, 0];
    for reading in readings {
        out.push(reading.id);
        reading.write(&mut out)?;
    }
    finish_frame(out, rule)
}

/// Encodes a stream frame naming the packet ids `ids` (single packets or groups of `dialect`)
/// with `readings`, which must be exactly the single packets those ids expand to, in order (what
/// a robot streaming `ids` sends, and what [`Frame`] holds).
pub fn encode_stream_frame_with_ids(
    ids: &[u8],
    readings: &[SensorReading],
    rule: ChecksumRule,
    dialect: Dialect,
) -> Result<Vec<u8>, OiError> {
    let mut expected = Vec::with_capacity(readings.len());
    for &id in ids {
        expected.extend(PacketId::resolve(id, dialect)?.members());
    }
    check_readings(&expected, readings)?;
    let mut out = vec![STREAM_HEADER, 0];
    let mut rest = readings;
    for &id in ids {
        out.push(id);
        let count = PacketId::resolve(id, dialect)?.members().len();
        let (these, after) = rest.split_at(count);
        for reading in these {
            reading.write(&mut out)?;
        }
        rest = after;
    }
    finish_frame(out, rule)
}

/// Fills in `n` and appends the checksum to `19, 0, payload...`.
fn finish_frame(mut out: Vec<u8>, rule: ChecksumRule) -> Result<Vec<u8>, OiError> {
    let declared = out.len() - 2;
    out[1] = u8::try_from(declared).map_err(|_| OiError::OutOfRange {
        field: "stream frame length",
        value: declared as i64,
        allowed: "0..=255 bytes of ids and data",
    })?;
    let checksum = rule.checksum(&out[1..]);
    out.push(checksum);
    Ok(out)
}

/// An incremental parser of the stream: push bytes as they arrive, in chunks of any size, and
/// get frames and errors back as events. It never panics and never loses sync for good (see the
/// module doc). It holds at most one incomplete candidate frame (under [`MAX_FRAME_LEN`] bytes)
/// between pushes.
#[derive(Debug, Clone)]
pub struct StreamParser {
    dialect: Dialect,
    acceptance: ChecksumAcceptance,
    /// Bytes not yet explained, from the start of a candidate frame (a 19) on.
    buffer: Vec<u8>,
    /// How many bytes at the front of `buffer` a reported bad frame already accounts for, so
    /// that rescanning them does not report them again as garbage.
    covered: usize,
    /// Garbage bytes skipped and not yet reported.
    garbage: usize,
}

impl StreamParser {
    pub fn new(dialect: Dialect, acceptance: ChecksumAcceptance) -> StreamParser {
        StreamParser {
            dialect,
            acceptance,
            buffer: Vec::with_capacity(2 * MAX_FRAME_LEN),
            covered: 0,
            garbage: 0,
        }
    }

    pub fn dialect(&self) -> Dialect {
        self.dialect
    }

    pub fn acceptance(&self) -> ChecksumAcceptance {
        self.acceptance
    }

    /// Bytes held back, waiting for the rest of a candidate frame.
    pub fn buffered(&self) -> usize {
        self.buffer.len()
    }

    /// Consumes `bytes` and returns what they completed, in stream order. Garbage skipped in
    /// this push is reported before the push returns.
    pub fn push(&mut self, bytes: &[u8]) -> Vec<ParseEvent> {
        self.buffer.extend_from_slice(bytes);
        let mut events = Vec::new();
        self.scan(false, &mut events);
        self.flush_garbage(&mut events);
        events
    }

    /// Ends the stream: whatever is held back is resolved now (a cut-off frame is
    /// [`ParseEvent::Truncated`]; complete frames behind a false start are still found), and the
    /// parser starts afresh.
    pub fn finish(&mut self) -> Vec<ParseEvent> {
        let mut events = Vec::new();
        self.scan(true, &mut events);
        self.flush_garbage(&mut events);
        self.buffer.clear();
        self.covered = 0;
        events
    }

    fn scan(&mut self, finishing: bool, events: &mut Vec<ParseEvent>) {
        let mut at = 0;
        loop {
            let rest = &self.buffer[at..];
            if rest.is_empty() {
                break;
            }
            if rest[0] != STREAM_HEADER {
                let skip = rest
                    .iter()
                    .position(|&b| b == STREAM_HEADER)
                    .unwrap_or(rest.len());
                at += self.skip(skip);
                continue;
            }
            let Some(&n) = rest.get(1) else {
                if finishing {
                    at += self.skip(1);
                    continue;
                }
                break;
            };
            let declared = usize::from(n);
            let len = declared + 3;
            if rest.len() < len {
                if !finishing {
                    break;
                }
                let available = rest.len();
                // A cut-off frame whose ids so far are consistent (perhaps only its checksum
                // is missing), and not inside a frame already reported; anything else was a
                // false start.
                if declared > 0
                    && self.covered == 0
                    && matches!(
                        walk(&rest[2..], declared, self.dialect),
                        Payload::Incomplete | Payload::Fits { .. }
                    )
                {
                    self.emit(
                        events,
                        ParseEvent::Truncated {
                            expected: len,
                            available,
                        },
                    );
                    self.covered = self.covered.max(available);
                }
                at += self.skip(1);
                continue;
            }
            let candidate = &rest[..len];
            let body = &candidate[1..len - 1];
            let found = candidate[len - 1];
            let payload = walk(&body[1..], declared, self.dialect);
            match self.acceptance.matches(candidate) {
                Some(checksum_rule) => {
                    let event = match payload {
                        Payload::Fits { ids, readings } => ParseEvent::Frame(Frame {
                            ids,
                            readings,
                            checksum_rule,
                        }),
                        Payload::Unknown(id) => ParseEvent::UnknownPacket(id),
                        Payload::Overruns { needed } => {
                            ParseEvent::LengthMismatch { declared, needed }
                        }
                        // Unreachable: the candidate is complete.
                        Payload::Incomplete => ParseEvent::Truncated {
                            expected: len,
                            available: len,
                        },
                    };
                    self.emit(events, event);
                    self.covered = self.covered.saturating_sub(len);
                    at += len;
                }
                None => {
                    // A consistent frame with a bad checksum is most likely a real frame hit by
                    // noise: report it (unless it starts inside a bad frame already reported),
                    // but rescan its bytes in case it was a false start.
                    if declared > 0 && self.covered == 0 && matches!(payload, Payload::Fits { .. })
                    {
                        let expected = self.acceptance.reported().checksum(body);
                        self.emit(events, ParseEvent::BadChecksum { expected, found });
                        self.covered = self.covered.max(len);
                    }
                    at += self.skip(1);
                }
            }
        }
        self.buffer.drain(..at);
    }

    /// Skips `count` bytes, counting as garbage those no reported bad frame covers.
    fn skip(&mut self, count: usize) -> usize {
        let covered = count.min(self.covered);
        self.covered -= covered;
        self.garbage += count - covered;
        count
    }

    fn emit(&mut self, events: &mut Vec<ParseEvent>, event: ParseEvent) {
        self.flush_garbage(events);
        events.push(event);
    }

    fn flush_garbage(&mut self, events: &mut Vec<ParseEvent>) {
        if self.garbage > 0 {
            events.push(ParseEvent::Garbage {
                skipped: self.garbage,
            });
            self.garbage = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::oi::SensorValue;

    /// The Create OI specification's stream example (packets 29 = 537 and 13 = 0). Its bytes
    /// sum to 19 + 5 + 29 + 2 + 25 + 13 + 0 + 163 = 256: the rule that includes the header.
    const SPEC_FRAME: [u8; 8] = [19, 5, 29, 2, 25, 13, 0, 163];
    /// The same frame under the other rule: 5 + 29 + 2 + 25 + 13 + 0 = 74, 256 − 74 = 182.
    const EXCLUDING_FRAME: [u8; 8] = [19, 5, 29, 2, 25, 13, 0, 182];

    fn spec_readings() -> Vec<SensorReading> {
        vec![
            SensorReading {
                id: 29,
                value: SensorValue::U16(537),
            },
            SensorReading {
                id: 13,
                value: SensorValue::U8(0),
            },
        ]
    }

    #[test]
    fn the_specification_example_uses_the_header_in_its_checksum() {
        assert_eq!(
            SPEC_FRAME.iter().map(|&b| u32::from(b)).sum::<u32>() % 256,
            0
        );
        let frame =
            decode_stream_frame(&SPEC_FRAME, ChecksumAcceptance::Either, Dialect::Create).unwrap();
        assert_eq!(frame.checksum_rule, ChecksumRule::IncludingHeader);
        assert_eq!(frame.ids, [29, 13]);
        assert_eq!(frame.readings, spec_readings());
        assert_eq!(
            encode_stream_frame(&spec_readings(), ChecksumRule::IncludingHeader).unwrap(),
            SPEC_FRAME
        );
        assert_eq!(
            encode_stream_frame(&spec_readings(), ChecksumRule::ExcludingHeader).unwrap(),
            EXCLUDING_FRAME
        );
        let only_excluding = ChecksumAcceptance::Only(ChecksumRule::ExcludingHeader);
        assert_eq!(
            decode_stream_frame(&SPEC_FRAME, only_excluding, Dialect::Create),
            Err(OiError::BadChecksum {
                expected: 182,
                found: 163
            })
        );
        assert_eq!(
            decode_stream_frame(&EXCLUDING_FRAME, only_excluding, Dialect::Create)
                .unwrap()
                .checksum_rule,
            ChecksumRule::ExcludingHeader
        );
    }

    #[test]
    fn parser_reports_which_rule_matched() {
        let mut parser = StreamParser::new(Dialect::Create, ChecksumAcceptance::Either);
        let mut bytes = SPEC_FRAME.to_vec();
        bytes.extend_from_slice(&EXCLUDING_FRAME);
        let rules: Vec<_> = parser
            .push(&bytes)
            .into_iter()
            .map(|e| match e {
                ParseEvent::Frame(f) => f.checksum_rule,
                other => panic!("unexpected {other:?}"),
            })
            .collect();
        assert_eq!(
            rules,
            [ChecksumRule::IncludingHeader, ChecksumRule::ExcludingHeader]
        );
        assert_eq!(parser.buffered(), 0);
    }

    #[test]
    fn bad_checksum_then_good_frame() {
        let mut parser = StreamParser::new(
            Dialect::Create,
            ChecksumAcceptance::Only(ChecksumRule::IncludingHeader),
        );
        let mut bytes = SPEC_FRAME.to_vec();
        bytes[7] = 164;
        bytes.extend_from_slice(&SPEC_FRAME);
        let events = parser.push(&bytes);
        assert_eq!(events.len(), 2, "{events:?}");
        assert_eq!(
            events[0],
            ParseEvent::BadChecksum {
                expected: 163,
                found: 164
            }
        );
        assert!(matches!(&events[1], ParseEvent::Frame(f) if f.readings == spec_readings()));
    }

    #[test]
    fn a_bad_frame_is_reported_once_even_with_a_19_in_its_data() {
        // Packet 29 = 0x1302 puts "19, 2, 8, 1" inside the data: a consistent-looking candidate.
        let readings = [
            SensorReading::new(29, 0x1302).unwrap(),
            SensorReading::new(8, 1).unwrap(),
        ];
        let mut bytes = encode_stream_frame(&readings, ChecksumRule::IncludingHeader).unwrap();
        assert_eq!(bytes, [19, 5, 29, 19, 2, 8, 1, 173]);
        bytes[7] = 174;
        bytes.extend_from_slice(&SPEC_FRAME);
        let mut parser = StreamParser::new(Dialect::Create, ChecksumAcceptance::Either);
        let events = parser.push(&bytes);
        assert_eq!(events.len(), 2, "{events:?}");
        assert_eq!(
            events[0],
            ParseEvent::BadChecksum {
                expected: 173,
                found: 174
            }
        );
        assert!(matches!(&events[1], ParseEvent::Frame(f) if f.readings == spec_readings()));
    }

    #[test]
    fn groups_in_frames_expand() {
        let readings: Vec<_> = (17..=20)
            .map(|id| SensorReading::new(id, 1).unwrap())
            .collect();
        let bytes = encode_stream_frame_with_ids(
            &[2],
            &readings,
            ChecksumRule::IncludingHeader,
            Dialect::Create,
        )
        .unwrap();
        assert_eq!(bytes[..3], [19, 7, 2]);
        let frame =
            decode_stream_frame(&bytes, ChecksumAcceptance::Either, Dialect::Create).unwrap();
        assert_eq!(frame.ids, [2]);
        assert_eq!(frame.readings, readings);
        assert!(matches!(
            encode_stream_frame_with_ids(
                &[2],
                &readings[1..],
                ChecksumRule::IncludingHeader,
                Dialect::Create
            ),
            Err(OiError::ReadingsMismatch { .. })
        ));
    }

    #[test]
    fn too_long_frames_are_rejected() {
        let readings = vec![SensorReading::new(22, 1).unwrap(); 86]; // 86 × 3 = 258 bytes
        assert!(matches!(
            encode_stream_frame(&readings, ChecksumRule::IncludingHeader),
            Err(OiError::OutOfRange {
                field: "stream frame length",
                value: 258,
                ..
            })
        ));
    }

    #[test]
    fn finish_reports_a_cut_off_frame() {
        let mut parser = StreamParser::new(Dialect::Create, ChecksumAcceptance::Either);
        assert!(parser.push(&SPEC_FRAME[..5]).is_empty());
        assert_eq!(parser.buffered(), 5);
        assert_eq!(
            parser.finish(),
            [ParseEvent::Truncated {
                expected: 8,
                available: 5
            }]
        );
        assert_eq!(parser.buffered(), 0);
    }
}
