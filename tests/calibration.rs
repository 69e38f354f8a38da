//! The TCP methods: exactness without noise, invariances, the paper's Table 1, and
//! degenerate data.

use crate::util::cell::{Cell, CellSpec, cell, paper_orientations, random_tilt};
use crate::util::method;
use proptest::prelude::*;
use rand::SeedableRng;
use tcpcal::Error;
use tcpcal::calibration::tcp_joint::{JointTouch, residual_and_gradient};
use tcpcal::calibration::{CalibrationOptions, Method, SphereFit, calibrate};
use tcpcal::math::{Mat3, Vec3, mm, to_mm, vec_mm};
use tcpcal::touchlog::{TouchKind, TouchLog, TouchLogBuilder, TouchRow};

fn run(log: &TouchLog, method: Method, fit: SphereFit) -> tcpcal::calibration::Calibration {
    calibrate(
        log,
        &CalibrationOptions {
            method,
            sphere_fit: fit,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{method} / {fit}: {e}"))
}

fn max_error_mm(c: &Cell, method: Method, fit: SphereFit) -> f64 {
    let result = run(&c.log, method, fit);
    result
        .styli
        .iter()
        .map(|s| {
            let k = c.log.stylus_index(&s.name).unwrap();
            to_mm((s.tcp - c.tcp[k]).norm())
        })
        .fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn zero_noise_recovers_every_tcp(
        seed in any::<u64>(), styli in 1usize..=3, orientations in 4usize..=8,
        touches in 5usize..=12, tilt in 20.0f64..60.0,
    ) {
        let spec = CellSpec { styli, orientations, touches, max_tilt_deg: tilt, points: true, ..CellSpec::default() };
        let c = cell(seed, &spec);
        for (method, fit) in [
            (method("virtual-reference"), SphereFit::Algebraic),
            (method("virtual-reference"), SphereFit::Geometric),
            (method("virtual-reference"), SphereFit::KnownRadius),
            (method("stacked"), SphereFit::Algebraic),
            (method("joint"), SphereFit::Algebraic),
            (method("four-point"), SphereFit::Algebraic),
        ] {
            let e = max_error_mm(&c, method, fit);
            prop_assert!(e < 1e-6, "{method}/{fit}: error {e:e} mm");
        }
        // The joint method with unknown radii too.
        let mut free = c.clone();
        free.log.sphere_radius = None;
        let e = max_error_mm(&free, method("joint"), SphereFit::Algebraic);
        prop_assert!(e < 1e-6, "joint with free radii: error {e:e} mm");
        let result = run(&c.log, method("joint"), SphereFit::Algebraic);
        prop_assert!((result.sphere_center.unwrap() - c.center).norm() < 1e-9);
    }

    #[test]
    fn joint_jacobian_matches_finite_differences(
        seed in any::<u64>(), tx in -0.2f64..0.2, ty in -0.2f64..0.2, tz in 0.05f64..0.4,
    ) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let rotation = random_tilt(&mut rng, 1.5);
        let touch = JointTouch { stylus: 0, station: 0, rotation, position: Vec3::new(0.3, 0.8, 0.5) };
        let tcp = Vec3::new(tx, ty, tz);
        let center = Vec3::new(0.25, 0.9, 0.3);
        let rho = 0.0135;
        let (e, dt, dc) = residual_and_gradient(&touch, &tcp, &center, rho);
        let h = 1e-7;
        for i in 0..3 {
            let mut tp = tcp; tp[i] += h;
            let mut tm = tcp; tm[i] -= h;
            let fd = (residual_and_gradient(&touch, &tp, &center, rho).0 - residual_and_gradient(&touch, &tm, &center, rho).0) / (2.0 * h);
            prop_assert!((fd - dt[i]).abs() < 1e-7, "dt[{i}] {fd} vs {}", dt[i]);
            let mut cp = center; cp[i] += h;
            let mut cm = center; cm[i] -= h;
            let fd = (residual_and_gradient(&touch, &tcp, &cp, rho).0 - residual_and_gradient(&touch, &tcp, &cm, rho).0) / (2.0 * h);
            prop_assert!((fd - dc[i]).abs() < 1e-7, "dc[{i}] {fd} vs {}", dc[i]);
        }
        let fd = (residual_and_gradient(&touch, &tcp, &center, rho + h).0 - residual_and_gradient(&touch, &tcp, &center, rho - h).0) / (2.0 * h);
        prop_assert!((fd + 1.0).abs() < 1e-7);
        prop_assert!(e.is_finite());
    }
}

/// Rebuilds a log with every pose moved by the rigid transform `(q, d)`, groups
/// optionally reversed and rows within each group optionally reversed.
fn transformed(
    log: &TouchLog,
    q: &Mat3,
    d: &Vec3,
    reverse_groups: bool,
    reverse_rows: bool,
) -> TouchLog {
    let mut b = TouchLogBuilder::new();
    let mut groups: Vec<_> = log.groups.iter().collect();
    if reverse_groups {
        groups.reverse();
    }
    for g in groups {
        let mut rows: Vec<usize> = (g.start..g.end).collect();
        if reverse_rows {
            rows.reverse();
        }
        for i in rows {
            let row = TouchRow::pose(q * log.positions[i] + d, q * log.rotations[i]);
            b.push(&log.styli[g.stylus].name, &g.label, g.kind, row)
                .unwrap();
        }
    }
    let mut out = b.finish().unwrap();
    out.sphere_radius = log.sphere_radius;
    for s in &mut out.styli {
        s.ball_radius = log.styli[log.stylus_index(&s.name).unwrap()].ball_radius;
    }
    out
}

/// Invariances hold to rounding: the iterative solvers stop at 1e-12 m steps and a
/// metre-sized cell carries ~1e-16 m rounding per residual; 1e-7 mm is far above both
/// and far below anything physical.
const INVARIANCE_MM: f64 = 1e-7;

#[test]
fn invariant_under_base_change_and_ordering() {
    let spec = CellSpec {
        styli: 2,
        orientations: 6,
        touches: 7,
        noise_m: mm(0.005),
        points: true,
        ..CellSpec::default()
    };
    let c = cell(11, &spec);
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let q = random_tilt(&mut rng, 3.0);
    let d = vec_mm(120.0, -340.0, 55.0);
    for method in Method::all() {
        let base = run(&c.log, method, SphereFit::Algebraic);
        // A rigid change of the base frame never changes the TCPs.
        let moved = run(
            &transformed(&c.log, &q, &d, false, false),
            method,
            SphereFit::Algebraic,
        );
        for (a, b) in base.styli.iter().zip(&moved.styli) {
            // `joint` frees ρ here (`--radius auto`): the flatter valley leaves its
            // iteration ~1e-8 mm from the minimum, inside the invariance tolerance.
            assert!(
                to_mm((a.tcp - b.tcp).norm()) < INVARIANCE_MM,
                "{method}: base change moved the TCP by {:e} mm",
                to_mm((a.tcp - b.tcp).norm())
            );
        }
        // Row order within a group never matters.
        let rows = run(
            &transformed(&c.log, &Mat3::identity(), &Vec3::zeros(), false, true),
            method,
            SphereFit::Algebraic,
        );
        for (a, b) in base.styli.iter().zip(&rows.styli) {
            assert!(
                to_mm((a.tcp - b.tcp).norm()) < INVARIANCE_MM,
                "{method}: row order {:e}",
                to_mm((a.tcp - b.tcp).norm())
            );
        }
        // Group order does not matter for stacked, joint and four-point.
        if method.name() != "virtual-reference" {
            let groups = run(
                &transformed(&c.log, &Mat3::identity(), &Vec3::zeros(), true, false),
                method,
                SphereFit::Algebraic,
            );
            for a in &base.styli {
                let b = groups.stylus(&a.name).unwrap();
                assert!(
                    to_mm((a.tcp - b.tcp).norm()) < INVARIANCE_MM,
                    "{method}: group order {:e} mm",
                    to_mm((a.tcp - b.tcp).norm())
                );
            }
        }
    }
}

/// The paper's cell: Table 1 orientations, TCP (−1.870, −0.023, 389.313) mm, sphere
/// centre (245.1135, 907.839, 284.0553) mm, 5 touches per group (pole + 4 at 45°).
fn paper_log() -> (TouchLog, Vec3, Vec3) {
    let tcp = vec_mm(-1.870, -0.023, 389.313);
    let center = vec_mm(245.1135, 907.839, 284.0553);
    let rho = mm(12.5 + 1.0);
    let mut b = TouchLogBuilder::new();
    for (g, r) in paper_orientations().iter().enumerate() {
        let pole = -(r * tcp).normalize();
        for j in 0..5 {
            let d = if j == 0 {
                pole
            } else {
                crate::util::cell::around(
                    &pole,
                    45f64.to_radians(),
                    j as f64 * std::f64::consts::FRAC_PI_2,
                )
            };
            let p = center + d * rho - r * tcp;
            b.push(
                "main",
                &(g + 1).to_string(),
                TouchKind::Sphere,
                TouchRow::pose(p, *r),
            )
            .unwrap();
        }
    }
    let mut log = b.finish().unwrap();
    log.sphere_radius = Some(mm(12.5));
    log.styli[0].ball_radius = Some(mm(1.0));
    (log, tcp, center)
}

#[test]
fn paper_table1_exact_and_duplicate_flagged() {
    let (log, tcp, center) = paper_log();
    for method in [
        method("virtual-reference"),
        method("stacked"),
        method("joint"),
    ] {
        let r = run(&log, method, SphereFit::Algebraic);
        let s = &r.styli[0];
        assert!(to_mm((s.tcp - tcp).norm()) < 1e-6, "{method}");
        assert!(
            to_mm((s.reference_point - center).norm()) < 1e-6,
            "{method}"
        );
        assert_eq!(s.design.distinct_orientations, 3);
        let sv = s.design.singular_values;
        assert!(
            (sv[0] - 10f64.sqrt()).abs() < 1e-12
                && (sv[1] - 8f64.sqrt()).abs() < 1e-12
                && (sv[2] - 2f64.sqrt()).abs() < 1e-12,
            "{sv:?}"
        );
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("group 1 and group 3 have the same orientation")),
            "{method}: {:?}",
            r.warnings
        );
    }
    // Jacobi on the paper's pattern converges to the same answer.
    let r = run(&log, method("virtual-reference"), SphereFit::Jacobi);
    assert!(to_mm((r.styli[0].tcp - tcp).norm()) < 1e-6);
}

