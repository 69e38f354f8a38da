//! One group of sphere touches planned adaptively ([`crate::adaptive`]): the planner
//! gives each next touch from the touches so far (ball centres by the nominal TCP) until
//! it stops the group.
//!
//! Touch `i` of a group draws from the group's stream `i`, as the fixed pattern's touch
//! `i` does, and the planner's first touches are the fixed pattern's (pole, then the
//! ring) on the nominal sphere until four touches give a fit; so where the targets agree
//! the touches are the fixed pattern's, to the bit.

use super::configuration::{HeldPose, move_keeping_configuration};
use super::procedure::{Approach, Pole, Procedure, TouchTarget};
use super::simulate::Recorder;
use super::streams::GroupStreams;
use super::touch::{
    AimedTarget, ProbingModels, SimulatedTouch, TouchFault, simulate_aimed_touch,
    simulate_aimed_touch_from,
};
use crate::adaptive::spots::SpotPattern;
use crate::adaptive::{
    AdaptiveSettings, GroupGeometry, GroupOutcome, Plan, PlannedTouch, plan_next,
};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::world::World;

/// Which group to probe, and the sphere the planner believes in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveGroupSetup {
    /// The stylus (index into the world's tool).
    pub stylus: usize,
    /// The group (index into the procedure's orientations).
    pub group: usize,
    /// The sphere's nominal centre the planner starts from, base frame, metres (the
    /// planned centre of the world's scene in a study: the true one, unless the sphere
    /// was placed away from it or located).
    pub nominal_centre: Vec3,
}

/// One touch of an adaptive group: what was planned and what happened.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveTouch {
    /// The planner's touch.
    pub planned: PlannedTouch,
    /// The simulated touch, or why it gave no pose.
    pub result: std::result::Result<SimulatedTouch, TouchFault>,
}

/// A simulated adaptive group.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveGroupRun {
    /// Every touch, in order (faults included).
    pub touches: Vec<AdaptiveTouch>,
    /// How the group ended.
    pub outcome: GroupOutcome,
    /// Whether the arm had to change its configuration to begin the group.
    pub configuration_changed: bool,
}

/// A pose of the group that cannot be reached: the procedure cannot run on this cell.
#[derive(Debug, Clone, PartialEq)]
pub struct UnreachableTouch {
    /// The touch (0-based), or `None` for the start of the group.
    pub index: Option<usize>,
    /// What the inverse kinematics said.
    pub message: String,
}

/// The planner's view of group `setup.group` of `procedure` for the stylus (the live
/// recorder's `--plan` uses the same).
pub fn geometry(world: &World, procedure: &Procedure, setup: &AdaptiveGroupSetup) -> GroupGeometry {
    let tool = &world.tool.styli[setup.stylus];
    let rotation = procedure.orientations[setup.group];
    let axis = (tool.ball_center - tool.stem_from).normalize();
    let pole = match procedure.pole {
        Pole::StylusAxis => -(rotation * axis).normalize(),
        Pole::SphereTop => Vec3::z(),
    };
    GroupGeometry {
        nominal_centre: setup.nominal_centre,
        nominal_radius: world.scene.sphere_radius + tool.ball_radius,
        pattern: SpotPattern {
            pole,
            ring_polar: procedure.ring_polar,
            ring_count: procedure.touches_per_group.saturating_sub(1).max(1),
        },
        direction: match procedure.approach {
            Approach::Radial => None,
            Approach::Axial => Some(-pole),
        },
    }
}

