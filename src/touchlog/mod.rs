//! Touches: the pipeline stage where simulated and real data meet.
//!
//! A [`TouchLog`] holds every recorded flange pose of a calibration, grouped by
//! `(stylus, group)` in order of first appearance, in SI units. [`read_touch_log`] parses the
//! touch-log CSV of `shared/design.md` ([`read_touch_log_with`] also reads a controller's own
//! export: a [`Controller`] preset, column mapping, ignored columns); [`write_touch_log`]
//! writes the canonical format; a simulator builds a log with [`TouchLogBuilder`].

mod comments;
pub mod controller;
mod decimal;
mod fast_rows;
pub mod plausible;
mod read;
mod row_rotations;
mod station_comments;
mod stream_read;
mod write;

pub use comments::{CommentLine, RadiusItem, RadiusTarget, parse_comment, parse_positive_mm};
pub use controller::{Controller, ControllerPreset};
pub use decimal::parse_plain_decimal;
pub use read::{
    ReadOptions, parse_touch_log, parse_touch_log_with, read_touch_log, read_touch_log_with,
};
pub(crate) use read::{detect_delimiter, table_error};
pub use row_rotations::RowRotations;
pub use write::{format_touch_log, write_touch_log};

use crate::math::{
    Mat3, Vec3, abc_to_matrix, deg, euler_xyz_to_matrix, euler_zyz_to_matrix, matrix_to_abc,
    matrix_to_euler_xyz, matrix_to_euler_zyz, matrix_to_quaternion, matrix_to_rotvec,
    matrix_to_rpy, matrix_to_wpr, nearest_rotation, quaternion_to_matrix, rotation_angle_between,
    rotvec_to_matrix, rpy_to_matrix, wpr_to_matrix,
};
use std::collections::HashMap;
use std::hash::BuildHasherDefault;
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

/// Which orientation columns a log uses: one variant per column set, each with its
/// formula and the controllers that write it.
///
/// The conventions are those of `shared/facts.md`, "Orientation conventions" (quoted in
/// [`crate::math`]). A controller's own export names (`w,p,r`, `o,a,t`, UR's `rx,ry,rz`)
/// are mapped onto these columns by a [`controller`] preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OrientationFormat {
    /// `a_deg,b_deg,c_deg`: KUKA `R = Rz(A)·Ry(B)·Rx(C)` ("KUKA A, B, C: R =
    /// Rz(A)·Ry(B)·Rx(C)"; also the rotated Z-Y′-X″ angles of Nachi, Epson and ABB's Euler
    /// display).
    #[default]
    Abc,
    /// `roll_deg,pitch_deg,yaw_deg`: `R = Rz(yaw)·Ry(pitch)·Rx(roll)`.
    Rpy,
    /// `w_deg,p_deg,r_deg`: FANUC and Yaskawa fixed X-Y-Z angles, `R = Rz(R)·Ry(P)·Rx(W)`
    /// ("FANUC W, P, R: R = Rz(R)·Ry(P)·Rx(W)"; "fixed X-Y-Z (= R = Rz·Ry·Rx): FANUC,
    /// Yaskawa, Denso, Dobot, Hyundai").
    Wpr,
    /// `qw,qx,qy,qz`: unit quaternion, scalar first.
    Quaternion,
    /// `q1,q2,q3,q4`: ABB's unit quaternion, scalar first ("ABB: quaternion [q1, q2, q3,
    /// q4] with q1 the scalar part; (x, y, z, w) = (q2, q3, q4, q1)").
    AbbQuaternion,
    /// `xyz1_deg,xyz2_deg,xyz3_deg`: rotated X-Y′-Z″ Euler angles,
    /// `R = Rx(α₁)·Ry(α₂)·Rz(α₃)` (Stäubli; "Sources disagree on Stäubli (RoboDK's API
    /// groups it with Z-Y-Z): check against a controller before relying on it").
    EulerXyz,
    /// `zyz1_deg,zyz2_deg,zyz3_deg`: rotated Z-Y′-Z″ Euler angles,
    /// `R = Rz(α₁)·Ry(α₂)·Rz(α₃)` ("rotated Z-Y′-Z″: Kawasaki, Comau, Doosan").
    EulerZyz,
    /// `rotvec_x_rad,rotvec_y_rad,rotvec_z_rad`: rotation vector in radians, angle `|r|`,
    /// axis `r/|r|` (UR: "rotation vector [rx, ry, rz], angle θ = |r|, axis r/θ").
    RotationVector,
    /// `rotvec_x_deg,rotvec_y_deg,rotvec_z_deg`: the same rotation vector in degrees.
    RotationVectorDeg,
}

impl OrientationFormat {
    /// Every format, in the order the reader tries them.
    pub const ALL: [OrientationFormat; 9] = [
        OrientationFormat::Abc,
        OrientationFormat::Rpy,
        OrientationFormat::Wpr,
        OrientationFormat::Quaternion,
        OrientationFormat::AbbQuaternion,
        OrientationFormat::EulerXyz,
        OrientationFormat::EulerZyz,
        OrientationFormat::RotationVector,
        OrientationFormat::RotationVectorDeg,
    ];

