//! The work behind each `tcpcal` subcommand. Each function takes validated arguments and
//! returns the text to print, so that `main.rs` only parses and maps errors to exit codes.

pub mod calibrate;
pub mod calibrate_robot;
pub mod check;
pub mod check_identification;
pub mod correct;
pub mod identify;
pub mod merge;
pub mod paper;
pub mod record;
pub mod robot;
pub mod run;
pub mod simulate;
