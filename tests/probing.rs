//! Simulated probing through the full physics: exactness with every error source off on
//! every shipped robot, the effect of each error source against its analytic value,
//! collision faults, unreachable poses and determinism.

use crate::util::method;
use std::path::Path;
use tcpcal::calibration::{CalibrationOptions, Method, SphereFit, calibrate};
use tcpcal::math::{Vec3, to_mm};
use tcpcal::probing::configuration::HeldPose;
use tcpcal::probing::simulate::{CalibrationKinds, SimulatedCalibration, simulate_calibration};
use tcpcal::probing::streams::{CalibrationStreams, TrialStreams};
use tcpcal::probing::touch::ProbingModels;
use tcpcal::scenario::Scenario;
use tcpcal::touchlog::{TouchLog, format_touch_log};
use tcpcal::world::World;

/// A scenario from TOML text (shipped robots and tools by name).
fn scenario(text: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/test.toml");
    Scenario::from_toml_str(text, &path).unwrap_or_else(|e| panic!("{e}"))
}

fn simulate(s: &Scenario, seed: u64, trial: u64) -> SimulatedCalibration {
    let streams = TrialStreams::new(seed, trial);
    let world = s.trial_world(&mut streams.robot()).unwrap();
    simulate_in(&world, s, &streams.calibration(0)).unwrap_or_else(|e| panic!("{e}"))
}

/// One calibration of scenario `s`'s styli in `world` (sphere touches, and pin
/// alignments when the scenario enables the pin).
pub fn simulate_in(
    world: &World,
    s: &Scenario,
    streams: &CalibrationStreams,
) -> tcpcal::Result<SimulatedCalibration> {
    simulate_calibration(
        world,
        &s.procedure,
        &ProbingModels {
            record_joints: true,
            ..ProbingModels::from(s)
        },
        &s.operator,
        &s.styli,
        CalibrationKinds {
            sphere: true,
            pin: s.pin_enabled,
        },
        streams,
    )
}

