//! # sea-analysis — the thesis's single-actuator bench analysis
//!
//! Reads a run's CSV (fmpy/exocosim style: `time`, then `component.variable` columns) and
//! reproduces the analysis of thesis §3.1: the frequency response of Δθ/current and
//! τ/current from a chirp run with its resonant peak ([`frf`], Figs 3.6–3.7), the linear
//! model τ ~ 1 + Δθ of Tables 3.2–3.8 and the hysteresis of Fig. 3.11 ([`regress`]), and
//! the figures ([`plot`]). \[`bench`\] runs the bench directly with `sea_physics` so the
//! analysis does not depend on the co-simulation master; [`ssd`] writes the same
//! experiments as SSP systems for the master; [`cli`] holds the `analyse …` subcommands.
//!
//! SI throughout: rad, rad/s, N·m, A, s, Hz.

pub mod bench;
pub mod cli;
pub mod exercise;
pub mod frf;
pub mod plot;
pub mod regress;
pub mod ssd;
pub mod table;

pub use table::RunTable;
