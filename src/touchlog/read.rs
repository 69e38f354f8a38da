//! Reading the touch-log CSV. Columns are chosen by the header; every problem is an
//! [`Error::Table`] naming the file, the line and, where there is one, the column.
//!
//! The reader accepts what real controllers and spreadsheets write: a UTF-8 byte-order
//! mark, header names in any case, `,`, `;` or tab between fields (the most frequent of
//! the three on the header line), decimal commas when the delimiter is `;` or a tab, a
//! controller's own column names through a [`Controller`] preset, any column renamed with
//! [`ReadOptions::columns`] and columns skipped with [`ReadOptions::ignore`].

use super::comments::{CommentLine, RadiusTarget, parse_comment};
use super::controller::Controller;
use super::{
    BuildError, OrientationFormat, PositionUnit, RowPlace, TouchKind, TouchLog, TouchLogBuilder,
    TouchRow,
};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3, mm, to_mm};
use std::path::{Path, PathBuf};

const REQUIRED: [&str; 3] = ["stylus", "group", "kind"];
/// The optional column naming the sphere placement of a row (default `"1"`).
const STATION: &str = "station";
/// The optional sequence-number column a recorder writes (`tcpcal record`): a
/// non-negative integer, checked and otherwise ignored by calibration.
const SEQ: &str = "seq";
/// The `kind` of a touch of the locating stage (`tcpcal record`): read and checked like a
/// sphere touch, then set aside (it only located the sphere for the program).
pub(super) const LOCATE_KIND: &str = "locate";
const APPROACH: [&str; 3] = ["approach_x", "approach_y", "approach_z"];
const STOP: [&str; 3] = ["stop_x_mm", "stop_y_mm", "stop_z_mm"];
const JOINTS: [&str; 6] = ["j1_deg", "j2_deg", "j3_deg", "j4_deg", "j5_deg", "j6_deg"];
/// The joints in radians (what a UR program sends), instead of [`JOINTS`].
const JOINTS_RAD: [&str; 6] = ["j1_rad", "j2_rad", "j3_rad", "j4_rad", "j5_rad", "j6_rad"];

/// Every canonical column name.
fn canonical_columns() -> Vec<&'static str> {
    let mut known: Vec<&str> = REQUIRED.to_vec();
    known.push(STATION);
    known.push(SEQ);
    for u in PositionUnit::ALL {
        known.extend(u.columns());
    }
    for f in OrientationFormat::ALL {
        known.extend(f.columns());
    }
    known.extend(APPROACH);
    known.extend(STOP);
    known.extend(JOINTS);
    known.extend(JOINTS_RAD);
    known
}

/// How to read a log whose columns are not (only) the canonical ones.
///
/// Header names are compared in any case. A column is, in this order of precedence:
/// skipped when `ignore` names it; renamed when `columns` maps it; renamed when the
/// `controller` preset knows it; else taken by its own name.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// The controller whose export the log is (`--controller`): its native names
    /// (`x,y,z,w,p,r`) are read as the canonical columns (`x_mm,…,w_deg,…`), and the log's
    /// orientation must be in its convention (default: none, canonical names only).
    pub controller: Option<Controller>,
    /// `(NAME, SOURCE)` pairs: the canonical column `NAME` is read from the file's column
    /// `SOURCE` (`--column NAME=SOURCE`) (default: none).
    pub columns: Vec<(String, String)>,
    /// Columns of the file to skip, such as a controller's timestamp
    /// (`--ignore-columns a,b`) (default: none).
    pub ignore: Vec<String>,
}

impl ReadOptions {
    /// The options of the command-line flags `--controller`, `--column NAME=SOURCE`
    /// (repeatable) and `--ignore-columns`.
    ///
    /// # Errors
    /// [`Error::Usage`] for a `--column` that is not `NAME=SOURCE`.
    pub fn from_flags(
        controller: Option<Controller>,
        columns: &[String],
        ignore: &[String],
    ) -> Result<Self> {
        Ok(ReadOptions {
            controller,
            columns: columns
                .iter()
                .map(|c| Self::parse_column(c))
                .collect::<Result<_>>()?,
            ignore: ignore.to_vec(),
        })
    }

    /// Parses one `--column NAME=SOURCE` into `(NAME, SOURCE)`.
    ///
    /// # Errors
    /// [`Error::Usage`] when it is not `NAME=SOURCE` with both sides non-empty.
    pub fn parse_column(text: &str) -> Result<(String, String)> {
        match text.split_once('=') {
            Some((name, source)) if !name.trim().is_empty() && !source.trim().is_empty() => {
                Ok((name.trim().to_string(), source.trim().to_string()))
            }
            _ => Err(usage(
                "--column",
                format!(
                    "`{text}` is not NAME=SOURCE (NAME a touch-log column such as x_mm, SOURCE the file's header name)"
                ),
            )),
        }
    }

