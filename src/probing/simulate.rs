//! One simulated calibration: every stylus of the scenario, every orientation, every
//! touch (and, for the manual method, one pin alignment per orientation), as the touch
//! log a real cell would record, with the truth written beside it.

use super::configuration::{
    HeldPose, start_sphere_group, start_sphere_group_replayed, touch_in_group,
    touch_in_group_replayed,
};
use super::operator::OperatorModel;
use super::procedure::Procedure;
use super::streams::CalibrationStreams;
use super::streams::GroupStreams;
use super::touch::{ProbingModels, SimulatedTouch, TouchFault};
use super::touch_replay::TouchReplay;
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::program::locate::{DEFAULT_MAX_SHIFT, check_shift, located_center};
use crate::touchlog::{TouchKind, TouchLog, TouchLogBuilder, TouchRow};
use crate::world::World;

/// What to simulate in one calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CalibrationKinds {
    /// Sphere touches (the paper's method).
    pub sphere: bool,
    /// Pin alignments (the manual four-point method).
    pub pin: bool,
}

/// A simulated calibration.
#[derive(Debug, Clone)]
pub struct SimulatedCalibration {
    /// The touch log, with truth and radii.
    pub log: TouchLog,
    /// Touches that gave no pose, with what happened (never in the log).
    pub faults: Vec<String>,
    /// Groups (and pin alignments) at which the arm had to change its configuration: no
    /// solution on the configuration it held was within the joint limits.
    pub configuration_changes: Vec<String>,
    /// Per stylus of `styli` (its name), the sphere centre its pattern was planned
    /// about, base frame, metres: the located centre after a locating stage, else the
    /// planned one. Minus the true centre it is the pattern error.
    pub pattern_centers: Vec<(String, Vec3)>,
}

/// Simulates one calibration of `styli` (indices into the world's tool), every touch
/// and alignment drawing from its own stream of `streams`.
///
/// Each stylus starts from the procedure's seed pose; each group then begins on the
/// configuration the arm holds (or on its own seed's, see [`Procedure::group_seeds`]).
/// Sphere touches and pin alignments follow separate paths, so simulating one kind does
/// not change the other.
///
/// # Errors
/// [`Error::Pose`] naming the stylus, orientation and touch when a pose is unreachable:
/// the procedure cannot run on this cell. Collision faults and misses are not errors:
/// they are counted in [`SimulatedCalibration::faults`].
pub fn simulate_calibration(
    world: &World,
    procedure: &Procedure,
    models: &ProbingModels,
    operator: &OperatorModel,
    styli: &[usize],
    kinds: CalibrationKinds,
    streams: &CalibrationStreams,
) -> Result<SimulatedCalibration> {
    simulate_calibration_replaying(
        world, procedure, models, operator, styli, kinds, streams, None,
    )
}

/// [`simulate_calibration`], taking the touches' noise-free part from `replay` where an
/// earlier calibration in the same world with the same models made the same move
/// ([`super::touch_replay`]; the result is the same, bit for bit). The replay is not
/// used with a locating stage or adaptive probing, whose moves follow the noise.
///
/// # Errors
/// As [`simulate_calibration`].
#[allow(clippy::too_many_arguments)]
pub fn simulate_calibration_replaying(
    world: &World,
    procedure: &Procedure,
    models: &ProbingModels,
    operator: &OperatorModel,
    styli: &[usize],
    kinds: CalibrationKinds,
    streams: &CalibrationStreams,
    replay: Option<&mut TouchReplay>,
) -> Result<SimulatedCalibration> {
    let mut replay = replay.filter(|_| !procedure.locate && procedure.adaptive.is_none());
    if let Some(r) = replay.as_deref_mut() {
        r.rewind();
    }
    let per_group =
        usize::from(kinds.sphere) * procedure.touches_per_group + usize::from(kinds.pin);
    let mut recorder = Recorder {
        world,
        procedure,
        models,
        streams,
        builder: TouchLogBuilder::with_capacity(
            styli.len() * procedure.orientations.len() * per_group,
        ),
        faults: Vec::new(),
        configuration_changes: Vec::new(),
        replay,
    };
    let mut pattern_centers = Vec::with_capacity(styli.len());
    for &k in styli {
        let mut sphere_arm = HeldPose::at(procedure.ik_seed);
        let mut pin_arm = HeldPose::at(procedure.ik_seed);
        // With a locating stage, the stylus's pattern is planned about the located centre.
        let located_world = match (kinds.sphere && procedure.locate)
            .then(|| locate_sphere(world, procedure, models, k, streams.locate(k)))
            .transpose()?
        {
            Some(Ok(center)) => {
                let mut scene = world.scene;
                scene.planned_sphere_center = Some(center);
                Some(World::new(world.robot.clone(), world.tool.clone(), scene)?)
            }
            Some(Err(fault)) => {
                recorder.faults.push(fault);
                None
            }
            None => None,
        };
        let sphere_world = located_world.as_ref().unwrap_or(world);
        pattern_centers.push((
            world.tool.styli[k].name.clone(),
            sphere_world.scene.planned_center(),
        ));
        for group in 0..procedure.orientations.len() {
            if kinds.sphere {
                recorder.sphere_group(sphere_world, k, group, &mut sphere_arm)?;
            }
            if kinds.pin {
                pin_arm.begin_group(procedure, group);
                recorder.pin_alignment(operator, k, group, &mut pin_arm)?;
            }
        }
    }
    let mut log = recorder
        .builder
        .finish()
        .map_err(|_| Error::degenerate_data("inconsistent simulated rows"))?;
    log.sphere_radius = Some(world.scene.sphere_radius);
    for s in &mut log.styli {
        if let Some((_, t)) = world.tool.stylus(&s.name) {
            s.ball_radius = Some(t.ball_radius);
            let effective = world
                .robot
                .errors
                .effective_tcp(&world.robot.nominal, &t.ball_center);
            if effective != t.ball_center {
                log.truth
                    .tool_file_tcp
                    .push((s.name.clone(), t.ball_center));
            }
            log.truth.tcp.push((s.name.clone(), effective));
        }
    }
    log.truth.sphere_center = Some(world.scene.sphere_center);
    Ok(SimulatedCalibration {
        log,
        faults: recorder.faults,
        pattern_centers,
        configuration_changes: recorder.configuration_changes,
    })
}

