//! Kinematic identification from sphere touches: the robot's own kinematic errors,
//! every stylus's TCP and every station's sphere centre from touches recorded as joint
//! angles (`tcpcal identify`).
//!
//! Each touch says `|FK(q; θ)·t_k − c_s| = ρ_{k,s}`: the ball centre of stylus `k`, on the
//! robot with kinematic errors `θ` ([`crate::robot::error_model`]'s 42 parameters), lies on
//! station `s`'s sphere. Not every parameter is identifiable from such data (the base
//! frame goes into the station centres, part of the last link into the TCP, parallel axes
//! share their translations, a zero offset duplicates the origin rotation about the same
//! axis): [`identifiability`] finds the parameters to hold from the scaled Jacobian itself
//! and names what each one cannot be told from. The overall scale needs a known length:
//! without a known distance between stations a free radius absorbs it, and the longest
//! nominal link length is held to fix it (reported as unidentified); with nominal radii
//! it comes from the radii, which every overtravel biases (a warning says so).
//!
//! The estimate is least squares (Levenberg–Marquardt, [`solve`]); its covariance is the
//! residual variance times `(JᵀJ)⁻¹`, so misfit the model cannot represent (compliance,
//! backlash, sphere form error) widens it; the consistency test compares the pooled
//! residual with the scatter of each group about its own sphere, and a warning says when
//! the data disagree with the model.

pub mod from_log;
pub mod identifiability;
pub mod layout;
pub mod parameters;
pub mod problem;
pub mod residuals;
pub mod result;
pub mod solve;
pub mod start;
pub mod synthetic;
pub mod tool_point;

pub use problem::{KnownDistance, Observation, ObservedGroup, Problem, RadiusMode};
pub use result::{Identification, ParameterEstimate, ScaleStatus};

use crate::calibration::consistency::{Consistency, REJECT_P, ROUNDING_FLOOR_M};
use crate::calibration::sphere_fit_geometric::fit_known_radius;
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use crate::robot::{Chain, JOINT_COUNT};
use layout::Layout;
use nalgebra::{DMatrix, DVector};
use parameters::{KINEMATIC_COUNT, KinematicParameter, preference_order};
use residuals::ResidualModel;

/// The touch noise assumed before the data give one, metres (weights the known distances
/// in the first pass only; ASSUMED 5 µm).
const PRIOR_TOUCH_STD_M: f64 = 5e-6;

/// The largest weight of a known-distance row against a touch row: a distance known to
/// better than a thousandth of the touch noise is as good as exact, and a larger weight
/// would only drown the touches' information in the column scaling.
const MAX_DISTANCE_WEIGHT: f64 = 1e3;

/// Fewest touches a group needs (its own sphere fit for the start values and the
/// consistency test).
pub const MIN_TOUCHES_PER_GROUP: usize = 4;

