//! Simulated probing: from a world and a procedure to the touch log a real cell would
//! record, with every error source of the paper modelled and switchable on its own.
//!
//! - [`procedure`]: orientations and the touch pattern;
//! - [`configuration`]: where each group begins, on the arm's configuration;
//! - [`touch`]: one touch (contact, refinement, trigger, controller, recording);
//! - [`pretravel`], [`controller`], [`robot_noise`], [`lost_motion`]: the error models;
//! - [`operator`]: the manual pin alignment;
//! - [`simulate`]: one whole calibration as a touch log;
//! - [`adaptive_group`]: one group planned touch by touch ([`crate::adaptive`]);
//! - [`streams`]: one random stream per purpose;
//! - [`touch_replay`]: the noise-free part of the touches, once per trial.

pub mod adaptive_group;
pub mod configuration;
pub mod controller;
pub mod local_ik;
pub mod lost_motion;
pub mod operator;
pub mod pretravel;
pub mod procedure;
pub mod robot_noise;
pub mod simulate;
pub mod streams;
pub mod touch;
pub mod touch_replay;