    /// The header names of this format's columns.
    pub fn columns(self) -> &'static [&'static str] {
        match self {
            OrientationFormat::Abc => &["a_deg", "b_deg", "c_deg"],
            OrientationFormat::Rpy => &["roll_deg", "pitch_deg", "yaw_deg"],
            OrientationFormat::Wpr => &["w_deg", "p_deg", "r_deg"],
            OrientationFormat::Quaternion => &["qw", "qx", "qy", "qz"],
            OrientationFormat::AbbQuaternion => &["q1", "q2", "q3", "q4"],
            OrientationFormat::EulerXyz => &["xyz1_deg", "xyz2_deg", "xyz3_deg"],
            OrientationFormat::EulerZyz => &["zyz1_deg", "zyz2_deg", "zyz3_deg"],
            OrientationFormat::RotationVector => &["rotvec_x_rad", "rotvec_y_rad", "rotvec_z_rad"],
            OrientationFormat::RotationVectorDeg => {
                &["rotvec_x_deg", "rotvec_y_deg", "rotvec_z_deg"]
            }
        }
    }

    /// The format's name on the command line (`calibrate --orientation rpy`).
    pub fn name(self) -> &'static str {
        match self {
            OrientationFormat::Abc => "abc",
            OrientationFormat::Rpy => "rpy",
            OrientationFormat::Wpr => "wpr",
            OrientationFormat::Quaternion => "quaternion",
            OrientationFormat::AbbQuaternion => "abb-quaternion",
            OrientationFormat::EulerXyz => "euler-xyz",
            OrientationFormat::EulerZyz => "euler-zyz",
            OrientationFormat::RotationVector => "rotvec",
            OrientationFormat::RotationVectorDeg => "rotvec-deg",
        }
    }

    /// The format called `name` ([`OrientationFormat::name`], any case).
    pub fn by_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(name.trim()))
    }

    /// The number of orientation columns (3 or 4).
    pub fn column_count(self) -> usize {
        self.columns().len()
    }

    /// The rotation that the numbers `v` (in the order of [`OrientationFormat::columns`],
    /// as written: degrees, radians or quaternion components; the fourth slot unused by
    /// three columns) stand for. `None` for a quaternion whose norm is not 1 (within
    /// 1e-4).
    pub fn matrix(self, v: &[f64; 4]) -> Option<Mat3> {
        let d = |i: usize| deg(v[i]);
        Some(match self {
            OrientationFormat::Abc => abc_to_matrix(d(0), d(1), d(2)),
            OrientationFormat::Rpy => rpy_to_matrix(d(0), d(1), d(2)),
            OrientationFormat::Wpr => wpr_to_matrix(d(0), d(1), d(2)),
            OrientationFormat::EulerXyz => euler_xyz_to_matrix(d(0), d(1), d(2)),
            OrientationFormat::EulerZyz => euler_zyz_to_matrix(d(0), d(1), d(2)),
            // Both scalar first: qw,qx,qy,qz and ABB's q1,q2,q3,q4.
            OrientationFormat::Quaternion | OrientationFormat::AbbQuaternion => {
                quaternion_to_matrix(v[0], v[1], v[2], v[3])?
            }
            OrientationFormat::RotationVector => rotvec_to_matrix(&Vec3::new(v[0], v[1], v[2])),
            OrientationFormat::RotationVectorDeg => {
                rotvec_to_matrix(&(Vec3::new(v[0], v[1], v[2]) * deg(1.0)))
            }
        })
    }

    /// The numbers this format writes for `r` (the inverse of [`OrientationFormat::matrix`],
    /// in the format's canonical ranges).
    pub fn values(self, r: &Mat3) -> [f64; 4] {
        let d = |(a, b, c): (f64, f64, f64)| [a.to_degrees(), b.to_degrees(), c.to_degrees(), 0.0];
        match self {
            OrientationFormat::Abc => d(matrix_to_abc(r)),
            OrientationFormat::Rpy => d(matrix_to_rpy(r)),
            OrientationFormat::Wpr => d(matrix_to_wpr(r)),
            OrientationFormat::EulerXyz => d(matrix_to_euler_xyz(r)),
            OrientationFormat::EulerZyz => d(matrix_to_euler_zyz(r)),
            OrientationFormat::Quaternion | OrientationFormat::AbbQuaternion => {
                let (w, x, y, z) = matrix_to_quaternion(r);
                [w, x, y, z]
            }
            OrientationFormat::RotationVector => {
                let v = matrix_to_rotvec(r);
                [v.x, v.y, v.z, 0.0]
            }
            OrientationFormat::RotationVectorDeg => {
                let v = matrix_to_rotvec(r).map(f64::to_degrees);
                [v.x, v.y, v.z, 0.0]
            }
        }
    }

    /// `v` moved next to `reference` without changing the rotation it stands for: angles
    /// by whole turns (Euler formats), a quaternion's sign; so that a group's rows
    /// average without wrapping (179.9° and −179.9° average to 180°, not 0°).
    fn unwrapped(self, v: [f64; 4], reference: &[f64; 4]) -> [f64; 4] {
        match self {
            OrientationFormat::Quaternion | OrientationFormat::AbbQuaternion => {
                let dot: f64 = v.iter().zip(reference).map(|(a, b)| a * b).sum();
                if dot < 0.0 { v.map(|x| -x) } else { v }
            }
            OrientationFormat::RotationVector | OrientationFormat::RotationVectorDeg => v,
            _ => {
                let mut out = v;
                for (x, r) in out.iter_mut().zip(reference).take(3) {
                    *x -= 360.0 * ((*x - r) / 360.0).round();
                }
                out
            }
        }
    }

    /// The columns of every format, `a,b,c | …` (for messages).
    pub fn all_columns() -> String {
        Self::ALL
            .iter()
            .map(|f| f.columns().join(","))
            .collect::<Vec<_>>()
            .join(" | ")
    }
}

