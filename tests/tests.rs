//! Integration tests.

mod robot;
mod world;
