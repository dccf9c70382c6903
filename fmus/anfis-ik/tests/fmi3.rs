//! AnfisIK through the FMI 3.0 entry points, as a host drives it: the resource path given
//! at instantiation, errors at ExitInitializationMode naming the parameter or the path, and
//! the moving-average history across Get/Set/Serialize/DeserializeFMUState.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};

use anfis_ik_fmu::AnfisIkFmu;
use fmu_export::{FmuModel, fmi3};
use kinematics::{Builtin, JointTrajectory};

type Log = Vec<(c_int, String)>;
const OK: c_int = 0;
const ERROR: c_int = 3;

unsafe extern "C" fn log3(
    env: *mut c_void,
    status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    let log = unsafe { &mut *(env as *mut Log) };
    let m = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    log.push((status, m));
}

struct Fmu {
    i: *mut c_void,
    log: Box<Log>,
    vr: std::collections::HashMap<&'static str, u32>,
}

impl Fmu {
    fn new(resources: Option<&std::path::Path>) -> Fmu {
        let mut log: Box<Log> = Box::default();
        let env = &mut *log as *mut Log as *mut c_void;
        let path = resources.map(|p| CString::new(p.to_str().unwrap()).unwrap());
        let token = CString::new(AnfisIkFmu::INSTANTIATION_TOKEN).unwrap();
        let i = unsafe {
            fmi3::instantiate_co_simulation::<AnfisIkFmu>(
                c"ik".as_ptr(),
                token.as_ptr(),
                path.as_ref().map_or(null(), |p| p.as_ptr()),
                false,
                true,
                false,
                false,
                null(),
                0,
                env,
                Some(log3),
                null_mut(),
            )
        };
        assert!(!i.is_null());
        let vr = AnfisIkFmu::variables()
            .iter()
            .map(|v| (v.name, v.vr))
            .collect();
        Fmu { i, log, vr }
    }
    fn enter(&self) {
        let s = unsafe {
            fmi3::enter_initialization_mode::<AnfisIkFmu>(self.i, false, 0.0, 0.0, false, 0.0)
        };
        assert_eq!(s, OK);
    }
    fn exit(&self) -> c_int {
        unsafe { fmi3::exit_initialization_mode::<AnfisIkFmu>(self.i) }
    }
    fn set_enum(&self, name: &str, v: i64) {
        let s = self.try_set_enum(name, v);
        assert_eq!(s, OK, "{}", self.last());
    }
    fn try_set_enum(&self, name: &str, v: i64) -> c_int {
        unsafe { fmi3::set_int64::<AnfisIkFmu>(self.i, &self.vr[name], 1, &v, 1) }
    }
    fn set_int(&self, name: &str, v: i32) {
        let s = unsafe { fmi3::set_int32::<AnfisIkFmu>(self.i, &self.vr[name], 1, &v, 1) };
        assert_eq!(s, OK, "{}", self.last());
    }
    fn set_str(&self, name: &str, v: &str) {
        let c = CString::new(v).unwrap();
        let p = c.as_ptr();
        let s = unsafe { fmi3::set_string::<AnfisIkFmu>(self.i, &self.vr[name], 1, &p, 1) };
        assert_eq!(s, OK, "{}", self.last());
    }
    fn set_pose(&self, q: &[f64]) {
        let chain = Builtin::ThreeDof.chain();
        let t = chain.fk(q);
        let p = kinematics::Pose::from_isometry(&t);
        let r = t.rotation.to_rotation_matrix();
        let r = r.matrix();
        let vals = [
            p.x,
            p.y,
            p.z,
            p.roll,
            p.pitch,
            p.yaw,
            r[(0, 1)],
            r[(1, 1)],
            r[(2, 1)],
        ];
        let names = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"];
        let vrs: Vec<u32> = names.iter().map(|n| self.vr[n]).collect();
        let s =
            unsafe { fmi3::set_float64::<AnfisIkFmu>(self.i, vrs.as_ptr(), 9, vals.as_ptr(), 9) };
        assert_eq!(s, OK, "{}", self.last());
    }
    fn q(&self) -> [f64; 3] {
        let vrs = [self.vr["q1"], self.vr["q2"], self.vr["q3"]];
        let mut out = [0.0; 3];
        let s = unsafe {
            fmi3::get_float64::<AnfisIkFmu>(self.i, vrs.as_ptr(), 3, out.as_mut_ptr(), 3)
        };
        assert_eq!(s, OK, "{}", self.last());
        out
    }
    fn step(&self, t: f64, h: f64) {
        let (mut ev, mut term, mut early, mut last) = (false, false, false, 0.0);
        let s = unsafe {
            fmi3::do_step::<AnfisIkFmu>(
                self.i, t, h, true, &mut ev, &mut term, &mut early, &mut last,
            )
        };
        assert_eq!(s, OK, "{}", self.last());
    }
    fn last(&self) -> String {
        self.log.last().map(|l| l.1.clone()).unwrap_or_default()
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { fmi3::free_instance::<AnfisIkFmu>(self.i) }
    }
}