fn tcp_error_mm(log: &TouchLog, method: Method, fit: SphereFit) -> Vec<(String, Vec3)> {
    let r = calibrate(
        log,
        &CalibrationOptions {
            method,
            sphere_fit: fit,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{method}: {e}"));
    r.styli
        .iter()
        .map(|s| {
            let truth = log.truth.tcp.iter().find(|(n, _)| *n == s.name).unwrap().1;
            (s.name.clone(), (s.tcp - truth) * 1e3)
        })
        .collect()
}

const UR10E: &str = r#"
[tool]
styli = ["main", "upper", "lower"]
"#;

const UR5E: &str = r#"
[robot]
urdf = "ur5e"
[sphere]
center_mm = [200.0, 550.0, 150.0]
[pin]
tip_mm = [300.0, 400.0, 200.0]
"#;

const KR6: &str = r#"
[robot]
urdf = "kr6_r900_sixx"
ik_seed_deg = [0.0, -90.0, 90.0, 0.0, 90.0, 0.0]
[sphere]
center_mm = [550.0, 0.0, 150.0]
[pin]
tip_mm = [500.0, 200.0, 200.0]
"#;

#[test]
fn every_error_source_off_recovers_the_truth_on_every_robot() {
    for (robot, text) in [("UR10e", UR10E), ("UR5e", UR5E), ("KR 6 R900", KR6)] {
        let s = scenario(text);
        let sim = simulate(&s, 1, 0);
        assert!(sim.faults.is_empty(), "{robot}: {:?}", sim.faults);
        for method in Method::all() {
            for (name, e) in tcp_error_mm(&sim.log, method, SphereFit::Algebraic) {
                assert!(
                    e.norm() < 1e-6,
                    "{robot} {method} {name}: error {:e} mm",
                    e.norm()
                );
            }
        }
    }
}

#[test]
fn shipped_exact_scenario_is_exact() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/exact.toml");
    let s = Scenario::load(&path).unwrap();
    let sim = simulate(&s, s.seed, 0);
    assert!(sim.faults.is_empty(), "{:?}", sim.faults);
    for method in Method::all() {
        for (name, e) in tcp_error_mm(&sim.log, method, SphereFit::Algebraic) {
            assert!(e.norm() < 1e-6, "{method} {name}: {:e} mm", e.norm());
        }
    }
}

#[test]
fn radial_constant_overtravel_keeps_centres_and_shrinks_the_radius() {
    // 2 ms latency at 10 mm/s, no servo cycle: every touch overtravels 0.02 mm radially.
    let s = scenario("[controller]\nlatency_ms = 2.0\n[pin]\nenabled = false\n");
    let overtravel_mm = 10.0 * 2e-3;
    let sim = simulate(&s, 1, 0);
    for (name, e) in tcp_error_mm(&sim.log, method("virtual-reference"), SphereFit::Algebraic) {
        assert!(
            e.norm() < 1e-6,
            "{name}: the centres moved: {:e} mm",
            e.norm()
        );
    }
    let r = calibrate(
        &sim.log,
        &CalibrationOptions {
            method: method("virtual-reference"),
            ..Default::default()
        },
    )
    .unwrap();
    let rho_mm = 12.5 + 3.0; // sphere + main ball
    for g in &r.styli[0].groups {
        let shrink = rho_mm - to_mm(g.radius.unwrap());
        assert!(
            (shrink - overtravel_mm).abs() < 1e-6,
            "group {}: radius shrank by {shrink} mm",
            g.label
        );
    }
}

#[test]
fn axial_approach_biases_the_tcp_along_the_stylus_by_the_overtravel() {
    // Every touch moves along the stylus axis a, so each group's recorded points are the
    // true ones shifted by o·(R·a): every virtual reference point moves by o·R·a, i.e.
    // P_i = c − R_i·(t − o·a), and the two-step TCP comes out as t − o·a.
    let s = scenario(
        "[controller]\nlatency_ms = 2.0\n[procedure]\napproach = \"axial\"\n[pin]\nenabled = false\n",
    );
    let o_mm = 10.0 * 2e-3;
    let stylus = &s.tool.styli[0];
    let axis = (stylus.ball_center - stylus.stem_from).normalize();
    let sim = simulate(&s, 1, 0);
    for method in [method("virtual-reference"), method("stacked")] {
        for (name, e) in tcp_error_mm(&sim.log, method, SphereFit::Algebraic) {
            let expected = -axis * o_mm;
            assert!(
                (e - expected).norm() < 1e-6,
                "{method} {name}: bias {e:?}, expected {expected:?}"
            );
        }
    }
}

#[test]
fn after_stop_records_the_stopping_distance_further() {
    let base = "[pin]\nenabled = false\n[controller]\napproach_speed_mm_s = 20.0\ndeceleration_mm_s2 = 500.0\n";
    let latched = simulate(&scenario(base), 1, 0).log;
    let stopped = simulate(
        &scenario(&format!("{base}recording = \"after_stop\"\n")),
        1,
        0,
    )
    .log;
    let stop_mm = 20.0 * 20.0 / (2.0 * 500.0);
    let approach = latched.approach.as_ref().unwrap();
    for (i, a) in approach.iter().enumerate() {
        let d = (stopped.positions[i] - latched.positions[i]) * 1e3;
        assert!((d - a * stop_mm).norm() < 1e-9, "touch {i}: {d:?}");
    }
}

#[test]
fn kinematic_errors_bias_the_tcp_while_repeats_stay_close() {
    // One true robot with joint-origin errors, four repeated calibrations with a little
    // robot noise: the paper's repeatability figure (distance from the mean of the
    // repeats) stays small while the true error does not. The check is the ordering,
    // not a tuned number.
    let s = scenario(
        "[robot.kinematic_errors]\norigin_translation_mm = { normal = { mean = 0.0, std = 0.3 } }\norigin_rotation_deg = { normal = { mean = 0.0, std = 0.02 } }\n[robot_noise]\nrepeatability_rp_mm = 0.01\n[pin]\nenabled = false\n",
    );
    let streams = TrialStreams::new(7, 0);
    let world = s.trial_world(&mut streams.robot()).unwrap();
    let mut estimates = Vec::new();
    for repeat in 0..4 {
        let sim = simulate_in(&world, &s, &streams.calibration(repeat)).unwrap();
        let r = calibrate(
            &sim.log,
            &CalibrationOptions {
                method: method("virtual-reference"),
                ..Default::default()
            },
        )
        .unwrap();
        estimates.push(r.styli[0].tcp);
    }
    let truth = s.tool.styli[0].ball_center;
    let mean = estimates.iter().sum::<Vec3>() / 4.0;
    let repeatability = estimates.iter().map(|e| (e - mean).norm()).sum::<f64>() / 4.0;
    let true_error = (mean - truth).norm();
    assert!(
        true_error > 5.0 * repeatability,
        "true error {true_error:e} m vs repeatability {repeatability:e} m"
    );
}

#[test]
fn a_stem_hitting_the_sphere_is_a_collision_fault() {
    // Touches at 120° from the pole: the stem passes through the sphere before the ball
    // reaches it.
    let s = scenario("[procedure]\nring_polar_deg = 120.0\n[pin]\nenabled = false\n");
    let sim = simulate(&s, 1, 0);
    assert!(!sim.faults.is_empty());
    assert!(
        sim.faults.iter().all(|f| f.contains("collision fault")
            && f.contains("stem of stylus `main`")
            && f.contains("calibration sphere")),
        "{:?}",
        sim.faults
    );
    // Faulty touches never reach the log: only the poles remain.
    assert_eq!(sim.log.len(), 4);
}

#[test]
fn an_unreachable_orientation_is_an_error_naming_it() {
    let s = scenario("[sphere]\ncenter_mm = [245.1, 1250.0, 284.0]\n[pin]\nenabled = false\n");
    let streams = TrialStreams::new(1, 0);
    let world = s.trial_world(&mut streams.robot()).unwrap();
    let err = simulate_in(&world, &s, &streams.calibration(0)).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("orientation 1 (A, B, C = -180.0°, 0.0°, -180.0°)")
            && msg.contains("unreachable"),
        "{msg}"
    );
}

