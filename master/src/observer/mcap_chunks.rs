//! The MCAP recorder's own record writer: chunks are assembled uncompressed in memory and
//! compressed in one call when they close.
//!
//! The `mcap` crate's writer streams every record through the compressor and two CRCs in
//! several small writes (opcode, length, each header field, the data); with twenty-odd
//! messages per output row that per-call overhead cost more than the compression itself.
//! Here a message is appended to a byte vector (one header copy, one data copy, one index
//! entry), and at the chunk's end the records are CRC'd and compressed once, then the
//! chunk, its message indexes and (at the end) the summary are written. The layout is
//! the MCAP specification's: magic, header, schemas and channels, chunks each followed
//! by one message index per channel, data end with the data section's CRC, then a summary
//! section (schemas, channels, statistics, chunk indexes) with its summary offsets, the
//! footer and the closing magic. Readers (the `mcap` crate, the `mcap` Python package,
//! Foxglove) find everything through the summary; a file cut short keeps its complete
//! chunks, which [`super::recover`] turns back into an indexed file.

use std::collections::BTreeMap;
use std::io::{self, Write};

use super::McapCompression;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// zstd's first "fast" level. On the 3-dof loop's rows (10 s at 1 ms, every output, one
/// core) level 1 cost about 1.5 times its CPU for a file 2 % smaller (13.6 vs 13.9 MB);
/// level -3 is 4 % larger for little more speed; lz4 (frame, no checksums) took the same
/// CPU as this level for a 9 % larger file (15.1 MB).
const ZSTD_LEVEL: i32 = -1;

mod op {
    pub const HEADER: u8 = 0x01;
    pub const FOOTER: u8 = 0x02;
    pub const SCHEMA: u8 = 0x03;
    pub const CHANNEL: u8 = 0x04;
    pub const MESSAGE: u8 = 0x05;
    pub const CHUNK: u8 = 0x06;
    pub const MESSAGE_INDEX: u8 = 0x07;
    pub const CHUNK_INDEX: u8 = 0x08;
    pub const STATISTICS: u8 = 0x0B;
    pub const SUMMARY_OFFSET: u8 = 0x0E;
    pub const DATA_END: u8 = 0x0F;
}

/// Little-endian field encoders into a byte vector.
trait Put {
    fn u8(&mut self, v: u8);
    fn u16(&mut self, v: u16);
    fn u32(&mut self, v: u32);
    fn u64(&mut self, v: u64);
    fn string(&mut self, s: &str);
    fn bytes32(&mut self, b: &[u8]);
}

impl Put for Vec<u8> {
    fn u8(&mut self, v: u8) {
        self.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.extend_from_slice(&v.to_le_bytes());
    }
    fn string(&mut self, s: &str) {
        self.bytes32(s.as_bytes());
    }
    fn bytes32(&mut self, b: &[u8]) {
        self.u32(u32::try_from(b.len()).expect("MCAP fields are below 4 GiB"));
        self.extend_from_slice(b);
    }
}

/// Appends a record: opcode, content length, then what `content` writes.
fn record(out: &mut Vec<u8>, opcode: u8, content: impl FnOnce(&mut Vec<u8>)) {
    out.u8(opcode);
    let len_at = out.len();
    out.u64(0);
    content(out);
    let len = (out.len() - len_at - 8) as u64;
    out[len_at..len_at + 8].copy_from_slice(&len.to_le_bytes());
}

struct Schema {
    id: u16,
    name: String,
    encoding: String,
    data: Vec<u8>,
}

struct Channel {
    id: u16,
    schema_id: u16,
    topic: String,
    message_encoding: String,
    metadata: BTreeMap<String, String>,
}

fn schema_record(out: &mut Vec<u8>, s: &Schema) {
    record(out, op::SCHEMA, |o| {
        o.u16(s.id);
        o.string(&s.name);
        o.string(&s.encoding);
        o.bytes32(&s.data);
    });
}

