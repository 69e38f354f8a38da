//! `summary.md`: the tables people paste into reports.

use crate::study::StudyRun;
use crate::study::gates::{GateResult, describe};
use std::fmt::Write as _;

/// Builds `summary.md`.
pub fn summary_md(
    scenario: &str,
    description: &str,
    run: &StudyRun,
    gates: &[GateResult],
) -> String {
    let st = &run.stats;
    let mut out = String::new();
    let _ = writeln!(out, "# {scenario}\n");
    if !description.is_empty() {
        let _ = writeln!(out, "{description}\n");
    }
    let _ = writeln!(
        out,
        "{} trials, seed {}; {} trials could not run; {} touches were collision faults or misses.\n",
        st.trials, run.seed, st.failed_trials, st.faults
    );
    let _ = writeln!(
        out,
        "| method | stylus | true error mean (mm) | p50 | p95 | max | repeatability mean (mm) | p95 | coverage 95 % | failures |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|");
    for (mi, m) in st.methods.iter().enumerate() {
        for (si, s) in st.styli.iter().enumerate() {
            let set = &st.sets[mi][si];
            let e = &set.true_error_mm;
            let r = &set.repeatability_mm;
            let _ = writeln!(
                out,
                "| {m} | {s} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.3} | {} |",
                e.mean(),
                e.quantile(0.5),
                e.quantile(0.95),
                e.max(),
                r.mean(),
                r.quantile(0.95),
                set.coverage_95(),
                set.failures
            );
        }
    }
    let verified: Vec<_> = st
        .methods
        .iter()
        .enumerate()
        .flat_map(|(mi, m)| {
            st.styli
                .iter()
                .enumerate()
                .map(move |(si, s)| (mi, si, m, s))
        })
        .filter(|(mi, si, ..)| st.sets[*mi][*si].verification_center_error_mm.count() > 0)
        .collect();
    if !verified.is_empty() {
        let _ = writeln!(
            out,
            "\nVerification (the sphere centre measured with the calibrated TCP):\n"
        );
        let _ = writeln!(
            out,
            "| method | stylus | centre − truth, mean (mm) | p95 | centre − calibration's own centre, mean (mm) | p95 | spread mean (mm) |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|");
        for (mi, si, m, s) in verified {
            let set = &st.sets[mi][si];
            let _ = writeln!(
                out,
                "| {m} | {s} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                set.verification_center_error_mm.mean(),
                set.verification_center_error_mm.quantile(0.95),
                set.verification_vs_calibration_mm.mean(),
                set.verification_vs_calibration_mm.quantile(0.95),
                set.verification_spread_mm.mean()
            );
        }
    }
    for (mi, m) in st.methods.iter().enumerate() {
        for (si, s) in st.styli.iter().enumerate() {
            let n = st.sets[mi][si].verification_failures;
            if n > 0 {
                let _ = writeln!(
                    out,
                    "\n{n} verifications of `{m}`, stylus `{s}` gave no centre (a measuring touch missed, collided or was unreachable: see `tcpcal check`)."
                );
            }
        }
    }
    if !gates.is_empty() {
        let _ = writeln!(out, "\nGates:\n");
        for g in gates {
            let _ = writeln!(out, "- {}", describe(g));
        }
    }
    out
}
