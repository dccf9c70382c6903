//! The hand-over between the simulation thread and a result writer thread.
//!
//! Formatting numbers and compressing them is most of what recording costs, so the file
//! observers do neither on the simulation thread: `record` only copies the row's values
//! into a batch, and full batches go to a writer thread that owns the file. About once a
//! flush interval the pipe hands over what it has and waits until the writer has written
//! (and flushed) it, so a killed run leaves a file that lags the run by at most the
//! interval, and every flushed part of it is complete (whole CSV lines, whole MCAP chunks).

use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::ObserverError;

/// At most this many rows are handed to the writer in one message.
pub const BATCH_ROWS: usize = 4096;

/// Values (f64) per batch: 128 KiB (90 rows of the 3-dof loop's 182 values), so a batch
/// is still in the cache when the writer formats it, beside the FMUs' own data when all
/// threads share one core. With 4096 rows (6 MB a batch) the batches missed the cache,
/// their fresh pages cost system time, and a short run's rows waited for the end to be
/// written; on one core 128 KiB batches cost about 0.4 µs a row less for CSV + MCAP than
/// 512 KiB ones (the writers' share of a 10 s run, best of 5).
const BATCH_VALUES: usize = 16 * 1024;

/// What a writer thread does with the rows: `[time, v1, v2, …]` per row, row-major.
pub(crate) trait RowSink: Send + 'static {
    fn write_rows(&mut self, rows: &[f64], width: usize) -> std::io::Result<()>;
    /// Make everything written so far durable against a kill of the process.
    fn flush(&mut self) -> std::io::Result<()>;
    /// Close the file properly (called once, after the last rows).
    fn finish(&mut self) -> std::io::Result<()>;
}

enum Message {
    Rows(Vec<f64>),
    /// Reply once everything sent before has been written and flushed.
    Flush(SyncSender<()>),
}

struct Worker {
    tx: SyncSender<Message>,
    /// Emptied batches come back for reuse.
    recycled: Receiver<Vec<f64>>,
    /// Batches allocated so far (at most [`BATCHES`]).
    batches: usize,
    handle: JoinHandle<std::io::Result<()>>,
}

/// Batches in circulation per writer: one being filled, up to [`QUEUE`] waiting, one being
/// written. Once all exist, `record` waits for the writer to hand one back rather than
/// allocate another: a fresh batch is fresh pages, and the kernel's clearing them and
/// their page faults cost as much as the copy into them.
const BATCHES: usize = QUEUE + 2;

/// Batches waiting for the writer at most.
const QUEUE: usize = 4;

/// Copies rows on the simulation thread and writes them on a writer thread.
pub(crate) struct RowPipe {
    path: PathBuf,
    slots: Vec<usize>,
    /// Values per batch (whole rows).
    batch_len: usize,
    batch: Vec<f64>,
    rows_since_check: u32,
    last_flush: Instant,
    flush_interval: Duration,
    worker: Option<Worker>,
    /// The writer's error, kept so that later calls report it again.
    failed: Option<String>,
}

