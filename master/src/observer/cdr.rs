//! Typed MCAP messages: ROS 2 message definitions (`ros2msg` schemas) and their CDR
//! encoding, written by hand because every message here has a layout fixed at `start`.
//!
//! Formatting numbers as JSON text was most of what an MCAP row cost; CDR is the values'
//! own bytes at fixed offsets. A [`Template`] is one message laid out once (encapsulation
//! header, padding, strings, sequence lengths, zeros where values go) plus where its values
//! go, runs of `float64`s from consecutive row columns as one piece. A message is written
//! by copying the layout into the chunk being assembled and writing the values into the
//! copy (filling a template first and copying it after cost more: the copy read back bytes
//! just stored, which the CPU forwards slowly). Foxglove,
//! the `mcap` CLI and `mcap-ros2-support` decode these messages from the schema alone.
//!
//! The wire format is plain little-endian CDR (XCDR1, as ROS 2 writes it): a 4-byte
//! encapsulation header `00 01 00 00`, then each primitive aligned to its own size counted
//! from the end of that header; strings are a `uint32` length including the terminating
//! NUL, then the bytes and the NUL; sequences a `uint32` count, then the elements.

use crate::model_description::ValueKind;

/// Little-endian plain CDR.
const ENCAPSULATION: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// The `ros2msg` definition of `builtin_interfaces/Time`, for schemas that use it.
pub(crate) const TIME_DEFINITION: &str = "int32 sec\nuint32 nanosec\n";
/// `std_msgs/Header`.
pub(crate) const HEADER_DEFINITION: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
/// `sensor_msgs/JointState` (ROS 2).
pub(crate) const JOINT_STATE_DEFINITION: &str = "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n";

/// A `ros2msg` schema: the message's own definition followed by each dependency as
/// `MSG: <type>` blocks between separator lines, the layout `ros2 bag` writes.
pub(crate) fn schema_text(definition: &str, dependencies: &[(&str, &str)]) -> String {
    let mut out = definition.to_owned();
    for (name, text) in dependencies {
        out.push_str(&"=".repeat(80));
        out.push_str("\nMSG: ");
        out.push_str(name);
        out.push('\n');
        out.push_str(text);
    }
    out
}

/// What a value slot of a template is filled with, per row `[time, values…]`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Value {
    /// `float64` from a row column.
    Real(usize),
    /// `int64` from a row column (FMI integers and enumerations; the row carries f64).
    Integer(usize),
    /// `bool` from a row column (non-zero is true).
    Boolean(usize),
    /// `float64` NaN: a joint state entry the view maps no variable to.
    Missing,
    /// `builtin_interfaces/Time.sec` of the row's time (clamped at zero).
    StampSec,
    /// `builtin_interfaces/Time.nanosec` of the row's time.
    StampNanosec,
}

impl Value {
    fn size(self) -> usize {
        match self {
            Value::Real(_) | Value::Integer(_) | Value::Missing => 8,
            Value::Boolean(_) => 1,
            Value::StampSec | Value::StampNanosec => 4,
        }
    }

    /// The slot type for a recorded variable of `kind` in row column `col`, and its
    /// `ros2msg` type name.
    pub(crate) fn for_kind(kind: ValueKind, col: usize) -> (Value, &'static str) {
        match kind {
            ValueKind::Real => (Value::Real(col), "float64"),
            ValueKind::Boolean => (Value::Boolean(col), "bool"),
            _ => (Value::Integer(col), "int64"),
        }
    }
}

/// Lays out one message; see the module docs.
pub(crate) struct Builder {
    bytes: Vec<u8>,
    slots: Vec<(usize, Value)>,
}

impl Builder {
    pub fn new() -> Builder {
        Builder {
            bytes: ENCAPSULATION.to_vec(),
            slots: Vec::new(),
        }
    }

    fn align(&mut self, size: usize) {
        while !(self.bytes.len() - ENCAPSULATION.len()).is_multiple_of(size) {
            self.bytes.push(0);
        }
    }

    /// A value filled in per row.
    pub fn value(&mut self, v: Value) -> &mut Builder {
        let size = v.size();
        self.align(size);
        self.slots.push((self.bytes.len(), v));
        self.bytes.resize(self.bytes.len() + size, 0);
        self
    }

