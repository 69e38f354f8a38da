//! `tcpcal paper`: reproduce the reference paper's Tables 2, 3 and 4 from the physics.
//!
//! Runs the shipped scenarios `paper_table2.toml`, `paper_table3.toml` and
//! `paper_table4.toml` and writes `results/paper/`: each scenario's standard outputs in a
//! folder of its own, and `paper.md` with every table in the paper's own format (one
//! trial's 4 runs, per-run values, the paper's "error" column as it defines it), the
//! paper's figures beside ours, the distribution of each figure over all trials (so a
//! reader sees whether the paper's 4-run numbers are typical), and the true error, which
//! the paper could not measure.

use super::run::write_outputs;
use crate::error::Result;
use crate::math::{Vec3, to_mm};
use crate::report::write_atomic;
use crate::scenario::Scenario;
use crate::study::gates::{GateResult, describe};
use crate::study::trial::{TrialContext, TrialOutcome, TrialWorlds};
use crate::study::{RunOptions, StudyRun, run as run_study};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The arguments of `paper`.
#[derive(Debug, Clone, Default)]
pub struct PaperArgs {
    /// Trials per scenario (default: each scenario's, ≥ 10,000).
    pub trials: Option<u64>,
    /// Output directory (default: `results/paper`).
    pub out: Option<PathBuf>,
    /// Where the paper scenarios are (default: the tcpcal tree's `scenarios/`).
    pub scenarios: Option<PathBuf>,
    /// Worker threads.
    pub threads: Option<usize>,
    /// No progress bar.
    pub quiet: bool,
}

/// What `paper` did.
#[derive(Debug, Clone)]
pub struct PaperReport {
    /// What to print.
    pub text: String,
    /// Whether every gate passed.
    pub gates_pass: bool,
}

struct Reproduced {
    scenario: Scenario,
    run: StudyRun,
    example: TrialOutcome,
    gates: Vec<GateResult>,
}

fn reproduce(path: &Path, args: &PaperArgs, out: &Path) -> Result<Reproduced> {
    let scenario = Scenario::load(path)?;
    let options = RunOptions {
        trials: args.trials,
        threads: args.threads,
        progress: !args.quiet,
        ..RunOptions::default()
    };
    let run = run_study(&scenario, &options, None)?;
    let gates = write_outputs(&scenario, &run, &out.join(&scenario.name))?;
    // Trial 0 again, in full, for the per-run tables (the same trial the study ran).
    let ctx = TrialContext::new(&scenario, run.seed);
    let mut worlds = TrialWorlds::new(&scenario)?;
    let example = ctx.run(&mut worlds, 0);
    Ok(Reproduced {
        scenario,
        run,
        example,
        gates,
    })
}

fn f3(v: &Vec3) -> String {
    format!("{:.3} | {:.3} | {:.3}", to_mm(v.x), to_mm(v.y), to_mm(v.z))
}

fn method_index(r: &Reproduced, name: &str) -> Option<usize> {
    r.run.stats.methods.iter().position(|m| m == name)
}

