//! The nearest closed-form UR solution within the joint limits, without solving every
//! branch: a branch-and-bound search over the closed form's tree (shoulder → wrist →
//! elbow) that gives exactly what [`solve_ur_within_limits`] puts first.
//!
//! A branch's joints are fixed level by level: `θ1` by its shoulder, `θ5` and `θ6` by its
//! wrist, the rest by its elbow. The squared distance of a solution to the seed is a sum
//! of non-negative per-joint terms, and a rounded sum of non-negative terms is never below
//! any of them; so once a solution at distance `d` is known, a subtree one of whose fixed
//! joints already costs more than `d` cannot hold the nearest solution and is skipped. The
//! terms are computed with the same operations as the full solver's (wrapping, the whole
//! turns nearest the seed, the difference squared), and ties go to the full solver's
//! order, so the answer is bit for bit the full solver's first solution. Anything unusual
//! (no solution within the limits, a NaN distance, a joint without finite limits) falls
//! back to the full solver, which also gives its errors. A [`BranchFilter`] restricts the
//! search to some solutions (e.g. one arm configuration), checked joint by joint as the
//! levels fix them.

use super::chain::{Chain, JOINT_COUNT, Joints};
use super::ik_error::IkError;
use super::ik_ur::{
    Shoulder, UrGeometry, WristBranch, nearest_equivalent, solve_ur_within_limits, wrap_angle,
};
use super::pose::Pose;
use crate::math::Vec3;

/// The solution nearest `seed` (Euclidean distance in joint space, each joint moved by
/// whole turns to lie nearest `seed`) among the closed-form solutions of `target` inside
/// `chain`'s joint limits: [`solve_ur_within_limits`]`(..).joints[0]`, bit for bit, at a
/// fraction of the cost when the seed is near one branch.
///
/// # Errors
/// As [`solve_ur_within_limits`].
pub fn nearest_ur_within_limits(
    geometry: &UrGeometry,
    chain: &Chain,
    target: &Pose,
    seed: &Joints,
) -> Result<Joints, IkError> {
    match nearest_ur_taken(geometry, chain, target, seed, &EverySolution) {
        Some(q) => Ok(q),
        None => solve_ur_within_limits(geometry, chain, target, seed).map(|s| s.joints[0]),
    }
}

/// Which closed-form solutions a search takes, asked joint by joint as the tree's levels
/// fix them; every answer must agree with [`BranchFilter::solution`] on the solutions
/// of that branch.
pub trait BranchFilter {
    /// Whether solutions whose joint 1 is `q1` (placed near the seed, as the full solver
    /// does) may be taken; `p5` is the target's wrist point
    /// ([`UrSolutions::wrist_point`](super::UrSolutions)).
    fn shoulder(&self, q1: f64, p5: &Vec3) -> bool;
    /// Whether solutions whose joint 5 is `q5` may be taken.
    fn wrist(&self, q5: f64) -> bool;
    /// Whether solution `q` is taken.
    fn solution(&self, q: &Joints, p5: &Vec3) -> bool;
}

/// The filter that takes every solution.
struct EverySolution;

impl BranchFilter for EverySolution {
    fn shoulder(&self, _: f64, _: &Vec3) -> bool {
        true
    }
    fn wrist(&self, _: f64) -> bool {
        true
    }
    fn solution(&self, _: &Joints, _: &Vec3) -> bool {
        true
    }
}

/// The first solution of [`solve_ur_within_limits`] (sorted nearest `seed` first) that
/// `filter` takes, bit for bit; `None` when there is none or the search cannot vouch
/// for its answer (then ask the full solver).
pub fn nearest_ur_taken(
    geometry: &UrGeometry,
    chain: &Chain,
    target: &Pose,
    seed: &Joints,
    filter: &dyn BranchFilter,
) -> Option<Joints> {
    // Without finite limits a NaN joint could reach the full solver's sorted list (whose
    // order it upsets) from a branch the search skips.
    let finite =
        (0..JOINT_COUNT).all(|i| chain.lower_rad[i].is_finite() && chain.upper_rad[i].is_finite());
    if !finite {
        return None;
    }
    let mut search = Search {
        geometry,
        chain,
        seed,
        filter,
        wrist_point: Vec3::zeros(),
        best: None,
        unusual: false,
    };
    search.run(target);
    match search.best {
        Some(best) if !search.unusual => Some(best.joints),
        _ => None,
    }
}

/// The best solution so far: its squared distance, its place in the full solver's order
/// (shoulder, wrist, elbow) and its joints.
#[derive(Clone, Copy)]
struct Best {
    distance: f64,
    order: [u8; 3],
    joints: Joints,
}

/// One branch-and-bound search.
struct Search<'a> {
    geometry: &'a UrGeometry,
    chain: &'a Chain,
    seed: &'a Joints,
    /// Which solutions count.
    filter: &'a dyn BranchFilter,
    /// The target's wrist point.
    wrist_point: Vec3,
    best: Option<Best>,
    /// Set when the search cannot vouch for its answer (a NaN distance).
    unusual: bool,
}

