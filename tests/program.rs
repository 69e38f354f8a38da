//! `tcpcal program` and `tcpcal import-krl-dat`: the generated programs' targets parsed
//! back equal the planned moves (which are the simulator's), one capture per touch in
//! order, the configuration data, the locating stage, the KUKA data-list reader, bad
//! input.
//!
//! Number precision: every number is written with 10 significant digits, so a parsed
//! value is within 5e-10 of its magnitude (plus 1e-13 absolute, the zero snap) of the
//! planned one; the tests allow 1e-9 relative. On the controller URScript, KRL and
//! RAPID hold 32-bit floats: 6e-8 relative, 0.06 µm at 1 m, 0.2 µrad at π.

#![allow(clippy::needless_range_loop)] // parallel arrays of parsed and planned numbers

use crate::util::{tcpcal, temp_dir, text};
use std::path::{Path, PathBuf};
use tcpcal::commands::program::{ProgramArgs, program_files, program_spec};
use tcpcal::math::{Mat3, Vec3, abc_to_matrix, quaternion_to_matrix, rotvec_to_matrix};
use tcpcal::program::ProgramSpec;
use tcpcal::program::targets::{plan_program, world_with_sphere_at};
use tcpcal::program::units::{abb_confdata, kuka_status_turn};
use tcpcal::robot::Joints;

/// A scenario of the repository.
fn scenario(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// The arguments of `program` for `target`.
fn args(file: &Path, target: &str, transport: Option<&str>, locate: bool) -> ProgramArgs {
    ProgramArgs {
        scenario: file.to_path_buf(),
        target: target.into(),
        out: None,
        host: Some("127.0.0.1".into()),
        port: 30002,
        locate,
        max_shift_mm: None,
        transport: transport.map(Into::into),
        plan: false,
    }
}

/// The spec and the generated files' texts (program first).
fn generate(
    file: &Path,
    target: &str,
    transport: Option<&str>,
    locate: bool,
) -> (ProgramSpec, Vec<String>) {
    let spec = program_spec(&args(file, target, transport, locate)).expect("a program");
    let texts = program_files(&spec, Path::new("tcpcal_test.prg"))
        .into_iter()
        .map(|(_, t)| t)
        .collect();
    (spec, texts)
}

/// The numbers of `text` (separated by anything that is not part of a number).
fn numbers(text: &str) -> Vec<f64> {
    text.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'E' || c == '+'))
        .filter(|s| !s.is_empty() && s != &"-")
        .filter_map(|s| s.parse().ok())
        .collect()
}

/// `a` equals `b` within the written precision.
fn close(a: f64, b: f64, what: &str) {
    let bound = 1e-9 * a.abs().max(b.abs()).max(1e-3) + 2e-13;
    assert!((a - b).abs() <= bound, "{what}: parsed {a}, planned {b}");
}

/// The text between `open` and the next `close` after `from`.
fn between<'a>(line: &'a str, open: &str, close_with: &str) -> &'a str {
    let s = &line[line.find(open).expect("opening") + open.len()..];
    &s[..s.find(close_with).expect("closing")]
}

/// The arguments of a `tcpcal_touch(…)` line.
fn touch_args(line: &str) -> &str {
    let l = line.trim();
    l.strip_prefix("tcpcal_touch(")
        .and_then(|r| r.strip_suffix(')'))
        .expect("a touch call")
}

/// The rotation angle between two rotations.
fn angle(a: &Mat3, b: &Mat3) -> f64 {
    tcpcal::math::rotation_angle_between(a, b)
}

/// Every planned move of a spec in order: `(seq, group, move)`.
fn moves(spec: &ProgramSpec) -> Vec<(usize, usize, usize)> {
    spec.touches()
}

