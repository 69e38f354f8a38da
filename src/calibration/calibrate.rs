//! Runs a method on a touch log: checks the data, fits, solves, propagates the
//! uncertainty and collects the diagnostics.

use super::diagnostics::{check_design, check_groups, outlier_warnings, small_cap_warning};
use super::group_fit::{GroupSphere, cap_half_angle, center_information_inverse, fit_group};
use super::pose_design::PoseDesign;
use super::tcp_joint::{JointFailure, JointSolver, JointState, push_sphere_touches};
use super::warnings::Warnings;
use super::{
    Calibration, CalibrationOptions, GroupReport, Method, SphereFit, StylusCalibration,
    TouchResidual, tcp_stacked, tcp_virtual_reference,
};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use crate::touchlog::{Group, TouchKind, TouchLog};

/// Calibrates every stylus of the log that has rows of the kind the method uses.
///
/// # Errors
/// [`Error::Table`] for a group with too few touches (naming its line);
/// [`Error::Degenerate`] when the orientations cannot determine a TCP or the log has no
/// usable rows; [`Error::NotConverged`] when an iterative solver fails.
pub fn calibrate(log: &TouchLog, options: &CalibrationOptions) -> Result<Calibration> {
    let kind = if options.method.uses_sphere() {
        TouchKind::Sphere
    } else {
        TouchKind::Point
    };
    let mut warnings = Warnings::default();
    let mut styli = Vec::new();
    for (s, stylus) in log.styli.iter().enumerate() {
        if log.groups_of(s).any(|g| g.kind == kind) {
            styli.push(s);
        } else {
            warnings.push(
                "unused stylus",
                format!(
                    "stylus `{}` has no `{}` rows: not calibrated by `{}`",
                    stylus.name,
                    kind.name(),
                    options.method
                ),
            );
        }
    }
    if styli.is_empty() {
        return Err(Error::degenerate(
            "*",
            format!(
                "{}: the log has no `{}` rows, which method `{}` needs",
                log.source.display(),
                kind.name(),
                options.method
            ),
        ));
    }
    let mut designs = Vec::new();
    // Every sphere group is fitted once: for the cap check, the two-step methods and the
    // joint method's start (algebraic).
    let group_fit = if options.method == Method::Joint {
        SphereFit::Algebraic
    } else {
        options.sphere_fit
    };
    let mut fitted = Vec::new();
    for &s in &styli {
        let groups: Vec<&Group> = log.groups_of(s).filter(|g| g.kind == kind).collect();
        check_groups(log, &groups, kind, &mut warnings)?;
        if kind == TouchKind::Sphere {
            let fits = fit_groups(log, s, group_fit, options)?;
            for f in &fits {
                small_cap_warning(log, f.group, f.cap_half_angle, &mut warnings);
            }
            fitted.push(fits);
        } else {
            fitted.push(Vec::new());
        }
        let rotations: Vec<Mat3> = if kind == TouchKind::Point {
            groups
                .iter()
                .flat_map(|g| log.rotations[g.start..g.end].iter().copied())
                .collect()
        } else {
            groups.iter().map(|g| g.rotation).collect()
        };
        // Labels are formatted only for a warning: the rows (point data) or the groups.
        let rows: Vec<usize> = if kind == TouchKind::Point {
            groups.iter().flat_map(|g| g.start..g.end).collect()
        } else {
            Vec::new()
        };
        let label = |i: usize| {
            if kind == TouchKind::Point {
                format!("line {}", log.lines[rows[i]])
            } else {
                format!("group {}", groups[i].label)
            }
        };
        designs.push(check_design(
            &log.styli[s].name,
            &rotations,
            &label,
            &mut warnings,
        )?);
    }
    let mut results = match options.method {
        Method::VirtualReference | Method::Stacked => styli
            .iter()
            .zip(designs)
            .zip(fitted)
            .map(|((&s, design), fits)| two_step(log, s, options, design, fits, &mut warnings))
            .collect::<Result<Vec<_>>>()?,
        Method::Joint => joint(
            log,
            &styli,
            designs,
            &fitted,
            options.estimate_radius,
            &mut warnings,
        )?,
        Method::FourPoint => styli
            .iter()
            .zip(designs)
            .map(|(&s, design)| four_point(log, s, design))
            .collect::<Result<Vec<_>>>()?,
    };
    for r in &mut results {
        outlier_warnings(r, &mut warnings);
    }
    let sphere_center = (options.method == Method::Joint).then(|| results[0].reference_point);
    Ok(Calibration {
        method: options.method,
        sphere_fit: if options.method.uses_sphere() {
            options.sphere_fit
        } else {
            SphereFit::Algebraic
        },
        styli: results,
        sphere_center,
        warnings: warnings.finish(),
    })
}

