//! SDO (CiA 301 §7.2.4): expedited and segmented upload/download, aborts by name; a
//! sans-I/O client (one transfer at a time) and a server over any [`ObjectDictionary`].
//!
//! Command specifiers (byte 0): client initiate download `0x20|n<<2|e<<1|s`, initiate
//! upload `0x40`, download segment `t<<4|n<<1|c`, upload segment request `0x60|t<<4`;
//! server initiate download response `0x60`, initiate upload response `0x40|n<<2|e<<1|s`,
//! download segment response `0x20|t<<4`, upload segment `t<<4|n<<1|c`; abort `0x80`.

use super::cob;
use crate::frame::Frame;

/// An SDO abort code with its CiA 301 name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AbortCode(pub u32);

impl AbortCode {
    pub const TOGGLE: AbortCode = AbortCode(0x0503_0000);
    pub const TIMEOUT: AbortCode = AbortCode(0x0504_0000);
    pub const BAD_COMMAND: AbortCode = AbortCode(0x0504_0001);
    pub const READ_WRITE_ONLY: AbortCode = AbortCode(0x0601_0001);
    pub const READ_ONLY: AbortCode = AbortCode(0x0601_0002);
    pub const NO_OBJECT: AbortCode = AbortCode(0x0602_0000);
    pub const LENGTH: AbortCode = AbortCode(0x0607_0010);
    pub const NO_SUBINDEX: AbortCode = AbortCode(0x0609_0011);
    pub const VALUE_RANGE: AbortCode = AbortCode(0x0609_0030);
    pub const GENERAL: AbortCode = AbortCode(0x0800_0000);
    pub const DEVICE_STATE: AbortCode = AbortCode(0x0800_0022);

    pub fn name(self) -> &'static str {
        match self.0 {
            0x0503_0000 => "toggle bit not alternated",
            0x0504_0000 => "SDO protocol timed out",
            0x0504_0001 => "client/server command specifier not valid or unknown",
            0x0504_0002 => "invalid block size",
            0x0504_0005 => "out of memory",
            0x0601_0000 => "unsupported access to an object",
            0x0601_0001 => "attempt to read a write only object",
            0x0601_0002 => "attempt to write a read only object",
            0x0602_0000 => "object does not exist in the object dictionary",
            0x0604_0041 => "object cannot be mapped to the PDO",
            0x0604_0042 => {
                "the number and length of the objects to be mapped would exceed PDO length"
            }
            0x0604_0043 => "general parameter incompatibility",
            0x0606_0000 => "access failed due to a hardware error",
            0x0607_0010 => "data type does not match, length of service parameter does not match",
            0x0607_0012 => "data type does not match, length of service parameter too high",
            0x0607_0013 => "data type does not match, length of service parameter too low",
            0x0609_0011 => "sub-index does not exist",
            0x0609_0030 => "invalid value for parameter",
            0x0609_0031 => "value of parameter written too high",
            0x0609_0032 => "value of parameter written too low",
            0x0800_0000 => "general error",
            0x0800_0020 => "data cannot be transferred or stored to the application",
            0x0800_0021 => "data cannot be transferred because of local control",
            0x0800_0022 => "data cannot be transferred because of the present device state",
            0x0F00_FFBE => "EPOS4: password incorrect",
            0x0F00_FFBF => "EPOS4: illegal command",
            0x0F00_FFC0 => "EPOS4: wrong NMT state",
            _ => "unknown abort code",
        }
    }
}

impl std::fmt::Display for AbortCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "0x{:08X} ({})", self.0, self.name())
    }
}

fn frame(func: u16, node: u8, b: [u8; 8]) -> Frame {
    Frame::std(func + u16::from(node), &b)
}

fn mux(index: u16, sub: u8) -> [u8; 3] {
    let i = index.to_le_bytes();
    [i[0], i[1], sub]
}

fn with_mux(cs: u8, index: u16, sub: u8, data: [u8; 4]) -> [u8; 8] {
    let m = mux(index, sub);
    [cs, m[0], m[1], m[2], data[0], data[1], data[2], data[3]]
}

