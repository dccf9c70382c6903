//! A classic CAN 2.0 frame, the one type every transport and codec speaks.

use std::fmt;

/// Largest standard (11-bit) identifier.
pub const MAX_STANDARD_ID: u32 = 0x7FF;
/// Largest extended (29-bit) identifier.
pub const MAX_EXTENDED_ID: u32 = 0x1FFF_FFFF;

/// A classic CAN data or remote frame (at most 8 data bytes).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Frame {
    /// Identifier: 11 bit unless `extended`.
    pub id: u32,
    /// 29-bit identifier format.
    pub extended: bool,
    /// Remote transmission request (no data; `len` is the requested DLC).
    pub remote: bool,
    /// Data length code, 0..=8.
    pub len: u8,
    /// Payload; bytes past `len` are zero.
    pub data: [u8; 8],
}

/// Why a frame could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("CAN identifier 0x{id:X} does not fit {bits} bits")]
    IdTooLarge { id: u32, bits: u32 },
    #[error("CAN payload of {0} bytes is longer than 8 (CAN FD is not supported)")]
    TooLong(usize),
}

impl Frame {
    /// A standard-ID data frame.
    pub fn new(id: u32, payload: &[u8]) -> Result<Frame, FrameError> {
        if id > MAX_STANDARD_ID {
            return Err(FrameError::IdTooLarge { id, bits: 11 });
        }
        Self::build(id, false, payload)
    }

    /// An extended-ID data frame.
    pub fn new_extended(id: u32, payload: &[u8]) -> Result<Frame, FrameError> {
        if id > MAX_EXTENDED_ID {
            return Err(FrameError::IdTooLarge { id, bits: 29 });
        }
        Self::build(id, true, payload)
    }

    fn build(id: u32, extended: bool, payload: &[u8]) -> Result<Frame, FrameError> {
        if payload.len() > 8 {
            return Err(FrameError::TooLong(payload.len()));
        }
        let mut data = [0u8; 8];
        data[..payload.len()].copy_from_slice(payload);
        Ok(Frame {
            id,
            extended,
            remote: false,
            len: payload.len() as u8,
            data,
        })
    }

    /// Standard-ID frame from a codec that knows its id and length are valid.
    pub(crate) fn std(id: u16, payload: &[u8]) -> Frame {
        debug_assert!(u32::from(id) <= MAX_STANDARD_ID && payload.len() <= 8);
        let mut data = [0u8; 8];
        data[..payload.len()].copy_from_slice(payload);
        Frame {
            id: u32::from(id),
            extended: false,
            remote: false,
            len: payload.len() as u8,
            data,
        }
    }

    /// The payload bytes.
    pub fn payload(&self) -> &[u8] {
        &self.data[..usize::from(self.len.min(8))]
    }
}

impl fmt::Debug for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// candump style: `601 [8] 40 00 10 00 00 00 00 00`.
impl fmt::Display for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.extended {
            write!(f, "{:08X}", self.id)?;
        } else {
            write!(f, "{:03X}", self.id)?;
        }
        write!(f, " [{}]", self.len)?;
        if self.remote {
            return write!(f, " remote");
        }
        for b in self.payload() {
            write!(f, " {b:02X}")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_and_display() {
        assert!(Frame::new(0x800, &[]).is_err());
        assert!(Frame::new(0x7FF, &[0; 9]).is_err());
        assert!(Frame::new_extended(0x2000_0000, &[]).is_err());
        let f = Frame::new(0x601, &[0x40, 0x00, 0x10, 0, 0, 0, 0, 0]).unwrap();
        assert_eq!(f.to_string(), "601 [8] 40 00 10 00 00 00 00 00");
        assert_eq!(f.payload().len(), 8);
        let e = Frame::new_extended(0x182, &[1]).unwrap();
        assert_eq!(e.to_string(), "00000182 [1] 01");
    }
}
