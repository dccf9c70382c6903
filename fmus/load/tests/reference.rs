//! The Load run directly (sea-physics, no FMI) on scenarios the Python suite
//! (`tests/python/test_bench.py`) replays through the packaged FMU with fmpy, with the
//! start values named in each scenario; also checks the scenarios' physics.

use sea_physics::{Load, LoadInputs, LoadParams};

fn run(name: &str, params: LoadParams, torque: impl Fn(f64) -> f64, h: f64, n: usize) -> Vec<f64> {
    let mut load = Load::new(params).unwrap();
    let row = |l: &Load, i: &LoadInputs| {
        let o = l.outputs(i);
        vec![o.angle, o.speed, o.acceleration, o.reaction_torque]
    };
    let input = |k: usize| LoadInputs {
        spring_torque: torque(k as f64 * h),
    };
    let mut inputs = Vec::new();
    let mut outputs = vec![(0.0, row(&load, &input(0)))];
    let mut angles = Vec::new();
    for k in 0..n {
        let i = input(k);
        inputs.push((k as f64 * h, vec![i.spring_torque]));
        load.step(&i, h);
        let r = row(&load, &i);
        angles.push(r[0]);
        outputs.push(((k + 1) as f64 * h, r));
    }
    inputs.push((n as f64 * h, vec![torque(n as f64 * h)]));
    fmu_export::reference::write_reference(
        name,
        &["torque"],
        &inputs,
        &["angle", "speed", "acceleration", "reaction_torque"],
        &outputs,
    )
    .unwrap();
    angles
}

/// Start values: `mode = 2` (finite_inertia, rod and mass).
#[test]
fn pendulum_reference_for_fmpy() {
    let angles = run(
        "Load_pendulum",
        LoadParams::bench_pendulum(),
        |t| 10.0 * (std::f64::consts::TAU * 0.5 * t).sin(),
        1e-3,
        2000,
    );
    // 10 N·m against m·g·l ≈ 19.2 N·m: the rod swings out a few tenths of a radian.
    let max = angles.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(max > 0.2 && max < 1.5, "{max}");
}

/// Start values: `mode = 4` (constant_torque), `resistive_torque = 25`.
#[test]
fn constant_torque_reference_for_fmpy() {
    let angles = run(
        "Load_constant_torque",
        LoadParams::constant_torque(25.0),
        |t| if t < 0.5 { 30.0 } else { 20.0 },
        1e-3,
        1000,
    );
    // Accelerates forward under 30 − 25 N·m, then is braked by 20 − 25 N·m.
    assert!(angles[499] > 0.0);
    assert!(angles[999] < angles[900] || angles[999] - angles[998] < angles[500] - angles[499]);
}

/// Start values: `fixture_stiffness = 2500`, `fixture_damping = 2` (wall on the fixture).
#[test]
fn compliant_wall_reference_for_fmpy() {
    let mut p = LoadParams::compliant_wall(2500.0);
    p.fixture_damping = 2.0;
    let angles = run(
        "Load_compliant_wall",
        p,
        |t| 10.0 * (t * 40.0).sin(),
        1e-3,
        500,
    );
    let max = angles.iter().cloned().fold(0.0, f64::max);
    assert!(max > 10.0 / 2500.0 * 0.5 && max < 0.02, "{max}");
}
