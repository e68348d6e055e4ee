//! The serial Create driver against the twin as a virtual Create: over a pseudo-terminal and over TCP, a kinematic Create behind the port.
//! Everything runs in real time at the Create's 15 ms cycle, so each test lasts a second or two.

mod common;

use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use horde_twin::drivers::{
    CREATE_STREAM_PACKETS, CreateChannels, CreateDriver, CreateDriverOptions, KinematicCreate,
    LinkEvent, SerialLink, ServeEnd, TcpLink, VirtualCreate, VirtualCreateOptions, VirtualStatus,
};
use horde_twin::oi::{self, ChecksumRule, Dialect, encode_stream_frame};
use horde_twin::robot::{Command, Robot, create_legend};
use horde_twin::sim::{Pose2, SimConfig, SimCreate};

/// Waits up to a second for `condition` (the twin obeys a command a few milliseconds after the
/// driver sends it).
fn eventually(mut condition: impl FnMut() -> bool) -> bool {
    for _ in 0..200 {
        if condition() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

fn action(driver: &CreateDriver, name: &str) -> Command {
    Command::Discrete(driver.actions().index_of(name).unwrap())
}

/// A virtual Create on TCP: serves one connection after another until `stop`; raising `pull`
/// closes the current connection (a pulled cable) and waits for the next.
struct TcpTwin {
    addr: String,
    status: Arc<Mutex<VirtualStatus>>,
    stop: Arc<AtomicBool>,
    pull: Arc<AtomicBool>,
    handle: Option<JoinHandle<VirtualCreate<KinematicCreate>>>,
}

impl TcpTwin {
    fn start() -> TcpTwin {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let addr = listener.local_addr().unwrap().to_string();
        let mut twin = VirtualCreate::new(
            KinematicCreate::in_small_pen(),
            VirtualCreateOptions::default(),
        )
        .unwrap();
        let status = twin.status();
        let stop = Arc::new(AtomicBool::new(false));
        let pull = Arc::new(AtomicBool::new(false));
        let (s, p) = (Arc::clone(&stop), Arc::clone(&pull));
        let handle = std::thread::spawn(move || {
            while !s.load(Ordering::SeqCst) {
                let mut stream: TcpStream = match listener.accept() {
                    Ok((stream, _)) => stream,
                    Err(_) => {
                        std::thread::sleep(Duration::from_millis(5));
                        continue;
                    }
                };
                stream.set_nonblocking(false).unwrap();
                stream.set_nodelay(true).unwrap();
                // `pull` ends this connection only; `stop` ends everything.
                let either = AtomicBool::new(false);
                std::thread::scope(|scope| {
                    scope.spawn(|| {
                        while !s.load(Ordering::SeqCst) && !p.load(Ordering::SeqCst) {
                            std::thread::sleep(Duration::from_millis(2));
                        }
                        either.store(true, Ordering::SeqCst);
                    });
                    let end = twin.serve(&mut stream, &either).unwrap();
                    either.store(true, Ordering::SeqCst);
                    if end == ServeEnd::Stopped {
                        p.store(false, Ordering::SeqCst);
                    }
                });
                drop(stream);
            }
            twin
        });
        TcpTwin {
            addr,
            status,
            stop,
            pull,
            handle: Some(handle),
        }
    }

    fn status(&self) -> VirtualStatus {
        self.status.lock().unwrap().clone()
    }

    fn finish(mut self) -> VirtualCreate<KinematicCreate> {
        self.stop.store(true, Ordering::SeqCst);
        self.handle.take().unwrap().join().unwrap()
    }
}

impl Drop for TcpTwin {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn tcp_driver(addr: &str, options: CreateDriverOptions) -> CreateDriver {
    CreateDriver::connect(Box::new(TcpLink::new(addr).unwrap()), options).unwrap()
}

/// The end-to-end check: driver ↔ pseudo-terminal ↔ the simulated Create.
#[test]
fn driver_over_a_pseudo_terminal_moves_the_simulated_create() {
    let robot = SimCreate::in_rlai_pen(SimConfig::create(3)).unwrap();
    let start = robot.pose();
    let twin = PtyTwin::start(robot);
    let path = twin.path.clone();

    let mut driver = CreateDriver::connect(
        Box::new(SerialLink::new(path.clone(), 57_600)),
        CreateDriverOptions::default(),
    )
    .expect("the driver reaches the twin over the pseudo-terminal");
    let legend = create_legend();
    let get = |o: &horde_twin::robot::Observation, name: &str| o.get(&legend, name).unwrap();
    let first = driver.observe().unwrap();
    assert_eq!(
        get(&first, "OIMode"),
        2.0,
        "the driver put the OI in Safe mode"
    );
    assert!(
        get(&first, "BatteryVoltage") > 10_000.0,
        "the twin's battery"
    );

    // 0.6 s forward at 200 mm/s.
    let forward = action(&driver, "forward");
    let mut distance = 0.0;
    let mut last = first;
    for _ in 0..40 {
        last = driver.step(&forward).unwrap();
        distance += get(&last, "Distance");
    }
    assert_eq!(get(&last, "RequestedLeftVelocity"), 200.0);
    assert_eq!(get(&last, "RequestedRightVelocity"), 200.0);
    let velocity = get(&last, "LeftWheelVelocity");
    assert!((velocity - 200.0).abs() <= 80.0, "measured {velocity} mm/s");
    // 40 ticks of 15 ms at 0.2 m/s, less the start-up latency and the wheels' acceleration.
    assert!((50.0..=135.0).contains(&distance), "{distance} mm");

    let rotate = action(&driver, "rotate_left");
    let mut angle = 0.0;
    // 0.9 s: long enough to turn well past the start-up latency even on a loaded machine.
    for _ in 0..60 {
        let o = driver.step(&rotate).unwrap();
        angle += get(&o, "Angle");
        // The first frames after the command still carry some of the forward motion.
        distance += get(&o, "Distance");
    }
    assert!(angle > 5.0, "turned {angle}°");
    let stop_action = action(&driver, "stop");
    for _ in 0..10 {
        distance += get(&driver.step(&stop_action).unwrap(), "Distance");
    }
    // A loaded machine (CI runs tests in parallel on 2 cores) misses a few 15 ms ticks.
    assert!(driver.missed_cycles() <= 15, "{}", driver.missed_cycles());
    let report = driver.link_report();
    assert_eq!(report.connections, 1);
    assert_eq!(report.stream_errors, 0, "{:?}", report.events);
    drop(driver);

    let twin = twin.finish();
    let pose = twin.robot().pose();
    // The twin moved about as far as the driver measured (the odometry is the twin's wheel
    // encoders, which slip a little on the simulated floor) and turned left.
    let moved = ((pose.x - start.x).powi(2) + (pose.y - start.y).powi(2)).sqrt() * 1000.0;
    assert!(
        (moved - distance).abs() < 0.25 * distance + 5.0,
        "{start:?} → {pose:?}: {moved} mm, the driver measured {distance} mm"
    );
    assert!(pose.theta - start.theta > 0.05, "{start:?} → {pose:?}");
    let status = twin.status().lock().unwrap().clone();
    assert!(status.drive_commands.iter().any(|(_, c)| *c
        == oi::Command::DriveDirect {
            right: 200,
            left: 200
        }));
}

#[test]
fn the_watchdog_stops_the_wheels_when_commands_stop() {
    let twin = TcpTwin::start();
    let mut driver = tcp_driver(
        &twin.addr,
        CreateDriverOptions {
            watchdog: Duration::from_millis(200),
            ..CreateDriverOptions::default()
        },
    );
    driver.observe().unwrap();
    let forward = action(&driver, "forward");
    for _ in 0..5 {
        driver.step(&forward).unwrap();
    }
    assert!(eventually(|| twin.status().wheels == (200, 200)));
    std::thread::sleep(Duration::from_millis(450));
    assert_eq!(twin.status().wheels, (0, 0), "the watchdog stopped them");
    let report = driver.link_report();
    assert_eq!(report.watchdog_stops, 1);
    assert!(report.events.contains(&LinkEvent::WatchdogStop));
    // The next step drives again, after a long pause that counts as missed cycles.
    driver.step(&forward).unwrap();
    assert!(eventually(|| twin.status().wheels == (200, 200)));
    assert!(driver.missed_cycles() >= 20, "{}", driver.missed_cycles());
}

#[test]
fn a_pulled_link_is_reported_and_the_wheels_stop_on_reconnect() {
    let twin = TcpTwin::start();
    let mut driver = tcp_driver(&twin.addr, CreateDriverOptions::default());
    driver.observe().unwrap();
    let forward = action(&driver, "forward");
    for _ in 0..5 {
        driver.step(&forward).unwrap();
    }
    twin.pull.store(true, Ordering::SeqCst);
    // The step that meets the pulled link waits for the reconnection and goes on.
    for _ in 0..10 {
        driver.step(&forward).unwrap();
    }
    let report = driver.link_report();
    assert_eq!(report.disconnects, 1, "{:?}", report.events);
    assert_eq!(report.connections, 2);
    assert!(
        report
            .events
            .iter()
            .any(|e| matches!(e, LinkEvent::Lost { .. })),
        "{:?}",
        report.events
    );
    let status = twin.status();
    assert_eq!(status.links, 2);
    let on_second: Vec<_> = status
        .drive_commands
        .iter()
        .filter(|(link, _)| *link == 2)
        .map(|(_, c)| c.clone())
        .collect();
    assert_eq!(
        on_second.first(),
        Some(&oi::Command::DriveDirect { right: 0, left: 0 }),
        "the first drive command after the reconnection stops the wheels: {on_second:?}"
    );
    assert!(on_second.contains(&oi::Command::DriveDirect {
        right: 200,
        left: 200
    }));
    drop(driver);
    let twin = twin.finish();
    assert!(twin.robot().pose().x > 0.02);
}

/// A fake robot that answers the start-up with a corrupt frame, a frame naming an unknown
/// packet, garbage, then good frames.
#[test]
fn bad_checksums_and_unknown_packets_are_reported() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    let server = std::thread::spawn(move || {
        use std::io::{Read, Write};
        let (mut stream, _) = listener.accept().unwrap();
        let mut start = [0u8; 1];
        stream.read_exact(&mut start).unwrap();
        assert_eq!(start[0], 128, "Start comes first");
        let legend = create_legend();
        let channels = CreateChannels::new(&legend).unwrap();
        let values = vec![0.0; legend.len()];
        let readings: Vec<_> = CREATE_STREAM_PACKETS
            .iter()
            .map(|&id| channels.reading(id, &values).unwrap())
            .collect();
        let good = encode_stream_frame(&readings, ChecksumRule::IncludingHeader).unwrap();
        let mut bad = good.clone();
        *bad.last_mut().unwrap() ^= 0x5A;
        // 19, n = 2, packet 99 (unknown), one data byte, a valid checksum.
        let body = [2u8, 99, 0];
        let unknown = [
            vec![19],
            body.to_vec(),
            vec![ChecksumRule::IncludingHeader.checksum(&body)],
        ]
        .concat();
        stream.write_all(&bad).unwrap();
        stream.write_all(&unknown).unwrap();
        stream.write_all(&[1, 2, 3]).unwrap();
        for _ in 0..40 {
            if stream.write_all(&good).is_err() {
                break;
            }
            std::thread::sleep(Duration::from_millis(15));
        }
    });
    let driver = tcp_driver(&addr, CreateDriverOptions::default());
    std::thread::sleep(Duration::from_millis(100));
    let report = driver.link_report();
    let errors: Vec<String> = report
        .events
        .iter()
        .filter_map(|e| match e {
            LinkEvent::StreamError(m) => Some(m.clone()),
            _ => None,
        })
        .collect();
    assert!(errors.iter().any(|m| m.contains("checksum")), "{errors:?}");
    assert!(
        errors.iter().any(|m| m.contains("unknown packet id 99")),
        "{errors:?}"
    );
    assert!(report.frames >= 2, "good frames still come through");
    drop(driver);
    server.join().unwrap();
    let _ = Dialect::Create;
}

#[test]
fn no_robot_is_a_clear_error() {
    // A port nobody listens on.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap().to_string();
    drop(listener);
    let error = CreateDriver::connect(
        Box::new(TcpLink::new(&addr).unwrap()),
        CreateDriverOptions {
            reconnect_wait: Duration::from_millis(300),
            ..CreateDriverOptions::default()
        },
    )
    .err()
    .expect("nothing answers");
    let message = error.to_string();
    assert!(
        message.contains(&addr) && message.contains("no robot"),
        "{message}"
    );
}

/// A virtual Create on a fresh pseudo-terminal, serving `robot` until dropped.
struct PtyTwin<R: Robot + 'static> {
    path: String,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<VirtualCreate<R>>>,
}

impl<R: Robot + 'static> PtyTwin<R> {
    fn start(robot: R) -> PtyTwin<R> {
        let (master, slave) = serialport::TTYPort::pair().expect("a pseudo-terminal");
        let path = serialport::SerialPort::name(&slave).expect("the slave's path");
        drop(slave);
        let mut twin = VirtualCreate::new(
            robot,
            VirtualCreateOptions {
                wait_after_hangup: true,
                ..VirtualCreateOptions::default()
            },
        )
        .unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let s = Arc::clone(&stop);
        let handle = std::thread::spawn(move || {
            let mut master = master;
            twin.serve(&mut master, &s).unwrap();
            twin
        });
        PtyTwin {
            path,
            stop,
            handle: Some(handle),
        }
    }

    fn finish(mut self) -> VirtualCreate<R> {
        self.stop.store(true, Ordering::SeqCst);
        self.handle.take().unwrap().join().unwrap()
    }
}

