//! CAN transports behind one trait, chosen by a string:
//!
//! | spec | backend |
//! |---|---|
//! | `udp:239.74.163.2:43113`, `udp:[ff15::1]:43113` | python-can `udp_multicast` wire format ([`udp`]) |
//! | `socketcan:can0` | Linux SocketCAN ([`socketcan`]) |
//! | `slcan:/dev/ttyACM0@1000000` | Lawicel ASCII serial adapters ([`slcan`]); `@` = CAN bitrate |
//! | `memory:NAME` | in-process bus for tests ([`memory`]) |
//!
//! Transport faults (socket errors, bus-off, malformed datagrams) come back as
//! [`TransportError`]; nothing here panics on bad input from the bus.

pub mod memory;
pub mod msgpack;
pub mod slcan;
pub mod socketcan;
pub mod udp;

use crate::frame::Frame;
use std::os::fd::RawFd;
use std::time::{Duration, Instant};

/// A fault on a transport.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    #[error("transport `{spec}`: {message}")]
    Spec { spec: String, message: String },
    #[error("{0}: {1}")]
    Io(&'static str, #[source] std::io::Error),
    #[error("malformed datagram/line dropped: {0}")]
    Malformed(String),
    #[error("CAN controller is bus-off")]
    BusOff,
    #[error("CAN controller reports an error: {0}")]
    Controller(String),
}

impl TransportError {
    /// A malformed or unsupported incoming message: the bus is still usable.
    pub fn is_recoverable(&self) -> bool {
        matches!(self, TransportError::Malformed(_))
    }
}

/// One CAN bus endpoint.
pub trait CanBus: Send {
    /// Queue one frame for transmission.
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError>;
    /// The next received frame, waiting at most `timeout` (zero: do not wait).
    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError>;
    /// A file descriptor that becomes readable when `recv` has something, so several buses
    /// can be waited on together ([`wait_readable`]). `None`: poll with short sleeps.
    fn raw_fd(&self) -> Option<RawFd> {
        None
    }
    /// Human-readable description (the spec it was opened with).
    fn describe(&self) -> String;
}

/// Open a transport from its spec string (see the module table).
pub fn open(spec: &str) -> Result<Box<dyn CanBus>, TransportError> {
    let bad = |message: String| TransportError::Spec {
        spec: spec.to_owned(),
        message,
    };
    let (kind, rest) = spec
        .split_once(':')
        .ok_or_else(|| bad("expected `kind:address` (udp:, socketcan:, slcan:, memory:)".into()))?;
    match kind {
        "udp" => Ok(Box::new(udp::UdpMulticastBus::open(rest).map_err(
            |e| match e {
                TransportError::Spec { message, .. } => bad(message),
                other => other,
            },
        )?)),
        "socketcan" => Ok(Box::new(socketcan::SocketCanBus::open(rest)?)),
        "slcan" => Ok(Box::new(slcan::SlcanBus::open(rest)?)),
        "memory" => Ok(Box::new(memory::MemoryBus::join(rest))),
        other => Err(bad(format!(
            "unknown transport kind `{other}` (expected udp, socketcan, slcan or memory)"
        ))),
    }
}

/// Wait until one of `fds` is readable or `deadline` passes (returns at once if the
/// deadline has passed). Sub-millisecond resolution (`ppoll`).
pub fn wait_readable(fds: &[RawFd], deadline: Instant) -> bool {
    let now = Instant::now();
    if now >= deadline || fds.is_empty() {
        return false;
    }
    let left = deadline - now;
    let mut pfds: Vec<libc::pollfd> = fds
        .iter()
        .map(|&fd| libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        })
        .collect();
    let ts = libc::timespec {
        tv_sec: left.as_secs() as libc::time_t,
        tv_nsec: left.subsec_nanos() as libc::c_long,
    };
    // SAFETY: `pfds` is a valid, exclusively borrowed array of `pfds.len()` pollfd structs
    // and `ts` a valid timespec; a null sigmask keeps the current mask.
    let n = unsafe {
        libc::ppoll(
            pfds.as_mut_ptr(),
            pfds.len() as libc::nfds_t,
            &ts,
            std::ptr::null(),
        )
    };
    n > 0
}
