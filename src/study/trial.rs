//! One Monte Carlo trial: draw a true robot, calibrate it M times with every method
//! (common random numbers: the same robot and the same simulated touches for every
//! method), and optionally verify each calibration by measuring the sphere.

use crate::calibration::{PreparedInputs, calibrate_sharing, sphere_fit_algebraic::fit_algebraic};
use crate::math::Vec3;
use crate::probing::configuration::{HeldPose, start_sphere_group, touch_in_group};
use crate::probing::procedure::Procedure;
use crate::probing::simulate::{CalibrationKinds, simulate_calibration_replaying};
use crate::probing::streams::{CalibrationStreams, TrialStreams};
use crate::probing::touch::ProbingModels;
use crate::probing::touch_replay::TouchReplay;
use crate::scenario::Scenario;
use crate::world::World;

/// One calibration of one stylus by one method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationResult {
    /// The estimated TCP, metres.
    pub tcp: Vec3,
    /// Estimate − truth, metres; the truth is the effective TCP (the tool file's TCP with
    /// the part of the robot's error that no data can tell from a TCP absorbed).
    pub error: Vec3,
    /// Estimate − the tool file's TCP, metres.
    pub tool_file_error: Vec3,
    /// Whether the reported 95 % region covers the truth (the effective TCP).
    pub covered: bool,
    /// Whether the calibration states an uncertainty at all (`covered` is false when it
    /// states none, and such a result does not enter the coverage).
    pub uncertainty_stated: bool,
    /// The calibration's own sphere centre (reference point), base frame, metres.
    pub reference: Vec3,
    /// Whether the method estimated the stylus's radius (`Some(true)`) or held the
    /// nominal one (`Some(false)`); `None` for a method without the choice.
    pub radius_free: Option<bool>,
    /// The sphere touches of the stylus in the calibration's log (`None`: not counted,
    /// an identification study).
    pub touches: Option<usize>,
    /// Whether adaptive probing planned them ([`crate::adaptive`]).
    pub adaptive: bool,
}

/// What one trial gave for one method and stylus.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MethodStylusTrial {
    /// One entry per repeat: the result, or `None` when the calibration failed.
    pub repeats: Vec<Option<CalibrationResult>>,
    /// The paper's repeatability figure: the mean distance of the repeats from their mean
    /// (metres), when at least two succeeded.
    pub repeatability: Option<f64>,
    /// Verification of the first repeat: |mean measured centre − true centre| (metres).
    pub verification_center_error: Option<f64>,
    /// Verification: the mean distance of the K measured centres from their mean.
    pub verification_spread: Option<f64>,
    /// Verification: |mean measured centre − the calibration's own sphere centre|: what a
    /// cell that knows its sphere only through the robot can measure (the paper's
    /// Table 3 reference was measured by the same robot).
    pub verification_vs_calibration: Option<f64>,
    /// Verification: mean measured centre − true centre (metres).
    pub verification_offset: Option<Vec3>,
    /// Verification was asked for but a measurement gave no centre (a touch missed,
    /// collided or could not be reached).
    pub verification_failed: bool,
    /// Verification: the K measured centres (metres).
    pub verification_centers: Vec<Vec3>,
    /// Why the first failed repeat failed (the calibration's error), if one did.
    pub first_failure: Option<String>,
    /// Identification studies: measured − true distance of every held-out pair of
    /// spheres (metres), every repeat.
    pub length_errors: Vec<f64>,
    /// Identification studies: the tool-point error at every held-out touch after the
    /// rigid alignment (metres), every repeat.
    pub tool_point_errors: Vec<f64>,
    /// Whether each consistency test made rejected the model (one per repeat that has
    /// one).
    pub consistency_rejected: Vec<bool>,
    /// |The centre the stylus's pattern was planned about − the true centre| of every
    /// repeat (metres; 0 unless the sphere is placed or located).
    pub pattern_errors: Vec<f64>,
}