impl<R: Robot + 'static> Drop for PtyTwin<R> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn scenarios() -> std::path::PathBuf {
    common::root().join("scenarios")
}

/// `scenarios/bump-imminence-serial.toml` with its `[robot]` section replaced by `robot`.
fn bump_scenario(robot: &str, ticks: u64) -> horde_twin::scenario::Scenario {
    let text = std::fs::read_to_string(scenarios().join("bump-imminence-serial.toml")).unwrap();
    let start = text.find("\n[robot]\n").unwrap() + 1;
    let end = start + text[start..].find("\n[behaviour]").unwrap();
    let text = format!("{}{robot}\n{}", &text[..start], &text[end..]);
    horde_twin::scenario::parse_str(
        &text,
        "bump-imminence-serial.toml",
        &scenarios(),
        &horde_twin::scenario::Overrides {
            ticks: Some(ticks),
            ..Default::default()
        },
    )
    .unwrap()
}

/// Runs `scenario` into `run` in a new temporary directory: the directory, the run's
/// directory and the outcome.
fn run_in_tmp(
    scenario: &horde_twin::scenario::Scenario,
) -> (
    tempfile::TempDir,
    std::path::PathBuf,
    Result<horde_twin::scenario::RunOutcome, horde_twin::scenario::RunError>,
) {
    let tmp = tempfile::tempdir().unwrap();
    let options = horde_twin::scenario::RunOptions {
        out: tmp.path().join("run"),
        realtime: false,
    };
    let outcome =
        horde_twin::scenario::run(scenario, &options, &mut horde_twin::scenario::NoProgress);
    (tmp, options.out, outcome)
}

