//! The Open Interface codec (`horde_twin::oi`) against the Create and Create 2 OI
//! specifications: command round trips and range checks, the sensor packet table, sensor
//! replies, golden stream frames, and the incremental stream parser under splits, garbage,
//! corruption and random input (proptest).

use std::collections::BTreeSet;

use horde_twin::oi::{
    BaudRate, ChecksumAcceptance, ChecksumRule, Command, Dialect, DriveRadius, Encoding, Frame,
    MAX_FRAME_LEN, Note, OiError, PacketId, ParseEvent, SENSOR_GROUPS, SENSOR_PACKETS,
    STREAM_HEADER, ScheduleTime, SensorReading, SensorValue, StreamParser, decode_sensor_reply,
    decode_stream_frame, encode_sensor_reply, encode_stream_frame, encode_stream_frame_with_ids,
    expand_packet_ids, packet_info, sensor_reply_len,
};
use proptest::prelude::*;

use Dialect::{Create, Create2};

// ---------------------------------------------------------------- commands

fn notes(count: usize, note: Note) -> Vec<Note> {
    vec![note; count]
}

/// Commands both robots have, at the edges of their arguments.
fn shared_commands(dialect: Dialect) -> Vec<Command> {
    use Command::*;
    let last_song = match dialect {
        Create => 15,
        Create2 => 4,
    };
    let led_bits = match dialect {
        Create => 0b1010,
        Create2 => 0b1111,
    };
    let (last_packet, last_group) = match dialect {
        Create => (42, 6),
        Create2 => (58, 107),
    };
    let mut commands = vec![
        Start,
        Baud(BaudRate::B300),
        Baud(BaudRate::B115200),
        Control,
        Safe,
        Full,
        Spot,
        Leds {
            bits: 0,
            power_color: 0,
            power_intensity: 255,
        },
        Leds {
            bits: led_bits,
            power_color: 255,
            power_intensity: 0,
        },
        Song {
            number: 0,
            notes: notes(
                1,
                Note {
                    number: 0,
                    duration: 0,
                },
            ),
        },
        Song {
            number: last_song,
            notes: notes(
                16,
                Note {
                    number: 255,
                    duration: 255,
                },
            ),
        },
        Song {
            number: 1,
            notes: vec![
                Note {
                    number: 31,
                    duration: 64,
                },
                Note {
                    number: 127,
                    duration: 1,
                },
            ],
        },
        Play { number: 0 },
        Play { number: last_song },
        Sensors { packet: 0 },
        Sensors { packet: 7 },
        Sensors {
            packet: last_packet,
        },
        Sensors { packet: last_group },
        DriveDirect {
            right: 500,
            left: -500,
        },
        DriveDirect {
            right: -500,
            left: 500,
        },
        DriveDirect { right: 0, left: 0 },
        Stream { packets: vec![] },
        Stream {
            packets: vec![29, 13],
        },
        Stream {
            packets: vec![last_group; 3],
        },
        QueryList { packets: vec![] },
        QueryList {
            packets: vec![7; 255],
        },
        QueryList {
            packets: vec![last_packet, last_group, 0],
        },
        PauseResumeStream { resume: false },
        PauseResumeStream { resume: true },
    ];
    for radius in [
        DriveRadius::Straight,
        DriveRadius::TurnInPlaceClockwise,
        DriveRadius::TurnInPlaceCounterClockwise,
        DriveRadius::Arc(-2000),
        DriveRadius::Arc(2000),
        DriveRadius::Arc(-2),
        DriveRadius::Arc(2),
        DriveRadius::Arc(0),
    ] {
        for velocity in [-500, 0, 500] {
            commands.push(Drive { velocity, radius });
        }
    }
    commands.extend(BaudRate::ALL.map(Baud));
    commands
}

fn create_commands() -> Vec<Command> {
    use Command::*;
    let full_script: Vec<Command> = (0..20)
        .map(|i| Drive {
            velocity: i * 10,
            radius: DriveRadius::Arc(-2000),
        })
        .collect();
    vec![
        Cover,
        Demo { number: -1 },
        Demo { number: 0 },
        Demo { number: 9 },
        LowSideDrivers { bits: 0 },
        LowSideDrivers { bits: 7 },
        CoverAndDock,
        PwmLowSideDrivers {
            driver2: 0,
            driver1: 64,
            driver0: 128,
        },
        PwmLowSideDrivers {
            driver2: 128,
            driver1: 128,
            driver0: 0,
        },
        DigitalOutputs { bits: 0 },
        DigitalOutputs { bits: 7 },
        SendIr { byte: 0 },
        SendIr { byte: 255 },
        Script { commands: vec![] },
        Script {
            commands: full_script,
        },
        Script {
            commands: vec![
                WaitEvent { event: -5 },
                Stream { packets: vec![6] },
                Song {
                    number: 15,
                    notes: notes(
                        3,
                        Note {
                            number: 60,
                            duration: 32,
                        },
                    ),
                },
            ],
        },
        PlayScript,
        ShowScript,
        WaitTime { tenths: 0 },
        WaitTime { tenths: 255 },
        WaitDistance {
            millimetres: i16::MIN,
        },
        WaitDistance {
            millimetres: i16::MAX,
        },
        WaitAngle { degrees: i16::MIN },
        WaitAngle { degrees: i16::MAX },
        WaitEvent { event: 1 },
        WaitEvent { event: 22 },
        WaitEvent { event: -1 },
        WaitEvent { event: -22 },
    ]
}

