//! Wall time of a 20 s chirp at 1 ms for one actuator on the wall, run directly with
//! sea-physics (issue 4 target: well under a second). The same run through exocosim and
//! the FMUs is timed by `exocosim run systems/sea-wall-chirp-ec90-sta.ssd
//! --start-value source.duration=20 --stop-time 20`, whose summary prints the wall time.

use criterion::{Criterion, criterion_group, criterion_main};
use sea_analysis::bench::{self, Actuator};

fn chirp(c: &mut Criterion) {
    let mut g = c.benchmark_group("wall_chirp_20s_1ms");
    g.sample_size(10);
    for a in [Actuator::Ec45Spt1p, Actuator::Ec90Sta, Actuator::Ec90Spt2p] {
        g.bench_function(format!("{a:?}"), |b| {
            b.iter(|| bench::wall_chirp(a, 20.0).expect("runs"))
        });
    }
    g.finish();
}

criterion_group!(benches, chirp);
criterion_main!(benches);