impl MethodStylusTrial {
    /// Records a verification's measured `centers` and their `spread` against the
    /// sphere's `true_center` and, when the verification measured the calibration
    /// sphere, the calibration's `own_center`.
    fn set_verification(
        &mut self,
        centers: Vec<Vec3>,
        spread: f64,
        true_center: Vec3,
        own_center: Option<Vec3>,
    ) {
        let mean = centers.iter().sum::<Vec3>() / centers.len() as f64;
        self.verification_centers = centers;
        let offset = mean - true_center;
        self.verification_offset = Some(offset);
        self.verification_center_error = Some(offset.norm());
        self.verification_vs_calibration = own_center.map(|c| (mean - c).norm());
        self.verification_spread = Some(spread);
    }

    /// The repeatability of the repeats that succeeded, when at least two did.
    pub(super) fn set_repeatability(&mut self) {
        let tcps: Vec<Vec3> = self.repeats.iter().flatten().map(|r| r.tcp).collect();
        if tcps.len() >= 2 {
            let mean = tcps.iter().sum::<Vec3>() / tcps.len() as f64;
            self.repeatability =
                Some(tcps.iter().map(|t| (t - mean).norm()).sum::<f64>() / tcps.len() as f64);
        }
    }
}

/// The outcome of one trial: `results[method][stylus]` in scenario order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrialOutcome {
    /// The trial's index.
    pub index: u64,
    /// Per method, per stylus.
    pub results: Vec<Vec<MethodStylusTrial>>,
    /// Touches that gave no pose (collision faults, misses).
    pub faults: u64,
    /// Why the trial could not run at all (an unreachable pose), if so.
    pub error: Option<String>,
}

/// The worlds a worker thread runs trials in: the calibration cell and, when the
/// verification happens at another station, the cell with the sphere there (the same
/// robot, tool and true kinematics).
pub struct TrialWorlds {
    /// The calibration cell: the sphere where the touches are made.
    pub main: World,
    /// The verification station, if it differs from the calibration sphere.
    pub station: Option<World>,
    /// An identification study's cells: the sphere at each station of the plan (the same
    /// robot, tool and true kinematics); empty otherwise.
    pub identification: Vec<World>,
    /// The touches' noise-free part (nominal across trials, the contact estimates
    /// within one).
    pub replay: TouchReplay,
}

impl TrialWorlds {
    /// The worlds of a scenario.
    ///
    /// # Errors
    /// When a world cannot be built.
    pub fn new(scenario: &Scenario) -> crate::Result<Self> {
        let main = World::new(
            scenario.robot.clone(),
            scenario.tool.clone(),
            scenario.scene,
        )?;
        let station = match scenario.study.verification_station {
            Some(center) => {
                let mut scene = scenario.scene;
                scene.sphere_center = center;
                Some(World::new(
                    scenario.robot.clone(),
                    scenario.tool.clone(),
                    scene,
                )?)
            }
            None => None,
        };
        let identification = match &scenario.identification {
            Some(plan) => plan
                .stations
                .iter()
                .map(|&center| {
                    let mut scene = scenario.scene;
                    scene.sphere_center = center;
                    World::new(scenario.robot.clone(), scenario.tool.clone(), scene)
                })
                .collect::<crate::Result<Vec<_>>>()?,
            None => Vec::new(),
        };
        Ok(TrialWorlds {
            main,
            station,
            identification,
            replay: TouchReplay::new(),
        })
    }
}

/// Everything a trial needs that does not change between trials.
pub struct TrialContext<'a> {
    /// The validated scenario the trials come from.
    pub scenario: &'a Scenario,
    /// The seed of the run: trial `i` draws from `TrialStreams::new(seed, i)`.
    pub seed: u64,
    /// The scenario's probing error models (recorded joints not solved: see
    /// [`ProbingModels::record_joints`]).
    pub models: ProbingModels,
    /// Which kinds of calibration data to simulate (sphere touches, pin alignments): only
    /// those some method of the study uses.
    pub kinds: CalibrationKinds,
    /// The verification procedure (its orientations are the verification orientations).
    pub verification: Procedure,
    /// Styli (indices into the tool) measured at their own orientations, with their
    /// verification procedure.
    pub stylus_verification: Vec<(usize, Procedure)>,
}

