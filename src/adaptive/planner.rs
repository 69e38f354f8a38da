//! The next touch of one group, or `Stop` ([`plan_next`]): a pure function of the
//! group's touches so far, its nominal geometry and the settings.

use super::settings::AdaptiveSettings;
use super::spots::SpotPattern;
use super::stopping::{GroupEstimate, GroupOutcome, estimate, stop_reason};
use crate::math::Vec3;

/// What the planner knows of one group before it starts, SI units, base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroupGeometry {
    /// The nominal centre of the sphere the touches' positions lie on (the sphere's
    /// centre for ball-centre positions), metres.
    pub nominal_centre: Vec3,
    /// Its nominal radius (sphere + ball radius), metres.
    pub nominal_radius: f64,
    /// Where the spots lie.
    pub pattern: SpotPattern,
    /// The direction every touch moves in (an axial approach), unit; `None`: along the
    /// estimated normal, toward the centre (radial).
    pub direction: Option<Vec3>,
}

/// One planned touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedTouch {
    /// Its index in the group (attempts so far, faults included).
    pub index: usize,
    /// The intended spot: the unit normal from the estimated centre.
    pub normal: Vec3,
    /// The unit direction of motion.
    pub direction: Vec3,
    /// Where the touch's position should be at contact: the estimated centre plus the
    /// estimated radius along `normal` (the nominal ones before a fit), metres.
    pub contact: Vec3,
    /// Whether it is aimed from a fit of the group's touches (false: from the nominal
    /// sphere).
    pub aimed: bool,
}

/// What to do next in a group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Plan {
    /// Make this touch.
    Touch(PlannedTouch),
    /// The group is done.
    Stop(GroupOutcome),
}

/// The next step of a group whose successful touches so far are at `touches`
/// (ball-centre or flange positions at one orientation, in the frame of
/// `geometry.nominal_centre`), after `attempted` attempts (`attempted ≥ touches.len()`,
/// faults included).
///
/// Stops when the centre's standard uncertainty is at most `settings.target_std` with at
/// least `settings.min_touches` good touches and every residual within
/// `settings.residual_limit`, or at `settings.max_touches` attempts. Otherwise the next
/// touch goes to the fixed pattern's next spot (pole, then the first ring) or, after
/// it, to the spot that most shrinks the centre's worst uncertainty; from the fourth
/// touch on it is aimed along the normal at that spot of the sphere fitted so far (a
/// touch set aside as a wrong contact left out). At most [`super::MAX_TOUCHES`] touches
/// enter the fit (the validated `max_touches` never exceeds it); nothing is allocated.
pub fn plan_next(
    touches: &[Vec3],
    attempted: usize,
    geometry: &GroupGeometry,
    settings: &AdaptiveSettings,
) -> Plan {
    let current = estimate(touches, settings.residual_limit);
    if let Some(reason) = stop_reason(current.as_ref(), attempted, settings) {
        return Plan::Stop(GroupOutcome {
            reason,
            estimate: current,
        });
    }
    Plan::Touch(next_touch(touches, attempted, geometry, current.as_ref()))
}

/// The next touch, aimed from `current` when there is one.
fn next_touch(
    touches: &[Vec3],
    attempted: usize,
    geometry: &GroupGeometry,
    current: Option<&GroupEstimate>,
) -> PlannedTouch {
    let pattern = &geometry.pattern;
    let normal = match (pattern.fixed(attempted), current) {
        (Some(n), _) => n,
        (None, Some(e)) => pattern.best_next(
            touches
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != e.set_aside)
                .map(|(_, p)| (p - e.centre).normalize()),
        ),
        (None, None) => pattern.best_next(
            touches
                .iter()
                .map(|p| (p - geometry.nominal_centre).normalize()),
        ),
    };
    let direction = geometry.direction.unwrap_or(-normal);
    let (contact, aimed) = match current {
        Some(e) => (e.centre + normal * e.radius, true),
        None => (
            geometry.nominal_centre + normal * geometry.nominal_radius,
            false,
        ),
    };
    PlannedTouch {
        index: attempted,
        normal,
        direction,
        contact,
        aimed,
    }
}