/// `ρ = sphere radius + ball radius` when both are known.
fn known_rho(log: &TouchLog, stylus: usize) -> Option<f64> {
    Some(log.sphere_radius? + log.styli[stylus].ball_radius?)
}

/// One sphere group with its fit.
struct FittedGroup<'a> {
    group: &'a Group,
    fit: GroupSphere,
    info_inv: Option<Mat3>,
    ssr: f64,
    cap_half_angle: f64,
}

fn fit_groups<'a>(
    log: &'a TouchLog,
    stylus: usize,
    fit: SphereFit,
    options: &CalibrationOptions,
) -> Result<Vec<FittedGroup<'a>>> {
    let name = &log.styli[stylus].name;
    let rho = known_rho(log, stylus);
    if fit == SphereFit::KnownRadius && rho.is_none() {
        return Err(Error::degenerate(
            name.clone(),
            "the known-radius sphere fit needs the sphere and ball radii (a `# sphere_radius_mm=…, ball_radius_mm=…` line or --sphere-radius-mm and --ball-radius-mm)",
        ));
    }
    log.groups_of(stylus)
        .filter(|g| g.kind == TouchKind::Sphere)
        .map(|group| {
            let points = log.group_positions(group);
            let context = |e: Error| match e {
                Error::Degenerate { message, .. } => Error::degenerate(
                    name.clone(),
                    format!(
                        "group `{}` (line {}): {message}",
                        group.label,
                        log.group_line(group)
                    ),
                ),
                Error::NotConverged {
                    what,
                    iterations,
                    message,
                } => Error::NotConverged {
                    what: format!(
                        "{what}, group `{}` of stylus `{name}` (line {})",
                        group.label,
                        log.group_line(group)
                    ),
                    iterations,
                    message,
                },
                other => other,
            };
            let fit = fit_group(points, fit, rho, &options.jacobi).map_err(context)?;
            let ssr = fit.sphere.residuals(points).map(|r| r * r).sum();
            let info_inv = center_information_inverse(points, &fit.sphere, fit.free_radius);
            let cap_half_angle = cap_half_angle(points, &fit.sphere.center);
            Ok(FittedGroup {
                group,
                fit,
                info_inv,
                ssr,
                cap_half_angle,
            })
        })
        .collect()
}

fn group_report(log: &TouchLog, g: &FittedGroup, closure: f64) -> GroupReport {
    let points = log.group_positions(g.group);
    GroupReport {
        label: g.group.label.clone(),
        line: log.group_line(g.group),
        touches: g.group.len(),
        center: Some(g.fit.sphere.center),
        radius: Some(g.fit.sphere.radius),
        rms_residual: g.fit.sphere.rms(points),
        condition: Some(g.fit.condition),
        cap_half_angle: Some(g.cap_half_angle),
        closure,
        iterations: g.fit.iterations,
    }
}

fn degenerate_design(name: &str) -> Error {
    Error::degenerate(
        name,
        "the orientations do not determine the TCP (singular design)",
    )
}

