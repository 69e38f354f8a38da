//! `tcpcal record` without a robot: a test client plays a simulated calibration over the
//! socket as a generated UR program would (protocol v1, `docs/recorder-protocol.md`):
//! comments, header in UR units (metres, rotation vectors, joints in radians, 12
//! decimals), a locating exchange, rows with `seq`, `# end`; with a malformed row, a row
//! that contradicts a recorded `seq`, a dropped connection, a connection of another run,
//! reconnects that resend everything, and a recorder killed and restarted in the middle.
//!
//! Bound: positions are sent with 12 decimals in metres (rounding ≤ 5e-13 m = 5e-10 mm)
//! and rotation vectors with 12 decimals in radians (≤ 5e-13 rad, ≤ 2e-10 mm at the
//! 390 mm stylus), so the recorded poses equal the export's to 1e-9 mm and the TCPs
//! calibrated from both agree to 1e-6 mm.

use crate::util::{temp_dir, text, ur_row};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};
use tcpcal::calibration::{CalibrationOptions, calibrate};
use tcpcal::math::{Vec3, mm, to_mm};
use tcpcal::touchlog::{TouchLog, read_touch_log};

/// Every wait of these tests (a loaded 2-core machine).
const TIMEOUT: Duration = Duration::from_secs(60);

/// One message of the program: a line, or a `# locate:` request that waits for a reply.
#[derive(Debug, Clone)]
enum Msg {
    Line(String),
    Locate(String),
}

impl Msg {
    fn text(&self) -> &str {
        match self {
            Msg::Line(t) | Msg::Locate(t) => t,
        }
    }
}

/// The simulator's export of `scenarios/exact.toml` (3 styli, 24 groups, 72 touches).
fn export(dir: &Path) -> (PathBuf, TouchLog) {
    let path = dir.join("export.csv");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/exact.toml");
    tcpcal::commands::simulate::simulate(&scenario, &path, None).expect("simulate");
    let log = read_touch_log(&path).expect("the export reads");
    (path, log)
}

/// The ρ = sphere + ball radius of stylus `main`, metres.
fn rho(log: &TouchLog) -> f64 {
    log.sphere_radius.unwrap() + log.styli[0].ball_radius.unwrap()
}

/// What a generated UR program sends for the export `log` (run `run`): comments, header,
/// a locating stage of 5 touches of `main` around the true centre (the nominal `shift_mm`
/// away along x, refused beyond `max_shift_mm`), then every touch, then `# end`.
fn ur_program(log: &TouchLog, run: &str, nominal_shift_mm: f64, max_shift_mm: f64) -> Vec<Msg> {
    let c = log.truth.sphere_center.unwrap();
    let t = log.truth.tcp[0].1;
    let g0 = &log.groups[0];
    let rotation = log.rotations[g0.start];
    let joints = log.joints.as_ref().unwrap()[g0.start];
    let mut msgs = vec![
        Msg::Line(format!(
            "# tcpcal-program: version=0.1.0 scenario=exact target=urscript run={run}"
        )),
        Msg::Line(format!("# expected_touches={}", 5 + log.len())),
    ];
    let radii: Vec<String> = log
        .styli
        .iter()
        .map(|s| {
            format!(
                "ball_radius_mm.{}={}",
                s.name,
                to_mm(s.ball_radius.unwrap())
            )
        })
        .collect();
    msgs.push(Msg::Line(format!(
        "# sphere_radius_mm={}, {}",
        to_mm(log.sphere_radius.unwrap()),
        radii.join(", ")
    )));
    msgs.push(Msg::Line(
        "seq,stylus,group,kind,x_m,y_m,z_m,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad,j1_rad,j2_rad,j3_rad,j4_rad,j5_rad,j6_rad".into(),
    ));
    // Locating touches: the ball centre on the sphere of radius ρ about c.
    let directions = [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.5, 0.0, 0.866),
        Vec3::new(-0.5, 0.0, 0.866),
        Vec3::new(0.0, 0.5, 0.866),
        Vec3::new(0.0, -0.5, 0.866),
    ];
    for (i, n) in directions.iter().enumerate() {
        let p = c - rotation * t + n.normalize() * rho(log);
        msgs.push(Msg::Line(ur_row(
            i as u64 + 1,
            "main",
            "locate",
            "locate",
            &p,
            &rotation,
            &joints,
        )));
    }
    let nominal = c + Vec3::new(mm(nominal_shift_mm), 0.0, 0.0);
    msgs.push(Msg::Locate(format!(
        "# locate: stylus=main tcp_mm={},{},{} nominal_mm={},{},{} max_shift_mm={max_shift_mm}",
        to_mm(t.x),
        to_mm(t.y),
        to_mm(t.z),
        to_mm(nominal.x),
        to_mm(nominal.y),
        to_mm(nominal.z)
    )));
    let mut seq = 6;
    for g in &log.groups {
        let stylus = &log.styli[g.stylus].name;
        for i in g.start..g.end {
            msgs.push(Msg::Line(ur_row(
                seq,
                stylus,
                &g.label,
                g.kind.name(),
                &log.positions[i],
                &log.rotations[i],
                &log.joints.as_ref().unwrap()[i],
            )));
            seq += 1;
        }
    }
    msgs.push(Msg::Line("# end".into()));
    msgs
}

