//! The `export_fmu!` macro: the only place `extern "C"` symbols are written. Each symbol is
//! a one-line forward into the generic implementation in [`crate::fmi2`] / [`crate::fmi3`].

/// Export every FMI 2.0 and FMI 3.0 function for `$model` from the calling cdylib, plus
/// `exocosim_model_description(version)` (2, 3, or 0 for documentation/index.html) for the
/// packaging step.
///
/// One binary serves both standards: FMI 2.0 and FMI 3.0 symbol names do not collide, and
/// packaging puts the same library under `binaries/linux64/` and `binaries/x86_64-linux/`.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        #[allow(non_snake_case, unused_imports, clippy::missing_safety_doc)]
        mod __fmi_exports {
            use super::*;
            use std::ffi::{c_char, c_int, c_void};
            use $crate::fmi2 as f2;
            use $crate::fmi3 as f3;
            type M = $model;

            // --------------------------------------------------- packaging (not FMI)
            /// modelDescription.xml (2 or 3 for the FMI version) for `cargo xtask fmus`,
            /// so the packaged XML always comes from the binary it describes. NULL (and a
            /// message on stderr) if the variable table is inconsistent.
            #[unsafe(no_mangle)]
            pub extern "C" fn exocosim_model_description(version: c_int) -> *const c_char {
                static TEXT: std::sync::OnceLock<[Option<std::ffi::CString>; 3]> =
                    std::sync::OnceLock::new();
                let texts = TEXT.get_or_init(|| {
                    let make = |v| match $crate::xml::model_description::<M>(v) {
                        Ok(s) => std::ffi::CString::new(s).ok(),
                        Err(e) => {
                            eprintln!("{e}");
                            None
                        }
                    };
                    [
                        make($crate::xml::FmiVersion::Fmi2),
                        make($crate::xml::FmiVersion::Fmi3),
                        std::ffi::CString::new($crate::xml::documentation_html::<M>()).ok(),
                    ]
                });
                let i = match version {
                    2 => 0,
                    3 => 1,
                    0 => 2,
                    _ => return std::ptr::null(),
                };
                texts[i].as_ref().map_or(std::ptr::null(), |s| s.as_ptr())
            }

            // ------------------------------------------------------------------ FMI 2.0
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                f2::get_types_platform()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                f2::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: *mut c_void,
                on: c_int,
                n: usize,
                cats: *const *const c_char,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: *const c_char,
                ty: c_int,
                guid: *const c_char,
                res: *const c_char,
                f: *const f2::Fmi2CallbackFunctions,
                visible: c_int,
                logging: c_int,
            ) -> *mut c_void {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::instantiate::<M>(name, ty, guid, res, f, visible, logging) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: *mut c_void,
                tol_def: c_int,
                tol: f64,
                start: f64,
                stop_def: c_int,
                stop: f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::setup_experiment::<M>(c, tol_def, tol, start, stop_def, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::enter_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut *const c_char,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::set_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::set_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::set_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const *const c_char,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::set_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, s: *mut *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, s: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: *mut c_void,
                s: *mut *mut c_void,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: *mut c_void,
                s: *mut c_void,
                size: *mut usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: *mut c_void,
                s: *mut c_void,
                b: *mut c_char,
                size: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::serialize_fmu_state::<M>(c, s, b, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: *mut c_void,
                b: *const c_char,
                size: usize,
                s: *mut *mut c_void,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::deserialize_fmu_state::<M>(c, b, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: *mut c_void,
                u: *const u32,
                nu: usize,
                k: *const u32,
                nk: usize,
                dk: *const f64,
                du: *mut f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_directional_derivative::<M>(c, u, nu, k, nk, dk, du) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                o: *const c_int,
                v: *const f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::set_real_input_derivatives::<M>(c, vr, n, o, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: *mut c_void,
                vr: *const u32,
                n: usize,
                o: *const c_int,
                v: *mut f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_real_output_derivatives::<M>(c, vr, n, o, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: *mut c_void,
                t: f64,
                h: f64,
                no_prior: c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::do_step::<M>(c, t, h, no_prior) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::cancel_step::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_real_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_integer_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_boolean_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: *mut c_void,
                k: c_int,
                v: *mut *const c_char,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f2::get_string_status::<M>(c, k, v) }
            }

            // ------------------------------------------------------------------ FMI 3.0
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi3GetVersion() -> *const c_char {
                f3::get_version()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetDebugLogging(
                i: *mut c_void,
                on: bool,
                n: usize,
                cats: *const *const c_char,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::set_debug_logging::<M>(i, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateModelExchange(
                _name: *const c_char,
                _token: *const c_char,
                _res: *const c_char,
                _visible: bool,
                _logging: bool,
                env: *mut c_void,
                log: Option<$crate::instance::Fmi3LogMessage>,
            ) -> *mut c_void {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::instantiate_unsupported::<M>("fmi3InstantiateModelExchange", log, env)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
                name: *const c_char,
                token: *const c_char,
                res: *const c_char,
                visible: bool,
                logging: bool,
                event_mode: bool,
                early_return: bool,
                req: *const u32,
                nreq: usize,
                env: *mut c_void,
                log: Option<$crate::instance::Fmi3LogMessage>,
                update: *mut c_void,
            ) -> *mut c_void {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::instantiate_co_simulation::<M>(
                        name,
                        token,
                        res,
                        visible,
                        logging,
                        event_mode,
                        early_return,
                        req,
                        nreq,
                        env,
                        log,
                        update,
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
                _name: *const c_char,
                _token: *const c_char,
                _res: *const c_char,
                _visible: bool,
                _logging: bool,
                env: *mut c_void,
                log: Option<$crate::instance::Fmi3LogMessage>,
                _clock_update: *mut c_void,
                _lock: *mut c_void,
                _unlock: *mut c_void,
            ) -> *mut c_void {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::instantiate_unsupported::<M>("fmi3InstantiateScheduledExecution", log, env)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeInstance(i: *mut c_void) {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::free_instance::<M>(i) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterInitializationMode(
                i: *mut c_void,
                tol_def: bool,
                tol: f64,
                start: f64,
                stop_def: bool,
                stop: f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::enter_initialization_mode::<M>(i, tol_def, tol, start, stop_def, stop)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitInitializationMode(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::exit_initialization_mode::<M>(i) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterEventMode(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3EnterEventMode",
                        "this FMU has no Event Mode (hasEventMode=\"false\")",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Terminate(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::terminate::<M>(i) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3Reset(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::reset::<M>(i) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat32(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut f32,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetFloat32", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFloat64(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut f64,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_float64::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt8(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut i8,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetInt8", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt8(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut u8,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetUInt8", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt16(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut i16,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetInt16", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt16(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut u16,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetUInt16", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt32(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut i32,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_int32::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt32(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut u32,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetUInt32", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetInt64(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut i64,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_int64::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetUInt64(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut u64,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetUInt64", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBoolean(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut bool,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_boolean::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetString(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *mut *const c_char,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_string::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetBinary(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _sizes: *mut usize,
                _v: *mut *const u8,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetBinary", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetClock(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *mut bool,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3GetClock", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat32(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const f32,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetFloat32", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFloat64(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const f64,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::set_float64::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt8(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const i8,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetInt8", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt8(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const u8,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetUInt8", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt16(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const i16,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetInt16", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt16(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const u16,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetUInt16", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt32(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const i32,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::set_int32::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt32(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const u32,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetUInt32", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetInt64(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const i64,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::set_int64::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetUInt64(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const u64,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetUInt64", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBoolean(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const bool,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::set_boolean::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetString(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                v: *const *const c_char,
                nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::set_string::<M>(i, vr, n, v, nv) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetBinary(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _sizes: *const usize,
                _v: *const *const u8,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetBinary", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetClock(
                i: *mut c_void,
                vr: *const u32,
                n: usize,
                _v: *const bool,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::access_absent_type::<M>(i, "fmi3SetClock", vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
                i: *mut c_void,
                vr: u32,
                n: *mut usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_number_of_variable_dependencies::<M>(i, vr, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetVariableDependencies(
                i: *mut c_void,
                dep: u32,
                ed: *mut usize,
                ind: *mut u32,
                ei: *mut usize,
                kinds: *mut c_int,
                n: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_variable_dependencies::<M>(i, dep, ed, ind, ei, kinds, n) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetFMUState(i: *mut c_void, s: *mut *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::get_fmu_state::<M>(i, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetFMUState(i: *mut c_void, s: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::set_fmu_state::<M>(i, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3FreeFMUState(
                i: *mut c_void,
                s: *mut *mut c_void,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::free_fmu_state::<M>(i, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
                i: *mut c_void,
                s: *mut c_void,
                size: *mut usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::serialized_fmu_state_size::<M>(i, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SerializeFMUState(
                i: *mut c_void,
                s: *mut c_void,
                b: *mut u8,
                size: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::serialize_fmu_state::<M>(i, s, b, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DeserializeFMUState(
                i: *mut c_void,
                b: *const u8,
                size: usize,
                s: *mut *mut c_void,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::deserialize_fmu_state::<M>(i, b, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
                i: *mut c_void,
                _u: *const u32,
                _nu: usize,
                _k: *const u32,
                _nk: usize,
                _seed: *const f64,
                _ns: usize,
                _sens: *mut f64,
                _nsens: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetDirectionalDerivative",
                        "providesDirectionalDerivatives is false for this FMU",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetAdjointDerivative(
                i: *mut c_void,
                _u: *const u32,
                _nu: usize,
                _k: *const u32,
                _nk: usize,
                _seed: *const f64,
                _ns: usize,
                _sens: *mut f64,
                _nsens: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetAdjointDerivative",
                        "providesAdjointDerivatives is false for this FMU",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterConfigurationMode(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3EnterConfigurationMode",
                        "this FMU has no structural parameters",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ExitConfigurationMode(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3ExitConfigurationMode",
                        "this FMU has no structural parameters",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalDecimal(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _iv: *mut f64,
                _q: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(i, "fmi3GetIntervalDecimal", "this FMU has no clocks")
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetIntervalFraction(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _c: *mut u64,
                _r: *mut u64,
                _q: *mut c_int,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(i, "fmi3GetIntervalFraction", "this FMU has no clocks")
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftDecimal(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _s: *mut f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::unsupported::<M>(i, "fmi3GetShiftDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetShiftFraction(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _c: *mut u64,
                _r: *mut u64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::unsupported::<M>(i, "fmi3GetShiftFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalDecimal(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _iv: *const f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(i, "fmi3SetIntervalDecimal", "this FMU has no clocks")
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetIntervalFraction(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _c: *const u64,
                _r: *const u64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(i, "fmi3SetIntervalFraction", "this FMU has no clocks")
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftDecimal(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _s: *const f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::unsupported::<M>(i, "fmi3SetShiftDecimal", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetShiftFraction(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _c: *const u64,
                _r: *const u64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::unsupported::<M>(i, "fmi3SetShiftFraction", "this FMU has no clocks") }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3EvaluateDiscreteStates",
                        "this FMU has no Event Mode",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
                i: *mut c_void,
                _a: *mut bool,
                _b: *mut bool,
                _c: *mut bool,
                _d: *mut bool,
                _e: *mut bool,
                _t: *mut f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3UpdateDiscreteStates",
                        "this FMU has no Event Mode",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3EnterContinuousTimeMode",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
                i: *mut c_void,
                _no_prior: bool,
                _ev: *mut bool,
                _term: *mut bool,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3CompletedIntegratorStep",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetTime(i: *mut c_void, _t: f64) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3SetTime",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3SetContinuousStates(
                i: *mut c_void,
                _x: *const f64,
                _n: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3SetContinuousStates",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
                i: *mut c_void,
                _dx: *mut f64,
                _n: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetContinuousStateDerivatives",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetEventIndicators(
                i: *mut c_void,
                _z: *mut f64,
                _n: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetEventIndicators",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetContinuousStates(
                i: *mut c_void,
                _x: *mut f64,
                _n: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetContinuousStates",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
                i: *mut c_void,
                _x: *mut f64,
                _n: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetNominalsOfContinuousStates",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(
                i: *mut c_void,
                _n: *mut usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetNumberOfEventIndicators",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(
                i: *mut c_void,
                _n: *mut usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetNumberOfContinuousStates",
                        "this FMU has no Model Exchange interface",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3EnterStepMode(i: *mut c_void) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::enter_step_mode::<M>(i) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3GetOutputDerivatives(
                i: *mut c_void,
                _vr: *const u32,
                _n: usize,
                _o: *const i32,
                _v: *mut f64,
                _nv: usize,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3GetOutputDerivatives",
                        "maxOutputDerivativeOrder is 0 for this FMU",
                    )
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3DoStep(
                i: *mut c_void,
                t: f64,
                h: f64,
                no_prior: bool,
                ev: *mut bool,
                term: *mut bool,
                early: *mut bool,
                last: *mut f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe { f3::do_step::<M>(i, t, h, no_prior, ev, term, early, last) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi3ActivateModelPartition(
                i: *mut c_void,
                _clock: u32,
                _t: f64,
            ) -> c_int {
                // SAFETY: the host's arguments, forwarded unchanged under the same FMI contract.
                unsafe {
                    f3::unsupported::<M>(
                        i,
                        "fmi3ActivateModelPartition",
                        "this FMU has no Scheduled Execution interface",
                    )
                }
            }
        }
    };
}

/// Tests that the checked-in `modelDescriptions/fmi{2,3}/<Model>.xml` match the variable
/// table, both as text and variable by variable (so a missing or extra variable on either
/// side is named). `EXOCOSIM_BLESS=1 cargo test` rewrites the files from the table.
#[macro_export]
macro_rules! model_description_tests {
    ($model:ty) => {
        #[cfg(test)]
        mod model_description_tests {
            use super::*;
            fn check(version: $crate::xml::FmiVersion, dir: &str) {
                let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../../modelDescriptions")
                    .join(dir)
                    .join(format!(
                        "{}.xml",
                        <$model as $crate::FmuModel>::MODEL_IDENTIFIER
                    ));
                let generated =
                    $crate::xml::model_description::<$model>(version).expect("variable table");
                if std::env::var_os("EXOCOSIM_BLESS").is_some() {
                    std::fs::write(&path, &generated).expect("write modelDescription");
                }
                let checked_in = std::fs::read_to_string(&path).unwrap_or_else(|e| {
                    panic!(
                        "{}: {e} (run EXOCOSIM_BLESS=1 cargo test to create it)",
                        path.display()
                    )
                });
                let problems = $crate::xml::compare_with_table::<$model>(&checked_in, version);
                assert!(
                    problems.is_empty(),
                    "{} disagrees with the variable table:
{}",
                    path.display(),
                    problems.join(
                        "
"
                    )
                );
                assert!(
                    checked_in == generated,
                    "{} is out of date (run EXOCOSIM_BLESS=1 cargo test)",
                    path.display()
                );
            }
            #[test]
            fn fmi2_model_description_matches_the_variable_table() {
                check($crate::xml::FmiVersion::Fmi2, "fmi2");
            }
            #[test]
            fn fmi3_model_description_matches_the_variable_table() {
                check($crate::xml::FmiVersion::Fmi3, "fmi3");
            }
        }
    };
}

/// Parameters that follow "preset, then overrides": declares `OVERRIDABLE_FIELDS` (field
/// accessors of the physics parameter struct, by index) and `OVERRIDABLE_VARIABLES` (one
/// Float64 parameter each, named after the field). The model keeps the resolved struct in
/// a field `params` and implements `set_override(index, value)`, typically storing the
/// value and re-resolving with [`crate::apply_overrides`].
#[macro_export]
macro_rules! overridable_parameters {
    (model: $model:ty, params: $params:ty; $( $i:literal => $field:ident, $vr:literal, $unit:literal, $desc:literal; )*) => {
        const OVERRIDABLE_FIELDS: &[fn(&mut $params) -> &mut f64] = &[$( |p| &mut p.$field ),*];
        const OVERRIDABLE_VARIABLES: &[$crate::Variable<$model>] = &[$(
            $crate::Variable::float64(stringify!($field), $vr, |m: &$model| m.params.$field)
                .set_f64(|m, v| m.set_override($i, v))
                .parameter()
                .unit($unit)
                .describe($desc),
        )*];
    };
}
