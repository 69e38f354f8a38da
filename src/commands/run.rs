//! `tcpcal run SCENARIO.toml`: a Monte Carlo study with its outputs and gates (a shard's
//! `partial.json` is written by [`super::merge`]).

use super::merge::write_partial;
use crate::error::{Error, Result};
use crate::io::{AtomicFile, create_dir_all, write_atomic};
use crate::report::plots::{error_distribution_svg, scatter_svg};
use crate::report::summary_json::summary_json;
use crate::report::summary_md::summary_md;
use crate::report::sweep_table::{SweepTable, toml_text};
use crate::scenario::{Overrides, Scenario, SweepSpec};
use crate::study::adaptive::FIGURE_NAMES;
use crate::study::gates::{GateResult, describe, evaluate};
use crate::study::summary::StudyStats;
use crate::study::{AdaptiveRun, RunOptions, Shard, StudyRun, run as run_study};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The arguments of `run` (its clap definition: `tcpcal run --help`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RunArgs {
    /// The scenario (TOML).
    pub scenario: PathBuf,
    /// Number of trials, overriding the scenario's `study.trials` (default: the
    /// scenario's).
    #[arg(long)]
    pub trials: Option<u64>,
    /// Random seed, overriding the scenario's `seed` (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Output directory (default: `results/<scenario name>/`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar (default: a bar when stderr is a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Run only shard K of N of the trials and write a mergeable partial.json (default:
    /// the whole run).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Batches of 10⁴ trials this shard runs when the scenario is adaptive: shard K of N
    /// runs batches K−1, K−1+N, …, and `merge` applies the JCGM 101 §7.9 rule to all of
    /// them (default: 2 for a single shard, 1 otherwise).
    #[arg(long, value_name = "B")]
    pub batches: Option<u64>,
    /// Set to stop the run between trials with [`Error::Cancelled`], writing nothing
    /// (default: none; the CLI sets it on Ctrl-C).
    #[arg(skip)]
    pub cancel: Option<Arc<AtomicBool>>,
}

/// What `run` did: the text to print and whether every gate passed.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// What to print.
    pub text: String,
    /// Whether every gate passed.
    pub gates_pass: bool,
    /// The directory the results were written to.
    pub out: PathBuf,
}

/// Writes every output of a finished study to `out` and returns the gate results.
///
/// # Errors
/// When a file cannot be written.
pub fn write_outputs(scenario: &Scenario, run: &StudyRun, out: &Path) -> Result<Vec<GateResult>> {
    let gates = evaluate(&scenario.study.gates, &run.stats);
    let json = summary_json(&scenario.name, run, &gates, true);
    let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
    write_atomic(&out.join("summary.json"), text.as_bytes())?;
    write_atomic(
        &out.join("summary.md"),
        summary_md(&scenario.name, &scenario.raw.description, run, &gates).as_bytes(),
    )?;
    // The seed the trials ran with, even when `scenario` was loaded without the override.
    write_atomic(
        &out.join("scenario.used.toml"),
        scenario.resolved_toml_with_seed(run.seed).as_bytes(),
    )?;
    if scenario.study.plots {
        let title = format!(
            "{}: true TCP error, {} trials",
            scenario.name, run.stats.trials
        );
        write_atomic(
            &out.join("error_distribution.svg"),
            error_distribution_svg(run, &out.join("error_distribution.svg"), &title)?.as_bytes(),
        )?;
        let title = format!(
            "{}: TCP estimate − truth (first {} calibrations)",
            scenario.name,
            crate::study::SAMPLES
        );
        write_atomic(
            &out.join("tcp_scatter.svg"),
            scatter_svg(run, &out.join("tcp_scatter.svg"), &title)?.as_bytes(),
        )?;
    }
    Ok(gates)
}

/// Runs `run`.
///
/// # Errors
/// Bad scenario or flags, files that cannot be written, or [`Error::Cancelled`] (then no
/// result file is written).
pub fn run(args: &RunArgs) -> Result<RunReport> {
    if args.trials == Some(0) {
        return Err(Error::Usage {
            flag: "--trials".into(),
            message: "must be at least 1".into(),
        });
    }
    // The overrides go into the scenario itself: its random orientations and its
    // `scenario.used.toml` then come from the run's seed and trials.
    let overrides = Overrides {
        seed: args.seed,
        trials: args.trials,
    };
    let scenario = Scenario::load_with(&args.scenario, overrides)?;
    if let Some(sweep) = &scenario.sweep {
        return run_sweep(args, &scenario, sweep);
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&scenario.name));
    create_dir_all(&out)?;
    // Dropped uncommitted on an error: no half-written `trials.csv` is left.
    let mut csv = if scenario.study.trials_csv {
        Some(AtomicFile::create(&out.join("trials.csv"))?)
    } else {
        None
    };
    let run = run_study(
        &scenario,
        &options(args, args.shard),
        csv.as_mut().map(|f| f as &mut dyn std::io::Write),
    )?;
    if let Some(f) = csv {
        f.commit()?;
    }
    let gates = match args.shard {
        Some(shard) => {
            write_partial(&scenario, &run, args.trials, shard, &out)?;
            // A shard's figures are those of its share of the trials: its gates would
            // judge a part, so `merge` evaluates them on the whole run.
            write_outputs(&scenario, &run, &out)?;
            Vec::new()
        }
        None => write_outputs(&scenario, &run, &out)?,
    };
    let mut report = report(&scenario, &run, &gates, &out);
    if args.shard.is_some() && !scenario.study.gates.is_empty() {
        report.text.push_str(
            "gates not evaluated on a shard: `tcpcal merge` evaluates them on the whole run\n",
        );
    }
    Ok(report)
}

