//! `summary.json`, the contract other tools read:
//! `{"scenario", "seed", "trials", "methods": {METHOD: {STYLUS: {"true_error_mm": {"mean",
//! "std", "p50", "p95", "max"}, "repeatability_mm": {"mean", "p50", "p95"}, "coverage_95",
//! "failures", …}}}, "measured_against": {FIGURE: what its truth is}, "gates": [{"metric",
//! "method", "stylus", "min", "max", "value", "pass", "kind"}]}`; every full statistic
//! carries `mean_se`, the Monte Carlo standard error of its mean, and `coverage_95` its
//! `coverage_95_se`; a method that can hold or estimate the radius (`joint`) adds
//! `radius_freed`, the share of its calibrations that estimated it, and
//! `radius_freed_se`; timing under `elapsed_s` and `trials_per_s`.

use crate::study::StudyRun;
use crate::study::accumulator::Statistic;
use crate::study::gates::GateResult;
use crate::study::metric::Metric;
use serde_json::{Map, Value, json};

/// A statistic with the Monte Carlo standard error of its mean, `std/√n`, `n` its
/// count but at most `trials`: the repeats of one trial share a robot, so only the
/// trials are independent (conservative when the repeats differ more than that).
fn full(s: &Statistic, trials: u64) -> Value {
    let n = s.count().min(trials) as f64;
    json!({"mean": s.mean(), "mean_se": s.std() / n.sqrt(), "std": s.std(), "p50": s.quantile(0.5), "p95": s.quantile(0.95), "max": s.max(), "count": s.count()})
}

/// The Monte Carlo standard error of a share `p` of `n` independent Bernoulli trials.
fn share_se(p: f64, n: u64) -> f64 {
    (p * (1.0 - p) / n as f64).sqrt()
}

/// What each error figure is measured against.
fn truths() -> Value {
    json!({
        "true_error_mm": "the effective TCP: the tool file's TCP with the part of the robot's kinematic error that no data can tell from a TCP absorbed (joint 6's origin shift along and turn about its own axis)",
        "coverage_95": "the effective TCP, as true_error_mm",
        "tool_file_error_mm": "the tool file's TCP",
        "length_error_mm": "the true distance between the held-out sphere centres (identification studies)",
        "tool_point_error_mm": "the true arm's ball centre (kinematic errors and joint compliance, no lost motion or repeatability) at each held-out touch's recorded joints, after the best rigid alignment",
        "verification_center_error_mm": "the true sphere centre",
        "verification_vs_calibration_mm": "the calibration's own sphere centre (what a cell that knows its sphere only through the robot measures)"
    })
}

/// Builds `summary.json` (without timing when `timing` is false, for comparisons).
pub fn summary_json(scenario: &str, run: &StudyRun, gates: &[GateResult], timing: bool) -> Value {
    let st = &run.stats;
    let trials = st.trials.saturating_sub(st.failed_trials).max(1);
    let mut methods = Map::new();
    for (mi, m) in st.methods.iter().enumerate() {
        let mut styli = Map::new();
        for (si, s) in st.styli.iter().enumerate() {
            let set = &st.sets[mi][si];
            let r = &set.repeatability_mm;
            let mut o = json!({
                "true_error_mm": full(&set.true_error_mm, trials),
                "tool_file_error_mm": full(&set.tool_file_error_mm, trials),
                "error_x_mm": full(&set.error_x_mm, trials),
                "error_y_mm": full(&set.error_y_mm, trials),
                "error_z_mm": full(&set.error_z_mm, trials),
                "repeatability_mm": {"mean": r.mean(), "p50": r.quantile(0.5), "p95": r.quantile(0.95), "max": r.max()},
                "coverage_95": set.coverage_95(),
                "coverage_95_se": share_se(set.coverage_95(), set.calibrations.min(trials)),
                "calibrations": set.calibrations,
                "failures": set.failures,
            });
            for metric in [
                Metric::LengthError,
                Metric::LengthErrorSigned,
                Metric::ToolPointError,
            ] {
                if set.statistic(metric).count() > 0 {
                    o[metric.name()] = full(set.statistic(metric), trials);
                }
            }
            // Every calibration records it; all 0 unless the sphere is placed or located.
            if set.pattern_error_mm.count() > 0 && set.pattern_error_mm.max() > 0.0 {
                o[Metric::PatternError.name()] = full(&set.pattern_error_mm, trials);
            }
            if set.adaptive_calibrations > 0 {
                o[Metric::TouchesPerCalibration.name()] =
                    full(&set.touches_per_calibration, trials);
            }
            if set.consistency_tests > 0 {
                o["consistency_rejected"] = set.consistency_rejected().into();
                o["consistency_tests"] = set.consistency_tests.into();
            }
            if set.radius_choices > 0 {
                o["radius_freed"] = set.radius_freed_share().into();
                o["radius_freed_se"] =
                    share_se(set.radius_freed_share(), set.radius_choices.min(trials)).into();
            }
            if set.verification_failures > 0 {
                o["verification_failures"] = set.verification_failures.into();
            }
            if set.verification_center_error_mm.count() > 0 {
                o["verification_center_error_mm"] = full(&set.verification_center_error_mm, trials);
                o["verification_spread_mm"] = full(&set.verification_spread_mm, trials);
                o["verification_vs_calibration_mm"] =
                    full(&set.verification_vs_calibration_mm, trials);
                for metric in [
                    Metric::VerificationOffsetX,
                    Metric::StylusDifferenceX,
                    Metric::VerificationOffsetY,
                    Metric::StylusDifferenceY,
                    Metric::VerificationOffsetZ,
                    Metric::StylusDifferenceZ,
                ] {
                    o[metric.name()] = full(set.statistic(metric), trials);
                }
            }
            styli.insert(s.clone(), o);
        }
        methods.insert(m.clone(), Value::Object(styli));
    }
    let gates: Vec<Value> = gates
        .iter()
        .map(|g| {
            json!({"metric": g.gate.metric.to_string(), "method": g.gate.method, "over": g.gate.over, "stylus": g.gate.stylus,
                   "min": g.gate.min, "max": g.gate.max, "value": g.value, "pass": g.pass, "kind": g.gate.kind.name()})
        })
        .collect();
    let mut out = json!({
        "scenario": scenario,
        "seed": run.seed,
        "trials": st.trials,
        "failed_trials": st.failed_trials,
        "collision_faults": st.faults,
        "methods": Value::Object(methods),
        "measured_against": truths(),
        "gates": gates,
    });
    if let Some(f) = &st.first_failure {
        out["first_failure"] = json!(f);
    }
    if let Some(a) = &run.adaptive {
        out["adaptive_batches"] = json!(a.batches.len());
        let mut adaptive = json!({
            "metric": a.metric.name(),
            "digits": a.digits,
            "batch_trials": a.batch_trials,
            "batches": a.batches.iter().map(|b| b.index).collect::<Vec<_>>(),
        });
        if let Some(v) = &a.verdict {
            adaptive["digits_reached"] = json!(v.reached);
            adaptive["more_batches"] = json!(v.more_batches);
        }
        out["adaptive"] = adaptive;
    }
    if timing {
        out["elapsed_s"] = json!(run.elapsed_s);
        out["trials_per_s"] = json!(st.trials as f64 / run.elapsed_s.max(1e-9));
    }
    out
}