/// The index of the row with `seq` in `msgs`.
fn index_of_seq(msgs: &[Msg], seq: u64) -> usize {
    msgs.iter()
        .position(|m| m.text().starts_with(&format!("{seq},")))
        .unwrap()
}

/// A running recorder binary: its address and its stdout lines as they come.
struct Recorder {
    child: Child,
    address: String,
    stdout: Receiver<String>,
    stderr: Receiver<String>,
    seen: Vec<String>,
}

fn lines_of(r: impl Read + Send + 'static) -> Receiver<String> {
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

impl Recorder {
    /// Starts `tcpcal record --listen 127.0.0.1:0 --out OUT ARGS…` and reads the address
    /// its first line names.
    fn start(out: &Path, args: &[&str]) -> Recorder {
        let mut child = Command::new(env!("CARGO_BIN_EXE_tcpcal"))
            .args(["record", "--listen", "127.0.0.1:0", "--out"])
            .arg(out)
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("run tcpcal record");
        let stdout = lines_of(child.stdout.take().unwrap());
        let stderr = lines_of(child.stderr.take().unwrap());
        let first = stdout
            .recv_timeout(TIMEOUT)
            .expect("the recorder's first line");
        let address = first
            .strip_prefix("listening on ")
            .and_then(|r| r.split_whitespace().next())
            .unwrap_or_else(|| panic!("first line: {first}"))
            .to_string();
        Recorder {
            child,
            address,
            stdout,
            stderr,
            seen: vec![first],
        }
    }

    /// Waits for a stdout line containing `needle`; returns it.
    fn wait_for(&mut self, needle: &str) -> String {
        let deadline = Instant::now() + TIMEOUT;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            match self.stdout.recv_timeout(left) {
                Ok(line) => {
                    self.seen.push(line.clone());
                    if line.contains(needle) {
                        return line;
                    }
                }
                Err(_) => panic!(
                    "no stdout line with `{needle}`; seen:\n{}",
                    self.seen.join("\n")
                ),
            }
        }
    }

    /// Waits for the process to end; its status, the rest of stdout and all stderr.
    fn finish(mut self) -> (std::process::ExitStatus, String, String) {
        let deadline = Instant::now() + TIMEOUT;
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(Instant::now() < deadline, "the recorder did not end");
            std::thread::sleep(Duration::from_millis(10));
        };
        let mut out = self.seen.join("\n");
        while let Ok(l) = self.stdout.recv_timeout(Duration::from_secs(10)) {
            out.push('\n');
            out.push_str(&l);
        }
        let mut err = String::new();
        while let Ok(l) = self.stderr.recv_timeout(Duration::from_secs(10)) {
            err.push_str(&l);
            err.push('\n');
        }
        (status, out, err)
    }

    /// Kills the process (SIGKILL: no chance to write anything more).
    fn kill(mut self) -> Vec<String> {
        self.child.kill().unwrap();
        self.child.wait().unwrap();
        let mut seen = self.seen;
        while let Ok(l) = self.stdout.recv_timeout(Duration::from_secs(10)) {
            seen.push(l);
        }
        seen
    }
}

