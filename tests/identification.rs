//! Kinematic identification: the identification Jacobian against finite differences,
//! zero-noise exactness on three arms, the unidentifiable set found from the data, the
//! scale with and without a known distance.

use crate::robot::load;
use proptest::prelude::*;
use tcpcal::identification::parameters::{KINEMATIC_COUNT, from_vector, to_vector};
use tcpcal::identification::synthetic::{SyntheticDesign, exact_touches};
use tcpcal::identification::tool_point::tool_point;
use tcpcal::identification::{Identification, Problem, RadiusMode, ScaleStatus, identify};
use tcpcal::math::{Vec3, deg, mm};
use tcpcal::robot::{Joints, KinematicErrors, Robot, RobotModel};

/// Random errors: 0.3 mm, 0.02°, 0.05° (one draw per parameter from a fixed LCG, so the
/// tests need no random stream).
fn errors(seed: u64, translation_m: f64, rotation_rad: f64, offset_rad: f64) -> KinematicErrors {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut v = [0.0; KINEMATIC_COUNT];
    for (j, x) in v.iter_mut().enumerate() {
        let scale = match j % 7 {
            0..=2 => translation_m,
            3..=5 => rotation_rad,
            _ => offset_rad,
        };
        *x = scale * next();
    }
    from_vector(&v)
}

pub struct Arm {
    pub file: &'static str,
    pub stations: Vec<Vec3>,
    pub tcp: Vec3,
    pub ik_seed: Joints,
}

pub fn arms() -> Vec<Arm> {
    let seed_deg = |q: [f64; 6]| Joints::from_fn(|i, _| deg(q[i]));
    vec![
        Arm {
            file: "ur10e.urdf",
            stations: vec![
                Vec3::new(0.245, 0.908, 0.284),
                Vec3::new(-0.25, 0.75, 0.15),
                Vec3::new(0.55, 0.55, 0.35),
            ],
            tcp: Vec3::new(mm(-1.87), mm(-0.023), mm(389.313)),
            ik_seed: seed_deg([90.0, -90.0, 90.0, -90.0, -90.0, 0.0]),
        },
        Arm {
            file: "ur5e.urdf",
            stations: vec![
                Vec3::new(0.15, 0.45, 0.10),
                Vec3::new(-0.20, 0.40, 0.05),
                Vec3::new(0.35, 0.30, 0.15),
            ],
            tcp: Vec3::new(mm(1.0), mm(-2.0), mm(150.0)),
            ik_seed: seed_deg([90.0, -90.0, 90.0, -90.0, -90.0, 0.0]),
        },
        Arm {
            file: "kr6_r900_sixx.urdf",
            stations: vec![
                Vec3::new(0.55, 0.0, 0.15),
                Vec3::new(0.45, 0.30, 0.05),
                Vec3::new(0.50, -0.30, 0.25),
            ],
            tcp: Vec3::new(mm(1.0), mm(-2.0), mm(150.0)),
            ik_seed: seed_deg([0.0, -90.0, 90.0, 0.0, 90.0, 0.0]),
        },
    ]
}

pub fn design(arm: &Arm, orientations: usize, distances: bool) -> SyntheticDesign {
    SyntheticDesign {
        stations: arm.stations.clone(),
        rho: mm(12.5 + 3.0),
        tcps: vec![arm.tcp],
        orientations_per_station: orientations,
        touches_per_group: 5,
        ring_rad: deg(45.0),
        tilt_max_rad: deg(35.0),
        seed: 7,
        ik_seed: arm.ik_seed,
        distances: if distances {
            vec![(0, 1), (0, 2), (1, 2)]
        } else {
            vec![]
        },
    }
}

fn identified(model: &RobotModel, problem: &Problem) -> Identification {
    identify(&model.chain, &model.joint_names, problem).expect("identifies")
}