    /// Checks the options on their own (before any file is read).
    ///
    /// # Errors
    /// [`Error::Usage`] for a `--column` whose NAME is not a touch-log column, a NAME or
    /// SOURCE given twice, or a column both mapped and ignored.
    pub fn validate(&self) -> Result<()> {
        let known = canonical_columns();
        for (i, (name, source)) in self.columns.iter().enumerate() {
            let flag = || format!("--column {name}={source}");
            if !known.contains(&name.to_lowercase().as_str()) {
                return Err(usage(
                    &flag(),
                    format!(
                        "`{name}` is not a touch-log column (known: {})",
                        known.join(",")
                    ),
                ));
            }
            for (n, s) in &self.columns[..i] {
                if n.eq_ignore_ascii_case(name) {
                    return Err(usage(
                        &flag(),
                        format!("`{name}` is already read from `{s}`"),
                    ));
                }
                if s.to_lowercase() == source.to_lowercase() {
                    return Err(usage(
                        &flag(),
                        format!("`{source}` is already read as `{n}`"),
                    ));
                }
            }
            if self
                .ignore
                .iter()
                .any(|c| c.to_lowercase() == source.to_lowercase())
            {
                return Err(usage(
                    &flag(),
                    format!("`{source}` is also in --ignore-columns"),
                ));
            }
        }
        if self.ignore.iter().any(|c| c.trim().is_empty()) {
            return Err(usage("--ignore-columns", "an empty column name".into()));
        }
        Ok(())
    }
}

fn usage(flag: &str, message: String) -> Error {
    Error::Usage {
        flag: flag.into(),
        message,
    }
}

/// Reads a touch log from a file.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; [`Error::Table`] for any format problem.
pub fn read_touch_log(path: &Path) -> Result<TouchLog> {
    read_touch_log_with(path, &ReadOptions::default())
}

/// Reads a touch log from a file with [`ReadOptions`] (a controller preset, renamed and
/// ignored columns).
///
/// # Errors
/// [`Error::Usage`] for invalid options; [`Error::Io`] when the file cannot be read;
/// [`Error::Table`] for any format problem.
pub fn read_touch_log_with(path: &Path, options: &ReadOptions) -> Result<TouchLog> {
    options.validate()?;
    if let Some(log) = super::stream_read::read_streamed(path, options) {
        return Ok(log);
    }
    let bytes = crate::io::read(path, "cannot read touch log")?;
    parse_touch_log_with(&bytes, path, options)
}

/// Where each column sits in a row.
pub(super) struct Layout {
    /// The number of fields of a row.
    pub(super) width: usize,
    /// The `stylus` column.
    pub(super) stylus: usize,
    /// The `group` column.
    pub(super) group: usize,
    /// The `kind` column.
    pub(super) kind: usize,
    /// The `station` column, when there is one.
    pub(super) station: Option<usize>,
    seq: Option<usize>,
    position: [usize; 3],
    /// The unit of the position columns.
    position_unit: PositionUnit,
    /// Metres per unit of the position columns.
    position_metres: f64,
    /// The orientation columns' format.
    pub(super) format: OrientationFormat,
    orientation: [usize; 4],
    approach: Option<[usize; 3]>,
    stop: Option<[usize; 3]>,
    joints: Option<[usize; 6]>,
    /// Radians per unit of the joint columns (`j*_deg` or `j*_rad`).
    joint_radians: f64,
    /// The field delimiter (`,`, `;` or tab).
    pub(super) delimiter: u8,
    /// The names as the file writes them (for messages).
    names: Vec<String>,
}

/// Parses touch-log text; `file` is used in messages.
///
/// # Errors
/// [`Error::Table`] naming the line and column of the first problem.
pub fn parse_touch_log(bytes: &[u8], file: &Path) -> Result<TouchLog> {
    parse_touch_log_with(bytes, file, &ReadOptions::default())
}

/// Parses touch-log text with [`ReadOptions`]; `file` is used in messages.
///
/// # Errors
/// [`Error::Usage`] for invalid options; [`Error::Table`] naming the line and column of
/// the first problem.
pub fn parse_touch_log_with(bytes: &[u8], file: &Path, options: &ReadOptions) -> Result<TouchLog> {
    options.validate()?;
    let text = utf8_text(bytes, file)?;
    let comments = read_comments(comment_lines(text), file)?;
    let mut head = read_head(text, file, options)?;
    let fast = head.data_start.and_then(|start| {
        super::fast_rows::read_rows_fast(
            text,
            start,
            head.header_line + 1,
            &head.layout,
            super::fast_rows::PIECE_BYTES,
        )
    });
    let builder = match fast {
        Some(builder) => builder,
        None => read_rows(&mut head.reader, &head.layout, text.as_bytes(), file)?,
    };
    complete_log(builder, &head.layout, comments, file, head.header_line)
}

/// The text of a log's bytes, without a spreadsheet's UTF-8 byte-order mark (it would
/// hide a first comment line).
///
/// # Errors
/// [`Error::Table`] naming the line of the first byte that is not UTF-8.
pub(super) fn utf8_text<'b>(bytes: &'b [u8], file: &Path) -> Result<&'b str> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64;
        table_error(file, line, None, "the file is not UTF-8 text".into())
    })?;
    Ok(text.strip_prefix('\u{FEFF}').unwrap_or(text))
}

