//! Convention and unit detection: would the log's numbers fit better read under another
//! orientation convention or position unit?
//!
//! A wrong convention turns every group's orientation `R_i` into another rotation, so the
//! groups' virtual reference points `P_i` (the centres of their sphere fits, which do not
//! depend on the orientations at all) no longer close: `R_i·t + P_i − c` is far from zero
//! for every `t`, `c`. The detection re-reads each group's orientation numbers as written
//! ([`crate::touchlog::SourceColumns::group_orientation`]) under the plausible
//! alternatives and redoes only the cheap second step, one 3×3 stacked solve and one 6×6
//! weighted one per alternative, never a `joint` fit:
//! - the other Euler conventions of the brand table in `shared/facts.md` (`R =
//!   Rz(c₁)·Ry(c₂)·Rx(c₃)` KUKA A,B,C; `Rz(c₃)·Ry(c₂)·Rx(c₁)` roll,pitch,yaw = FANUC
//!   W,P,R; rotated X-Y′-Z″; rotated Z-Y′-Z″), `cₖ` the columns in the order the header
//!   gives them;
//! - a quaternion with the scalar in the other place (scalar last for `qw,qx,qy,qz` or
//!   ABB's `q1..q4`, scalar first when the header puts `qw` last);
//! - a rotation vector in degrees instead of radians (and radians instead of degrees).
//!
//! **The rule** (`detect`): an alternative orientation reading is suspected only when
//! all three hold, pooled over the styli:
//! 1. the columns as given are inconsistent: the consistency F test of the groups'
//!    closures against the touches' scatter ([`super::consistency::closure_test`]) has
//!    `p <` [`REJECT_P`](super::consistency::REJECT_P) (10⁻³), so a correct log raises a false alarm at most once in 1,000
//!    logs whatever the alternatives do;
//! 2. the alternative reduces the closures' mean square `Σ|R_i·t + P_i − c|²/(3n − 6)`
//!    (unweighted stacked solve) by at least [`MIN_IMPROVEMENT`];
//! 3. the alternative is itself consistent: the same F test with its rotations has
//!    `p ≥ REJECT_P`.
//!
//! The best such alternative (smallest weighted closure) is reported.
//!
//! The closure test is scale-invariant (positions in metres read as millimetres scale
//! `t`, `c`, the closures and the scatter alike), so the **unit** is judged by plausibility
//! instead: positions in metres read as millimetres give a sphere + ball radius `ρ` of
//! hundredths of a millimetre and a workspace of a few millimetres. The other unit is
//! suspected when the median fitted `ρ` of the groups is implausible as read
//! (outside [`PLAUSIBLE_RHO`]) and plausible in the other unit, the touches' extent in the
//! other unit is a plausible workspace ([`PLAUSIBLE_WORKSPACE`]) and, where the radii are
//! known, the other unit's `ρ` is within a factor 2 of sphere + ball. A log without sphere
//! groups (point alignments) is judged by the workspace alone.

use super::consistency::Consistency;
use super::group_fit::{center_information_inverse, fit_group};
use super::{CalibrationOptions, SphereFit, StylusInput};
use crate::math::{Mat3, Vec3, rotation_angle_between, to_mm};
use crate::touchlog::{OrientationFormat, PositionUnit, TouchKind, TouchLog};

/// The factor by which an alternative reading must reduce the closures' mean square.
pub const MIN_IMPROVEMENT: f64 = 10.0;

/// A plausible sphere + ball radius `ρ`, metres: 0.5 mm to 0.5 m. A factor 1000 maps no
/// value of this range into it again, so one unit at most is plausible.
pub const PLAUSIBLE_RHO: (f64, f64) = (0.5e-3, 0.5);

/// A plausible extent (bounding-box diagonal) of a log's flange positions, metres: 5 mm
/// to 20 m.
pub const PLAUSIBLE_WORKSPACE: (f64, f64) = (5e-3, 20.0);

