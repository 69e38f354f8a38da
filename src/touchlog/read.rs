//! Reading the touch-log CSV. Columns are chosen by the header; every problem is an
//! [`Error::Table`] naming the file, the line and, where there is one, the column.

use super::comments::{CommentLine, CommentRadii, parse_comment};
use super::{BuildError, OrientationFormat, TouchKind, TouchLog, TouchLogBuilder, TouchRow};
use crate::error::{Error, Result};
use crate::math::{
    Mat3, Vec3, abc_to_matrix, deg, mm, quaternion_to_matrix, rotvec_to_matrix, rpy_to_matrix,
};
use std::path::{Path, PathBuf};

const REQUIRED: [&str; 6] = ["stylus", "group", "kind", "x_mm", "y_mm", "z_mm"];
const APPROACH: [&str; 3] = ["approach_x", "approach_y", "approach_z"];
const STOP: [&str; 3] = ["stop_x_mm", "stop_y_mm", "stop_z_mm"];
const JOINTS: [&str; 6] = ["j1_deg", "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"];

/// Reads a touch log from a file.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; [`Error::Table`] for any format problem.
pub fn read_touch_log(path: &Path) -> Result<TouchLog> {
    let bytes = crate::io::read(path, "cannot read touch log")?;
    parse_touch_log(&bytes, path)
}

/// Where each column sits in a row.
struct Layout {
    width: usize,
    stylus: usize,
    group: usize,
    kind: usize,
    position: [usize; 3],
    format: OrientationFormat,
    orientation: [usize; 4],
    approach: Option<[usize; 3]>,
    stop: Option<[usize; 3]>,
    joints: Option<[usize; 6]>,
    names: Vec<String>,
}

/// Parses touch-log text; `file` is used in messages.
///
/// # Errors
/// [`Error::Table`] naming the line and column of the first problem.
pub fn parse_touch_log(bytes: &[u8], file: &Path) -> Result<TouchLog> {
    let err =
        |line: u64, column: Option<&str>, message: String| table_error(file, line, column, message);
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64;
        err(line, None, "the file is not UTF-8 text".into())
    })?;
    let comments = read_comments(text, file)?;

    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut record = csv::StringRecord::new();
    if !read_record(&mut reader, &mut record, file)? {
        return Err(err(1, None, "empty file: expected a header row such as `stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg`".into()));
    }
    let header_line = line_of(&record);
    let layout = parse_header(&record).map_err(|(c, m)| err(header_line, c.as_deref(), m))?;
    let builder = read_rows(&mut reader, &layout, file)?;
    let Some(builder) = builder else {
        return Err(err(
            header_line,
            None,
            "the log has a header but no data rows".into(),
        ));
    };
    let mut log = builder
        .finish()
        .map_err(|_| err(header_line, None, "optional columns are incomplete".into()))?;
    log.source = PathBuf::from(file);
    log.orientation_format = layout.format;
    log.sphere_radius = comments.radii.sphere;
    log.truth = comments.truth;
    log.comments = comments.others;
    apply_ball_radii(
        &mut log,
        comments.radii.ball_all,
        comments.radii.ball_named,
        file,
    )?;
    Ok(log)
}

/// The [`Error::Table`] for a problem at `line` (1-based) and `column` of `file`.
fn table_error(file: &Path, line: u64, column: Option<&str>, message: String) -> Error {
    Error::Table {
        file: file.to_path_buf(),
        line,
        column: column.map(str::to_string),
        message,
    }
}

/// The line a record starts on (0 when unknown).
fn line_of(record: &csv::StringRecord) -> u64 {
    record.position().map_or(0, |p| p.line())
}

/// Reads the next record into `record`; `false` at the end of the file.
fn read_record(
    reader: &mut csv::Reader<&[u8]>,
    record: &mut csv::StringRecord,
    file: &Path,
) -> Result<bool> {
    reader.read_record(record).map_err(|e| {
        table_error(
            file,
            e.position().map_or(0, |p| p.line()),
            None,
            format!("not valid CSV: {e}"),
        )
    })
}

