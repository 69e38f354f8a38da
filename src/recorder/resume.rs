//! Opening the log to record into: a new one, or the unfinished log of a run, whose
//! state is rebuilt from its lines.

use super::header::Header;
use super::progress::{GroupTracker, Output};
use super::recording::{Connection, Radii, Recording, comment_body, item};
use super::row_check::check_row;
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::path::Path;

impl Recording {
    /// Opens the log at `path`: a new one (`force` overwrites whatever is there), or the
    /// unfinished log of a run found there, rebuilt from its lines (a last line without
    /// its line ending, cut by a crash, is removed and reported).
    ///
    /// # Errors
    /// [`Error::Usage`] (flag `--out`) for a log that has ended or is no recorder's
    /// unfinished log (without `--force`); [`Error::Io`] when it cannot be read or written.
    pub fn open(path: &Path, force: bool, out: &Output) -> Result<Recording> {
        let mut rec = Recording {
            path: path.to_path_buf(),
            file: None,
            run: None,
            comments: Vec::new(),
            header: None,
            header_written: false,
            rows: HashMap::new(),
            group_first: HashMap::new(),
            recorded: 0,
            expected: None,
            duplicates: 0,
            rejected: 0,
            radii: Radii::default(),
            locate_touches: HashMap::new(),
            located: HashMap::new(),
            tracker: GroupTracker::default(),
            ended: false,
            line: 0,
            continued: None,
        };
        let existing = if force || !path.exists() {
            String::new()
        } else {
            crate::io::read_to_string(path, "cannot read the log to continue")?
        };
        let usage = |message: String| Error::Usage {
            flag: "--out".into(),
            message,
        };
        if existing.trim().is_empty() {
            rec.file = Some(File::create(path).map_err(|source| Error::Io {
                path: path.to_path_buf(),
                action: "cannot create the log",
                source,
            })?);
            return Ok(rec);
        }
        let lines: Vec<&str> = existing.split_inclusive('\n').collect();
        if let Some(n) = lines.iter().position(|l| comment_body(l) == Some("end")) {
            return Err(usage(format!(
                "{} has ended (`# end` on line {}): an ended log is never overwritten; give another --out, or --force to start a new log there",
                path.display(),
                n + 1
            )));
        }
        let run = lines.iter().find_map(|l| {
            comment_body(l)
                .and_then(|b| b.strip_prefix("tcpcal-program:"))
                .and_then(|b| item(b, "run"))
                .map(str::to_string)
        });
        let Some(run) = run else {
            return Err(usage(format!(
                "{} exists and is not the unfinished log of a recorded run (no `# tcpcal-program: … run=` line); give another --out, or --force to overwrite it",
                path.display()
            )));
        };
        let mut keep = existing.len();
        if let Some(last) = lines.last() {
            if !last.ends_with('\n') {
                keep -= last.len();
                out.warn(&format!(
                    "{}: its last line `{}` has no line ending (cut by a crash): removed; the program sends it again",
                    path.display(),
                    last.trim()
                ));
            }
        }
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|source| Error::Io {
                path: path.to_path_buf(),
                action: "cannot open the log to continue",
                source,
            })?;
        file.set_len(keep as u64).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            action: "cannot cut the log's incomplete last line",
            source,
        })?;
        drop(file);
        // Rebuild the state from the stored lines, writing nothing.
        let mut conn = Connection::default();
        for l in existing[..keep].lines() {
            rec.replay(l, &mut conn, out)?;
        }
        rec.file = Some(
            OpenOptions::new()
                .append(true)
                .open(path)
                .map_err(|source| Error::Io {
                    path: path.to_path_buf(),
                    action: "cannot open the log to continue",
                    source,
                })?,
        );
        rec.continued = Some(format!(
            "continuing {} (run `{run}`): {} touches recorded{}",
            path.display(),
            rec.recorded,
            rec.expected
                .map_or(String::new(), |n| format!(" of {n} expected"))
        ));
        Ok(rec)
    }

    /// Takes one stored line of a continued log into the state.
    fn replay(&mut self, line: &str, conn: &mut Connection, out: &Output) -> Result<()> {
        let text = line.trim_end_matches(['\r', '\n']);
        if text.trim().is_empty() {
            return Ok(());
        }
        if let Some(body) = comment_body(text) {
            if let Some(b) = body.strip_prefix("tcpcal-program:") {
                self.run = item(b, "run").map(str::to_string);
            }
            if let Some(b) = body.strip_prefix("located:") {
                if let (Some(s), Some(r)) = (item(b, "stylus"), item(b, "reply")) {
                    self.located.insert(s.to_string(), r.to_string());
                }
            }
            self.note_comment(body);
            self.comments.push(text.to_string());
            return Ok(());
        }
        if !conn.header_seen {
            conn.header_seen = true;
            self.header = Some(Header::parse(text).map_err(|m| self.stored_error(m))?);
            self.header_written = true;
            return Ok(());
        }
        let header = self.header.clone().expect("the header came first");
        let reference = self.reference(&header, text);
        let row = check_row(&self.comments, &header, reference.as_deref(), text)
            .map_err(|p| self.stored_error(format!("`{text}`: {p}")))?;
        self.take_row(&row, text, out, true);
        Ok(())
    }

    fn stored_error(&self, message: String) -> Error {
        Error::Usage {
            flag: "--out".into(),
            message: format!(
                "{}: a stored line the recorder cannot continue from ({message}); --force starts a new log",
                self.path.display()
            ),
        }
    }
}
