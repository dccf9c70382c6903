//! Minimal in-process FMI 2.0 and FMI 3.0 hosts for the model crates' benches and tests:
//! they drive a model through the same C entry points a master calls (handle check, state
//! machine, input checks, output refresh), so a bench measures what a co-simulation pays
//! and a test sees what a master sees, without each crate repeating the unsafe call
//! sequence.

use crate::fmi2::{self, Fmi2CallbackFunctions, Fmi2Component, Fmi2Status};
use crate::fmi3::{self, Fmi3Instance, Fmi3Status};
use crate::model::FmuModel;
use std::ffi::{CString, c_int};
use std::marker::PhantomData;
use std::ptr::null_mut;

/// `fmi2OK`.
const OK: Fmi2Status = 0;

/// One FMI 2.0 Co-Simulation instance of `M`, freed on drop. Every call asserts `fmi2OK`
/// (with the function and value reference in the message) except [`Fmi2Host::do_step`],
/// which returns the status for the caller to judge.
pub struct Fmi2Host<M: FmuModel> {
    component: Fmi2Component,
    /// The callbacks the instance keeps a pointer to, alive as long as it is.
    _callbacks: Box<Fmi2CallbackFunctions>,
    model: PhantomData<M>,
}

impl<M: FmuModel> Fmi2Host<M> {
    /// Instantiates `M` (no resources, no logging), sets the experiment up at t = 0 and
    /// enters Initialization Mode.
    pub fn instantiate(name: &str) -> Self {
        let callbacks = Box::new(Fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: null_mut(),
        });
        let name = CString::new(name).expect("instance name without NUL");
        let token = CString::new(M::INSTANTIATION_TOKEN).expect("token without NUL");
        // SAFETY: valid C strings, NULL resource location, callbacks boxed in the host
        // (they outlive the instance, which the host frees first on drop).
        let component = unsafe {
            fmi2::instantiate::<M>(
                name.as_ptr(),
                1,
                token.as_ptr(),
                std::ptr::null(),
                &*callbacks,
                0,
                0,
            )
        };
        assert!(!component.is_null(), "fmi2Instantiate refused the model");
        let host = Self {
            component,
            _callbacks: callbacks,
            model: PhantomData,
        };
        // SAFETY: a live instance of `M`, right after instantiation.
        let setup = unsafe { fmi2::setup_experiment::<M>(host.component, 0, 0.0, 0.0, 0, 0.0) };
        assert_eq!(setup, OK, "fmi2SetupExperiment");
        // SAFETY: as above, after SetupExperiment.
        let enter = unsafe { fmi2::enter_initialization_mode::<M>(host.component) };
        assert_eq!(enter, OK, "fmi2EnterInitializationMode");
        host
    }

    /// An instance in Step Mode: [`Fmi2Host::instantiate`], `setup` in Initialization
    /// Mode (parameters, start values), then ExitInitializationMode.
    pub fn initialized(setup: impl FnOnce(&mut Self)) -> Self {
        let mut host = Self::instantiate("host");
        setup(&mut host);
        host.exit_initialization();
        host
    }

    /// Leaves Initialization Mode.
    pub fn exit_initialization(&mut self) {
        // SAFETY: a live instance of `M`.
        let status = unsafe { fmi2::exit_initialization_mode::<M>(self.component) };
        assert_eq!(status, OK, "fmi2ExitInitializationMode");
    }

    /// `fmi2SetReal` of one value.
    pub fn set_real(&mut self, vr: u32, value: f64) {
        // SAFETY: a live instance; one value reference and one value.
        let status = unsafe { fmi2::set_real::<M>(self.component, &vr, 1, &value) };
        assert_eq!(status, OK, "fmi2SetReal of value reference {vr} = {value}");
    }

    /// `fmi2GetReal` of one value.
    pub fn get_real(&mut self, vr: u32) -> f64 {
        let mut value = f64::NAN;
        // SAFETY: a live instance; one value reference, room for one value.
        let status = unsafe { fmi2::get_real::<M>(self.component, &vr, 1, &mut value) };
        assert_eq!(status, OK, "fmi2GetReal of value reference {vr}");
        value
    }

    /// `fmi2SetReal` of `values` at `vrs` in one call (what a master does per step).
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: a live instance; `vrs.len()` value references and as many values.
        let status = unsafe {
            fmi2::set_real::<M>(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        };
        assert_eq!(status, OK, "fmi2SetReal of value references {vrs:?}");
    }

    /// `fmi2GetReal` of `vrs` into `values` in one call.
    pub fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) {
        assert_eq!(
            vrs.len(),
            values.len(),
            "room for one value per value reference"
        );
        // SAFETY: a live instance; `vrs.len()` value references and room for as many values.
        let status = unsafe {
            fmi2::get_real::<M>(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
        };
        assert_eq!(status, OK, "fmi2GetReal of value references {vrs:?}");
    }

    /// `fmi2SetInteger` of one value.
    pub fn set_integer(&mut self, vr: u32, value: i32) {
        let value: c_int = value;
        // SAFETY: a live instance; one value reference and one value.
        let status = unsafe { fmi2::set_integer::<M>(self.component, &vr, 1, &value) };
        assert_eq!(
            status, OK,
            "fmi2SetInteger of value reference {vr} = {value}"
        );
    }

    /// `fmi2GetInteger` of one value.
    pub fn get_integer(&mut self, vr: u32) -> i32 {
        let mut value: c_int = 0;
        // SAFETY: a live instance; one value reference, room for one value.
        let status = unsafe { fmi2::get_integer::<M>(self.component, &vr, 1, &mut value) };
        assert_eq!(status, OK, "fmi2GetInteger of value reference {vr}");
        value
    }

    /// `fmi2DoStep` from `t` by `h`; the FMI status (0 = OK).
    pub fn do_step(&mut self, t: f64, h: f64) -> Fmi2Status {
        // SAFETY: a live instance of `M`.
        unsafe { fmi2::do_step::<M>(self.component, t, h, 1) }
    }

    /// The raw component, for calls this host does not wrap.
    pub fn component(&self) -> Fmi2Component {
        self.component
    }
}

