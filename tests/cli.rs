//! The command line: the example works; bad input exits 2 with a message naming the line
//! or column, never a panic.

use crate::util::{data, tcpcal, temp_dir, text};
use proptest::prelude::*;
use std::path::Path;

fn calibrate_text(name: &str, content: &str, extra: &[&str]) -> (i32, String) {
    let dir = temp_dir(name);
    let path = dir.join("touches.csv");
    std::fs::write(&path, content).unwrap();
    let mut args = vec!["calibrate", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = tcpcal(&args);
    let (_, err) = text(&out);
    (out.status.code().unwrap_or(-1), err)
}

const HEADER: &str = "stylus,group,kind,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\n";

fn expect_bad(name: &str, content: &str, needles: &[&str]) {
    let (code, err) = calibrate_text(name, content, &[]);
    assert_eq!(code, 2, "{name}: exit {code}, stderr {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: `{n}` not in: {err}");
    }
}

fn paper_rows() -> String {
    std::fs::read_to_string(data("paper-table1-exact.csv")).unwrap()
}

#[test]
fn bad_touch_logs_exit_2_naming_line_or_column() {
    expect_bad("empty", "", &["touches.csv:1", "empty file"]);
    expect_bad("header-only", HEADER, &["touches.csv:1", "no data rows"]);
    expect_bad(
        "missing-column",
        "stylus,group,kind,x_mm,y_mm,a_deg,b_deg,c_deg\nmain,1,sphere,1,2,0,0,0\n",
        &["column `z_mm`", "missing column"],
    );
    expect_bad(
        "unknown-orientation",
        "stylus,group,kind,x_mm,y_mm,z_mm,rx,ry,rz\nmain,1,sphere,1,2,3,0,0,0\n",
        &["column `rx`", "unknown column"],
    );
    expect_bad(
        "non-numeric",
        &format!("{HEADER}main,1,sphere,1,2,abc,0,0,0\n"),
        &["touches.csv:2", "column `z_mm`", "not a number"],
    );
    expect_bad(
        "nan",
        &format!("{HEADER}main,1,sphere,1,2,3,NaN,0,0\n"),
        &["touches.csv:2", "column `a_deg`", "finite"],
    );
    expect_bad(
        "inf",
        &format!("{HEADER}main,1,sphere,1,2,3,0,inf,0\n"),
        &["touches.csv:2", "column `b_deg`", "finite"],
    );
    expect_bad(
        "extra-field",
        &format!("{HEADER}main,1,sphere,1,2,3,0,0,0\nmain,1,sphere,1,2,3,0,0,0,7\n"),
        &["touches.csv:3", "expected 9 fields", "found 10"],
    );
    expect_bad(
        "unknown-kind",
        &format!("{HEADER}main,1,touch,1,2,3,0,0,0\n"),
        &["touches.csv:2", "column `kind`", "unknown kind `touch`"],
    );
    let three: String = paper_rows()
        .lines()
        .take(3 + 3)
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
        + &paper_rows().lines().skip(8).collect::<Vec<_>>().join("\n");
    expect_bad("three-touches", &three, &["touches.csv:4", "3 touches"]);
    let same: String = paper_rows()
        .lines()
        .map(|l| {
            if l.starts_with("main") {
                let f: Vec<&str> = l.split(',').collect();
                format!(
                    "{},{},{},{},{},{},0,0,180",
                    f[0], f[1], f[2], f[3], f[4], f[5]
                )
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    expect_bad(
        "all-same",
        &same,
        &["stylus `main`", "orientations are the same"],
    );
    expect_bad(
        "bad-radius",
        &format!("# sphere_radius_mm=-3\n{HEADER}main,1,sphere,1,2,3,0,0,0\n"),
        &["touches.csv:1", "positive"],
    );
}

#[test]
fn bad_flags_exit_2() {
    let example = data("paper-table1-exact.csv");
    let path = example.to_str().unwrap();
    for (args, needle) in [
        (vec!["calibrate", path, "--method", "magic"], "magic"),
        (vec!["calibrate", "/no/such/file.csv"], "/no/such/file.csv"),
        (
            vec!["calibrate", path, "--ball-radius-mm", "nobody=1.0"],
            "nobody",
        ),
        (
            vec!["calibrate", path, "--sphere-radius-mm=-2"],
            "--sphere-radius-mm",
        ),
        (vec!["calibrate", path, "--sphere-fit", "cubic"], "cubic"),
    ] {
        let out = tcpcal(&args);
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn example_calibrates_from_the_command_line() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/paper-cell.csv");
    let out = tcpcal(&["calibrate", example.to_str().unwrap(), "--json"]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["method"], "joint");
    // The example's truth (its comment lines): a 0.005 mm-noise log calibrates to within
    // a few std of it, and the JSON carries the truth and the error it reports.
    let s = &v["styli"][0];
    assert_eq!(s["name"], "main");
    let tcp: Vec<f64> = serde_json::from_value(s["tcp_mm"].clone()).unwrap();
    let std: Vec<f64> = serde_json::from_value(s["std_mm"].clone()).unwrap();
    let truth = [-1.87, -0.023, 389.313];
    let error = tcp
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(error < 0.05, "TCP {tcp:?} is {error} mm from the truth");
    assert!(std.iter().all(|s| *s > 0.0005 && *s < 0.02), "{std:?}");
    assert!((s["true_error_mm"].as_f64().unwrap() - error).abs() < 1e-9);
    let center: Vec<f64> = serde_json::from_value(v["sphere_center_mm"].clone()).unwrap();
    let true_center = [245.1135, 907.839, 284.0553];
    assert!(
        center
            .iter()
            .zip(true_center)
            .all(|(a, b)| (a - b).abs() < 0.05),
        "{center:?}"
    );
    assert_eq!(s["groups"].as_array().unwrap().len(), 6);
    // The readable report of the paper's method, with the same `--format` choice.
    let out = tcpcal(&[
        "calibrate",
        example.to_str().unwrap(),
        "--method",
        "virtual-reference",
        "--format",
        "text",
    ]);
    let (stdout, _) = text(&out);
    assert!(out.status.success());
    assert!(
        stdout.contains("method `virtual-reference`, sphere fit `algebraic`")
            && stdout.contains("stylus `main`")
            && stdout.contains("truth (mm)      (-1.8700, -0.0230, 389.3130)"),
        "{stdout}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let result = std::panic::catch_unwind(|| {
            if let Ok(log) = tcpcal::touchlog::parse_touch_log(&bytes, Path::new("fuzz.csv")) {
                let _ = tcpcal::calibration::calibrate(&log, &Default::default());
            }
        });
        prop_assert!(result.is_ok());
    }

    #[test]
    fn mutated_logs_never_panic(cut in 0usize..2000, byte in any::<u8>()) {
        let mut bytes = paper_rows().into_bytes();
        let i = cut % bytes.len();
        bytes[i] = byte;
        for method in tcpcal::calibration::Method::all() {
            let result = std::panic::catch_unwind(|| {
                if let Ok(log) = tcpcal::touchlog::parse_touch_log(&bytes, Path::new("fuzz.csv")) {
                    let _ = tcpcal::calibration::calibrate(&log, &tcpcal::calibration::CalibrationOptions { method, ..Default::default() });
                }
            });
            prop_assert!(result.is_ok());
        }
    }
}

#[test]
fn simulate_exports_a_log_that_calibrate_reads_back() {
    let dir = temp_dir("simulate");
    let out_csv = dir.join("exact.csv");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/exact.toml");
    let out = tcpcal(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--export",
        out_csv.to_str().unwrap(),
        "--seed",
        "5",
    ]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(stdout.contains("rows"), "{stdout}");
    let log = std::fs::read_to_string(&out_csv).unwrap();
    assert!(
        log.contains("# truth: stylus=main tcp_mm=")
            && log.contains("# truth: sphere_center_mm=")
            && log.contains("seed 5")
    );
    for method in ["joint", "virtual-reference", "stacked", "four-point"] {
        let out = tcpcal(&[
            "calibrate",
            out_csv.to_str().unwrap(),
            "--method",
            method,
            "--json",
        ]);
        let (stdout, err) = text(&out);
        assert!(out.status.success(), "{method}: {err}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        for s in v["styli"].as_array().unwrap() {
            let e = s["true_error_mm"].as_f64().unwrap();
            assert!(e < 1e-6, "{method} {}: {e}", s["name"]);
        }
    }
}

#[test]
fn bad_scenarios_exit_2_naming_the_key() {
    let dir = temp_dir("bad-scenario");
    for (name, toml_text, needles) in [
        (
            "typo",
            "[probe]\npretravel_lateral_umm = 1.0\n",
            vec!["pretravel_lateral_umm", "line 2"],
        ),
        ("type", "[sphere]\nradius_mm = \"big\"\n", vec!["radius_mm"]),
        (
            // A touch log given where a scenario belongs: refused before the TOML parser.
            "touch log",
            "# sphere_radius_mm=12.5\nstylus,group,x_mm,y_mm,z_mm,a_deg,b_deg,c_deg\nmain,1,1,2,3,0,0,0\n",
            vec!["line 2 is a CSV header", "touch log", "tcpcal calibrate"],
        ),
        (
            "negative",
            "[sphere]\nradius_mm = -3.0\n",
            vec!["sphere.radius_mm", "line 2", "positive"],
        ),
        (
            "urdf",
            "[robot]\nurdf = \"robots/nope.urdf\"\n",
            vec![
                "robot.urdf",
                "line 2",
                "`robots/nope.urdf` not found",
                "bad-scenario/robots/nope.urdf",
                "ur10e, ur5e, kr6_r900_sixx",
            ],
        ),
        (
            "shipped robot",
            "[robot]\nurdf = \"ur11e\"\n",
            vec![
                "robot.urdf",
                "`ur11e` is not a shipped robot (shipped: ur10e, ur5e, kr6_r900_sixx)",
            ],
        ),
        (
            "shipped tool",
            "[tool]\nfile = \"probe\"\n",
            vec![
                "tool.file",
                "line 2",
                "`probe` is not a shipped tool (shipped: paper_probe)",
            ],
        ),
        (
            "tool path",
            "[tool]\nfile = \"../tools/paper_probe.toml\"\n",
            vec![
                "tool.file",
                "`../tools/paper_probe.toml` not found",
                "paper_probe",
            ],
        ),
        (
            "recording",
            "[controller]\nrecording = \"later\"\n",
            vec!["controller.recording", "later"],
        ),
    ] {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, toml_text).unwrap();
        let out = tcpcal(&[
            "simulate",
            path.to_str().unwrap(),
            "--export",
            dir.join("x.csv").to_str().unwrap(),
        ]);
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` not in {err}");
        }
        assert!(
            !dir.join("x.csv").exists(),
            "{name}: a results file was written"
        );
    }
}

#[test]
fn check_reports_pose_quality_and_names_colliding_touches() {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/exact.toml");
    let out = tcpcal(&["check", scenario.to_str().unwrap()]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(
        stdout.contains("3 distinct") && stdout.contains("orientations 1, 3 are the same rotation"),
        "{stdout}"
    );
    assert!(
        stdout.contains("stylus `upper`: 20 of 20 touches"),
        "{stdout}"
    );
    assert!(
        stdout.contains("[procedure]") && stdout.contains("touches_per_group = 5"),
        "{stdout}"
    );
    let dir = temp_dir("check");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[procedure]\nring_polar_deg = 120.0\n").unwrap();
    let out = tcpcal(&["check", bad.to_str().unwrap()]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("orientation 1 (A, B, C = -180.0°, 0.0°, -180.0°), touch 2: collision fault: the stem of stylus `main`"), "{err}");
    // The verification's patterns are checked too: a horizontal star arm touching the
    // sphere's top on a 45° ring lays its stem across the sphere.
    std::fs::write(
        &bad,
        "[tool]\nfile = \"paper_probe\"\nstyli = [\"main\", \"upper\"]\n[verification]\nmeasurements = 1\npole = \"sphere_top\"\n",
    )
    .unwrap();
    let out = tcpcal(&["check", bad.to_str().unwrap()]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("verification, stylus `upper`, orientation 1")
            && err.contains("collision fault"),
        "{err}"
    );
    assert!(!err.contains("verification, stylus `main`"), "{err}");
}

#[test]
fn check_reports_a_bad_sweep_key_naming_it() {
    let dir = temp_dir("check-sweep");
    let path = dir.join("sweep.toml");
    std::fs::write(
        &path,
        "[sweep]\nparameters = [\"robot_noise.repeatability_rp\"]\nvalues = [[0.01, 0.02]]\n",
    )
    .unwrap();
    let out = tcpcal(&["check", path.to_str().unwrap()]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("robot_noise.repeatability_rp") && err.contains("unknown field"),
        "{err}"
    );
    // A sweep without parameters is caught by `check` too.
    std::fs::write(&path, "[sweep]\nparameters = []\n").unwrap();
    let out = tcpcal(&["check", path.to_str().unwrap()]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("sweep.parameters"), "{err}");
}

/// Ctrl-C (SIGINT) stops a running study between trials: exit 130, a message, and no
/// results file in the output directory, not even a partial one.
#[cfg(unix)]
#[test]
fn ctrl_c_cancels_a_study_and_writes_nothing() {
    let dir = temp_dir("ctrl-c");
    let out = dir.join("out");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_table2.toml");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_tcpcal"))
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--trials",
            "100000000",
            "--quiet",
        ])
        .arg("--out")
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start tcpcal");
    // Long enough for the handler to be installed and trials to be running; the run
    // itself would take hours.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("run kill");
    assert!(killed.success());
    let result = child.wait_with_output().expect("wait for tcpcal");
    let err = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(130), "{err}");
    assert!(err.contains("cancelled by the user (Ctrl-C)"), "{err}");
    let written: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(written.is_empty(), "{written:?}");
}

/// Issue 11, item 9: a negative first value (the normal case for joint angles) is a value,
/// not a flag, in both `--flag -10,…` and `--flag=-10,…` forms.
#[test]
fn negative_first_values_are_accepted_by_robot_fk_and_ik() {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur10e.urdf");
    let urdf = urdf.to_str().unwrap();
    let fk = |joints: &[&str]| {
        let mut args = vec!["robot", "fk", urdf];
        args.extend_from_slice(joints);
        args.push("--json");
        let out = tcpcal(&args);
        let (stdout, err) = text(&out);
        assert!(out.status.success(), "{joints:?}: {err}");
        serde_json::from_str::<serde_json::Value>(&stdout).unwrap()
    };
    let spaced = fk(&["--joints-deg", "-10,20,30,40,50,60"]);
    let joined = fk(&["--joints-deg=-10,20,30,40,50,60"]);
    assert_eq!(spaced, joined);
    let positive = fk(&["--joints-deg", "10,20,30,40,50,60"]);
    assert_ne!(spaced["position_mm"], positive["position_mm"]);
    let out = tcpcal(&[
        "robot",
        "ik",
        urdf,
        "--pose-mm-deg",
        "-245,-100,300,-180,0,-90",
        "--seed-deg",
        "-90,-90,90,-90,-90,0",
    ]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(stdout.contains("solution"), "{stdout}");
    let out = tcpcal(&[
        "robot",
        "ik",
        urdf,
        "--pose-mm-deg=-245,-100,300,-180,0,-90",
        "--seed-deg=-90,-90,90,-90,-90,0",
    ]);
    assert_eq!(text(&out).0, stdout);
}

/// Runs `tcpcal args` with stdout and stderr on one pipe, reads a few bytes and closes
/// it; asserts that stderr has no panic message and returns the exit code.
#[cfg(unix)]
fn run_and_close_early(args: &[&str]) -> Option<i32> {
    use std::io::Read;
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_tcpcal"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start tcpcal");
    let mut stdout = child.stdout.take().unwrap();
    let mut stderr = child.stderr.take().unwrap();
    let mut buf = [0u8; 16];
    let _ = stdout.read(&mut buf);
    drop(stdout);
    // stderr is read to the end (a panic message would be here) only after stdout closed.
    let mut err = String::new();
    let _ = stderr.read_to_string(&mut err);
    let status = child.wait().expect("wait for tcpcal");
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    status.code()
}

/// Issue 11, item 9: a reader that closes the pipe early (`tcpcal check … | head -4`)
/// never makes tcpcal panic (exit 101); the exit status is the command's own.
#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_the_output_quietly() {
    for _ in 0..20 {
        for (args, code) in [
            (&["check", "scenarios/exact.toml"][..], 0),
            (&["calibrate", "examples/paper-cell.csv"][..], 0),
            (&["calibrate", "examples/paper-cell.csv", "--json"][..], 0),
        ] {
            assert_eq!(run_and_close_early(args), Some(code), "{args:?}");
        }
    }
}

/// The same with both streams on pipes the reader has already closed, on the error
/// path (the message goes to the closed stderr) and on the success path.
#[cfg(unix)]
#[test]
fn a_closed_stderr_on_an_error_does_not_panic() {
    use std::process::{Command, Stdio};
    let dir = temp_dir("closed-stderr");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[procedure]\nring_polar_deg = 120.0\n").unwrap();
    for (args, code) in [
        (vec!["check", bad.to_str().unwrap()], 2),
        (vec!["calibrate", "/no/such/file.csv"], 2),
        (vec!["check", "scenarios/exact.toml"], 0),
    ] {
        for _ in 0..5 {
            let mut child = Command::new(env!("CARGO_BIN_EXE_tcpcal"))
                .args(&args)
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("start tcpcal");
            // Both readers close before tcpcal writes anything.
            drop(child.stdout.take());
            drop(child.stderr.take());
            let status = child.wait().expect("wait for tcpcal");
            assert_eq!(status.code(), Some(code), "{args:?}");
        }
    }
}

/// Issue 11, item 9: with `--json` an error is a JSON object on stdout, exit 2.
#[test]
fn json_errors_are_an_object_on_stdout() {
    let error_of = |args: &[&str]| {
        let out = tcpcal(args);
        let (stdout, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        let v: serde_json::Value = serde_json::from_str(&stdout)
            .unwrap_or_else(|e| panic!("{args:?}: {e}: {stdout:?} (stderr {err:?})"));
        v["error"].clone()
    };
    // A table error: file, line, column.
    let dir = temp_dir("json-error");
    let path = dir.join("touches.csv");
    std::fs::write(&path, format!("{HEADER}main,1,sphere,1,2,abc,0,0,0\n")).unwrap();
    let p = path.to_str().unwrap();
    for args in [
        vec!["calibrate", p, "--json"],
        vec!["calibrate", p, "--format", "json"],
        vec!["calibrate", p, "--format=json"],
    ] {
        let e = error_of(&args);
        assert_eq!(e["kind"], "table", "{e}");
        assert_eq!(e["file"], p);
        assert_eq!(e["line"], 2);
        assert_eq!(e["column"], "z_mm");
        assert!(
            e["message"].as_str().unwrap().contains("not a number"),
            "{e}"
        );
    }
    // Usage errors: the library's own, and clap's.
    let example = data("paper-table1-exact.csv");
    let example = example.to_str().unwrap();
    let e = error_of(&[
        "calibrate",
        example,
        "--ball-radius-mm",
        "nobody=1",
        "--json",
    ]);
    assert_eq!(e["kind"], "usage", "{e}");
    assert_eq!(e["flag"], "--ball-radius-mm");
    assert!(e["message"].as_str().unwrap().contains("nobody"), "{e}");
    let e = error_of(&["calibrate", example, "--tcp-format", "nope", "--json"]);
    assert_eq!(e["kind"], "usage", "{e}");
    assert_eq!(e["flag"], "--tcp-format");
    assert!(e["message"].as_str().unwrap().contains("ur, kuka"), "{e}");
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/ur10e.urdf");
    let e = error_of(&[
        "robot",
        "fk",
        urdf.to_str().unwrap(),
        "--joints-deg",
        "1,2",
        "--json",
    ]);
    assert_eq!(e["kind"], "usage", "{e}");
    assert_eq!(e["flag"], "--joints-deg");
    // Without a JSON flag the error stays plain text on stderr.
    let out = tcpcal(&["calibrate", p]);
    let (stdout, err) = text(&out);
    assert_eq!(out.status.code(), Some(2));
    assert!(stdout.is_empty() && err.starts_with("error: "), "{err}");
}

/// Issue 11, item 9: `1e300` in a touch log is a table error naming the line and the
/// column, not "coplanar".
#[test]
fn a_coordinate_beyond_any_reach_is_a_table_error() {
    let rows: Vec<String> = paper_rows().lines().map(str::to_string).collect();
    let mut bad = rows.clone();
    // The fifth line is the second touch of group 1.
    let fields: Vec<&str> = rows[4].split(',').collect();
    bad[4] = format!(
        "{},{},{},{},1e300,{},{},{},{}",
        fields[0], fields[1], fields[2], fields[3], fields[5], fields[6], fields[7], fields[8]
    );
    expect_bad(
        "1e300",
        &(bad.join("\n") + "\n"),
        &[
            "touches.csv:5",
            "column `y_mm`",
            "1e300 mm is not a physical coordinate",
        ],
    );
    let (_, err) = calibrate_text("1e300-again", &(bad.join("\n") + "\n"), &[]);
    assert!(!err.contains("coplanar"), "{err}");
}

/// Issue 11, item 7: `styli[].touches[]` holds a residual per row used, whose rms is the
/// stylus's `rms_residual_mm` and the text report's `rms residual`.
#[test]
fn json_touches_hold_the_per_touch_residuals() {
    let log = data("three-styli-noisy-abc.csv");
    let log = log.to_str().unwrap();
    for method in ["joint", "virtual-reference", "stacked"] {
        let out = tcpcal(&["calibrate", log, "--method", method, "--json"]);
        let (stdout, err) = text(&out);
        assert!(out.status.success(), "{method}: {err}");
        let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
        let out = tcpcal(&["calibrate", log, "--method", method]);
        let (report, _) = text(&out);
        let rms_lines: Vec<&str> = report
            .lines()
            .filter(|l| l.trim_start().starts_with("rms residual"))
            .collect();
        let rows = std::fs::read_to_string(data("three-styli-noisy-abc.csv")).unwrap();
        for (k, s) in v["styli"].as_array().unwrap().iter().enumerate() {
            let name = s["name"].as_str().unwrap();
            let touches = s["touches"].as_array().unwrap();
            let used = rows
                .lines()
                .filter(|l| l.starts_with(&format!("{name},")))
                .count();
            assert_eq!(touches.len(), used, "{method} {name}");
            let group_touches: u64 = s["groups"]
                .as_array()
                .unwrap()
                .iter()
                .map(|g| g["touches"].as_u64().unwrap())
                .sum();
            assert_eq!(touches.len() as u64, group_touches);
            let labels: Vec<&str> = s["groups"]
                .as_array()
                .unwrap()
                .iter()
                .map(|g| g["label"].as_str().unwrap())
                .collect();
            let mut lines = Vec::new();
            let mut sum = 0.0;
            for t in touches {
                assert!(labels.contains(&t["group"].as_str().unwrap()), "{t}");
                lines.push(t["line"].as_u64().unwrap());
                sum += t["residual_mm"].as_f64().unwrap().powi(2);
            }
            lines.sort_unstable();
            lines.dedup();
            assert_eq!(lines.len(), touches.len(), "one residual per line");
            let rms = (sum / touches.len() as f64).sqrt();
            let reported = s["rms_residual_mm"].as_f64().unwrap();
            assert!(
                (rms - reported).abs() < 1e-12,
                "{method} {name}: {rms} {reported}"
            );
            assert!(
                rms_lines[k].contains(&format!("{rms:.4} mm")),
                "{method} {name}: {rms:.4} vs {}",
                rms_lines[k]
            );
        }
    }
}

/// Issue 11, item 7: `--tcp-format` with `--json` puts the controller line in
/// `styli[].controller_tcp`, and the half-width is the largest semi-axis of the 95 %
/// region: a point that far along the weakest axis is on its boundary.
#[test]
fn json_controller_tcp_and_half_width() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/paper-cell.csv");
    let out = tcpcal(&[
        "calibrate",
        example.to_str().unwrap(),
        "--tcp-format",
        "kuka",
        "--json",
    ]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let s = &v["styli"][0];
    let c = &s["controller_tcp"];
    assert_eq!(c["format"], "kuka");
    let tcp: Vec<f64> = serde_json::from_value(s["tcp_mm"].clone()).unwrap();
    assert_eq!(
        c["text"],
        format!(
            "{{X {:.4}, Y {:.4}, Z {:.4}, A 0, B 0, C 0}}",
            tcp[0], tcp[1], tcp[2]
        )
    );
    let h = c["half_width_95_mm"].as_f64().unwrap();
    let std: Vec<f64> = serde_json::from_value(s["std_mm"].clone()).unwrap();
    let largest_std = std.iter().fold(0.0_f64, |m, v| m.max(*v));
    // Larger than 1.96 of any axis's std (3-D region), but not absurdly so.
    assert!(
        h > 1.96 * largest_std && h < 5.0 * largest_std,
        "{h} {std:?}"
    );
    // Without --tcp-format there is no controller_tcp.
    let out = tcpcal(&["calibrate", example.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&text(&out).0).unwrap();
    assert!(v["styli"][0].get("controller_tcp").is_none());
}

/// Issue 11, item 9: "1 styli" — `simulate` counts styli and groups in the singular too.
#[test]
fn simulate_says_1_stylus() {
    let dir = temp_dir("one-stylus");
    let scenario = dir.join("one.toml");
    std::fs::write(&scenario, "[tool]\nstyli = [\"main\"]\n").unwrap();
    let out = tcpcal(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--export",
        dir.join("one.csv").to_str().unwrap(),
    ]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    assert!(stdout.contains("(1 stylus, "), "{stdout}");
    assert!(!stdout.contains("styli"), "{stdout}");
}

/// Issue 12: a shipped robot or tool by its bare name, or a file by a path relative to
/// the scenario's folder, is found whatever the working directory.
#[test]
fn shipped_and_relative_files_are_found_from_any_folder() {
    let dir = temp_dir("files-anywhere");
    let cell = dir.join("cell");
    let elsewhere = dir.join("elsewhere");
    for d in [&cell, &dir.join("robots"), &elsewhere] {
        std::fs::create_dir_all(d).unwrap();
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(root.join("robots/ur10e.urdf"), dir.join("robots/arm.urdf")).unwrap();
    std::fs::copy(root.join("tools/paper_probe.toml"), cell.join("probe.toml")).unwrap();
    let shipped = root.join("scenarios/exact.toml");
    let copied = cell.join("exact.toml");
    std::fs::copy(&shipped, &copied).unwrap();
    let own_files = cell.join("own.toml");
    std::fs::write(
        &own_files,
        std::fs::read_to_string(&shipped)
            .unwrap()
            .replace("urdf = \"ur10e\"", "urdf = \"../robots/arm.urdf\"")
            .replace("file = \"paper_probe\"", "file = \"probe.toml\""),
    )
    .unwrap();
    let check = |scenario: &Path| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_tcpcal"))
            .current_dir(&elsewhere)
            .args(["check", scenario.to_str().unwrap()])
            .output()
            .unwrap();
        let (stdout, err) = text(&out);
        assert!(out.status.success(), "{}: {err}", scenario.display());
        stdout
    };
    let stdout = check(&copied);
    assert!(
        stdout.contains("robot ur10e (shipped ur10e), tool paper_probe (shipped paper_probe)"),
        "{stdout}"
    );
    let stdout = check(&own_files);
    let arm = dir.join("robots/arm.urdf").canonicalize().unwrap();
    let probe = cell.join("probe.toml").canonicalize().unwrap();
    assert!(
        stdout.contains(&format!("robot ur10e ({})", arm.display()))
            && stdout.contains(&format!("tool paper_probe ({})", probe.display())),
        "{stdout}"
    );
    // The resolved scenario names them by absolute path: it resolves from anywhere.
    assert!(
        stdout.contains(&format!("urdf = \"{}\"", arm.display())),
        "{stdout}"
    );
}

/// Every robot and tool of the source tree is shipped in the binary, and loads.
#[test]
fn every_robot_and_tool_of_the_tree_is_shipped() {
    use tcpcal::shipped::{ROBOTS, ShippedFile, TOOLS};
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (folder, ext, files) in [("robots", "urdf", ROBOTS), ("tools", "toml", TOOLS)] {
        let mut on_disk: Vec<String> = std::fs::read_dir(root.join(folder))
            .unwrap()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == ext))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        let mut shipped: Vec<String> = files.iter().map(|f| f.name.to_string()).collect();
        shipped.sort();
        assert_eq!(shipped, on_disk, "{folder}");
        for ShippedFile { name, source, text } in files {
            assert_eq!(*source, format!("{folder}/{name}.{ext}"));
            let file = Path::new(source);
            let loaded = match folder {
                "robots" => {
                    tcpcal::robot::load_urdf_str(text, file, &Default::default()).map(|_| ())
                }
                _ => tcpcal::tool::Tool::from_toml_str(text, file).map(|_| ()),
            };
            assert!(loaded.is_ok(), "{name}: {loaded:?}");
        }
    }
}

#[test]
fn exclude_keeps_the_files_orientation_columns_for_orientation_and_the_convention_check() {
    let log = data("one-stylus-exact-rotvec.csv");
    let o = tcpcal(&[
        "calibrate",
        log.to_str().unwrap(),
        "--exclude",
        "5",
        "--orientation",
        "rotvec",
        "--json",
    ]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}{out}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["excluded_lines"][0], 5);
}
