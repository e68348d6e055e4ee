//! Open Interface commands: one opcode byte followed by its data bytes, two-byte values high
//! byte first (Create OI specification §"Open Interface Command Reference"; Create 2 OI
//! specification §"Open Interface Commands").
//!
//! The Create 2 drops the Create's cargo bay, demo and script commands and reuses some of their
//! opcodes: 135 is Cover on a Create and Clean on a Create 2, 136 Demo / Max, 138 Low Side
//! Drivers / Motors, 143 Cover and Dock / Seek Dock, 144 PWM Low Side Drivers / PWM Motors.
//! [`Command::encode`] and [`Command::decode`] therefore take a [`Dialect`]; a command that the
//! robot of that dialect does not have is [`OiError::NotInDialect`].
//!
//! Unsure, to check against the PDFs (written from memory of the specifications):
//! - Control (130) is accepted by both robots as a synonym of Safe (the Create 2 / Roomba OI
//!   keeps it "for backward compatibility", as I remember); Power (133) is taken as Create 2 only.
//! - Scheduling LEDs (162) is included for the Create 2 although the task list did not name it.
//! - Song note numbers are not range-checked (the specifications play notes 31–127; I do not
//!   remember with confidence whether other numbers are rests or rejected).
//! - Wait Event (158) takes event numbers 1–22 (22 = "OI mode is Passive"), negated for the
//!   inverse event.
//! - PWM Low Side Drivers (144) sends the duty cycles in the order driver 2, driver 1, driver 0,
//!   each 0–128 (128 = 100 %).
//! - PWM Motors (144, Create 2): main brush −127..127, side brush −127..127, vacuum 0..127,
//!   in that order.
//! - LED bits (139): Create bit 1 Play, bit 3 Advance; Create 2 bit 0 Debris, bit 1 Spot, bit 2
//!   Dock, bit 3 Check Robot. Motors (138): bit 0 side brush, 1 vacuum, 2 main brush, 3 side
//!   brush clockwise, 4 main brush outward.
//! - Digit LEDs Raw (163): segments in bits 0–6, bit 7 taken as reserved (rejected).
//! - Song and Play take songs 0–15 on the Create and 0–4 on the Create 2.
//! - Stream with zero packets is accepted (an empty stream); the robot's reaction is untested.

use serde::{Deserialize, Serialize};

use super::dialect::Dialect;
use super::error::OiError;
use super::packets::PacketId;

/// The serial baud rates of the Baud command (129), by their codes 0–11.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BaudRate {
    B300 = 0,
    B600 = 1,
    B1200 = 2,
    B2400 = 3,
    B4800 = 4,
    B9600 = 5,
    B14400 = 6,
    B19200 = 7,
    B28800 = 8,
    B38400 = 9,
    B57600 = 10,
    B115200 = 11,
}

impl BaudRate {
    /// All rates, in code order.
    pub const ALL: [BaudRate; 12] = [
        BaudRate::B300,
        BaudRate::B600,
        BaudRate::B1200,
        BaudRate::B2400,
        BaudRate::B4800,
        BaudRate::B9600,
        BaudRate::B14400,
        BaudRate::B19200,
        BaudRate::B28800,
        BaudRate::B38400,
        BaudRate::B57600,
        BaudRate::B115200,
    ];

    /// Its code on the wire.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The rate of code `code` (0–11).
    pub fn from_code(code: u8) -> Result<BaudRate, OiError> {
        BaudRate::ALL
            .get(usize::from(code))
            .copied()
            .ok_or(OiError::OutOfRange {
                field: "baud code",
                value: i64::from(code),
                allowed: "0..=11",
            })
    }

    pub fn bits_per_second(self) -> u32 {
        match self {
            BaudRate::B300 => 300,
            BaudRate::B600 => 600,
            BaudRate::B1200 => 1200,
            BaudRate::B2400 => 2400,
            BaudRate::B4800 => 4800,
            BaudRate::B9600 => 9600,
            BaudRate::B14400 => 14400,
            BaudRate::B19200 => 19200,
            BaudRate::B28800 => 28800,
            BaudRate::B38400 => 38400,
            BaudRate::B57600 => 57600,
            BaudRate::B115200 => 115200,
        }
    }
}

/// The turning radius of the Drive command (137).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum DriveRadius {
    /// Drive straight: sent as 32768 (0x8000); 32767 (0x7FFF) also decodes to it.
    Straight,
    /// Turn in place clockwise: sent as −1.
    TurnInPlaceClockwise,
    /// Turn in place counter-clockwise: sent as 1.
    TurnInPlaceCounterClockwise,
    /// An arc of this radius in mm, −2000..=2000 (positive turns left); ±1 are the turn-in-place
    /// values above and are rejected here.
    Arc(i16),
}

impl DriveRadius {
    /// Its two bytes' value.
    pub fn raw(self) -> i16 {
        match self {
            DriveRadius::Straight => i16::MIN, // 0x8000
            DriveRadius::TurnInPlaceClockwise => -1,
            DriveRadius::TurnInPlaceCounterClockwise => 1,
            DriveRadius::Arc(mm) => mm,
        }
    }

