//! The SPT1P spring run directly (sea-physics, no FMI) on a scenario the Python suite
//! replays through the packaged FMU with fmpy; also checks the sensing against physics.

use sea_physics::{Spring, SpringInputs, SpringParams};

#[test]
fn direct_run_reference_for_fmpy() {
    let h = 1e-3;
    let n = 1000;
    let input = |k: usize| {
        let t = k as f64 * h;
        SpringInputs {
            gear_angle: 0.3 + 0.02 * (9.0 * t).sin(),
            gear_speed: 0.18 * (9.0 * t).cos(),
            load_angle: 0.3 + 0.01 * (4.0 * t).sin(),
            load_speed: 0.04 * (4.0 * t).cos(),
        }
    };
    let params = SpringParams::spt1p();
    let k_cfg = params.configured_stiffness;
    let mut spring = Spring::new(params).unwrap();
    let row = |s: &Spring, i: &SpringInputs| {
        let o = s.outputs(i);
        vec![
            o.torque,
            o.deflection,
            o.sensed_deflection,
            o.sensed_torque,
            o.potential_energy,
        ]
    };
    let mut inputs = Vec::new();
    let mut outputs = vec![(0.0, row(&spring, &input(0)))];
    // 20-bit encoders: each reading is within half a tick, so the sensed deflection is
    // within one tick of the true one.
    let tick = 2.0 * std::f64::consts::PI / (1u64 << 20) as f64;
    for k in 0..n {
        let i = input(k);
        inputs.push((
            k as f64 * h,
            vec![i.gear_angle, i.gear_speed, i.load_angle, i.load_speed],
        ));
        spring.step(&i, h);
        let r = row(&spring, &i);
        assert!(
            (r[2] - r[1]).abs() <= tick * 1.0000001,
            "sensing error {}",
            r[2] - r[1]
        );
        assert!((r[3] - k_cfg * r[2]).abs() < 1e-9);
        outputs.push(((k + 1) as f64 * h, r));
    }
    let last = input(n);
    inputs.push((
        n as f64 * h,
        vec![
            last.gear_angle,
            last.gear_speed,
            last.load_angle,
            last.load_speed,
        ],
    ));
    fmu_export::reference::write_reference(
        "Spring",
        &["gear_angle", "gear_speed", "load_angle", "load_speed"],
        &inputs,
        &[
            "torque",
            "deflection",
            "sensed_deflection",
            "sensed_torque",
            "potential_energy",
        ],
        &outputs,
    )
    .unwrap();
}