/// What the comment lines of a log say.
struct Comments {
    /// The radii (sphere, every ball, balls by stylus name), later lines overriding.
    radii: CommentRadii,
    /// The true TCPs and sphere centre of a simulated log.
    truth: super::Truth,
    /// Every other comment line, kept for writing the log back.
    others: Vec<String>,
}

/// Reads the comment lines (those starting with `#`) of the whole text.
fn read_comments(text: &str, file: &Path) -> Result<Comments> {
    let mut radii = CommentRadii::default();
    let mut truth = super::Truth::default();
    let mut others = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let Some(body) = line.strip_prefix('#') else {
            continue;
        };
        match parse_comment(body).map_err(|m| table_error(file, i as u64 + 1, None, m))? {
            CommentLine::Radii(r) => {
                radii.sphere = r.sphere.or(radii.sphere);
                radii.ball_all = r.ball_all.or(radii.ball_all);
                radii.ball_named.extend(r.ball_named);
            }
            CommentLine::TruthTcp(name, t) => truth.tcp.push((name, t)),
            CommentLine::TruthSphereCenter(c) => truth.sphere_center = Some(c),
            CommentLine::Other(s) => others.push(s),
        }
    }
    Ok(Comments {
        radii,
        truth,
        others,
    })
}

/// Reads the data rows after the header into a builder; `None` when there are none.
fn read_rows(
    reader: &mut csv::Reader<&[u8]>,
    layout: &Layout,
    file: &Path,
) -> Result<Option<TouchLogBuilder>> {
    let err =
        |line: u64, column: Option<&str>, message: String| table_error(file, line, column, message);
    let mut record = csv::StringRecord::new();
    let mut builder = TouchLogBuilder::new();
    let mut rows = 0usize;
    while read_record(reader, &mut record, file)? {
        let line = line_of(&record);
        if record.len() == 1 && record[0].is_empty() {
            continue;
        }
        if record.len() != layout.width {
            return Err(err(
                line,
                None,
                format!(
                    "expected {} fields (as in the header), found {}",
                    layout.width,
                    record.len()
                ),
            ));
        }
        let (stylus, group, kind, row) =
            parse_row(layout, &record, line).map_err(|(c, m)| err(line, Some(&c), m))?;
        builder.push(stylus, group, kind, row).map_err(|e| match e {
            BuildError::MixedKinds { group, first } => err(
                line,
                Some("kind"),
                format!("group `{group}` of stylus `{stylus}` started as `{}` rows; one group cannot mix kinds", first.name()),
            ),
            BuildError::InconsistentExtras(c) => err(line, Some(c), "missing value".into()),
        })?;
        rows += 1;
    }
    Ok((rows > 0).then_some(builder))
}

/// Sets every stylus's ball radius to `all`, then the ones named in the radii comment.
///
/// # Errors
/// When the comment names a stylus without rows (reported on line 1).
fn apply_ball_radii(
    log: &mut TouchLog,
    all: Option<f64>,
    named: Vec<(String, f64)>,
    file: &Path,
) -> Result<()> {
    for s in &mut log.styli {
        s.ball_radius = all;
    }
    for (name, r) in named {
        match log.stylus_index(&name) {
            Some(i) => log.styli[i].ball_radius = Some(r),
            None => {
                return Err(table_error(
                    file,
                    1,
                    None,
                    format!("the radii comment names stylus `{name}`, which has no rows"),
                ));
            }
        }
    }
    Ok(())
}

