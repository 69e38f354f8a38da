//! tcpcal's integration tests: one binary, a module per area.

mod util;

mod calibration;
mod cli;
mod reference_logs;
mod rotations;
mod sphere_fit;
mod touchlog;
mod uncertainty;
