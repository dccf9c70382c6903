//! # fmu-export
//!
//! The FMI 2.0 and FMI 3.0 Co-Simulation plumbing shared by every exocosim FMU, written once
//! (in the spirit of the Reference FMUs' split between a model's physics and the FMI glue).
//!
//! A model crate implements [`FmuModel`]: a `Clone + serde` struct, a `static` variable table
//! whose accessors are plain functions, `validate`, `update_outputs` and `do_step`. It then
//! invokes [`export_fmu!`] once, which emits every `extern "C"` symbol of both standards as
//! thin forwards into this crate. This crate owns:
//!
//! - the state machine of each standard (a call in the wrong state returns Error and logs
//!   which states allow it);
//! - `catch_unwind` around every entry point, so no panic crosses the FFI boundary;
//! - handle validation: NULL, freed (a second `FreeInstance`) and foreign pointers are
//!   refused without touching freed memory;
//! - logging through the host callback with the declared categories and `SetDebugLogging`;
//! - the state machine as one table of allowed states per call (`states.rs`), checked in
//!   one place;
//! - value checks: NaN/inf on any Float64, declared ranges on inputs at set time and on
//!   parameters at `ExitInitializationMode`, then the model's own `validate`; after every
//!   step, every Float64 output must be finite (else Error naming the first that is not);
//! - a cheap hot path for what a master calls on every instance every step (`SetFloat64`
//!   of the inputs, `DoStep`, `GetFloat64` of the outputs): a per-value-reference table
//!   resolved at instantiation makes a set of an in-range input one interval test and the
//!   setter, and a get the getter alone; anything else takes the full checks above;
//! - FMU state get/set/free and serialization, written once for both standards
//!   (`fmu_state.rs`): a serialized state carries a build tag (a state from another build is
//!   rejected, not misread) and a CRC-32 (a corrupted one is rejected), and a deserialized
//!   state passes every check `ExitInitializationMode` makes before it can be restored;
//! - modelDescription.xml and documentation generation ([`xml`]).
//!
//! Error policy: every call that returns Error puts the instance in the Error state (both
//! standards say the simulation must not go on after Error); from there only getters (for
//! debugging), FMU-state calls, `Reset` and `FreeInstance` are accepted.

// Every unsafe operation (all of them are at the FFI boundary) sits in its own block with a
// `// SAFETY:` comment saying why the host's pointer satisfies the operation's contract.
#![deny(
    clippy::undocumented_unsafe_blocks,
    clippy::multiple_unsafe_ops_per_block
)]

mod access;
#[cfg(feature = "testing")]
pub mod by_name;
mod export;
mod ffi;
pub mod fmi2;
pub mod fmi3;
mod fmu_state;
mod guard;
#[cfg(feature = "testing")]
pub mod host;
pub mod instance;
pub mod model;
#[cfg(feature = "testing")]
pub mod reference;
mod states;
pub mod variables;
pub mod xml;

/// The FMI vocabulary shared with the master's importer.
pub use fmi_schema;
pub use instance::{Status, TIME_VR};
pub use model::{
    Context, DefaultExperiment, FmuModel, LogCategory, ModelError, ParamError, StepResult,
};
pub use variables::{
    Access, Causality, EnumItems, EnumType, Initial, VarType, Variability, Variable,
};

/// Write every `Some` override into `params` through the matching field accessor.
pub fn apply_overrides<P>(
    params: &mut P,
    fields: &[fn(&mut P) -> &mut f64],
    overrides: &[Option<f64>],
) {
    for (field, value) in fields.iter().zip(overrides) {
        if let Some(v) = value {
            *field(params) = *v;
        }
    }
}

/// The file a path-valued parameter names: an absolute path as given, a relative one inside
/// the FMU's `resources/` folder. The error names the parameter.
pub fn resource_file(
    parameter: &str,
    file: &str,
    resources: Option<&std::path::Path>,
) -> Result<std::path::PathBuf, String> {
    let p = std::path::Path::new(file);
    if p.is_absolute() {
        return Ok(p.to_owned());
    }
    match resources {
        Some(dir) => Ok(dir.join(p)),
        None => Err(format!(
            "{parameter} `{file}` is relative but the host gave no resources directory; use an absolute path"
        )),
    }
}
