//! The log being recorded: its file (every accepted line appended, flushed and synced at
//! once) and what it holds so far (run, comments, header, rows by `seq`, radii, located
//! centres) and what each received line does to it (`resume.rs` opens or continues
//! it, `locate_request.rs` answers `# locate:`).

use super::header::{Header, LOCATE_KIND, same_row};
use super::progress::{GroupTracker, Output};
use super::row_check::{check_comment, check_row};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use crate::touchlog::{CommentLine, RadiusTarget, parse_comment};
use std::collections::HashMap;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What the connection should do after a line.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Read the next line.
    Continue,
    /// Send this reply line, then read on.
    Reply(String),
    /// Close the connection for this reason (the recorder keeps waiting).
    Refuse(String),
    /// The run ended (`# end` written).
    End,
}

/// What one connection has sent so far.
#[derive(Debug, Default)]
pub struct Connection {
    /// Whether its first line (the run line) has been checked.
    pub identified: bool,
    /// Whether its header line has come.
    pub header_seen: bool,
}

/// The radii the log's comment lines state, metres.
#[derive(Debug, Default, Clone)]
pub(super) struct Radii {
    pub(super) sphere: Option<f64>,
    pub(super) ball_all: Option<f64>,
    pub(super) ball: HashMap<String, f64>,
}

impl Radii {
    /// Sphere + ball radius of `stylus`, when both are stated.
    pub(super) fn of(&self, stylus: &str) -> Option<f64> {
        Some(self.sphere? + self.ball.get(stylus).copied().or(self.ball_all)?)
    }
}

/// The recorded log.
#[derive(Debug)]
pub struct Recording {
    pub(super) path: PathBuf,
    pub(super) file: Option<File>,
    pub(super) run: Option<String>,
    pub(super) comments: Vec<String>,
    pub(super) header: Option<Header>,
    pub(super) header_written: bool,
    pub(super) rows: HashMap<u64, String>,
    pub(super) group_first: HashMap<(String, String), String>,
    /// Touches recorded (rows of every kind).
    pub recorded: usize,
    /// The announced `# expected_touches=N`.
    pub expected: Option<usize>,
    /// Rows received again on a reconnect (same `seq`, same row): not written again.
    pub duplicates: usize,
    /// Lines reported and not written.
    pub rejected: usize,
    pub(super) radii: Radii,
    pub(super) locate_touches: HashMap<String, Vec<(Vec3, Mat3)>>,
    pub(super) located: HashMap<String, String>,
    pub(super) tracker: GroupTracker,
    /// Whether `# end` has been written.
    pub ended: bool,
    /// Lines received in the current connection (for messages).
    pub line: u64,
    /// What a continued log held when it was opened (`None` for a new log).
    pub continued: Option<String>,
}

/// The first `KEY=VALUE` of `text`'s whitespace-separated items with key `key`.
pub(super) fn item<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.split_whitespace()
        .find_map(|t| t.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
}

/// The body of a comment line (after `#`, trimmed), or `None` for a row.
pub(super) fn comment_body(line: &str) -> Option<&str> {
    line.trim().strip_prefix('#').map(str::trim)
}

pub(super) fn three(text: &str) -> Option<Vec3> {
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .ok()?;
    (v.len() == 3 && v.iter().all(|x| x.is_finite())).then(|| Vec3::new(v[0], v[1], v[2]))
}

impl Recording {
    /// The first row of `row`'s group, when the group has one.
    pub(super) fn reference(&self, header: &Header, row: &str) -> Option<String> {
        let f = header.split(row);
        let get = |i: usize| f.get(i).map_or("", |s| s.trim()).to_string();
        self.group_first
            .get(&(get(header.stylus), get(header.group)))
            .cloned()
    }

    /// What a comment line states for the recorder: expected touches, radii.
    pub(super) fn note_comment(&mut self, body: &str) {
        if let Some(n) = body
            .strip_prefix("expected_touches")
            .and_then(|r| r.trim_start().strip_prefix('='))
        {
            self.expected = n.trim().parse().ok();
        }
        if let Ok(CommentLine::Radii(items)) = parse_comment(body) {
            for i in items {
                match i.target {
                    RadiusTarget::Sphere => self.radii.sphere = Some(i.radius),
                    RadiusTarget::BallAll => self.radii.ball_all = Some(i.radius),
                    RadiusTarget::Ball(name) => {
                        self.radii.ball.insert(name, i.radius);
                    }
                    RadiusTarget::SphereAt(_) => {}
                }
            }
        }
    }

    /// Appends one line to the file, flushed and synced before this returns.
    pub(super) fn append(&mut self, line: &str) -> Result<()> {
        let file = self.file.as_mut().expect("the log is open");
        let mut bytes = line.as_bytes().to_vec();
        bytes.push(b'\n');
        file.write_all(&bytes)
            .and_then(|()| file.flush())
            .and_then(|()| file.sync_data())
            .map_err(|source| Error::Io {
                path: self.path.clone(),
                action: "cannot write to the log",
                source,
            })
    }

