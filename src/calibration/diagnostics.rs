//! Checks of the data before and after a solve: group sizes, orientation spread within a
//! group, cap coverage and coplanarity, and the pose design (the outlier test is
//! [`super::outliers`]). Problems that make
//! a result meaningless are errors; the rest are warnings with numbers.

use super::group_fit::out_of_plane_ratio;
use super::pose_design::{PoseDesign, WEAK_SINGULAR_VALUE};
use super::warnings::Warnings;
use crate::error::{Error, Result};
use crate::math::Mat3;
use crate::touchlog::{Group, TouchKind, TouchLog};
use rayon::prelude::*;

/// A group whose touches cover a cap of a smaller half-angle gets a warning (degrees).
pub const SMALL_CAP_DEG: f64 = 25.0;
/// A group whose scatter is flatter than this ratio gets a coplanarity warning.
pub const COPLANAR_RATIO: f64 = 0.1;
/// Orientations within a group that differ by more than this get a warning (degrees).
pub const GROUP_ROTATION_SPREAD_DEG: f64 = 0.05;

/// Checks every group of one stylus: size (error), orientation spread and coplanarity
/// (warnings); the cap is checked on the fitted spheres ([`small_cap_warning`]).
///
/// # Errors
/// [`Error::Table`] naming the first line of a sphere group with fewer than 4 touches.
pub fn check_groups(
    log: &TouchLog,
    groups: &[&Group],
    kind: TouchKind,
    warnings: &mut Warnings,
) -> Result<()> {
    // Every sphere group's flatness, computed on the rayon pool (each on its own); the
    // checks and warnings then go in group order. Only a warning needs it: not computed
    // for a list that keeps none (a study's trial).
    let ratios: Vec<f64> = if kind == TouchKind::Sphere && warnings.wanted() {
        groups
            .par_iter()
            .map(|g| out_of_plane_ratio(log.group_positions(g)))
            .collect()
    } else {
        Vec::new()
    };
    for (gi, g) in groups.iter().enumerate() {
        let name = &log.styli[g.stylus].name;
        let line = log.group_line(g);
        if kind == TouchKind::Sphere && g.len() < 4 {
            return Err(Error::Table {
                file: log.source.clone(),
                line,
                column: Some("group".into()),
                message: format!(
                    "group `{}` of stylus `{name}` has {} touches; a sphere fit needs at least 4 (5 or more to estimate the noise)",
                    g.label,
                    g.len()
                ),
            });
        }
        if kind == TouchKind::Sphere && g.rotation_spread.to_degrees() > GROUP_ROTATION_SPREAD_DEG {
            warnings.push_with(
&format!("orientation spread {name}"),
|| format!(
                "stylus `{name}`, group `{}` (line {line}): the recorded orientations differ by up to {:.3}° within the group; the mean orientation is used by the two-step methods",
                g.label,
                g.rotation_spread.to_degrees()
            ));
        }
        if let Some(&ratio) = ratios.get(gi) {
            if ratio < COPLANAR_RATIO {
                warnings.push_with(
&format!("coplanar {name}"),
|| format!(
                    "stylus `{name}`, group `{}` (line {line}): the touches are nearly coplanar (out-of-plane spread {ratio:.3} of the in-plane spread): the sphere is poorly determined",
                    g.label
                ));
            }
        }
    }
    Ok(())
}

/// Warns when the touches of sphere group `group` cover a cap of half-angle
/// `cap_half_angle` (radians, about its fitted centre) below [`SMALL_CAP_DEG`].
pub fn small_cap_warning(
    log: &TouchLog,
    group: &Group,
    cap_half_angle: f64,
    warnings: &mut Warnings,
) {
    let cap = cap_half_angle.to_degrees();
    if cap < SMALL_CAP_DEG && warnings.wanted() {
        let name = &log.styli[group.stylus].name;
        let line = log.group_line(group);
        warnings.push_with(
            &format!("small cap {name}"),
            || format!(
                "stylus `{name}`, group `{}` (line {line}): the touches cover a cap of half-angle {cap:.1}° (< {SMALL_CAP_DEG}°): the radius and the centre along the cap's axis are poorly determined and an algebraic fit is biased",
                group.label
            ),
        );
    }
}

/// Analyses the orientations (one per group, or one per row for `point` data);
/// `label(i)` names orientation `i` in a warning.
///
/// # Errors
/// [`Error::Degenerate`] when they cannot determine every TCP component.
pub fn check_design(
    stylus: &str,
    rotations: &[Mat3],
    label: &dyn Fn(usize) -> String,
    warnings: &mut Warnings,
) -> Result<PoseDesign> {
    let design = PoseDesign::analyse(rotations);
    if design.distinct_orientations < 2 {
        return Err(Error::degenerate(
            stylus,
            format!(
                "all {} orientations are the same: the TCP cannot be determined; rotate the flange between groups",
                rotations.len()
            ),
        ));
    }
    let d = design.weakest_direction;
    if !design.is_observable() {
        return Err(Error::degenerate(
            stylus,
            format!(
                "all {} orientations rotate about one common axis: the TCP component along flange direction [{:.3}, {:.3}, {:.3}] cannot be determined (smallest singular value {:.2e}); add an orientation tilted about another axis",
                rotations.len(),
                d.x,
                d.y,
                d.z,
                design.singular_values[2]
            ),
        ));
    }
    if !warnings.wanted() {
        return Ok(design);
    }
    for set in &design.duplicates {
        let names: Vec<String> = set.iter().take(5).map(|&i| label(i)).collect();
        let more = if set.len() > 5 {
            format!(" and {} more", set.len() - 5)
        } else {
            String::new()
        };
        warnings.push_with(
            &format!("duplicate {stylus}"),
            || format!(
                "stylus `{stylus}`: {}{more} have the same orientation (within {:.2}°): they add no information about the TCP; {} distinct orientations remain",
                names.join(" and "),
                super::pose_design::DUPLICATE_ANGLE.to_degrees(),
                design.distinct_orientations
            ),
        );
    }
    for &(i, j, angle) in &design.near_duplicates {
        warnings.push_with(&format!("near duplicate {stylus}"), || {
            format!(
                "stylus `{stylus}`: {} and {} have nearly the same orientation ({:.2}° apart)",
                label(i),
                label(j),
                angle.to_degrees()
            )
        });
    }
    if design.singular_values[2] < WEAK_SINGULAR_VALUE {
        warnings.push_with(
"weak design",
|| format!(
            "stylus `{stylus}`: the TCP is weakly determined along flange direction [{:.3}, {:.3}, {:.3}]: smallest singular value {:.3} of the pose design (noise amplified about {:.0}×); add orientations tilted about another axis",
            d.x,
            d.y,
            d.z,
            design.singular_values[2],
            1.0 / design.singular_values[2]
        ));
    }
    Ok(design)
}
