//! The located sphere centre the recorder answers to a `# locate:` request (protocol v1,
//! step 4; `docs/recorder-protocol.md`).
//!
//! The locating stage touches the sphere with one stylus at one flange orientation `R`.
//! At each trigger the ball centre `p + R·t` is at distance `ρ` (sphere radius + ball
//! radius) from the sphere centre `c`, so the flange positions `p` lie on a sphere of
//! radius `ρ` about `c − R·t`: a sphere fit of the flange positions with that radius
//! gives `f = c − R·t`, and the located centre is `c = f + R·t`, with `t` the stylus's
//! nominal TCP from the tool file (an error in `t` shifts the located centre by `R` times
//! that error, which the program's later targets share).
//!
//! **One function for program and recorder.** The program-generation side writes
//! `located_center(...)` in `src/program/locate.rs` for the simulator at the same time;
//! this one is built on the project's existing sphere fits
//! ([`crate::calibration::sphere_fit_geometric::fit_known_radius`], started from the
//! algebraic fit), with the same signature and the same centre
//! (`fit_known_radius(flange, radius).center + R·tcp`) and the same gross check on the
//! free radius (within half of `radius`); the lead is to make both use one of them.

use crate::calibration::sphere_fit_geometric::{fit_geometric, fit_known_radius};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};

/// The located centre and the fits behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocatedCenter {
    /// The sphere centre in the base frame, metres: `fitted + R·tcp`.
    pub center: Vec3,
    /// The rms distance of the flange positions from the fixed-radius sphere, metres.
    pub rms_fixed: f64,
    /// The free-radius fit of the same positions (a check on the radius): its radius and
    /// rms residual, metres; `None` when it cannot be made (fewer than 4 touches,
    /// coplanar, not converged).
    pub free: Option<(f64, f64)>,
}

/// The sphere centre located by the touches at flange positions `flange` (base frame,
/// metres) taken at the one flange orientation `rotation`, with the stylus's nominal TCP
/// `tcp` (flange frame, metres) and `radius` = sphere radius + ball radius (metres).
///
/// # Errors
/// [`Error::Degenerate`] when the fixed-radius fit cannot be made (fewer than 4 touches,
/// coplanar touches) or the free-radius fit's radius differs from `radius` by more than
/// half of it (the touches are not on one sphere); [`Error::NotConverged`] when the fit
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
    let fixed = fit_known_radius(flange, radius)?;
    let free = fit_geometric(flange)
        .ok()
        .map(|f| (f.sphere.radius, f.sphere.rms(flange)));
    if let Some((r, _)) = free {
        if (r - radius).abs() > 0.5 * radius {
            return Err(Error::degenerate_data(format!(
                "the locating touches are not on one sphere: free-radius fit {:.3} mm, expected {:.3} mm",
                crate::math::to_mm(r),
                crate::math::to_mm(radius)
            )));
        }
    }
    Ok(LocatedCenter {
        center: fixed.sphere.center + rotation * tcp,
        rms_fixed: fixed.sphere.rms(flange),
        free,
    })
}