#[test]
fn rotations_about_one_axis_are_an_error_naming_the_direction() {
    // Every orientation is "tool down" rotated about the base z axis: the TCP component
    // along the flange's z axis cannot be seen.
    let (log, ..) = paper_log();
    let mut b = TouchLogBuilder::new();
    let down = tcpcal::math::rot_x(std::f64::consts::PI);
    for g in 0..4 {
        let r = tcpcal::math::rot_z(g as f64 * 0.7) * down;
        for j in 0..5 {
            let i = log.groups[0].start + j;
            b.push(
                "main",
                &g.to_string(),
                TouchKind::Sphere,
                TouchRow::pose(log.positions[i] + Vec3::new(0.0, 0.0, 0.001 * g as f64), r),
            )
            .unwrap();
        }
    }
    let bad = b.finish().unwrap();
    for method in [method("virtual-reference"), method("joint")] {
        match calibrate(
            &bad,
            &CalibrationOptions {
                method,
                ..Default::default()
            },
        ) {
            Err(Error::Degenerate { message, .. }) => {
                assert!(message.contains("one common axis"), "{message}");
                assert!(
                    message.contains("[0.000, 0.000, 1.000]")
                        || message.contains("[0.000, -0.000, 1.000]")
                        || message.contains("[-0.000, 0.000, 1.000]")
                        || message.contains("-1.000]"),
                    "{message}"
                );
            }
            other => panic!("{method}: expected a degenerate-design error, got {other:?}"),
        }
    }
}