/// A program's connection to the recorder.
struct Client {
    stream: TcpStream,
    reader: BufReader<TcpStream>,
}

impl Client {
    fn connect(address: &str) -> Client {
        let stream = TcpStream::connect(address).expect("connect to the recorder");
        stream.set_read_timeout(Some(TIMEOUT)).unwrap();
        let reader = BufReader::new(stream.try_clone().unwrap());
        Client { stream, reader }
    }

    /// Sends `msgs`; returns the replies to the locate requests.
    fn play(&mut self, msgs: &[Msg]) -> Vec<String> {
        let mut replies = Vec::new();
        for m in msgs {
            self.stream
                .write_all(format!("{}\r\n", m.text()).as_bytes())
                .unwrap();
            if let Msg::Locate(_) = m {
                let mut reply = String::new();
                self.reader.read_line(&mut reply).expect("a locate reply");
                replies.push(reply.trim().to_string());
            }
        }
        self.stream.flush().unwrap();
        replies
    }
}

/// The recorded log equals the export: the same styli, groups (labels, kinds, sizes,
/// order) and poses to the transmitted precision; and it calibrates to the same TCPs.
fn assert_same_as_export(recorded: &Path, export: &TouchLog) {
    let log = read_touch_log(recorded).expect("the recorded log reads");
    assert_eq!(log.len(), export.len());
    let names = |l: &TouchLog| l.styli.iter().map(|s| s.name.clone()).collect::<Vec<_>>();
    assert_eq!(names(&log), names(export));
    for (a, b) in log.groups.iter().zip(&export.groups) {
        assert_eq!(
            (a.stylus, &a.label, a.kind, a.start, a.end),
            (b.stylus, &b.label, b.kind, b.start, b.end)
        );
    }
    for i in 0..log.len() {
        let dp = to_mm((log.positions[i] - export.positions[i]).norm());
        assert!(dp < 1e-9, "touch {i}: position differs by {dp} mm");
        let dr = (log.rotations[i] - export.rotations[i]).norm();
        assert!(dr < 1e-11, "touch {i}: rotation differs by {dr}");
        let (qa, qb) = (
            log.joints.as_ref().unwrap()[i],
            export.joints.as_ref().unwrap()[i],
        );
        for (x, y) in qa.iter().zip(&qb) {
            assert!((x - y).abs() < 1e-11, "touch {i}: joints differ");
        }
    }
    for (s, r) in log.styli.iter().zip(&export.styli) {
        assert_eq!(s.ball_radius, r.ball_radius);
    }
    assert_eq!(log.sphere_radius, export.sphere_radius);
    let options = CalibrationOptions::default();
    let a = calibrate(&log, &options).expect("the recorded log calibrates");
    let b = calibrate(export, &options).expect("the export calibrates");
    for (x, y) in a.styli.iter().zip(&b.styli) {
        let d = to_mm((x.tcp - y.tcp).norm());
        assert!(d < 1e-6, "stylus `{}`: TCPs differ by {d} mm", x.name);
    }
}

/// The located centre in a reply `(X,Y,Z)` (metres).
fn reply_center(reply: &str) -> Vec3 {
    let v: Vec<f64> = reply
        .trim_matches(['(', ')'])
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    Vec3::new(v[0], v[1], v[2])
}

