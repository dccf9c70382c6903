//! Cost of the arm's dynamics and of one 1 ms communication step.
//!
//! * `3dof mass_matrix`, `3dof rnea`: the public algorithms (each returns a `Vec`);
//! * `3dof observe`: everything the FMU outputs after a step (g(q), stop torques, end
//!   effector, energies) from one pass;
//! * `… step 1 ms, free`: the arm clear of its stops, turning as in the exercises (one RK4
//!   step of 1 ms: four evaluations of M, C q̇ + g and the LDLᵀ solve);
//! * `3dof step 1 ms + observe, free`: what the FMU's doStep computes (step, then outputs);
//!   `3dof steady steps 1 ms + observe`: the same in a running loop, each step starting
//!   where the previous one ended (and from the dynamics it computed there);
//! * `… step 1 ms, stop contact`: joint 2 pressed into its lower stop (RK4 at 0.25 ms);
//! * `3dof step 1 ms, fixed RK4 0.25 ms`: the former integrator's schedule (sixteen
//!   evaluations) on the same evaluation code, so the two savings can be told apart.
//!
//! Each step starts from the same state (the clone is set-up, not measured).
//! Run: `cargo bench -p arm-dynamics --bench arm_step`.

use arm_dynamics::{Arm, ArmInputs, ArmModel, ArmParams};
use criterion::{BatchSize, Criterion, black_box, criterion_group, criterion_main};
use kinematics::Builtin;

/// An arm at `q` with speeds `qd`, its springs carrying the weight (inputs = g(q)).
fn held(
    builtin: Builtin,
    params: impl FnOnce(&mut ArmParams),
    q: &[f64],
    qd: &[f64],
) -> (Arm, ArmInputs) {
    let chain = builtin.chain();
    let mut p = ArmParams::defaults_for(&chain);
    params(&mut p);
    let model = ArmModel::new(&chain, p).unwrap();
    let mut inputs = ArmInputs::default();
    for (i, g) in model.gravity_torques(q).iter().enumerate() {
        inputs.spring_torque[i] = *g;
    }
    (Arm::new(model, q, qd), inputs)
}

fn bench_step(c: &mut Criterion, name: &str, arm: &Arm, inputs: &ArmInputs) {
    c.bench_function(name, |b| {
        b.iter_batched_ref(
            || arm.clone(),
            |a| a.step(black_box(inputs), 1e-3),
            BatchSize::SmallInput,
        )
    });
}

fn bench(c: &mut Criterion) {
    // The viscous-elastic exercise's start pose, turning at its typical 0.3–0.6 rad/s.
    let q = [-0.349, 0.698, 0.0];
    let qd = [0.3, -0.5, 0.6];
    let (free, inputs) = held(Builtin::ThreeDof, |_| {}, &q, &qd);
    let model = free.model().clone();
    c.bench_function("3dof mass_matrix", |b| {
        b.iter(|| model.mass_matrix(black_box(&q)))
    });
    c.bench_function("3dof rnea", |b| {
        b.iter(|| model.rnea(black_box(&q), &qd, &[0.0; 3]))
    });
    c.bench_function("3dof observe", |b| b.iter(|| black_box(&free).observe()));
    bench_step(c, "3dof step 1 ms, free", &free, &inputs);
    // What the FMU's doStep runs: the step, then the outputs at the state it reached.
    c.bench_function("3dof step 1 ms + observe, free", |b| {
        b.iter_batched_ref(
            || free.clone(),
            |a| {
                a.step(black_box(&inputs), 1e-3);
                a.observe()
            },
            BatchSize::SmallInput,
        )
    });
    // Steady stepping, as in a run: each step starts where the last ended (with what that
    // step left for the next one).
    // The springs (988 N·m/rad, 1 N·m·s/rad) pull it towards a pose that circles slowly
    // around the start pose, so it keeps turning at exercise speeds, clear of the stops.
    let mut running = free.clone();
    let mut k = 0u64;
    c.bench_function("3dof steady steps 1 ms + observe", |b| {
        b.iter(|| {
            let s = *running.state();
            let phase = k as f64 * 1e-3;
            k += 1;
            let mut spring = inputs;
            for (i, q0) in q.iter().enumerate() {
                let goal = q0 + 0.2 * (phase + i as f64).sin();
                spring.spring_torque[i] += 988.0 * (goal - s.q[i]) - s.qd[i];
            }
            running.step(black_box(&spring), 1e-3);
            running.observe()
        })
    });
    let (old, inputs_old) = held(
        Builtin::ThreeDof,
        |p| {
            p.free_step = p.internal_step;
            p.max_step_angle = 1.0;
        },
        &q,
        &qd,
    );
    bench_step(c, "3dof step 1 ms, fixed RK4 0.25 ms", &old, &inputs_old);
    // Joint 2 1 mrad past its lower stop (3°), pressing into it.
    let q_stop = [-0.349, 3f64.to_radians() - 1e-3, 0.0];
    let (contact, inputs_c) = held(Builtin::ThreeDof, |_| {}, &q_stop, &[0.0, -0.05, 0.0]);
    bench_step(c, "3dof step 1 ms, stop contact", &contact, &inputs_c);
    let q2 = [0.0, -0.2];
    let (two, inputs2) = held(Builtin::TwoDofBenchDh, |_| {}, &q2, &[0.3, -0.4]);
    bench_step(c, "2dof step 1 ms, free", &two, &inputs2);
}

criterion_group!(benches, bench);
criterion_main!(benches);
