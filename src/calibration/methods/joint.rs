//! `joint`: one nonlinear least-squares problem over every raw touch of every stylus,
//! residual `|R_j·t_k + p_j − c_s| − ρ_k`, one sphere centre `c_s` per station shared by
//! every stylus; `ρ_k` = sphere + ball radius held or estimated as
//! [`RadiusMode`] says (the default [`RadiusMode::Auto`]: estimated when the free fit
//! determines it ([`crate::calibration::AUTO_MAX_RHO_TCP_CORRELATION`]), else held with a warning; always estimated
//! when a radius is unknown), one per stylus, with the stations' stated radius
//! differences. It starts from the stacked solution of each stylus on the driver's
//! algebraic sphere fits.

use crate::calibration::result::{GroupReport, StylusCalibration, TouchResidual, rms};
use crate::calibration::result::StationPoint;
use crate::calibration::tcp_joint::{
    JointFailure, JointSolution, JointSolver, JointState, JointTouch, push_sphere_touches,
};
use crate::calibration::consistency::{BetweenGroupMisfit, Consistency, between_group_misfit};
use crate::calibration::two_step::{degenerate_design, within_group_scatter};
use crate::calibration::warnings::Warnings;
use crate::calibration::joint_radius::{derive_radius_mode, residual_variance, solve_radii};
use crate::calibration::{
    Calibration, CalibrationMethod, CalibrationOptions, MethodInput, MethodOutput,
    RadiusMode, SphereFit, StylusInput, group_fit::cap_half_angle, known_rho_at,
    tcp_stacked,
};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::touchlog::{TouchKind, TouchLog};

/// One nonlinear least-squares problem over all touches (the default method).
#[derive(Debug, Clone, Copy)]
pub struct Joint;

impl CalibrationMethod for Joint {
    fn name(&self) -> &'static str {
        "joint"
    }

    fn summary(&self) -> &'static str {
        "one nonlinear least-squares problem over every raw touch of every stylus, |R_j·t_k + p_j − c| − ρ_k, one shared sphere centre (per station); ρ_k estimated when the touches determine it, else sphere + ball radius (--radius auto|free|nominal)"
    }

    fn multi_station(&self) -> bool {
        true
    }

    fn touch_kind(&self) -> TouchKind {
        TouchKind::Sphere
    }

    /// The start needs the algebraic fits, whatever `--sphere-fit` says.
    fn group_fit(&self, _options: &CalibrationOptions) -> SphereFit {
        SphereFit::Algebraic
    }

    /// `joint:free-radius` estimates `ρ` even when it is known, `joint:nominal-radius`
    /// holds it at sphere + ball radius whenever both are known (`joint` alone decides:
    /// [`RadiusMode::Auto`]); any other variant is a sphere fit name (accepted, without
    /// effect).
    fn apply_variant(&self, variant: &str, options: &mut CalibrationOptions) -> Result<(), String> {
        match variant {
            "free-radius" => options.radius = RadiusMode::Free,
            "nominal-radius" => options.radius = RadiusMode::Nominal,
            _ => {
                options.sphere_fit = variant.parse().map_err(|e: String| {
                    format!("{e} (or `joint:free-radius`, `joint:nominal-radius`)")
                })?;
            }
        }
        Ok(())
    }

    fn derives(&self) -> bool {
        true
    }

    /// `auto` and `free` both start with a fit with every `ρ` free: when `auto` keeps that
    /// fit for every stylus, the two results differ only in
    /// [`crate::calibration::RadiusEstimate::auto`].
    fn derive(
        &self,
        kept: &Calibration,
        kept_options: &CalibrationOptions,
        options: &CalibrationOptions,
    ) -> Option<Calibration> {
        let same_but_radius =
            CalibrationOptions { radius: options.radius, ..*kept_options } == *options;
        if !same_but_radius {
            return None;
        }
        derive_radius_mode(kept, kept_options.radius, options.radius)
    }

    fn solve(&self, input: &MethodInput<'_>, warnings: &mut Warnings) -> Result<MethodOutput> {
        // One solver per thread: its buffers serve every calibration the thread makes.
        thread_local! {
            static SOLVER: std::cell::RefCell<JointSolver> =
                std::cell::RefCell::new(JointSolver::new());
        }
        SOLVER.with(|solver| solve_with(&mut solver.borrow_mut(), input, warnings))
    }
}

