//! The driver every method runs under: selects the styli with rows of the method's kind,
//! checks the data, fits every sphere group once, analyses each stylus's pose design,
//! runs the method, and flags outliers.

use super::consistency::{Consistency, ConsistencyTest, INCLUDE_MISFIT_P};
use super::diagnostics::{check_design, check_groups, small_cap_warning};
use super::group_fit::{cap_half_angle, center_information_inverse, fit_group};
use super::outliers::{detect, outlier_warnings, robust_refit};
use super::warnings::Warnings;
use super::{
    Calibration, CalibrationOptions, FittedGroup, MethodInput, SphereFit, StylusCalibration,
    StylusInput,
};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use crate::touchlog::{Group, TouchKind, TouchLog};
use rayon::prelude::*;

/// Calibrates every stylus of the log that has rows of the kind the method uses; with
/// [`CalibrationOptions::robust`], refits without the outliers the test locates
/// ([`robust_refit`]).
///
/// # Errors
/// [`Error::Table`] for a group with too few touches (naming its line);
/// [`Error::Degenerate`] when the orientations cannot determine a TCP or the log has no
/// usable rows; [`Error::NotConverged`] when an iterative solver fails.
pub fn calibrate(log: &TouchLog, options: &CalibrationOptions) -> Result<Calibration> {
    calibrate_sharing(log, options, &mut PreparedInputs::default())
}

/// The styli of a log checked, fitted and analysed for one method (`prepare_stylus`),
/// kept so that the next methods calibrating the same log with the same kind of touches,
/// group fit and Jacobi options take them instead of preparing them again (a study
/// calibrates each simulated log with several methods). Only inputs prepared without
/// warning texts are kept: with texts, each method writes its own warnings.
#[derive(Debug, Default)]
pub struct PreparedInputs<'a> {
    kept: Vec<(PreparedKey, Vec<StylusInput<'a>>)>,
    /// The results of the methods that derive results from each other
    /// ([`super::CalibrationMethod::derives`]), with their options.
    results: Vec<(CalibrationOptions, Calibration)>,
    derived: usize,
}

impl PreparedInputs<'_> {
    /// How many preparations are kept (one per key met so far).
    pub fn kept(&self) -> usize {
        self.kept.len()
    }

    /// How many results were derived from kept ones instead of solved.
    pub fn derived(&self) -> usize {
        self.derived
    }
}

/// What prepared inputs depend on beside the log.
#[derive(Debug, Clone, PartialEq)]
struct PreparedKey {
    kind: TouchKind,
    group_fit: SphereFit,
    jacobi: super::JacobiOptions,
    /// Whether the groups' cap angles and fit conditions were computed
    /// ([`CalibrationOptions::reports`]).
    reports: bool,
    styli: Vec<usize>,
}

/// [`calibrate`], taking the prepared styli from `prepared` when an earlier call on the
/// same `log` prepared them alike, and keeping them there otherwise: the same result as
/// [`calibrate`] (the preparation is a function of the log and the key). A method that
/// derives results ([`super::CalibrationMethod::derive`]) takes its result from an
/// earlier one of the same computation. `prepared` must hold only inputs of this `log`.
/// Without warning texts only: with texts, each calibration writes its own.
///
/// # Errors
/// As [`calibrate`].
pub fn calibrate_sharing<'a>(
    log: &'a TouchLog,
    options: &CalibrationOptions,
    prepared: &mut PreparedInputs<'a>,
) -> Result<Calibration> {
    if options.robust {
        return robust_refit(log, options);
    }
    let method = options.method;
    let derives = method.get().derives() && !options.warning_texts;
    if derives {
        let derived = prepared
            .results
            .iter()
            .filter(|(o, _)| o.method == method)
            .find_map(|(o, kept)| method.get().derive(kept, o, options));
        if let Some(c) = derived {
            prepared.derived += 1;
            return Ok(c);
        }
    }
    let calibration = calibrate_prepared(log, options, prepared)?;
    if derives {
        prepared.results.push((*options, calibration.clone()));
    }
    Ok(calibration)
}

