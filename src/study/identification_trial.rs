//! One trial of a kinematic identification study (`[identification]`): the true robot of
//! the trial touches the sphere at every station of the plan with the real simulator
//! (contact physics, pretravel, controller timing, repeatability, compliance and lost
//! motion as the scenario sets them), the controller's recorded joints of the
//! calibration stations identify the robot, and every model — the identified one with
//! its TCP, the identification's TCP with the nominal kinematics, and each TCP-only
//! baseline method on the first calibration station's touches — is validated at the
//! held-out stations.
//!
//! The TCP truth is the effective TCP ([`crate::robot::KinematicErrors::effective_tcp`]),
//! for the identified model too: the identification holds what no sphere touch can tell
//! from the TCP (joint 6's origin shift along and turn about its own axis) at nominal,
//! so its TCP absorbs exactly that part, as a TCP-only calibration's does.

use super::trial::{CalibrationResult, MethodStylusTrial, TrialContext, TrialOutcome, TrialWorlds};
use crate::calibration::consistency::REJECT_P;
use crate::calibration::sphere_fit_geometric::fit_geometric;
use crate::calibration::{PreparedInputs, calibrate_sharing};
use crate::identification::{
    Identification, KnownDistance, MIN_TOUCHES_PER_GROUP, Observation, ObservedGroup, Problem,
    identify,
};
use crate::math::{Mat3, Vec3};
use crate::probing::simulate::{CalibrationKinds, SimulatedCalibration, simulate_calibration};
use crate::probing::streams::TrialStreams;
use crate::probing::touch::ProbingModels;
use crate::robot::{Chain, Joints, Robot};
use crate::scenario::{IdentificationPlan, Scenario};
use crate::world::World;
use rand_distr::{Distribution, StandardNormal};

/// One model to validate for one stylus: its chain, its TCP and what it says of itself.
struct ModelTcp {
    chain: Chain,
    tcp: Vec3,
    /// Whether the stated 95 % region covers the truth; `None` when it states none.
    covered: Option<bool>,
    /// Whether the model's consistency test rejected it, when it made one.
    rejected: Option<bool>,
    reference: Vec3,
}

/// The touches of one station, per stylus of the scenario: (recorded joints, group) of
/// every touch in the log (touches that faulted are not there).
fn station_touches(sim: &SimulatedCalibration, styli: &[String]) -> Vec<Vec<(Joints, usize)>> {
    let log = &sim.log;
    let mut out = vec![Vec::new(); styli.len()];
    let Some(joints) = log.joints.as_ref() else {
        return out;
    };
    for (g, group) in log.groups.iter().enumerate() {
        let name = &log.styli[group.stylus].name;
        if let Some(k) = styli.iter().position(|s| s == name) {
            for q in &joints[group.start..group.end] {
                out[k].push((Joints::from(*q), g));
            }
        }
    }
    out
}