/// The largest distance between `a`, rigidly aligned onto `b` (Kabsch), and `b`.
pub fn rigid_gap(a: &[Vec3], b: &[Vec3]) -> f64 {
    tcpcal::study::identification_trial::rigid_residuals(a, b)
        .into_iter()
        .fold(0.0, f64::max)
}

/// Held-out configurations: the joints of another plan over other orientations.
pub fn held_out(robot: &Robot, arm: &Arm) -> Vec<Joints> {
    let mut d = design(arm, 8, false);
    d.seed = 1234;
    exact_touches(robot, &d, RadiusMode::Free)
        .expect("reachable")
        .observations
        .iter()
        .map(|o| o.joints)
        .collect()
}

/// The parameters a design holds (identified on the nominal robot).
fn held_by(model: &RobotModel, arm: &Arm) -> Vec<usize> {
    let p = exact_touches(
        &Robot::new(model.clone()),
        &design(arm, 12, true),
        RadiusMode::Free,
    )
    .expect("reachable");
    identified(model, &p)
        .parameters
        .iter()
        .filter(|p| p.held)
        .map(|p| p.index)
        .collect()
}

/// Identification of `truth` on `arm` from exact touches, and the identified model's largest
/// tool-point gap to the truth at held-out configurations after a rigid alignment (metres).
fn exact_run(
    arm: &Arm,
    truth: KinematicErrors,
    distances: bool,
    radius: RadiusMode,
) -> (Identification, f64) {
    let model = load(arm.file);
    let robot = Robot::with_errors(model.clone(), truth);
    let p = exact_touches(&robot, &design(arm, 12, distances), radius).expect("reachable");
    let id = identified(&model, &p);
    let chain = id.errors.apply(&model.chain);
    let joints = held_out(&robot, arm);
    let a: Vec<Vec3> = joints
        .iter()
        .map(|q| chain.forward(q).transform_point(&id.tcp[0]))
        .collect();
    let b: Vec<Vec3> = joints
        .iter()
        .map(|q| robot.truth.forward(q).transform_point(&arm.tcp))
        .collect();
    (id, rigid_gap(&a, &b))
}

#[test]
fn zero_noise_identification_reproduces_the_true_tool_point_on_three_arms() {
    for arm in &arms() {
        let truth = errors(3, 3e-4, deg(0.02), deg(0.05));
        for radius in [RadiusMode::Free, RadiusMode::Nominal] {
            let (id, gap) = exact_run(arm, truth, true, radius);
            assert!(
                id.rms_residual < 1e-12,
                "{}: rms {:e}",
                arm.file,
                id.rms_residual
            );
            assert!(
                gap < 1e-9,
                "{} {radius:?}: held-out tool point {:e} m",
                arm.file,
                gap
            );
            // Far from the truth parameter by parameter: the held ones went elsewhere.
            assert!(id.parameters.iter().any(|p| p.held));
        }
    }
}

#[test]
fn zero_noise_identification_recovers_the_identifiable_parameters_exactly() {
    for arm in &arms() {
        let model = load(arm.file);
        let held = held_by(&model, arm);
        let mut v = to_vector(&errors(5, 3e-4, deg(0.02), deg(0.05)));
        for &h in &held {
            v[h] = 0.0;
        }
        let truth = from_vector(&v);
        let (id, gap) = exact_run(arm, truth, true, RadiusMode::Free);
        let worst = to_vector(&id.errors)
            .iter()
            .zip(v)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-10, "{}: parameter error {worst:e}", arm.file);
        assert!(gap < 1e-9);
        assert!(
            (id.tcp[0] - arm.tcp).norm() < 1e-9,
            "{}: TCP {:?}",
            arm.file,
            id.tcp[0]
        );
        for (c, s) in id.centres.iter().zip(&arm.stations) {
            assert!((c - s).norm() < 1e-9);
        }
    }
}