fn parse_header(record: &csv::StringRecord) -> Result<Layout, HeaderError> {
    let names: Vec<String> = record.iter().map(str::to_string).collect();
    let find = |name: &str| names.iter().position(|n| n == name);
    check_column_names(&names)?;
    let mut required = [0usize; 6];
    for (slot, name) in required.iter_mut().zip(REQUIRED) {
        *slot = find(name).ok_or_else(|| (Some(name.to_string()), "missing column".to_string()))?;
    }
    let (format, orientation) = orientation_columns(&find)?;
    let to3 = |v: Vec<usize>| [v[0], v[1], v[2]];
    Ok(Layout {
        width: names.len(),
        stylus: required[0],
        group: required[1],
        kind: required[2],
        position: [required[3], required[4], required[5]],
        format,
        orientation,
        approach: optional_set(&APPROACH, &find)?.map(to3),
        stop: optional_set(&STOP, &find)?.map(to3),
        joints: optional_set(&JOINTS, &find)?.map(|v| [v[0], v[1], v[2], v[3], v[4], v[5]]),
        names,
    })
}

/// A header problem: the column (when one is to blame) and the message.
type HeaderError = (Option<String>, String);

/// Fails on the first column named twice, then on the first unknown column.
fn check_column_names(names: &[String]) -> Result<(), HeaderError> {
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            return Err((Some(n.clone()), "duplicate column".into()));
        }
    }
    let mut known: Vec<&str> = REQUIRED.to_vec();
    known.extend(APPROACH);
    known.extend(STOP);
    known.extend(JOINTS);
    for f in OrientationFormat::ALL {
        known.extend(f.columns());
    }
    for n in names {
        if !known.contains(&n.as_str()) {
            return Err((
                Some(n.clone()),
                format!(
                    "unknown column (a touch log has {}, one orientation set [a_deg,b_deg,c_deg | roll_deg,pitch_deg,yaw_deg | qw,qx,qy,qz | rotvec_x_rad,rotvec_y_rad,rotvec_z_rad], and optionally approach_x.., stop_x_mm.., j1_deg..j6_deg)",
                    REQUIRED.join(",")
                ),
            ));
        }
    }
    Ok(())
}

/// The one orientation format whose columns the header has, and where they are (`find`
/// gives a column's index by name); unused slots stay 0.
fn orientation_columns(
    find: &impl Fn(&str) -> Option<usize>,
) -> Result<(OrientationFormat, [usize; 4]), HeaderError> {
    let present: Vec<OrientationFormat> = OrientationFormat::ALL
        .into_iter()
        .filter(|f| f.columns().iter().any(|c| find(c).is_some()))
        .collect();
    let format = match present.as_slice() {
        [] => {
            return Err((
                None,
                "no orientation columns: expected one of a_deg,b_deg,c_deg | roll_deg,pitch_deg,yaw_deg | qw,qx,qy,qz | rotvec_x_rad,rotvec_y_rad,rotvec_z_rad".into(),
            ));
        }
        [f] => *f,
        _ => {
            return Err((
                None,
                "more than one set of orientation columns; keep exactly one".into(),
            ));
        }
    };
    let mut orientation = [0usize; 4];
    for (slot, name) in orientation.iter_mut().zip(format.columns()) {
        *slot = find(name).ok_or_else(|| {
            (
                Some(name.to_string()),
                format!(
                    "missing column (orientation set {})",
                    format.columns().join(",")
                ),
            )
        })?;
    }
    Ok((format, orientation))
}

