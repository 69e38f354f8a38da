//! Issue 11, item 3: convention and unit detection. Random cells with noise, written in
//! one convention and read under another header: the detection names the header that
//! reads them correctly; correct logs raise no false alarm.

use crate::util::cell::{CellSpec, cell};
use crate::util::{tcpcal, temp_dir, text};
use std::path::Path;
use tcpcal::calibration::{CalibrationOptions, calibrate, suspect_convention};
use tcpcal::math::Vec3;
use tcpcal::touchlog::{OrientationFormat, TouchLog, format_touch_log, parse_touch_log};

/// A paper-like cell: 4–6 orientations, 5 touches, 0.005 mm noise.
fn paper_like(seed: u64) -> crate::util::cell::Cell {
    cell(
        seed,
        &CellSpec {
            orientations: 4 + (seed % 3) as usize,
            touches: 5,
            noise_m: 5e-6,
            ..Default::default()
        },
    )
}

/// The log's CSV in `format`, positions scaled by `scale` (metres numbers under the
/// millimetre header when 1e-3).
fn csv(log: &TouchLog, format: OrientationFormat, scale: f64) -> String {
    let mut log = log.clone();
    log.orientation_format = format;
    for p in &mut log.positions {
        *p *= scale;
    }
    format_touch_log(&log)
}

