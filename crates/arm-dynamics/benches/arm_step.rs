//! Cost of one 1 ms communication step of the 3-dof arm (four RK4 sub-steps of 0.25 ms, each
//! four dynamics evaluations of M(q) by Newton–Euler columns, its Cholesky solve and the
//! bias torques), and of the individual algorithms.

use arm_dynamics::{Arm, ArmInputs, ArmModel, ArmParams};
use criterion::{Criterion, black_box, criterion_group, criterion_main};
use kinematics::Builtin;

fn bench(c: &mut Criterion) {
    let chain = Builtin::ThreeDof.chain();
    let model = ArmModel::new(&chain, ArmParams::defaults_for(&chain)).unwrap();
    let q = [0.1, 1.2, 0.4];
    let qd = [0.3, -0.2, 0.5];
    c.bench_function("3dof mass_matrix", |b| {
        b.iter(|| model.mass_matrix(black_box(&q)))
    });
    c.bench_function("3dof rnea", |b| {
        b.iter(|| model.rnea(black_box(&q), &qd, &[0.0; 3]))
    });
    let mut arm = Arm::new(model, &q, &qd);
    let mut inputs = ArmInputs::default();
    inputs.spring_torque[..3].copy_from_slice(&[1.0, -2.0, 0.5]);
    c.bench_function("3dof arm step 1 ms", |b| {
        b.iter(|| arm.step(black_box(&inputs), 1e-3))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