fn create2_commands() -> Vec<Command> {
    use Command::*;
    vec![
        Reset,
        Stop,
        Power,
        Clean,
        Max,
        SeekDock,
        Motors { bits: 0 },
        Motors { bits: 31 },
        PwmMotors {
            main_brush: -127,
            side_brush: -127,
            vacuum: 0,
        },
        PwmMotors {
            main_brush: 127,
            side_brush: 127,
            vacuum: 127,
        },
        DrivePwm {
            right: -255,
            left: 255,
        },
        DrivePwm {
            right: 255,
            left: -255,
        },
        SchedulingLeds {
            weekdays: 0,
            schedule: 0,
        },
        SchedulingLeds {
            weekdays: 127,
            schedule: 31,
        },
        DigitLedsRaw {
            digits: [0, 1, 64, 127],
        },
        DigitLedsAscii { digits: *b" A~9" },
        Buttons { bits: 0 },
        Buttons { bits: 255 },
        Schedule {
            days: 0,
            times: [ScheduleTime::default(); 7],
        },
        Schedule {
            days: 127,
            times: [ScheduleTime {
                hour: 23,
                minute: 59,
            }; 7],
        },
        SetDayTime {
            day: 0,
            hour: 0,
            minute: 0,
        },
        SetDayTime {
            day: 6,
            hour: 23,
            minute: 59,
        },
    ]
}

fn all_commands(dialect: Dialect) -> Vec<Command> {
    let mut commands = shared_commands(dialect);
    commands.extend(match dialect {
        Create => create_commands(),
        Create2 => create2_commands(),
    });
    commands
}

#[test]
fn every_command_round_trips_at_its_edges() {
    let mut names = BTreeSet::new();
    for dialect in Dialect::ALL {
        let commands = all_commands(dialect);
        let mut stream = Vec::new();
        for command in &commands {
            let bytes = command
                .encode(dialect)
                .unwrap_or_else(|e| panic!("{command:?} on the {dialect}: {e}"));
            assert_eq!(bytes[0], command.opcode());
            assert_eq!(Command::wire_len(&bytes, dialect), Ok(bytes.len()));
            assert_eq!(
                Command::decode(&bytes, dialect),
                Ok((command.clone(), bytes.len())),
                "{command:?} on the {dialect}"
            );
            // Every proper prefix is reported as truncated, never mis-decoded.
            for cut in 0..bytes.len() {
                assert!(
                    matches!(
                        Command::decode(&bytes[..cut], dialect),
                        Err(OiError::Truncated { .. })
                    ),
                    "{command:?} cut at {cut}"
                );
            }
            stream.extend_from_slice(&bytes);
            names.insert(command.name());
        }
        assert_eq!(Command::decode_all(&stream, dialect).unwrap(), commands);
    }
    // Every variant of `Command` (44 of them) has at least one sample above.
    assert_eq!(names.len(), 44, "{names:?}");
}

#[test]
fn commands_of_one_robot_are_refused_for_the_other() {
    for (dialect, other) in [(Create, Create2), (Create2, Create)] {
        let only_here = match dialect {
            Create => create_commands(),
            Create2 => create2_commands(),
        };
        for command in only_here {
            assert!(command.exists_in(dialect) && !command.exists_in(other));
            assert_eq!(
                command.encode(other),
                Err(OiError::NotInDialect {
                    command: command.name(),
                    opcode: command.opcode(),
                    dialect: other,
                })
            );
            // The same bytes mean something else (or nothing) on the other robot.
            let bytes = command.encode(dialect).unwrap();
            if let Ok((decoded, _)) = Command::decode(&bytes, other) {
                assert_ne!(decoded, command);
            }
        }
    }
}

