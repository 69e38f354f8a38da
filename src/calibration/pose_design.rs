//! The quality of a set of calibration orientations.
//!
//! The TCP `t` enters every group's equation as `R_i·t`, so what determines it is how the
//! orientations differ. The design matrix is the paper's eq. 21 left side, the stacked
//! consecutive differences `D = [R_1 − R_2; R_2 − R_3; …]`; its singular values say how
//! well each flange-frame direction of `t` is determined (noise is amplified about
//! `1/σ` times along the weakest one). A direction `a` with `R_i·a` equal for all `i` —
//! every orientation rotated about one common axis — is not determined at all.

use crate::math::{Mat3, Vec3, rotation_angle_between};

/// Two orientations closer than this are the same orientation (radians; 0.01°).
pub const DUPLICATE_ANGLE: f64 = 0.01 * std::f64::consts::PI / 180.0;
/// Two orientations closer than this are a near-duplicate worth a warning (radians; 5°).
pub const NEAR_DUPLICATE_ANGLE: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// Below this smallest singular value the TCP is not determined: an error.
pub const UNOBSERVABLE_SINGULAR_VALUE: f64 = 1e-6;
/// Below this smallest singular value a warning says the TCP is weakly determined.
pub const WEAK_SINGULAR_VALUE: f64 = 0.25;

/// What the orientations of one stylus's groups can determine.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseDesign {
    /// Singular values of the eq. 21 matrix, largest first.
    pub singular_values: [f64; 3],
    /// `σ_max / σ_min` (infinite when a direction is undetermined).
    pub condition: f64,
    /// The flange-frame direction that is determined worst (unit vector).
    pub weakest_direction: Vec3,
    /// The number of distinct orientations (duplicates counted once).
    pub distinct_orientations: usize,
    /// Pairs `(i, j, angle)` of group indices (into the slice given) whose orientations
    /// differ by less than [`NEAR_DUPLICATE_ANGLE`].
    pub close_pairs: Vec<(usize, usize, f64)>,
}

impl PoseDesign {
    /// Analyses the orientations of the groups, in order.
    pub fn analyse(rotations: &[Mat3]) -> PoseDesign {
        let mut h = Mat3::zeros();
        for pair in rotations.windows(2) {
            let d = pair[0] - pair[1];
            h += d.transpose() * d;
        }
        let eigen = h.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let sv = order.map(|i| eigen.eigenvalues[i].max(0.0).sqrt());
        let weakest = eigen.eigenvectors.column(order[2]).into_owned();
        let mut close_pairs = Vec::new();
        let mut representative: Vec<usize> = (0..rotations.len()).collect();
        for i in 0..rotations.len() {
            for j in (i + 1)..rotations.len() {
                let angle = rotation_angle_between(&rotations[i], &rotations[j]);
                if angle < NEAR_DUPLICATE_ANGLE {
                    close_pairs.push((i, j, angle));
                }
                if angle < DUPLICATE_ANGLE && representative[j] == j {
                    representative[j] = representative[i];
                }
            }
        }
        let distinct = representative
            .iter()
            .enumerate()
            .filter(|(i, r)| i == *r)
            .count();
        PoseDesign {
            singular_values: sv,
            condition: if sv[2] > 0.0 {
                sv[0] / sv[2]
            } else {
                f64::INFINITY
            },
            weakest_direction: weakest,
            distinct_orientations: distinct,
            close_pairs,
        }
    }

    /// Whether every TCP direction is determined.
    pub fn is_observable(&self) -> bool {
        self.singular_values[2] >= UNOBSERVABLE_SINGULAR_VALUE
    }
}