/// The paper's Table 2 beside one simulated trial and the distribution over all trials.
fn table2(out: &mut String, r: &Reproduced) {
    let truth = r.scenario.tool.styli[r.scenario.styli[0]].ball_center;
    let _ = writeln!(
        out,
        "## Table 2 — reliability: 4 repeated calibrations of the main stylus\n"
    );
    let _ = writeln!(
        out,
        "\"Error\" is each run's distance from the mean of the 4 runs (the paper's definition: a repeatability). One simulated trial (trial 0, seed {}):\n",
        r.run.seed
    );
    let _ = writeln!(
        out,
        "| run | traditional x | y | z | error | proposed x | y | z | error |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|");
    let runs = |name: &str| -> Vec<Vec3> {
        method_index(r, name)
            .map(|mi| {
                r.example.results[mi][0]
                    .repeats
                    .iter()
                    .flatten()
                    .map(|c| c.tcp)
                    .collect()
            })
            .unwrap_or_default()
    };
    let (trad, prop) = (runs("four-point"), runs("virtual-reference"));
    let mean = |v: &[Vec3]| v.iter().sum::<Vec3>() / v.len().max(1) as f64;
    let (mt, mp) = (mean(&trad), mean(&prop));
    for i in 0..trad.len().max(prop.len()) {
        let cell = |v: &[Vec3], m: &Vec3| {
            v.get(i).map_or("- | - | - | -".into(), |t| {
                format!("{} | {:.3}", f3(t), to_mm((t - m).norm()))
            })
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} |",
            i + 1,
            cell(&trad, &mt),
            cell(&prop, &mp)
        );
    }
    let err = |v: &[Vec3], m: &Vec3| {
        to_mm(v.iter().map(|t| (t - m).norm()).sum::<f64>() / v.len().max(1) as f64)
    };
    let _ = writeln!(
        out,
        "| mean | {} | **{:.3}** | {} | **{:.3}** |",
        f3(&mt),
        err(&trad, &mt),
        f3(&mp),
        err(&prop, &mp)
    );
    let _ = writeln!(out, "| truth | {} | | {} | |\n", f3(&truth), f3(&truth));
    let _ = writeln!(
        out,
        "The paper: traditional mean error **0.179** mm, proposed **0.010** mm (ratio 17.9).\n"
    );
    let _ = writeln!(
        out,
        "Over all {} trials (each of 4 runs on its own true robot):\n",
        r.run.stats.trials
    );
    let _ = writeln!(
        out,
        "| method | repeatability mean (mm) | p5 | p50 | p95 | share of trials at or below the paper's figure | true error mean (mm) | p95 |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for name in &r.run.stats.methods {
        let paper = match name.as_str() {
            "four-point" => 0.179,
            "virtual-reference" => 0.010,
            _ => f64::NAN,
        };
        let Some(set) = r.run.stats.set(name, &r.run.stats.styli[0]) else {
            continue;
        };
        let rep = &set.repeatability_mm;
        let share = if paper.is_finite() {
            format!(
                "{:.0} % (≤ {paper})",
                100.0 * rep.histogram().fraction_at_or_below(paper)
            )
        } else {
            "—".into()
        };
        let _ = writeln!(
            out,
            "| {name} | {:.4} | {:.4} | {:.4} | {:.4} | {share} | {:.4} | {:.4} |",
            rep.mean(),
            rep.quantile(0.05),
            rep.quantile(0.5),
            rep.quantile(0.95),
            set.true_error_mm.mean(),
            set.true_error_mm.quantile(0.95)
        );
    }
    let _ = writeln!(out);
}

/// Tables 3 and 4: measured centres of one trial, and the distributions.
fn verification_table(out: &mut String, r: &Reproduced, title: &str, paper_note: &str) {
    let _ = writeln!(out, "## {title}\n");
    let c = r.scenario.scene.sphere_center;
    let Some(mi) = method_index(r, "virtual-reference") else {
        return;
    };
    let _ = writeln!(
        out,
        "One simulated trial (trial 0): each stylus, calibrated by `virtual-reference`, measures the sphere centre {} times. \"Error\" is each measurement's distance from that stylus's own mean (the paper's Table 4 definition); the true centre is ({}) mm.\n",
        r.scenario.study.verification_measurements,
        f3(&c).replace(" |", ",")
    );
    let _ = writeln!(out, "| stylus | measurement | x | y | z | error |");
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for (si, stylus) in r.run.stats.styli.iter().enumerate() {
        let centers = &r.example.results[mi][si].verification_centers;
        let mean = centers.iter().sum::<Vec3>() / centers.len().max(1) as f64;
        for (j, m) in centers.iter().enumerate() {
            let _ = writeln!(
                out,
                "| {stylus} | {} | {} | {:.3} |",
                j + 1,
                f3(m),
                to_mm((m - mean).norm())
            );
        }
        let spread =
            centers.iter().map(|m| (m - mean).norm()).sum::<f64>() / centers.len().max(1) as f64;
        let _ = writeln!(
            out,
            "| {stylus} | mean | {} | **{:.3}** |",
            f3(&mean),
            to_mm(spread)
        );
        let _ = writeln!(
            out,
            "| {stylus} | mean − true centre | {} | {:.3} |",
            f3(&(mean - c)),
            to_mm((mean - c).norm())
        );
    }
    let _ = writeln!(out, "\n{paper_note}\n");
    let _ = writeln!(out, "Over all {} trials:\n", r.run.stats.trials);
    let _ = writeln!(
        out,
        "| stylus | spread mean (mm) | p95 | mean centre − true centre, mean (mm) | p95 | mean centre − the calibration's own centre, mean (mm) | p95 | true TCP error mean (mm) |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|");
    for (si, stylus) in r.run.stats.styli.iter().enumerate() {
        let set = &r.run.stats.sets[mi][si];
        let _ = writeln!(
            out,
            "| {stylus} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
            set.verification_spread_mm.mean(),
            set.verification_spread_mm.quantile(0.95),
            set.verification_center_error_mm.mean(),
            set.verification_center_error_mm.quantile(0.95),
            set.verification_vs_calibration_mm.mean(),
            set.verification_vs_calibration_mm.quantile(0.95),
            set.true_error_mm.mean()
        );
    }
    if r.run.stats.styli.len() > 1 {
        let first = &r.run.stats.styli[0];
        let _ = writeln!(
            out,
            "
Mean centre of each stylus − that of `{first}`, per trial (signed, mm):
"
        );
        let _ = writeln!(
            out,
            "| stylus | x mean | std | y mean | std | z mean | std |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|");
        for (si, stylus) in r.run.stats.styli.iter().enumerate().skip(1) {
            let set = &r.run.stats.sets[mi][si];
            let (x, y, z) = (
                &set.stylus_difference_x_mm,
                &set.stylus_difference_y_mm,
                &set.stylus_difference_z_mm,
            );
            let _ = writeln!(
                out,
                "| {stylus} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                x.mean(),
                x.std(),
                y.mean(),
                y.std(),
                z.mean(),
                z.std()
            );
        }
    }
    let _ = writeln!(out);
}