/// The unit of the flange position columns, chosen by their names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PositionUnit {
    /// `x_mm,y_mm,z_mm` (KUKA, ABB, FANUC, Yaskawa, Stäubli, Kawasaki, Comau pendants).
    #[default]
    Millimetre,
    /// `x_m,y_m,z_m` (UR: "URScript poses are metres and radians").
    Metre,
}

impl PositionUnit {
    /// Both units, in the order the reader tries them.
    pub const ALL: [PositionUnit; 2] = [PositionUnit::Millimetre, PositionUnit::Metre];

    /// The header names of the position columns in this unit.
    pub fn columns(self) -> &'static [&'static str; 3] {
        match self {
            PositionUnit::Millimetre => &["x_mm", "y_mm", "z_mm"],
            PositionUnit::Metre => &["x_m", "y_m", "z_m"],
        }
    }

    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            PositionUnit::Millimetre => crate::math::M_PER_MM,
            PositionUnit::Metre => 1.0,
        }
    }
}

/// Where a log's pose columns came from in its file, and the orientation numbers as the
/// file wrote them (per group), so that the log can be re-read under another convention
/// or unit without the file (convention detection, `calibrate --orientation`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SourceColumns {
    /// The unit the position columns were read in.
    pub position_unit: PositionUnit,
    /// The file's position columns (x, y, z): their index in a row and their header name
    /// as written.
    pub position: [(usize, String); 3],
    /// The file's orientation columns in the order of the log's
    /// [`OrientationFormat::columns`]: index in a row and header name as written.
    pub orientation: Vec<(usize, String)>,
    /// Per group (parallel to [`TouchLog::groups`]): the mean of its rows' orientation
    /// numbers as written, in the order of [`OrientationFormat::columns`] (angles moved by
    /// whole turns and quaternion signs flipped next to the group's first row before
    /// averaging; the fourth slot 0 for three columns). One entry per group, not per row,
    /// so that a million-row log stays small.
    pub group_orientation: Vec<[f64; 4]>,
}

/// One stylus of the probe as the log knows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Stylus {
    /// The stylus's name as written in the `stylus` column (non-empty).
    pub name: String,
    /// Its ruby ball radius in metres, when the log or the user states it.
    pub ball_radius: Option<f64>,
}

/// One station: a placement of the calibration sphere, or one sphere of an artefact (a
/// ball bar, a ball plate), as named in the `station` column (`"1"` when the log has no
/// such column).
#[derive(Debug, Clone, PartialEq)]
pub struct Station {
    /// The station's name as written in the `station` column (non-empty).
    pub name: String,
    /// Its own sphere radius in metres (`# sphere_radius_mm.NAME=…`), when stated; else
    /// the log-wide [`TouchLog::sphere_radius`] applies ([`TouchLog::sphere_radius_of`]).
    pub sphere_radius: Option<f64>,
}

/// A known distance between two stations' sphere centres
/// (`# station_distance_mm.A.B=VALUE`, `# station_distance_std_mm.A.B=VALUE`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationDistance {
    /// Index of the first station (into [`TouchLog::stations`]).
    pub a: usize,
    /// Index of the second station (`b != a`).
    pub b: usize,
    /// The centre distance, metres (positive).
    pub distance: f64,
    /// Its standard deviation, metres, when stated.
    pub std: Option<f64>,
}

