//! The serial driver of the iRobot Create (thesis §3.2, §9): a [`Robot`] over the Open
//! Interface, on any [`Link`] (a serial port, a TCP socket, the twin's pseudo-terminal).
//!
//! **Start-up.** Start (128), then Safe (131) or Full (132), Drive Direct (145) 0, 0, and Stream
//! (148) of [`CREATE_STREAM_PACKETS`]: from then on the robot sends a frame every 15 ms. A worker
//! thread owns the link: it parses the stream with the codec's [`StreamParser`], sends the
//! learner's Drive Direct, and looks after the robot when the learner does not.
//!
//! **One tick.** [`Robot::step`] sends the command (clamped to ±500 mm/s) and returns the
//! observation at the next tick of the control period: the readings of the latest frame, with
//! `Distance` and `Angle` summed over the frames since the last observation and the wheel
//! velocities derived from them ([`CreateChannels::wheel_velocities`]).
//!
//! **The cycle-time rule.** A step that comes later than one control period after the previous
//! observation found the robot still running the previous command: every whole period that
//! passed is a missed cycle ([`Robot::missed_cycles`]), and the observation is taken at the next
//! tick of the period's grid.
//!
//! **Watchdog.** When no step has come for [`CreateDriverOptions::watchdog`] (the learner hung
//! or died), the worker stops the wheels; the next step drives them again.
//!
//! **Disconnects.** A read or write error, an end of file, or no valid frame for
//! [`CreateDriverOptions::stale_after`] loses the link: it is reported (a [`LinkEvent`], a
//! `tracing` warning), and the worker reopens the link until it comes back. On reconnection the
//! wheels are stopped (Drive Direct 0, 0 during the start-up above), whatever the robot did
//! while it was out of reach; the learner's next step drives them again. A step waits
//! [`CreateDriverOptions::reconnect_wait`] for the link, then fails with the reason, so a run
//! stops with a readable log.
//!
//! Corrupt frames (a bad checksum, an unknown packet id, garbage) are counted and reported as
//! [`LinkEvent::StreamError`]; the parser resynchronises on the next frame.
//!
//! An observation's time is wall-clock seconds since the driver connected. After a Safe-mode
//! stop (a cliff, a wheel drop) the robot stays Passive and ignores the wheels, as the OI
//! specifies: the `OIMode` channel reads 1, and the driver does not re-enter Safe mode by itself.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::create_packets::{CREATE_STREAM_PACKETS, CreateChannels, drive_direct_of};
use super::error::DriverError;
use super::transport::{Link, Transport, is_timeout};
use crate::oi::{self, ChecksumAcceptance, Dialect, ParseEvent, StreamParser};
use horde_robot::{
    ActionSet, CREATE_CYCLE_SECONDS, CREATE_MAX_WHEEL_VELOCITY, Command, Legend, Observation,
    Robot, RobotError, create_actions, create_legend,
};

/// The OI mode a driver puts the robot in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveMode {
    /// The robot stops itself at a cliff, a wheel drop or the charger.
    Safe,
    /// No safety stops: the learner has the wheels.
    Full,
}

/// How a [`CreateDriver`] runs.
#[derive(Clone, Debug)]
pub struct CreateDriverOptions {
    pub mode: DriveMode,
    /// Seconds per tick, at least the 15 ms stream period.
    pub control_period: f64,
    /// Stop the wheels when no command has come for this long.
    pub watchdog: Duration,
    /// A link with no valid frame for this long is lost.
    pub stale_after: Duration,
    /// How long a step waits for a lost link to come back before it fails.
    pub reconnect_wait: Duration,
    /// The pause between attempts to reopen a lost link.
    pub retry_every: Duration,
    /// Which stream checksums to accept.
    pub checksum: ChecksumAcceptance,
}

impl Default for CreateDriverOptions {
    fn default() -> Self {
        CreateDriverOptions {
            mode: DriveMode::Safe,
            control_period: CREATE_CYCLE_SECONDS,
            watchdog: Duration::from_millis(500),
            stale_after: Duration::from_millis(500),
            reconnect_wait: Duration::from_secs(5),
            retry_every: Duration::from_millis(100),
            checksum: ChecksumAcceptance::Either,
        }
    }
}

