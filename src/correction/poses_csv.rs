//! The pose table of `tcpcal correct`: one pose a row, in the touch log's column
//! conventions (positions `x_mm,y_mm,z_mm` or `x_m,y_m,z_m`, one orientation set of
//! [`OrientationFormat`], a controller's own names through a [`Controller`] preset), an
//! optional `name` column and optional joints `j1_deg..j6_deg` (a seed: the nominal
//! solution nearest them chooses the configuration). Comment lines (`#`) and blank lines
//! are skipped; fields are separated by `,`, `;` or a tab (the most frequent on the
//! header line). Written back with the same columns, in the same order and units, and
//! the joints.

use crate::error::Result;
use crate::math::deg;
use crate::robot::{Joints, Pose};
use crate::touchlog::{Controller, OrientationFormat, PositionUnit, detect_delimiter, table_error};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The optional column naming a pose.
const NAME: &str = "name";
/// The joint columns.
pub const JOINTS: [&str; 6] = ["j1_deg", "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"];

/// What a column of the table holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The pose's name.
    Name,
    /// Position coordinate `k` (x, y, z) in the table's unit.
    Position(usize),
    /// Orientation number `k` in the order of the format's columns.
    Orientation(usize),
    /// Joint `k` in degrees.
    Joint(usize),
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRow {
    /// The 1-based line in the file.
    pub line: u64,
    /// The `name` column's value, when there is one.
    pub name: Option<String>,
    /// The pose, base frame, SI.
    pub pose: Pose,
    /// The row's joints (radians), when the table has them.
    pub joints: Option<Joints>,
}

/// A pose table as read: its columns (to write it back the same way) and rows.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseTable {
    /// The file (for messages).
    pub source: PathBuf,
    /// The columns as the header writes them, with what each holds.
    pub columns: Vec<(String, Role)>,
    /// The field delimiter.
    pub delimiter: u8,
    /// The unit of the position columns.
    pub position_unit: PositionUnit,
    /// The orientation columns' format.
    pub format: OrientationFormat,
    /// The rows in file order.
    pub rows: Vec<PoseRow>,
}

/// The fields of `line`, trimmed, without surrounding double quotes.
fn fields(line: &str, delimiter: u8) -> Vec<&str> {
    line.split(char::from(delimiter))
        .map(|f| {
            let f = f.trim();
            f.strip_prefix('"')
                .and_then(|f| f.strip_suffix('"'))
                .unwrap_or(f)
        })
        .collect()
}

/// The columns a pose table may have, for messages.
fn known_columns() -> String {
    format!(
        "positions x_mm,y_mm,z_mm | x_m,y_m,z_m, one orientation set [{}], and optionally {NAME} and {}",
        OrientationFormat::all_columns(),
        JOINTS.join(",")
    )
}

/// The role of the column called `key` (lower case, after the preset's renaming).
fn role_of(key: &str) -> Option<(Role, Option<PositionUnit>, Option<OrientationFormat>)> {
    if key == NAME {
        return Some((Role::Name, None, None));
    }
    for u in PositionUnit::ALL {
        if let Some(k) = u.columns().iter().position(|c| *c == key) {
            return Some((Role::Position(k), Some(u), None));
        }
    }
    for f in OrientationFormat::ALL {
        if let Some(k) = f.columns().iter().position(|c| *c == key) {
            return Some((Role::Orientation(k), None, Some(f)));
        }
    }
    JOINTS
        .iter()
        .position(|c| *c == key)
        .map(|k| (Role::Joint(k), None, None))
}

/// A header problem: the column to blame (when one is) and the message.
type HeaderError = (Option<String>, String);

/// What a header says: its columns with their roles, the position unit, the format.
type Header = (Vec<(String, Role)>, PositionUnit, OrientationFormat);

