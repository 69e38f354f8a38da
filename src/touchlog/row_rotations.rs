//! The flange orientation of every row of a log, each distinct orientation stored once
//! per run of rows that repeat it.
//!
//! The rows of a group usually share one orientation (the controller holds it while it
//! touches), so a million-row log of 200,000 groups keeps 200,000 matrices and a 4-byte
//! index per row instead of a million 72-byte matrices. Every row reads back exactly the
//! matrix it was given.

use crate::math::Mat3;

/// The orientations of a log's rows, indexed like its other per-row arrays
/// (`rotations[i]`).
#[derive(Debug, Clone, Default)]
pub struct RowRotations {
    /// The orientations, one per run of rows with the same one.
    table: Vec<Mat3>,
    /// Per row: its orientation's index in `table`.
    index: Vec<u32>,
}

impl RowRotations {
    /// No rows, with room for `rows` of them.
    pub fn with_capacity(rows: usize) -> Self {
        RowRotations {
            table: Vec::new(),
            index: Vec::with_capacity(rows),
        }
    }

    /// Adds a row with orientation `rotation`.
    #[inline]
    pub fn push(&mut self, rotation: Mat3) {
        if self.table.last() != Some(&rotation) {
            self.table.push(rotation);
        }
        // A log of more than 2³² distinct orientations would need some 300 GB of
        // memory before it got here.
        let at = u32::try_from(self.table.len() - 1).expect("fewer than 2^32 orientations");
        self.index.push(at);
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.index.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    /// The orientations of rows `start..end`, in row order.
    pub fn range(&self, start: usize, end: usize) -> impl ExactSizeIterator<Item = &Mat3> + Clone {
        self.index[start..end]
            .iter()
            .map(|&k| &self.table[k as usize])
    }

    /// Every row's orientation, in row order.
    pub fn iter(&self) -> impl ExactSizeIterator<Item = &Mat3> + Clone {
        self.range(0, self.len())
    }

    /// The rows in the order `order` (row `order[k]` becomes row `k`).
    pub(crate) fn permuted(self, order: &[usize]) -> Self {
        let mut out = RowRotations::with_capacity(order.len());
        for &i in order {
            out.push(self[i]);
        }
        out
    }
}

impl std::ops::Index<usize> for RowRotations {
    type Output = Mat3;

    #[inline]
    fn index(&self, row: usize) -> &Mat3 {
        &self.table[self.index[row] as usize]
    }
}

impl PartialEq for RowRotations {
    /// Row for row, however the orientations are shared.
    fn eq(&self, other: &Self) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl FromIterator<Mat3> for RowRotations {
    fn from_iter<I: IntoIterator<Item = Mat3>>(rows: I) -> Self {
        let rows = rows.into_iter();
        let mut out = RowRotations::with_capacity(rows.size_hint().0);
        for r in rows {
            out.push(r);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_reads_back_its_own_orientation() {
        let a = Mat3::identity();
        let b = Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let rows = [a, a, b, b, b, a, b];
        let r: RowRotations = rows.iter().copied().collect();
        assert_eq!(r.len(), rows.len());
        assert_eq!(r.table.len(), 4, "one matrix per run of equal rows");
        for (i, m) in rows.iter().enumerate() {
            assert_eq!(&r[i], m);
        }
        assert!(r.range(2, 5).all(|m| *m == b));
        let p = r.clone().permuted(&[6, 0, 1, 2, 3, 4, 5]);
        assert_eq!(p[0], b);
        assert_eq!(p[1], a);
        assert_ne!(p, r);
        assert_eq!(p.permuted(&[1, 2, 3, 4, 5, 6, 0]), r);
    }
}
