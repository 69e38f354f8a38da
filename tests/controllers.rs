//! Every controller's own export: the rotation conventions and their inverses, and each
//! `--controller` preset round-tripping a noise-free log to the true TCP.

use crate::util::cell::{CellSpec, cell};
use crate::util::{method, tcpcal, temp_dir, text};
use proptest::prelude::*;
use std::fmt::Write as _;
use std::path::Path;
use tcpcal::calibration::{CalibrationOptions, calibrate};
use tcpcal::math::*;
use tcpcal::touchlog::{Controller, ReadOptions, TouchLog, parse_touch_log_with};

fn close(a: &Mat3, b: &Mat3) -> f64 {
    (a - b).norm()
}

/// A rotation from three uniform angles (degrees) through KUKA A, B, C: covers SO(3).
fn any_rotation(a: f64, b: f64, c: f64) -> Mat3 {
    abc_to_matrix(deg(a), deg(b), deg(c))
}

#[test]
fn forward_conventions_are_the_documented_products() {
    let (a, b, c) = (deg(30.0), deg(-20.0), deg(110.0));
    // FANUC W, P, R: R = Rz(R)·Ry(P)·Rx(W).
    assert!(close(&wpr_to_matrix(a, b, c), &(rot_z(c) * rot_y(b) * rot_x(a))) < 1e-15);
    // Stäubli X-Y′-Z″: R = Rx·Ry·Rz.
    assert!(
        close(
            &euler_xyz_to_matrix(a, b, c),
            &(rot_x(a) * rot_y(b) * rot_z(c))
        ) < 1e-15
    );
    // Kawasaki / Comau Z-Y′-Z″: R = Rz·Ry·Rz.
    assert!(
        close(
            &euler_zyz_to_matrix(a, b, c),
            &(rot_z(a) * rot_y(b) * rot_z(c))
        ) < 1e-15
    );
}

#[test]
fn euler_inverses_at_the_gimbal_lock() {
    for (a, c) in [(0.0, 0.0), (30.0, 10.0), (-170.0, 45.0), (180.0, -180.0)] {
        for b in [90.0, -90.0] {
            let r = euler_xyz_to_matrix(deg(a), deg(b), deg(c));
            let (a2, b2, c2) = matrix_to_euler_xyz(&r);
            assert!((b2 - deg(b)).abs() < 1e-7);
            assert!(
                close(&euler_xyz_to_matrix(a2, b2, c2), &r) < 1e-12,
                "xyz {a} {b} {c}"
            );
        }
        for b in [0.0, 180.0, 1e-9, 180.0 - 1e-9] {
            let r = euler_zyz_to_matrix(deg(a), deg(b), deg(c));
            let (a2, b2, c2) = matrix_to_euler_zyz(&r);
            assert!(
                close(&euler_zyz_to_matrix(a2, b2, c2), &r) < 1e-12,
                "zyz {a} {b} {c}"
            );
        }
        let r = wpr_to_matrix(deg(a), deg(90.0), deg(c));
        let (w, p, rr) = matrix_to_wpr(&r);
        assert!(close(&wpr_to_matrix(w, p, rr), &r) < 1e-9);
    }
}

