//! The Rust side of the Python binding's overhead measurement: `calibrate` (defaults:
//! `joint`, full report) of the paper's case, `tests/data/paper-table1-exact.csv` (4
//! groups × 5 touches), timed like `calibrate_timing.py` times `tcpcal.calibrate`.
//!
//! `cargo run --release --example calibrate_timing` (from `python/`).

use std::hint::black_box;
use std::time::Instant;
use tcpcal::calibration::{CalibrationOptions, calibrate};
use tcpcal::touchlog::read_touch_log;

fn main() -> tcpcal::Result<()> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/paper-table1-exact.csv"
    );
    let log = read_touch_log(path.as_ref())?;
    let options = CalibrationOptions::default();
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let n = 2000;
        let start = Instant::now();
        for _ in 0..n {
            black_box(calibrate(black_box(&log), &options)?);
        }
        best = best.min(start.elapsed().as_secs_f64() / n as f64);
    }
    println!(
        "rust calibrate (joint, full report), paper's case: {:.1} µs per call (best of 7 × 2000)",
        best * 1e6
    );
    Ok(())
}
