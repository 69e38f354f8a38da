//! `tcpcal run SCENARIO.toml`: a Monte Carlo study with its outputs and gates, and
//! `tcpcal merge`: shards combined.

use crate::error::{Error, Result};
use crate::io::{AtomicFile, create_dir_all, read_to_string, write_atomic};
use crate::report::plots::{error_distribution_svg, scatter_svg};
use crate::report::summary_json::summary_json;
use crate::report::summary_md::summary_md;
use crate::report::sweep_table::{SweepTable, toml_text};
use crate::scenario::{Overrides, Scenario, SweepSpec};
use crate::study::gates::{GateResult, describe, evaluate};
use crate::study::summary::StudyStats;
use crate::study::{RunOptions, Shard, StudyRun, run as run_study};
use serde::{Deserialize, Serialize};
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
    /// Output directory (default: results/<scenario name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// No progress bar (default: a bar when stderr is a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Run only shard K of N of the trials and write a mergeable partial.json (default:
    /// the whole run).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// Set to stop the run between trials with [`Error::Cancelled`], writing nothing
    /// (default: none; the CLI sets it on Ctrl-C).
    #[arg(skip)]
    pub cancel: Option<Arc<AtomicBool>>,
}

/// The arguments of `merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// The shards' output directories.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long)]
    pub out: PathBuf,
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

/// A shard's mergeable result (`partial.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Partial {
    /// The scenario's name.
    pub scenario: String,
    /// The scenario file, as given to `run` (merge checks the shards agree on it).
    pub scenario_file: PathBuf,
    /// The seed of the run (every shard of a run has the same).
    pub seed: u64,
    /// The total number of trials of the whole run.
    pub total_trials: u64,
    /// This shard, `(k, n)`.
    pub shard: (u64, u64),
    /// The shard's statistics, exact sums that merge order-independently.
    pub stats: StudyStats,
    /// Wall time of this shard, seconds.
    pub elapsed_s: f64,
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
    if let Some(shard) = args.shard {
        write_partial(&scenario, &run, args.trials, shard, &out)?;
    }
    let gates = write_outputs(&scenario, &run, &out)?;
    Ok(report(&scenario, &run, &gates, &out))
}

/// The study options of `args`, with `shard`.
fn options(args: &RunArgs, shard: Option<Shard>) -> RunOptions {
    RunOptions {
        trials: args.trials,
        seed: args.seed,
        threads: args.threads,
        shard,
        progress: !args.quiet,
        cancel: args.cancel.clone(),
    }
}

/// Writes `partial.json`, what `merge` reads back.
fn write_partial(
    scenario: &Scenario,
    run: &StudyRun,
    trials: Option<u64>,
    shard: Shard,
    out: &Path,
) -> Result<()> {
    let total = trials.unwrap_or(match scenario.study.trials {
        crate::scenario::Trials::Fixed(t) => t,
        crate::scenario::Trials::Adaptive { .. } => 0,
    });
    let partial = Partial {
        scenario: scenario.name.clone(),
        scenario_file: scenario.file.clone(),
        seed: run.seed,
        total_trials: total,
        shard: (shard.index, shard.count),
        stats: run.stats.clone(),
        elapsed_s: run.elapsed_s,
    };
    let text = serde_json::to_string(&partial).unwrap_or_default();
    write_atomic(&out.join("partial.json"), text.as_bytes())
}

fn report(scenario: &Scenario, run: &StudyRun, gates: &[GateResult], out: &Path) -> RunReport {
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

/// Runs `merge`: combines the `partial.json` of every shard directory into one result.
///
/// # Errors
/// Missing or inconsistent shards.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<RunReport> {
    let mut partials = Vec::new();
    for d in dirs {
        let path = d.join("partial.json");
        let text = read_to_string(&path, "cannot read shard")?;
        let p: Partial = serde_json::from_str(&text).map_err(|e| Error::Config {
            file: path.clone(),
            key: None,
            message: format!("not a tcpcal shard: {e}"),
        })?;
        partials.push(p);
    }
    partials.sort_by_key(|p| p.shard.0);
    let Some(first) = partials.first() else {
        return Err(Error::Usage {
            flag: "DIR".into(),
            message: "give at least one shard directory".into(),
        });
    };
    let n = first.shard.1;
    let mut seen = vec![false; n as usize];
    for p in &partials {
        if p.scenario != first.scenario
            || p.seed != first.seed
            || p.total_trials != first.total_trials
            || p.shard.1 != n
        {
            return Err(Error::Usage { flag: "DIR".into(), message: "the shards come from different runs (scenario, seed, trials or shard count differ)".into() });
        }
        let k = p.shard.0 as usize - 1;
        if std::mem::replace(&mut seen[k], true) {
            return Err(Error::Usage {
                flag: "DIR".into(),
                message: format!("shard {}/{n} is given twice", k + 1),
            });
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(Error::Usage {
            flag: "DIR".into(),
            message: format!("shard {}/{n} is missing", k + 1),
        });
    }
    let scenario = Scenario::load(&first.scenario_file)?;
    let mut stats = partials[0].stats.clone();
    for p in &partials[1..] {
        stats.merge(&p.stats);
    }
    let run = StudyRun {
        stats,
        seed: first.seed,
        elapsed_s: partials.iter().map(|p| p.elapsed_s).fold(0.0, f64::max),
        adaptive_batches: 0,
        samples: vec![Vec::new(); partials[0].stats.methods.len()],
    };
    create_dir_all(out)?;
    let gates = write_outputs(&scenario, &run, out)?;
    Ok(report(&scenario, &run, &gates, out))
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
