//! An error as JSON, for the commands that print JSON (`calibrate --json`,
//! `robot fk/ik --json`): a tool reading their stdout gets an object there too.
//!
//! `{"error": {"kind", "message", …}}`: `kind` is one of `io`, `table`, `config`,
//! `usage`, `degenerate`, `not_converged`, `pose`, `cancelled`; `message` is the text the
//! plain report prints after `error: `; the variant's context fields follow, present
//! only when known: `file`, `action` (io); `file`, `line`, `column` (table); `file`,
//! `key` (config); `flag` (usage); `stylus`, `group`, `group_line` (degenerate,
//! not_converged); `solver`, `iterations` (not_converged); `pose` (pose). When
//! `calibrate` failed on a log that another orientation convention or position unit
//! fits significantly better, `suspected_convention` (the header that reads the columns
//! correctly, as in the calibration's JSON) and `suspected_convention_warning` follow.

use crate::error::{DataContext, Error};
use serde_json::{Map, Value, json};
/// What a command knows about its error beyond the [`Error`] itself, for the JSON:
/// `calibrate`'s suspected convention when another orientation convention or position
/// unit fits the failed log significantly better.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ErrorNotes {
    /// The header that reads the columns correctly, and why (the warning's text).
    pub suspected_convention: Option<(String, String)>,
}

/// A command's error with its notes: what `main` prints.
#[derive(Debug)]
pub struct Failure {
    /// The error.
    pub error: Error,
    /// What the JSON adds to it.
    pub notes: ErrorNotes,
}

impl From<Error> for Box<Failure> {
    fn from(error: Error) -> Self {
        Box::new(Failure {
            error,
            notes: ErrorNotes::default(),
        })
    }
}

/// The stylus and group of a data problem, as fields.
fn data_context(o: &mut Map<String, Value>, at: &DataContext) {
    if let Some(s) = &at.stylus {
        o.insert("stylus".into(), json!(s));
    }
    if let Some(g) = &at.group {
        o.insert("group".into(), json!(g.label));
        o.insert("group_line".into(), json!(g.line));
    }
}

/// The error kind's name in the JSON object.
pub fn error_kind(e: &Error) -> &'static str {
    match e {
        Error::Io { .. } => "io",
        Error::Table { .. } => "table",
        Error::Config { .. } => "config",
        Error::Usage { .. } => "usage",
        Error::Degenerate { .. } => "degenerate",
        Error::NotConverged { .. } => "not_converged",
        Error::Pose { .. } => "pose",
        Error::Cancelled => "cancelled",
    }
}

/// `{"error": {"kind", "message", <context fields>}}` for `e` (see the module's doc).
pub fn error_json(e: &Error) -> Value {
    error_json_with(e, &ErrorNotes::default())
}

/// [`error_json`] with what the command noted about the error.
pub fn error_json_with(e: &Error, notes: &ErrorNotes) -> Value {
    let mut o = Map::new();
    o.insert("kind".into(), json!(error_kind(e)));
    o.insert("message".into(), json!(e.to_string()));
    match e {
        Error::Io { path, action, .. } => {
            o.insert("file".into(), json!(path.display().to_string()));
            o.insert("action".into(), json!(action));
        }
        Error::Table {
            file, line, column, ..
        } => {
            o.insert("file".into(), json!(file.display().to_string()));
            o.insert("line".into(), json!(line));
            if let Some(c) = column {
                o.insert("column".into(), json!(c));
            }
        }
        Error::Config { file, key, .. } => {
            o.insert("file".into(), json!(file.display().to_string()));
            if let Some(k) = key {
                o.insert("key".into(), json!(k));
            }
        }
        Error::Usage { flag, .. } => {
            o.insert("flag".into(), json!(flag));
        }
        Error::Degenerate { at, .. } => data_context(&mut o, at),
        Error::NotConverged {
            what,
            at,
            iterations,
            ..
        } => {
            o.insert("solver".into(), json!(what));
            o.insert("iterations".into(), json!(iterations));
            data_context(&mut o, at);
        }
        Error::Pose { pose, .. } => {
            o.insert("pose".into(), json!(pose));
        }
        Error::Cancelled => {}
    }
    if let Some((columns, warning)) = &notes.suspected_convention {
        o.insert("suspected_convention".into(), json!(columns));
        o.insert("suspected_convention_warning".into(), json!(warning));
    }
    json!({ "error": Value::Object(o) })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_error_names_file_line_and_column() {
        let e = Error::Table {
            file: "t.csv".into(),
            line: 7,
            column: Some("x_mm".into()),
            message: "not a number".into(),
        };
        let v = error_json(&e);
        assert_eq!(v["error"]["kind"], "table");
        assert_eq!(v["error"]["file"], "t.csv");
        assert_eq!(v["error"]["line"], 7);
        assert_eq!(v["error"]["column"], "x_mm");
        assert_eq!(v["error"]["message"], e.to_string());
    }

    #[test]
    fn a_noted_suspicion_is_named_with_its_error() {
        let e = Error::degenerate("main", "coplanar");
        assert!(
            error_json(&e)["error"]
                .get("suspected_convention")
                .is_none()
        );
        let notes = ErrorNotes {
            suspected_convention: Some(("x_m,y_m,z_m".into(), "metres".into())),
        };
        let v = error_json_with(&e, &notes);
        assert_eq!(v["error"]["suspected_convention"], "x_m,y_m,z_m");
        assert_eq!(v["error"]["suspected_convention_warning"], "metres");
    }

    #[test]
    fn a_degenerate_error_names_stylus_and_group() {
        let e = Error::degenerate("main", "coplanar").in_group("main", "2", 14);
        let v = error_json(&e);
        assert_eq!(v["error"]["kind"], "degenerate");
        assert_eq!(v["error"]["stylus"], "main");
        assert_eq!(v["error"]["group"], "2");
        assert_eq!(v["error"]["group_line"], 14);
        let v = error_json(&Error::Cancelled);
        assert_eq!(v["error"]["kind"], "cancelled");
    }
}
