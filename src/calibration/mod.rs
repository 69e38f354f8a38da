//! Calibration: from touches to TCPs, with uncertainty and diagnostics.
//!
//! Shared by simulated and real data. The methods (selected by [`Method`]):
//! - `virtual-reference` — the paper: a sphere fit per group gives the group's virtual
//!   reference point `P_i`, then eq. 21's consecutive differences give `t`;
//! - `stacked` — the same fits, then `[R_i  −I]·[t; c] = −P_i` for `t` and `c` together;
//! - `joint` — one nonlinear least-squares problem over every raw touch of every stylus
//!   with one shared sphere centre (the default);
//! - `four-point` — `point` rows (tip aligned on a fixed point) solved for `t` and the
//!   point, as robot controllers do it.
//!
//! [`calibrate`] runs a method on a [`crate::touchlog::TouchLog`] and returns a
//! [`Calibration`]. The allocation-free solvers behind it ([`tcp_virtual_reference`],
//! [`tcp_stacked`], [`tcp_joint`]) can be called directly on hot paths.

mod calibrate;
mod diagnostics;
pub mod group_fit;
pub mod levenberg_marquardt;
pub mod pose_design;
pub mod sphere_fit_algebraic;
pub mod sphere_fit_geometric;
pub mod tcp_joint;
pub mod tcp_stacked;
pub mod tcp_virtual_reference;
mod warnings;

pub use calibrate::calibrate;
pub use pose_design::PoseDesign;
pub use sphere_fit_algebraic::{JacobiOptions, Sphere};

use crate::math::{Mat3, Vec3};
use std::fmt;
use std::str::FromStr;

/// A TCP calibration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Method {
    /// The paper's two steps: sphere fit per group, then eq. 21.
    VirtualReference,
    /// Sphere fit per group, then the stacked solve for `t` and `c`.
    Stacked,
    /// One nonlinear least-squares problem over all touches (the default).
    #[default]
    Joint,
    /// Manual alignment on a fixed point (`point` rows).
    FourPoint,
}

impl Method {
    /// Every method.
    pub const ALL: [Method; 4] = [
        Method::VirtualReference,
        Method::Stacked,
        Method::Joint,
        Method::FourPoint,
    ];

    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::VirtualReference => "virtual-reference",
            Method::Stacked => "stacked",
            Method::Joint => "joint",
            Method::FourPoint => "four-point",
        }
    }

    /// Whether the method uses `sphere` rows (otherwise `point` rows).
    pub fn uses_sphere(self) -> bool {
        self != Method::FourPoint
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown method `{s}` (known: {})",
                    Method::ALL.map(Method::name).join(", ")
                )
            })
    }
}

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

/// How to calibrate.
#[derive(Debug, Clone, Copy, Default)]
pub struct CalibrationOptions {
    /// The method (default: `joint`).
    pub method: Method,
    /// The sphere fit of the two-step methods (default: `algebraic`).
    pub sphere_fit: SphereFit,
    /// Options of the Jacobi iteration (default: [`JacobiOptions::default`]).
    pub jacobi: JacobiOptions,
    /// `joint`: estimate `ρ_k` (sphere + effective ball radius) even when the radii are
    /// known. Pretravel, the servo tick and the stopping distance all shrink the
    /// effective radius, so holding the nominal one biases the TCP (default: false).
    pub estimate_radius: bool,
}

/// What a method found for one group.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupReport {
    /// The group's label.
    pub label: String,
    /// The line of its first touch (0 when not from a file).
    pub line: u64,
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
    /// How far this group disagrees with the result: `|R_i·t + P_i − c|` (metres).
    pub closure: f64,
    /// Iterations of an iterative fit.
    pub iterations: Option<usize>,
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

/// The calibration of one stylus.
#[derive(Debug, Clone, PartialEq)]
pub struct StylusCalibration {
    /// The stylus's name.
    pub name: String,
    /// The TCP in the flange frame, metres.
    pub tcp: Vec3,
    /// Its covariance, m².
    pub covariance: Mat3,
    /// Degrees of freedom of the residual variance behind the covariance.
    pub dof: usize,
    /// Root mean square of the touch residuals, metres.
    pub rms_residual: f64,
    /// The reference point in the base frame: the sphere centre (sphere methods) or the
    /// pin point (four-point), metres.
    pub reference_point: Vec3,
    /// The radius `ρ` = sphere + ball (fitted mean or known), metres.
    pub rho: Option<f64>,
    /// Per-group results, in order of first appearance.
    pub groups: Vec<GroupReport>,
    /// Per-touch residuals.
    pub residuals: Vec<TouchResidual>,
    /// The quality of the orientation set.
    pub design: PoseDesign,
}

impl StylusCalibration {
    /// Standard deviations of the TCP components, metres.
    pub fn std(&self) -> Vec3 {
        self.covariance.diagonal().map(|v| v.max(0.0).sqrt())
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
    /// The sphere fit used by a two-step method.
    pub sphere_fit: SphereFit,
    /// One result per calibrated stylus, in order of first appearance.
    pub styli: Vec<StylusCalibration>,
    /// The shared sphere centre of the joint method, metres.
    pub sphere_center: Option<Vec3>,
    /// Warnings about the data, each naming the stylus, group or line and with numbers.
    pub warnings: Vec<String>,
}

impl Calibration {
    /// The result of a stylus by name.
    pub fn stylus(&self, name: &str) -> Option<&StylusCalibration> {
        self.styli.iter().find(|s| s.name == name)
    }
}