/// Something that happened on the link.
#[derive(Clone, Debug, PartialEq)]
pub enum LinkEvent {
    /// The link opened and the start-up commands went out (`connection` 1 is the first).
    Connected { connection: u64 },
    /// The link was lost, and why.
    Lost { reason: String },
    /// The watchdog stopped the wheels: no command for the watchdog's time.
    WatchdogStop,
    /// A frame the parser refused, or bytes it skipped.
    StreamError(String),
}

/// A summary of the link so far.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkReport {
    pub connections: u64,
    pub disconnects: u64,
    pub frames: u64,
    pub stream_errors: u64,
    pub watchdog_stops: u64,
    pub connected: bool,
    /// The last [`LinkReport::EVENTS_KEPT`] events, oldest first.
    pub events: Vec<LinkEvent>,
}

impl LinkReport {
    /// How many events a report keeps.
    pub const EVENTS_KEPT: usize = 64;
}

/// What the worker and the driver share.
struct State {
    /// The wheels the learner last asked for (left, right), and when.
    command: (i16, i16),
    command_at: Instant,
    command_seq: u64,
    /// The latest frame's readings, legend order.
    latest: Vec<f64>,
    /// Odometry and frames since the last observation.
    distance_mm: f64,
    angle_deg: f64,
    frames_since: u64,
    report: LinkReport,
    last_error: Option<String>,
}

impl State {
    fn event(&mut self, event: LinkEvent) {
        if self.report.events.len() == LinkReport::EVENTS_KEPT {
            self.report.events.remove(0);
        }
        self.report.events.push(event);
    }
}

