//! The pose-set check: before a procedure runs, every touch of every calibration
//! orientation must be reachable within the joint limits (start, contact and retract
//! poses) and free of collisions other than the intended ball on the sphere.

use super::{SceneItem, World};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3, matrix_to_abc};
use crate::robot::{Joints, Pose};

/// What to check: one stylus, its orientations and touch directions.
#[derive(Debug, Clone)]
pub struct TouchPlan<'a> {
    /// The name of the stylus that touches (one of the tool's; an error otherwise).
    pub stylus: &'a str,
    /// Flange orientations (rotation matrices in the base frame), one group each.
    pub orientations: &'a [Mat3],
    /// Approach directions per orientation: the unit direction of motion of the ball at
    /// the touch, base frame (the ball touches the sphere at `c − R·d`).
    pub approach_directions: &'a [Vec3],
    /// Stand-off before the touch, metres (the start pose is this far back along `d`).
    pub standoff_m: f64,
    /// How far the retract pose is back from the contact, metres.
    pub retract_m: f64,
    /// Joint angles to start the IK from (the first pose's seed; later poses chain).
    pub seed: Joints,
}

/// One checked touch: its joint angles at start, contact and retract (nominal IK).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannedTouch {
    /// Orientation index into [`TouchPlan::orientations`].
    pub orientation: usize,
    /// Direction index into [`TouchPlan::approach_directions`].
    pub direction: usize,
    /// Nominal flange pose where the ball would touch the nominal sphere.
    pub flange_contact: Pose,
    /// Nominal joints at the start pose (stand-off back from the contact), radians.
    pub start: Joints,
    /// Nominal joints at the contact pose, solved from `start`, radians.
    pub contact: Joints,
    /// Nominal joints at the retract pose, solved from `contact`; the seed of the next
    /// touch, radians.
    pub retract: Joints,
}

/// Least extra travel past the nominal contact when looking for the first contact,
/// metres: the true robot may touch later than the nominal one (by its kinematic errors).
/// The search goes `max(this, standoff)` beyond the nominal contact.
const SEARCH_BEYOND_MIN_M: f64 = 2e-3;

impl World {
    /// Checks a pose set; returns the planned touches in order (orientation-major).
    ///
    /// # Errors
    /// [`Error::Pose`] naming the stylus, orientation (with its A, B, C), direction and
    /// pose (start, contact, retract) and saying what is wrong: the IK failure, or which
    /// tool part or link touches which scene item.
    pub fn check_pose_set(&self, plan: &TouchPlan<'_>) -> Result<Vec<PlannedTouch>> {
        let Some((k, _)) = self.tool.stylus(plan.stylus) else {
            let names: Vec<&str> = self.tool.styli.iter().map(|s| s.name.as_str()).collect();
            return Err(Error::Pose {
                pose: format!("stylus `{}`", plan.stylus),
                message: format!("the tool has no such stylus (it has {})", names.join(", ")),
            });
        };
        let mut seed = plan.seed;
        let mut out = Vec::new();
        for (i, r) in plan.orientations.iter().enumerate() {
            let abc = matrix_to_abc(r);
            for (j, d_raw) in plan.approach_directions.iter().enumerate() {
                let touch = TouchName {
                    plan,
                    orientation: i,
                    abc,
                    direction: j,
                    d_raw,
                };
                let planned = self.check_touch(plan, k, r, &touch, &seed)?;
                seed = planned.retract;
                out.push(planned);
            }
        }
        Ok(out)
    }