#[test]
fn recorded_log_equals_the_simulators_export_through_drops_reconnects_and_bad_rows() {
    let dir = temp_dir("record-export");
    let (_, log) = export(&dir);
    let mut msgs = ur_program(&log, "r1", 2.0, 5.0);
    // A malformed row (a position that is no number) and a row contradicting a recorded
    // seq, in the middle of the run; neither is written.
    let at = index_of_seq(&msgs, 30);
    let malformed =
        "9999,main,1,sphere,0.2431497x,0.907863152533,0.688868016703,3.14159,0,0,1,2,3,4,5,6";
    msgs.insert(at, Msg::Line(malformed.into()));
    let contradicting = ur_row(
        6,
        "main",
        "1",
        "sphere",
        &Vec3::new(0.1, 0.2, 0.3),
        &log.rotations[0],
        &[0.0; 6],
    );
    msgs.insert(at + 1, Msg::Line(contradicting.clone()));
    let out = dir.join("recorded.csv");
    let mut rec = Recorder::start(&out, &["--calibrate", "--method", "joint"]);
    // Connection 1: up to seq 40, then half a line, then dropped.
    let first_part = index_of_seq(&msgs, 40);
    let mut c1 = Client::connect(&rec.address);
    let replies = c1.play(&msgs[..first_part]);
    assert_eq!(replies.len(), 1);
    let center = reply_center(&replies[0]);
    let truth = log.truth.sphere_center.unwrap();
    assert!(
        to_mm((center - truth).norm()) < 1e-6,
        "located {center:?}, true {truth:?}"
    );
    c1.stream.write_all(b"40,main,").unwrap();
    rec.wait_for("recorded touch 39 of 77");
    drop(c1);
    rec.wait_for("closed");
    // Another run is refused while this one has not ended; the recorder keeps waiting.
    let mut other = Client::connect(&rec.address);
    other.play(&ur_program(&log, "r2", 2.0, 5.0)[..1]);
    let mut rest = Vec::new();
    let n = other.reader.read_to_end(&mut rest).unwrap_or(0);
    assert_eq!(n, 0, "the other run's connection is closed without a reply");
    rec.wait_for("closed");
    // Connection 2: everything again from the start, then the rest and `# end`.
    let mut c2 = Client::connect(&rec.address);
    let again = c2.play(&msgs);
    assert_eq!(again, replies, "a repeated locate gets the same centre");
    let (status, stdout, stderr) = rec.finish();
    assert!(status.success(), "status {status:?}\n{stdout}\n{stderr}");
    assert!(
        stderr.contains(malformed) && stderr.contains("x_m"),
        "{stderr}"
    );
    assert!(stderr.contains("seq 6 is already recorded"), "{stderr}");
    assert!(stderr.contains("run `r2`"), "{stderr}");
    assert!(stderr.contains("in the middle of a line"), "{stderr}");
    assert!(
        stdout.contains("77 touches recorded of 77 expected"),
        "{stdout}"
    );
    assert!(
        stdout.contains("stylus `main`") && stdout.contains("TCP (mm)"),
        "{stdout}"
    );
    let recorded = std::fs::read_to_string(&out).unwrap();
    assert_eq!(recorded.lines().filter(|l| l.starts_with("6,")).count(), 1);
    assert!(recorded.ends_with("# end\n"));
    assert_same_as_export(&out, &log);
    // An ended log is never overwritten without --force.
    let again = crate::util::tcpcal(&[
        "record",
        "--listen",
        "127.0.0.1:0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, err) = text(&again);
    assert_eq!(again.status.code(), Some(2), "{err}");
    assert!(
        err.contains("has ended") && err.contains("--force"),
        "{err}"
    );
}

#[test]
fn a_killed_recorder_loses_no_flushed_row_and_a_restart_continues_the_log() {
    let dir = temp_dir("record-kill");
    let (_, log) = export(&dir);
    let msgs = ur_program(&log, "k1", 0.0, 5.0);
    let out = dir.join("recorded.csv");
    let mut rec = Recorder::start(&out, &[]);
    let mut client = Client::connect(&rec.address);
    // Everything up to seq 60 at once; the recorder is killed while it works.
    client.play(&msgs[..index_of_seq(&msgs, 60)]);
    rec.wait_for("recorded touch 30 of");
    let seen = rec.kill();
    drop(client);
    let flushed: Vec<u64> = seen
        .iter()
        .filter_map(|l| l.split("seq ").nth(1))
        .filter_map(|r| r.split_whitespace().next()?.parse().ok())
        .collect();
    assert!(flushed.len() >= 30, "{seen:?}");
    let stored = std::fs::read_to_string(&out).unwrap();
    for seq in &flushed {
        let sent = msgs[index_of_seq(&msgs, *seq)].text();
        assert!(
            stored.lines().any(|l| l == sent),
            "seq {seq} was reported recorded but is not in the log"
        );
    }
    // A new recorder on the same log continues it; the program resends everything.
    let mut rec = Recorder::start(&out, &[]);
    rec.wait_for("continuing");
    let mut client = Client::connect(&rec.address);
    client.play(&msgs);
    let (status, stdout, stderr) = rec.finish();
    assert!(status.success(), "{stdout}\n{stderr}");
    assert_same_as_export(&out, &log);
    let recorded = std::fs::read_to_string(&out).unwrap();
    for seq in 1..=77 {
        let n = recorded
            .lines()
            .filter(|l| l.starts_with(&format!("{seq},")))
            .count();
        assert_eq!(n, 1, "seq {seq} written {n} times");
    }
}

#[test]
fn a_locate_beyond_max_shift_is_refused_and_a_wrong_part_touch_is_flagged_at_once() {
    let dir = temp_dir("record-locate");
    let (_, log) = export(&dir);
    // The nominal 8 mm from the true centre, 5 mm allowed: refused with (0).
    let mut msgs = ur_program(&log, "w1", 8.0, 5.0);
    // Seq 10 (the 5th touch of main's first group) moved 3 mm off the sphere.
    let i = index_of_seq(&msgs, 10);
    let touch = 4;
    let flange_center =
        log.truth.sphere_center.unwrap() - log.rotations[touch] * log.truth.tcp[0].1;
    let p = log.positions[touch] + (log.positions[touch] - flange_center).normalize() * mm(3.0);
    msgs[i] = Msg::Line(ur_row(
        10,
        "main",
        "1",
        "sphere",
        &p,
        &log.rotations[touch],
        &log.joints.as_ref().unwrap()[touch],
    ));
    let out = dir.join("recorded.csv");
    let rec = Recorder::start(&out, &["--quiet"]);
    let mut client = Client::connect(&rec.address);
    let replies = client.play(&msgs);
    assert_eq!(replies, ["(0)"]);
    let (status, stdout, stderr) = rec.finish();
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("locate refused") && stderr.contains("max_shift_mm=5"),
        "{stderr}"
    );
    assert!(
        stderr.contains("seq 10 (stylus `main`, group `1`) is 3.000 mm")
            && stderr.contains("wrong part"),
        "{stderr}"
    );
    assert!(!stdout.contains("recorded touch"), "--quiet: {stdout}");
}

#[test]
fn an_unfinished_log_of_another_kind_is_not_overwritten_without_force() {
    let dir = temp_dir("record-force");
    let out = dir.join("mine.csv");
    std::fs::write(&out, "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n").unwrap();
    let o = crate::util::tcpcal(&[
        "record",
        "--listen",
        "127.0.0.1:0",
        "--out",
        out.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not the unfinished log"), "{err}");
    let o = crate::util::tcpcal(&[
        "record",
        "--listen",
        "robot:30002",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--listen"));
    // --force starts a new log there.
    let rec = Recorder::start(&out, &["--force", "--quiet"]);
    let mut client = Client::connect(&rec.address);
    client.play(&[
        Msg::Line("# tcpcal-program: version=0.1.0 scenario=x target=urscript run=f1".into()),
        Msg::Line("# end".into()),
    ]);
    let (status, _, _) = rec.finish();
    assert!(status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text,
        "# tcpcal-program: version=0.1.0 scenario=x target=urscript run=f1\n# end\n"
    );
}

#[test]
fn a_bad_radii_line_and_a_header_the_reader_refuses_are_reported_and_not_written() {
    let dir = temp_dir("record-header");
    let out = dir.join("recorded.csv");
    let mut rec = Recorder::start(&out, &[]);
    let run = "# tcpcal-program: version=0.1.0 scenario=x target=urscript run=h1";
    let mut client = Client::connect(&rec.address);
    client.play(&[
        Msg::Line(run.into()),
        Msg::Line("# sphere_radius=12.5".into()),
        Msg::Line(
            "seq,stylus,group,kind,x_m,y_m,z_m,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad,speed".into(),
        ),
        Msg::Line("1,main,1,sphere,0.1,0.2,0.3,0,0,0,7".into()),
    ]);
    let mut rest = Vec::new();
    let n = client.reader.read_to_end(&mut rest).unwrap_or(0);
    assert_eq!(n, 0, "the connection is closed");
    rec.wait_for("closed");
    // The program with a correct header: recorded.
    let mut client = Client::connect(&rec.address);
    client.play(&[
        Msg::Line(run.into()),
        Msg::Line(
            "seq,stylus,group,kind,x_m,y_m,z_m,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad".into(),
        ),
        Msg::Line("1,main,1,sphere,0.1,0.2,0.3,0,0,0".into()),
    ]);
    rec.wait_for("recorded touch 1");
    drop(client);
    rec.wait_for("closed");
    // A reconnect whose header names other columns is refused.
    let mut client = Client::connect(&rec.address);
    client.play(&[
        Msg::Line(run.into()),
        Msg::Line("seq,stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg".into()),
    ]);
    let n = client.reader.read_to_end(&mut rest).unwrap_or(0);
    assert_eq!(n, 0);
    rec.wait_for("closed");
    let mut client = Client::connect(&rec.address);
    client.play(&[Msg::Line(run.into()), Msg::Line("# end".into())]);
    let (status, stdout, stderr) = rec.finish();
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("`# sphere_radius=12.5` not written"),
        "{stderr}"
    );
    assert!(
        stderr.contains("column `speed`") && stderr.contains("unknown column"),
        "{stderr}"
    );
    assert!(stderr.contains("differs from the log's"), "{stderr}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text,
        format!(
            "{run}\nseq,stylus,group,kind,x_m,y_m,z_m,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad\n1,main,1,sphere,0.1,0.2,0.3,0,0,0\n# end\n"
        )
    );
}

#[test]
fn a_header_needs_the_recorders_columns_and_rows_compare_by_value() {
    use tcpcal::recorder::header::{Header, same_row};
    let h =
        Header::parse("SEQ; stylus; group; kind; x_mm; y_mm; z_mm; a_deg; b_deg; c_deg").unwrap();
    assert_eq!((h.delimiter, h.seq, h.kind), (';', 0, 3));
    assert_eq!(h.unit, tcpcal::touchlog::PositionUnit::Millimetre);
    assert!(same_row(
        &h,
        "1;main;1;sphere;0.10;2;3;0;0;0",
        "1; main;1;sphere;0.1;2.0;3;0;0;-0"
    ));
    assert!(!same_row(
        &h,
        "1;main;1;sphere;0.1;2;3;0;0;0",
        "1;main;1;sphere;0.1000001;2;3;0;0;0"
    ));
    assert!(!same_row(
        &h,
        "1;main;1;sphere;0.1;2;3;0;0;0",
        "1;main;2;sphere;0.1;2;3;0;0;0"
    ));
    let e = Header::parse("stylus,group,kind,x_m,y_m,z_m,qw,qx,qy,qz").unwrap_err();
    assert!(e.contains("no `seq` column"), "{e}");
    let e = Header::parse("seq,stylus,group,kind,x,y,z").unwrap_err();
    assert!(e.contains("no position columns"), "{e}");
}

#[test]
fn a_line_without_end_is_not_buffered_without_bound() {
    let dir = temp_dir("record-long-line");
    let out = dir.join("recorded.csv");
    let rec = Recorder::start(&out, &["--quiet"]);
    let run = "# tcpcal-program: version=0.1.0 scenario=x target=urscript run=l1";
    let mut client = Client::connect(&rec.address);
    client.play(&[Msg::Line(run.into())]);
    // 70 kB without a line ending, then silence: the recorder closes the connection.
    let _ = client.stream.write_all(&vec![b'x'; 70 * 1024]);
    let mut rest = Vec::new();
    let n = client.reader.read_to_end(&mut rest).unwrap_or(0);
    assert_eq!(n, 0);
    let mut client = Client::connect(&rec.address);
    client.play(&[Msg::Line(run.into()), Msg::Line("# end".into())]);
    let (status, stdout, stderr) = rec.finish();
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(stderr.contains("longer than 65536 bytes"), "{stderr}");
}

#[test]
fn a_last_line_cut_by_a_crash_is_removed_and_sent_again() {
    let dir = temp_dir("record-cut");
    let out = dir.join("recorded.csv");
    let run = "# tcpcal-program: version=0.1.0 scenario=x target=urscript run=c1";
    let header = "seq,stylus,group,kind,x_m,y_m,z_m,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad";
    let rows = [
        "1,main,1,sphere,0.1,0.2,0.3,0,0,0",
        "2,main,1,sphere,0.1,0.2,0.31,0,0,0",
    ];
    std::fs::write(&out, format!("{run}\n{header}\n{}\n2,main,1,sph", rows[0])).unwrap();
    let mut rec = Recorder::start(&out, &[]);
    rec.wait_for("continuing");
    let mut client = Client::connect(&rec.address);
    let mut msgs = vec![Msg::Line(run.into()), Msg::Line(header.into())];
    msgs.extend(rows.iter().map(|r| Msg::Line(r.to_string())));
    msgs.push(Msg::Line("# end".into()));
    client.play(&msgs);
    let (status, stdout, stderr) = rec.finish();
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("`2,main,1,sph` has no line ending"),
        "{stderr}"
    );
    assert!(stdout.contains("recorded touch 2"), "{stdout}");
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        format!("{run}\n{header}\n{}\n{}\n# end\n", rows[0], rows[1])
    );
}

/// `tools/play_log.py` (the player a user tests a recorder setup with) plays the
/// simulator's export through a dropped connection and a full resend; the recorded log
/// equals the export and `--calibrate` runs on it. Skipped (with a note) when `python3`
/// is not installed.
#[test]
fn the_python_player_records_the_export_through_a_drop() {
    let python = Command::new("python3").arg("--version").output();
    if !python.map(|o| o.status.success()).unwrap_or(false) {
        eprintln!("python3 not found: tools/play_log.py not tested");
        return;
    }
    let dir = temp_dir("record-play-log");
    let (path, log) = export(&dir);
    let out = dir.join("recorded.csv");
    let mut recorder = Recorder::start(&out, &["--calibrate", "--tcp-format", "ur"]);
    let player = Command::new("python3")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/play_log.py"))
        .arg(&path)
        .args(["--to", &recorder.address, "--drop-after", "30"])
        .output()
        .expect("run tools/play_log.py");
    let (_, player_err) = text(&player);
    assert!(player.status.success(), "play_log.py failed: {player_err}");
    assert!(player_err.contains("dropped the connection after 30 rows"));
    recorder.wait_for("72 touches recorded of 72 expected, 30 resent rows");
    let (status, stdout, stderr) = recorder.finish();
    assert!(status.success(), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("main   p[-0.00187, -0.000023, 0.389313, 0, 0, 0]"),
        "{stdout}"
    );
    assert_same_as_export(&out, &log);
}
