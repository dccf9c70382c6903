//! Reference trajectories for cross-checking an FMU against its physics run directly.
//!
//! A model crate's test runs the plain-Rust physics on a scenario and calls
//! [`write_reference`]; the Python suite (`tests/python/test_fmus.py`) simulates the packaged
//! FMU with fmpy on the same inputs and compares. The scenario follows fmpy's Co-Simulation
//! loop: inputs are applied at each communication point, then `doStep`; outputs are
//! recorded after initialization and after every step.

use std::io::Write;
use std::path::PathBuf;

/// Where references go: `$EXOCOSIM_TARGET_DIR/reference` (set by `cargo xtask test`), else
/// `target/reference` under the workspace.
pub fn reference_dir() -> PathBuf {
    let target = std::env::var_os("EXOCOSIM_TARGET_DIR")
        .or_else(|| std::env::var_os("CARGO_TARGET_DIR"))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../target")));
    target.join("reference")
}

/// Write `<model>.inputs.csv` (time + input columns, one row per communication point) and
/// `<model>.expected.csv` (time + output columns, fmpy's recording points).
pub fn write_reference(
    model: &str,
    input_names: &[&str],
    inputs: &[(f64, Vec<f64>)],
    output_names: &[&str],
    outputs: &[(f64, Vec<f64>)],
) -> std::io::Result<PathBuf> {
    let dir = reference_dir();
    std::fs::create_dir_all(&dir)?;
    for (suffix, names, rows) in [
        ("inputs", input_names, inputs),
        ("expected", output_names, outputs),
    ] {
        let path = dir.join(format!("{model}.{suffix}.csv"));
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
        writeln!(f, "time,{}", names.join(","))?;
        for (t, values) in rows {
            let cells: Vec<String> = values.iter().map(|v| format!("{v:e}")).collect();
            writeln!(f, "{t:e},{}", cells.join(","))?;
        }
    }
    Ok(dir)
}