#[test]
fn too_few_touches_names_the_group_line() {
    let (mut log, ..) = paper_log();
    // Drop two touches of group 2 by rebuilding it.
    let mut b = TouchLogBuilder::new();
    for g in &log.groups {
        let n = if g.label == "2" { 3 } else { g.len() };
        for i in g.start..g.start + n {
            let mut row = TouchRow::pose(log.positions[i], log.rotations[i]);
            row.line = 10 + i as u64;
            b.push("main", &g.label, g.kind, row).unwrap();
        }
    }
    log = b.finish().unwrap();
    match calibrate(&log, &CalibrationOptions::default()) {
        Err(Error::Table { line, message, .. }) => {
            assert_eq!(line, 15);
            assert!(message.contains("3 touches"), "{message}");
        }
        other => panic!("expected a group-size error, got {other:?}"),
    }
}

#[test]
fn outlier_is_named() {
    let spec = CellSpec {
        orientations: 6,
        touches: 9,
        noise_m: mm(0.002),
        ..CellSpec::default()
    };
    let mut c = cell(21, &spec);
    let i = c.log.groups[2].start + 4;
    c.log.lines = (1..=c.log.len() as u64).collect();
    let dir = (c.log.positions[i] - (c.center - c.log.rotations[i] * c.tcp[0])).normalize();
    c.log.positions[i] += dir * mm(0.2);
    let r = run(&c.log, method("joint"), SphereFit::Algebraic);
    let line = c.log.lines[i];
    // Exactly one outlier is flagged, the moved touch, with its residual (≈ 0.2 mm out)
    // and its group.
    let outliers: Vec<&String> = r
        .warnings
        .iter()
        .filter(|w| w.contains("outlier"))
        .collect();
    assert_eq!(outliers.len(), 1, "{:?}", r.warnings);
    let w = outliers[0];
    let prefix = format!(
        "stylus `main`: touch at line {line} (group `{}`) is an outlier: residual ",
        c.log.groups[2].label
    );
    assert!(w.starts_with(&prefix), "{w}");
    let residual_mm: f64 = w[prefix.len()..]
        .split_whitespace()
        .next()
        .and_then(|v| v.parse().ok())
        .expect("a residual in mm");
    assert!(
        (0.15..0.21).contains(&residual_mm),
        "the moved touch is 0.2 mm out, less what the fit absorbs: {w}"
    );
}

