//! Robots: URDF loading, forward kinematics against the D-H formula, Jacobian, inverse
//! kinematics round trips (closed form and damped least squares), the error model.

use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::{Path, PathBuf};
use tcpcal::math::Vec6;
use tcpcal::math::{Mat3, Vec3, abc_to_matrix, deg, mm, rot_x, rot_z, rotation_angle_between};
use tcpcal::robot::{
    BranchFilter, ChainEnds, DlsOptions, IkError, Joints, KinematicErrorModel, KinematicErrors,
    Pose, Robot, RobotModel, UrGeometry, load_urdf_file, load_urdf_str, solve_dls,
    solve_ur_within_limits,
};

pub fn robot_path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(file)
}

pub fn load(file: &str) -> RobotModel {
    load_urdf_file(&robot_path(file), &ChainEnds::default()).expect("shipped URDF loads")
}

/// Standard D-H: `Π Rz(θi)·Tz(di)·Tx(ai)·Rx(αi)`.
fn dh_forward(d: [f64; 6], a: [f64; 6], alpha: [f64; 6], q: &Joints) -> Pose {
    let mut t = Pose::identity();
    for i in 0..6 {
        t = t
            * Pose::from_rotation(rot_z(q[i]))
            * Pose::from_translation(Vec3::new(a[i], 0.0, d[i]))
            * Pose::from_rotation(rot_x(alpha[i]));
    }
    t
}

const ALPHA: [f64; 6] = [FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, -FRAC_PI_2, 0.0];
const UR10E_D: [f64; 6] = [0.1807, 0.0, 0.0, 0.17415, 0.11985, 0.11655];
const UR10E_A: [f64; 6] = [0.0, -0.6127, -0.57155, 0.0, 0.0, 0.0];
const UR5E_D: [f64; 6] = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996];
const UR5E_A: [f64; 6] = [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0];

fn pose_gap(a: &Pose, b: &Pose) -> (f64, f64) {
    (
        (a.translation - b.translation).norm(),
        rotation_angle_between(&a.rotation, &b.rotation),
    )
}