/// Client → server: read `index:sub`.
pub fn upload_request(node: u8, index: u16, sub: u8) -> Frame {
    frame(cob::SDO_RX, node, with_mux(0x40, index, sub, [0; 4]))
}

/// Client → server: write up to 4 bytes in one frame.
pub fn download_expedited(node: u8, index: u16, sub: u8, data: &[u8]) -> Frame {
    assert!(
        (1..=4).contains(&data.len()),
        "expedited SDO carries 1..4 bytes"
    );
    let n = (4 - data.len()) as u8;
    let mut d = [0u8; 4];
    d[..data.len()].copy_from_slice(data);
    frame(cob::SDO_RX, node, with_mux(0x23 | (n << 2), index, sub, d))
}

/// Either side: abort a transfer.
pub fn abort(func: u16, node: u8, index: u16, sub: u8, code: AbortCode) -> Frame {
    frame(func, node, with_mux(0x80, index, sub, code.0.to_le_bytes()))
}

/// How a client transfer ended.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SdoError {
    #[error("SDO 0x{index:04X}:{sub:02X} on node {node} aborted: {code}")]
    Aborted {
        node: u8,
        index: u16,
        sub: u8,
        code: AbortCode,
    },
    #[error("SDO 0x{index:04X}:{sub:02X} on node {node}: no answer within {timeout_ms} ms")]
    Timeout {
        node: u8,
        index: u16,
        sub: u8,
        timeout_ms: u64,
    },
    #[error("SDO 0x{index:04X}:{sub:02X} on node {node}: protocol error: {message}")]
    Protocol {
        node: u8,
        index: u16,
        sub: u8,
        message: String,
    },
}

#[derive(Debug, Clone)]
enum Phase {
    Upload {
        toggle: u8,
        data: Vec<u8>,
        started: bool,
    },
    Download {
        toggle: u8,
        data: Vec<u8>,
        sent: usize,
        segmented: bool,
    },
}

/// What the client wants after a server frame.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientStep {
    /// Send this frame and keep waiting.
    Send(Frame),
    /// Transfer complete (upload: the data; download: empty).
    Done(Vec<u8>),
    /// An initiate response for another object: a late answer to an earlier request
    /// (e.g. one that arrived after a loaded host's scheduling stall). Not ours; keep
    /// waiting for the right one until the timeout.
    Stale,
}

/// One SDO transfer in progress (client side).
#[derive(Debug, Clone)]
pub struct SdoClient {
    pub node: u8,
    pub index: u16,
    pub sub: u8,
    phase: Phase,
}

impl SdoClient {
    /// Start reading `index:sub`; send the returned frame.
    pub fn upload(node: u8, index: u16, sub: u8) -> (SdoClient, Frame) {
        let c = SdoClient {
            node,
            index,
            sub,
            phase: Phase::Upload {
                toggle: 0,
                data: Vec::new(),
                started: false,
            },
        };
        (c, upload_request(node, index, sub))
    }

    /// Start writing `data` (expedited up to 4 bytes, segmented above).
    pub fn download(node: u8, index: u16, sub: u8, data: &[u8]) -> (SdoClient, Frame) {
        let segmented = data.len() > 4 || data.is_empty();
        let first = if segmented {
            let size = (data.len() as u32).to_le_bytes();
            frame(cob::SDO_RX, node, with_mux(0x21, index, sub, size))
        } else {
            download_expedited(node, index, sub, data)
        };
        let c = SdoClient {
            node,
            index,
            sub,
            phase: Phase::Download {
                toggle: 0,
                data: data.to_vec(),
                sent: 0,
                segmented,
            },
        };
        (c, first)
    }

    /// Whether `f` is the server's answer channel for this transfer.
    pub fn is_response(&self, f: &Frame) -> bool {
        !f.extended && f.id == u32::from(cob::SDO_TX + u16::from(self.node)) && f.len == 8
    }

    /// The abort frame to send when the client gives up (timeout).
    pub fn abort_frame(&self, code: AbortCode) -> Frame {
        abort(cob::SDO_RX, self.node, self.index, self.sub, code)
    }

