//! `FmuModel::STEP_UPDATES_OUTPUTS`: a model whose `do_step` leaves its outputs current is
//! not refreshed again after the step, one that does not is refreshed exactly once, and
//! both have their outputs checked for finiteness after every step.

use fmu_export::{Context, FmuModel, ModelError, ParamError, StepResult, Variable, fmi2};
use serde::{Deserialize, Serialize};
use std::ffi::{c_int, c_void};
use std::ptr::{null, null_mut};

const U: u32 = 1;
const Y: u32 = 2;
const REFRESHES: u32 = 3;
const OK: c_int = 0;
const ERROR: c_int = 3;

/// x' = u; the output y = x + 10 u; `refreshes` counts the calls of `update_outputs`.
macro_rules! stepper {
    ($name:ident, $vars:ident, $token:literal, $fresh:literal) => {
        #[derive(Clone, Serialize, Deserialize)]
        struct $name {
            u: f64,
            x: f64,
            y: f64,
            refreshes: i32,
        }

        static $vars: &[Variable<$name>] = &[
            Variable::float64("u", U, |m: &$name| m.u)
                .set_f64(|m, v| m.u = v)
                .input(),
            Variable::float64("y", Y, |m: &$name| m.y)
                .output()
                .depends_on(&[U]),
            Variable::int32("refreshes", REFRESHES, |m: &$name| m.refreshes)
                .output()
                .discrete(),
        ];

        impl FmuModel for $name {
            const MODEL_IDENTIFIER: &'static str = stringify!($name);
            const INSTANTIATION_TOKEN: &'static str = $token;
            const DESCRIPTION: &'static str = "x' = u, y = x + 10 u";
            const DOCUMENTATION_HTML: &'static str = "<p>x' = u</p>";
            const STEP_UPDATES_OUTPUTS: bool = $fresh;

            fn new() -> Self {
                $name {
                    u: 0.0,
                    x: 0.0,
                    y: 0.0,
                    refreshes: 0,
                }
            }
            fn variables() -> &'static [Variable<Self>] {
                $vars
            }
            fn validate(&self) -> Result<(), ParamError> {
                Ok(())
            }
            fn update_outputs(&mut self) {
                self.refreshes += 1;
                self.y = self.x + 10.0 * self.u;
            }
            fn do_step(
                &mut self,
                _ctx: &mut Context,
                _t: f64,
                h: f64,
            ) -> Result<StepResult, ModelError> {
                self.x += h * self.u;
                if $fresh {
                    self.y = self.x + 10.0 * self.u;
                }
                Ok(StepResult::Complete)
            }
        }
    };
}

stepper!(Refreshed, REFRESHED_VARIABLES, "{refreshed-1}", false);
stepper!(Fresh, FRESH_VARIABLES, "{fresh-1}", true);

struct Run<M: FmuModel> {
    c: *mut c_void,
    _cb: Box<fmi2::Fmi2CallbackFunctions>,
    _m: std::marker::PhantomData<M>,
}

impl<M: FmuModel> Run<M> {
    fn initialized() -> Self {
        let cb = Box::new(fmi2::Fmi2CallbackFunctions {
            logger: None,
            allocate_memory: None,
            free_memory: None,
            step_finished: None,
            component_environment: null_mut(),
        });
        let token = std::ffi::CString::new(M::INSTANTIATION_TOKEN).unwrap();
        let c = unsafe {
            fmi2::instantiate::<M>(c"run".as_ptr(), 1, token.as_ptr(), null(), &*cb, 0, 0)
        };
        assert!(!c.is_null());
        unsafe {
            assert_eq!(fmi2::enter_initialization_mode::<M>(c), OK);
            assert_eq!(fmi2::exit_initialization_mode::<M>(c), OK);
        }
        Run {
            c,
            _cb: cb,
            _m: std::marker::PhantomData,
        }
    }
    fn set_u(&self, u: f64) {
        assert_eq!(unsafe { fmi2::set_real::<M>(self.c, &U, 1, &u) }, OK);
    }
    fn y(&self) -> f64 {
        let mut y = f64::NAN;
        assert_eq!(unsafe { fmi2::get_real::<M>(self.c, &Y, 1, &mut y) }, OK);
        y
    }
    fn refreshes(&self) -> i32 {
        let mut n = -1;
        assert_eq!(
            unsafe { fmi2::get_integer::<M>(self.c, &REFRESHES, 1, &mut n) },
            OK
        );
        n
    }
    fn step(&self, t: f64, h: f64) -> c_int {
        unsafe { fmi2::do_step::<M>(self.c, t, h, 1) }
    }
}

impl<M: FmuModel> Drop for Run<M> {
    fn drop(&mut self) {
        unsafe { fmi2::free_instance::<M>(self.c) }
    }
}

/// Ten master cycles (set u, step, get y); the refreshes they cost and the last y.
fn cycles<M: FmuModel>(run: &Run<M>) -> (i32, f64) {
    let before = run.refreshes();
    for k in 0..10 {
        run.set_u(1.0 + f64::from(k));
        assert_eq!(run.step(f64::from(k) * 0.1, 0.1), OK);
        run.y();
    }
    (run.refreshes() - before, run.y())
}

#[test]
fn a_model_that_updates_its_outputs_in_the_step_is_not_refreshed_after_it() {
    let refreshed = Run::<Refreshed>::initialized();
    let fresh = Run::<Fresh>::initialized();
    let (n_refreshed, y_refreshed) = cycles(&refreshed);
    let (n_fresh, y_fresh) = cycles(&fresh);
    assert_eq!(n_refreshed, 10, "one refresh per step, none per get");
    assert_eq!(n_fresh, 0, "the step's outputs are used as they are");
    // x = 0.1 (1 + 2 + … + 10) = 5.5, u = 10: y = 105.5 both ways.
    assert!((y_refreshed - 105.5).abs() < 1e-12, "{y_refreshed}");
    assert_eq!(y_fresh.to_bits(), y_refreshed.to_bits());
    // A set after the step still makes the next get refresh (direct feedthrough).
    fresh.set_u(2.0);
    assert!((fresh.y() - 25.5).abs() < 1e-12);
    assert_eq!(
        fresh.refreshes(),
        2,
        "one at initialization, one for this get"
    );
}

#[test]
fn outputs_are_checked_for_finiteness_after_the_step_either_way() {
    let refreshed = Run::<Refreshed>::initialized();
    let fresh = Run::<Fresh>::initialized();
    // y = x + 10 u overflows to +inf.
    refreshed.set_u(1e308);
    fresh.set_u(1e308);
    assert_eq!(refreshed.step(0.0, 0.1), ERROR);
    assert_eq!(fresh.step(0.0, 0.1), ERROR);
}
