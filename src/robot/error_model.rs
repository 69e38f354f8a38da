//! The kinematic error model: the *true* robot is the nominal one with per-joint origin
//! translation errors, origin rotation errors and joint zero offsets, drawn once per
//! simulated robot. The controller keeps commanding and reporting with the nominal chain.
//!
//! The errors are expressed in the chain's joint frames (`z` along the joint axis): joint
//! `i`'s origin becomes `Trans(δtᵢ)·originᵢ·Rot(δrᵢ)` (so `δr` tilts the joint axis) and
//! its angle is offset by `δqᵢ`.
//!
//! In TOML (every draw is independent, per joint and per axis):
//!
//! ```toml
//! [kinematic_errors]
//! origin_translation_mm = { normal = { mean = 0.0, std = 0.3 } }
//! origin_rotation_deg = { normal = { mean = 0.0, std = 0.02 } }
//! joint_zero_offset_deg = { uniform = { low = -0.05, high = 0.05 } }
//! ```

use super::chain::{Chain, JOINT_COUNT};
use super::distribution::Distribution;
use super::pose::Pose;
use crate::math::{M_PER_MM, Vec3, rotvec_to_matrix};
use serde::{Deserialize, Serialize};

/// The distributions of the kinematic errors (as written in a scenario file).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct KinematicErrorModel {
    /// Each component of each joint origin's translation error, millimetres
    /// (default: fixed 0).
    #[serde(default)]
    pub origin_translation_mm: Distribution,
    /// Each component of each joint origin's rotation error (a small rotation vector),
    /// degrees (default: fixed 0).
    #[serde(default)]
    pub origin_rotation_deg: Distribution,
    /// Each joint's zero offset, degrees (default: fixed 0).
    #[serde(default)]
    pub joint_zero_offset_deg: Distribution,
}

/// One draw of the kinematic errors (SI units).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KinematicErrors {
    /// Translation error of each joint origin, metres.
    pub origin_translation_m: [Vec3; JOINT_COUNT],
    /// Rotation error (rotation vector) of each joint origin, radians.
    pub origin_rotation_rad: [Vec3; JOINT_COUNT],
    /// Zero offset of each joint, radians.
    pub joint_zero_offset_rad: [f64; JOINT_COUNT],
}

impl KinematicErrorModel {
    /// Checks every distribution; returns `(key, what is wrong)` for the first bad one.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        for (key, d) in [
            ("origin_translation_mm", &self.origin_translation_mm),
            ("origin_rotation_deg", &self.origin_rotation_deg),
            ("joint_zero_offset_deg", &self.joint_zero_offset_deg),
        ] {
            d.validate().map_err(|m| (key, m))?;
        }
        Ok(())
    }

    /// Draws one set of errors (18 translations, 18 rotations, 6 offsets, in that order).
    pub fn draw<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> KinematicErrors {
        let mut e = KinematicErrors::default();
        let rad_per_deg = std::f64::consts::PI / 180.0;
        for i in 0..JOINT_COUNT {
            for k in 0..3 {
                e.origin_translation_m[i][k] = self.origin_translation_mm.sample(rng) * M_PER_MM;
            }
        }
        for i in 0..JOINT_COUNT {
            for k in 0..3 {
                e.origin_rotation_rad[i][k] = self.origin_rotation_deg.sample(rng) * rad_per_deg;
            }
        }
        for i in 0..JOINT_COUNT {
            e.joint_zero_offset_rad[i] = self.joint_zero_offset_deg.sample(rng) * rad_per_deg;
        }
        e
    }
}

impl KinematicErrors {
    /// The TCP that a flange-mounted point `tcp` (flange frame, metres) effectively has
    /// on the true robot as the nominal model sees it: the part of the last joint's error
    /// that commutes with its rotation cannot be told from a TCP by any data, so a
    /// calibration converges to the TCP that absorbs it. That part is the translation of
    /// joint 6's origin along its own axis, `d_z = (R_o6ᵀ·δt₆)_z`, and the rotation about
    /// that axis, its zero offset plus the axial component of its origin rotation,
    /// `δθ = δq₆ + δr₆,z` (to first order in the errors); with `F` the flange in joint 6's
    /// frame the effective TCP is `F⁻¹·Trans(d_z·ẑ)·Rz(δθ)·F·tcp`. The remaining errors
    /// depend on the configuration and show as misfit between groups.
    pub fn effective_tcp(&self, nominal: &Chain, tcp: &Vec3) -> Vec3 {
        let last = JOINT_COUNT - 1;
        let along_axis =
            (nominal.origins[last].rotation.transpose() * self.origin_translation_m[last]).z;
        let about_axis = self.joint_zero_offset_rad[last] + self.origin_rotation_rad[last].z;
        if along_axis == 0.0 && about_axis == 0.0 {
            // Exactly the tool file's TCP, not the same through rounding.
            return *tcp;
        }
        let error = Pose::from_translation(Vec3::new(0.0, 0.0, along_axis))
            * Pose::from_rotation(crate::math::rot_z(about_axis));
        let flange = nominal.flange;
        flange
            .inverse()
            .compose(&error)
            .compose(&flange)
            .transform_point(tcp)
    }

    /// The true chain: `nominal` with these errors applied. Limits are unchanged.
    pub fn apply(&self, nominal: &Chain) -> Chain {
        let mut truth = *nominal;
        for i in 0..JOINT_COUNT {
            truth.origins[i] = Pose::from_translation(self.origin_translation_m[i])
                * nominal.origins[i]
                * Pose::from_rotation(rotvec_to_matrix(&self.origin_rotation_rad[i]));
            truth.zero_offsets_rad[i] = nominal.zero_offsets_rad[i] + self.joint_zero_offset_rad[i];
        }
        truth
    }
}
