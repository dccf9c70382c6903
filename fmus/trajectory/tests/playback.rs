//! The Trajectory FMU plays its path exactly as `exo_control::Path::sample` does: its
//! channels are sampled once per step from a cursor into the table, which must give the
//! same values as a fresh binary search at every step, through the end of the path.

use exo_control::{Interpolation, Path};
use fmu_export::{FmuModel, fmi2};
use std::ffi::{CString, c_void};
use std::ptr::null_mut;
use trajectory_fmu::{TrajectoryFmu, vr};

/// An initialised fmi2 instance in Step Mode; `setup` runs in Initialization Mode.
fn instance<M: FmuModel>(setup: impl FnOnce(*mut c_void)) -> *mut c_void {
    let callbacks = Box::leak(Box::new(fmi2::Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: null_mut(),
    }));
    let token = CString::new(M::INSTANTIATION_TOKEN).unwrap();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let inst = unsafe {
        fmi2::instantiate::<M>(
            c"test".as_ptr(),
            1,
            token.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        )
    };
    assert!(!inst.is_null());
    // SAFETY: a live instance, called in the order FMI 2.0 allows.
    unsafe {
        assert_eq!(fmi2::setup_experiment::<M>(inst, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2::enter_initialization_mode::<M>(inst), 0);
    }
    setup(inst);
    // SAFETY: a live instance in Initialization Mode.
    unsafe { assert_eq!(fmi2::exit_initialization_mode::<M>(inst), 0) };
    inst
}

fn get_real<M: FmuModel>(inst: *mut c_void, vr: u32) -> f64 {
    let mut v = f64::NAN;
    // SAFETY: a live instance; one reference, room for one value.
    assert_eq!(unsafe { fmi2::get_real::<M>(inst, &vr, 1, &mut v) }, 0);
    v
}

#[test]
fn channels_follow_the_path_step_by_step_and_hold_at_the_end() {
    let path = Path::from_csv(include_str!("../resources/abduction.csv")).unwrap();
    let columns: Vec<usize> = ["q1", "q2", "q3"]
        .iter()
        .map(|c| path.column(c).unwrap())
        .collect();
    let inst = instance::<TrajectoryFmu>(|_| {});
    let h = 1e-3;
    let steps = ((path.end_time() + 0.5) / h).round() as usize;
    let mut t = 0.0;
    for _ in 0..steps {
        // SAFETY: a live instance in Step Mode.
        assert_eq!(unsafe { fmi2::do_step::<TrajectoryFmu>(inst, t, h, 1) }, 0);
        t += h;
        for (j, &c) in columns.iter().enumerate() {
            let expected = path.sample(c, t, Interpolation::Cubic);
            assert_eq!(
                get_real::<TrajectoryFmu>(inst, vr::CHANNEL + j as u32),
                expected,
                "q{} at {t}",
                j + 1
            );
        }
    }
    // SAFETY: the instance made above, freed once.
    unsafe { fmi2::free_instance::<TrajectoryFmu>(inst) };
}
