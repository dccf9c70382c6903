//! EPOS4 unit behaviour: increments, software limits, following-error latch and reset.

use exo_control::{
    DriveMotor, EC45_INCREMENTS_PER_REV, EC90_INCREMENTS_PER_REV, Epos4, Epos4Inputs, Epos4Params,
};
use std::f64::consts::TAU;

fn ec45(lower: f64, upper: f64) -> Epos4 {
    Epos4::new(Epos4Params::for_motor(DriveMotor::Ec45).with_stops(lower, upper)).unwrap()
}

#[test]
fn increments_count_from_the_lower_stop() {
    assert_eq!(EC45_INCREMENTS_PER_REV, 2048.0 * 4.0 * 100.0);
    assert_eq!(EC90_INCREMENTS_PER_REV, 6400.0 * 4.0 * 100.0);
    let lower = -64f64.to_radians();
    let d = ec45(lower, 46f64.to_radians());
    assert_eq!(d.rad_to_increments(lower), 0.0);
    // A quarter turn above the stop is a quarter of 819 200.
    assert!((d.rad_to_increments(lower + TAU / 4.0) - 204_800.0).abs() < 1e-9);
    assert!((d.increments_to_rad(204_800.0) - (lower + TAU / 4.0)).abs() < 1e-15);
    // Position actual from the motor shaft: 100 motor turns per joint turn, rounded to counts.
    let (incr, rad) = d.position_actual(100.0 * (lower + 0.1));
    assert_eq!(incr, (0.1 * EC45_INCREMENTS_PER_REV / TAU).round() as i64);
    assert!((rad - (lower + 0.1)).abs() <= 0.5 * TAU / EC45_INCREMENTS_PER_REV);
    let d90 = Epos4::new(Epos4Params::for_motor(DriveMotor::Ec90)).unwrap();
    assert_eq!(d90.position_actual(100.0 * TAU).0, 2_560_000);
}

#[test]
fn targets_are_saturated_into_the_stops() {
    let d = ec45(-0.5, 0.5);
    let o = d.outputs(&Epos4Inputs {
        target: 0.9,
        motor_angle: 0.0,
        motor_speed: 0.0,
    });
    assert_eq!(o.limited_target, 0.5);
    assert!(o.target_limited);
    assert!((o.following_error - 0.5).abs() < 1e-5);
}

#[test]
fn following_error_fault_latches_until_a_valid_reset() {
    let mut d = ec45(-1.0, 1.0);
    let window = d.params().following_error_window;
    // Motor blocked at 0 while the target is beyond the window.
    let far = Epos4Inputs {
        target: window + 0.01,
        motor_angle: 0.0,
        motor_speed: 0.0,
    };
    assert!(d.outputs(&far).current_command > 0.0);
    d.step(&far, 1e-3);
    assert!(d.state().fault);
    let o = d.outputs(&far);
    assert!(
        o.fault && o.current_command == 0.0,
        "faulted drive must not drive current"
    );
    // Latched: the error coming back does not clear it by itself.
    let near = Epos4Inputs {
        target: 0.0,
        motor_angle: 0.0,
        motor_speed: 0.0,
    };
    d.step(&near, 1e-3);
    assert!(d.state().fault);
    // A reset with the error still outside the window is refused.
    assert!(!d.reset_fault(&far));
    assert!(d.state().fault);
    assert!(d.reset_fault(&near));
    assert!(!d.state().fault);
    assert_eq!(d.state().velocity_integral, 0.0);
}

#[test]
fn current_is_limited_and_the_integrators_do_not_wind_up() {
    let mut d = ec45(-1.0, 1.0);
    let limit = d.params().current_limit;
    let inputs = Epos4Inputs {
        target: 0.05,
        motor_angle: 0.0,
        motor_speed: 0.0,
    };
    for _ in 0..1000 {
        d.step(&inputs, 1e-3);
    }
    let o = d.outputs(&inputs);
    assert_eq!(o.current_command, limit);
    assert!(o.current_limited);
    assert_eq!(
        d.state().velocity_integral,
        0.0,
        "integrated while saturated"
    );
}

#[test]
fn bad_parameters_name_the_field() {
    let p = Epos4Params {
        current_limit: -1.0,
        ..Default::default()
    };
    assert_eq!(Epos4::new(p).unwrap_err().name, "current_limit");
    let p = Epos4Params::default().with_stops(1.0, -1.0);
    assert_eq!(Epos4::new(p).unwrap_err().name, "max_position");
}
