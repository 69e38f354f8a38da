//! Robot noise: per-move pose repeatability and joint encoder noise.
//!
//! ISO 9283 pose repeatability `RP = l̄ + 3·S_l`; for an isotropic 3-D Gaussian with
//! per-axis σ, `RP ≈ 3.615·σ` (facts.md), so a data-sheet `±RP` gives `σ = RP/3.615`.
//! The offset is drawn once per move (the arm settles on one path) and moves the *true*
//! flange; the controller does not know it. Encoder noise perturbs the *recorded* joint
//! angles.

use crate::math::Vec3;
use crate::robot::Joints;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Robot noise, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RobotNoise {
    /// Per-axis σ of the true flange's offset during one move, metres (default: 0).
    pub flange_sigma: f64,
    /// σ of each recorded joint angle, radians (default: 0).
    pub joint_sigma: f64,
}

impl RobotNoise {
    /// ISO 9283 RP of an isotropic 3-D Gaussian per unit per-axis σ.
    pub const RP_PER_SIGMA: f64 = 3.615;

    /// The true flange's offset for one move (three draws, whatever σ: a σ of 0 still
    /// consumes them, so that the draws after it do not depend on σ).
    pub fn sample_offset<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        Vec3::from_fn(|_, _| {
            let z: f64 = StandardNormal.sample(rng);
            z * self.flange_sigma
        })
    }

    /// The encoder noise added to recorded joint angles (six draws, whatever σ).
    pub fn sample_joint_noise<R: Rng + ?Sized>(&self, rng: &mut R) -> Joints {
        Joints::from_fn(|_, _| {
            let z: f64 = StandardNormal.sample(rng);
            z * self.joint_sigma
        })
    }
}
