//! Monte Carlo studies: determinism over threads and shards, gates, adaptive stopping,
//! and every shipped scenario.

use crate::util::{tcpcal, temp_dir, text};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use std::path::{Path, PathBuf};
use tcpcal::study::accumulator::Statistic;
use tcpcal::study::adaptive::{AdaptiveRule, BatchSummary, batch_size, pooled_uncertainty};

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
        stdout.contains("FAIL regression gate true_error_mm.p95 of joint, stylus main"),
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
        (
            "configuration",
            (
                "[study]",
                "[procedure]\nconfiguration = \"sideways\"\n[study]",
            ),
            vec!["configuration", "sideways"],
        ),
        (
            "seed count",
            (
                "[study]",
                "[procedure]\nconfiguration = \"per_group\"\ngroup_ik_seed_deg = [[90, -90, 90, -90, -90, 0]]\n[study]",
            ),
            vec!["procedure.group_ik_seed_deg", "one seed per orientation"],
        ),
        (
            "seeds kept",
            (
                "[study]",
                "[procedure]\ngroup_ik_seed_deg = [[90, -90, 90, -90, -90, 0]]\n[study]",
            ),
            vec!["procedure.group_ik_seed_deg", "per_group"],
        ),
        (
            "gate kind",
            ("max = 1.0", "max = 1.0\nkind = \"maybe\""),
            vec!["kind", "maybe"],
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

/// One batch of `batch_size(0.95)` values of N(0, σ²) from `rng`: its statistic.
fn normal_batch(rng: &mut rand::rngs::StdRng, sigma: f64) -> Statistic {
    let mut s = Statistic::default();
    for _ in 0..batch_size(0.95) {
        let z: f64 = StandardNormal.sample(rng);
        s.add(sigma * z);
    }
    s
}

/// Feeds batches of N(0, σ²) values to `rule` until it stops (at most `max_batches`);
/// returns the batches it took.
fn normal_batches(seed: u64, sigma: f64, rule: &mut AdaptiveRule, max_batches: usize) -> usize {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    for _ in 0..max_batches {
        if rule.add(vec![BatchSummary::of(&normal_batch(&mut rng, sigma))]) {
            return rule.batches();
        }
    }
    max_batches
}

/// The standard deviation of the 2.5 % (or 97.5 %) quantile of `m` values of N(0, σ²):
/// `σ·√(p(1 − p)/m)/φ(z_p)`.
fn quantile_sd(sigma: f64, m: f64) -> f64 {
    let (p, z) = (0.025f64, 1.959_964f64);
    let density = (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt();
    sigma * (p * (1.0 - p) / m).sqrt() / density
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
    let h = normal_batches(1, 1.0, &mut rule, 50);
    assert!((2..=6).contains(&h), "2 digits: stopped after {h} batches");
    // With 3 digits δ = 0.005: the quantile ends need h ≥ (2·0.027/0.005)² ≈ 115 batches.
    let mut rule = AdaptiveRule::new(3);
    let h = normal_batches(2, 1.0, &mut rule, 400);
    assert!(
        (70..=200).contains(&h),
        "3 digits: stopped after {h} batches"
    );
}

#[test]
fn adaptive_spreads_pooled_uncertainty_and_estimate_match_the_gaussian_theory() {
    // N(0, 0.5²), 2 digits: the pooled u ≈ 0.5 = 5.0·10⁻¹ so δ = ½·10⁻² = 0.005.
    let sigma = 0.5;
    let m = batch_size(0.95) as f64;
    let h = 60;
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    let mut rule = AdaptiveRule::new(2);
    let mut all = Statistic::default();
    for _ in 0..h {
        let batch = normal_batch(&mut rng, sigma);
        all.merge(&batch);
        rule.add(vec![BatchSummary::of(&batch)]);
    }
    let v = rule.verdict();
    assert_eq!(v.batches, h);
    let p = &v.pairs[0];
    // The pooled u is the standard deviation of all h·M values together.
    assert!(
        (p.pooled_uncertainty - all.std()).abs() < 1e-12 * all.std(),
        "{} vs {}",
        p.pooled_uncertainty,
        all.std()
    );
    assert!((p.pooled_uncertainty - sigma).abs() < 0.01 * sigma);
    assert_close(p.tolerance, 0.005);
    // s of the batch means is σ/√(M·h); of the batch standard deviations σ/√(2M·h); of the
    // quantile ends quantile_sd/√h. Each is estimated from 60 batches (≈ 9 % relative
    // standard deviation): within 35 %.
    let hf = h as f64;
    let theory = [
        sigma / (m * hf).sqrt(),
        sigma / (2.0 * m * hf).sqrt(),
        quantile_sd(sigma, m) / hf.sqrt(),
        quantile_sd(sigma, m) / hf.sqrt(),
    ];
    for (i, (s, t)) in p.spreads.iter().zip(theory).enumerate() {
        assert!(
            (s / t - 1.0).abs() < 0.35,
            "figure {i}: s = {s}, theory {t}"
        );
    }
    // The quantile ends decide: h* = (2·quantile_sd/δ)² ≈ 28.5 batches. After 60 the
    // rule has enough, and its own estimate of the batches needed is near h*.
    let predicted = (2.0 * quantile_sd(sigma, m) / 0.005).powi(2);
    assert!((28.0..29.0).contains(&predicted), "{predicted}");
    assert!(v.reached, "{v:?}");
    assert_eq!(v.more_batches, Some(0));
    // Sequentially, from fresh values, it stops near h*.
    let mut rule = AdaptiveRule::new(2);
    let stopped = normal_batches(8, sigma, &mut rule, 200);
    assert!(
        (0.4 * predicted..2.0 * predicted).contains(&(stopped as f64)),
        "stopped after {stopped} batches, predicted {predicted:.1}"
    );
    // Estimated after 10 batches (not yet enough), the batches needed are near h* too.
    let mut rng = rand::rngs::StdRng::seed_from_u64(9);
    let mut rule = AdaptiveRule::new(2);
    for _ in 0..10 {
        rule.add(vec![BatchSummary::of(&normal_batch(&mut rng, sigma))]);
    }
    let v = rule.verdict();
    let needed = v.pairs[0].batches_needed.unwrap() as f64;
    assert!(!v.reached);
    assert!(
        (0.5 * predicted..2.0 * predicted).contains(&needed),
        "needed {needed}, predicted {predicted:.1}"
    );
    assert_eq!(v.more_batches, Some(needed as u64 - 10));
}

/// Asserts `a` is `b` to rounding.
fn assert_close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
}

fn summary(count: u64, [estimate, uncertainty, low, high]: [f64; 4]) -> Option<BatchSummary> {
    Some(BatchSummary {
        count,
        estimate,
        uncertainty,
        low,
        high,
    })
}

#[test]
fn adaptive_decision_matches_a_hand_computation_for_every_pair() {
    // Pair 0 by hand: the means 1.00, 1.02, 1.007 have s = √(Σ(v − v̄)²/(3·2)) = 0.0058595,
    // the stds 0.20, 0.21, 0.196 s = 0.0041633, the ends as the means. The pooled u is
    // √((9999·Σs_r² + 10⁴·Σ(m_r − m̄)²)/29999) = 0.202249. Pair 1 has no values (skipped);
    // pair 2 is stable for either digit count.
    let batches = [
        [1.00, 0.20, 0.60, 1.40],
        [1.02, 0.21, 0.62, 1.42],
        [1.007, 0.196, 0.607, 1.407],
    ];
    let flat = [2.0, 0.5, 1.0, 3.0];
    let mut one = AdaptiveRule::new(1);
    let mut two = AdaptiveRule::new(2);
    for b in batches {
        let pairs = vec![summary(10_000, b), None, summary(10_000, flat)];
        one.add(pairs.clone());
        two.add(pairs);
    }
    let v1 = one.verdict();
    assert_eq!(v1.pairs.len(), 2, "the pair without values is skipped");
    assert_eq!((v1.pairs[0].pair, v1.pairs[1].pair), (0, 2));
    let p = &v1.pairs[0];
    assert!((p.pooled_uncertainty - 0.202_248_888_634).abs() < 1e-9);
    let hand = [
        0.005_859_465_277,
        0.004_163_331_999,
        0.005_859_465_277,
        0.005_859_465_277,
    ];
    for (s, h) in p.spreads.iter().zip(hand) {
        assert!((s - h).abs() < 1e-11, "{s} vs {h}");
    }
    // 1 digit: u = 0.2 → δ = 0.05 ≥ 2s = 0.0117: reached.
    assert_close(p.tolerance, 0.05);
    assert!(v1.reached && one.should_stop());
    assert_eq!(v1.more_batches, Some(0));
    // 2 digits: δ = 0.005 < 2s: not reached; it needs ⌈3·(2·0.0058595/0.005)²⌉ = ⌈16.48⌉ = 17
    // batches, 14 more.
    let v2 = two.verdict();
    assert_close(v2.pairs[0].tolerance, 0.005);
    assert!(!v2.pairs[0].stable && v2.pairs[1].stable);
    assert!(!v2.reached);
    assert_eq!(v2.pairs[0].batches_needed, Some(17));
    assert_eq!(v2.more_batches, Some(14));
    // Every pair is watched: pair 2 alone would have stopped.
    let mut only_flat = AdaptiveRule::new(2);
    only_flat.add(vec![summary(10_000, flat)]);
    assert!(only_flat.add(vec![summary(10_000, flat)]));
    // One batch cannot decide; no batch has no pairs.
    let mut first = AdaptiveRule::new(1);
    assert!(!first.add(vec![summary(10_000, batches[0])]));
    assert_eq!(first.verdict().more_batches, Some(1));
}

#[test]
fn adaptive_tolerance_comes_from_the_pooled_u_not_the_mean_of_batch_stds() {
    // Two batches with std 0.0099995 each whose means differ by 0.0004: the values
    // together have u = 0.0100013 (the difference of the means adds to it), so with two
    // digits δ = ½·10⁻³; the mean of the batch stds, 0.0099995, would give δ = ½·10⁻⁴.
    // 2s = 0.0004 for the mean and ends, 0 for the std: stable only with the pooled u.
    let b1 = summary(10_000, [0.1, 0.0099995, 0.08, 0.12]);
    let b2 = summary(10_000, [0.1004, 0.0099995, 0.0804, 0.1204]);
    let u = pooled_uncertainty(&[b1.unwrap(), b2.unwrap()]);
    assert!((u - 0.010_001_250_047).abs() < 1e-11, "{u}");
    let mut rule = AdaptiveRule::new(2);
    rule.add(vec![b1]);
    assert!(rule.add(vec![b2]));
    let p = &rule.verdict().pairs[0];
    assert_close(p.tolerance, 5e-4);
    assert!((2.0 * p.spreads[0] - 4e-4).abs() < 1e-15);
    assert_close(rule.tolerance(0.0099995), 5e-5);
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
        "80 calibrations failed",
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

/// A cheap adaptive study: one method, one stylus, one calibration a trial.
fn cheap_adaptive(digits: u32) -> String {
    format!(
        r#"
name = "cheap_adaptive"
[robot_noise]
repeatability_rp_mm = 0.05
[study]
trials = "adaptive"
adaptive_digits = {digits}
repeats = 1
methods = ["stacked"]
[outputs]
plots = false
"#
    )
}

/// Runs tcpcal with `args`, asserting success; returns stdout.
fn run_ok(args: &[&str]) -> String {
    let out = tcpcal(args);
    let (stdout, err) = text(&out);
    assert!(out.status.success(), "{args:?}: {stdout}{err}");
    stdout
}

/// Runs tcpcal with `args`, asserting exit status 2; returns stdout and stderr.
fn run_bad(args: &[&str]) -> String {
    let out = tcpcal(args);
    let (stdout, err) = text(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stdout}{err}");
    assert!(!err.contains("DIR"), "{err}");
    stdout + &err
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn adaptive_shards_run_distinct_batches_and_merge_gives_the_single_run() {
    // Issue 12: adaptive shards came out bit-identical and the merge claimed 4× the
    // trials. Now shard K of N runs batch K−1 (the default of one batch per shard), and
    // the merge applies the rule to all batches: the same as one adaptive run that
    // stopped after N batches.
    let dir = temp_dir("adaptive_shards");
    let scenario = write_scenario(&dir, &cheap_adaptive(1));
    let s = scenario.to_str().unwrap();
    let whole = dir.join("whole");
    let text = run_ok(&["run", s, "--quiet", "--out", whole.to_str().unwrap()]);
    let w = summary_without_timing(&whole);
    let h = w["adaptive_batches"].as_u64().unwrap();
    assert!(h >= 2, "{w}");
    assert_eq!(w["trials"], h * 10_000);
    assert_eq!(w["adaptive"]["digits_reached"], true, "{w}");
    assert!(
        text.contains(&format!("reached after {h} batches")),
        "{text}"
    );
    let mut shards = Vec::new();
    for k in 1..=h {
        let d = dir.join(format!("shard{k}"));
        let shard = format!("{k}/{h}");
        let text = run_ok(&[
            "run",
            s,
            "--shard",
            &shard,
            "--quiet",
            "--out",
            d.to_str().unwrap(),
        ]);
        assert!(
            text.contains(&format!(
                "this shard ran batch {} (10000 trials each)",
                k - 1
            )),
            "{text}"
        );
        let p = read_json(&d.join("partial.json"));
        assert_eq!(p["total_trials"], h * 10_000);
        assert_eq!(p["stats"]["trials"], 10_000);
        let start = (k - 1) * 10_000;
        assert_eq!(
            p["trial_ranges"],
            serde_json::json!([[start, start + 10_000]])
        );
        assert_eq!(p["adaptive"]["batches"][0]["index"], k - 1);
        shards.push(d);
    }
    let mean = |d: &Path| {
        summary_without_timing(d)["methods"]["stacked"]["main"]["true_error_mm"]["mean"].clone()
    };
    assert_ne!(
        mean(&shards[0]),
        mean(&shards[1]),
        "shards ran the same trials"
    );
    let merged = dir.join("merged");
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(shards.iter().rev().map(|d| d.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    let text = run_ok(&args);
    assert!(
        text.contains(&format!("reached after {h} batches")),
        "{text}"
    );
    assert_eq!(summary_without_timing(&merged), w);

    // A batch in two shards is refused, naming the folder.
    let twice = dir.join("twice");
    std::fs::create_dir_all(&twice).unwrap();
    let mut p = read_json(&shards[1].join("partial.json"));
    p["adaptive"]["batches"][0]["index"] = 0.into();
    std::fs::write(twice.join("partial.json"), p.to_string()).unwrap();
    let mut args: Vec<&str> = vec![
        "merge",
        shards[0].to_str().unwrap(),
        twice.to_str().unwrap(),
    ];
    args.extend(shards[2..].iter().map(|d| d.to_str().unwrap()));
    let bad = dir.join("bad");
    args.extend(["--out", bad.to_str().unwrap()]);
    let e = run_bad(&args);
    assert!(
        e.contains("batch 0 is also in") && e.contains(twice.to_str().unwrap()),
        "{e}"
    );
}

#[test]
fn adaptive_merge_says_how_many_more_batches_the_digits_need() {
    // Three digits need about a hundred batches (see the theory test); two are far from
    // enough, and the merge says so with an estimate and the --batches to rerun with.
    let dir = temp_dir("adaptive_more");
    let scenario = write_scenario(&dir, &cheap_adaptive(3));
    let s = scenario.to_str().unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    run_ok(&[
        "run",
        s,
        "--shard",
        "1/2",
        "--quiet",
        "--out",
        a.to_str().unwrap(),
    ]);
    run_ok(&[
        "run",
        s,
        "--shard",
        "2/2",
        "--quiet",
        "--out",
        b.to_str().unwrap(),
    ]);
    let merged = dir.join("merged");
    let text = run_ok(&[
        "merge",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let v = summary_without_timing(&merged);
    assert_eq!(v["trials"], 20_000);
    assert_eq!(v["adaptive"]["digits_reached"], false, "{v}");
    let more = v["adaptive"]["more_batches"].as_u64().unwrap();
    assert!(more >= 10, "{v}");
    assert!(text.contains("not reached after 2 batches"), "{text}");
    assert!(
        text.contains(&format!("about {more} more batches needed")),
        "{text}"
    );
    let per_shard = (2 + more).div_ceil(2);
    assert!(text.contains(&format!("--batches {per_shard}")), "{text}");
    // --batches belongs to sharded adaptive runs only.
    let e = run_bad(&[
        "run",
        s,
        "--batches",
        "2",
        "--quiet",
        "--out",
        dir.join("x").to_str().unwrap(),
    ]);
    assert!(e.contains("--batches") && e.contains("--shard"), "{e}");
    let e = run_bad(&[
        "run",
        s,
        "--trials",
        "10",
        "--shard",
        "1/2",
        "--batches",
        "2",
        "--quiet",
        "--out",
        dir.join("y").to_str().unwrap(),
    ]);
    assert!(e.contains("--batches") && e.contains("adaptive"), "{e}");
    // A watched metric that no method and stylus has (no verification measurements).
    let unwatchable = write_scenario(
        &dir,
        &cheap_adaptive(2).replace(
            "repeats = 1",
            "repeats = 1\nadaptive_metric = \"verification_spread_mm\"",
        ),
    );
    let e = run_bad(&[
        "run",
        unwatchable.to_str().unwrap(),
        "--quiet",
        "--out",
        dir.join("z").to_str().unwrap(),
    ]);
    assert!(
        e.contains("study.adaptive_metric") && e.contains("no values"),
        "{e}"
    );
}

const SMALL: &str = r#"
name = "small"
[robot_noise]
repeatability_rp_mm = 0.05
[operator]
lateral_sigma_mm = 0.1
[study]
trials = 20
repeats = 2
methods = ["stacked", "joint"]
[outputs]
plots = true
"#;

#[test]
fn merge_refuses_inconsistent_shards_naming_the_folder() {
    let dir = temp_dir("merge_refuses");
    let scenario = write_scenario(&dir, SMALL);
    let s = scenario.to_str().unwrap();
    let shard = |name: &str, extra: &[&str]| {
        let d = dir.join(name);
        let mut args = vec!["run", s, "--quiet", "--out", d.to_str().unwrap()];
        args.extend(extra);
        run_ok(&args);
        d
    };
    let a1 = shard("a1", &["--shard", "1/2"]);
    let a2 = shard("a2", &["--shard", "2/2"]);
    let merge = |dirs: &[&Path]| {
        let mut args: Vec<&str> = vec!["merge"];
        args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
        args.extend(["--out", "/nonexistent/never-written"]);
        run_bad(&args)
    };
    let named = |e: &str, d: &Path, key: &str| {
        let file = d.join("partial.json");
        let named = format!("{}: key `{key}`", file.display());
        assert!(e.contains(&named), "{e}");
    };
    // Same name, different content: the resolved scenarios' hashes differ.
    let other_dir = dir.join("other");
    std::fs::create_dir_all(&other_dir).unwrap();
    let other = write_scenario(&other_dir, &SMALL.replace("0.1\n", "0.2\n"));
    let b2 = dir.join("b2");
    run_ok(&[
        "run",
        other.to_str().unwrap(),
        "--shard",
        "2/2",
        "--quiet",
        "--out",
        b2.to_str().unwrap(),
    ]);
    let e = merge(&[&a1, &b2]);
    named(&e, &b2, "scenario_hash");
    assert!(e.contains("the same name with different content"), "{e}");
    named(
        &merge(&[&a1, &shard("seed", &["--shard", "2/2", "--seed", "5"])]),
        &dir.join("seed"),
        "seed",
    );
    named(
        &merge(&[&a1, &shard("trials", &["--shard", "2/2", "--trials", "30"])]),
        &dir.join("trials"),
        "total_trials",
    );
    named(
        &merge(&[&a1, &shard("count", &["--shard", "2/3"])]),
        &dir.join("count"),
        "shard",
    );
    let e = merge(&[&a1, &a1]);
    assert!(e.contains("shard 1/2 is given twice"), "{e}");
    let e = merge(&[&a1]);
    assert!(e.contains("shard 2/2 is missing"), "{e}");
    // Trials in two shards (a copy of shard 1 relabelled as shard 2).
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    let mut p = read_json(&a1.join("partial.json"));
    p["shard"] = serde_json::json!([2, 2]);
    std::fs::write(copy.join("partial.json"), p.to_string()).unwrap();
    let e = merge(&[&a1, &copy]);
    assert!(
        e.contains(&format!(
            "{}: trials 0..10 are also in {}",
            copy.display(),
            a1.display()
        )),
        "{e}"
    );
    let e = merge(&[&dir.join("none")]);
    assert!(
        e.contains(dir.join("none").join("partial.json").to_str().unwrap()),
        "{e}"
    );
    // The consistent shards merge into the single run, scatter plot included.
    let whole = dir.join("whole");
    run_ok(&["run", s, "--quiet", "--out", whole.to_str().unwrap()]);
    let merged = dir.join("merged");
    run_ok(&[
        "merge",
        a2.to_str().unwrap(),
        a1.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        summary_without_timing(&whole),
        summary_without_timing(&merged)
    );
    assert_eq!(read_json(&a1.join("partial.json"))["total_trials"], 20);
    let svg = std::fs::read_to_string(merged.join("tcp_scatter.svg")).unwrap();
    assert_eq!(
        svg,
        std::fs::read_to_string(whole.join("tcp_scatter.svg")).unwrap()
    );
    // Two panels × two methods × 40 calibrations, plus the legends' markers.
    assert!(svg.matches("<circle").count() >= 2 * 2 * 40, "{svg}");
    let ticks: std::collections::BTreeSet<String> = svg
        .split("</text>")
        .filter_map(|t| t.rsplit('>').next())
        .filter(|t| t.trim().parse::<f64>().is_ok())
        .map(|t| t.trim().to_string())
        .collect();
    assert!(ticks.len() >= 5, "tick labels {ticks:?}");
}

#[test]
fn merged_statistics_keep_the_lowest_failed_trial_whatever_the_order() {
    // Adaptive shards interleave their batches, so shard 1's first failure need not be
    // the run's first: the merge keeps the lowest trial index.
    use tcpcal::study::summary::StudyStats;
    let failed = |trial: u64| {
        let mut s = StudyStats::new(vec!["joint".into()], vec!["main".into()]);
        s.failed_trials = 1;
        s.first_failure = Some(format!("trial {trial}: unreachable"));
        s.first_failure_trial = Some(trial);
        s
    };
    for (a, b) in [(12_000, 3), (3, 12_000)] {
        let mut m = failed(a);
        m.merge(&failed(b));
        assert_eq!(m.first_failure.as_deref(), Some("trial 3: unreachable"));
        assert_eq!((m.first_failure_trial, m.failed_trials), (Some(3), 2));
    }
    let mut none = StudyStats::new(vec!["joint".into()], vec!["main".into()]);
    none.merge(&failed(7));
    assert_eq!(none.first_failure_trial, Some(7));
}

#[test]
fn a_shard_leaves_the_gates_to_merge() {
    // A gate judges the whole run: a shard that misses it on its share exits 0 and says
    // so; the merge of the shards evaluates it and exits 1.
    let dir = temp_dir("shard-gate");
    let scenario = write_scenario(&dir, &SMOKE.replace("max = 1.0", "max = 0.000001"));
    let mut shards = Vec::new();
    for k in 1..=2 {
        let out = dir.join(format!("s{k}"));
        let o = tcpcal(&[
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--trials",
            "8",
            "--shard",
            &format!("{k}/2"),
            "--out",
            out.to_str().unwrap(),
        ]);
        let (stdout, err) = text(&o);
        assert!(o.status.success(), "{stdout}{err}");
        assert!(
            stdout.contains("gates not evaluated on a shard"),
            "{stdout}"
        );
        shards.push(out);
    }
    let merged = dir.join("merged");
    let o = tcpcal(&[
        "merge",
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    let (stdout, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{stdout}{err}");
    assert!(stdout.contains("FAIL regression gate"), "{stdout}");
}

/// `pattern_error_mm` is in `summary.json` when the sphere is placed and located
/// (`scenarios/cell_example.toml`: σ = 1 mm, locating on; its kinematics are exact, so
/// the located pattern is within tens of micrometres), and absent when every value is 0
/// (`scenarios/exact.toml`: nothing placed or located).
#[test]
fn pattern_error_is_reported_when_the_sphere_is_placed_and_located() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let dir = temp_dir("pattern-error");
    let summary = |name: &str| -> serde_json::Value {
        let out_dir = dir.join(name);
        let out = tcpcal(&[
            "run",
            root.join(format!("{name}.toml")).to_str().unwrap(),
            "--trials",
            "10",
            "--quiet",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{:?}", text(&out));
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap()
    };
    let located = summary("cell_example");
    let e = &located["methods"]["joint"]["main"]["pattern_error_mm"];
    assert_eq!(e["count"].as_u64(), Some(40), "{e}");
    let mean = e["mean"].as_f64().unwrap();
    assert!(mean > 0.0 && mean < 0.1, "{e}");
    let exact = summary("exact");
    assert!(
        exact["methods"]["joint"]["main"]
            .get("pattern_error_mm")
            .is_none()
    );
}
