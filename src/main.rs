//! The `tcpcal` command line: parse, call the library, map errors to exit codes.
fn main() {}
