//! Touches: the pipeline stage where simulated and real data meet.
//!
//! A [`TouchLog`] holds every recorded flange pose of a calibration, grouped by
//! `(stylus, group)` in order of first appearance, in SI units. [`read`] parses the
//! touch-log CSV of `shared/design.md`; [`write`] writes the same format; a simulator
//! builds a log with [`TouchLogBuilder`].

mod comments;
mod read;
mod write;

pub use comments::parse_positive_mm;
pub use read::{parse_touch_log, read_touch_log};
pub use write::{format_touch_log, write_touch_log};

use crate::math::{Mat3, Vec3, nearest_rotation, rotation_angle_between};
use std::collections::HashMap;
use std::path::PathBuf;

/// What a recorded pose is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TouchKind {
    /// A probe touch on the calibration sphere (trigger pose).
    Sphere,
    /// The tip aligned by an operator on a fixed point (the manual four-point method).
    Point,
}

impl TouchKind {
    /// The name used in the `kind` column.
    pub fn name(self) -> &'static str {
        match self {
            TouchKind::Sphere => "sphere",
            TouchKind::Point => "point",
        }
    }
}

/// Which orientation columns a log uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OrientationFormat {
    /// `a_deg,b_deg,c_deg`: KUKA `R = Rz(A)·Ry(B)·Rx(C)`.
    #[default]
    Abc,
    /// `roll_deg,pitch_deg,yaw_deg`: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    Rpy,
    /// `qw,qx,qy,qz`: unit quaternion, scalar first.
    Quaternion,
    /// `rotvec_x_rad,rotvec_y_rad,rotvec_z_rad`: rotation vector (UR).
    RotationVector,
}

impl OrientationFormat {
    /// Every format, in the order the reader tries them.
    pub const ALL: [OrientationFormat; 4] = [
        OrientationFormat::Abc,
        OrientationFormat::Rpy,
        OrientationFormat::Quaternion,
        OrientationFormat::RotationVector,
    ];

    /// The header names of this format's columns.
    pub fn columns(self) -> &'static [&'static str] {
        match self {
            OrientationFormat::Abc => &["a_deg", "b_deg", "c_deg"],
            OrientationFormat::Rpy => &["roll_deg", "pitch_deg", "yaw_deg"],
            OrientationFormat::Quaternion => &["qw", "qx", "qy", "qz"],
            OrientationFormat::RotationVector => &["rotvec_x_rad", "rotvec_y_rad", "rotvec_z_rad"],
        }
    }
}

/// One stylus of the probe as the log knows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Stylus {
    /// The stylus's name (the `stylus` column).
    pub name: String,
    /// Its ruby ball radius in metres, when the log or the user states it.
    pub ball_radius: Option<f64>,
}

/// One group: the touches of one stylus at one fixed flange orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Index into [`TouchLog::styli`].
    pub stylus: usize,
    /// The value of the `group` column.
    pub label: String,
    /// Sphere touches or point alignments.
    pub kind: TouchKind,
    /// First touch index (into the touch arrays).
    pub start: usize,
    /// One past the last touch index.
    pub end: usize,
    /// The group's orientation: the rotation nearest to the mean of its rows' rotations.
    pub rotation: Mat3,
    /// The largest angle (radians) between one row's orientation and `rotation`.
    pub rotation_spread: f64,
}

impl Group {
    /// The number of touches in the group.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether the group is empty (never true for a group built from rows).
    pub fn is_empty(&self) -> bool {
        self.end == self.start
    }
}

/// Statements about the truth behind a simulated log (`# truth:` comment lines).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Truth {
    /// True TCPs (metres) by stylus name.
    pub tcp: Vec<(String, Vec3)>,
    /// The true sphere centre (metres).
    pub sphere_center: Option<Vec3>,
}