/// Runs `paper`.
///
/// # Errors
/// A bad scenario, or files that cannot be written.
pub fn paper(args: &PaperArgs) -> Result<PaperReport> {
    let dir = args
        .scenarios
        .clone()
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios"));
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join("paper"));
    let t2 = reproduce(&dir.join("paper_table2.toml"), args, &out)?;
    let t3 = reproduce(&dir.join("paper_table3.toml"), args, &out)?;
    let t4 = reproduce(&dir.join("paper_table4.toml"), args, &out)?;
    let mut md = String::new();
    let _ = writeln!(md, "# The paper's tables, reproduced from the physics\n");
    let _ = writeln!(
        md,
        "Written by `tcpcal paper` from `scenarios/paper_table2.toml`, `paper_table3.toml` and `paper_table4.toml` (every parameter traced there to `shared/facts.md`, the paper, or marked as an assumption or a calibration). Each scenario's full results are in the folder of its name.\n"
    );
    table2(&mut md, &t2);
    verification_table(
        &mut md,
        &t3,
        "Table 3 — accuracy: the main stylus measures the sphere after calibration",
        "The paper: 3 groups of 4 measurements; group means within 0.013, 0.010 and 0.014 mm per axis of its reference centre, which it measured with the same robot (\"measured true value\"). A reference measured by the robot shares the robot's kinematic error, so the paper's figure corresponds to our \"mean centre − the calibration's own centre\", not to the distance from the true centre.",
    );
    verification_table(
        &mut md,
        &t4,
        "Table 4 — multi-stylus consistency: the star's lower and upper styli",
        "The paper: lower error 0.021 mm, upper 0.030 mm (distance from each stylus's own mean); the two styli's mean centres differ by about 0.2 mm in z, which the paper blames on probe pretravel. In our physics pretravel cannot do it (it goes into each stylus's TCP along its axis and cancels in the measurement) and the robot's kinematic errors make the styli disagree by the paper's amount only when they measure in different configurations, and then in x and y as much as in z (`results/studies/README.md`, star_pretravel and star_orientations).",
    );
    let gates: Vec<&GateResult> = [&t2, &t3, &t4]
        .iter()
        .flat_map(|r| r.gates.iter())
        .collect();
    if !gates.is_empty() {
        let _ = writeln!(md, "## Gates\n");
        for g in &gates {
            let _ = writeln!(md, "- {}", describe(g));
        }
    }
    write_atomic(&out.join("paper.md"), md.as_bytes())?;
    let mut text = format!("results in {}\n", out.display());
    for r in [&t2, &t3, &t4] {
        let _ = writeln!(
            text,
            "{}: {} trials in {:.1} s",
            r.scenario.name, r.run.stats.trials, r.run.elapsed_s
        );
    }
    for g in &gates {
        text.push_str(&describe(g));
        text.push('\n');
    }
    Ok(PaperReport {
        text,
        gates_pass: gates.iter().all(|g| g.pass),
    })
}