    pub(super) fn take_row(
        &mut self,
        row: &super::row_check::CheckedRow,
        text: &str,
        out: &Output,
        silent: bool,
    ) {
        self.rows.insert(row.seq, text.to_string());
        self.group_first
            .entry((row.stylus.clone(), row.group.clone()))
            .or_insert_with(|| text.to_string());
        self.recorded += 1;
        if row.kind == LOCATE_KIND {
            self.locate_touches
                .entry(row.stylus.clone())
                .or_default()
                .push((row.position, row.rotation));
        }
        let radii = self.radii.clone();
        self.tracker.add(
            (&row.stylus, &row.group, &row.kind),
            row.seq,
            row.position,
            &|s| radii.of(s),
            out,
            silent,
        );
    }

    /// Handles one received line of connection `conn` (without its line ending).
    ///
    /// # Errors
    /// [`Error::Io`] when the log cannot be written (the recorder stops: nothing more
    /// could be kept).
    pub fn handle(&mut self, text: &str, conn: &mut Connection, out: &Output) -> Result<Action> {
        self.line += 1;
        let text = text.trim_end_matches(['\r', '\n']);
        if text.trim().is_empty() {
            return Ok(Action::Continue);
        }
        let body = comment_body(text);
        if !conn.identified {
            let Some(run) = body
                .and_then(|b| b.strip_prefix("tcpcal-program:"))
                .and_then(|b| item(b, "run"))
            else {
                return Ok(Action::Refuse(format!(
                    "its first line `{text}` is not `# tcpcal-program: … run=RUNID` (protocol v1)"
                )));
            };
            match &self.run {
                Some(r) if r != run => {
                    return Ok(Action::Refuse(format!(
                        "it is run `{run}`, but {} holds run `{r}`, which has not ended: finish that run (its program reconnects and continues), or record this one into another --out",
                        self.path.display()
                    )));
                }
                Some(_) => {}
                None => self.run = Some(run.to_string()),
            }
            conn.identified = true;
        }
        if let Some(body) = body {
            return self.comment(text, body, out);
        }
        if !conn.header_seen {
            conn.header_seen = true;
            return Ok(match &self.header {
                Some(h) if h.same_as(text) => Action::Continue,
                Some(h) => Action::Refuse(format!(
                    "its header `{text}` differs from the log's `{}`",
                    h.text
                )),
                None => match Header::parse(text) {
                    Ok(h) => {
                        self.header = Some(h);
                        Action::Continue
                    }
                    Err(m) => Action::Refuse(format!("header `{text}`: {m}")),
                },
            });
        }
        self.row(text, out)
    }

    pub(super) fn comment(&mut self, text: &str, body: &str, out: &Output) -> Result<Action> {
        if body == "end" {
            let radii = self.radii.clone();
            self.tracker.complete_current(&|s| radii.of(s), out);
            self.append("# end")?;
            self.ended = true;
            return Ok(Action::End);
        }
        let known = self.comments.iter().any(|c| c.trim() == text.trim());
        if let Some(request) = body.strip_prefix("locate:") {
            if !known {
                self.append(text)?;
                self.comments.push(text.to_string());
            }
            return self.locate(request, out);
        }
        if known {
            return Ok(Action::Continue);
        }
        if let Err(m) = check_comment(&self.comments, text) {
            self.rejected += 1;
            out.warn(&format!(
                "received line {}: `{text}` not written: {m}",
                self.line
            ));
            return Ok(Action::Continue);
        }
        self.append(text)?;
        self.comments.push(text.to_string());
        self.note_comment(body);
        Ok(Action::Continue)
    }

    pub(super) fn row(&mut self, text: &str, out: &Output) -> Result<Action> {
        let header = self.header.clone().expect("the header came first");
        let fields = header.split(text);
        let seq = fields
            .get(header.seq)
            .and_then(|s| s.trim().parse::<u64>().ok());
        if let Some(stored) = seq.and_then(|s| self.rows.get(&s)) {
            if same_row(&header, stored, text) {
                self.duplicates += 1;
            } else {
                self.rejected += 1;
                out.warn(&format!(
                    "received line {}: `{text}` not written: seq {} is already recorded as `{stored}`, and this row differs",
                    self.line,
                    seq.unwrap_or_default()
                ));
            }
            return Ok(Action::Continue);
        }
        let reference = self.reference(&header, text);
        let row = match check_row(&self.comments, &header, reference.as_deref(), text) {
            Ok(row) => row,
            Err(p) => {
                if p.message.starts_with("the header:") {
                    // Every row would fail: the header is wrong.
                    self.header = None;
                    return Ok(Action::Refuse(format!("{p} (header `{}`)", header.text)));
                }
                self.rejected += 1;
                out.warn(&format!(
                    "received line {}: `{text}` not written: {p}",
                    self.line
                ));
                return Ok(Action::Continue);
            }
        };
        if !self.header_written {
            self.append(&header.text)?;
            self.header_written = true;
        }
        self.append(text)?;
        self.take_row(&row, text, out, false);
        let what = format!(
            "seq {} (stylus `{}`, group `{}`, {})",
            row.seq, row.stylus, row.group, row.kind
        );
        out.touches(self.recorded, self.expected, &what);
        Ok(Action::Continue)
    }

    /// The log's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
