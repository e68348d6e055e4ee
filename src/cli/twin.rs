//! `horde twin create --oi-pty | --oi-tcp ADDR`: the twin served as a real robot over its wire
//! protocol, a [`VirtualCreate`] on a pseudo-terminal or a TCP port, in real time.

use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, bail};
use horde_twin::drivers::{KinematicCreate, VirtualCreate, VirtualCreateOptions};
use horde_twin::oi::BaudRate;
use horde_twin::robot::Robot;
use horde_twin::sim::{SimConfig, SimCreate};

use super::choice::choice;

#[derive(Debug, clap::Args)]
pub struct TwinArgs {
    /// The robot to serve.
    #[arg(value_parser = choice::<ServedRobot>("robot"))]
    pub robot: ServedRobot,
    /// Serve on a new pseudo-terminal and print its path.
    #[arg(long, conflicts_with = "oi_tcp", required_unless_present = "oi_tcp")]
    pub oi_pty: bool,
    /// Serve on TCP: `PORT` (bound to 127.0.0.1) or `HOST:PORT`.
    #[arg(long, value_name = "ADDR")]
    pub oi_tcp: Option<String>,
    /// The baud rate whose pace the output keeps.
    #[arg(long, default_value_t = 57600, value_parser = baud_rate)]
    pub baud: u32,
    /// The robot behind the port.
    #[arg(long, default_value = "sim", value_parser = choice::<Model>("model"))]
    pub model: Model,
    /// Seeds the simulated world (`--model sim`).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Stop after this many seconds (default: serve until interrupted).
    #[arg(long)]
    pub seconds: Option<f64>,
}

/// A robot whose wire protocol the twin speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ServedRobot {
    /// The iRobot Create's Open Interface.
    Create,
    /// Refused with the reason: its wire protocol is not implemented.
    #[value(hide = true)]
    Critterbot,
}

/// The robot behind the port.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// The simulated Create in the RLAI pen.
    Sim,
    /// A disc in a 2 m pen, no physics.
    Kinematic,
}

/// A baud rate of the Open Interface.
fn baud_rate(text: &str) -> Result<u32, String> {
    let baud: u32 = text.parse().map_err(|e| format!("{e}"))?;
    if BaudRate::ALL.iter().any(|b| b.bits_per_second() == baud) {
        Ok(baud)
    } else {
        Err(format!("{baud} is not a rate of the Open Interface"))
    }
}

pub fn run(args: &TwinArgs) -> Result<ExitCode> {
    if args.robot == ServedRobot::Critterbot {
        bail!(
            "`horde twin critterbot`: only `create` is served (the Critterbot's wire protocol is \
             not implemented; see the `drivers::critterbot` docs)"
        );
    }
    match args.model {
        Model::Kinematic => serve(KinematicCreate::in_small_pen(), args),
        Model::Sim => serve(
            SimCreate::in_rlai_pen(SimConfig::create(args.seed))
                .context("cannot build the simulated Create")?,
            args,
        ),
    }
}

/// Serves `robot` on the port the arguments name until `--seconds` pass, or forever.
fn serve<R: Robot>(robot: R, args: &TwinArgs) -> Result<ExitCode> {
    let options = VirtualCreateOptions {
        baud: args.baud,
        wait_after_hangup: args.oi_pty,
        ..VirtualCreateOptions::default()
    };
    let mut twin = VirtualCreate::new(robot, options)?;
    let stop = Arc::new(AtomicBool::new(false));
    if let Some(seconds) = args.seconds {
        if !(seconds.is_finite() && seconds > 0.0) {
            bail!("--seconds {seconds}: it must be a positive number");
        }
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_secs_f64(seconds));
            stop.store(true, Ordering::SeqCst);
        });
    }
    let mut out = std::io::stdout();
    if args.oi_pty {
        let (mut master, slave) =
            serialport::TTYPort::pair().context("cannot open a pseudo-terminal")?;
        let path =
            serialport::SerialPort::name(&slave).context("the pseudo-terminal has no path")?;
        // The client opens the path itself; until it does, the twin waits.
        drop(slave);
        writeln!(out, "{path}")?;
        out.flush()?;
        tracing::info!("serving the virtual Create on {path} at {} baud", args.baud);
        twin.serve(&mut master, &stop)?;
    } else {
        let spec = args.oi_tcp.as_deref().unwrap_or_default();
        let addr = if spec.contains(':') {
            spec.to_owned()
        } else {
            format!("127.0.0.1:{spec}")
        };
        let listener = std::net::TcpListener::bind(&addr)
            .with_context(|| format!("cannot listen on {addr}"))?;
        writeln!(out, "{}", listener.local_addr()?)?;
        out.flush()?;
        twin.serve_listener(&listener, &stop)?;
    }
    Ok(ExitCode::SUCCESS)
}
