//! CiA 301 / CiA 402 as pure functions on frames (sans-I/O): the master, the twin and the
//! tests all speak through these, and none of them touches a socket.

pub mod cia402;
pub mod emcy;
pub mod nmt;
pub mod pdo;
pub mod sdo;

use crate::frame::Frame;

/// Function codes of the predefined connection set (COB-ID = function + node id).
pub mod cob {
    pub const NMT: u16 = 0x000;
    pub const SYNC: u16 = 0x080;
    pub const EMCY: u16 = 0x080;
    pub const TPDO1: u16 = 0x180;
    pub const RPDO1: u16 = 0x200;
    pub const TPDO2: u16 = 0x280;
    pub const RPDO2: u16 = 0x300;
    pub const TPDO3: u16 = 0x380;
    pub const TPDO4: u16 = 0x480;
    pub const SDO_TX: u16 = 0x580;
    pub const SDO_RX: u16 = 0x600;
    pub const HEARTBEAT: u16 = 0x700;
}

/// The SYNC object: COB-ID 0x080, no data (the counter of 0x1019 is not used).
pub fn sync_frame() -> Frame {
    Frame::std(cob::SYNC, &[])
}

/// Whether `f` is a SYNC.
pub fn is_sync(f: &Frame) -> bool {
    !f.extended && f.id == u32::from(cob::SYNC) && f.len <= 1
}

/// Valid CANopen node id (1..=127).
pub fn valid_node(node: u8) -> bool {
    (1..=127).contains(&node)
}

/// Split a standard COB-ID into (function code, node id).
pub fn split_cob(f: &Frame) -> Option<(u16, u8)> {
    if f.extended || f.id > 0x7FF {
        return None;
    }
    let id = f.id as u16;
    Some((id & 0x780, (id & 0x7F) as u8))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sync_and_cob_split() {
        assert_eq!(sync_frame().to_string(), "080 [0]");
        assert!(is_sync(&sync_frame()));
        let f = Frame::new(0x583, &[0; 8]).unwrap();
        assert_eq!(split_cob(&f), Some((cob::SDO_TX, 3)));
        assert!(!is_sync(&Frame::new(0x081, &[]).unwrap()));
    }
}
