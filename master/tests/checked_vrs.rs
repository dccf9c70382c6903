//! Value-reference lists checked once (`CoSimInstance::check_vrs`), as the execution
//! checks its own lists when a run is built: a wrong reference or kind is refused then,
//! with an error naming it; the checked accessors move the same values as the generic
//! ones; and a list is trusted only by the instance that checked it, for the kind and
//! buffer length it was checked for — anything else goes through the generic accessors,
//! which check as always. FMI 3.0 and FMI 2.0, on the C test FMUs.

mod import_support;

use std::sync::Arc;

use exocosim::import::Fmu;
use exocosim::instance::{CheckedVrs, CoSimInstance, StepOutcome};
use exocosim::model_description::ValueKind;
use import_support::{FMI2, FMI3, fmu_path, test_fmus};

fn load(version: &str, name: &str) -> Arc<Fmu> {
    let path = fmu_path(test_fmus(), version, name);
    Arc::new(Fmu::load(&path).unwrap_or_else(|e| panic!("{e}")))
}

fn vrs(inst: &dyn CoSimInstance, names: &[&str]) -> Vec<u32> {
    let md = inst.model_description();
    names
        .iter()
        .map(|n| {
            md.variable(n)
                .unwrap_or_else(|| panic!("{n}"))
                .value_reference
        })
        .collect()
}

fn started(fmu: &Arc<Fmu>, name: &str) -> Box<dyn CoSimInstance> {
    let mut inst = fmu.instantiate(name, false).unwrap();
    inst.enter_initialization_mode(0.0, Some(1.0), None)
        .unwrap();
    inst.exit_initialization_mode().unwrap();
    inst
}

fn check(inst: &mut dyn CoSimInstance, kind: ValueKind, names: &[&str]) -> CheckedVrs {
    let list = vrs(inst, names);
    inst.check_vrs(kind, &list)
        .unwrap_or_else(|e| panic!("{names:?}: {e}"))
}

#[test]
fn fmi3_lists_of_the_wrong_kind_or_unknown_references_are_refused_when_checked() {
    let fmu = load(FMI3, "TypesAll");
    let mut inst = fmu.instantiate("kinds", false).unwrap();
    let list = vrs(inst.as_ref(), &["f64_out", "i8_out"]);
    let err = inst
        .check_vrs(ValueKind::Real, &list)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("kinds") && err.contains("is a Int8 variable, not Real"),
        "{err}"
    );
    let err = inst
        .check_vrs(ValueKind::Boolean, &[999])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("999") && err.contains("not a scalar variable"),
        "{err}"
    );
    let b_out = vrs(inst.as_ref(), &["b_out"]);
    assert!(inst.check_vrs(ValueKind::Integer, &b_out).is_err());
}

#[test]
fn fmi3_checked_accessors_move_the_values_of_the_generic_ones() {
    let fmu = load(FMI3, "TypesAll");
    let mut checked = started(&fmu, "checked");
    let mut generic = started(&fmu, "generic");
    let c = checked.as_mut();
    // Float64 alone (one declared type), Float32 + Float64 (mixed), Integers of every
    // declared type (mixed), Booleans.
    let f64_in = check(c, ValueKind::Real, &["f64_in"]);
    let reals_out = check(c, ValueKind::Real, &["f32_out", "f64_out", "f32_in"]);
    let i8_in = check(c, ValueKind::Integer, &["i8_in"]);
    let int_outs = [
        "i8_out", "u8_out", "i16_out", "u16_out", "i32_out", "u32_out", "i64_out", "u64_out",
        "e_out",
    ];
    let ints_out = check(c, ValueKind::Integer, &int_outs);
    let b_in = check(c, ValueKind::Boolean, &["b_in"]);
    let b_out = check(c, ValueKind::Boolean, &["b_out"]);
    for (k, x) in [-4.0, 0.5, 3.25].into_iter().enumerate() {
        let flag = k % 2 == 0;
        let n = k as i64 * 40 - 40;
        c.set_real_checked(&f64_in, &[x]).unwrap();
        c.set_integer_checked(&i8_in, &[n]).unwrap();
        c.set_boolean_checked(&b_in, &[flag]).unwrap();
        let g = generic.as_mut();
        g.set_real(f64_in.vrs(), &[x]).unwrap();
        g.set_integer(i8_in.vrs(), &[n]).unwrap();
        g.set_boolean(b_in.vrs(), &[flag]).unwrap();
        for inst in [&mut *c, &mut *g] {
            let t = k as f64 * 0.1;
            assert_eq!(inst.do_step(t, 0.1).unwrap(), StepOutcome::Completed);
        }
        let (mut r1, mut r2) = ([0.0; 3], [0.0; 3]);
        c.get_real_checked(&reals_out, &mut r1).unwrap();
        g.get_real(reals_out.vrs(), &mut r2).unwrap();
        assert_eq!(r1, r2);
        // TypesAll: f64_out = 2·f64_in + 1.
        assert_eq!(r1[1], 2.0 * x + 1.0);
        let (mut i1, mut i2) = ([0i64; 9], [0i64; 9]);
        c.get_integer_checked(&ints_out, &mut i1).unwrap();
        g.get_integer(ints_out.vrs(), &mut i2).unwrap();
        assert_eq!(i1, i2);
        assert_eq!(i1[0], n + 1, "i8_out = i8_in + 1");
        let (mut b1, mut b2) = ([false], [false]);
        c.get_boolean_checked(&b_out, &mut b1).unwrap();
        g.get_boolean(b_out.vrs(), &mut b2).unwrap();
        assert_eq!(b1, b2);
        assert_eq!(b1, [!flag], "b_out = !b_in");
    }
}

