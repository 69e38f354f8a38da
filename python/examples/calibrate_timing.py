"""The Python side of the binding's overhead measurement: `tcpcal.calibrate` (defaults:
joint, full report) of the paper's case, tests/data/paper-table1-exact.csv, with timeit;
compare with `cargo run --release --example calibrate_timing` (the same work in Rust).

    python python/examples/calibrate_timing.py
"""

import pathlib
import timeit

import tcpcal

REPO = pathlib.Path(__file__).resolve().parents[2]
log = tcpcal.read_touch_log(REPO / "tests" / "data" / "paper-table1-exact.csv")
n = 2000
best = min(timeit.repeat(lambda: tcpcal.calibrate(log), number=n, repeat=7)) / n
print(f"python tcpcal.calibrate (joint, full report), paper's case: {best * 1e6:.1f} µs per call (best of 7 × {n})")
to_dict = min(timeit.repeat(lambda: tcpcal.calibrate(log).to_dict(), number=500, repeat=5)) / 500
print(f"  with .to_dict(): {to_dict * 1e6:.1f} µs per call")