#[test]
fn same_seed_gives_a_bit_identical_log() {
    let text = "[tool]\nstyli = [\"main\", \"upper\"]\n[robot_noise]\nrepeatability_rp_mm = 0.05\n[probe]\nrepeatability_2sigma_um = 1.0\nlobe_amplitude_um = 1.0\n[controller]\ncycle_ms = 2.0\n[operator]\nlateral_sigma_mm = 0.1\n[robot.kinematic_errors]\norigin_translation_mm = { normal = { mean = 0.0, std = 0.1 } }\n";
    let s = scenario(text);
    let a = format_touch_log(&simulate(&s, 42, 3).log);
    let b = format_touch_log(&simulate(&s, 42, 3).log);
    let c = format_touch_log(&simulate(&s, 42, 4).log);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

/// The two-sided `p`-quantiles `(lower, upper)` of χ² with `k` degrees of freedom for
/// `z` = the standard normal's upper quantile (Wilson–Hilferty, within 0.5 % at k ≥ 100).
fn chi_square_bounds(k: f64, z: f64) -> (f64, f64) {
    let h = 2.0 / (9.0 * k);
    let q = |z: f64| k * (1.0 - h + z * h.sqrt()).powi(3);
    (q(-z), q(z))
}

#[test]
fn manual_alignment_with_operator_noise_scatters_like_its_model() {
    // The operator model promises a true-tip error of σ_lateral along the two axes
    // across the line of sight (+y: base z and x), σ_depth along it (base y), plus the
    // pin's wobble σ_wobble on base x and y, with zero mean. Every other error is off,
    // so over N seeded alignments the per-axis sample variance must pass a two-sided
    // χ²(N − 1) test at 0.1 % and the mean a 3.29 σ/√N test.
    let s = scenario(
        "[operator]\nlateral_sigma_mm = 0.1\ndepth_sigma_mm = 0.2\npin_wobble_sigma_mm = 0.05\n",
    );
    let (lateral, depth, wobble) = (0.1_f64, 0.2_f64, 0.05_f64);
    let sigma_mm = Vec3::new(lateral.hypot(wobble), depth.hypot(wobble), lateral);
    let world = s.trial_world(&mut TrialStreams::new(3, 0).robot()).unwrap();
    let models = ProbingModels::from(&s);
    let t = world.tool.styli[0].ball_center;
    const N: usize = 400;
    let errors: Vec<Vec3> = (0..N)
        .map(|i| {
            let mut rng = CalibrationStreams::from_seed(11).alignment(0, i);
            let rotation = s.procedure.orientations[i % s.procedure.orientations.len()];
            let mut arm = HeldPose::at(s.procedure.ik_seed);
            let q = s
                .operator
                .align(&world, &models.noise, 0, &rotation, &mut arm, &mut rng)
                .unwrap_or_else(|e| panic!("alignment {i}: {e}"))
                .joints;
            let tip = world.robot.truth.forward(&q).transform_point(&t);
            (tip - world.scene.pin_tip) * 1e3
        })
        .collect();
    let n = N as f64;
    let mean = errors.iter().sum::<Vec3>() / n;
    let (lo, hi) = chi_square_bounds(n - 1.0, 3.2905);
    for axis in 0..3 {
        let sigma = sigma_mm[axis];
        let ss: f64 = errors.iter().map(|e| (e[axis] - mean[axis]).powi(2)).sum();
        let statistic = ss / (sigma * sigma);
        assert!(
            (lo..=hi).contains(&statistic),
            "axis {axis}: sample σ {:.4} mm against the model's {sigma:.4} mm \
             (χ² {statistic:.1} outside [{lo:.1}, {hi:.1}])",
            (ss / (n - 1.0)).sqrt()
        );
        assert!(
            mean[axis].abs() < 3.2905 * sigma / n.sqrt(),
            "axis {axis}: mean {:.4} mm",
            mean[axis]
        );
    }

    // In a calibration the four-point TCP moves by about the alignment error; the
    // sphere method does not see the operator and stays exact.
    let sim = simulate(&s, 3, 0);
    let fp = tcp_error_mm(&sim.log, method("four-point"), SphereFit::Algebraic);
    assert!(
        fp[0].1.norm() > 0.01 && fp[0].1.norm() < 2.0,
        "{:?}",
        fp[0].1
    );
    let vr = tcp_error_mm(&sim.log, method("virtual-reference"), SphereFit::Algebraic);
    assert!(vr[0].1.norm() < 1e-6);
}

#[test]
fn joint_with_nominal_radii_is_biased_by_overtravel_and_free_radius_is_not() {
    // A constant radial overtravel shrinks every touch's effective radius by 0.02 mm.
    // Holding ρ at sphere + ball then pulls the TCP off; estimating ρ does not.
    let s = scenario("[controller]\nlatency_ms = 2.0\n[pin]\nenabled = false\n");
    let sim = simulate(&s, 1, 0);
    let held = calibrate(
        &sim.log,
        &CalibrationOptions {
            method: method("joint"),
            radius: tcpcal::calibration::RadiusMode::Nominal,
            ..Default::default()
        },
    )
    .unwrap();
    let nominal = to_mm((held.styli[0].tcp - s.tool.styli[0].ball_center).norm());
    assert!(nominal > 1e-3, "nominal radii: {nominal} mm");
    let r = calibrate(
        &sim.log,
        &CalibrationOptions {
            method: method("joint"),
            radius: tcpcal::calibration::RadiusMode::Free,
            ..Default::default()
        },
    )
    .unwrap();
    let truth = s.tool.styli[0].ball_center;
    assert!(to_mm((r.styli[0].tcp - truth).norm()) < 1e-6);
    assert!((to_mm(r.styli[0].rho.unwrap()) - (15.5 - 0.02)).abs() < 1e-6);
}

#[test]
fn the_sphere_top_pole_touches_from_above_at_every_orientation_and_stays_exact() {
    // Tilted orientations: the default pole would follow the stylus; `sphere_top` keeps
    // every group's pattern centred on the top of the sphere.
    let s = scenario(
        "[tool]\nstyli = [\"main\"]\n[pin]\nenabled = false\n[procedure]\npole = \"sphere_top\"\norientations_abc_deg = [[-180, 0, -180], [0, 0, -180], [-150, 20, 180], [-120, -15, 165]]\n",
    );
    let sim = simulate(&s, 1, 0);
    assert!(sim.faults.is_empty(), "{:?}", sim.faults);
    let approach = sim.log.approach.as_ref().expect("approach directions");
    for g in &sim.log.groups {
        let pole = approach[g.start];
        assert!(
            (pole + Vec3::z()).norm() < 1e-12,
            "group {}: {pole:?}",
            g.label
        );
    }
    for (name, e) in tcp_error_mm(&sim.log, method("virtual-reference"), SphereFit::Algebraic) {
        assert!(e.norm() < 1e-6, "{name}: {:e} mm", e.norm());
    }
}

#[test]
fn chord_steps_reach_the_closed_form_solution_from_a_factorisation_nearby() {
    use tcpcal::probing::local_ik::LocalIk;
    use tcpcal::robot::Pose;
    let s = scenario("[pin]\nenabled = false\n");
    let robot = &s.robot;
    let rotation = s.procedure.orientations[0];
    let start = Pose::new(rotation, s.scene.sphere_center + Vec3::new(0.0, 0.0, 0.45));
    let q0 = robot.inverse_nominal(&start, &s.procedure.ik_seed).unwrap();
    let local = LocalIk::at(robot, &q0).expect("not singular");
    // From 1 µm to 50 mm away, along a few directions: the same joints as the closed
    // form (nearest the start), to the solvers' tolerance.
    for distance in [1e-6, 1e-3, 1e-2, 5e-2] {
        for direction in [
            Vec3::x(),
            Vec3::y(),
            -Vec3::z(),
            Vec3::new(1.0, -1.0, 0.5).normalize(),
        ] {
            let target = Pose::new(rotation, start.translation + direction * distance);
            let guess = q0 + local.joint_motion(&(direction * distance));
            let chord = local.solve(&target, &guess).unwrap();
            let closed = robot.inverse_nominal(&target, &q0).unwrap();
            let gap = (chord - closed).amax();
            assert!(gap < 1e-11, "{distance} m along {direction:?}: {gap:e} rad");
            let reached = robot.nominal.forward(&chord);
            assert!((reached.translation - target.translation).amax() < 1e-12);
        }
    }
}

/// The UR10e cell with every error source off and backlash `backlash` (TOML) on every
/// joint, the main stylus only.
fn backlash_scenario(backlash: &str) -> Scenario {
    scenario(&format!(
        "[tool]\nstyli = [\"main\"]\n[pin]\nenabled = false\n[robot_noise]\nbacklash_arcsec = {backlash}\n"
    ))
}

#[test]
fn backlash_puts_the_true_ball_on_the_sphere_at_the_fk_of_the_lagging_joints() {
    use tcpcal::probing::touch::simulate_touch;
    use tcpcal::robot::{Joints, Pose};
    // A different backlash on every joint, so that a mixed-up index shows.
    let arcsec: [f64; 6] = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0];
    let s = backlash_scenario("[20.0, 30.0, 40.0, 50.0, 60.0, 70.0]");
    let plain = backlash_scenario("0.0");
    let world = World::new(s.robot.clone(), s.tool.clone(), s.scene).unwrap();
    let models = ProbingModels {
        record_joints: true,
        ..ProbingModels::from(&s)
    };
    let plain_models = ProbingModels {
        record_joints: true,
        ..ProbingModels::from(&plain)
    };
    let robot = &world.robot;
    let stylus = &world.tool.styli[0];
    let axis = (stylus.ball_center - stylus.stem_from).normalize();
    let rho = world.scene.sphere_radius + stylus.ball_radius;
    let (mut touches, mut saturated, mut partial) = (0, 0, 0);
    for group in 0..s.procedure.orientations.len() {
        for target in s.procedure.group_targets(group, &axis) {
            let mut rng = CalibrationStreams::from_seed(1).touch(0, group, target.index);
            let mut seed = s.procedure.ik_seed;
            let touch = simulate_touch(
                &world,
                &models,
                0,
                &target,
                s.procedure.standoff,
                &mut seed,
                &mut rng,
            )
            .unwrap_or_else(|e| panic!("{e}"));
            let mut plain_seed = s.procedure.ik_seed;
            let without = simulate_touch(
                &world,
                &plain_models,
                0,
                &target,
                s.procedure.standoff,
                &mut plain_seed,
                &mut rng,
            )
            .unwrap();
            // Latched at the contact: the recorded joints are the commanded ones there.
            let q = touch.joints.expect("recorded joints");
            // The joint motion per metre along the move at its start, by central
            // differences of the inverse kinematics (independent of the simulator's
            // Jacobian); the start is where the straight move began.
            let d = touch.direction;
            let start = touch.recorded.translation - d * touch.contact_distance;
            let rotation = touch.recorded.rotation;
            let ik = |p: Vec3| robot.inverse_nominal(&Pose::new(rotation, p), &q).unwrap();
            let h = 1e-5;
            let dq = (ik(start + d * h) - ik(start - d * h)) / (2.0 * h);
            // Each joint lags against its motion by what it turned, at most half its
            // backlash.
            let lag = Joints::from_fn(|i, _| {
                let half = 0.5 * (arcsec[i] / 3600.0).to_radians();
                let turned = dq[i] * s.procedure.standoff;
                if turned.abs() >= half {
                    saturated += 1;
                } else {
                    partial += 1;
                }
                -turned.clamp(-half, half)
            });
            // The true ball (forward kinematics of the lagging joints) is on the sphere;
            // the recorded joints' ball is not.
            let true_ball = robot
                .truth
                .forward(&(q + lag))
                .transform_point(&stylus.ball_center);
            let recorded_ball = touch.recorded.transform_point(&stylus.ball_center);
            let gap = (true_ball - world.scene.sphere_center).norm() - rho;
            assert!(gap.abs() < 1e-9, "{group}/{}: {gap:e} m", target.index);
            let shift = (true_ball - recorded_ball).norm();
            assert!(shift > 5e-6, "{group}/{}: shift {shift:e} m", target.index);
            // Without backlash the recorded pose is where the ball touches.
            let plain_ball = without.recorded.transform_point(&stylus.ball_center);
            let plain_gap = (plain_ball - world.scene.sphere_center).norm() - rho;
            assert!(plain_gap.abs() < 1e-9, "{plain_gap:e} m");
            touches += 1;
        }
    }
    assert_eq!(touches, 4 * s.procedure.touches_per_group);
    // Most joints take up their whole play; those that barely turn check the ramp.
    assert!(saturated > partial && partial > 0, "{saturated} {partial}");
}