impl<'a> TrialContext<'a> {
    /// The context of a scenario run with `seed`.
    pub fn new(scenario: &'a Scenario, seed: u64) -> Self {
        let methods = &scenario.study.methods;
        let mut verification = scenario.procedure.clone();
        verification.orientations = scenario.study.verification_orientations.clone();
        verification.pole = scenario.study.verification_pole;
        let stylus_verification = scenario
            .study
            .stylus_verification_orientations
            .iter()
            .map(|(k, orientations)| {
                let mut p = verification.clone();
                p.orientations.clone_from(orientations);
                (*k, p)
            })
            .collect();
        let mut models = ProbingModels::from(scenario);
        // Identification needs the controller's record of the joints of every touch.
        models.record_joints = scenario.identification.is_some();
        TrialContext {
            scenario,
            seed,
            models,
            kinds: CalibrationKinds {
                sphere: methods.iter().any(|m| m.method().uses_sphere()),
                pin: methods.iter().any(|m| !m.method().uses_sphere()),
            },
            verification,
            stylus_verification,
        }
    }

    /// Runs trial `index` in `worlds` (whose true robot it replaces).
    pub fn run(&self, worlds: &mut TrialWorlds, index: u64) -> TrialOutcome {
        let s = self.scenario;
        let streams = TrialStreams::new(self.seed, index);
        let errors = s.kinematic_errors.draw(&mut streams.robot());
        worlds.main.robot.set_errors(errors);
        if let Some(station) = worlds.station.as_mut() {
            station.robot.set_errors(errors);
        }
        for world in &mut worlds.identification {
            world.robot.set_errors(errors);
        }
        if let Some(plan) = &s.identification {
            return super::identification_trial::run(self, plan, worlds, &streams, index);
        }
        let methods = &s.study.methods;
        let mut outcome = TrialOutcome {
            index,
            results: vec![vec![MethodStylusTrial::default(); s.styli.len()]; methods.len()],
            ..TrialOutcome::default()
        };
        // The true sphere, placed away from the planned one (three draws whatever σ).
        let placement = s.placement_offset(&mut streams.placement());
        let placed = match worlds.main.with_sphere_placed(placement) {
            Ok(w) => w,
            Err(e) => {
                outcome.error = Some(e.to_string());
                return outcome;
            }
        };
        let world = placed.as_ref().unwrap_or(&worlds.main);
        let verify_world = worlds.station.as_ref().unwrap_or(world);
        // The repeats move alike: their touches' noise-free part is computed once.
        let replay = &mut worlds.replay;
        replay.begin_trial();
        for repeat in 0..s.study.repeats {
            let sim = match simulate_calibration_replaying(
                world,
                &s.procedure,
                &self.models,
                &s.operator,
                &s.styli,
                self.kinds,
                &streams.calibration(repeat),
                Some(&mut *replay),
            ) {
                Ok(sim) => sim,
                Err(e) => {
                    outcome.error = Some(e.to_string());
                    return outcome;
                }
            };
            outcome.faults += sim.faults.len() as u64;
            // Per stylus: the truth (the effective TCP) and the sphere touches of this log.
            let truths: Vec<(Vec3, usize)> = s
                .styli
                .iter()
                .map(|&k| {
                    let stylus = &world.tool.styli[k];
                    let truth = world
                        .robot
                        .errors
                        .effective_tcp(&world.robot.nominal, &stylus.ball_center);
                    (truth, sphere_touches(&sim.log, &stylus.name))
                })
                .collect();
            // The methods that prepare the log alike share its group fits and pose design.
            let mut prepared = PreparedInputs::default();
            for (mi, m) in methods.iter().enumerate() {
                let calibration = calibrate_sharing(&sim.log, &m.options, &mut prepared);
                for (si, &k) in s.styli.iter().enumerate() {
                    let stylus = &world.tool.styli[k];
                    let (truth, touches) = truths[si];
                    let result = calibration
                        .as_ref()
                        .ok()
                        .and_then(|c| c.stylus(&stylus.name))
                        .map(|c| CalibrationResult {
                            tcp: c.tcp,
                            error: c.tcp - truth,
                            tool_file_error: c.tcp - stylus.ball_center,
                            covered: c.covers_95(&truth),
                            uncertainty_stated: true,
                            reference: c.reference_point,
                            radius_free: c.radius.map(|r| r.free),
                            touches: Some(touches),
                            adaptive: s.procedure.adaptive.is_some(),
                        });
                    let slot = &mut outcome.results[mi][si];
                    if result.is_none() && slot.first_failure.is_none() {
                        slot.first_failure = Some(match &calibration {
                            Err(e) => format!("repeat {}: {e}", repeat + 1),
                            Ok(_) => format!("repeat {}: no result for the stylus", repeat + 1),
                        });
                    }
                    slot.repeats.push(result);
                    if let Some((_, c)) =
                        sim.pattern_centers.iter().find(|(n, _)| *n == stylus.name)
                    {
                        slot.pattern_errors
                            .push((c - world.scene.sphere_center).norm());
                    }
                    if repeat == 0 && s.study.verification_measurements > 0 {
                        if let Some(r) = result {
                            let verified = self.verify(
                                verify_world,
                                k,
                                &r.tcp,
                                &streams.verification(&m.name, k),
                            );
                            slot.verification_failed = verified.is_none();
                            if let Some((centers, spread)) = verified {
                                // The calibration's own centre is at the calibration sphere.
                                let own = worlds.station.is_none().then_some(r.reference);
                                slot.set_verification(
                                    centers,
                                    spread,
                                    verify_world.scene.sphere_center,
                                    own,
                                );
                            }
                        }
                    }
                }
            }
        }
        for slot in outcome.results.iter_mut().flatten() {
            slot.set_repeatability();
        }
        outcome
    }

