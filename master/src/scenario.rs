//! Scenarios (timed events on variables) and input signals (CSV time series).
//!
//! # Scenario file format
//!
//! YAML (`.yaml`/`.yml`), JSON (`.json`) or TOML (`.toml`), chosen by extension, with one
//! list `events`:
//!
//! ```yaml
//! events:
//!   - time: 0.5                        # simulation time [s]
//!     variable: motor.current_command  # component.variable (a Motor FMU input) [A]
//!     action: override                 # override | bias | reset | set
//!     value: 2.0                       # not used by reset
//! ```
//!
//! * `override` replaces the variable's value from `time` on: for an input, the value the
//!   component receives instead of its connection or start value; for an output, the value
//!   that consumers and result files see.
//! * `bias` adds `value` to the same quantity (connection value or FMU output).
//! * `reset` removes an override or bias.
//! * `set` writes the value once into the FMU (tunable parameters, unconnected inputs).
//!
//! An event takes effect at the first macro step that starts at or after its time (before
//! that step's inputs are set); the result row at exactly that time was recorded at the
//! end of the previous step and still shows the old value. In TOML the list is written
//! `[[events]]`.
//!
//! # Input signal CSV
//!
//! First column `time` (strictly increasing), then one column per `component.variable`.
//! Values between rows are linearly interpolated for Real variables, or held (zero-order
//! hold) with [`Interpolation::Hold`] and always for Integer/Boolean variables. Before the
//! first row the first value holds, after the last row the last value.

use std::path::Path;

use serde::Deserialize;

#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("{path}: {message}")]
    File { path: String, message: String },
}