/// One group: the touches of one stylus at one fixed flange orientation.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Index into [`TouchLog::styli`].
    pub stylus: usize,
    /// The group's label as written in the `group` column (non-empty; unique per stylus).
    pub label: String,
    /// Sphere touches or point alignments.
    pub kind: TouchKind,
    /// Index into [`TouchLog::stations`]: the sphere placement every touch of the group
    /// is on.
    pub station: usize,
    /// First touch index (into the touch arrays).
    pub start: usize,
    /// One past the last touch index (`end > start`).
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
    /// True TCPs (metres) by stylus name: the effective TCP of a simulated robot (the tool
    /// file's TCP with the part of the robot's error that no data can tell from a TCP
    /// absorbed), which a calibration converges to.
    pub tcp: Vec<(String, Vec3)>,
    /// The tool file's TCPs (metres) by stylus name, when they differ from `tcp`.
    pub tool_file_tcp: Vec<(String, Vec3)>,
    /// The true sphere centre (metres).
    pub sphere_center: Option<Vec3>,
    /// True sphere centres (metres) by station name (`# truth: station=A center_mm=…`).
    pub station_centers: Vec<(String, Vec3)>,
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
    /// Stations in order of first appearance (one, `"1"`, for a non-empty log without a
    /// `station` column).
    pub stations: Vec<Station>,
    /// Known distances between station centres, in file order.
    pub station_distances: Vec<StationDistance>,
    /// Groups in order of first appearance.
    pub groups: Vec<Group>,
    /// Flange centre positions in the base frame, metres.
    pub positions: Vec<Vec3>,
    /// Flange orientations in the base frame, one per touch like `positions` (each
    /// stored once per run of touches that repeat it).
    pub rotations: RowRotations,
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
    /// The file's pose columns and orientation numbers as written (`None` for a log not
    /// read from a file).
    pub source_columns: Option<SourceColumns>,
    /// Truth statements of a simulated log (empty for a measured one).
    pub truth: Truth,
    /// Other comment lines, without the leading `#`, kept for writing back.
    pub comments: Vec<String>,
}

impl TouchLog {
    /// Index of a stylus by name.
    pub fn stylus_index(&self, name: &str) -> Option<usize> {
        self.styli.iter().position(|s| s.name == name)
    }

    /// Index of a station by name.
    pub fn station_index(&self, name: &str) -> Option<usize> {
        self.stations.iter().position(|s| s.name == name)
    }

    /// The sphere radius at `station` (metres): the station's own radius, else the
    /// log-wide [`TouchLog::sphere_radius`].
    pub fn sphere_radius_of(&self, station: usize) -> Option<f64> {
        self.stations
            .get(station)
            .and_then(|s| s.sphere_radius)
            .or(self.sphere_radius)
    }

    /// Whether the log has more than one station.
    pub fn is_multi_station(&self) -> bool {
        self.stations.len() > 1
    }

    /// The station names, `` `a`, `b` `` (for messages).
    pub fn station_names(&self) -> String {
        self.stations
            .iter()
            .map(|s| format!("`{}`", s.name))
            .collect::<Vec<_>>()
            .join(", ")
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

    /// The log without the touches read from `lines` (`calibrate --exclude`): the groups
    /// keep their order and the rest of their touches (a group left with too few is the
    /// calibration's usual error naming it; one left with none is gone), the radii,
    /// stations, comments and truth are kept.
    ///
    /// # Errors
    /// The lines that are no touch of the log, ascending.
    pub fn without_lines(&self, lines: &[u64]) -> Result<TouchLog, Vec<u64>> {
        let mut unknown: Vec<u64> = lines
            .iter()
            .copied()
            .filter(|l| *l == 0 || !self.lines.contains(l))
            .collect();
        if !unknown.is_empty() {
            unknown.sort_unstable();
            unknown.dedup();
            return Err(unknown);
        }
        let rows: Vec<usize> = (0..self.len())
            .filter(|&i| lines.contains(&self.lines[i]))
            .collect();
        Ok(self.without_rows(&rows))
    }

    /// The log without the touches at indices `rows` (into the touch arrays), rebuilt as
    /// [`TouchLog::without_lines`] says.
    pub fn without_rows(&self, rows: &[usize]) -> TouchLog {
        let mut b = TouchLogBuilder::with_capacity(self.len());
        for s in &self.stations {
            b.station(&s.name);
        }
        for g in &self.groups {
            let name = &self.styli[g.stylus].name;
            for i in (g.start..g.end).filter(|i| !rows.contains(i)) {
                let row = TouchRow {
                    position: self.positions[i],
                    rotation: self.rotations[i],
                    line: self.lines.get(i).copied().unwrap_or(0),
                    approach: self.approach.as_ref().map(|a| a[i]),
                    stop: self.stop.as_ref().map(|s| s[i]),
                    joints: self.joints.as_ref().map(|j| j[i]),
                };
                // The rows come from a consistent log: the same kind per group and the
                // same optional columns on every row.
                b.push_at(name, &g.label, &self.stations[g.station].name, g.kind, row)
                    .expect("rows of a consistent log");
            }
        }
        let mut log = b.finish().expect("rows of a consistent log");
        for s in &mut log.styli {
            s.ball_radius = self
                .styli
                .iter()
                .find(|o| o.name == s.name)
                .and_then(|o| o.ball_radius);
        }
        // The station list as it was (with the radii), even a station left without rows,
        // so that the indices and the known distances stay valid.
        log.stations = self.stations.clone();
        // The file's columns stay what they were; the orientation numbers as written
        // stay those of every group that keeps a row (their mean over the rows as read).
        let source_columns = self.source_columns.as_ref().map(|columns| SourceColumns {
            group_orientation: self
                .groups
                .iter()
                .zip(&columns.group_orientation)
                .filter(|(g, _)| (g.start..g.end).any(|i| !rows.contains(&i)))
                .map(|(_, o)| *o)
                .collect(),
            ..columns.clone()
        });
        TouchLog {
            source: self.source.clone(),
            source_columns,
            station_distances: self.station_distances.clone(),
            sphere_radius: self.sphere_radius,
            orientation_format: self.orientation_format,
            truth: self.truth.clone(),
            comments: self.comments.clone(),
            ..log
        }
    }
}

/// The station of a row when the log has no `station` column.
pub const DEFAULT_STATION: &str = "1";

/// Where a row belongs: its stylus, group, station and kind, as written.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowPlace<'a> {
    /// The stylus's name.
    pub stylus: &'a str,
    /// The group's label.
    pub group: &'a str,
    /// The station's name ([`DEFAULT_STATION`] without a `station` column).
    pub station: &'a str,
    /// Sphere touch or point alignment.
    pub kind: TouchKind,
}