    /// Measures the sphere centre K times with stylus `k` using the calibrated TCP
    /// `tcp`: each measurement probes the verification pattern, turns the recorded flange
    /// poses into ball centres with `tcp`, and fits a sphere. Returns the measured centres
    /// and their mean distance from their mean; `None` if a measurement fails.
    fn verify(
        &self,
        world: &World,
        k: usize,
        tcp: &Vec3,
        streams: &CalibrationStreams,
    ) -> Option<(Vec<Vec3>, f64)> {
        let stylus = &world.tool.styli[k];
        let axis = (stylus.ball_center - stylus.stem_from).normalize();
        let n = self.scenario.study.verification_measurements;
        let procedure = self
            .stylus_verification
            .iter()
            .find(|(s, _)| *s == k)
            .map_or(&self.verification, |(_, p)| p);
        let groups = procedure.orientations.len();
        let mut centers = Vec::with_capacity(n);
        let mut arm = HeldPose::at(procedure.ik_seed);
        for j in 0..n {
            let group = j % groups;
            start_sphere_group(world, procedure, k, group, &mut arm).ok()?;
            let mut points = Vec::with_capacity(procedure.touches_per_group);
            let group_streams = streams.group(j, group);
            for target in procedure.group_targets(group, &axis) {
                let touch = touch_in_group(
                    world,
                    &self.models,
                    k,
                    &target,
                    procedure.standoff,
                    &mut arm,
                    &mut group_streams.touch(target.index),
                )
                .ok()?;
                points.push(touch.recorded.rotation * tcp + touch.recorded.translation);
            }
            centers.push(fit_algebraic(&points).ok()?.center);
        }
        let mean = centers.iter().sum::<Vec3>() / n as f64;
        let spread = centers.iter().map(|c| (c - mean).norm()).sum::<f64>() / n as f64;
        Some((centers, spread))
    }
}

/// The sphere touches of stylus `name` in `log`.
fn sphere_touches(log: &crate::touchlog::TouchLog, name: &str) -> usize {
    let Some(k) = log.styli.iter().position(|s| s.name == name) else {
        return 0;
    };
    log.groups
        .iter()
        .filter(|g| g.stylus == k && g.kind == crate::touchlog::TouchKind::Sphere)
        .map(crate::touchlog::Group::len)
        .sum()
}
