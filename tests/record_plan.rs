//! `tcpcal record --plan` and `tcpcal program --plan` (issue 14, adaptive probing live):
//! a test client plays the simulator's adaptive calibration over the socket as a planned
//! UR program would (rows, and after each row of a planned group a `# next:` request),
//! the recorder answers each next move with the simulator's planner from the recorded
//! rows (the direction of the simulator's next touch, `(0)` after its last), the log
//! equals the adaptive export and calibrates to the same TCP, a reconnect gets the same
//! answers, a target beyond the bound is refused, and the generated URScript asks for
//! every planned group's moves.
//!
//! Bound: rows carry 12 decimals (metres, radians), so the planner's inputs differ from
//! the simulator's by ≤ 5e-13 m; its answered direction then differs from the
//! simulator's by far less than the 1e-6 asserted.

use crate::util::{tcpcal, temp_dir, text};
use std::io::{BufRead, BufReader, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;
use tcpcal::calibration::{CalibrationOptions, calibrate};
use tcpcal::math::{Mat3, Vec3, mm, to_mm};
use tcpcal::recorder::next_answer::{NextAnswer, PlanContext};
use tcpcal::recorder::{RecordOptions, RecordSummary, record};
use tcpcal::scenario::Scenario;
use tcpcal::touchlog::{TouchKind, TouchLog, read_touch_log};

/// An adaptive scenario with probe noise: groups stop between 5 and 9 touches.
const ADAPTIVE: &str = "name = \"plan\"\n[tool]\nstyli = [\"main\", \"upper\"]\n[probe]\nrepeatability_2sigma_um = 1.0\n[adaptive_probing]\ntarget_std_mm = 0.0004\nmin_touches = 5\nmax_touches = 9\n";

const HEADER: &str = "seq,stylus,group,kind,x_m,y_m,z_m,rotvec_x_rad,rotvec_y_rad,rotvec_z_rad,j1_rad,j2_rad,j3_rad,j4_rad,j5_rad,j6_rad";

/// The scenario file and the simulator's adaptive export of it.
fn setup(dir: &Path) -> (PathBuf, TouchLog) {
    let scenario = dir.join("plan.toml");
    std::fs::write(&scenario, ADAPTIVE).unwrap();
    let export = dir.join("export.csv");
    tcpcal::commands::simulate::simulate(&scenario, &export, None).expect("simulate");
    (scenario, read_touch_log(&export).expect("the export reads"))
}

fn context(scenario: &Path, max_aim: f64) -> PlanContext {
    let s = Scenario::from_toml_str(&std::fs::read_to_string(scenario).unwrap(), scenario)
        .unwrap_or_else(|e| panic!("{e}"));
    PlanContext::new(&s, max_aim).unwrap_or_else(|e| panic!("{e}"))
}

/// The program's messages: `(line, whether it waits for a reply)`.
fn planned_program(log: &TouchLog) -> Vec<(String, bool)> {
    let mut msgs = vec![
        (
            "# tcpcal-program: version=0.1.0 scenario=plan target=urscript run=planrun".to_string(),
            false,
        ),
        (format!("# expected_touches={}", log.len()), false),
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
    msgs.push((
        format!(
            "# sphere_radius_mm={}, {}",
            to_mm(log.sphere_radius.unwrap()),
            radii.join(", ")
        ),
        false,
    ));
    msgs.push((HEADER.to_string(), false));
    let joints = log.joints.as_ref().expect("the export has joints");
    for g in &log.groups {
        let stylus = &log.styli[g.stylus].name;
        for (i, q) in joints.iter().enumerate().take(g.end).skip(g.start) {
            let row = crate::util::ur_row(
                i as u64 + 1,
                stylus,
                &g.label,
                g.kind.name(),
                &log.positions[i],
                &log.rotations[i],
                q,
            );
            msgs.push((row, false));
            if g.kind == TouchKind::Sphere {
                msgs.push((format!("# next: stylus={stylus} group={}", g.label), true));
            }
        }
    }
    msgs.push(("# end".into(), false));
    msgs
}

/// A recorder in a thread on a free loopback port.
fn start(
    out: &Path,
    plan: PlanContext,
) -> (
    String,
    std::thread::JoinHandle<tcpcal::error::Result<RecordSummary>>,
) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap().to_string();
    let options = RecordOptions {
        out: out.to_path_buf(),
        force: false,
        quiet: true,
        progress_to_stderr: true,
        plan: Some(Arc::new(plan)),
    };
    let handle = std::thread::spawn(move || record(&listener, &options, || {}));
    (address, handle)
}

struct Client {
    stream: TcpStream,
    reader: BufReader<TcpStream>,
}

impl Client {
    fn connect(address: &str) -> Client {
        let stream = TcpStream::connect(address).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(60)))
            .unwrap();
        let reader = BufReader::new(stream.try_clone().unwrap());
        Client { stream, reader }
    }

    /// Sends `line`; its reply when `wait`.
    fn send(&mut self, line: &str, wait: bool) -> Option<String> {
        self.stream
            .write_all(format!("{line}\n").as_bytes())
            .unwrap();
        wait.then(|| {
            let mut reply = String::new();
            self.reader.read_line(&mut reply).expect("a reply");
            reply.trim().to_string()
        })
    }
}

