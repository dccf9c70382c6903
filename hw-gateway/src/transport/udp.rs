//! python-can's `udp_multicast` bus: one msgpack datagram per frame ([`super::msgpack`])
//! to a multicast group, hop limit 1.
//!
//! Receiving: a socket with `SO_REUSEADDR` + `SO_REUSEPORT` (so python-can peers and other
//! gateways on the host share the port), bound to the group address on IPv4 (Linux then
//! delivers only that group's datagrams, unlike python-can's wildcard bind) and to `[::]`
//! on IPv6, joined on the default interface. Sending: a second socket on an ephemeral port,
//! so our own datagrams, which come back through multicast loopback, are recognised by
//! their source port and dropped (python-can peers all send from the group port, so they
//! can never collide with ours).

use super::{CanBus, TransportError, msgpack};
use crate::frame::Frame;
use socket2::{Domain, Protocol, SockAddr, Socket, Type};
use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr, UdpSocket};
use std::os::fd::{AsRawFd, RawFd};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// python-can's default port.
pub const DEFAULT_PORT: u16 = 43113;

/// A python-can compatible UDP multicast bus.
pub struct UdpMulticastBus {
    spec: String,
    group: SocketAddr,
    rx: UdpSocket,
    tx: UdpSocket,
    own_port: u16,
    buf: Vec<u8>,
    /// Own datagrams dropped so far (multicast loopback).
    pub own_dropped: u64,
}

fn spec_err(spec: &str, message: impl Into<String>) -> TransportError {
    TransportError::Spec {
        spec: format!("udp:{spec}"),
        message: message.into(),
    }
}

/// Parse `239.74.163.2:43113`, `[ff15::1]:43113` or a bare group (default port).
pub fn parse_group(spec: &str) -> Result<SocketAddr, TransportError> {
    let addr = if let Ok(a) = spec.parse::<SocketAddr>() {
        a
    } else if let Ok(ip) = spec.trim_matches(['[', ']']).parse::<IpAddr>() {
        SocketAddr::new(ip, DEFAULT_PORT)
    } else {
        return Err(spec_err(
            spec,
            "expected a multicast group and port, e.g. udp:239.74.163.2:43113 or udp:[ff15:7079:7468:6f6e:6465:6d6f:6d63:6173]:43113",
        ));
    };
    if !addr.ip().is_multicast() {
        return Err(spec_err(
            spec,
            format!("{} is not a multicast address", addr.ip()),
        ));
    }
    if addr.port() == 0 {
        return Err(spec_err(spec, "port 0 is not allowed"));
    }
    Ok(addr)
}

impl UdpMulticastBus {
    /// Join the group named by `spec` (see [`parse_group`]).
    pub fn open(spec: &str) -> Result<Self, TransportError> {
        let group = parse_group(spec)?;
        let io = |what: &'static str| move |e| TransportError::Io(what, e);
        let domain = if group.is_ipv4() {
            Domain::IPV4
        } else {
            Domain::IPV6
        };
        let rx = Socket::new(domain, Type::DGRAM, Some(Protocol::UDP)).map_err(io("udp socket"))?;
        rx.set_reuse_address(true).map_err(io("SO_REUSEADDR"))?;
        rx.set_reuse_port(true).map_err(io("SO_REUSEPORT"))?;
        match group.ip() {
            IpAddr::V4(g) => {
                rx.bind(&SockAddr::from(group))
                    .map_err(io("bind to the group"))?;
                rx.join_multicast_v4(&g, &Ipv4Addr::UNSPECIFIED)
                    .map_err(io("IP_ADD_MEMBERSHIP"))?;
            }
            IpAddr::V6(g) => {
                rx.set_only_v6(true).map_err(io("IPV6_V6ONLY"))?;
                rx.bind(&SockAddr::from(SocketAddr::new(
                    IpAddr::V6(Ipv6Addr::UNSPECIFIED),
                    group.port(),
                )))
                .map_err(io("bind [::]"))?;
                rx.join_multicast_v6(&g, 0).map_err(io("IPV6_JOIN_GROUP"))?;
            }
        }
        rx.set_nonblocking(true).map_err(io("O_NONBLOCK"))?;
        let tx = Socket::new(domain, Type::DGRAM, Some(Protocol::UDP)).map_err(io("udp socket"))?;
        let any: SocketAddr = match group {
            SocketAddr::V4(_) => (Ipv4Addr::UNSPECIFIED, 0).into(),
            SocketAddr::V6(_) => (Ipv6Addr::UNSPECIFIED, 0).into(),
        };
        tx.bind(&SockAddr::from(any)).map_err(io("bind sender"))?;
        if group.is_ipv4() {
            tx.set_multicast_ttl_v4(1).map_err(io("IP_MULTICAST_TTL"))?;
            tx.set_multicast_loop_v4(true)
                .map_err(io("IP_MULTICAST_LOOP"))?;
        } else {
            tx.set_multicast_hops_v6(1)
                .map_err(io("IPV6_MULTICAST_HOPS"))?;
            tx.set_multicast_loop_v6(true)
                .map_err(io("IPV6_MULTICAST_LOOP"))?;
        }
        let own_port = tx
            .local_addr()
            .ok()
            .and_then(|a| a.as_socket())
            .map(|a| a.port())
            .ok_or_else(|| spec_err(spec, "sender socket has no local port"))?;
        Ok(Self {
            spec: format!("udp:{spec}"),
            group,
            rx: rx.into(),
            tx: tx.into(),
            own_port,
            buf: vec![0u8; 2048],
            own_dropped: 0,
        })
    }

    fn try_recv(&mut self) -> Result<Option<Frame>, TransportError> {
        loop {
            match self.rx.recv_from(&mut self.buf) {
                Ok((n, src)) => {
                    if src.port() == self.own_port {
                        self.own_dropped += 1;
                        continue;
                    }
                    return match msgpack::decode(&self.buf[..n])? {
                        msgpack::Decoded::Frame(f, _) => Ok(Some(f)),
                        msgpack::Decoded::ErrorFrame => Err(TransportError::Controller(
                            "error frame received from the bus".into(),
                        )),
                    };
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => return Ok(None),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(TransportError::Io("udp receive", e)),
            }
        }
    }
}

impl CanBus for UdpMulticastBus {
    fn send(&mut self, frame: &Frame) -> Result<(), TransportError> {
        let ts = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0);
        let d = msgpack::encode(frame, ts);
        self.tx
            .send_to(&d, self.group)
            .map_err(|e| TransportError::Io("udp send", e))?;
        Ok(())
    }

    fn recv(&mut self, timeout: Duration) -> Result<Option<Frame>, TransportError> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(f) = self.try_recv()? {
                return Ok(Some(f));
            }
            if !super::wait_readable(&[self.rx.as_raw_fd()], deadline) {
                return self.try_recv();
            }
        }
    }

    fn raw_fd(&self) -> Option<RawFd> {
        Some(self.rx.as_raw_fd())
    }

    fn describe(&self) -> String {
        self.spec.clone()
    }
}
