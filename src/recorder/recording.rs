//! The log being recorded: its file (every accepted line appended, flushed and synced at
//! once) and what it holds so far (run, comments, header, rows by `seq`, radii, located
//! centres), rebuilt from the file when an unfinished log is continued.

use super::header::{Header, LOCATE_KIND, same_row};
use super::locate_answer::located_center;
use super::progress::{GroupTracker, Output};
use super::row_check::{check_comment, check_row};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3, mm, nearest_rotation, to_mm};
use crate::touchlog::{CommentLine, RadiusTarget, parse_comment};
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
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
struct Radii {
    sphere: Option<f64>,
    ball_all: Option<f64>,
    ball: HashMap<String, f64>,
}

impl Radii {
    /// Sphere + ball radius of `stylus`, when both are stated.
    fn of(&self, stylus: &str) -> Option<f64> {
        Some(self.sphere? + self.ball.get(stylus).copied().or(self.ball_all)?)
    }
}

/// The recorded log.
#[derive(Debug)]
pub struct Recording {
    path: PathBuf,
    file: Option<File>,
    run: Option<String>,
    comments: Vec<String>,
    header: Option<Header>,
    header_written: bool,
    rows: HashMap<u64, String>,
    group_first: HashMap<(String, String), String>,
    /// Touches recorded (rows of every kind).
    pub recorded: usize,
    /// The announced `# expected_touches=N`.
    pub expected: Option<usize>,
    /// Rows received again on a reconnect (same `seq`, same row): not written again.
    pub duplicates: usize,
    /// Lines reported and not written.
    pub rejected: usize,
    radii: Radii,
    locate_touches: HashMap<String, Vec<(Vec3, Mat3)>>,
    located: HashMap<String, String>,
    tracker: GroupTracker,
    /// Whether `# end` has been written.
    pub ended: bool,
    /// Lines received in the current connection (for messages).
    pub line: u64,
}

/// The first `KEY=VALUE` of `text`'s whitespace-separated items with key `key`.
fn item<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.split_whitespace()
        .find_map(|t| t.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
}

/// The body of a comment line (after `#`, trimmed), or `None` for a row.
fn comment_body(line: &str) -> Option<&str> {
    line.trim().strip_prefix('#').map(str::trim)
}

fn three(text: &str) -> Option<Vec3> {
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .ok()?;
    (v.len() == 3 && v.iter().all(|x| x.is_finite())).then(|| Vec3::new(v[0], v[1], v[2]))
}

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
        out.event(&format!(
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

    /// The first row of `row`'s group, when the group has one.
    fn reference(&self, header: &Header, row: &str) -> Option<String> {
        let f = header.split(row);
        let get = |i: usize| f.get(i).map_or("", |s| s.trim()).to_string();
        self.group_first
            .get(&(get(header.stylus), get(header.group)))
            .cloned()
    }

    /// What a comment line states for the recorder: expected touches, radii.
    fn note_comment(&mut self, body: &str) {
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
    fn append(&mut self, line: &str) -> Result<()> {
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

    fn take_row(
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

    fn comment(&mut self, text: &str, body: &str, out: &Output) -> Result<Action> {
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

    fn row(&mut self, text: &str, out: &Output) -> Result<Action> {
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

    /// Answers `# locate: stylus=NAME tcp_mm=X,Y,Z nominal_mm=X,Y,Z max_shift_mm=M`.
    fn locate(&mut self, request: &str, out: &Output) -> Result<Action> {
        let refuse = |why: String| {
            out.warn(&format!("locate refused, answered (0): {why}"));
            Ok(Action::Reply("(0)".into()))
        };
        let Some(stylus) = item(request, "stylus") else {
            return refuse(format!("`# locate:{request}` names no stylus="));
        };
        if let Some(reply) = self.located.get(stylus) {
            out.event(&format!(
                "locate stylus `{stylus}` asked again: answered the same {reply}"
            ));
            return Ok(Action::Reply(reply.clone()));
        }
        let radii = self.radii.clone();
        self.tracker.complete_current(&|s| radii.of(s), out);
        let parsed = (
            item(request, "tcp_mm").and_then(three),
            item(request, "nominal_mm").and_then(three),
            item(request, "max_shift_mm").and_then(|m| m.parse::<f64>().ok()),
        );
        let (Some(tcp), Some(nominal), Some(max_shift)) = parsed else {
            return refuse(format!(
                "`# locate:{request}`: expected stylus=NAME tcp_mm=X,Y,Z nominal_mm=X,Y,Z max_shift_mm=M"
            ));
        };
        let Some(radius) = self.radii.of(stylus) else {
            return refuse(format!(
                "no sphere or ball radius of stylus `{stylus}` in the comment lines"
            ));
        };
        let touches = self.locate_touches.get(stylus).cloned().unwrap_or_default();
        if touches.is_empty() {
            return refuse(format!("no `locate` rows of stylus `{stylus}`"));
        }
        let positions: Vec<Vec3> = touches.iter().map(|t| t.0).collect();
        let rotation = nearest_rotation(&touches.iter().map(|t| t.1).sum::<Mat3>());
        let tcp = tcp.map(mm);
        let located = match located_center(&positions, &rotation, &tcp, radius) {
            Ok(l) => l,
            Err(e) => return refuse(format!("the locating fit of stylus `{stylus}` failed: {e}")),
        };
        let shift = (located.center - nominal.map(mm)).norm();
        if shift.is_nan() || !max_shift.is_finite() || shift > mm(max_shift) {
            return refuse(format!(
                "the located centre of stylus `{stylus}` is {:.3} mm from the nominal, more than max_shift_mm={max_shift}",
                to_mm(shift)
            ));
        }
        let unit = self.header.as_ref().map(|h| h.unit).unwrap_or_default();
        let c = located.center / unit.metres();
        let reply = format!("({},{},{})", c.x, c.y, c.z);
        let free = located
            .free
            .map_or("no free-radius fit".into(), |(r, rms)| {
                format!(
                    "free-radius fit radius {:.4} mm (fixed {:.4} mm), rms {:.4} mm",
                    to_mm(r),
                    to_mm(radius),
                    to_mm(rms)
                )
            });
        out.event(&format!(
            "located the sphere with stylus `{stylus}` ({} touches): {reply}, {:.4} mm from the nominal; fixed-radius rms {:.4} mm; {free}",
            positions.len(),
            to_mm(shift),
            to_mm(located.rms_fixed)
        ));
        let note = format!(
            "# located: stylus={stylus} center_mm={},{},{} reply={reply}",
            to_mm(located.center.x),
            to_mm(located.center.y),
            to_mm(located.center.z)
        );
        self.append(&note)?;
        self.comments.push(note);
        self.located.insert(stylus.to_string(), reply.clone());
        Ok(Action::Reply(reply))
    }

    /// The log's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}
