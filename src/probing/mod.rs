//! Simulated probing: from a world and a procedure to the touch log a real cell would
//! record, with every error source of the paper modelled and switchable on its own.
//!
//! - [`procedure`]: orientations and the touch pattern;
//! - [`touch`]: one touch (contact, refinement, trigger, controller, recording);
//! - [`pretravel`], [`controller`], [`robot_noise`], [`lost_motion`]: the error models;
//! - [`operator`]: the manual pin alignment;
//! - [`simulate`]: one whole calibration as a touch log.

pub mod controller;
pub mod local_ik;
pub mod lost_motion;
pub mod operator;
pub mod pretravel;
pub mod procedure;
pub mod robot_noise;
pub mod simulate;
pub mod touch;

use rand::SeedableRng;
use rand::rngs::StdRng;

/// The random stream of trial `trial` of a run with seed `seed`: independent of any other
/// trial's and of how trials are spread over threads or shards.
pub fn trial_rng(seed: u64, trial: u64) -> StdRng {
    // SplitMix64 of the pair, so that neighbouring seeds and trials give unrelated streams.
    let mut z = seed ^ trial.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    StdRng::seed_from_u64(z ^ (z >> 31))
}
