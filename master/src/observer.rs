//! Observers record the exchanged values at output intervals: CSV (fmpy-compatible), MCAP
//! (one JSON channel per component) and an in-memory recorder for tests.
//!
//! Observers are called only at output intervals, never inside the stepping loop, and get
//! the master's flat value store plus a [`Layout`] saying which slot is which variable, so
//! recording costs nothing per macro step that is not an output step.
//!
//! Both file observers flush about once a second of wall time, so a run killed midway
//! leaves files readable up to the last flush: CSV rows are complete lines, and the MCAP
//! writer closes its current chunk on flush (chunks are buffered in memory and written
//! whole, with seeking disabled), so a reader streaming the file gets every message up to
//! the last complete chunk even though the summary section is missing.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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

fn write_value(buf: &mut String, kind: ValueKind, v: f64) {
    match kind {
        ValueKind::Real => {
            if v.is_finite() {
                // Shortest round-trip form with exponents for very large or small
                // magnitudes; ryu does it several times faster than `{:?}`, and result
                // formatting is most of the master's per-row cost.
                buf.push_str(ryu::Buffer::new().format_finite(v));
            } else if v.is_nan() {
                buf.push_str("nan");
            } else if v > 0.0 {
                buf.push_str("inf");
            } else {
                buf.push_str("-inf");
            }
        }
        _ => buf.push_str(itoa::Buffer::new().format(v as i64)),
    }
}

/// fmpy-style CSV: header `time,component.variable,…` (quoted only where needed), one row
/// per output interval.
///
/// Rows are formatted into a memory buffer and written to the file whole, at flush time
/// (about once a second, or when the buffer passes [`CSV_BUFFER_LIMIT`]), so a killed run
/// leaves a file of complete rows — a half-written last line would break most CSV readers.
pub struct CsvObserver {
    path: PathBuf,
    file: Option<File>,
    vars: Vec<(usize, ValueKind)>,
    pending: String,
    last_flush: Instant,
    flush_interval: Duration,
}

/// Pending CSV text that triggers a write before the flush interval has passed.
pub const CSV_BUFFER_LIMIT: usize = 1 << 20;

impl CsvObserver {
    /// Flush at most this often (default [`FLUSH_INTERVAL`]; zero = after every row).
    pub fn with_flush_interval(mut self, interval: Duration) -> CsvObserver {
        self.flush_interval = interval;
        self
    }

    pub fn new(path: &Path) -> CsvObserver {
        CsvObserver {
            path: path.to_owned(),
            file: None,
            vars: Vec::new(),
            pending: String::new(),
            last_flush: Instant::now(),
            flush_interval: FLUSH_INTERVAL,
        }
    }

