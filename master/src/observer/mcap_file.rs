//! MCAP results: zstd-compressed chunks, closed at least once a second, so that a file cut
//! short by a kill loses at most its last chunk; [`recover`] rewrites such a file with
//! its summary and footer.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::foxglove::{View, ViewSpec};
use super::pipe::{RowPipe, RowSink, write_err};
use super::{FLUSH_INTERVAL, Layout, LoggedVariable, Observer, ObserverError, write_json_number};
use crate::model_description::ValueKind;

/// Uncompressed bytes after which a chunk is closed (and written).
///
/// Larger chunks compress better; smaller ones lose less when the process is killed. At
/// 1 MiB the zstd ratio on result rows is within a few per cent of 4 MiB's.
pub const CHUNK_SIZE: usize = 1 << 20;

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum McapCompression {
    /// zstd at level 1: about as fast as lz4 on these rows and markedly smaller.
    #[default]
    Zstd,
    Lz4,
    None,
}

struct Channel {
    id: u16,
    /// `(row column, kind, ",\"name\":")`.
    fields: Vec<(usize, ValueKind, String)>,
    sequence: u32,
}

/// MCAP results: one channel per component (topic = component name), JSON messages
/// `{"time": t, "<var>": value, …}` with a `jsonschema` schema, log time = simulation time
/// in ns; optionally a Foxglove [`View`] (frames, scene, joint states, signals).
///
/// Messages are formatted and compressed on a writer thread. A chunk is closed when it
/// holds [`CHUNK_SIZE`] bytes or at the flush interval, whichever comes first, and is
/// then written whole and flushed, so the file on disk always ends with complete chunks
/// (plus at most a partial one being written).
pub struct McapObserver {
    path: PathBuf,
    flush_interval: Duration,
    compression: McapCompression,
    view: Option<ViewSpec>,
    pipe: Option<RowPipe>,
}

impl McapObserver {
    pub fn new(path: &Path) -> McapObserver {
        McapObserver {
            path: path.to_owned(),
            flush_interval: FLUSH_INTERVAL,
            compression: McapCompression::default(),
            view: None,
            pipe: None,
        }
    }

    /// Flush at most this often (default [`FLUSH_INTERVAL`]; zero = after every row).
    pub fn with_flush_interval(mut self, interval: Duration) -> McapObserver {
        self.flush_interval = interval;
        self
    }

    pub fn with_compression(mut self, compression: McapCompression) -> McapObserver {
        self.compression = compression;
        self
    }

    /// Also write the Foxglove view the spec describes (checked against the recorded
    /// variables at `start`).
    pub fn with_view(mut self, spec: ViewSpec) -> McapObserver {
        self.view = Some(spec);
        self
    }
}

struct ViewChannels {
    view: View,
    ids: Vec<u16>,
    sequences: Vec<u32>,
}

struct McapSink {
    /// `None` once finished.
    writer: Option<mcap::Writer<BufWriter<File>>>,
    channels: Vec<Channel>,
    view: Option<ViewChannels>,
    buf: String,
    view_buf: String,
    chunk_bytes: usize,
}

fn io_err(e: impl ToString) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

impl McapSink {
    fn writer(&mut self) -> std::io::Result<&mut mcap::Writer<BufWriter<File>>> {
        self.writer
            .as_mut()
            .ok_or_else(|| io_err("the MCAP file is already finished"))
    }

    fn close_chunk(&mut self) -> std::io::Result<()> {
        // Finishes the open chunk (written whole: seeking is off) and flushes the file.
        self.writer()?.flush().map_err(io_err)?;
        self.chunk_bytes = 0;
        Ok(())
    }
}