#[test]
fn a_learning_scenario_runs_through_the_driver_and_a_pseudo_terminal() {
    // The simulated Create 0.33 m from the pen's east wall, facing it: it bumps within the run.
    let config = SimConfig::create(5).starting_at(Pose2::new(1.5, 1.0, 0.0));
    let twin = PtyTwin::start(SimCreate::in_rlai_pen(config).unwrap());
    let scenario = bump_scenario(
        &format!(
            "[robot]\nkind = \"create-serial\"\nport = \"{}\"\n",
            twin.path
        ),
        150,
    );
    let (_tmp, out, outcome) = run_in_tmp(&scenario);
    let outcome = outcome.expect("the run goes through driver, pseudo-terminal and twin");
    assert_eq!(outcome.summary.ticks, 150);
    let log = horde_twin::scenario::log::LogData::read(
        &out.join("log.csv"),
        &horde_twin::scenario::log::ReadOptions {
            keep_predictions: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(log.len(), 151);
    let left = log.channel_index("BumpLeft").unwrap();
    let right = log.channel_index("BumpRight").unwrap();
    let bumped = (0..log.len()).filter(|&r| log.row(r)[left] + log.row(r)[right] >= 1.0);
    assert!(bumped.count() > 0, "the robot met a wall");
    let bump = log
        .prediction_names
        .iter()
        .position(|n| n == "bump")
        .unwrap();
    let predictions: Vec<f64> = (0..log.len()).map(|r| log.predictions(r)[bump]).collect();
    assert!(predictions.iter().all(|p| p.is_finite()));
    assert!(
        predictions.iter().cloned().fold(0.0, f64::max) > 0.05,
        "the bump demon learned something"
    );
    let twin = twin.finish();
    let pose = twin.robot().pose();
    assert!(
        (pose.x - 1.5).abs() + (pose.y - 1.0).abs() > 0.1,
        "{pose:?}"
    );
}

/// The same scenario against the twin directly: only `[robot]` differs.
#[test]
fn the_same_scenario_runs_on_the_simulated_create_directly() {
    let scenario = bump_scenario("[robot]\nkind = \"create\"\n", 300);
    let (_tmp, _, outcome) = run_in_tmp(&scenario);
    let outcome = outcome.unwrap();
    assert_eq!(outcome.summary.ticks, 300);
    assert_eq!(outcome.summary.diverged, 0);
    assert!(outcome.passed());
}

#[test]
fn a_run_whose_link_is_pulled_for_good_stops_with_a_readable_log() {
    let twin = TcpTwin::start();
    let scenario = bump_scenario(
        &format!(
            "[robot]\nkind = \"create-serial\"\ntcp = \"{}\"\n",
            twin.addr
        ),
        1000,
    );
    let mut driver = tcp_driver(
        &twin.addr,
        CreateDriverOptions {
            control_period: 0.03,
            reconnect_wait: Duration::from_millis(500),
            ..CreateDriverOptions::default()
        },
    );
    let out = tempfile::tempdir().unwrap();
    let options = horde_twin::scenario::RunOptions {
        out: out.path().join("run"),
        realtime: false,
    };
    let stop = Arc::clone(&twin.stop);
    let puller = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(600));
        stop.store(true, Ordering::SeqCst);
    });
    let error = horde_twin::scenario::run_with_robot(
        &scenario,
        &mut driver,
        &options,
        &mut horde_twin::scenario::NoProgress,
    )
    .expect_err("the run stops when the link does not come back");
    puller.join().unwrap();
    let message = error.to_string();
    assert!(message.contains("lost"), "{message}");
    let horde_twin::scenario::RunError::Robot { tick, .. } = error else {
        panic!("not a robot error: {message}");
    };
    assert!(driver.link_report().disconnects >= 1);
    let log =
        horde_twin::scenario::log::LogData::read(&options.out.join("log.csv"), &Default::default())
            .expect("the log written so far reads back");
    // Row t is written before step t: every tick before the failed one is in the log.
    assert!(tick >= 2, "{message}");
    assert_eq!(log.len() as u64, tick + 1);
    assert!(log.truncated.is_none());
}