#[test]
fn urscript_targets_parse_back_to_the_planned_moves() {
    let (spec, texts) = generate(&scenario("exact.toml"), "urscript", None, false);
    let program = &texts[0];
    let touches: Vec<&str> = program
        .lines()
        .filter(|l| l.trim_start().starts_with("tcpcal_touch("))
        .collect();
    let groups: Vec<&str> = program
        .lines()
        .filter(|l| l.trim_start().starts_with("tcpcal_group("))
        .collect();
    assert_eq!(touches.len(), spec.plan.touch_count());
    assert_eq!(groups.len(), spec.plan.groups.len());
    for ((seq, g, m), line) in moves(&spec).into_iter().zip(&touches) {
        let planned = &spec.plan.groups[g].moves[m];
        let v = numbers(touch_args(line));
        assert_eq!(v[0] as usize, seq, "{line}");
        for i in 0..3 {
            close(v[1 + i], planned.start.translation[i], "position (m)");
            close(v[7 + i], planned.direction[i], "direction");
        }
        let r = rotvec_to_matrix(&Vec3::new(v[4], v[5], v[6]));
        assert!(angle(&r, &planned.start.rotation) < 1e-9, "{line}");
        close(v[10], planned.search, "search (m)");
    }
    // The joint targets of every group start: the planned configuration's joints.
    for (group, line) in spec.plan.groups.iter().zip(&groups) {
        let q = numbers(between(line, "], [", "])"));
        for i in 0..6 {
            close(q[i], group.moves[0].joints[i], "joint (rad)");
        }
    }
}

#[test]
fn krl_targets_status_turn_and_joints_parse_back_to_the_planned_moves() {
    let (spec, texts) = generate(&scenario("exact.toml"), "krl", None, false);
    let (src, dat) = (&texts[0], &texts[1]);
    let calls: Vec<&str> = src
        .lines()
        .filter(|l| l.trim_start().starts_with("TOUCH("))
        .collect();
    assert_eq!(calls.len(), spec.plan.touch_count());
    for ((seq, g, m), call) in moves(&spec).into_iter().zip(&calls) {
        let group = &spec.plan.groups[g];
        let planned = &group.moves[m];
        assert!(call.contains(&format!("TOUCH({seq}, TS_{seq},")), "{call}");
        let v = numbers(call.split_once(&format!("TS_{seq},")).expect("args").1);
        for i in 0..3 {
            close(v[i], planned.direction[i], "direction");
        }
        close(v[3], planned.search * 1e3, "search (mm)");
        let decl = dat
            .lines()
            .find(|l| l.starts_with(&format!("DECL E6POS TS_{seq}=")))
            .expect("the target");
        let p = numbers(between(decl, "={", "}"));
        for i in 0..3 {
            close(p[i], planned.start.translation[i] * 1e3, "position (mm)");
        }
        let r = abc_to_matrix(p[3].to_radians(), p[4].to_radians(), p[5].to_radians());
        assert!(angle(&r, &planned.start.rotation) < 1e-9, "{decl}");
        let (s, t) = kuka_status_turn(&group.configuration, &planned.joints);
        assert!(
            decl.contains(&format!(",S {s},T {t},")),
            "{decl}: S {s}, T {t}"
        );
        if m == 0 {
            let j = dat
                .lines()
                .find(|l| l.starts_with(&format!("DECL E6AXIS TJ_{seq}=")))
                .expect("the joint target");
            let q = numbers(between(j, "={", "}"));
            // A1 1, A2 2, … : every other number is an axis index.
            for i in 0..6 {
                close(q[2 * i + 1], planned.joints[i].to_degrees(), "joint (deg)");
            }
            assert!(src.contains(&format!("GROUP_START(TJ_{seq}, TS_{seq})")));
        }
    }
}

