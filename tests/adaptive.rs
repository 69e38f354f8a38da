//! Adaptive probing (issue 14): the planner aims along the estimated normal, stops at the
//! minimum with zero noise and never beyond the maximum, answers a far-off touch with
//! more touches or a flag; the simulated option off changes nothing, its first touches
//! are the fixed pattern's, zero noise through it gives the true TCP, and bad settings
//! are errors naming the key.

use crate::util::{method, tcpcal, temp_dir, text};
use std::path::Path;
use tcpcal::adaptive::spots::SpotPattern;
use tcpcal::adaptive::{AdaptiveSettings, GroupGeometry, Plan, StopReason, plan_next};
use tcpcal::calibration::{CalibrationOptions, calibrate};
use tcpcal::math::{Vec3, mm};
use tcpcal::probing::adaptive_group::{AdaptiveGroupSetup, simulate_adaptive_group};
use tcpcal::probing::configuration::HeldPose;
use tcpcal::probing::simulate::{CalibrationKinds, SimulatedCalibration, simulate_calibration};
use tcpcal::probing::streams::TrialStreams;
use tcpcal::probing::touch::ProbingModels;
use tcpcal::scenario::Scenario;
use tcpcal::touchlog::{TouchLog, format_touch_log};

fn scenario(text: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/test.toml");
    Scenario::from_toml_str(text, &path).unwrap_or_else(|e| panic!("{e}"))
}