#[test]
fn zero_backlash_changes_nothing() {
    // Every random error source on, so that a changed draw or path would show.
    let noisy = "[robot_noise]\nrepeatability_rp_mm = 0.05\njoint_encoder_sigma_deg = 0.001\n[controller]\ncycle_ms = 2.0\n[probe]\nrepeatability_2sigma_um = 1.0\nlobe_amplitude_um = 1.0\n[robot.kinematic_errors]\norigin_translation_mm = { normal = { mean = 0.0, std = 0.1 } }\n";
    let reference = simulate(&scenario(noisy), 7, 3);
    for zero in ["0.0", "0", "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"] {
        let text = noisy.replace(
            "[robot_noise]\n",
            &format!("[robot_noise]\nbacklash_arcsec = {zero}\n"),
        );
        let s = scenario(&text);
        assert!(s.lost_motion.is_zero(), "{zero}");
        let sim = simulate(&s, 7, 3);
        assert_eq!(
            format_touch_log(&sim.log),
            format_touch_log(&reference.log),
            "{zero}"
        );
    }
    // And a non-zero backlash does change the log.
    let s = scenario(&noisy.replace("[robot_noise]\n", "[robot_noise]\nbacklash_arcsec = 10.0\n"));
    assert_ne!(
        format_touch_log(&simulate(&s, 7, 3).log),
        format_touch_log(&reference.log)
    );
}