fn two_step(
    log: &TouchLog,
    stylus: usize,
    options: &CalibrationOptions,
    design: PoseDesign,
    fits: Vec<FittedGroup>,
    warnings: &mut Warnings,
) -> Result<StylusCalibration> {
    let name = log.styli[stylus].name.clone();
    let pairs = || fits.iter().map(|f| (f.group.rotation, f.fit.sphere.center));
    let rotations: Vec<Mat3> = fits.iter().map(|f| f.group.rotation).collect();
    let (tcp, center, coefficients): (Vec3, Vec3, Vec<Mat3>) = match options.method {
        Method::VirtualReference => {
            let t =
                tcp_virtual_reference::solve(pairs()).ok_or_else(|| degenerate_design(&name))?;
            let c = pairs().map(|(r, p)| r * t + p).sum::<Vec3>() / fits.len() as f64;
            let k = tcp_virtual_reference::coefficients(&rotations)
                .ok_or_else(|| degenerate_design(&name))?;
            (t, c, k)
        }
        _ => {
            let (t, c) = tcp_stacked::solve(pairs()).ok_or_else(|| degenerate_design(&name))?;
            let k = tcp_stacked::coefficients(&rotations)
                .ok_or_else(|| degenerate_design(&name))?
                .into_iter()
                .map(|(k, _)| k)
                .collect();
            (t, c, k)
        }
    };
    let ssr: f64 = fits.iter().map(|f| f.ssr).sum();
    let dof: usize = fits
        .iter()
        .map(|f| f.group.len() - f.fit.parameters())
        .sum();
    let variance = if dof > 0 { ssr / dof as f64 } else { f64::NAN };
    if dof == 0 {
        warnings.push("no redundancy", format!(
            "stylus `{name}`: every group has exactly as many touches as its sphere fit has unknowns, so nothing is left to estimate the noise: the uncertainty is unknown (add touches)"
        ));
    }
    let mut covariance = Mat3::zeros();
    for (f, k) in fits.iter().zip(&coefficients) {
        let v = f
            .info_inv
            .unwrap_or_else(|| Mat3::from_diagonal_element(f64::INFINITY));
        covariance += k * v * k.transpose() * variance;
    }
    let mut groups = Vec::with_capacity(fits.len());
    let mut residuals = Vec::with_capacity(log.len());
    for (gi, f) in fits.iter().enumerate() {
        let closure = (f.group.rotation * tcp + f.fit.sphere.center - center).norm();
        groups.push(group_report(log, f, closure));
        for i in f.group.start..f.group.end {
            residuals.push(TouchResidual {
                line: log.lines[i],
                group: gi,
                residual: f.fit.sphere.residual(&log.positions[i]),
            });
        }
    }
    let rho = fits.iter().map(|f| f.fit.sphere.radius).sum::<f64>() / fits.len() as f64;
    if let Some(known) = known_rho(log, stylus) {
        let diff = rho - known;
        if diff.abs() > 0.05e-3 {
            warnings.push("radius", format!(
                "stylus `{name}`: the fitted radius {:.4} mm differs from sphere + ball {:.4} mm by {:+.4} mm: check the radii, the pretravel or the stopping distance",
                rho * 1e3,
                known * 1e3,
                diff * 1e3
            ));
        }
    }
    Ok(StylusCalibration {
        name,
        tcp,
        covariance,
        dof,
        rms_residual: rms(residuals.iter().map(|r| r.residual)),
        reference_point: center,
        rho: Some(rho),
        groups,
        residuals,
        design,
    })
}

fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
}

