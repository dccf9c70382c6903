//! The Trajectory FMU plays its path exactly as `exo_control::Path::sample` does: its
//! channels are sampled once per step from a cursor into the table, which must give the
//! same values as a fresh binary search at every step, through the end of the path.

use exo_control::{Interpolation, Path};
use fmu_export::host::Fmi2Host;
use trajectory_fmu::{TrajectoryFmu, vr};

#[test]
fn channels_follow_the_path_step_by_step_and_hold_at_the_end() {
    let path = Path::from_csv(include_str!("../resources/abduction.csv")).unwrap();
    let columns: Vec<usize> = ["q1", "q2", "q3"]
        .iter()
        .map(|c| path.column(c).unwrap())
        .collect();
    let mut fmu = Fmi2Host::<TrajectoryFmu>::initialized(|_| {});
    let h = 1e-3;
    let steps = ((path.end_time() + 0.5) / h).round() as usize;
    let mut t = 0.0;
    for _ in 0..steps {
        assert_eq!(fmu.do_step(t, h), 0);
        t += h;
        for (j, &c) in columns.iter().enumerate() {
            let expected = path.sample(c, t, Interpolation::Cubic);
            assert_eq!(
                fmu.get_real(vr::CHANNEL + j as u32),
                expected,
                "q{} at {t}",
                j + 1
            );
        }
    }
}