/// What one simulated calibration has recorded so far.
pub(super) struct Recorder<'a> {
    pub(super) world: &'a World,
    pub(super) procedure: &'a Procedure,
    pub(super) models: &'a ProbingModels,
    pub(super) streams: &'a CalibrationStreams,
    pub(super) builder: TouchLogBuilder,
    pub(super) faults: Vec<String>,
    pub(super) configuration_changes: Vec<String>,
    /// The noise-free part of the touches of earlier calibrations of the trial.
    pub(super) replay: Option<&'a mut TouchReplay>,
}

impl Recorder<'_> {
    /// Records a simulated sphere touch as a row of group `label` of stylus `stylus`: the
    /// recorded pose, its approach, the position after the stop and the joints.
    ///
    /// # Errors
    /// [`Error::Degenerate`] when the row does not fit the log's rows so far.
    pub(super) fn record_sphere_touch(
        &mut self,
        stylus: &str,
        label: &str,
        touch: &SimulatedTouch,
    ) -> Result<()> {
        let mut row = TouchRow::pose(touch.recorded.translation, touch.recorded.rotation);
        row.approach = Some(touch.direction);
        row.stop = Some(touch.stop_position);
        row.joints = touch.joints.map(Into::into);
        self.builder
            .push(stylus, label, TouchKind::Sphere, row)
            .map_err(|_| Error::degenerate(stylus.to_string(), "inconsistent rows"))
    }

    /// Simulates the sphere touches of stylus `k` in group `group` (0-based) and records
    /// them; a collision or a miss is added to the faults.
    ///
    /// # Errors
    /// [`Error::Pose`] when a touch is unreachable.
    fn sphere_group(
        &mut self,
        world: &World,
        k: usize,
        group: usize,
        arm: &mut HeldPose,
    ) -> Result<()> {
        let procedure = self.procedure;
        if let Some(settings) = &procedure.adaptive {
            return self.adaptive_sphere_group(world, k, group, arm, settings);
        }
        let stylus = &world.tool.styli[k];
        let axis = (stylus.ball_center - stylus.stem_from).normalize();
        let label = (group + 1).to_string();
        let where_ = || {
            format!(
                "stylus `{}`, {}",
                stylus.name,
                procedure.describe_orientation(group)
            )
        };
        let started = match self.replay.as_deref_mut() {
            Some(replay) => start_sphere_group_replayed(world, procedure, k, group, arm, replay),
            None => start_sphere_group(world, procedure, k, group, arm),
        };
        match started {
            Ok(false) => {}
            Ok(true) => self.configuration_changes.push(where_()),
            Err(fault) => {
                return Err(Error::Pose {
                    pose: format!("{}, start of the group", where_()),
                    message: fault.to_string(),
                });
            }
        }
        let streams = self.streams.group(k, group);
        for target in procedure.group_targets(group, &axis) {
            let rng = &mut streams.touch(target.index);
            let touch = match self.replay.as_deref_mut() {
                Some(replay) => touch_in_group_replayed(
                    world,
                    self.models,
                    k,
                    &target,
                    procedure.standoff,
                    arm,
                    replay,
                    rng,
                ),
                None => {
                    touch_in_group(world, self.models, k, &target, procedure.standoff, arm, rng)
                }
            };
            match touch {
                Ok(touch) => self.record_sphere_touch(&stylus.name, &label, &touch)?,
                Err(TouchFault::Unreachable(m)) => {
                    return Err(Error::Pose {
                        pose: format!(
                            "stylus `{}`, {}, touch {}",
                            stylus.name,
                            procedure.describe_orientation(group),
                            target.index + 1
                        ),
                        message: m,
                    });
                }
                Err(fault) => self.faults.push(format!(
                    "stylus `{}`, {}, touch {}: {fault}",
                    stylus.name,
                    procedure.describe_orientation(group),
                    target.index + 1
                )),
            }
        }
        Ok(())
    }

    /// Simulates the operator's pin alignment of stylus `k` at group `group`'s
    /// orientation and records it as group `pin{group + 1}`.
    ///
    /// # Errors
    /// [`Error::Pose`] when the alignment pose is unreachable.
    fn pin_alignment(
        &mut self,
        operator: &OperatorModel,
        k: usize,
        group: usize,
        arm: &mut HeldPose,
    ) -> Result<()> {
        let (world, models, procedure) = (self.world, self.models, self.procedure);
        let stylus = &world.tool.styli[k];
        let label = (group + 1).to_string();
        let rotation = procedure.orientations[group];
        let where_ = || {
            format!(
                "stylus `{}`, pin alignment at {}",
                stylus.name,
                procedure.describe_orientation(group)
            )
        };
        let mut rng = self.streams.alignment(k, group);
        let replay = self.replay.as_deref_mut();
        match operator.align_replaying(world, &models.noise, k, &rotation, arm, replay, &mut rng) {
            Ok(alignment) => {
                if alignment.configuration_changed {
                    self.configuration_changes.push(where_());
                }
                let (pose, joints) = (alignment.recorded, alignment.joints);
                let mut row = TouchRow::pose(pose.translation, pose.rotation);
                row.approach = Some(crate::math::Vec3::z() * -1.0);
                row.stop = Some(pose.translation);
                if models.record_joints || models.noise.joint_sigma > 0.0 {
                    row.joints = Some(joints.into());
                }
                self.builder
                    .push(&stylus.name, &format!("pin{label}"), TouchKind::Point, row)
                    .map_err(|_| Error::degenerate(stylus.name.clone(), "inconsistent rows"))?;
                Ok(())
            }
            Err(fault) => Err(Error::Pose {
                pose: where_(),
                message: fault.to_string(),
            }),
        }
    }
}

