//! Where on the sphere a group's next touch goes: the fixed pattern's pole and first
//! ring while they last, then the candidate spot that most shrinks the centre's worst
//! uncertainty (a greedy E-optimal design).

use crate::math::{Mat3, Vec3};
use crate::probing::procedure::around;
use std::f64::consts::TAU;

/// The pattern a group's spots come from: unit vectors from the sphere centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpotPattern {
    /// The pattern's axis (the first touch), unit.
    pub pole: Vec3,
    /// Polar angle of the ring from the pole, radians.
    pub ring_polar: f64,
    /// Touches on the first ring (the fixed pattern's touches per group − 1), ≥ 1.
    pub ring_count: usize,
}

impl SpotPattern {
    /// Candidates beyond the first ring: the pole, the ring at twice the azimuths, and an
    /// inner ring at half the polar angle between the first ring's azimuths.
    fn candidate_count(&self) -> usize {
        1 + 3 * self.ring_count.max(1)
    }

    /// Candidate `j` (`j < candidate_count()`).
    fn candidate(&self, j: usize) -> Vec3 {
        let m = self.ring_count.max(1);
        if j == 0 {
            self.pole
        } else if j <= 2 * m {
            around(
                &self.pole,
                self.ring_polar,
                TAU * (j - 1) as f64 / (2 * m) as f64,
            )
        } else {
            let i = j - 1 - 2 * m;
            around(
                &self.pole,
                0.5 * self.ring_polar,
                TAU * (i as f64 + 0.5) / m as f64,
            )
        }
    }

    /// The fixed pattern's spot `index` (0: the pole, then the ring), while the first
    /// ring lasts; `None` after it.
    pub fn fixed(&self, index: usize) -> Option<Vec3> {
        let m = self.ring_count.max(1);
        match index {
            0 => Some(self.pole),
            i if i <= m => Some(around(
                &self.pole,
                self.ring_polar,
                TAU * (i - 1) as f64 / m as f64,
            )),
            _ => None,
        }
    }

    /// The candidate that maximises the smallest eigenvalue of the free-radius centre
    /// information `Σuuᵀ − (Σu)(Σu)ᵀ/n` once added to the touches' unit normals
    /// `normals` (the first such candidate on a tie).
    pub fn best_next<I: Iterator<Item = Vec3>>(&self, normals: I) -> Vec3 {
        let (mut uu, mut su, mut n) = (Mat3::zeros(), Vec3::zeros(), 0usize);
        for u in normals {
            uu += u * u.transpose();
            su += u;
            n += 1;
        }
        let mut best = (self.pole, f64::NEG_INFINITY);
        for j in 0..self.candidate_count() {
            let v = self.candidate(j);
            let s = su + v;
            let information = uu + v * v.transpose() - s * s.transpose() / (n + 1) as f64;
            let smallest = information.symmetric_eigenvalues().min();
            if smallest > best.1 {
                best = (v, smallest);
            }
        }
        best.0
    }
}
