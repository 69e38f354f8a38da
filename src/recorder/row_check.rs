//! Checking one received row as the touch-log reader does, through its public entry point
//! [`parse_touch_log_with`] only: the row is parsed inside a tiny document made of what
//! the log holds so far (its comment lines and header, and the first row of the row's
//! group, so that a group mixing kinds or stations is caught) plus the row.
//!
//! A `kind=locate` row is set aside by the reader, so in the tiny document its `kind`
//! is written `sphere` (the reader checks both alike); the recorder needs its pose for
//! the locating fit.

use super::header::Header;
use crate::error::Error;
use crate::math::{Mat3, Vec3};
use crate::touchlog::{ReadOptions, parse_touch_log_with};
use std::path::Path;

/// A row that the reader accepts, with what the recorder uses of it (SI units).
#[derive(Debug, Clone)]
pub struct CheckedRow {
    /// Its sequence number.
    pub seq: u64,
    /// The stylus's name.
    pub stylus: String,
    /// The group's label.
    pub group: String,
    /// Its `kind` as written (`sphere`, `point`, `locate`).
    pub kind: String,
    /// Flange position in the base frame, metres.
    pub position: Vec3,
    /// Flange orientation in the base frame.
    pub rotation: Mat3,
}

/// Why a row was not accepted: the column (when the reader names one) and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct RowProblem {
    /// The column the reader blames, if any.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for RowProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.column {
            Some(c) => write!(f, "column `{c}`: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

/// The row as it goes into the tiny document: `kind=locate` written `sphere`.
fn as_reader_row(header: &Header, row: &str) -> String {
    let fields = header.split(row);
    if fields.get(header.kind).map(|k| k.trim()) != Some(super::header::LOCATE_KIND) {
        return row.to_string();
    }
    let mut out: Vec<String> = fields.iter().map(|f| f.to_string()).collect();
    out[header.kind] = "sphere".into();
    out.join(&header.delimiter.to_string())
}

/// The problem the reader reports for the tiny document `lines`, parsed as `file`, when
/// it lies on a line after `first_row_line - 1` (the header or a row); `None` when the
/// document parses, or fails only on a comment line (a check of the whole log, such as a
/// radii line naming a stylus whose rows have not come yet: made again on the whole log
/// when it ends).
fn problem_after(
    lines: &[&str],
    header_line: u64,
) -> (Option<RowProblem>, Option<crate::touchlog::TouchLog>) {
    let text = lines.join("\n") + "\n";
    match parse_touch_log_with(text.as_bytes(), Path::new("<row>"), &ReadOptions::default()) {
        Ok(log) => (None, Some(log)),
        Err(Error::Table {
            line,
            column,
            message,
            ..
        }) => {
            if line >= header_line || line == 0 {
                let message = if line == header_line {
                    format!("the header: {message}")
                } else {
                    message
                };
                (Some(RowProblem { column, message }), None)
            } else {
                (None, None)
            }
        }
        Err(e) => (
            Some(RowProblem {
                column: None,
                message: e.to_string(),
            }),
            None,
        ),
    }
}

/// Checks `row` (its text as received) against the log so far: `comments` (the comment
/// lines it holds, with their `#`), its header and `reference` (the first row of the
/// row's group, when the group has one).
///
/// # Errors
/// The reader's complaint about the row (or the header), with the column it names.
pub fn check_row(
    comments: &[String],
    header: &Header,
    reference: Option<&str>,
    row: &str,
) -> Result<CheckedRow, RowProblem> {
    let row_text = as_reader_row(header, row);
    let reference = reference.map(|r| as_reader_row(header, r));
    // The values: header, reference and row alone (no comment can change them).
    let mut alone: Vec<&str> = vec![&header.text];
    alone.extend(reference.as_deref());
    alone.push(&row_text);
    let (problem, log) = problem_after(&alone, 1);
    if let Some(p) = problem {
        return Err(p);
    }
    let log = log.ok_or_else(|| RowProblem {
        column: None,
        message: "the reader returned no log".into(),
    })?;
    // The reader's checks with the comment lines too.
    let mut with_comments: Vec<&str> = comments.iter().map(String::as_str).collect();
    let header_line = with_comments.len() as u64 + 1;
    with_comments.extend(&alone);
    if let (Some(p), _) = problem_after(&with_comments, header_line) {
        return Err(p);
    }
    let line = alone.len() as u64;
    let i = log
        .lines
        .iter()
        .position(|&l| l == line)
        .ok_or_else(|| RowProblem {
            column: None,
            message: "the reader kept no touch for the row".into(),
        })?;
    let fields = header.split(row);
    let field = |c: usize| fields.get(c).map_or("", |f| f.trim()).to_string();
    let seq = field(header.seq).parse::<u64>().map_err(|_| RowProblem {
        column: Some("seq".into()),
        message: "not a sequence number".into(),
    })?;
    Ok(CheckedRow {
        seq,
        stylus: field(header.stylus),
        group: field(header.group),
        kind: field(header.kind),
        position: log.positions[i],
        rotation: log.rotations[i],
    })
}

/// Checks a comment line received for the log: the reader's complaint about it when it
/// is put after the log's `comments` (a malformed radii or truth line, a radius stated
/// twice with different values).
///
/// # Errors
/// The reader's message for that line.
pub fn check_comment(comments: &[String], comment: &str) -> Result<(), String> {
    let mut lines: Vec<&str> = comments.iter().map(String::as_str).collect();
    lines.push(comment);
    let line = lines.len() as u64;
    // A header so that the document's own end (no rows) is reported on a later line.
    lines.push("stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg");
    let text = lines.join("\n") + "\n";
    match parse_touch_log_with(
        text.as_bytes(),
        Path::new("<comment>"),
        &ReadOptions::default(),
    ) {
        Err(Error::Table {
            line: l, message, ..
        }) if l == line => Err(message),
        _ => Ok(()),
    }
}