/// A whole touch log in SI units, grouped, ready for calibration.
///
/// The touch arrays (`positions`, `rotations`, `lines` and the optional ones) are stored
/// group after group, so that group `g` owns indices `groups[g].start..groups[g].end`.
#[derive(Debug, Clone, Default)]
pub struct TouchLog {
    /// Where the log came from (for messages); empty for a simulated log.
    pub source: PathBuf,
    /// Styli in order of first appearance.
    pub styli: Vec<Stylus>,
    /// Groups in order of first appearance.
    pub groups: Vec<Group>,
    /// Flange centre positions in the base frame, metres.
    pub positions: Vec<Vec3>,
    /// Flange orientations in the base frame.
    pub rotations: Vec<Mat3>,
    /// The 1-based line of each touch in its file (0 when not read from a file).
    pub lines: Vec<u64>,
    /// Unit approach directions (base frame), when the log has them.
    pub approach: Option<Vec<Vec3>>,
    /// Flange positions after the stop (metres), when the log has them.
    pub stop: Option<Vec<Vec3>>,
    /// Joint angles (radians), when the log has them.
    pub joints: Option<Vec<[f64; 6]>>,
    /// The calibration sphere's radius in metres, when stated.
    pub sphere_radius: Option<f64>,
    /// The orientation columns the log was read with (and is written with).
    pub orientation_format: OrientationFormat,
    /// Truth statements of a simulated log.
    pub truth: Truth,
    /// Other comment lines, without the leading `#`, kept for writing back.
    pub comments: Vec<String>,
}

impl TouchLog {
    /// Index of a stylus by name.
    pub fn stylus_index(&self, name: &str) -> Option<usize> {
        self.styli.iter().position(|s| s.name == name)
    }

    /// The groups of one stylus, in order of first appearance.
    pub fn groups_of(&self, stylus: usize) -> impl Iterator<Item = &Group> + '_ {
        self.groups.iter().filter(move |g| g.stylus == stylus)
    }

    /// The positions of one group.
    pub fn group_positions(&self, group: &Group) -> &[Vec3] {
        &self.positions[group.start..group.end]
    }

    /// The number of touches.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the log has no touches.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The line (for messages) of a group's first touch.
    pub fn group_line(&self, group: &Group) -> u64 {
        self.lines.get(group.start).copied().unwrap_or(0)
    }
}

/// One touch to add to a [`TouchLogBuilder`].
#[derive(Debug, Clone, Copy)]
pub struct TouchRow {
    /// Flange position in the base frame, metres.
    pub position: Vec3,
    /// Flange orientation.
    pub rotation: Mat3,
    /// Source line (0 if none).
    pub line: u64,
    /// Approach direction, if recorded.
    pub approach: Option<Vec3>,
    /// Position after the stop, if recorded.
    pub stop: Option<Vec3>,
    /// Joint angles (radians), if recorded.
    pub joints: Option<[f64; 6]>,
}

impl TouchRow {
    /// A row with only a pose.
    pub fn pose(position: Vec3, rotation: Mat3) -> Self {
        TouchRow {
            position,
            rotation,
            line: 0,
            approach: None,
            stop: None,
            joints: None,
        }
    }
}