/// The identification problem of the plan's calibration stations; the known distances
/// carry a certificate error drawn from the trial's streams (one draw each, whatever its
/// σ).
fn problem(
    s: &Scenario,
    plan: &IdentificationPlan,
    sims: &[Option<SimulatedCalibration>],
    streams: &TrialStreams,
    repeat: usize,
) -> Problem {
    let tool = &s.tool;
    let styli: Vec<String> = s
        .styli
        .iter()
        .map(|&k| tool.styli[k].name.clone())
        .collect();
    let mut p = Problem {
        styli: styli.clone(),
        stations: plan
            .calibration
            .iter()
            .map(|c| (c + 1).to_string())
            .collect(),
        radius: plan.radius,
        ..Problem::default()
    };
    p.nominal_rho = s
        .styli
        .iter()
        .map(|&k| {
            vec![Some(s.scene.sphere_radius + tool.styli[k].ball_radius); plan.calibration.len()]
        })
        .collect();
    for (ci, &station) in plan.calibration.iter().enumerate() {
        let Some(sim) = &sims[station] else {
            continue;
        };
        let log = &sim.log;
        let touches = station_touches(sim, &styli);
        for (k, per_stylus) in touches.iter().enumerate() {
            for g in 0..log.groups.len() {
                let group: Vec<&Joints> = per_stylus
                    .iter()
                    .filter(|(_, gg)| *gg == g)
                    .map(|(q, _)| q)
                    .collect();
                if group.len() < MIN_TOUCHES_PER_GROUP {
                    continue;
                }
                let gi = p.groups.len();
                p.groups.push(ObservedGroup {
                    stylus: k,
                    station: ci,
                    label: format!("{}-{}", station + 1, log.groups[g].label),
                });
                for q in group {
                    p.observations.push(Observation {
                        joints: *q,
                        stylus: k,
                        station: ci,
                        group: gi,
                        line: 0,
                    });
                }
            }
        }
    }
    for (pair, &(a, b)) in plan.known_distances.iter().enumerate() {
        let z: f64 = StandardNormal.sample(&mut streams.known_distance(repeat, pair));
        let index = |x| plan.calibration.iter().position(|&c| c == x).unwrap_or(0);
        p.distances.push(KnownDistance {
            a: index(a),
            b: index(b),
            distance: (plan.stations[a] - plan.stations[b]).norm() + z * plan.known_distance_std,
            std: plan.known_distance_std,
        });
    }
    p
}

/// Whether `truth` lies in the 95 % region of an estimate `estimate` with covariance
/// `covariance` from `dof` residual degrees of freedom.
fn covers_95(estimate: &Vec3, covariance: &Mat3, dof: usize, truth: &Vec3) -> bool {
    let d = truth - estimate;
    covariance.cholesky().is_some_and(|ch| {
        d.dot(&ch.solve(&d)) <= crate::stats::coverage_radius_squared(0.95, 3, dof)
    })
}

/// The distances between `a` (mapped by the rigid motion that best aligns it with `b`,
/// Kabsch) and `b`, point by point.
pub fn rigid_residuals(a: &[Vec3], b: &[Vec3]) -> Vec<f64> {
    let n = a.len() as f64;
    let ca: Vec3 = a.iter().sum::<Vec3>() / n;
    let cb: Vec3 = b.iter().sum::<Vec3>() / n;
    let mut h = Mat3::zeros();
    for (x, y) in a.iter().zip(b) {
        h += (x - ca) * (y - cb).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return vec![f64::NAN; a.len()];
    };
    let mut d = Mat3::identity();
    if (vt.transpose() * u.transpose()).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let r = vt.transpose() * d * u.transpose();
    a.iter()
        .zip(b)
        .map(|(x, y)| (r * (x - ca) + cb - y).norm())
        .collect()
}

/// Validates one model of stylus `k` (scenario order) at the held-out stations:
/// the length error of every pair of held-out spheres (each centre a free-radius sphere
/// fit of the touches through the model) and the tool-point error at every held-out
/// touch after the rigid alignment against the true arm.
fn held_out_errors(
    robot: &Robot,
    plan: &IdentificationPlan,
    held: &[Vec<Vec<(Joints, usize)>>],
    model: &ModelTcp,
    k: usize,
    true_tcp: &Vec3,
) -> (Vec<f64>, Vec<f64>) {
    let point = |q: &Joints| model.chain.forward(q).transform_point(&model.tcp);
    let centres: Vec<Option<Vec3>> = held
        .iter()
        .map(|touches| {
            let points: Vec<Vec3> = touches[k].iter().map(|(q, _)| point(q)).collect();
            fit_geometric(&points).ok().map(|f| f.sphere.center)
        })
        .collect();
    let mut lengths = Vec::new();
    for a in 0..centres.len() {
        for b in a + 1..centres.len() {
            if let (Some(ca), Some(cb)) = (centres[a], centres[b]) {
                let truth =
                    (plan.stations[plan.held_out[a]] - plan.stations[plan.held_out[b]]).norm();
                lengths.push((ca - cb).norm() - truth);
            }
        }
    }
    let joints: Vec<&Joints> = held
        .iter()
        .flat_map(|t| t[k].iter().map(|(q, _)| q))
        .collect();
    let modelled: Vec<Vec3> = joints.iter().map(|q| point(q)).collect();
    let truth: Vec<Vec3> = joints
        .iter()
        .map(|q| robot.true_flange(q).transform_point(true_tcp))
        .collect();
    let points = if joints.len() >= 3 {
        rigid_residuals(&modelled, &truth)
    } else {
        Vec::new()
    };
    (lengths, points)
}