fn joints_strategy(range: f64) -> impl Strategy<Value = Joints> {
    proptest::array::uniform6(-range..range).prop_map(Joints::from)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn ur10e_and_ur5e_forward_kinematics_equal_the_dh_formula(q in joints_strategy(2.0 * PI)) {
        for (file, d, a) in [("ur10e.urdf", UR10E_D, UR10E_A), ("ur5e.urdf", UR5E_D, UR5E_A)] {
            let chain = load(file).chain;
            let (dp, dr) = pose_gap(&chain.forward(&q), &dh_forward(d, a, ALPHA, &q));
            prop_assert!(dp < mm(1e-9), "{file}: position differs by {dp} m");
            prop_assert!(dr < 1e-12, "{file}: rotation differs by {dr} rad");
        }
    }

    #[test]
    fn a_point_carried_through_the_chain_is_the_flange_pose_applied_to_it(
        q in joints_strategy(2.0 * PI),
        point in proptest::array::uniform3(-0.5..0.5f64),
    ) {
        let point = Vec3::from(point);
        for file in ["ur10e.urdf", "kr6_r900_sixx.urdf"] {
            let chain = load(file).chain;
            let by_pose = chain.forward(&q).transform_point(&point);
            let gap = (chain.forward_point(&q, &point) - by_pose).norm();
            prop_assert!(gap < 1e-15, "{file}: the point differs by {gap} m");
        }
    }

    #[test]
    fn every_closed_form_branch_reproduces_the_pose(q in joints_strategy(PI)) {
        for file in ["ur10e.urdf", "ur5e.urdf"] {
            let chain = load(file).chain;
            let geometry = UrGeometry::from_chain(&chain).expect("UR structure recognised");
            let target = chain.forward(&q);
            let all = geometry.solve_all(&target, q[5]);
            prop_assert!(all.count >= 1);
            let mut found_original = false;
            for s in all.as_slice() {
                let (dp, dr) = pose_gap(&chain.forward(s), &target);
                prop_assert!(dp < 1e-9 && dr < 1e-9, "{file}: branch {s:?} misses by {dp} m, {dr} rad");
                let same = (0..6).all(|i| tcpcal::robot::ik_ur::wrap_angle(s[i] - q[i]).abs() < 1e-6);
                found_original |= same;
            }
            prop_assert!(found_original, "{file}: the generating joints are not among the branches");
        }
    }

    #[test]
    fn ik_of_fk_returns_the_joints_and_fk_of_ik_returns_the_pose(q in joints_strategy(PI)) {
        let chain = load("ur10e.urdf").chain;
        let geometry = UrGeometry::from_chain(&chain).expect("UR");
        let target = chain.forward(&q);
        let best = solve_ur_within_limits(&geometry, &chain, &target, &q).expect("reachable");
        let back = best.joints[0];
        prop_assert!((back - q).amax() < 1e-9, "IK∘FK: {back:?} vs {q:?}");
        // FK∘IK from a distant seed: another branch, the same pose.
        let far = best.joints[best.count - 1];
        let (dp, dr) = pose_gap(&chain.forward(&far), &target);
        prop_assert!(dp < 1e-9 && dr < 1e-9);
    }

    #[test]
    fn damped_least_squares_round_trips_on_the_kuka(
        q in proptest::array::uniform6(-1.5f64..1.5).prop_map(Joints::from),
        dq in proptest::array::uniform6(-0.05f64..0.05).prop_map(Joints::from),
    ) {
        let chain = load("kr6_r900_sixx.urdf").chain;
        let mut q = chain.clamp_to_limits(&q);
        q[4] = if q[4].abs() < 0.05 { 0.05f64.copysign(q[4]) } else { q[4] };
        // Stay clear of the stretched-elbow singularity, where the two elbow branches meet
        // and a seed 0.05 rad away may legitimately converge to the other one.
        let stretched = 0.035f64.atan2(0.420);
        prop_assume!((q[2] - stretched).abs() > 0.15);
        // ... and of the shoulder singularity, the wrist centre on the A1 axis.
        let wrist = chain.joint_frames(&q)[4].translation;
        prop_assume!(wrist.x.hypot(wrist.y) > 0.05);
        let target = chain.forward(&q);
        let solved = solve_dls(&chain, &target, &(q + dq), &DlsOptions::default())
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
        let (dp, dr) = pose_gap(&chain.forward(&solved), &target);
        prop_assert!(dp < 1e-9 && dr < 1e-9, "FK∘IK misses by {dp} m, {dr} rad");
        prop_assert!((solved - q).amax() < 1e-6, "IK∘FK: {solved:?} vs {q:?}");
    }

    #[test]
    fn jacobian_matches_finite_differences(q in joints_strategy(PI)) {
        for file in ["ur10e.urdf", "kr6_r900_sixx.urdf"] {
            let chain = load(file).chain;
            let (pose, jac) = chain.forward_with_jacobian(&q);
            let h = 1e-6;
            for i in 0..6 {
                let mut qp = q;
                qp[i] += h;
                let mut qm = q;
                qm[i] -= h;
                let (p, m) = (chain.forward(&qp), chain.forward(&qm));
                let v = (p.translation - m.translation) / (2.0 * h);
                let w = tcpcal::robot::pose::rotation_log(&(p.rotation * m.rotation.transpose())) / (2.0 * h);
                let numeric = Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z);
                prop_assert!((jac.column(i) - numeric).amax() < 1e-7, "{file} column {i}");
            }
            prop_assert!((pose.translation - chain.forward(&q).translation).norm() < 1e-15);
        }
    }
}

#[test]
fn kuka_zero_pose_flange_is_the_sum_of_its_joint_origins() {
    let chain = load("kr6_r900_sixx.urdf").chain;
    let flange = chain.forward(&Joints::zeros());
    let expected = Vec3::new(0.025 + 0.455 + 0.420 + 0.080, 0.0, 0.400 + 0.035);
    assert!(
        (flange.translation - expected).norm() < 1e-12,
        "{:?}",
        flange.translation
    );
    // Flange z points out of the wrist, along base +x.
    assert!((flange.rotation.column(2) - Vec3::x()).norm() < 1e-12);
    assert!(UrGeometry::from_chain(&chain).is_none());
}

