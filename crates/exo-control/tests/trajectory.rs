//! Path sampling and push profiles.

use exo_control::{Interpolation, Path, PushRelease};

#[test]
fn linear_and_cubic_interpolate_and_hold_at_the_ends() {
    let p = Path::from_csv("t,q1,q2\n0,0,1\n1,1,1\n2,4,0\n3,9,0\n").unwrap();
    let (q1, q2) = (p.column("q1").unwrap(), p.column("q2").unwrap());
    assert_eq!(p.sample(q1, 1.5, Interpolation::Linear), 2.5);
    assert_eq!(p.sample(q1, -1.0, Interpolation::Cubic), 0.0);
    assert_eq!(p.sample(q1, 7.0, Interpolation::Cubic), 9.0);
    // Cubic passes through the samples, and between monotone samples stays between them.
    assert!((p.sample(q1, 2.0, Interpolation::Cubic) - 4.0).abs() < 1e-15);
    for k in 0..=100 {
        let t = 1.0 + k as f64 * 0.01;
        let v = p.sample(q2, t, Interpolation::Cubic);
        assert!((0.0..=1.0).contains(&v), "overshoot {v} at {t}");
    }
    // On a smooth monotone path (a min-jerk-like rise) cubic beats linear between coarse samples.
    let text: String = std::iter::once("t,q1\n".to_string())
        .chain((0..=15).map(|k| format!("{},{}\n", k as f64 * 0.1, (k as f64 * 0.1).sin())))
        .collect();
    let s = Path::from_csv(&text).unwrap();
    let err = |i| {
        (0..150)
            .map(|k| {
                let t = k as f64 * 0.01;
                (s.sample(0, t, i) - t.sin()).abs()
            })
            .fold(0.0, f64::max)
    };
    let (c, l) = (err(Interpolation::Cubic), err(Interpolation::Linear));
    assert!(c < 0.3 * l, "cubic {c} vs linear {l}");
}

#[test]
fn bad_files_say_what_is_wrong() {
    let e = Path::from_csv("q1,q2\n1,2\n").unwrap_err();
    assert!(e.contains("no time column"), "{e}");
    let e = Path::from_csv("t,q1\n0,1\n0,2\n").unwrap_err();
    assert!(e.contains("increase strictly"), "{e}");
    let e = Path::from_csv("t,q1\n0,1\n1,abc\n").unwrap_err();
    assert!(e.contains("row 3") && e.contains("q1"), "{e}");
}

#[test]
fn push_impulse_is_the_integral_of_its_torque() {
    let p = PushRelease {
        start: 1.0,
        duration: 1.5,
        torque: -3.0,
        ramp: 0.4,
    };
    let h = 1e-5;
    let integral: f64 = (0..400_000).map(|k| p.torque_at(k as f64 * h) * h).sum();
    assert!(
        (integral - p.impulse()).abs() < 1e-6,
        "{integral} vs {}",
        p.impulse()
    );
    assert_eq!(p.torque_at(0.99), 0.0);
    assert_eq!(p.torque_at(1.7), -3.0);
    assert!(PushRelease { ramp: 1.0, ..p }.validate().is_err());
}

#[test]
fn a_cursor_finds_the_same_interval_as_the_binary_search() {
    // An uneven table; times played forward at 1 ms (the player's case), then jumping back
    // and far ahead (a restored state, a changed start time): the hinted search must give
    // exactly what the plain binary search gives.
    let text: String = std::iter::once("t,q\n".to_string())
        .chain((0..40).map(|k| {
            let t = 0.05 * k as f64 + 0.01 * (k % 3) as f64;
            format!("{t},{}\n", (3.0 * t).sin())
        }))
        .collect();
    let p = Path::from_csv(&text).unwrap();
    let mut hint = 0;
    let mut times: Vec<f64> = (0..2100).map(|k| k as f64 * 1e-3 - 0.05).collect();
    times.extend([0.7, 0.05, 1.93, 0.0, 2.5, 1.0]);
    for t in times {
        let at = p.locate(t, hint);
        for interpolation in [Interpolation::Linear, Interpolation::Cubic] {
            assert_eq!(
                p.value_at(0, at, interpolation),
                p.sample(0, t, interpolation),
                "t = {t}, hint {hint}"
            );
        }
        assert_eq!(at, p.locate(t, 0), "t = {t}");
        hint = at.hint();
    }
}