impl<M: FmuModel> Drop for Fmi2Host<M> {
    fn drop(&mut self) {
        // SAFETY: the instance made in `instantiate`, freed once, before the callbacks.
        unsafe { fmi2::free_instance::<M>(self.component) };
    }
}

/// One FMI 3.0 Co-Simulation instance of `M`, freed on drop: the calls the exocosim master
/// makes every macro step (`fmi3SetFloat64` of all inputs, `fmi3DoStep`, `fmi3GetFloat64`
/// of the outputs). Every call asserts `fmi3OK` except [`Fmi3Host::do_step`].
pub struct Fmi3Host<M: FmuModel> {
    instance: Fmi3Instance,
    model: PhantomData<M>,
}

impl<M: FmuModel> Fmi3Host<M> {
    /// Instantiates `M` (no resources, no logger), enters Initialization Mode at t = 0, runs
    /// `setup` (parameters, start values) and exits Initialization Mode.
    pub fn initialized(setup: impl FnOnce(&mut Self)) -> Self {
        let token = CString::new(M::INSTANTIATION_TOKEN).expect("token without NUL");
        // SAFETY: valid C strings, NULL resource path (allowed by FMI 3.0), no logger, no
        // intermediate variables.
        let instance = unsafe {
            fmi3::instantiate_co_simulation::<M>(
                c"host".as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                null_mut(),
                None,
                null_mut(),
            )
        };
        assert!(
            !instance.is_null(),
            "fmi3InstantiateCoSimulation refused the model"
        );
        let mut host = Self {
            instance,
            model: PhantomData,
        };
        // SAFETY: a live instance of `M`, right after instantiation.
        let enter = unsafe {
            fmi3::enter_initialization_mode::<M>(host.instance, false, 0.0, 0.0, false, 0.0)
        };
        assert_eq!(enter, OK, "fmi3EnterInitializationMode");
        setup(&mut host);
        // SAFETY: a live instance of `M` in Initialization Mode.
        let exit = unsafe { fmi3::exit_initialization_mode::<M>(host.instance) };
        assert_eq!(exit, OK, "fmi3ExitInitializationMode");
        host
    }

    /// `fmi3SetFloat64` of `values` at `vrs` in one call.
    pub fn set_float64s(&mut self, vrs: &[u32], values: &[f64]) {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: a live instance; `vrs.len()` value references and as many values.
        let status = unsafe {
            fmi3::set_float64::<M>(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        };
        assert_eq!(status, OK, "fmi3SetFloat64 of value references {vrs:?}");
    }

    /// `fmi3GetFloat64` of `vrs` into `values` in one call.
    pub fn get_float64s(&mut self, vrs: &[u32], values: &mut [f64]) {
        assert_eq!(
            vrs.len(),
            values.len(),
            "room for one value per value reference"
        );
        // SAFETY: a live instance; `vrs.len()` value references and room for as many values.
        let status = unsafe {
            fmi3::get_float64::<M>(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        };
        assert_eq!(status, OK, "fmi3GetFloat64 of value references {vrs:?}");
    }

    /// `fmi3DoStep` from `t` by `h`; the FMI status (0 = OK).
    pub fn do_step(&mut self, t: f64, h: f64) -> Fmi3Status {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        // SAFETY: a live instance of `M`; the four outputs point at locals.
        unsafe {
            fmi3::do_step::<M>(
                self.instance,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        }
    }

    /// The raw instance, for calls this host does not wrap.
    pub fn instance(&self) -> Fmi3Instance {
        self.instance
    }
}

impl<M: FmuModel> Drop for Fmi3Host<M> {
    fn drop(&mut self) {
        // SAFETY: the instance made in `initialized`, freed once.
        unsafe { fmi3::free_instance::<M>(self.instance) };
    }
}