#[test]
fn closed_form_near_the_wrist_singularity_and_at_joint_limits() {
    let chain = load("ur10e.urdf").chain;
    let geometry = UrGeometry::from_chain(&chain).expect("UR");
    let two_pi = 2.0 * PI;
    for q in [
        Joints::from([0.3, -1.2, 1.4, -0.7, 1e-9, 0.4]),
        Joints::from([0.3, -1.2, 1.4, -0.7, 0.0, 0.4]),
        Joints::from([0.3, -1.2, 1.4, -0.7, 1e-5, 0.4]),
        Joints::from([two_pi, -1.0, 1.0, -two_pi, 0.8, two_pi]),
        Joints::from([-two_pi, -1.0, 1.0, two_pi, -0.8, -two_pi]),
    ] {
        let target = chain.forward(&q);
        let all = solve_ur_within_limits(&geometry, &chain, &target, &q).expect("reachable");
        for s in all.as_slice() {
            assert!(chain.within_limits(s), "{s:?} outside limits");
            let (dp, dr) = pose_gap(&chain.forward(s), &target);
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "{q:?}: branch {s:?} misses by {dp} m {dr} rad"
            );
        }
        let (dp, dr) = pose_gap(&chain.forward(&all.joints[0]), &target);
        assert!(dp < 1e-9 && dr < 1e-9);
    }
}

#[test]
fn dls_at_joint_limits_and_near_the_wrist_singularity() {
    let chain = load("kr6_r900_sixx.urdf").chain;
    let mut at_limits = Joints::from([0.2, -0.5, 0.3, 0.1, 0.7, 0.4]);
    at_limits[1] = chain.upper_rad[1];
    at_limits[5] = chain.lower_rad[5];
    for q in [at_limits, Joints::from([0.2, -1.0, 0.5, 0.3, 1e-4, 0.2])] {
        let target = chain.forward(&q);
        let seed = q + Joints::from_element(0.02);
        let solved = solve_dls(&chain, &target, &seed, &DlsOptions::default())
            .unwrap_or_else(|e| panic!("{q:?}: {e}"));
        assert!(chain.within_limits(&solved));
        let (dp, dr) = pose_gap(&chain.forward(&solved), &target);
        assert!(dp < 1e-9 && dr < 1e-9, "{q:?}: misses by {dp} m {dr} rad");
    }
}

#[test]
fn unreachable_targets_are_errors_that_say_so() {
    let ur = load("ur10e.urdf").chain;
    let geometry = UrGeometry::from_chain(&ur).expect("UR");
    let far = Pose::from_translation(Vec3::new(3.0, 0.0, 0.5));
    let err = solve_ur_within_limits(&geometry, &ur, &far, &Joints::zeros()).unwrap_err();
    assert!(matches!(err, IkError::Unreachable { .. }), "{err}");
    assert!(err.to_string().contains("unreachable"));
    let kuka = load("kr6_r900_sixx.urdf").chain;
    let err = solve_dls(&kuka, &far, &Joints::zeros(), &DlsOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            IkError::Unreachable { .. } | IkError::Singular { .. } | IkError::JointLimit { .. }
        ),
        "{err}"
    );
}

/// The paper's sphere centre and main stylus, four Table 1 orientations.
pub const PAPER_SPHERE_CENTRE_MM: [f64; 3] = [245.1135, 907.839, 284.0553];
/// The paper's main stylus TCP (Table 2 mean), flange frame.
pub const PAPER_MAIN_TCP_MM: [f64; 3] = [-1.870, -0.023, 389.313];
/// Table 1, A, B, C in degrees.
pub const PAPER_TABLE1_ABC_DEG: [[f64; 3]; 4] = [
    [-180.0, 0.0, -180.0],
    [0.0, 0.0, -180.0],
    [-180.0, 0.0, 180.0],
    [-180.0, 0.0, 90.0],
];

pub fn paper_flange_poses() -> Vec<Pose> {
    let c = Vec3::from(PAPER_SPHERE_CENTRE_MM) * 1e-3;
    let t = Vec3::from(PAPER_MAIN_TCP_MM) * 1e-3;
    PAPER_TABLE1_ABC_DEG
        .iter()
        .map(|abc| {
            let r: Mat3 = abc_to_matrix(deg(abc[0]), deg(abc[1]), deg(abc[2]));
            Pose::new(r, c - r * t)
        })
        .collect()
}