/// The header's columns, unit and format.
fn parse_header(
    names: &[&str],
    controller: Option<Controller>,
) -> std::result::Result<Header, HeaderError> {
    let preset = controller.map(|c| c.get());
    let mut columns: Vec<(String, Role)> = Vec::with_capacity(names.len());
    let mut units = Vec::new();
    let mut formats = Vec::new();
    for name in names {
        let lower = name.to_lowercase();
        let key = preset
            .and_then(|p| p.canonical(&lower))
            .map_or(lower.clone(), str::to_string);
        let Some((role, unit, format)) = role_of(&key) else {
            let hint = preset.map_or(String::new(), |p| {
                format!(
                    " (--controller {} reads {} as {})",
                    p.name,
                    p.native_columns(),
                    p.canonical_columns()
                )
            });
            return Err((
                Some(name.to_string()),
                format!("unknown column{hint}; a pose table has {}", known_columns()),
            ));
        };
        if columns.iter().any(|(n, _)| n.eq_ignore_ascii_case(name)) {
            return Err((Some(name.to_string()), "duplicate column".into()));
        }
        units.extend(unit);
        formats.extend(format);
        columns.push((name.to_string(), role));
    }
    units.dedup();
    formats.dedup();
    let unit = match units.as_slice() {
        [u] => *u,
        [] => {
            return Err((
                Some("x_mm".into()),
                format!(
                    "missing column (positions: x_mm,y_mm,z_mm or x_m,y_m,z_m); a pose table has {}",
                    known_columns()
                ),
            ));
        }
        _ => {
            return Err((
                None,
                "positions in both millimetres (x_mm,…) and metres (x_m,…); keep one set".into(),
            ));
        }
    };
    let mut distinct = formats.clone();
    distinct.sort_by_key(|f| f.name());
    distinct.dedup();
    let format = match distinct.as_slice() {
        [f] => *f,
        [] => {
            return Err((
                None,
                format!(
                    "no orientation columns: expected one of {}",
                    OrientationFormat::all_columns()
                ),
            ));
        }
        _ => {
            return Err((
                None,
                "more than one set of orientation columns; keep exactly one".into(),
            ));
        }
    };
    // Every column of each set, once.
    let check =
        |set: &[&str], role: &dyn Fn(usize) -> Role| -> std::result::Result<(), HeaderError> {
            for (k, c) in set.iter().enumerate() {
                let n = columns.iter().filter(|(_, r)| *r == role(k)).count();
                if n == 0 {
                    return Err((
                        Some(c.to_string()),
                        format!("missing column (the set {} goes together)", set.join(",")),
                    ));
                }
                if n > 1 {
                    return Err((Some(c.to_string()), "duplicate column".into()));
                }
            }
            Ok(())
        };
    check(unit.columns(), &Role::Position)?;
    check(format.columns(), &Role::Orientation)?;
    if columns.iter().any(|(_, r)| matches!(r, Role::Joint(_))) {
        check(&JOINTS, &Role::Joint)?;
    }
    if columns.iter().filter(|(_, r)| *r == Role::Name).count() > 1 {
        return Err((Some(NAME.into()), "duplicate column".into()));
    }
    Ok((columns, unit, format))
}

