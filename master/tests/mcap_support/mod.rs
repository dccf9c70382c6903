//! Decoding the MCAP results' messages in tests, independently of the writer: JSON as it
//! is, and CDR by reading the `ros2msg` schema text (the message definition and its `MSG:`
//! dependency blocks) and walking the bytes with CDR's alignment rules. The result is a
//! `serde_json::Value` either way, so tests index both alike (`m["q1"]`, `m["position"][0]`).
//! Time values decode as `{"sec": …, "nanosec": …}` objects.

#![allow(dead_code)]

use std::collections::HashMap;

use serde_json::{Map, Value};

/// A message's data decoded according to its channel's encoding and schema.
pub fn decode(message: &mcap::Message) -> Value {
    match message.channel.message_encoding.as_str() {
        "json" => serde_json::from_slice(&message.data).expect("valid JSON"),
        "cdr" => {
            let schema = message
                .channel
                .schema
                .as_ref()
                .expect("a CDR channel has a schema");
            assert_eq!(schema.encoding, "ros2msg");
            let text = std::str::from_utf8(&schema.data).expect("UTF-8 schema");
            decode_cdr(&schema.name, text, &message.data)
        }
        other => panic!("unexpected message encoding {other}"),
    }
}

/// `name` → list of `(type, field name, is sequence)`.
fn definitions(name: &str, text: &str) -> HashMap<String, Vec<(String, String, bool)>> {
    let mut defs = HashMap::new();
    let mut current = short(name);
    let mut fields = Vec::new();
    for line in text.lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        if line.chars().all(|c| c == '=') {
            defs.insert(std::mem::take(&mut current), std::mem::take(&mut fields));
            continue;
        }
        if let Some(dep) = line.strip_prefix("MSG: ") {
            current = short(dep);
            continue;
        }
        let mut parts = line.split_whitespace();
        let ty = parts.next().unwrap();
        let field = parts.next().expect("type and name");
        let (ty, seq) = match ty.strip_suffix("[]") {
            Some(t) => (t, true),
            None => (ty, false),
        };
        fields.push((short(ty), field.to_owned(), seq));
    }
    defs.insert(current, fields);
    defs
}

/// `pkg/msg/Name` and `pkg/Name` both → `pkg/Name`.
fn short(name: &str) -> String {
    name.replace("/msg/", "/")
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> &[u8] {
        // Primitives align to their size, counted after the 4-byte encapsulation header.
        while !(self.at - 4).is_multiple_of(n.min(8)) {
            self.at += 1;
        }
        let s = &self.data[self.at..self.at + n];
        self.at += n;
        s
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn primitive(&mut self, ty: &str) -> Option<Value> {
        Some(match ty {
            "float64" => {
                let v = f64::from_le_bytes(self.take(8).try_into().unwrap());
                serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
            }
            "int64" => i64::from_le_bytes(self.take(8).try_into().unwrap()).into(),
            "int32" => i32::from_le_bytes(self.take(4).try_into().unwrap()).into(),
            "uint32" => self.u32().into(),
            "bool" => Value::Bool(self.take(1)[0] != 0),
            "string" => {
                let n = self.u32() as usize;
                let bytes = &self.data[self.at..self.at + n];
                self.at += n;
                assert_eq!(bytes.last(), Some(&0), "strings end with NUL");
                Value::String(String::from_utf8(bytes[..n - 1].to_vec()).unwrap())
            }
            _ => return None,
        })
    }
    fn message(&mut self, ty: &str, defs: &HashMap<String, Vec<(String, String, bool)>>) -> Value {
        let fields = defs
            .get(ty)
            .or_else(|| {
                // A bare dependency name (`Header`) within its own package.
                defs.iter()
                    .find(|(k, _)| k.ends_with(&format!("/{ty}")))
                    .map(|(_, v)| v)
            })
            .unwrap_or_else(|| panic!("no definition for {ty}"));
        let mut out = Map::new();
        for (fty, name, seq) in fields {
            let one = |r: &mut Self| r.primitive(fty).unwrap_or_else(|| r.message(fty, defs));
            let v = if *seq {
                let n = self.u32();
                Value::Array((0..n).map(|_| one(self)).collect())
            } else {
                one(self)
            };
            out.insert(name.clone(), v);
        }
        Value::Object(out)
    }
}

/// One CDR message of the schema `name` with definition `text`.
pub fn decode_cdr(name: &str, text: &str, data: &[u8]) -> Value {
    assert_eq!(data[..4], [0, 1, 0, 0], "little-endian plain CDR");
    let defs = definitions(name, text);
    let mut r = Reader { data, at: 4 };
    let v = r.message(&short(name), &defs);
    assert!(data.len() - r.at < 8, "trailing bytes beyond padding");
    v
}

/// NaN decodes to JSON null; this reads a float64 field back (NaN for null).
pub fn f64_of(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}