#[test]
fn a_joint_lags_by_what_it_turned_up_to_half_its_backlash() {
    use tcpcal::probing::lost_motion::LostMotion;
    use tcpcal::robot::Joints;
    let b = 1e-4;
    let lost = LostMotion {
        backlash: Joints::from_element(b),
    };
    // Joint motions per metre over a 5 mm approach: 0.1 and 0.5 (and their negatives)
    // turn through more than b/2 = 5e-5 rad; 0.004 turns by 2e-5 rad, 0 not at all.
    let dq = Joints::from_column_slice(&[0.1, -0.1, 0.5, 0.004, -0.004, 0.0]);
    let offsets = lost.offsets(&dq, 5e-3);
    let expected = [-5e-5, 5e-5, -5e-5, -2e-5, 2e-5, 0.0];
    for (i, e) in expected.iter().enumerate() {
        assert!((offsets[i] - e).abs() < 1e-18, "joint {i}: {}", offsets[i]);
    }
    assert!(LostMotion::default().is_zero() && !lost.is_zero());
    let q = Joints::from_element(0.3);
    assert_eq!(LostMotion::default().for_move(&dq, 5e-3).true_joints(&q), q);
    assert_eq!(lost.for_move(&dq, 5e-3).true_joints(&q), q + offsets);
}

