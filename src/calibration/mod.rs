//! Calibration: from touches to TCPs, with uncertainty and diagnostics.
//!
//! Shared by simulated and real data. A method is one type implementing
//! [`CalibrationMethod`], in one file under `methods/`, registered in one line of
//! [`methods::METHODS`]; the CLI, the reports and the studies find it there by name
//! ([`Method`]). The shipped methods:
//! - `virtual-reference` — the paper: a sphere fit per group gives the group's virtual
//!   reference point `P_i`, then eq. 21's consecutive differences give `t`;
//! - `stacked` — the same fits, then `[R_i  −I]·[t; c] = −P_i` for `t` and `c` together;
//! - `joint` — one nonlinear least-squares problem over every raw touch of every stylus
//!   with one shared sphere centre (the default), each stylus's effective radius
//!   estimated when the touches determine it ([`RadiusMode::Auto`]);
//! - `four-point` — `point` rows (tip aligned on a fixed point) solved for `t` and the
//!   point, as robot controllers do it.
//!
//! [`calibrate`] prepares a [`crate::touchlog::TouchLog`] once for every method (group
//! checks, one sphere fit per group, the pose design), runs the method and returns a
//! [`Calibration`]. The allocation-free solvers behind the methods
//! ([`tcp_virtual_reference`], [`tcp_stacked`], [`tcp_joint`]) can be called directly on
//! hot paths.
//!
//! ```
//! use tcpcal::calibration::{CalibrationOptions, Method, calibrate};
//! use tcpcal::math::vec_mm;
//! use tcpcal::touchlog::read_touch_log;
//!
//! // The paper's Table 1 orientations, noise-free, true TCP (−1.870, −0.023, 389.313) mm.
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/paper-table1-exact.csv");
//! let log = read_touch_log(path.as_ref())?;
//! let options = CalibrationOptions {
//!     method: "virtual-reference".parse::<Method>().expect("a registered method"),
//!     ..CalibrationOptions::default()
//! };
//! let calibration = calibrate(&log, &options)?;
//! let main = calibration.stylus("main").expect("calibrated");
//! assert!((main.tcp - vec_mm(-1.870, -0.023, 389.313)).norm() < 1e-9);
//! // The paper's table repeats one orientation: a warning says so.
//! assert!(calibration.warnings.iter().any(|w| w.contains("same orientation")));
//! # Ok::<(), tcpcal::Error>(())
//! ```

mod calibrate;
pub mod consistency;
pub mod convention;
mod diagnostics;
pub mod group_fit;
mod joint_radius;
pub mod levenberg_marquardt;
mod method;
pub mod methods;
pub mod outliers;
pub mod pose_design;
mod result;
pub mod sphere_fit_algebraic;
pub mod sphere_fit_geometric;
pub mod tcp_joint;
pub mod tcp_stacked;
pub mod tcp_virtual_reference;
pub mod tool_check;
mod two_step;
pub mod warnings;

pub use calibrate::{PreparedInputs, calibrate, calibrate_sharing, describe_test};
pub use convention::{Suspicion, suspect_convention};
pub use method::{
    CalibrationMethod, FittedGroup, Method, MethodInput, MethodOutput, StylusInput, known_rho_at,
};
pub use outliers::{Outlier, OutlierLocation, RobustRefit};
pub use pose_design::PoseDesign;
pub use result::{
    Calibration, GroupReport, RadiusEstimate, StationPoint, StylusCalibration, TouchResidual,
};
pub use sphere_fit_algebraic::{JacobiOptions, Sphere};

use std::fmt;
use std::str::FromStr;

/// The sphere fit of the two-step methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SphereFit {
    /// The paper's centred algebraic system, solved directly (the default).
    #[default]
    Algebraic,
    /// The same system solved by the paper's Jacobi iteration.
    Jacobi,
    /// Orthogonal-distance fit by Levenberg–Marquardt.
    Geometric,
    /// Orthogonal-distance fit of the centre with the known radius (sphere + ball).
    KnownRadius,
}

impl SphereFit {
    /// Every sphere fit.
    pub const ALL: [SphereFit; 4] = [
        SphereFit::Algebraic,
        SphereFit::Jacobi,
        SphereFit::Geometric,
        SphereFit::KnownRadius,
    ];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            SphereFit::Algebraic => "algebraic",
            SphereFit::Jacobi => "jacobi",
            SphereFit::Geometric => "geometric",
            SphereFit::KnownRadius => "known-radius",
        }
    }
}

impl fmt::Display for SphereFit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SphereFit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        SphereFit::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown sphere fit `{s}` (known: {})",
                    SphereFit::ALL.map(SphereFit::name).join(", ")
                )
            })
    }
}

/// Whether a method holds each stylus's `ρ` (sphere + ball radius) at its nominal value
/// or estimates it from the touches (the *effective* radius: pretravel, the servo tick
/// and the stopping distance all shrink it, so holding the nominal one biases the TCP by
/// about their sum along the stylus axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RadiusMode {
    /// Estimate `ρ` of each stylus when the touches determine it well enough, else hold
    /// the nominal one (when known) with a warning about the bias it may carry (the
    /// default). The criterion: a fit with every `ρ` free, then each stylus's `ρ` stays
    /// free when its multiple correlation with the stylus's TCP in that fit
    /// ([`tcp_joint::JointSolver::rho_tcp_correlation`]) is at most
    /// [`AUTO_MAX_RHO_TCP_CORRELATION`] and the free fit is not singular; otherwise it is
    /// held and the problem solved again. A stylus whose sphere or ball radius is unknown
    /// is always estimated.
    #[default]
    Auto,
    /// Hold `ρ` at sphere + ball radius when both are known; estimate it otherwise.
    Nominal,
    /// Estimate `ρ` even when the radii are known.
    Free,
}

