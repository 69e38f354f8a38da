//! `tcpcal paper`: reproduce the reference paper's Tables 2, 3 and 4 from the physics.
//!
//! Runs the shipped scenarios `paper_table2.toml`, `paper_table3.toml` and
//! `paper_table4.toml` and writes `results/paper/`: each scenario's standard outputs in a
//! folder of its own, and `paper.md` ([`crate::report::paper_md`]) with every table in
//! the paper's own format. Nothing is written until all three studies have run, so a
//! cancelled run leaves no results.

use super::run::write_outputs;
use crate::error::Result;
use crate::io::write_atomic;
use crate::report::paper_md::{Reproduced, paper_md};
use crate::scenario::Scenario;
use crate::study::gates::{GateResult, describe, evaluate};
use crate::study::trial::{TrialContext, TrialOutcome, TrialWorlds};
use crate::study::{RunOptions, StudyRun, run as run_study};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// The arguments of `paper`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct PaperArgs {
    /// Trials per scenario (default: each scenario's, ≥ 10,000).
    #[arg(long)]
    pub trials: Option<u64>,
    /// Output directory (default: results/paper).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Directory holding paper_table2.toml, paper_table3.toml, paper_table4.toml
    /// (default: the tcpcal tree's scenarios/).
    #[arg(long)]
    pub scenarios: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar (default: a bar when stderr is a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Set to stop between trials with [`crate::Error::Cancelled`], writing nothing
    /// (default: none; the CLI sets it on Ctrl-C).
    #[arg(skip)]
    pub cancel: Option<Arc<AtomicBool>>,
}

/// What `paper` did.
#[derive(Debug, Clone)]
pub struct PaperReport {
    /// What to print.
    pub text: String,
    /// Whether every gate passed.
    pub gates_pass: bool,
}

/// One paper scenario's study, not yet written.
struct Study {
    scenario: Scenario,
    run: StudyRun,
    example: TrialOutcome,
    gates: Vec<GateResult>,
}

impl Study {
    fn reproduced(&self) -> Reproduced<'_> {
        Reproduced {
            scenario: &self.scenario,
            run: &self.run,
            example: &self.example,
            gates: &self.gates,
        }
    }
}

fn reproduce(path: &Path, args: &PaperArgs) -> Result<Study> {
    let scenario = Scenario::load(path)?;
    let options = RunOptions {
        trials: args.trials,
        threads: args.threads,
        progress: !args.quiet,
        cancel: args.cancel.clone(),
        ..RunOptions::default()
    };
    let run = run_study(&scenario, &options, None)?;
    let gates = evaluate(&scenario.study.gates, &run.stats);
    // Trial 0 again, in full, for the per-run tables (the same trial the study ran).
    let ctx = TrialContext::new(&scenario, run.seed);
    let mut worlds = TrialWorlds::new(&scenario)?;
    let example = ctx.run(&mut worlds, 0);
    Ok(Study {
        scenario,
        run,
        example,
        gates,
    })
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
    let t2 = reproduce(&dir.join("paper_table2.toml"), args)?;
    let t3 = reproduce(&dir.join("paper_table3.toml"), args)?;
    let t4 = reproduce(&dir.join("paper_table4.toml"), args)?;
    for t in [&t2, &t3, &t4] {
        write_outputs(&t.scenario, &t.run, &out.join(&t.scenario.name))?;
    }
    let md = paper_md(&t2.reproduced(), &t3.reproduced(), &t4.reproduced());
    write_atomic(&out.join("paper.md"), md.as_bytes())?;
    let gates: Vec<&GateResult> = [&t2, &t3, &t4]
        .iter()
        .flat_map(|r| r.gates.iter())
        .collect();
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