fn numbers(reply: &str) -> Vec<f64> {
    reply
        .trim_matches(['(', ')'])
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect()
}

/// The recorded log equals the export and calibrates to the same TCPs.
fn assert_same_as_export(recorded: &Path, export: &TouchLog) {
    let log = read_touch_log(recorded).expect("the recorded log reads");
    assert_eq!(log.len(), export.len());
    for (a, b) in log.groups.iter().zip(&export.groups) {
        assert_eq!(
            (a.stylus, &a.label, a.start, a.end),
            (b.stylus, &b.label, b.start, b.end)
        );
    }
    for i in 0..log.len() {
        let dp = to_mm((log.positions[i] - export.positions[i]).norm());
        assert!(dp < 1e-9, "touch {i}: position differs by {dp} mm");
    }
    let options = CalibrationOptions::default();
    let a = calibrate(&log, &options).expect("the recorded log calibrates");
    let b = calibrate(export, &options).expect("the export calibrates");
    for (x, y) in a.styli.iter().zip(&b.styli) {
        let d = to_mm((x.tcp - y.tcp).norm());
        assert!(d < 1e-6, "stylus `{}`: TCPs differ by {d} mm", x.name);
    }
}

#[test]
fn the_recorder_plans_the_adaptive_simulation_and_a_reconnect_gets_the_same_answers() {
    let dir = temp_dir("record-plan");
    let (scenario, export) = setup(&dir);
    let sphere_groups: Vec<_> = export
        .groups
        .iter()
        .filter(|g| g.kind == TouchKind::Sphere)
        .collect();
    let sizes: Vec<usize> = sphere_groups.iter().map(|g| g.end - g.start).collect();
    assert!(
        sizes.iter().any(|&n| n > 5) && sizes.iter().all(|&n| (5..=9).contains(&n)),
        "the adaptive simulation varies its groups: {sizes:?}"
    );
    let out = dir.join("recorded.csv");
    let (address, recorder) = start(&out, context(&scenario, mm(2.0)));
    let msgs = planned_program(&export);
    let approach = export.approach.as_ref().expect("the export has approaches");
    // The message after which the connection drops: the 3rd request of group 2.
    let second = sphere_groups[1].label.clone();
    let drop_at = msgs
        .iter()
        .enumerate()
        .filter(|(_, (m, _))| m.starts_with("# next:") && m.ends_with(&format!("group={}", second)))
        .nth(2)
        .map(|(i, _)| i)
        .unwrap();
    let mut client = Client::connect(&address);
    let mut answers = Vec::new();
    let mut row = 0;
    for (i, (line, wait)) in msgs.iter().enumerate() {
        let Some(reply) = client.send(line, *wait) else {
            if !line.starts_with('#') && line != HEADER {
                row += 1;
            }
            continue;
        };
        // `row` rows sent: the answer is the export's next touch, or (0) after the last.
        let g = sphere_groups
            .iter()
            .find(|g| g.start < row && row <= g.end)
            .unwrap();
        if row == g.end {
            assert_eq!(reply, "(0)", "after the last touch of group {}", g.label);
        } else {
            let v = numbers(&reply);
            assert_eq!(v.len(), 10, "a move: {reply}");
            let d = Vec3::new(v[6], v[7], v[8]);
            let e = (d - approach[row]).norm();
            assert!(e < 1e-6, "touch {row}: direction differs by {e}: {reply}");
            let rotation = tcpcal::math::rotvec_to_matrix(&Vec3::new(v[3], v[4], v[5]));
            let dr = (rotation - export.rotations[g.start]).abs().max();
            assert!(dr < 1e-3, "the group's orientation: {dr}");
            // The simulated touch was made along the answered move: its flange position
            // lies on the line from the answered start, within the search distance
            // (off it by the probe's pretravel and noise only, microns).
            let start = Vec3::new(v[0], v[1], v[2]);
            let along = (export.positions[row] - start).dot(&d);
            let off = to_mm((export.positions[row] - start - d * along).norm());
            assert!(
                (0.0..=v[9]).contains(&along) && off < 0.05,
                "touch {row}: {along} m along the answered move, {off} mm off it"
            );
        }
        answers.push(reply.clone());
        if i == drop_at {
            // Drop, reconnect, resend everything so far: the same answer.
            drop(client);
            client = Client::connect(&address);
            let again: Vec<String> = msgs[..=i]
                .iter()
                .filter_map(|(line, wait)| client.send(line, *wait))
                .collect();
            assert_eq!(again, answers, "a reconnect's answers");
        }
    }
    drop(client);
    let summary = recorder.join().unwrap().expect("the recording ends");
    assert_eq!(summary.recorded, export.len());
    assert_eq!(summary.connections, 2);
    assert!(summary.duplicates > 0);
    assert_eq!(
        answers.iter().filter(|a| *a == "(0)").count(),
        sphere_groups.len()
    );
    assert_same_as_export(&out, &export);
}