#[test]
fn rapid_targets_confdata_and_joints_parse_back_to_the_planned_moves() {
    let (spec, texts) = generate(&scenario("exact.toml"), "rapid", None, false);
    let module = &texts[0];
    let calls: Vec<&str> = module
        .lines()
        .filter(|l| l.trim_start().starts_with("Touch ") && l.contains("pT_"))
        .collect();
    assert_eq!(calls.len(), spec.plan.touch_count());
    for ((seq, g, m), call) in moves(&spec).into_iter().zip(&calls) {
        let group = &spec.plan.groups[g];
        let planned = &group.moves[m];
        assert!(
            call.trim_start()
                .starts_with(&format!("Touch {seq}, pT_{seq},")),
            "{call}"
        );
        let v = numbers(call.split_once(&format!("pT_{seq},")).expect("args").1);
        for i in 0..3 {
            close(v[i], planned.direction[i], "direction");
        }
        close(v[3], planned.search * 1e3, "search (mm)");
        let decl = module
            .lines()
            .find(|l| l.contains(&format!("CONST robtarget pT_{seq} :=")))
            .expect("the robtarget");
        let p = numbers(decl.split_once(":=").expect("value").1);
        for i in 0..3 {
            close(p[i], planned.start.translation[i] * 1e3, "position (mm)");
        }
        let r = quaternion_to_matrix(p[3], p[4], p[5], p[6]).expect("a quaternion");
        assert!(angle(&r, &planned.start.rotation) < 1e-9, "{decl}");
        let cf = abb_confdata(&group.configuration, &planned.joints);
        assert_eq!([p[7], p[8], p[9], p[10]], cf.map(f64::from), "{decl}");
        if m == 0 {
            let j = module
                .lines()
                .find(|l| l.contains(&format!("CONST jointtarget jG_{seq} :=")))
                .expect("the joint target");
            let q = numbers(j.split_once(":=").expect("value").1);
            for i in 0..6 {
                close(q[i], planned.joints[i].to_degrees(), "joint (deg)");
            }
        }
    }
}

#[test]
fn each_program_captures_once_per_touch_in_order_the_controller_s_own_way() {
    for target in ["urscript", "krl", "rapid"] {
        let (spec, texts) = generate(&scenario("exact.toml"), target, Some("socket"), false);
        let all = texts.join("\n");
        let (call, capture) = match target {
            "urscript" => (
                "  tcpcal_touch(",
                "get_actual_joint_positions_history(TRIGGER_HISTORY_STEPS)",
            ),
            "krl" => ("  TOUCH(", "HIT_AXIS = $AXIS_INT"),
            _ => ("    Touch ", "CalcJointT(pFound, tool0 \\WObj:=wobj0)"),
        };
        // One capture site, reached once per touch call; the calls numbered 1..N in order.
        assert_eq!(all.matches(capture).count(), 1, "{target}");
        let seqs: Vec<usize> = all
            .lines()
            .filter(|l| l.starts_with(call) && !l.contains("PROC"))
            .map(|l| numbers(&l[call.len()..])[0] as usize)
            .collect();
        assert_eq!(
            seqs,
            (1..=spec.plan.touch_count()).collect::<Vec<_>>(),
            "{target}"
        );
        assert!(!all.contains("tool_contact("), "{target}");
        assert!(!all.contains("CJointT()"), "{target}");
        // The protocol's first lines and the header in the controller's units.
        for line in spec.preamble() {
            let start: String = line.chars().take(60).collect();
            assert!(all.contains(&start), "{target}: {line}");
        }
        assert!(all.contains(&format!("# expected_touches={}", spec.plan.touch_count())));
    }
    let (_, texts) = generate(&scenario("exact.toml"), "rapid", None, false);
    assert_eq!(texts[0].matches("SearchL \\Stop, sdiProbe").count(), 1);
    let (_, texts) = generate(&scenario("exact.toml"), "krl", None, false);
    assert!(texts[0].contains("$MEAS_PULSE[PROBE_INPUT]"));
    assert!(texts[0].contains("HIT_POS = $POS_INT"));
}