/// The locating stage of stylus `k`: the first group's pattern about the planned centre
/// (each touch from `streams`), fitted as the recorder fits it
/// ([`located_center`]). `Ok(Ok(centre))`, or `Ok(Err(why))` when the fit fails or the
/// centre is farther than [`DEFAULT_MAX_SHIFT`] from the planned one (the program
/// would halt; the pattern then stays at the planned centre).
///
/// # Errors
/// [`Error::Pose`] when a locating pose is unreachable.
pub fn locate_sphere(
    world: &World,
    procedure: &Procedure,
    models: &ProbingModels,
    k: usize,
    streams: GroupStreams,
) -> Result<std::result::Result<Vec3, String>> {
    let stylus = &world.tool.styli[k];
    let axis = (stylus.ball_center - stylus.stem_from).normalize();
    let where_ = || format!("stylus `{}`, locating stage", stylus.name);
    let mut arm = HeldPose::at(procedure.ik_seed);
    start_sphere_group(world, procedure, k, 0, &mut arm).map_err(|f| Error::Pose {
        pose: where_(),
        message: f.to_string(),
    })?;
    let mut flange = Vec::with_capacity(procedure.touches_per_group);
    for target in procedure.group_targets(0, &axis) {
        let touch = touch_in_group(
            world,
            models,
            k,
            &target,
            procedure.standoff,
            &mut arm,
            &mut streams.touch(target.index),
        );
        match touch {
            Ok(t) => flange.push(t.recorded.translation),
            Err(TouchFault::Unreachable(m)) => {
                return Err(Error::Pose {
                    pose: where_(),
                    message: m,
                });
            }
            Err(_) => {}
        }
    }
    let rho = world.scene.sphere_radius + stylus.ball_radius;
    let planned = world.scene.planned_center();
    Ok(located_center(
        &flange,
        &procedure.orientations[0],
        &stylus.ball_center,
        rho,
    )
    .and_then(|l| check_shift(&l.center, &planned, DEFAULT_MAX_SHIFT).map(|_| l.center))
    .map_err(|e| format!("{}: locating refused: {e}", where_())))
}
