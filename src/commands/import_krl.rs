//! `tcpcal import-krl-dat FILE.dat --scenario S --out LOG.csv`: the captured poses of a
//! KUKA data list (a `tcpcal program --target krl --transport datalist` program after
//! its run) as a touch log, labelled with the scenario's plan.

use crate::error::{Error, Result};
use crate::math::{abc_to_matrix, deg};
use crate::probing::streams::name_key;
use crate::program::krl_dat::parse_krl_dat;
use crate::program::targets::{PlannedScenario, plan_scenario_file};
use crate::touchlog::{TouchKind, TouchLogBuilder, TouchRow, write_touch_log};
use std::path::PathBuf;

/// The arguments of `import-krl-dat`.
#[derive(Debug, Clone, clap::Args)]
pub struct ImportKrlArgs {
    /// The data list exported from the controller (`NAME.dat`).
    pub dat: PathBuf,
    /// The scenario the program was generated from.
    #[arg(long)]
    pub scenario: PathBuf,
    /// The touch log to write.
    #[arg(long, value_name = "LOG.csv")]
    pub out: PathBuf,
}

/// Runs `import-krl-dat` and returns the message to print.
///
/// # Errors
/// A malformed data list ([`Error::Table`] naming the line), a data list of another
/// scenario or with more touches than the plan, the scenario's errors, a file that
/// cannot be written.
pub fn import_krl_dat(args: &ImportKrlArgs) -> Result<String> {
    let text = crate::io::read_to_string(&args.dat, "cannot read data list")?;
    let data = parse_krl_dat(&text, &args.dat)?;
    let PlannedScenario {
        text: scenario_text,
        scenario,
        world: _,
        plan,
        locate: _,
    } = plan_scenario_file(&args.scenario, |_| data.locate)?;
    let mismatch = |message: String| Error::Table {
        file: args.dat.clone(),
        line: 1,
        column: None,
        message,
    };
    if let Some(n) = data.touches {
        if n != plan.touch_count() {
            return Err(mismatch(format!(
                "the data list's program makes {n} touches, scenario `{}` plans {}: not its program",
                scenario.name,
                plan.touch_count()
            )));
        }
    }
    let labels: Vec<(&str, &str, bool)> = plan
        .groups
        .iter()
        .flat_map(|g| {
            g.moves
                .iter()
                .map(move |_| (g.stylus.as_str(), g.label.as_str(), g.locate))
        })
        .collect();
    let mut builder = TouchLogBuilder::with_capacity(data.captured.len());
    let mut skipped_locate = 0;
    for t in &data.captured {
        let Some(&(stylus, group, locate)) = labels.get(t.seq - 1) else {
            return Err(mismatch(format!(
                "CAPT_POS[{}]: the plan has only {} touches",
                t.seq,
                labels.len()
            )));
        };
        if locate {
            skipped_locate += 1;
            continue;
        }
        let [x, y, z, a, b, c] = t.pose;
        let mut row = TouchRow::pose(
            crate::math::vec_mm(x, y, z),
            abc_to_matrix(deg(a), deg(b), deg(c)),
        );
        row.joints = Some(t.joints.map(deg));
        row.line = t.seq as u64;
        builder
            .push(stylus, group, TouchKind::Sphere, row)
            .map_err(|e| mismatch(format!("CAPT_POS[{}]: {e:?}", t.seq)))?;
    }
    let mut log = builder
        .finish()
        .map_err(|e| mismatch(format!("inconsistent rows: {e:?}")))?;
    if log.is_empty() {
        return Err(mismatch("no captured touch in the data list".into()));
    }
    log.sphere_radius = Some(scenario.scene.sphere_radius);
    for s in &mut log.styli {
        if let Some((_, t)) = scenario.tool.stylus(&s.name) {
            s.ball_radius = Some(t.ball_radius);
        }
    }
    log.comments.push(format!(
        " imported by tcpcal {} from KUKA data list {} (run {}), scenario `{}` (hash {:016x})",
        env!("CARGO_PKG_VERSION"),
        args.dat.display(),
        data.run_id.as_deref().unwrap_or("?"),
        scenario.name,
        name_key(&scenario_text)
    ));
    write_touch_log(&log, &args.out)?;
    Ok(format!(
        "{}: {} touches of {} planned from {}{}\n",
        args.out.display(),
        log.len(),
        plan.touch_count(),
        args.dat.display(),
        if skipped_locate > 0 {
            format!(" ({skipped_locate} locating touches set aside)")
        } else {
            String::new()
        }
    ))
}
