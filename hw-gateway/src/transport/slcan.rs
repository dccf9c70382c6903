//! Lawicel / SLCAN serial adapters (CANable, USBtin, …): ASCII commands ending in `\r`.
//!
//! `tIIILDD…` standard data frame, `TIIIIIIIILDD…` extended, `rIIIL` / `RIIIIIIIIL` remote;
//! `Sn` sets the bitrate (S0 = 10 kbit/s … S8 = 1 Mbit/s), `O` opens, `C` closes; the
//! adapter answers `\r` (ok), `\x07` (BEL, error), `z`/`Z` (transmit ack). Spec:
//! `slcan:/dev/ttyACM0@1000000` (the number after `@` is the CAN bitrate).

use super::{CanBus, TransportError};
use crate::frame::Frame;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::fd::{AsRawFd, RawFd};
use std::os::unix::fs::OpenOptionsExt;
use std::time::{Duration, Instant};

/// The `Sn` command for a CAN bitrate.
pub fn bitrate_command(bitrate: u32) -> Option<&'static str> {
    Some(match bitrate {
        10_000 => "S0",
        20_000 => "S1",
        50_000 => "S2",
        100_000 => "S3",
        125_000 => "S4",
        250_000 => "S5",
        500_000 => "S6",
        800_000 => "S7",
        1_000_000 => "S8",
        _ => return None,
    })
}

/// The ASCII line (with `\r`) transmitting `frame`.
pub fn encode(frame: &Frame) -> String {
    let mut s = String::with_capacity(27);
    let kind = match (frame.extended, frame.remote) {
        (false, false) => 't',
        (true, false) => 'T',
        (false, true) => 'r',
        (true, true) => 'R',
    };
    s.push(kind);
    if frame.extended {
        s.push_str(&format!("{:08X}", frame.id));
    } else {
        s.push_str(&format!("{:03X}", frame.id));
    }
    s.push(char::from(b'0' + frame.len.min(8)));
    if !frame.remote {
        for b in frame.payload() {
            s.push_str(&format!("{b:02X}"));
        }
    }
    s.push('\r');
    s
}

/// What a line from the adapter means.
#[derive(Debug, Clone, PartialEq)]
pub enum Line {
    Frame(Frame),
    /// `\r`, `z`, `Z`, version replies: nothing to deliver.
    Ack,
}

fn hex(s: &str, what: &str) -> Result<u32, String> {
    u32::from_str_radix(s, 16).map_err(|_| format!("bad {what} `{s}`"))
}

/// Parse one line received from the adapter (without its `\r`).
pub fn parse_line(line: &str) -> Result<Line, String> {
    let Some(kind) = line.chars().next() else {
        return Ok(Line::Ack);
    };
    let (extended, remote) = match kind {
        't' => (false, false),
        'T' => (true, false),
        'r' => (false, true),
        'R' => (true, true),
        'z' | 'Z' | 'V' | 'v' | 'N' | 'F' => return Ok(Line::Ack),
        _ => return Err(format!("unknown slcan line `{line}`")),
    };
    if !line.is_ascii() {
        return Err(format!("non-ASCII slcan line `{line}`"));
    }
    let id_len = if extended { 8 } else { 3 };
    if line.len() < 1 + id_len + 1 {
        return Err(format!("truncated slcan frame `{line}`"));
    }
    let id = hex(&line[1..1 + id_len], "identifier")?;
    let dlc = hex(&line[1 + id_len..2 + id_len], "DLC")? as usize;
    if dlc > 8 {
        return Err(format!("DLC {dlc} > 8 in `{line}`"));
    }
    let body = &line[2 + id_len..];
    let mut frame = if remote {
        let mut f = if extended {
            Frame::new_extended(id, &[])
        } else {
            Frame::new(id, &[])
        }
        .map_err(|e| e.to_string())?;
        f.remote = true;
        f.len = dlc as u8;
        f
    } else {
        // A trailing 4-hex-digit timestamp (adapter option `Z1`) is tolerated.
        if body.len() != 2 * dlc && body.len() != 2 * dlc + 4 {
            return Err(format!(
                "DLC {dlc} but {} data digits in `{line}`",
                body.len()
            ));
        }
        let mut data = [0u8; 8];
        for (i, d) in data.iter_mut().enumerate().take(dlc) {
            *d = hex(&body[2 * i..2 * i + 2], "data byte")? as u8;
        }
        if extended {
            Frame::new_extended(id, &data[..dlc])
        } else {
            Frame::new(id, &data[..dlc])
        }
        .map_err(|e| e.to_string())?
    };
    frame.remote = remote;
    Ok(Line::Frame(frame))
}