/// Why a row cannot be added to a log.
#[derive(Debug, Clone, PartialEq)]
pub enum BuildError {
    /// A group holds rows of both kinds.
    MixedKinds {
        /// The group label.
        group: String,
        /// The kind the group started with.
        first: TouchKind,
    },
    /// Some rows have an optional column and others do not.
    InconsistentExtras(&'static str),
}

#[derive(Debug, Default)]
struct PendingGroup {
    stylus: usize,
    label: String,
    kind: Option<TouchKind>,
    rows: Vec<TouchRow>,
}

/// Builds a [`TouchLog`] from rows in any order; groups keep their order of first
/// appearance and rows their order within a group.
#[derive(Debug, Default)]
pub struct TouchLogBuilder {
    styli: Vec<Stylus>,
    stylus_index: HashMap<String, usize>,
    groups: Vec<PendingGroup>,
    group_index: HashMap<(usize, String), usize>,
    rows: usize,
}

impl TouchLogBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a stylus (or returns the existing one's index).
    pub fn stylus(&mut self, name: &str) -> usize {
        if let Some(&i) = self.stylus_index.get(name) {
            return i;
        }
        let i = self.styli.len();
        self.styli.push(Stylus {
            name: name.to_string(),
            ball_radius: None,
        });
        self.stylus_index.insert(name.to_string(), i);
        i
    }

    /// Adds one touch of `stylus` in group `group`.
    ///
    /// # Errors
    /// [`BuildError::MixedKinds`] when the group already holds rows of the other kind.
    pub fn push(
        &mut self,
        stylus: &str,
        group: &str,
        kind: TouchKind,
        row: TouchRow,
    ) -> Result<(), BuildError> {
        let s = self.stylus(stylus);
        let key = (s, group.to_string());
        let gi = match self.group_index.get(&key) {
            Some(&g) => g,
            None => {
                let g = self.groups.len();
                self.groups.push(PendingGroup {
                    stylus: s,
                    label: group.to_string(),
                    kind: None,
                    rows: Vec::new(),
                });
                self.group_index.insert(key, g);
                g
            }
        };
        let pending = &mut self.groups[gi];
        match pending.kind {
            None => pending.kind = Some(kind),
            Some(k) if k != kind => {
                return Err(BuildError::MixedKinds {
                    group: pending.label.clone(),
                    first: k,
                });
            }
            Some(_) => {}
        }
        pending.rows.push(row);
        self.rows += 1;
        Ok(())
    }

    /// Finishes the log: lays the touches out group after group and computes each group's
    /// mean orientation.
    ///
    /// # Errors
    /// [`BuildError::InconsistentExtras`] when an optional column is present on some rows
    /// only.
    pub fn finish(self) -> Result<TouchLog, BuildError> {
        let n = self.rows;
        let first = self.groups.first().and_then(|g| g.rows.first());
        let has_approach = first.is_some_and(|r| r.approach.is_some());
        let has_stop = first.is_some_and(|r| r.stop.is_some());
        let has_joints = first.is_some_and(|r| r.joints.is_some());
        let mut log = TouchLog {
            styli: self.styli,
            positions: Vec::with_capacity(n),
            rotations: Vec::with_capacity(n),
            lines: Vec::with_capacity(n),
            approach: has_approach.then(|| Vec::with_capacity(n)),
            stop: has_stop.then(|| Vec::with_capacity(n)),
            joints: has_joints.then(|| Vec::with_capacity(n)),
            ..TouchLog::default()
        };
        for pending in self.groups {
            let start = log.positions.len();
            let mut sum = Mat3::zeros();
            for row in &pending.rows {
                log.positions.push(row.position);
                log.rotations.push(row.rotation);
                log.lines.push(row.line);
                push_extra(
                    &mut log.approach,
                    row.approach,
                    "approach_x,approach_y,approach_z",
                )?;
                push_extra(&mut log.stop, row.stop, "stop_x_mm,stop_y_mm,stop_z_mm")?;
                push_extra(&mut log.joints, row.joints, "j1_deg..j6_deg")?;
                sum += row.rotation;
            }
            let end = log.positions.len();
            let rotation = nearest_rotation(&sum);
            let rotation_spread = log.rotations[start..end]
                .iter()
                .map(|r| rotation_angle_between(r, &rotation))
                .fold(0.0, f64::max);
            log.groups.push(Group {
                stylus: pending.stylus,
                label: pending.label,
                kind: pending.kind.unwrap_or(TouchKind::Sphere),
                start,
                end,
                rotation,
                rotation_spread,
            });
        }
        Ok(log)
    }
}

fn push_extra<T>(
    column: &mut Option<Vec<T>>,
    value: Option<T>,
    name: &'static str,
) -> Result<(), BuildError> {
    match (column.as_mut(), value) {
        (Some(c), Some(v)) => {
            c.push(v);
            Ok(())
        }
        (None, None) => Ok(()),
        _ => Err(BuildError::InconsistentExtras(name)),
    }
}