/// The indices of an optional set of columns that go together: `None` when none of
/// them is in the header, an error naming the first missing one when only some are.
fn optional_set(
    set: &[&str],
    find: &impl Fn(&str) -> Option<usize>,
) -> Result<Option<Vec<usize>>, HeaderError> {
    let found: Vec<Option<usize>> = set.iter().map(|c| find(c)).collect();
    if found.iter().all(Option::is_none) {
        return Ok(None);
    }
    set.iter()
        .zip(&found)
        .map(|(c, f)| {
            f.ok_or_else(|| {
                (
                    Some(c.to_string()),
                    format!("missing column (the set {} goes together)", set.join(",")),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Some)
}

type RowError = (String, String);

fn number(layout: &Layout, record: &csv::StringRecord, i: usize) -> Result<f64, RowError> {
    let text = &record[i];
    let column = || layout.names[i].clone();
    if text.is_empty() {
        return Err((column(), "empty value".into()));
    }
    let v: f64 = text
        .parse()
        .map_err(|_| (column(), format!("`{text}` is not a number")))?;
    if !v.is_finite() {
        return Err((column(), format!("`{text}` is not a finite number")));
    }
    Ok(v)
}

fn vec3(layout: &Layout, record: &csv::StringRecord, cols: [usize; 3]) -> Result<Vec3, RowError> {
    Ok(Vec3::new(
        number(layout, record, cols[0])?,
        number(layout, record, cols[1])?,
        number(layout, record, cols[2])?,
    ))
}

fn parse_row<'r>(
    layout: &Layout,
    record: &'r csv::StringRecord,
    _line: u64,
) -> Result<(&'r str, &'r str, TouchKind, TouchRow), RowError> {
    let stylus = &record[layout.stylus];
    if stylus.is_empty() {
        return Err(("stylus".into(), "empty stylus name".into()));
    }
    let group = &record[layout.group];
    if group.is_empty() {
        return Err(("group".into(), "empty group".into()));
    }
    let kind = match &record[layout.kind] {
        "sphere" => TouchKind::Sphere,
        "point" => TouchKind::Point,
        other => {
            return Err((
                "kind".into(),
                format!("unknown kind `{other}` (expected `sphere` or `point`)"),
            ));
        }
    };
    let position = vec3(layout, record, layout.position)? * mm(1.0);
    let rotation = parse_rotation(layout, record)?;
    let approach = match layout.approach {
        Some(cols) => Some(parse_approach(layout, record, cols)?),
        None => None,
    };
    let stop = match layout.stop {
        Some(cols) => Some(vec3(layout, record, cols)? * mm(1.0)),
        None => None,
    };
    let joints = match layout.joints {
        Some(cols) => {
            let mut q = [0.0; 6];
            for (slot, c) in q.iter_mut().zip(cols) {
                *slot = deg(number(layout, record, c)?);
            }
            Some(q)
        }
        None => None,
    };
    Ok((
        stylus,
        group,
        kind,
        TouchRow {
            position,
            rotation,
            line: record.position().map_or(0, |p| p.line()),
            approach,
            stop,
            joints,
        },
    ))
}

/// The row's flange orientation from its orientation columns, in the header's format.
fn parse_rotation(layout: &Layout, record: &csv::StringRecord) -> Result<Mat3, RowError> {
    let o = layout.orientation;
    Ok(match layout.format {
        OrientationFormat::Abc => abc_to_matrix(
            deg(number(layout, record, o[0])?),
            deg(number(layout, record, o[1])?),
            deg(number(layout, record, o[2])?),
        ),
        OrientationFormat::Rpy => rpy_to_matrix(
            deg(number(layout, record, o[0])?),
            deg(number(layout, record, o[1])?),
            deg(number(layout, record, o[2])?),
        ),
        OrientationFormat::Quaternion => {
            let (w, x, y, z) = (
                number(layout, record, o[0])?,
                number(layout, record, o[1])?,
                number(layout, record, o[2])?,
                number(layout, record, o[3])?,
            );
            quaternion_to_matrix(w, x, y, z).ok_or_else(|| {
                let n = (w * w + x * x + y * y + z * z).sqrt();
                (
                    "qw".to_string(),
                    format!("quaternion norm {n} is not 1 (within 1e-4)"),
                )
            })?
        }
        OrientationFormat::RotationVector => {
            rotvec_to_matrix(&vec3(layout, record, [o[0], o[1], o[2]])?)
        }
    })
}

/// The approach direction in columns `cols`, normalised; its length must be within
/// 1e-3 of one.
fn parse_approach(
    layout: &Layout,
    record: &csv::StringRecord,
    cols: [usize; 3],
) -> Result<Vec3, RowError> {
    let v = vec3(layout, record, cols)?;
    let n = v.norm();
    if (n - 1.0).abs() > 1e-3 {
        return Err((
            "approach_x".into(),
            format!("the approach direction has length {n}; it must be a unit vector"),
        ));
    }
    Ok(v / n)
}