/// Identifies the kinematic errors of the robot whose nominal chain is `nominal` (joint
/// names `joint_names`, for the report) from `problem`.
///
/// # Errors
/// [`Error::Degenerate`] when the touches cannot determine a TCP, a centre or a radius
/// (too few touches or orientations on a station, a radius needed but unknown), or the
/// least-squares problem is singular.
pub fn identify(
    nominal: &Chain,
    joint_names: &[String; JOINT_COUNT],
    problem: &Problem,
) -> Result<Identification> {
    check(problem)?;
    let pairs = problem.rho_pairs();
    let free = problem.radius == RadiusMode::Free;
    let layout = Layout::new(
        problem.styli.len(),
        problem.stations.len(),
        if free { pairs.len() } else { 0 },
    );
    let mut rho_of_touch = Vec::with_capacity(problem.observations.len());
    for o in &problem.observations {
        let p = pairs
            .iter()
            .position(|&x| x == (o.stylus, o.station))
            .expect("every touch's pair is listed");
        rho_of_touch.push(if free {
            Ok(p)
        } else {
            Err(problem.nominal_rho[o.stylus][o.station].ok_or_else(|| {
                Error::degenerate(
                    problem.styli[o.stylus].clone(),
                    format!(
                        "--radius nominal needs the sphere radius of station `{}` and the \
                         stylus's ball radius (`# sphere_radius_mm=`, `# ball_radius_mm.{}=`)",
                        problem.stations[o.station], problem.styli[o.stylus]
                    ),
                )
            })?)
        });
    }
    let mut model = ResidualModel {
        nominal,
        problem,
        layout: &layout,
        rho_of_touch,
        distance_weight: problem
            .distances
            .iter()
            .map(|d| (PRIOR_TOUCH_STD_M / d.std).min(MAX_DISTANCE_WEIGHT))
            .collect(),
    };

    // Start: nominal kinematics, stacked TCPs and centres, then those polished alone.
    let (tcps, centres) = start::start_values(nominal, problem)?;
    let mut u = DVector::zeros(layout.full());
    for (k, t) in tcps.iter().enumerate() {
        u.fixed_rows_mut::<3>(layout.tcp(k)).copy_from(t);
    }
    for (s, c) in centres.iter().enumerate() {
        u.fixed_rows_mut::<3>(layout.centre(s)).copy_from(c);
    }
    if free {
        let points = model.points(&u);
        for (p, &(k, s)) in pairs.iter().enumerate() {
            let (sum, n) = problem
                .observations
                .iter()
                .zip(&points)
                .filter(|(o, _)| (o.stylus, o.station) == (k, s))
                .fold((0.0, 0usize), |(a, n), (_, x)| {
                    (a + (x - centres[s]).norm(), n + 1)
                });
            u[layout.rho(p)] = sum / n as f64;
        }
    }
    let nuisance = layout.reduction(&[]);
    let polished = solve::minimise(&model, &nuisance, u.clone(), solve::START_TOLERANCE)
        .ok_or_else(|| {
            Error::degenerate_data(
                "with the nominal kinematics the touches do not determine every TCP, centre and \
             radius (singular normal matrix)",
            )
        })?;
    let nominal_model_tcp: Vec<Vec3> = (0..layout.styli)
        .map(|k| ResidualModel::vec3(&polished.u, layout.tcp(k)))
        .collect();
    let nominal_model_rms = rms(&polished.residuals.as_slice()[..problem.observations.len()]);
    u = polished.u;

    // Which kinematic parameters the design determines.
    let mut full_jt = DMatrix::zeros(0, 0);
    model.evaluate(&u, Some(&mut full_jt));
    let full_j = full_jt.transpose();
    // Without a known distance a free radius leaves the overall scale unidentified: it is
    // held by holding the longest nominal link component (a definite length, whatever the
    // state; a length the QR would pick could be one that only equivalences make carry the
    // scale).
    let scale_length = (free && problem.distances.is_empty()).then(|| longest_length(nominal));
    let candidates: Vec<usize> = layout
        .candidates()
        .into_iter()
        .filter(|&j| Some(j) != scale_length)
        .collect();
    let forced = layout.forced();
    let analysed = DMatrix::from_fn(full_j.nrows(), forced + candidates.len(), |r, c| {
        if c < forced {
            full_j[(r, c)]
        } else {
            full_j[(r, layout.kinematic(candidates[c - forced]))]
        }
    });
    let preference: Vec<usize> = preference_order()
        .into_iter()
        .filter_map(|j| candidates.iter().position(|&c| c == j))
        .collect();
    let analysis = identifiability::analyse(&analysed, forced, &preference).map_err(|d| {
        Error::degenerate_data(format!(
            "the touches do not determine {}: it is a combination of the other TCPs, centres \
             and radii (too few orientations or stations)",
            column_label(&layout, problem, &pairs, joint_names, &candidates, d.column)
        ))
    })?;
    let mut kept: Vec<usize> = analysis.kept.iter().map(|&c| candidates[c]).collect();
    kept.sort_unstable();
    let reduction = layout.reduction(&kept);

    // The estimate; with known distances, once more with the distances weighted by the
    // touch noise the first pass found.
    let mut solved = solve::minimise(&model, &reduction, u.clone(), solve::FINAL_TOLERANCE)
        .ok_or_else(|| Error::degenerate_data("the identification's normal matrix is singular"))?;
    let touches = problem.observations.len();
    let dof = model.rows().saturating_sub(reduction.len());
    if !problem.distances.is_empty() {
        let touch_ss: f64 = solved.residuals.as_slice()[..touches]
            .iter()
            .map(|r| r * r)
            .sum();
        let sigma = (touch_ss / dof.max(1) as f64).sqrt().max(ROUNDING_FLOOR_M);
        model.distance_weight = problem
            .distances
            .iter()
            .map(|d| (sigma / d.std).min(MAX_DISTANCE_WEIGHT))
            .collect();
        solved = solve::minimise(&model, &reduction, solved.u, solve::FINAL_TOLERANCE).ok_or_else(
            || Error::degenerate_data("the identification's normal matrix is singular"),
        )?;
    }

    // Uncertainty: residual variance × (JᵀJ)⁻¹, mapped to the full vector.
    let cost = solved.residuals.norm_squared();
    let variance = if dof > 0 {
        Some(cost / dof as f64)
    } else {
        None
    };
    let inverse = solve::normal_inverse(&solved.jacobian)
        .ok_or_else(|| Error::degenerate_data("the identification's normal matrix is singular"))?;
    let covariance = variance.map(|v| {
        let mut c = DMatrix::zeros(layout.full(), layout.full());
        for (a, &fa) in reduction.iter().enumerate() {
            for (b, &fb) in reduction.iter().enumerate() {
                c[(fa, fb)] = inverse[(a, b)] * v;
            }
        }
        c
    });
    let block = |at: usize| -> Option<Mat3> {
        covariance
            .as_ref()
            .map(|c| Mat3::from_fn(|a, b| c[(at + a, at + b)]))
    };

    let u = solved.u;
    let errors = model.errors(&u);
    let mut warnings = Vec::new();
    if !solved.converged {
        warnings.push(format!(
            "the least-squares iteration stopped after {} iterations without converging",
            solved.iterations
        ));
    }
    let consistency = consistency_test(&model, &u, &solved.residuals, reduction.len());
    if let Some(c) = consistency.filter(|c| c.p_value < REJECT_P) {
        warnings.push(format!(
            "the touches disagree with the kinematic model (F = {:.2}, p {}): the residual \
             scatter is {:.1}× the scatter of each group about its own sphere. Causes: joint \
             compliance or backlash, a sphere that moved, a wrong joint log; the stated \
             uncertainty includes the misfit as if it were random",
            c.statistic,
            c.p_value_text(),
            c.birge_ratio
        ));
    }
    if analysis.condition_number > 1e4 {
        warnings.push(format!(
            "the design is weak: the scaled identification Jacobian has condition number \
             {:.3e} (keep it below ≈ 100 where possible): add configurations or stations",
            analysis.condition_number
        ));
    }
    let scale = if !problem.distances.is_empty() {
        ScaleStatus::Identified
    } else if free {
        ScaleStatus::HeldNominal
    } else {
        ScaleStatus::FromNominalRadius
    };
    match scale {
        ScaleStatus::HeldNominal => warnings.push(
            "no known distance between stations: the overall scale is unidentified (a free \
             radius absorbs it) and held at nominal with one link length; lengths measured \
             with this model carry the nominal model's scale error, which nothing here \
             bounds, so the TCPs' and the sphere centres' uncertainties are unknown (in \
             simulation a 95 % region without the scale covered the TCP about half the \
             time). Add `# station_distance_mm.A.B=` to identify it"
                .into(),
        ),
        ScaleStatus::FromNominalRadius => warnings.push(
            "no known distance between stations: the overall scale comes from the nominal \
             radius, which every overtravel biases (≈ 0.1 % for 18 µm on a 15.5 mm radius); \
             add `# station_distance_mm.A.B=` for a scale you can trust"
                .into(),
        ),
        ScaleStatus::Identified => {}
    }
    let mut unidentifiable = Vec::new();
    if let Some(j) = scale_length {
        unidentifiable.push(format!(
            "overall scale: unidentified without a known distance between stations (a free \
             radius absorbs it); `{}`, the longest nominal link length, is held at nominal to \
             fix it",
            KinematicParameter::at(j).name(joint_names)
        ));
    }
    for held in &analysis.held {
        let name = KinematicParameter::at(candidates[held.candidate]).name(joint_names);
        let mut labels: Vec<String> = Vec::new();
        for &(column, _) in &held.explained_by {
            let l = column_label(&layout, problem, &pairs, joint_names, &candidates, column);
            if !labels.contains(&l) {
                labels.push(l);
            }
        }
        unidentifiable.push(if labels.is_empty() {
            format!("`{name}` held at nominal: it moves no touch")
        } else {
            format!(
                "`{name}` held at nominal: the data cannot tell it from {}",
                labels.join(", ")
            )
        });
    }

    let std_of = |f: usize| covariance.as_ref().map(|c| c[(f, f)].max(0.0).sqrt());
    let values = parameters::to_vector(&errors);
    let parameters = (0..KINEMATIC_COUNT)
        .map(|j| {
            let p = KinematicParameter::at(j);
            let estimated = kept.contains(&j);
            ParameterEstimate {
                index: j,
                name: p.name(joint_names),
                unit: p.unit(),
                value: values[j],
                std: if estimated {
                    std_of(layout.kinematic(j))
                } else {
                    None
                },
                held: !estimated,
            }
        })
        .collect();
    let weakest = {
        let mut w: Vec<(String, f64)> = analysis
            .kept
            .iter()
            .zip(&analysis.entry_norm)
            .map(|(&c, &n)| (KinematicParameter::at(candidates[c]).name(joint_names), n))
            .collect();
        w.sort_by(|a, b| a.1.total_cmp(&b.1));
        w.truncate(3);
        w
    };
    Ok(Identification {
        errors,
        parameters,
        tcp: (0..layout.styli)
            .map(|k| ResidualModel::vec3(&u, layout.tcp(k)))
            .collect(),
        // An unidentified scale (held at nominal) is in neither: unknown then.
        tcp_covariance: (0..layout.styli)
            .map(|k| block(layout.tcp(k)).filter(|_| scale != ScaleStatus::HeldNominal))
            .collect(),
        nominal_model_tcp,
        nominal_model_rms,
        centres: (0..layout.stations)
            .map(|s| ResidualModel::vec3(&u, layout.centre(s)))
            .collect(),
        centre_covariance: (0..layout.stations)
            .map(|s| block(layout.centre(s)).filter(|_| scale != ScaleStatus::HeldNominal))
            .collect(),
        rho: pairs
            .iter()
            .enumerate()
            .map(|(p, &(k, s))| {
                if free {
                    (k, s, u[layout.rho(p)], std_of(layout.rho(p)))
                } else {
                    (k, s, problem.nominal_rho[k][s].unwrap_or(f64::NAN), None)
                }
            })
            .collect(),
        radius: problem.radius,
        scale,
        unidentifiable,
        condition_number: analysis.condition_number,
        weakest,
        residuals: solved.residuals.as_slice()[..touches].to_vec(),
        rms_residual: rms(&solved.residuals.as_slice()[..touches]),
        dof,
        consistency,
        warnings,
        iterations: solved.iterations,
    })
}

