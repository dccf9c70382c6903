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
//! - value checks: NaN/inf on any Float64, declared ranges on inputs at set time and on
//!   parameters at `ExitInitializationMode`, then the model's own `validate`;
//! - FMU state get/set/free and serialization with a build tag, so a state from another
//!   build is rejected, not misread;
//! - modelDescription.xml and documentation generation ([`xml`]).
//!
//! Error policy: every call that returns Error puts the instance in the Error state (both
//! standards say the simulation must not go on after Error); from there only getters (for
//! debugging), FMU-state calls, `Reset` and `FreeInstance` are accepted.

mod export;
pub mod fmi2;
pub mod fmi3;
mod guard;
pub mod instance;
pub mod model;
pub mod reference;
pub mod variables;
pub mod xml;

pub use instance::{Status, TIME_VR};
pub use model::{
    Context, DefaultExperiment, FmuModel, LogCategory, ModelError, ParamError, StepResult,
};
pub use variables::{Access, Causality, EnumType, Initial, VarType, Variability, Variable};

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
