//! The process data objects the gateway maps (CSP, one drive):
//!
//! | PDO | COB-ID | content | bytes |
//! |---|---|---|---|
//! | RPDO1 | 0x200+n | controlword 0x6040 (u16), target position 0x607A (i32) | 6 |
//! | TPDO1 | 0x180+n | statusword 0x6041 (u16), position actual 0x6064 (i32) | 6 |
//! | TPDO2 | 0x280+n | velocity actual 0x606C (i32), current actual 0x6078 (i16, ‰ of rated), torque actual 0x6077 (i16, ‰ of rated) | 8 |

use super::cob;
use crate::frame::Frame;

/// A mapping entry as written to 0x16xx / 0x1Axx: `index << 16 | sub << 8 | bits`.
pub const fn mapping_entry(index: u16, sub: u8, bits: u8) -> u32 {
    ((index as u32) << 16) | ((sub as u32) << 8) | bits as u32
}

pub const RPDO1_MAP: [u32; 2] = [mapping_entry(0x6040, 0, 16), mapping_entry(0x607A, 0, 32)];
pub const TPDO1_MAP: [u32; 2] = [mapping_entry(0x6041, 0, 16), mapping_entry(0x6064, 0, 32)];
pub const TPDO2_MAP: [u32; 3] = [
    mapping_entry(0x606C, 0, 32),
    mapping_entry(0x6078, 0, 16),
    mapping_entry(0x6077, 0, 16),
];

/// RPDO1: controlword + target position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Rpdo1 {
    pub controlword: u16,
    pub target: i32,
}

impl Rpdo1 {
    pub fn frame(&self, node: u8) -> Frame {
        let c = self.controlword.to_le_bytes();
        let t = self.target.to_le_bytes();
        Frame::std(
            cob::RPDO1 + u16::from(node),
            &[c[0], c[1], t[0], t[1], t[2], t[3]],
        )
    }
    pub fn parse(f: &Frame) -> Option<Rpdo1> {
        (f.len == 6).then(|| Rpdo1 {
            controlword: u16::from_le_bytes([f.data[0], f.data[1]]),
            target: i32::from_le_bytes([f.data[2], f.data[3], f.data[4], f.data[5]]),
        })
    }
}

/// TPDO1: statusword + position actual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tpdo1 {
    pub statusword: u16,
    pub position: i32,
}

impl Tpdo1 {
    pub fn frame(&self, node: u8) -> Frame {
        let s = self.statusword.to_le_bytes();
        let p = self.position.to_le_bytes();
        Frame::std(
            cob::TPDO1 + u16::from(node),
            &[s[0], s[1], p[0], p[1], p[2], p[3]],
        )
    }
    pub fn parse(f: &Frame) -> Option<Tpdo1> {
        (f.len == 6).then(|| Tpdo1 {
            statusword: u16::from_le_bytes([f.data[0], f.data[1]]),
            position: i32::from_le_bytes([f.data[2], f.data[3], f.data[4], f.data[5]]),
        })
    }
}

/// TPDO2: velocity, current and torque actual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Tpdo2 {
    /// 0x606C, velocity units (EPOS4 default: rpm of the motor shaft).
    pub velocity: i32,
    /// 0x6078, per mille of the motor rated current 0x6075.
    pub current_permille: i16,
    /// 0x6077, per mille of the motor rated torque 0x6076.
    pub torque_permille: i16,
}

impl Tpdo2 {
    pub fn frame(&self, node: u8) -> Frame {
        let v = self.velocity.to_le_bytes();
        let c = self.current_permille.to_le_bytes();
        let t = self.torque_permille.to_le_bytes();
        Frame::std(
            cob::TPDO2 + u16::from(node),
            &[v[0], v[1], v[2], v[3], c[0], c[1], t[0], t[1]],
        )
    }
    pub fn parse(f: &Frame) -> Option<Tpdo2> {
        let d = f.data;
        (f.len == 8).then(|| Tpdo2 {
            velocity: i32::from_le_bytes([d[0], d[1], d[2], d[3]]),
            current_permille: i16::from_le_bytes([d[4], d[5]]),
            torque_permille: i16::from_le_bytes([d[6], d[7]]),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_built_pdos() {
        assert_eq!(mapping_entry(0x607A, 0, 32), 0x607A_0020);
        assert_eq!(mapping_entry(0x6040, 0, 16), 0x6040_0010);
        // Research trace: `201 [6] 0f 00 <target LE>`; target 19000 = 0x4A38.
        let r = Rpdo1 {
            controlword: 0x000F,
            target: 19000,
        };
        assert_eq!(r.frame(1).to_string(), "201 [6] 0F 00 38 4A 00 00");
        assert_eq!(Rpdo1::parse(&r.frame(1)), Some(r));
        let t = Tpdo1 {
            statusword: 0x1237,
            position: -2,
        };
        assert_eq!(t.frame(1).to_string(), "181 [6] 37 12 FE FF FF FF");
        assert_eq!(Tpdo1::parse(&t.frame(1)), Some(t));
        let t2 = Tpdo2 {
            velocity: -100,
            current_permille: 500,
            torque_permille: -1,
        };
        assert_eq!(t2.frame(3).to_string(), "283 [8] 9C FF FF FF F4 01 FF FF");
        assert_eq!(Tpdo2::parse(&t2.frame(3)), Some(t2));
        assert_eq!(Tpdo1::parse(&Frame::new(0x181, &[1, 2]).unwrap()), None);
    }
}