#[test]
fn plan_follows_the_simulator_s_moves() {
    // A noise-free simulated calibration: every recorded flange position lies on its
    // planned search line, within the search distance, at the planned orientation.
    let file = scenario("exact.toml");
    let spec = program_spec(&args(&file, "urscript", None, false)).expect("a program");
    let s = tcpcal::scenario::Scenario::load(&file).expect("scenario");
    let streams = tcpcal::probing::streams::TrialStreams::new(s.seed, 0);
    let world = s.trial_world(&mut streams.robot()).expect("world");
    let sim = tcpcal::probing::simulate::simulate_calibration(
        &world,
        &s.procedure,
        &tcpcal::probing::touch::ProbingModels::from(&s),
        &s.operator,
        &s.styli,
        tcpcal::probing::simulate::CalibrationKinds {
            sphere: true,
            pin: false,
        },
        &streams.calibration(0),
    )
    .expect("simulated");
    assert!(sim.faults.is_empty());
    assert_eq!(sim.log.len(), spec.plan.touch_count());
    for (i, (_, g, m)) in moves(&spec).into_iter().enumerate() {
        let planned = &spec.plan.groups[g].moves[m];
        let along = sim.log.positions[i] - planned.start.translation;
        let t = along.dot(&planned.direction);
        assert!((along - planned.direction * t).norm() < 1e-9, "touch {i}");
        assert!(t > 0.0 && t < planned.search, "touch {i}: {t}");
        assert!(angle(&sim.log.rotations[i], &planned.start.rotation) < 1e-12);
    }
}

#[test]
fn with_locate_the_later_targets_are_the_procedure_s_at_the_located_centre() {
    let file = scenario("exact.toml");
    let (spec, texts) = generate(&file, "urscript", None, true);
    let program = &texts[0];
    let n_styli = spec.styli.len();
    assert_eq!(
        spec.plan.groups.iter().filter(|g| g.locate).count(),
        n_styli
    );
    // The locate exchange right after each stylus's locating group.
    let lines: Vec<&str> = program.lines().collect();
    for (k, s) in spec.styli.iter().enumerate() {
        let ask = lines
            .iter()
            .position(|l| l.trim() == format!("ask_locate({k}, True)"))
            .expect("an ask");
        assert!(lines[ask - 1].trim_start().starts_with("tcpcal_touch("));
        assert!(program.contains(&spec.locate_line(&s.name)));
        assert!(
            spec.locate_line(&s.name)
                .starts_with(&format!("# locate: stylus={} tcp_mm=", s.name))
        );
    }
    // The program shifts every later start by (located − planned), orientation kept:
    // that is the procedure planned at the located centre, on the same configuration.
    let s = tcpcal::scenario::Scenario::load(&file).expect("scenario");
    let nominal =
        tcpcal::world::World::new(s.robot.clone(), s.tool.clone(), s.scene).expect("world");
    let shift = Vec3::new(0.0021, -0.0013, 0.0008);
    let located = world_with_sphere_at(&nominal, &(s.scene.sphere_center + shift)).expect("world");
    let at_located = plan_program(
        &located,
        &s.procedure,
        &s.styli,
        s.controller.approach_speed,
        true,
    )
    .expect("plan");
    let touches: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| l.trim_start().starts_with("tcpcal_touch("))
        .collect();
    for ((_, g, m), line) in moves(&spec).into_iter().zip(&touches) {
        if spec.plan.groups[g].locate {
            continue;
        }
        let v = numbers(touch_args(line));
        let want = &at_located.groups[g].moves[m];
        for i in 0..3 {
            close(
                v[1 + i] + shift[i],
                want.start.translation[i],
                "shifted position (m)",
            );
            close(v[7 + i], want.direction[i], "direction");
        }
        let r = rotvec_to_matrix(&Vec3::new(v[4], v[5], v[6]));
        assert!(angle(&r, &want.start.rotation) < 1e-9);
        assert_eq!(
            at_located.groups[g].configuration,
            spec.plan.groups[g].configuration
        );
    }
}

