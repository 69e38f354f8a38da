//! tcpcal's integration tests: one binary, a module per area.

mod util;

#[global_allocator]
static ALLOCATOR: allocation::CountingAllocator = allocation::CountingAllocator;

mod allocation;

mod adaptive;
mod calibration;
mod cli;
mod compliance;
mod configuration;
mod controllers;
mod convention;
mod correct;
mod fast_reader;
mod identification;
mod identification_study;
mod identified_robot;
mod identify_cli;
mod jacobian_lu;
mod outliers;
mod probing;
mod program;
mod radius_auto;
mod record;
mod record_plan;
mod reference_logs;
mod robot;
mod rotations;
mod snapshots;
mod sphere_fit;
mod stations;
mod streams;
mod study;
mod sweeps;
mod tool_check;
mod touchlog;
mod uncertainty;
mod world;
