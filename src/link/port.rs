//! Where bytes travel: a serial port, or one end of a pseudo-terminal. Both are serialport
//! ports behind the small [`Port`] trait, so the executor, the simulator and the tests use
//! the same code whether an arm or the simulator is at the other end.

use std::io::{self, Read, Write};
use std::os::fd::AsRawFd;
use std::time::Duration;

use serialport::{SerialPort, TTYPort};

/// How long a write may wait for room before the link counts as stuck.
const WRITE_TIMEOUT: Duration = Duration::from_secs(1);

/// A byte stream to a device (or, for a simulated device, to its host).
pub trait Port: Send {
    /// Reads what has arrived into `buf`, waiting at most `timeout` for the first byte:
    /// `Ok(0)` when nothing came. An error means the link is gone.
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;

    /// Writes all of `bytes`.
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()>;

    /// What it is, for messages: the device path.
    fn name(&self) -> &str;
}

/// A serial port (or a pseudo-terminal's end) as a [`Port`].
pub struct Serial {
    port: Box<dyn SerialPort>,
    name: String,
}

impl Serial {
    /// Opens the serial device at `path` at `baud` (8 data bits, no parity, 1 stop bit, no
    /// flow control). A pseudo-terminal takes any rate.
    pub fn open(path: &str, baud: u32) -> io::Result<Serial> {
        match std::fs::metadata(path) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => {
                return Err(io::Error::new(io::ErrorKind::NotFound, "no such device"));
            }
            Ok(m) if m.is_file() || m.is_dir() => {
                let what = if m.is_dir() { "a folder" } else { "a file" };
                let why = format!("it is {what}, not a serial device");
                return Err(io::Error::new(io::ErrorKind::InvalidInput, why));
            }
            _ => {}
        }
        let port = serialport::new(path, baud)
            .timeout(WRITE_TIMEOUT)
            .open()
            .map_err(|e| io::Error::new(io_kind(&e), open_reason(&e)))?;
        Ok(Serial {
            port,
            name: path.to_string(),
        })
    }

    /// A second handle on the same port, so that one thread can read while another writes.
    pub fn try_clone(&self) -> io::Result<Serial> {
        let port = self
            .port
            .try_clone()
            .map_err(|e| io::Error::new(io_kind(&e), e.description))?;
        Ok(Serial {
            port,
            name: self.name.clone(),
        })
    }

    fn from_tty(port: TTYPort, name: String) -> Serial {
        Serial {
            port: Box::new(port),
            name,
        }
    }
}

fn io_kind(e: &serialport::Error) -> io::ErrorKind {
    match e.kind() {
        serialport::ErrorKind::NoDevice => io::ErrorKind::NotFound,
        serialport::ErrorKind::InvalidInput => io::ErrorKind::InvalidInput,
        serialport::ErrorKind::Io(kind) => kind,
        serialport::ErrorKind::Unknown => io::ErrorKind::Other,
    }
}

/// Why a port did not open, in words.
fn open_reason(e: &serialport::Error) -> String {
    match e.kind() {
        serialport::ErrorKind::NoDevice => {
            format!(
                "no such device, or it is in use by another program ({})",
                e.description
            )
        }
        serialport::ErrorKind::Io(io::ErrorKind::NotFound) => "no such device".to_string(),
        serialport::ErrorKind::Io(io::ErrorKind::PermissionDenied) => {
            "permission denied (on Linux, add yourself to the `dialout` group)".to_string()
        }
        _ => e.description.clone(),
    }
}

impl Port for Serial {
    fn read(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.port
            .set_timeout(timeout)
            .map_err(|e| io::Error::new(io_kind(&e), e.description))?;
        match self.port.read(buf) {
            Ok(0) => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "the other end closed the link",
            )),
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(e),
        }
    }

    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        if bytes.is_empty() {
            return Ok(());
        }
        self.port
            .set_timeout(WRITE_TIMEOUT)
            .map_err(|e| io::Error::new(io_kind(&e), e.description))?;
        Write::write_all(&mut self.port, bytes)
    }

    fn name(&self) -> &str {
        &self.name
    }
}

/// A pseudo-terminal for a simulated device: the device reads and writes [`Pty::device_end`]; a
/// host opens [`Pty::path`] as it would an arm's serial port.
pub struct Pty {
    /// The device's end (the pseudo-terminal's master).
    pub device_end: Serial,
    /// The path of the host's end, e.g. `/dev/pts/3`.
    pub path: String,
    /// The host's end, held open by the device.
    pub held: HeldOpen,
}

/// The host's end of a pseudo-terminal, held open by the device so that a host leaving does
/// not hang the device's end up: the next host can connect. Dropping the device's end (every
/// handle of it) hangs up the host's.
pub struct HeldOpen(#[allow(dead_code)] TTYPort);

impl Pty {
    /// Opens a new pseudo-terminal.
    pub fn open() -> io::Result<Pty> {
        // The slave end is opened without a lock, so the host can open it by its path, locked,
        // as it would a serial port.
        let (master, slave) =
            TTYPort::pair().map_err(|e| io::Error::new(io_kind(&e), e.description))?;
        // Neither end may leak into programs this one starts: a copy of the device's end
        // there would keep the host's end from hanging up when the device goes.
        for fd in [master.as_raw_fd(), slave.as_raw_fd()] {
            let flags = nix::fcntl::FcntlArg::F_SETFD(nix::fcntl::FdFlag::FD_CLOEXEC);
            nix::fcntl::fcntl(fd, flags).map_err(io::Error::from)?;
        }
        let path = slave
            .name()
            .ok_or_else(|| io::Error::other("the pseudo-terminal has no name"))?;
        Ok(Pty {
            device_end: Serial::from_tty(master, format!("{path} (device end)")),
            path,
            held: HeldOpen(slave),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_cross_a_pseudo_terminal_both_ways_and_nothing_waits_forever() {
        let mut pty = Pty::open().expect("a pseudo-terminal");
        let mut host = Serial::open(&pty.path, 115_200).expect("the host end opens");
        let mut buf = [0u8; 64];
        // Nothing has been sent: a read gives nothing after its timeout.
        let n = host.read(&mut buf, Duration::from_millis(5));
        assert_eq!(n.ok(), Some(0));
        host.write_all(&[1, 2, 0, 255]).expect("written");
        let mut got = Vec::new();
        while got.len() < 4 {
            let n = pty
                .device_end
                .read(&mut buf, Duration::from_secs(1))
                .expect("read");
            assert!(n > 0, "timed out");
            got.extend_from_slice(&buf[..n]);
        }
        assert_eq!(got, vec![1, 2, 0, 255], "raw: no byte is translated");
        pty.device_end.write_all(&[0x0a, 0x0d, 3]).expect("written");
        let mut got = Vec::new();
        while got.len() < 3 {
            let n = host.read(&mut buf, Duration::from_secs(1)).expect("read");
            assert!(n > 0, "timed out");
            got.extend_from_slice(&buf[..n]);
        }
        assert_eq!(got, vec![0x0a, 0x0d, 3]);
        assert!(Serial::open("/dev/no-such-arm", 115_200).is_err());
    }
}