/// Parses pose-table text; `file` names it in messages.
///
/// # Errors
/// [`Error::Table`](crate::error::Error::Table) naming the line and column of the first problem (an unknown or
/// missing column, a value that is not a finite number, a quaternion whose norm is not
/// 1, a row of the wrong length, no rows).
pub fn parse_pose_table(
    text: &str,
    file: &Path,
    controller: Option<Controller>,
) -> Result<PoseTable> {
    let text = text.strip_prefix('\u{FEFF}').unwrap_or(text);
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i as u64 + 1, l))
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((header_line, header)) = lines.next() else {
        return Err(table_error(
            file,
            1,
            None,
            format!(
                "empty file: expected a header row such as `name,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg` ({})",
                known_columns()
            ),
        ));
    };
    let delimiter = detect_delimiter(header);
    let names = fields(header, delimiter);
    let (columns, position_unit, format) = parse_header(&names, controller)
        .map_err(|(c, m)| table_error(file, header_line, c.as_deref(), m))?;
    let metres = position_unit.metres();
    let mut rows = Vec::new();
    for (line, text) in lines {
        let values = fields(text, delimiter);
        if values.len() != columns.len() {
            return Err(table_error(
                file,
                line,
                None,
                format!(
                    "expected {} fields (as in the header), found {}",
                    columns.len(),
                    values.len()
                ),
            ));
        }
        let mut name = None;
        let mut position = [0.0; 3];
        let mut orientation = [0.0; 4];
        let mut joints = [0.0; 6];
        for ((column, role), value) in columns.iter().zip(&values) {
            if *role == Role::Name {
                name = Some(value.to_string());
                continue;
            }
            let v: f64 = value
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    table_error(
                        file,
                        line,
                        Some(column),
                        format!("`{value}` is not a finite number"),
                    )
                })?;
            match role {
                Role::Position(k) => position[*k] = v * metres,
                Role::Orientation(k) => orientation[*k] = v,
                Role::Joint(k) => joints[*k] = deg(v),
                Role::Name => {}
            }
        }
        let rotation = format.matrix(&orientation).ok_or_else(|| {
            let n = orientation.iter().map(|v| v * v).sum::<f64>().sqrt();
            table_error(
                file,
                line,
                None,
                format!("quaternion norm {n} is not 1 (within 1e-4)"),
            )
        })?;
        rows.push(PoseRow {
            line,
            name,
            pose: Pose::new(rotation, crate::math::Vec3::from(position)),
            joints: columns
                .iter()
                .any(|(_, r)| matches!(r, Role::Joint(_)))
                .then(|| Joints::from_column_slice(&joints)),
        });
    }
    if rows.is_empty() {
        return Err(table_error(
            file,
            header_line,
            None,
            "the table has a header but no poses".into(),
        ));
    }
    Ok(PoseTable {
        source: file.to_path_buf(),
        columns,
        delimiter,
        position_unit,
        format,
        rows,
    })
}

/// Reads a pose table from a file.
///
/// # Errors
/// [`Error::Io`](crate::error::Error::Io) when the file cannot be read; as [`parse_pose_table`].
pub fn read_pose_table(path: &Path, controller: Option<Controller>) -> Result<PoseTable> {
    let text = crate::io::read_to_string(path, "cannot read the pose table")?;
    parse_pose_table(&text, path, controller)
}

/// One row to write: its name, pose and joints.
#[derive(Debug, Clone, Copy)]
pub struct OutputRow<'a> {
    /// The name (the `name` column's value; ignored without one).
    pub name: Option<&'a str>,
    /// The pose, base frame, SI.
    pub pose: &'a Pose,
    /// The joints, radians.
    pub joints: &'a Joints,
}

impl PoseTable {
    /// The header and rows of `rows` as CSV in this table's columns, order, units and
    /// delimiter, the joints in `j1_deg..j6_deg` (where the table has them, else
    /// appended). Numbers are written in full (shortest round-trip form).
    pub fn format(&self, rows: &[OutputRow<'_>]) -> String {
        let d = char::from(self.delimiter);
        let mut columns = self.columns.clone();
        if !columns.iter().any(|(_, r)| matches!(r, Role::Joint(_))) {
            columns.extend(
                JOINTS
                    .iter()
                    .enumerate()
                    .map(|(k, c)| (c.to_string(), Role::Joint(k))),
            );
        }
        let mut out = columns
            .iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(&d.to_string());
        out.push('\n');
        let per_unit = 1.0 / self.position_unit.metres();
        for row in rows {
            let orientation = self.format.values(&row.pose.rotation);
            for (i, (_, role)) in columns.iter().enumerate() {
                if i > 0 {
                    out.push(d);
                }
                let _ = match role {
                    Role::Name => write!(out, "{}", row.name.unwrap_or_default()),
                    Role::Position(k) => write!(out, "{}", row.pose.translation[*k] * per_unit),
                    Role::Orientation(k) => write!(out, "{}", orientation[*k]),
                    Role::Joint(k) => write!(out, "{}", row.joints[*k].to_degrees()),
                };
            }
            out.push('\n');
        }
        out
    }
}
