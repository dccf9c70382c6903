//! ANFIS inverse-kinematics inference per 1 ms control step: three joint networks with six
//! inputs, at 64 rules (Mf = 2) and 729 rules (Mf = 3).
//!
//! Inference cost does not depend on the trained values, so the networks are grid-initialised
//! with random consequents instead of trained (which would take minutes for Mf = 3).
//! Run: `cargo bench -p kinematics --bench anfis_inference`.

use criterion::{BenchmarkId, Criterion, black_box, criterion_group, criterion_main};
use kinematics::anfis::{Anfis, FORMAT_VERSION, IkNetworks, MfKind};
use kinematics::trajectory::training_sets;
use kinematics::workspace::Sampling;
use kinematics::{AnfisIk, Builtin, InputRepr, JointTrajectory};
use rand::{Rng, SeedableRng};

fn networks(mf: usize) -> IkNetworks {
    let chain = Builtin::ThreeDof.chain();
    let sets = training_sets(
        &chain,
        Sampling::Grid {
            step: 30f64.to_radians(),
        },
        InputRepr::Continuous,
        &[0, 1, 2],
        0.2,
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let joints = sets
        .iter()
        .enumerate()
        .map(|(j, set)| {
            let mut net = Anfis::grid(MfKind::Bell, mf, &set.x, set.n_inputs);
            net.consequents
                .iter_mut()
                .for_each(|c| *c = rng.random_range(-1.0..1.0));
            (j, net)
        })
        .collect();
    IkNetworks {
        format_version: FORMAT_VERSION,
        chain,
        repr: InputRepr::Continuous,
        joints,
    }
}

fn bench(c: &mut Criterion) {
    let chain = Builtin::ThreeDof.chain();
    let poses = JointTrajectory::abduction().poses(&chain);
    let mut group = c.benchmark_group("anfis_ik_three_joints");
    for mf in [2usize, 3] {
        let mut ik = AnfisIk::new(networks(mf));
        let mut q = [0.0; 3];
        let mut k = 0;
        group.bench_function(BenchmarkId::new("rules", mf.pow(6)), |b| {
            b.iter(|| {
                k = (k + 1) % poses.len();
                ik.solve_into(black_box(&poses[k]), &mut q);
                black_box(q[0])
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