fn channel_record(out: &mut Vec<u8>, c: &Channel) {
    record(out, op::CHANNEL, |o| {
        o.u16(c.id);
        o.u16(c.schema_id);
        o.string(&c.topic);
        o.string(&c.message_encoding);
        let mut map = Vec::new();
        for (k, v) in &c.metadata {
            map.string(k);
            map.string(v);
        }
        o.bytes32(&map);
    });
}

/// Where a closed chunk is, for the summary.
struct ChunkIndex {
    start_time: u64,
    end_time: u64,
    offset: u64,
    length: u64,
    message_index_offsets: Vec<(u16, u64)>,
    message_index_length: u64,
    compressed_size: u64,
    uncompressed_size: u64,
}

/// Writes an MCAP file; see the module docs. Channel ids are small and dense (0, 1, …).
pub(crate) struct ChunkWriter<W: Write> {
    out: W,
    /// Bytes written to `out` so far (= the file offset of the next byte).
    position: u64,
    /// CRC of everything written before the data end record.
    data_crc: crc32fast::Hasher,
    compression: McapCompression,
    zstd: Option<zstd::bulk::Compressor<'static>>,
    library: String,
    schemas: Vec<Schema>,
    channels: Vec<Channel>,
    /// The open chunk's records, uncompressed.
    records: Vec<u8>,
    /// Per channel id: `(log time, offset in records)` of its messages in the open chunk.
    index: Vec<Vec<(u64, u64)>>,
    /// The open chunk's message time range.
    times: Option<(u64, u64)>,
    /// Reused output buffers.
    compressed: Vec<u8>,
    staging: Vec<u8>,
    chunks: Vec<ChunkIndex>,
    message_counts: Vec<u64>,
    all_times: Option<(u64, u64)>,
    finished: bool,
}

impl<W: Write> ChunkWriter<W> {
    /// Writes the magic and the header record.
    pub fn new(
        out: W,
        compression: McapCompression,
        library: String,
    ) -> io::Result<ChunkWriter<W>> {
        let zstd = match compression {
            McapCompression::Zstd => Some(zstd::bulk::Compressor::new(ZSTD_LEVEL)?),
            _ => None,
        };
        let mut w = ChunkWriter {
            out,
            position: 0,
            data_crc: crc32fast::Hasher::new(),
            compression,
            zstd,
            library,
            schemas: Vec::new(),
            channels: Vec::new(),
            records: Vec::new(),
            index: Vec::new(),
            times: None,
            compressed: Vec::new(),
            staging: Vec::new(),
            chunks: Vec::new(),
            message_counts: Vec::new(),
            all_times: None,
            finished: false,
        };
        let mut head = MAGIC.to_vec();
        let library = w.library.clone();
        record(&mut head, op::HEADER, |o| {
            o.string("");
            o.string(&library);
        });
        w.emit(&head)?;
        Ok(w)
    }

    fn emit(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.out.write_all(bytes)?;
        self.data_crc.update(bytes);
        self.position += bytes.len() as u64;
        Ok(())
    }

    /// Adds a schema (written at once, outside any chunk); returns its id (1, 2, …).
    pub fn add_schema(&mut self, name: &str, encoding: &str, data: &[u8]) -> io::Result<u16> {
        let id = u16::try_from(self.schemas.len() + 1).map_err(io::Error::other)?;
        let s = Schema {
            id,
            name: name.to_owned(),
            encoding: encoding.to_owned(),
            data: data.to_vec(),
        };
        let mut bytes = Vec::new();
        schema_record(&mut bytes, &s);
        self.emit(&bytes)?;
        self.schemas.push(s);
        Ok(id)
    }

