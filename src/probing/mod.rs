//! Simulated probing: from a world and a procedure to the touch log a real cell would
//! record, with every error source of the paper modelled and switchable on its own.

pub mod controller;
pub mod pretravel;
