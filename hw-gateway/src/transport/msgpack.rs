//! The python-can `udp_multicast` datagram: one msgpack map per CAN message, with the 11
//! keys python-can's `pack_message` writes, in its order. python-can's receiver builds a
//! `Message(check=True, **map)`, so a missing key would take python-can's default — and
//! `is_extended_id` defaults to True — hence every key is always written.
//!
//! Only the msgpack subset python-can produces is decoded (map, str, bin, bool, nil,
//! integers, floats); anything else is a [`TransportError::Malformed`].

use super::TransportError;
use crate::frame::Frame;

/// Encode `frame` as python-can 4.x does (`msgpack.packb(dict, use_bin_type=True)`).
pub fn encode(frame: &Frame, timestamp: f64) -> Vec<u8> {
    let mut out = Vec::with_capacity(170);
    out.push(0x8B); // fixmap, 11 entries
    key(&mut out, "timestamp");
    out.push(0xCB);
    out.extend_from_slice(&timestamp.to_be_bytes());
    key(&mut out, "arbitration_id");
    uint(&mut out, u64::from(frame.id));
    key(&mut out, "is_extended_id");
    boolean(&mut out, frame.extended);
    key(&mut out, "is_remote_frame");
    boolean(&mut out, frame.remote);
    key(&mut out, "is_error_frame");
    boolean(&mut out, false);
    key(&mut out, "channel");
    out.push(0xC0);
    key(&mut out, "dlc");
    uint(&mut out, u64::from(frame.len));
    key(&mut out, "data");
    let data: &[u8] = if frame.remote { &[] } else { frame.payload() };
    out.push(0xC4);
    out.push(data.len() as u8);
    out.extend_from_slice(data);
    key(&mut out, "is_fd");
    boolean(&mut out, false);
    key(&mut out, "bitrate_switch");
    boolean(&mut out, false);
    key(&mut out, "error_state_indicator");
    boolean(&mut out, false);
    out
}

fn key(out: &mut Vec<u8>, k: &str) {
    debug_assert!(k.len() < 32);
    out.push(0xA0 | k.len() as u8);
    out.extend_from_slice(k.as_bytes());
}

fn boolean(out: &mut Vec<u8>, b: bool) {
    out.push(if b { 0xC3 } else { 0xC2 });
}

fn uint(out: &mut Vec<u8>, v: u64) {
    if v < 0x80 {
        out.push(v as u8);
    } else if v <= 0xFF {
        out.extend_from_slice(&[0xCC, v as u8]);
    } else if v <= 0xFFFF {
        out.push(0xCD);
        out.extend_from_slice(&(v as u16).to_be_bytes());
    } else if v <= 0xFFFF_FFFF {
        out.push(0xCE);
        out.extend_from_slice(&(v as u32).to_be_bytes());
    } else {
        out.push(0xCF);
        out.extend_from_slice(&v.to_be_bytes());
    }
}

/// A decoded msgpack value (the subset python-can uses).
#[derive(Debug, Clone, PartialEq)]
enum Value<'a> {
    Nil,
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(&'a str),
    Bin(&'a [u8]),
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        let end = end.ok_or_else(|| format!("truncated msgpack at byte {}", self.pos))?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn be(&mut self, n: usize) -> Result<u64, String> {
        Ok(self
            .take(n)?
            .iter()
            .fold(0u64, |a, &b| (a << 8) | u64::from(b)))
    }
    fn value(&mut self) -> Result<Value<'a>, String> {
        let t = self.u8()?;
        Ok(match t {
            0x00..=0x7F => Value::Int(i128::from(t)),
            0xE0..=0xFF => Value::Int(i128::from(t as i8)),
            0xC0 => Value::Nil,
            0xC2 => Value::Bool(false),
            0xC3 => Value::Bool(true),
            0xCC => Value::Int(i128::from(self.be(1)?)),
            0xCD => Value::Int(i128::from(self.be(2)?)),
            0xCE => Value::Int(i128::from(self.be(4)?)),
            0xCF => Value::Int(i128::from(self.be(8)?)),
            0xD0 => Value::Int(i128::from(self.be(1)? as u8 as i8)),
            0xD1 => Value::Int(i128::from(self.be(2)? as u16 as i16)),
            0xD2 => Value::Int(i128::from(self.be(4)? as u32 as i32)),
            0xD3 => Value::Int(i128::from(self.be(8)? as i64)),
            0xCA => Value::Float(f64::from(f32::from_bits(self.be(4)? as u32))),
            0xCB => Value::Float(f64::from_bits(self.be(8)?)),
            0xA0..=0xBF => self.str(usize::from(t & 0x1F))?,
            0xD9 => {
                let n = self.be(1)? as usize;
                self.str(n)?
            }
            0xDA => {
                let n = self.be(2)? as usize;
                self.str(n)?
            }
            0xC4 => {
                let n = self.be(1)? as usize;
                Value::Bin(self.take(n)?)
            }
            0xC5 => {
                let n = self.be(2)? as usize;
                Value::Bin(self.take(n)?)
            }
            other => return Err(format!("unsupported msgpack type byte 0x{other:02X}")),
        })
    }
    fn str(&mut self, n: usize) -> Result<Value<'a>, String> {
        let b = self.take(n)?;
        std::str::from_utf8(b)
            .map(Value::Str)
            .map_err(|_| "msgpack string is not UTF-8".to_string())
    }
}

