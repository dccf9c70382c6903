//! Cost of one 1 ms communication step of the AnfisIK model as `exocosim` drives it in the
//! 3-dof closed loop (`systems/exo-3dof-viscous-elastic.ssd`): the nine pose inputs come from
//! the shipped abduction path through the Trajectory FMU's interpolation (monotone cubic
//! between the CSV's 10 ms rows, each channel on its own, so position and y axis are not
//! exactly consistent with one configuration: a least-squares target with a residual of up to
//! 2 µm), then the host reads the outputs, steps, and the export layer brings the outputs up
//! to date again after the step (its finiteness check) — two IK evaluations per step, as in
//! the system. Default parameters (`anfis_refined`, shipped 3-dof network).
//!
//! Run: `cargo bench -p anfis-ik-fmu --bench in_system`.

use std::path::Path as FsPath;

use anfis_ik_fmu::AnfisIkFmu;
use criterion::{Criterion, black_box, criterion_group, criterion_main};
use exo_control::{Interpolation, Path};
use fmu_export::{Access, FmuModel};

/// The input names in the order of the Trajectory FMU's pose channels.
const INPUTS: [&str; 9] = ["x", "y", "z", "roll", "pitch", "yaw", "r12", "r22", "r32"];

/// Input rows of the 10 s abduction at 1 ms, as the Trajectory FMU outputs them.
fn abduction_inputs() -> Vec<[f64; 9]> {
    let csv = FsPath::new(env!("CARGO_MANIFEST_DIR")).join("../trajectory/resources/abduction.csv");
    let path = Path::from_csv_file(&csv).expect("the shipped abduction path");
    let cols = INPUTS.map(|n| path.column(n).expect("a pose channel"));
    (0..10_000)
        .map(|k| cols.map(|c| path.sample(c, k as f64 * 1e-3, Interpolation::Cubic)))
        .collect()
}

fn setters() -> [fn(&mut AnfisIkFmu, f64); 9] {
    INPUTS.map(|name| {
        let v = AnfisIkFmu::variables()
            .iter()
            .find(|v| v.name == name)
            .expect("an input of the AnfisIK model");
        match v.access {
            Access::Float64 { set: Some(s), .. } => s,
            _ => unreachable!("pose inputs are settable Float64"),
        }
    })
}

fn bench(c: &mut Criterion) {
    let rows = abduction_inputs();
    let set = setters();
    let resources = FsPath::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let fresh = || {
        let mut m = AnfisIkFmu::new();
        m.load(Some(&resources)).expect("the shipped network");
        m
    };
    let mut m = fresh();
    let mut k = 0;
    c.bench_function("anfis_ik_fmu_step/abduction_via_trajectory", |b| {
        b.iter(|| {
            if k == rows.len() {
                k = 0;
                m = fresh();
            }
            for (s, v) in set.iter().zip(&rows[k]) {
                s(&mut m, *v);
            }
            m.update_outputs();
            m.advance(1e-3);
            m.update_outputs();
            k += 1;
            black_box(&m);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
