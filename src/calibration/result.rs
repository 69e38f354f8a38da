//! What a calibration returns: per stylus the TCP with its covariance, the per-group and
//! per-touch residuals and the pose design; for the whole log the warnings.

use super::SphereFit;
use super::consistency::{BetweenGroupMisfit, Consistency};
use super::method::Method;
use super::outliers::{Outlier, RobustRefit};
use super::pose_design::PoseDesign;
use crate::math::{Mat3, Vec3};

/// What a method found for one group.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupReport {
    /// The group's label.
    pub label: String,
    /// The line of its first touch (0 when not from a file).
    pub line: u64,
    /// Index of its station (into [`crate::touchlog::TouchLog::stations`]).
    pub station: usize,
    /// The number of touches (rows).
    pub touches: usize,
    /// The group's virtual reference point `P_i` (sphere methods), metres.
    pub center: Option<Vec3>,
    /// The fitted (or used) radius `ρ` of the flange-point sphere, metres.
    pub radius: Option<f64>,
    /// Root mean square of the group's touch residuals, metres.
    pub rms_residual: f64,
    /// Condition number of the group's fit (sphere methods).
    pub condition: Option<f64>,
    /// Half-angle of the cap the touches cover, radians (sphere methods).
    pub cap_half_angle: Option<f64>,
    /// How far this group on its own disagrees with the result, metres: `|R_i·t + P_i − c|`
    /// with `P_i` the group's own estimate (its sphere fit's centre; for a `point` group
    /// the mean of its flange positions carried through `t`) and `c` the calibration's
    /// reference point. `None` when the group has no estimate of its own.
    pub closure: Option<f64>,
    /// Iterations of an iterative fit.
    pub iterations: Option<usize>,
}

/// A method's estimate of one station's sphere centre (or reference point).
#[derive(Debug, Clone, PartialEq)]
pub struct StationPoint {
    /// Index into [`crate::touchlog::TouchLog::stations`].
    pub station: usize,
    /// The station's name.
    pub name: String,
    /// The point in the base frame, metres.
    pub point: Vec3,
    /// Its covariance, m² (`None` when unknown or not computed: `virtual-reference`,
    /// `four-point`, and `stacked` on a one-station log).
    pub covariance: Option<Mat3>,
}

impl StationPoint {
    /// Standard deviations of the point's components, metres, when known.
    pub fn std(&self) -> Option<Vec3> {
        self.covariance
            .map(|c| c.diagonal().map(|v| v.max(0.0).sqrt()))
    }
}

/// The residual of one touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchResidual {
    /// Its line in the file (0 when not from a file).
    pub line: u64,
    /// Index into [`StylusCalibration::groups`].
    pub group: usize,
    /// The residual, metres: distance from the fitted sphere (sphere methods) or the
    /// length of the misfit `R·t + p − q` (four-point).
    pub residual: f64,
}

/// How a method that can hold or estimate `ρ` (`joint`) treated one stylus's radius, and
/// what the touches say about the effective radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiusEstimate {
    /// Whether `ρ` was estimated from the touches (true) or held at the nominal sphere +
    /// ball radius (false).
    pub free: bool,
    /// Whether [`super::RadiusMode::Auto`] made the choice.
    pub auto: bool,
    /// The nominal `ρ` = sphere + ball radius, metres, when both are known.
    pub nominal: Option<f64>,
    /// The effective `ρ` estimated with every radius free, metres (`None` when no free
    /// fit was made or it failed: `--radius nominal`, or a singular free fit).
    pub effective: Option<f64>,
    /// The standard deviation of [`RadiusEstimate::effective`], metres (`None` when
    /// unknown).
    pub effective_std: Option<f64>,
    /// The free fit's multiple correlation of `ρ` with the TCP
    /// ([`super::tcp_joint::JointSolver::rho_tcp_correlation`]; `None` without a free
    /// fit): what [`super::RadiusMode::Auto`] decides by.
    pub tcp_correlation: Option<f64>,
}

impl RadiusEstimate {
    /// The effective overtravel: nominal − effective `ρ`, metres (positive when the
    /// touches stop inside the nominal sphere), when both are known. Compare with its
    /// physical sources: the mean pretravel at the pattern's directions, `v·Δt/2` of the
    /// servo cycle plus `v·t` of the latency, and with `after_stop` the stopping distance
    /// `v²/(2a)`.
    pub fn overtravel(&self) -> Option<f64> {
        Some(self.nominal? - self.effective?)
    }

    /// The standard uncertainty of [`RadiusEstimate::overtravel`], metres (the nominal
    /// radius taken as exact).
    pub fn overtravel_std(&self) -> Option<f64> {
        self.overtravel().and(self.effective_std)
    }
}