proptest! {
    #[test]
    fn wpr_inverse(w in -180.0f64..180.0, p in -90.0f64..90.0, r in -180.0f64..180.0) {
        let m = wpr_to_matrix(deg(w), deg(p), deg(r));
        let (w2, p2, r2) = matrix_to_wpr(&m);
        prop_assert!(close(&wpr_to_matrix(w2, p2, r2), &m) < 1e-9);
        // Inside the principal ranges the angles themselves come back.
        prop_assume!(p.abs() < 89.0);
        prop_assert!((w2 - deg(w)).abs() < 1e-9 && (p2 - deg(p)).abs() < 1e-9 && (r2 - deg(r)).abs() < 1e-9);
    }

    #[test]
    fn euler_xyz_inverse(a in -180.0f64..180.0, b in -180.0f64..180.0, c in -180.0f64..180.0) {
        let m = any_rotation(a, b, c);
        let (x1, x2, x3) = matrix_to_euler_xyz(&m);
        prop_assert!(close(&euler_xyz_to_matrix(x1, x2, x3), &m) < 1e-12);
        prop_assert!(x2.abs() <= std::f64::consts::FRAC_PI_2 + 1e-15);
    }

    #[test]
    fn euler_xyz_angles_come_back(a in -179.0f64..179.0, b in -89.0f64..89.0, c in -179.0f64..179.0) {
        let (x1, x2, x3) = matrix_to_euler_xyz(&euler_xyz_to_matrix(deg(a), deg(b), deg(c)));
        prop_assert!((x1 - deg(a)).abs() < 1e-9 && (x2 - deg(b)).abs() < 1e-9 && (x3 - deg(c)).abs() < 1e-9);
    }

    #[test]
    fn euler_zyz_inverse(a in -180.0f64..180.0, b in -180.0f64..180.0, c in -180.0f64..180.0) {
        let m = any_rotation(a, b, c);
        let (z1, z2, z3) = matrix_to_euler_zyz(&m);
        prop_assert!(close(&euler_zyz_to_matrix(z1, z2, z3), &m) < 1e-12);
        prop_assert!((0.0..=std::f64::consts::PI).contains(&z2));
    }

    #[test]
    fn euler_zyz_angles_come_back(a in -179.0f64..179.0, b in 1.0f64..179.0, c in -179.0f64..179.0) {
        let (z1, z2, z3) = matrix_to_euler_zyz(&euler_zyz_to_matrix(deg(a), deg(b), deg(c)));
        prop_assert!((z1 - deg(a)).abs() < 1e-9 && (z2 - deg(b)).abs() < 1e-9 && (z3 - deg(c)).abs() < 1e-9);
    }

    #[test]
    fn abb_quaternion_and_rotvec_degrees_inverse(a in -180.0f64..180.0, b in -90.0f64..90.0, c in -180.0f64..180.0) {
        let m = any_rotation(a, b, c);
        // ABB q1..q4 = (w, x, y, z).
        let (q1, q2, q3, q4) = matrix_to_quaternion(&m);
        prop_assert!(close(&quaternion_to_matrix(q1, q2, q3, q4).unwrap(), &m) < 1e-12);
        let v_deg = matrix_to_rotvec(&m).map(f64::to_degrees);
        prop_assert!(close(&rotvec_to_matrix(&v_deg.map(f64::to_radians)), &m) < 1e-12);
    }
}