    /// `builtin_interfaces/Time` of the row's time.
    pub fn stamp(&mut self) -> &mut Builder {
        self.value(Value::StampSec).value(Value::StampNanosec)
    }

    /// A `uint32` that never changes (a sequence length).
    pub fn length(&mut self, n: usize) -> &mut Builder {
        self.align(4);
        let n = u32::try_from(n).expect("sequence lengths fit in 32 bits");
        self.bytes.extend_from_slice(&n.to_le_bytes());
        self
    }

    /// A `string` that never changes.
    pub fn string(&mut self, s: &str) -> &mut Builder {
        self.length(s.len() + 1);
        self.bytes.extend_from_slice(s.as_bytes());
        self.bytes.push(0);
        self
    }

    /// The layout and its value slots, runs of `float64`s from consecutive row columns
    /// merged (a component's message is its encapsulation header, `time`, then one run).
    pub fn finish(&mut self) -> Template {
        let mut pieces: Vec<Piece> = Vec::new();
        for (at, v) in std::mem::take(&mut self.slots) {
            match (v, pieces.last_mut()) {
                // Right after the run's last value (no padding between) and from the next
                // column: the run grows.
                (
                    Value::Real(c),
                    Some(Piece::Reals {
                        at: run_at,
                        column,
                        count,
                    }),
                ) if c == *column + *count && at == *run_at + 8 * *count => {
                    *count += 1;
                }
                (Value::Real(c), _) => pieces.push(Piece::Reals {
                    at,
                    column: c,
                    count: 1,
                }),
                (value, _) => pieces.push(Piece::Slot { at, value }),
            }
        }
        Template {
            bytes: std::mem::take(&mut self.bytes),
            pieces,
        }
    }
}

/// Where a [`Template`]'s values go.
#[derive(Debug, Clone, Copy)]
enum Piece {
    /// `count` `float64`s from row columns `column..column + count`, at byte `at`.
    Reals {
        at: usize,
        column: usize,
        count: usize,
    },
    /// Any other value, at byte `at`.
    Slot { at: usize, value: Value },
}

/// One message layout with its value slots.
///
/// A message is written by copying [`Template::bytes`] into place (one copy of bytes the
/// CPU has not just stored) and then [`Template::patch`]ing the values into the copy, so
/// nothing is read back right after being written.
#[derive(Debug, Clone)]
pub(crate) struct Template {
    /// The layout with zeros where the values go.
    bytes: Vec<u8>,
    pieces: Vec<Piece>,
}

impl Template {
    /// The message layout (constant for every row but its values).
    pub fn bytes(&self) -> &[u8] {
        &self.bytes
    }

    /// Writes the values of one row `[time, values…]` into `message`, a copy of
    /// [`Template::bytes`].
    pub fn patch(&self, row: &[f64], message: &mut [u8]) {
        for piece in &self.pieces {
            match *piece {
                Piece::Reals { at, column, count } => {
                    let to = &mut message[at..at + 8 * count];
                    for (to, v) in to.chunks_exact_mut(8).zip(&row[column..column + count]) {
                        to.copy_from_slice(&v.to_le_bytes());
                    }
                }
                Piece::Slot { at, value } => put_value(value, row, &mut message[at..]),
            }
        }
    }

    /// Appends the message of one row to `out`.
    pub fn write(&self, row: &[f64], out: &mut Vec<u8>) {
        let start = out.len();
        out.extend_from_slice(&self.bytes);
        self.patch(row, &mut out[start..]);
    }
}

/// Writes one value at the start of `to`.
fn put_value(v: Value, row: &[f64], to: &mut [u8]) {
    let ns = || (row[0] * 1e9).round().max(0.0) as u64;
    match v {
        Value::Real(c) => put(to, row[c].to_le_bytes()),
        Value::Integer(c) => put(to, (row[c] as i64).to_le_bytes()),
        Value::Boolean(c) => to[0] = u8::from(row[c] != 0.0),
        Value::Missing => put(to, f64::NAN.to_le_bytes()),
        Value::StampSec => put(
            to,
            i32::try_from(ns() / 1_000_000_000)
                .unwrap_or(i32::MAX)
                .to_le_bytes(),
        ),
        Value::StampNanosec => put(to, ((ns() % 1_000_000_000) as u32).to_le_bytes()),
    }
}

