//! The seam every calibration method plugs into: the [`CalibrationMethod`] trait, what
//! the driver hands a method ([`MethodInput`]) and what it gets back ([`MethodOutput`]),
//! and [`Method`], the registered handle by which the CLI, the reports and the studies name
//! a registered method.

use super::group_fit::GroupSphere;
use super::pose_design::PoseDesign;
use super::result::{Calibration, StationPoint, StylusCalibration};
use super::warnings::Warnings;
use super::{CalibrationOptions, SphereFit, methods::METHODS};
use crate::error::Result;
use crate::math::{Mat3, Vec3};
use crate::registry::{Registered, Registry};
use crate::touchlog::{Group, TouchKind, TouchLog};

/// A TCP calibration method: one file under `calibration/methods/`, one line in
/// [`METHODS`].
///
/// A method solves a whole log at once (every stylus it calibrates), so that a method
/// can share unknowns between styli (`joint` has one sphere centre for all) or add its
/// own (a robot identification adds the kinematic parameters). The driver
/// ([`super::calibrate`]) has already checked the groups, fitted every sphere group once
/// (with [`CalibrationMethod::group_fit`]), analysed each stylus's pose design and
/// rejected designs that cannot determine a TCP; after the method it flags outliers in
/// the per-touch residuals.
pub trait CalibrationMethod: Sync + Send + std::panic::RefUnwindSafe + 'static {
    /// The name used on the command line, in scenarios and in results (`joint`).
    fn name(&self) -> &'static str;

    /// One line for `--help` and the docs: what the method does.
    fn summary(&self) -> &'static str;

    /// Which rows the method uses: `sphere` touches or `point` alignments.
    fn touch_kind(&self) -> TouchKind;

    /// Whether the user's `--sphere-fit` choice changes the result (the two-step methods),
    /// so that the reports name it.
    fn uses_sphere_fit(&self) -> bool {
        false
    }

    /// The sphere fit the driver runs on every sphere group before the method (for the
    /// cap check and the method's own use) (default: the user's `--sphere-fit`).
    fn group_fit(&self, options: &CalibrationOptions) -> SphereFit {
        options.sphere_fit
    }

    /// Whether the method calibrates a log with more than one station (one centre or
    /// reference point per station) (default: false: the driver rejects such a log,
    /// naming the stations and the methods that can).
    fn multi_station(&self) -> bool {
        false
    }

    /// Applies the `VARIANT` of a study's `METHOD:VARIANT` name to `options`. The default
    /// reads a sphere fit (`virtual-reference:geometric`).
    ///
    /// # Errors
    /// A message naming the unknown variant and the known ones.
    fn apply_variant(&self, variant: &str, options: &mut CalibrationOptions) -> Result<(), String> {
        options.sphere_fit = variant.parse()?;
        Ok(())
    }

    /// Solves every stylus of `input`, appending warnings about the data to `warnings`.
    ///
    /// # Errors
    /// [`crate::Error::Degenerate`] when the data cannot determine the result,
    /// [`crate::Error::NotConverged`] when an iterative solver fails.
    fn solve(&self, input: &MethodInput<'_>, warnings: &mut Warnings) -> Result<MethodOutput>;

    /// Whether [`CalibrationMethod::derive`] can give a result: then the driver keeps
    /// this method's results on a log for the next calibrations of the same log
    /// ([`super::calibrate_sharing`]; default: false).
    fn derives(&self) -> bool {
        false
    }

    /// This method's result with `options`, derived without solving from `kept`, its
    /// result on the same log with `kept_options` (the same method), when the two are
    /// one computation: exactly what [`super::calibrate`] would return. `None` (the
    /// default) when it has to solve. `joint` derives its radius modes from each other
    /// when both keep every `ρ` free.
    fn derive(
        &self,
        kept: &Calibration,
        kept_options: &CalibrationOptions,
        options: &CalibrationOptions,
    ) -> Option<Calibration> {
        let _ = (kept, kept_options, options);
        None
    }
}