fn resources() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
}

#[test]
fn shipped_network_is_found_through_the_resource_path() {
    let f = Fmu::new(Some(&resources()));
    f.enter();
    f.set_int("moving_average_window", 0);
    assert_eq!(f.exit(), OK, "{}", f.last());
    assert!(
        f.log.iter().any(|(_, m)| m.contains("anfis-3dof.json")),
        "{:?}",
        f.log
    );
    let q = [0.2, 1.2, 0.4];
    f.set_pose(&q);
    let got = f.q();
    let chain = Builtin::ThreeDof.chain();
    let e = (chain.position(&q) - chain.position(&got)).norm();
    assert!(e < 5e-4, "{e}");
}

#[test]
fn missing_resources_and_bad_mode_fail_initialization_with_a_clear_message() {
    let empty = tempfile::tempdir().unwrap();
    let f = Fmu::new(Some(empty.path()));
    f.enter();
    assert_eq!(f.exit(), ERROR);
    let want = empty.path().join("anfis-3dof.json");
    assert!(
        f.last().contains(&want.display().to_string()) && f.last().contains("network_file"),
        "{}",
        f.last()
    );

    let f = Fmu::new(None);
    f.enter();
    f.set_str("network_file", "/nonexistent/dir/net.json");
    assert_eq!(f.exit(), ERROR);
    assert!(
        f.last().contains("/nonexistent/dir/net.json"),
        "{}",
        f.last()
    );

    let f = Fmu::new(Some(&resources()));
    f.enter();
    f.set_enum("mode", 2);
    assert_eq!(f.exit(), ERROR);
    assert!(
        f.last().contains("`mode`") && f.last().contains("2-dof"),
        "{}",
        f.last()
    );

    // Undeclared enumeration values are refused when set, naming the variable.
    for (name, v) in [("mode", 9), ("chain", 4)] {
        let f = Fmu::new(Some(&resources()));
        f.enter();
        assert_eq!(f.try_set_enum(name, v), ERROR);
        assert!(
            f.last().contains(name) && f.last().contains(&v.to_string()),
            "{}",
            f.last()
        );
    }
}

#[test]
fn moving_average_survives_fmu_state_get_set_and_serialization() {
    let f = Fmu::new(Some(&resources()));
    f.enter();
    f.set_int("moving_average_window", 50);
    assert_eq!(f.exit(), OK, "{}", f.last());
    let path: Vec<Vec<f64>> = JointTrajectory::abduction()
        .q
        .iter()
        .step_by(10)
        .cloned()
        .collect();
    let h = 1e-2;
    for (k, q) in path[..100].iter().enumerate() {
        f.set_pose(q);
        f.step(k as f64 * h, h);
    }
    let mut state = null_mut();
    unsafe { assert_eq!(fmi3::get_fmu_state::<AnfisIkFmu>(f.i, &mut state), OK) };
    let mut size = 0usize;
    unsafe {
        assert_eq!(
            fmi3::serialized_fmu_state_size::<AnfisIkFmu>(f.i, state, &mut size),
            OK
        )
    };
    let mut bytes = vec![0u8; size];
    unsafe {
        assert_eq!(
            fmi3::serialize_fmu_state::<AnfisIkFmu>(f.i, state, bytes.as_mut_ptr(), size),
            OK
        )
    };
    let run = || {
        path[100..200]
            .iter()
            .enumerate()
            .map(|(k, q)| {
                f.set_pose(q);
                let out = f.q();
                f.step((100 + k) as f64 * h, h);
                out
            })
            .collect::<Vec<_>>()
    };
    let first = run();
    unsafe { assert_eq!(fmi3::set_fmu_state::<AnfisIkFmu>(f.i, state), OK) };
    let second = run();
    let mut restored = null_mut();
    unsafe {
        assert_eq!(
            fmi3::deserialize_fmu_state::<AnfisIkFmu>(f.i, bytes.as_ptr(), size, &mut restored),
            OK
        );
        assert_eq!(fmi3::set_fmu_state::<AnfisIkFmu>(f.i, restored), OK);
    }
    let third = run();
    assert_eq!(first, second);
    assert_eq!(first, third);
    // The restored window is not empty: a fresh instance starts elsewhere.
    let g = Fmu::new(Some(&resources()));
    g.enter();
    g.set_int("moving_average_window", 50);
    assert_eq!(g.exit(), OK);
    g.set_pose(&path[100]);
    assert!((g.q()[1] - first[0][1]).abs() > 1e-3);
    unsafe {
        assert_eq!(fmi3::free_fmu_state::<AnfisIkFmu>(f.i, &mut state), OK);
        assert_eq!(fmi3::free_fmu_state::<AnfisIkFmu>(f.i, &mut restored), OK);
    }
}
