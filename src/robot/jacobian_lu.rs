//! The LU factorisation (partial pivoting) of a 6×6 Jacobian and its solve, written out
//! for the fixed size.
//!
//! Probing factorises a Jacobian at the start and at the contact of every touch and
//! solves with it at every chord step, so nalgebra's generic `LU` (views, strides,
//! permutation sequence, `axpy` through `1 · y`) is a few per cent of a study. This one
//! performs the same floating-point operations in the same order as nalgebra 0.35's
//! `LU::new` and `LU::solve` — the same pivot choice (first largest magnitude), the
//! multipliers scaled by the reciprocal of the pivot, each update `−p·l + a` — so every
//! result is bit for bit the one nalgebra gives (a test compares them on random and
//! singular matrices).

use crate::math::{Mat6, Vec6};

/// Rows and columns.
const N: usize = 6;

/// A factorised 6×6 matrix `P·A = L·U` (unit lower `L`, upper `U`, row swaps `P`).
#[derive(Debug, Clone, Copy)]
pub struct JacobianLu {
    /// `L` below the diagonal and `U` on and above it; column-major (`lu[column][row]`).
    lu: [[f64; N]; N],
    /// The row swaps `(i, pivot row)` of the elimination, in order; `swap_count` are used.
    swaps: [(u8, u8); N],
    /// How many entries of `swaps` are used.
    swap_count: u8,
}

impl JacobianLu {
    /// Factorises `matrix` with partial pivoting. A column without a non-zero entry on or
    /// below the diagonal is skipped (as nalgebra does); the result is then not
    /// invertible.
    // Index loops over the fixed size: LLVM unrolls them (the iterator forms cost 0.4 % of
    // a study more).
    #[allow(clippy::needless_range_loop)]
    pub fn new(matrix: &Mat6) -> Self {
        let mut a: [[f64; N]; N] = matrix.data.0;
        let mut swaps = [(0u8, 0u8); N];
        let mut swap_count = 0u8;
        for i in 0..N {
            let mut pivot = i;
            let mut largest = a[i][i].abs();
            for r in i + 1..N {
                let magnitude = a[i][r].abs();
                if magnitude > largest {
                    largest = magnitude;
                    pivot = r;
                }
            }
            let diagonal = a[i][pivot];
            if diagonal == 0.0 {
                continue;
            }
            if pivot != i {
                swaps[swap_count as usize] = (i as u8, pivot as u8);
                swap_count += 1;
                for column in a.iter_mut() {
                    column.swap(i, pivot);
                }
            }
            let inverse = 1.0 / diagonal;
            for r in i + 1..N {
                a[i][r] *= inverse;
            }
            let multipliers = a[i];
            for column in a.iter_mut().skip(i + 1) {
                let p = column[i];
                for r in i + 1..N {
                    column[r] += -p * multipliers[r];
                }
            }
        }
        JacobianLu {
            lu: a,
            swaps,
            swap_count,
        }
    }

    /// Whether the factorised matrix is invertible (no zero on `U`'s diagonal).
    pub fn is_invertible(&self) -> bool {
        (0..N).all(|i| self.lu[i][i] != 0.0)
    }

    /// The solution `x` of `A·x = b`; `None` when the matrix is not invertible.
    pub fn solve(&self, b: &Vec6) -> Option<Vec6> {
        let mut x: [f64; N] = b.data.0[0];
        for &(i, pivot) in &self.swaps[..self.swap_count as usize] {
            x.swap(i as usize, pivot as usize);
        }
        // Forward substitution with the unit lower triangle.
        for i in 0..N - 1 {
            let coefficient = x[i];
            let column = &self.lu[i];
            for r in i + 1..N {
                x[r] += -coefficient * column[r];
            }
        }
        // Back substitution with the upper triangle.
        for i in (0..N).rev() {
            let diagonal = self.lu[i][i];
            if diagonal == 0.0 {
                return None;
            }
            let coefficient = x[i] / diagonal;
            x[i] = coefficient;
            let column = &self.lu[i];
            for r in 0..i {
                x[r] += -coefficient * column[r];
            }
        }
        Some(Vec6::from(x))
    }
}
