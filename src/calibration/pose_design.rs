//! The quality of a set of calibration orientations.
//!
//! The TCP `t` enters every group's equation as `R_i·t`, so what determines it is how the
//! orientations differ. The design matrix is the paper's eq. 21 left side, the stacked
//! consecutive differences `D = [R_1 − R_2; R_2 − R_3; …]`; its singular values say how
//! well each flange-frame direction of `t` is determined (noise is amplified about
//! `1/σ` times along the weakest one). A direction `a` with `R_i·a` equal for all `i` —
//! every orientation rotated about one common axis — is not determined at all.

use crate::math::{Mat3, Vec3, matrix_to_quaternion, rotation_angle_between};
use std::collections::HashMap;

/// Two orientations closer than this are the same orientation (radians; 0.01°).
pub const DUPLICATE_ANGLE: f64 = 0.01 * std::f64::consts::PI / 180.0;
/// Two orientations closer than this are a near-duplicate worth a warning (radians; 5°).
pub const NEAR_DUPLICATE_ANGLE: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// Below this smallest singular value the TCP is not determined: an error.
pub const UNOBSERVABLE_SINGULAR_VALUE: f64 = 1e-6;
/// Below this smallest singular value a warning says the TCP is weakly determined.
pub const WEAK_SINGULAR_VALUE: f64 = 0.25;
/// Near-duplicates are looked for among at most this many distinct orientations.
pub const NEAR_DUPLICATE_SEARCH_LIMIT: usize = 500;

/// Up to this many orientations, duplicates are searched directly (no hash grid).
const SMALL_DESIGN: usize = 32;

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
    /// Sets of indices (into the slice given, ascending) with the same orientation
    /// (within [`DUPLICATE_ANGLE`]); only sets of two or more.
    pub duplicates: Vec<Vec<usize>>,
    /// Pairs `(i, j, angle)` of distinct orientations closer than
    /// [`NEAR_DUPLICATE_ANGLE`] (searched among the first
    /// [`NEAR_DUPLICATE_SEARCH_LIMIT`] distinct ones).
    pub near_duplicates: Vec<(usize, usize, f64)>,
}

/// Grid cell size over unit-quaternion components. Two orientations within
/// [`DUPLICATE_ANGLE`] have quaternions (of the same sign) closer than `REACH` in every
/// component (`|Δq| ≤ 2·sin(θ/4)·… < θ/2`).
const CELL: f64 = 1e-3;
const REACH: f64 = DUPLICATE_ANGLE / 2.0 * 1.01;

fn cell_of(q: [f64; 4]) -> [i64; 4] {
    q.map(|v| (v / CELL).floor() as i64)
}

/// The cells that may hold a quaternion within `REACH` of `q`: its own cell and, per
/// component, the neighbour on the side of a nearby boundary (usually just one cell).
fn neighbour_cells(q: [f64; 4]) -> impl Iterator<Item = [i64; 4]> {
    let base = cell_of(q);
    let mut options = [[0i64; 2]; 4];
    let mut counts = [1usize; 4];
    for i in 0..4 {
        options[i][0] = base[i];
        let low = ((q[i] - REACH) / CELL).floor() as i64;
        let high = ((q[i] + REACH) / CELL).floor() as i64;
        if low != base[i] {
            options[i][1] = low;
            counts[i] = 2;
        } else if high != base[i] {
            options[i][1] = high;
            counts[i] = 2;
        }
    }
    let total = counts.iter().product::<usize>();
    (0..total).map(move |mut k| {
        let mut key = [0i64; 4];
        for i in 0..4 {
            key[i] = options[i][k % counts[i]];
            k /= counts[i];
        }
        key
    })
}

/// How many analyses of short orientation lists each thread keeps ([`PoseDesign::analyse`]).
const KEPT_ANALYSES: usize = 4;

/// Orientation lists up to this long are kept with their analysis.
const KEPT_ORIENTATIONS: usize = 64;