/// Runs identification trial `index` in `worlds` (whose robots carry the trial's true
/// kinematic errors): every repeat simulates the plan, identifies and validates.
pub(super) fn run(
    ctx: &TrialContext<'_>,
    plan: &IdentificationPlan,
    worlds: &TrialWorlds,
    streams: &TrialStreams,
    index: u64,
) -> TrialOutcome {
    let s = ctx.scenario;
    let names = s.result_names();
    let mut outcome = TrialOutcome {
        index,
        results: vec![vec![MethodStylusTrial::default(); s.styli.len()]; names.len()],
        ..TrialOutcome::default()
    };
    let styli: Vec<String> = s
        .styli
        .iter()
        .map(|&k| s.tool.styli[k].name.clone())
        .collect();
    let kinds = CalibrationKinds {
        sphere: true,
        pin: false,
    };
    for repeat in 0..s.study.repeats {
        let mut sims: Vec<Option<SimulatedCalibration>> = Vec::with_capacity(plan.stations.len());
        for (station, world) in worlds.identification.iter().enumerate() {
            if !plan.calibration.contains(&station) && !plan.held_out.contains(&station) {
                sims.push(None);
                continue;
            }
            match simulate_calibration(
                world,
                &plan.procedures[station],
                &ctx.models,
                &s.operator,
                &s.styli,
                kinds,
                &streams.identification_station(repeat, station),
            ) {
                Ok(sim) => {
                    outcome.faults += sim.faults.len() as u64;
                    sims.push(Some(sim));
                }
                Err(e) => {
                    outcome.error = Some(format!("station {}: {e}", station + 1));
                    return outcome;
                }
            }
        }
        let problem = problem(s, plan, &sims, streams, repeat);
        let robot = &worlds.identification[0].robot;
        let identification = identify(&robot.nominal, &robot.model.joint_names, &problem);
        let held: Vec<Vec<Vec<(Joints, usize)>>> = plan
            .held_out
            .iter()
            .filter_map(|&h| sims[h].as_ref())
            .map(|sim| station_touches(sim, &styli))
            .collect();
        let Some(first) = sims[plan.calibration[0]].as_ref().map(|sim| &sim.log) else {
            continue;
        };
        let mut prepared = PreparedInputs::default();
        let baselines: Vec<_> = s
            .study
            .methods
            .iter()
            .map(|m| calibrate_sharing(first, &m.options, &mut prepared))
            .collect();
        for (si, &k) in s.styli.iter().enumerate() {
            let stylus = &s.tool.styli[k];
            let truth = robot
                .errors
                .effective_tcp(&robot.nominal, &stylus.ball_center);
            let mut models: Vec<Result<ModelTcp, String>> = Vec::with_capacity(names.len());
            match &identification {
                Ok(id) => {
                    let (identified, nominal) = identified_models(id, robot, si, &truth);
                    models.push(Ok(identified));
                    models.push(Ok(nominal));
                }
                Err(e) => {
                    models.push(Err(format!("repeat {}: {e}", repeat + 1)));
                    models.push(Err(format!("repeat {}: {e}", repeat + 1)));
                }
            }
            for (c, m) in baselines.iter().zip(&s.study.methods) {
                models.push(match c {
                    Ok(c) => c
                        .stylus(&stylus.name)
                        .map(|c| ModelTcp {
                            chain: robot.nominal,
                            tcp: c.tcp,
                            covered: Some(c.covers_95(&truth)),
                            rejected: c.consistency.map(|t| t.p_value < REJECT_P),
                            reference: c.reference_point,
                        })
                        .ok_or_else(|| format!("repeat {}: no result for the stylus", repeat + 1)),
                    Err(e) => Err(format!("repeat {}: `{}`: {e}", repeat + 1, m.name)),
                });
            }
            for (mi, model) in models.into_iter().enumerate() {
                let slot = &mut outcome.results[mi][si];
                match model {
                    Ok(model) => {
                        let (lengths, points) =
                            held_out_errors(robot, plan, &held, &model, si, &stylus.ball_center);
                        slot.length_errors.extend(lengths);
                        slot.tool_point_errors.extend(points);
                        slot.consistency_rejected.extend(model.rejected);
                        slot.repeats.push(Some(CalibrationResult {
                            tcp: model.tcp,
                            error: model.tcp - truth,
                            tool_file_error: model.tcp - stylus.ball_center,
                            covered: model.covered.unwrap_or(false),
                            uncertainty_stated: model.covered.is_some(),
                            reference: model.reference,
                            // The models' radii follow the plan's `radius`, not auto.
                            radius_free: None,
                            touches: None,
                            adaptive: false,
                        }));
                    }
                    Err(e) => {
                        if slot.first_failure.is_none() {
                            slot.first_failure = Some(e);
                        }
                        slot.repeats.push(None);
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

/// The identified model with its TCP of stylus `si`, and the identification's TCP with
/// the nominal kinematics (which states no uncertainty).
fn identified_models(
    id: &Identification,
    robot: &Robot,
    si: usize,
    truth: &Vec3,
) -> (ModelTcp, ModelTcp) {
    let rejected = id.consistency.map(|c| c.p_value < REJECT_P);
    let reference = id.centres.first().copied().unwrap_or_default();
    let identified = ModelTcp {
        chain: id.errors.apply(&robot.nominal),
        tcp: id.tcp[si],
        covered: id.tcp_covariance[si].map(|c| covers_95(&id.tcp[si], &c, id.dof, truth)),
        rejected,
        reference,
    };
    let nominal = ModelTcp {
        chain: robot.nominal,
        tcp: id.nominal_model_tcp[si],
        covered: None,
        rejected: None,
        reference,
    };
    (identified, nominal)
}

/// The identification of the plan of `scenario` on its nominal robot from noiseless
/// simulated touches (no kinematic errors, no probing errors; compliance as the scenario
/// sets it): what the design determines before anything is probed — the condition
/// number of the scaled identification Jacobian, the weakest parameters, what is held
/// (`tcpcal check`).
///
/// # Errors
/// When the scenario has no `[identification]`, a world cannot be built, a station's
/// touches cannot be made ([`crate::Error::Pose`]), or the identification fails.
pub fn design_identification(scenario: &Scenario) -> crate::Result<Identification> {
    let Some(plan) = &scenario.identification else {
        return Err(crate::Error::degenerate_data(
            "the scenario has no [identification] plan",
        ));
    };
    let models = ProbingModels {
        record_joints: true,
        ..ProbingModels::default()
    };
    let streams = TrialStreams::new(scenario.seed, 0);
    let mut sims: Vec<Option<SimulatedCalibration>> = vec![None; plan.stations.len()];
    let mut robot = None;
    for &station in &plan.calibration {
        let mut scene = scenario.scene;
        scene.sphere_center = plan.stations[station];
        let world = World::new(scenario.robot.clone(), scenario.tool.clone(), scene)?;
        let sim = simulate_calibration(
            &world,
            &plan.procedures[station],
            &models,
            &scenario.operator,
            &scenario.styli,
            CalibrationKinds {
                sphere: true,
                pin: false,
            },
            &streams.identification_station(0, station),
        )
        .map_err(|e| match e {
            crate::Error::Pose { pose, message } => crate::Error::Pose {
                pose: format!("identification station {}, {pose}", station + 1),
                message,
            },
            other => other,
        })?;
        sims[station] = Some(sim);
        robot.get_or_insert(world.robot);
    }
    let robot = robot.unwrap_or_else(|| scenario.robot.clone());
    let problem = problem(scenario, plan, &sims, &streams, 0);
    identify(&robot.nominal, &robot.model.joint_names, &problem)
}
