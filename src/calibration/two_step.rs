//! What the two-step methods share: from the driver's sphere fit of every group (step 1)
//! and a method's solve of `t` from the pairs `(R_i, P_i)` (step 2), the TCP with its
//! covariance propagated through both steps, the per-group closures and residuals.

use super::consistency::{between_group_misfit, closure_test, closure_test_stations};
use super::result::StationPoint;
use super::result::{GroupReport, StylusCalibration, TouchResidual, rms};
use super::warnings::Warnings;
use super::{FittedGroup, MethodInput, MethodOutput, StylusInput, known_rho_at};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use crate::touchlog::TouchLog;

/// Step 2 of a two-step method.
pub trait TwoStepSolve {
    /// From the pairs `(R_i, P_i)` (group orientation, virtual reference point): the TCP
    /// `t`, the reference point `c`, and the coefficient matrices `K_i` with
    /// `t = Σ K_i·P_i + …`, so that `Cov(t) = Σ K_i·Cov(P_i)·K_iᵀ`. `None` when the
    /// orientations do not determine `t`.
    fn solve(&self, pairs: &[(Mat3, Vec3)]) -> Option<(Vec3, Vec3, Vec<Mat3>)>;

    /// The solve with one reference point per station, from triples `(R_i, P_i, s_i)`
    /// (`s_i < stations`): `t`, the points `c_s`, `K_i` as in [`TwoStepSolve::solve`] and
    /// `L_si` with `c_s = Σ_i L_si·P_i + …` (`[s][i]`). `None` when the method has no
    /// such solve (default) or the orientations do not determine `t`.
    fn solve_stations(
        &self,
        pairs: &[(Mat3, Vec3, usize)],
        stations: usize,
    ) -> Option<StationsSolution> {
        let _ = (pairs, stations);
        None
    }
}

/// What [`TwoStepSolve::solve_stations`] returns: `(t, c_s, K_i, L_si)`.
pub type StationsSolution = (Vec3, Vec<Vec3>, Vec<Mat3>, Vec<Vec<Mat3>>);

/// The error of a design that cannot determine the TCP.
pub fn degenerate_design(name: &str) -> Error {
    Error::degenerate(
        name,
        "the orientations do not determine the TCP (singular design)",
    )
}

/// Runs step 2 on every stylus of `input`.
///
/// # Errors
/// [`Error::Degenerate`] for a singular design.
pub fn calibrate_two_step(
    input: &MethodInput<'_>,
    step2: &dyn TwoStepSolve,
    warnings: &mut Warnings,
) -> Result<MethodOutput> {
    let styli = input
        .styli
        .iter()
        .map(|s| two_step_stylus(input.log, s, step2, input.options.reports, warnings))
        .collect::<Result<Vec<_>>>()?;
    Ok(MethodOutput {
        styli,
        shared_sphere_center: None,
        shared_station_centers: Vec::new(),
    })
}