/// One touch to add to a [`TouchLogBuilder`].
#[derive(Debug, Clone, Copy)]
pub struct TouchRow {
    /// Flange position in the base frame, metres.
    pub position: Vec3,
    /// Flange orientation in the base frame.
    pub rotation: Mat3,
    /// Source line (0 if none).
    pub line: u64,
    /// Unit approach direction in the base frame, if recorded.
    pub approach: Option<Vec3>,
    /// Flange position after the stop, base frame, metres, if recorded.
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

/// The rows of one piece of a file read on its own (in parallel with the other pieces),
/// to be added to a [`TouchLogBuilder`] in file order ([`TouchLogBuilder::push_chunk`]).
/// It owns the labels it names, so that the text it was read from can go before the
/// rows are added (the streamed reader keeps only a few blocks of a file).
#[derive(Debug, Default)]
pub(crate) struct ChunkRows {
    /// The labels of the piece's groups (stylus, group, station), one after another.
    labels: String,
    /// The groups of the piece in order of first appearance, each with the place of its
    /// first row (label ranges in `labels`).
    groups: Vec<ChunkGroup>,
    /// Per row: its group (index into `groups`).
    pub(crate) row_group: Vec<u32>,
    /// Per row: its line, counted from the piece's first line (0).
    pub(crate) lines: Vec<u32>,
    /// Per row: its flange position (metres).
    pub(crate) positions: Vec<Vec3>,
    /// Per row: its flange orientation.
    pub(crate) rotations: RowRotations,
    /// Per row: its orientation numbers as written.
    pub(crate) raw: Vec<[f64; 4]>,
    /// The optional columns, as in the builder.
    approach: Extra<Vec3>,
    stop: Extra<Vec3>,
    joints: Extra<[f64; 6]>,
}

/// A group of a [`ChunkRows`]: where its labels are in the chunk's `labels` (byte ends
/// of the stylus, group and station labels, which follow each other) and its kind.
#[derive(Debug, Clone, Copy)]
struct ChunkGroup {
    start: u32,
    ends: [u32; 3],
    kind: TouchKind,
}

impl ChunkRows {
    /// An empty piece with room for `rows` rows.
    pub(crate) fn with_capacity(rows: usize) -> Self {
        ChunkRows {
            row_group: Vec::with_capacity(rows),
            lines: Vec::with_capacity(rows),
            positions: Vec::with_capacity(rows),
            rotations: RowRotations::with_capacity(rows),
            raw: Vec::with_capacity(rows),
            ..ChunkRows::default()
        }
    }

    /// Adds a group with the place of its first row; its index.
    pub(crate) fn add_group(&mut self, place: RowPlace<'_>) -> u32 {
        let start = self.labels.len() as u32;
        let mut ends = [0u32; 3];
        for (end, label) in ends
            .iter_mut()
            .zip([place.stylus, place.group, place.station])
        {
            self.labels.push_str(label);
            *end = self.labels.len() as u32;
        }
        self.groups.push(ChunkGroup {
            start,
            ends,
            kind: place.kind,
        });
        (self.groups.len() - 1) as u32
    }

    /// The place of group `g`'s first row.
    pub(crate) fn group(&self, g: u32) -> RowPlace<'_> {
        let ChunkGroup { start, ends, kind } = self.groups[g as usize];
        let label = |a: u32, b: u32| &self.labels[a as usize..b as usize];
        RowPlace {
            stylus: label(start, ends[0]),
            group: label(ends[0], ends[1]),
            station: label(ends[1], ends[2]),
            kind,
        }
    }

    /// Adds a row of group `g` (index into `groups`) on `line` (counted from the piece's
    /// first line).
    #[inline]
    pub(crate) fn push(&mut self, g: u32, line: u32, row: TouchRow, raw: [f64; 4]) {
        self.row_group.push(g);
        self.lines.push(line);
        self.positions.push(row.position);
        self.rotations.push(row.rotation);
        self.raw.push(raw);
        self.approach.push(row.approach);
        self.stop.push(row.stop);
        self.joints.push(row.joints);
    }