/// What the detection suspects.
#[derive(Debug, Clone, PartialEq)]
pub struct Suspicion {
    /// The header that reads the suspected columns correctly, in the file's column order:
    /// `roll_deg,pitch_deg,yaw_deg`, `qx,qy,qz,qw`, `x_m,y_m,z_m` (positions first when
    /// both are suspected).
    pub columns: String,
    /// How to re-read the file: `(NAME, SOURCE)`, the touch-log column `NAME` read from
    /// the file's column `SOURCE` (`calibrate --column NAME=SOURCE`).
    pub mapping: Vec<(String, String)>,
    /// The orientation reading, when the orientation columns are suspected.
    pub orientation: Option<OrientationSuspicion>,
    /// The position unit, when the positions are suspected.
    pub position_unit: Option<PositionUnit>,
    /// The warning: what fits how much better.
    pub message: String,
}

/// A suspected orientation reading.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationSuspicion {
    /// The format the columns are read as.
    pub format: OrientationFormat,
    /// Its column names in the file's order (`qx,qy,qz,qw`).
    pub columns: String,
    /// The closures' mean square as given over the alternative's.
    pub improvement: f64,
    /// The consistency test as given.
    pub given: Consistency,
    /// The consistency test of the alternative.
    pub alternative: Consistency,
}

/// One group as the detection needs it.
struct GroupData {
    /// Index into `log.groups`.
    group: usize,
    center: Vec3,
    /// The inverse of the centre's covariance per unit noise variance.
    weight: Option<Mat3>,
    ssr: f64,
    dof: usize,
    radius: f64,
}

/// A reading of the orientation columns: `format`'s value `k` is the given format's
/// value `perm[k]` (both in their formats' column order).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reading {
    format: OrientationFormat,
    perm: [usize; 4],
}

const IDENTITY: [usize; 4] = [0, 1, 2, 3];

/// The detection on a log whatever its method: fits every sphere group itself (the
/// algebraic fit; groups that cannot be fitted are left out). For the CLI when the
/// calibration failed; [`super::calibrate`] runs the same detection on its own fits.
pub fn suspect_convention(log: &TouchLog, options: &CalibrationOptions) -> Option<Suspicion> {
    let styli: Vec<Vec<GroupData>> = (0..log.styli.len())
        .map(|s| own_fits(log, s, options))
        .collect();
    detect_on(log, &styli)
}

