//! Cost of one 1 ms control step of the refined inverse kinematics (ANFIS seed + Levenberg–
//! Marquardt on the forward kinematics, continuous with the previous output), three joints:
//! the shipped 3-dof network (`fmus/anfis-ik/resources/anfis-3dof.json`) along a random smooth
//! path over the whole joint ranges, next to the plain network on the same poses, and the
//! case of a pose out of reach (both runs and the extra budget every step). The 2-dof
//! case-study network is measured the same way. `anfis_refined_abduction_csv` is the 3-dof
//! closed loop's situation: the shipped abduction path as the Trajectory FMU outputs it
//! (each pose channel interpolated on its own between the CSV's 10 ms rows, monotone cubic,
//! so position and axis agree with no configuration exactly: a least-squares target with up
//! to 2 µm residual), network inputs and target taken from those channels as the AnfisIK FMU
//! does.
//!
//! Run: `cargo bench -p kinematics --bench ik_refined`.

use std::path::Path;

use criterion::{BenchmarkId, Criterion, black_box, criterion_group, criterion_main};
use exo_control::{Interpolation, Path as TrajectoryPath};
use kinematics::{AnfisIk, IkNetworks, JointTrajectory, Target};
use nalgebra::{Isometry3, Translation3, Vector3};

fn shipped(name: &str) -> IkNetworks {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fmus/anfis-ik/resources")
        .join(format!("anfis-{name}.json"));
    IkNetworks::load(&path).expect("the shipped networks of fmus/anfis-ik")
}

/// Network inputs (x, y, z, r12, r22, r32) and targets of the 10 s abduction at 1 ms from the
/// Trajectory FMU's path file and interpolation.
fn abduction_via_trajectory() -> Vec<([f64; 6], Target)> {
    let csv =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fmus/trajectory/resources/abduction.csv");
    let path = TrajectoryPath::from_csv_file(&csv).expect("the shipped abduction path");
    let cols = ["x", "y", "z", "r12", "r22", "r32"].map(|n| path.column(n).expect("a channel"));
    (0..10_000)
        .map(|k| {
            let x = cols.map(|c| path.sample(c, k as f64 * 1e-3, Interpolation::Cubic));
            let target = Target::new(
                Vector3::new(x[0], x[1], x[2]),
                Vector3::new(x[3], x[4], x[5]),
            );
            (x, target)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik_step");
    {
        let mut ik = AnfisIk::new(shipped("3dof"));
        let rows = abduction_via_trajectory();
        let (mut prev, mut q) = ([0.0; 3], [0.0; 3]);
        let mut k = 0;
        group.bench_function(
            BenchmarkId::new("anfis_refined_abduction_csv", "3dof"),
            |b| {
                b.iter(|| {
                    let (x, target) = &rows[k];
                    let previous = (k > 0).then_some(&prev[..]);
                    ik.solve_refined_target(black_box(x), target, previous, &mut q);
                    prev = q;
                    k = (k + 1) % rows.len();
                    black_box(q[0])
                })
            },
        );
    }
    for name in ["3dof", "2dof-case"] {
        let nets = shipped(name);
        let chain = nets.chain.clone();
        let dof = chain.dof();
        let poses = JointTrajectory::random_smooth(&chain, 1, 20.0, 1e-3).poses(&chain);
        let mut ik = AnfisIk::new(nets);
        let mut k = 0;
        let mut q = [0.0; 3];
        group.bench_function(BenchmarkId::new("anfis", name), |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                ik.solve_into(black_box(&poses[k]), &mut q[..dof]);
                black_box(q[0])
            })
        });
        // Along the path: the previous output is the last sample's, as in the FMU.
        let mut prev = [0.0; 3];
        ik.solve_refined_into(&poses[0], None, &mut prev[..dof]);
        k = 0;
        group.bench_function(BenchmarkId::new("anfis_refined", name), |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                if k == 0 {
                    ik.solve_refined_into(&poses[0], None, &mut prev[..dof]);
                    return black_box(prev[0]);
                }
                ik.solve_refined_into(black_box(&poses[k]), Some(&prev[..dof]), &mut q[..dof]);
                prev = q;
                black_box(q[0])
            })
        });
        // 0.5 m out of reach: every call spends the whole budget.
        let far: Vec<Isometry3<f64>> = poses
            .iter()
            .step_by(100)
            .map(|p| {
                Isometry3::from_parts(
                    Translation3::from(p.translation.vector + Vector3::new(0.3, -0.4, 0.0)),
                    p.rotation,
                )
            })
            .collect();
        k = 0;
        group.bench_function(BenchmarkId::new("anfis_refined_unreachable", name), |b| {
            b.iter(|| {
                k = (k + 1) % far.len();
                ik.solve_refined_into(black_box(&far[k]), Some(&prev[..dof]), &mut q[..dof]);
                black_box(q[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