#[test]
fn a_planner_target_beyond_the_bound_is_refused() {
    let dir = temp_dir("record-plan-bound");
    let (scenario, export) = setup(&dir);
    let g = export
        .groups
        .iter()
        .find(|g| g.kind == TouchKind::Sphere)
        .unwrap();
    let stylus = &export.styli[g.stylus].name;
    let rows: Vec<(Vec3, Mat3)> = (g.start..g.end - 1)
        .map(|i| (export.positions[i], export.rotations[i]))
        .collect();
    // Within the bound: a move (the 5th touch is aimed from the fit of the first four).
    let loose = context(&scenario, mm(2.0));
    assert!(matches!(
        loose.answer(stylus, &g.label, &rows[..4], None),
        NextAnswer::Move { .. }
    ));
    // The aimed contact departs from the nominal sphere by the fit's error (> 1e-9 mm).
    let tight = context(&scenario, mm(1e-9));
    match tight.answer(stylus, &g.label, &rows[..4], None) {
        NextAnswer::Refused(why) => {
            assert!(why.contains("from the planned sphere"), "{why}");
            assert_eq!(
                NextAnswer::Refused(why).reply(tcpcal::program::units::Target::UrScript),
                "(-1)"
            );
        }
        other => panic!("not refused: {other:?}"),
    }
    // Unaimed touches (fewer than four rows) are the fixed pattern's: within any bound.
    assert!(matches!(
        tight.answer(stylus, &g.label, &rows[..2], None),
        NextAnswer::Move { .. }
    ));
    // A located centre far off moves the aim's reference, not the fitted sphere: refused.
    let far = export.truth.sphere_center.unwrap() + Vec3::new(mm(5.0), 0.0, 0.0);
    assert!(matches!(
        loose.answer(stylus, &g.label, &rows[..4], Some(far)),
        NextAnswer::Refused(_)
    ));
    // Not a planned group, not a stylus: refused.
    assert!(matches!(
        loose.answer(stylus, "locate", &rows, None),
        NextAnswer::Refused(_)
    ));
    assert!(matches!(
        loose.answer("nope", "1", &rows, None),
        NextAnswer::Refused(_)
    ));
}

#[test]
fn plan_needs_an_adaptive_scenario_and_program_plan_is_ur_only() {
    let dir = temp_dir("record-plan-cli");
    let fixed = dir.join("fixed.toml");
    std::fs::write(&fixed, "name = \"fixed\"\n").unwrap();
    let out = dir.join("log.csv");
    let o = tcpcal(&[
        "record",
        "--listen",
        "127.0.0.1:0",
        "--out",
        out.to_str().unwrap(),
        "--plan",
        fixed.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("adaptive_probing"), "{err}");
    let adaptive = dir.join("plan.toml");
    std::fs::write(&adaptive, ADAPTIVE).unwrap();
    for target in ["krl", "rapid"] {
        let o = tcpcal(&[
            "program",
            adaptive.to_str().unwrap(),
            "--target",
            target,
            "--transport",
            "socket",
            "--plan",
            "--out",
            dir.join("p.txt").to_str().unwrap(),
        ]);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("UR-only"), "{err}");
    }
    let o = tcpcal(&[
        "program",
        fixed.to_str().unwrap(),
        "--target",
        "urscript",
        "--plan",
        "--out",
        dir.join("p.script").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o).1);
}