/// [`RadiusMode::Auto`] keeps a stylus's `ρ` free when its multiple correlation with the
/// stylus's TCP in the free fit is at most this
/// ([`tcp_joint::JointSolver::rho_tcp_correlation`]; freeing `ρ` then multiplies the
/// TCP's variance along the stylus axis by at most `1/(1 − 0.99²)` ≈ 50).
///
/// The correlation depends on the touches' geometry only (not on the noise or the
/// robot's misfit), so the same pattern always gets the same choice. With the paper's
/// pattern (one pole touch and a ring of 4, 4 orientations) it is 0.946 at a 45° ring,
/// 0.982 at 30°, 0.993 at 20° and 0.998 at 10°. In the paper's cell (kinematic errors
/// off, 200 trials of `scenarios/studies/cap_coverage.toml`) the free radius is the
/// more accurate down to 30° (true error mean 0.0090 against 0.0195 mm at 45°; 0.0172
/// against 0.0171 mm at 30°), the nominal one below (0.017 against 0.036 mm at 20°,
/// 0.021 against 0.137 mm at 10°); the bound lies between 30° and 20°, where
/// `calibrate` also warns of a small cap (25°). At 30° the choice costs nothing on
/// average, and a held radius's bias grows with the overtravel (0.86 mm of TCP error at
/// 50 mm/s with `after_stop`), so the bound frees it there.
pub const AUTO_MAX_RHO_TCP_CORRELATION: f64 = 0.99;

impl RadiusMode {
    /// Every radius mode.
    pub const ALL: [RadiusMode; 3] = [RadiusMode::Auto, RadiusMode::Nominal, RadiusMode::Free];

    /// The name used on the command line (`--radius auto`).
    pub fn name(self) -> &'static str {
        match self {
            RadiusMode::Auto => "auto",
            RadiusMode::Nominal => "nominal",
            RadiusMode::Free => "free",
        }
    }
}

impl fmt::Display for RadiusMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for RadiusMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        RadiusMode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown radius mode `{s}` (known: {})",
                    RadiusMode::ALL.map(RadiusMode::name).join(", ")
                )
            })
    }
}

/// How to calibrate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationOptions {
    /// The method (default: `joint`).
    pub method: Method,
    /// The sphere fit of the two-step methods (default: `algebraic`).
    pub sphere_fit: SphereFit,
    /// Options of the Jacobi iteration (default: [`JacobiOptions::default`]).
    pub jacobi: JacobiOptions,
    /// Whether `ρ` is held or estimated by the methods that can do either (`joint`)
    /// (default: [`RadiusMode::Auto`]).
    pub radius: RadiusMode,
    /// `four-point`: the standard deviation of one alignment's tip position per axis,
    /// metres, when the user knows it; it allows a χ² consistency test, which the
    /// alignments alone cannot give (default: none).
    pub point_sigma: Option<f64>,
    /// Refit without the touches the outlier test locates, one at a time, worst first, at
    /// most a tenth of the touches (`calibrate --robust`; see [`calibrate`]) (default:
    /// off).
    pub robust: bool,
    /// Whether to check the log under the other plausible orientation conventions and
    /// position units ([`convention`]; the result's
    /// [`Calibration::suspected_convention`]) (default: true; a study's simulated logs
    /// are built in the right convention, so [`CalibrationOptions::from_spec`] sets it
    /// false).
    pub detect_convention: bool,
    /// Whether to run the outlier test ([`outliers`]; the result's
    /// [`Calibration::outliers`] and their warnings) (default: true; a study reads only
    /// TCPs and covariances, so [`CalibrationOptions::from_spec`] sets it false).
    pub diagnose_outliers: bool,
    /// Whether the result's [`Calibration::warnings`] are written (default: true; a
    /// study reads none, so [`CalibrationOptions::from_spec`] sets it false and no
    /// message is formatted).
    pub warning_texts: bool,
    /// Whether the result carries its per-group reports and per-touch residuals
    /// ([`StylusCalibration::groups`], [`StylusCalibration::residuals`]) (default: true;
    /// a study reads only TCPs, covariances and tests, so
    /// [`CalibrationOptions::from_spec`] sets it false and both are empty). Every
    /// estimate, covariance, test and RMS is the same either way.
    pub reports: bool,
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            method: Method::default(),
            sphere_fit: SphereFit::default(),
            jacobi: JacobiOptions::default(),
            radius: RadiusMode::default(),
            point_sigma: None,
            detect_convention: true,
            robust: false,
            diagnose_outliers: true,
            warning_texts: true,
            reports: true,
        }
    }
}

impl CalibrationOptions {
    /// The options a study's method name stands for: `METHOD` or `METHOD:VARIANT`, where
    /// the variant is a sphere fit (`virtual-reference:geometric`) or a method's own
    /// ([`CalibrationMethod::apply_variant`], e.g. `joint:free-radius`).
    ///
    /// # Errors
    /// A message naming the unknown method or variant and the known ones.
    pub fn from_spec(spec: &str) -> Result<Self, String> {
        let (name, variant) = spec.split_once(':').unwrap_or((spec, "algebraic"));
        let method: Method = name.parse()?;
        let mut options = CalibrationOptions {
            method,
            detect_convention: false,
            diagnose_outliers: false,
            warning_texts: false,
            reports: false,
            ..CalibrationOptions::default()
        };
        method.get().apply_variant(variant, &mut options)?;
        Ok(options)
    }
}
