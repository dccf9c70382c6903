//! The MCAP recorder's own record writer: chunks are assembled uncompressed in memory and
//! compressed in one call when they close.
//!
//! The `mcap` crate's writer streams every record through the compressor and two CRCs in
//! several small writes (opcode, length, each header field, the data); with twenty-odd
//! messages per output row that per-call overhead cost more than the compression itself.
//! Here a row's messages are one copy of their records laid out in advance ([`RowRecords`])
//! into the open chunk's byte vector, with the sequence, times and values written into the
//! copy (one index entry each); at the chunk's end the records are CRC'd once and
//! compressed once, straight into the buffer that holds the chunk record and its message
//! indexes, which go to the file in one write. The layout is
//! the MCAP specification's: magic, header, schemas and channels, chunks each followed
//! by one message index per channel, data end with the data section's CRC, then a summary
//! section (schemas, channels, statistics, chunk indexes) with its summary offsets, the
//! footer and the closing magic. Readers (the `mcap` crate, the `mcap` Python package,
//! Foxglove) find everything through the summary; a file cut short keeps its complete
//! chunks, which [`super::recover`] turns back into an indexed file.

use std::collections::BTreeMap;
use std::io::{self, Write};

use super::McapCompression;
use super::cdr::Template;

const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// zstd level of `McapCompression::Zstd` chunks: its first fast level, for the smaller
/// file. On the 3-dof loop's rows (182 values, 128 KiB chunks, compression alone) zstd
/// compresses the records to 0.50 of their size at -1 for about 2.5 µs a row, 0.53 at -3
/// (1.85 µs), 0.56 at -5 (1.6 µs), where lz4 already gives 0.57 for 1.35 µs; the values'
/// low mantissa bytes are noise to any compressor, and the faster zstd levels mostly give
/// up the entropy coding of the rest.
const ZSTD_LEVEL: i32 = -1;

/// lz4 acceleration of the default chunks (lz4's own default is 1). On the same rows 1
/// compresses to 0.56 for 2.0 µs a row, 4 to 0.57 for 1.35 µs, 8 to 0.59 for 1.2 µs, 16 to
/// 0.65 for 0.95 µs: 4 is where the file stops shrinking for the time spent.
const LZ4_ACCELERATION: i32 = 4;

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

/// A message record's opcode, length, channel id, sequence, log and publish time.
const MESSAGE_HEAD: usize = 31;

/// The message records of one output row, one per channel, laid out back to back: each
/// record's header (opcode, length and channel filled in) and its CDR layout. A row is
/// written by [`ChunkWriter::row`] as one copy of these bytes, then the sequence, the times
/// and the values written into the copy.
pub(crate) struct RowRecords {
    bytes: Vec<u8>,
    /// Per message: channel id, offset of its record in `bytes`, its layout.
    messages: Vec<(u16, usize, Template)>,
}

impl RowRecords {
    /// The records of `(channel id, message layout)`s, in that order.
    pub fn new(channels: impl IntoIterator<Item = (u16, Template)>) -> RowRecords {
        let mut bytes = Vec::new();
        let mut messages = Vec::new();
        for (channel, template) in channels {
            let at = bytes.len();
            let body = template.bytes();
            bytes.push(op::MESSAGE);
            bytes.extend_from_slice(&((MESSAGE_HEAD - 9 + body.len()) as u64).to_le_bytes());
            bytes.extend_from_slice(&channel.to_le_bytes());
            bytes.resize(at + MESSAGE_HEAD, 0); // sequence and times, per row
            bytes.extend_from_slice(body);
            messages.push((channel, at, template));
        }
        RowRecords { bytes, messages }
    }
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
    /// The open chunk's message time range (meaningful while `records` is not empty).
    start_time: u64,
    end_time: u64,
    /// The closed chunk and its message indexes, as written; reused.
    staging: OutBuf,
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
            start_time: u64::MAX,
            end_time: 0,
            staging: OutBuf::default(),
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