/// A log's header as read from the beginning of its text.
pub(super) struct Head<'t> {
    /// The csv reader, after the header record (for the general path).
    reader: csv::Reader<&'t [u8]>,
    /// Where each column sits.
    pub(super) layout: Layout,
    /// The header's line.
    pub(super) header_line: u64,
    /// The byte after the header line when the fast path may read the rows (the header
    /// is a plain line, no quote or lone carriage return, on the line the csv reader
    /// read it from); `None` for the general path.
    pub(super) data_start: Option<usize>,
}

/// Reads the header of `text` (the whole text, or a beginning of it that holds the
/// header line).
///
/// # Errors
/// [`Error::Table`] for an empty file or a bad header.
pub(super) fn read_head<'t>(text: &'t str, file: &Path, options: &ReadOptions) -> Result<Head<'t>> {
    let err =
        |line: u64, column: Option<&str>, message: String| table_error(file, line, column, message);
    let (header_start, header_start_line) = record_start(text.as_bytes(), 0, 1);
    let header_text = text[header_start..].lines().next().unwrap_or("");
    let delimiter = detect_delimiter(header_text);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .flexible(true)
        // Fields are trimmed where they are read (`field`): the reader's own trimming
        // copies every record.
        .delimiter(delimiter)
        .from_reader(text.as_bytes());
    let mut record = csv::StringRecord::new();
    if !read_record(&mut reader, &mut record, file)? {
        return Err(err(1, None, "empty file: expected a header row such as `stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg`".into()));
    }
    let header_line = line_of(text.as_bytes(), &record);
    let layout = parse_header(&record, options, delimiter)
        .map_err(|(c, m)| err(header_line, c.as_deref(), m))?;
    let data_start = text[header_start..]
        .find('\n')
        .map(|n| header_start + n)
        .filter(|&end| {
            let raw = &text[header_start..end];
            header_line == header_start_line
                && !raw.contains('"')
                && !raw.strip_suffix('\r').unwrap_or(raw).contains('\r')
        })
        .map(|end| end + 1);
    Ok(Head {
        reader,
        layout,
        header_line,
        data_start,
    })
}

/// The log from its rows (`None`: the header had none) and its comment lines.
///
/// # Errors
/// [`Error::Table`] for a log without rows, incomplete optional columns or comments that
/// disagree with the rows.
pub(super) fn complete_log(
    builder: Option<TouchLogBuilder>,
    layout: &Layout,
    comments: Comments,
    file: &Path,
    header_line: u64,
) -> Result<TouchLog> {
    let err = |message: &str| table_error(file, header_line, None, message.into());
    let builder = builder.ok_or_else(|| err("the log has a header but no data rows"))?;
    let mut log = builder
        .finish()
        .map_err(|_| err("optional columns are incomplete"))?;
    log.source = PathBuf::from(file);
    log.orientation_format = layout.format;
    if let Some(sources) = &mut log.source_columns {
        let column = |i: usize| (i, layout.names[i].clone());
        sources.position_unit = layout.position_unit;
        sources.position = layout.position.map(column);
        sources.orientation = layout.orientation[..layout.format.column_count()]
            .iter()
            .map(|&i| column(i))
            .collect();
    }
    log.sphere_radius = comments.sphere;
    log.truth = comments.truth;
    log.comments = comments.others;
    apply_ball_radii(&mut log, comments.ball_all, comments.ball_named, file)?;
    super::station_comments::apply(&mut log, comments.stations, file)?;
    Ok(log)
}

/// The field delimiter of a header line: the most frequent of `,`, `;` and tab
/// (`,` on a tie or when there is none).
pub(crate) fn detect_delimiter(header: &str) -> u8 {
    let count = |d: u8| header.bytes().filter(|&b| b == d).count();
    let (comma, semicolon, tab) = (count(b','), count(b';'), count(b'\t'));
    if semicolon > comma && semicolon >= tab {
        b';'
    } else if tab > comma && tab > semicolon {
        b'\t'
    } else {
        b','
    }
}

fn delimiter_name(d: u8) -> &'static str {
    match d {
        b';' => "`;`",
        b'\t' => "a tab",
        _ => "`,`",
    }
}

/// Where the record that the csv reader reports at `byte` (on `line`) really starts.
///
/// The csv reader reports a record's position as where it began looking, that is before
/// the comment lines and empty lines it skipped; this skips them the same way.
pub(super) fn record_start(text: &[u8], mut byte: usize, mut line: u64) -> (usize, u64) {
    loop {
        match text.get(byte) {
            Some(b'#') => match text[byte..].iter().position(|&b| b == b'\n') {
                Some(n) => byte += n + 1,
                None => return (byte, line),
            },
            Some(b'\n') => byte += 1,
            Some(b'\r') if text.get(byte + 1) == Some(&b'\n') => byte += 2,
            _ => return (byte, line),
        }
        line += 1;
    }
}

