//! `tcpcal identify`: a log with joints end to end (text, JSON, `--out-urdf` round trip),
//! and its bad input.

use crate::identification::{Arm, arms, design};
use crate::robot::{load, robot_path};
use crate::util::{tcpcal, temp_dir, text};
use tcpcal::identification::synthetic::exact_touches;
use tcpcal::identification::{Problem, RadiusMode};
use tcpcal::math::{deg, mm, to_mm};
use tcpcal::robot::{KinematicErrors, Robot};
use tcpcal::touchlog::{TouchKind, TouchLogBuilder, TouchRow, format_touch_log};

/// The touch log a controller with the nominal model would write for `problem`'s touches
/// on one station: flange poses from the nominal forward kinematics of the recorded joints.
pub fn log_text(robot: &Robot, problem: &Problem, rho_mm: f64) -> String {
    let mut b = TouchLogBuilder::new();
    for o in &problem.observations {
        let f = robot.nominal.forward(&o.joints);
        let mut row = TouchRow::pose(f.translation, f.rotation);
        row.joints = Some(std::array::from_fn(|i| o.joints[i]));
        b.push_at(
            &problem.styli[o.stylus],
            &problem.groups[o.group].label,
            &problem.stations[o.station],
            TouchKind::Sphere,
            row,
        )
        .expect("consistent rows");
    }
    let log = b.finish().expect("a log");
    let distances: String = problem
        .distances
        .iter()
        .map(|d| {
            format!(
                "# station_distance_mm.{}.{}={}\n",
                problem.stations[d.a],
                problem.stations[d.b],
                to_mm(d.distance)
            )
        })
        .collect();
    format!(
        "# sphere_radius_mm=12.5\n# ball_radius_mm.s1={}\n{distances}{}",
        rho_mm - 12.5,
        format_touch_log(&log)
    )
}

fn one_station_log(arm: &Arm, truth: KinematicErrors) -> (Robot, String) {
    let model = load(arm.file);
    let robot = Robot::with_errors(model, truth);
    let mut d = design(arm, 16, false);
    d.stations.truncate(1);
    let p = exact_touches(&robot, &d, RadiusMode::Free).expect("reachable");
    let text = log_text(&robot, &p, to_mm(d.rho));
    (robot, text)
}

#[test]
fn identify_reports_the_model_in_json_and_writes_a_urdf_that_robot_fk_reads() {
    let arm = &arms()[0];
    let mut errors = KinematicErrors::default();
    errors.joint_zero_offset_rad[1] = deg(0.03);
    errors.origin_translation_m[2].x = mm(0.2);
    let (_, log) = one_station_log(arm, errors);
    let dir = temp_dir("identify-cli");
    let path = dir.join("touches.csv");
    std::fs::write(&path, log).unwrap();
    let urdf = dir.join("identified.urdf");
    let robot = robot_path("ur10e.urdf");
    let o = tcpcal(&[
        "identify",
        path.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
        "--json",
        "--out-urdf",
        urdf.to_str().unwrap(),
    ]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}{out}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["scale"], "held_nominal");
    // The held scale is in no stated uncertainty: the TCP's is unknown (null).
    assert!(v["styli"][0]["std_mm"].is_null(), "{}", v["styli"][0]);
    assert!(v["rms_residual_mm"].as_f64().unwrap() < 1e-9);
    let params = v["parameters"].as_array().unwrap();
    assert_eq!(params.len(), 42);
    let zero2 = params
        .iter()
        .find(|p| p["name"] == "shoulder_lift_joint.zero_offset")
        .unwrap();
    assert_eq!(zero2["unit"], "deg");
    assert!(!v["unidentifiable"].as_array().unwrap().is_empty());
    assert_eq!(v["styli"][0]["name"], "s1");
    assert!(v["stations"][0]["center_mm"].is_array());
    // The written URDF is the identified model: robot fk through it equals the model the
    // JSON describes, and a UR also gets its kinematics YAML.
    assert!(dir.join("identified.kinematics.yaml").exists());
    let model = load(arm.file);
    let mut values = [0.0; 42];
    for (j, p) in params.iter().enumerate() {
        let f = tcpcal::identification::parameters::KinematicParameter::at(j).to_unit();
        values[j] = p["value"].as_f64().unwrap() / f;
    }
    let chain = tcpcal::identification::parameters::from_vector(&values).apply(&model.chain);
    let q = [10.0, -80.0, 70.0, -100.0, -85.0, 30.0];
    let o = tcpcal(&[
        "robot",
        "fk",
        urdf.to_str().unwrap(),
        "--joints-deg",
        &q.map(|x| x.to_string()).join(","),
        "--json",
    ]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let fk: serde_json::Value = serde_json::from_str(&out).unwrap();
    let expected = chain.forward(&tcpcal::robot::Joints::from_fn(|i, _| deg(q[i])));
    for k in 0..3 {
        let got = fk["position_mm"][k].as_f64().unwrap();
        assert!(
            (got - to_mm(expected.translation[k])).abs() < 1e-6,
            "{got} vs {expected:?}"
        );
    }
}

