//! `tcpcal record --listen HOST:PORT --out LOG.csv [--calibrate [FLAGS…]]`: record the
//! touch log a generated robot program sends (protocol v1, `docs/recorder-protocol.md`),
//! and with `--calibrate` calibrate it when it ends, as `tcpcal calibrate LOG FLAGS…`.

use super::calibrate::{CalibrateArgs, calibrate_noting};
use crate::error::{Error, Result};
use crate::math::mm;
use crate::recorder::next_answer::PlanContext;
use crate::recorder::{RecordOptions, record};
use crate::report::Failure;
use crate::scenario::Scenario;
use clap::Parser;
use std::io::Write;
use std::net::{SocketAddr, TcpListener};
use std::path::PathBuf;
use std::sync::Arc;

/// The default address: loopback only.
pub const DEFAULT_LISTEN: &str = "127.0.0.1:30002";

/// The arguments of `record`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// The address to listen on. Loopback by default: a robot on the network needs the
    /// PC's address (or 0.0.0.0) given explicitly, e.g. `--listen 192.168.1.10:30002`.
    /// Port 0 picks a free port (printed on the first line).
    #[arg(long, value_name = "HOST:PORT", default_value = DEFAULT_LISTEN)]
    pub listen: String,
    /// The touch log to write. An unfinished log of the same run there is continued; an
    /// ended log is never overwritten (unless --force).
    #[arg(long, value_name = "LOG.csv")]
    pub out: PathBuf,
    /// Start a new log at --out even if one is there (ended, or of another run).
    #[arg(long)]
    pub force: bool,
    /// Only warnings, rejected lines and the summary (no per-touch lines or bar).
    #[arg(long)]
    pub quiet: bool,
    /// When `# end` arrives, run `tcpcal calibrate LOG` with the flags that follow
    /// (`--calibrate --method joint --json`): every argument after it goes to calibrate.
    #[arg(long, num_args = 0.., allow_hyphen_values = true, value_name = "CALIBRATE FLAGS")]
    pub calibrate: Option<Vec<String>>,
    /// Answer the `# next:` requests of a `program --plan` run with the adaptive planner
    /// of this scenario (its tool, sphere, procedure and `[adaptive_probing]` settings).
    #[arg(long, value_name = "SCENARIO")]
    pub plan: Option<PathBuf>,
    /// With --plan: the largest distance of a planned contact from the fixed pattern's
    /// sphere the recorder sends (farther targets are refused), mm.
    #[arg(long, value_name = "MM", default_value_t = crate::math::to_mm(crate::recorder::next_answer::DEFAULT_MAX_AIM))]
    pub max_aim_mm: f64,
}

/// The planner's context of `--plan SCENARIO`.
///
/// # Errors
/// [`Error::Usage`] for a non-positive `--max-aim-mm` or a scenario without
/// `[adaptive_probing]`; the scenario's errors.
fn plan_context(args: &RecordArgs) -> Result<Option<Arc<PlanContext>>> {
    let Some(path) = &args.plan else {
        return Ok(None);
    };
    if !(args.max_aim_mm.is_finite() && args.max_aim_mm > 0.0) {
        return Err(Error::Usage {
            flag: "--max-aim-mm".into(),
            message: format!("{} is not a positive distance", args.max_aim_mm),
        });
    }
    let text = crate::io::read_to_string(path, "cannot read scenario")?;
    let scenario = Scenario::from_toml_str(&text, path)?;
    Ok(Some(Arc::new(PlanContext::new(
        &scenario,
        mm(args.max_aim_mm),
    )?)))
}

/// `calibrate`'s own argument parser, for the flags after `--calibrate`.
#[derive(Debug, Parser)]
#[command(name = "record --calibrate", no_binary_name = true)]
struct CalibrateCli {
    #[command(flatten)]
    args: CalibrateArgs,
}

