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
use crate::math::{Mat3, Vec3, to_mm};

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

/// The free-radius fit of the locating touches: the check on the located centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeRadiusFit {
    /// The fitted radius, metres (about the sphere plus ball radius; pretravel shrinks
    /// it by micrometres).
    pub radius: f64,
    /// RMS distance of the flange positions from the free-radius sphere, metres.
    pub rms: f64,
}

/// What the locating fit found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocatedCenter {
    /// The sphere centre, base frame, metres: `fitted + R·tcp`.
    pub center: Vec3,
    /// RMS distance of the flange positions from the known-radius sphere, metres.
    pub rms: f64,
    /// The free-radius fit of the same positions (the check on the radius); `None`
    /// when it does not converge although the known-radius fit did.
    pub free: Option<FreeRadiusFit>,
}

/// The sphere centre from the locating touches: flange positions `flange` (base frame,
/// metres) recorded at one flange orientation `rotation` by a stylus with nominal ball
/// centre `tcp` (flange frame, metres), on a sphere of radius `radius` (sphere plus ball
/// radius, metres). The one locating fit of the project: the recorder answers a
/// `# locate:` request with it and the simulator locates with it.
///
/// # Errors
/// [`Error::Degenerate`] when `radius` is not a positive number, with fewer than
/// [`MIN_LOCATE_TOUCHES`] positions, when the known-radius fit fails (coplanar
/// touches), or when the free radius differs from `radius` by more than half of it (the
/// touches are not on one sphere); [`Error::NotConverged`] when the known-radius fit
/// does not settle.
pub fn located_center(
    flange: &[Vec3],
    rotation: &Mat3,
    tcp: &Vec3,
    radius: f64,
) -> Result<LocatedCenter> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(Error::degenerate_data(format!(
            "the locating fit needs a positive radius (sphere + ball), got {radius} m"
        )));
    }
    if flange.len() < MIN_LOCATE_TOUCHES {
        return Err(Error::degenerate_data(format!(
            "locating needs at least {MIN_LOCATE_TOUCHES} touches, got {}",
            flange.len()
        )));
    }
    let known = fit_known_radius(flange, radius)?;
    let free = fit_geometric(flange).ok().map(|f| FreeRadiusFit {
        radius: f.sphere.radius,
        rms: f.sphere.rms(flange),
    });
    if let Some(f) = free {
        if (f.radius - radius).abs() > 0.5 * radius {
            return Err(Error::degenerate_data(format!(
                "the locating touches are not on one sphere: free-radius fit {:.3} mm, expected {:.3} mm",
                to_mm(f.radius),
                to_mm(radius)
            )));
        }
    }
    Ok(LocatedCenter {
        center: known.sphere.center + rotation * tcp,
        rms: known.sphere.rms(flange),
        free,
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