    /// The number of rows.
    pub(crate) fn len(&self) -> usize {
        self.row_group.len()
    }
}

/// The hasher of the builder's name maps: FxHash's multiply and rotate, much faster than
/// the default SipHash on short labels (the labels are the file's own: no defence
/// against chosen collisions is needed).
pub(crate) type LabelHash = BuildHasherDefault<LabelHasher>;

/// See [`LabelHash`].
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct LabelHasher(u64);

impl LabelHasher {
    #[inline]
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

impl std::hash::Hasher for LabelHasher {
    #[inline]
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.add(u64::from_le_bytes(c.try_into().expect("eight bytes")));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut word = [0u8; 8];
            word[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(word));
        }
    }

    #[inline]
    fn write_u8(&mut self, i: u8) {
        self.add(u64::from(i));
    }

    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }

    #[inline]
    fn finish(&self) -> u64 {
        self.0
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
    /// A group holds rows of two stations.
    MixedStations {
        /// The group label.
        group: String,
        /// The station the group started with.
        first: String,
        /// The station of the row that differs.
        row: String,
    },
}

#[derive(Debug)]
struct PendingGroup {
    stylus: usize,
    label: String,
    kind: TouchKind,
    station: usize,
    rows: usize,
    /// The orientation numbers as written: the first row's and the sum of all (each moved
    /// next to the first), and how many rows gave them.
    raw_first: [f64; 4],
    raw_sum: [f64; 4],
    raw_rows: usize,
}

/// Builds a [`TouchLog`] from rows in any order; groups keep their order of first
/// appearance and rows their order within a group.
///
/// Rows are stored as they arrive (no allocation per row beyond the arrays' growth) and
/// laid out group after group by a stable counting sort in [`TouchLogBuilder::finish`],
/// which is skipped when the groups already arrived one after the other.
#[derive(Debug, Default)]
pub struct TouchLogBuilder {
    styli: Vec<Stylus>,
    stylus_index: HashMap<String, usize, LabelHash>,
    stations: Vec<Station>,
    /// Per stylus: group label → group index.
    group_index: Vec<HashMap<String, usize, LabelHash>>,
    groups: Vec<PendingGroup>,
    last_group: Option<usize>,
    row_group: Vec<u32>,
    positions: Vec<Vec3>,
    rotations: RowRotations,
    lines: Vec<u64>,
    /// The optional columns: the values of the rows that have them (all rows or none in
    /// a consistent log), so that a log without them stores nothing per row.
    approach: Extra<Vec3>,
    stop: Extra<Vec3>,
    joints: Extra<[f64; 6]>,
}

/// An optional column's values in row order, of the rows that have one, and whether a
/// row without one came before any with one.
#[derive(Debug)]
struct Extra<T> {
    values: Vec<T>,
    /// Rows pushed without a value.
    missing: usize,
    /// Room to reserve at the first value (the builder's capacity).
    capacity: usize,
}

impl<T> Default for Extra<T> {
    fn default() -> Self {
        Extra {
            values: Vec::new(),
            missing: 0,
            capacity: 0,
        }
    }
}

impl<T: Copy> Extra<T> {
    /// Appends the values of `other` (rows after this one's).
    fn extend(&mut self, other: &Extra<T>) {
        if !other.values.is_empty() && self.values.capacity() == 0 {
            self.values.reserve(self.capacity);
        }
        self.values.extend_from_slice(&other.values);
        self.missing += other.missing;
    }

    fn push(&mut self, value: Option<T>) {
        match value {
            Some(v) => {
                if self.values.capacity() == 0 {
                    self.values.reserve(self.capacity);
                }
                self.values.push(v);
            }
            None => self.missing += 1,
        }
    }
}

impl TouchLogBuilder {
    /// An empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty builder with room for `rows` touches.
    pub fn with_capacity(rows: usize) -> Self {
        TouchLogBuilder {
            row_group: Vec::with_capacity(rows),
            positions: Vec::with_capacity(rows),
            rotations: RowRotations::with_capacity(rows),
            lines: Vec::with_capacity(rows),
            approach: Extra {
                capacity: rows,
                ..Extra::default()
            },
            stop: Extra {
                capacity: rows,
                ..Extra::default()
            },
            joints: Extra {
                capacity: rows,
                ..Extra::default()
            },
            ..Self::default()
        }
    }

    /// Adds a stylus (or returns the existing one's index).
    pub fn stylus(&mut self, name: &str) -> usize {
        // Rows usually arrive stylus after stylus.
        if let Some(g) = self.last_group {
            let s = self.groups[g].stylus;
            if self.styli[s].name == name {
                return s;
            }
        }
        if let Some(&i) = self.stylus_index.get(name) {
            return i;
        }
        let i = self.styli.len();
        self.styli.push(Stylus {
            name: name.to_string(),
            ball_radius: None,
        });
        self.stylus_index.insert(name.to_string(), i);
        self.group_index.push(HashMap::default());
        i
    }