#[test]
fn located_center_recovers_the_sphere_from_one_orientation() {
    use tcpcal::program::locate::{check_shift, located_center};
    let rotation = abc_to_matrix(0.3, -0.2, 3.0);
    let tcp = Vec3::new(-0.00187, -0.000023, 0.389313);
    let center = Vec3::new(0.2461, 0.9062, 0.2851);
    let rho = 0.0135;
    let normals = [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.7, 0.0, 0.7),
        Vec3::new(-0.7, 0.0, 0.7),
        Vec3::new(0.0, 0.7, 0.7),
        Vec3::new(0.0, -0.7, 0.7),
    ];
    let flange: Vec<Vec3> = normals
        .iter()
        .map(|n| center + n.normalize() * rho - rotation * tcp)
        .collect();
    let found = located_center(&flange, &rotation, &tcp, rho).expect("located");
    assert!((found.center - center).norm() < 1e-12, "{:?}", found.center);
    assert!((found.free.expect("free-radius fit").radius - rho).abs() < 1e-9);
    assert!(found.rms < 1e-12, "{}", found.rms);
    let nominal = center - Vec3::new(0.002, 0.0, 0.0);
    assert!(check_shift(&found.center, &nominal, 0.005).is_ok());
    assert!(check_shift(&found.center, &nominal, 0.001).is_err());
    assert!(located_center(&flange[..3], &rotation, &tcp, rho).is_err());
}

/// A data list with `CAPT_POS`/`CAPT_AXIS` of the sphere rows of a touch log, as the
/// controller writes them (6 decimals).
fn filled_dat(dat: &str, log: &tcpcal::touchlog::TouchLog) -> String {
    let mut out = dat.replace("ENDDAT\n", "");
    let joints = log.joints.as_ref().expect("joints");
    let mut seq = 0;
    for g in log
        .groups
        .iter()
        .filter(|g| g.kind == tcpcal::touchlog::TouchKind::Sphere)
    {
        for i in g.start..g.end {
            seq += 1;
            let p = log.positions[i] * 1e3;
            let (a, b, c) = tcpcal::math::matrix_to_abc(&log.rotations[i]);
            out.push_str(&format!(
                "CAPT_POS[{seq}]={{X {:.6},Y {:.6},Z {:.6},A {:.6},B {:.6},C {:.6},S 2,T 35,E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}}\n",
                p.x, p.y, p.z, a.to_degrees(), b.to_degrees(), c.to_degrees()
            ));
            let q = joints[i].map(f64::to_degrees);
            out.push_str(&format!(
                "CAPT_AXIS[{seq}]={{A1 {:.6},A2 {:.6},A3 {:.6},A4 {:.6},A5 {:.6},A6 {:.6},E1 0.0,E2 0.0,E3 0.0,E4 0.0,E5 0.0,E6 0.0}}\n",
                q[0], q[1], q[2], q[3], q[4], q[5]
            ));
        }
    }
    out.push_str("ENDDAT\n");
    out
}