impl RowPipe {
    /// Starts the writer thread; `slots` are the value-store slots recorded after `time`.
    pub fn start(
        path: &Path,
        name: &str,
        slots: Vec<usize>,
        flush_interval: Duration,
        mut sink: impl RowSink,
    ) -> Result<RowPipe, ObserverError> {
        let width = 1 + slots.len();
        let batch_len = (BATCH_VALUES / width).clamp(16, BATCH_ROWS) * width;
        let (tx, rx) = sync_channel::<Message>(QUEUE);
        let (recycle_tx, recycled) = sync_channel::<Vec<f64>>(BATCHES);
        let handle = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                for message in rx {
                    match message {
                        Message::Rows(mut rows) => {
                            sink.write_rows(&rows, width)?;
                            rows.clear();
                            let _ = recycle_tx.try_send(rows);
                        }
                        Message::Flush(ack) => {
                            sink.flush()?;
                            let _ = ack.send(());
                        }
                    }
                }
                sink.finish()
            })
            .map_err(|e| write_err(path, e))?;
        Ok(RowPipe {
            path: path.to_owned(),
            slots,
            batch_len,
            batch: Vec::with_capacity(batch_len),
            rows_since_check: 0,
            last_flush: Instant::now(),
            flush_interval,
            worker: Some(Worker {
                tx,
                recycled,
                batches: 1,
                handle,
            }),
            failed: None,
        })
    }

    pub fn record(&mut self, time: f64, values: &[f64]) -> Result<(), ObserverError> {
        if let Some(e) = &self.failed {
            return Err(write_err(&self.path, e));
        }
        self.batch.push(time);
        self.batch.extend(self.slots.iter().map(|&s| values[s]));
        if self.batch.len() >= self.batch_len {
            self.send_batch(true)?;
        }
        // Reading the clock every row would cost as much as the copy; every 64 rows is
        // still far more often than a one-second interval needs.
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

    /// Hands the batch to the writer; with `refill`, takes an empty one for the next rows.
    fn send_batch(&mut self, refill: bool) -> Result<(), ObserverError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let Some(w) = &mut self.worker else {
            return Ok(());
        };
        let full = std::mem::take(&mut self.batch);
        if w.tx.send(Message::Rows(full)).is_err() {
            return Err(self.worker_failed());
        }
        if !refill {
            return Ok(());
        }
        let next = match w.recycled.try_recv() {
            Ok(batch) => batch,
            Err(_) if w.batches < BATCHES => {
                w.batches += 1;
                Vec::with_capacity(self.batch_len)
            }
            // A writer that stopped drops its end of the channel: report its error.
            Err(_) => match w.recycled.recv() {
                Ok(batch) => batch,
                Err(_) => return Err(self.worker_failed()),
            },
        };
        self.batch = next;
        Ok(())
    }

    /// Hands over every row recorded so far and waits until the writer has flushed them.
    pub fn flush(&mut self) -> Result<(), ObserverError> {
        self.send_batch(true)?;
        self.last_flush = Instant::now();
        let Some(w) = &self.worker else {
            return Ok(());
        };
        let (ack_tx, ack_rx) = sync_channel(1);
        if w.tx.send(Message::Flush(ack_tx)).is_err() || ack_rx.recv().is_err() {
            return Err(self.worker_failed());
        }
        Ok(())
    }

    /// Writes the remaining rows, closes the file and joins the writer. Idempotent.
    pub fn finish(&mut self) -> Result<(), ObserverError> {
        if let Some(e) = &self.failed {
            return Err(write_err(&self.path, e));
        }
        self.send_batch(false)?;
        if let Some(w) = self.worker.take() {
            drop(w.tx);
            let result = join(w.handle);
            if let Err(e) = result {
                self.failed = Some(e.clone());
                return Err(write_err(&self.path, e));
            }
        }
        Ok(())
    }

    /// The writer stopped (a send or reply failed): collect its error.
    fn worker_failed(&mut self) -> ObserverError {
        let message = match self.worker.take() {
            Some(w) => match join(w.handle) {
                Err(e) => e,
                Ok(()) => "the writer thread stopped".to_owned(),
            },
            None => "the writer thread stopped".to_owned(),
        };
        self.failed = Some(message.clone());
        write_err(&self.path, message)
    }
}

fn join(handle: JoinHandle<std::io::Result<()>>) -> Result<(), String> {
    match handle.join() {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(e.to_string()),
        Err(_) => Err("the writer thread panicked".to_owned()),
    }
}

/// A run that ends with an error drops its observers without `finish`: keep the rows and
/// close the file properly.
impl Drop for RowPipe {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// An observer's `record` through the pipe its `start` opened (an error naming the file
/// when `start` has not run).
pub(crate) fn record_through(
    pipe: Option<&mut RowPipe>,
    path: &Path,
    time: f64,
    values: &[f64],
) -> Result<(), ObserverError> {
    match pipe {
        Some(pipe) => pipe.record(time, values),
        None => Err(write_err(path, "record called before start")),
    }
}

/// An observer's `finish`: closes the pipe; nothing to do for one never started.
pub(crate) fn finish_through(pipe: Option<&mut RowPipe>) -> Result<(), ObserverError> {
    pipe.map_or(Ok(()), RowPipe::finish)
}

pub(crate) fn write_err(path: &Path, e: impl ToString) -> ObserverError {
    ObserverError::Write {
        path: path.to_owned(),
        message: e.to_string(),
    }
}
