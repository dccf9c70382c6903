//! MCAP results: typed (ROS 2 / CDR) messages in lz4-compressed chunks, closed at least
//! once a second, so that a file cut short by a kill loses at most its last chunk;
//! [`recover`] rewrites such a file with its summary and footer. The chunks and the
//! summary are written by [`super::mcap_chunks`]; `recover` uses the `mcap` crate.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::cdr::{self, Template};
use super::foxglove::{View, ViewSpec};
use super::mcap_chunks::{ChunkWriter, RowRecords};
use super::pipe::{RowPipe, RowSink, finish_through, record_through, write_err};
use super::{FLUSH_INTERVAL, Layout, LoggedVariable, Observer, ObserverError};

/// Uncompressed bytes after which a chunk is closed (and written).
///
/// Larger chunks compress a little better (zstd: 0.503 of the records at 1 MiB, 0.507 at
/// 128 KiB; lz4 the same to 0.2 %); smaller ones lose less when the process is killed, and
/// a chunk that stays in the cache while it is assembled, CRC'd and compressed costs less
/// to compress (lz4 at 128 KiB about 10 % less than at 1 MiB).
pub const CHUNK_SIZE: usize = 128 << 10;

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum McapCompression {
    /// lz4 (frame format, blocks compressed with acceleration 4): on the 3-dof loop's rows
    /// the cheapest to write and to read for its size, the records to 0.57 of their size
    /// for about 1.35 µs a row.
    #[default]
    Lz4,
    /// zstd at its first fast level (-1): files about 12 % smaller than lz4's (0.50 of
    /// the records) for about twice the compression time.
    Zstd,
    None,
}

/// MCAP results: one channel per component (topic = component name) carrying a typed
/// message per row, log time = simulation time in ns; optionally a Foxglove [`View`]
/// (frames, scene, joint states, signals).
///
/// A component's message is a ROS 2 message in CDR (`ros2msg` schema
/// `exocosim_msgs/msg/<Component>`, message encoding `cdr`): `float64 time`, then one field
/// per recorded variable in recording order (`float64` for reals, `int64` for integers and
/// enumerations, `bool` for booleans). Field names are the variable names made valid ROS 2
/// names (lower case, `_` for other characters, unique); the channel's metadata entry
/// `variables` lists the original names in field order as a JSON array, so a reader can
/// map each field back to its `component.variable` CSV column.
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
    writer: ChunkWriter<File>,
    /// One message per component channel and row.
    components: RowRecords,
    /// Rows written: every component channel's message sequence number.
    sequence: u32,
    view: Option<ViewChannels>,
}

impl RowSink for McapSink {
    fn write_rows(&mut self, rows: &[f64], width: usize) -> std::io::Result<()> {
        let writer = &mut self.writer;
        for row in rows.chunks_exact(width) {
            let log_time = (row[0] * 1e9).round().max(0.0) as u64;
            self.sequence = self.sequence.wrapping_add(1);
            writer.row(&self.components, self.sequence, log_time, row);
            if let Some(v) = &mut self.view {
                let (ids, sequences) = (&v.ids, &mut v.sequences);
                v.view.messages(row, |i, body| {
                    sequences[i] = sequences[i].wrapping_add(1);
                    writer.message(ids[i], sequences[i], log_time, |out| body.write(row, out));
                });
            }
            if writer.chunk_bytes() >= CHUNK_SIZE {
                writer.close_chunk()?;
            }
        }
        Ok(())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.close_chunk()
    }

    fn finish(&mut self) -> std::io::Result<()> {
        self.writer.finish()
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

/// A component's `ros2msg` definition and its message layout: `float64 time`, then one
/// field per variable.
fn component_message(component: &str, vars: &[(usize, &LoggedVariable)]) -> (String, Template) {
    let mut definition = format!(
        "# The recorded variables of component {component:?}, one message per output row;\n\
         # the channel metadata 'variables' lists their FMU names in field order.\n\
         float64 time\n"
    );
    let mut builder = cdr::Builder::new();
    builder.value(cdr::Value::Real(0));
    let mut taken = vec!["time".to_owned()];
    for (col, v) in vars {
        let (value, ty) = cdr::Value::for_kind(v.kind, *col);
        let field = cdr::unique(cdr::field_name(&v.name), &mut taken, "_");
        definition.push_str(&format!("{ty} {field}\n"));
        builder.value(value);
    }
    (definition, builder.finish())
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
        // Unbuffered: the writer hands over whole chunks (and, at the start, the header,
        // schemas and channels, written at once so that a run killed before its first
        // flush still leaves a file that says what it would have held).
        let mut w = ChunkWriter::new(
            file,
            self.compression,
            format!("exocosim {}", env!("CARGO_PKG_VERSION")),
        )
        .map_err(|e| write_err(&self.path, e))?;
        let mut channels = Vec::new();
        let mut message_names = Vec::new();
        for (ci, comp) in layout.components.iter().enumerate() {
            let vars = component_fields(layout, ci);
            if vars.is_empty() {
                continue;
            }
            let (definition, message) = component_message(comp, &vars);
            let name = format!(
                "exocosim_msgs/msg/{}",
                cdr::unique(cdr::message_name(comp), &mut message_names, "")
            );
            let schema_id = w
                .add_schema(&name, "ros2msg", definition.as_bytes())
                .map_err(|e| write_err(&self.path, e))?;
            let names: Vec<&str> = vars.iter().map(|(_, v)| v.name.as_str()).collect();
            let metadata = BTreeMap::from([(
                "variables".to_owned(),
                serde_json::to_string(&names).expect("strings serialize"),
            )]);
            let id = w
                .add_channel(schema_id, comp, "cdr", &metadata)
                .map_err(|e| write_err(&self.path, e))?;
            channels.push((id, message));
        }
        let view = match view {
            None => None,
            Some(view) => {
                let mut ids = Vec::new();
                for ch in view.channels() {
                    let schema_id = w
                        .add_schema(&ch.schema_name, ch.schema_encoding, &ch.schema)
                        .map_err(|e| write_err(&self.path, e))?;
                    ids.push(
                        w.add_channel(schema_id, &ch.topic, ch.message_encoding, &BTreeMap::new())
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
        let sink = McapSink {
            writer: w,
            components: RowRecords::new(channels),
            sequence: 0,
            view,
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
        record_through(self.pipe.as_mut(), &self.path, time, values)
    }

    fn finish(&mut self) -> Result<(), ObserverError> {
        finish_through(self.pipe.as_mut())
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

/// The writer of the recovered file at `tmp`. zstd (level 1): a recovery runs once, so
/// the smaller file wins over the recorder's cheaper lz4.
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
