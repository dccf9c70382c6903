//! fmpy-compatible CSV results.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::pipe::{RowPipe, RowSink, finish_through, record_through, write_err};
use super::{CELL, FLUSH_INTERVAL, Layout, Observer, ObserverError, copy_cell, format_value};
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

/// Text written per `write` call: small enough that the formatted rows are still in the
/// cache when the kernel copies them (writing a 4096-row batch of 12 MB at once cost more
/// in that copy than the formatting), large enough that the calls cost nothing.
const WRITE_BYTES: usize = 128 * 1024;

struct CsvSink {
    file: File,
    kinds: Vec<ValueKind>,
    /// Per column: the last value's bits and its text, so an unchanged value (a flag, a
    /// held output, a constant) is copied instead of formatted again.
    last: Vec<Cached>,
    /// The text being assembled; always longer than what is written, so that each cell
    /// can be copied as a fixed [`CELL`] bytes (a few moves) instead of a `memcpy` call of
    /// its exact length, which cost more than the formatting.
    buf: Vec<u8>,
}

/// One column's last value and its CSV text.
#[derive(Clone, Copy)]
struct Cached {
    bits: u64,
    len: u8,
    text: [u8; CELL],
}

impl Cached {
    /// Nothing cached (`len` 0: every value's text has at least one byte).
    const EMPTY: Cached = Cached {
        bits: 0,
        len: 0,
        text: [0; CELL],
    };
}

/// Changed cells formatted before the first of them is copied into the row; see
/// [`CsvSink::write_rows`].
const GROUP: usize = 8;

/// Number-formatting buffers for one cell of a [`GROUP`].
#[derive(Default)]
struct CellText {
    real: zmij::Buffer,
    int: itoa::Buffer,
}

impl RowSink for CsvSink {
    /// Formats the rows and writes them in [`WRITE_BYTES`] pieces.
    ///
    /// The changed cells of a row are formatted [`GROUP`] at a time, each into its own
    /// buffer, and only then copied into the row (and the column cache): a cell's text read
    /// back right after the formatter stored it cannot be forwarded from the CPU's store
    /// buffer (the loads span several of its stores), and in a profile most of this
    /// function's own samples sat on those loads. Formatting the next cells in between
    /// gives the stores time to reach the cache. Measured gain (with [`copy_cell`]) is
    /// small: about 0.05 µs of 4.1 µs a row for CSV alone, 0.15 µs of 6.9 µs for CSV +
    /// MCAP (bench `observers`, best of three on one core); zmij's own digit moves and
    /// the kernel's page-cache copy are most of what is left.
    fn write_rows(&mut self, rows: &[f64], width: usize) -> std::io::Result<()> {
        // A row is at most `width` cells, their commas and a newline; the slack lets the
        // last cell's fixed-size copy run past its end.
        let need = WRITE_BYTES + width * (CELL + 1) + 1 + CELL;
        if self.buf.len() < need {
            self.buf.resize(need, 0);
        }
        let buf = &mut self.buf[..];
        let mut pos = 0;
        let mut cells: [CellText; GROUP] = Default::default();
        for row in rows.chunks_exact(width) {
            let mut col = 0;
            while col < width {
                // Format the next (up to) GROUP changed cells from `col` on…
                let first = col;
                let mut texts: [&[u8]; GROUP] = [&[]; GROUP];
                let mut changed = [usize::MAX; GROUP];
                let mut used = 0;
                let mut slots = cells.iter_mut();
                while col < width && used < GROUP {
                    let (v, last) = (row[col], &self.last[col]);
                    if v.to_bits() != last.bits || last.len == 0 {
                        let slot = slots.next().expect("GROUP slots");
                        texts[used] =
                            format_value(&mut slot.real, &mut slot.int, self.kinds[col], v);
                        changed[used] = col;
                        used += 1;
                    }
                    col += 1;
                }
                // …then copy the cells `first..col` into the row.
                let mut k = 0;
                for (c, last) in self.last[first..col].iter_mut().enumerate() {
                    let c = first + c;
                    if c > 0 {
                        buf[pos] = b',';
                        pos += 1;
                    }
                    let cell: &mut [u8; CELL] =
                        (&mut buf[pos..pos + CELL]).try_into().expect("CELL bytes");
                    if changed[k] == c {
                        let n = copy_cell(cell, &mut last.text, texts[k]);
                        last.len = n as u8;
                        last.bits = row[c].to_bits();
                        pos += n;
                        // Past the last changed cell `changed[k]` is `usize::MAX` (or,
                        // at a full group, that last cell, which ends the group).
                        k = (k + 1).min(GROUP - 1);
                    } else {
                        cell.copy_from_slice(&last.text);
                        pos += usize::from(last.len);
                    }
                }
            }
            buf[pos] = b'\n';
            pos += 1;
            if pos >= WRITE_BYTES {
                self.file.write_all(&buf[..pos])?;
                pos = 0;
            }
        }
        // Whole lines only, and nothing left waiting in user space.
        self.file.write_all(&buf[..pos])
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
            last: vec![Cached::EMPTY; kinds.len()],
            kinds,
            buf: Vec::new(),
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
        record_through(self.pipe.as_mut(), &self.path, time, values)
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        finish_through(self.pipe.as_mut())
    }
}