    /// Feed the server's response.
    pub fn on_response(&mut self, f: &Frame) -> Result<ClientStep, SdoError> {
        let d = f.data;
        let cs = d[0];
        if cs == 0x80 {
            return Err(SdoError::Aborted {
                node: self.node,
                index: self.index,
                sub: self.sub,
                code: AbortCode(u32::from_le_bytes([d[4], d[5], d[6], d[7]])),
            });
        }
        let mux_ok = u16::from_le_bytes([d[1], d[2]]) == self.index && d[3] == self.sub;
        let (node, index, sub) = (self.node, self.index, self.sub);
        let err = |message: String| SdoError::Protocol {
            node,
            index,
            sub,
            message,
        };
        match &mut self.phase {
            Phase::Upload {
                toggle,
                data,
                started,
            } => {
                if !*started {
                    if cs & 0xE0 != 0x40 {
                        return Err(err(format!("unexpected command 0x{cs:02X} to an upload")));
                    }
                    if !mux_ok {
                        return Ok(ClientStep::Stale);
                    }
                    if cs & 0x02 != 0 {
                        // Expedited; size indicated (s) or not (all 4 bytes).
                        let n = if cs & 0x01 != 0 {
                            4 - usize::from((cs >> 2) & 3)
                        } else {
                            4
                        };
                        return Ok(ClientStep::Done(d[4..4 + n].to_vec()));
                    }
                    *started = true;
                    return Ok(ClientStep::Send(frame(
                        cob::SDO_RX,
                        node,
                        [0x60, 0, 0, 0, 0, 0, 0, 0],
                    )));
                }
                if cs & 0xE0 != 0x00 {
                    return Err(err(format!("unexpected command 0x{cs:02X} in upload")));
                }
                if (cs >> 4) & 1 != *toggle {
                    return Err(err("toggle bit not alternated".into()));
                }
                let n = 7 - usize::from((cs >> 1) & 7);
                data.extend_from_slice(&d[1..1 + n]);
                if cs & 1 != 0 {
                    return Ok(ClientStep::Done(std::mem::take(data)));
                }
                *toggle ^= 1;
                Ok(ClientStep::Send(frame(
                    cob::SDO_RX,
                    node,
                    [0x60 | (*toggle << 4), 0, 0, 0, 0, 0, 0, 0],
                )))
            }
            Phase::Download {
                toggle,
                data,
                sent,
                segmented,
            } => {
                if *sent == 0 && cs == 0x60 {
                    if !mux_ok {
                        return Ok(ClientStep::Stale);
                    }
                    if !*segmented {
                        return Ok(ClientStep::Done(Vec::new()));
                    }
                } else if cs & 0xEF == 0x20 {
                    if (cs >> 4) & 1 != *toggle {
                        return Err(err("toggle bit not alternated".into()));
                    }
                    *toggle ^= 1;
                    if *sent >= data.len() {
                        return Ok(ClientStep::Done(Vec::new()));
                    }
                } else {
                    return Err(err(format!("unexpected command 0x{cs:02X} in download")));
                }
                let chunk = (data.len() - *sent).min(7);
                let last = *sent + chunk == data.len();
                let mut b = [0u8; 8];
                b[0] = (*toggle << 4) | (((7 - chunk) as u8) << 1) | u8::from(last);
                b[1..1 + chunk].copy_from_slice(&data[*sent..*sent + chunk]);
                *sent += chunk;
                if data.is_empty() {
                    *sent = 1; // an empty domain: one empty last segment
                }
                Ok(ClientStep::Send(frame(cob::SDO_RX, node, b)))
            }
        }
    }
}

/// What an SDO server exposes.
pub trait ObjectDictionary {
    fn read(&mut self, index: u16, sub: u8) -> Result<Vec<u8>, AbortCode>;
    fn write(&mut self, index: u16, sub: u8, data: &[u8]) -> Result<(), AbortCode>;
}