    /// The radius the two bytes `raw` mean (arcs are not range-checked here).
    pub fn from_raw(raw: i16) -> DriveRadius {
        match raw {
            i16::MIN | i16::MAX => DriveRadius::Straight,
            -1 => DriveRadius::TurnInPlaceClockwise,
            1 => DriveRadius::TurnInPlaceCounterClockwise,
            mm => DriveRadius::Arc(mm),
        }
    }
}

/// One note of a song: MIDI note number and duration in 1/64 s.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Note {
    pub number: u8,
    pub duration: u8,
}

/// One day's time in a cleaning schedule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct ScheduleTime {
    pub hour: u8,
    pub minute: u8,
}

/// An Open Interface command, of the Create, the Create 2 or both.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Command {
    // ---- Both robots ----
    /// 128: start the OI (Passive mode).
    Start,
    /// 129: change the serial baud rate.
    Baud(BaudRate),
    /// 130: the old name of Safe.
    Control,
    /// 131: Safe mode.
    Safe,
    /// 132: Full mode.
    Full,
    /// 134: spot cleaning / spot cover.
    Spot,
    /// 137: drive at `velocity` mm/s (−500..=500) along `radius`.
    Drive { velocity: i16, radius: DriveRadius },
    /// 139: LEDs: `bits` (see the module doc), power LED colour (0 green – 255 red) and
    /// intensity (0 off – 255 full).
    Leds {
        bits: u8,
        power_color: u8,
        power_intensity: u8,
    },
    /// 140: store song `number` of 1–16 notes.
    Song { number: u8, notes: Vec<Note> },
    /// 141: play song `number`.
    Play { number: u8 },
    /// 142: request sensor packet or group `packet`.
    Sensors { packet: u8 },
    /// 145: drive each wheel, mm/s, −500..=500 (right first on the wire).
    DriveDirect { right: i16, left: i16 },
    /// 148: stream these packets every 15 ms.
    Stream { packets: Vec<u8> },
    /// 149: request these packets once.
    QueryList { packets: Vec<u8> },
    /// 150: pause (false) or resume (true) the stream.
    PauseResumeStream { resume: bool },

    // ---- Create only ----
    /// 135: the Cover demo.
    Cover,
    /// 136: run demo `number` (−1 aborts the current demo, 0–9 the built-in demos).
    Demo { number: i8 },
    /// 138: low side drivers on/off: bit 0 driver 0, bit 1 driver 1, bit 2 driver 2.
    LowSideDrivers { bits: u8 },
    /// 143: the Cover and Dock demo.
    CoverAndDock,
    /// 144: low side driver duty cycles, 0..=128 each (128 = 100 %).
    PwmLowSideDrivers {
        driver2: u8,
        driver1: u8,
        driver0: u8,
    },
    /// 147: cargo bay digital outputs 0–2 (bits 0–2).
    DigitalOutputs { bits: u8 },
    /// 151: send this byte over the low side driver 1 IR LED.
    SendIr { byte: u8 },
    /// 152: store a script of at most 100 bytes of commands.
    Script { commands: Vec<Command> },
    /// 153: run the stored script.
    PlayScript,
    /// 154: ask for the stored script.
    ShowScript,
    /// 155: wait this many tenths of a second.
    WaitTime { tenths: u8 },
    /// 156: wait until the robot has travelled this distance, mm.
    WaitDistance { millimetres: i16 },
    /// 157: wait until the robot has turned this angle, degrees.
    WaitAngle { degrees: i16 },
    /// 158: wait for event 1..=22, or its inverse when negative.
    WaitEvent { event: i8 },

    // ---- Create 2 only ----
    /// 7: reset the robot, as if the battery had been removed and put back.
    Reset,
    /// 173: stop the OI (Off mode).
    Stop,
    /// 133: power down (Passive mode).
    Power,
    /// 135: start the default cleaning mode.
    Clean,
    /// 136: start the Max cleaning mode.
    Max,
    /// 143: seek the dock.
    SeekDock,
    /// 138: cleaning motors on/off: bit 0 side brush, 1 vacuum, 2 main brush, 3 side brush
    /// clockwise, 4 main brush outward.
    Motors { bits: u8 },
    /// 144: cleaning motor duty cycles: brushes −127..=127, vacuum 0..=127.
    PwmMotors {
        main_brush: i8,
        side_brush: i8,
        vacuum: i8,
    },
    /// 146: drive each wheel by duty cycle, −255..=255 (right first on the wire).
    DrivePwm { right: i16, left: i16 },
    /// 162: weekday LEDs (bits 0–6, Sunday first) and scheduling LEDs (bits 0–4: colon, PM, AM,
    /// clock, schedule).
    SchedulingLeds { weekdays: u8, schedule: u8 },
    /// 163: the four 7-segment digits, leftmost (the specification's digit 3) first, segments A–G
    /// in bits 0–6.
    DigitLedsRaw { digits: [u8; 4] },
    /// 164: the four digits as ASCII 32..=126, leftmost first.
    DigitLedsAscii { digits: [u8; 4] },
    /// 165: push buttons: bit 0 Clean, 1 Spot, 2 Dock, 3 Minute, 4 Hour, 5 Day, 6 Schedule,
    /// 7 Clock.
    Buttons { bits: u8 },
    /// 167: cleaning schedule: `days` bits 0–6 (Sunday first) and a time per day, Sunday first.
    Schedule { days: u8, times: [ScheduleTime; 7] },
    /// 168: set the clock: day 0 (Sunday)..=6, hour 0..=23, minute 0..=59.
    SetDayTime { day: u8, hour: u8, minute: u8 },
}

