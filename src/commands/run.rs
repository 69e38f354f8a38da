//! `tcpcal run SCENARIO.toml`: a Monte Carlo study with its outputs and gates, and
//! `tcpcal merge`: shards combined.

use crate::error::{Error, Result};
use crate::io::{AtomicFile, create_dir_all, read_to_string, write_atomic};
use crate::report::plots::{error_distribution_svg, scatter_svg};
use crate::report::summary_json::summary_json;
use crate::report::summary_md::summary_md;
use crate::report::sweep_table::{SweepTable, toml_text};
use crate::scenario::{Scenario, SweepSpec, Trials};
use crate::study::adaptive::FIGURE_NAMES;
use crate::study::gates::{GateResult, describe, evaluate};
use crate::study::scenario_hash::scenario_hash;
use crate::study::summary::StudyStats;
use crate::study::{
    AdaptiveRun, BatchRecord, RunOptions, SAMPLES, Sample, Shard, StudyRun, run as run_study,
};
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

/// The version of the `partial.json` format this tcpcal writes and reads.
pub const PARTIAL_FORMAT: u32 = 2;

/// A shard's mergeable result (`partial.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Partial {
    /// [`PARTIAL_FORMAT`].
    pub format: u32,
    /// The scenario's name.
    pub scenario: String,
    /// The scenario file (absolute when it could be resolved): relative paths in
    /// `scenario_toml` are anchored there.
    pub scenario_file: PathBuf,
    /// The resolved scenario the shard ran ([`Scenario::resolved_toml`]); `merge`
    /// reports with it.
    pub scenario_toml: String,
    /// [`scenario_hash`] of the resolved scenario and the seed: every shard of a run has
    /// the same.
    pub scenario_hash: String,
    /// The seed of the run (every shard of a run has the same).
    pub seed: u64,
    /// The total number of trials of the whole run (all shards): the trial count, or
    /// for an adaptive run shards × batches per shard × trials per batch.
    pub total_trials: u64,
    /// This shard, `(k, n)`.
    pub shard: (u64, u64),
    /// The trial indices this shard ran, as `[start, end)` ranges in order.
    pub trial_ranges: Vec<(u64, u64)>,
    /// The batches of an adaptive run (none for a fixed trial count).
    pub adaptive: Option<PartialBatches>,
    /// The shard's statistics, exact sums that merge order-independently.
    pub stats: StudyStats,
    /// The shard's first [`SAMPLES`] TCP errors per method, with their trials.
    pub samples: Vec<Vec<Sample>>,
    /// Wall time of this shard, seconds.
    pub elapsed_s: f64,
}

