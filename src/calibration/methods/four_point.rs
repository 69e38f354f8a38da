//! `four-point`: the classic manual method. Each `point` row is a flange pose with the
//! tip aligned on one fixed point `q`: `R_j·t + p_j = q`, solved for `t` and `q`
//! together by least squares, as robot controllers do it.

use crate::calibration::result::{GroupReport, StylusCalibration, TouchResidual, rms};
use crate::calibration::consistency::Consistency;
use crate::calibration::two_step::degenerate_design;
use crate::calibration::warnings::Warnings;
use crate::calibration::{CalibrationMethod, MethodInput, MethodOutput, StylusInput, tcp_stacked};
use crate::error::Result;
use crate::math::{Mat3, Vec3};
use crate::touchlog::{TouchKind, TouchLog};

/// Manual alignment on a fixed point (`point` rows).
#[derive(Debug, Clone, Copy)]
pub struct FourPoint;

impl CalibrationMethod for FourPoint {
    fn name(&self) -> &'static str {
        "four-point"
    }

    fn summary(&self) -> &'static str {
        "`point` rows (tip aligned on a fixed point): t and the point together"
    }

    fn touch_kind(&self) -> TouchKind {
        TouchKind::Point
    }

    fn solve(&self, input: &MethodInput<'_>, _warnings: &mut Warnings) -> Result<MethodOutput> {
        let styli = input
            .styli
            .iter()
            .map(|s| four_point_stylus(input.log, s, input.options.point_sigma, input.options.reports))
            .collect::<Result<Vec<_>>>()?;
        Ok(MethodOutput {
            styli,
            shared_sphere_center: None,
            shared_station_centers: Vec::new(),
        })
    }
}

fn four_point_stylus(
    log: &TouchLog,
    stylus: &StylusInput<'_>,
    point_sigma: Option<f64>,
    reports: bool,
) -> Result<StylusCalibration> {
    let name = log.styli[stylus.index].name.clone();
    let groups = &stylus.groups;
    let rows = || groups.iter().flat_map(|g| g.start..g.end);
    let (tcp, point) = tcp_stacked::solve(rows().map(|i| (log.rotations[i], log.positions[i])))
        .ok_or_else(|| degenerate_design(&name))?;
    let rotations: Vec<Mat3> = rows().map(|i| log.rotations[i]).collect();
    let m_inv =
        tcp_stacked::t_information_inverse(&rotations).ok_or_else(|| degenerate_design(&name))?;
    // A touch's tip and its residual: the one formula of the reports and the RMS.
    let tip_of = |i: usize| log.rotations[i] * tcp + log.positions[i];
    let residual = |tip: &Vec3| (tip - point).norm();
    let mut residuals = Vec::new();
    let mut group_reports = Vec::new();
    let mut ssr = 0.0;
    for (gi, g) in groups.iter().enumerate() {
        let mut sum = 0.0;
        let mut implied_point = Vec3::zeros();
        for i in g.start..g.end {
            let tip = tip_of(i);
            let e = residual(&tip);
            implied_point += tip;
            sum += e * e;
            if reports {
                residuals.push(TouchResidual {
                    line: log.lines[i],
                    group: gi,
                    residual: e,
                });
            }
        }
        ssr += sum;
        let closure = if g.len() == 1 {
            sum.sqrt()
        } else {
            (implied_point / g.len() as f64 - point).norm()
        };
        if !reports {
            continue;
        }
        group_reports.push(GroupReport {
            label: g.label.clone(),
            line: log.group_line(g),
            station: g.station,
            touches: g.len(),
            center: None,
            radius: None,
            rms_residual: (sum / g.len() as f64).sqrt(),
            condition: None,
            cap_half_angle: None,
            closure: Some(closure),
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
        rms_residual: if reports {
            rms(residuals.iter().map(|r| r.residual))
        } else {
            rms(rows().map(|i| residual(&tip_of(i))))
        },
        reference_point: point,
        stations: groups
            .first()
            .map(|g| crate::calibration::StationPoint {
                station: g.station,
                name: log.stations[g.station].name.clone(),
                point,
                covariance: None,
            })
            .into_iter()
            .collect(),
        rho: None,
        radius: None,
        groups: group_reports,
        residuals,
        design: stylus.design.clone(),
        covariance_from_scatter: m_inv * variance,
        dof_from_scatter: dof,
        consistency: point_sigma.and_then(|sigma| Consistency::chi_square_test(ssr, dof, sigma)),
        misfit: None,
        misfit_included: false,
    })
}