#[test]
fn identify_text_names_which_tcp_goes_in_the_controller() {
    let (_, log) = one_station_log(&arms()[0], KinematicErrors::default());
    let dir = temp_dir("identify-text");
    let path = dir.join("touches.csv");
    std::fs::write(&path, log).unwrap();
    let o = tcpcal(&["identify", path.to_str().unwrap(), "--robot", "ur10e"]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        out.contains("controller's tool table (nominal model)"),
        "{out}"
    );
    assert!(out.contains("Not identifiable from these touches"));
    assert!(out.contains("overall scale: unidentified"));
}

#[test]
fn identify_bad_input_exits_2_with_a_clear_message() {
    let dir = temp_dir("identify-bad");
    // No joints.
    let no_joints = dir.join("no-joints.csv");
    std::fs::copy(crate::util::data("one-stylus-exact-rotvec.csv"), &no_joints).unwrap();
    let o = tcpcal(&["identify", no_joints.to_str().unwrap(), "--robot", "ur10e"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg"),
        "{err}"
    );
    // A group with too few touches.
    let (_, log) = one_station_log(&arms()[0], KinematicErrors::default());
    let mut lines: Vec<&str> = log.lines().collect();
    let header = lines.iter().position(|l| l.starts_with("stylus")).unwrap();
    lines.drain(header + 1..header + 3);
    let short = dir.join("short.csv");
    std::fs::write(&short, lines.join("\n")).unwrap();
    let o = tcpcal(&["identify", short.to_str().unwrap(), "--robot", "ur10e"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err.contains("has 3 touches; identification needs at least 4"),
        "{err}"
    );
    // A URDF that is not a six-joint arm.
    let five = dir.join("five.urdf");
    let text5 = std::fs::read_to_string(robot_path("ur10e.urdf"))
        .unwrap()
        .replace("type=\"revolute\"", "type=\"fixed\"");
    std::fs::write(&five, text5).unwrap();
    let path = dir.join("touches.csv");
    std::fs::write(&path, log).unwrap();
    let o = tcpcal(&[
        "identify",
        path.to_str().unwrap(),
        "--robot",
        five.to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("five.urdf"), "{err}");
}

#[test]
fn identify_reads_stations_and_known_distances_from_the_log() {
    let arm = &arms()[0];
    let model = load(arm.file);
    let mut truth = KinematicErrors::default();
    truth.joint_zero_offset_rad[2] = deg(0.02);
    truth.origin_translation_m[3].x = mm(0.25);
    let robot = Robot::with_errors(model, truth);
    let d = design(arm, 10, true);
    let p = exact_touches(&robot, &d, RadiusMode::Free).expect("reachable");
    let dir = temp_dir("identify-stations");
    let path = dir.join("touches.csv");
    let log = log_text(&robot, &p, to_mm(d.rho));
    assert!(log.contains("station") && log.contains("# station_distance_mm.1.2="));
    std::fs::write(&path, log).unwrap();
    let o = tcpcal(&[
        "identify",
        path.to_str().unwrap(),
        "--robot",
        "ur10e",
        "--json",
    ]);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["scale"], "identified");
    let stations = v["stations"].as_array().unwrap();
    assert_eq!(stations.len(), 3);
    for (s, station) in stations.iter().enumerate() {
        for k in 0..3 {
            let got = station["center_mm"][k].as_f64().unwrap();
            assert!(
                (got - to_mm(arm.stations[s][k])).abs() < 1e-6,
                "station {s}: {got}"
            );
        }
    }
    let zero3 = v["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "elbow_joint.zero_offset")
        .unwrap()
        .clone();
    assert!(
        (zero3["value"].as_f64().unwrap() - 0.02).abs() < 1e-9,
        "{zero3}"
    );
}