/// [`Joint`]'s solve with `solver`.
fn solve_with(
    solver: &mut JointSolver,
    input: &MethodInput<'_>,
    warnings: &mut Warnings,
) -> Result<MethodOutput> {
    let log = input.log;
    let (start, nominal, touches, stations) = joint_start(input, warnings)?;
    let (state, solution, radii) =
        solve_radii(input, solver, start, &nominal, &touches, warnings)
            .map_err(|f| joint_failure(f, solver))?;
    let dof = touches.len().saturating_sub(solution.unknowns);
    let variance = residual_variance(&solution, touches.len());
    // Each stylus's groups' own scatter (sum of squares, dof), computed once.
    let scatter: Vec<(f64, usize)> = input
        .styli
        .iter()
        .map(|s| within_group_scatter(&s.fits))
        .collect();
    let consistency = pooled_test(&scatter, solution.cost, dof);
    let styli = input
        .styli
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let mut result =
                stylus_result(log, s, k, &state, &stations, &solution, input.options.reports);
            result.radius = Some(radii[k]);
            result.covariance = solver.tcp_information_inverse(k) * variance;
            result.covariance_from_scatter = result.covariance;
            result.dof = dof;
            result.dof_from_scatter = dof;
            if consistency.is_some_and(|c| c.rejects()) {
                // The pooled residual then holds the misfit too: the scatter is the
                // groups' own, and the driver adds the misfit once.
                let (ss, within_dof) = scatter[k];
                if within_dof > 0 {
                    result.covariance_from_scatter =
                        solver.tcp_information_inverse(k) * (ss / within_dof as f64);
                    result.dof_from_scatter = within_dof;
                }
            }
            result.consistency = consistency;
            // The between-group misfit model has one reference point.
            result.misfit = (stations.len() == 1)
                .then(|| stylus_misfit(s, scatter[k]))
                .flatten();
            result.stations = station_points(log, &stations, &state, solver, variance)
                .into_iter()
                .filter(|p| s.fits.iter().any(|f| f.group.station == p.station))
                .collect();
            result
        })
        .collect();
    Ok(MethodOutput {
        styli,
        shared_sphere_center: (stations.len() == 1).then(|| state.centers[0]),
        shared_station_centers: station_points(log, &stations, &state, solver, variance),
    })
}

/// The nested-model F test: the joint residual sum of squares (one TCP per stylus, one
/// centre, shared or nominal radii) against the groups' own free sphere fits (a centre and
/// a radius each), whose scatter estimates the noise with `Σ(n_g − 4)` degrees of freedom.
/// The extra sum of squares `SSR_joint − SSR_groups` on `dof_joint − dof_groups` degrees
/// of freedom is the misfit: it grows with a robot error, a moved sphere, a wrong
/// convention, and a wrong nominal radius. One test for the whole log (the centre is
/// shared), reported for every stylus.
fn pooled_test(scatter: &[(f64, usize)], joint_ss: f64, joint_dof: usize) -> Option<Consistency> {
    let ss: f64 = scatter.iter().map(|(a, _)| a).sum();
    let dof: usize = scatter.iter().map(|(_, b)| b).sum();
    Consistency::f_test(joint_ss - ss, joint_dof.checked_sub(dof)?, ss, dof)
}

/// The between-group misfit of a stylus's groups, propagated to its TCP as the stacked
/// solve of the same groups would (the joint estimate moves with a group's offset as
/// the stacked one does, to first order).
fn stylus_misfit(s: &StylusInput<'_>, (ss, dof): (f64, usize)) -> Option<BetweenGroupMisfit> {
    let variance = if dof > 0 { ss / dof as f64 } else { f64::NAN };
    between_group_misfit(&s.fits, variance, None, &s.design.duplicates)
}

/// The stations the calibrated styli touched (indices into the log's stations, ascending:
/// the order of first appearance).
fn touched_stations(input: &MethodInput<'_>) -> Vec<usize> {
    let mut stations: Vec<usize> = input
        .styli
        .iter()
        .flat_map(|s| s.fits.iter().map(|f| f.group.station))
        .collect();
    stations.sort_unstable();
    stations.dedup();
    stations
}