/// The [`Error::Table`] for a problem at `line` (1-based) and `column` of `file`.
pub(crate) fn table_error(file: &Path, line: u64, column: Option<&str>, message: String) -> Error {
    Error::Table {
        file: file.to_path_buf(),
        line,
        column: column.map(str::to_string),
        message,
    }
}

/// The 1-based line a record starts on (0 when unknown), after the comment and empty
/// lines before it.
fn line_of(text: &[u8], record: &csv::StringRecord) -> u64 {
    record.position().map_or(0, |p| {
        record_start(
            text,
            usize::try_from(p.byte()).unwrap_or(usize::MAX),
            p.line(),
        )
        .1
    })
}

/// The fields of one data row, as the csv reader or the fast path ([`super::fast_rows`])
/// splits it.
pub(super) trait Fields {
    /// Field `i` as written (with the whitespace around it).
    fn raw(&self, i: usize) -> &str;
}

impl Fields for csv::StringRecord {
    #[inline]
    fn raw(&self, i: usize) -> &str {
        &self[i]
    }
}

/// Field `i` of `record` without the ASCII whitespace around it (what the csv reader's
/// own trimming removed).
#[inline]
fn field<R: Fields>(record: &R, i: usize) -> &str {
    record.raw(i).trim_ascii()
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
pub(super) struct Comments {
    /// The sphere radius (metres).
    sphere: Option<f64>,
    /// The ball radius of every stylus (metres).
    ball_all: Option<f64>,
    /// Ball radii of single styli (metres) and the line that states each, in file order.
    ball_named: Vec<(String, f64, u64)>,
    /// The true TCPs and sphere centre of a simulated log.
    truth: super::Truth,
    /// The per-station radii, distances and true centres, checked against the rows later.
    stations: super::station_comments::StationComments,
    /// Every other comment line, kept for writing the log back.
    others: Vec<String>,
}

/// One radius stated in the comments: the target, the radius, the line and the item.
type Stated = (RadiusTarget, f64, u64, String);

/// The lines of `text` that begin with `#`, with their numbers (from 1), as
/// `text.lines()` gives them (a `\r` before a line feed removed): found by a scan for the
/// line feeds, not a walk over every line (a big log has a million).
pub(super) fn comment_lines(text: &str) -> impl Iterator<Item = (u64, &str)> {
    let bytes = text.as_bytes();
    let starts = std::iter::once(0).chain(memchr::memchr_iter(b'\n', bytes).map(|i| i + 1));
    starts
        .enumerate()
        .filter(move |&(_, start)| bytes.get(start) == Some(&b'#'))
        .map(move |(i, start)| {
            let line = match memchr::memchr(b'\n', &bytes[start..]) {
                Some(len) => {
                    let line = &text[start..start + len];
                    line.strip_suffix('\r').unwrap_or(line)
                }
                None => &text[start..],
            };
            (i as u64 + 1, line)
        })
}

/// Reads the comment lines (those starting with `#`, with their line numbers) of a log.
///
/// A radius stated twice must agree (a radius and a diameter of the same sphere too):
/// two different values are an error naming both lines, never a silent override.
///
/// # Errors
/// [`Error::Table`] naming the line of a comment that cannot be read or disagrees with
/// an earlier one.
pub(super) fn read_comments<'l>(
    lines: impl Iterator<Item = (u64, &'l str)>,
    file: &Path,
) -> Result<Comments> {
    let mut stated: Vec<Stated> = Vec::new();
    let mut truth = super::Truth::default();
    let mut stations = super::station_comments::StationComments::default();
    let mut others = Vec::new();
    for (n, line) in lines {
        let Some(body) = line.strip_prefix('#') else {
            continue;
        };
        match parse_comment(body).map_err(|m| table_error(file, n, None, m))? {
            CommentLine::Radii(items) => {
                for item in items {
                    let same = stated.iter().find(|s| s.0 == item.target);
                    if let Some((_, r, first, first_text)) = same {
                        if (r - item.radius).abs() > 1e-12 * r.abs().max(item.radius.abs()) {
                            return Err(table_error(
                                file,
                                n,
                                None,
                                format!(
                                    "`{}` states a radius of {} mm, but line {first} stated {} mm (`{first_text}`): state each radius once",
                                    item.text,
                                    to_mm(item.radius),
                                    to_mm(*r)
                                ),
                            ));
                        }
                    } else {
                        stated.push((item.target, item.radius, n, item.text));
                    }
                }
            }
            CommentLine::TruthTcp(name, t, tool_file) => {
                if let Some(f) = tool_file {
                    truth.tool_file_tcp.push((name.clone(), f));
                }
                truth.tcp.push((name, t));
            }
            CommentLine::TruthSphereCenter(c) => truth.sphere_center = Some(c),
            CommentLine::TruthStationCenter(name, c) => {
                stations.centers.push((name, c, n));
            }
            CommentLine::StationDistance { a, b, std, value } => {
                stations
                    .distances
                    .push(super::station_comments::StatedDistance {
                        a,
                        b,
                        std,
                        value,
                        line: n,
                    });
            }
            CommentLine::Other(s) => others.push(s),
        }
    }
    let mut comments = Comments {
        sphere: None,
        ball_all: None,
        ball_named: Vec::new(),
        truth,
        stations,
        others,
    };
    for (target, r, line, _) in stated {
        match target {
            RadiusTarget::Sphere => comments.sphere = Some(r),
            RadiusTarget::BallAll => comments.ball_all = Some(r),
            RadiusTarget::Ball(name) => comments.ball_named.push((name, r, line)),
            RadiusTarget::SphereAt(name) => comments.stations.radii.push((name, r, line)),
        }
    }
    Ok(comments)
}

/// Reads the data rows after the header into a builder; `None` when there are none.
fn read_rows(
    reader: &mut csv::Reader<&[u8]>,
    layout: &Layout,
    text: &[u8],
    file: &Path,
) -> Result<Option<TouchLogBuilder>> {
    let err =
        |line: u64, column: Option<&str>, message: String| table_error(file, line, column, message);
    let mut record = csv::StringRecord::new();
    let mut builder = TouchLogBuilder::new();
    let mut rotations = RotationCache::default();
    let mut rows = 0usize;
    while read_record(reader, &mut record, file)? {
        let line = line_of(text, &record);
        if record.len() == 1 && field(&record, 0).is_empty() {
            continue;
        }
        if record.len() != layout.width {
            let hint = if layout.delimiter == b',' && record.len() > layout.width {
                " (a decimal comma? With `,` between fields a decimal comma is ambiguous: write decimal points, or separate the fields by `;` or a tab)"
            } else {
                ""
            };
            return Err(err(
                line,
                None,
                format!(
                    "expected {} fields (as in the header), found {}{hint}",
                    layout.width,
                    record.len()
                ),
            ));
        }
        let (place, row, raw) = parse_row(layout, &record, line, &mut rotations)
            .map_err(|(c, m)| err(line, Some(&c), m))?;
        if field(&record, layout.kind) == LOCATE_KIND {
            // A touch of the locating stage: checked like any row, not calibration data.
            continue;
        }
        let stylus = place.stylus;
        builder
            .push_with_orientation(place, row, raw, layout.format)
            .map_err(|e| match e {
            BuildError::MixedKinds { group, first } => err(
                line,
                Some("kind"),
                format!("group `{group}` of stylus `{stylus}` started as `{}` rows; one group cannot mix kinds", first.name()),
            ),
            BuildError::InconsistentExtras(c) => err(line, Some(c), "missing value".into()),
            BuildError::MixedStations { group, first, row } => err(
                line,
                Some(STATION),
                format!("group `{group}` of stylus `{stylus}` started at station `{first}`, this row is at station `{row}`; every row of a group is on the same station (give the groups at another station their own labels)"),
            ),
        })?;
        rows += 1;
    }
    Ok((rows > 0).then_some(builder))
}

/// Sets every stylus's ball radius to `all`, then the ones named in the radii comment.
///
/// # Errors
/// When the comment names a stylus without rows (reported on the comment's line).
fn apply_ball_radii(
    log: &mut TouchLog,
    all: Option<f64>,
    named: Vec<(String, f64, u64)>,
    file: &Path,
) -> Result<()> {
    for s in &mut log.styli {
        s.ball_radius = all;
    }
    for (name, r, line) in named {
        match log.stylus_index(&name) {
            Some(i) => log.styli[i].ball_radius = Some(r),
            None => {
                return Err(table_error(
                    file,
                    line,
                    None,
                    format!("the radii comment names stylus `{name}`, which has no rows"),
                ));
            }
        }
    }
    Ok(())
}

fn parse_header(
    record: &csv::StringRecord,
    options: &ReadOptions,
    delimiter: u8,
) -> Result<Layout, HeaderError> {
    let names: Vec<String> = record.iter().map(|f| f.trim_ascii().to_string()).collect();
    let keys = column_keys(&names, options)?;
    let find = |name: &str| keys.iter().position(|k| k.as_deref() == Some(name));
    check_column_names(&names, &keys, options, delimiter)?;
    let mut required = [0usize; 3];
    for (slot, name) in required.iter_mut().zip(REQUIRED) {
        *slot = find(name).ok_or_else(|| (Some(name.to_string()), "missing column".to_string()))?;
    }
    let (unit, position) = position_columns(&find)?;
    let (format, orientation) = orientation_columns(&find, options)?;
    let to3 = |v: Vec<usize>| [v[0], v[1], v[2]];
    let to6 = |v: Vec<usize>| [v[0], v[1], v[2], v[3], v[4], v[5]];
    let (joints, joint_radians) = match (
        optional_set(&JOINTS, &find)?,
        optional_set(&JOINTS_RAD, &find)?,
    ) {
        (Some(_), Some(_)) => {
            return Err((
                Some(JOINTS_RAD[0].to_string()),
                "two joint sets: give j1_deg..j6_deg or j1_rad..j6_rad, not both".to_string(),
            ));
        }
        (Some(v), None) => (Some(to6(v)), 1f64.to_radians()),
        (None, Some(v)) => (Some(to6(v)), 1.0),
        (None, None) => (None, 1f64.to_radians()),
    };
    Ok(Layout {
        width: names.len(),
        stylus: required[0],
        group: required[1],
        kind: required[2],
        station: find(STATION),
        seq: find(SEQ),
        position,
        position_unit: unit,
        position_metres: unit.metres(),
        format,
        orientation,
        approach: optional_set(&APPROACH, &find)?.map(to3),
        stop: optional_set(&STOP, &find)?.map(to3),
        joints,
        joint_radians,
        delimiter,
        names,
    })
}

/// A header problem: the column (when one is to blame) and the message.
type HeaderError = (Option<String>, String);

/// The canonical name each column is read as (`None`: ignored), in any case: ignored
/// when `--ignore-columns` names it, else renamed by `--column`, else by the controller
/// preset, else its own name in lower case.
///
/// # Errors
/// When an ignored or mapped column is not in the header.
fn column_keys(
    names: &[String],
    options: &ReadOptions,
) -> Result<Vec<Option<String>>, HeaderError> {
    let lower: Vec<String> = names.iter().map(|n| n.to_lowercase()).collect();
    let columns: Vec<(String, String)> = options
        .columns
        .iter()
        .map(|(n, s)| (n.to_lowercase(), s.to_lowercase()))
        .collect();
    let ignore: Vec<String> = options
        .ignore
        .iter()
        .map(|c| c.trim().to_lowercase())
        .collect();
    let listing = || names.join(",");
    for (c, given) in ignore.iter().zip(&options.ignore) {
        if !lower.contains(c) {
            return Err((
                Some(given.clone()),
                format!(
                    "--ignore-columns names a column the header does not have (columns: {})",
                    listing()
                ),
            ));
        }
    }
    for ((_, s), (name, given)) in columns.iter().zip(&options.columns) {
        if !lower.contains(s) {
            return Err((
                Some(given.clone()),
                format!(
                    "--column {name}={given} names a column the header does not have (columns: {})",
                    listing()
                ),
            ));
        }
    }
    let preset = options.controller.map(|c| c.get());
    Ok(lower
        .into_iter()
        .map(|l| {
            if ignore.contains(&l) {
                None
            } else if let Some((n, _)) = columns.iter().find(|(_, s)| *s == l) {
                Some(n.clone())
            } else if let Some(c) = preset.and_then(|p| p.canonical(&l)) {
                Some(c.to_string())
            } else {
                Some(l)
            }
        })
        .collect())
}

/// Fails on the first column read twice, then on the first unknown column.
fn check_column_names(
    names: &[String],
    keys: &[Option<String>],
    options: &ReadOptions,
    delimiter: u8,
) -> Result<(), HeaderError> {
    for (i, k) in keys.iter().enumerate() {
        let Some(k) = k else { continue };
        if let Some(j) = keys[..i].iter().position(|o| o.as_ref() == Some(k)) {
            let message = if names[j].eq_ignore_ascii_case(&names[i]) {
                "duplicate column".to_string()
            } else {
                format!(
                    "duplicate column: `{}` and `{}` are both read as `{k}`",
                    names[j], names[i]
                )
            };
            return Err((Some(names[i].clone()), message));
        }
    }
    let known = canonical_columns();
    for (name, key) in names.iter().zip(keys) {
        let Some(key) = key else { continue };
        if !known.contains(&key.as_str()) {
            return Err((
                Some(name.clone()),
                unknown_column(name, key, names.len(), options, delimiter),
            ));
        }
    }
    Ok(())
}

/// The message for an unknown column, with what the header most likely meant.
fn unknown_column(
    name: &str,
    key: &str,
    width: usize,
    options: &ReadOptions,
    delimiter: u8,
) -> String {
    let mut message = "unknown column".to_string();
    if width == 1 && (name.contains(';') || name.contains('\t') || name.contains(',')) {
        message.push_str(&format!(
            ": the header was read as one column; fields are separated by `,`, `;` or a tab (the most frequent on the header line, here {}), and the header line must not be quoted as one field",
            delimiter_name(delimiter)
        ));
        return message;
    }
    if let Some(preset) = options.controller.map(|c| c.get()) {
        message.push_str(&format!(
            " (--controller {} reads {} as {})",
            preset.name,
            preset.native_columns(),
            preset.canonical_columns()
        ));
    } else {
        let presets: Vec<String> = Controller::all()
            .filter(|c| c.get().canonical(key).is_some())
            .map(|c| format!("{} ({})", c.name(), c.get().convention))
            .collect();
        if !presets.is_empty() {
            message.push_str(&format!(
                ": `{key}` is a controller's own name, which needs --controller to say what it means: {}",
                presets.join("; ")
            ));
        }
    }
    message.push_str(&format!(
        "; a touch log has {}, positions x_mm,y_mm,z_mm | x_m,y_m,z_m, one orientation set [{}], and optionally station, seq, approach_x.., stop_x_mm.., j1_deg..j6_deg or j1_rad..j6_rad; rename a column with --column NAME=SOURCE or skip it with --ignore-columns",
        REQUIRED.join(","),
        OrientationFormat::all_columns()
    ));
    message
}

/// The position columns (`x_mm..` or `x_m..`) and where they are.
fn position_columns(
    find: &impl Fn(&str) -> Option<usize>,
) -> Result<(PositionUnit, [usize; 3]), HeaderError> {
    let mm = optional_set(PositionUnit::Millimetre.columns(), find)?;
    let m = optional_set(PositionUnit::Metre.columns(), find)?;
    match (mm, m) {
        (Some(v), None) => Ok((PositionUnit::Millimetre, [v[0], v[1], v[2]])),
        (None, Some(v)) => Ok((PositionUnit::Metre, [v[0], v[1], v[2]])),
        (Some(_), Some(_)) => Err((
            Some("x_m".into()),
            "positions in both millimetres (x_mm,y_mm,z_mm) and metres (x_m,y_m,z_m); keep one set"
                .into(),
        )),
        (None, None) => Err((
            Some("x_mm".into()),
            "missing column (positions: x_mm,y_mm,z_mm or x_m,y_m,z_m)".into(),
        )),
    }
}

/// The one orientation format whose columns the header has, and where they are (`find`
/// gives a column's index by name); unused slots stay 0. With a controller preset, the
/// format must be the preset's, unless `--column` names an orientation column.
fn orientation_columns(
    find: &impl Fn(&str) -> Option<usize>,
    options: &ReadOptions,
) -> Result<(OrientationFormat, [usize; 4]), HeaderError> {
    let present: Vec<OrientationFormat> = OrientationFormat::ALL
        .into_iter()
        .filter(|f| f.columns().iter().any(|c| find(c).is_some()))
        .collect();
    let preset = options.controller.map(|c| c.get());
    let format = match present.as_slice() {
        [] => {
            let expected = match preset {
                Some(p) => format!(
                    "--controller {} expects {} (or {})",
                    p.name,
                    p.native_orientation.join(","),
                    p.orientation.columns().join(",")
                ),
                None => format!("expected one of {}", OrientationFormat::all_columns()),
            };
            return Err((None, format!("no orientation columns: {expected}")));
        }
        [f] => *f,
        _ => {
            return Err((
                None,
                "more than one set of orientation columns; keep exactly one".into(),
            ));
        }
    };
    // An orientation column named by --column says what it is, whatever the preset says.
    let mapped = options
        .columns
        .iter()
        .any(|(n, _)| format.columns().contains(&n.to_lowercase().as_str()));
    if let Some(p) = preset.filter(|p| p.orientation != format && !mapped) {
        return Err((
            None,
            format!(
                "--controller {} expects the orientation columns {} (or {}); this header has {}",
                p.name,
                p.native_orientation.join(","),
                p.orientation.columns().join(","),
                format.columns().join(",")
            ),
        ));
    }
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

fn number<R: Fields>(layout: &Layout, record: &R, i: usize) -> Result<f64, RowError> {
    let text = field(record, i);
    let column = || layout.names[i].clone();
    if text.is_empty() {
        return Err((column(), "empty value".into()));
    }
    // Plain decimals (nearly every number of a log) without the general parser; the
    // same value (see `decimal`).
    let v: f64 = match super::decimal::parse_plain_decimal(text.as_bytes()) {
        Some(v) => v,
        None => match text.parse() {
            Ok(v) => v,
            Err(_) => decimal_comma(text, layout.delimiter).map_err(|m| (column(), m))?,
        },
    };
    if !v.is_finite() {
        return Err((column(), format!("`{text}` is not a finite number")));
    }
    Ok(v)
}

/// A number written with a decimal comma (`12,5`), accepted only when the fields are
/// separated by `;` or a tab; the slow path of [`number`], without allocating.
fn decimal_comma(text: &str, delimiter: u8) -> Result<f64, String> {
    let not_a_number = || format!("`{text}` is not a number");
    if !text.contains(',') {
        return Err(not_a_number());
    }
    if delimiter == b',' {
        return Err(format!(
            "`{text}` is not a number: with `,` between fields a decimal comma is ambiguous (write a decimal point, or separate the fields by `;` or a tab)"
        ));
    }
    let mut buffer = [0u8; 64];
    let bytes = text.as_bytes();
    if bytes.len() > buffer.len()
        || text.contains('.')
        || bytes.iter().filter(|&&b| b == b',').count() != 1
    {
        return Err(format!(
            "`{text}` is not a number (one decimal comma or point, no thousands separators)"
        ));
    }
    for (b, &c) in buffer.iter_mut().zip(bytes) {
        *b = if c == b',' { b'.' } else { c };
    }
    std::str::from_utf8(&buffer[..bytes.len()])
        .ok()
        .and_then(|t| t.parse().ok())
        .ok_or_else(not_a_number)
}

fn vec3<R: Fields>(layout: &Layout, record: &R, cols: [usize; 3]) -> Result<Vec3, RowError> {
    Ok(Vec3::new(
        number(layout, record, cols[0])?,
        number(layout, record, cols[1])?,
        number(layout, record, cols[2])?,
    ))
}

pub(super) fn parse_row<'r, R: Fields>(
    layout: &Layout,
    record: &'r R,
    line: u64,
    cache: &mut RotationCache,
) -> Result<(RowPlace<'r>, TouchRow, [f64; 4]), RowError> {
    let stylus = field(record, layout.stylus);
    if stylus.is_empty() {
        return Err(("stylus".into(), "empty stylus name".into()));
    }
    let group = field(record, layout.group);
    if group.is_empty() {
        return Err(("group".into(), "empty group".into()));
    }
    let station = match layout.station {
        Some(i) => {
            let s = field(record, i);
            if s.is_empty() {
                return Err((STATION.into(), "empty station name".into()));
            }
            s
        }
        None => super::DEFAULT_STATION,
    };
    if let Some(i) = layout.seq {
        let s = field(record, i);
        if s.parse::<u64>().is_err() {
            return Err((
                SEQ.into(),
                format!("`{s}` is not a sequence number (a non-negative integer)"),
            ));
        }
    }
    let kind = match field(record, layout.kind) {
        "sphere" | LOCATE_KIND => TouchKind::Sphere,
        "point" => TouchKind::Point,
        other => {
            return Err((
                "kind".into(),
                format!("unknown kind `{other}` (expected `sphere`, `point` or `locate`)"),
            ));
        }
    };
    let position = vec3(layout, record, layout.position)? * layout.position_metres;
    let (rotation, raw) = parse_rotation(layout, record, cache)?;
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
                *slot = number(layout, record, c)? * layout.joint_radians;
            }
            Some(q)
        }
        None => None,
    };
    Ok((
        RowPlace {
            stylus,
            group,
            station,
            kind,
        },
        TouchRow {
            position,
            rotation,
            line,
            approach,
            stop,
            joints,
        },
        raw,
    ))
}