#[test]
fn small_cap_is_warned_with_numbers() {
    let spec = CellSpec {
        cap_deg: 12.0,
        ..CellSpec::default()
    };
    let c = cell(4, &spec);
    let r = run(&c.log, method("virtual-reference"), SphereFit::Algebraic);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("cap of half-angle") && w.contains('°')),
        "{:?}",
        r.warnings
    );
}

/// The method registry is what every front end reads: names are unique, parse back,
/// appear in `calibrate --help` with their summary, and make a study method.
#[test]
fn every_registered_method_is_reachable_by_name() {
    let names: Vec<&str> = Method::all().map(Method::name).collect();
    let mut unique = names.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), names.len(), "{names:?}");
    let help = crate::util::text(&crate::util::tcpcal(&["calibrate", "--help"])).0;
    for m in Method::all() {
        assert_eq!(m.name().parse::<Method>(), Ok(m));
        assert!(help.contains(&format!("- {}:", m.name())), "{help}");
        assert!(help.contains(m.get().summary()), "{help}");
        let spec = CalibrationOptions::from_spec(m.name()).expect("a study method");
        assert_eq!(spec.method, m);
    }
    let err = "nope".parse::<Method>().unwrap_err();
    assert!(err.contains(&names.join(", ")), "{err}");
}

#[test]
fn the_default_joint_solver_is_the_documented_one() {
    // `JointSolver::default()` once ran one iteration (`max_iterations` 0, raised to 1).
    let solver = tcpcal::calibration::tcp_joint::JointSolver::default();
    assert_eq!(solver.max_iterations, 100);
}

/// Every reference log of `tests/data` (`*.csv`), read.
fn reference_logs() -> Vec<(std::path::PathBuf, TouchLog)> {
    let mut logs = Vec::new();
    for entry in std::fs::read_dir(crate::util::data("")).expect("tests/data") {
        let path = entry.expect("an entry").path();
        if path.extension().and_then(|e| e.to_str()) == Some("csv") {
            let log = tcpcal::touchlog::read_touch_log(&path).expect("a reference log");
            logs.push((path, log));
        }
    }
    logs
}

/// `calibrate --json` is written as it goes (the groups' and touches' objects made one
/// at a time): the bytes equal the built value's pretty print, for every reference log,
/// method, `--robust`, with and without a controller TCP.
#[test]
fn streamed_json_equals_the_built_values_pretty_print() {
    use tcpcal::report::ControllerFormat;
    use tcpcal::report::calibration_json::{calibration_json_with_tcp, write_calibration_json};
    let mut compared = 0;
    for (path, log) in reference_logs() {
        for name in ["virtual-reference", "stacked", "joint", "four-point"] {
            for robust in [false, true] {
                let options = CalibrationOptions {
                    method: method(name),
                    robust,
                    ..Default::default()
                };
                let Ok(result) = calibrate(&log, &options) else {
                    continue;
                };
                for tcp in [None, ControllerFormat::by_name("ur")] {
                    let value = calibration_json_with_tcp(&log, &result, tcp);
                    let built = serde_json::to_string_pretty(&value).expect("a value") + "\n";
                    let mut streamed = Vec::new();
                    write_calibration_json(&log, &result, tcp, &mut streamed).expect("a Vec");
                    assert_eq!(
                        String::from_utf8(streamed).expect("UTF-8"),
                        built,
                        "{} {name} robust={robust}",
                        path.display()
                    );
                    compared += 1;
                }
            }
        }
    }
    assert!(compared >= 20, "only {compared} calibrations compared");
}