/// A controller's own export of a cell's touches, written by hand in that controller's
/// convention (not through the preset table), with only `stylus,group,kind` added.
fn native_export(log: &TouchLog, controller: &str, delimiter: char) -> String {
    let (position_scale, orientation): (f64, &str) = match controller {
        "ur" => (1.0, "rx,ry,rz"),
        "kuka" => (1e3, "a,b,c"),
        "abb" => (1e3, "q1,q2,q3,q4"),
        "fanuc" => (1e3, "w,p,r"),
        "yaskawa" | "staubli" => (1e3, "rx,ry,rz"),
        "kawasaki" => (1e3, "o,a,t"),
        "comau" => (1e3, "a,e,r"),
        other => panic!("no export written for {other}"),
    };
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# sphere_radius_mm={}, ball_radius_mm={}",
        to_mm(log.sphere_radius.unwrap()),
        to_mm(log.styli[0].ball_radius.unwrap())
    );
    let header = format!("stylus,group,kind,x,y,z,{orientation}");
    out.push_str(&header.replace(',', &delimiter.to_string()));
    out.push('\n');
    for g in &log.groups {
        for i in g.start..g.end {
            let p = log.positions[i] * position_scale;
            let r = &log.rotations[i];
            let angles: Vec<f64> = match controller {
                "ur" => matrix_to_rotvec(r).iter().copied().collect(),
                "kuka" => {
                    let (a, b, c) = matrix_to_abc(r);
                    vec![a, b, c].into_iter().map(f64::to_degrees).collect()
                }
                "abb" => {
                    let (w, x, y, z) = matrix_to_quaternion(r);
                    vec![w, x, y, z]
                }
                "fanuc" | "yaskawa" => {
                    let (w, p, r) = matrix_to_wpr(r);
                    vec![w, p, r].into_iter().map(f64::to_degrees).collect()
                }
                "staubli" => {
                    let (a, b, c) = matrix_to_euler_xyz(r);
                    vec![a, b, c].into_iter().map(f64::to_degrees).collect()
                }
                _ => {
                    let (a, b, c) = matrix_to_euler_zyz(r);
                    vec![a, b, c].into_iter().map(f64::to_degrees).collect()
                }
            };
            let mut fields = vec![
                log.styli[g.stylus].name.clone(),
                g.label.clone(),
                "sphere".to_string(),
            ];
            fields.extend([p.x, p.y, p.z].iter().chain(&angles).map(|v| v.to_string()));
            out.push_str(&fields.join(&delimiter.to_string()));
            out.push('\n');
        }
    }
    out
}

fn read_with(text: &str, options: &ReadOptions) -> tcpcal::Result<TouchLog> {
    parse_touch_log_with(text.as_bytes(), Path::new("export.csv"), options)
}

fn preset(name: &str) -> ReadOptions {
    ReadOptions {
        controller: Some(Controller::by_name(name).expect("a preset")),
        ..ReadOptions::default()
    }
}