fn file_err(path: &Path, message: impl Into<String>) -> ScenarioError {
    ScenarioError::File {
        path: path.display().to_string(),
        message: message.into(),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActionKind {
    Override,
    Bias,
    Reset,
    Set,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Event {
    pub time: f64,
    pub variable: String,
    pub action: ActionKind,
    #[serde(default)]
    pub value: Option<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub events: Vec<Event>,
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| file_err(path, e.to_string()))?;
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let mut s: Scenario = match ext.as_str() {
            "json" => serde_json::from_str(&text).map_err(|e| file_err(path, e.to_string()))?,
            "toml" => toml::from_str(&text).map_err(|e| file_err(path, e.to_string()))?,
            "yaml" | "yml" => {
                serde_yaml::from_str(&text).map_err(|e| file_err(path, e.to_string()))?
            }
            _ => {
                return Err(file_err(
                    path,
                    "unknown scenario format (use .yaml, .yml, .json or .toml)",
                ));
            }
        };
        for (i, e) in s.events.iter().enumerate() {
            if !e.time.is_finite() {
                return Err(file_err(
                    path,
                    format!("event {}: time is not finite", i + 1),
                ));
            }
            if e.action != ActionKind::Reset && e.value.is_none() {
                return Err(file_err(
                    path,
                    format!(
                        "event {} ({}): action {:?} needs a value",
                        i + 1,
                        e.variable,
                        e.action
                    ),
                ));
            }
        }
        // Stable: events at the same time keep file order.
        s.events.sort_by(|a, b| a.time.total_cmp(&b.time));
        Ok(s)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Straight line between neighbouring rows.
    #[default]
    Linear,
    /// Zero-order hold: the value of the last row at or before `t`.
    Hold,
}

/// A CSV time series of input signals.
#[derive(Debug, Clone)]
pub struct InputTable {
    pub columns: Vec<String>,
    pub times: Vec<f64>,
    /// `values[column][row]`.
    pub values: Vec<Vec<f64>>,
}

impl InputTable {
    pub fn load(path: &Path) -> Result<InputTable, ScenarioError> {
        let mut r = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| file_err(path, e.to_string()))?;
        let headers = r
            .headers()
            .map_err(|e| file_err(path, e.to_string()))?
            .clone();
        if headers.get(0) != Some("time") {
            return Err(file_err(path, "the first column must be named 'time'"));
        }
        let columns: Vec<String> = headers.iter().skip(1).map(str::to_owned).collect();
        let mut times = Vec::new();
        let mut values = vec![Vec::new(); columns.len()];
        for (row, rec) in r.records().enumerate() {
            let line = row + 2;
            let rec = rec.map_err(|e| file_err(path, format!("line {line}: {e}")))?;
            let parse = |i: usize| -> Result<f64, ScenarioError> {
                let s = rec.get(i).unwrap_or("");
                match s {
                    "true" => Ok(1.0),
                    "false" => Ok(0.0),
                    _ => s.parse::<f64>().map_err(|_| {
                        file_err(path, format!("line {line}: \"{s}\" is not a number"))
                    }),
                }
            };
            let t = parse(0)?;
            // NaN compares false with everything, so it must be refused on its own: a NaN
            // time would make every later row "increase" and break the interpolation.
            if !t.is_finite() {
                return Err(file_err(
                    path,
                    format!("line {line}: time {t} is not a finite number"),
                ));
            }
            if let Some(&p) = times.last()
                && t <= p
            {
                return Err(file_err(
                    path,
                    format!(
                        "line {line}: time {t} does not increase (the previous row has {p}); \
                         times must be strictly increasing"
                    ),
                ));
            }
            times.push(t);
            for (c, col) in values.iter_mut().enumerate() {
                col.push(parse(c + 1)?);
            }
        }
        if times.is_empty() {
            return Err(file_err(path, "no data rows"));
        }
        Ok(InputTable {
            columns,
            times,
            values,
        })
    }

    /// Index of the last row with `times[i] <= t`, searching forward from `hint` (the
    /// simulation moves forward, so this is amortised O(1)).
    pub fn row_at(&self, t: f64, hint: &mut usize) -> usize {
        if *hint >= self.times.len() || self.times[*hint] > t {
            *hint = 0;
        }
        while *hint + 1 < self.times.len() && self.times[*hint + 1] <= t {
            *hint += 1;
        }
        *hint
    }

    pub fn value(
        &self,
        column: usize,
        t: f64,
        interpolation: Interpolation,
        hint: &mut usize,
    ) -> f64 {
        let col = &self.values[column];
        if t <= self.times[0] {
            return col[0];
        }
        let i = self.row_at(t, hint);
        if i + 1 >= self.times.len() || interpolation == Interpolation::Hold {
            return col[i];
        }
        let (t0, t1) = (self.times[i], self.times[i + 1]);
        col[i] + (col[i + 1] - col[i]) * (t - t0) / (t1 - t0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_text(text: &str) -> Result<InputTable, ScenarioError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("signals.csv");
        std::fs::write(&path, text).unwrap();
        InputTable::load(&path)
    }

    #[test]
    fn bad_time_rows_are_refused_naming_file_and_line() {
        for (text, line, what) in [
            ("time,c.u\n0,1\nnan,2\n1,3\n", 3, "not a finite number"),
            ("time,c.u\n0,1\nNaN,2\n", 3, "not a finite number"),
            ("time,c.u\n0,1\n0.5,2\ninf,3\n", 4, "not a finite number"),
            ("time,c.u\n0,1\n1,2\n0.5,3\n", 4, "does not increase"),
            ("time,c.u\n0,1\n0,2\n", 3, "does not increase"),
        ] {
            let e = load_text(text).unwrap_err().to_string();
            assert!(e.contains("signals.csv"), "{e}");
            assert!(e.contains(&format!("line {line}:")), "{text:?}: {e}");
            assert!(e.contains(what), "{text:?}: {e}");
        }
        let ok = load_text("time,c.u\n0,1\n0.5,2\n").unwrap();
        assert_eq!(ok.times, vec![0.0, 0.5]);
    }

    #[test]
    fn interpolation_holds_outside_the_table_and_rewinds() {
        let t = InputTable {
            columns: vec!["c.u".into()],
            times: vec![1.0, 2.0, 4.0],
            values: vec![vec![10.0, 20.0, 0.0]],
        };
        let mut hint = 0;
        let lin = Interpolation::Linear;
        assert_eq!(t.value(0, 0.0, lin, &mut hint), 10.0);
        assert_eq!(t.value(0, 1.5, lin, &mut hint), 15.0);
        assert_eq!(t.value(0, 3.0, lin, &mut hint), 10.0);
        assert_eq!(t.value(0, 9.0, lin, &mut hint), 0.0);
        assert_eq!(
            t.value(0, 1.5, Interpolation::Hold, &mut hint),
            10.0,
            "rewinds"
        );
        assert_eq!(t.value(0, 2.0, Interpolation::Hold, &mut hint), 20.0);
    }
}
