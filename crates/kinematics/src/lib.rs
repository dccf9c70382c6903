//! Kinematics of the exocosim exoskeleton chains (thesis §2.1.1–2.1.3, §2.6, §2.7, §3.2–3.3).
//!
//! * [`chain`]: standard and modified DH chains with base/tool transforms and joint limits,
//!   forward kinematics and the geometric Jacobian;
//! * [`spec`]: TOML/JSON chain files and the built-in chains of the thesis;
//! * [`pose`]: ZYX roll–pitch–yaw poses and the ANFIS input representations;
//! * [`workspace`]: sampled workspaces, CSV/PLY output, bounding box, sphere fit (the figures are drawn by the `exocosim` binary);
//! * [`ik`]: analytic 2-dof, differential (damped pseudo-inverse) and ANFIS inverse kinematics;
//! * [`refine`]: Levenberg–Marquardt refinement of an IK estimate on the forward kinematics;
//! * [`anfis`]: Takagi–Sugeno ANFIS with hybrid learning and versioned JSON files;
//! * [`trajectory`]: test trajectories, training sets and error metrics;
//! * [`tasks`]: the computations behind `exocosim anfis train/eval` and `workspace` (the
//!   binary adds argument parsing, printing, progress bars and figures);
//! * [`names`]: the names of the option enums (`FromStr`/`Display`) for front ends and files.
//!
//! Units are SI throughout (m, rad); degrees and millimetres appear only in files and reports.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod anfis;
pub mod chain;
pub mod ik;
pub mod linalg;
pub mod names;
pub mod pose;
pub mod refine;
pub mod spec;
pub mod tasks;
pub mod trajectory;
pub mod workspace;

pub use anfis::{Anfis, IkNetworks, MfKind, TrainOptions};
pub use chain::{Chain, CompiledChain, Convention, JointFrames, Limits, Link};
pub use ik::{AnfisIk, Branch, Differential, TwoDof};
pub use pose::{InputRepr, Pose};
pub use refine::{FrameMemo, Outcome, Refinement, Run, Target};
pub use spec::{Builtin, CHAIN_ITEMS, ChainSpec, load_chain};
pub use trajectory::{Density, IkErrors, JointTrajectory};