/// Which robots have a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Robots {
    Both,
    CreateOnly,
    Create2Only,
}

/// How many data bytes follow an opcode.
#[derive(Debug, Clone, Copy)]
enum Shape {
    Fixed(usize),
    /// A count in the first data byte, then that many bytes.
    Counted,
    /// Song: number, note count, then two bytes per note.
    Song,
}

/// The largest script the Create stores, in bytes.
pub const MAX_SCRIPT_LEN: usize = 100;

fn shape(opcode: u8, dialect: Dialect) -> Option<Shape> {
    use Dialect::{Create, Create2};
    use Shape::{Counted, Fixed};
    Some(match (opcode, dialect) {
        (128 | 130 | 131 | 132 | 134 | 135 | 143, _) => Fixed(0),
        (129 | 138 | 141 | 142 | 150, _) => Fixed(1),
        (139 | 144, _) => Fixed(3),
        (137 | 145, _) => Fixed(4),
        (140, _) => Shape::Song,
        (148 | 149, _) => Counted,
        (136, Create) => Fixed(1),
        (147 | 151 | 155 | 158, Create) => Fixed(1),
        (152, Create) => Counted,
        (153 | 154, Create) => Fixed(0),
        (156 | 157, Create) => Fixed(2),
        (7 | 133 | 136 | 173, Create2) => Fixed(0),
        (165, Create2) => Fixed(1),
        (162, Create2) => Fixed(2),
        (168, Create2) => Fixed(3),
        (146 | 163 | 164, Create2) => Fixed(4),
        (167, Create2) => Fixed(15),
        _ => return None,
    })
}

fn range(
    field: &'static str,
    value: i64,
    min: i64,
    max: i64,
    allowed: &'static str,
) -> Result<(), OiError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(OiError::OutOfRange {
            field,
            value,
            allowed,
        })
    }
}

fn song_number(field: &'static str, number: u8, dialect: Dialect) -> Result<(), OiError> {
    match dialect {
        Dialect::Create => range(field, number.into(), 0, 15, "0..=15 on the Create"),
        Dialect::Create2 => range(field, number.into(), 0, 4, "0..=4 on the Create 2"),
    }
}

fn packet_ids(packets: &[u8], dialect: Dialect, field: &'static str) -> Result<usize, OiError> {
    range(field, packets.len() as i64, 0, 255, "0..=255 packet ids")?;
    let mut bytes = 0;
    for &id in packets {
        bytes += PacketId::resolve(id, dialect)?.size();
    }
    Ok(bytes)
}

fn be16(d: &[u8], at: usize) -> i16 {
    i16::from_be_bytes([d[at], d[at + 1]])
}

impl Command {
    /// Its opcode.
    pub fn opcode(&self) -> u8 {
        use Command::*;
        match self {
            Reset => 7,
            Start => 128,
            Baud(_) => 129,
            Control => 130,
            Safe => 131,
            Full => 132,
            Power => 133,
            Spot => 134,
            Cover | Clean => 135,
            Demo { .. } | Max => 136,
            Drive { .. } => 137,
            LowSideDrivers { .. } | Motors { .. } => 138,
            Leds { .. } => 139,
            Song { .. } => 140,
            Play { .. } => 141,
            Sensors { .. } => 142,
            CoverAndDock | SeekDock => 143,
            PwmLowSideDrivers { .. } | PwmMotors { .. } => 144,
            DriveDirect { .. } => 145,
            DrivePwm { .. } => 146,
            DigitalOutputs { .. } => 147,
            Stream { .. } => 148,
            QueryList { .. } => 149,
            PauseResumeStream { .. } => 150,
            SendIr { .. } => 151,
            Script { .. } => 152,
            PlayScript => 153,
            ShowScript => 154,
            WaitTime { .. } => 155,
            WaitDistance { .. } => 156,
            WaitAngle { .. } => 157,
            WaitEvent { .. } => 158,
            SchedulingLeds { .. } => 162,
            DigitLedsRaw { .. } => 163,
            DigitLedsAscii { .. } => 164,
            Buttons { .. } => 165,
            Schedule { .. } => 167,
            SetDayTime { .. } => 168,
            Stop => 173,
        }
    }