/// The detection on the driver's fits (refitted with the algebraic fit when they held
/// the radius, which hides a unit error). See the module's doc for the rule.
pub(crate) fn detect(
    log: &TouchLog,
    styli: &[StylusInput<'_>],
    options: &CalibrationOptions,
) -> Option<Suspicion> {
    if styli
        .iter()
        .any(|s| s.fits.iter().any(|f| !f.fit.free_radius))
    {
        return suspect_convention(log, options);
    }
    let data: Vec<Vec<GroupData>> = styli
        .iter()
        .map(|s| {
            s.fits
                .iter()
                .map(|f| GroupData {
                    group: group_index(log, f.group.start),
                    center: f.fit.sphere.center,
                    weight: f.info_inv.and_then(|v| v.try_inverse()),
                    ssr: f.ssr,
                    dof: f.group.len().saturating_sub(f.fit.parameters()),
                    radius: f.fit.sphere.radius,
                })
                .collect()
        })
        .collect();
    detect_on(log, &data)
}

/// The index of the group starting at touch `start` (groups are laid out in order).
fn group_index(log: &TouchLog, start: usize) -> usize {
    let i = log.groups.partition_point(|g| g.start < start);
    if log.groups.get(i).is_some_and(|g| g.start == start) {
        i
    } else {
        log.groups
            .iter()
            .position(|g| g.start == start)
            .unwrap_or(i)
    }
}

fn own_fits(log: &TouchLog, stylus: usize, options: &CalibrationOptions) -> Vec<GroupData> {
    log.groups
        .iter()
        .enumerate()
        .filter(|(_, g)| g.stylus == stylus && g.kind == TouchKind::Sphere)
        .filter_map(|(i, g)| {
            let points = log.group_positions(g);
            let fit = fit_group(points, SphereFit::Algebraic, None, &options.jacobi, false).ok()?;
            Some(GroupData {
                group: i,
                center: fit.sphere.center,
                weight: center_information_inverse(points, &fit.sphere, true)
                    .and_then(|v| v.try_inverse()),
                ssr: fit.sphere.residuals(points).map(|r| r * r).sum(),
                dof: g.len().saturating_sub(fit.parameters()),
                radius: fit.sphere.radius,
            })
        })
        .collect()
}

fn detect_on(log: &TouchLog, styli: &[Vec<GroupData>]) -> Option<Suspicion> {
    // The closures compared here assume one sphere: a multi-station log is not checked
    // (each station can be calibrated on its own to check it).
    if log.is_multi_station() {
        return None;
    }
    let unit = suspect_unit(log, styli);
    let orientation = suspect_orientation(log, styli);
    if unit.is_none() && orientation.is_none() {
        return None;
    }
    let mut columns = Vec::new();
    let mut mapping = Vec::new();
    let mut messages = Vec::new();
    let sources = log.source_columns.as_ref();
    if let Some((u, message)) = &unit {
        let given = sources.map_or(PositionUnit::Millimetre, |s| s.position_unit);
        for (k, name) in u.columns().iter().enumerate() {
            let (index, source) = sources.map_or((k, given.columns()[k].to_string()), |s| {
                s.position[k].clone()
            });
            columns.push((index, name.to_string()));
            mapping.push((name.to_string(), source));
        }
        messages.push(message.clone());
    }
    let mut orientation_suspicion = None;
    if let Some((reading, s)) = orientation {
        let (names, map) = reading_columns(log, reading);
        columns.extend(names);
        mapping.extend(map);
        messages.push(orientation_message(log, reading, &s));
        orientation_suspicion = Some(s);
    }
    // Positions first when both are suspected, each set in the file's order.
    let split = if unit.is_some() { 3 } else { 0 };
    columns[..split].sort_by_key(|c| c.0);
    columns[split..].sort_by_key(|c| c.0);
    let columns = columns
        .into_iter()
        .map(|c| c.1)
        .collect::<Vec<_>>()
        .join(",");
    Some(Suspicion {
        message: format!(
            "suspected convention {columns}: {} (read it so with --orientation auto, or rename the columns)",
            messages.join("; ")
        ),
        columns,
        mapping,
        orientation: orientation_suspicion,
        position_unit: unit.map(|u| u.0),
    })
}

/// The canonical indices of the given format's columns in the file's order.
fn file_order(log: &TouchLog) -> Vec<usize> {
    let n = log.orientation_format.column_count();
    let mut order: Vec<usize> = (0..n).collect();
    if let Some(s) = log
        .source_columns
        .as_ref()
        .filter(|s| s.orientation.len() == n)
    {
        order.sort_by_key(|&k| s.orientation[k].0);
    }
    order
}

/// Which Euler convention a format is (roll,pitch,yaw and W,P,R are the same reading).
fn euler_class(f: OrientationFormat) -> Option<u8> {
    match f {
        OrientationFormat::Abc => Some(0),
        OrientationFormat::Rpy | OrientationFormat::Wpr => Some(1),
        OrientationFormat::EulerXyz => Some(2),
        OrientationFormat::EulerZyz => Some(3),
        _ => None,
    }
}

/// The plausible other readings of the given format's columns.
fn alternatives(given: OrientationFormat, order: &[usize]) -> Vec<Reading> {
    let same = |format| Reading {
        format,
        perm: IDENTITY,
    };
    match given {
        OrientationFormat::Quaternion | OrientationFormat::AbbQuaternion => {
            // In the file's order: the scalar first, or last.
            let o = |j: usize| order[j];
            [[o(0), o(1), o(2), o(3)], [o(3), o(0), o(1), o(2)]]
                .into_iter()
                .filter(|&perm| perm != IDENTITY)
                .map(|perm| Reading {
                    format: OrientationFormat::Quaternion,
                    perm,
                })
                .collect()
        }
        OrientationFormat::RotationVector => vec![same(OrientationFormat::RotationVectorDeg)],
        OrientationFormat::RotationVectorDeg => vec![same(OrientationFormat::RotationVector)],
        _ => [
            OrientationFormat::Abc,
            OrientationFormat::Rpy,
            OrientationFormat::EulerXyz,
            OrientationFormat::EulerZyz,
        ]
        .into_iter()
        .filter(|&f| euler_class(f) != euler_class(given))
        .map(same)
        .collect(),
    }
}

/// A group's orientation numbers as written; re-derived from its rotation (in the
/// format's canonical ranges) when the log was not read from a file or its rotations no
/// longer match the numbers kept (a log changed after reading).
fn raw_orientation(log: &TouchLog, group: usize) -> [f64; 4] {
    let g = &log.groups[group];
    let format = log.orientation_format;
    if let Some(v) = log
        .source_columns
        .as_ref()
        .filter(|s| s.group_orientation.len() == log.groups.len())
        .map(|s| s.group_orientation[group])
        && format
            .matrix(&v)
            .is_some_and(|r| rotation_angle_between(&r, &g.rotation) <= 1e-9 + g.rotation_spread)
    {
        return v;
    }
    format.values(&g.rotation)
}

/// The rotation of a group under a reading.
fn reread(log: &TouchLog, group: usize, reading: Reading) -> Option<Mat3> {
    let v = raw_orientation(log, group);
    reading.format.matrix(&reading.perm.map(|k| v[k]))
}

/// A column of the file: its index in a row and a name.
type FileColumn = (usize, String);

/// The file's orientation columns renamed for a reading (file index, new name), and the
/// `(NAME, SOURCE)` pairs that re-read them.
fn reading_columns(log: &TouchLog, reading: Reading) -> (Vec<FileColumn>, Vec<(String, String)>) {
    let given = log.orientation_format;
    let n = given.column_count();
    let source = |c: usize| -> (usize, String) {
        log.source_columns
            .as_ref()
            .and_then(|s| s.orientation.get(c).cloned())
            .unwrap_or((usize::MAX - n + c, given.columns()[c].to_string()))
    };
    let mut names = Vec::with_capacity(n);
    let mut mapping = Vec::with_capacity(n);
    for k in 0..n {
        let name = reading.format.columns()[k].to_string();
        let (index, src) = source(reading.perm[k]);
        names.push((index, name.clone()));
        mapping.push((name, src));
    }
    (names, mapping)
}

/// The closures' sums of squares of one set of rotations: unweighted (the stacked
/// solve) and weighted by the inverse centre covariances (the consistency test's GLS
/// solve), pooled over the styli, with the misfit's degrees of freedom. `None` when a
/// stylus's design is singular or a weight is missing.
fn closures(styli: &[Vec<GroupData>], rotations: &[Vec<Mat3>]) -> Option<(f64, f64, usize)> {
    let (mut plain, mut weighted, mut dof) = (0.0, 0.0, 0);
    for (groups, rotations) in styli.iter().zip(rotations) {
        let n = groups.len();
        if n < 3 {
            continue;
        }
        let (t, c) =
            super::tcp_stacked::solve(rotations.iter().zip(groups).map(|(r, g)| (*r, g.center)))?;
        plain += groups
            .iter()
            .zip(rotations)
            .map(|(g, r)| (r * t + g.center - c).norm_squared())
            .sum::<f64>();
        weighted += weighted_closure(groups, rotations)?;
        dof += 3 * n - 6;
    }
    (dof > 0).then_some((plain, weighted, dof))
}

/// `Σ r_iᵀ·W_i·r_i` at the weighted stacked solution (as in
/// [`super::consistency::closure_test`], with any rotations).
fn weighted_closure(groups: &[GroupData], rotations: &[Mat3]) -> Option<f64> {
    let weights: Vec<Mat3> = groups.iter().map(|g| g.weight).collect::<Option<_>>()?;
    let (t, c) = super::consistency::weighted_stacked(
        groups
            .iter()
            .zip(rotations)
            .zip(&weights)
            .map(|((g, r), w)| (*r, g.center, *w)),
    )?;
    Some(
        groups
            .iter()
            .zip(rotations)
            .map(|(g, r)| {
                let e = r * t + g.center - c;
                e.dot(&(g.weight.unwrap_or_else(Mat3::zeros) * e))
            })
            .sum(),
    )
}

fn suspect_orientation(
    log: &TouchLog,
    styli: &[Vec<GroupData>],
) -> Option<(Reading, OrientationSuspicion)> {
    let (noise_ss, noise_dof) = styli
        .iter()
        .flatten()
        .fold((0.0, 0), |(s, d), g| (s + g.ssr, d + g.dof));
    let given_rotations: Vec<Vec<Mat3>> = styli
        .iter()
        .map(|groups| {
            groups
                .iter()
                .map(|g| log.groups[g.group].rotation)
                .collect()
        })
        .collect();
    let (plain, weighted, dof) = closures(styli, &given_rotations)?;
    let given = Consistency::f_test(weighted, dof, noise_ss, noise_dof)?;
    if !given.rejects() {
        return None;
    }
    let mut best: Option<(Reading, OrientationSuspicion, f64)> = None;
    for reading in alternatives(log.orientation_format, &file_order(log)) {
        let Some(rotations) = styli
            .iter()
            .map(|groups| {
                groups
                    .iter()
                    .map(|g| reread(log, g.group, reading))
                    .collect::<Option<Vec<_>>>()
            })
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let Some((alt_plain, alt_weighted, alt_dof)) = closures(styli, &rotations) else {
            continue;
        };
        let Some(alternative) = Consistency::f_test(alt_weighted, alt_dof, noise_ss, noise_dof)
        else {
            continue;
        };
        let improvement = plain / alt_plain.max(f64::MIN_POSITIVE);
        if improvement < MIN_IMPROVEMENT || alternative.rejects() {
            continue;
        }
        if best.as_ref().is_some_and(|b| b.2 <= alt_weighted) {
            continue;
        }
        let columns = {
            let mut names = reading_columns(log, reading).0;
            names.sort_by_key(|c| c.0);
            names.into_iter().map(|c| c.1).collect::<Vec<_>>().join(",")
        };
        best = Some((
            reading,
            OrientationSuspicion {
                format: reading.format,
                columns,
                improvement,
                given,
                alternative,
            },
            alt_weighted,
        ));
    }
    best.map(|(r, s, _)| (r, s))
}

/// What a reading means, for the warning.
fn reading_formula(reading: Reading) -> &'static str {
    match reading.format {
        OrientationFormat::Abc => "R = Rz(A)·Ry(B)·Rx(C), KUKA A,B,C",
        OrientationFormat::Rpy | OrientationFormat::Wpr => {
            "R = Rz(yaw)·Ry(pitch)·Rx(roll), FANUC's w_deg,p_deg,r_deg"
        }
        OrientationFormat::EulerXyz => "rotated X-Y′-Z″, R = Rx(α₁)·Ry(α₂)·Rz(α₃)",
        OrientationFormat::EulerZyz => "rotated Z-Y′-Z″, R = Rz(α₁)·Ry(α₂)·Rz(α₃)",
        OrientationFormat::Quaternion | OrientationFormat::AbbQuaternion => {
            "the quaternion's scalar in the other place"
        }
        OrientationFormat::RotationVector => "a rotation vector in radians",
        OrientationFormat::RotationVectorDeg => "a rotation vector in degrees",
    }
}