/// [`calibrate_sharing`] once no result could be derived.
fn calibrate_prepared<'a>(
    log: &'a TouchLog,
    options: &CalibrationOptions,
    prepared: &mut PreparedInputs<'a>,
) -> Result<Calibration> {
    let method = options.method;
    let mut warnings = if options.warning_texts {
        Warnings::default()
    } else {
        Warnings::silent()
    };
    let styli = select_styli(log, options, &mut warnings)?;
    check_stations(log, &styli, options)?;
    let group_fit = method.get().group_fit(options);
    let key = PreparedKey {
        kind: method.touch_kind(),
        group_fit,
        jacobi: options.jacobi,
        reports: options.reports,
        styli,
    };
    let kept = (!options.warning_texts)
        .then(|| prepared.kept.iter().position(|(k, _)| *k == key))
        .flatten();
    // Inputs prepared with warning texts are this method's own.
    let own: Vec<StylusInput<'a>>;
    let styli: &[StylusInput<'a>] = match kept {
        Some(i) => &prepared.kept[i].1,
        None => {
            let inputs = key
                .styli
                .iter()
                .map(|&s| prepare_stylus(log, s, key.kind, group_fit, options, &mut warnings))
                .collect::<Result<Vec<_>>>()?;
            if options.warning_texts {
                own = inputs;
                &own
            } else {
                prepared.kept.push((key, inputs));
                &prepared.kept[prepared.kept.len() - 1].1
            }
        }
    };
    // Before the method, so that a wrong convention is named even when the method fails
    // (the CLI then runs `suspect_convention` itself).
    let suspicion = if options.detect_convention && method.uses_sphere() {
        super::convention::detect(log, styli, options)
    } else if options.detect_convention {
        super::convention::suspect_convention(log, options)
    } else {
        None
    };
    if let Some(s) = &suspicion {
        warnings.push("convention", s.message.clone());
    }
    let input = MethodInput {
        log,
        options,
        styli,
    };
    let mut output = method.get().solve(&input, &mut warnings)?;
    for r in &mut output.styli {
        include_misfit(r, &mut warnings);
    }
    let outliers = if options.diagnose_outliers {
        detect(&input, &output)
    } else {
        Vec::new()
    };
    outlier_warnings(&outliers, &mut warnings);
    Ok(Calibration {
        method,
        sphere_fit: method.uses_sphere_fit().then_some(options.sphere_fit),
        styli: output.styli,
        sphere_center: output.shared_sphere_center,
        station_centers: output.shared_station_centers,
        warnings: warnings.finish(),
        outliers,
        excluded_lines: Vec::new(),
        robust: None,
        suspected_convention: suspicion.map(|s| s.columns),
    })
}

/// When the consistency test finds a misfit (`p < INCLUDE_MISFIT_P`), it enters the
/// uncertainty: the
/// random-effects term `τ²·Σ K_i·K_iᵀ` is added to the scatter's covariance and the
/// region takes the misfit's degrees of freedom (`3n − 6`); where no `τ²` can be
/// estimated, the covariance is scaled by the test's `F` (the Birge ratio squared). A
/// warning (at `p < REJECT_P`) names the likely causes and the groups that disagree most.
fn include_misfit(r: &mut StylusCalibration, warnings: &mut Warnings) {
    let Some(test) = r.consistency.filter(|c| c.p_value < INCLUDE_MISFIT_P) else {
        return;
    };
    match r.misfit.filter(|m| m.sigma > 0.0 && m.dof > 0) {
        Some(m) => {
            r.covariance = r.covariance_from_scatter + m.covariance;
            r.dof = m.dof;
        }
        None => {
            r.covariance = r.covariance_from_scatter * test.statistic.max(1.0);
            r.dof = test.dof;
        }
    }
    r.misfit_included = true;
    if !test.rejects() || !warnings.wanted() {
        return;
    }
    let mut worst: Vec<(&str, f64)> = r
        .groups
        .iter()
        .filter_map(|g| Some((g.label.as_str(), g.closure?)))
        .collect();
    worst.sort_by(|a, b| b.1.total_cmp(&a.1));
    let worst: Vec<String> = worst
        .iter()
        .take(3)
        .map(|(label, c)| format!("{label} ({:.4} mm)", c * 1e3))
        .collect();
    let tau = r.misfit.map_or(String::new(), |m| {
        format!(" (between-group σ {:.4} mm per axis)", m.sigma * 1e3)
    });
    let mm = |v: Vec3| format!("({:.4}, {:.4}, {:.4})", v.x * 1e3, v.y * 1e3, v.z * 1e3);
    warnings.push_with(
        "inconsistent",
        || format!(
            "stylus `{}`: the groups disagree more than the touches' scatter allows ({}, p {}, Birge ratio {:.1}): the uncertainty now includes the misfit{tau}, std {} mm, from the scatter alone {} mm. Likely causes, most likely first: a kinematic error of the robot or a sphere that moved; a wrong orientation convention or position unit; a wrong sphere or ball radius. Groups that disagree most (closure): {}",
            r.name,
            describe_test(&test),
            test.p_value_text(),
            test.birge_ratio,
            mm(r.std()),
            mm(r.std_from_scatter()),
            if worst.is_empty() { "-".to_string() } else { worst.join(", ") }
        ),
    );
}

