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
use std::cell::RefCell;

thread_local! {
    /// The suspected convention of the error `calibrate` last returned on this thread:
    /// (the error's message, the columns, the warning). An [`Error`] cannot carry it, and
    /// the command's error reaches [`error_json`] through `main`.
    static SUSPECTED: RefCell<Option<(String, String, String)>> = const { RefCell::new(None) };
}

/// Notes that the error `e` came with a suspected convention (`columns`, `warning`):
/// [`error_json`] of the same error (same message) on this thread then names it, once.
pub fn note_suspected_convention(e: &Error, columns: &str, warning: &str) {
    SUSPECTED.with(|s| {
        *s.borrow_mut() = Some((e.to_string(), columns.to_string(), warning.to_string()));
    });
}

/// Forgets a noted suspected convention (a new command starts).
pub fn clear_suspected_convention() {
    SUSPECTED.with(|s| *s.borrow_mut() = None);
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
    let message = e.to_string();
    if let Some((_, columns, warning)) = SUSPECTED
        .with(|s| s.borrow_mut().take())
        .filter(|(m, _, _)| *m == message)
    {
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
    fn a_noted_suspicion_is_named_once_and_only_for_its_error() {
        let e = Error::degenerate("main", "coplanar");
        note_suspected_convention(&e, "x_m,y_m,z_m", "metres");
        let other = Error::degenerate("main", "something else");
        assert!(
            error_json(&other)["error"]
                .get("suspected_convention")
                .is_none()
        );
        note_suspected_convention(&e, "x_m,y_m,z_m", "metres");
        let v = error_json(&e);
        assert_eq!(v["error"]["suspected_convention"], "x_m,y_m,z_m");
        assert_eq!(v["error"]["suspected_convention_warning"], "metres");
        assert!(
            error_json(&e)["error"]
                .get("suspected_convention")
                .is_none()
        );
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