#[test]
fn ur10e_reaches_the_paper_sphere_in_all_four_table1_orientations() {
    let robot = Robot::new(load("ur10e.urdf"));
    let seed = Joints::from([
        deg(90.0),
        deg(-90.0),
        deg(90.0),
        deg(-90.0),
        deg(-90.0),
        0.0,
    ]);
    for (i, target) in paper_flange_poses().iter().enumerate() {
        let q = robot
            .inverse_nominal(target, &seed)
            .unwrap_or_else(|e| panic!("orientation {}: {e}", i + 1));
        let (dp, dr) = pose_gap(&robot.nominal.forward(&q), target);
        assert!(dp < 1e-9 && dr < 1e-9);
    }
}

#[test]
fn kinematic_errors_move_the_true_robot_and_not_the_nominal() {
    let model = load("ur10e.urdf");
    let same = Robot::new(model.clone());
    assert_eq!(same.nominal, same.truth);
    let mut errors = KinematicErrors::default();
    errors.origin_translation_m[1] = Vec3::new(0.0, 0.0, 1e-3);
    errors.joint_zero_offset_rad[0] = deg(0.1);
    let robot = Robot::with_errors(model, errors);
    let q = Joints::from([0.1, -1.0, 1.2, -0.5, 1.1, 0.3]);
    let nominal = robot.nominal.forward(&q);
    let truth = robot.truth.forward(&q);
    assert!((nominal.translation - same.nominal.forward(&q).translation).norm() < 1e-15);
    let gap = (truth.translation - nominal.translation).norm();
    assert!(gap > 1e-3 && gap < 5e-3, "gap {gap} m");
    // Joint 1's zero offset alone is a rotation of the whole arm about base z.
    let mut only_zero = KinematicErrors::default();
    only_zero.joint_zero_offset_rad[0] = deg(0.1);
    let turned = only_zero.apply(&robot.nominal).forward(&q);
    let expected = rot_z(deg(0.1)) * nominal.translation;
    assert!((turned.translation - expected).norm() < 1e-12);
}

#[test]
fn error_model_reads_toml_and_draws_reproducibly() {
    let model: KinematicErrorModel = toml::from_str(
        r#"
        origin_translation_mm = { normal = { mean = 0.0, std = 0.3 } }
        origin_rotation_deg = { uniform = { low = -0.01, high = 0.01 } }
        joint_zero_offset_deg = { fixed = 0.05 }
        "#,
    )
    .expect("parses");
    model.validate().expect("valid");
    use rand::SeedableRng;
    let mut a = rand::rngs::StdRng::seed_from_u64(7);
    let mut b = rand::rngs::StdRng::seed_from_u64(7);
    let (ea, eb) = (model.draw(&mut a), model.draw(&mut b));
    assert_eq!(ea, eb);
    assert!(
        ea.joint_zero_offset_rad
            .iter()
            .all(|v| (v - deg(0.05)).abs() < 1e-15)
    );
    assert!(ea.origin_rotation_rad.iter().all(|v| v.amax() <= deg(0.01)));
    assert!(ea.origin_translation_m.iter().any(|v| v.norm() > 0.0));
    let bad: Result<KinematicErrorModel, _> =
        toml::from_str("origin_translation_m = { fixed = 1.0 }");
    assert!(bad.is_err(), "unknown keys are rejected");
    let negative: KinematicErrorModel =
        toml::from_str("origin_rotation_deg = { normal = { mean = 0.0, std = -1.0 } }")
            .expect("parses");
    assert_eq!(negative.validate().unwrap_err().0, "origin_rotation_deg");
}

const TWO_LINK_HEAD: &str = r#"<?xml version="1.0"?><robot name="t">"#;

fn joint_xml(name: &str, kind: &str, parent: &str, child: &str, limit: bool) -> String {
    let limit = if limit {
        r#"<limit lower="-3" upper="3" effort="0" velocity="1"/>"#
    } else {
        ""
    };
    format!(
        r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
           <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>{limit}</joint>"#
    )
}