#[test]
fn the_planned_urscript_asks_for_every_planned_groups_moves() {
    let dir = temp_dir("record-plan-urscript");
    let scenario = dir.join("plan.toml");
    std::fs::write(&scenario, ADAPTIVE).unwrap();
    let s = Scenario::from_toml_str(ADAPTIVE, &scenario).unwrap();
    let groups = s.procedure.orientations.len();
    let script = dir.join("plan.script");
    let o = tcpcal(&[
        "program",
        scenario.to_str().unwrap(),
        "--target",
        "urscript",
        "--plan",
        "--locate",
        "--out",
        script.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o).1);
    let program = std::fs::read_to_string(&script).unwrap();
    for stylus in ["main", "upper"] {
        for g in 1..=groups {
            let line = format!("\"# next: stylus={stylus} group={g}\"");
            assert_eq!(program.matches(&line).count(), 1, "{line}");
        }
    }
    let calls = program
        .lines()
        .filter(|l| l.trim_start().starts_with("tcpcal_planned_group("))
        .count();
    assert_eq!(calls, 2 * groups, "one planned call per group");
    assert!(program.contains("socket_read_ascii_float(10"));
    assert!(program.contains(&format!(
        "# expected_touches={}",
        2 * groups * 9 + 2 * s.procedure.touches_per_group
    )));
    // Without --plan: no `# next:` exchange.
    let o = tcpcal(&[
        "program",
        scenario.to_str().unwrap(),
        "--target",
        "urscript",
        "--out",
        script.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(
        !std::fs::read_to_string(&script)
            .unwrap()
            .contains("# next:")
    );
}

#[test]
fn the_record_binary_with_plan_answers_a_whole_planned_run() {
    let dir = temp_dir("record-plan-binary");
    let (scenario, export) = setup(&dir);
    let out = dir.join("recorded.csv");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tcpcal"))
        .args(["record", "--listen", "127.0.0.1:0", "--quiet", "--out"])
        .arg(&out)
        .arg("--plan")
        .arg(&scenario)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    let mut first = String::new();
    stdout.read_line(&mut first).unwrap();
    let address = first
        .strip_prefix("listening on ")
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("first line: {first}"))
        .to_string();
    let mut client = Client::connect(&address);
    let mut done = 0;
    for (line, wait) in planned_program(&export) {
        if client.send(&line, wait).as_deref() == Some("(0)") {
            done += 1;
        }
    }
    drop(client);
    let status = child.wait().unwrap();
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut stdout, &mut rest).unwrap();
    assert!(status.success(), "{rest}");
    assert!(
        rest.contains(&format!("{} touches recorded", export.len())),
        "{rest}"
    );
    let spheres = export
        .groups
        .iter()
        .filter(|g| g.kind == TouchKind::Sphere)
        .count();
    assert_eq!(done, spheres, "one (0) per planned group");
    assert_same_as_export(&out, &export);
}

#[test]
fn a_run_of_another_scenario_is_refused_its_next_moves() {
    let dir = temp_dir("record-plan-other");
    let (scenario, export) = setup(&dir);
    let out = dir.join("recorded.csv");
    let (address, recorder) = start(&out, context(&scenario, mm(2.0)));
    let mut client = Client::connect(&address);
    let msgs = planned_program(&export);
    let other = msgs[0].0.replace("scenario=plan", "scenario=other");
    client.send(&other, false);
    let mut replies = Vec::new();
    for (line, wait) in &msgs[1..] {
        if let Some(r) = client.send(line, *wait) {
            replies.push(r);
        }
    }
    drop(client);
    let summary = recorder.join().unwrap().expect("the recording ends");
    assert_eq!(
        summary.recorded,
        export.len(),
        "the rows are still recorded"
    );
    assert!(
        !replies.is_empty() && replies.iter().all(|r| r == "(-1)"),
        "{replies:?}"
    );
}

/// A `# next:` request before the connection's header (its rows are not known yet) is
/// answered `(-1)`, so the program stops instead of waiting, and is not written to the
/// log; the run then records as usual.
#[test]
fn a_next_request_before_the_header_is_refused_and_not_recorded() {
    let dir = temp_dir("record-plan-early-next");
    let (scenario, export) = setup(&dir);
    let out = dir.join("recorded.csv");
    let (address, recorder) = start(&out, context(&scenario, mm(2.0)));
    let mut client = Client::connect(&address);
    let msgs = planned_program(&export);
    let (request, _) = msgs
        .iter()
        .find(|(line, wait)| *wait && line.starts_with("# next:"))
        .expect("a next request");
    client.send(&msgs[0].0, false);
    assert_eq!(client.send(request, true).as_deref(), Some("(-1)"));
    for (line, wait) in &msgs[1..] {
        client.send(line, *wait);
    }
    drop(client);
    let summary = recorder.join().unwrap().expect("the recording ends");
    assert_eq!(summary.recorded, export.len());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(!text.contains("# next:"), "{text}");
}