/// The row's flange orientation from its orientation columns, in the header's format,
/// and the numbers as written (in the order of the format's columns).
fn parse_rotation<R: Fields>(
    layout: &Layout,
    record: &R,
    cache: &mut RotationCache,
) -> Result<(Mat3, [f64; 4]), RowError> {
    let o = layout.orientation;
    let mut raw = [0.0; 4];
    for (v, &c) in raw.iter_mut().zip(&o).take(layout.format.column_count()) {
        *v = number(layout, record, c)?;
    }
    let bits = raw.map(f64::to_bits);
    if let Some((cached, rotation)) = &cache.0 {
        if *cached == bits {
            return Ok((*rotation, raw));
        }
    }
    let rotation = layout.format.matrix(&raw).ok_or_else(|| {
        let n = raw.iter().map(|v| v * v).sum::<f64>().sqrt();
        (
            layout.names[o[0]].clone(),
            format!("quaternion norm {n} is not 1 (within 1e-4)"),
        )
    })?;
    cache.0 = Some((bits, rotation));
    Ok((rotation, raw))
}

/// The last row's orientation numbers (their bits) and the rotation they stand for: the
/// rows of a group usually repeat them, and the same numbers give the same rotation.
#[derive(Debug, Default)]
pub(super) struct RotationCache(Option<([u64; 4], Mat3)>);