/// `calibrate`'s arguments for the log at `out` with `flags`.
///
/// # Errors
/// [`Error::Usage`] for flags calibrate does not take.
fn calibrate_args(out: &std::path::Path, flags: &[String]) -> Result<CalibrateArgs> {
    let mut argv: Vec<String> = vec![out.display().to_string()];
    argv.extend(flags.iter().cloned());
    CalibrateCli::try_parse_from(argv)
        .map(|c| c.args)
        .map_err(|e| Error::Usage {
            flag: "--calibrate".into(),
            message: e
                .render()
                .to_string()
                .trim_start_matches("error: ")
                .lines()
                .next()
                .unwrap_or_default()
                .to_string(),
        })
}

/// Runs `record` and returns what to print at the end (the summary, and calibrate's
/// report with `--calibrate`).
///
/// # Errors
/// A bad address or flag, a log that may not be written ([`Error::Usage`]), a log that
/// cannot be written; with `--calibrate`, calibrate's error.
pub fn record_command(args: &RecordArgs) -> std::result::Result<String, Box<Failure>> {
    let address: SocketAddr = args.listen.parse().map_err(|_| Error::Usage {
        flag: "--listen".into(),
        message: format!(
            "`{}` is not HOST:PORT with an IP address (e.g. {DEFAULT_LISTEN}; 0.0.0.0:30002 listens on every interface)",
            args.listen
        ),
    })?;
    let calibrate = match &args.calibrate {
        Some(flags) => Some(calibrate_args(&args.out, flags)?),
        None => None,
    };
    let plan = plan_context(args)?;
    let listener = TcpListener::bind(address).map_err(|source| Error::Io {
        path: PathBuf::from(&args.listen),
        action: "cannot listen on",
        source,
    })?;
    let bound = listener
        .local_addr()
        .map_or(args.listen.clone(), |a| a.to_string());
    let loopback = if address.ip().is_loopback() {
        "loopback only"
    } else {
        "reachable from the network"
    };
    // With `--calibrate --json` stdout holds the JSON report alone.
    let json = calibrate.as_ref().is_some_and(CalibrateArgs::wants_json);
    let summary = record(
        &listener,
        &RecordOptions {
            out: args.out.clone(),
            force: args.force,
            quiet: args.quiet,
            progress_to_stderr: json,
            plan,
        },
        // The first line, even with --quiet: the address a port 0 picked.
        || {
            println_flush(
                json,
                &format!(
                    "listening on {bound} ({loopback}), recording into {}",
                    args.out.display()
                ),
            )
        },
    )?;
    let mut text = format!(
        "{}: run ended; {} touches recorded{}, {} resent rows not written again, {} rejected lines, {} connection{}\n",
        args.out.display(),
        summary.recorded,
        summary
            .expected
            .map_or(String::new(), |n| format!(" of {n} expected")),
        summary.duplicates,
        summary.rejected,
        summary.connections,
        if summary.connections == 1 { "" } else { "s" }
    );
    if summary.expected.is_some_and(|n| n != summary.recorded) {
        text.push_str(&format!(
            "warning: the program announced {} touches, {} were recorded\n",
            summary.expected.unwrap_or_default(),
            summary.recorded
        ));
    }
    if let Some(args) = calibrate {
        if json {
            let _ = writeln!(std::io::stderr().lock(), "{}", text.trim_end());
            text.clear();
        }
        text.push_str(&calibrate_noting(&args)?);
    } else if let Err(e) = crate::touchlog::read_touch_log(&args.out) {
        text.push_str(&format!(
            "warning: the recorded log does not read back: {e}\n"
        ));
    }
    Ok(text)
}

/// A line on stdout (flushed at once), or on stderr when `to_stderr`.
fn println_flush(to_stderr: bool, text: &str) {
    if to_stderr {
        let _ = writeln!(std::io::stderr().lock(), "{text}");
        return;
    }
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{text}");
    let _ = out.flush();
}
