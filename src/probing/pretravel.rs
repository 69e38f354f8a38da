//! Probe pretravel: how far the ball moves past first contact before the probe triggers.
//!
//! Model (facts.md, "Touch-trigger probes and styli"): a lateral pretravel with a mean
//! and a three-lobed pattern around the stylus axis (kinematic probes), a separate axial
//! value for touches along the stylus, blended by the approach direction, plus the
//! probe's unidirectional repeatability as Gaussian noise:
//!
//! `δ(d) = δ_lat(φ)·sin²θ + δ_axial·cos²θ + N(0, σ)`,
//! `δ_lat(φ) = δ_mean + A·cos(3·(φ − φ₀))`,
//!
//! with `θ` the angle between the approach direction `d` and the stylus axis and `φ` its
//! azimuth around the axis from the probe's reference direction. The sin²/cos² blend is an
//! assumption (a smooth interpolation between the two measured regimes).

use crate::math::Vec3;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// The pretravel of one probe, metres and radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PretravelModel {
    /// Mean lateral pretravel, metres (default: 0).
    pub lateral_mean: f64,
    /// Amplitude of the three-lobed lateral variation, metres (default: 0).
    pub lobe_amplitude: f64,
    /// Azimuth of the first lobe maximum, radians (default: 0).
    pub lobe_phase: f64,
    /// Axial pretravel (touching along the stylus axis), metres (default: 0).
    pub axial: f64,
    /// Unidirectional repeatability as one standard deviation, metres (default: 0).
    pub repeatability_sigma: f64,
}

/// The frame a stylus measures in: its axis (from the probe toward the ball) and the
/// reference direction of the lobing azimuth, both unit vectors in the flange frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StylusFrame {
    /// Unit stylus axis, flange frame.
    pub axis: Vec3,
    /// Unit reference direction perpendicular to the axis, flange frame.
    pub reference: Vec3,
}

impl StylusFrame {
    /// The frame of a stylus whose stem runs from `stem_from` to `ball_center` (flange
    /// frame); the reference direction is the flange x axis made perpendicular to the
    /// axis (flange y when the stylus lies along x).
    pub fn from_stem(stem_from: &Vec3, ball_center: &Vec3) -> Self {
        let axis = (ball_center - stem_from).normalize();
        let helper = if axis.x.abs() < 0.9 {
            Vec3::x()
        } else {
            Vec3::y()
        };
        let reference = (helper - axis * axis.dot(&helper)).normalize();
        StylusFrame { axis, reference }
    }
}

impl PretravelModel {
    /// The systematic pretravel (no noise) for a unit approach direction `direction`
    /// given in the flange frame.
    pub fn systematic(&self, frame: &StylusFrame, direction: &Vec3) -> f64 {
        let cos_t = direction.dot(&frame.axis).clamp(-1.0, 1.0);
        let lateral = direction - frame.axis * cos_t;
        let sin2 = 1.0 - cos_t * cos_t;
        let lobe = if self.lobe_amplitude != 0.0 && lateral.norm() > 1e-12 {
            let x = lateral.dot(&frame.reference);
            let y = lateral.dot(&frame.axis.cross(&frame.reference));
            let phi = y.atan2(x);
            self.lobe_amplitude * (3.0 * (phi - self.lobe_phase)).cos()
        } else {
            0.0
        };
        (self.lateral_mean + lobe) * sin2 + self.axial * cos_t * cos_t
    }

    /// The pretravel of one touch: systematic plus repeatability noise (one draw).
    pub fn sample<R: Rng + ?Sized>(
        &self,
        frame: &StylusFrame,
        direction: &Vec3,
        rng: &mut R,
    ) -> f64 {
        // One draw whatever σ, so that the draws after it do not depend on σ.
        let z: f64 = StandardNormal.sample(rng);
        self.systematic(frame, direction) + z * self.repeatability_sigma
    }
}
