//! The arm's configuration: the three signs tell the inverse-kinematics branches apart,
//! a procedure keeps one configuration across its groups as a controller would, and a
//! configuration asked for per group is honoured and reported.

use crate::util::{tcpcal, temp_dir, text};
use rand::{RngExt, SeedableRng};
use std::path::Path;
use tcpcal::math::deg;
use tcpcal::probing::streams::TrialStreams;
use tcpcal::robot::{ArmConfiguration, Joints, Robot, solve_ur_within_limits};
use tcpcal::scenario::Scenario;

fn robot(file: &str) -> Robot {
    Robot::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("robots")
            .join(file),
    )
    .unwrap()
}

fn random_joints(rng: &mut rand::rngs::StdRng) -> Joints {
    Joints::from_fn(|_, _| rng.random_range(-3.0..3.0))
}

#[test]
fn the_three_signs_tell_the_eight_ur_branches_apart() {
    let r = robot("ur10e.urdf");
    let geometry = r.ur.unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut tested = 0;
    while tested < 300 {
        let q = random_joints(&mut rng);
        // Away from the singularities, where two branches meet.
        if q[2].sin().abs() < 0.1 || q[4].sin().abs() < 0.1 {
            continue;
        }
        let pose = r.nominal.forward(&q);
        let Ok(all) = solve_ur_within_limits(&geometry, &r.nominal, &pose, &q) else {
            continue;
        };
        if all.count != 8 {
            continue;
        }
        let configurations: Vec<ArmConfiguration> =
            all.as_slice().iter().map(|s| r.configuration(s)).collect();
        for (i, a) in configurations.iter().enumerate() {
            for b in &configurations[i + 1..] {
                assert_ne!(a, b, "two branches with one configuration at q = {q:?}");
            }
        }
        // The nearest solution is q itself, on q's configuration.
        assert!((all.joints[0] - q).amax() < 1e-9);
        assert_eq!(configurations[0], r.configuration(&q));
        tested += 1;
    }
}

#[test]
fn a_wrist_flip_changes_the_wrist_sign_only_on_a_spherical_wrist() {
    // (q4 + π, 2·q5* − q5, q6 + π) reaches the same flange pose on the other wrist
    // branch of a spherical wrist (the KUKA; a UR's wrist flip moves joints 2-4 too,
    // which the eight-branch test covers).
    let mut rng = rand::rngs::StdRng::seed_from_u64(6);
    for file in ["kr6_r900_sixx.urdf"] {
        let r = robot(file);
        let wrist = r.configuration_reference.wrist_aligned_rad;
        let mut tested = 0;
        while tested < 100 {
            let q = random_joints(&mut rng);
            if (q[4] - wrist).sin().abs() < 0.1 {
                continue;
            }
            let mut flipped = q;
            flipped[3] += std::f64::consts::PI;
            flipped[4] = 2.0 * wrist - q[4];
            flipped[5] += std::f64::consts::PI;
            let (a, b) = (r.nominal.forward(&q), r.nominal.forward(&flipped));
            assert!((a.translation - b.translation).amax() < 1e-9, "{file}");
            assert!((a.rotation - b.rotation).amax() < 1e-9, "{file}");
            let (ca, cb) = (r.configuration(&q), r.configuration(&flipped));
            assert_eq!(ca.shoulder_front, cb.shoulder_front, "{file}");
            assert_eq!(ca.elbow_positive, cb.elbow_positive, "{file}");
            assert_ne!(ca.wrist_positive, cb.wrist_positive, "{file}");
            tested += 1;
        }
    }
}

#[test]
fn moving_to_a_new_orientation_keeps_the_configuration_where_it_can() {
    // From every branch of one pose, a move to a pose turned 90° keeps that branch.
    let r = robot("ur10e.urdf");
    let geometry = r.ur.unwrap();
    let start = Joints::from([230.0_f64, -65.0, 100.0, -150.0, -60.0, 0.0].map(deg));
    let pose = r.nominal.forward(&start);
    let turned = tcpcal::robot::Pose::new(
        pose.rotation * tcpcal::math::rot_x(deg(90.0)),
        pose.translation,
    );
    let branches = solve_ur_within_limits(&geometry, &r.nominal, &pose, &start).unwrap();
    assert_eq!(branches.count, 8);
    for seed in branches.as_slice() {
        let (q, changed) = r.inverse_keeping_configuration(&turned, seed).unwrap();
        assert!(!changed);
        assert_eq!(r.configuration(&q), r.configuration(seed));
        let reached = r.nominal.forward(&q);
        assert!((reached.translation - turned.translation).amax() < 1e-9);
    }
}

const TABLE2_FLIP: &str = r#"
[procedure]
configuration = "per_group"
# Groups 1-3 on the default seed's configuration; group 4 on the branch the old
# nearest-to-the-seed choice took (shoulder and elbow flipped).
group_ik_seed_deg = [[90, -90, 90, -90, -90, 0], [90, -90, 90, -90, -90, 0], [90, -90, 90, -90, -90, 0], [80.1, -89.9, 226.9, -137.1, -99.9, 0]]
"#;