/// The start (each stylus's stacked solution, per station the mean of the styli's
/// centres, every `ρ_k` free at the mean of its groups' fitted radii), each stylus's
/// nominal `ρ` (`None` when a radius is unknown), the touches (their station an index
/// into the touched stations) and the touched stations.
#[allow(clippy::type_complexity)]
fn joint_start(
    input: &MethodInput<'_>,
    warnings: &mut Warnings,
) -> Result<(JointState, Vec<Option<f64>>, Vec<JointTouch>, Vec<usize>)> {
    let log = input.log;
    let free = input.options.radius == RadiusMode::Free;
    let stations = touched_stations(input);
    // The log's station index → the problem's.
    let mut problem_station = vec![usize::MAX; log.stations.len()];
    for (a, &st) in stations.iter().enumerate() {
        problem_station[st] = a;
    }
    // δ_s: the stated radius differences from the first station (0 where not stated).
    let first_radius = log.sphere_radius_of(stations[0]);
    let radii_known = stations
        .iter()
        .all(|&st| log.sphere_radius_of(st).is_some());
    let rho_offsets: Vec<f64> = stations
        .iter()
        .map(|&st| match (log.sphere_radius_of(st), first_radius) {
            (Some(r), Some(r0)) if radii_known => r - r0,
            _ => 0.0,
        })
        .collect();
    if stations.len() > 1 && !radii_known {
        warnings.push_with("station radii", || format!(
            "the sphere radius of station(s) {} is not stated, so the joint method takes every station's sphere to have the same radius (one sphere moved); state `# sphere_radius_mm.STATION=…` for an artefact whose spheres differ",
            stations
                .iter()
                .filter(|&&st| log.sphere_radius_of(st).is_none())
                .map(|&st| format!("`{}`", log.stations[st].name))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let mut start = JointState {
        tcp: Vec::new(),
        rho: Vec::new(),
        rho_free: Vec::new(),
        centers: vec![Vec3::zeros(); stations.len()],
        rho_offsets,
    };
    // How many styli touched each station (the centres' start is their mean).
    let mut count = vec![0usize; stations.len()];
    for s in input.styli {
        for (a, &st) in stations.iter().enumerate() {
            count[a] += usize::from(s.fits.iter().any(|f| f.group.station == st));
        }
    }
    let mut touches = Vec::with_capacity(log.len());
    let mut nominal = Vec::with_capacity(input.styli.len());
    for (k, s) in input.styli.iter().enumerate() {
        let name = &log.styli[s.index].name;
        let fits = &s.fits;
        let own: Vec<usize> = stations
            .iter()
            .copied()
            .filter(|&st| fits.iter().any(|f| f.group.station == st))
            .collect();
        let (t, centers) = if stations.len() == 1 {
            let (t, c) =
                tcp_stacked::solve(fits.iter().map(|f| (f.group.rotation, f.fit.sphere.center)))
                    .ok_or_else(|| degenerate_design(name))?;
            (t, vec![c])
        } else {
            let pairs: Vec<_> = fits
                .iter()
                .map(|f| {
                    let i = own.iter().position(|&st| st == f.group.station);
                    (f.group.rotation, f.fit.sphere.center, i.unwrap_or(0))
                })
                .collect();
            tcp_stacked::solve_stations(&pairs, own.len()).ok_or_else(|| degenerate_design(name))?
        };
        let fitted_rho = fits
            .iter()
            .map(|f| f.fit.sphere.radius - start.rho_offsets[problem_station[f.group.station]])
            .sum::<f64>()
            / fits.len() as f64;
        let known = if radii_known {
            known_rho_at(log, s.index, stations[0])
        } else {
            None
        };
        if known.is_none() && !free {
            warnings.push_with("free radius", || format!(
                "stylus `{name}`: sphere or ball radius unknown, so the joint method estimates ρ = sphere + ball radius for it"
            ));
        }
        start.tcp.push(t);
        start.rho.push(fitted_rho);
        start.rho_free.push(true);
        nominal.push(known);
        for (st, c) in own.iter().zip(centers) {
            let a = problem_station[*st];
            start.centers[a] += c / count[a] as f64;
        }
        let from = touches.len();
        push_sphere_touches(log, s.index, k, &mut touches);
        for touch in &mut touches[from..] {
            touch.station = problem_station[touch.station];
        }
    }
    Ok((start, nominal, touches, stations))
}

/// `m` when every entry is finite.
fn finite(m: crate::math::Mat3) -> Option<crate::math::Mat3> {
    m.iter().all(|v| v.is_finite()).then_some(m)
}

/// The shared centre of every touched station with its covariance (`variance` times its
/// `(JᵀJ)⁻¹` block).
fn station_points(
    log: &TouchLog,
    stations: &[usize],
    state: &JointState,
    solver: &JointSolver,
    variance: f64,
) -> Vec<StationPoint> {
    stations
        .iter()
        .enumerate()
        .map(|(a, &st)| StationPoint {
            station: st,
            name: log.stations[st].name.clone(),
            point: state.centers[a],
            covariance: finite(solver.center_information_inverse(a) * variance),
        })
        .collect()
}

fn joint_failure(f: JointFailure, solver: &JointSolver) -> Error {
    match f {
        JointFailure::Singular => Error::degenerate_data(
            "the joint problem is singular: the touches do not determine every TCP, radius and the sphere centre",
        ),
        JointFailure::NotConverged => Error::NotConverged {
            what: "joint Levenberg–Marquardt".into(),
            at: crate::error::DataContext::default(),
            iterations: solver.max_iterations,
            message: "the joint estimate did not settle; try `stacked`".into(),
        },
    }
}

/// Stylus `k`'s result (covariance and dof filled in by the caller); with `reports`, per-touch
/// residuals, and per group the centre it implies, `c − R_i·t`, and the closure of its
/// own sphere fit `|R_i·t + P_i − c|`.
fn stylus_result(
    log: &TouchLog,
    s: &StylusInput<'_>,
    k: usize,
    state: &JointState,
    stations: &[usize],
    solution: &JointSolution,
    reports: bool,
) -> StylusCalibration {
    let tcp = state.tcp[k];
    let problem_station = |st: usize| {
        stations
            .iter()
            .position(|&o| o == st)
            .expect("a touched station")
    };
    // A group's sphere (its station's centre, the stylus's ρ there) and a touch's
    // residual about it: the one formula of the reports and the RMS.
    let sphere_of = |f: &crate::calibration::FittedGroup<'_>| {
        let a = problem_station(f.group.station);
        (state.centers[a], state.rho[k] + state.rho_offsets[a])
    };
    let residual = |i: usize, (center, rho): (Vec3, f64)| {
        (log.rotations[i] * tcp + log.positions[i] - center).norm() - rho
    };
    let mut groups = Vec::with_capacity(if reports { s.fits.len() } else { 0 });
    let mut residuals = Vec::new();
    for (gi, f) in s.fits.iter().enumerate().filter(|_| reports) {
        let g = f.group;
        let (center, rho) = sphere_of(f);
        let mut sum = 0.0;
        for i in g.start..g.end {
            let e = residual(i, (center, rho));
            sum += e * e;
            residuals.push(TouchResidual {
                line: log.lines[i],
                group: gi,
                residual: e,
            });
        }
        let implied_center = center - g.rotation * tcp;
        groups.push(GroupReport {
            label: g.label.clone(),
            line: log.group_line(g),
            station: g.station,
            touches: g.len(),
            center: Some(implied_center),
            radius: Some(rho),
            rms_residual: (sum / g.len() as f64).sqrt(),
            condition: None,
            cap_half_angle: Some(cap_half_angle(log.group_positions(g), &implied_center)),
            closure: Some((g.rotation * tcp + f.fit.sphere.center - center).norm()),
            iterations: Some(solution.iterations),
        });
    }
    StylusCalibration {
        name: log.styli[s.index].name.clone(),
        tcp,
        covariance: crate::math::Mat3::zeros(),
        dof: 0,
        rms_residual: if reports {
            rms(residuals.iter().map(|r| r.residual))
        } else {
            rms(s.fits.iter().flat_map(|f| {
                let sphere = sphere_of(f);
                (f.group.start..f.group.end).map(move |i| residual(i, sphere))
            }))
        },
        reference_point: s
            .fits
            .first()
            .map_or(state.centers[0], |f| state.centers[problem_station(f.group.station)]),
        stations: Vec::new(),
        rho: Some(state.rho[k]),
        radius: None,
        groups,
        residuals,
        design: s.design.clone(),
        covariance_from_scatter: crate::math::Mat3::zeros(),
        dof_from_scatter: 0,
        consistency: None,
        misfit: None,
        misfit_included: false,
    }
}
