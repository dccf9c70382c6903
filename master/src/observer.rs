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
/// Formatting numbers is most of what recording costs, so it happens on a writer thread:
/// `record` only copies the row's values into a batch, and full batches go to the writer,
/// which formats and writes them. About once a second (the flush interval) the observer
/// hands over what it has and waits until the writer has written it, so a killed run leaves
/// a file of complete rows up to the last flush — a half-written last line would break most
/// CSV readers — and the file never lags the run by more than the interval.
pub struct CsvObserver {
    path: PathBuf,
    /// Values per row: time plus one per recorded variable.
    width: usize,
    slots: Vec<usize>,
    batch: Vec<f64>,
    rows_since_check: u32,
    last_flush: Instant,
    flush_interval: Duration,
    writer: Option<CsvWriterThread>,
}

/// Rows handed to the writer in one message.
pub const CSV_BATCH_ROWS: usize = 4096;

enum CsvMessage {
    /// Row-major values, `width` per row.
    Rows(Vec<f64>),
    /// Reply once everything sent before has been written.
    Flush(std::sync::mpsc::SyncSender<()>),
}

struct CsvWriterThread {
    tx: std::sync::mpsc::SyncSender<CsvMessage>,
    /// Emptied batches come back for reuse.
    recycled: std::sync::mpsc::Receiver<Vec<f64>>,
    handle: std::thread::JoinHandle<std::io::Result<()>>,
}

impl CsvObserver {
    /// Flush at most this often (default [`FLUSH_INTERVAL`]; zero = after every row).
    pub fn with_flush_interval(mut self, interval: Duration) -> CsvObserver {
        self.flush_interval = interval;
        self
    }

    pub fn new(path: &Path) -> CsvObserver {
        CsvObserver {
            path: path.to_owned(),
            width: 1,
            slots: Vec::new(),
            batch: Vec::new(),
            rows_since_check: 0,
            last_flush: Instant::now(),
            flush_interval: FLUSH_INTERVAL,
            writer: None,
        }
    }

    fn err(&self, e: impl ToString) -> ObserverError {
        ObserverError::Write {
            path: self.path.clone(),
            message: e.to_string(),
        }
    }

    /// The writer stopped (its send or reply failed): collect its I/O error.
    fn writer_failed(&mut self) -> ObserverError {
        match self.writer.take().map(|w| w.handle.join()) {
            Some(Ok(Err(e))) => self.err(e),
            Some(Err(_)) => self.err("the CSV writer thread panicked"),
            _ => self.err("the CSV writer thread stopped"),
        }
    }

    fn send_batch(&mut self) -> Result<(), ObserverError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let Some(w) = &self.writer else {
            return Ok(());
        };
        let next = w
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(self.batch.capacity()));
        let full = std::mem::replace(&mut self.batch, next);
        if w.tx.send(CsvMessage::Rows(full)).is_err() {
            return Err(self.writer_failed());
        }
        Ok(())
    }

    /// Hand over every row recorded so far and wait until the writer has written them.
    fn flush(&mut self) -> Result<(), ObserverError> {
        self.send_batch()?;
        self.last_flush = Instant::now();
        let Some(w) = &self.writer else {
            return Ok(());
        };
        let (ack_tx, ack_rx) = std::sync::mpsc::sync_channel(1);
        if w.tx.send(CsvMessage::Flush(ack_tx)).is_err() || ack_rx.recv().is_err() {
            return Err(self.writer_failed());
        }
        Ok(())
    }

    fn stop_writer(&mut self) -> Result<(), ObserverError> {
        self.flush()?;
        if let Some(w) = self.writer.take() {
            drop(w.tx);
            match w.handle.join() {
                Ok(Ok(())) => {}
                Ok(Err(e)) => return Err(self.err(e)),
                Err(_) => return Err(self.err("the CSV writer thread panicked")),
            }
        }
        Ok(())
    }
}

/// The writer thread: formats row batches and appends them to the file.
fn csv_writer(
    mut file: File,
    kinds: Vec<ValueKind>,
    rx: std::sync::mpsc::Receiver<CsvMessage>,
    recycle: std::sync::mpsc::SyncSender<Vec<f64>>,
) -> std::io::Result<()> {
    let width = kinds.len();
    let mut text = String::new();
    for message in rx {
        match message {
            CsvMessage::Rows(mut rows) => {
                text.clear();
                for row in rows.chunks_exact(width) {
                    for (i, (&v, &kind)) in row.iter().zip(&kinds).enumerate() {
                        if i > 0 {
                            text.push(',');
                        }
                        write_value(&mut text, kind, v);
                    }
                    text.push('\n');
                }
                file.write_all(text.as_bytes())?;
                rows.clear();
                let _ = recycle.try_send(rows);
            }
            CsvMessage::Flush(ack) => {
                let _ = ack.send(());
            }
        }
    }
    Ok(())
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
        let mut file = File::create(&self.path).map_err(|e| self.err(e))?;
        file.write_all(&header).map_err(|e| self.err(e))?;
        self.slots = layout.variables.iter().map(|v| v.slot).collect();
        self.width = 1 + self.slots.len();
        self.batch = Vec::with_capacity(CSV_BATCH_ROWS * self.width);
        let mut kinds = vec![ValueKind::Real];
        kinds.extend(layout.variables.iter().map(|v| v.kind));
        let (tx, rx) = std::sync::mpsc::sync_channel(4);
        let (recycle_tx, recycled) = std::sync::mpsc::sync_channel(4);
        let handle = std::thread::Builder::new()
            .name("csv-writer".into())
            .spawn(move || csv_writer(file, kinds, rx, recycle_tx))
            .map_err(|e| self.err(e))?;
        self.writer = Some(CsvWriterThread {
            tx,
            recycled,
            handle,
        });
        self.last_flush = Instant::now();
        Ok(())
    }

    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError> {
        self.batch.push(time);
        self.batch.extend(self.slots.iter().map(|&s| values[s]));
        if self.batch.len() >= CSV_BATCH_ROWS * self.width {
            self.send_batch()?;
        }
        // Reading the clock every row would cost as much as the copy; every 64 rows is
        // still far more often than the one-second interval needs.
        self.rows_since_check += 1;
        if self.flush_interval.is_zero()
            || (self.rows_since_check >= 64 && self.last_flush.elapsed() >= self.flush_interval)
        {
            self.rows_since_check = 0;
            self.flush()?;
        } else if self.rows_since_check >= 64 {
            self.rows_since_check = 0;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        self.stop_writer()
    }
}

/// A run that ends with an error drops its observers without `finish`: keep its rows.
impl Drop for CsvObserver {
    fn drop(&mut self) {
        let _ = self.stop_writer();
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