#[test]
fn every_controller_preset_round_trips_to_the_true_tcp() {
    let spec = CellSpec {
        orientations: 6,
        max_tilt_deg: 60.0,
        ..CellSpec::default()
    };
    let names: Vec<&str> = Controller::all().map(|c| c.name()).collect();
    assert_eq!(
        names,
        [
            "ur", "kuka", "abb", "fanuc", "yaskawa", "staubli", "kawasaki", "comau"
        ]
    );
    for (seed, name) in names.iter().enumerate() {
        let c = cell(40 + seed as u64, &spec);
        let text = native_export(&c.log, name, ',');
        let log = read_with(&text, &preset(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            log.orientation_format,
            Controller::by_name(name).unwrap().get().orientation
        );
        for m in ["joint", "virtual-reference"] {
            let result = calibrate(
                &log,
                &CalibrationOptions {
                    method: method(m),
                    ..CalibrationOptions::default()
                },
            )
            .unwrap();
            let error_mm = to_mm((result.styli[0].tcp - c.tcp[0]).norm());
            assert!(
                error_mm < 1e-6,
                "{name} {m}: {error_mm:e} mm from the truth"
            );
        }
    }
}

#[test]
fn a_preset_reads_canonical_names_too_but_not_another_convention() {
    let c = cell(3, &CellSpec::default());
    // FANUC's own names with `;`, decimal commas and upper case: still the FANUC preset.
    let text = native_export(&c.log, "fanuc", ';').replace(
        "stylus;group;kind;x;y;z;w;p;r",
        "STYLUS;Group;Kind;X;Y;Z;W;P;R",
    );
    let text: String = text
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                l.to_string()
            } else {
                l.replace('.', ",")
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let log = read_with(&text, &preset("fanuc")).unwrap();
    assert!((log.positions[3] - c.log.positions[3]).norm() < 1e-12);
    assert!(close(&log.rotations[3], &c.log.rotations[3]) < 1e-12);
    let canonical = native_export(&c.log, "fanuc", ',').replace(
        "stylus,group,kind,x,y,z,w,p,r",
        "stylus,group,kind,x_mm,y_mm,z_mm,w_deg,p_deg,r_deg",
    );
    for options in [preset("fanuc"), ReadOptions::default()] {
        let log = read_with(&canonical, &options).unwrap();
        assert!(close(&log.rotations[3], &c.log.rotations[3]) < 1e-12);
    }
    // KUKA columns under the FANUC preset: an error that names what FANUC writes.
    let kuka = native_export(&c.log, "kuka", ',');
    let e = read_with(&kuka, &preset("fanuc")).unwrap_err().to_string();
    assert!(e.contains("export.csv:2: column `a`"), "{e}");
    assert!(
        e.contains("--controller fanuc reads x,y,z,w,p,r as x_mm,y_mm,z_mm,w_deg,p_deg,r_deg"),
        "{e}"
    );
    let kuka = kuka.replace(",a,b,c", ",a_deg,b_deg,c_deg");
    let e = read_with(&kuka, &preset("fanuc")).unwrap_err().to_string();
    assert!(e.contains("export.csv:2"), "{e}");
    assert!(e.contains("--controller fanuc expects the orientation columns w,p,r (or w_deg,p_deg,r_deg); this header has a_deg,b_deg,c_deg"), "{e}");
    // The same names mean different things to different controllers: `rx,ry,rz` alone
    // is refused, naming the presets that write it.
    let ur = native_export(&c.log, "ur", ',');
    let e = read_with(&ur, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("column `x`") && e.contains("--controller"),
        "{e}"
    );
    let e = read_with(
        &ur.replace(",x,y,z,", ",x_m,y_m,z_m,"),
        &ReadOptions::default(),
    )
    .unwrap_err()
    .to_string();
    for needle in ["column `rx`", "ur (", "yaskawa (", "staubli ("] {
        assert!(e.contains(needle), "`{needle}` not in {e}");
    }
}

#[test]
fn a_raw_fanuc_export_calibrates_from_the_command_line() {
    let c = cell(11, &CellSpec::default());
    // The controller writes a timestamp and its own names; the user adds stylus, group, kind.
    let mut export = String::new();
    for (i, line) in native_export(&c.log, "fanuc", ',').lines().enumerate() {
        let stamp = if i == 1 {
            "Time".to_string()
        } else {
            format!("{}", i * 8)
        };
        if line.starts_with('#') {
            export.push_str(line);
        } else {
            export.push_str(&format!("{stamp},{line}"));
        }
        export.push('\n');
    }
    let dir = temp_dir("fanuc-export");
    let path = dir.join("fanuc.csv");
    std::fs::write(&path, &export).unwrap();
    let p = path.to_str().unwrap();
    let out = tcpcal(&[
        "calibrate",
        p,
        "--controller",
        "fanuc",
        "--ignore-columns",
        "time",
        "--json",
    ]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let tcp = &v["styli"][0]["tcp_mm"];
    for i in 0..3 {
        assert!((tcp[i].as_f64().unwrap() - to_mm(c.tcp[0][i])).abs() < 1e-6);
    }
    // The same file through --column instead of the preset's names.
    let out = tcpcal(&[
        "calibrate",
        p,
        "--ignore-columns",
        "Time",
        "--column",
        "x_mm=X",
        "--column",
        "y_mm=Y",
        "--column",
        "z_mm=Z",
        "--column",
        "w_deg=W",
        "--column",
        "p_deg=P",
        "--column",
        "r_deg=R",
    ]);
    assert!(out.status.success(), "{}", text(&out).1);
    // Without the preset: exit 2 naming the timestamp column and the fix.
    let out = tcpcal(&["calibrate", p]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("fanuc.csv:2: column `Time`: unknown column"),
        "{err}"
    );
    assert!(err.contains("--ignore-columns"), "{err}");
    // A malformed --column is a usage error.
    for bad in ["x_mm", "=X", "x_mm=", "nonsense=X"] {
        let out = tcpcal(&["calibrate", p, "--controller", "fanuc", "--column", bad]);
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("--column"), "{bad}: {err}");
    }
}
