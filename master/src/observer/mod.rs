//! Observers record the exchanged values at output intervals: CSV (fmpy-compatible), MCAP
//! (one typed ROS 2 / CDR channel per component, lz4-compressed chunks, optionally a
//! Foxglove 3-D view) and an in-memory recorder for tests.
//!
//! Observers are called only at output intervals, never inside the stepping loop, and get
//! the master's flat value store plus a [`Layout`] saying which slot is which variable, so
//! recording costs nothing per macro step that is not an output step. The file observers
//! only copy the row there; formatting, compression and I/O run on a writer thread each.
//!
//! Both file observers flush about once a second of wall time, so a run killed midway
//! leaves files readable up to the last flush: CSV rows are complete lines, and MCAP chunks
//! are closed and written whole at each flush, so a truncated MCAP loses at most its last
//! chunk, and [`recover`] gives it back its summary and footer. [`ResultFiles`] writes
//! results beside their targets and renames them on success, so a failed run never
//! destroys an earlier result.

mod cdr;
mod csv_file;
pub mod files;
pub mod foxglove;
mod mcap_chunks;
mod mcap_file;
mod pipe;

pub use self::csv_file::{CSV_BATCH_ROWS, CsvObserver};
pub use self::mcap_file::{CHUNK_SIZE, McapCompression, McapObserver, RecoverReport, recover};
pub use files::{KeptPartial, Overwrite, ResultFiles, partial_path};
pub use foxglove::{View, ViewChannel, ViewSpec};

use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::model_description::ValueKind;

/// How often file observers flush (wall time).
pub const FLUSH_INTERVAL: Duration = Duration::from_secs(1);

#[derive(Debug, thiserror::Error)]
pub enum ObserverError {
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
}

/// One recorded variable.
#[derive(Debug, Clone)]
pub struct LoggedVariable {
    pub component: usize,
    /// Variable name within its component.
    pub name: String,
    pub kind: ValueKind,
    /// Index into the value store passed to [`Observer::record`].
    pub slot: usize,
}

#[derive(Debug, Clone, Default)]
pub struct Layout {
    pub components: Vec<String>,
    pub variables: Vec<LoggedVariable>,
}

impl Layout {
    pub fn column_name(&self, v: &LoggedVariable) -> String {
        format!("{}.{}", self.components[v.component], v.name)
    }
}

pub trait Observer {
    fn start(&mut self, layout: &Layout) -> Result<(), ObserverError>;
    /// Records one output row; `values` is the full value store.
    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError>;
    fn finish(&mut self) -> Result<(), ObserverError>;
}

/// Creates the observer matching the file extension (`.csv` or `.mcap`).
pub fn for_path(path: &Path) -> Result<Box<dyn Observer>, ObserverError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "csv" => Ok(Box::new(CsvObserver::new(path))),
        "mcap" => Ok(Box::new(McapObserver::new(path))),
        _ => Err(ObserverError::Write {
            path: path.to_owned(),
            message: "unknown result format (use .csv or .mcap)".into(),
        }),
    }
}

/// `v` as CSV text, in `real` or `int` (or a constant): reals in their shortest
/// round-trip form (`0.001`, `-2.5e-7`, `1.5e20`), `nan`/`inf`/`-inf` for non-finite
/// ones, integers and booleans as integers.
fn format_value<'a>(
    real: &'a mut zmij::Buffer,
    int: &'a mut itoa::Buffer,
    kind: ValueKind,
    v: f64,
) -> &'a [u8] {
    let text: &str = match kind {
        // zmij: shortest round-trip digits (like ryu, and the same text) at a fraction
        // of ryu's cost; number formatting is most of what a CSV row costs.
        ValueKind::Real if v.is_finite() => real.format_finite(v),
        ValueKind::Real if v.is_nan() => "nan",
        ValueKind::Real if v > 0.0 => "inf",
        ValueKind::Real => "-inf",
        _ => int.format(v as i64),
    };
    text.as_bytes()
}

/// The longest CSV cell: `-2.2250738585072014e-308` (integers are at most 20 bytes).
const CELL: usize = 24;

/// Copies `text` (at most [`CELL`] bytes) to the start of both `out` and `copy` and
/// returns its length; bytes of both past the length may be overwritten.
///
/// The cell goes into the row and into the column's cache from the same registers, as two
/// overlapping fixed-size moves each (the first and the last 16, 8 or 4 bytes of `text`)
/// instead of a `memcpy` call of the exact length: copying the row's cell into the cache
/// used to read back bytes just stored with other sizes, which the CPU cannot forward from
/// its store buffer.
#[inline]
fn copy_cell(out: &mut [u8; CELL], copy: &mut [u8; CELL], text: &[u8]) -> usize {
    fn both_ends<const N: usize>(out: &mut [u8; CELL], copy: &mut [u8; CELL], text: &[u8]) {
        let n = text.len();
        let head: [u8; N] = text[..N].try_into().expect("N bytes");
        let tail: [u8; N] = text[n - N..].try_into().expect("N bytes");
        out[..N].copy_from_slice(&head);
        out[n - N..n].copy_from_slice(&tail);
        copy[..N].copy_from_slice(&head);
        copy[n - N..n].copy_from_slice(&tail);
    }
    let n = text.len();
    assert!(n <= CELL, "a CSV cell is at most {CELL} bytes");
    match n {
        16.. => both_ends::<16>(out, copy, text),
        8.. => both_ends::<8>(out, copy, text),
        4.. => both_ends::<4>(out, copy, text),
        _ => {
            for ((o, c), &t) in out.iter_mut().zip(copy.iter_mut()).zip(text) {
                *o = t;
                *c = t;
            }
        }
    }
    n
}

/// JSON has no NaN or infinity; those become `null`.
fn write_json_number(buf: &mut String, v: f64) {
    if v.is_finite() {
        buf.push_str(zmij::Buffer::new().format_finite(v));
    } else {
        buf.push_str("null");
    }
}

/// Keeps every recorded row in memory (tests, programmatic use).
#[derive(Debug, Default, Clone)]
pub struct MemoryObserver {
    pub columns: Vec<String>,
    pub slots: Vec<usize>,
    pub times: Vec<f64>,
    /// `rows[i][j]` = value of `columns[j]` at `times[i]`.
    pub rows: Vec<Vec<f64>>,
}

impl MemoryObserver {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }
}

impl Observer for MemoryObserver {
    fn start(&mut self, layout: &Layout) -> Result<(), ObserverError> {
        self.columns = layout
            .variables
            .iter()
            .map(|v| layout.column_name(v))
            .collect();
        self.slots = layout.variables.iter().map(|v| v.slot).collect();
        Ok(())
    }
    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError> {
        self.times.push(time);
        self.rows
            .push(self.slots.iter().map(|&s| values[s]).collect());
        Ok(())
    }
    fn finish(&mut self) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Lets a caller keep access to an observer after handing it to a run.
impl<O: Observer> Observer for std::rc::Rc<std::cell::RefCell<O>> {
    fn start(&mut self, layout: &Layout) -> Result<(), ObserverError> {
        self.borrow_mut().start(layout)
    }
    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError> {
        self.borrow_mut().record(time, values)
    }
    fn finish(&mut self) -> Result<(), ObserverError> {
        self.borrow_mut().finish()
    }
}
