//! World benchmarks (being written).
fn main() {}