impl PoseDesign {
    /// Analyses the orientations of the groups, in order. Linear in their number.
    ///
    /// A study analyses the same few commanded orientations in every calibration, so
    /// each thread keeps its most recently used analyses of short lists (`KEPT_ANALYSES`
    /// of up to `KEPT_ORIENTATIONS` orientations) and returns a kept one for the same
    /// list, bit for bit. A list that recurs stays kept while lists that never recur (a
    /// pin alignment's recorded, noisy orientations) pass through the other places.
    pub fn analyse(rotations: &[Mat3]) -> PoseDesign {
        thread_local! {
            static KEPT: std::cell::RefCell<Vec<(Vec<Mat3>, PoseDesign)>> =
                const { std::cell::RefCell::new(Vec::new()) };
        }
        if rotations.len() > KEPT_ORIENTATIONS {
            return Self::analyse_afresh(rotations);
        }
        let kept = KEPT.with(|k| {
            let mut list = k.borrow_mut();
            let i = list.iter().position(|(r, _)| r.as_slice() == rotations)?;
            // The most recently used first.
            list[..=i].rotate_right(1);
            Some(list[0].1.clone())
        });
        if let Some(design) = kept {
            return design;
        }
        let design = Self::analyse_afresh(rotations);
        KEPT.with(|k| {
            let mut list = k.borrow_mut();
            list.truncate(KEPT_ANALYSES - 1);
            list.insert(0, (rotations.to_vec(), design.clone()));
        });
        design
    }

    /// [`PoseDesign::analyse`] without the kept analyses.
    fn analyse_afresh(rotations: &[Mat3]) -> PoseDesign {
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

        let (sets, representatives) = duplicate_sets(rotations);
        let mut near_duplicates = Vec::new();
        let limit = representatives.len().min(NEAR_DUPLICATE_SEARCH_LIMIT);
        for a in 0..limit {
            for b in (a + 1)..limit {
                let (i, j) = (representatives[a], representatives[b]);
                let angle = rotation_angle_between(&rotations[i], &rotations[j]);
                if angle < NEAR_DUPLICATE_ANGLE {
                    near_duplicates.push((i, j, angle));
                }
            }
        }
        PoseDesign {
            singular_values: sv,
            condition: if sv[2] > 0.0 {
                sv[0] / sv[2]
            } else {
                f64::INFINITY
            },
            weakest_direction: weakest,
            distinct_orientations: sets.len(),
            duplicates: sets.into_iter().filter(|s| s.len() > 1).collect(),
            near_duplicates,
        }
    }

    /// Whether every TCP direction is determined.
    pub fn is_observable(&self) -> bool {
        self.singular_values[2] >= UNOBSERVABLE_SINGULAR_VALUE
    }
}

/// The sets of exactly equal orientations (within [`DUPLICATE_ANGLE`]), in order of first
/// appearance, and the first member of each: a direct search among the distinct
/// orientations so far for a small design, a hash grid over quaternions (both signs looked
/// up) for a large one.
fn duplicate_sets(rotations: &[Mat3]) -> (Vec<Vec<usize>>, Vec<usize>) {
    let small = rotations.len() <= SMALL_DESIGN;
    let mut grid: HashMap<[i64; 4], Vec<usize>> = HashMap::new();
    let mut sets: Vec<Vec<usize>> = Vec::new();
    let mut representatives: Vec<usize> = Vec::new();
    for (i, r) in rotations.iter().enumerate() {
        if small {
            match representatives
                .iter()
                .position(|&j| rotation_angle_between(r, &rotations[j]) < DUPLICATE_ANGLE)
            {
                Some(s) => sets[s].push(i),
                None => {
                    sets.push(vec![i]);
                    representatives.push(i);
                }
            }
            continue;
        }
        let (w, x, y, z) = matrix_to_quaternion(r);
        let mut found = None;
        'search: for q in [[w, x, y, z], [-w, -x, -y, -z]] {
            for key in neighbour_cells(q) {
                let Some(list) = grid.get(&key) else { continue };
                for &s in list {
                    if rotation_angle_between(r, &rotations[representatives[s]]) < DUPLICATE_ANGLE {
                        found = Some(s);
                        break 'search;
                    }
                }
            }
        }
        match found {
            Some(s) => sets[s].push(i),
            None => {
                grid.entry(cell_of([w, x, y, z]))
                    .or_default()
                    .push(sets.len());
                sets.push(vec![i]);
                representatives.push(i);
            }
        }
    }
    (sets, representatives)
}