#[test]
fn the_unidentifiable_set_names_the_base_frame_and_the_parallel_axes_of_a_ur() {
    let arm = &arms()[0];
    let model = load(arm.file);
    let held = held_by(&model, arm);
    // Joint 1's origin and zero offset are the base frame: all seven held.
    assert!((0..7).all(|j| held.contains(&j)), "held {held:?}");
    let (id, _) = exact_run(arm, KinematicErrors::default(), true, RadiusMode::Free);
    let says = |needle: &str| id.unidentifiable.iter().any(|s| s.contains(needle));
    assert!(says(
        "`shoulder_pan_joint.zero_offset` held at nominal: the data cannot tell it from the centre of station"
    ));
    // Joints 2–4 are parallel: a shift along their common axis is one parameter.
    for joint in ["elbow_joint", "wrist_1_joint"] {
        assert!(
            says(&format!(
                "`{joint}.origin_z` held at nominal: the data cannot tell it from `shoulder_lift_joint.origin_y`"
            )),
            "{:#?}",
            id.unidentifiable
        );
    }
    // Part of the last link goes into the TCP.
    assert!(says(
        "`wrist_3_joint.zero_offset` held at nominal: the data cannot tell it from the TCP of stylus `s1`"
    ));
    assert_eq!(id.scale, ScaleStatus::Identified);
    assert!(!says("overall scale"));
}

#[test]
fn without_a_known_distance_the_scale_is_held_and_said_so() {
    let arm = &arms()[0];
    let truth = errors(3, 3e-4, deg(0.02), deg(0.05));
    let (id, gap) = exact_run(arm, truth, false, RadiusMode::Free);
    assert_eq!(id.scale, ScaleStatus::HeldNominal);
    assert!(id.unidentifiable[0].starts_with("overall scale: unidentified"));
    assert!(id.warnings.iter().any(|w| w.contains("no known distance")));
    // Nothing bounds the held scale, so the TCPs' and the centres' uncertainties are
    // unknown, not a region without it (which covered the TCP about half the time).
    assert!(id.tcp_covariance.iter().all(Option::is_none));
    assert!(id.centre_covariance.iter().all(Option::is_none));
    assert!(
        id.unidentifiable[0].contains("`elbow_joint.origin_x`, the longest nominal link length")
    );
    // The truth's own scale error is then left in the model: visible, not hidden.
    assert!(gap > 1e-7, "gap {gap:e}");
    // With the nominal radius the scale comes from it, and the warning says it is biased.
    let (id, gap) = exact_run(arm, truth, false, RadiusMode::Nominal);
    assert_eq!(id.scale, ScaleStatus::FromNominalRadius);
    assert!(id.warnings.iter().any(|w| w.contains("biases")));
    assert!(id.tcp_covariance.iter().all(Option::is_some));
    assert!(gap < 1e-9);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn the_identification_jacobian_equals_finite_differences(
        seed in 0u64..1_000_000,
        q in proptest::array::uniform6(-3.0f64..3.0),
        t in proptest::array::uniform3(-0.3f64..0.3),
        arm in 0usize..3,
    ) {
        let model = load(arms()[arm].file);
        // Large errors (5 mm, 2°) so that the rotation errors' curvature shows.
        let e = errors(seed, 5e-3, deg(2.0), deg(2.0));
        let q = Joints::from_fn(|i, _| q[i]);
        let t = Vec3::new(t[0], t[1], t[2]);
        let analytic = tool_point(&e.apply(&model.chain), &e, &q, &t);
        let v = to_vector(&e);
        let h = 1e-6;
        for j in 0..KINEMATIC_COUNT {
            let at = |x: f64| {
                let mut w = v;
                w[j] += x;
                let e = from_vector(&w);
                e.apply(&model.chain).forward(&q).transform_point(&t)
            };
            let numeric = (at(h) - at(-h)) / (2.0 * h);
            let gap = (numeric - analytic.d_kinematic[j]).norm();
            prop_assert!(gap < 1e-7 * (1.0 + numeric.norm()), "parameter {}: {:?} vs {:?}", j, numeric, analytic.d_kinematic[j]);
        }
    }
}
