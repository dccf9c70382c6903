//! EMCY (0x080 + node): error code u16 LE, error register (0x1001) u8, five bytes
//! manufacturer-specific. Codes named after the EPOS4 firmware specification's error list
//! (see `shared/research/can-gateway.md` §1.7).

use super::cob;
use crate::frame::Frame;

/// A decoded emergency message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Emcy {
    pub node: u8,
    pub code: u16,
    pub register: u8,
    pub manufacturer: [u8; 5],
}

impl Emcy {
    pub fn frame(&self) -> Frame {
        let c = self.code.to_le_bytes();
        let m = self.manufacturer;
        Frame::std(
            cob::EMCY + u16::from(self.node),
            &[c[0], c[1], self.register, m[0], m[1], m[2], m[3], m[4]],
        )
    }
    /// `0x0000` ("error reset / no error") clears, any other code is a fault.
    pub fn is_error(&self) -> bool {
        self.code != 0
    }
    pub fn name(&self) -> &'static str {
        code_name(self.code)
    }
}

/// Decode an EMCY frame (not a SYNC: node id must be 1..=127, DLC 8).
pub fn parse(f: &Frame) -> Option<Emcy> {
    let (func, node) = super::split_cob(f)?;
    if func != cob::EMCY || node == 0 || f.len != 8 || f.remote {
        return None;
    }
    let d = f.data;
    Some(Emcy {
        node,
        code: u16::from_le_bytes([d[0], d[1]]),
        register: d[2],
        manufacturer: [d[3], d[4], d[5], d[6], d[7]],
    })
}

/// The EPOS4 name of an error code.
pub fn code_name(code: u16) -> &'static str {
    match code {
        0x0000 => "no error / error reset",
        0x1000 => "generic error",
        0x1080..=0x1083 => "generic initialisation error",
        0x1090 => "firmware incompatibility error",
        0x2310 => "overcurrent error",
        0x2320 => "power stage protection error",
        0x3210 => "overvoltage error",
        0x3220 => "undervoltage error",
        0x4210 => "thermal overload error",
        0x4380 => "thermal motor overload error",
        0x5113 => "logic supply voltage too low error",
        0x5280 => "hardware defect error",
        0x5281 => "hardware incompatibility error",
        0x5480..=0x5483 => "hardware error",
        0x6080 => "sign of life error",
        0x6081 => "extension 1 watchdog error",
        0x6180..=0x6190 => "internal software error",
        0x6320 => "software parameter error",
        0x6380 => "persistent parameter corrupt error",
        0x7320 => "position sensor error",
        0x7380 => "position sensor breach error",
        0x7381 => "position sensor resolution error",
        0x7382 => "position sensor index error",
        0x7388..=0x738A => "hall sensor error",
        0x738C => "SSI sensor error",
        0x7390 => "missing main sensor error",
        0x7391 => "missing commutation sensor error",
        0x7392 => "main sensor direction error",
        0x8110 => "CAN overrun error (object lost)",
        0x8111 => "CAN overrun error",
        0x8120 => "CAN passive mode error",
        0x8130 => "CAN heartbeat error",
        0x8150 => "CAN PDO COB-ID collision",
        0x81FD => "CAN bus turned off",
        0x81FE => "CAN Rx queue overflow",
        0x81FF => "CAN Tx queue overflow",
        0x8210 => "CAN PDO length error",
        0x8250 => "RPDO timeout",
        0x8611 => "following error",
        0x8A80 => "negative limit switch error",
        0x8A81 => "positive limit switch error",
        0x8A82 => "software position limit error",
        0x8A88 => "STO error",
        0xFF01 | 0xFF0B => "system overloaded error",
        0xFF02 => "watchdog error",
        0xFF10 => "controller gain error",
        0xFF12..=0xFF21 => "auto tuning error",
        _ => "unknown error code",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_built_following_error() {
        // Node 2, following error 0x8611, error register 0x21 (generic + device profile).
        let f = Frame::new(0x082, &[0x11, 0x86, 0x21, 0, 0, 0, 0, 0]).unwrap();
        let e = parse(&f).unwrap();
        assert_eq!((e.node, e.code, e.register), (2, 0x8611, 0x21));
        assert_eq!(e.name(), "following error");
        assert_eq!(e.frame(), f);
        assert!(parse(&super::super::sync_frame()).is_none());
        for (c, n) in [
            (0x8A82, "software position limit error"),
            (0x8130, "CAN heartbeat error"),
            (0x8250, "RPDO timeout"),
            (0x81FD, "CAN bus turned off"),
        ] {
            assert_eq!(code_name(c), n);
        }
    }
}
