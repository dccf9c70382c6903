//! CiA 402 power drive state machine: statusword decoding and controlword commands (for the
//! master), and the device-side transitions (for the twin).

use serde::{Deserialize, Serialize};

/// Drive state (CiA 402 §6.2, Figure "state machine").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum State {
    NotReadyToSwitchOn,
    SwitchOnDisabled,
    ReadyToSwitchOn,
    SwitchedOn,
    OperationEnabled,
    QuickStopActive,
    FaultReactionActive,
    Fault,
}

impl State {
    /// Decode a statusword (masks of CiA 402 Table 30).
    pub fn from_statusword(sw: u16) -> Option<State> {
        Some(match (sw & 0x4F, sw & 0x6F) {
            (0x00, _) => State::NotReadyToSwitchOn,
            (0x40, _) => State::SwitchOnDisabled,
            (_, 0x21) => State::ReadyToSwitchOn,
            (_, 0x23) => State::SwitchedOn,
            (_, 0x27) => State::OperationEnabled,
            (_, 0x07) => State::QuickStopActive,
            (0x0F, _) => State::FaultReactionActive,
            (0x08, _) => State::Fault,
            _ => return None,
        })
    }

    /// Statusword bits 0..6 of this state (bit 4 "voltage enabled" set where the power
    /// stage is on).
    pub fn statusword_bits(self) -> u16 {
        match self {
            State::NotReadyToSwitchOn => 0x0000,
            State::SwitchOnDisabled => 0x0040,
            State::ReadyToSwitchOn => 0x0031,
            State::SwitchedOn => 0x0033,
            State::OperationEnabled => 0x0037,
            State::QuickStopActive => 0x0017,
            State::FaultReactionActive => 0x001F,
            State::Fault => 0x0008,
        }
    }

    /// Small integer for FMU outputs (the order above, 0..7).
    pub fn code(self) -> i32 {
        self as i32
    }

    pub fn name(self) -> &'static str {
        match self {
            State::NotReadyToSwitchOn => "not ready to switch on",
            State::SwitchOnDisabled => "switch on disabled",
            State::ReadyToSwitchOn => "ready to switch on",
            State::SwitchedOn => "switched on",
            State::OperationEnabled => "operation enabled",
            State::QuickStopActive => "quick stop active",
            State::FaultReactionActive => "fault reaction active",
            State::Fault => "fault",
        }
    }
}

/// Statusword bits beyond the state.
pub mod sw {
    pub const WARNING: u16 = 1 << 7;
    pub const REMOTE: u16 = 1 << 9;
    pub const INTERNAL_LIMIT: u16 = 1 << 11;
    /// CSP: the drive follows the target position.
    pub const FOLLOWS_COMMAND: u16 = 1 << 12;
    /// CSP: following error.
    pub const FOLLOWING_ERROR: u16 = 1 << 13;
}

/// Controlword commands (CiA 402 Table 28).
pub mod cw {
    pub const SHUTDOWN: u16 = 0x0006;
    pub const SWITCH_ON: u16 = 0x0007;
    pub const ENABLE_OPERATION: u16 = 0x000F;
    pub const DISABLE_VOLTAGE: u16 = 0x0000;
    /// Quick stop keeping "enable voltage" (bit 1) and clearing bit 2.
    pub const QUICK_STOP: u16 = 0x0002;
    pub const FAULT_RESET: u16 = 0x0080;
}

/// The controlword that moves a drive in `state` one transition towards Operation
/// Enabled. `None` where the master must act otherwise: in Fault a reset needs a rising
/// edge of bit 7 (the caller alternates [`cw::FAULT_RESET`] and 0), and a drive in Quick
/// Stop Active is brought back through Switch On Disabled.
pub fn command_towards_enabled(state: State) -> Option<u16> {
    match state {
        State::NotReadyToSwitchOn | State::FaultReactionActive | State::Fault => None,
        State::SwitchOnDisabled => Some(cw::SHUTDOWN),
        State::ReadyToSwitchOn => Some(cw::SWITCH_ON),
        State::SwitchedOn | State::OperationEnabled => Some(cw::ENABLE_OPERATION),
        State::QuickStopActive => Some(cw::DISABLE_VOLTAGE),
    }
}