    /// Checks one touch of stylus `k` at orientation `r` from the IK seed `seed`.
    fn check_touch(
        &self,
        plan: &TouchPlan<'_>,
        k: usize,
        r: &Mat3,
        touch: &TouchName<'_>,
        seed: &Joints,
    ) -> Result<PlannedTouch> {
        let stylus = &self.tool.styli[k];
        let c = self.scene.sphere_center;
        let reach = self.scene.sphere_radius + stylus.ball_radius;
        let Some(d) = touch.d_raw.try_normalize(1e-12) else {
            return Err(Error::Pose {
                pose: touch.pose("every"),
                message: "the approach direction is zero".into(),
            });
        };
        let ball_at_contact = c - d * reach;
        let contact_pose = Pose::new(*r, ball_at_contact - r * stylus.ball_center);
        let start_pose = contact_pose.translated(&(-d * plan.standoff_m));
        let retract_pose = contact_pose.translated(&(-d * plan.retract_m));
        let ik = |pose: &Pose, seed: &Joints, what: &str| {
            self.robot
                .inverse_nominal(pose, seed)
                .map_err(|e| Error::Pose {
                    pose: touch.pose(what),
                    message: format!("not reachable within the joint limits: {e}"),
                })
        };
        let q_start = ik(&start_pose, seed, "start")?;
        let q_contact = ik(&contact_pose, &q_start, "contact")?;
        let q_retract = ik(&retract_pose, &q_contact, "retract")?;
        let search_beyond = SEARCH_BEYOND_MIN_M.max(plan.standoff_m);
        let beyond = contact_pose.translated(&(d * search_beyond));
        let q_beyond = ik(&beyond, &q_contact, "contact")?;
        // Start and retract poses must be free of any contact.
        for (what, q) in [("start", &q_start), ("retract", &q_retract)] {
            self.check_free(q, || touch.pose(what))?;
        }
        self.check_approach(plan, k, &q_start, &q_beyond, search_beyond, touch)?;
        Ok(PlannedTouch {
            orientation: touch.orientation,
            direction: touch.direction,
            flange_contact: contact_pose,
            start: q_start,
            contact: q_contact,
            retract: q_retract,
        })
    }

    /// Fails when the tool or an arm link touches the scene at joints `q`; `name` names
    /// the pose in the error.
    fn check_free(&self, q: &Joints, name: impl FnOnce() -> String) -> Result<()> {
        let flange = self.true_flange(q);
        let hit = self
            .cast_tool(&flange, &Vec3::zeros())
            .or_else(|| self.cast_links(q, q));
        match hit {
            Some(hit) => Err(Error::Pose {
                pose: name(),
                message: format!(
                    "{} already touches {}",
                    self.describe_part(hit.moving),
                    hit.scene.describe()
                ),
            }),
            None => Ok(()),
        }
    }

    /// Fails unless the first contact of the approach from `q_start` to `q_beyond`
    /// (`search_beyond` metres past the nominal contact) is stylus `k`'s ball on the
    /// sphere.
    fn check_approach(
        &self,
        plan: &TouchPlan<'_>,
        k: usize,
        q_start: &Joints,
        q_beyond: &Joints,
        search_beyond: f64,
        touch: &TouchName<'_>,
    ) -> Result<()> {
        match self.first_contact(q_start, q_beyond) {
            Some(hit) if hit.is_ball_on_sphere(k) && !hit.penetrating_at_start => Ok(()),
            Some(hit) => Err(Error::Pose {
                pose: touch.pose("contact"),
                message: format!(
                    "{} touches {} {:.3} mm into the {:.3} mm approach, before the \
                     ball of stylus `{}` touches the sphere",
                    self.describe_part(hit.moving),
                    hit.scene.describe(),
                    hit.distance_m * 1e3,
                    plan.standoff_m * 1e3,
                    plan.stylus
                ),
            }),
            None => Err(Error::Pose {
                pose: touch.pose("contact"),
                message: format!(
                    "the ball never touches {} within {:.3} mm of travel",
                    SceneItem::Sphere.describe(),
                    (plan.standoff_m + search_beyond) * 1e3
                ),
            }),
        }
    }
}

/// What names one touch of a plan in errors: its orientation (index and A, B, C in
/// radians) and its raw approach direction (index and value).
struct TouchName<'a> {
    plan: &'a TouchPlan<'a>,
    orientation: usize,
    abc: (f64, f64, f64),
    direction: usize,
    d_raw: &'a Vec3,
}

impl TouchName<'_> {
    /// The name of this touch's `what` pose (`start`, `contact`, `retract`, `every`).
    fn pose(&self, what: &str) -> String {
        let (a, b, cc) = self.abc;
        let d_raw = self.d_raw;
        format!(
            "stylus `{}`, orientation {} (A, B, C = {:.3}°, {:.3}°, {:.3}°), direction {} ({:.3}, {:.3}, {:.3}), {what} pose",
            self.plan.stylus,
            self.orientation + 1,
            a.to_degrees(),
            b.to_degrees(),
            cc.to_degrees(),
            self.direction + 1,
            d_raw.x,
            d_raw.y,
            d_raw.z
        )
    }
}