/// `text` with its header's `from` columns renamed to `to`.
fn rename(text: &str, from: &str, to: &str) -> String {
    let mut out = String::new();
    let mut done = false;
    for line in text.lines() {
        if !done && line.starts_with("stylus,") {
            assert!(line.contains(from), "{line} has no {from}");
            out.push_str(&line.replacen(from, to, 1));
            done = true;
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// `text` with the data fields `from..from + perm.len()` of every row permuted:
/// field `from + j` becomes the old `from + perm[j]`.
fn permute_fields(text: &str, from: usize, perm: &[usize]) -> String {
    let mut out = String::new();
    let mut header = false;
    for line in text.lines() {
        if line.starts_with('#') || !header {
            header |= line.starts_with("stylus,");
            out.push_str(line);
        } else {
            let f: Vec<&str> = line.split(',').collect();
            let mut g = f.clone();
            for (j, &k) in perm.iter().enumerate() {
                g[from + j] = f[from + k];
            }
            out.push_str(&g.join(","));
        }
        out.push('\n');
    }
    out
}

fn read(text: &str) -> TouchLog {
    parse_touch_log(text.as_bytes(), Path::new("convention.csv")).expect("a readable log")
}

fn cols(f: OrientationFormat) -> String {
    f.columns().join(",")
}

/// One wrong interpretation: how to write it from a cell and what should be named.
struct Case {
    name: String,
    text: Box<dyn Fn(&TouchLog) -> String>,
    expected: String,
}

fn cases() -> Vec<Case> {
    use OrientationFormat::*;
    let mut cases = Vec::new();
    // The Euler conventions of the brand table, each written under every other header.
    let truths = [Abc, Wpr, EulerXyz, EulerZyz];
    let headers = [Abc, Rpy, Wpr, EulerXyz, EulerZyz];
    let class = |f| match f {
        Rpy | Wpr => Rpy,
        f => f,
    };
    for truth in truths {
        for header in headers {
            if class(truth) == class(header) {
                continue;
            }
            let expected = cols(class(truth));
            cases.push(Case {
                name: format!("{} under {}", truth.name(), header.name()),
                text: Box::new(move |log| {
                    rename(&csv(log, truth, 1.0), &cols(truth), &cols(header))
                }),
                expected,
            });
        }
    }
    // Scalar-last quaternions under a scalar-first header (qw,qx,qy,qz and ABB's).
    for header in [Quaternion, AbbQuaternion] {
        cases.push(Case {
            name: format!("scalar-last quaternion under {}", header.name()),
            text: Box::new(move |log| {
                let t = permute_fields(&csv(log, Quaternion, 1.0), 6, &[1, 2, 3, 0]);
                rename(&t, &cols(Quaternion), &cols(header))
            }),
            expected: "qx,qy,qz,qw".into(),
        });
    }
    cases.push(Case {
        name: "scalar-first quaternion under qx,qy,qz,qw".into(),
        text: Box::new(|log| rename(&csv(log, Quaternion, 1.0), "qw,qx,qy,qz", "qx,qy,qz,qw")),
        expected: "qw,qx,qy,qz".into(),
    });
    // Rotation vectors in the other angle unit.
    cases.push(Case {
        name: "rotation vector in degrees under radians".into(),
        text: Box::new(|log| {
            rename(
                &csv(log, RotationVectorDeg, 1.0),
                &cols(RotationVectorDeg),
                &cols(RotationVector),
            )
        }),
        expected: cols(RotationVectorDeg),
    });
    cases.push(Case {
        name: "rotation vector in radians under degrees".into(),
        text: Box::new(|log| {
            rename(
                &csv(log, RotationVector, 1.0),
                &cols(RotationVector),
                &cols(RotationVectorDeg),
            )
        }),
        expected: cols(RotationVector),
    });
    // Positions in the other unit, with and without the radii.
    for radii in [true, false] {
        let strip = move |t: String| {
            if radii {
                t
            } else {
                t.lines()
                    .filter(|l| !l.contains("radius_mm"))
                    .map(|l| format!("{l}\n"))
                    .collect()
            }
        };
        cases.push(Case {
            name: format!("metres under x_mm (radii known: {radii})"),
            text: Box::new(move |log| strip(csv(log, Abc, 1e-3))),
            expected: "x_m,y_m,z_m".into(),
        });
        cases.push(Case {
            name: format!("millimetres under x_m (radii known: {radii})"),
            text: Box::new(move |log| {
                strip(rename(&csv(log, Abc, 1.0), "x_mm,y_mm,z_mm", "x_m,y_m,z_m"))
            }),
            expected: "x_mm,y_mm,z_mm".into(),
        });
    }
    // Both at once.
    cases.push(Case {
        name: "metres and roll,pitch,yaw under x_mm and a,b,c".into(),
        text: Box::new(|log| rename(&csv(log, Rpy, 1e-3), &cols(Rpy), &cols(Abc))),
        expected: "x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg".into(),
    });
    cases
}

/// Trials per wrong interpretation.
const TRIALS: u64 = 20;

#[test]
fn every_wrong_interpretation_is_detected_and_the_right_columns_named() {
    let options = CalibrationOptions::default();
    let mut failures = Vec::new();
    for case in cases() {
        let mut detected = 0;
        for seed in 0..TRIALS {
            let c = paper_like(100 + seed);
            let log = read(&(case.text)(&c.log));
            match suspect_convention(&log, &options) {
                Some(s) if s.columns == case.expected => detected += 1,
                other => failures.push(format!(
                    "{} (seed {}): {:?}",
                    case.name,
                    100 + seed,
                    other.map(|s| s.message)
                )),
            }
        }
        eprintln!("{}: detected {detected}/{TRIALS}", case.name);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_calibration_carries_the_suspicion_and_a_warning() {
    let c = paper_like(7);
    let text = rename(
        &csv(&c.log, OrientationFormat::Wpr, 1.0),
        "w_deg,p_deg,r_deg",
        "a_deg,b_deg,c_deg",
    );
    let log = read(&text);
    for method in ["virtual-reference", "stacked", "joint"] {
        let options = CalibrationOptions {
            method: crate::util::method(method),
            ..CalibrationOptions::default()
        };
        let Ok(result) = calibrate(&log, &options) else {
            continue;
        };
        assert_eq!(
            result.suspected_convention.as_deref(),
            Some("roll_deg,pitch_deg,yaw_deg"),
            "{method}"
        );
        assert!(
            result.warnings.iter().any(|w| w
                .contains("suspected convention roll_deg,pitch_deg,yaw_deg")
                && w.contains("times better")),
            "{:?}",
            result.warnings
        );
        // Switched off (as in a study): nothing.
        let off = CalibrationOptions {
            detect_convention: false,
            ..options
        };
        assert_eq!(calibrate(&log, &off).unwrap().suspected_convention, None);
    }
}

#[test]
fn correct_noisy_logs_raise_no_false_alarm_in_100() {
    let options = CalibrationOptions::default();
    let mut alarms = Vec::new();
    for seed in 0..100u64 {
        let c = paper_like(1000 + seed);
        let format = OrientationFormat::ALL[seed as usize % OrientationFormat::ALL.len()];
        // Every other log in metres (x_m, …).
        let text = if seed % 2 == 0 {
            csv(&c.log, format, 1.0)
        } else {
            rename(&csv(&c.log, format, 1e-3), "x_mm,y_mm,z_mm", "x_m,y_m,z_m")
        };
        let log = read(&text);
        if let Some(s) = suspect_convention(&log, &options) {
            alarms.push(format!("seed {seed} ({}): {}", format.name(), s.message));
        }
        let result = calibrate(&log, &options).expect("a correct log calibrates");
        assert!((result.styli[0].tcp - c.tcp[0]).norm() < 1e-3);
        if let Some(s) = result.suspected_convention {
            alarms.push(format!("seed {seed} ({}), calibrate: {s}", format.name()));
        }
    }
    eprintln!("false alarms: {} in 100", alarms.len());
    assert!(alarms.is_empty(), "{}", alarms.join("\n"));
}

fn json(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_str(&text(out).0).unwrap_or_else(|e| panic!("{e}: {:?}", text(out)))
}

fn tcp_mm(v: &serde_json::Value) -> Vec3 {
    let t: Vec<f64> = serde_json::from_value(v["styli"][0]["tcp_mm"].clone()).unwrap();
    Vec3::new(t[0], t[1], t[2])
}

#[test]
fn cli_names_the_suspected_convention_and_orientation_auto_reads_it() {
    let dir = temp_dir("convention-cli");
    let c = paper_like(11);
    let path = dir.join("fanuc-as-kuka.csv");
    std::fs::write(
        &path,
        rename(
            &csv(&c.log, OrientationFormat::Wpr, 1.0),
            "w_deg,p_deg,r_deg",
            "a_deg,b_deg,c_deg",
        ),
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let truth = c.tcp[0] * 1e3;

    let out = tcpcal(&["calibrate", p, "--method", "virtual-reference", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{:?}", text(&out));
    let v = json(&out);
    assert_eq!(v["suspected_convention"], "roll_deg,pitch_deg,yaw_deg");
    assert!((tcp_mm(&v) - truth).norm() > 0.1);

    let out = tcpcal(&["calibrate", p, "--orientation", "auto", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{:?}", text(&out));
    let v = json(&out);
    assert_eq!(v["suspected_convention"], serde_json::Value::Null);
    assert!((tcp_mm(&v) - truth).norm() < 0.05, "{}", tcp_mm(&v));
    let warnings = v["warnings"].to_string();
    assert!(
        warnings
            .contains("--orientation auto: the columns were read as roll_deg,pitch_deg,yaw_deg"),
        "{warnings}"
    );

    // The same reading by name, and a correct log stays as it is.
    let out = tcpcal(&["calibrate", p, "--orientation", "rpy", "--json"]);
    assert!((tcp_mm(&json(&out)) - truth).norm() < 0.05);
    let good = dir.join("good.csv");
    std::fs::write(&good, csv(&c.log, OrientationFormat::Abc, 1.0)).unwrap();
    let out = tcpcal(&[
        "calibrate",
        good.to_str().unwrap(),
        "--orientation",
        "auto",
        "--json",
    ]);
    let v = json(&out);
    assert_eq!(v["suspected_convention"], serde_json::Value::Null);
    assert!(!v["warnings"].to_string().contains("--orientation"));

    // Text output names it too.
    let out = tcpcal(&["calibrate", p, "--method", "stacked"]);
    assert!(
        text(&out)
            .0
            .contains("suspected convention: roll_deg,pitch_deg,yaw_deg"),
        "{}",
        text(&out).0
    );

    // A wrong count is a usage error.
    let out = tcpcal(&["calibrate", p, "--orientation", "qw,qx,qy,qz"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out).1.contains("--orientation"), "{:?}", text(&out));
}

#[test]
fn cli_json_error_names_the_suspected_convention() {
    let dir = temp_dir("convention-cli-error");
    let c = paper_like(12);
    // Millimetres under x_m: the coordinates exceed any reach (a table error).
    let path = dir.join("mm-as-m.csv");
    std::fs::write(
        &path,
        rename(
            &csv(&c.log, OrientationFormat::Abc, 1.0),
            "x_mm,y_mm,z_mm",
            "x_m,y_m,z_m",
        ),
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let out = tcpcal(&["calibrate", p, "--json"]);
    assert_eq!(out.status.code(), Some(2), "{:?}", text(&out));
    let v = json(&out);
    assert_eq!(v["error"]["kind"], "table");
    assert_eq!(v["error"]["suspected_convention"], "x_mm,y_mm,z_mm");
    assert!(
        v["error"]["suspected_convention_warning"]
            .as_str()
            .unwrap()
            .contains("millimetres")
    );
    // --orientation auto reads it in millimetres and calibrates.
    let out = tcpcal(&["calibrate", p, "--orientation", "auto", "--json"]);
    assert_eq!(out.status.code(), Some(0), "{:?}", text(&out));
    assert!((tcp_mm(&json(&out)) - c.tcp[0] * 1e3).norm() < 0.05);

    // A method that fails (no point rows for four-point) on a log in the wrong Euler
    // order: the error names the convention as well.
    let path = dir.join("zyz-as-abc.csv");
    std::fs::write(
        &path,
        rename(
            &csv(&c.log, OrientationFormat::EulerZyz, 1.0),
            "zyz1_deg,zyz2_deg,zyz3_deg",
            "a_deg,b_deg,c_deg",
        ),
    )
    .unwrap();
    let out = tcpcal(&[
        "calibrate",
        path.to_str().unwrap(),
        "--method",
        "four-point",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2), "{:?}", text(&out));
    let v = json(&out);
    assert_eq!(v["error"]["kind"], "degenerate");
    assert_eq!(
        v["error"]["suspected_convention"],
        "zyz1_deg,zyz2_deg,zyz3_deg"
    );
    // Without --json the message says it.
    let out = tcpcal(&[
        "calibrate",
        path.to_str().unwrap(),
        "--method",
        "four-point",
    ]);
    assert!(
        text(&out)
            .1
            .contains("suspected convention zyz1_deg,zyz2_deg,zyz3_deg")
    );
}

#[test]
fn a_log_changed_after_reading_is_judged_by_its_rotations() {
    // The numbers kept from the file are Abc's; the log now says roll,pitch,yaw with the
    // same rotations: the detection re-derives the numbers and finds nothing.
    let c = paper_like(21);
    let mut log = read(&csv(&c.log, OrientationFormat::Abc, 1.0));
    log.orientation_format = OrientationFormat::Rpy;
    assert_eq!(
        suspect_convention(&log, &CalibrationOptions::default()),
        None
    );
    // A simulated log (no file) in a wrong convention is still caught from its rotations.
    let mut sim = c.log.clone();
    for g in &mut sim.groups {
        let (a, b, cc) = tcpcal::math::matrix_to_abc(&g.rotation);
        g.rotation = tcpcal::math::rpy_to_matrix(a, b, cc);
    }
    let s = suspect_convention(&sim, &CalibrationOptions::default()).expect("suspected");
    assert_eq!(s.columns, "roll_deg,pitch_deg,yaw_deg");
}