fn six_joint_urdf(edit: impl Fn(usize) -> (String, bool)) -> String {
    let mut s = String::from(TWO_LINK_HEAD);
    for i in 0..=6 {
        s += &format!(r#"<link name="l{i}"/>"#);
    }
    for i in 0..6 {
        let (kind, limit) = edit(i);
        s += &joint_xml(
            &format!("j{}", i + 1),
            &kind,
            &format!("l{i}"),
            &format!("l{}", i + 1),
            limit,
        );
    }
    s + "</robot>"
}

fn load_error(text: &str) -> String {
    match load_urdf_str(text, Path::new("bad.urdf"), &ChainEnds::default()) {
        Ok(_) => panic!("loaded a bad URDF"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_generic_six_joint_chain_loads() {
    let text = six_joint_urdf(|_| ("revolute".into(), true));
    let model = load_urdf_str(&text, Path::new("ok.urdf"), &ChainEnds::default()).expect("loads");
    assert_eq!(model.base_link, "l0");
    assert_eq!(model.flange_link, "l6");
    let flange = model.chain.forward(&Joints::zeros());
    assert!((flange.translation - Vec3::new(0.0, 0.0, 0.6)).norm() < 1e-12);
}

#[test]
fn malformed_urdfs_give_clear_errors() {
    let missing = load_urdf_file(Path::new("/nonexistent/robot.urdf"), &ChainEnds::default())
        .unwrap_err()
        .to_string();
    assert!(missing.contains("/nonexistent/robot.urdf"), "{missing}");

    let xml = load_error("<robot name='x'><link name='a'></robot");
    assert!(
        xml.contains("bad.urdf") && xml.contains("not a valid URDF"),
        "{xml}"
    );

    let no_limit = load_error(&six_joint_urdf(|i| ("revolute".into(), i != 3)));
    assert!(
        no_limit.contains("j4") && no_limit.contains("limit"),
        "{no_limit}"
    );

    let prismatic = load_error(&six_joint_urdf(|i| {
        (if i == 2 { "prismatic" } else { "revolute" }.into(), true)
    }));
    assert!(
        prismatic.contains("j3") && prismatic.contains("not supported"),
        "{prismatic}"
    );

    let five = load_error(&six_joint_urdf(|i| {
        (if i == 5 { "fixed" } else { "revolute" }.into(), true)
    }));
    assert!(five.contains("5 revolute joints"), "{five}");

    let mut branched = six_joint_urdf(|_| ("revolute".into(), true));
    branched = branched.replace(
        "</robot>",
        &format!(
            r#"<link name="side"/>{}</robot>"#,
            joint_xml("jside", "fixed", "l2", "side", false)
        ),
    );
    let err = load_error(&branched);
    assert!(err.contains("branches") && err.contains("l2"), "{err}");
    // Naming the flange resolves the branch.
    let ends = ChainEnds {
        base_link: None,
        flange_link: Some("l6".into()),
    };
    assert!(load_urdf_str(&branched, Path::new("b.urdf"), &ends).is_ok());

    let dangling =
        six_joint_urdf(|_| ("revolute".into(), true)).replace(r#"<link name="l3"/>"#, "");
    let err = load_error(&dangling);
    assert!(err.contains("l3") && err.contains("not declared"), "{err}");

    let ends = ChainEnds {
        base_link: None,
        flange_link: Some("tool0".into()),
    };
    let err = load_urdf_str(
        &six_joint_urdf(|_| ("revolute".into(), true)),
        Path::new("c.urdf"),
        &ends,
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("tool0"), "{err}");
}

#[test]
fn robot_fk_command_prints_the_dh_flange_pose() {
    use tcpcal::commands::robot::fk;
    let q_deg = [10.0, -80.0, 95.0, -100.0, -90.0, 30.0];
    let out = fk(&robot_path("ur10e.urdf"), &q_deg, true).expect("fk runs");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    let q = Joints::from_fn(|i, _| deg(q_deg[i]));
    let expected = dh_forward(UR10E_D, UR10E_A, ALPHA, &q);
    for i in 0..3 {
        let p = v["position_mm"][i].as_f64().expect("number");
        assert!((p - expected.translation[i] * 1e3).abs() < 1e-9, "{out}");
        for j in 0..3 {
            let r = v["rotation"][i][j].as_f64().expect("number");
            assert!((r - expected.rotation[(i, j)]).abs() < 1e-12);
        }
    }
    let text = fk(&robot_path("ur10e.urdf"), &q_deg, false).expect("fk runs");
    assert!(text.contains("mm") && text.contains("A, B, C"), "{text}");
}

#[test]
fn robot_ik_command_lists_branches_nearest_the_seed_first() {
    use tcpcal::commands::robot::ik;
    let q_deg = [10.0, -80.0, 95.0, -100.0, -90.0, 30.0];
    let q = Joints::from_fn(|i, _| deg(q_deg[i]));
    let pose = load("ur10e.urdf").chain.forward(&q).to_mm_abc_deg();
    let out = ik(&robot_path("ur10e.urdf"), &pose, Some(&q_deg), true).expect("ik runs");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["solver"], "closed-form");
    let solutions = v["solutions_deg"].as_array().expect("array");
    assert!(solutions.len() >= 2, "{out}");
    for (i, expected) in q_deg.iter().enumerate() {
        let got = solutions[0][i].as_f64().expect("number");
        assert!((got - expected).abs() < 1e-7, "{out}");
    }
    // The KUKA goes through damped least squares.
    let kq = [10.0, -60.0, 80.0, 20.0, 40.0, 10.0];
    let kpose = load("kr6_r900_sixx.urdf")
        .chain
        .forward(&Joints::from_fn(|i, _| deg(kq[i])))
        .to_mm_abc_deg();
    let seed = [12.0, -58.0, 78.0, 22.0, 38.0, 12.0];
    let out = ik(&robot_path("kr6_r900_sixx.urdf"), &kpose, Some(&seed), true).expect("ik runs");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON");
    assert_eq!(v["solver"], "damped-least-squares");
    for (i, expected) in kq.iter().enumerate() {
        assert!((v["solutions_deg"][0][i].as_f64().expect("number") - expected).abs() < 1e-6);
    }
}

#[test]
fn robot_commands_reject_bad_input_with_named_errors() {
    use tcpcal::commands::robot::{fk, ik};
    let ur = robot_path("ur10e.urdf");
    let e = fk(&ur, &[0.0; 5], false).unwrap_err().to_string();
    assert!(e.contains("--joints-deg") && e.contains("6 values"), "{e}");
    let e = fk(&ur, &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0], false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("not a finite"), "{e}");
    let e = fk(Path::new("/nonexistent.urdf"), &[0.0; 6], false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent.urdf"), "{e}");
    let e = ik(&ur, &[3000.0, 0.0, 0.0, 0.0, 0.0, 0.0], None, false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("--pose-mm-deg") && e.contains("unreachable"),
        "{e}"
    );
    let e = ik(
        &ur,
        &[500.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        Some(&[0.0; 2]),
        false,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("--seed-deg"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// Corrupting any part of a shipped URDF gives an error or a robot, never a panic.
    #[test]
    fn corrupted_urdfs_never_panic(start in 0usize..6000, len in 0usize..40, junk in "[0-9a-z<>/=\" .-]{0,12}") {
        let text = std::fs::read_to_string(robot_path("ur10e.urdf")).expect("readable");
        let start = start.min(text.len());
        let end = (start + len).min(text.len());
        if text.is_char_boundary(start) && text.is_char_boundary(end) {
            let corrupted = format!("{}{}{}", &text[..start], junk, &text[end..]);
            if let Ok(model) = load_urdf_str(&corrupted, Path::new("c.urdf"), &ChainEnds::default()) {
                let tool = tcpcal::tool::Tool::load(&super::world::tool_path()).expect("probe");
                let _ = tcpcal::world::World::new(Robot::new(model), tool, tcpcal::world::SceneConfig::paper());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// Round trips at the wrist singularity (sin θ5 ≈ 0) and at the ±360° limits.
    #[test]
    fn closed_form_round_trips_near_the_wrist_singularity_and_limits(
        q in joints_strategy(PI),
        theta5 in -1e-5f64..1e-5,
        at_limit in proptest::array::uniform6(proptest::bool::ANY),
    ) {
        let chain = load("ur10e.urdf").chain;
        let geometry = UrGeometry::from_chain(&chain).expect("UR");
        let mut q = q;
        q[4] = theta5;
        for i in 0..6 {
            if at_limit[i] && i != 4 {
                q[i] = if q[i] > 0.0 { chain.upper_rad[i] } else { chain.lower_rad[i] };
            }
        }
        let target = chain.forward(&q);
        let all = solve_ur_within_limits(&geometry, &chain, &target, &q)
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
        for s in all.as_slice() {
            prop_assert!(chain.within_limits(s));
            let (dp, dr) = pose_gap(&chain.forward(s), &target);
            prop_assert!(dp < 1e-9 && dr < 1e-9, "branch {s:?} misses by {dp} m, {dr} rad");
        }
    }

    /// Damped least squares near the KUKA's wrist singularity (0.06° ≤ |A5| ≤ 1.1°).
    /// Closer still (|A5| ≲ 1e-4 rad) the iteration converges only linearly and may stop
    /// with an `IkError::Singular` above the 1e-9 tolerance; the closed form has no
    /// such limit (see the UR property above).
    #[test]
    fn dls_round_trips_near_the_kuka_wrist_singularity(
        q in proptest::array::uniform6(-1.2f64..1.2).prop_map(Joints::from),
        theta5_magnitude in 1e-3f64..2e-2,
        theta5_negative in proptest::bool::ANY,
        dq in proptest::array::uniform6(-0.01f64..0.01).prop_map(Joints::from),
    ) {
        let chain = load("kr6_r900_sixx.urdf").chain;
        let mut q = chain.clamp_to_limits(&q);
        q[4] = if theta5_negative { -theta5_magnitude } else { theta5_magnitude };
        let stretched = 0.035f64.atan2(0.420);
        prop_assume!((q[2] - stretched).abs() > 0.15);
        let wrist = chain.joint_frames(&q)[4].translation;
        prop_assume!(wrist.x.hypot(wrist.y) > 0.05);
        let target = chain.forward(&q);
        let solved = solve_dls(&chain, &target, &(q + dq), &DlsOptions::default())
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
        let (dp, dr) = pose_gap(&chain.forward(&solved), &target);
        prop_assert!(dp < 1e-9 && dr < 1e-9, "misses by {dp} m, {dr} rad");
    }
}

#[test]
fn closed_form_handles_a_mounted_base_and_a_turned_flange() {
    let mut chain = load("ur5e.urdf").chain;
    chain.origins[0] = Pose::new(abc_to_matrix(0.3, -0.2, 0.1), Vec3::new(0.4, -0.1, 0.8));
    chain.flange.rotation = abc_to_matrix(0.0, 0.0, deg(45.0)) * chain.flange.rotation;
    let geometry = UrGeometry::from_chain(&chain).expect("still a UR structure");
    for q in [
        Joints::from([0.1, -1.0, 1.3, -0.4, 0.9, -2.0]),
        Joints::from([-2.5, -0.3, -1.9, 2.2, -1.4, 0.7]),
    ] {
        let target = chain.forward(&q);
        let all = solve_ur_within_limits(&geometry, &chain, &target, &q).expect("reachable");
        assert!(
            (all.joints[0] - q).amax() < 1e-9,
            "{:?} vs {q:?}",
            all.joints[0]
        );
        for s in all.as_slice() {
            let (dp, dr) = pose_gap(&chain.forward(s), &target);
            assert!(dp < 1e-9 && dr < 1e-9);
        }
    }
    // A flange offset off the z axis is not a UR structure.
    chain.flange.translation.x = 0.01;
    assert!(UrGeometry::from_chain(&chain).is_none());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The part of the last joint's error that commutes with its rotation (a shift of its
    /// origin along its axis, a turn about it) is indistinguishable from a TCP change:
    /// on a robot with only those errors, the true ball centre at every configuration is
    /// the nominal flange pose applied to `effective_tcp` exactly.
    #[test]
    fn the_effective_tcp_absorbs_the_last_joints_axial_errors(
        q in joints_strategy(PI),
        along_mm in -0.2f64..0.2,
        about_deg in -0.05f64..0.05,
        axial_tilt_deg in -0.05f64..0.05,
    ) {
        for file in ["ur10e.urdf", "kr6_r900_sixx.urdf"] {
            let model = load(file);
            let mut errors = KinematicErrors::default();
            let last = 5;
            errors.origin_translation_m[last] =
                model.chain.origins[last].rotation * Vec3::new(0.0, 0.0, mm(along_mm));
            errors.joint_zero_offset_rad[last] = deg(about_deg);
            errors.origin_rotation_rad[last] = Vec3::new(0.0, 0.0, deg(axial_tilt_deg));
            let robot = Robot::with_errors(model, errors);
            let tcp = Vec3::new(mm(-1.87), mm(-0.023), mm(389.313));
            let effective = robot.errors.effective_tcp(&robot.nominal, &tcp);
            let truth = robot.truth.forward(&q).transform_point(&tcp);
            let seen = robot.nominal.forward(&q).transform_point(&effective);
            prop_assert!((truth - seen).norm() < 1e-12, "{file}: {:e} m", (truth - seen).norm());
            prop_assert!((effective - tcp).norm() > 0.0 || (along_mm == 0.0 && about_deg == 0.0));
        }
    }
}

/// The nearest-branch search gives bit for bit the full closed form's first solution (or
/// its error): seeds near the solution, anywhere, at the wrist singularity and a
/// stretched elbow, with joint zero offsets, and with limits that cut branches off.
#[test]
fn the_nearest_closed_form_solution_is_the_full_solvers_first_bit_for_bit() {
    let ur = load("ur10e.urdf").chain;
    let mut offset = ur;
    offset.zero_offsets_rad = [1e-3, -2e-3, 5e-4, 0.0, -1e-3, 3e-3];
    let mut tight = ur;
    tight.lower_rad = [-1.0, -3.0, -2.5, -3.0, -2.0, -1.5];
    tight.upper_rad = [2.0, 0.2, 2.5, 1.0, 2.0, 4.0];
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move |lo: f64, hi: f64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * ((state >> 11) as f64 / (1u64 << 53) as f64)
    };
    let bits = |q: &Joints| q.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let mut compared = [0usize; 2];
    for chain in [ur, offset, tight] {
        let geometry = UrGeometry::from_chain(&chain).expect("UR");
        for case in 0..3000 {
            let mut q = Joints::from_fn(|i, _| uniform(-PI, PI) + if i == 1 { -1.0 } else { 0.0 });
            match case % 6 {
                3 => q[4] = uniform(-1e-6, 1e-6),
                4 => q[2] = uniform(-1e-5, 1e-5),
                _ => {}
            }
            let target = chain.forward(&q);
            let spread = [0.02, 0.3, 3.0, 7.0][case % 4];
            let seed = q + Joints::from_fn(|_, _| uniform(-spread, spread));
            let nearest =
                tcpcal::robot::nearest_ur_within_limits(&geometry, &chain, &target, &seed);
            match solve_ur_within_limits(&geometry, &chain, &target, &seed) {
                Ok(all) => {
                    let nearest = nearest.expect("the full solver has a solution");
                    assert_eq!(bits(&nearest), bits(&all.joints[0]), "{q:?} from {seed:?}");
                    compared[0] += 1;
                    // The first on one configuration (shoulder side, elbow and wrist signs).
                    let on = OneConfiguration {
                        geometry,
                        wanted: case % 8,
                    };
                    let first = all
                        .as_slice()
                        .iter()
                        .find(|s| on.solution(s, &all.wrist_point));
                    let found =
                        tcpcal::robot::nearest_ur_taken(&geometry, &chain, &target, &seed, &on);
                    assert_eq!(
                        found.map(|f| bits(&f)),
                        first.map(bits),
                        "{q:?} from {seed:?}"
                    );
                }
                Err(e) => {
                    assert_eq!(nearest.unwrap_err().to_string(), e.to_string());
                    compared[1] += 1;
                }
            }
        }
    }
    // Both outcomes were exercised (the tight limits reject some targets).
    assert!(compared[0] > 6000 && compared[1] > 0, "{compared:?}");
    let far = Pose::from_translation(Vec3::new(3.0, 0.0, 0.5));
    let geometry = UrGeometry::from_chain(&ur).expect("UR");
    let err = tcpcal::robot::nearest_ur_within_limits(&geometry, &ur, &far, &Joints::zeros());
    assert!(matches!(err, Err(IkError::Unreachable { .. })));
}

/// A configuration by its three signs (`wanted` = shoulder front + 2·elbow + 4·wrist).
struct OneConfiguration {
    geometry: UrGeometry,
    wanted: usize,
}

impl tcpcal::robot::BranchFilter for OneConfiguration {
    fn shoulder(&self, q1: f64, p5: &Vec3) -> bool {
        let q = Joints::from([q1, 0.0, 0.0, 0.0, 0.0, 0.0]);
        usize::from(self.geometry.shoulder_front(&q, p5)) == self.wanted % 2
    }
    fn wrist(&self, q5: f64) -> bool {
        usize::from(q5.sin() >= 0.0) == self.wanted / 4
    }
    fn solution(&self, q: &Joints, p5: &Vec3) -> bool {
        usize::from(self.geometry.shoulder_front(q, p5))
            + 2 * usize::from(q[2].sin() >= 0.0)
            + 4 * usize::from(q[4].sin() >= 0.0)
            == self.wanted
    }
}
