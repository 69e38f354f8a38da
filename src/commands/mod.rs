//! What the `tcpcal` subcommands do, as library functions that return the text to print.

pub mod robot;
