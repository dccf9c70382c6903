//! Which FMI call is legal in which state: one table for both standards (in the spirit of
//! the Reference FMUs' `MASK_…` table), checked in one place, [`Instance::require`]. Compare
//! it with FMI 2.0 §4.2.4 (Co-Simulation state machine) and FMI 3.0 §4.1.2 on one screen.
//!
//! FMI 2.0's `stepComplete` and FMI 3.0's Step Mode are [`Mode::StepMode`]; FMI 2.0's
//! `stepFailed` is [`Mode::StepFailed`]. This FMU never enters FMI 3.0's Event Mode,
//! Configuration Mode or Reconfiguration Mode (their calls are refused as unsupported
//! before the table is consulted), and it steps synchronously, so FMI 2.0's
//! `stepInProgress`/`stepCanceled` do not occur.
//!
//! [`Instance::require`]: crate::instance::Instance::require

use crate::instance::Mode;

/// A group of FMI functions that share their allowed states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Call {
    /// `fmi2SetupExperiment`.
    SetupExperiment,
    /// `fmi2EnterInitializationMode`, `fmi3EnterInitializationMode`.
    EnterInitializationMode,
    /// `fmi{2,3}ExitInitializationMode`.
    ExitInitializationMode,
    /// `fmi{2,3}DoStep`.
    DoStep,
    /// `fmi{2,3}Terminate`.
    Terminate,
    /// `fmi{2,3}Reset`.
    Reset,
    /// Every getter (`fmi2GetReal` … `fmi3GetString`). Allowed in Error "for debugging".
    GetVariable,
    /// Every setter; which *variable* may be set in which state is decided per variable
    /// by its causality and variability (`Instance::set_value`).
    SetVariable,
    /// `Get/Set/FreeFMUState`, `SerializedFMUStateSize`, `(De)SerializeFMUState`.
    FmuState,
    /// `fmi{2,3}SetDebugLogging`.
    SetDebugLogging,
    /// `fmi2Get*Status`.
    GetStatus,
}

use Mode::{Error, InitializationMode as Init, Instantiated, StepFailed, StepMode, Terminated};

/// The table. Anything not listed for a call returns Error and puts the instance in the
/// Error state, with a message naming the states that would have been legal.
pub(crate) const fn allowed_modes(call: Call) -> &'static [Mode] {
    match call {
        Call::SetupExperiment => &[Instantiated],
        Call::EnterInitializationMode => &[Instantiated],
        Call::ExitInitializationMode => &[Init],
        Call::DoStep => &[StepMode],
        Call::Terminate => &[Init, StepMode, StepFailed],
        Call::Reset => &[Instantiated, Init, StepMode, StepFailed, Terminated, Error],
        Call::GetVariable => &[Init, StepMode, StepFailed, Terminated, Error],
        Call::SetVariable => &[Instantiated, Init, StepMode],
        Call::FmuState => &[Instantiated, Init, StepMode, StepFailed, Terminated, Error],
        Call::SetDebugLogging => &[Instantiated, Init, StepMode, StepFailed, Terminated, Error],
        Call::GetStatus => &[Instantiated, Init, StepMode, StepFailed, Terminated, Error],
    }
}

/// [`allowed_modes`] as a bit set ([`Mode::bit`]): what [`Instance::require`] tests, one
/// AND instead of a scan, computed at compile time from the same table.
///
/// [`Instance::require`]: crate::instance::Instance::require
#[inline]
pub(crate) const fn allowed_mask(call: Call) -> u8 {
    let modes = allowed_modes(call);
    let mut mask = 0;
    let mut i = 0;
    while i < modes.len() {
        mask |= modes[i].bit();
        i += 1;
    }
    mask
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL_CALLS: [Call; 11] = [
        Call::SetupExperiment,
        Call::EnterInitializationMode,
        Call::ExitInitializationMode,
        Call::DoStep,
        Call::Terminate,
        Call::Reset,
        Call::GetVariable,
        Call::SetVariable,
        Call::FmuState,
        Call::SetDebugLogging,
        Call::GetStatus,
    ];

    #[test]
    fn error_state_allows_only_getters_state_calls_reset_and_logging() {
        let in_error: Vec<_> = ALL_CALLS
            .into_iter()
            .filter(|c| allowed_modes(*c).contains(&Error))
            .collect();
        assert_eq!(
            in_error,
            [
                Call::Reset,
                Call::GetVariable,
                Call::FmuState,
                Call::SetDebugLogging,
                Call::GetStatus
            ]
        );
        assert_eq!(allowed_modes(Call::DoStep), &[StepMode]);
    }

    #[test]
    fn the_mask_holds_exactly_the_tables_modes() {
        let modes = [Instantiated, Init, StepMode, StepFailed, Terminated, Error];
        for call in ALL_CALLS {
            for m in modes {
                assert_eq!(
                    allowed_mask(call) & m.bit() != 0,
                    allowed_modes(call).contains(&m),
                    "{call:?} in {m:?}"
                );
            }
        }
    }
}
