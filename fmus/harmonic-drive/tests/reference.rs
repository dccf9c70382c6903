//! The CSD-17 gear run directly (sea-physics, no FMI) on a scenario the Python suite
//! replays through the packaged FMU with fmpy; also checks its power bookkeeping.

use sea_physics::{HarmonicDrive, HarmonicDriveInputs, HarmonicDriveParams};

#[test]
fn direct_run_reference_for_fmpy() {
    let h = 1e-3;
    let n = 1000;
    let input = |k: usize| {
        let t = k as f64 * h;
        HarmonicDriveInputs {
            motor_angle: 50.0 * (3.0 * t).sin(),
            motor_speed: 150.0 * (3.0 * t).cos(),
            output_torque: 20.0 * (7.0 * t).sin(),
        }
    };
    let gear = HarmonicDrive::new(HarmonicDriveParams::csd_17_2a_100()).unwrap();
    let row = |i: &HarmonicDriveInputs| {
        let o = gear.outputs(i);
        vec![
            o.output_angle,
            o.output_speed,
            o.shaft_torque,
            o.power_loss,
            o.efficiency,
        ]
    };
    let mut inputs = Vec::new();
    let mut outputs = vec![(0.0, row(&input(0)))];
    for k in 0..n {
        let i = input(k);
        inputs.push((
            k as f64 * h,
            vec![i.motor_angle, i.motor_speed, i.output_torque],
        ));
        let r = row(&i);
        // Power in at the shaft = power out at the flange + loss, loss never negative.
        let p_in = r[2] * i.motor_speed;
        let p_out = i.output_torque * r[1];
        assert!(r[3] >= -1e-12, "negative loss {}", r[3]);
        assert!(
            (p_in - p_out - r[3]).abs() < 1e-9 * (1.0 + p_in.abs()),
            "balance at step {k}"
        );
        outputs.push(((k + 1) as f64 * h, r));
    }
    let last = input(n);
    inputs.push((
        n as f64 * h,
        vec![last.motor_angle, last.motor_speed, last.output_torque],
    ));
    fmu_export::reference::write_reference(
        "HarmonicDrive",
        &["motor_angle", "motor_speed", "output_torque"],
        &inputs,
        &[
            "output_angle",
            "output_speed",
            "shaft_torque",
            "power_loss",
            "efficiency",
        ],
        &outputs,
    )
    .unwrap();
}