/// The batches of an adaptive shard, for `merge` to apply the rule to.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartialBatches {
    /// Trials per batch, M.
    pub batch_trials: u64,
    /// Batches per shard, B.
    pub batches_per_shard: u64,
    /// Every batch of this shard, with the summaries of the watched metric.
    pub batches: Vec<BatchRecord>,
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
    write_atomic(
        &out.join("scenario.used.toml"),
        scenario.resolved_toml().as_bytes(),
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
    let scenario = Scenario::load(&args.scenario)?;
    if let Some(sweep) = &scenario.sweep {
        return run_sweep(args, &scenario, sweep);
    }
    if args.trials == Some(0) {
        return Err(Error::Usage {
            flag: "--trials".into(),
            message: "must be at least 1".into(),
        });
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
        batches: args.batches,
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
    let (trial_ranges, total_trials, adaptive) = match &run.adaptive {
        Some(a) => {
            let m = a.batch_trials;
            let per_shard = a.batches.len() as u64;
            let ranges = a
                .batches
                .iter()
                .map(|b| (b.index * m, (b.index + 1) * m))
                .collect();
            let batches = PartialBatches {
                batch_trials: m,
                batches_per_shard: per_shard,
                batches: a.batches.clone(),
            };
            (ranges, shard.count * per_shard * m, Some(batches))
        }
        None => {
            // A fixed run (the scenario's count or `--trials`): the shard ran its range.
            let total = match (trials, scenario.study.trials) {
                (Some(t), _) | (None, Trials::Fixed(t)) => t,
                // Not reached: an adaptive run without `--trials` has batches.
                (None, Trials::Adaptive { .. }) => run.stats.trials,
            };
            let r = shard.range(total);
            (vec![(r.start, r.end)], total, None)
        }
    };
    let partial = Partial {
        format: PARTIAL_FORMAT,
        scenario: scenario.name.clone(),
        scenario_file: std::fs::canonicalize(&scenario.file).unwrap_or(scenario.file.clone()),
        scenario_toml: scenario.resolved_toml(),
        scenario_hash: scenario_hash(scenario, run.seed),
        seed: run.seed,
        total_trials,
        shard: (shard.index, shard.count),
        trial_ranges,
        adaptive,
        stats: run.stats.clone(),
        samples: run.samples.clone(),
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

/// Runs `merge`: combines the `partial.json` of every shard directory into one result.
/// An adaptive run's batches are put in index order and the JCGM 101 §7.9 rule applied
/// to all of them; the report says whether the requested digits are reached and, if not,
/// about how many more batches are needed.
///
/// # Errors
/// A missing or unreadable `partial.json`; shards that disagree on the scenario (its
/// content, by hash), seed, trial count, shard count or mode, naming the folder that
/// disagrees; a shard given twice or missing; trials or batches in two shards.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<RunReport> {
    let mut shards = Vec::new();
    for d in dirs {
        shards.push((d.clone(), read_partial(d)?));
    }
    shards.sort_by_key(|(_, p)| p.shard.0);
    if shards.is_empty() {
        return Err(Error::Usage {
            flag: "merge".into(),
            message: "give at least one shard directory".into(),
        });
    }
    check_same_run(&shards)?;
    check_every_shard_once(&shards)?;
    check_trials_once(&shards)?;
    let (_, first) = &shards[0];
    let scenario = Scenario::from_toml_str(&first.scenario_toml, &first.scenario_file)?;
    let mut stats = first.stats.clone();
    for (_, p) in &shards[1..] {
        stats.merge(&p.stats);
    }
    let adaptive = match (&first.adaptive, scenario.study.trials) {
        (Some(a), Trials::Adaptive { digits }) => {
            Some(merged_batches(&shards, a.batch_trials, digits, &scenario)?)
        }
        _ => None,
    };
    let run = StudyRun {
        stats,
        seed: first.seed,
        elapsed_s: shards.iter().map(|(_, p)| p.elapsed_s).fold(0.0, f64::max),
        adaptive,
        samples: merged_samples(&shards),
    };
    create_dir_all(out)?;
    let gates = write_outputs(&scenario, &run, out)?;
    let mut report = report(&scenario, &run, &gates, out);
    if let Some(text) = run
        .adaptive
        .as_ref()
        .and_then(|a| more_batches_hint(a, first.shard.1))
    {
        report.text.push_str(&text);
    }
    Ok(report)
}

/// Reads `DIR/partial.json`.
fn read_partial(dir: &Path) -> Result<Partial> {
    let path = dir.join("partial.json");
    let text = read_to_string(&path, "cannot read shard")?;
    let p: Partial = serde_json::from_str(&text).map_err(|e| Error::Config {
        file: path.clone(),
        key: None,
        message: format!(
            "not a tcpcal shard, or one written by another version of tcpcal (run the shard again): {e}"
        ),
    })?;
    if p.format != PARTIAL_FORMAT {
        return Err(Error::Config {
            file: path,
            key: Some("format".into()),
            message: format!(
                "format {} but this tcpcal reads format {PARTIAL_FORMAT}: run the shard again",
                p.format
            ),
        });
    }
    Ok(p)
}

/// The error for `key` of the shard in `dir` that differs from the first shard's.
fn differs(dir: &Path, key: &str, here: String, first_dir: &Path, there: String) -> Error {
    Error::Config {
        file: dir.join("partial.json"),
        key: Some(key.into()),
        message: format!(
            "{here} here but {there} in {}: the shards come from different runs",
            first_dir.join("partial.json").display()
        ),
    }
}

/// Every shard ran the same scenario content with the same seed, trial count, shard
/// count and mode as the first.
fn check_same_run(shards: &[(PathBuf, Partial)]) -> Result<()> {
    let (d0, p0) = &shards[0];
    for (d, p) in &shards[1..] {
        if p.scenario_hash != p0.scenario_hash {
            return Err(differs(
                d,
                "scenario_hash",
                format!("scenario `{}` ({})", p.scenario, p.scenario_hash),
                d0,
                format!("scenario `{}` ({})", p0.scenario, p0.scenario_hash),
            ));
        }
        let mode = |p: &Partial| {
            p.adaptive
                .as_ref()
                .map_or("a fixed trial count".to_string(), |a| {
                    format!("adaptive, {} batches per shard", a.batches_per_shard)
                })
        };
        let checks = [
            ("seed", p.seed.to_string(), p0.seed.to_string()),
            (
                "total_trials",
                p.total_trials.to_string(),
                p0.total_trials.to_string(),
            ),
            (
                "shard",
                format!("{} shards", p.shard.1),
                format!("{} shards", p0.shard.1),
            ),
            ("adaptive", mode(p), mode(p0)),
        ];
        for (key, here, there) in checks {
            if here != there {
                return Err(differs(d, key, here, d0, there));
            }
        }
    }
    Ok(())
}

/// Every shard `1..=N` is given exactly once.
fn check_every_shard_once(shards: &[(PathBuf, Partial)]) -> Result<()> {
    let n = shards[0].1.shard.1;
    let mut seen: Vec<Option<&Path>> = vec![None; n as usize];
    for (d, p) in shards {
        let k = p.shard.0;
        let Some(slot) = seen.get_mut((k as usize).wrapping_sub(1)) else {
            return Err(Error::Config {
                file: d.join("partial.json"),
                key: Some("shard".into()),
                message: format!("shard {k}/{n} is not K/N with 1 ≤ K ≤ N"),
            });
        };
        if let Some(other) = slot.replace(d) {
            return Err(Error::Usage {
                flag: d.display().to_string(),
                message: format!("shard {k}/{n} is given twice (also {})", other.display()),
            });
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        let given: Vec<String> = shards
            .iter()
            .map(|(d, _)| d.display().to_string())
            .collect();
        return Err(Error::Usage {
            flag: "merge".into(),
            message: format!(
                "shard {}/{n} is missing (given: {})",
                k + 1,
                given.join(", ")
            ),
        });
    }
    Ok(())
}

/// The shards' trial ranges hold every trial `0 .. total` exactly once, and each shard's
/// statistics count the trials of its ranges.
fn check_trials_once(shards: &[(PathBuf, Partial)]) -> Result<()> {
    let mut ranges: Vec<(u64, u64, &Path)> = Vec::new();
    for (d, p) in shards {
        let ran: u64 = p
            .trial_ranges
            .iter()
            .map(|(a, b)| b.saturating_sub(*a))
            .sum();
        if ran != p.stats.trials {
            return Err(Error::Config {
                file: d.join("partial.json"),
                key: Some("trial_ranges".into()),
                message: format!(
                    "the ranges hold {ran} trials but the statistics {}",
                    p.stats.trials
                ),
            });
        }
        ranges.extend(p.trial_ranges.iter().map(|&(a, b)| (a, b, d.as_path())));
    }
    ranges.sort_by_key(|r| (r.0, r.1));
    let total = shards[0].1.total_trials;
    let mut next = 0;
    let mut previous: Option<&Path> = None;
    for (a, b, d) in ranges {
        if a < next {
            return Err(Error::Usage {
                flag: d.display().to_string(),
                message: format!(
                    "trials {a}..{} are also in {}: the shards overlap",
                    b.min(next),
                    previous.map_or(String::new(), |p| p.display().to_string())
                ),
            });
        }
        if a > next {
            return Err(Error::Usage {
                flag: "merge".into(),
                message: format!("trials {next}..{a} of 0..{total} are in no shard given"),
            });
        }
        next = b;
        previous = Some(d);
    }
    if next != total {
        return Err(Error::Usage {
            flag: "merge".into(),
            message: format!("trials {next}..{total} of 0..{total} are in no shard given"),
        });
    }
    Ok(())
}

/// The batches of every adaptive shard in index order (refusing one given twice) and the
/// rule's verdict on all of them.
fn merged_batches(
    shards: &[(PathBuf, Partial)],
    batch_trials: u64,
    digits: u32,
    scenario: &Scenario,
) -> Result<AdaptiveRun> {
    let mut batches: Vec<(&BatchRecord, &Path)> = shards
        .iter()
        .flat_map(|(d, p)| {
            p.adaptive
                .iter()
                .flat_map(|a| &a.batches)
                .map(move |b| (b, d.as_path()))
        })
        .collect();
    batches.sort_by_key(|(b, _)| b.index);
    for w in batches.windows(2) {
        if w[0].0.index == w[1].0.index {
            return Err(Error::Usage {
                flag: w[1].1.display().to_string(),
                message: format!(
                    "batch {} is also in {}: the shards overlap",
                    w[1].0.index,
                    w[0].1.display()
                ),
            });
        }
    }
    let batches: Vec<BatchRecord> = batches.into_iter().map(|(b, _)| b.clone()).collect();
    let verdict = AdaptiveRun::rule(digits, &batches).verdict();
    Ok(AdaptiveRun {
        digits,
        metric: scenario.study.adaptive_metric,
        batch_trials,
        batches,
        verdict: Some(verdict),
    })
}

/// The first [`SAMPLES`] TCP errors per method by trial index over all shards: exactly
/// those one run would keep (each shard keeps its first ones, in trial order).
fn merged_samples(shards: &[(PathBuf, Partial)]) -> Vec<Vec<Sample>> {
    let methods = shards[0].1.stats.methods.len();
    (0..methods)
        .map(|mi| {
            let mut all: Vec<Sample> = shards
                .iter()
                .flat_map(|(_, p)| p.samples.get(mi).into_iter().flatten().copied())
                .collect();
            // Stable: the repeats of a trial keep their order.
            all.sort_by_key(|s| s.trial);
            all.truncate(SAMPLES);
            all
        })
        .collect()
}

/// After a merge that did not reach the digits: how to run the batches still needed.
fn more_batches_hint(adaptive: &AdaptiveRun, shards: u64) -> Option<String> {
    let verdict = adaptive.verdict.as_ref()?;
    let more = verdict.more_batches.filter(|m| *m > 0)?;
    let per_shard = (verdict.batches as u64 + more).div_ceil(shards);
    Some(format!(
        "to reach them, run the {shards} shards again with --batches {per_shard} (batches 0..{} in all; the batches already run are recomputed identically)\n",
        per_shard * shards
    ))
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
