//! Linux SocketCAN through the `socketcan` crate (PEAK, Kvaser, CANable in candleLight
//! mode, …). Bring the interface up first (see `hw-gateway/README.md`):
//! `ip link set can0 up type can bitrate 1000000 restart-ms 100`.
//!
//! Error frames are enabled and reported: bus-off as [`TransportError::BusOff`], the
//! others as [`TransportError::Controller`].

use super::{CanBus, TransportError};
use crate::frame::Frame;
use socketcan::{
    CanError, CanFrame, CanSocket, EmbeddedFrame, ExtendedId, Id, Socket, SocketOptions, StandardId,
};
use std::os::fd::{AsRawFd, RawFd};
use std::time::{Duration, Instant};

/// Our frame as a SocketCAN frame.
pub fn to_socketcan(frame: &Frame) -> Option<CanFrame> {
    let id: Id = if frame.extended {
        ExtendedId::new(frame.id)?.into()
    } else {
        StandardId::new(u16::try_from(frame.id).ok()?)?.into()
    };
    if frame.remote {
        CanFrame::new_remote(id, usize::from(frame.len))
    } else {
        CanFrame::new(id, frame.payload())
    }
}

/// A SocketCAN frame as ours; error frames become the fault they report.
pub fn from_socketcan(frame: &CanFrame) -> Result<Frame, TransportError> {
    match frame {
        CanFrame::Error(e) => Err(match e.into_error() {
            CanError::BusOff => TransportError::BusOff,
            other => TransportError::Controller(other.to_string()),
        }),
        f => {
            let (id, extended) = match f.id() {
                Id::Standard(s) => (u32::from(s.as_raw()), false),
                Id::Extended(x) => (x.as_raw(), true),
            };
            let mut out = if extended {
                Frame::new_extended(id, f.data())
            } else {
                Frame::new(id, f.data())
            }
            .map_err(|e| TransportError::Malformed(e.to_string()))?;
            if f.is_remote_frame() {
                out.remote = true;
                out.len = f.dlc() as u8;
            }
            Ok(out)
        }
    }
}

/// A SocketCAN interface.
pub struct SocketCanBus {
    iface: String,
    sock: CanSocket,
}

impl SocketCanBus {
    pub fn open(iface: &str) -> Result<Self, TransportError> {
        let sock = CanSocket::open(iface).map_err(|e| {
            TransportError::Io(
                "open SocketCAN interface (is it up? `ip link set can0 up type can bitrate 1000000`)",
                e,
            )
        })?;
        sock.set_error_filter_accept_all()
            .map_err(|e| TransportError::Io("CAN error filter", e))?;
        sock.set_nonblocking(true)
            .map_err(|e| TransportError::Io("O_NONBLOCK", e))?;
        Ok(Self {
            iface: iface.to_owned(),
            sock,
        })
    }

    fn try_recv(&mut self) -> Result<Option<Frame>, TransportError> {
        match self.sock.read_frame() {
            Ok(f) => from_socketcan(&f).map(Some),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => Ok(None),
            Err(e) => Err(TransportError::Io("SocketCAN read", e)),
        }
    }
}

impl CanBus for SocketCanBus {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        let f = to_socketcan(frame)
            .ok_or_else(|| TransportError::Malformed(format!("cannot send {frame}")))?;
        self.sock
            .write_frame(&f)
            .map_err(|e| TransportError::Io("SocketCAN write", e))
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(f) = self.try_recv()? {
                return Ok(Some(f));
            }
            if !super::wait_readable(&[self.sock.as_raw_fd()], deadline) {
                return self.try_recv();
            }
        }
    }

    fn raw_fd(&self) -> Option<RawFd> {
        Some(self.sock.as_raw_fd())
    }

    fn describe(&self) -> String {
        format!("socketcan:{}", self.iface)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use socketcan::CanErrorFrame;

    #[test]
    fn frame_conversion_round_trips() {
        let mut remote = Frame::new(0x701, &[]).unwrap();
        remote.remote = true;
        remote.len = 1;
        for f in [
            Frame::new(0x181, &[0x37, 0x12, 1, 2, 3, 4]).unwrap(),
            Frame::new(0x080, &[]).unwrap(),
            Frame::new_extended(0x1FFF_FFFF, &[9; 8]).unwrap(),
            remote,
        ] {
            let s = to_socketcan(&f).unwrap();
            assert_eq!(s.is_extended(), f.extended);
            assert_eq!(from_socketcan(&s).unwrap(), f);
        }
    }

    #[test]
    fn bus_off_error_frame_is_reported() {
        // CAN_ERR_BUSOFF = 0x40 in the error class of the id.
        let e = CanErrorFrame::new_error(0x40, &[0; 8]).unwrap();
        assert!(matches!(
            from_socketcan(&CanFrame::Error(e)),
            Err(TransportError::BusOff)
        ));
        let nak = CanErrorFrame::new_error(0x20, &[0; 8]).unwrap();
        assert!(matches!(
            from_socketcan(&CanFrame::Error(nak)),
            Err(TransportError::Controller(_))
        ));
    }

    #[test]
    fn opening_a_missing_interface_is_an_error() {
        // This machine's kernel has no SocketCAN; on a bench PC `nonexistent0` is missing.
        assert!(SocketCanBus::open("nonexistent0").is_err());
    }
}