/// What a datagram carried.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    /// A classic data or remote frame.
    Frame(Frame, f64),
    /// An error frame (python-can `is_error_frame=True`).
    ErrorFrame,
}

/// Decode one python-can datagram. Missing keys take python-can's `Message` defaults
/// (notably `is_extended_id = True`), exactly as a python-can receiver would.
pub fn decode(buf: &[u8]) -> Result<Decoded, TransportError> {
    decode_inner(buf).map_err(TransportError::Malformed)
}

fn decode_inner(buf: &[u8]) -> Result<Decoded, String> {
    let mut r = Reader { buf, pos: 0 };
    let t = r.u8()?;
    let n = match t {
        0x80..=0x8F => usize::from(t & 0x0F),
        0xDE => r.be(2)? as usize,
        _ => {
            return Err(format!(
                "datagram is not a msgpack map (type byte 0x{t:02X})"
            ));
        }
    };
    let mut id: Option<i128> = None;
    let mut extended = true;
    let mut remote = false;
    let mut error = false;
    let mut fd = false;
    let mut dlc: Option<i128> = None;
    let mut data: &[u8] = &[];
    let mut timestamp = 0.0;
    for _ in 0..n {
        let k = match r.value()? {
            Value::Str(s) => s,
            other => return Err(format!("map key is not a string: {other:?}")),
        };
        let v = r.value()?;
        let as_bool = |v: &Value| match v {
            Value::Bool(b) => Ok(*b),
            other => Err(format!("`{k}` should be a bool, got {other:?}")),
        };
        match k {
            "timestamp" => {
                timestamp = match v {
                    Value::Float(f) => f,
                    Value::Int(i) => i as f64,
                    other => return Err(format!("`timestamp` should be a number, got {other:?}")),
                }
            }
            "arbitration_id" => match v {
                Value::Int(i) => id = Some(i),
                other => return Err(format!("`arbitration_id` should be an int, got {other:?}")),
            },
            "is_extended_id" => extended = as_bool(&v)?,
            "is_remote_frame" => remote = as_bool(&v)?,
            "is_error_frame" => error = as_bool(&v)?,
            "is_fd" => fd = as_bool(&v)?,
            "bitrate_switch" | "error_state_indicator" | "is_rx" => {
                as_bool(&v)?;
            }
            "channel" => {}
            "dlc" => match v {
                Value::Int(i) => dlc = Some(i),
                other => return Err(format!("`dlc` should be an int, got {other:?}")),
            },
            "data" => match v {
                Value::Bin(b) => data = b,
                Value::Nil => data = &[],
                other => return Err(format!("`data` should be bytes, got {other:?}")),
            },
            other => {
                return Err(format!(
                    "unknown key `{other}` (python-can would reject it too)"
                ));
            }
        }
    }
    if error {
        return Ok(Decoded::ErrorFrame);
    }
    if fd && data.len() > 8 {
        return Err(format!(
            "CAN FD frame with {} bytes is not supported",
            data.len()
        ));
    }
    let id = id.unwrap_or(0);
    let max = if extended { 0x1FFF_FFFF } else { 0x7FF };
    if !(0..=max).contains(&id) {
        return Err(format!(
            "arbitration_id 0x{id:X} out of range for {} id",
            if extended {
                "an extended"
            } else {
                "a standard"
            }
        ));
    }
    if data.len() > 8 {
        return Err(format!("{} data bytes in a classic CAN frame", data.len()));
    }
    let len = match dlc {
        Some(d) if (0..=8).contains(&d) => d as u8,
        Some(d) => return Err(format!("dlc {d} out of range 0..8")),
        None => data.len() as u8,
    };
    if !remote && usize::from(len) != data.len() {
        return Err(format!("dlc {len} but {} data bytes", data.len()));
    }
    let mut frame = if extended {
        Frame::new_extended(id as u32, data)
    } else {
        Frame::new(id as u32, data)
    }
    .map_err(|e| e.to_string())?;
    frame.remote = remote;
    frame.len = len;
    Ok(Decoded::Frame(frame, timestamp))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The datagram python-can 4.6.1 wrote for `Message(arbitration_id=0x601,
    /// is_extended_id=False, data=40 00 10 00 00 00 00 00, timestamp=0)` (captured in the
    /// research notes, reproduced by `tests/python/test_gateway_udp.py` against python-can).
    const CAPTURED_HEAD: &str =
        "8ba974696d657374616d70cb0000000000000000ae6172626974726174696f6e5f6964cd0601";

    fn hex(b: &[u8]) -> String {
        b.iter().map(|x| format!("{x:02x}")).collect()
    }

    #[test]
    fn encodes_like_python_can() {
        let f = Frame::new(0x601, &[0x40, 0, 0x10, 0, 0, 0, 0, 0]).unwrap();
        let d = encode(&f, 0.0);
        assert!(hex(&d).starts_with(CAPTURED_HEAD), "{}", hex(&d));
        assert_eq!(
            d.len(),
            162,
            "python-can's classic 8-byte datagram is 162 bytes"
        );
        assert!(hex(&d).contains("a464617461c4084000100000000000a569735f6664c2"));
        assert_eq!(decode(&d).unwrap(), Decoded::Frame(f, 0.0));
    }

    #[test]
    fn round_trips_extended_remote_and_empty() {
        for f in [
            Frame::new_extended(0x1ABC_DEF0, &[1, 2, 3]).unwrap(),
            Frame::new(0x080, &[]).unwrap(),
            Frame {
                remote: true,
                len: 8,
                data: [0; 8],
                ..Frame::new(0x701, &[]).unwrap()
            },
        ] {
            match decode(&encode(&f, 12.5)).unwrap() {
                Decoded::Frame(g, t) => {
                    assert_eq!(g, f);
                    assert_eq!(t, 12.5);
                }
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn missing_keys_take_python_can_defaults() {
        // {arbitration_id: 0x182, data: b"\x01", dlc: 1}: python-can reads an extended id.
        let mut d = vec![0x83];
        key(&mut d, "arbitration_id");
        uint(&mut d, 0x182);
        key(&mut d, "data");
        d.extend_from_slice(&[0xC4, 1, 1]);
        key(&mut d, "dlc");
        uint(&mut d, 1);
        match decode(&d).unwrap() {
            Decoded::Frame(f, _) => assert!(f.extended && f.id == 0x182),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn malformed_datagrams_are_errors_not_panics() {
        let good = encode(&Frame::new(0x181, &[1, 2, 3, 4]).unwrap(), 1.0);
        for cut in 0..good.len() {
            assert!(decode(&good[..cut]).is_err(), "cut at {cut}");
        }
        assert!(decode(b"hello").is_err());
        let mut bad_key = good.clone();
        bad_key[2] = b'X';
        assert!(decode(&bad_key).is_err());
        // Standard id beyond 11 bits.
        let mut f = Frame::new(0x181, &[]).unwrap();
        f.id = 0x900;
        assert!(decode(&encode(&f, 0.0)).is_err());
    }
}