#[test]
fn bad_backlash_values_name_the_key() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/test.toml");
    for (value, needle) in [
        ("-1.0", "must be zero or positive"),
        ("[1.0, 2.0, 3.0]", "one per joint (got 3)"),
        (
            "[1.0, 2.0, 3.0, 4.0, 5.0, -6.0]",
            "must be zero or positive",
        ),
        ("7200.0", "joint 1: 7200 arcsec is more than 3600 arcsec"),
        ("\"large\"", "a number or a list of one number per joint"),
    ] {
        let text = format!("[robot_noise]\nbacklash_arcsec = {value}\n");
        let err = Scenario::from_toml_str(&text, &path)
            .err()
            .unwrap_or_else(|| panic!("{value} accepted"))
            .to_string();
        assert!(
            err.contains("backlash_arcsec") && err.contains(needle),
            "{value}: {err}"
        );
    }
    // A misspelt key is still an unknown field.
    let err = Scenario::from_toml_str("[robot_noise]\nbacklash_arcmin = 1.0\n", &path)
        .expect_err("unknown key accepted")
        .to_string();
    assert!(
        err.contains("backlash_arcmin") && err.contains("unknown field"),
        "{err}"
    );
}

/// Every error source on at once: kinematic errors, compliance, backlash, a form error,
/// pretravel with lobing, repeatability and encoder noise, three styli and the pin.
const EVERY_SOURCE: &str = r#"
[tool]
styli = ["main", "upper", "lower"]
[robot.kinematic_errors]
origin_translation_mm = { normal = { mean = 0.0, std = 0.3 } }
[robot_compliance]
joint_stiffness_nm_per_rad = [3e5, 3e5, 1.5e5, 5e4, 5e4, 5e4]
payload_kg = 2.0
payload_com_mm = [0.0, 0.0, 120.0]
[robot_noise]
repeatability_rp_mm = 0.03
joint_encoder_sigma_deg = 0.0005
backlash_arcsec = 20
[sphere]
form_error_um = 1.0
[probe]
pretravel_lateral_um = 2.0
lobe_amplitude_um = 0.5
repeatability_2sigma_um = 0.5
"#;