impl Search<'_> {
    /// Joint `i` at the closed form's raw angle `raw` as the full solver places it
    /// (wrapped, then moved by whole turns nearest the seed within the limits), and its
    /// squared distance term; `None` when no equivalent is within the limits.
    #[inline]
    fn joint(&self, i: usize, raw: f64) -> Option<(f64, f64)> {
        let q = wrap_angle(raw - self.geometry.zero_offsets_rad[i]);
        let v = nearest_equivalent(
            q,
            self.seed[i],
            self.chain.lower_rad[i],
            self.chain.upper_rad[i],
        )?;
        let d = v - self.seed[i];
        Some((v, d * d))
    }

    /// Whether a subtree with lower bound `bound` on its squared distance cannot hold the
    /// nearest solution.
    #[inline]
    fn beaten(&self, bound: f64) -> bool {
        self.best.is_some_and(|b| bound > b.distance)
    }

    fn run(&mut self, target: &Pose) {
        let g = self.geometry;
        let (t06, z6, p5) = g.wrist(target);
        self.wrist_point = p5;
        let Some(shoulders) = g.shoulders(&p5) else {
            return;
        };
        let bounds = shoulders.map(|s| {
            let (q1, t) = self.joint(0, s.theta1)?;
            self.filter.shoulder(q1, &p5).then_some(t)
        });
        let order = match bounds {
            [Some(a), Some(b)] if b < a => [1, 0],
            _ => [0, 1],
        };
        for k in order {
            // No equivalent of θ1 within the limits (no solution of this shoulder is), or
            // not taken.
            let Some(bound) = bounds[k] else { continue };
            if self.beaten(bound) {
                continue;
            }
            self.shoulder(k as u8, &shoulders[k], bound, &t06, &z6, &p5);
        }
    }

    /// The wrists of shoulder `k`, whose `θ1` term is `bound`.
    fn shoulder(
        &mut self,
        k: u8,
        shoulder: &Shoulder,
        bound: f64,
        t06: &Pose,
        z6: &Vec3,
        p5: &Vec3,
    ) {
        let g = self.geometry;
        let Some(frame) = g.wrist_frame(shoulder, t06, z6, self.seed[5]) else {
            return;
        };
        let signs = [1.0, -1.0];
        let bounds = signs.map(|sign5| {
            let (theta5, theta6) = UrGeometry::wrist_angles(&frame, sign5);
            let (q5, t5) = self.joint(4, theta5)?;
            if !self.filter.wrist(q5) {
                return None;
            }
            let (_, t6) = self.joint(5, theta6)?;
            Some(bound.max(t5).max(t6))
        });
        let order = match bounds {
            [Some(a), Some(b)] if b < a => [1, 0],
            _ => [0, 1],
        };
        // The up branch first: the flipped one takes its θ234 (as the full solver does).
        let mut up: Option<WristBranch> = None;
        for w in order {
            let Some(bound) = bounds[w] else { continue };
            if self.beaten(bound) {
                continue;
            }
            let up_branch =
                *up.get_or_insert_with(|| g.wrist_branch(&frame, shoulder, p5, 1.0, f64::NAN));
            let branch = if w == 0 {
                up_branch
            } else {
                g.wrist_branch(&frame, shoulder, p5, -1.0, up_branch.theta234())
            };
            self.elbows([k, w as u8], &branch);
        }
    }

    /// Both elbows of wrist branch `branch` at `place` (shoulder, wrist).
    fn elbows(&mut self, place: [u8; 2], branch: &WristBranch) {
        let g = self.geometry;
        let Some(elbow) = g.elbow(branch.x, branch.y) else {
            return;
        };
        for (e, sign3) in [1.0, -1.0].into_iter().enumerate() {
            let raw = g.leaf(branch, &elbow, sign3);
            let mut joints = raw;
            let mut within = true;
            for i in 0..raw.len() {
                match nearest_equivalent(
                    raw[i],
                    self.seed[i],
                    self.chain.lower_rad[i],
                    self.chain.upper_rad[i],
                ) {
                    Some(v) => joints[i] = v,
                    None => {
                        within = false;
                        break;
                    }
                }
            }
            if !within {
                continue;
            }
            let distance = (joints - self.seed).norm_squared();
            if distance.is_nan() {
                self.unusual = true;
                continue;
            }
            if !self.filter.solution(&joints, &self.wrist_point) {
                continue;
            }
            let order = [place[0], place[1], e as u8];
            let better = self.best.is_none_or(|b| {
                distance < b.distance || (distance == b.distance && order < b.order)
            });
            if better {
                self.best = Some(Best {
                    distance,
                    order,
                    joints,
                });
            }
        }
    }
}