/// The study options of `args`, with `shard`.
fn options(args: &RunArgs, shard: Option<Shard>) -> RunOptions {
    RunOptions {
        trials: args.trials,
        seed: args.seed,
        threads: args.threads,
        shard,
        batches: args.batches,
        progress: !args.quiet,
        cancel: args.cancel.clone(),
    }
}

/// The report of a finished run or merge: the summary table, the adaptive verdict and
/// the gates.
pub(super) fn report(
    scenario: &Scenario,
    run: &StudyRun,
    gates: &[GateResult],
    out: &Path,
) -> RunReport {
    let mut text = format!(
        "{}: {} trials in {:.2} s ({:.0} trials/s); results in {}\n",
        scenario.name,
        run.stats.trials,
        run.elapsed_s,
        run.stats.trials as f64 / run.elapsed_s.max(1e-9),
        out.display()
    );
    if let Some(f) = &run.stats.first_failure {
        text.push_str(&format!(
            "{} trials could not run; first: {f}\n",
            run.stats.failed_trials
        ));
    }
    text.push_str(
        &summary_md(&scenario.name, "", run, &[])
            .lines()
            .skip(2)
            .collect::<Vec<_>>()
            .join("\n"),
    );
    text.push('\n');
    if let Some(a) = &run.adaptive {
        text.push_str(&adaptive_text(a, &run.stats));
    }
    for g in gates {
        text.push_str(&describe(g));
        text.push('\n');
    }
    RunReport {
        text,
        gates_pass: gates.iter().all(|g| g.pass),
        out: out.to_path_buf(),
    }
}

/// What an adaptive run's batches say: the rule's verdict, or for a shard which batches
/// it ran.
pub fn adaptive_text(a: &AdaptiveRun, stats: &StudyStats) -> String {
    let head = format!(
        "adaptive (JCGM 101 §7.9), `{}` of every method and stylus, {} significant digits",
        a.metric, a.digits
    );
    let Some(v) = &a.verdict else {
        let indices: Vec<String> = a.batches.iter().map(|b| b.index.to_string()).collect();
        return format!(
            "{head}: this shard ran batch{} {} ({} trials each); merge the shards to apply the rule\n",
            if indices.len() == 1 { "" } else { "es" },
            indices.join(", "),
            a.batch_trials
        );
    };
    let done = format!("{} batches of {} trials", v.batches, a.batch_trials);
    if v.reached {
        return format!("{head}: reached after {done}\n");
    }
    let mut text = format!("{head}: not reached after {done}");
    if let Some((p, i)) = v.worst() {
        let styli = stats.styli.len().max(1);
        let method = stats
            .methods
            .get(p.pair / styli)
            .map_or("?", String::as_str);
        let stylus = stats.styli.get(p.pair % styli).map_or("?", String::as_str);
        text.push_str(&format!(
            "; furthest: {method}/{stylus} {}: 2s = {:.3e} mm against δ = {:.3e} mm (pooled u = {:.4e} mm)",
            FIGURE_NAMES[i],
            2.0 * p.spreads[i],
            p.tolerance,
            p.pooled_uncertainty
        ));
    }
    match v.more_batches {
        Some(m) => text.push_str(&format!("; about {m} more batches needed\n")),
        None => text.push_str("; how many more batches are needed cannot be estimated\n"),
    }
    text
}

/// Runs a sweep: the study at every point, then `sweep.csv`, `sweep.md` and one plot per
/// figure (nothing is written until every point has run).
fn run_sweep(args: &RunArgs, scenario: &Scenario, sweep: &SweepSpec) -> Result<RunReport> {
    if args.shard.is_some() {
        return Err(Error::Usage {
            flag: "--shard".into(),
            message: "a sweep cannot be sharded; shard each point's scenario instead".into(),
        });
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("results").join(&scenario.name));
    let options = options(args, None);
    let mut table = SweepTable::new(&scenario.name, sweep);
    let mut all_pass = true;
    let mut gate_lines = String::new();
    for (pi, point) in sweep.points.iter().enumerate() {
        let run = run_study(&point.scenario, &options, None)?;
        let gates = evaluate(&point.scenario.study.gates, &run.stats);
        let where_ = point
            .values
            .iter()
            .map(|(k, v)| format!("{k} = {}", toml_text(v)))
            .collect::<Vec<_>>()
            .join(", ");
        for g in &gates {
            all_pass &= g.pass;
            gate_lines.push_str(&format!("{where_}: {}\n", describe(g)));
        }
        table.add_point(pi, &point.values, &run.stats);
    }
    write_atomic(
        &out.join("scenario.used.toml"),
        scenario.resolved_toml().as_bytes(),
    )?;
    let md = table.write(&scenario.name, &out, &gate_lines, scenario.study.plots)?;
    let text = format!(
        "{}: sweep of {} points; results in {}\n{md}",
        scenario.name,
        sweep.points.len(),
        out.display()
    );
    Ok(RunReport {
        text,
        gates_pass: all_pass,
        out,
    })
}