fn simulate(s: &Scenario, seed: u64) -> SimulatedCalibration {
    let streams = TrialStreams::new(seed, 0);
    let world = s.trial_world(&mut streams.robot()).unwrap();
    simulate_calibration(
        &world,
        &s.procedure,
        &ProbingModels {
            record_joints: true,
            ..ProbingModels::from(s)
        },
        &s.operator,
        &s.styli,
        CalibrationKinds {
            sphere: true,
            pin: false,
        },
        &streams.calibration(0),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn settings(target_mm: f64, min: usize, max: usize) -> AdaptiveSettings {
    AdaptiveSettings {
        target_std: mm(target_mm),
        min_touches: min,
        max_touches: max,
        residual_limit: mm(0.05),
        stop_confidence: 0.0,
    }
}

/// A unit sphere pattern at the origin: pole +z, ring of 4 at 45°, radius 15.5 mm.
fn geometry() -> GroupGeometry {
    GroupGeometry {
        nominal_centre: Vec3::zeros(),
        nominal_radius: mm(15.5),
        pattern: SpotPattern {
            pole: Vec3::z(),
            ring_polar: 45f64.to_radians(),
            ring_count: 4,
        },
        direction: None,
    }
}

/// Plays the planner against a sphere of centre `centre`: every touch lands on the true
/// sphere along the planned line (exact), plus `offset(i)` along its normal. Returns
/// the touches made and how the group ended.
fn play(
    centre: Vec3,
    settings: &AdaptiveSettings,
    offset: impl Fn(usize) -> f64,
) -> (Vec<Vec3>, tcpcal::adaptive::GroupOutcome) {
    let g = geometry();
    let mut touches = Vec::new();
    loop {
        match plan_next(&touches, touches.len(), &g, settings) {
            Plan::Stop(outcome) => return (touches, outcome),
            Plan::Touch(t) => {
                // Where the line through the planned contact along `direction` enters the
                // true sphere.
                let w = t.contact - centre;
                let (d, rho) = (t.direction, g.nominal_radius);
                let b = w.dot(&d);
                let s = -b - (b * b - (w.norm_squared() - rho * rho)).sqrt();
                let p = t.contact + d * s;
                let n = (p - centre).normalize();
                touches.push(p + n * offset(touches.len()));
            }
        }
    }
}

#[test]
fn the_planner_aims_along_the_estimated_normal() {
    // Zero noise, the planner told a sphere 0.5 mm from the true one: the first touches
    // (aimed at the nominal sphere) land off their spots, every touch after the fourth
    // lands on its intended spot.
    let s = scenario("[tool]\nstyli = [\"main\"]\n");
    let streams = TrialStreams::new(3, 0);
    let world = s.trial_world(&mut streams.robot()).unwrap();
    let models = ProbingModels::from(&s);
    let offset = Vec3::new(0.3, -0.25, 0.3) * 1e-3;
    let setup = AdaptiveGroupSetup {
        stylus: 0,
        group: 1,
        nominal_centre: world.scene.sphere_center + offset,
    };
    let run = simulate_adaptive_group(
        &world,
        &models,
        &s.procedure,
        &settings(1e-6, 10, 10),
        &setup,
        &mut HeldPose::at(s.procedure.ik_seed),
        &streams.calibration(0).group(0, 1),
    )
    .unwrap_or_else(|u| panic!("{u:?}"));
    assert_eq!(run.touches.len(), 10);
    let t = world.tool.styli[0].ball_center;
    for (i, touch) in run.touches.iter().enumerate() {
        let recorded = touch.result.as_ref().unwrap().recorded;
        let ball = recorded.rotation * t + recorded.translation;
        let miss = (ball - touch.planned.contact).norm();
        assert_eq!(touch.planned.aimed, i >= 4, "touch {i}");
        if i < 4 {
            assert!(
                miss > 1e-5,
                "touch {i} aimed at the nominal sphere: {miss:e} m"
            );
        } else {
            assert!(miss < 1e-9, "touch {i}: {miss:e} m from its spot");
            // The approach is along the estimated normal, toward the centre.
            assert!((touch.planned.direction + touch.planned.normal).norm() < 1e-15);
        }
    }
}

#[test]
fn it_stops_at_min_touches_with_zero_noise_and_never_beyond_max() {
    let centre = Vec3::new(0.2, -0.1, 0.3) * 1e-3;
    for min in [5, 6, 9] {
        let (touches, outcome) = play(centre, &settings(0.001, min, 12), |_| 0.0);
        assert_eq!(touches.len(), min);
        assert_eq!(outcome.reason, StopReason::TargetReached);
        let e = outcome.estimate.unwrap();
        assert!(
            (e.centre - centre).norm() < 1e-12,
            "{:e}",
            (e.centre - centre).norm()
        );
    }
    // Noise of 5 um and a target no group reaches: every group stops at the maximum.
    for max in [5, 8, 12] {
        let noise = |i: usize| 5e-6 * ((i as f64 * 2.39).sin());
        let (touches, outcome) = play(centre, &settings(1e-6, 5, max), noise);
        assert_eq!(touches.len(), max);
        assert_eq!(outcome.reason, StopReason::MaxTouches);
    }
    // The same in the simulator, with the robot's repeatability.
    let s = scenario(
        "[robot_noise]\nrepeatability_rp_mm = 0.02\n[adaptive_probing]\ntarget_std_mm = 0.00001\nmin_touches = 5\nmax_touches = 7\n",
    );
    for g in &simulate(&s, 5).log.groups {
        assert_eq!(g.len(), 7);
    }
}

#[test]
fn a_group_with_one_far_off_touch_gets_more_touches_or_is_flagged() {
    let centre = Vec3::zeros();
    let loose = settings(0.01, 5, 12);
    let (clean, _) = play(centre, &loose, |_| 0.0);
    assert_eq!(clean.len(), 5);
    // Touch 2 0.3 mm outside the sphere (a wrong contact): the group goes on, and stops
    // with it set aside once the others fit without it.
    let (touches, outcome) = play(centre, &loose, |i| if i == 2 { 3e-4 } else { 0.0 });
    assert!(touches.len() > 5, "{}", touches.len());
    assert_eq!(outcome.reason, StopReason::TargetReached);
    let e = outcome.estimate.unwrap();
    assert_eq!(e.set_aside, Some(2));
    assert!(
        (e.set_aside_residual - 3e-4).abs() < 1e-5,
        "{}",
        e.set_aside_residual
    );
    assert!(e.centre.norm() < 1e-12);
    // Two far-off touches cannot be isolated by leaving one out: flagged at the maximum.
    let (touches, outcome) = play(centre, &loose, |i| match i {
        1 => 3e-4,
        3 => -2e-4,
        _ => 0.0,
    });
    assert_eq!(touches.len(), 12);
    assert_eq!(outcome.reason, StopReason::ResidualTooHigh);
}

/// A noisy cell: repeatability, the servo tick, pretravel and lobing.
const NOISY: &str = r#"
[tool]
styli = ["main", "upper"]
[probe]
repeatability_2sigma_um = 1.0
lobe_amplitude_um = 1.0
pretravel_lateral_um = 5.0
pretravel_axial_um = 3.0
[controller]
approach_speed_mm_s = 5.0
cycle_ms = 2.0
recording = "after_stop"
[robot_noise]
repeatability_rp_mm = 0.0125
"#;

fn log_text(log: &TouchLog) -> String {
    format_touch_log(log)
}

#[test]
fn the_option_off_is_bit_identical_and_the_first_touches_are_the_fixed_patterns() {
    let fixed = simulate(&scenario(NOISY), 11);
    let off = simulate(
        &scenario(&format!("{NOISY}[adaptive_probing]\nenabled = false\n")),
        11,
    );
    assert_eq!(log_text(&fixed.log), log_text(&off.log));
    // Adaptive: each group's first four touches (before any fit) are the fixed
    // pattern's (same targets, same streams); the fifth is aimed. In the first group
    // they are equal to the bit; later groups begin from the joints of a different last
    // touch, so the inverse kinematics of their start differs in the last bits.
    let adaptive = simulate(
        &scenario(&format!(
            "{NOISY}[adaptive_probing]\ntarget_std_mm = 0.00001\nmin_touches = 6\nmax_touches = 6\n"
        )),
        11,
    );
    assert_eq!(fixed.log.groups.len(), adaptive.log.groups.len());
    for (gi, (f, a)) in fixed
        .log
        .groups
        .iter()
        .zip(&adaptive.log.groups)
        .enumerate()
    {
        assert_eq!((f.len(), a.len()), (5, 6));
        let first_of_stylus = gi % 4 == 0;
        for i in 0..4 {
            let (pf, pa) = (
                fixed.log.positions[f.start + i],
                adaptive.log.positions[a.start + i],
            );
            let (rf, ra) = (
                fixed.log.rotations[f.start + i],
                adaptive.log.rotations[a.start + i],
            );
            if first_of_stylus {
                assert_eq!((pf, rf), (pa, ra), "group {gi} touch {i}");
            } else {
                assert!((pf - pa).norm() < 1e-12, "group {gi} touch {i}");
                assert!((rf - ra).norm() < 1e-12, "group {gi} touch {i}");
            }
        }
        assert!(
            (fixed.log.positions[f.start + 4] - adaptive.log.positions[a.start + 4]).norm() > 1e-9
        );
    }
}

#[test]
fn the_option_off_leaves_a_studys_summary_unchanged() {
    let dir = temp_dir("adaptive-off");
    let base = format!(
        "{NOISY}[study]\ntrials = 6\nrepeats = 2\nmethods = [\"virtual-reference\", \"joint\"]\n[outputs]\nplots = false\n"
    );
    let mut summaries = Vec::new();
    for (name, scenario_text) in [
        ("fixed", base.clone()),
        (
            "off",
            format!("{base}[adaptive_probing]\nenabled = false\n"),
        ),
    ] {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, format!("name = \"same\"\n{scenario_text}")).unwrap();
        let out_dir = dir.join(name);
        let out = tcpcal(&[
            "run",
            path.to_str().unwrap(),
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{:?}", text(&out));
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
                .unwrap();
        let o = v.as_object_mut().unwrap();
        for timing in ["elapsed_s", "trials_per_s", "scenario_hash"] {
            o.remove(timing);
        }
        summaries.push(v);
    }
    assert_eq!(summaries[0], summaries[1]);
    assert!(summaries[0].to_string().contains("true_error_mm"));
    assert!(!summaries[0].to_string().contains("touches_per_calibration"));
}

#[test]
fn zero_noise_through_the_adaptive_pipeline_gives_the_true_tcp() {
    let s = scenario(
        "[tool]\nstyli = [\"main\", \"upper\", \"lower\"]\n[adaptive_probing]\ntarget_std_mm = 0.001\nmin_touches = 6\nmax_touches = 12\n",
    );
    let sim = simulate(&s, 2);
    assert!(sim.faults.is_empty(), "{:?}", sim.faults);
    for g in &sim.log.groups {
        assert_eq!(g.len(), 6, "zero noise stops at the minimum");
    }
    for name in ["virtual-reference", "joint"] {
        let method = method(name);
        let r = calibrate(
            &sim.log,
            &CalibrationOptions {
                method,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{method}: {e}"));
        for st in &r.styli {
            let truth = sim
                .log
                .truth
                .tcp
                .iter()
                .find(|(n, _)| *n == st.name)
                .unwrap()
                .1;
            let e_mm = (st.tcp - truth).norm() * 1e3;
            assert!(e_mm < 1e-6, "{method} {}: {e_mm:e} mm", st.name);
        }
    }
}

#[test]
fn bad_adaptive_settings_exit_2_naming_the_key() {
    let dir = temp_dir("adaptive-bad");
    for (name, table, needles) in [
        (
            "min above max",
            "min_touches = 8\nmax_touches = 6",
            vec!["adaptive_probing.max_touches", "min_touches"],
        ),
        (
            "negative std",
            "target_std_mm = -0.01",
            vec!["adaptive_probing.target_std_mm", "positive"],
        ),
        ("unknown key", "target_mm = 0.01", vec!["target_mm"]),
        (
            "too few",
            "min_touches = 4",
            vec!["adaptive_probing.min_touches"],
        ),
        (
            "confidence",
            "stop_confidence = 1.5",
            vec!["adaptive_probing.stop_confidence"],
        ),
        (
            "residual",
            "residual_limit_mm = 0.0",
            vec!["adaptive_probing.residual_limit_mm"],
        ),
    ] {
        let path = dir.join("bad.toml");
        std::fs::write(&path, format!("[adaptive_probing]\n{table}\n")).unwrap();
        let out = tcpcal(&["check", path.to_str().unwrap()]);
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` not in {err}");
        }
    }
}

#[test]
fn after_the_ring_the_next_touch_goes_where_the_centre_is_least_known() {
    // Pole + a ring of 4 at 45° leave the centre least known along the pole axis: the
    // next touches go to the pole; the first five are the fixed pattern's.
    let (touches, _) = play(Vec3::zeros(), &settings(1e-9, 8, 8), |_| 0.0);
    let polar: Vec<f64> = touches
        .iter()
        .map(|p| p.normalize().z.acos().to_degrees())
        .collect();
    for (i, expected) in [0.0, 45.0, 45.0, 45.0, 45.0, 0.0, 0.0, 0.0]
        .iter()
        .enumerate()
    {
        assert!((polar[i] - expected).abs() < 1e-6, "touch {i}: {polar:?}");
    }
}

#[test]
fn planning_a_touch_allocates_nothing() {
    // A noisy group of 9 touches: every next-touch decision (fit, uncertainty, spot)
    // runs on the stack, as a recorder answering each touch needs.
    let noise = |i: usize| 4e-6 * (i as f64 * 1.7).cos();
    let (touches, _) = play(Vec3::zeros(), &settings(1e-9, 9, 9), noise);
    let (g, s) = (geometry(), settings(1e-9, 12, 12));
    let mut plans = Vec::with_capacity(touches.len() + 1);
    let allocations = crate::allocation::allocations_during(|| {
        for n in 0..=touches.len() {
            plans.push(plan_next(&touches[..n], n, &g, &s));
        }
    });
    assert_eq!(allocations, 0);
    assert!(plans.iter().all(|p| matches!(p, Plan::Touch(_))));
}