/// A test as people read it: `F = 3.2 on 6 and 4 degrees of freedom` or `χ² = 12.0 on 6 degrees of freedom`.
pub fn describe_test(c: &Consistency) -> String {
    match (c.test, c.dof_noise) {
        (ConsistencyTest::F, Some(noise)) => format!(
            "F = {:.3} on {} and {noise} degrees of freedom",
            c.statistic, c.dof
        ),
        _ => format!("χ² = {:.3} on {} degrees of freedom", c.statistic, c.dof),
    }
}

/// The styli with rows of the method's kind (the others get a warning).
///
/// # Errors
/// [`Error::Degenerate`] when no stylus has such rows.
fn select_styli(
    log: &TouchLog,
    options: &CalibrationOptions,
    warnings: &mut Warnings,
) -> Result<Vec<usize>> {
    let kind = options.method.touch_kind();
    let mut styli = Vec::new();
    for (s, stylus) in log.styli.iter().enumerate() {
        if log.groups_of(s).any(|g| g.kind == kind) {
            styli.push(s);
        } else {
            warnings.push_with("unused stylus", || {
                format!(
                    "stylus `{}` has no `{}` rows: not calibrated by `{}`",
                    stylus.name,
                    kind.name(),
                    options.method
                )
            });
        }
    }
    if styli.is_empty() {
        return Err(Error::degenerate_data(format!(
            "{}: the log has no `{}` rows, which method `{}` needs",
            log.source.display(),
            kind.name(),
            options.method
        )));
    }
    Ok(styli)
}

/// A log whose touches of the method's kind lie on more than one station needs a method
/// that estimates one centre per station.
///
/// # Errors
/// [`Error::Usage`] (`--method`) naming the stations and the methods that can.
fn check_stations(log: &TouchLog, styli: &[usize], options: &CalibrationOptions) -> Result<()> {
    let method = options.method;
    if method.get().multi_station() {
        return Ok(());
    }
    let mut touched: Vec<usize> = styli
        .iter()
        .flat_map(|&s| log.groups_of(s))
        .filter(|g| g.kind == method.touch_kind())
        .map(|g| g.station)
        .collect();
    touched.sort_unstable();
    touched.dedup();
    if touched.len() <= 1 {
        return Ok(());
    }
    let names: Vec<String> = touched
        .iter()
        .map(|&st| format!("`{}`", log.stations[st].name))
        .collect();
    let able: Vec<String> = super::Method::all()
        .filter(|m| m.get().multi_station() && m.touch_kind() == method.touch_kind())
        .map(|m| format!("`--method {}`", m.name()))
        .collect();
    Err(Error::Usage {
        flag: "--method".into(),
        message: format!(
            "{}: method `{method}` needs one {}, but the log's `{}` rows lie on {} stations ({}); use {} (one {} per station), or calibrate one station at a time",
            log.source.display(),
            if method.uses_sphere() {
                "sphere"
            } else {
                "fixed point"
            },
            method.touch_kind().name(),
            touched.len(),
            names.join(", "),
            if able.is_empty() {
                "a method that estimates one per station".to_string()
            } else {
                able.join(" or ")
            },
            if method.uses_sphere() {
                "centre"
            } else {
                "point"
            },
        ),
    })
}