/// One sphere group of a stylus with the driver's fit of it.
#[derive(Debug, Clone)]
pub struct FittedGroup<'a> {
    /// The group in the log.
    pub group: &'a Group,
    /// Its sphere fit (centre = the group's virtual reference point `P_i`).
    pub fit: GroupSphere,
    /// The inverse information matrix of the centre (`None` when singular), per unit
    /// noise variance, m²/m².
    pub info_inv: Option<Mat3>,
    /// Sum of the squared touch residuals of the fit, m².
    pub ssr: f64,
    /// Half-angle of the cap the touches cover, radians.
    pub cap_half_angle: f64,
}

/// One stylus as the driver prepared it for a method.
#[derive(Debug, Clone)]
pub struct StylusInput<'a> {
    /// Index into [`TouchLog::styli`].
    pub index: usize,
    /// Its groups of the method's kind, in order of first appearance.
    pub groups: Vec<&'a Group>,
    /// The sphere fit of each of `groups` (empty for `point` methods).
    pub fits: Vec<FittedGroup<'a>>,
    /// The quality of its orientation set (already checked to determine a TCP).
    pub design: PoseDesign,
}

impl StylusInput<'_> {
    /// `ρ = sphere radius + ball radius` when both are known, metres.
    pub fn known_rho(&self, log: &TouchLog) -> Option<f64> {
        known_rho(log, self.index)
    }
}

/// `ρ = sphere radius + ball radius` of `log`'s stylus `stylus` when both are known,
/// metres: at the first station (the only one of a one-station log).
pub fn known_rho(log: &TouchLog, stylus: usize) -> Option<f64> {
    known_rho_at(log, stylus, 0)
}

/// `ρ = sphere radius + ball radius` of `log`'s stylus `stylus` on the sphere at
/// `station` ([`TouchLog::sphere_radius_of`]) when both are known, metres.
pub fn known_rho_at(log: &TouchLog, stylus: usize, station: usize) -> Option<f64> {
    Some(log.sphere_radius_of(station)? + log.styli[stylus].ball_radius?)
}

/// What a method gets: the log, the options and every stylus it is to calibrate.
#[derive(Debug)]
pub struct MethodInput<'a> {
    /// The touch log being calibrated (SI units, grouped).
    pub log: &'a TouchLog,
    /// The user's options.
    pub options: &'a CalibrationOptions,
    /// The styli that have rows of the method's kind, in order of first appearance (as
    /// the driver prepared them, or kept them from an earlier method).
    pub styli: &'a [StylusInput<'a>],
}

/// What a method returns.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodOutput {
    /// One result per stylus of [`MethodInput::styli`], in the same order.
    pub styli: Vec<StylusCalibration>,
    /// The sphere centre shared by every stylus, when the method estimates one and the
    /// log has one station (metres).
    pub shared_sphere_center: Option<Vec3>,
    /// The sphere centres shared by every stylus, one per station touched, when the method
    /// estimates them (one entry for a one-station log).
    pub shared_station_centers: Vec<StationPoint>,
}

/// A registered calibration method, by name: `"joint".parse::<Method>()`,
/// [`Method::all`], [`Method::get`] for its implementation.
pub type Method = Registered<dyn CalibrationMethod>;

impl Registry for dyn CalibrationMethod {
    const KIND: &'static str = "method";
    fn entries() -> &'static [&'static Self] {
        METHODS
    }
    fn entry_name(&self) -> &'static str {
        self.name()
    }
    fn entry_summary(&self) -> &'static str {
        self.summary()
    }
}

impl Registered<dyn CalibrationMethod> {
    /// Which rows the method uses.
    pub fn touch_kind(self) -> TouchKind {
        self.get().touch_kind()
    }

    /// Whether the method uses `sphere` rows (otherwise `point` rows).
    pub fn uses_sphere(self) -> bool {
        self.touch_kind() == TouchKind::Sphere
    }

    /// Whether the `--sphere-fit` choice matters to the method.
    pub fn uses_sphere_fit(self) -> bool {
        self.get().uses_sphere_fit()
    }
}

impl Default for Registered<dyn CalibrationMethod> {
    /// `joint`, the most accurate method on sphere data.
    fn default() -> Self {
        Method::by_name("joint").expect("the joint method is registered")
    }
}