/// An SLCAN adapter on a serial device (or pty).
pub struct SlcanBus {
    spec: String,
    file: File,
    pending: Vec<u8>,
}

fn set_raw(fd: RawFd) -> std::io::Result<()> {
    // SAFETY: `t` is a plain C struct filled by tcgetattr on a valid, open fd.
    unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(fd, &mut t) != 0 {
            return Err(std::io::Error::last_os_error());
        }
        libc::cfmakeraw(&mut t);
        libc::cfsetspeed(&mut t, libc::B115200);
        t.c_cflag |= libc::CLOCAL | libc::CREAD;
        if libc::tcsetattr(fd, libc::TCSANOW, &t) != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

impl SlcanBus {
    /// Open `path[@bitrate]` (bitrate default 1 Mbit/s) and send `C`, `Sn`, `O`.
    pub fn open(spec: &str) -> Result<Self, TransportError> {
        let (path, bitrate) = match spec.rsplit_once('@') {
            Some((p, b)) => {
                let b: u32 = b.parse().map_err(|_| TransportError::Spec {
                    spec: format!("slcan:{spec}"),
                    message: format!("bitrate `{b}` is not a number"),
                })?;
                (p, b)
            }
            None => (spec, 1_000_000),
        };
        let cmd = bitrate_command(bitrate).ok_or_else(|| TransportError::Spec {
            spec: format!("slcan:{spec}"),
            message: format!(
                "bitrate {bitrate} has no slcan code (10k, 20k, 50k, 100k, 125k, 250k, 500k, 800k, 1M)"
            ),
        })?;
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(libc::O_NOCTTY | libc::O_NONBLOCK)
            .open(path)
            .map_err(|e| TransportError::Io("open slcan device", e))?;
        set_raw(file.as_raw_fd()).map_err(|e| TransportError::Io("configure slcan tty", e))?;
        let mut bus = SlcanBus {
            spec: format!("slcan:{spec}"),
            file,
            pending: Vec::new(),
        };
        for c in ["C", cmd, "O"] {
            bus.write_all(format!("{c}\r").as_bytes())?;
        }
        Ok(bus)
    }

    fn write_all(&mut self, mut b: &[u8]) -> Result<(), TransportError> {
        let deadline = Instant::now() + Duration::from_millis(100);
        while !b.is_empty() {
            match self.file.write(b) {
                Ok(n) => b = &b[n..],
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    if Instant::now() > deadline {
                        return Err(TransportError::Io("slcan write", e));
                    }
                    std::thread::sleep(Duration::from_micros(100));
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(TransportError::Io("slcan write", e)),
            }
        }
        Ok(())
    }

    fn next_line(&mut self) -> Result<Option<Frame>, TransportError> {
        while let Some(pos) = self.pending.iter().position(|&b| b == b'\r' || b == 0x07) {
            let term = self.pending[pos];
            let line: Vec<u8> = self.pending.drain(..=pos).collect();
            if term == 0x07 {
                return Err(TransportError::Controller(
                    "slcan adapter answered BEL (command refused)".into(),
                ));
            }
            let text = String::from_utf8_lossy(&line[..line.len() - 1]).into_owned();
            let text = text.trim_start_matches('\n');
            match parse_line(text).map_err(TransportError::Malformed)? {
                Line::Frame(f) => return Ok(Some(f)),
                Line::Ack => continue,
            }
        }
        Ok(None)
    }

    fn fill(&mut self) -> Result<bool, TransportError> {
        let mut buf = [0u8; 512];
        match self.file.read(&mut buf) {
            Ok(0) => Ok(false),
            Ok(n) => {
                self.pending.extend_from_slice(&buf[..n]);
                if self.pending.len() > 64 * 1024 {
                    self.pending.clear();
                    return Err(TransportError::Malformed(
                        "64 KiB without a line end from the slcan adapter".into(),
                    ));
                }
                Ok(true)
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => Ok(false),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => Ok(false),
            Err(e) => Err(TransportError::Io("slcan read", e)),
        }
    }
}

impl CanBus for SlcanBus {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        self.write_all(encode(frame).as_bytes())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(f) = self.next_line()? {
                return Ok(Some(f));
            }
            if self.fill()? {
                continue;
            }
            if !super::wait_readable(&[self.file.as_raw_fd()], deadline) {
                self.fill()?;
                return self.next_line();
            }
        }
    }

    fn raw_fd(&self) -> Option<RawFd> {
        Some(self.file.as_raw_fd())
    }

    fn describe(&self) -> String {
        self.spec.clone()
    }
}