/// Device side: the state after receiving controlword `cw` (previous controlword `prev`
/// for the fault-reset edge). `quick_stop_holds`: quick-stop option code 5..8 (stay in
/// Quick Stop Active, powered) rather than 1..4 (go to Switch On Disabled).
pub fn device_transition(state: State, prev: u16, cw: u16, quick_stop_holds: bool) -> State {
    let shutdown = cw & 0x87 == 0x06;
    let switch_on = cw & 0x8F == 0x07;
    let enable = cw & 0x8F == 0x0F;
    let disable_voltage = cw & 0x82 == 0x00;
    let quick_stop = cw & 0x86 == 0x02;
    let reset_edge = cw & 0x80 != 0 && prev & 0x80 == 0;
    match state {
        State::NotReadyToSwitchOn => State::SwitchOnDisabled,
        State::SwitchOnDisabled if shutdown => State::ReadyToSwitchOn,
        State::ReadyToSwitchOn if switch_on => State::SwitchedOn,
        State::ReadyToSwitchOn if enable => State::OperationEnabled,
        State::ReadyToSwitchOn | State::SwitchedOn if disable_voltage || quick_stop => {
            State::SwitchOnDisabled
        }
        State::SwitchedOn if shutdown => State::ReadyToSwitchOn,
        State::SwitchedOn if enable => State::OperationEnabled,
        State::OperationEnabled if quick_stop => {
            if quick_stop_holds {
                State::QuickStopActive
            } else {
                State::SwitchOnDisabled
            }
        }
        State::OperationEnabled if disable_voltage => State::SwitchOnDisabled,
        State::OperationEnabled if shutdown => State::ReadyToSwitchOn,
        State::OperationEnabled if switch_on => State::SwitchedOn,
        State::QuickStopActive if disable_voltage => State::SwitchOnDisabled,
        State::QuickStopActive if enable => State::OperationEnabled,
        State::FaultReactionActive => State::Fault,
        State::Fault if reset_edge => State::SwitchOnDisabled,
        s => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statusword_decoding() {
        // Values as python-canopen's BaseNode402 and EPOS4 traces show them.
        for (sw, s) in [
            (0x0250, State::SwitchOnDisabled),
            (0x0231, State::ReadyToSwitchOn),
            (0x0233, State::SwitchedOn),
            (0x1237, State::OperationEnabled),
            (0x0217, State::QuickStopActive),
            (0x021F, State::FaultReactionActive),
            (0x0218, State::Fault),
            (0x0000, State::NotReadyToSwitchOn),
        ] {
            assert_eq!(State::from_statusword(sw), Some(s), "{sw:#06x}");
        }
        for s in [
            State::SwitchOnDisabled,
            State::ReadyToSwitchOn,
            State::SwitchedOn,
            State::OperationEnabled,
            State::QuickStopActive,
            State::FaultReactionActive,
            State::Fault,
        ] {
            assert_eq!(
                State::from_statusword(s.statusword_bits() | sw::REMOTE),
                Some(s)
            );
        }
    }

    #[test]
    fn master_commands_walk_the_device_to_operation_enabled() {
        let mut s = State::SwitchOnDisabled;
        let mut prev = 0;
        let mut seen = vec![s];
        while s != State::OperationEnabled {
            let c = command_towards_enabled(s).unwrap();
            s = device_transition(s, prev, c, true);
            prev = c;
            seen.push(s);
        }
        assert_eq!(
            seen,
            [
                State::SwitchOnDisabled,
                State::ReadyToSwitchOn,
                State::SwitchedOn,
                State::OperationEnabled
            ]
        );
        assert_eq!(
            device_transition(s, 0x0F, cw::QUICK_STOP, true),
            State::QuickStopActive
        );
        assert_eq!(
            device_transition(s, 0x0F, 0x000B, false),
            State::SwitchOnDisabled
        );
        // Fault reset only on the rising edge.
        assert_eq!(
            device_transition(State::Fault, 0x80, 0x80, true),
            State::Fault
        );
        assert_eq!(
            device_transition(State::Fault, 0x00, 0x80, true),
            State::SwitchOnDisabled
        );
    }
}
