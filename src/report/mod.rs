//! Reports: what tcpcal writes for people and for other tools. Every file is written
//! through [`crate::io`] (atomically: a temporary file renamed into place, never a
//! half-written result).

pub mod calibration_format;
pub mod calibration_json;
pub mod calibration_text;
pub mod error_json;
pub mod identification_json;
pub mod identification_text;
mod json_parallel_arrays;
pub mod markdown;
pub mod paper_md;
pub mod plots;
pub mod summary_json;
pub mod summary_md;
pub mod sweep_table;
pub mod tcp_format;

pub use calibration_format::{CalibrationFormat, OutputFormat};
pub use error_json::{ErrorNotes, Failure, error_json, error_json_with};
pub use tcp_format::{ControllerFormat, TcpFormat};