#[test]
fn fmi3_a_list_is_trusted_only_by_its_checker_for_its_kind_and_length() {
    let types = load(FMI3, "TypesAll");
    let counter = load(FMI3, "Counter");
    let mut a = started(&types, "a");
    let f64_out = check(a.as_mut(), ValueKind::Real, &["f64_out"]);
    // TypesAll's Int8 output (value reference 5), checked by a, is the Counter's Float64
    // `event_time`: the Counter does not take a's word for it and refuses the list.
    let i8_out = check(a.as_mut(), ValueKind::Integer, &["i8_out"]);
    let mut k = started(&counter, "k");
    let err = k
        .get_integer_checked(&i8_out, &mut [0])
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("k:") && err.contains("is a Float64 variable, not Integer"),
        "{err}"
    );
    // An Integer list used for Reals, and a buffer of another length: refused by the
    // generic path's checks, not passed to the FMU.
    let err = a
        .get_real_checked(&i8_out, &mut [0.0])
        .unwrap_err()
        .to_string();
    assert!(err.contains("is a Int8 variable, not Real"), "{err}");
    let err = a
        .get_real_checked(&f64_out, &mut [0.0; 2])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("1 value references but a buffer of 2 values"),
        "{err}"
    );
    // An unchecked list (what instances without a checking constructor hand out) is
    // checked on every call.
    let unchecked = CheckedVrs::unchecked(ValueKind::Real, &[999]);
    let err = a
        .get_real_checked(&unchecked, &mut [0.0])
        .unwrap_err()
        .to_string();
    assert!(err.contains("999"), "{err}");
}

#[test]
fn fmi2_lists_are_checked_against_the_variables_of_their_kind() {
    let fmu = load(FMI2, "TypesAll");
    let mut inst = fmu.instantiate("kinds2", false).unwrap();
    let i = inst.as_mut();
    let r_in = vrs(i, &["r_in"])[0];
    let s_out = vrs(i, &["s_out"]);
    // 999 is nothing; the String output's reference (7, shared by no other variable in
    // TypesAll) is not a Real.
    let err = i.check_vrs(ValueKind::Real, &[r_in, 999]).unwrap_err();
    let err = err.to_string();
    assert!(
        err.contains("kinds2") && err.contains("999") && err.contains("not a variable"),
        "{err}"
    );
    let err = i
        .check_vrs(ValueKind::Real, &s_out)
        .unwrap_err()
        .to_string();
    assert!(err.contains("String variable, not Real"), "{err}");
    // Integer and Enumeration variables are both Integers.
    assert!(
        i.check_vrs(ValueKind::Integer, &vrs(i, &["i_out", "e_out"]))
            .is_ok()
    );
}

#[test]
fn fmi2_checked_accessors_move_the_values_of_the_generic_ones() {
    let fmu = load(FMI2, "TypesAll");
    let mut inst = started(&fmu, "checked2");
    let i = inst.as_mut();
    let r_in = check(i, ValueKind::Real, &["r_in"]);
    let r_out = check(i, ValueKind::Real, &["r_out", "r_in"]);
    let ints_in = check(i, ValueKind::Integer, &["i_in", "e_in"]);
    let ints_out = check(i, ValueKind::Integer, &["i_out", "e_out"]);
    let b_in = check(i, ValueKind::Boolean, &["b_in"]);
    let b_out = check(i, ValueKind::Boolean, &["b_out"]);
    let mut t = 0.0;
    for k in 0..5 {
        let x = k as f64 * 0.75 - 2.0;
        let n = k as i64 * 5 - 20;
        let color = k as i64 % 3 + 1;
        i.set_real_checked(&r_in, &[x]).unwrap();
        i.set_integer_checked(&ints_in, &[n, color]).unwrap();
        i.set_boolean_checked(&b_in, &[k % 2 == 0]).unwrap();
        assert_eq!(i.do_step(t, 0.1).unwrap(), StepOutcome::Completed);
        t += 0.1;
        let mut rr = [0.0; 2];
        i.get_real_checked(&r_out, &mut rr).unwrap();
        assert_eq!(rr, [2.0 * x + 1.0, x]);
        let mut generic = [0.0; 2];
        i.get_real(r_out.vrs(), &mut generic).unwrap();
        assert_eq!(rr, generic);
        let mut ints = [0i64; 2];
        i.get_integer_checked(&ints_out, &mut ints).unwrap();
        assert_eq!(ints, [3 * n - 1, color % 3 + 1]);
        let mut b = [false];
        i.get_boolean_checked(&b_out, &mut b).unwrap();
        assert_eq!(b, [k % 2 != 0]);
    }
    // A buffer of another length is refused, not passed to the FMU.
    let err = i
        .get_real_checked(&r_out, &mut [0.0; 3])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("2 value references but a buffer of 3 values"),
        "{err}"
    );
}