struct Shared {
    state: Mutex<State>,
    changed: Condvar,
    shutdown: AtomicBool,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        // A worker that panicked leaves consistent data behind (plain numbers): keep going.
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The iRobot Create over its Open Interface (see the module docs).
pub struct CreateDriver {
    legend: Legend,
    actions: ActionSet,
    channels: CreateChannels,
    options: CreateDriverOptions,
    link_name: String,
    shared: Arc<Shared>,
    worker: Option<JoinHandle<()>>,
    started: Instant,
    /// When the last observation was taken.
    last_observation: Option<Instant>,
    missed: u64,
}

impl CreateDriver {
    /// Opens `link`, starts the robot (see the module docs) and waits for its first frame, up to
    /// `options.reconnect_wait`.
    pub fn connect(
        link: Box<dyn Link>,
        options: CreateDriverOptions,
    ) -> Result<CreateDriver, DriverError> {
        if !(options.control_period.is_finite() && options.control_period >= CREATE_CYCLE_SECONDS) {
            return Err(DriverError::Option(format!(
                "control period {} s: it must be at least the Create's stream period, {CREATE_CYCLE_SECONDS} s",
                options.control_period
            )));
        }
        let legend = create_legend();
        let channels =
            CreateChannels::new(&legend).map_err(|e| DriverError::Option(e.to_string()))?;
        let link_name = link.describe();
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                command: (0, 0),
                command_at: Instant::now(),
                command_seq: 0,
                latest: vec![0.0; legend.len()],
                distance_mm: 0.0,
                angle_deg: 0.0,
                frames_since: 0,
                report: LinkReport::default(),
                last_error: None,
            }),
            changed: Condvar::new(),
            shutdown: AtomicBool::new(false),
        });
        let worker = Worker {
            link,
            shared: Arc::clone(&shared),
            channels: channels.clone(),
            options: options.clone(),
            transport: None,
            parser: StreamParser::new(Dialect::Create, options.checksum),
            sent_seq: 0,
            wheels_moving: false,
            last_frame_at: Instant::now(),
        };
        let handle = std::thread::Builder::new()
            .name("create-driver".into())
            .spawn(move || worker.run())
            .map_err(|e| DriverError::Io {
                link: link_name.clone(),
                source: e,
            })?;
        let mut driver = CreateDriver {
            legend,
            actions: create_actions(),
            channels,
            options,
            link_name,
            shared,
            worker: Some(handle),
            started: Instant::now(),
            last_observation: None,
            missed: 0,
        };
        let wait = driver.options.reconnect_wait;
        let frames = {
            let state = driver.shared.lock();
            let (state, _) = driver
                .shared
                .changed
                .wait_timeout_while(state, wait, |s| s.report.frames == 0)
                .unwrap_or_else(|p| p.into_inner());
            state.report.frames
        };
        if frames == 0 {
            let reason = driver
                .shared
                .lock()
                .last_error
                .clone()
                .unwrap_or_else(|| "no stream frame came".into());
            driver.shut_down();
            return Err(DriverError::NoRobot {
                link: driver.link_name.clone(),
                waited: wait,
                reason,
            });
        }
        Ok(driver)
    }

    /// What the link has done so far.
    pub fn link_report(&self) -> LinkReport {
        self.shared.lock().report.clone()
    }

    /// What the driver is connected to.
    pub fn link_name(&self) -> &str {
        &self.link_name
    }

    fn device(&self, message: String) -> RobotError {
        RobotError::Device {
            robot: self.legend.robot().to_owned(),
            message,
        }
    }

    /// Waits until `deadline` (at least) and for a frame newer than the last observation, then
    /// builds the observation.
    fn observation_at(&mut self, deadline: Instant) -> Result<Observation, RobotError> {
        let now = Instant::now();
        if deadline > now {
            std::thread::sleep(deadline - now);
        }
        let wait = self.options.reconnect_wait + self.options.stale_after;
        let state = self.shared.lock();
        let (mut state, timeout) = self
            .shared
            .changed
            .wait_timeout_while(state, wait, |s| s.frames_since == 0)
            .unwrap_or_else(|p| p.into_inner());
        if timeout.timed_out() && state.frames_since == 0 {
            let reason = state
                .last_error
                .clone()
                .unwrap_or_else(|| "no stream frame".into());
            drop(state);
            return Err(self.device(format!(
                "the link ({}) was lost and did not come back within {:.1} s: {reason}",
                self.link_name,
                wait.as_secs_f64()
            )));
        }
        let mut values = state.latest.clone();
        let seconds = state.frames_since as f64 * CREATE_CYCLE_SECONDS;
        let (distance, angle) = (state.distance_mm, state.angle_deg);
        state.distance_mm = 0.0;
        state.angle_deg = 0.0;
        state.frames_since = 0;
        drop(state);
        let c = &self.channels;
        values[c.distance] = distance;
        values[c.angle] = angle;
        c.derive_bump_both(&mut values);
        let (left, right) = CreateChannels::wheel_velocities(distance, angle, seconds);
        values[c.left_velocity] = left.clamp(-CREATE_MAX_WHEEL_VELOCITY, CREATE_MAX_WHEEL_VELOCITY);
        values[c.right_velocity] =
            right.clamp(-CREATE_MAX_WHEEL_VELOCITY, CREATE_MAX_WHEEL_VELOCITY);
        let taken = Instant::now();
        self.last_observation = Some(taken);
        Ok(Observation::new(
            taken.duration_since(self.started).as_secs_f64(),
            values,
        ))
    }

    fn shut_down(&mut self) {
        self.shared.shutdown.store(true, Ordering::SeqCst);
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

impl Drop for CreateDriver {
    /// Stops the wheels (best effort) and closes the link.
    fn drop(&mut self) {
        self.shut_down();
    }
}

/// A wheel velocity for the OI: clamped to ±500 mm/s and rounded.
fn wheel(velocity: f64) -> i16 {
    velocity
        .clamp(-CREATE_MAX_WHEEL_VELOCITY, CREATE_MAX_WHEEL_VELOCITY)
        .round() as i16
}

impl Robot for CreateDriver {
    fn legend(&self) -> &Legend {
        &self.legend
    }

    fn actions(&self) -> &ActionSet {
        &self.actions
    }

    fn step(&mut self, command: &Command) -> Result<Observation, RobotError> {
        let (left, right) = drive_direct_of(&self.actions, command, self.legend.robot())?;
        {
            let mut state = self.shared.lock();
            state.command = (wheel(left), wheel(right));
            state.command_at = Instant::now();
            state.command_seq += 1;
        }
        self.shared.changed.notify_all();
        let period = Duration::from_secs_f64(self.options.control_period);
        let now = Instant::now();
        let deadline = match self.last_observation {
            None => now + period,
            Some(last) => {
                let late = now.duration_since(last);
                // Every whole period that passed before this step ran the previous command.
                let missed = (late.as_secs_f64() / period.as_secs_f64()).floor() as u64;
                if missed > 0 {
                    self.missed += missed;
                    tracing::debug!(
                        "{missed} missed cycles: the step came {late:?} after the last"
                    );
                }
                last + period.mul_f64((missed + 1) as f64)
            }
        };
        self.observation_at(deadline)
    }

    fn observe(&mut self) -> Result<Observation, RobotError> {
        self.observation_at(Instant::now())
    }

    fn missed_cycles(&self) -> u64 {
        self.missed
    }
}

/// The thread that owns the link.
struct Worker {
    link: Box<dyn Link>,
    shared: Arc<Shared>,
    channels: CreateChannels,
    options: CreateDriverOptions,
    transport: Option<Box<dyn Transport>>,
    parser: StreamParser,
    /// The last command sequence number sent.
    sent_seq: u64,
    /// Whether the last Drive Direct sent was not 0, 0.
    wheels_moving: bool,
    last_frame_at: Instant,
}

/// How often the worker wakes when no byte comes.
const POLL: Duration = Duration::from_millis(2);

impl Worker {
    fn run(mut self) {
        let mut buffer = [0u8; 512];
        while !self.shared.shutdown.load(Ordering::SeqCst) {
            if self.transport.is_none() {
                self.reconnect();
                continue;
            }
            if let Err(reason) = self.poll(&mut buffer) {
                self.lose(reason);
            }
        }
        // Leave the robot standing.
        if let Some(transport) = self.transport.as_mut() {
            let _ = send(transport.as_mut(), &stop_command());
        }
    }

    fn reconnect(&mut self) {
        match self.link.open().and_then(|mut t| {
            t.set_read_timeout(POLL)?;
            let mode = match self.options.mode {
                DriveMode::Safe => oi::Command::Safe,
                DriveMode::Full => oi::Command::Full,
            };
            for command in [
                oi::Command::Start,
                mode,
                stop_command(),
                oi::Command::Stream {
                    packets: CREATE_STREAM_PACKETS.to_vec(),
                },
            ] {
                send(t.as_mut(), &command)?;
            }
            Ok(t)
        }) {
            Ok(transport) => {
                self.transport = Some(transport);
                self.parser = StreamParser::new(Dialect::Create, self.options.checksum);
                self.last_frame_at = Instant::now();
                self.wheels_moving = false;
                let mut state = self.shared.lock();
                // The wheels were just stopped: the command in force before the disconnect is
                // not resumed; the learner's next step drives again.
                self.sent_seq = state.command_seq;
                state.report.connections += 1;
                state.report.connected = true;
                let connection = state.report.connections;
                state.event(LinkEvent::Connected { connection });
                drop(state);
                if connection > 1 {
                    tracing::warn!(
                        "reconnected to {} (connection {connection}); wheels stopped",
                        self.link.describe()
                    );
                }
            }
            Err(e) => {
                self.shared.lock().last_error =
                    Some(format!("cannot open {}: {e}", self.link.describe()));
                self.shared.changed.notify_all();
                std::thread::sleep(self.options.retry_every);
            }
        }
    }

    fn lose(&mut self, reason: String) {
        tracing::warn!("lost the link to {}: {reason}", self.link.describe());
        self.transport = None;
        let mut state = self.shared.lock();
        state.report.disconnects += 1;
        state.report.connected = false;
        state.last_error = Some(reason.clone());
        state.event(LinkEvent::Lost { reason });
        drop(state);
        self.shared.changed.notify_all();
    }

    /// One round: read what came, send what is due. An error is the reason the link is lost.
    fn poll(&mut self, buffer: &mut [u8]) -> Result<(), String> {
        let Some(transport) = self.transport.as_mut() else {
            return Ok(());
        };
        match transport.read(buffer) {
            Ok(0) => return Err("the link closed (end of file)".into()),
            Ok(n) => {
                let events = self.parser.push(&buffer[..n]);
                self.handle(events);
            }
            Err(e) if is_timeout(&e) => {}
            Err(e) => return Err(format!("read failed: {e}")),
        }
        if self.last_frame_at.elapsed() > self.options.stale_after {
            return Err(format!(
                "no valid stream frame for {:.0} ms",
                self.options.stale_after.as_secs_f64() * 1e3
            ));
        }
        let (command, command_at, seq) = {
            let state = self.shared.lock();
            (state.command, state.command_at, state.command_seq)
        };
        let Some(transport) = self.transport.as_mut() else {
            return Ok(());
        };
        if seq != self.sent_seq {
            let (left, right) = command;
            send(
                transport.as_mut(),
                &oi::Command::DriveDirect { right, left },
            )
            .map_err(|e| format!("write failed: {e}"))?;
            self.sent_seq = seq;
            self.wheels_moving = command != (0, 0);
        } else if self.wheels_moving && command_at.elapsed() > self.options.watchdog {
            send(transport.as_mut(), &stop_command()).map_err(|e| format!("write failed: {e}"))?;
            self.wheels_moving = false;
            tracing::warn!(
                "watchdog: no command for {:?}, wheels stopped",
                command_at.elapsed()
            );
            let mut state = self.shared.lock();
            state.report.watchdog_stops += 1;
            state.event(LinkEvent::WatchdogStop);
        }
        Ok(())
    }

    fn handle(&mut self, events: Vec<ParseEvent>) {
        if events.is_empty() {
            return;
        }
        let mut state = self.shared.lock();
        let mut frames = 0;
        for event in events {
            match event {
                ParseEvent::Frame(frame) => {
                    let mut values = std::mem::take(&mut state.latest);
                    for reading in &frame.readings {
                        self.channels.apply(reading, &mut values);
                    }
                    state.distance_mm += values[self.channels.distance];
                    state.angle_deg += values[self.channels.angle];
                    state.latest = values;
                    state.frames_since += 1;
                    state.report.frames += 1;
                    frames += 1;
                }
                other => {
                    let message = describe_parse_event(&other);
                    tracing::debug!("stream: {message}");
                    state.report.stream_errors += 1;
                    state.event(LinkEvent::StreamError(message));
                }
            }
        }
        drop(state);
        if frames > 0 {
            self.last_frame_at = Instant::now();
            self.shared.changed.notify_all();
        }
    }
}

fn stop_command() -> oi::Command {
    oi::Command::DriveDirect { right: 0, left: 0 }
}

fn send(transport: &mut dyn Transport, command: &oi::Command) -> std::io::Result<()> {
    let bytes = command
        .encode(Dialect::Create)
        .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidInput, e))?;
    transport.write_all(&bytes)?;
    transport.flush()
}

/// A parser event other than a frame, in words.
pub fn describe_parse_event(event: &ParseEvent) -> String {
    match event {
        ParseEvent::Frame(f) => format!("a frame of packets {:?}", f.ids),
        ParseEvent::BadChecksum { expected, found } => {
            format!("a frame with checksum {found}, expected {expected}")
        }
        ParseEvent::UnknownPacket(id) => format!("a frame naming unknown packet id {id}"),
        ParseEvent::LengthMismatch { declared, needed } => {
            format!("a frame declaring {declared} bytes whose packets need {needed}")
        }
        ParseEvent::Truncated {
            expected,
            available,
        } => format!("a frame cut off after {available} of {expected} bytes"),
        ParseEvent::Garbage { skipped } => format!("{skipped} bytes outside any frame"),
    }
}
