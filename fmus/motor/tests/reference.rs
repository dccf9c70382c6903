//! The EC45 motor run directly (sea-physics, no FMI) on a scenario the Python suite replays
//! through the packaged FMU with fmpy; also checks the scenario's physics.

use sea_physics::{Motor, MotorInputs, MotorParams};

#[test]
fn direct_run_reference_for_fmpy() {
    let h = 1e-3;
    let n = 500;
    let input = |k: usize| {
        let t = k as f64 * h;
        let current = if t < 0.2 { 15.0 * t } else { -2.0 };
        let load = 0.01 * (2.0 * std::f64::consts::PI * 5.0 * t).sin();
        MotorInputs {
            current_command: current,
            load_torque: load,
        }
    };
    let mut motor = Motor::new(MotorParams::ec45_flat()).unwrap();
    let row = |m: &Motor, i: &MotorInputs| {
        let o = m.outputs(i);
        vec![
            o.angle,
            o.speed,
            o.electromagnetic_torque,
            o.current,
            o.terminal_voltage,
            o.acceleration,
            o.electrical_power,
        ]
    };
    let mut inputs = Vec::new();
    let mut outputs = vec![(0.0, row(&motor, &input(0)))];
    let mut peak_speed = 0.0f64;
    for k in 0..n {
        let i = input(k);
        inputs.push((k as f64 * h, vec![i.current_command, i.load_torque]));
        motor.step(&i, h);
        let r = row(&motor, &i);
        peak_speed = peak_speed.max(r[1]);
        outputs.push(((k + 1) as f64 * h, r));
    }
    inputs.push((n as f64 * h, {
        let i = input(n);
        vec![i.current_command, i.load_torque]
    }));
    // Physics of the scenario: the ramp spins the rotor up, the reversed current brakes it.
    assert!(peak_speed > 50.0, "peak speed {peak_speed}");
    assert!(outputs.last().unwrap().1[1] < peak_speed);
    fmu_export::reference::write_reference(
        "Motor",
        &["current_command", "load_torque"],
        &inputs,
        &[
            "angle",
            "speed",
            "torque",
            "current",
            "terminal_voltage",
            "acceleration",
            "electrical_power",
        ],
        &outputs,
    )
    .unwrap();
}
