//! Monte Carlo studies: determinism over threads and shards, gates, adaptive stopping,
//! and every shipped scenario.

use crate::util::{tcpcal, temp_dir, text};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::path::{Path, PathBuf};
use tcpcal::study::accumulator::Statistic;
use tcpcal::study::adaptive::{AdaptiveRule, BatchSummary, batch_size};

const SMOKE: &str = r#"
name = "smoke"
[robot_noise]
repeatability_rp_mm = 0.05
[operator]
lateral_sigma_mm = 0.1
[controller]
cycle_ms = 2.0
[study]
trials = 40
repeats = 2
methods = ["four-point", "virtual-reference", "joint"]
[outputs]
trials_csv = true
plots = false
[[gates]]
metric = "true_error_mm.p95"
method = "joint"
max = 1.0
"#;

fn write_scenario(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("scenario.toml");
    // Make the shipped robot and tool paths resolvable from the temp dir.
    std::fs::write(&path, text).unwrap();
    path
}

/// `tcpcal run SCENARIO --quiet --out OUT`.
fn run_quiet(scenario: &Path, out: &Path) -> std::process::Output {
    tcpcal(&[
        "run",
        scenario.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ])
}

fn summary_without_timing(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("elapsed_s");
    o.remove("trials_per_s");
    v
}

#[test]
fn threads_and_shards_give_identical_results() {
    let dir = temp_dir("determinism");
    let scenario = write_scenario(&dir, SMOKE);
    let s = scenario.to_str().unwrap();
    let run = |args: &[&str]| {
        let out = tcpcal(args);
        let (stdout, err) = text(&out);
        assert!(out.status.success(), "{args:?}: {stdout}{err}");
    };
    let one = dir.join("one");
    let two = dir.join("two");
    run(&[
        "run",
        s,
        "--threads",
        "1",
        "--quiet",
        "--out",
        one.to_str().unwrap(),
    ]);
    run(&[
        "run",
        s,
        "--threads",
        "2",
        "--quiet",
        "--out",
        two.to_str().unwrap(),
    ]);
    assert_eq!(summary_without_timing(&one), summary_without_timing(&two));
    assert_eq!(
        std::fs::read(one.join("trials.csv")).unwrap(),
        std::fs::read(two.join("trials.csv")).unwrap()
    );
    let a = dir.join("a");
    let b = dir.join("b");
    run(&[
        "run",
        s,
        "--shard",
        "1/2",
        "--quiet",
        "--out",
        a.to_str().unwrap(),
    ]);
    run(&[
        "run",
        s,
        "--shard",
        "2/2",
        "--threads",
        "1",
        "--quiet",
        "--out",
        b.to_str().unwrap(),
    ]);
    let merged = dir.join("merged");
    run(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        summary_without_timing(&one),
        summary_without_timing(&merged)
    );
    let v = summary_without_timing(&one);
    assert_eq!(v["trials"], 40);
    assert!(
        v["methods"]["joint"]["main"]["true_error_mm"]["mean"]
            .as_f64()
            .unwrap()
            > 0.0
    );
}

