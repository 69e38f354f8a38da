//! `tcpcal record`: the live recorder of the protocol v1 (`docs/recorder-protocol.md`).
//!
//! A generated robot program connects (one connection at a time; reconnects accepted)
//! and sends the touch log line by line. Each row is checked as the touch-log reader
//! checks it ([`row_check`]) and every accepted line is appended to the log, flushed and
//! synced before the next is read ([`recording`]), so that a crash or a dropped
//! connection loses nothing received; `seq` makes a resent row be written once. The
//! recorder answers `# locate:` requests with [`crate::program::locate::located_center`]
//! (the simulator's locating fit too), with `--plan` the `# next:` requests of planned
//! groups ([`next_answer`]), and shows progress
//! ([`progress`]).

pub mod header;
mod locate_request;
pub mod next_answer;
mod next_request;
pub mod progress;
pub mod recording;
mod resume;
pub mod row_check;

use crate::error::{Error, Result};
use next_answer::PlanContext;
use progress::Output;
use recording::{Action, Connection, Recording, comment_body};
use std::io::{BufRead, BufReader, ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

/// How to record.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// The log to write (continued when it holds the unfinished log of a run).
    pub out: PathBuf,
    /// Start a new log even when `out` holds an ended or another log.
    pub force: bool,
    /// Only warnings, rejected lines and the summary.
    pub quiet: bool,
    /// Progress on stderr instead of stdout (when stdout is to hold a JSON report).
    pub progress_to_stderr: bool,
    /// With `--plan SCENARIO`: what `# next:` requests are planned with (`None`: they
    /// are refused).
    pub plan: Option<Arc<PlanContext>>,
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSummary {
    /// Touches recorded (every kind).
    pub recorded: usize,
    /// The announced `# expected_touches=N`.
    pub expected: Option<usize>,
    /// Rows received again and not written again.
    pub duplicates: usize,
    /// Lines reported and not written.
    pub rejected: usize,
    /// Connections served.
    pub connections: usize,
}

/// How often a silent connection checks whether a new connection is waiting (a program
/// that lost its connection without the recorder noticing reconnects: the new
/// connection then replaces the old one).
const POLL: Duration = Duration::from_millis(200);

/// The longest line taken (bytes): a touch-log line is a few hundred.
const MAX_LINE: usize = 64 * 1024;

/// How one connection ended.
enum Ended {
    /// `# end` came.
    Run,
    /// The peer closed it, or it failed.
    Dropped,
    /// A new connection came while this one was silent.
    Replaced(TcpStream),
}

/// Records one run from connections to `listener` until `# end`; `ready` is called once
/// the log is open (before any connection is accepted).
///
/// # Errors
/// As [`Recording::open`]; [`Error::Io`] when the log cannot be written or the listener
/// fails.
pub fn record(
    listener: &TcpListener,
    options: &RecordOptions,
    ready: impl FnOnce(),
) -> Result<RecordSummary> {
    let out = Output::new(options.quiet, options.progress_to_stderr);
    let mut rec = Recording::open(&options.out, options.force, &out)?;
    ready();
    if let Some(note) = &rec.continued {
        out.event(note);
    }
    let listen_error = |source: std::io::Error| Error::Io {
        path: options.out.clone(),
        action: "cannot accept a connection for",
        source,
    };
    let mut connections = 0;
    let mut next: Option<TcpStream> = None;
    loop {
        let stream = match next.take() {
            Some(s) => s,
            None => {
                listener.set_nonblocking(false).map_err(listen_error)?;
                listener.accept().map_err(listen_error)?.0
            }
        };
        connections += 1;
        let peer = stream
            .peer_addr()
            .map_or("?".to_string(), |a| a.to_string());
        out.event(&format!("connection from {peer}"));
        match serve(&mut rec, stream, listener, options.plan.as_deref(), &out)? {
            Ended::Run => break,
            Ended::Dropped => out.event(&format!(
                "connection from {peer} closed: {} touches recorded; waiting for the program to reconnect",
                rec.recorded
            )),
            Ended::Replaced(s) => {
                out.event(&format!(
                    "a new connection came while {peer} was silent: taking that one as dropped"
                ));
                next = Some(s);
            }
        }
    }
    out.finish();
    Ok(RecordSummary {
        recorded: rec.recorded,
        expected: rec.expected,
        duplicates: rec.duplicates,
        rejected: rec.rejected,
        connections,
    })
}

/// The `seq` of `text` when it is a row under the log's header (0 otherwise).
fn row_seq(rec: &Recording, text: &str) -> u64 {
    match (&rec.header, comment_body(text)) {
        (Some(h), None) => h
            .split(text)
            .get(h.seq)
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(0),
        _ => 0,
    }
}

/// Serves one connection until it ends.
fn serve(
    rec: &mut Recording,
    stream: TcpStream,
    listener: &TcpListener,
    plan: Option<&PlanContext>,
    out: &Output,
) -> Result<Ended> {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_read_timeout(Some(POLL));
    let Ok(mut writer) = stream.try_clone() else {
        return Ok(Ended::Dropped);
    };
    let mut reader = BufReader::new(stream);
    let mut conn = Connection::default();
    // The largest `seq` this connection sent: a `# next:` is planned from the rows up
    // to it, so a request resent after a reconnect gets the answer it got before.
    let mut last_seq = 0;
    rec.line = 0;
    let mut buf = Vec::new();
    loop {
        let room = MAX_LINE.saturating_sub(buf.len()) as u64;
        let read = (&mut reader).take(room).read_until(b'\n', &mut buf);
        if buf.len() >= MAX_LINE && !buf.ends_with(b"\n") {
            out.warn(&format!(
                "a line longer than {MAX_LINE} bytes: not a touch-log line; connection closed"
            ));
            return Ok(Ended::Dropped);
        }
        match read {
            Ok(0) => {
                if !buf.is_empty() {
                    out.warn(&format!(
                        "the connection closed in the middle of a line (`{}`): not taken; the program sends it again",
                        String::from_utf8_lossy(&buf).trim()
                    ));
                }
                return Ok(Ended::Dropped);
            }
            Ok(_) if !buf.ends_with(b"\n") => continue,
            Ok(_) => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                let _ = listener.set_nonblocking(true);
                let waiting = listener.accept();
                let _ = listener.set_nonblocking(false);
                if let Ok((s, _)) = waiting {
                    return Ok(Ended::Replaced(s));
                }
                continue;
            }
            Err(e) if e.kind() == ErrorKind::Interrupted => continue,
            Err(_) => return Ok(Ended::Dropped),
        }
        let line = std::mem::take(&mut buf);
        let Ok(text) = String::from_utf8(line) else {
            rec.line += 1;
            rec.rejected += 1;
            out.warn(&format!(
                "received line {}: not UTF-8 text: not written",
                rec.line
            ));
            continue;
        };
        let next = comment_body(&text)
            .and_then(|b| b.strip_prefix("next:"))
            .filter(|_| conn.identified);
        let action = match next {
            Some(request) if conn.header_seen => {
                rec.line += 1;
                rec.next(request, plan, last_seq, out)
            }
            Some(request) => {
                rec.line += 1;
                rec.next_before_header(request, out)
            }
            None => {
                let action = rec.handle(&text, &mut conn, out)?;
                last_seq = last_seq.max(row_seq(rec, &text));
                action
            }
        };
        match action {
            Action::Continue => {}
            Action::Reply(r) => {
                if writer
                    .write_all(format!("{r}\n").as_bytes())
                    .and_then(|()| writer.flush())
                    .is_err()
                {
                    return Ok(Ended::Dropped);
                }
            }
            Action::Refuse(why) => {
                out.warn(&format!(
                    "connection refused and closed: {why}; still waiting for the run of {}",
                    rec.path().display()
                ));
                let _ = writer.shutdown(std::net::Shutdown::Both);
                return Ok(Ended::Dropped);
            }
            Action::End => return Ok(Ended::Run),
        }
    }
}