#[test]
fn out_of_range_arguments_are_rejected_naming_the_field() {
    use Command::*;
    let arc = |mm| Drive {
        velocity: 0,
        radius: DriveRadius::Arc(mm),
    };
    let script_of = |n| Script {
        commands: vec![
            Drive {
                velocity: 0,
                radius: DriveRadius::Straight
            };
            n
        ],
    };
    let cases: Vec<(Command, Dialect, &str, i64)> = vec![
        (
            Drive {
                velocity: -501,
                radius: DriveRadius::Straight,
            },
            Create,
            "drive velocity",
            -501,
        ),
        (
            Drive {
                velocity: 501,
                radius: DriveRadius::Straight,
            },
            Create2,
            "drive velocity",
            501,
        ),
        (arc(2001), Create, "drive radius", 2001),
        (arc(-2001), Create2, "drive radius", -2001),
        (arc(-1), Create, "drive radius", -1),
        (arc(1), Create2, "drive radius", 1),
        (
            DriveDirect {
                right: 501,
                left: 0,
            },
            Create,
            "drive direct right velocity",
            501,
        ),
        (
            DriveDirect {
                right: 0,
                left: -501,
            },
            Create2,
            "drive direct left velocity",
            -501,
        ),
        (
            DrivePwm {
                right: 256,
                left: 0,
            },
            Create2,
            "drive pwm right duty cycle",
            256,
        ),
        (
            DrivePwm {
                right: 0,
                left: -256,
            },
            Create2,
            "drive pwm left duty cycle",
            -256,
        ),
        (
            Song {
                number: 16,
                notes: notes(
                    1,
                    Note {
                        number: 60,
                        duration: 1,
                    },
                ),
            },
            Create,
            "song number",
            16,
        ),
        (
            Song {
                number: 5,
                notes: notes(
                    1,
                    Note {
                        number: 60,
                        duration: 1,
                    },
                ),
            },
            Create2,
            "song number",
            5,
        ),
        (
            Song {
                number: 0,
                notes: vec![],
            },
            Create,
            "song length",
            0,
        ),
        (
            Song {
                number: 0,
                notes: notes(
                    17,
                    Note {
                        number: 60,
                        duration: 1,
                    },
                ),
            },
            Create2,
            "song length",
            17,
        ),
        (Play { number: 16 }, Create, "play song number", 16),
        (Play { number: 5 }, Create2, "play song number", 5),
        (
            Leds {
                bits: 1,
                power_color: 0,
                power_intensity: 0,
            },
            Create,
            "LED bits",
            1,
        ),
        (
            Leds {
                bits: 16,
                power_color: 0,
                power_intensity: 0,
            },
            Create2,
            "LED bits",
            16,
        ),
        (Demo { number: -2 }, Create, "demo number", -2),
        (Demo { number: 10 }, Create, "demo number", 10),
        (
            LowSideDrivers { bits: 8 },
            Create,
            "low side driver bits",
            8,
        ),
        (DigitalOutputs { bits: 8 }, Create, "digital output bits", 8),
        (
            PwmLowSideDrivers {
                driver2: 129,
                driver1: 0,
                driver0: 0,
            },
            Create,
            "low side driver 2 duty cycle",
            129,
        ),
        (
            PwmLowSideDrivers {
                driver2: 0,
                driver1: 255,
                driver0: 0,
            },
            Create,
            "low side driver 1 duty cycle",
            255,
        ),
        (
            PwmLowSideDrivers {
                driver2: 0,
                driver1: 0,
                driver0: 129,
            },
            Create,
            "low side driver 0 duty cycle",
            129,
        ),
        (script_of(21), Create, "script length", 105),
        (WaitEvent { event: 0 }, Create, "wait event", 0),
        (WaitEvent { event: 23 }, Create, "wait event", 23),
        (WaitEvent { event: -23 }, Create, "wait event", -23),
        (Motors { bits: 32 }, Create2, "motor bits", 32),
        (
            PwmMotors {
                main_brush: -128,
                side_brush: 0,
                vacuum: 0,
            },
            Create2,
            "main brush duty cycle",
            -128,
        ),
        (
            PwmMotors {
                main_brush: 0,
                side_brush: -128,
                vacuum: 0,
            },
            Create2,
            "side brush duty cycle",
            -128,
        ),
        (
            PwmMotors {
                main_brush: 0,
                side_brush: 0,
                vacuum: -1,
            },
            Create2,
            "vacuum duty cycle",
            -1,
        ),
        (
            SchedulingLeds {
                weekdays: 128,
                schedule: 0,
            },
            Create2,
            "weekday LED bits",
            128,
        ),
        (
            SchedulingLeds {
                weekdays: 0,
                schedule: 32,
            },
            Create2,
            "scheduling LED bits",
            32,
        ),
        (
            DigitLedsRaw {
                digits: [0, 0, 0, 128],
            },
            Create2,
            "digit segment bits",
            128,
        ),
        (
            DigitLedsAscii {
                digits: [31, 65, 65, 65],
            },
            Create2,
            "digit ASCII code",
            31,
        ),
        (
            DigitLedsAscii {
                digits: [65, 65, 65, 127],
            },
            Create2,
            "digit ASCII code",
            127,
        ),
        (
            Schedule {
                days: 128,
                times: [ScheduleTime::default(); 7],
            },
            Create2,
            "schedule days",
            128,
        ),
        (
            Schedule {
                days: 1,
                times: [ScheduleTime {
                    hour: 24,
                    minute: 0,
                }; 7],
            },
            Create2,
            "schedule hour",
            24,
        ),
        (
            Schedule {
                days: 1,
                times: [ScheduleTime {
                    hour: 0,
                    minute: 60,
                }; 7],
            },
            Create2,
            "schedule minute",
            60,
        ),
        (
            SetDayTime {
                day: 7,
                hour: 0,
                minute: 0,
            },
            Create2,
            "day",
            7,
        ),
        (
            SetDayTime {
                day: 0,
                hour: 24,
                minute: 0,
            },
            Create2,
            "hour",
            24,
        ),
        (
            SetDayTime {
                day: 0,
                hour: 0,
                minute: 60,
            },
            Create2,
            "minute",
            60,
        ),
        (
            Stream {
                packets: vec![100; 4],
            },
            Create2,
            "stream frame length",
            4 * 81,
        ),
        (
            Stream {
                packets: vec![7; 256],
            },
            Create,
            "stream packet count",
            256,
        ),
        (
            QueryList {
                packets: vec![7; 256],
            },
            Create2,
            "query list packet count",
            256,
        ),
    ];
    for (command, dialect, field, value) in cases {
        let error = command.encode(dialect).unwrap_err();
        match &error {
            OiError::OutOfRange {
                field: f,
                value: v,
                allowed,
            } => {
                assert_eq!((*f, *v), (field, value), "{command:?}");
                let message = error.to_string();
                assert!(message.contains(field) && message.contains(&value.to_string()));
                assert!(message.contains(allowed));
            }
            other => panic!("{command:?}: expected OutOfRange on {field}, got {other:?}"),
        }
    }
}

