//! The wire format between the master and an FMU host process: length-prefixed binary
//! frames over the child's stdin/stdout pipes.
//!
//! Request: `u32 length (little endian) | u8 opcode | payload`; reply: `u32 length | u8
//! status (0 ok, 1 error) | payload`, an error's payload being the message as UTF-8. Numbers
//! are little-endian; lists carry a `u32` count. A hand-written format instead of serde
//! keeps a `doStep` round trip to two small `write`/`read` pairs.

use std::io::{self, Read, Write};

/// Operation codes. One per [`crate::instance::CoSimInstance`] method, plus the opening
/// `Instantiate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Op {
    Instantiate = 0,
    SetReal = 1,
    GetReal = 2,
    SetInteger = 3,
    GetInteger = 4,
    SetBoolean = 5,
    GetBoolean = 6,
    SetString = 7,
    GetString = 8,
    EnterInitializationMode = 9,
    ExitInitializationMode = 10,
    DoStep = 11,
    Terminate = 12,
    Reset = 13,
    SaveState = 14,
    RestoreState = 15,
    FreeState = 16,
    SerializeState = 17,
    DeserializeState = 18,
}

impl Op {
    pub fn from_u8(b: u8) -> Option<Op> {
        use Op::*;
        Some(match b {
            0 => Instantiate,
            1 => SetReal,
            2 => GetReal,
            3 => SetInteger,
            4 => GetInteger,
            5 => SetBoolean,
            6 => GetBoolean,
            7 => SetString,
            8 => GetString,
            9 => EnterInitializationMode,
            10 => ExitInitializationMode,
            11 => DoStep,
            12 => Terminate,
            13 => Reset,
            14 => SaveState,
            15 => RestoreState,
            16 => FreeState,
            17 => SerializeState,
            18 => DeserializeState,
            _ => return None,
        })
    }

    /// The FMI function (or functions) the operation calls, for error messages.
    pub fn fmi_function(self, fmi3: bool) -> &'static str {
        use Op::*;
        match (self, fmi3) {
            (Instantiate, false) => "fmi2Instantiate",
            (Instantiate, true) => "fmi3InstantiateCoSimulation",
            (SetReal, false) => "fmi2SetReal",
            (SetReal, true) => "fmi3SetFloat64",
            (GetReal, false) => "fmi2GetReal",
            (GetReal, true) => "fmi3GetFloat64",
            (SetInteger, false) => "fmi2SetInteger",
            (SetInteger, true) => "fmi3SetInt*",
            (GetInteger, false) => "fmi2GetInteger",
            (GetInteger, true) => "fmi3GetInt*",
            (SetBoolean, false) => "fmi2SetBoolean",
            (SetBoolean, true) => "fmi3SetBoolean",
            (GetBoolean, false) => "fmi2GetBoolean",
            (GetBoolean, true) => "fmi3GetBoolean",
            (SetString, false) => "fmi2SetString",
            (SetString, true) => "fmi3SetString",
            (GetString, false) => "fmi2GetString",
            (GetString, true) => "fmi3GetString",
            (EnterInitializationMode, false) => "fmi2EnterInitializationMode",
            (EnterInitializationMode, true) => "fmi3EnterInitializationMode",
            (ExitInitializationMode, false) => "fmi2ExitInitializationMode",
            (ExitInitializationMode, true) => "fmi3ExitInitializationMode",
            (DoStep, false) => "fmi2DoStep",
            (DoStep, true) => "fmi3DoStep",
            (Terminate, false) => "fmi2Terminate",
            (Terminate, true) => "fmi3Terminate",
            (Reset, false) => "fmi2Reset",
            (Reset, true) => "fmi3Reset",
            (SaveState, false) => "fmi2GetFMUstate",
            (SaveState, true) => "fmi3GetFMUState",
            (RestoreState, false) => "fmi2SetFMUstate",
            (RestoreState, true) => "fmi3SetFMUState",
            (FreeState, false) => "fmi2FreeFMUstate",
            (FreeState, true) => "fmi3FreeFMUState",
            (SerializeState, false) => "fmi2SerializeFMUstate",
            (SerializeState, true) => "fmi3SerializeFMUState",
            (DeserializeState, false) => "fmi2DeSerializeFMUstate",
            (DeserializeState, true) => "fmi3DeserializeFMUState",
        }
    }
}

/// Largest frame accepted (strings and serialized states included).
pub const MAX_FRAME: usize = 256 * 1024 * 1024;

/// A frame being built.
#[derive(Default)]
pub struct Writer {
    pub buf: Vec<u8>,
}

