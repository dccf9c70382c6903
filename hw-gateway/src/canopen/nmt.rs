//! NMT commands (COB-ID 0x000) and the heartbeat / boot-up protocol (0x700 + node).

use super::cob;
use crate::frame::Frame;

/// NMT command specifiers (CiA 301 §7.2.8.3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NmtCommand {
    Start = 0x01,
    Stop = 0x02,
    EnterPreOperational = 0x80,
    ResetNode = 0x81,
    ResetCommunication = 0x82,
}

impl NmtCommand {
    pub fn from_byte(b: u8) -> Option<NmtCommand> {
        Some(match b {
            0x01 => NmtCommand::Start,
            0x02 => NmtCommand::Stop,
            0x80 => NmtCommand::EnterPreOperational,
            0x81 => NmtCommand::ResetNode,
            0x82 => NmtCommand::ResetCommunication,
            _ => return None,
        })
    }
}

/// `000 [2] cmd node` (node 0 = all nodes).
pub fn command_frame(cmd: NmtCommand, node: u8) -> Frame {
    Frame::std(cob::NMT, &[cmd as u8, node])
}

/// Decode an NMT command frame into (command, addressed node).
pub fn parse_command(f: &Frame) -> Option<(NmtCommand, u8)> {
    if f.extended || f.id != u32::from(cob::NMT) || f.len != 2 {
        return None;
    }
    Some((NmtCommand::from_byte(f.data[0])?, f.data[1]))
}

/// NMT state as carried in a heartbeat (CiA 301 §7.2.8.3.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum NmtState {
    /// The boot-up message (byte 0x00).
    BootUp,
    Stopped,
    Operational,
    PreOperational,
}

impl NmtState {
    pub fn byte(self) -> u8 {
        match self {
            NmtState::BootUp => 0x00,
            NmtState::Stopped => 0x04,
            NmtState::Operational => 0x05,
            NmtState::PreOperational => 0x7F,
        }
    }
    pub fn from_byte(b: u8) -> Option<NmtState> {
        // Bit 7 is the node-guarding toggle; heartbeats have it clear.
        Some(match b & 0x7F {
            0x00 => NmtState::BootUp,
            0x04 => NmtState::Stopped,
            0x05 => NmtState::Operational,
            0x7F => NmtState::PreOperational,
            _ => return None,
        })
    }
}

/// `7nn [1] state`.
pub fn heartbeat_frame(node: u8, state: NmtState) -> Frame {
    Frame::std(cob::HEARTBEAT + u16::from(node), &[state.byte()])
}

/// Decode a heartbeat / boot-up into (node, state).
pub fn parse_heartbeat(f: &Frame) -> Option<(u8, NmtState)> {
    let (func, node) = super::split_cob(f)?;
    if func != cob::HEARTBEAT || node == 0 || f.len != 1 || f.remote {
        return None;
    }
    Some((node, NmtState::from_byte(f.data[0])?))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Frames as CiA 301 shows them and as captured on the research bus.
    #[test]
    fn hand_built_frames() {
        assert_eq!(
            command_frame(NmtCommand::Start, 1).to_string(),
            "000 [2] 01 01"
        );
        assert_eq!(
            command_frame(NmtCommand::ResetCommunication, 0).to_string(),
            "000 [2] 82 00"
        );
        let f = Frame::new(0x000, &[0x80, 0x05]).unwrap();
        assert_eq!(
            parse_command(&f),
            Some((NmtCommand::EnterPreOperational, 5))
        );
        assert_eq!(
            parse_command(&Frame::new(0x000, &[0x99, 0x05]).unwrap()),
            None
        );
        assert_eq!(
            heartbeat_frame(1, NmtState::PreOperational).to_string(),
            "701 [1] 7F"
        );
        let hb = Frame::new(0x701, &[0x05]).unwrap();
        assert_eq!(parse_heartbeat(&hb), Some((1, NmtState::Operational)));
        let boot = Frame::new(0x77F, &[0x00]).unwrap();
        assert_eq!(parse_heartbeat(&boot), Some((127, NmtState::BootUp)));
        assert_eq!(parse_heartbeat(&Frame::new(0x701, &[0x33]).unwrap()), None);
        assert_eq!(parse_heartbeat(&Frame::new(0x181, &[0x05]).unwrap()), None);
    }
}
