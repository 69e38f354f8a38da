//! `virtual-reference`: the paper's method. A sphere fit per group gives the group's
//! virtual reference point `P_i`; eq. 21's consecutive differences
//! `(R_i − R_{i+1})·t = P_{i+1} − P_i`, solved by least squares, give `t`.

use crate::calibration::two_step::{TwoStepSolve, calibrate_two_step};
use crate::calibration::warnings::Warnings;
use crate::calibration::{CalibrationMethod, MethodInput, MethodOutput, tcp_virtual_reference};
use crate::error::Result;
use crate::math::{Mat3, Vec3};
use crate::touchlog::TouchKind;

/// The paper's two steps: sphere fit per group, then eq. 21.
#[derive(Debug, Clone, Copy)]
pub struct VirtualReference;

impl CalibrationMethod for VirtualReference {
    fn name(&self) -> &'static str {
        "virtual-reference"
    }

    fn summary(&self) -> &'static str {
        "the paper: a sphere fit per group gives its virtual reference point P_i; eq. 21's consecutive differences (R_i − R_{i+1})·t = P_{i+1} − P_i, least squares"
    }

    fn touch_kind(&self) -> TouchKind {
        TouchKind::Sphere
    }

    fn uses_sphere_fit(&self) -> bool {
        true
    }

    fn solve(&self, input: &MethodInput<'_>, warnings: &mut Warnings) -> Result<MethodOutput> {
        calibrate_two_step(input, &Eq21, warnings)
    }
}

/// Eq. 21 with the reference point as the mean of `R_i·t + P_i`.
struct Eq21;

impl TwoStepSolve for Eq21 {
    fn solve(&self, pairs: &[(Mat3, Vec3)]) -> Option<(Vec3, Vec3, Vec<Mat3>)> {
        let t = tcp_virtual_reference::solve(pairs.iter().copied())?;
        let c = pairs.iter().map(|(r, p)| r * t + p).sum::<Vec3>() / pairs.len() as f64;
        let k = tcp_virtual_reference::coefficients_of(pairs.len(), |i| pairs[i].0)?;
        Some((t, c, k))
    }
}