    /// Adds a channel (written at once, outside any chunk); returns its id (0, 1, …).
    pub fn add_channel(
        &mut self,
        schema_id: u16,
        topic: &str,
        message_encoding: &str,
        metadata: &BTreeMap<String, String>,
    ) -> io::Result<u16> {
        let id = u16::try_from(self.channels.len()).map_err(io::Error::other)?;
        let c = Channel {
            id,
            schema_id,
            topic: topic.to_owned(),
            message_encoding: message_encoding.to_owned(),
            metadata: metadata.clone(),
        };
        let mut bytes = Vec::new();
        channel_record(&mut bytes, &c);
        self.emit(&bytes)?;
        self.channels.push(c);
        self.index.push(Vec::new());
        self.message_counts.push(0);
        Ok(id)
    }

    /// Appends a message to the open chunk.
    pub fn message(&mut self, channel: u16, sequence: u32, log_time: u64, data: &[u8]) {
        let c = usize::from(channel);
        self.index[c].push((log_time, self.records.len() as u64));
        self.message_counts[c] += 1;
        let mut head = [0u8; 31];
        head[0] = op::MESSAGE;
        head[1..9].copy_from_slice(&(22 + data.len() as u64).to_le_bytes());
        head[9..11].copy_from_slice(&channel.to_le_bytes());
        head[11..15].copy_from_slice(&sequence.to_le_bytes());
        head[15..23].copy_from_slice(&log_time.to_le_bytes());
        head[23..31].copy_from_slice(&log_time.to_le_bytes()); // publish time
        self.records.extend_from_slice(&head);
        self.records.extend_from_slice(data);
        self.times = Some(match self.times {
            None => (log_time, log_time),
            Some((a, b)) => (a.min(log_time), b.max(log_time)),
        });
    }

    /// Uncompressed bytes in the open chunk.
    pub fn chunk_bytes(&self) -> usize {
        self.records.len()
    }