/// Bytes in, then `idle` reads that time out after a millisecond, then end of file; what is
/// written is kept.
struct Scripted {
    input: std::io::Cursor<Vec<u8>>,
    idle: usize,
    output: Vec<u8>,
}

impl std::io::Read for Scripted {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.input.read(buf)?;
        if n == 0 && self.idle > 0 {
            self.idle -= 1;
            std::thread::sleep(Duration::from_millis(1));
            return Err(std::io::ErrorKind::TimedOut.into());
        }
        Ok(n)
    }
}

impl std::io::Write for Scripted {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.output.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl horde_twin::drivers::Transport for Scripted {
    fn set_read_timeout(&mut self, _: Duration) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn the_virtual_create_answers_sensors_and_query_list() {
    let mut twin = VirtualCreate::new(
        KinematicCreate::in_small_pen(),
        VirtualCreateOptions::default(),
    )
    .unwrap();
    // Before Start the OI is Off and ignores everything; then Sensors 35 (OI mode) and a Query
    // List of 22 (voltage) and 26 (capacity).
    let mut bytes = vec![142, 35, 128, 131, 142, 35];
    bytes.extend([149, 2, 22, 26]);
    let mut link = Scripted {
        input: std::io::Cursor::new(bytes),
        idle: 30,
        output: Vec::new(),
    };
    let stop = AtomicBool::new(false);
    assert_eq!(
        twin.serve(&mut link, &stop).unwrap(),
        ServeEnd::Disconnected
    );
    // Sensors 35 answers 2 (Safe); the Query List 16000 mV and 2700 mAh, high bytes first.
    assert_eq!(link.output, [2, 0x3E, 0x80, 0x0A, 0x8C]);
    let status = twin.status().lock().unwrap().clone();
    assert_eq!(status.mode, Some(oi::OiMode::Safe));
    assert_eq!(
        status.commands, 5,
        "the Sensors before Start was ignored but counted"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Whatever a client sends, the virtual Create neither panics nor fails.
    #[test]
    fn the_virtual_create_survives_arbitrary_bytes(
        bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300)
    ) {
        let mut twin = VirtualCreate::new(
            KinematicCreate::in_small_pen(),
            VirtualCreateOptions::default(),
        )
        .unwrap();
        let mut input = vec![128, 132];
        input.extend(bytes);
        let mut link = Scripted { input: std::io::Cursor::new(input), idle: 0, output: Vec::new() };
        let stop = AtomicBool::new(false);
        proptest::prop_assert_eq!(twin.serve(&mut link, &stop).unwrap(), ServeEnd::Disconnected);
    }
}

#[test]
fn the_serial_robot_section_is_checked_with_its_place_in_the_file() {
    let text = std::fs::read_to_string(scenarios().join("bump-imminence-serial.toml")).unwrap();
    let start = text.find("\n[robot]\n").unwrap() + 1;
    let end = start + text[start..].find("\n[behaviour]").unwrap();
    let line = text[..start].lines().count() + 1;
    let cases = [
        (
            "kind = \"create-serial\"\nport = \"/dev/ttyUSB0\"\nbaud = 56000\n",
            "baud",
            3,
        ),
        (
            "kind = \"create-serial\"\ntcp = \"localhost\"\n",
            "HOST:PORT",
            2,
        ),
        (
            "kind = \"create-serial\"\ntcp = \"127.0.0.1:5000\"\nbaud = 57600\n",
            "baud",
            3,
        ),
        (
            "kind = \"create-serial\"\nport = \"/dev/ttyUSB0\"\nmode = \"passive\"\n",
            "mode",
            3,
        ),
        ("kind = \"create-serial\"\n", "needs `port", 1),
        (
            "kind = \"create\"\nport = \"/dev/ttyUSB0\"\n",
            "create-serial",
            2,
        ),
    ];
    for (robot, says, row) in cases {
        let scenario = format!("{}[robot]\n{robot}{}", &text[..start], &text[end..]);
        let error = horde_twin::scenario::parse_str(
            &scenario,
            "bump.toml",
            &scenarios(),
            &Default::default(),
        )
        .expect_err(robot)
        .to_string();
        assert!(error.contains(says), "{robot}: {error}");
        // The `[robot]` header is on `line`; its keys follow (a missing key points at the table).
        let at = format!("bump.toml:{}:", line + row);
        let table = format!("bump.toml:{line}:");
        assert!(
            error.starts_with(&at) || (row == 1 && error.starts_with(&table)),
            "{robot}: {error} (expected {at})"
        );
    }
    let valid = horde_twin::scenario::parse(
        &scenarios().join("bump-imminence-serial.toml"),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(valid.ticks, 2000);
    assert!(matches!(
        valid.robot,
        horde_twin::scenario::RobotSpec::Serial(horde_twin::scenario::SerialSpec {
            target: horde_twin::scenario::SerialTarget::Tcp(_),
            ..
        })
    ));
}

/// The kinematic Create, whose left cliff sensor sees a drop-off from step `cliff_at` on.
struct CliffAhead {
    robot: KinematicCreate,
    steps: u64,
    cliff_at: u64,
}

impl Robot for CliffAhead {
    fn legend(&self) -> &horde_twin::robot::Legend {
        self.robot.legend()
    }
    fn actions(&self) -> &horde_twin::robot::ActionSet {
        self.robot.actions()
    }
    fn step(
        &mut self,
        command: &Command,
    ) -> Result<horde_twin::robot::Observation, horde_twin::robot::RobotError> {
        let mut o = self.robot.step(command)?;
        self.steps += 1;
        if self.steps >= self.cliff_at {
            let i = self.robot.legend().index_of("CliffLeft").unwrap();
            o.values[i] = 1.0;
        }
        Ok(o)
    }
    fn observe(&mut self) -> Result<horde_twin::robot::Observation, horde_twin::robot::RobotError> {
        self.robot.observe()
    }
}

/// Safe mode stops the wheels at a cliff and falls back to Passive; Full mode drives on.
#[test]
fn safe_mode_stops_at_a_cliff_and_full_mode_does_not() {
    for (mode, stops) in [(131u8, true), (132u8, false)] {
        let robot = CliffAhead {
            robot: KinematicCreate::in_small_pen(),
            steps: 0,
            cliff_at: 5,
        };
        let mut twin = VirtualCreate::new(robot, VirtualCreateOptions::default()).unwrap();
        // Start, the mode, Drive Direct 200 mm/s on both wheels; then 150 ms of silence.
        let mut link = Scripted {
            input: std::io::Cursor::new(vec![128, mode, 145, 0, 200, 0, 200]),
            idle: 150,
            output: Vec::new(),
        };
        twin.serve(&mut link, &AtomicBool::new(false)).unwrap();
        let status = twin.status().lock().unwrap().clone();
        assert!(status.cycles >= 6, "{}", status.cycles);
        if stops {
            assert_eq!(status.mode, Some(oi::OiMode::Passive));
            assert_eq!(status.wheels, (0, 0));
            assert_eq!(status.safety_stops, 1);
        } else {
            assert_eq!(status.mode, Some(oi::OiMode::Full));
            assert_eq!(status.wheels, (200, 200));
            assert_eq!(status.safety_stops, 0);
        }
    }
}
