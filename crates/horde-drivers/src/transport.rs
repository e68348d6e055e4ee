//! The byte links a driver talks over: a [`Transport`] is a bidirectional byte stream with a
//! read timeout (a serial port, a TCP socket, a pseudo-terminal), and a [`Link`] opens one, again
//! and again after a disconnect. The drivers are generic over them, so tests run the serial
//! driver over a pseudo-terminal or a socket instead of a USB cable.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::Duration;

/// A bidirectional byte stream with a read timeout: a read that finds no byte within the
/// timeout returns an error of kind [`io::ErrorKind::TimedOut`] or
/// [`io::ErrorKind::WouldBlock`]; a read of 0 bytes, or any other error, means the link is gone.
pub trait Transport: Read + Write + Send {
    /// How long a read waits for its first byte.
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()>;
}

impl Transport for TcpStream {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        TcpStream::set_read_timeout(self, Some(timeout.max(Duration::from_micros(1))))
    }
}

impl Transport for Box<dyn serialport::SerialPort> {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        self.set_timeout(timeout).map_err(io::Error::from)
    }
}

#[cfg(unix)]
impl Transport for serialport::TTYPort {
    fn set_read_timeout(&mut self, timeout: Duration) -> io::Result<()> {
        serialport::SerialPort::set_timeout(self, timeout).map_err(io::Error::from)
    }
}

/// Whether a read error only means that no byte came in time.
pub fn is_timeout(error: &io::Error) -> bool {
    matches!(
        error.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

/// Opens a [`Transport`] to a robot, first at start-up and again after each disconnect.
pub trait Link: Send {
    /// Opens a fresh connection.
    fn open(&mut self) -> io::Result<Box<dyn Transport>>;

    /// What it connects to, for messages (`serial /dev/ttyUSB0 at 57600 baud`, `tcp 127.0.0.1:5000`).
    fn describe(&self) -> String;
}

/// A serial port, by its path, at a baud rate (8 data bits, no parity, one stop bit, no flow
/// control: the Open Interface's settings).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SerialLink {
    pub path: String,
    pub baud: u32,
}

impl SerialLink {
    pub fn new(path: impl Into<String>, baud: u32) -> SerialLink {
        SerialLink {
            path: path.into(),
            baud,
        }
    }
}

impl Link for SerialLink {
    fn open(&mut self) -> io::Result<Box<dyn Transport>> {
        // Not exclusive (no TIOCEXCL): a pseudo-terminal must be reopened after a reconnect, and
        // an exclusive flag can outlive the descriptor that set it.
        let port = serialport::new(&self.path, self.baud)
            .data_bits(serialport::DataBits::Eight)
            .parity(serialport::Parity::None)
            .stop_bits(serialport::StopBits::One)
            .flow_control(serialport::FlowControl::None)
            .timeout(Duration::from_millis(5))
            .exclusive(false)
            .open()
            .map_err(io::Error::from)?;
        Ok(Box::new(port))
    }

    fn describe(&self) -> String {
        format!("serial {} at {} baud", self.path, self.baud)
    }
}

/// A TCP socket (the virtual Create's `--oi-tcp`, or a serial-to-network bridge).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TcpLink {
    pub addr: SocketAddr,
    /// How long a connection attempt waits.
    pub connect_timeout: Duration,
}

impl TcpLink {
    /// The link to `addr` (`host:port`); an address that does not resolve is an error now, not
    /// at the first connection.
    pub fn new(addr: &str) -> io::Result<TcpLink> {
        let addr = addr.to_socket_addrs()?.next().ok_or_else(|| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("`{addr}` resolves to no address"),
            )
        })?;
        Ok(TcpLink {
            addr,
            connect_timeout: Duration::from_secs(1),
        })
    }
}

impl Link for TcpLink {
    fn open(&mut self) -> io::Result<Box<dyn Transport>> {
        let stream = TcpStream::connect_timeout(&self.addr, self.connect_timeout)?;
        stream.set_nodelay(true)?;
        Ok(Box::new(stream))
    }

    fn describe(&self) -> String {
        format!("tcp {}", self.addr)
    }
}
