//! A minimal RGB raster and PNG writer for workspace scatter plots.
//!
//! The plots only need dots on a white canvas, so instead of pulling a plotting stack (and the
//! font libraries its text rendering wants) the crate writes PNG itself: a palette image whose
//! zlib stream is one fixed-Huffman deflate block (RFC 1951 §3.2.6) using only literals and
//! distance-1 run matches. That is all a mostly white scatter plot needs to shrink to a few
//! tens of kilobytes, with CRC-32 per chunk and Adler-32 per stream as the PNG and zlib
//! specifications define them.

use std::io::Write;

/// RGB image, row-major, 8 bits per channel.
#[derive(Debug, Clone)]
pub struct Canvas {
    width: usize,
    height: usize,
    pixels: Vec<[u8; 3]>,
}

impl Canvas {
    /// White canvas.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            pixels: vec![[255, 255, 255]; width * height],
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Colour of one pixel, `None` outside the canvas.
    pub fn get(&self, x: usize, y: usize) -> Option<[u8; 3]> {
        (x < self.width && y < self.height).then(|| self.pixels[y * self.width + x])
    }

    /// Paints one pixel; coordinates outside the canvas are ignored.
    pub fn set(&mut self, x: i64, y: i64, rgb: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = rgb;
        }
    }

    /// Paints a filled square dot of half-size `r` centred on `(x, y)`.
    pub fn dot(&mut self, x: i64, y: i64, r: i64, rgb: [u8; 3]) {
        for dy in -r..=r {
            for dx in -r..=r {
                self.set(x + dx, y + dy, rgb);
            }
        }
    }

    /// Draws an axis-aligned rectangle outline.
    pub fn frame(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, rgb: [u8; 3]) {
        for x in x0..=x1 {
            self.set(x, y0, rgb);
            self.set(x, y1, rgb);
        }
        for y in y0..=y1 {
            self.set(x0, y, rgb);
            self.set(x1, y, rgb);
        }
    }

    /// Encodes the canvas as a palette PNG (colour type 3, bit depth 8, filter "None").
    ///
    /// # Panics
    /// If the canvas holds more than 256 distinct colours (the plots use a handful).
    pub fn encode_png(&self) -> Vec<u8> {
        let mut palette: Vec<[u8; 3]> = Vec::new();
        let mut raw = Vec::with_capacity(self.height * (1 + self.width));
        for row in self.pixels.chunks(self.width) {
            raw.push(0); // filter type "None"
            for p in row {
                let idx = match palette.iter().position(|c| c == p) {
                    Some(i) => i,
                    None => {
                        palette.push(*p);
                        palette.len() - 1
                    }
                };
                raw.push(u8::try_from(idx).expect("at most 256 colours in a plot"));
            }
        }
        let mut out = Vec::new();
        out.extend_from_slice(b"\x89PNG\r\n\x1a\n");
        let mut ihdr = Vec::with_capacity(13);
        ihdr.extend_from_slice(&(self.width as u32).to_be_bytes());
        ihdr.extend_from_slice(&(self.height as u32).to_be_bytes());
        ihdr.extend_from_slice(&[8, 3, 0, 0, 0]);
        chunk(&mut out, b"IHDR", &ihdr);
        chunk(&mut out, b"PLTE", &palette.concat());
        chunk(&mut out, b"IDAT", &zlib_rle(&raw));
        chunk(&mut out, b"IEND", &[]);
        out
    }

    /// Writes the PNG to a file.
    pub fn save(&self, path: &std::path::Path) -> std::io::Result<()> {
        std::fs::File::create(path)?.write_all(&self.encode_png())
    }
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let start = out.len();
    out.extend_from_slice(kind);
    out.extend_from_slice(data);
    let crc = crc32(&out[start..]);
    out.extend_from_slice(&crc.to_be_bytes());
}