fn scenario(text: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_table2.toml");
    let base = std::fs::read_to_string(&path).unwrap();
    let base = match text.is_empty() {
        true => base,
        false => base.replace("[procedure]\n", &format!("{}\n", text.trim_start())),
    };
    Scenario::from_toml_str(&base, &path).unwrap_or_else(|e| panic!("{e}"))
}

/// The configuration of every recorded row's joints, per group label.
fn logged_configurations(s: &Scenario) -> Vec<(String, ArmConfiguration)> {
    let streams = TrialStreams::new(1, 0);
    let world = s.trial_world(&mut streams.robot()).unwrap();
    // The paper's scenario enables the pin: touches and alignments.
    let sim = crate::probing::simulate_in(&world, s, &streams.calibration(0)).unwrap();
    let joints = sim.log.joints.as_ref().expect("recorded joints");
    sim.log
        .groups
        .iter()
        .flat_map(|g| {
            joints[g.start..g.end].iter().map(|q| {
                (
                    g.label.clone(),
                    world.robot.configuration(&Joints::from(*q)),
                )
            })
        })
        .collect()
}

#[test]
fn the_paper_procedure_keeps_one_configuration_unless_asked_otherwise() {
    let kept = logged_configurations(&scenario(""));
    assert_eq!(kept.len(), 24); // 4 × 5 touches + 4 pin alignments
    assert!(kept.iter().all(|(_, c)| *c == kept[0].1), "{kept:?}");

    let flip = logged_configurations(&scenario(TABLE2_FLIP));
    let first = flip[0].1;
    for (label, c) in &flip {
        let in_group_4 = label == "4" || label == "pin4";
        assert_eq!(*c != first, in_group_4, "group {label}: {c:?}");
    }
}

#[test]
fn check_prints_each_group_configuration_and_warns_when_it_changes() {
    let dir = temp_dir("configuration-check");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_table2.toml");
    let flip = std::fs::read_to_string(&path)
        .unwrap()
        .replace("[procedure]\n", TABLE2_FLIP.trim_start())
        .replace(
            "../robots/",
            &format!("{}/robots/", env!("CARGO_MANIFEST_DIR")),
        )
        .replace(
            "../tools/",
            &format!("{}/tools/", env!("CARGO_MANIFEST_DIR")),
        );
    let file = dir.join("flip.toml");
    std::fs::write(&file, flip).unwrap();
    let o = tcpcal(&["check", file.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(
        out.contains("group 1: shoulder back, elbow +, wrist −"),
        "{out}"
    );
    assert!(out.contains("group 4: shoulder front"), "{out}");
    assert!(
        out.contains("warning: stylus `main` changes the arm's configuration at orientation 4"),
        "{out}"
    );
    // The shipped scenario keeps its configuration: no warning.
    let o = tcpcal(&["check", path.to_str().unwrap()]);
    let (out, _) = text(&o);
    assert!(o.status.success());
    assert!(!out.contains("warning"), "{out}");
}

#[test]
fn check_gives_kuka_status_and_turn() {
    let dir = temp_dir("configuration-kuka");
    let file = dir.join("kr6.toml");
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::write(
        &file,
        format!(
            "[robot]\nurdf = \"{root}/robots/kr6_r900_sixx.urdf\"\nik_seed_deg = [0.0, -90.0, 90.0, 0.0, 90.0, 0.0]\n[tool]\nfile = \"{root}/tools/paper_probe.toml\"\n[sphere]\ncenter_mm = [550.0, 0.0, 150.0]\n[pin]\ntip_mm = [500.0, 200.0, 200.0]\n"
        ),
    )
    .unwrap();
    let o = tcpcal(&["check", file.to_str().unwrap()]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("(KUKA Status 'B"), "{out}");
    assert!(out.contains("Turn 'B"), "{out}");
}

#[test]
fn robot_fk_and_ik_take_shipped_names_and_print_configurations() {
    // KUKA's usual configuration (A3 above the stretched arm, A5 > 0, basic area) is
    // Status 'B010'; Turn has a bit per negative axis (here A2).
    let o = tcpcal(&[
        "robot",
        "fk",
        "kr6_r900_sixx",
        "--joints-deg=0,-90,90,0,45,0",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert!(out.contains("Status 'B010', Turn 'B000010'"), "{out}");
    let o = tcpcal(&[
        "robot",
        "ik",
        "ur10e",
        "--pose-mm-deg=243.160635,497.631867,284.127920,-180,0,90",
        "--seed-deg=90,-90,90,-90,-90,0",
    ]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}{err}");
    assert_eq!(out.matches("(shoulder ").count(), 8, "{out}");
    assert!(
        out.contains("1: 80.117751, -89.888245, 226.939659"),
        "{out}"
    );
}