    /// Adds a station (or returns the existing one's index).
    pub fn station(&mut self, name: &str) -> usize {
        // Few stations, usually one: a linear search.
        if let Some(i) = self.stations.iter().position(|s| s.name == name) {
            return i;
        }
        self.stations.push(Station {
            name: name.to_string(),
            sphere_radius: None,
        });
        self.stations.len() - 1
    }

    fn group(&mut self, stylus: usize, label: &str, kind: TouchKind, station: usize) -> usize {
        if let Some(g) = self.last_group {
            let p = &self.groups[g];
            if p.stylus == stylus && p.label == label {
                return g;
            }
        }
        if let Some(&g) = self.group_index[stylus].get(label) {
            return g;
        }
        let g = self.groups.len();
        self.groups.push(PendingGroup {
            stylus,
            label: label.to_string(),
            kind,
            station,
            rows: 0,
            raw_first: [0.0; 4],
            raw_sum: [0.0; 4],
            raw_rows: 0,
        });
        self.group_index[stylus].insert(label.to_string(), g);
        g
    }

    /// Adds one touch of `stylus` in group `group` at station `"1"`.
    ///
    /// # Errors
    /// As [`TouchLogBuilder::push_at`].
    pub fn push(
        &mut self,
        stylus: &str,
        group: &str,
        kind: TouchKind,
        row: TouchRow,
    ) -> Result<(), BuildError> {
        self.push_at(stylus, group, DEFAULT_STATION, kind, row)
    }

    /// Adds one touch of `stylus` in group `group` on the sphere at `station`.
    ///
    /// # Errors
    /// [`BuildError::MixedKinds`] when the group already holds rows of the other kind;
    /// [`BuildError::MixedStations`] when it already holds rows of another station.
    pub fn push_at(
        &mut self,
        stylus: &str,
        group: &str,
        station: &str,
        kind: TouchKind,
        row: TouchRow,
    ) -> Result<(), BuildError> {
        let g = self.place(RowPlace {
            stylus,
            group,
            station,
            kind,
        })?;
        self.push_to(g, row);
        Ok(())
    }

    /// The index of the group a row at `place` belongs to (made when new), as
    /// [`TouchLogBuilder::push_at`] finds it.
    ///
    /// # Errors
    /// As [`TouchLogBuilder::push_at`].
    fn place(&mut self, place: RowPlace<'_>) -> Result<usize, BuildError> {
        let RowPlace {
            stylus,
            group,
            station,
            kind,
        } = place;
        let s = self.stylus(stylus);
        // Rows usually arrive station after station: the last group's station first.
        let st = match self.last_group.map(|g| self.groups[g].station) {
            Some(st) if self.stations[st].name == station => st,
            _ => self.station(station),
        };
        let g = self.group(s, group, kind, st);
        let pending = &mut self.groups[g];
        if pending.kind != kind {
            return Err(BuildError::MixedKinds {
                group: pending.label.clone(),
                first: pending.kind,
            });
        }
        if pending.station != st {
            return Err(BuildError::MixedStations {
                group: pending.label.clone(),
                first: self.stations[pending.station].name.clone(),
                row: station.to_string(),
            });
        }
        self.last_group = Some(g);
        Ok(g)
    }

    /// Adds one touch to group `g` (a [`TouchLogBuilder::place`]).
    #[inline]
    fn push_to(&mut self, g: usize, row: TouchRow) {
        self.groups[g].rows += 1;
        self.last_group = Some(g);
        self.row_group.push(g as u32);
        self.positions.push(row.position);
        self.rotations.push(row.rotation);
        self.lines.push(row.line);
        self.approach.push(row.approach);
        self.stop.push(row.stop);
        self.joints.push(row.joints);
    }

    /// [`TouchLogBuilder::push_at`] that also keeps the row's orientation numbers as written
    /// (`raw`, in the order of `format.columns()`), averaged per group into
    /// [`SourceColumns::group_orientation`] (a reader calls this for every row, or never).
    ///
    /// # Errors
    /// As [`TouchLogBuilder::push`].
    pub fn push_with_orientation(
        &mut self,
        place: RowPlace<'_>,
        row: TouchRow,
        raw: [f64; 4],
        format: OrientationFormat,
    ) -> Result<(), BuildError> {
        let g = self.place(place)?;
        self.push_to(g, row);
        self.add_orientation(g, raw, format);
        Ok(())
    }