#[test]
fn decoding_checks_ranges_too() {
    let field_of = |bytes: &[u8], dialect| match Command::decode(bytes, dialect) {
        Err(OiError::OutOfRange { field, .. }) => field,
        other => panic!("{bytes:?}: {other:?}"),
    };
    assert_eq!(field_of(&[129, 12], Create), "baud code");
    assert_eq!(field_of(&[150, 2], Create2), "stream state");
    assert_eq!(
        field_of(&[145, 0x01, 0xF5, 0, 0], Create),
        "drive direct right velocity"
    );
    assert_eq!(field_of(&[158, 0], Create), "wait event");
    assert_eq!(field_of(&[168, 7, 0, 0], Create2), "day");
    assert_eq!(
        Command::decode(&[142, 43], Create),
        Err(OiError::UnknownPacket(43))
    );
    assert_eq!(
        Command::decode(&[149, 1, 102], Create2),
        Err(OiError::UnknownPacket(102))
    );
    assert_eq!(
        Command::decode(&[200], Create2),
        Err(OiError::UnknownOpcode {
            opcode: 200,
            dialect: Create2
        })
    );
}

#[test]
fn golden_commands() {
    // Create OI specification examples.
    let drive = Command::Drive {
        velocity: -200,
        radius: DriveRadius::Arc(500),
    };
    assert_eq!(drive.encode(Create).unwrap(), [137, 255, 56, 1, 244]);
    assert_eq!(
        Command::decode(&[137, 255, 56, 1, 244], Create).unwrap().0,
        drive
    );
    assert_eq!(
        Command::Stream {
            packets: vec![29, 13]
        }
        .encode(Create)
        .unwrap(),
        [148, 2, 29, 13]
    );
    assert_eq!(
        Command::QueryList {
            packets: vec![29, 13]
        }
        .encode(Create)
        .unwrap(),
        [149, 2, 29, 13]
    );
    // Drive Direct: right wheel first, each signed 16-bit big-endian (my own example).
    let direct = Command::DriveDirect {
        right: -200,
        left: 500,
    };
    assert_eq!(direct.encode(Create2).unwrap(), [145, 255, 56, 1, 244]);
    assert_eq!(
        Command::Baud(BaudRate::B57600).encode(Create).unwrap(),
        [129, 10]
    );
    assert_eq!(BaudRate::B57600.bits_per_second(), 57600);
    assert_eq!(Command::Start.encode(Create2).unwrap(), [128]);
    assert_eq!(Command::Reset.encode(Create2).unwrap(), [7]);
    assert_eq!(Command::Stop.encode(Create2).unwrap(), [173]);
}

// ---------------------------------------------------------------- sensor packets and replies

#[test]
fn every_packet_round_trips_at_its_min_and_max() {
    assert_eq!(SENSOR_PACKETS.len(), 52);
    for info in &SENSOR_PACKETS {
        for value in [info.min(), info.max()] {
            let reading = SensorReading::new(info.id, value).unwrap();
            assert_eq!(reading.value.as_i32(), value);
            let bytes = reading.encode().unwrap();
            assert_eq!(bytes.len(), info.size());
            assert_eq!(SensorReading::decode(info.id, &bytes), Ok(reading));
            for dialect in Dialect::ALL {
                if !info.exists_in(dialect) {
                    assert_eq!(
                        sensor_reply_len(&[info.id], dialect),
                        Err(OiError::UnknownPacket(info.id))
                    );
                    continue;
                }
                let reply = encode_sensor_reply(&[info.id], &[reading], dialect).unwrap();
                assert_eq!(reply, bytes);
                assert_eq!(
                    decode_sensor_reply(&[info.id], &reply, dialect).unwrap(),
                    [reading]
                );
                let frame = encode_stream_frame(&[reading], ChecksumRule::IncludingHeader).unwrap();
                let decoded =
                    decode_stream_frame(&frame, ChecksumAcceptance::Either, dialect).unwrap();
                assert_eq!(decoded.readings, [reading]);
            }
        }
        for value in [info.min() - 1, info.max() + 1] {
            assert!(matches!(
                SensorReading::new(info.id, value),
                Err(OiError::OutOfRange { .. })
            ));
        }
    }
    assert_eq!(SensorReading::new(6, 0), Err(OiError::UnknownPacket(6)));
    assert_eq!(SensorReading::new(59, 0), Err(OiError::UnknownPacket(59)));
}