fn joint(
    log: &TouchLog,
    styli: &[usize],
    designs: Vec<PoseDesign>,
    fitted: &[Vec<FittedGroup>],
    estimate_radius: bool,
    warnings: &mut Warnings,
) -> Result<Vec<StylusCalibration>> {
    // Start from the stacked solution of each stylus.
    let mut start = JointState {
        tcp: Vec::new(),
        rho: Vec::new(),
        rho_free: Vec::new(),
        center: Vec3::zeros(),
    };
    let mut touches = Vec::with_capacity(log.len());
    for (k, (&s, fits)) in styli.iter().zip(fitted).enumerate() {
        let name = &log.styli[s].name;
        let (t, c) =
            tcp_stacked::solve(fits.iter().map(|f| (f.group.rotation, f.fit.sphere.center)))
                .ok_or_else(|| degenerate_design(name))?;
        let fitted_rho = fits.iter().map(|f| f.fit.sphere.radius).sum::<f64>() / fits.len() as f64;
        let known = if estimate_radius {
            None
        } else {
            known_rho(log, s)
        };
        if known.is_none() && !estimate_radius {
            warnings.push("free radius", format!(
                "stylus `{name}`: sphere or ball radius unknown, so the joint method estimates ρ = sphere + ball radius for it"
            ));
        }
        start.tcp.push(t);
        start.rho.push(known.unwrap_or(fitted_rho));
        start.rho_free.push(known.is_none());
        start.center += c / styli.len() as f64;
        push_sphere_touches(log, s, k, &mut touches);
    }
    let mut solver = JointSolver::new();
    let mut state = start;
    let solution = solver.solve(&touches, &mut state).map_err(|f| match f {
        JointFailure::Singular => Error::degenerate(
            "*",
            "the joint problem is singular: the touches do not determine every TCP, radius and the sphere centre",
        ),
        JointFailure::NotConverged => Error::NotConverged {
            what: "joint Levenberg–Marquardt".into(),
            iterations: solver.max_iterations,
            message: "the joint estimate did not settle; try `stacked`".into(),
        },
    })?;
    let dof = touches.len().saturating_sub(solution.unknowns);
    let variance = if dof > 0 {
        solution.cost / dof as f64
    } else {
        f64::NAN
    };
    let state = &state;
    let mut results = Vec::with_capacity(styli.len());
    for ((k, &s), design) in styli.iter().enumerate().zip(designs) {
        let tcp = state.tcp[k];
        let rho = state.rho[k];
        let mut groups = Vec::new();
        let mut residuals = Vec::new();
        for (gi, g) in log
            .groups_of(s)
            .filter(|g| g.kind == TouchKind::Sphere)
            .enumerate()
        {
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
            let points = log.group_positions(g);
            let implied_center = state.center - g.rotation * tcp;
            groups.push(GroupReport {
                label: g.label.clone(),
                line: log.group_line(g),
                touches: g.len(),
                center: Some(implied_center),
                radius: Some(rho),
                rms_residual: (sum / g.len() as f64).sqrt(),
                condition: None,
                cap_half_angle: Some(cap_half_angle(points, &implied_center)),
                closure: (sum / g.len() as f64).sqrt(),
                iterations: Some(solution.iterations),
            });
        }
        results.push(StylusCalibration {
            name: log.styli[s].name.clone(),
            tcp,
            covariance: solver.tcp_information_inverse(k) * variance,
            dof,
            rms_residual: rms(residuals.iter().map(|r| r.residual)),
            reference_point: state.center,
            rho: Some(rho),
            groups,
            residuals,
            design,
        });
    }
    Ok(results)
}

fn four_point(log: &TouchLog, stylus: usize, design: PoseDesign) -> Result<StylusCalibration> {
    let name = log.styli[stylus].name.clone();
    let groups: Vec<&Group> = log
        .groups_of(stylus)
        .filter(|g| g.kind == TouchKind::Point)
        .collect();
    let rows = || groups.iter().flat_map(|g| g.start..g.end);
    let (tcp, point) = tcp_stacked::solve(rows().map(|i| (log.rotations[i], log.positions[i])))
        .ok_or_else(|| degenerate_design(&name))?;
    let rotations: Vec<Mat3> = rows().map(|i| log.rotations[i]).collect();
    let m_inv =
        tcp_stacked::t_information_inverse(&rotations).ok_or_else(|| degenerate_design(&name))?;
    let mut residuals = Vec::new();
    let mut reports = Vec::new();
    let mut ssr = 0.0;
    for (gi, g) in groups.iter().enumerate() {
        let mut sum = 0.0;
        for i in g.start..g.end {
            let e = (log.rotations[i] * tcp + log.positions[i] - point).norm();
            sum += e * e;
            residuals.push(TouchResidual {
                line: log.lines[i],
                group: gi,
                residual: e,
            });
        }
        ssr += sum;
        let rms_g = (sum / g.len() as f64).sqrt();
        reports.push(GroupReport {
            label: g.label.clone(),
            line: log.group_line(g),
            touches: g.len(),
            center: None,
            radius: None,
            rms_residual: rms_g,
            condition: None,
            cap_half_angle: None,
            closure: rms_g,
            iterations: None,
        });
    }
    let dof = (3 * rotations.len()).saturating_sub(6);
    let variance = if dof > 0 { ssr / dof as f64 } else { f64::NAN };
    Ok(StylusCalibration {
        name,
        tcp,
        covariance: m_inv * variance,
        dof,
        rms_residual: rms(residuals.iter().map(|r| r.residual)),
        reference_point: point,
        rho: None,
        groups: reports,
        residuals,
        design,
    })
}
