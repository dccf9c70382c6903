//! Kinematics of the exocosim exoskeleton chains (thesis §2.1.1–2.1.3, §2.6, §2.7, §3.2–3.3).
//!
//! * [`chain`]: standard and modified DH chains with base/tool transforms and joint limits,
//!   forward kinematics and the geometric Jacobian;
//! * [`spec`]: TOML/JSON chain files and the built-in chains of the thesis;
//! * [`pose`]: ZYX roll–pitch–yaw poses and the ANFIS input representations;
//! * [`workspace`]: sampled workspaces, CSV/PLY output, bounding box, sphere fit, plots;
//! * [`ik`]: analytic 2-dof, differential (damped pseudo-inverse) and ANFIS inverse kinematics;
//! * [`anfis`]: Takagi–Sugeno ANFIS with hybrid learning and versioned JSON files;
//! * [`trajectory`]: test trajectories, training sets and error metrics;
//! * [`cli`]: clap argument structs and `run_*` functions the `exocosim` binary mounts.
//!
//! Units are SI throughout (m, rad); degrees and millimetres appear only in files and reports.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod anfis;
pub mod chain;
pub mod cli;
pub mod ik;
pub mod linalg;
pub mod png;
pub mod pose;
pub mod spec;
pub mod trajectory;
pub mod workspace;

pub use anfis::{Anfis, IkNetworks, MfKind, TrainOptions};
pub use chain::{Chain, Convention, Limits, Link};
pub use ik::{AnfisIk, Branch, Differential, TwoDof};
pub use pose::{InputRepr, Pose};
pub use spec::{Builtin, CHAIN_ITEMS, ChainSpec, load_chain};
pub use trajectory::{Density, IkErrors, JointTrajectory};