#[test]
fn packet_table_matches_the_specification_summary() {
    let signed: Vec<u8> = SENSOR_PACKETS
        .iter()
        .filter(|p| p.signed())
        .map(|p| p.id)
        .collect();
    assert_eq!(
        signed,
        [19, 20, 23, 24, 39, 40, 41, 42, 43, 44, 54, 55, 56, 57]
    );
    let two_bytes: Vec<u8> = SENSOR_PACKETS
        .iter()
        .filter(|p| p.size() == 2)
        .map(|p| p.id)
        .collect();
    assert_eq!(
        two_bytes,
        [
            19, 20, 22, 23, 25, 26, 27, 28, 29, 30, 31, 33, 39, 40, 41, 42, 43, 44, 46, 47, 48, 49,
            50, 51, 54, 55, 56, 57
        ]
    );
    assert_eq!(packet_info(24).unwrap().encoding, Encoding::I8);
    assert_eq!(packet_info(22).unwrap().unit.symbol(), "mV");
}

#[test]
fn group_sizes_are_the_sums_of_their_members() {
    let stated = [
        (0, 26),
        (1, 10),
        (2, 6),
        (3, 10),
        (4, 14),
        (5, 12),
        (6, 52),
        (100, 80),
        (101, 28),
        (106, 12),
        (107, 9),
    ];
    assert_eq!(SENSOR_GROUPS.len(), stated.len());
    for (group, (id, size)) in SENSOR_GROUPS.iter().zip(stated) {
        assert_eq!((group.id, group.size), (id, size));
        let members = expand_packet_ids(&[id], Create2).unwrap();
        assert_eq!(members, group.members().collect::<Vec<_>>());
        let sum: usize = members
            .iter()
            .map(|&m| packet_info(m).unwrap().size())
            .sum();
        assert_eq!(sum, size, "group {id}");
        assert_eq!(sensor_reply_len(&[id], Create2), Ok(size));
        assert_eq!(sensor_reply_len(&[id], Create).is_ok(), id <= 6);
    }
    assert_eq!(
        expand_packet_ids(&[0], Create).unwrap(),
        (7..=26).collect::<Vec<_>>()
    );
    assert_eq!(
        expand_packet_ids(&[101], Create2).unwrap(),
        (43..=58).collect::<Vec<_>>()
    );
    assert_eq!(
        expand_packet_ids(&[106], Create2).unwrap(),
        (46..=51).collect::<Vec<_>>()
    );
    assert_eq!(
        expand_packet_ids(&[107], Create2).unwrap(),
        (54..=58).collect::<Vec<_>>()
    );
}

#[test]
fn group_reply_round_trips() {
    for dialect in Dialect::ALL {
        let group = match dialect {
            Create => 6,
            Create2 => 100,
        };
        let ids = expand_packet_ids(&[group], dialect).unwrap();
        let readings: Vec<SensorReading> = ids
            .iter()
            .map(|&id| SensorReading::new(id, packet_info(id).unwrap().max()).unwrap())
            .collect();
        let reply = encode_sensor_reply(&[group], &readings, dialect).unwrap();
        assert_eq!(reply.len(), sensor_reply_len(&[group], dialect).unwrap());
        assert_eq!(
            decode_sensor_reply(&[group], &reply, dialect).unwrap(),
            readings
        );
    }
}

// ---------------------------------------------------------------- stream frames

/// Create OI specification, Stream: packets 29 (0x02 0x19 = 537) and 13 (0). Checksum 163:
/// 19 + 5 + 29 + 2 + 25 + 13 + 0 + 163 = 256, so it satisfies the rule including the header.
const SPEC_FRAME: [u8; 8] = [19, 5, 29, 2, 25, 13, 0, 163];
/// The same readings with the checksum computed without the header: 256 − 74 = 182.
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

fn frames(events: &[ParseEvent]) -> Vec<Frame> {
    events
        .iter()
        .filter_map(|e| match e {
            ParseEvent::Frame(f) => Some(f.clone()),
            _ => None,
        })
        .collect()
}

/// Merges adjacent `Garbage` events (their split depends on how the bytes were chunked).
fn merged(events: Vec<ParseEvent>) -> Vec<ParseEvent> {
    let mut out: Vec<ParseEvent> = Vec::new();
    for event in events {
        if let (Some(ParseEvent::Garbage { skipped: a }), ParseEvent::Garbage { skipped: b }) =
            (out.last_mut(), &event)
        {
            *a += b;
            continue;
        }
        out.push(event);
    }
    out
}

