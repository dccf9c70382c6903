//! # hw-gateway
//!
//! The hardware-in-the-loop side of exocosim: the same SSP systems that run the simulated
//! joint plant drive the real bench (or its simulated twin) instead.
//!
//! - [`frame`], [`transport`]: classic CAN frames over SocketCAN, python-can's UDP
//!   multicast bus, SLCAN serial adapters, or an in-process bus;
//! - [`canopen`]: sans-I/O CiA 301 codecs (NMT, SYNC, SDO, PDO, EMCY, heartbeat) and the
//!   CiA 402 power state machine;
//! - [`encoder`]: table-driven AksIM-2 encoder frames;
//! - [`safety`], [`busload`]: target clamping and rate limiting, watchdogs, the bus-load
//!   budget;
//! - [`master`]: the CANopen master for N EPOS4 drives, one cycle per call;
//! - [`twin`]: the simulated bench (EPOS4 nodes + AksIM-2 boards on the same physics as
//!   the FMUs), with fault injection.

pub mod busload;
pub mod canopen;
pub mod encoder;
pub mod frame;
pub mod master;
pub mod safety;
pub mod transport;
pub mod twin;