#[test]
fn replaying_the_noise_free_part_of_the_touches_changes_no_bit() {
    use tcpcal::probing::simulate::simulate_calibration_replaying;
    use tcpcal::probing::touch_replay::TouchReplay;
    // A study's repeats take the touches' noise-free part from the first repeat (the
    // contact estimates) and from earlier trials (the nominal start IK and Jacobian, the
    // group starts): every log must be the one computed from scratch, with every error
    // source on, in every repeat of two trials on different robots.
    let s = scenario(EVERY_SOURCE);
    let models = ProbingModels {
        record_joints: true,
        ..ProbingModels::from(&s)
    };
    let kinds = CalibrationKinds {
        sphere: true,
        pin: true,
    };
    let groups = s.procedure.orientations.len();
    let (steps, touches) = (3 * groups * 6, 3 * groups * 5);
    let mut replay = TouchReplay::new();
    let mut first_trial_log = String::new();
    for trial in [2, 7] {
        let streams = TrialStreams::new(5, trial);
        let world = s.trial_world(&mut streams.robot()).unwrap();
        let run = |repeat: usize, replay: Option<&mut TouchReplay>| {
            let sim = simulate_calibration_replaying(
                &world,
                &s.procedure,
                &models,
                &s.operator,
                &s.styli,
                kinds,
                &streams.calibration(repeat),
                replay,
            )
            .unwrap_or_else(|e| panic!("{e}"));
            (format_touch_log(&sim.log), sim.faults)
        };
        replay.begin_trial();
        let before = replay.replayed();
        for repeat in 0..3 {
            let replayed = run(repeat, Some(&mut replay));
            let fresh = run(repeat, None);
            assert!(
                replayed == fresh,
                "trial {trial} repeat {repeat} differs when replayed"
            );
            assert_eq!(replay.len(), steps);
            // The first repeat of the second trial reuses the nominal parts only.
            let nominal = if trial == 7 { steps } else { 0 };
            assert_eq!(
                replay.replayed() - before,
                (nominal + repeat * (steps + touches)) as u64,
                "trial {trial} repeat {repeat}"
            );
        }
        // Different repeats draw different noise and different trials have different
        // robots (so the comparisons above mean something).
        assert_ne!(run(0, None).0, run(1, None).0);
        assert_ne!(run(0, None).0, first_trial_log);
        first_trial_log = run(0, None).0;
    }
}
