//! The twin as a virtual Create: any [`Robot`] with the Create's legend (the simulated Create,
//! or [`KinematicCreate`](super::KinematicCreate)) served over the Open Interface on a
//! [`Transport`], so that an OI client — [`CreateDriver`](super::CreateDriver) or a third
//! party's — drives it as if it were the robot (Create OI specification, "Modes", "Commands").
//!
//! It runs as the robot does, in real time: every 15 ms the robot advances one cycle under the
//! wheels last commanded, and the stream frame, when a stream is on, is queued; bytes leave at
//! the baud rate (10 bits a byte: 5760 bytes/s at the default 57 600 baud), so a stream too long
//! for the period falls behind as it would on the cable (and frames that would queue for more
//! than 100 ms are dropped and counted).
//!
//! The modes: the OI starts Off and hears only Start (128), which makes it Passive. In Passive
//! it answers sensors but ignores the drive commands; Safe (131, or 130) and Full (132) hand
//! over the wheels. In Safe mode a cliff or a wheel drop stops the wheels and falls back to
//! Passive, as the specification says; Full mode has no safety stop. Drive (137) and Drive
//! Direct (145) set the wheels (Drive's radius through the 258 mm wheel base); Sensors (142) and
//! Query List (149) are answered at once; Stream (148) and Pause/Resume Stream (150) start and
//! stop the 15 ms frames; Baud (129) changes the pacing. The demos (Spot, Cover, Demo, Cover and
//! Dock) are not simulated: they stop the wheels and leave the OI Passive. Every other command
//! is decoded and accepted without effect; a byte that starts no command is skipped.
//!
//! `Distance` and `Angle` are reported as the real robot does: the sum since they were last
//! sent, whether in a stream frame or a sensor reply (rounded, the remainders carried over).

use std::collections::VecDeque;
use std::net::TcpListener;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::create_packets::{CREATE_WHEEL_BASE_MM, CreateChannels};
use super::error::DriverError;
use super::transport::{Transport, is_timeout};
use crate::oi::{
    self, ChecksumRule, Dialect, DriveRadius, OiError, OiMode, SensorReading, encode_sensor_reply,
    encode_stream_frame_with_ids, expand_packet_ids,
};
use horde_robot::{CREATE_CYCLE_SECONDS, CREATE_MAX_WHEEL_VELOCITY, Command, Observation, Robot};

/// How a [`VirtualCreate`] serves.
#[derive(Clone, Debug)]
pub struct VirtualCreateOptions {
    /// The baud rate whose pace the output keeps.
    pub baud: u32,
    /// The checksum its stream frames carry.
    pub checksum: ChecksumRule,
    /// Whether a link that hangs up (a pseudo-terminal whose client closed it) is waited for
    /// rather than ended: the robot keeps running, and a client that opens it again is served.
    pub wait_after_hangup: bool,
}

impl Default for VirtualCreateOptions {
    fn default() -> Self {
        VirtualCreateOptions {
            baud: 57_600,
            checksum: ChecksumRule::IncludingHeader,
            wait_after_hangup: false,
        }
    }
}

/// What a virtual Create has done, for whoever watches it (a test, the command line).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VirtualStatus {
    pub mode: Option<OiMode>,
    /// The wheels in force (left, right), mm/s.
    pub wheels: (i16, i16),
    /// Cycles the robot has run.
    pub cycles: u64,
    /// Cycles that overran their 15 ms.
    pub missed_cycles: u64,
    pub frames_sent: u64,
    pub frames_dropped: u64,
    /// Every drive command received with the number of the link it came on (1 for the first),
    /// oldest first (at most [`VirtualStatus::KEPT`]).
    pub drive_commands: Vec<(u64, oi::Command)>,
    /// Commands received, of every kind.
    pub commands: u64,
    /// Safe-mode stops (a cliff or a wheel drop).
    pub safety_stops: u64,
    /// Links served (connections accepted, or a pseudo-terminal reopened).
    pub links: u64,
    /// The latest observation of the robot.
    pub observation: Option<Observation>,
}

impl VirtualStatus {
    /// How many drive commands the status keeps.
    pub const KEPT: usize = 4096;
}

/// Why [`VirtualCreate::serve`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ServeEnd {
    /// The client closed the link.
    Disconnected,
    /// The stop flag was raised.
    Stopped,
}

