//! Locating the sphere: the centre the locating stage's touches give (recorder protocol,
//! item 4), shared by the recorder and the simulator.
//!
//! The locating touches of one stylus are made at one flange orientation `R`, so the
//! recorded flange positions `p_i = b_i − R·t` lie on a sphere of radius `ρ` (sphere
//! plus ball radius) about `c − R·t` (`t` the stylus's nominal ball centre in the flange
//! frame, `c` the sphere centre). A known-radius fit of the `p_i` gives that centre;
//! `c = fitted + R·t`. A free-radius fit is the check: its radius should be `ρ` within a
//! fraction of a millimetre (pretravel shrinks it by micrometres).

use crate::calibration::sphere_fit_geometric::{fit_geometric, fit_known_radius};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};

/// The default bound on the located centre's distance from the nominal one, metres.
///
/// 5 mm: the locating touches start the stand-off (default 5 mm) before the nominal
/// surface and search 3 mm past it, so a sphere displaced by more than a few
/// millimetres is missed or touched far from the planned spots; and a user who knows
/// the sphere's position to "a few millimetres" (issue 14) is inside it. A fit farther
/// away than this is a wrong part or a wrong `sphere.center_mm`, not a located sphere.
pub const DEFAULT_MAX_SHIFT: f64 = 5e-3;

/// The fewest locating touches that determine a centre with a check.
pub const MIN_LOCATE_TOUCHES: usize = 4;

/// What the locating fit found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocatedCenter {
    /// The sphere centre, base frame, metres.
    pub center: Vec3,
    /// The radius of the free-radius fit of the flange positions, metres (the check:
    /// about the sphere plus ball radius).
    pub free_radius: f64,
    /// RMS residual of the known-radius fit, metres.
    pub rms: f64,
}

/// The sphere centre from the locating touches: flange positions `flange` (base frame,
/// metres) recorded at one flange orientation `rotation` by a stylus with nominal ball
/// centre `tcp` (flange frame, metres), on a sphere of radius `radius` (sphere plus ball
/// radius, metres).
///
/// # Errors
/// [`Error::Degenerate`] with fewer than [`MIN_LOCATE_TOUCHES`] positions, when a fit
/// fails, or when the free radius differs from `radius` by more than half of it (the
/// touches are not on one sphere).
pub fn located_center(
    flange: &[Vec3],
    rotation: &Mat3,
    tcp: &Vec3,
    radius: f64,
) -> Result<LocatedCenter> {
    if flange.len() < MIN_LOCATE_TOUCHES {
        return Err(Error::degenerate_data(format!(
            "locating needs at least {MIN_LOCATE_TOUCHES} touches, got {}",
            flange.len()
        )));
    }
    let known = fit_known_radius(flange, radius)?;
    let free = fit_geometric(flange)?;
    if (free.sphere.radius - radius).abs() > 0.5 * radius {
        return Err(Error::degenerate_data(format!(
            "the locating touches are not on one sphere: free-radius fit {:.3} mm, expected {:.3} mm",
            free.sphere.radius * 1e3,
            radius * 1e3
        )));
    }
    let rms = (flange
        .iter()
        .map(|p| ((p - known.sphere.center).norm() - radius).powi(2))
        .sum::<f64>()
        / flange.len() as f64)
        .sqrt();
    Ok(LocatedCenter {
        center: known.sphere.center + rotation * tcp,
        free_radius: free.sphere.radius,
        rms,
    })
}

/// Whether `located` is within `max_shift` (metres) of `nominal`; the error says how
/// far it is otherwise.
///
/// # Errors
/// [`Error::Degenerate`] naming both distances.
pub fn check_shift(located: &Vec3, nominal: &Vec3, max_shift: f64) -> Result<Vec3> {
    let shift = located - nominal;
    if shift.norm() > max_shift {
        return Err(Error::degenerate_data(format!(
            "the located sphere centre is {:.3} mm from the nominal one, more than max_shift_mm = {:.3}",
            shift.norm() * 1e3,
            max_shift * 1e3
        )));
    }
    Ok(shift)
}