    /// Appends a message to the open chunk: its record header, then what `data` appends
    /// (the message body), so the body is written in place rather than copied in.
    pub fn message(
        &mut self,
        channel: u16,
        sequence: u32,
        log_time: u64,
        data: impl FnOnce(&mut Vec<u8>),
    ) {
        let c = usize::from(channel);
        let at = self.records.len();
        self.index[c].push((log_time, at as u64));
        self.message_counts[c] += 1;
        let mut head = [0u8; MESSAGE_HEAD];
        head[0] = op::MESSAGE;
        // head[1..9]: the record length, known once the body is written.
        head[9..11].copy_from_slice(&channel.to_le_bytes());
        head[11..15].copy_from_slice(&sequence.to_le_bytes());
        head[15..23].copy_from_slice(&log_time.to_le_bytes());
        head[23..31].copy_from_slice(&log_time.to_le_bytes()); // publish time
        self.records.extend_from_slice(&head);
        data(&mut self.records);
        let len = (self.records.len() - at - 9) as u64;
        self.records[at + 1..at + 9].copy_from_slice(&len.to_le_bytes());
        self.start_time = self.start_time.min(log_time);
        self.end_time = self.end_time.max(log_time);
    }

    /// Appends one message per channel of `layout`, all at `log_time` with `sequence`: one
    /// copy of the row's records, then the header fields and the values written into it.
    pub fn row(&mut self, layout: &RowRecords, sequence: u32, log_time: u64, row: &[f64]) {
        let base = self.records.len();
        self.records.extend_from_slice(&layout.bytes);
        let records = &mut self.records[base..];
        for (channel, at, template) in &layout.messages {
            let c = usize::from(*channel);
            let head = &mut records[*at..*at + MESSAGE_HEAD];
            head[11..15].copy_from_slice(&sequence.to_le_bytes());
            head[15..23].copy_from_slice(&log_time.to_le_bytes());
            head[23..31].copy_from_slice(&log_time.to_le_bytes()); // publish time
            let body = *at + MESSAGE_HEAD;
            template.patch(row, &mut records[body..body + template.bytes().len()]);
            self.index[c].push((log_time, (base + *at) as u64));
            self.message_counts[c] += 1;
        }
        if !layout.messages.is_empty() {
            self.start_time = self.start_time.min(log_time);
            self.end_time = self.end_time.max(log_time);
        }
    }

    /// Uncompressed bytes in the open chunk.
    pub fn chunk_bytes(&self) -> usize {
        self.records.len()
    }