fn two_step_stylus(
    log: &TouchLog,
    stylus: &StylusInput<'_>,
    step2: &dyn TwoStepSolve,
    reports: bool,
    warnings: &mut Warnings,
) -> Result<StylusCalibration> {
    let name = log.styli[stylus.index].name.clone();
    let fits = &stylus.fits;
    // The stations the stylus touched, in the log's order, and each group's among them.
    let mut own: Vec<usize> = fits.iter().map(|f| f.group.station).collect();
    own.sort_unstable();
    own.dedup();
    let at: Vec<usize> = fits
        .iter()
        .map(|f| {
            own.iter()
                .position(|&st| st == f.group.station)
                .unwrap_or(0)
        })
        .collect();
    let triples = || -> Vec<(Mat3, Vec3, usize)> {
        fits.iter()
            .zip(&at)
            .map(|(f, &a)| (f.group.rotation, f.fit.sphere.center, a))
            .collect()
    };
    // Only a multi-station log reports per-station points (and their covariance).
    let stations_solution = if log.is_multi_station() {
        step2.solve_stations(&triples(), own.len())
    } else {
        None
    };
    let (tcp, centers, coefficients) = if own.len() == 1 {
        let pairs: Vec<(Mat3, Vec3)> = fits
            .iter()
            .map(|f| (f.group.rotation, f.fit.sphere.center))
            .collect();
        let (tcp, center, coefficients) = step2
            .solve(&pairs)
            .ok_or_else(|| degenerate_design(&name))?;
        (tcp, vec![center], coefficients)
    } else {
        let (tcp, centers, k, _) = stations_solution
            .clone()
            .ok_or_else(|| degenerate_design(&name))?;
        (tcp, centers, k)
    };
    let center = centers[0];
    let (ssr, dof) = within_group_scatter(fits);
    let variance = if dof > 0 { ssr / dof as f64 } else { f64::NAN };
    let covariance = propagated_covariance(&name, fits, &coefficients, variance, warnings);
    // One station: the closure test and the misfit model of one reference point.
    let (consistency, misfit) = if own.len() == 1 {
        (
            closure_test(fits, ssr, dof),
            between_group_misfit(
                fits,
                variance,
                Some(&coefficients),
                &stylus.design.duplicates,
            ),
        )
    } else {
        // The closure test with a reference point per station; the misfit model has one.
        (closure_test_stations(fits, &at, own.len(), ssr, dof), None)
    };
    // A coefficient matrix per group: gone before the reports of the groups and the
    // touches are made (the peak memory of a big log).
    drop(coefficients);
    let stations = own
        .iter()
        .enumerate()
        .map(|(a, &st)| {
            let covariance = stations_solution.as_ref().and_then(|(_, _, _, l)| {
                let c: Mat3 = fits
                    .iter()
                    .zip(&l[a])
                    .map(|(f, l)| {
                        let v = f
                            .info_inv
                            .unwrap_or_else(|| Mat3::from_diagonal_element(f64::INFINITY));
                        l * v * l.transpose() * variance
                    })
                    .sum();
                c.iter().all(|v| v.is_finite()).then_some(c)
            });
            StationPoint {
                station: st,
                name: log.stations[st].name.clone(),
                point: centers[a],
                covariance,
            }
        })
        .collect();
    let (mut groups, mut residuals) = if reports {
        (
            Vec::with_capacity(fits.len()),
            Vec::with_capacity(log.len()),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    // A touch's residual about its group's own sphere: the one formula of the reports and
    // the RMS.
    let residual = |f: &FittedGroup<'_>, i: usize| f.fit.sphere.residual(&log.positions[i]);
    for (gi, f) in fits.iter().enumerate().filter(|_| reports) {
        let closure = (f.group.rotation * tcp + f.fit.sphere.center - centers[at[gi]]).norm();
        groups.push(fitted_group_report(log, f, Some(closure)));
        for i in f.group.start..f.group.end {
            residuals.push(TouchResidual {
                line: log.lines[i],
                group: gi,
                residual: residual(f, i),
            });
        }
    }
    let rho = fits.iter().map(|f| f.fit.sphere.radius).sum::<f64>() / fits.len() as f64;
    if own.len() == 1 {
        if let Some(known) = known_rho_at(log, stylus.index, own[0]) {
            radius_warning(&name, rho, known, warnings);
        }
    } else {
        for &st in &own {
            let here: Vec<f64> = fits
                .iter()
                .filter(|f| f.group.station == st)
                .map(|f| f.fit.sphere.radius)
                .collect();
            if let Some(known) = known_rho_at(log, stylus.index, st) {
                let mean = here.iter().sum::<f64>() / here.len() as f64;
                radius_warning(
                    &format!("{name}` at station `{}", log.stations[st].name),
                    mean,
                    known,
                    warnings,
                );
            }
        }
    }
    Ok(StylusCalibration {
        name,
        tcp,
        covariance,
        dof,
        rms_residual: if reports {
            rms(residuals.iter().map(|r| r.residual))
        } else {
            rms(fits
                .iter()
                .flat_map(|f| (f.group.start..f.group.end).map(move |i| residual(f, i))))
        },
        reference_point: center,
        stations,
        rho: Some(rho),
        radius: None,
        groups,
        residuals,
        design: stylus.design.clone(),
        covariance_from_scatter: covariance,
        dof_from_scatter: dof,
        consistency,
        misfit,
        misfit_included: false,
    })
}

/// The groups' pooled sum of squared touch residuals about their own spheres and its
/// degrees of freedom `Σ(n_g − p_g)`.
pub fn within_group_scatter(fits: &[FittedGroup<'_>]) -> (f64, usize) {
    let ssr = fits.iter().map(|f| f.ssr).sum();
    let dof = fits
        .iter()
        .map(|f| f.group.len() - f.fit.parameters())
        .sum();
    (ssr, dof)
}

/// `Cov(t) = s²·Σ K_i·(J_iᵀJ_i)⁻¹·K_iᵀ` with `s²` pooled over the groups' fits; unknown
/// (NaN, with a warning) when no fit has a redundant touch.
fn propagated_covariance(
    name: &str,
    fits: &[FittedGroup<'_>],
    coefficients: &[Mat3],
    variance: f64,
    warnings: &mut Warnings,
) -> Mat3 {
    if variance.is_nan() {
        warnings.push_with("no redundancy", || format!(
            "stylus `{name}`: every group has exactly as many touches as its sphere fit has unknowns, so nothing is left to estimate the noise: the uncertainty is unknown (add touches)"
        ));
    }
    let mut covariance = Mat3::zeros();
    for (f, k) in fits.iter().zip(coefficients) {
        let v = f
            .info_inv
            .unwrap_or_else(|| Mat3::from_diagonal_element(f64::INFINITY));
        covariance += k * v * k.transpose() * variance;
    }
    covariance
}

/// A warning when the mean fitted `ρ` differs from sphere + ball radius by more than
/// 0.05 mm.
fn radius_warning(name: &str, rho: f64, known: f64, warnings: &mut Warnings) {
    let diff = rho - known;
    if diff.abs() > 0.05e-3 {
        warnings.push_with("radius", || format!(
            "stylus `{name}`: the fitted radius {:.4} mm differs from sphere + ball {:.4} mm by {:+.4} mm: check the radii, the pretravel or the stopping distance",
            rho * 1e3,
            known * 1e3,
            diff * 1e3
        ));
    }
}

/// The report of a group from its own sphere fit.
pub fn fitted_group_report(
    log: &TouchLog,
    g: &FittedGroup<'_>,
    closure: Option<f64>,
) -> GroupReport {
    let points = log.group_positions(g.group);
    GroupReport {
        label: g.group.label.clone(),
        line: log.group_line(g.group),
        station: g.group.station,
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
