//! A run's recorded signals: fmpy/exocosim-style CSV, `time` first, then one column per
//! `component.variable`.

use anyhow::{Context, Result, bail};
use std::path::Path;

/// Column-major table of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunTable {
    /// Column names, `time` first.
    pub names: Vec<String>,
    /// One vector per column, all the same length.
    pub columns: Vec<Vec<f64>>,
}

impl RunTable {
    /// An empty table with these columns.
    pub fn with_columns(names: &[&str]) -> Self {
        Self {
            names: names.iter().map(|s| s.to_string()).collect(),
            columns: vec![Vec::new(); names.len()],
        }
    }

    /// Appends one row (same order as `names`).
    pub fn push_row(&mut self, row: &[f64]) {
        assert_eq!(row.len(), self.columns.len(), "row length");
        for (c, v) in self.columns.iter_mut().zip(row) {
            c.push(*v);
        }
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Whether the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Reads a CSV with a header row. Quoted headers (fmpy writes `"a.b"`) are accepted.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        let names: Vec<String> = reader
            .headers()
            .with_context(|| format!("{}: no header row", path.display()))?
            .iter()
            .map(|s| s.to_string())
            .collect();
        if names.is_empty() {
            bail!("{}: empty header", path.display());
        }
        let mut table = RunTable {
            columns: vec![Vec::new(); names.len()],
            names,
        };
        for (i, record) in reader.records().enumerate() {
            let record = record.with_context(|| format!("{}: row {}", path.display(), i + 2))?;
            if record.len() != table.names.len() {
                bail!(
                    "{}: row {} has {} cells, the header {}",
                    path.display(),
                    i + 2,
                    record.len(),
                    table.names.len()
                );
            }
            for (j, cell) in record.iter().enumerate() {
                let v = match cell {
                    "true" => 1.0,
                    "false" => 0.0,
                    _ => cell.parse::<f64>().with_context(|| {
                        format!(
                            "{}: row {}, column {}: '{cell}' is not a number",
                            path.display(),
                            i + 2,
                            table.names[j]
                        )
                    })?,
                };
                table.columns[j].push(v);
            }
        }
        Ok(table)
    }

    /// Writes the table as CSV (full f64 precision).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        if let Some(dir) = path.parent()
            && !dir.as_os_str().is_empty()
        {
            std::fs::create_dir_all(dir)?;
        }
        let mut w = csv::Writer::from_path(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        w.write_record(&self.names)?;
        let mut row = Vec::with_capacity(self.names.len());
        for i in 0..self.len() {
            row.clear();
            row.extend(self.columns.iter().map(|c| format!("{}", c[i])));
            w.write_record(&row)?;
        }
        w.flush()?;
        Ok(())
    }

    /// A column by exact name, or else by unique suffix after a `.` (so `sensed_deflection`
    /// finds `spring.sensed_deflection`, and `spring.torque` finds `bench.spring.torque`).
    pub fn column(&self, name: &str) -> Result<&[f64]> {
        if let Some(i) = self.names.iter().position(|n| n == name) {
            return Ok(&self.columns[i]);
        }
        let suffix = format!(".{name}");
        let hits: Vec<usize> = (0..self.names.len())
            .filter(|&i| self.names[i].ends_with(&suffix))
            .collect();
        match hits.as_slice() {
            [i] => Ok(&self.columns[*i]),
            [] => bail!("no column '{name}'; columns are: {}", self.names.join(", ")),
            _ => bail!(
                "column '{name}' is ambiguous: {}",
                hits.iter()
                    .map(|&i| self.names[i].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// The `time` column.
    pub fn time(&self) -> Result<&[f64]> {
        self.column("time")
    }

    /// Uniform sample interval of the `time` column \[s\] (checked to 1e-6 relative).
    pub fn sample_interval(&self) -> Result<f64> {
        let t = self.time()?;
        if t.len() < 3 {
            bail!("need at least 3 samples, have {}", t.len());
        }
        let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
        if dt.is_nan() || dt <= 0.0 {
            bail!("time does not increase");
        }
        for w in t.windows(2) {
            if ((w[1] - w[0]) - dt).abs() > 1e-6 * dt.max(1e-9) + 1e-12 {
                bail!(
                    "time is not uniformly sampled (step {} vs mean {dt}); record at a fixed interval",
                    w[1] - w[0]
                );
            }
        }
        Ok(dt)
    }

    /// Rows with `time` in `[t0, t1]`.
    pub fn window(&self, t0: f64, t1: f64) -> Result<RunTable> {
        let t = self.time()?;
        let keep: Vec<usize> = (0..t.len()).filter(|&i| t[i] >= t0 && t[i] <= t1).collect();
        Ok(RunTable {
            names: self.names.clone(),
            columns: self
                .columns
                .iter()
                .map(|c| keep.iter().map(|&i| c[i]).collect())
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_and_suffix_lookup() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.csv");
        let mut t = RunTable::with_columns(&["time", "spring.torque", "load.torque"]);
        t.push_row(&[0.0, 1.5, -2.0]);
        t.push_row(&[0.001, 0.1 + 0.2, 3.0]);
        t.push_row(&[0.002, -1e-300, 4.0]);
        t.write_csv(&path).unwrap();
        let back = RunTable::read_csv(&path).unwrap();
        assert_eq!(back, t);
        assert_eq!(
            back.column("spring.torque").unwrap(),
            &[1.5, 0.1 + 0.2, -1e-300]
        );
        assert_eq!(back.window(0.0005, 1.0).unwrap().len(), 2);
        let e = back.column("torque").unwrap_err().to_string();
        assert!(e.contains("ambiguous"), "{e}");
        let e = back.column("speed").unwrap_err().to_string();
        assert!(e.contains("columns are: time, spring.torque"), "{e}");
        assert!((back.sample_interval().unwrap() - 0.001).abs() < 1e-15);
    }

    #[test]
    fn fmpy_quoted_header_and_bad_cell() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fmpy.csv");
        std::fs::write(&path, "\"time\",\"y\"\n0,1\n0.5,true\n").unwrap();
        let t = RunTable::read_csv(&path).unwrap();
        assert_eq!(t.column("y").unwrap(), &[1.0, 1.0]);
        std::fs::write(&path, "time,y\n0,abc\n").unwrap();
        let e = format!("{:#}", RunTable::read_csv(&path).unwrap_err());
        assert!(e.contains("row 2, column y"), "{e}");
    }
}