    /// Closes the open chunk (if it holds anything): writes it and its message indexes in
    /// one write, then flushes `out`.
    pub fn close_chunk(&mut self) -> io::Result<()> {
        if self.records.is_empty() {
            return self.out.flush();
        }
        let (start_time, end_time) = (self.start_time, self.end_time);
        let crc = crc32fast::hash(&self.records);
        let name = compression_name(self.compression);
        let chunk_offset = self.position;
        let uncompressed_size = self.records.len() as u64;
        let out = &mut self.staging;
        out.clear();
        // The chunk record; its length and the compressed size are filled in below.
        out.put(&[op::CHUNK]);
        out.put(&[0; 8]);
        out.put(&start_time.to_le_bytes());
        out.put(&end_time.to_le_bytes());
        out.put(&uncompressed_size.to_le_bytes());
        out.put(&crc.to_le_bytes());
        out.put(&(name.len() as u32).to_le_bytes());
        out.put(name.as_bytes());
        let size_at = out.len();
        out.put(&[0; 8]);
        match self.compression {
            McapCompression::Zstd => {
                let z = self.zstd.as_mut().expect("a zstd context for zstd chunks");
                let room = out.room(zstd::zstd_safe::compress_bound(self.records.len()));
                let n = z.compress_to_buffer(&self.records, room)?;
                out.advance(n);
            }
            McapCompression::Lz4 => lz4_frame(&self.records, out)?,
            McapCompression::None => out.put(&self.records),
        }
        let compressed_size = (out.len() - size_at - 8) as u64;
        out.patch(size_at, compressed_size);
        let chunk_length = out.len() as u64;
        out.patch(1, chunk_length - 9);
        let mut offsets = Vec::new();
        for (channel, entries) in self.index.iter_mut().enumerate() {
            if entries.is_empty() {
                continue;
            }
            let channel = channel as u16;
            offsets.push((channel, chunk_offset + out.len() as u64));
            let n = entries.len() * 16;
            out.put(&[op::MESSAGE_INDEX]);
            out.put(&(2 + 4 + n as u64).to_le_bytes());
            out.put(&channel.to_le_bytes());
            out.put(&(n as u32).to_le_bytes());
            for &(t, at) in entries.iter() {
                out.put(&t.to_le_bytes());
                out.put(&at.to_le_bytes());
            }
            entries.clear();
        }
        let message_index_length = out.len() as u64 - chunk_length;
        let staged = std::mem::take(&mut self.staging);
        let result = self.emit(staged.as_slice()).and_then(|()| self.out.flush());
        self.staging = staged;
        self.records.clear();
        self.start_time = u64::MAX;
        self.end_time = 0;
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
                o.string(compression_name(self.compression));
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

/// The chunk `compression` field.
fn compression_name(c: McapCompression) -> &'static str {
    match c {
        McapCompression::Zstd => "zstd",
        McapCompression::Lz4 => "lz4",
        McapCompression::None => "",
    }
}

/// A reusable output buffer written at a cursor. It keeps the largest length it ever had,
/// so a compressor can write into its initialised tail without the tail being cleared
/// again for every chunk.
#[derive(Default)]
struct OutBuf {
    bytes: Vec<u8>,
    len: usize,
}

impl OutBuf {
    fn clear(&mut self) {
        self.len = 0;
    }

    fn len(&self) -> usize {
        self.len
    }