    /// Its name in the specification.
    pub fn name(&self) -> &'static str {
        use Command::*;
        match self {
            Start => "Start",
            Baud(_) => "Baud",
            Control => "Control",
            Safe => "Safe",
            Full => "Full",
            Spot => "Spot",
            Drive { .. } => "Drive",
            Leds { .. } => "LEDs",
            Song { .. } => "Song",
            Play { .. } => "Play",
            Sensors { .. } => "Sensors",
            DriveDirect { .. } => "Drive Direct",
            Stream { .. } => "Stream",
            QueryList { .. } => "Query List",
            PauseResumeStream { .. } => "Pause/Resume Stream",
            Cover => "Cover",
            Demo { .. } => "Demo",
            LowSideDrivers { .. } => "Low Side Drivers",
            CoverAndDock => "Cover and Dock",
            PwmLowSideDrivers { .. } => "PWM Low Side Drivers",
            DigitalOutputs { .. } => "Digital Outputs",
            SendIr { .. } => "Send IR",
            Script { .. } => "Script",
            PlayScript => "Play Script",
            ShowScript => "Show Script",
            WaitTime { .. } => "Wait Time",
            WaitDistance { .. } => "Wait Distance",
            WaitAngle { .. } => "Wait Angle",
            WaitEvent { .. } => "Wait Event",
            Reset => "Reset",
            Stop => "Stop",
            Power => "Power",
            Clean => "Clean",
            Max => "Max",
            SeekDock => "Seek Dock",
            Motors { .. } => "Motors",
            PwmMotors { .. } => "PWM Motors",
            DrivePwm { .. } => "Drive PWM",
            SchedulingLeds { .. } => "Scheduling LEDs",
            DigitLedsRaw { .. } => "Digit LEDs Raw",
            DigitLedsAscii { .. } => "Digit LEDs ASCII",
            Buttons { .. } => "Buttons",
            Schedule { .. } => "Schedule",
            SetDayTime { .. } => "Set Day/Time",
        }
    }

    fn robots(&self) -> Robots {
        use Command::*;
        match self {
            Start
            | Baud(_)
            | Control
            | Safe
            | Full
            | Spot
            | Drive { .. }
            | Leds { .. }
            | Song { .. }
            | Play { .. }
            | Sensors { .. }
            | DriveDirect { .. }
            | Stream { .. }
            | QueryList { .. }
            | PauseResumeStream { .. } => Robots::Both,
            Cover
            | Demo { .. }
            | LowSideDrivers { .. }
            | CoverAndDock
            | PwmLowSideDrivers { .. }
            | DigitalOutputs { .. }
            | SendIr { .. }
            | Script { .. }
            | PlayScript
            | ShowScript
            | WaitTime { .. }
            | WaitDistance { .. }
            | WaitAngle { .. }
            | WaitEvent { .. } => Robots::CreateOnly,
            Reset
            | Stop
            | Power
            | Clean
            | Max
            | SeekDock
            | Motors { .. }
            | PwmMotors { .. }
            | DrivePwm { .. }
            | SchedulingLeds { .. }
            | DigitLedsRaw { .. }
            | DigitLedsAscii { .. }
            | Buttons { .. }
            | Schedule { .. }
            | SetDayTime { .. } => Robots::Create2Only,
        }
    }

    /// Whether the robot of `dialect` has this command.
    pub fn exists_in(&self, dialect: Dialect) -> bool {
        match self.robots() {
            Robots::Both => true,
            Robots::CreateOnly => dialect == Dialect::Create,
            Robots::Create2Only => dialect == Dialect::Create2,
        }
    }

    /// Checks every argument against the specification of `dialect`.
    pub fn validate(&self, dialect: Dialect) -> Result<(), OiError> {
        use Command::*;
        if !self.exists_in(dialect) {
            return Err(OiError::NotInDialect {
                command: self.name(),
                opcode: self.opcode(),
                dialect,
            });
        }
        match self {
            Drive { velocity, radius } => {
                range(
                    "drive velocity",
                    (*velocity).into(),
                    -500,
                    500,
                    "-500..=500 mm/s",
                )?;
                if let DriveRadius::Arc(mm) = radius {
                    range("drive radius", (*mm).into(), -2000, 2000, "-2000..=2000 mm")?;
                    if mm.abs() == 1 {
                        return Err(OiError::OutOfRange {
                            field: "drive radius",
                            value: (*mm).into(),
                            allowed: "-2000..=2000 mm except ±1, which mean turn in place",
                        });
                    }
                }
                Ok(())
            }
            Leds { bits, .. } => match dialect {
                Dialect::Create if bits & !0b1010 != 0 => Err(OiError::OutOfRange {
                    field: "LED bits",
                    value: (*bits).into(),
                    allowed: "bit 1 (Play) and bit 3 (Advance) only on the Create",
                }),
                _ => range("LED bits", (*bits).into(), 0, 15, "0..=15 (bits 0–3)"),
            },
            Song { number, notes } => {
                song_number("song number", *number, dialect)?;
                range("song length", notes.len() as i64, 1, 16, "1..=16 notes")
            }
            Play { number } => song_number("play song number", *number, dialect),
            Sensors { packet } => PacketId::resolve(*packet, dialect).map(|_| ()),
            DriveDirect { right, left } => {
                range(
                    "drive direct right velocity",
                    (*right).into(),
                    -500,
                    500,
                    "-500..=500 mm/s",
                )?;
                range(
                    "drive direct left velocity",
                    (*left).into(),
                    -500,
                    500,
                    "-500..=500 mm/s",
                )
            }
            Stream { packets } => {
                let data = packet_ids(packets, dialect, "stream packet count")?;
                // The frame's byte count n is one byte: n = one id byte per packet + data.
                range(
                    "stream frame length",
                    (packets.len() + data) as i64,
                    0,
                    255,
                    "0..=255 bytes of ids and data",
                )
            }
            QueryList { packets } => {
                packet_ids(packets, dialect, "query list packet count").map(|_| ())
            }
            Demo { number } => range(
                "demo number",
                (*number).into(),
                -1,
                9,
                "-1 (abort) or 0..=9",
            ),
            LowSideDrivers { bits } => range(
                "low side driver bits",
                (*bits).into(),
                0,
                7,
                "0..=7 (bits 0–2)",
            ),
            PwmLowSideDrivers {
                driver2,
                driver1,
                driver0,
            } => {
                range(
                    "low side driver 2 duty cycle",
                    (*driver2).into(),
                    0,
                    128,
                    "0..=128",
                )?;
                range(
                    "low side driver 1 duty cycle",
                    (*driver1).into(),
                    0,
                    128,
                    "0..=128",
                )?;
                range(
                    "low side driver 0 duty cycle",
                    (*driver0).into(),
                    0,
                    128,
                    "0..=128",
                )
            }
            DigitalOutputs { bits } => range(
                "digital output bits",
                (*bits).into(),
                0,
                7,
                "0..=7 (bits 0–2)",
            ),
            Script { commands } => {
                let mut bytes = Vec::new();
                for command in commands {
                    command.encode_into(Dialect::Create, &mut bytes)?;
                }
                range(
                    "script length",
                    bytes.len() as i64,
                    0,
                    MAX_SCRIPT_LEN as i64,
                    "0..=100 bytes",
                )
            }
            WaitEvent { event } => {
                if (1..=22).contains(&event.unsigned_abs()) {
                    Ok(())
                } else {
                    Err(OiError::OutOfRange {
                        field: "wait event",
                        value: (*event).into(),
                        allowed: "1..=22, or -22..=-1 for the inverse event",
                    })
                }
            }
            Motors { bits } => range("motor bits", (*bits).into(), 0, 31, "0..=31 (bits 0–4)"),
            PwmMotors {
                main_brush,
                side_brush,
                vacuum,
            } => {
                range(
                    "main brush duty cycle",
                    (*main_brush).into(),
                    -127,
                    127,
                    "-127..=127",
                )?;
                range(
                    "side brush duty cycle",
                    (*side_brush).into(),
                    -127,
                    127,
                    "-127..=127",
                )?;
                range("vacuum duty cycle", (*vacuum).into(), 0, 127, "0..=127")
            }
            DrivePwm { right, left } => {
                range(
                    "drive pwm right duty cycle",
                    (*right).into(),
                    -255,
                    255,
                    "-255..=255",
                )?;
                range(
                    "drive pwm left duty cycle",
                    (*left).into(),
                    -255,
                    255,
                    "-255..=255",
                )
            }
            SchedulingLeds { weekdays, schedule } => {
                range(
                    "weekday LED bits",
                    (*weekdays).into(),
                    0,
                    127,
                    "0..=127 (bits 0–6)",
                )?;
                range(
                    "scheduling LED bits",
                    (*schedule).into(),
                    0,
                    31,
                    "0..=31 (bits 0–4)",
                )
            }
            DigitLedsRaw { digits } => digits.iter().try_for_each(|&d| {
                range(
                    "digit segment bits",
                    d.into(),
                    0,
                    127,
                    "0..=127 (segments in bits 0–6)",
                )
            }),
            DigitLedsAscii { digits } => digits
                .iter()
                .try_for_each(|&d| range("digit ASCII code", d.into(), 32, 126, "32..=126")),
            Schedule { days, times } => {
                range(
                    "schedule days",
                    (*days).into(),
                    0,
                    127,
                    "0..=127 (bits 0–6, Sunday first)",
                )?;
                times.iter().try_for_each(|t| {
                    range("schedule hour", t.hour.into(), 0, 23, "0..=23")?;
                    range("schedule minute", t.minute.into(), 0, 59, "0..=59")
                })
            }
            SetDayTime { day, hour, minute } => {
                range("day", (*day).into(), 0, 6, "0 (Sunday)..=6 (Saturday)")?;
                range("hour", (*hour).into(), 0, 23, "0..=23")?;
                range("minute", (*minute).into(), 0, 59, "0..=59")
            }
            Start
            | Baud(_)
            | Control
            | Safe
            | Full
            | Spot
            | PauseResumeStream { .. }
            | Cover
            | CoverAndDock
            | SendIr { .. }
            | PlayScript
            | ShowScript
            | WaitTime { .. }
            | WaitDistance { .. }
            | WaitAngle { .. }
            | Reset
            | Stop
            | Power
            | Clean
            | Max
            | SeekDock
            | Buttons { .. } => Ok(()),
        }
    }

    /// Its bytes for the robot of `dialect`, after checking every argument.
    pub fn encode(&self, dialect: Dialect) -> Result<Vec<u8>, OiError> {
        let mut out = Vec::new();
        self.encode_into(dialect, &mut out)?;
        Ok(out)
    }

    /// Appends its bytes to `out`; on error `out` is left as it was.
    pub fn encode_into(&self, dialect: Dialect, out: &mut Vec<u8>) -> Result<(), OiError> {
        use Command::*;
        self.validate(dialect)?;
        out.push(self.opcode());
        match self {
            Baud(rate) => out.push(rate.code()),
            Drive { velocity, radius } => {
                out.extend_from_slice(&velocity.to_be_bytes());
                out.extend_from_slice(&radius.raw().to_be_bytes());
            }
            Leds {
                bits,
                power_color,
                power_intensity,
            } => {
                out.extend_from_slice(&[*bits, *power_color, *power_intensity]);
            }
            Song { number, notes } => {
                out.extend_from_slice(&[*number, notes.len() as u8]);
                for note in notes {
                    out.extend_from_slice(&[note.number, note.duration]);
                }
            }
            Play { number } => out.push(*number),
            Sensors { packet } => out.push(*packet),
            DriveDirect { right, left } | DrivePwm { right, left } => {
                out.extend_from_slice(&right.to_be_bytes());
                out.extend_from_slice(&left.to_be_bytes());
            }
            Stream { packets } | QueryList { packets } => {
                out.push(packets.len() as u8);
                out.extend_from_slice(packets);
            }
            PauseResumeStream { resume } => out.push(u8::from(*resume)),
            Demo { number } => out.extend_from_slice(&number.to_be_bytes()),
            LowSideDrivers { bits }
            | DigitalOutputs { bits }
            | Motors { bits }
            | Buttons { bits } => out.push(*bits),
            PwmLowSideDrivers {
                driver2,
                driver1,
                driver0,
            } => {
                out.extend_from_slice(&[*driver2, *driver1, *driver0]);
            }
            SendIr { byte } => out.push(*byte),
            Script { commands } => {
                let at = out.len();
                out.push(0);
                for command in commands {
                    command.encode_into(Dialect::Create, out)?;
                }
                // `validate` bounded the length by 100.
                out[at] = (out.len() - at - 1) as u8;
            }
            WaitTime { tenths } => out.push(*tenths),
            WaitDistance { millimetres } => out.extend_from_slice(&millimetres.to_be_bytes()),
            WaitAngle { degrees } => out.extend_from_slice(&degrees.to_be_bytes()),
            WaitEvent { event } => out.extend_from_slice(&event.to_be_bytes()),
            PwmMotors {
                main_brush,
                side_brush,
                vacuum,
            } => {
                for v in [main_brush, side_brush, vacuum] {
                    out.extend_from_slice(&v.to_be_bytes());
                }
            }
            SchedulingLeds { weekdays, schedule } => out.extend_from_slice(&[*weekdays, *schedule]),
            DigitLedsRaw { digits } | DigitLedsAscii { digits } => out.extend_from_slice(digits),
            Schedule { days, times } => {
                out.push(*days);
                for t in times {
                    out.extend_from_slice(&[t.hour, t.minute]);
                }
            }
            SetDayTime { day, hour, minute } => out.extend_from_slice(&[*day, *hour, *minute]),
            Start | Control | Safe | Full | Spot | Cover | CoverAndDock | PlayScript
            | ShowScript | Reset | Stop | Power | Clean | Max | SeekDock => {}
        }
        Ok(())
    }

    /// The length in bytes of the command that starts `bytes`, from its opcode (and, for Song,
    /// Stream, Query List and Script, its count byte). Lets a reader of a byte stream wait for a
    /// whole command, or skip one it cannot decode.
    pub fn wire_len(bytes: &[u8], dialect: Dialect) -> Result<usize, OiError> {
        let truncated = |needed| OiError::Truncated {
            what: "command",
            needed,
            available: bytes.len(),
        };
        let &opcode = bytes.first().ok_or(truncated(1))?;
        match shape(opcode, dialect).ok_or(OiError::UnknownOpcode { opcode, dialect })? {
            Shape::Fixed(n) => Ok(1 + n),
            Shape::Counted => Ok(2 + usize::from(*bytes.get(1).ok_or(truncated(2))?)),
            Shape::Song => Ok(3 + 2 * usize::from(*bytes.get(2).ok_or(truncated(3))?)),
        }
    }

    /// Decodes the command that starts `bytes`; returns it and the bytes it took.
    pub fn decode(bytes: &[u8], dialect: Dialect) -> Result<(Command, usize), OiError> {
        use Command::*;
        let len = Command::wire_len(bytes, dialect)?;
        if bytes.len() < len {
            return Err(OiError::Truncated {
                what: "command",
                needed: len,
                available: bytes.len(),
            });
        }
        let d = &bytes[1..len];
        let command = match (bytes[0], dialect) {
            (128, _) => Start,
            (129, _) => Baud(BaudRate::from_code(d[0])?),
            (130, _) => Control,
            (131, _) => Safe,
            (132, _) => Full,
            (134, _) => Spot,
            (137, _) => Drive {
                velocity: be16(d, 0),
                radius: DriveRadius::from_raw(be16(d, 2)),
            },
            (139, _) => Leds {
                bits: d[0],
                power_color: d[1],
                power_intensity: d[2],
            },
            (140, _) => Song {
                number: d[0],
                notes: d[2..]
                    .chunks_exact(2)
                    .map(|n| Note {
                        number: n[0],
                        duration: n[1],
                    })
                    .collect(),
            },
            (141, _) => Play { number: d[0] },
            (142, _) => Sensors { packet: d[0] },
            (145, _) => DriveDirect {
                right: be16(d, 0),
                left: be16(d, 2),
            },
            (148, _) => Stream {
                packets: d[1..].to_vec(),
            },
            (149, _) => QueryList {
                packets: d[1..].to_vec(),
            },
            (150, _) => match d[0] {
                0 => PauseResumeStream { resume: false },
                1 => PauseResumeStream { resume: true },
                v => {
                    return Err(OiError::OutOfRange {
                        field: "stream state",
                        value: v.into(),
                        allowed: "0 (pause) or 1 (resume)",
                    });
                }
            },
            (135, Dialect::Create) => Cover,
            (136, Dialect::Create) => Demo { number: d[0] as i8 },
            (138, Dialect::Create) => LowSideDrivers { bits: d[0] },
            (143, Dialect::Create) => CoverAndDock,
            (144, Dialect::Create) => PwmLowSideDrivers {
                driver2: d[0],
                driver1: d[1],
                driver0: d[2],
            },
            (147, Dialect::Create) => DigitalOutputs { bits: d[0] },
            (151, Dialect::Create) => SendIr { byte: d[0] },
            (152, Dialect::Create) => Script {
                commands: Command::decode_all(&d[1..], Dialect::Create)?,
            },
            (153, Dialect::Create) => PlayScript,
            (154, Dialect::Create) => ShowScript,
            (155, Dialect::Create) => WaitTime { tenths: d[0] },
            (156, Dialect::Create) => WaitDistance {
                millimetres: be16(d, 0),
            },
            (157, Dialect::Create) => WaitAngle {
                degrees: be16(d, 0),
            },
            (158, Dialect::Create) => WaitEvent { event: d[0] as i8 },
            (7, Dialect::Create2) => Reset,
            (173, Dialect::Create2) => Stop,
            (133, Dialect::Create2) => Power,
            (135, Dialect::Create2) => Clean,
            (136, Dialect::Create2) => Max,
            (143, Dialect::Create2) => SeekDock,
            (138, Dialect::Create2) => Motors { bits: d[0] },
            (144, Dialect::Create2) => PwmMotors {
                main_brush: d[0] as i8,
                side_brush: d[1] as i8,
                vacuum: d[2] as i8,
            },
            (146, Dialect::Create2) => DrivePwm {
                right: be16(d, 0),
                left: be16(d, 2),
            },
            (162, Dialect::Create2) => SchedulingLeds {
                weekdays: d[0],
                schedule: d[1],
            },
            (163, Dialect::Create2) => DigitLedsRaw {
                digits: [d[0], d[1], d[2], d[3]],
            },
            (164, Dialect::Create2) => DigitLedsAscii {
                digits: [d[0], d[1], d[2], d[3]],
            },
            (165, Dialect::Create2) => Buttons { bits: d[0] },
            (167, Dialect::Create2) => {
                let mut times = [ScheduleTime::default(); 7];
                for (t, pair) in times.iter_mut().zip(d[1..].chunks_exact(2)) {
                    *t = ScheduleTime {
                        hour: pair[0],
                        minute: pair[1],
                    };
                }
                Schedule { days: d[0], times }
            }
            (168, Dialect::Create2) => SetDayTime {
                day: d[0],
                hour: d[1],
                minute: d[2],
            },
            // `wire_len` accepted only the opcodes above.
            (opcode, dialect) => return Err(OiError::UnknownOpcode { opcode, dialect }),
        };
        command.validate(dialect)?;
        Ok((command, len))
    }

    /// Decodes a whole byte string of commands.
    pub fn decode_all(mut bytes: &[u8], dialect: Dialect) -> Result<Vec<Command>, OiError> {
        let mut commands = Vec::new();
        while !bytes.is_empty() {
            let (command, len) = Command::decode(bytes, dialect)?;
            commands.push(command);
            bytes = &bytes[len..];
        }
        Ok(commands)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use Dialect::{Create, Create2};

    fn round_trip(command: &Command, dialect: Dialect) -> Vec<u8> {
        let bytes = command.encode(dialect).unwrap();
        assert_eq!(Command::wire_len(&bytes, dialect).unwrap(), bytes.len());
        assert_eq!(
            Command::decode(&bytes, dialect).unwrap(),
            (command.clone(), bytes.len())
        );
        bytes
    }

    #[test]
    fn drive_example_of_the_specification() {
        // Create OI specification, Drive: "[137] [255] [56] [1] [244]" drives at −200 mm/s
        // along a 500 mm radius.
        let drive = Command::Drive {
            velocity: -200,
            radius: DriveRadius::Arc(500),
        };
        for dialect in Dialect::ALL {
            assert_eq!(round_trip(&drive, dialect), [137, 255, 56, 1, 244]);
        }
    }

    #[test]
    fn drive_special_radii() {
        let straight = Command::Drive {
            velocity: 500,
            radius: DriveRadius::Straight,
        };
        assert_eq!(round_trip(&straight, Create), [137, 1, 244, 0x80, 0x00]);
        // 0x7FFF is the other spelling of "straight".
        let (decoded, _) = Command::decode(&[137, 1, 244, 0x7F, 0xFF], Create).unwrap();
        assert_eq!(decoded, straight);
        let cw = Command::Drive {
            velocity: -500,
            radius: DriveRadius::TurnInPlaceClockwise,
        };
        assert_eq!(round_trip(&cw, Create), [137, 0xFE, 0x0C, 0xFF, 0xFF]);
        let ccw = Command::Drive {
            velocity: 0,
            radius: DriveRadius::TurnInPlaceCounterClockwise,
        };
        assert_eq!(round_trip(&ccw, Create2), [137, 0, 0, 0, 1]);
    }

    #[test]
    fn out_of_range_arguments_name_the_field() {
        let fast = Command::Drive {
            velocity: 501,
            radius: DriveRadius::Straight,
        };
        assert!(matches!(
            fast.encode(Create),
            Err(OiError::OutOfRange {
                field: "drive velocity",
                value: 501,
                ..
            })
        ));
        let tight = Command::Drive {
            velocity: 0,
            radius: DriveRadius::Arc(1),
        };
        assert!(matches!(
            tight.encode(Create),
            Err(OiError::OutOfRange {
                field: "drive radius",
                value: 1,
                ..
            })
        ));
        // Decoding checks the same ranges: 2001 mm.
        assert!(matches!(
            Command::decode(&[137, 0, 0, 0x07, 0xD1], Create),
            Err(OiError::OutOfRange {
                field: "drive radius",
                value: 2001,
                ..
            })
        ));
        let message = fast.encode(Create).unwrap_err().to_string();
        assert_eq!(
            message,
            "drive velocity = 501 is out of range: allowed -500..=500 mm/s"
        );
    }

    #[test]
    fn shared_opcodes_follow_the_dialect() {
        assert_eq!(Command::decode(&[135], Create).unwrap().0, Command::Cover);
        assert_eq!(Command::decode(&[135], Create2).unwrap().0, Command::Clean);
        assert_eq!(
            Command::decode(&[136, 255], Create).unwrap().0,
            Command::Demo { number: -1 }
        );
        assert_eq!(Command::decode(&[136], Create2).unwrap().0, Command::Max);
        assert_eq!(
            Command::decode(&[143], Create).unwrap().0,
            Command::CoverAndDock
        );
        assert_eq!(
            Command::decode(&[143], Create2).unwrap().0,
            Command::SeekDock
        );
        assert_eq!(
            Command::Cover.encode(Create2),
            Err(OiError::NotInDialect {
                command: "Cover",
                opcode: 135,
                dialect: Create2
            })
        );
        assert_eq!(
            Command::decode(&[7], Create),
            Err(OiError::UnknownOpcode {
                opcode: 7,
                dialect: Create
            })
        );
    }

    #[test]
    fn variable_length_commands() {
        // Create OI specification, Stream and Query List: packets 29 and 13.
        let stream = Command::Stream {
            packets: vec![29, 13],
        };
        assert_eq!(round_trip(&stream, Create), [148, 2, 29, 13]);
        let query = Command::QueryList {
            packets: vec![29, 13],
        };
        assert_eq!(round_trip(&query, Create), [149, 2, 29, 13]);
        // The Song example as I remember it from the Create OI specification.
        let song = [140, 0, 4, 62, 12, 66, 12, 69, 12, 74, 36];
        let (decoded, len) = Command::decode(&song, Create).unwrap();
        assert_eq!(len, song.len());
        assert_eq!(decoded.encode(Create).unwrap(), song);
        let script = Command::Script {
            commands: vec![
                Command::Drive {
                    velocity: 100,
                    radius: DriveRadius::Straight,
                },
                Command::WaitDistance { millimetres: 500 },
                Command::Drive {
                    velocity: 0,
                    radius: DriveRadius::Straight,
                },
            ],
        };
        assert_eq!(
            round_trip(&script, Create),
            [
                152, 13, 137, 0, 100, 0x80, 0, 156, 1, 244, 137, 0, 0, 0x80, 0
            ]
        );
        assert_eq!(
            Command::decode(&[148, 3, 29], Create),
            Err(OiError::Truncated {
                what: "command",
                needed: 5,
                available: 3
            })
        );
        assert_eq!(
            Command::Stream { packets: vec![43] }.encode(Create),
            Err(OiError::UnknownPacket(43))
        );
    }

    #[test]
    fn decode_all_reads_a_sequence() {
        let bytes = [128, 131, 145, 0, 100, 255, 156, 142, 7];
        assert_eq!(
            Command::decode_all(&bytes, Create).unwrap(),
            [
                Command::Start,
                Command::Safe,
                Command::DriveDirect {
                    right: 100,
                    left: -100
                },
                Command::Sensors { packet: 7 },
            ]
        );
    }
}