#[test]
fn krl_data_list_round_trips_into_the_simulator_s_touch_log() {
    let dir = temp_dir("krl-dat");
    let file = scenario("paper_table2.toml");
    let export = dir.join("sim.csv");
    let o = tcpcal(&[
        "simulate",
        file.to_str().unwrap(),
        "--export",
        export.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let sim = tcpcal::touchlog::read_touch_log(&export).expect("the export");
    let src = dir.join("probe.src");
    let o = tcpcal(&[
        "program",
        file.to_str().unwrap(),
        "--target",
        "krl",
        "--transport",
        "datalist",
        "--out",
        src.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let dat = std::fs::read_to_string(dir.join("probe.dat")).expect("the .dat");
    let filled = dir.join("exported.dat");
    std::fs::write(&filled, filled_dat(&dat, &sim)).expect("write");
    let out = dir.join("imported.csv");
    let o = tcpcal(&[
        "import-krl-dat",
        filled.to_str().unwrap(),
        "--scenario",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let imported = tcpcal::touchlog::read_touch_log(&out).expect("the import");
    let sphere: Vec<_> = sim
        .groups
        .iter()
        .filter(|g| g.kind == tcpcal::touchlog::TouchKind::Sphere)
        .collect();
    assert_eq!(imported.groups.len(), sphere.len());
    let (sim_q, imp_q) = (
        sim.joints.as_ref().unwrap(),
        imported.joints.as_ref().unwrap(),
    );
    for (gi, g) in imported.groups.iter().zip(&sphere) {
        assert_eq!(gi.label, g.label);
        assert_eq!(imported.styli[gi.stylus].name, sim.styli[g.stylus].name);
        for (i, j) in (gi.start..gi.end).zip(g.start..g.end) {
            // 6 decimals of mm and degrees: 5e-10 m, 1e-8 rad.
            assert!((imported.positions[i] - sim.positions[j]).norm() < 1e-9);
            assert!(angle(&imported.rotations[i], &sim.rotations[j]) < 3e-8);
            for k in 0..6 {
                assert!((imp_q[i][k] - sim_q[j][k]).abs() < 2e-8);
            }
        }
    }
    assert_eq!(imported.sphere_radius, sim.sphere_radius);
    // A malformed entry names its line.
    let broken = dir.join("broken.dat");
    let bad = filled_dat(&dat, &sim).replacen("CAPT_AXIS[1]={A1 ", "CAPT_AXIS[1]={A1 x", 1);
    std::fs::write(&broken, bad).expect("write");
    let o = tcpcal(&[
        "import-krl-dat",
        broken.to_str().unwrap(),
        "--scenario",
        file.to_str().unwrap(),
        "--out",
        dir.join("no.csv").to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("broken.dat:") && err.contains("`A1` is not a number"),
        "{err}"
    );
}

#[test]
fn program_bad_input_exits_2_with_a_clear_message() {
    let dir = temp_dir("program-bad");
    let file = scenario("exact.toml");
    let f = file.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut a = vec!["program", f];
        a.extend_from_slice(extra);
        let out = dir.join("p.out");
        a.extend_from_slice(&["--out", out.to_str().unwrap()]);
        tcpcal(&a)
    };
    let o = run(&["--target", "fanuc"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o).1.contains("unknown target `fanuc`"),
        "{:?}",
        text(&o)
    );
    let o = run(&["--target", "urscript", "--transport", "file"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("cannot use `file`"), "{:?}", text(&o));
    let o = run(&["--target", "krl", "--locate"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--transport socket"), "{:?}", text(&o));
    // An unknown key of the scenario.
    let original = std::fs::read_to_string(&file).unwrap();
    let unknown = dir.join("unknown.toml");
    std::fs::write(
        &unknown,
        original.replace("[sphere]", "[sphere]\ncentre_mm = [0, 0, 0]"),
    )
    .unwrap();
    let o = tcpcal(&[
        "program",
        unknown.to_str().unwrap(),
        "--target",
        "urscript",
        "--out",
        dir.join("u").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("centre_mm"), "{:?}", text(&o));
    // A sphere out of reach: the plan's poses are unreachable.
    let far = dir.join("far.toml");
    std::fs::write(
        &far,
        original.replace("[245.1135, 907.839, 284.0553]", "[4000.0, 0.0, 300.0]"),
    )
    .unwrap();
    let o = tcpcal(&[
        "program",
        far.to_str().unwrap(),
        "--target",
        "rapid",
        "--out",
        dir.join("f").to_str().unwrap(),
    ]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("stylus `main`") && err.contains("start of the group"),
        "{err}"
    );
    assert!(!dir.join("f").exists());
}

/// `summary.json` of a run without its timing.
fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let o = v.as_object_mut().expect("an object");
    o.remove("elapsed_s");
    o.remove("trials_per_s");
    v
}

#[test]
fn placement_uncertainty_zero_leaves_a_study_bit_identical() {
    let dir = temp_dir("placement-zero");
    let original = std::fs::read_to_string(scenario("paper_table2.toml")).expect("scenario");
    let small = original.replace("trials = 10000", "trials = 40");
    let with_key = |value: &str| {
        small.replace(
            "[sphere]\n",
            &format!("[sphere]\nplacement_uncertainty_mm = {value}\n"),
        )
    };
    let mut summaries = Vec::new();
    for (name, body) in [
        ("plain", small.clone()),
        ("zero", with_key("0.0")),
        ("one", with_key("1.0")),
    ] {
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, body).expect("write");
        let out = dir.join(name);
        let o = tcpcal(&[
            "run",
            file.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.code() == Some(0) || o.status.code() == Some(1),
            "{:?}",
            text(&o)
        );
        summaries.push((
            summary_without_timing(&out),
            std::fs::read_to_string(out.join("scenario.used.toml")).ok(),
        ));
    }
    assert_eq!(summaries[0].0, summaries[1].0, "σ = 0 must change nothing");
    assert_eq!(summaries[0].1, summaries[1].1, "nor the resolved scenario");
    assert_ne!(
        summaries[0].0["methods"], summaries[2].0["methods"],
        "σ = 1 mm moves the sphere"
    );
}

#[test]
fn what_each_program_sends_is_a_touch_log_the_reader_takes() {
    // The preamble and header each generator writes, with rows in the controller's units
    // and at the precision its program writes them, read back by the touch-log reader.
    let dir = temp_dir("program-stream");
    let file = scenario("exact.toml");
    let export = dir.join("sim.csv");
    let o = tcpcal(&[
        "simulate",
        file.to_str().unwrap(),
        "--export",
        export.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{:?}", text(&o));
    let sim = tcpcal::touchlog::read_touch_log(&export).expect("the export");
    let sim_q = sim.joints.as_ref().expect("joints");
    for target in ["urscript", "krl", "rapid"] {
        let (spec, _) = generate(&file, target, Some("socket"), false);
        let t = spec.target;
        let mut stream = spec.preamble().join("\n") + "\n" + t.header() + "\n";
        let mut seq = 0;
        for g in sim
            .groups
            .iter()
            .filter(|g| g.kind == tcpcal::touchlog::TouchKind::Sphere)
        {
            for i in g.start..g.end {
                seq += 1;
                let mut v: Vec<f64> = t.position(&sim.positions[i]).to_vec();
                v.extend(t.orientation(&sim.rotations[i]));
                let q = Joints::from(sim_q[i]);
                v.extend(t.joints(&q));
                let numbers: Vec<String> = v.iter().map(|x| format!("{x:.9}")).collect();
                stream.push_str(&format!(
                    "{seq},{},{},sphere,{}\n",
                    sim.styli[g.stylus].name,
                    g.label,
                    numbers.join(",")
                ));
            }
        }
        stream.push_str("# end\n");
        let path = dir.join(format!("{target}.csv"));
        std::fs::write(&path, &stream).expect("write");
        let log =
            tcpcal::touchlog::read_touch_log(&path).unwrap_or_else(|e| panic!("{target}: {e}"));
        assert_eq!(log.len(), seq, "{target}");
        assert_eq!(log.sphere_radius, sim.sphere_radius, "{target}");
        for s in &log.styli {
            let own = sim.styli.iter().find(|x| x.name == s.name).expect("stylus");
            assert_eq!(s.ball_radius, own.ball_radius, "{target}");
        }
        let sphere_rows: Vec<usize> = sim
            .groups
            .iter()
            .filter(|g| g.kind == tcpcal::touchlog::TouchKind::Sphere)
            .flat_map(|g| g.start..g.end)
            .collect();
        for (i, &j) in sphere_rows.iter().enumerate() {
            assert!(
                (log.positions[i] - sim.positions[j]).norm() < 1e-8,
                "{target}"
            );
            assert!(
                angle(&log.rotations[i], &sim.rotations[j]) < 1e-8,
                "{target}"
            );
        }
    }
}

/// `tcpcal simulate` places the true sphere as the study's trial 0 does
/// (`sphere.placement_uncertainty_mm`), writes no pin rows when `pin.enabled = false`,
/// and states the pattern error: with the locating stage of `cell_example.toml` it is
/// micrometres although the sphere is about a millimetre from `center_mm`; without it,
/// the whole placement error.
#[test]
fn simulate_places_the_sphere_and_reports_the_pattern_error_with_and_without_locating() {
    let dir = temp_dir("program-simulate-placement");
    let located = scenario("cell_example.toml");
    let text_of = |s: &Path, name: &str| {
        let out = dir.join(name);
        let message = tcpcal::commands::simulate::simulate(s, &out, Some(7)).expect("simulate");
        let log = tcpcal::touchlog::read_touch_log(&out).expect("reads");
        (message, log)
    };
    let error_of = |message: &str| -> f64 {
        let line = message
            .lines()
            .find(|l| l.starts_with("pattern of stylus `main`"))
            .unwrap_or_else(|| panic!("{message}"));
        line.rsplit(", ")
            .next()
            .and_then(|t| t.trim_end_matches(" mm").parse().ok())
            .unwrap_or_else(|| panic!("{line}"))
    };
    let (message, log) = text_of(&located, "located.csv");
    let planned = Vec3::new(0.245, 0.908, 0.284);
    let truth = log.truth.sphere_center.expect("truth");
    let placement = (truth - planned).norm() * 1e3;
    assert!(placement > 0.3, "the sphere was not placed: {placement} mm");
    assert!(
        log.groups.iter().all(|g| g.label.parse::<u32>().is_ok()),
        "pin rows"
    );
    assert!(error_of(&message) < 0.05, "{message}");
    let unlocated = dir.join("unlocated.toml");
    let body = std::fs::read_to_string(&located)
        .unwrap()
        .replace("locate = true", "locate = false");
    std::fs::write(&unlocated, body).unwrap();
    let (message, log) = text_of(&unlocated, "unlocated.csv");
    assert_eq!(
        log.truth.sphere_center,
        Some(truth),
        "same placement stream"
    );
    assert!((error_of(&message) - placement).abs() < 1e-3, "{message}");
}

/// Without `--host`, a socket program connects to 127.0.0.1, the controller itself on a
/// real arm: `program` says so. With `--host` (or without a socket) it does not, and the
/// program connects where it was told.
#[test]
fn a_socket_program_without_a_host_says_where_it_connects() {
    let dir = temp_dir("program-host");
    let file = scenario("paper_table2.toml");
    let run = |extra: &[&str], out: &str| {
        let (o, out) = program_cli(&file, extra, &dir.join(out));
        assert!(o.status.success(), "{:?}", text(&o));
        (
            text(&o).0,
            std::fs::read_to_string(&out).expect("the program"),
        )
    };
    let (said, script) = run(&["--target", "urscript"], "default.script");
    assert!(said.contains("127.0.0.1:30002 (no --host)"), "{said}");
    assert!(script.contains("HOST = \"127.0.0.1\""));
    let (said, script) = run(
        &["--target", "urscript", "--host", "192.168.1.10"],
        "given.script",
    );
    assert!(!said.contains("no --host"), "{said}");
    assert!(script.contains("HOST = \"192.168.1.10\""));
    let (said, _) = run(&["--target", "krl", "--transport", "datalist"], "probe.src");
    assert!(!said.contains("no --host"), "{said}");
}

/// A scenario that locates (`[procedure] locate = true`, as `cell_example.toml` does and
/// its simulation does) gives the locating program without `--locate`: the same program
/// as with it. A transport without the recorder's answer is then refused (exit 2).
#[test]
fn a_locating_scenario_gives_a_locating_program() {
    let dir = temp_dir("program-scenario-locates");
    let file = scenario("cell_example.toml");
    let run = |extra: &[&str], out: &str| program_cli(&file, extra, &dir.join(out));
    let (o, plain) = run(&["--target", "urscript"], "plain.script");
    assert!(o.status.success(), "{:?}", text(&o));
    let (o, flagged) = run(&["--target", "urscript", "--locate"], "flagged.script");
    assert!(o.status.success(), "{:?}", text(&o));
    let script = std::fs::read_to_string(&plain).unwrap();
    assert_eq!(script, std::fs::read_to_string(&flagged).unwrap());
    assert!(script.contains("# locate:"), "no locating request");
    let (o, _) = run(&["--target", "krl"], "probe.src");
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("[procedure] locate = true") && err.contains("--transport socket"),
        "{err}"
    );
}

/// `tcpcal program FILE --out OUT EXTRA…`: its output and `out`.
fn program_cli(file: &Path, extra: &[&str], out: &Path) -> (std::process::Output, PathBuf) {
    let mut a = vec![
        "program",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    a.extend_from_slice(extra);
    (tcpcal(&a), out.to_path_buf())
}
