//! Joint compliance under gravity (issue 13, item 5): the shipped URDFs' `<inertial>`
//! data, the gravity moments against the potential energy, the sag of a hand-computable
//! pose, the contact solve's exactness with compliance on, and `[robot_compliance]`'s
//! validation.

use crate::util::{temp_dir, text};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use std::path::{Path, PathBuf};
use tcpcal::math::Vec3;
use tcpcal::probing::configuration::HeldPose;
use tcpcal::probing::procedure::TouchTarget;
use tcpcal::probing::streams::{CalibrationStreams, TrialStreams};
use tcpcal::probing::touch::{ProbingModels, simulate_touch, start_pose};
use tcpcal::robot::{
    ChainEnds, JOINT_COUNT, JointCompliance, Joints, Payload, Robot, RobotModel, load_urdf_str,
};
use tcpcal::scenario::Scenario;

const STANDARD_GRAVITY: f64 = 9.80665;

fn robots_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("robots")
}

fn urdf_text(name: &str) -> String {
    std::fs::read_to_string(robots_dir().join(format!("{name}.urdf"))).expect("shipped URDF")
}

fn load(name: &str) -> RobotModel {
    load_urdf_str(
        &urdf_text(name),
        Path::new(&format!("{name}.urdf")),
        &ChainEnds::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// URDF text with every `<inertial>…</inertial>` block removed.
fn without_inertials(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(start) = rest.find("<inertial>\n") {
        out.push_str(&rest[..start]);
        let end = rest[start..].find("</inertial>").expect("closed") + start;
        rest = &rest[end + "</inertial>".len()..];
    }
    out.push_str(rest);
    out
}

#[test]
fn shipped_urdfs_carry_their_link_masses_onto_the_moving_bodies() {
    // UR10e: UR's published link masses (robots/README.md), one per moving body; body 2's
    // centre of mass is UR's [0.38, 0, 0.158] in D-H frame 2, i.e. 0.6127 − 0.38 from the
    // shoulder axis along the arm.
    let ur10e = load("ur10e");
    let masses: Vec<f64> = ur10e.link_inertials.iter().map(|l| l.mass_kg).collect();
    assert_eq!(masses, [7.369, 13.051, 3.989, 2.1, 1.98, 0.615]);
    let bodies: Vec<usize> = ur10e.link_inertials.iter().map(|l| l.body).collect();
    assert_eq!(bodies, [1, 2, 3, 4, 5, 6]);
    let upper_arm = &ur10e.link_inertials[1];
    assert_eq!(upper_arm.link_name, "upper_arm_link");
    assert!((upper_arm.com_in_body - Vec3::new(-0.2327, 0.0, 0.158)).norm() < 1e-12);
    // UR5e likewise; KR 6: the ASSUMED split of 52 kg, the base's 13 kg not on a moving
    // body.
    let ur5e: f64 = load("ur5e").link_inertials.iter().map(|l| l.mass_kg).sum();
    assert!((ur5e - 17.7).abs() < 1e-9, "{ur5e}");
    let kr6 = load("kr6_r900_sixx");
    assert_eq!(kr6.link_inertials.len(), 6);
    let kr6_mass: f64 = kr6.link_inertials.iter().map(|l| l.mass_kg).sum();
    assert!((kr6_mass - 39.0).abs() < 1e-9, "{kr6_mass}");
}

#[test]
fn inertials_sit_where_the_urdf_puts_them_on_an_arm_with_non_z_axes() {
    // The KR 6's joint frames are turned to put its axes (−z, y, −x) on z; at zero joints
    // every URDF link frame is the base's orientation at the sum of the joint origins, so
    // link 2's centre of mass (0.2275, −0.06, 0) in its link frame is at (0.025 + 0.2275,
    // −0.06, 0.4) in the base. A mass on the flange link (after the fixed joint that turns
    // z along A6) rides on body 6: 0.1 m along flange z is +x of the base at zero joints.
    let text = urdf_text("kr6_r900_sixx").replace(
        "<link name=\"flange\"/>",
        "<link name=\"flange\"><inertial><origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>\
         <mass value=\"2.0\"/><inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" \
         iyz=\"0\" izz=\"0.001\"/></inertial></link>",
    );
    let model = load_urdf_str(&text, Path::new("kr6.urdf"), &ChainEnds::default()).unwrap();
    let frames = model.chain.joint_frames(&Joints::zeros());
    let at = |link: &str| {
        let l = model
            .link_inertials
            .iter()
            .find(|l| l.link_name == link)
            .unwrap_or_else(|| panic!("{link}"));
        (l.body, frames[l.body - 1].transform_point(&l.com_in_body))
    };
    let (body, p) = at("link_2");
    assert_eq!(body, 2);
    assert!((p - Vec3::new(0.2525, -0.06, 0.4)).norm() < 1e-12, "{p:?}");
    let (body, p) = at("flange");
    assert_eq!(body, 6);
    assert!((p - Vec3::new(1.08, 0.0, 0.435)).norm() < 1e-12, "{p:?}");
    // The base's mass loads no joint and is not kept.
    assert!(
        model
            .link_inertials
            .iter()
            .all(|l| l.link_name != "base_link")
    );
}

#[test]
fn a_urdf_without_inertials_loads_as_before() {
    let text = without_inertials(&urdf_text("ur10e"));
    assert!(!text.contains("<mass"));
    let bare = load_urdf_str(&text, Path::new("bare.urdf"), &ChainEnds::default()).unwrap();
    assert!(bare.link_inertials.is_empty());
    let full = load("ur10e");
    assert_eq!(bare.chain, full.chain);
    assert_eq!(bare.colliders, full.colliders);
}

#[test]
fn a_negative_mass_is_an_error_naming_the_link() {
    let text = urdf_text("ur10e").replace("<mass value=\"3.989\"/>", "<mass value=\"-3.989\"/>");
    let err = load_urdf_str(&text, Path::new("neg.urdf"), &ChainEnds::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("neg.urdf") && err.contains("forearm_link") && err.contains("mass"),
        "{err}"
    );
}

/// The potential energy `g·Σ m·z` of the arm's masses at joints `q`, joules.
fn potential_energy(model: &RobotModel, payload: &Payload, q: &Joints) -> f64 {
    let frames = model.chain.joint_frames(q);
    let mut v = 0.0;
    for l in &model.link_inertials {
        v += l.mass_kg * frames[l.body - 1].transform_point(&l.com_in_body).z;
    }
    let flange = model.chain.flange_from_frames(&frames);
    v += payload.mass_kg * flange.transform_point(&payload.com_in_flange).z;
    v * STANDARD_GRAVITY
}

#[test]
fn gravity_moments_are_minus_the_gradient_of_the_potential_energy() {
    // Mᵢ = −∂V/∂qᵢ at random poses of every shipped robot (central differences), with a
    // payload off the flange axis: checks the moments' sign, the axes (the KR 6 turns
    // several frames to put its axes on z) and the payload's frame.
    let payload = Payload {
        mass_kg: 3.0,
        com_in_flange: Vec3::new(0.02, -0.01, 0.15),
    };
    let mut rng = StdRng::seed_from_u64(5);
    for name in ["ur10e", "ur5e", "kr6_r900_sixx"] {
        let model = load(name);
        let c = JointCompliance::new(
            &model,
            &model.chain,
            [1e5; JOINT_COUNT],
            &payload,
            STANDARD_GRAVITY,
        );
        for _ in 0..20 {
            let q = Joints::from_fn(|_, _| rng.random_range(-3.0..3.0));
            let m = c.gravity_moments(&model.chain, &q);
            let h = 1e-6;
            for i in 0..JOINT_COUNT {
                let mut up = q;
                up[i] += h;
                let mut down = q;
                down[i] -= h;
                let dv = (potential_energy(&model, &payload, &up)
                    - potential_energy(&model, &payload, &down))
                    / (2.0 * h);
                assert!(
                    (m[i] + dv).abs() < 1e-6 * (1.0 + dv.abs()),
                    "{name} joint {}: M {} vs −dV/dq {}",
                    i + 1,
                    m[i],
                    -dv
                );
            }
        }
    }
}

#[test]
fn a_stretched_ur10e_with_only_a_payload_sags_by_m_g_l_over_k() {
    // At zero joints the UR10e reaches out horizontally along −x; with massless links and
    // a 10 kg payload at the flange origin the shoulder carries m·g·L with L the
    // horizontal distance from its axis to the flange (a2 + a3 = 1.18425 m), the elbow
    // m·g·(L − 0.6127): δq = m·g·L/k to first order, and the flange goes down.
    let mut model = load("ur10e");
    model.link_inertials.clear();
    let payload = Payload {
        mass_kg: 10.0,
        com_in_flange: Vec3::zeros(),
    };
    let k = [2e5, 3e5, 1.5e5, 5e4, 5e4, 5e4];
    let mut robot = Robot::new(model.clone());
    robot.compliance = Some(JointCompliance::new(
        &model,
        &model.chain,
        k,
        &payload,
        STANDARD_GRAVITY,
    ));
    let q = Joints::zeros();
    let flange = model.chain.forward(&q);
    let l = -flange.translation.x;
    assert!((l - 1.18425).abs() < 1e-9, "{l}");
    let mg = 10.0 * STANDARD_GRAVITY;
    let expected_2 = mg * l / k[1];
    let expected_3 = mg * (l - 0.6127) / k[2];
    let d = robot.deflection_at(&q).offsets.expect("compliance on");
    for (joint, got, want) in [(2, d[1].abs(), expected_2), (3, d[2].abs(), expected_3)] {
        assert!(
            (got - want).abs() < 0.01 * want,
            "joint {joint}: δq {got:e} rad vs m·g·L/k {want:e} rad"
        );
    }
    // The base joint's axis is vertical: gravity has no moment about it.
    assert!(d[0].abs() < 1e-15, "{}", d[0]);
    // The arm sags: the true flange is lower, by the shoulder's and elbow's turn times
    // their levers (to first order).
    let sag = flange.translation.z - robot.true_flange(&q).translation.z;
    let lever_sum = expected_2 * l + expected_3 * (l - 0.6127);
    assert!(sag > 0.0, "the flange rose by {:e} m", -sag);
    assert!(
        (sag - lever_sum).abs() < 0.01 * lever_sum,
        "sag {sag:e} m vs {lever_sum:e} m"
    );
}

#[test]
fn without_compliance_the_true_arm_is_the_rigid_truth_to_the_bit() {
    let robot = Robot::new(load("kr6_r900_sixx"));
    let q = Joints::from_fn(|i, _| 0.1 * i as f64 - 0.2);
    assert_eq!(robot.deflection_at(&q).offsets, None);
    assert_eq!(robot.true_flange(&q), robot.truth.forward(&q));
    assert_eq!(robot.true_frames(&q), robot.truth.joint_frames(&q));
}

/// A scenario from TOML text (shipped robots and tools by name).
fn scenario(text: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/test.toml");
    Scenario::from_toml_str(text, &path).unwrap_or_else(|e| panic!("{e}"))
}

const KINEMATIC_ERRORS: &str = "[robot.kinematic_errors]\n\
    origin_translation_mm = { normal = { mean = 0.0, std = 0.3 } }\n";

const COMPLIANCE: &str = "[robot_compliance]\n\
    joint_stiffness_nm_per_rad = [3e5, 3e5, 1.5e5, 5e4, 5e4, 5e4]\n\
    payload_kg = 2.0\npayload_com_mm = [0.0, 0.0, 120.0]\n";

/// UR10e with kinematic errors, and joint compliance when `compliant`.
fn ur10e(compliant: bool) -> Scenario {
    let compliance = if compliant { COMPLIANCE } else { "" };
    scenario(&format!("{KINEMATIC_ERRORS}{compliance}"))
}

#[test]
fn with_compliance_the_true_ball_of_a_simulated_touch_lies_on_the_sphere() {
    // The true ball at the refined contact, with the deflection computed afresh there,
    // is on the sphere to 1e-6 mm (a deflection frozen at the cast's contact estimate
    // leaves ~1.3e-6 mm: the refinement refreshes it at every step). The rigid truth at the same joints is not (the
    // sag moves it by micrometres or more), so a refinement that ignored the compliance
    // would fail here.
    let s = ur10e(true);
    let world = s.trial_world(&mut TrialStreams::new(3, 0).robot()).unwrap();
    assert!(world.robot.compliance.is_some());
    let models = ProbingModels::from(&s);
    let stylus = &world.tool.styli[0];
    let rho = world.scene.sphere_radius + stylus.ball_radius;
    let c = world.scene.sphere_center;
    let axis = (stylus.ball_center - stylus.stem_from).normalize();
    let mut seed = s.procedure.ik_seed;
    let mut rng = StdRng::seed_from_u64(1);
    let mut rigid_off = 0.0_f64;
    let mut touches = 0;
    for group in 0..s.procedure.orientations.len() {
        let targets: Vec<TouchTarget> = s.procedure.group_targets(group, &axis).collect();
        for target in targets {
            let touch = simulate_touch(
                &world,
                &models,
                0,
                &target,
                s.procedure.standoff,
                &mut seed,
                &mut rng,
            )
            .unwrap_or_else(|e| panic!("group {group} touch {}: {e}", target.index));
            let start = start_pose(&world, 0, &target, s.procedure.standoff);
            let contact = start.translated(&(target.direction * touch.contact_distance));
            let q = world.robot.inverse_nominal(&contact, &seed).unwrap();
            let ball = world
                .robot
                .true_flange(&q)
                .transform_point(&stylus.ball_center);
            let gap = (ball - c).norm() - rho;
            assert!(
                gap.abs() < 1e-9,
                "group {group} touch {}: the true ball is {:e} mm off the sphere",
                target.index,
                gap * 1e3
            );
            let rigid = world
                .robot
                .truth
                .forward(&q)
                .transform_point(&stylus.ball_center);
            rigid_off = rigid_off.max(((rigid - c).norm() - rho).abs());
            touches += 1;
        }
    }
    assert!(touches >= 20, "{touches}");
    assert!(
        rigid_off > 1e-6,
        "the compliance moved no ball: {rigid_off:e} m"
    );
}

#[test]
fn with_compliance_a_pin_alignment_puts_the_deflected_tip_on_the_pin() {
    // A noiseless operator jogs until the true tip is on the pin: the true tip is the
    // deflected arm's, to 1e-6 mm; the rigid truth at the same joints is off by the sag.
    let s = ur10e(true);
    let world = s.trial_world(&mut TrialStreams::new(3, 0).robot()).unwrap();
    let models = ProbingModels::from(&s);
    let t = world.tool.styli[0].ball_center;
    let mut rigid_off = 0.0_f64;
    for (i, rotation) in s.procedure.orientations.iter().enumerate() {
        let mut rng = CalibrationStreams::from_seed(11).alignment(0, i);
        let mut arm = HeldPose::at(s.procedure.ik_seed);
        let q = s
            .operator
            .align(&world, &models.noise, 0, rotation, &mut arm, &mut rng)
            .unwrap_or_else(|e| panic!("alignment {i}: {e}"))
            .joints;
        let tip = world.robot.true_flange(&q).transform_point(&t);
        let off = (tip - world.scene.pin_tip).norm();
        assert!(
            off < 1e-9,
            "alignment {i}: the tip is {:e} mm off the pin",
            off * 1e3
        );
        let rigid = world.robot.truth.forward(&q).transform_point(&t);
        rigid_off = rigid_off.max((rigid - world.scene.pin_tip).norm());
    }
    assert!(
        rigid_off > 1e-6,
        "the compliance moved no tip: {rigid_off:e} m"
    );
}

#[test]
fn compliance_changes_the_simulated_log_and_is_written_out_only_when_on() {
    let (on, off) = (ur10e(true), ur10e(false));
    assert!(off.robot.compliance.is_none());
    assert!(on.resolved_toml().contains("[robot_compliance]"));
    assert!(!off.resolved_toml().contains("robot_compliance"));
    // The resolved scenario loads again to the same compliance.
    let again = scenario(&on.resolved_toml());
    assert_eq!(again.robot.compliance, on.robot.compliance);
    let log = |s: &Scenario| {
        let streams = TrialStreams::new(9, 0);
        let world = s.trial_world(&mut streams.robot()).unwrap();
        crate::probing::simulate_in(&world, s, &streams.calibration(0))
            .unwrap()
            .log
    };
    let (a, b) = (log(&on), log(&off));
    assert_eq!(a.len(), b.len());
    let moved = (0..a.len())
        .map(|i| (a.positions[i] - b.positions[i]).norm())
        .fold(0.0, f64::max);
    assert!(
        moved > 1e-6,
        "compliance moved no recorded pose: {moved:e} m"
    );
    // Deterministic: the same seed gives the same log to the bit.
    assert_eq!(
        tcpcal::touchlog::format_touch_log(&a),
        tcpcal::touchlog::format_touch_log(&log(&on))
    );
}

#[test]
fn bad_robot_compliance_exits_2_naming_the_key() {
    let dir = temp_dir("bad-compliance");
    let bare = dir.join("bare.urdf");
    std::fs::write(&bare, without_inertials(&urdf_text("ur10e"))).unwrap();
    let k = "joint_stiffness_nm_per_rad = [3e5, 3e5, 1.5e5, 5e4, 5e4, 5e4]";
    for (name, body, needles) in [
        (
            "count",
            "joint_stiffness_nm_per_rad = [3e5, 3e5]".to_string(),
            vec![
                "robot_compliance.joint_stiffness_nm_per_rad",
                "6 values",
                "got 2",
            ],
        ),
        (
            "missing",
            "payload_kg = 1.0".to_string(),
            vec!["robot_compliance.joint_stiffness_nm_per_rad", "got 0"],
        ),
        (
            "soft",
            "joint_stiffness_nm_per_rad = [3e5, -3e5, 1.5e5, 5e4, 5e4, 5e4]".to_string(),
            vec!["joint_stiffness_nm_per_rad", "line 2", "joint 2"],
        ),
        (
            "payload",
            format!("{k}\npayload_kg = -1.0"),
            vec!["robot_compliance.payload_kg", "line 3"],
        ),
        (
            "com",
            format!("{k}\npayload_com_mm = [0.0, 0.0, 9000.0]"),
            vec!["robot_compliance.payload_com_mm", "5000"],
        ),
        (
            "gravity",
            format!("{k}\ngravity_mps2 = 0.0"),
            vec!["robot_compliance.gravity_mps2", "positive"],
        ),
        (
            "typo",
            format!("{k}\npayload_mass_kg = 1.0"),
            vec!["payload_mass_kg"],
        ),
    ] {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, format!("[robot_compliance]\n{body}\n")).unwrap();
        assert_exit_2(&dir, &path, name, &needles);
    }
    // Compliance on a robot without masses.
    let path = dir.join("no-inertials.toml");
    std::fs::write(
        &path,
        format!(
            "[robot]\nurdf = \"{}\"\n[robot_compliance]\n{k}\n",
            bare.display()
        ),
    )
    .unwrap();
    assert_exit_2(
        &dir,
        &path,
        "no inertials",
        &["robot_compliance", "bare.urdf", "no <inertial> data"],
    );
}

fn assert_exit_2(dir: &Path, scenario: &Path, name: &str, needles: &[&str]) {
    let export = dir.join("x.csv");
    let out = crate::util::tcpcal(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--export",
        export.to_str().unwrap(),
    ]);
    let (_, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: `{n}` not in {err}");
    }
    assert!(!export.exists(), "{name}: a results file was written");
}
