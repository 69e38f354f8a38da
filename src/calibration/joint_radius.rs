//! The joint method's choice of each stylus's radius ([`RadiusMode`]): hold the nominal
//! `ρ`, estimate it, or (`auto`) estimate it where a free fit shows that the touches
//! determine it ([`AUTO_MAX_RHO_TCP_CORRELATION`]) and hold it elsewhere with a warning;
//! and what the free fit says about the effective radius ([`RadiusEstimate`]).

use super::tcp_joint::{JointFailure, JointSolution, JointSolver, JointState, JointTouch};
use super::warnings::Warnings;
use super::{AUTO_MAX_RHO_TCP_CORRELATION, Calibration, MethodInput, RadiusEstimate, RadiusMode};

/// `Σ e² / (touches − unknowns)` of a solution (NaN without residual degrees of freedom).
pub(crate) fn residual_variance(solution: &JointSolution, touches: usize) -> f64 {
    match touches.saturating_sub(solution.unknowns) {
        0 => f64::NAN,
        dof => solution.cost / dof as f64,
    }
}

/// One stylus's `ρ` in a fit where it was free.
#[derive(Debug, Clone, Copy)]
struct FreeRho {
    /// The estimate, metres.
    rho: f64,
    /// Its standard deviation, metres (NaN without residual degrees of freedom).
    std: f64,
    /// Its multiple correlation with the stylus's TCP (`None` when singular).
    correlation: Option<f64>,
}

impl FreeRho {
    /// Stylus `k`'s free `ρ` in `solver`'s last solution (`solution`, at `state`).
    fn of(
        solver: &JointSolver,
        state: &JointState,
        solution: &JointSolution,
        k: usize,
        touches: usize,
    ) -> Self {
        let variance = residual_variance(solution, touches);
        let info = solver.rho_information_inverse(k, state).unwrap_or(f64::NAN);
        FreeRho {
            rho: state.rho[k],
            std: (variance * info).max(0.0).sqrt(),
            correlation: solver.rho_tcp_correlation(k, state),
        }
    }

    /// Whether the touches determine `ρ` well enough for [`RadiusMode::Auto`] to free it.
    fn determined(&self) -> bool {
        self.correlation
            .is_some_and(|r| r <= AUTO_MAX_RHO_TCP_CORRELATION)
    }
}

/// Solves with each stylus's `ρ` held or free as [`RadiusMode`] says: `Nominal` holds every
/// known one; `Free` frees all; `Auto` solves with all free, then holds the known `ρ` of
/// each stylus whose free `ρ` correlates with its TCP above
/// [`AUTO_MAX_RHO_TCP_CORRELATION`] (all of them when the free fit fails) and solves
/// again from the same start, with a warning per held stylus. Returns the state, the
/// solution and per stylus how its radius was treated.
///
/// # Errors
/// The [`JointFailure`] of the last solve.
pub(crate) fn solve_radii(
    input: &MethodInput<'_>,
    solver: &mut JointSolver,
    start: JointState,
    nominal: &[Option<f64>],
    touches: &[JointTouch],
    warnings: &mut Warnings,
) -> Result<(JointState, JointSolution, Vec<RadiusEstimate>), JointFailure> {
    let mode = input.options.radius;
    let held_where = |hold: &dyn Fn(usize) -> bool| {
        let mut s = start.clone();
        for (k, rho) in nominal.iter().enumerate() {
            if let Some(rho) = rho.filter(|_| hold(k)) {
                s.rho[k] = rho;
                s.rho_free[k] = false;
            }
        }
        s
    };
    let estimate = |k: usize, free: bool, fit: Option<FreeRho>| RadiusEstimate {
        free,
        auto: mode == RadiusMode::Auto && nominal[k].is_some(),
        nominal: nominal[k],
        effective: fit.map(|f| f.rho),
        effective_std: fit.map(|f| f.std).filter(|v| v.is_finite()),
        tcp_correlation: fit.and_then(|f| f.correlation),
    };
    if mode == RadiusMode::Nominal {
        let mut state = held_where(&|_| true);
        let solution = solver.solve(touches, &mut state)?;
        let radii = (0..nominal.len())
            .map(|k| {
                let fit = state.rho_free[k]
                    .then(|| FreeRho::of(solver, &state, &solution, k, touches.len()));
                estimate(k, state.rho_free[k], fit)
            })
            .collect();
        return Ok((state, solution, radii));
    }
    let mut state = start.clone();
    let first = solver.solve(touches, &mut state);
    let fits: Vec<Option<FreeRho>> = match &first {
        Ok(solution) => (0..nominal.len())
            .map(|k| Some(FreeRho::of(solver, &state, solution, k, touches.len())))
            .collect(),
        Err(_) => vec![None; nominal.len()],
    };
    let hold: Vec<bool> = (0..nominal.len())
        .map(|k| mode == RadiusMode::Auto && auto_holds(nominal[k], fits[k]))
        .collect();
    let radii = (0..nominal.len())
        .map(|k| estimate(k, !hold[k], fits[k]))
        .collect();
    if !hold.contains(&true) {
        let solution = first?;
        return Ok((state, solution, radii));
    }
    for (k, s) in input.styli.iter().enumerate().filter(|(k, _)| hold[*k]) {
        held_radius_warning(
            &input.log.styli[s.index].name,
            nominal[k],
            fits[k],
            warnings,
        );
    }
    let mut state = held_where(&|k| hold[k]);
    let solution = solver.solve(touches, &mut state)?;
    Ok((state, solution, radii))
}