/// One stylus's groups checked, its sphere groups fitted (cap warnings) and its pose
/// design analysed.
fn prepare_stylus<'a>(
    log: &'a TouchLog,
    s: usize,
    kind: TouchKind,
    group_fit: SphereFit,
    options: &CalibrationOptions,
    warnings: &mut Warnings,
) -> Result<StylusInput<'a>> {
    let groups: Vec<&Group> = log.groups_of(s).filter(|g| g.kind == kind).collect();
    check_groups(log, &groups, kind, warnings)?;
    let fits = if kind == TouchKind::Sphere {
        let fits = fit_groups(log, s, &groups, group_fit, options)?;
        for f in &fits {
            small_cap_warning(log, f.group, f.cap_half_angle, warnings);
        }
        fits
    } else {
        Vec::new()
    };
    let rotations: Vec<Mat3> = if kind == TouchKind::Point {
        groups
            .iter()
            .flat_map(|g| log.rotations.range(g.start, g.end).copied())
            .collect()
    } else {
        groups.iter().map(|g| g.rotation).collect()
    };
    // Labels are formatted only for a warning: the rows (point data) or the groups.
    let rows: Vec<usize> = if kind == TouchKind::Point {
        groups.iter().flat_map(|g| g.start..g.end).collect()
    } else {
        Vec::new()
    };
    let label = |i: usize| {
        if kind == TouchKind::Point {
            format!("line {}", log.lines[rows[i]])
        } else {
            format!("group {}", groups[i].label)
        }
    };
    let design = check_design(&log.styli[s].name, &rotations, &label, warnings)?;
    Ok(StylusInput {
        index: s,
        groups,
        fits,
        design,
    })
}

/// The fewest sphere groups one task of [`fit_groups`] fits.
const FIT_PIECE: usize = 2048;

/// Fits every sphere group of a stylus (`groups`, in the log's order) with `fit`: in
/// pieces of at least [`FIT_PIECE`] groups on the rayon pool, collected in group order (each fit
/// on its own: the same fits on any number of threads).
///
/// # Errors
/// The fit's errors, placed in the group (the first group's in the log's order);
/// [`Error::Degenerate`] for a known-radius fit without known radii.
fn fit_groups<'a>(
    log: &'a TouchLog,
    stylus: usize,
    groups: &[&'a Group],
    fit: SphereFit,
    options: &CalibrationOptions,
) -> Result<Vec<FittedGroup<'a>>> {
    let name = &log.styli[stylus].name;
    let rho_at = |station: usize| super::method::known_rho_at(log, stylus, station);
    let known_everywhere = log
        .groups_of(stylus)
        .filter(|g| g.kind == TouchKind::Sphere)
        .all(|g| rho_at(g.station).is_some());
    if fit == SphereFit::KnownRadius && !known_everywhere {
        return Err(Error::degenerate(
            name.clone(),
            "the known-radius sphere fit needs the sphere and ball radii (a `# sphere_radius_mm=…, ball_radius_mm=…` line or --sphere-radius-mm and --ball-radius-mm)",
        ));
    }
    let fit_one = |group: &&'a Group| -> Result<FittedGroup<'a>> {
        let group: &'a Group = group;
        let points = log.group_positions(group);
        let fit = fit_group(
            points,
            fit,
            rho_at(group.station),
            &options.jacobi,
            options.reports,
        )
        .map_err(|e| e.in_group(name, &group.label, log.group_line(group)))?;
        let ssr = fit.sphere.residuals(points).map(|r| r * r).sum();
        let info_inv = center_information_inverse(points, &fit.sphere, fit.free_radius);
        // Read by the group reports and the small-cap warning only.
        let cap_half_angle = if options.reports || options.warning_texts {
            cap_half_angle(points, &fit.sphere.center)
        } else {
            f64::NAN
        };
        Ok(FittedGroup {
            group,
            fit,
            info_inv,
            ssr,
            cap_half_angle,
        })
    };
    // Collected in place (an indexed collect writes each fit in its slot), then taken
    // out of their results in place: one array of fits, not pieces and a copy.
    let fits: Vec<Result<FittedGroup<'a>>> = groups
        .par_iter()
        .with_min_len(FIT_PIECE)
        .map(fit_one)
        .collect();
    fits.into_iter().collect()
}
