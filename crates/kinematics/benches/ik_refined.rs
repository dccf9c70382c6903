//! Cost of one 1 ms control step of the refined inverse kinematics (ANFIS seed + Levenberg–
//! Marquardt on the forward kinematics, continuous with the previous output), three joints:
//! the shipped 3-dof network (`fmus/anfis-ik/resources/anfis-3dof.json`) along a random smooth
//! path over the whole joint ranges, next to the plain network on the same poses, and the
//! worst case of a pose out of reach (full iteration budget every step). The 2-dof case-study
//! network is measured the same way.
//!
//! Run: `cargo bench -p kinematics --bench ik_refined`.

use std::path::Path;

use criterion::{BenchmarkId, Criterion, black_box, criterion_group, criterion_main};
use kinematics::{AnfisIk, IkNetworks, JointTrajectory};
use nalgebra::{Isometry3, Translation3, Vector3};

fn shipped(name: &str) -> IkNetworks {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fmus/anfis-ik/resources")
        .join(format!("anfis-{name}.json"));
    IkNetworks::load(&path).expect("the shipped networks of fmus/anfis-ik")
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("ik_step");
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
