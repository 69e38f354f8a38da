//! # tcpcal — touch-probe TCP calibration for six-axis robots
//!
//! tcpcal turns the flange poses that a robot recorded while its probe touched a
//! calibration sphere (or while an operator aligned a tip on a pin) into the tool centre
//! point (TCP) of every stylus, with an uncertainty and diagnostics that say whether the
//! data can be trusted. A physics test bench (later modules) simulates the same touch
//! logs from a robot model so that Monte Carlo studies can tell how accurate a procedure
//! really is.
//!
//! The pipeline runs in one direction:
//!
//! ```text
//! scenario ─► World ─► Procedure ─► Touches ─► Calibration ─► Evaluation ─► Study ─► Report
//! ```
//!
//! A real log enters at *Touches* ([`touchlog`]); [`calibration`] never knows whether its
//! input was simulated.
//!
//! Inside the crate every quantity is SI (metres, radians) in `f64` ([`math`]); files use
//! millimetres and degrees with the unit in every key.

pub mod adaptive;
pub mod api;
pub mod calibration;
pub mod commands;
pub mod correction;
pub mod error;
pub mod identification;
pub mod io;
pub mod math;
pub mod probing;
pub mod program;
pub mod recorder;
pub mod registry;
pub mod report;
pub mod robot;
pub mod scenario;
pub mod shipped;
pub mod stats;
pub mod study;
pub mod tool;
pub mod touchlog;
pub mod world;

pub use error::{Error, Result};