fn put<const N: usize>(to: &mut [u8], v: [u8; N]) {
    to[..N].copy_from_slice(&v);
}

/// A ROS 2 field name for `name`: lower-case letters, digits and single underscores,
/// starting with a letter (`J11` → `j11`, `der(x)` → `der_x`, `2nd` → `v_2nd`).
/// Callers make the result unique within a message.
pub(crate) fn field_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for c in name.chars() {
        let c = c.to_ascii_lowercase();
        if c.is_ascii_lowercase() || c.is_ascii_digit() {
            out.push(c);
        } else if !out.is_empty() && !out.ends_with('_') {
            out.push('_');
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    if out.is_empty() {
        out.push('v');
    } else if !out.starts_with(|c: char| c.is_ascii_lowercase()) {
        out.insert_str(0, "v_");
    }
    out
}

/// Whether `name` is already a ROS 2 field name.
pub(crate) fn is_field_name(name: &str) -> bool {
    field_name(name) == name
}

/// A ROS 2 message name for `name`: CamelCase letters and digits, starting with an
/// upper-case letter (`joint1.motor` → `Joint1Motor`).
pub(crate) fn message_name(name: &str) -> String {
    let mut out = String::new();
    let mut upper = true;
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(if upper { c.to_ascii_uppercase() } else { c });
            upper = false;
        } else {
            upper = true;
        }
    }
    if !out.starts_with(|c: char| c.is_ascii_uppercase()) {
        out.insert(0, 'M');
    }
    out
}

/// `base`, or `base_2`, `base_3`, … : the first one not in `taken` (which it joins).
pub(crate) fn unique(base: String, taken: &mut Vec<String>, separator: &str) -> String {
    let mut name = base.clone();
    let mut n = 2;
    while taken.contains(&name) {
        name = format!("{base}{separator}{n}");
        n += 1;
    }
    taken.push(name.clone());
    name
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_aligned_to_their_size_after_the_header() {
        // bool at 0, padding to 8, float64 at 8, string "ab" (len 3) at 16..23,
        // Time at 24 (aligned 4), then float64 at 32.
        let mut b = Builder::new();
        b.value(Value::Boolean(1))
            .value(Value::Real(2))
            .string("ab")
            .stamp()
            .value(Value::Integer(3));
        let t = b.finish();
        let mut bytes = vec![0xAA]; // the message is appended after what is there
        t.write(&[1.5, 1.0, -2.25, 7.0], &mut bytes);
        assert_eq!(bytes.remove(0), 0xAA);
        assert_eq!(bytes.len(), t.bytes().len());
        assert_eq!(bytes[..4], ENCAPSULATION);
        let body = &bytes[4..];
        assert_eq!(body[0], 1);
        assert_eq!(body[8..16], (-2.25f64).to_le_bytes());
        assert_eq!(body[16..20], 3u32.to_le_bytes());
        assert_eq!(&body[20..23], b"ab\0");
        assert_eq!(body[24..28], 1i32.to_le_bytes());
        assert_eq!(body[28..32], 500_000_000u32.to_le_bytes());
        assert_eq!(body[32..40], 7i64.to_le_bytes());
        assert_eq!(body.len(), 40);
    }

    #[test]
    fn names_become_valid_ros_identifiers() {
        assert_eq!(field_name("J11"), "j11");
        assert_eq!(field_name("der(x)"), "der_x");
        assert_eq!(field_name("a__b_"), "a_b");
        assert_eq!(field_name("2nd"), "v_2nd");
        assert_eq!(field_name("_"), "v");
        assert!(is_field_name("theta_dyn_1") && !is_field_name("Theta"));
        assert_eq!(message_name("joint1.motor"), "Joint1Motor");
        assert_eq!(message_name("3x"), "M3x");
        let mut taken = vec!["q".to_owned()];
        assert_eq!(unique("q".into(), &mut taken, "_"), "q_2");
        assert_eq!(unique("q".into(), &mut taken, "_"), "q_3");
    }
}