    fn as_slice(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    /// The next `n` bytes, to write into before [`OutBuf::advance`].
    fn room(&mut self, n: usize) -> &mut [u8] {
        if self.bytes.len() < self.len + n {
            self.bytes.resize(self.len + n, 0);
        }
        &mut self.bytes[self.len..self.len + n]
    }

    fn advance(&mut self, n: usize) {
        self.len += n;
    }

    fn put(&mut self, b: &[u8]) {
        self.room(b.len()).copy_from_slice(b);
        self.len += b.len();
    }

    /// Overwrites the little-endian `u64` at `at`.
    fn patch(&mut self, at: usize, v: u64) {
        self.bytes[at..at + 8].copy_from_slice(&v.to_le_bytes());
    }
}

/// The LZ4 frame magic number.
const LZ4_MAGIC: u32 = 0x184D_2204;
/// Frame flags: version 01, independent blocks, no block or content checksums (the chunk's
/// CRC covers the records), no content size, no dictionary.
const LZ4_FLG: u8 = 0b0110_0000;
/// Block maximum size 4 MiB (code 7), above any chunk, so a chunk is one block.
const LZ4_BD: u8 = 7 << 4;
const LZ4_BLOCK_MAX: usize = 4 << 20;

/// The LZ4 frame descriptor's header checksum: the second byte of the xxHash32 (seed 0)
/// of the FLG and BD bytes.
const fn lz4_header_checksum(flg: u8, bd: u8) -> u8 {
    (xxh32_short(&[flg, bd]) >> 8) as u8
}

/// xxHash32 with seed 0 of an input shorter than 16 bytes (the LZ4 frame format's header
/// checksum), as the xxHash specification defines it.
const fn xxh32_short(input: &[u8]) -> u32 {
    const P1: u32 = 0x9E37_79B1;
    const P2: u32 = 0x85EB_CA77;
    const P3: u32 = 0xC2B2_AE3D;
    const P4: u32 = 0x27D4_EB2F;
    const P5: u32 = 0x1656_67B1;
    assert!(input.len() < 16);
    let mut h = P5.wrapping_add(input.len() as u32);
    let mut i = 0;
    while i + 4 <= input.len() {
        let lane = u32::from_le_bytes([input[i], input[i + 1], input[i + 2], input[i + 3]]);
        h = h
            .wrapping_add(lane.wrapping_mul(P3))
            .rotate_left(17)
            .wrapping_mul(P4);
        i += 4;
    }
    while i < input.len() {
        h = h
            .wrapping_add((input[i] as u32).wrapping_mul(P5))
            .rotate_left(11)
            .wrapping_mul(P1);
        i += 1;
    }
    h ^= h >> 15;
    h = h.wrapping_mul(P2);
    h ^= h >> 13;
    h = h.wrapping_mul(P3);
    h ^ (h >> 16)
}

/// Appends `data` as one LZ4 frame (the MCAP `lz4` chunk compression): the frame header,
/// blocks compressed by lz4's block compressor straight into `out` (a block that does not
/// shrink is stored as it is, as the format allows), the end mark. The `lz4` crate's frame
/// encoder buffers its input and output in its own vectors and offers no acceleration.
fn lz4_frame(data: &[u8], out: &mut OutBuf) -> io::Result<()> {
    out.put(&LZ4_MAGIC.to_le_bytes());
    out.put(&[LZ4_FLG, LZ4_BD, lz4_header_checksum(LZ4_FLG, LZ4_BD)]);
    for block in data.chunks(LZ4_BLOCK_MAX) {
        let bound = lz4::block::compress_bound(block.len())?;
        let room = out.room(4 + bound);
        let mode = lz4::block::CompressionMode::FAST(LZ4_ACCELERATION);
        let n = lz4::block::compress_to_buffer(block, Some(mode), false, &mut room[4..])?;
        let n = if n < block.len() {
            room[..4].copy_from_slice(&(n as u32).to_le_bytes());
            n
        } else {
            // The high bit of the size marks an uncompressed block.
            room[..4].copy_from_slice(&(block.len() as u32 | 1 << 31).to_le_bytes());
            room[4..4 + block.len()].copy_from_slice(block);
            block.len()
        };
        out.advance(4 + n);
    }
    out.put(&0u32.to_le_bytes()); // end mark
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lz4_header_checksum_matches_lz4s_own() {
        // lz4's frame encoder writes `60 40 82` for independent 64 KiB blocks without
        // checksums (python-lz4 4.4.5, lz4.frame.compress(..., block_linked=False,
        // content_checksum=False)).
        assert_eq!(lz4_header_checksum(0x60, 0x40), 0x82);
    }

    #[test]
    fn lz4_frames_decode_with_lz4s_frame_decoder() {
        use std::io::Read;
        // Compressible, incompressible (stored) and empty data, one block and several.
        let mut noise = Vec::new();
        let mut x = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..100_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            noise.extend_from_slice(&x.to_le_bytes());
        }
        let text: Vec<u8> = (0..9_000_000u32).map(|i| (i % 251) as u8).collect();
        for data in [&text[..], &noise[..], &[][..], &text[..1000]] {
            let mut out = OutBuf::default();
            out.put(b"prefix");
            lz4_frame(data, &mut out).unwrap();
            let frame = &out.as_slice()[6..];
            let mut back = Vec::new();
            lz4::Decoder::new(frame)
                .unwrap()
                .read_to_end(&mut back)
                .unwrap();
            assert_eq!(back, data);
        }
        // The noise does not shrink: stored, so the frame is barely larger than the data.
        let mut out = OutBuf::default();
        lz4_frame(&noise, &mut out).unwrap();
        assert!(out.len() <= noise.len() + 15, "{}", out.len());
    }
}