/// Whether [`RadiusMode::Auto`] holds a stylus's `ρ` after the fit with every `ρ` free,
/// from what that fit found (`nominal` known, its `fit`).
fn auto_holds(nominal: Option<f64>, fit: Option<FreeRho>) -> bool {
    nominal.is_some() && !fit.is_some_and(|f| f.determined())
}

/// `kept`, a joint calibration made in radius mode `from`, as mode `to` gives it, when
/// the two are one solve: [`RadiusMode::Free`] and [`RadiusMode::Auto`] both fit with
/// every `ρ` free first, and when `Auto` then holds none the results differ only in
/// [`RadiusEstimate::auto`]. `None` when `to` needs a solve of its own (`Auto` holds a
/// radius, or either mode is `Nominal`).
pub(crate) fn derive_radius_mode(
    kept: &Calibration,
    from: RadiusMode,
    to: RadiusMode,
) -> Option<Calibration> {
    use RadiusMode::{Auto, Free};
    let radii = || kept.styli.iter().map(|s| s.radius);
    let every_free_fit = match (from, to) {
        _ if from == to => return Some(kept.clone()),
        // Auto's result is its free fit when it held no radius.
        (Auto, Free) => radii().all(|r| r.is_some_and(|r| r.free)),
        // Free's result is the fit Auto starts with: Auto keeps it unless it holds one.
        (Free, Auto) => radii().all(|r| {
            r.is_some_and(|r| {
                let fit = r.effective.map(|rho| FreeRho {
                    rho,
                    std: f64::NAN,
                    correlation: r.tcp_correlation,
                });
                r.free && !auto_holds(r.nominal, fit)
            })
        }),
        _ => false,
    };
    if !every_free_fit {
        return None;
    }
    let mut derived = kept.clone();
    for s in &mut derived.styli {
        if let Some(r) = &mut s.radius {
            r.auto = to == Auto && r.nominal.is_some();
        }
    }
    Some(derived)
}

/// The warning of a stylus whose `ρ` [`RadiusMode::Auto`] held at the nominal value.
fn held_radius_warning(
    name: &str,
    nominal: Option<f64>,
    fit: Option<FreeRho>,
    warnings: &mut Warnings,
) {
    let mm = |v: f64| v * 1e3;
    let why = match fit {
        Some(f) => {
            let overtravel = match (nominal, f.std.is_finite()) {
                (Some(n), true) => format!(
                    "; the free fit's effective overtravel {:.4} ± {:.4} mm",
                    mm(n - f.rho),
                    mm(f.std)
                ),
                _ => String::new(),
            };
            format!(
                "a free ρ correlates with the TCP by {}, above {AUTO_MAX_RHO_TCP_CORRELATION}: freeing it would multiply the TCP's variance along the stylus axis by {}{overtravel}",
                f.correlation
                    .map_or("1 (singular)".to_string(), |r| format!("{r:.4}")),
                f.correlation
                    .map_or("∞".to_string(), |r| format!("{:.0}", 1.0 / (1.0 - r * r)))
            )
        }
        None => "the fit with a free ρ is singular or did not converge".to_string(),
    };
    warnings.push_with(
        "nominal radius",
        || format!(
            "stylus `{name}`: the touches do not determine the effective radius ({why}; a small cap cannot tell ρ from the TCP along the stylus axis), so the joint method holds the nominal ρ = sphere + ball radius = {:.4} mm; pretravel, the servo tick and the stopping distance shrink the effective radius, and the TCP is then biased along the stylus axis by about as much (`--radius free` estimates it anyway; a wider cap lets the touches determine it)",
            nominal.map_or(f64::NAN, mm)
        ),
    );
}