impl Writer {
    /// Starts a frame with a placeholder length and the tag byte.
    pub fn start(&mut self, tag: u8) {
        self.buf.clear();
        self.buf.extend_from_slice(&[0, 0, 0, 0, tag]);
    }
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn len_of(&mut self, n: usize) {
        self.u32(u32::try_from(n).unwrap_or(u32::MAX));
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.len_of(b.len());
        self.buf.extend_from_slice(b);
    }
    pub fn str(&mut self, s: &str) {
        self.bytes(s.as_bytes());
    }
    pub fn u32s(&mut self, v: &[u32]) {
        self.len_of(v.len());
        for x in v {
            self.u32(*x);
        }
    }
    pub fn f64s(&mut self, v: &[f64]) {
        self.len_of(v.len());
        for x in v {
            self.f64(*x);
        }
    }
    pub fn i64s(&mut self, v: &[i64]) {
        self.len_of(v.len());
        for x in v {
            self.u64(*x as u64);
        }
    }
    pub fn bools(&mut self, v: &[bool]) {
        self.len_of(v.len());
        for x in v {
            self.u8(u8::from(*x));
        }
    }
    pub fn strs(&mut self, v: &[String]) {
        self.len_of(v.len());
        for x in v {
            self.str(x);
        }
    }
    /// Fills in the length and returns the finished frame.
    pub fn finish(&mut self) -> &[u8] {
        let len = u32::try_from(self.buf.len() - 4).unwrap_or(u32::MAX);
        self.buf[..4].copy_from_slice(&len.to_le_bytes());
        &self.buf
    }
    pub fn send(&mut self, out: &mut impl Write) -> io::Result<()> {
        out.write_all(self.finish())?;
        out.flush()
    }
}

/// Reads a frame body (after the length) from a blocking reader.
pub fn read_frame(input: &mut impl Read, buf: &mut Vec<u8>) -> io::Result<()> {
    let mut len = [0u8; 4];
    input.read_exact(&mut len)?;
    let len = u32::from_le_bytes(len) as usize;
    if len == 0 || len > MAX_FRAME {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("bad frame length {len}"),
        ));
    }
    buf.resize(len, 0);
    input.read_exact(buf)
}

/// Decodes a frame body.
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

fn short() -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, "truncated frame")
}

impl<'a> Reader<'a> {
    pub fn new(data: &'a [u8]) -> Reader<'a> {
        Reader { data, pos: 0 }
    }
    fn take(&mut self, n: usize) -> io::Result<&'a [u8]> {
        let end = self.pos.checked_add(n).ok_or_else(short)?;
        let s = self.data.get(self.pos..end).ok_or_else(short)?;
        self.pos = end;
        Ok(s)
    }
    pub fn u8(&mut self) -> io::Result<u8> {
        Ok(self.take(1)?[0])
    }
    pub fn u32(&mut self) -> io::Result<u32> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    pub fn u64(&mut self) -> io::Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    pub fn f64(&mut self) -> io::Result<f64> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn count(&mut self, item: usize) -> io::Result<usize> {
        let n = self.u32()? as usize;
        if n.saturating_mul(item) > self.data.len() - self.pos {
            return Err(short());
        }
        Ok(n)
    }
    pub fn bytes(&mut self) -> io::Result<Vec<u8>> {
        let n = self.count(1)?;
        Ok(self.take(n)?.to_vec())
    }
    pub fn str(&mut self) -> io::Result<String> {
        String::from_utf8(self.bytes()?)
            .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "string is not UTF-8"))
    }
    pub fn u32s(&mut self) -> io::Result<Vec<u32>> {
        let n = self.count(4)?;
        (0..n).map(|_| self.u32()).collect()
    }
    pub fn f64s_into(&mut self, out: &mut [f64]) -> io::Result<()> {
        let n = self.count(8)?;
        if n != out.len() {
            return Err(short());
        }
        for x in out {
            *x = self.f64()?;
        }
        Ok(())
    }
    pub fn f64s(&mut self) -> io::Result<Vec<f64>> {
        let n = self.count(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    pub fn i64s(&mut self) -> io::Result<Vec<i64>> {
        let n = self.count(8)?;
        (0..n).map(|_| self.u64().map(|v| v as i64)).collect()
    }
    pub fn bools(&mut self) -> io::Result<Vec<bool>> {
        let n = self.count(1)?;
        (0..n).map(|_| self.u8().map(|v| v != 0)).collect()
    }
    pub fn strs(&mut self) -> io::Result<Vec<String>> {
        let n = self.count(4)?;
        (0..n).map(|_| self.str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip() {
        let mut w = Writer::default();
        w.start(Op::SetString as u8);
        w.u32s(&[1, 2]);
        w.f64s(&[1.5, f64::INFINITY]);
        w.i64s(&[-3, i64::MAX]);
        w.bools(&[true, false]);
        w.strs(&["a".into(), "ü".into()]);
        let frame = w.finish().to_vec();
        let mut body = Vec::new();
        read_frame(&mut frame.as_slice(), &mut body).unwrap();
        let mut r = Reader::new(&body);
        assert_eq!(Op::from_u8(r.u8().unwrap()), Some(Op::SetString));
        assert_eq!(r.u32s().unwrap(), [1, 2]);
        assert_eq!(r.f64s().unwrap(), [1.5, f64::INFINITY]);
        assert_eq!(r.i64s().unwrap(), [-3, i64::MAX]);
        assert_eq!(r.bools().unwrap(), [true, false]);
        assert_eq!(r.strs().unwrap(), ["a", "ü"]);
        assert!(r.u8().is_err(), "reading past the end fails");
        // A count larger than the frame is refused before allocating.
        let mut bad = Writer::default();
        bad.start(0);
        bad.u32(u32::MAX);
        let f = bad.finish().to_vec();
        let mut r = Reader::new(&f[5..]);
        assert!(r.f64s().is_err());
    }
}