#[derive(Debug, Clone, Default)]
enum ServerPhase {
    #[default]
    Idle,
    Upload {
        index: u16,
        sub: u8,
        data: Vec<u8>,
        pos: usize,
        toggle: u8,
    },
    Download {
        index: u16,
        sub: u8,
        data: Vec<u8>,
        toggle: u8,
    },
}

/// SDO server for one node.
#[derive(Debug, Clone, Default)]
pub struct SdoServer {
    pub node: u8,
    phase: ServerPhase,
}

impl SdoServer {
    pub fn new(node: u8) -> Self {
        SdoServer {
            node,
            phase: ServerPhase::Idle,
        }
    }

    /// Whether `f` is a request to this server.
    pub fn is_request(&self, f: &Frame) -> bool {
        !f.extended && f.id == u32::from(cob::SDO_RX + u16::from(self.node))
    }

    /// Handle one request; returns the response to send (if any).
    pub fn on_request(&mut self, f: &Frame, od: &mut dyn ObjectDictionary) -> Option<Frame> {
        let node = self.node;
        let d = f.data;
        if f.len != 8 {
            let idx = u16::from_le_bytes([d[1], d[2]]);
            return Some(abort(cob::SDO_TX, node, idx, d[3], AbortCode::BAD_COMMAND));
        }
        let cs = d[0];
        let index = u16::from_le_bytes([d[1], d[2]]);
        let sub = d[3];
        let abort_with = |i, s, c| Some(abort(cob::SDO_TX, node, i, s, c));
        if cs == 0x80 {
            self.phase = ServerPhase::Idle;
            return None;
        }
        match cs >> 5 {
            // Initiate download.
            1 => {
                self.phase = ServerPhase::Idle;
                if cs & 0x02 != 0 {
                    let n = if cs & 0x01 != 0 {
                        4 - usize::from((cs >> 2) & 3)
                    } else {
                        4
                    };
                    match od.write(index, sub, &d[4..4 + n]) {
                        Ok(()) => {
                            Some(frame(cob::SDO_TX, node, with_mux(0x60, index, sub, [0; 4])))
                        }
                        Err(c) => abort_with(index, sub, c),
                    }
                } else {
                    self.phase = ServerPhase::Download {
                        index,
                        sub,
                        data: Vec::new(),
                        toggle: 0,
                    };
                    Some(frame(cob::SDO_TX, node, with_mux(0x60, index, sub, [0; 4])))
                }
            }
            // Initiate upload.
            2 => {
                self.phase = ServerPhase::Idle;
                match od.read(index, sub) {
                    Err(c) => abort_with(index, sub, c),
                    Ok(data) if data.len() <= 4 && !data.is_empty() => {
                        let n = (4 - data.len()) as u8;
                        let mut b = [0u8; 4];
                        b[..data.len()].copy_from_slice(&data);
                        Some(frame(
                            cob::SDO_TX,
                            node,
                            with_mux(0x43 | (n << 2), index, sub, b),
                        ))
                    }
                    Ok(data) => {
                        let size = (data.len() as u32).to_le_bytes();
                        self.phase = ServerPhase::Upload {
                            index,
                            sub,
                            data,
                            pos: 0,
                            toggle: 0,
                        };
                        Some(frame(cob::SDO_TX, node, with_mux(0x41, index, sub, size)))
                    }
                }
            }
            // Upload segment request.
            3 => match &mut self.phase {
                ServerPhase::Upload {
                    index,
                    sub,
                    data,
                    pos,
                    toggle,
                } => {
                    let (i, s) = (*index, *sub);
                    if (cs >> 4) & 1 != *toggle {
                        self.phase = ServerPhase::Idle;
                        return abort_with(i, s, AbortCode::TOGGLE);
                    }
                    let chunk = (data.len() - *pos).min(7);
                    let last = *pos + chunk == data.len();
                    let mut b = [0u8; 8];
                    b[0] = (*toggle << 4) | (((7 - chunk) as u8) << 1) | u8::from(last);
                    b[1..1 + chunk].copy_from_slice(&data[*pos..*pos + chunk]);
                    *pos += chunk;
                    *toggle ^= 1;
                    if last {
                        self.phase = ServerPhase::Idle;
                    }
                    Some(frame(cob::SDO_TX, node, b))
                }
                _ => abort_with(index, sub, AbortCode::BAD_COMMAND),
            },
            // Download segment.
            0 => match &mut self.phase {
                ServerPhase::Download {
                    index,
                    sub,
                    data,
                    toggle,
                } => {
                    let (i, s) = (*index, *sub);
                    if (cs >> 4) & 1 != *toggle {
                        self.phase = ServerPhase::Idle;
                        return abort_with(i, s, AbortCode::TOGGLE);
                    }
                    let n = 7 - usize::from((cs >> 1) & 7);
                    data.extend_from_slice(&d[1..1 + n]);
                    let resp = frame(
                        cob::SDO_TX,
                        node,
                        [0x20 | (*toggle << 4), 0, 0, 0, 0, 0, 0, 0],
                    );
                    *toggle ^= 1;
                    if cs & 1 != 0 {
                        let data = std::mem::take(data);
                        self.phase = ServerPhase::Idle;
                        if let Err(c) = od.write(i, s, &data) {
                            return abort_with(i, s, c);
                        }
                    }
                    Some(resp)
                }
                _ => abort_with(index, sub, AbortCode::BAD_COMMAND),
            },
            _ => abort_with(index, sub, AbortCode::BAD_COMMAND),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    struct Od(BTreeMap<(u16, u8), Vec<u8>>);
    impl ObjectDictionary for Od {
        fn read(&mut self, i: u16, s: u8) -> Result<Vec<u8>, AbortCode> {
            self.0.get(&(i, s)).cloned().ok_or(AbortCode::NO_OBJECT)
        }
        fn write(&mut self, i: u16, s: u8, d: &[u8]) -> Result<(), AbortCode> {
            if i == 0x6041 {
                return Err(AbortCode::READ_ONLY);
            }
            self.0.insert((i, s), d.to_vec());
            Ok(())
        }
    }

    fn f(id: u32, b: [u8; 8]) -> Frame {
        Frame::new(id, &b).unwrap()
    }

    /// The frames of CiA 301 / the research trace, built by hand.
    #[test]
    fn expedited_frames_by_hand() {
        assert_eq!(
            upload_request(1, 0x1000, 0),
            f(0x601, [0x40, 0x00, 0x10, 0, 0, 0, 0, 0])
        );
        assert_eq!(
            download_expedited(1, 0x1017, 0, &100u16.to_le_bytes()),
            f(0x601, [0x2B, 0x17, 0x10, 0, 0x64, 0, 0, 0])
        );
        assert_eq!(
            download_expedited(1, 0x6060, 0, &[8]),
            f(0x601, [0x2F, 0x60, 0x60, 0, 8, 0, 0, 0])
        );
        assert_eq!(
            download_expedited(1, 0x1006, 0, &10000u32.to_le_bytes()),
            f(0x601, [0x23, 0x06, 0x10, 0, 0x10, 0x27, 0, 0])
        );
        let (mut c, _) = SdoClient::upload(1, 0x1000, 0);
        // A late answer to an earlier request (0x6061:00) is not this transfer's.
        let stale = c
            .on_response(&f(0x581, [0x4F, 0x61, 0x60, 0x00, 0x08, 0, 0, 0]))
            .unwrap();
        assert_eq!(stale, ClientStep::Stale);
        let r = c
            .on_response(&f(0x581, [0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00]))
            .unwrap();
        assert_eq!(r, ClientStep::Done(vec![0x92, 0x01, 0x02, 0x00]));
        let (mut c, _) = SdoClient::download(1, 0x60C2, 1, &[1]);
        let stale = c
            .on_response(&f(0x581, [0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0]))
            .unwrap();
        assert_eq!(stale, ClientStep::Stale);
        let done = c
            .on_response(&f(0x581, [0x60, 0xC2, 0x60, 0x01, 0, 0, 0, 0]))
            .unwrap();
        assert_eq!(done, ClientStep::Done(Vec::new()));
        let (mut c, _) = SdoClient::download(1, 0x6041, 0, &[0, 0]);
        let e = c
            .on_response(&f(0x581, [0x80, 0x41, 0x60, 0x00, 0x02, 0x00, 0x01, 0x06]))
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "SDO 0x6041:00 on node 1 aborted: 0x06010002 (attempt to write a read only object)"
        );
        assert_eq!(
            AbortCode(0x0602_0000).name(),
            "object does not exist in the object dictionary"
        );
    }

    /// Segmented upload of the 0x1008 device name, frame by frame as in CiA 301 Fig. 38.
    #[test]
    fn segmented_upload_by_hand() {
        let (mut c, _) = SdoClient::upload(5, 0x1008, 0);
        let s = c
            .on_response(&f(0x585, [0x41, 0x08, 0x10, 0, 10, 0, 0, 0]))
            .unwrap();
        assert_eq!(s, ClientStep::Send(f(0x605, [0x60, 0, 0, 0, 0, 0, 0, 0])));
        // toggle 0, 7 bytes, not last: cs = 0x00
        let s = c
            .on_response(&f(0x585, [0x00, b'E', b'P', b'O', b'S', b'4', b' ', b'C']))
            .unwrap();
        assert_eq!(s, ClientStep::Send(f(0x605, [0x70, 0, 0, 0, 0, 0, 0, 0])));
        // toggle 1, 3 bytes (n = 4), last: cs = 0x10 | 4<<1 | 1 = 0x19
        let s = c
            .on_response(&f(0x585, [0x19, b'A', b'N', b'!', 0, 0, 0, 0]))
            .unwrap();
        assert_eq!(s, ClientStep::Done(b"EPOS4 CAN!".to_vec()));
        // A repeated toggle is a protocol error.
        let (mut c, _) = SdoClient::upload(5, 0x1008, 0);
        c.on_response(&f(0x585, [0x41, 0x08, 0x10, 0, 10, 0, 0, 0]))
            .unwrap();
        assert!(
            c.on_response(&f(0x585, [0x10, 1, 2, 3, 4, 5, 6, 7]))
                .is_err()
        );
    }

    /// Client against server, both directions, short and long values, and aborts.
    #[test]
    fn client_against_server() {
        let mut od = Od(BTreeMap::new());
        od.0.insert((0x1000, 0), vec![0x92, 0x01, 0x02, 0x00]);
        let mut server = SdoServer::new(3);
        let run = |c: &mut SdoClient, first: Frame, server: &mut SdoServer, od: &mut Od| {
            let mut req = first;
            loop {
                assert!(server.is_request(&req));
                let resp = server.on_request(&req, od).unwrap();
                assert!(c.is_response(&resp));
                match c.on_response(&resp)? {
                    ClientStep::Send(n) => req = n,
                    ClientStep::Done(d) => return Ok(d),
                    ClientStep::Stale => panic!("the server answered another object"),
                }
            }
        };
        for value in [
            vec![1u8],
            vec![1, 2, 3, 4],
            (0..23).collect::<Vec<u8>>(),
            (0..14).collect(),
        ] {
            let (mut c, first) = SdoClient::download(3, 0x2000, 1, &value);
            assert_eq!(run(&mut c, first, &mut server, &mut od), Ok(vec![]));
            let (mut c, first) = SdoClient::upload(3, 0x2000, 1);
            assert_eq!(run(&mut c, first, &mut server, &mut od), Ok(value.clone()));
        }
        let (mut c, first) = SdoClient::upload(3, 0x2222, 0);
        assert!(matches!(
            run(&mut c, first, &mut server, &mut od),
            Err(SdoError::Aborted {
                code: AbortCode::NO_OBJECT,
                ..
            })
        ));
        let (mut c, first) = SdoClient::download(3, 0x6041, 0, &[0, 0]);
        assert!(matches!(
            run(&mut c, first, &mut server, &mut od),
            Err(SdoError::Aborted {
                code: AbortCode::READ_ONLY,
                ..
            })
        ));
    }
}