/// The approach direction in columns `cols`, normalised; its length must be within
/// 1e-3 of one.
fn parse_approach<R: Fields>(
    layout: &Layout,
    record: &R,
    cols: [usize; 3],
) -> Result<Vec3, RowError> {
    let v = vec3(layout, record, cols)?;
    let n = v.norm();
    if (n - 1.0).abs() > 1e-3 {
        return Err((
            layout.names[cols[0]].clone(),
            format!("the approach direction has length {n}; it must be a unit vector"),
        ));
    }
    Ok(v / n)
}

#[cfg(test)]
mod tests {
    use super::comment_lines;

    /// The comment lines and numbers are those of `str::lines`.
    #[test]
    fn comment_lines_are_those_of_str_lines() {
        let texts = [
            "",
            "#",
            "#a",
            "#a\n",
            "#a\r\n#b\r\n",
            "x\n#a\r\ny\n\n#b",
            "\n\n#c\r",
            "#a\r\r\n#\n#\r",
            "a,b\n # not\n#yes\nlast",
        ];
        for text in texts {
            let expected: Vec<(u64, &str)> = text
                .lines()
                .enumerate()
                .filter(|(_, l)| l.starts_with('#'))
                .map(|(i, l)| (i as u64 + 1, l))
                .collect();
            let got: Vec<(u64, &str)> = comment_lines(text).collect();
            assert_eq!(got, expected, "{text:?}");
        }
    }
}