    fn err(&self, e: impl ToString) -> ObserverError {
        ObserverError::Write {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    fn write_pending(&mut self) -> Result<(), ObserverError> {
        let Some(file) = self.file.as_mut() else {
            return Ok(());
        };
        if let Err(e) = file.write_all(self.pending.as_bytes()) {
            return Err(self.err(e));
        }
        self.pending.clear();
        self.last_flush = Instant::now();
        Ok(())
    }
}

impl Observer for CsvObserver {
    fn start(&mut self, layout: &Layout) -> Result<(), ObserverError> {
        // The csv crate quotes the header names that need it; rows are plain numbers.
        let mut header = csv::WriterBuilder::new()
            .quote_style(csv::QuoteStyle::Necessary)
            .from_writer(Vec::new());
        let mut names = vec!["time".to_owned()];
        names.extend(layout.variables.iter().map(|v| layout.column_name(v)));
        header.write_record(&names).map_err(|e| self.err(e))?;
        let header = header.into_inner().map_err(|e| self.err(e))?;
        self.file = Some(File::create(&self.path).map_err(|e| self.err(e))?);
        self.pending = String::from_utf8_lossy(&header).into_owned();
        self.vars = layout.variables.iter().map(|v| (v.slot, v.kind)).collect();
        self.write_pending()
    }

    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError> {
        write_value(&mut self.pending, ValueKind::Real, time);
        for &(slot, kind) in &self.vars {
            self.pending.push(',');
            write_value(&mut self.pending, kind, values[slot]);
        }
        self.pending.push('\n');
        if self.pending.len() >= CSV_BUFFER_LIMIT
            || self.last_flush.elapsed() >= self.flush_interval
        {
            self.write_pending()?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        self.write_pending()?;
        if let Some(f) = self.file.take() {
            f.sync_all().map_err(|e| self.err(e))?;
        }
        Ok(())
    }
}

/// A run that ends with an error drops its observers without `finish`: keep its rows.
impl Drop for CsvObserver {
    fn drop(&mut self) {
        let _ = self.write_pending();
    }
}

/// JSON string literal (with quotes) for a key.
fn json_string(s: &str) -> String {
    serde_json::to_string(s).expect("strings serialize")
}

struct McapChannel {
    id: u16,
    /// `(slot, kind, "\"name\":")`.
    fields: Vec<(usize, ValueKind, String)>,
    sequence: u32,
}

/// MCAP results: one channel per component (topic = component name), JSON messages
/// `{"time": t, "<var>": value, …}` with a `jsonschema` schema, log time = simulation time
/// in ns. Uncompressed chunks of ~64 KiB.
pub struct McapObserver {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channels: Vec<McapChannel>,
    buf: String,
    last_flush: Instant,
    flush_interval: Duration,
}

impl McapObserver {
    /// Flush at most this often (default [`FLUSH_INTERVAL`]; zero = after every row).
    pub fn with_flush_interval(mut self, interval: Duration) -> McapObserver {
        self.flush_interval = interval;
        self
    }

    pub fn new(path: &Path) -> McapObserver {
        McapObserver {
            path: path.to_owned(),
            writer: None,
            channels: Vec::new(),
            buf: String::new(),
            last_flush: Instant::now(),
            flush_interval: FLUSH_INTERVAL,
        }
    }
    fn err(&self, e: impl ToString) -> ObserverError {
        ObserverError::Write {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }
}

impl Observer for McapObserver {
    fn start(&mut self, layout: &Layout) -> Result<(), ObserverError> {
        let file = File::create(&self.path).map_err(|e| self.err(e))?;
        let options = mcap::WriteOptions::new()
            .compression(None)
            .chunk_size(Some(64 * 1024))
            .use_chunks(true)
            .disable_seeking(true)
            .library(format!("exocosim {}", env!("CARGO_PKG_VERSION")));
        let mut w = options
            .create(BufWriter::new(file))
            .map_err(|e| self.err(e))?;
        for (ci, comp) in layout.components.iter().enumerate() {
            let vars: Vec<&LoggedVariable> = layout
                .variables
                .iter()
                .filter(|v| v.component == ci)
                .collect();
            if vars.is_empty() {
                continue;
            }
            let mut props = serde_json::Map::new();
            props.insert("time".into(), serde_json::json!({"type": "number"}));
            for v in &vars {
                let t = match v.kind {
                    ValueKind::Real => "number",
                    ValueKind::Boolean => "boolean",
                    _ => "integer",
                };
                props.insert(v.name.clone(), serde_json::json!({ "type": t }));
            }
            let schema = serde_json::json!({
                "type": "object",
                "title": comp,
                "properties": props,
            });
            let schema_id = w
                .add_schema(comp, "jsonschema", schema.to_string().as_bytes())
                .map_err(|e| self.err(e))?;
            let id = w
                .add_channel(schema_id, comp, "json", &BTreeMap::new())
                .map_err(|e| self.err(e))?;
            self.channels.push(McapChannel {
                id,
                fields: vars
                    .iter()
                    .map(|v| (v.slot, v.kind, format!(",{}:", json_string(&v.name))))
                    .collect(),
                sequence: 0,
            });
        }
        self.writer = Some(w);
        Ok(())
    }

    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError> {
        let w = self
            .writer
            .as_mut()
            .expect("McapObserver::start was called");
        let log_time = (time * 1e9).round().max(0.0) as u64;
        for ch in &mut self.channels {
            self.buf.clear();
            self.buf.push_str("{\"time\":");
            write_json_number(&mut self.buf, time);
            for (slot, kind, key) in &ch.fields {
                self.buf.push_str(key);
                let v = values[*slot];
                match kind {
                    ValueKind::Boolean => {
                        self.buf.push_str(if v != 0.0 { "true" } else { "false" })
                    }
                    ValueKind::Real => write_json_number(&mut self.buf, v),
                    _ => self.buf.push_str(itoa::Buffer::new().format(v as i64)),
                }
            }
            self.buf.push('}');
            ch.sequence = ch.sequence.wrapping_add(1);
            let header = mcap::records::MessageHeader {
                channel_id: ch.id,
                sequence: ch.sequence,
                log_time,
                publish_time: log_time,
            };
            if let Err(e) = w.write_to_known_channel(&header, self.buf.as_bytes()) {
                return Err(ObserverError::Write {
                    path: self.path.clone(),
                    message: e.to_string(),
                });
            }
        }
        if self.last_flush.elapsed() >= self.flush_interval {
            self.last_flush = Instant::now();
            w.flush().map_err(|e| ObserverError::Write {
                path: self.path.clone(),
                message: e.to_string(),
            })?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        if let Some(mut w) = self.writer.take() {
            w.finish().map_err(|e| self.err(e))?;
            let mut inner = w.into_inner();
            inner.flush().map_err(|e| self.err(e))?;
        }
        Ok(())
    }
}

/// JSON has no NaN or infinity; those become `null`.
fn write_json_number(buf: &mut String, v: f64) {
    if v.is_finite() {
        buf.push_str(ryu::Buffer::new().format_finite(v));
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