/// A study's methods share the prepared groups of a log (`calibrate_sharing`): each
/// method's result is the one `calibrate` gives alone, on every reference log, whatever
/// the methods before it.
#[test]
fn methods_sharing_prepared_groups_give_each_method_its_own_result() {
    use tcpcal::calibration::{PreparedInputs, calibrate_sharing};
    let specs = [
        "joint",
        "virtual-reference",
        "four-point",
        "joint:nominal-radius",
        "virtual-reference:geometric",
        "joint:free-radius",
        "stacked",
    ];
    let mut compared = 0;
    let mut derived = 0;
    for (path, log) in reference_logs() {
        // Forwards and backwards: `joint` derives from `joint:free-radius` and back.
        for order in [specs.to_vec(), specs.iter().rev().copied().collect()] {
            let mut prepared = PreparedInputs::default();
            for spec in order {
                let options = CalibrationOptions::from_spec(spec).expect("a method");
                assert!(!options.warning_texts, "a study's options write no warning");
                let shared = calibrate_sharing(&log, &options, &mut prepared);
                let alone = calibrate(&log, &options);
                match (shared, alone) {
                    (Ok(a), Ok(b)) => assert_eq!(a, b, "{spec} on {}", path.display()),
                    (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                    (a, b) => panic!("{spec} on {}: {a:?} vs {b:?}", path.display()),
                }
                compared += 1;
            }
            // joint, virtual-reference and the joint variants prepare alike (algebraic
            // group fits), four-point and the geometric fit otherwise: at most four kept.
            assert!(prepared.kept() <= 4, "{} kept", prepared.kept());
            derived += prepared.derived();
        }
    }
    assert!(compared >= 10 * specs.len(), "{compared} comparisons");
    // Some reference log's `joint` frees every radius, so a derivation happened.
    assert!(derived > 0, "no result was derived");
}

/// A study's options leave out the group reports and touch residuals
/// (`CalibrationOptions::reports`), and nothing else: every estimate, covariance, test
/// and radius is the one with the reports.
#[test]
fn calibrations_without_reports_estimate_the_same() {
    let specs = [
        "joint",
        "virtual-reference",
        "four-point",
        "joint:free-radius",
        "stacked",
    ];
    let mut compared = 0;
    for (path, log) in reference_logs() {
        for spec in specs {
            let lean = CalibrationOptions::from_spec(spec).expect("a method");
            assert!(!lean.reports, "a study's options make no reports");
            let full = CalibrationOptions {
                reports: true,
                ..lean
            };
            let (Ok(a), Ok(b)) = (calibrate(&log, &lean), calibrate(&log, &full)) else {
                continue;
            };
            for (a, b) in a.styli.iter().zip(&b.styli) {
                let what = format!("{spec} on {}", path.display());
                assert!(a.groups.is_empty() && a.residuals.is_empty(), "{what}");
                assert_eq!(a.rms_residual, b.rms_residual, "{what}");
                assert!(!b.groups.is_empty() && !b.residuals.is_empty(), "{what}");
                assert_eq!(a.tcp, b.tcp, "{what}");
                assert_eq!(a.covariance, b.covariance, "{what}");
                assert_eq!(a.dof, b.dof, "{what}");
                assert_eq!(a.consistency, b.consistency, "{what}");
                assert_eq!(a.misfit, b.misfit, "{what}");
                assert_eq!(a.radius, b.radius, "{what}");
                assert_eq!(a.reference_point, b.reference_point, "{what}");
                assert_eq!(a.stations, b.stations, "{what}");
                compared += 1;
            }
        }
    }
    assert!(compared >= 20, "only {compared} calibrations compared");
}
