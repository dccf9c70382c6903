//! Trains the networks shipped in `fmus/anfis-ik/resources/` with the kinematics crate's
//! `anfis train` front end (`kinematics::cli::run_train`), deterministically: the training
//! sets are grids and the validation configurations come from the fixed seed
//! `kinematics::cli::VALIDATION_SEED` (0x5EED).
//!
//! ```text
//! cargo run --release -p anfis-ik-fmu --example train_networks
//! ```
//!
//! Equivalent to, for each chain `C` in `2dof-case`, `2dof-bench`, `3dof`:
//! `exocosim anfis train --chain C --mf 2 --epochs 350 --dataset sds --repr continuous
//!  --min-conditioning 0.2 --validation 2000 --threads 2 --out resources/anfis-C.json`.

use std::path::PathBuf;

use kinematics::cli::{TrainArgs, run_train};
use kinematics::{Density, InputRepr, MfKind};

fn main() -> anyhow::Result<()> {
    // `ANFIS_IK_TRAIN_DIR` redirects the output (used to check that a rerun is identical).
    let dir = std::env::var_os("ANFIS_IK_TRAIN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("resources"));
    std::fs::create_dir_all(&dir)?;
    let only = std::env::args().nth(1);
    for chain in anfis_ik_fmu::SHIPPED_CHAINS {
        if only.as_deref().is_some_and(|o| o != chain) {
            continue;
        }
        let args = TrainArgs {
            chain: chain.to_owned(),
            mf: 2,
            epochs: 350,
            dataset: Density::Sds,
            joint: "all".into(),
            repr: InputRepr::Continuous,
            mf_kind: MfKind::Bell,
            validation: 2000,
            min_conditioning: 0.2,
            threads: 2,
            out: dir.join(anfis_ik_fmu::network_file_name(chain)),
            summary: None,
            quiet: true,
        };
        run_train(&args)?;
    }
    Ok(())
}