/// A Create of the twin behind the Open Interface (see the module docs).
pub struct VirtualCreate<R: Robot> {
    robot: R,
    channels: CreateChannels,
    options: VirtualCreateOptions,
    baud: u32,
    mode: OiMode,
    wheels: (i16, i16),
    stream: Vec<u8>,
    streaming: bool,
    values: Vec<f64>,
    /// Odometry not yet reported, mm and degrees.
    distance_mm: f64,
    angle_deg: f64,
    status: Arc<Mutex<VirtualStatus>>,
}

/// The loop's granularity.
const POLL: Duration = Duration::from_millis(1);

impl<R: Robot> VirtualCreate<R> {
    /// Serves `robot`, which must have the Create's legend; it is observed once now.
    pub fn new(mut robot: R, options: VirtualCreateOptions) -> Result<Self, DriverError> {
        let channels = CreateChannels::new(robot.legend())?;
        let first = robot.observe()?;
        let values = first.values.clone();
        let status = VirtualStatus {
            mode: Some(OiMode::Off),
            observation: Some(first),
            ..VirtualStatus::default()
        };
        Ok(VirtualCreate {
            robot,
            channels,
            baud: options.baud,
            options,
            mode: OiMode::Off,
            wheels: (0, 0),
            stream: Vec::new(),
            streaming: false,
            values,
            distance_mm: 0.0,
            angle_deg: 0.0,
            status: Arc::new(Mutex::new(status)),
        })
    }

    /// A handle on the status, updated every cycle.
    pub fn status(&self) -> Arc<Mutex<VirtualStatus>> {
        Arc::clone(&self.status)
    }

    /// The robot served.
    pub fn robot(&self) -> &R {
        &self.robot
    }

    /// Serves one link until the client closes it or `stop` is raised, advancing the robot in
    /// real time. The robot and its mode carry over to the next link, as a robot's do when a
    /// cable is pulled and plugged back.
    pub fn serve(
        &mut self,
        transport: &mut dyn Transport,
        stop: &AtomicBool,
    ) -> Result<ServeEnd, DriverError> {
        let io = |source: std::io::Error| DriverError::Io {
            link: "virtual Create".into(),
            source,
        };
        transport.set_read_timeout(POLL).map_err(io)?;
        // A socket is a client already; a pseudo-terminal has one once bytes come.
        let mut present = !self.options.wait_after_hangup;
        if present {
            self.lock().links += 1;
        }
        let cycle = Duration::from_secs_f64(CREATE_CYCLE_SECONDS);
        let mut next_cycle = Instant::now() + cycle;
        let mut incoming: Vec<u8> = Vec::new();
        let mut outgoing: VecDeque<u8> = VecDeque::new();
        let mut line_free_at = Instant::now();
        let mut buffer = [0u8; 512];
        while !stop.load(Ordering::SeqCst) {
            match transport.read(&mut buffer) {
                Err(e) if is_timeout(&e) => {}
                Ok(n) if n > 0 => {
                    if !present {
                        present = true;
                        self.lock().links += 1;
                    }
                    incoming.extend_from_slice(&buffer[..n]);
                    self.take_commands(&mut incoming, &mut outgoing)?;
                }
                _ if !self.options.wait_after_hangup => return Ok(ServeEnd::Disconnected),
                _ => {
                    // A hung-up pseudo-terminal: nobody reads what would be sent.
                    present = false;
                    outgoing.clear();
                    incoming.clear();
                    std::thread::sleep(POLL);
                }
            }
            let now = Instant::now();
            if now >= next_cycle {
                let behind = now.duration_since(next_cycle);
                if behind > cycle {
                    let missed = (behind.as_secs_f64() / cycle.as_secs_f64()).floor() as u64;
                    self.lock().missed_cycles += missed;
                    next_cycle = now;
                }
                next_cycle += cycle;
                self.cycle(&mut outgoing, present)?;
            }
            // Send what the line has carried since the last round, at 10 bits a byte; an idle
            // line saves up no time.
            let now = Instant::now();
            if outgoing.is_empty() {
                line_free_at = line_free_at.max(now);
            } else {
                let byte_time = Duration::from_secs_f64(10.0 / f64::from(self.baud.max(1)));
                if line_free_at <= now {
                    let since = now.duration_since(line_free_at);
                    let n = ((since.as_secs_f64() / byte_time.as_secs_f64()).ceil() as usize)
                        .clamp(1, outgoing.len());
                    let chunk: Vec<u8> = outgoing.drain(..n).collect();
                    match transport.write_all(&chunk).and_then(|()| transport.flush()) {
                        Ok(()) => {}
                        Err(_) if self.options.wait_after_hangup => {
                            present = false;
                            outgoing.clear();
                        }
                        Err(_) => return Ok(ServeEnd::Disconnected),
                    }
                    line_free_at += byte_time.mul_f64(n as f64);
                }
            }
        }
        Ok(ServeEnd::Stopped)
    }