    /// Adds the rows of a chunk read on its own ([`ChunkRows`]) after the rows already
    /// pushed, as [`TouchLogBuilder::push_with_orientation`] would add them one by one;
    /// `first_line` is the line of the chunk's first line (its rows' lines are counted
    /// from 0).
    ///
    /// # Errors
    /// As [`TouchLogBuilder::push`] (the error of the chunk's first group that fails).
    pub(crate) fn push_chunk(
        &mut self,
        chunk: &ChunkRows,
        first_line: u64,
        format: OrientationFormat,
    ) -> Result<(), BuildError> {
        let groups = (0..chunk.groups.len() as u32)
            .map(|g| self.place(chunk.group(g)))
            .collect::<Result<Vec<usize>, _>>()?;
        for (&local, &raw) in chunk.row_group.iter().zip(&chunk.raw) {
            let g = groups[local as usize];
            self.groups[g].rows += 1;
            self.row_group.push(g as u32);
            self.add_orientation(g, raw, format);
        }
        if let Some(&last) = chunk.row_group.last() {
            self.last_group = Some(groups[last as usize]);
        }
        self.positions.extend_from_slice(&chunk.positions);
        for &r in chunk.rotations.iter() {
            self.rotations.push(r);
        }
        self.lines
            .extend(chunk.lines.iter().map(|&l| first_line + u64::from(l)));
        self.approach.extend(&chunk.approach);
        self.stop.extend(&chunk.stop);
        self.joints.extend(&chunk.joints);
        Ok(())
    }

    /// Adds a row's orientation numbers as written to group `g`'s mean.
    #[inline]
    fn add_orientation(&mut self, g: usize, raw: [f64; 4], format: OrientationFormat) {
        let pending = &mut self.groups[g];
        if pending.raw_rows == 0 {
            pending.raw_first = raw;
        }
        let v = format.unwrapped(raw, &pending.raw_first);
        for (s, x) in pending.raw_sum.iter_mut().zip(v) {
            *s += x;
        }
        pending.raw_rows += 1;
    }

    /// Finishes the log: lays the touches out group after group and computes each group's
    /// mean orientation.
    ///
    /// # Errors
    /// [`BuildError::InconsistentExtras`] when an optional column is present on some rows
    /// only.
    pub fn finish(self) -> Result<TouchLog, BuildError> {
        let n = self.positions.len();
        // Where each group starts in the final layout.
        let mut starts = Vec::with_capacity(self.groups.len());
        let mut next = 0usize;
        for g in &self.groups {
            starts.push(next);
            next += g.rows;
        }
        let sorted = self.row_group.windows(2).all(|w| w[0] <= w[1]);
        let order: Option<Vec<usize>> = (!sorted).then(|| {
            let mut cursor = starts.clone();
            let mut order = vec![0usize; n];
            for (row, &g) in self.row_group.iter().enumerate() {
                order[cursor[g as usize]] = row;
                cursor[g as usize] += 1;
            }
            order
        });
        let order = order.as_deref();
        let positions = permuted(self.positions, order);
        let rotations = match order {
            None => self.rotations,
            Some(order) => self.rotations.permuted(order),
        };
        let lines = permuted(self.lines, order);
        let approach = extra(self.approach, order, "approach_x,approach_y,approach_z")?;
        let stop = extra(self.stop, order, "stop_x_mm,stop_y_mm,stop_z_mm")?;
        let joints = extra(self.joints, order, "j1_deg..j6_deg")?;
        let source_columns = self
            .groups
            .iter()
            .all(|g| g.raw_rows == g.rows && g.rows > 0)
            .then(|| SourceColumns {
                group_orientation: self
                    .groups
                    .iter()
                    .map(|g| g.raw_sum.map(|s| s / g.raw_rows as f64))
                    .collect(),
                ..SourceColumns::default()
            });
        let mut groups = Vec::with_capacity(self.groups.len());
        for (pending, start) in self.groups.into_iter().zip(starts) {
            let end = start + pending.rows;
            let group_rotations = rotations.range(start, end);
            let (rotation, rotation_spread) = match group_rotations.clone().next() {
                // One orientation repeated exactly (simulated logs, most real ones).
                Some(first) if group_rotations.clone().all(|r| r == first) => (*first, 0.0),
                _ => {
                    let sum: Mat3 = group_rotations.clone().sum();
                    let rotation = nearest_rotation(&sum);
                    let spread = group_rotations
                        .map(|r| rotation_angle_between(r, &rotation))
                        .fold(0.0, f64::max);
                    (rotation, spread)
                }
            };
            groups.push(Group {
                stylus: pending.stylus,
                label: pending.label,
                kind: pending.kind,
                station: pending.station,
                start,
                end,
                rotation,
                rotation_spread,
            });
        }
        Ok(TouchLog {
            styli: self.styli,
            stations: self.stations,
            groups,
            positions,
            rotations,
            lines,
            approach,
            stop,
            joints,
            source_columns,
            ..TouchLog::default()
        })
    }
}

fn permuted<T: Copy>(values: Vec<T>, order: Option<&[usize]>) -> Vec<T> {
    match order {
        None => values,
        Some(order) => order.iter().map(|&i| values[i]).collect(),
    }
}

/// An optional column: all rows have it (laid out by `order`), or none.
fn extra<T: Copy>(
    values: Extra<T>,
    order: Option<&[usize]>,
    name: &'static str,
) -> Result<Option<Vec<T>>, BuildError> {
    match (values.values.is_empty(), values.missing) {
        (true, _) => Ok(None),
        (false, 0) => Ok(Some(permuted(values.values, order))),
        (false, _) => Err(BuildError::InconsistentExtras(name)),
    }
}
