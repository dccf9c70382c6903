//! Trains the networks shipped in `fmus/anfis-ik/resources/` with the kinematics library's
//! training task (`kinematics::tasks::Training`, the one behind `exocosim anfis train`),
//! deterministically: the training sets are grids and the validation configurations come
//! from the fixed seed `kinematics::tasks::VALIDATION_SEED` (0x5EED).
//!
//! ```text
//! cargo run --release -p anfis-ik-fmu --example train_networks
//! ```
//!
//! Equivalent to, for each chain `C` in `2dof-case`, `2dof-bench`, `3dof`:
//! `exocosim anfis train --chain C --mf 2 --epochs 350 --dataset sds --repr continuous
//!  --min-conditioning 0.2 --validation 2000 --threads 2 --out resources/anfis-C.json`
//! (all of these but `--threads 2` are `TrainConfig::new`'s defaults).

use std::path::PathBuf;

use kinematics::load_chain;
use kinematics::tasks::{TrainConfig, Training};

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
        let config = TrainConfig {
            threads: 2,
            ..TrainConfig::new(load_chain(chain)?)
        };
        let (networks, summaries) = Training::new(config)?.run(|_, _| {})?;
        for (j, s) in &summaries {
            println!(
                "{chain} joint {}: best epoch {}, train RMSE {:.3e} rad, validation RMSE {:.3e} rad",
                j + 1,
                s.best_epoch,
                s.train_rmse,
                s.validation_rmse.unwrap_or(f64::NAN)
            );
        }
        let out = dir.join(anfis_ik_fmu::network_file_name(chain));
        networks.save(&out)?;
        println!("wrote {}", out.display());
    }
    Ok(())
}