/// The translation parameter with the largest nominal length (ties: the first).
fn longest_length(nominal: &Chain) -> usize {
    let mut best = (0usize, -1.0f64);
    for j in 0..KINEMATIC_COUNT {
        let p = KinematicParameter::at(j);
        if let parameters::ParameterKind::OriginTranslation(k) = p.kind {
            let length = nominal.origins[p.joint].translation[k].abs();
            if length > best.1 {
                best = (j, length);
            }
        }
    }
    best.0
}

fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        0.0
    } else {
        (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
    }
}

/// Bad problems: no touches, a group with too few touches.
fn check(problem: &Problem) -> Result<()> {
    if problem.observations.is_empty() {
        return Err(Error::degenerate_data("the log has no sphere touches"));
    }
    for (group, rows) in problem.groups.iter().zip(problem.group_rows()) {
        let n = rows.len();
        if n < MIN_TOUCHES_PER_GROUP {
            return Err(Error::degenerate(
                problem.styli[group.stylus].clone(),
                format!(
                    "group `{}` on station `{}` has {n} touches; identification needs at least \
                     {MIN_TOUCHES_PER_GROUP} per group",
                    group.label, problem.stations[group.station]
                ),
            ));
        }
    }
    Ok(())
}

/// What column `column` of the analysed Jacobian stands for, for people.
fn column_label(
    layout: &Layout,
    problem: &Problem,
    pairs: &[(usize, usize)],
    joint_names: &[String; JOINT_COUNT],
    candidates: &[usize],
    column: usize,
) -> String {
    let centres = layout.centre(0);
    let rho = layout.rho(0);
    if column < centres {
        format!("the TCP of stylus `{}`", problem.styli[column / 3])
    } else if column < rho {
        format!(
            "the centre of station `{}`",
            problem.stations[(column - centres) / 3]
        )
    } else if column < layout.forced() {
        let (k, s) = pairs[column - rho];
        format!(
            "the radius of stylus `{}` on station `{}`",
            problem.styli[k], problem.stations[s]
        )
    } else {
        format!(
            "`{}`",
            KinematicParameter::at(candidates[column - layout.forced()]).name(joint_names)
        )
    }
}

/// The nested-model F test: the identification's pooled residual against every group's
/// scatter about its own sphere (centre free, the identified `ρ`), through the identified
/// model's touch points.
fn consistency_test(
    model: &ResidualModel<'_>,
    u: &DVector<f64>,
    residuals: &DVector<f64>,
    unknowns: usize,
) -> Option<Consistency> {
    let problem = model.problem;
    let points = model.points(u);
    let mut within = 0.0;
    let mut within_dof = 0usize;
    for rows in problem.group_rows() {
        let pts: Vec<Vec3> = rows.iter().map(|&i| points[i]).collect();
        let rho = model.rho(u, rows[0]);
        let fit = fit_known_radius(&pts, rho).ok()?;
        within += fit.sphere.residuals(&pts).map(|r| r * r).sum::<f64>();
        within_dof += rows.len() - 3;
    }
    let total = residuals.norm_squared();
    let total_dof = model.rows().checked_sub(unknowns)?;
    let misfit_dof = total_dof.checked_sub(within_dof)?;
    Consistency::f_test(total - within, misfit_dof, within, within_dof)
}