    /// Closes the open chunk (if it holds anything): writes it and its message indexes,
    /// then flushes `out`.
    pub fn close_chunk(&mut self) -> io::Result<()> {
        let Some((start_time, end_time)) = self.times.take() else {
            return self.out.flush();
        };
        let crc = crc32fast::hash(&self.records);
        let name = match self.compression {
            McapCompression::Zstd => {
                let z = self.zstd.as_mut().expect("a zstd context for zstd chunks");
                self.compressed.clear();
                self.compressed
                    .reserve(zstd::zstd_safe::compress_bound(self.records.len()));
                z.compress_to_buffer(&self.records, &mut self.compressed)?;
                "zstd"
            }
            McapCompression::Lz4 => {
                self.compressed.clear();
                // No frame or block checksums: the chunk's CRC covers the records.
                let mut enc = lz4::EncoderBuilder::new()
                    .level(0)
                    .checksum(lz4::ContentChecksum::NoChecksum)
                    .block_checksum(lz4::liblz4::BlockChecksum::NoBlockChecksum)
                    .block_size(lz4::BlockSize::Max4MB)
                    .build(std::mem::take(&mut self.compressed))?;
                enc.write_all(&self.records)?;
                let (buf, result) = enc.finish();
                result?;
                self.compressed = buf;
                "lz4"
            }
            McapCompression::None => "",
        };
        let body: &[u8] = match self.compression {
            McapCompression::None => &self.records,
            _ => &self.compressed,
        };
        let mut out = std::mem::take(&mut self.staging);
        out.clear();
        let chunk_offset = self.position;
        let uncompressed_size = self.records.len() as u64;
        record(&mut out, op::CHUNK, |o| {
            o.u64(start_time);
            o.u64(end_time);
            o.u64(uncompressed_size);
            o.u32(crc);
            o.string(name);
            o.u64(body.len() as u64);
            o.extend_from_slice(body);
        });
        let chunk_length = out.len() as u64;
        let compressed_size = body.len() as u64;
        let mut offsets = Vec::new();
        for (channel, entries) in self.index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            let channel = channel as u16;
            offsets.push((channel, chunk_offset + out.len() as u64));
            record(&mut out, op::MESSAGE_INDEX, |o| {
                o.u16(channel);
                o.u32((entries.len() * 16) as u32);
                for &(t, at) in entries.iter() {
                    o.u64(t);
                    o.u64(at);
                }
            });
            entries.clear();
        }
        let message_index_length = out.len() as u64 - chunk_length;
        let result = self.emit(&out).and_then(|()| self.out.flush());
        self.staging = out;
        self.records.clear();
        result?;
        self.all_times = Some(match self.all_times {
            None => (start_time, end_time),
            Some((a, b)) => (a.min(start_time), b.max(end_time)),
        });
        self.chunks.push(ChunkIndex {
            start_time,
            end_time,
            offset: chunk_offset,
            length: chunk_length,
            message_index_offsets: offsets,
            message_index_length,
            compressed_size,
            uncompressed_size,
        });
        Ok(())
    }

    /// Closes the last chunk and writes the data end, the summary and the footer. Once.
    pub fn finish(&mut self) -> io::Result<()> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        self.close_chunk()?;
        let mut end = Vec::new();
        let crc = self.data_crc.clone().finalize();
        record(&mut end, op::DATA_END, |o| o.u32(crc));
        self.emit(&end)?;

        let summary_start = self.position;
        let mut s = Vec::new();
        let mut groups = Vec::new();
        let mut group = |s: &mut Vec<u8>, opcode: u8, start: usize| {
            if s.len() > start {
                groups.push((
                    opcode,
                    summary_start + start as u64,
                    (s.len() - start) as u64,
                ));
            }
        };
        let at = s.len();
        for schema in &self.schemas {
            schema_record(&mut s, schema);
        }
        group(&mut s, op::SCHEMA, at);
        let at = s.len();
        for channel in &self.channels {
            channel_record(&mut s, channel);
        }
        group(&mut s, op::CHANNEL, at);
        let at = s.len();
        let (first, last) = self.all_times.unwrap_or((0, 0));
        record(&mut s, op::STATISTICS, |o| {
            o.u64(self.message_counts.iter().sum());
            o.u16(self.schemas.len() as u16);
            o.u32(self.channels.len() as u32);
            o.u32(0); // attachments
            o.u32(0); // metadata
            o.u32(self.chunks.len() as u32);
            o.u64(first);
            o.u64(last);
            let mut map = Vec::new();
            for (id, &n) in self.message_counts.iter().enumerate() {
                if n > 0 {
                    map.u16(id as u16);
                    map.u64(n);
                }
            }
            o.bytes32(&map);
        });
        group(&mut s, op::STATISTICS, at);
        let at = s.len();
        for c in &self.chunks {
            record(&mut s, op::CHUNK_INDEX, |o| {
                o.u64(c.start_time);
                o.u64(c.end_time);
                o.u64(c.offset);
                o.u64(c.length);
                let mut map = Vec::new();
                for &(id, off) in &c.message_index_offsets {
                    map.u16(id);
                    map.u64(off);
                }
                o.bytes32(&map);
                o.u64(c.message_index_length);
                o.string(match self.compression {
                    McapCompression::Zstd => "zstd",
                    McapCompression::Lz4 => "lz4",
                    McapCompression::None => "",
                });
                o.u64(c.compressed_size);
                o.u64(c.uncompressed_size);
            });
        }
        group(&mut s, op::CHUNK_INDEX, at);
        let summary_offset_start = summary_start + s.len() as u64;
        for (opcode, start, length) in groups {
            record(&mut s, op::SUMMARY_OFFSET, |o| {
                o.u8(opcode);
                o.u64(start);
                o.u64(length);
            });
        }
        // The footer's CRC covers the summary, the offsets and the footer up to the CRC.
        s.u8(op::FOOTER);
        s.u64(20);
        s.u64(summary_start);
        s.u64(summary_offset_start);
        let crc = crc32fast::hash(&s);
        s.u32(crc);
        s.extend_from_slice(MAGIC);
        self.out.write_all(&s)?;
        self.position += s.len() as u64;
        self.out.flush()
    }
}