fn parse_in_chunks(
    bytes: &[u8],
    chunks: &[usize],
    dialect: Dialect,
    acceptance: ChecksumAcceptance,
) -> Vec<ParseEvent> {
    let mut parser = StreamParser::new(dialect, acceptance);
    let mut events = Vec::new();
    let mut rest = bytes;
    let mut sizes = chunks.iter().cycle();
    while !rest.is_empty() {
        let size = sizes
            .next()
            .copied()
            .unwrap_or(rest.len())
            .clamp(1, rest.len());
        let (chunk, after) = rest.split_at(size);
        events.extend(parser.push(chunk));
        assert!(
            parser.buffered() < MAX_FRAME_LEN,
            "holds {} bytes",
            parser.buffered()
        );
        rest = after;
    }
    events.extend(parser.finish());
    assert_eq!(parser.buffered(), 0);
    events
}

#[test]
fn golden_frames_under_both_rules() {
    for (bytes, rule) in [
        (SPEC_FRAME, ChecksumRule::IncludingHeader),
        (EXCLUDING_FRAME, ChecksumRule::ExcludingHeader),
    ] {
        assert_eq!(encode_stream_frame(&spec_readings(), rule).unwrap(), bytes);
        for acceptance in [ChecksumAcceptance::Either, ChecksumAcceptance::Only(rule)] {
            let frame = decode_stream_frame(&bytes, acceptance, Create).unwrap();
            assert_eq!(frame.readings, spec_readings());
            assert_eq!(frame.checksum_rule, rule);
        }
    }
    let including = ChecksumAcceptance::Only(ChecksumRule::IncludingHeader);
    assert_eq!(
        decode_stream_frame(&EXCLUDING_FRAME, including, Create),
        Err(OiError::BadChecksum {
            expected: 163,
            found: 182
        })
    );
    assert_eq!(
        decode_stream_frame(&[18, 0, 0], including, Create),
        Err(OiError::BadHeader(18))
    );
}

/// A stream of frames with garbage before and between them, and what it should yield.
fn mixed_stream() -> (Vec<u8>, Vec<Frame>) {
    let frame = |ids: &[u8], readings: Vec<SensorReading>, rule| {
        let bytes = encode_stream_frame_with_ids(ids, &readings, rule, Create2).unwrap();
        (
            bytes,
            Frame {
                ids: ids.to_vec(),
                readings,
                checksum_rule: rule,
            },
        )
    };
    // A stray 19 inside data: packet 7 = 19, packet 29 = 0x1313, and n itself = 19 + 3.
    let stray = frame(
        &[7, 29, 19],
        vec![
            SensorReading::new(7, 19).unwrap(),
            SensorReading::new(29, 0x1313).unwrap(),
            SensorReading::new(19, 19).unwrap(),
        ],
        ChecksumRule::ExcludingHeader,
    );
    let group: Vec<SensorReading> = (46..=51)
        .map(|id| SensorReading::new(id, 19 * id as i32).unwrap())
        .collect();
    let group = frame(&[106], group, ChecksumRule::IncludingHeader);
    let spec = (
        SPEC_FRAME.to_vec(),
        frame(&[29, 13], spec_readings(), ChecksumRule::IncludingHeader).1,
    );
    // Garbage before and between the frames, with false starts (a 19 and a short length).
    let mut bytes = vec![0, 1, 2, 19, 4, 19, 3, 7];
    let between: [&[u8]; 3] = [&[19, 1], &[42, 19, 2], &[]];
    let mut expected = Vec::new();
    for ((frame_bytes, frame), garbage) in [spec, stray, group].into_iter().zip(between) {
        bytes.extend_from_slice(&frame_bytes);
        expected.push(frame);
        bytes.extend_from_slice(garbage);
    }
    (bytes, expected)
}

#[test]
fn frames_split_at_every_byte_are_recovered() {
    let (bytes, expected) = mixed_stream();
    let whole = merged(parse_in_chunks(
        &bytes,
        &[bytes.len()],
        Create2,
        ChecksumAcceptance::Either,
    ));
    assert_eq!(frames(&whole), expected);
    // Everything resolves as it arrives: nothing waits for `finish`.
    let mut parser = StreamParser::new(Create2, ChecksumAcceptance::Either);
    assert_eq!(frames(&parser.push(&bytes)), expected);
    assert_eq!(parser.buffered(), 0);
    assert!(
        whole
            .iter()
            .any(|e| matches!(e, ParseEvent::Garbage { .. }))
    );
    for cut in 0..=bytes.len() {
        let mut parser = StreamParser::new(Create2, ChecksumAcceptance::Either);
        let mut events = parser.push(&bytes[..cut]);
        events.extend(parser.push(&bytes[cut..]));
        events.extend(parser.finish());
        assert_eq!(merged(events), whole, "cut at {cut}");
    }
    let byte_by_byte = merged(parse_in_chunks(
        &bytes,
        &[1],
        Create2,
        ChecksumAcceptance::Either,
    ));
    assert_eq!(byte_by_byte, whole);
}