#[test]
fn a_failing_gate_exits_1_and_names_itself() {
    let dir = temp_dir("gate");
    let text_in = SMOKE.replace("max = 1.0", "max = 0.000001");
    let scenario = write_scenario(&dir, &text_in);
    let out = tcpcal(&[
        "run",
        scenario.to_str().unwrap(),
        "--quiet",
        "--trials",
        "10",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    let (stdout, err) = text(&out);
    assert_eq!(out.status.code(), Some(1), "{stdout}{err}");
    assert!(
        stdout.contains("FAIL gate true_error_mm.p95 of joint, stylus main"),
        "{stdout}"
    );
    let v = summary_without_timing(&dir.join("o"));
    assert_eq!(v["gates"][0]["pass"], false);
}

#[test]
fn bad_scenarios_exit_2_with_line_and_key() {
    let dir = temp_dir("bad-run");
    for (name, edit, needles) in [
        (
            "typo",
            ("[study]", "[study]\ntrails = 3"),
            vec!["trails", "line"],
        ),
        ("type", ("trials = 40", "trials = \"many\""), vec!["many"]),
        (
            "negative",
            ("[robot_noise]", "[sphere]\nradius_mm = -1.0\n[robot_noise]"),
            vec!["sphere.radius_mm", "line 4"],
        ),
        (
            "method",
            ("\"joint\"]", "\"jiont\"]"),
            vec!["study.methods", "jiont"],
        ),
        (
            "urdf",
            (
                "[robot_noise]",
                "[robot]\nurdf = \"missing.urdf\"\n[robot_noise]",
            ),
            vec!["robot.urdf", "missing.urdf", "line 4"],
        ),
        (
            "stylus",
            (
                "[robot_noise]",
                "[probe.stylus.uper]\npretravel_axial_um = 5.0\n[robot_noise]",
            ),
            vec!["probe.stylus.uper", "no stylus `uper`", "line 3"],
        ),
        (
            "pole",
            ("[study]", "[verification]\npole = \"side\"\n[study]"),
            vec!["verification.pole", "side"],
        ),
        (
            "gate",
            (
                "metric = \"true_error_mm.p95\"",
                "metric = \"true_error_mm.p97\"",
            ),
            vec!["gates[0].metric"],
        ),
    ] {
        let scenario = write_scenario(&dir, &SMOKE.replace(edit.0, edit.1));
        let out = run_quiet(&scenario, &dir.join("o"));
        let (_, err) = text(&out);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` not in {err}");
        }
    }
}

#[test]
fn every_shipped_scenario_runs_and_its_gates_pass() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut files: Vec<PathBuf> = walk(&root);
    files.sort();
    assert!(!files.is_empty());
    let dir = temp_dir("shipped");
    for f in files {
        let out_dir = dir.join(f.file_stem().unwrap());
        let out = tcpcal(&[
            "run",
            f.to_str().unwrap(),
            "--trials",
            "30",
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let (stdout, err) = text(&out);
        assert!(out.status.success(), "{}: {stdout}{err}", f.display());
        assert!(out_dir.join("summary.json").exists() || out_dir.join("sweep.csv").exists());
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
    out
}

/// Batch summaries of `batches` batches of standard normal values.
fn normal_batches(seed: u64, rule: &mut AdaptiveRule, max_batches: usize) -> usize {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let m = batch_size(0.95);
    for _ in 0..max_batches {
        let mut s = Statistic::default();
        for _ in 0..m {
            let z: f64 = StandardNormal.sample(&mut rng);
            s.add(z);
        }
        if rule.add(BatchSummary {
            estimate: s.mean(),
            uncertainty: s.std(),
            low: s.quantile(0.025),
            high: s.quantile(0.975),
        }) {
            return rule.batches();
        }
    }
    max_batches
}

#[test]
fn adaptive_stopping_stops_where_the_theory_says() {
    assert_eq!(batch_size(0.95), 10_000);
    // For N(0, 1), u = 1: with 2 digits δ = 0.05; the batch-to-batch spread of the 2.5 %
    // quantile of 10⁴ values is √(0.025·0.975/10⁴)/φ(1.96) ≈ 0.027, so s = 0.027/√h and
    // the rule 2s ≤ δ holds on average from h ≈ 1.2; with s itself estimated from a
    // handful of batches it stops within the first few checks.
    let mut rule = AdaptiveRule::new(2);
    assert!((rule.tolerance(1.0) - 0.05).abs() < 1e-15);
    let h = normal_batches(1, &mut rule, 50);
    assert!((2..=6).contains(&h), "2 digits: stopped after {h} batches");
    // With 3 digits δ = 0.005: the quantile ends need h ≥ (2·0.027/0.005)² ≈ 115 batches.
    let mut rule = AdaptiveRule::new(3);
    let h = normal_batches(2, &mut rule, 400);
    assert!(
        (70..=200).contains(&h),
        "3 digits: stopped after {h} batches"
    );
}

#[test]
fn exact_sums_do_not_depend_on_order() {
    let values: Vec<f64> = (0..1000)
        .map(|i| ((i * 7919) % 1000) as f64 * 1e-3 + 1e12 * ((i % 3) as f64 - 1.0))
        .collect();
    let mut a = Statistic::default();
    let mut b = Statistic::default();
    for v in &values {
        a.add(*v);
    }
    let (left, right) = values.split_at(337);
    let mut c = Statistic::default();
    for v in right.iter().rev() {
        b.add(*v);
    }
    for v in left {
        c.add(*v);
    }
    b.merge(&c);
    assert_eq!(a.mean().to_bits(), b.mean().to_bits());
    assert_eq!(a.std().to_bits(), b.std().to_bits());
    assert_eq!(a.quantile(0.95).to_bits(), b.quantile(0.95).to_bits());
}

#[test]
fn paper_reproduces_with_reduced_trials_and_its_gates_pass() {
    let dir = temp_dir("paper");
    let out = tcpcal(&[
        "paper",
        "--trials",
        "200",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{stdout}{err}");
    let md = std::fs::read_to_string(dir.join("paper.md")).unwrap();
    for needle in [
        "## Table 2",
        "## Table 3",
        "## Table 4",
        "0.179",
        "| mean |",
    ] {
        assert!(md.contains(needle), "paper.md lacks `{needle}`");
    }
    for name in ["paper_table2", "paper_table3", "paper_table4"] {
        assert!(dir.join(name).join("summary.json").exists(), "{name}");
    }
    assert!(!stdout.contains("FAIL"), "{stdout}");
}

#[test]
fn a_two_point_sweep_matches_plain_runs_at_each_point() {
    let dir = temp_dir("sweep");
    let sweep = format!(
        "{SMOKE}\n[sweep]\nparameters = [\"robot_noise.repeatability_rp_mm\"]\nvalues = [[0.02, 0.08]]\nmetrics = [\"true_error_mm.mean\", \"repeatability_mm.p95\"]\n"
    );
    let scenario = write_scenario(&dir, &sweep);
    let out = run_quiet(&scenario, &dir.join("sweep"));
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{stdout}{err}");
    let csv = std::fs::read_to_string(dir.join("sweep").join("sweep.csv")).unwrap();
    for rp in ["0.02", "0.08"] {
        let plain_dir = dir.join(format!("plain-{rp}"));
        std::fs::create_dir_all(&plain_dir).unwrap();
        let plain = write_scenario(
            &plain_dir,
            &SMOKE.replace(
                "repeatability_rp_mm = 0.05",
                &format!("repeatability_rp_mm = {rp}"),
            ),
        );
        let out = run_quiet(&plain, &plain_dir.join("o"));
        assert!(out.status.success());
        let v = summary_without_timing(&plain_dir.join("o"));
        for method in ["four-point", "virtual-reference", "joint"] {
            let row = csv
                .lines()
                .find(|l| l.starts_with(&format!("{rp},{method},main,")))
                .unwrap_or_else(|| panic!("no row for {rp} {method}:\n{csv}"));
            let f: Vec<f64> = row.split(',').skip(3).map(|x| x.parse().unwrap()).collect();
            let s = &v["methods"][method]["main"];
            assert_eq!(
                f[0].to_bits(),
                s["true_error_mm"]["mean"].as_f64().unwrap().to_bits(),
                "{rp} {method}"
            );
            assert_eq!(
                f[1].to_bits(),
                s["repeatability_mm"]["p95"].as_f64().unwrap().to_bits(),
                "{rp} {method}"
            );
        }
    }
}

/// Direction-dependent pretravel on a 45° cap (pole + 4 ring touches, radial approach,
/// the pattern centred where the stylus points): the pole and ring touches overtravel by
/// different amounts, which moves each group's fitted centre toward the pole by
/// (δ_ring − δ_pole)/(1 − cos 45°). The pole is along the stylus axis, so δ_pole = δ_axial
/// and δ_ring = (δ_lat + δ_axial)/2, and the shift is +1.707·(δ_lat − δ_axial) along the
/// stylus axis in every group: the calibration puts it into the TCP (along the axis), and
/// a measurement with the same pattern cancels it again, so the measured centre is exact
/// and the styli agree. An isotropic pretravel only shrinks the fitted radius.
#[test]
fn a_stylus_own_pretravel_goes_into_its_tcp_along_its_axis() {
    let dir = temp_dir("stylus-pretravel");
    let scenario = write_scenario(
        &dir,
        r#"
name = "stylus_pretravel"
[tool]
file = "paper_probe"
styli = ["main", "upper", "lower"]
[probe.stylus.main]
pretravel_lateral_um = 20.0
[probe.stylus.upper]
pretravel_lateral_um = 20.0
pretravel_axial_um = 0.0
[probe.stylus.lower]
pretravel_lateral_um = 50.0
pretravel_axial_um = 50.0
[study]
trials = 2
repeats = 1
methods = ["virtual-reference"]
[verification]
measurements = 1
[outputs]
plots = false
"#,
    );
    let out = run_quiet(&scenario, &dir.join("o"));
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{stdout}{err}");
    let v = summary_without_timing(&dir.join("o"));
    let m = &v["methods"]["virtual-reference"];
    let figure = |stylus: &str, metric: &str| m[stylus][metric]["mean"].as_f64().unwrap();
    let h = 0.5 / (1.0 - std::f64::consts::FRAC_1_SQRT_2) * 0.020;
    // (stylus, its axis in the flange frame, the expected TCP error along it)
    for (stylus, axis, along) in [("main", "z", h), ("upper", "x", h), ("lower", "z", 0.0)] {
        // First order in δ/R: the second-order remainder is below 0.1 µm here.
        let e = figure(stylus, &format!("error_{axis}_mm"));
        assert!(
            (e - along).abs() < 2e-4,
            "{stylus}: {e} mm, expected {along} mm"
        );
        let total = figure(stylus, "true_error_mm");
        assert!((total - along).abs() < 2e-4, "{stylus}: |error| {total} mm");
        for axis in ["x", "y", "z"] {
            let o = figure(stylus, &format!("verification_offset_{axis}_mm"));
            assert!(o.abs() < 1e-6, "{stylus} offset {axis}: {o} mm");
            let d = figure(stylus, &format!("stylus_difference_{axis}_mm"));
            assert!(d.abs() < 1e-6, "{stylus} difference {axis}: {d} mm");
        }
    }
}

#[test]
fn verifications_that_give_no_centre_are_counted_not_hidden() {
    // A horizontal star arm touching the sphere's top lays its stem across the sphere.
    let dir = temp_dir("verification-failures");
    let scenario = write_scenario(
        &dir,
        "[tool]\nfile = \"paper_probe\"\nstyli = [\"main\", \"upper\"]\n[verification]\nmeasurements = 1\npole = \"sphere_top\"\n[study]\ntrials = 3\nrepeats = 1\nmethods = [\"virtual-reference\"]\n[outputs]\nplots = false\n",
    );
    let out = run_quiet(&scenario, &dir.join("o"));
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{stdout}{err}");
    assert!(
        stdout.contains("3 verifications of `virtual-reference`, stylus `upper` gave no centre"),
        "{stdout}"
    );
    let v = summary_without_timing(&dir.join("o"));
    let m = &v["methods"]["virtual-reference"];
    assert_eq!(m["upper"]["verification_failures"].as_u64(), Some(3));
    assert!(m["main"].get("verification_failures").is_none());
    assert_eq!(
        m["main"]["verification_center_error_mm"]["count"].as_u64(),
        Some(3)
    );
}

#[test]
fn a_cancelled_run_returns_cancelled_and_writes_no_results() {
    use std::sync::Arc;
    use std::sync::atomic::AtomicBool;
    use tcpcal::commands::run::{RunArgs, run};
    let dir = temp_dir("cancelled");
    let scenario = write_scenario(&dir, SMOKE);
    let out = dir.join("o");
    let result = run(&RunArgs {
        scenario,
        out: Some(out.clone()),
        quiet: true,
        cancel: Some(Arc::new(AtomicBool::new(true))),
        ..RunArgs::default()
    });
    let e = result.expect_err("a cancelled run is an error");
    assert!(matches!(e, tcpcal::Error::Cancelled), "{e}");
    assert_eq!(
        e.to_string(),
        "cancelled by the user (Ctrl-C): no results were written"
    );
    // Not even a temporary `trials.csv` (the scenario writes one) is left.
    let left: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.flatten().map(|e| e.file_name()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn figure_and_shard_names_round_trip_and_list_the_known_ones() {
    use tcpcal::study::Shard;
    use tcpcal::study::metric::{Figure, GateMetric, Metric, Stat};
    for m in Metric::ALL {
        assert_eq!(m.to_string().parse::<Metric>(), Ok(m));
        for s in Stat::ALL {
            let f = Figure::Stat(m, s);
            assert_eq!(f.to_string(), format!("{m}.{s}"));
            assert_eq!(f.to_string().parse::<Figure>(), Ok(f));
        }
    }
    for name in ["coverage_95", "failures", "ratio:repeatability_mm.mean"] {
        assert_eq!(name.parse::<GateMetric>().unwrap().to_string(), name);
    }
    let e = "true_error_mm.p97".parse::<Figure>().unwrap_err();
    assert!(
        e.contains("true_error_mm.p97") && e.contains("p50, p95"),
        "{e}"
    );
    let e = "ratio:nope".parse::<GateMetric>().unwrap_err();
    assert!(e.contains("`ratio:nope`") && e.contains("ratio:"), "{e}");
    let e = "nope".parse::<Metric>().unwrap_err();
    assert!(e.contains("verification_spread_mm"), "{e}");
    assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
    assert_eq!(Shard::new(2, 3).unwrap().range(10), 3..6);
    for bad in ["0/2", "3/2", "1/0", "1", "a/b"] {
        let e = bad.parse::<Shard>().unwrap_err();
        assert!(e.contains(bad) && e.contains("1 ≤ K ≤ N"), "{e}");
    }
}

/// `summary.json` of a run, minus its timing, as text.
fn summary_text(dir: &Path) -> String {
    serde_json::to_string_pretty(&summary_without_timing(dir)).unwrap()
}

/// A scenario whose orientations are drawn from the seed, with a tool file of its own
/// beside it (`tools/probe.toml`, relative to the scenario's folder).
const RANDOM_ORIENTATIONS: &str = r#"
[tool]
file = "tools/probe.toml"
[procedure]
random_orientations = 6
random_cone_deg = 20.0
[robot_noise]
repeatability_rp_mm = 0.03
[study]
trials = 50
repeats = 2
methods = ["virtual-reference", "joint"]
[outputs]
plots = false
"#;

/// Issue 12: `scenario.used.toml` carries the `--seed`/`--trials` overrides and names its
/// files so that it runs again from its own folder (or any other) and gives the same
/// `summary.json`; `--seed S` is the same run as `seed = S` in the file (the random
/// orientations are drawn from it too).
#[test]
fn scenario_used_toml_reproduces_a_run_with_its_overrides_from_any_folder() {
    let dir = temp_dir("used-toml");
    std::fs::create_dir_all(dir.join("tools")).unwrap();
    let shipped_tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/paper_probe.toml");
    std::fs::copy(shipped_tool, dir.join("tools/probe.toml")).unwrap();
    let scenario = write_scenario(&dir, RANDOM_ORIENTATIONS);
    let run_in = |cwd: &Path, args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_tcpcal"))
            .current_dir(cwd)
            .args(args)
            .arg("--quiet")
            .output()
            .unwrap();
        let (stdout, err) = text(&out);
        assert!(out.status.success(), "{args:?}: {stdout}{err}");
    };
    let first = dir.join("first");
    run_in(
        Path::new("/"),
        &[
            "run",
            scenario.to_str().unwrap(),
            "--seed",
            "7",
            "--trials",
            "12",
            "--out",
            first.to_str().unwrap(),
        ],
    );
    let used = std::fs::read_to_string(first.join("scenario.used.toml")).unwrap();
    assert!(used.contains("\nseed = 7\n"), "{used}");
    assert!(used.contains("\ntrials = 12\n"), "{used}");
    assert!(used.contains("urdf = \"ur10e\""), "{used}");
    let summary = summary_text(&first);
    assert!(summary.contains("\"trials\": 12"), "{summary}");
    // From its own folder, by a relative name, and from elsewhere by its full path.
    let again = dir.join("again");
    run_in(
        &first,
        &[
            "run",
            "scenario.used.toml",
            "--out",
            again.to_str().unwrap(),
        ],
    );
    assert_eq!(summary_text(&again), summary);
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let from_elsewhere = dir.join("from-elsewhere");
    run_in(
        &elsewhere,
        &[
            "run",
            first.join("scenario.used.toml").to_str().unwrap(),
            "--out",
            from_elsewhere.to_str().unwrap(),
        ],
    );
    assert_eq!(summary_text(&from_elsewhere), summary);
    // `--seed 7` is the run of a file that says `seed = 7` (same name: it is in the
    // summary).
    let with_seed = dir.join("seeded.toml");
    let seeded = format!("name = \"scenario\"\nseed = 7\n{RANDOM_ORIENTATIONS}");
    std::fs::write(&with_seed, seeded).unwrap();
    let in_file = dir.join("in-file");
    run_in(
        &dir,
        &[
            "run",
            with_seed.to_str().unwrap(),
            "--trials",
            "12",
            "--out",
            in_file.to_str().unwrap(),
        ],
    );
    assert_eq!(summary_text(&in_file), summary);
    // And another seed draws other orientations (not only other trials).
    let a = tcpcal::scenario::Scenario::load(&scenario).unwrap();
    let b = a.with_seed(8).unwrap();
    assert_ne!(a.procedure.orientations, b.procedure.orientations);
}

/// Issue 12: a run in which some method calibrates a stylus in no trial (every touch
/// of the procedure's ring hits the stem at 150°) is an error naming the method and the
/// first reason, with no summary written; `check` says the scenario is not valid.
#[test]
fn a_run_in_which_no_calibration_succeeds_is_an_error() {
    let dir = temp_dir("no-calibration");
    let table2 = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper_table2.toml");
    let text_of = std::fs::read_to_string(table2).unwrap();
    let line = text_of
        .lines()
        .find(|l| l.starts_with("ring_polar_deg"))
        .unwrap();
    let scenario = write_scenario(&dir, &text_of.replace(line, "ring_polar_deg = 150"));
    let out_dir = dir.join("o");
    let out = tcpcal(&[
        "run",
        scenario.to_str().unwrap(),
        "--trials",
        "5",
        "--quiet",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let (stdout, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{stdout}{err}");
    for needle in [
        "no calibration by `virtual-reference` of stylus `main`",
        "`joint:free-radius` of stylus `main` succeeded in 5 trials",
        "60 calibrations failed",
        "touches were collision faults or misses",
        "first reason: `virtual-reference`, stylus `main`, trial 0, repeat 1:",
        "a sphere fit needs at least 4",
    ] {
        assert!(err.contains(needle), "`{needle}` not in {err}");
    }
    assert!(
        !err.contains("NaN") && !stdout.contains("NaN"),
        "{stdout}{err}"
    );
    assert!(!out_dir.join("summary.json").exists());
    let out = tcpcal(&["check", scenario.to_str().unwrap()]);
    let (stdout, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{stdout}{err}");
    assert!(!stdout.contains("is valid"), "{stdout}");
    assert!(
        err.contains("the study's first 8 trials") && err.contains("no calibration by"),
        "{err}"
    );
}

/// A pose set that `check`'s touch test passes but that determines no TCP (every
/// orientation turns about the flange axis): before issue 12 `check` called it valid and
/// `run` printed NaN.
#[test]
fn check_and_run_reject_a_study_whose_calibrations_all_fail_without_collisions() {
    let dir = temp_dir("one-axis");
    let scenario = write_scenario(
        &dir,
        "[procedure]\norientations_abc_deg = [[-180.0, 0.0, -180.0], [-180.0, 0.0, 150.0], [-180.0, 0.0, 120.0], [-180.0, 0.0, 90.0]]\n[study]\ntrials = 3\nmethods = [\"virtual-reference\", \"joint\"]\n[outputs]\nplots = false\n",
    );
    let out = tcpcal(&["check", scenario.to_str().unwrap()]);
    let (stdout, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{stdout}{err}");
    assert!(err.contains("(1 problem)"), "{err}");
    assert!(
        err.contains("no calibration by `virtual-reference` of stylus `main`, `joint` of stylus `main` succeeded in 8 trials")
            && err.contains("rotate about one common axis"),
        "{err}"
    );
    let out = run_quiet(&scenario, &dir.join("o"));
    let (stdout, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{stdout}{err}");
    assert!(
        err.contains("succeeded in 3 trials (24 calibrations failed; 0 touches"),
        "{err}"
    );
    assert!(!dir.join("o/summary.json").exists());
}

/// A run in which only some calibrations fail (a 110° ring on robots with kinematic
/// errors: in some trials too many touches hit the stem) stays a run, the failures
/// counted.
#[test]
fn a_run_in_which_some_calibrations_fail_counts_them() {
    let dir = temp_dir("some-fail");
    let scenario = write_scenario(
        &dir,
        "[robot]\nkinematic_errors = { origin_translation_mm = { normal = { mean = 0.0, std = 0.05 } }, origin_rotation_deg = { normal = { mean = 0.0, std = 0.005 } } }\n[procedure]\nring_polar_deg = 110.0\n[robot_noise]\nrepeatability_rp_mm = 0.03\n[study]\ntrials = 10\nrepeats = 2\nmethods = [\"four-point\", \"virtual-reference\"]\n[outputs]\nplots = false\n",
    );
    let out = run_quiet(&scenario, &dir.join("o"));
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{stdout}{err}");
    let v = summary_without_timing(&dir.join("o"));
    let set = &v["methods"]["virtual-reference"]["main"];
    let failures = set["failures"].as_u64().unwrap();
    let calibrations = set["calibrations"].as_u64().unwrap();
    assert!(failures > 0 && calibrations > 0, "{set}");
    assert_eq!(failures + calibrations, 20, "{set}");
}