impl Drop for SlcanBus {
    fn drop(&mut self) {
        let _ = self.file.write(b"C\r");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lawicel_lines() {
        let f = Frame::new(0x601, &[0x40, 0x00, 0x10, 0, 0, 0, 0, 0]).unwrap();
        assert_eq!(encode(&f), "t60184000100000000000\r");
        assert_eq!(parse_line("t60184000100000000000").unwrap(), Line::Frame(f));
        let e = Frame::new_extended(0x12345678, &[0xAB]).unwrap();
        assert_eq!(encode(&e), "T123456781AB\r");
        assert_eq!(parse_line("T123456781AB").unwrap(), Line::Frame(e));
        let mut r = Frame::new(0x701, &[]).unwrap();
        r.remote = true;
        r.len = 1;
        assert_eq!(encode(&r), "r7011\r");
        assert_eq!(parse_line("r7011").unwrap(), Line::Frame(r));
        assert_eq!(parse_line("z").unwrap(), Line::Ack);
        for bad in [
            "t6018400",
            "t60194000100000000000",
            "tXYZ0",
            "q123",
            "t1232GG11",
        ] {
            assert!(parse_line(bad).is_err(), "{bad}");
        }
    }

    /// Open a pty pair: our bus on the slave side, a fake adapter on the master side.
    #[test]
    fn over_a_pty_pair() {
        // SAFETY: plain libc pty calls on fds we own.
        let (master, slave_path) = unsafe {
            let m = libc::posix_openpt(libc::O_RDWR | libc::O_NOCTTY);
            assert!(m >= 0);
            assert_eq!(libc::grantpt(m), 0);
            assert_eq!(libc::unlockpt(m), 0);
            let mut name = [0 as libc::c_char; 128];
            assert_eq!(libc::ptsname_r(m, name.as_mut_ptr(), name.len()), 0);
            let path = std::ffi::CStr::from_ptr(name.as_ptr())
                .to_string_lossy()
                .into_owned();
            (std::os::fd::FromRawFd::from_raw_fd(m), path)
        };
        let mut master: File = master;
        let mut bus = SlcanBus::open(&format!("{slave_path}@500000")).unwrap();
        let mut got = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(2);
        while !String::from_utf8_lossy(&got).contains("O\r") && Instant::now() < deadline {
            let mut b = [0u8; 64];
            if let Ok(n) = master.read(&mut b) {
                got.extend_from_slice(&b[..n]);
            }
        }
        assert_eq!(String::from_utf8_lossy(&got), "C\rS6\rO\r");
        // Adapter -> bus: an ack, a frame split over two writes, a malformed line, a frame.
        master.write_all(b"\rt581843001000920102").unwrap();
        master.write_all(b"00\rtZZZ\rt0801AA\r").unwrap();
        let f = bus.recv(Duration::from_secs(1)).unwrap().unwrap();
        assert_eq!(f.to_string(), "581 [8] 43 00 10 00 92 01 02 00");
        assert!(matches!(
            bus.recv(Duration::from_secs(1)),
            Err(TransportError::Malformed(_))
        ));
        let g = bus.recv(Duration::from_secs(1)).unwrap().unwrap();
        assert_eq!(g.to_string(), "080 [1] AA");
        // Bus -> adapter.
        bus.send(&Frame::new(0x201, &[0x0F, 0, 1, 2, 3, 4]).unwrap())
            .unwrap();
        let mut b = [0u8; 64];
        std::thread::sleep(Duration::from_millis(20));
        let n = master.read(&mut b).unwrap();
        assert_eq!(&b[..n], b"t20160F0001020304\r");
        // BEL is reported, not swallowed.
        master.write_all(&[0x07]).unwrap();
        assert!(matches!(
            bus.recv(Duration::from_secs(1)),
            Err(TransportError::Controller(_))
        ));
    }
}