impl RowSink for McapSink {
    fn write_rows(&mut self, rows: &[f64], width: usize) -> std::io::Result<()> {
        let writer = self
            .writer
            .as_mut()
            .ok_or_else(|| io_err("the MCAP file is already finished"))?;
        for row in rows.chunks_exact(width) {
            let time = row[0];
            let log_time = (time * 1e9).round().max(0.0) as u64;
            for ch in &mut self.channels {
                self.buf.clear();
                self.buf.push_str("{\"time\":");
                write_json_number(&mut self.buf, time);
                for (col, kind, key) in &ch.fields {
                    self.buf.push_str(key);
                    let v = row[*col];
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
                writer
                    .write_to_known_channel(&header, self.buf.as_bytes())
                    .map_err(io_err)?;
                self.chunk_bytes += self.buf.len() + 31;
            }
            if let Some(v) = &mut self.view {
                let mut failed = None;
                let chunk_bytes = &mut self.chunk_bytes;
                let (ids, sequences) = (&v.ids, &mut v.sequences);
                v.view.messages(row, &mut self.view_buf, |i, json| {
                    sequences[i] = sequences[i].wrapping_add(1);
                    let header = mcap::records::MessageHeader {
                        channel_id: ids[i],
                        sequence: sequences[i],
                        log_time,
                        publish_time: log_time,
                    };
                    if let Err(e) = writer.write_to_known_channel(&header, json.as_bytes()) {
                        failed.get_or_insert(e);
                    }
                    *chunk_bytes += json.len() + 31;
                });
                if let Some(e) = failed {
                    return Err(io_err(e));
                }
            }
            if self.chunk_bytes >= CHUNK_SIZE {
                writer.flush().map_err(io_err)?;
                self.chunk_bytes = 0;
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.close_chunk()
    }

    fn finish(&mut self) -> std::io::Result<()> {
        if let Some(mut w) = self.writer.take() {
            w.finish().map_err(io_err)?;
            let mut file = w.into_inner();
            file.flush()?;
        }
        Ok(())
    }
}

/// The variables of one component, as row columns.
fn component_fields(layout: &Layout, component: usize) -> Vec<(usize, &LoggedVariable)> {
    layout
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.component == component)
        .map(|(i, v)| (i + 1, v))
        .collect()
}

impl Observer for McapObserver {
    fn start(&mut self, layout: &Layout) -> Result<(), ObserverError> {
        let view = self
            .view
            .as_ref()
            .map(|spec| View::new(spec, layout))
            .transpose()
            .map_err(|e| write_err(&self.path, format!("Foxglove view: {e}")))?;
        let file = File::create(&self.path).map_err(|e| write_err(&self.path, e))?;
        let compression = match self.compression {
            McapCompression::Zstd => Some(mcap::Compression::Zstd),
            McapCompression::Lz4 => Some(mcap::Compression::Lz4),
            McapCompression::None => None,
        };
        let options = mcap::WriteOptions::new()
            .compression(compression)
            .compression_level(1)
            // Compress on this writer thread only: the machine's other cores run FMUs.
            .compression_threads(0)
            // Chunks are closed here (by size and by time), never by the writer on its own.
            .chunk_size(None)
            .use_chunks(true)
            .disable_seeking(true)
            .library(format!("exocosim {}", env!("CARGO_PKG_VERSION")));
        let mut w = options
            .create(BufWriter::with_capacity(256 * 1024, file))
            .map_err(|e| write_err(&self.path, e))?;
        let mut channels = Vec::new();
        for (ci, comp) in layout.components.iter().enumerate() {
            let vars = component_fields(layout, ci);
            if vars.is_empty() {
                continue;
            }
            let mut props = serde_json::Map::new();
            props.insert("time".into(), serde_json::json!({"type": "number"}));
            for (_, v) in &vars {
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
                .map_err(|e| write_err(&self.path, e))?;
            let id = w
                .add_channel(schema_id, comp, "json", &BTreeMap::new())
                .map_err(|e| write_err(&self.path, e))?;
            channels.push(Channel {
                id,
                fields: vars
                    .iter()
                    .map(|(col, v)| {
                        let key = serde_json::to_string(&v.name).expect("strings serialize");
                        (*col, v.kind, format!(",{key}:"))
                    })
                    .collect(),
                sequence: 0,
            });
        }
        let view = match view {
            None => None,
            Some(view) => {
                let mut ids = Vec::new();
                for (topic, name, schema) in view.channels() {
                    let schema_id = w
                        .add_schema(&name, "jsonschema", schema.to_string().as_bytes())
                        .map_err(|e| write_err(&self.path, e))?;
                    ids.push(
                        w.add_channel(schema_id, &topic, "json", &BTreeMap::new())
                            .map_err(|e| write_err(&self.path, e))?,
                    );
                }
                let sequences = vec![0; ids.len()];
                Some(ViewChannels {
                    view,
                    ids,
                    sequences,
                })
            }
        };
        // Schemas and channels go out at once in a chunk of their own, so a run killed
        // before its first flush still leaves a file that says what it would have held.
        w.flush().map_err(|e| write_err(&self.path, e))?;
        let sink = McapSink {
            writer: Some(w),
            channels,
            view,
            buf: String::new(),
            view_buf: String::new(),
            chunk_bytes: 0,
        };
        let slots = layout.variables.iter().map(|v| v.slot).collect();
        self.pipe = Some(RowPipe::start(
            &self.path,
            "mcap-writer",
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

/// What [`recover`] found.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecoverReport {
    pub messages: u64,
    pub channels: usize,
    pub schemas: usize,
    pub metadata: usize,
    pub attachments: usize,
    /// Why reading stopped before the end of the data section (`None`: the file was whole).
    pub stopped: Option<String>,
}

impl std::fmt::Display for RecoverReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} messages on {} channels ({} schemas, {} metadata, {} attachments)",
            self.messages, self.channels, self.schemas, self.metadata, self.attachments
        )?;
        match &self.stopped {
            Some(why) => write!(f, "; the rest was unreadable: {why}"),
            None => write!(f, "; the data section was complete"),
        }
    }
}

/// Rewrites an MCAP file that was cut short (a killed run) into a complete one: every
/// schema, channel, message, metadata and attachment record up to the first unreadable
/// record (usually the half-written last chunk), then the summary section and footer, so
/// indexed readers accept it. `output` may equal `input`: the result is written to a
/// temporary file beside the output and renamed over it only when it is complete.
pub fn recover(input: &Path, output: &Path) -> Result<RecoverReport, ObserverError> {
    let bytes = std::fs::read(input).map_err(|e| write_err(input, e))?;
    let tmp = super::files::temp_path(output);
    let result = recover_into(&bytes, input, &tmp);
    match result {
        Ok(report) => {
            std::fs::rename(&tmp, output).map_err(|e| write_err(output, e))?;
            Ok(report)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

fn recover_into(bytes: &[u8], input: &Path, tmp: &Path) -> Result<RecoverReport, ObserverError> {
    let mut reader = mcap::read::ChunkFlattener::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    )
    .map_err(|e| write_err(input, format!("not an MCAP file: {e}")))?;
    if !bytes.starts_with(mcap::MAGIC) {
        return Err(write_err(input, "not an MCAP file (no MCAP magic)"));
    }
    let mut report = RecoverReport::default();
    let (profile, library) = recovered_header(&mut reader, &mut report);
    let mut w = recovered_writer(tmp, profile, library)?;
    let mut ids = Renumbering::default();
    let records = if report.stopped.is_some() {
        None
    } else {
        Some(reader)
    };
    for record in records.into_iter().flatten() {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                report.stopped = Some(e.to_string());
                break;
            }
        };
        if !copy_record(&mut w, record, &mut ids, &mut report, tmp)? {
            break;
        }
    }
    w.finish().map_err(|e| write_err(tmp, e))?;
    let mut inner = w.into_inner();
    inner.flush().map_err(|e| write_err(tmp, e))?;
    inner.get_ref().sync_all().map_err(|e| write_err(tmp, e))?;
    Ok(report)
}

/// The recovered file's `(profile, library)`, from the header, which comes first. A file
/// cut inside its header still recovers, to a valid file without messages: `report.stopped`
/// then says why, and nothing further is read.
fn recovered_header(
    reader: &mut mcap::read::ChunkFlattener,
    report: &mut RecoverReport,
) -> (String, String) {
    use mcap::records::Record;
    match reader.next() {
        Some(Ok(Record::Header(h))) => {
            (h.profile, format!("{} (recovered by exocosim)", h.library))
        }
        other => {
            report.stopped = Some(match other {
                Some(Err(e)) => e.to_string(),
                _ => "the file ends before its header record".to_owned(),
            });
            (
                String::new(),
                format!("exocosim {} (recovered)", env!("CARGO_PKG_VERSION")),
            )
        }
    }
}

/// The writer of the recovered file at `tmp`, with the same compression the recorder uses.
fn recovered_writer(
    tmp: &Path,
    profile: String,
    library: String,
) -> Result<mcap::Writer<BufWriter<File>>, ObserverError> {
    let file = File::create(tmp).map_err(|e| write_err(tmp, e))?;
    mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(1)
        .compression_threads(0)
        .profile(profile)
        .library(library)
        .create(BufWriter::new(file))
        .map_err(|e| write_err(tmp, e))
}

/// Old ids → new ids: the writer assigns its own schema and channel ids, so every record
/// that refers to one is renumbered on the way through.
#[derive(Default)]
struct Renumbering {
    schemas: BTreeMap<u16, u16>,
    channels: BTreeMap<u16, u16>,
}

/// Copies one record into the recovered file and counts it in `report`. Returns `false`
/// where reading must stop: at the summary section (everything before it was read), or
/// at a record that refers to a schema or channel the file never defined (`report.stopped`
/// says which).
fn copy_record(
    w: &mut mcap::Writer<BufWriter<File>>,
    record: mcap::records::Record,
    ids: &mut Renumbering,
    report: &mut RecoverReport,
    tmp: &Path,
) -> Result<bool, ObserverError> {
    use mcap::records::Record;
    let werr = |e: mcap::McapError| write_err(tmp, e);
    match record {
        Record::Schema { header, data } => {
            if let std::collections::btree_map::Entry::Vacant(slot) = ids.schemas.entry(header.id) {
                slot.insert(
                    w.add_schema(&header.name, &header.encoding, &data)
                        .map_err(werr)?,
                );
                report.schemas += 1;
            }
        }
        Record::Channel(c) => {
            if ids.channels.contains_key(&c.id) {
                return Ok(true);
            }
            let schema = if c.schema_id == 0 {
                0
            } else {
                match ids.schemas.get(&c.schema_id) {
                    Some(&s) => s,
                    None => {
                        report.stopped = Some(format!(
                            "channel {} ('{}') refers to unknown schema {}",
                            c.id, c.topic, c.schema_id
                        ));
                        return Ok(false);
                    }
                }
            };
            let id = w
                .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                .map_err(werr)?;
            ids.channels.insert(c.id, id);
            report.channels += 1;
        }
        Record::Message { header, data } => {
            let Some(&id) = ids.channels.get(&header.channel_id) else {
                report.stopped = Some(format!(
                    "a message on unknown channel {}",
                    header.channel_id
                ));
                return Ok(false);
            };
            let header = mcap::records::MessageHeader {
                channel_id: id,
                ..header
            };
            w.write_to_known_channel(&header, &data).map_err(werr)?;
            report.messages += 1;
        }
        Record::Metadata(m) => {
            w.write_metadata(&mcap::records::Metadata {
                name: m.name,
                metadata: m.metadata,
            })
            .map_err(werr)?;
            report.metadata += 1;
        }
        Record::Attachment { header, data, .. } => {
            w.attach(&mcap::Attachment {
                log_time: header.log_time,
                create_time: header.create_time,
                name: header.name,
                media_type: header.media_type,
                data,
            })
            .map_err(werr)?;
            report.attachments += 1;
        }
        // The summary section starts here: everything before it was read.
        Record::DataEnd(_) | Record::Footer(_) => return Ok(false),
        _ => {}
    }
    Ok(true)
}