fn orientation_message(log: &TouchLog, reading: Reading, s: &OrientationSuspicion) -> String {
    format!(
        "the orientation columns fit {} times better read as {} ({}) than as {} (the groups' closures' mean square; consistency F = {:.3}, p = {}, against F = {:.3e}, p = {} as given)",
        factor(s.improvement),
        s.columns,
        reading_formula(reading),
        log.orientation_format.columns().join(","),
        s.alternative.statistic,
        p_value(s.alternative.p_value),
        s.given.statistic,
        p_value(s.given.p_value)
    )
}

/// A p-value as people read it: `0.67`, `3.2e-5`, `< 1e-16`.
fn p_value(p: f64) -> String {
    if p < 1e-16 {
        "< 1e-16".into()
    } else if p < 0.01 {
        format!("{p:.1e}")
    } else {
        format!("{p:.2}")
    }
}

/// A large factor as people read it: `12.5`, `3.4e5`.
fn factor(x: f64) -> String {
    if x < 1e4 {
        format!("{x:.1}")
    } else {
        format!("{x:.1e}")
    }
}

/// The median of `v` (`None` when empty).
fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

fn within(x: f64, (lo, hi): (f64, f64)) -> bool {
    x.is_finite() && (lo..=hi).contains(&x)
}

/// The other position unit and the warning, when the positions are implausible as read
/// and plausible in it (see the module's doc).
fn suspect_unit(log: &TouchLog, styli: &[Vec<GroupData>]) -> Option<(PositionUnit, String)> {
    let given = log
        .source_columns
        .as_ref()
        .map_or(PositionUnit::Millimetre, |s| s.position_unit);
    let other = match given {
        PositionUnit::Millimetre => PositionUnit::Metre,
        PositionUnit::Metre => PositionUnit::Millimetre,
    };
    let k = other.metres() / given.metres();
    let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
    for p in &log.positions {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let extent = (hi - lo).norm();
    if !within(extent * k, PLAUSIBLE_WORKSPACE) {
        return None;
    }
    let unit_name = |u: PositionUnit| match u {
        PositionUnit::Millimetre => "millimetres",
        PositionUnit::Metre => "metres",
    };
    let length = |x: f64| {
        if x >= 1.0 {
            format!("{x:.3} m")
        } else {
            format!("{:.4} mm", to_mm(x))
        }
    };
    let head = format!(
        "the positions look like {}, not {}",
        unit_name(other),
        unit_name(given)
    );
    let rho = median(styli.iter().flatten().map(|g| g.radius).collect());
    let Some(rho) = rho else {
        // Point alignments only: the workspace decides.
        if within(extent, PLAUSIBLE_WORKSPACE) {
            return None;
        }
        return Some((
            other,
            format!(
                "{head}: the flange positions span {} as read, {} in {}",
                length(extent),
                length(extent * k),
                unit_name(other)
            ),
        ));
    };
    if within(rho, PLAUSIBLE_RHO) || !within(rho * k, PLAUSIBLE_RHO) {
        return None;
    }
    let known: Vec<f64> = styli
        .iter()
        .zip(&log.styli)
        .filter(|(groups, _)| !groups.is_empty())
        .filter_map(|(_, s)| Some(log.sphere_radius? + s.ball_radius?))
        .collect();
    if known.iter().any(|&r| !(0.5..=2.0).contains(&(rho * k / r))) {
        return None;
    }
    let stated = match known.first() {
        Some(&r) => format!(", sphere + ball stated {}", length(r)),
        None => String::new(),
    };
    Some((
        other,
        format!(
            "{head}: the fitted sphere + ball radius is {} and the touches span {} as read; in {} they are {} and {}{stated}",
            length(rho),
            length(extent),
            unit_name(other),
            length(rho * k),
            length(extent * k)
        ),
    ))
}
