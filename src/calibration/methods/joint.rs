//! `joint`: one nonlinear least-squares problem over every raw touch of every stylus,
//! residual `|R_j·t_k + p_j − c| − ρ_k`, one shared sphere centre `c`; `ρ_k` = sphere +
//! ball radius when both are known (and [`RadiusMode::Nominal`]), else estimated. It starts
//! from the stacked solution of each stylus on the driver's algebraic sphere fits.

use crate::calibration::result::{GroupReport, StylusCalibration, TouchResidual, rms};
use crate::calibration::tcp_joint::{
    JointFailure, JointSolution, JointSolver, JointState, push_sphere_touches,
};
use crate::calibration::consistency::{BetweenGroupMisfit, Consistency, between_group_misfit};
use crate::calibration::two_step::{degenerate_design, within_group_scatter};
use crate::calibration::warnings::Warnings;
use crate::calibration::{
    CalibrationMethod, CalibrationOptions, MethodInput, MethodOutput, RadiusMode, SphereFit,
    StylusInput, group_fit::cap_half_angle, tcp_stacked,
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
        "one nonlinear least-squares problem over every raw touch of every stylus, |R_j·t_k + p_j − c| − ρ_k, one shared sphere centre; ρ_k = sphere + ball radius when both are known, else estimated"
    }

    fn touch_kind(&self) -> TouchKind {
        TouchKind::Sphere
    }

    /// The start needs the algebraic fits, whatever `--sphere-fit` says.
    fn group_fit(&self, _options: &CalibrationOptions) -> SphereFit {
        SphereFit::Algebraic
    }

    /// `joint:free-radius` estimates `ρ` even when it is known; any other variant is a
    /// sphere fit name (accepted, without effect).
    fn apply_variant(&self, variant: &str, options: &mut CalibrationOptions) -> Result<(), String> {
        if variant == "free-radius" {
            options.radius = RadiusMode::Free;
            return Ok(());
        }
        options.sphere_fit = variant
            .parse()
            .map_err(|e: String| format!("{e} (or `joint:free-radius`)"))?;
        Ok(())
    }

    fn solve(&self, input: &MethodInput<'_>, warnings: &mut Warnings) -> Result<MethodOutput> {
        let log = input.log;
        let (start, touches) = joint_start(input, warnings)?;
        let mut solver = JointSolver::new();
        let mut state = start;
        let solution = solver
            .solve(&touches, &mut state)
            .map_err(|f| joint_failure(f, &solver))?;
        let dof = touches.len().saturating_sub(solution.unknowns);
        let variance = if dof > 0 {
            solution.cost / dof as f64
        } else {
            f64::NAN
        };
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
                let mut result = stylus_result(log, s, k, &state, &solution);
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
                result.misfit = stylus_misfit(s, scatter[k]);
                result
            })
            .collect();
        Ok(MethodOutput {
            styli,
            shared_sphere_center: Some(state.center),
        })
    }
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

/// The start (each stylus's stacked solution, the mean of their centres) and the touches.
fn joint_start(
    input: &MethodInput<'_>,
    warnings: &mut Warnings,
) -> Result<(JointState, Vec<crate::calibration::tcp_joint::JointTouch>)> {
    let log = input.log;
    let free = input.options.radius == RadiusMode::Free;
    let mut start = JointState {
        tcp: Vec::new(),
        rho: Vec::new(),
        rho_free: Vec::new(),
        center: Vec3::zeros(),
    };
    let mut touches = Vec::with_capacity(log.len());
    let n = input.styli.len() as f64;
    for (k, s) in input.styli.iter().enumerate() {
        let name = &log.styli[s.index].name;
        let fits = &s.fits;
        let (t, c) =
            tcp_stacked::solve(fits.iter().map(|f| (f.group.rotation, f.fit.sphere.center)))
                .ok_or_else(|| degenerate_design(name))?;
        let fitted_rho = fits.iter().map(|f| f.fit.sphere.radius).sum::<f64>() / fits.len() as f64;
        let known = if free { None } else { s.known_rho(log) };
        if known.is_none() && !free {
            warnings.push("free radius", format!(
                "stylus `{name}`: sphere or ball radius unknown, so the joint method estimates ρ = sphere + ball radius for it"
            ));
        }
        start.tcp.push(t);
        start.rho.push(known.unwrap_or(fitted_rho));
        start.rho_free.push(known.is_none());
        start.center += c / n;
        push_sphere_touches(log, s.index, k, &mut touches);
    }
    Ok((start, touches))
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

/// Stylus `k`'s result (covariance and dof filled in by the caller): per-touch
/// residuals, and per group the centre it implies, `c − R_i·t`, and the closure of its
/// own sphere fit `|R_i·t + P_i − c|`.
fn stylus_result(
    log: &TouchLog,
    s: &StylusInput<'_>,
    k: usize,
    state: &JointState,
    solution: &JointSolution,
) -> StylusCalibration {
    let tcp = state.tcp[k];
    let rho = state.rho[k];
    let mut groups = Vec::with_capacity(s.fits.len());
    let mut residuals = Vec::new();
    for (gi, f) in s.fits.iter().enumerate() {
        let g = f.group;
        let mut sum = 0.0;
        for i in g.start..g.end {
            let e = (log.rotations[i] * tcp + log.positions[i] - state.center).norm() - rho;
            sum += e * e;
            residuals.push(TouchResidual {
                line: log.lines[i],
                group: gi,
                residual: e,
            });
        }
        let implied_center = state.center - g.rotation * tcp;
        groups.push(GroupReport {
            label: g.label.clone(),
            line: log.group_line(g),
            touches: g.len(),
            center: Some(implied_center),
            radius: Some(rho),
            rms_residual: (sum / g.len() as f64).sqrt(),
            condition: None,
            cap_half_angle: Some(cap_half_angle(log.group_positions(g), &implied_center)),
            closure: Some((g.rotation * tcp + f.fit.sphere.center - state.center).norm()),
            iterations: Some(solution.iterations),
        });
    }
    StylusCalibration {
        name: log.styli[s.index].name.clone(),
        tcp,
        covariance: crate::math::Mat3::zeros(),
        dof: 0,
        rms_residual: rms(residuals.iter().map(|r| r.residual)),
        reference_point: state.center,
        rho: Some(rho),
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