/// Simulates one adaptive group: the arm begins the group as in the fixed pattern
/// ([`HeldPose::begin_group`], on the configuration it holds), then each planned touch
/// is aimed at its planned ball-centre contact less `R·t` (the nominal TCP `t`).
///
/// # Errors
/// [`UnreachableTouch`] when the start of the group or a touch cannot be reached.
pub fn simulate_adaptive_group(
    world: &World,
    models: &ProbingModels,
    procedure: &Procedure,
    settings: &AdaptiveSettings,
    setup: &AdaptiveGroupSetup,
    arm: &mut HeldPose,
    streams: &GroupStreams,
) -> std::result::Result<AdaptiveGroupRun, UnreachableTouch> {
    let geometry = geometry(world, procedure, setup);
    let rotation = procedure.orientations[setup.group];
    let t = world.tool.styli[setup.stylus].ball_center;
    let mut points: Vec<Vec3> = Vec::with_capacity(settings.max_touches);
    let mut touches = Vec::with_capacity(settings.max_touches);
    let mut configuration_changed = false;
    arm.begin_group(procedure, setup.group);
    loop {
        let planned = match plan_next(&points, touches.len(), &geometry, settings) {
            Plan::Stop(outcome) => {
                return Ok(AdaptiveGroupRun {
                    touches,
                    outcome,
                    configuration_changed,
                });
            }
            Plan::Touch(planned) => planned,
        };
        let aimed = AimedTarget {
            target: TouchTarget {
                group: setup.group,
                index: planned.index,
                rotation,
                normal: planned.normal,
                direction: planned.direction,
            },
            flange_contact: planned.contact - rotation * t,
            standoff: procedure.standoff,
        };
        let mut rng = streams.touch(planned.index);
        let result = if planned.index == 0 {
            configuration_changed = move_keeping_configuration(world, &aimed.start_pose(), arm)
                .map_err(|f| UnreachableTouch {
                    index: None,
                    message: fault_message(f),
                })?;
            simulate_aimed_touch_from(world, models, setup.stylus, &aimed, &arm.joints, &mut rng)
        } else {
            simulate_aimed_touch(
                world,
                models,
                setup.stylus,
                &aimed,
                &mut arm.joints,
                &mut rng,
            )
        };
        match result {
            Err(TouchFault::Unreachable(message)) => {
                return Err(UnreachableTouch {
                    index: Some(planned.index),
                    message,
                });
            }
            Ok(touch) => points.push(touch.recorded.rotation * t + touch.recorded.translation),
            Err(_) => {}
        }
        touches.push(AdaptiveTouch { planned, result });
    }
}

/// The message of a fault.
fn fault_message(fault: TouchFault) -> String {
    match fault {
        TouchFault::Unreachable(m) | TouchFault::Collision(m) | TouchFault::Miss(m) => m,
    }
}

impl Recorder<'_> {
    /// Simulates the sphere touches of stylus `k` in group `group` (0-based) planned by
    /// `settings` and records them; a collision or a miss is added to the faults.
    ///
    /// # Errors
    /// [`Error::Pose`] when a touch is unreachable.
    pub(super) fn adaptive_sphere_group(
        &mut self,
        world: &World,
        k: usize,
        group: usize,
        arm: &mut HeldPose,
        settings: &AdaptiveSettings,
    ) -> Result<()> {
        let procedure = self.procedure;
        let stylus = &world.tool.styli[k];
        let where_ = || {
            format!(
                "stylus `{}`, {}",
                stylus.name,
                procedure.describe_orientation(group)
            )
        };
        let setup = AdaptiveGroupSetup {
            stylus: k,
            group,
            nominal_centre: world.scene.planned_center(),
        };
        let streams = self.streams.group(k, group);
        let run = simulate_adaptive_group(
            world,
            self.models,
            procedure,
            settings,
            &setup,
            arm,
            &streams,
        )
        .map_err(|u| Error::Pose {
            pose: match u.index {
                None => format!("{}, start of the group", where_()),
                Some(i) => format!("{}, touch {}", where_(), i + 1),
            },
            message: u.message,
        })?;
        if run.configuration_changed {
            self.configuration_changes.push(where_());
        }
        let label = (group + 1).to_string();
        for touch in &run.touches {
            match &touch.result {
                Ok(touch) => self.record_sphere_touch(&stylus.name, &label, touch)?,
                Err(fault) => self.faults.push(format!(
                    "{}, touch {}: {fault}",
                    where_(),
                    touch.planned.index + 1
                )),
            }
        }
        Ok(())
    }
}
