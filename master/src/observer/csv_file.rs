//! fmpy-compatible CSV results.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::pipe::{RowPipe, RowSink, write_err};
use super::{FLUSH_INTERVAL, Layout, Observer, ObserverError, write_value};
use crate::model_description::ValueKind;

/// Rows handed to the writer in one message.
pub const CSV_BATCH_ROWS: usize = super::pipe::BATCH_ROWS;

/// fmpy-style CSV: header `time,component.variable,…` (quoted only where needed), one row
/// per output interval.
///
/// Rows are formatted and written on a writer thread (`observer::pipe`); about once a second
/// the observer waits until the writer has written everything, so a killed run leaves a
/// file of complete rows up to the last flush — a half-written last line would break most
/// CSV readers.
pub struct CsvObserver {
    path: PathBuf,
    flush_interval: Duration,
    pipe: Option<RowPipe>,
}

impl CsvObserver {
    pub fn new(path: &Path) -> CsvObserver {
        CsvObserver {
            path: path.to_owned(),
            flush_interval: FLUSH_INTERVAL,
            pipe: None,
        }
    }

    /// Flush at most this often (default [`FLUSH_INTERVAL`]; zero = after every row).
    pub fn with_flush_interval(mut self, interval: Duration) -> CsvObserver {
        self.flush_interval = interval;
        self
    }
}

struct CsvSink {
    file: File,
    kinds: Vec<ValueKind>,
    text: String,
}

impl RowSink for CsvSink {
    fn write_rows(&mut self, rows: &[f64], width: usize) -> std::io::Result<()> {
        self.text.clear();
        for row in rows.chunks_exact(width) {
            for (i, (&v, &kind)) in row.iter().zip(&self.kinds).enumerate() {
                if i > 0 {
                    self.text.push(',');
                }
                write_value(&mut self.text, kind, v);
            }
            self.text.push('\n');
        }
        // One write per batch of whole lines: unbuffered, so nothing waits in user space.
        self.file.write_all(self.text.as_bytes())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
    fn finish(&mut self) -> std::io::Result<()> {
        self.file.flush()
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
        header
            .write_record(&names)
            .map_err(|e| write_err(&self.path, e))?;
        let header = header.into_inner().map_err(|e| write_err(&self.path, e))?;
        let mut file = File::create(&self.path).map_err(|e| write_err(&self.path, e))?;
        file.write_all(&header)
            .map_err(|e| write_err(&self.path, e))?;
        let mut kinds = vec![ValueKind::Real];
        kinds.extend(layout.variables.iter().map(|v| v.kind));
        let sink = CsvSink {
            file,
            kinds,
            text: String::new(),
        };
        let slots = layout.variables.iter().map(|v| v.slot).collect();
        self.pipe = Some(RowPipe::start(
            &self.path,
            "csv-writer",
            slots,
            self.flush_interval,
            sink,
        )?);
        Ok(())
    }

    fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError> {
        match self.pipe.as_mut() {
            Some(pipe) => pipe.record(time, values),
            None => Err(write_err(&self.path, "record called before start")),
        }
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        match &mut self.pipe {
            Some(p) => p.finish(),
            None => Ok(()),
        }
    }
}