/// CRC-32 (IEEE, reflected, polynomial 0xEDB88320), bitwise: plots are small, speed is moot.
pub fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xFFFF_FFFFu32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            let mask = (crc & 1).wrapping_neg();
            crc = (crc >> 1) ^ (0xEDB8_8320 & mask);
        }
    }
    !crc
}

fn adler32(data: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for chunk in data.chunks(5552) {
        for &x in chunk {
            a += u32::from(x);
            b += a;
        }
        a %= 65521;
        b %= 65521;
    }
    (b << 16) | a
}

/// LSB-first bit sink of a deflate stream.
struct Bits {
    out: Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits {
    fn put(&mut self, value: u32, count: u32) {
        self.acc |= u64::from(value) << self.n;
        self.n += count;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }

    /// Huffman codes are defined most-significant bit first, so they go in reversed.
    fn code(&mut self, code: u32, len: u32) {
        self.put(code.reverse_bits() >> (32 - len), len);
    }

    /// Fixed literal/length code of RFC 1951 §3.2.6.
    fn sym(&mut self, s: u32) {
        match s {
            0..=143 => self.code(0x30 + s, 8),
            144..=255 => self.code(0x190 + s - 144, 9),
            256..=279 => self.code(s - 256, 7),
            _ => self.code(0xC0 + s - 280, 8),
        }
    }

    fn finish(mut self) -> Vec<u8> {
        if self.n > 0 {
            self.out.push(self.acc as u8);
        }
        self.out
    }
}

/// Base lengths of length symbols 257…285 and their extra bits (RFC 1951 §3.2.5).
const LEN_BASE: [u32; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131,
    163, 195, 227, 258,
];
const LEN_EXTRA: [u32; 29] = [
    0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0,
];

fn zlib_rle(data: &[u8]) -> Vec<u8> {
    let mut bits = Bits {
        out: vec![0x78, 0x01],
        acc: 0,
        n: 0,
    };
    bits.put(1, 1); // BFINAL
    bits.put(1, 2); // BTYPE = 01, fixed Huffman
    let mut i = 0;
    while i < data.len() {
        bits.sym(u32::from(data[i]));
        let mut run = data[i + 1..].iter().take_while(|&&b| b == data[i]).count();
        i += 1 + run;
        while run >= 3 {
            let len = run.min(258) as u32;
            let k = LEN_BASE.iter().rposition(|&b| b <= len).unwrap_or(0);
            bits.sym(257 + k as u32);
            bits.put(len - LEN_BASE[k], LEN_EXTRA[k]);
            bits.code(0, 5); // distance code 0: distance 1
            run -= len as usize;
        }
        for _ in 0..run {
            bits.sym(u32::from(data[i - 1]));
        }
    }
    bits.sym(256);
    let mut out = bits.finish();
    out.extend_from_slice(&adler32(data).to_be_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_and_adler_match_published_check_values() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
    }

    #[test]
    fn png_chunks_are_well_formed_and_runs_compress() {
        let mut c = Canvas::new(300, 250);
        c.dot(10, 10, 2, [255, 0, 0]);
        assert_eq!(c.get(11, 9), Some([255, 0, 0]));
        let png = c.encode_png();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // Walk the chunks, checking every CRC, and collect their types.
        let mut at = 8;
        let mut kinds = Vec::new();
        while at < png.len() {
            let len = u32::from_be_bytes(png[at..at + 4].try_into().unwrap()) as usize;
            let body = &png[at + 4..at + 8 + len];
            let crc = u32::from_be_bytes(png[at + 8 + len..at + 12 + len].try_into().unwrap());
            assert_eq!(crc32(body), crc);
            kinds.push(String::from_utf8(body[..4].to_vec()).unwrap());
            at += 12 + len;
        }
        assert_eq!(kinds, ["IHDR", "PLTE", "IDAT", "IEND"]);
        // 75 250 raw bytes, almost all one colour: runs must shrink them by far.
        assert!(png.len() < 3000, "png is {} bytes", png.len());
    }
}