    /// Serves the connections that come to `listener`, one after another, until `stop` is
    /// raised. Between connections the robot waits (its clock stops).
    pub fn serve_listener(
        &mut self,
        listener: &TcpListener,
        stop: &AtomicBool,
    ) -> Result<(), DriverError> {
        let link = listener
            .local_addr()
            .map_or("tcp".to_owned(), |a| format!("tcp {a}"));
        let io = |source: std::io::Error| DriverError::Io {
            link: link.clone(),
            source,
        };
        listener.set_nonblocking(true).map_err(io)?;
        while !stop.load(Ordering::SeqCst) {
            match listener.accept() {
                Ok((mut stream, peer)) => {
                    stream.set_nonblocking(false).map_err(io)?;
                    stream.set_nodelay(true).map_err(io)?;
                    tracing::info!("virtual Create: serving {peer}");
                    let end = self.serve(&mut stream, stop)?;
                    tracing::info!("virtual Create: {peer} {end:?}");
                }
                Err(e) if is_timeout(&e) => std::thread::sleep(Duration::from_millis(10)),
                Err(e) => return Err(io(e)),
            }
        }
        Ok(())
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, VirtualStatus> {
        self.status.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// One 15 ms cycle: the robot moves under the wheels in force, Safe mode checks its
    /// sensors, and a stream frame is queued.
    fn cycle(&mut self, outgoing: &mut VecDeque<u8>, present: bool) -> Result<(), DriverError> {
        let (left, right) = match self.mode {
            OiMode::Safe | OiMode::Full => self.wheels,
            OiMode::Off | OiMode::Passive => (0, 0),
        };
        let observation = self.robot.step(&Command::DriveDirect {
            left: f64::from(left),
            right: f64::from(right),
        })?;
        let c = &self.channels;
        self.distance_mm += observation.values[c.distance];
        self.angle_deg += observation.values[c.angle];
        self.values = observation.values.clone();
        if self.mode == OiMode::Safe && c.safety.iter().any(|&i| self.values[i] >= 0.5) {
            self.mode = OiMode::Passive;
            self.wheels = (0, 0);
            self.lock().safety_stops += 1;
        }
        let mut frame_bytes = None;
        if self.streaming && present && self.mode != OiMode::Off {
            let ids = self.stream.clone();
            let readings = self.readings(&ids)?;
            frame_bytes = Some(encode_stream_frame_with_ids(
                &ids,
                &readings,
                self.options.checksum,
                Dialect::Create,
            )?);
        }
        let mut status = self.lock();
        if let Some(bytes) = frame_bytes {
            // More than 100 ms of bytes waiting: the line cannot keep up, drop the frame.
            if outgoing.len() > (self.baud as usize / 10) / 10 {
                status.frames_dropped += 1;
            } else {
                outgoing.extend(bytes);
                status.frames_sent += 1;
            }
        }
        status.cycles += 1;
        status.mode = Some(self.mode);
        status.wheels = self.wheels;
        status.observation = Some(observation);
        Ok(())
    }

    /// The readings of the packets `ids` (single packets or groups) now, the odometry since it
    /// was last reported.
    fn readings(&mut self, ids: &[u8]) -> Result<Vec<SensorReading>, OiError> {
        let single = expand_packet_ids(ids, Dialect::Create)?;
        let mut values = self.values.clone();
        let c = &self.channels;
        values[c.oi_mode] = f64::from(self.mode as u8);
        values[c.requested_left] = f64::from(self.wheels.0);
        values[c.requested_right] = f64::from(self.wheels.1);
        let mut readings = Vec::with_capacity(single.len());
        for id in single {
            let reading = match id {
                19 => {
                    let mm = self.distance_mm.round().clamp(-32768.0, 32767.0);
                    self.distance_mm -= mm;
                    SensorReading::new(19, mm as i32)?
                }
                20 => {
                    let deg = self.angle_deg.round().clamp(-32768.0, 32767.0);
                    self.angle_deg -= deg;
                    SensorReading::new(20, deg as i32)?
                }
                // 38: the number of packets in the stream.
                38 => SensorReading::new(38, self.stream.len().min(255) as i32)?,
                _ => SensorReading::new(id, c.packet_number(id, &values))?,
            };
            readings.push(reading);
        }
        Ok(readings)
    }

    /// Decodes and obeys every whole command at the front of `incoming`.
    fn take_commands(
        &mut self,
        incoming: &mut Vec<u8>,
        outgoing: &mut VecDeque<u8>,
    ) -> Result<(), DriverError> {
        loop {
            if incoming.is_empty() {
                return Ok(());
            }
            match oi::Command::decode(incoming, Dialect::Create) {
                Ok((command, len)) => {
                    incoming.drain(..len);
                    self.obey(command, outgoing)?;
                }
                Err(OiError::Truncated { .. }) => return Ok(()),
                Err(e) => {
                    // Not a command (or one with bad arguments): skip its first byte.
                    tracing::debug!("virtual Create: skipping byte {}: {e}", incoming[0]);
                    incoming.remove(0);
                }
            }
        }
    }

    fn obey(
        &mut self,
        command: oi::Command,
        outgoing: &mut VecDeque<u8>,
    ) -> Result<(), DriverError> {
        use oi::Command as C;
        self.lock().commands += 1;
        if self.mode == OiMode::Off && command != C::Start {
            return Ok(());
        }
        let drives = matches!(self.mode, OiMode::Safe | OiMode::Full);
        match &command {
            C::Start => {
                self.mode = OiMode::Passive;
                self.wheels = (0, 0);
            }
            C::Safe | C::Control => self.mode = OiMode::Safe,
            C::Full => self.mode = OiMode::Full,
            C::Baud(rate) => self.baud = rate.bits_per_second(),
            C::Spot | C::Cover | C::CoverAndDock | C::Demo { .. } => {
                self.mode = OiMode::Passive;
                self.wheels = (0, 0);
            }
            C::DriveDirect { right, left } if drives => {
                self.wheels = (*left, *right);
            }
            C::Drive { velocity, radius } if drives => {
                self.wheels = drive_wheels(*velocity, *radius);
            }
            C::Sensors { packet } => {
                let reply = self.reply(&[*packet])?;
                outgoing.extend(reply);
            }
            C::QueryList { packets } => {
                let reply = self.reply(packets)?;
                outgoing.extend(reply);
            }
            // An unknown id makes the robot ignore the command.
            C::Stream { packets } if expand_packet_ids(packets, Dialect::Create).is_ok() => {
                self.stream = packets.clone();
                self.streaming = !packets.is_empty();
            }
            C::PauseResumeStream { resume } => self.streaming = *resume && !self.stream.is_empty(),
            _ => {}
        }
        if matches!(command, C::DriveDirect { .. } | C::Drive { .. }) {
            let mut status = self.lock();
            if status.drive_commands.len() == VirtualStatus::KEPT {
                status.drive_commands.remove(0);
            }
            let link = status.links;
            status.drive_commands.push((link, command));
        }
        Ok(())
    }

    fn reply(&mut self, ids: &[u8]) -> Result<Vec<u8>, DriverError> {
        match self.readings(ids) {
            Ok(readings) => Ok(encode_sensor_reply(ids, &readings, Dialect::Create)?),
            // An unknown packet id gets no reply, as on the robot.
            Err(OiError::UnknownPacket(_)) => Ok(Vec::new()),
            Err(e) => Err(e.into()),
        }
    }
}

/// The wheel velocities (left, right) that Drive's velocity and radius mean.
pub fn drive_wheels(velocity: i16, radius: DriveRadius) -> (i16, i16) {
    let v = f64::from(velocity);
    let half = CREATE_WHEEL_BASE_MM / 2.0;
    let (left, right) = match radius {
        DriveRadius::Straight => (v, v),
        DriveRadius::TurnInPlaceClockwise => (v, -v),
        DriveRadius::TurnInPlaceCounterClockwise => (-v, v),
        DriveRadius::Arc(r) => {
            let r = f64::from(r);
            (v * (r - half) / r, v * (r + half) / r)
        }
    };
    let clamp = |w: f64| {
        w.clamp(-CREATE_MAX_WHEEL_VELOCITY, CREATE_MAX_WHEEL_VELOCITY)
            .round() as i16
    };
    (clamp(left), clamp(right))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drive_radius_turns_the_wheels() {
        assert_eq!(drive_wheels(200, DriveRadius::Straight), (200, 200));
        assert_eq!(
            drive_wheels(100, DriveRadius::TurnInPlaceClockwise),
            (100, -100)
        );
        assert_eq!(
            drive_wheels(100, DriveRadius::TurnInPlaceCounterClockwise),
            (-100, 100)
        );
        // A left turn of radius 258 mm: the left wheel at a half, the right at 1.5 times.
        assert_eq!(drive_wheels(200, DriveRadius::Arc(258)), (100, 300));
        assert_eq!(drive_wheels(-500, DriveRadius::Arc(-129)), (-500, 0));
    }
}