#[test]
fn garbage_before_and_between_frames_is_counted() {
    let mut bytes = vec![1, 2, 3];
    bytes.extend_from_slice(&SPEC_FRAME);
    bytes.extend_from_slice(&[200, 201]);
    bytes.extend_from_slice(&SPEC_FRAME);
    let mut parser = StreamParser::new(Create, ChecksumAcceptance::Either);
    let events = parser.push(&bytes);
    assert_eq!(events.len(), 4, "{events:?}");
    assert_eq!(events[0], ParseEvent::Garbage { skipped: 3 });
    assert!(matches!(events[1], ParseEvent::Frame(_)));
    assert_eq!(events[2], ParseEvent::Garbage { skipped: 2 });
    assert!(matches!(events[3], ParseEvent::Frame(_)));
}

#[test]
fn corrupted_checksum_is_reported_then_the_next_frame_parsed() {
    for (corrupt, acceptance, expected) in [
        (164, ChecksumAcceptance::Either, 163),
        (
            0,
            ChecksumAcceptance::Only(ChecksumRule::ExcludingHeader),
            182,
        ),
    ] {
        let mut bytes = SPEC_FRAME.to_vec();
        bytes[7] = corrupt;
        let good = encode_stream_frame(
            &spec_readings(),
            match acceptance {
                ChecksumAcceptance::Only(rule) => rule,
                ChecksumAcceptance::Either => ChecksumRule::IncludingHeader,
            },
        )
        .unwrap();
        bytes.extend_from_slice(&good);
        let events = parse_in_chunks(&bytes, &[3], Create, acceptance);
        assert_eq!(
            events[0],
            ParseEvent::BadChecksum {
                expected,
                found: corrupt
            }
        );
        assert_eq!(events.len(), 2, "{events:?}");
        assert_eq!(frames(&events)[0].readings, spec_readings());
    }
    // A corrupted data byte also breaks the checksum.
    let mut bytes = SPEC_FRAME.to_vec();
    bytes[3] = 3;
    bytes.extend_from_slice(&SPEC_FRAME);
    let events = parse_in_chunks(&bytes, &[5], Create, ChecksumAcceptance::Either);
    assert_eq!(
        events[0],
        ParseEvent::BadChecksum {
            expected: 162,
            found: 163
        }
    );
    assert_eq!(frames(&events).len(), 1);
}

#[test]
fn unknown_packet_id_is_reported() {
    // A well-formed frame (checksum holds) naming packet 200: 19 + 2 + 200 + 0 + 35 = 256.
    let mut bytes = vec![19, 2, 200, 0, 35];
    bytes.extend_from_slice(&SPEC_FRAME);
    let events = parse_in_chunks(&bytes, &[2], Create, ChecksumAcceptance::Either);
    assert_eq!(events[0], ParseEvent::UnknownPacket(200));
    assert_eq!(events.len(), 2, "{events:?}");
    assert_eq!(frames(&events)[0].readings, spec_readings());
    // Packet 43 exists on the Create 2 only.
    let reading = SensorReading::new(43, -1).unwrap();
    let frame = encode_stream_frame(&[reading], ChecksumRule::IncludingHeader).unwrap();
    let mut parser = StreamParser::new(Create, ChecksumAcceptance::Either);
    assert_eq!(parser.push(&frame), [ParseEvent::UnknownPacket(43)]);
    let mut parser = StreamParser::new(Create2, ChecksumAcceptance::Either);
    assert_eq!(frames(&parser.push(&frame))[0].readings, [reading]);
}

#[test]
fn length_mismatch_is_reported() {
    // n = 2 but packet 29 needs 1 + 2 bytes; the checksum holds: 19 + 2 + 29 + 2 + 204 = 256.
    let bytes = [19, 2, 29, 2, 204];
    let mut parser = StreamParser::new(Create, ChecksumAcceptance::Either);
    assert_eq!(
        parser.push(&bytes),
        [ParseEvent::LengthMismatch {
            declared: 2,
            needed: 3
        }]
    );
    assert_eq!(
        decode_stream_frame(&bytes, ChecksumAcceptance::Either, Create),
        Err(OiError::LengthMismatch {
            declared: 2,
            needed: 3
        })
    );
}