/// The calibration of one stylus.
#[derive(Debug, Clone, PartialEq)]
pub struct StylusCalibration {
    /// The stylus's name.
    pub name: String,
    /// The TCP in the flange frame, metres.
    pub tcp: Vec3,
    /// Its covariance, m²: from the touches' scatter, plus the between-group misfit when
    /// the consistency test rejects the model ([`StylusCalibration::misfit_included`]).
    /// Not finite when nothing is left to estimate the noise.
    pub covariance: Mat3,
    /// Degrees of freedom of the variance that scaled [`StylusCalibration::covariance`]
    /// (the scatter's, or the misfit's `3n − 6` once it is included); the 95 % region
    /// uses `F(3, dof)`.
    pub dof: usize,
    /// The covariance from the touches' scatter alone, m².
    pub covariance_from_scatter: Mat3,
    /// Degrees of freedom of the scatter's variance.
    pub dof_from_scatter: usize,
    /// Whether the groups agree as well as their scatter says (`None` where the data
    /// allow no test).
    pub consistency: Option<Consistency>,
    /// The random-effects model of the groups' disagreement (`None` where it cannot be
    /// estimated).
    pub misfit: Option<BetweenGroupMisfit>,
    /// Whether [`StylusCalibration::covariance`] includes the misfit (the test found one:
    /// `p < INCLUDE_MISFIT_P`).
    pub misfit_included: bool,
    /// Root mean square of the touch residuals, metres.
    pub rms_residual: f64,
    /// The reference point in the base frame: the sphere centre (sphere methods) or the
    /// pin point (four-point), metres; on a multi-station log the one of the stylus's
    /// first station ([`StylusCalibration::stations`] has them all).
    pub reference_point: Vec3,
    /// The reference point of every station the stylus touched, in the log's station
    /// order (`joint`: the shared centres; `stacked`: its own reference points).
    pub stations: Vec<StationPoint>,
    /// The radius `ρ` = sphere + ball (fitted mean or known), metres.
    pub rho: Option<f64>,
    /// Whether the method held or estimated `ρ` and the effective radius it found
    /// (`joint`; `None` for the methods that have no choice).
    pub radius: Option<RadiusEstimate>,
    /// Per-group results, in order of first appearance (empty without
    /// [`super::CalibrationOptions::reports`]).
    pub groups: Vec<GroupReport>,
    /// Per-touch residuals, in log order within each group (what the outlier warnings
    /// read; empty without [`super::CalibrationOptions::reports`]).
    pub residuals: Vec<TouchResidual>,
    /// The quality of the orientation set.
    pub design: PoseDesign,
}

impl StylusCalibration {
    /// Standard deviations of the TCP components, metres (not finite when unknown).
    pub fn std(&self) -> Vec3 {
        self.covariance.diagonal().map(|v| v.max(0.0).sqrt())
    }

    /// Standard deviations from the touches' scatter alone, metres.
    pub fn std_from_scatter(&self) -> Vec3 {
        self.covariance_from_scatter
            .diagonal()
            .map(|v| v.max(0.0).sqrt())
    }

    /// Whether the uncertainty is known (finite and estimated from at least one degree of
    /// freedom).
    pub fn uncertainty_known(&self) -> bool {
        self.dof > 0 && self.covariance.iter().all(|v| v.is_finite())
    }

    /// Whether `point` lies in the 95 % coverage region of the estimate (an ellipsoid
    /// from the covariance, scaled for the residual degrees of freedom).
    pub fn covers_95(&self, point: &Vec3) -> bool {
        let d = point - self.tcp;
        let Some(ch) = self.covariance.cholesky() else {
            return false;
        };
        let m2 = d.dot(&ch.solve(&d));
        m2 <= crate::stats::coverage_radius_squared(0.95, 3, self.dof)
    }
}

/// The result of a calibration.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The method used.
    pub method: Method,
    /// The sphere fit of the groups, when the method's result depends on it (the two-step
    /// methods; see [`Method::uses_sphere_fit`]).
    pub sphere_fit: Option<SphereFit>,
    /// One result per calibrated stylus, in order of first appearance.
    pub styli: Vec<StylusCalibration>,
    /// The sphere centre shared by every stylus, when the method estimates one (`joint`)
    /// and the log has one station, metres.
    pub sphere_center: Option<Vec3>,
    /// The sphere centres shared by every stylus, one per station, when the method
    /// estimates them (`joint`; one entry for a one-station log).
    pub station_centers: Vec<StationPoint>,
    /// Warnings about the data, each naming the stylus, group or line and with numbers.
    pub warnings: Vec<String>,
    /// What the outlier test flags ([`super::outliers`]; each also a warning).
    pub outliers: Vec<Outlier>,
    /// The lines the user excluded (`calibrate --exclude`), ascending; the calibration
    /// never saw them.
    pub excluded_lines: Vec<u64>,
    /// What the robust refit removed, when asked for ([`super::CalibrationOptions::robust`]).
    pub robust: Option<RobustRefit>,
    /// The header that would read the log's columns correctly when another orientation
    /// convention or position unit fits significantly better
    /// ([`super::convention`]; the changed columns in the file's order, e.g.
    /// `roll_deg,pitch_deg,yaw_deg`); `None` when the columns as given fit best or the
    /// detection was off.
    pub suspected_convention: Option<String>,
}

impl Calibration {
    /// The result of a stylus by name.
    pub fn stylus(&self, name: &str) -> Option<&StylusCalibration> {
        self.styli.iter().find(|s| s.name == name)
    }
}

/// Root mean square of `values` (0 for none).
pub(crate) fn rms(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
    if n == 0 { 0.0 } else { (sum / n as f64).sqrt() }
}