#[test]
fn a_false_start_with_a_long_length_does_not_lose_frames() {
    // A stray 19 followed by 250 (a candidate of 253 bytes): the parser waits for it, rejects it
    // and finds the frames inside it.
    let mut bytes = vec![19, 250];
    for _ in 0..40 {
        bytes.extend_from_slice(&SPEC_FRAME);
    }
    let events = parse_in_chunks(&bytes, &[7], Create, ChecksumAcceptance::Either);
    assert_eq!(frames(&events).len(), 40);
    assert_eq!(events[0], ParseEvent::Garbage { skipped: 2 });
    // At the end of a stream, a false start is resolved by `finish`.
    let mut bytes = vec![19, 250];
    bytes.extend_from_slice(&SPEC_FRAME);
    let mut parser = StreamParser::new(Create, ChecksumAcceptance::Either);
    assert!(parser.push(&bytes).is_empty());
    assert_eq!(frames(&parser.finish()).len(), 1);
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
    let frame = decode_stream_frame(&bytes, ChecksumAcceptance::Either, Dialect::Create).unwrap();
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

// ---------------------------------------------------------------- property tests

fn noisy_byte() -> impl Strategy<Value = u8> {
    prop_oneof![1 => Just(STREAM_HEADER), 4 => any::<u8>()]
}

fn known_ids(dialect: Dialect) -> Vec<u8> {
    (0..=255u8)
        .filter(|&id| PacketId::resolve(id, dialect).is_ok())
        .collect()
}

/// A valid frame: its bytes and what it should decode to.
fn valid_frame(dialect: Dialect) -> impl Strategy<Value = (Vec<u8>, Frame)> {
    let ids = proptest::collection::vec(proptest::sample::select(known_ids(dialect)), 0..6);
    (ids, any::<bool>(), any::<u64>()).prop_map(move |(mut ids, excluding, seed)| {
        // Keep n within one byte.
        while ids.len()
            + ids
                .iter()
                .map(|&id| PacketId::resolve(id, dialect).unwrap().size())
                .sum::<usize>()
            > 255
        {
            ids.pop();
        }
        let rule = if excluding {
            ChecksumRule::ExcludingHeader
        } else {
            ChecksumRule::IncludingHeader
        };
        let mut state = seed;
        let readings: Vec<SensorReading> = expand_packet_ids(&ids, dialect)
            .unwrap()
            .into_iter()
            .map(|id| {
                // A small xorshift for the values, so that the strategy stays simple.
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let info = packet_info(id).unwrap();
                let span = (info.max() - info.min()) as u64 + 1;
                SensorReading::new(id, info.min() + (state % span) as i32).unwrap()
            })
            .collect();
        let bytes = encode_stream_frame_with_ids(&ids, &readings, rule, dialect).unwrap();
        (
            bytes,
            Frame {
                ids,
                readings,
                checksum_rule: rule,
            },
        )
    })
}

/// Whether a candidate frame starting at `at` in `bytes` has a valid checksum under either rule.
fn checksum_holds_at(bytes: &[u8], at: usize) -> bool {
    let Some(&n) = bytes.get(at + 1) else {
        return false;
    };
    let Some(candidate) = bytes.get(at..at + usize::from(n) + 3) else {
        return false;
    };
    let sum = candidate.iter().fold(0u8, |s, &b| s.wrapping_add(b));
    sum == 0 || sum == STREAM_HEADER
}

fn dialect() -> impl Strategy<Value = Dialect> {
    prop_oneof![Just(Create), Just(Create2)]
}

proptest! {
    #[test]
    fn parser_never_panics_on_arbitrary_bytes(
        bytes in proptest::collection::vec(noisy_byte(), 0..2000),
        chunks in proptest::collection::vec(1usize..300, 1..20),
        dialect in dialect(),
        either in any::<bool>(),
    ) {
        let acceptance = if either {
            ChecksumAcceptance::Either
        } else {
            ChecksumAcceptance::Only(ChecksumRule::IncludingHeader)
        };
        // `parse_in_chunks` also checks that the parser holds back less than one frame.
        let chunked = merged(parse_in_chunks(&bytes, &chunks, dialect, acceptance));
        // How the bytes are chunked changes nothing but the split of garbage reports.
        let whole = merged(parse_in_chunks(&bytes, &[bytes.len().max(1)], dialect, acceptance));
        prop_assert_eq!(chunked, whole);
    }

    #[test]
    fn valid_frames_are_recovered_in_order_through_garbage(
        (dialect, parts) in dialect().prop_flat_map(|dialect| (
            Just(dialect),
            proptest::collection::vec(
                (proptest::collection::vec(noisy_byte(), 0..24), valid_frame(dialect)),
                1..8,
            ),
        )),
        tail in proptest::collection::vec(noisy_byte(), 0..24),
        chunks in proptest::collection::vec(1usize..64, 1..10),
    ) {
        let mut bytes = Vec::new();
        let mut garbage_starts = Vec::new();
        let mut expected = Vec::new();
        for (garbage, (frame_bytes, frame)) in parts {
            garbage_starts.extend((0..garbage.len()).map(|i| bytes.len() + i));
            bytes.extend_from_slice(&garbage);
            bytes.extend_from_slice(&frame_bytes);
            expected.push(frame);
        }
        garbage_starts.extend((0..tail.len()).map(|i| bytes.len() + i));
        bytes.extend_from_slice(&tail);
        // The garbage must not hold a frame of its own: no 19 in it may start a candidate
        // whose checksum holds (such a candidate is a valid frame, or a well-formed frame
        // naming unknown packets, and may swallow the real frame after it).
        prop_assume!(garbage_starts
            .iter()
            .all(|&at| bytes[at] != STREAM_HEADER || !checksum_holds_at(&bytes, at)));
        let events = parse_in_chunks(&bytes, &chunks, dialect, ChecksumAcceptance::Either);
        prop_assert_eq!(frames(&events), expected);
    }
}
