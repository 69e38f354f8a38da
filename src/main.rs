//! The `tcpcal` command line: parse, call the library, map errors to exit codes
//! (0 success, 1 a gate failed, 2 bad input, 130 cancelled by Ctrl-C).
//!
//! Every write to stdout and stderr ignores its error: a reader that closes the pipe
//! early (`tcpcal check … | head`) ends the output quietly, and the exit status stays
//! what the command's result says (no `println!`, which panics on a closed pipe).

mod cli;

use clap::Parser;
use cli::{Cli, Command, RobotCommand};
use std::io::Write;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tcpcal::commands;
use tcpcal::report::{ErrorNotes, Failure};

/// Exit 1 when a gate failed.
fn gated(text: String, gates_pass: bool) -> (String, u8) {
    (text, if gates_pass { 0 } else { 1 })
}

/// A flag that the first Ctrl-C sets (a study then stops between trials and writes
/// nothing); a second Ctrl-C ends the process at once. `None` when no handler could be
/// installed (Ctrl-C then ends the process, as without one).
fn cancel_on_ctrl_c() -> Option<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let handler_flag = Arc::clone(&flag);
    ctrlc::set_handler(move || {
        if handler_flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
        let _ = writeln!(
            std::io::stderr(),
            "\ncancelling after the current trials (Ctrl-C again to quit now)"
        );
    })
    .ok()?;
    Some(flag)
}

/// What a command printed and the exit code it asks for, or its failure.
fn run(cli: Cli) -> Result<(String, u8), Box<Failure>> {
    let text = |r: tcpcal::Result<String>| r.map(|t| (t, 0)).map_err(Box::<Failure>::from);
    match cli.command {
        Command::Run(mut args) => {
            args.cancel = cancel_on_ctrl_c();
            let report = commands::run::run(&args)?;
            Ok(gated(report.text, report.gates_pass))
        }
        Command::Paper(mut args) => {
            args.cancel = cancel_on_ctrl_c();
            let report = commands::paper::paper(&args)?;
            Ok(gated(report.text, report.gates_pass))
        }
        Command::Merge(args) => {
            let report = commands::merge::merge(&args.dirs, &args.out)?;
            Ok(gated(report.text, report.gates_pass))
        }
        Command::Calibrate(args) => {
            // Written as it is made: a `--json` report of a million touches is large.
            let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
            commands::calibrate::calibrate_noting_to(&args, &mut out)?;
            let _ = out.flush();
            Ok((String::new(), 0))
        }
        Command::Record(args) => commands::record::record_command(&args).map(|t| (t, 0)),
        Command::Identify(args) => text(commands::identify::identify(&args)),
        Command::Correct(args) => text(commands::correct::correct(&args)),
        Command::Check(args) => text(commands::check::check(&args.scenario)),
        Command::Simulate(args) => text(commands::simulate::simulate(
            &args.scenario,
            &args.export,
            args.seed,
        )),
        Command::Program(args) => text(commands::program::program(&args)),
        Command::ImportKrlDat(args) => text(commands::import_krl::import_krl_dat(&args)),
        Command::Robot { command } => match command {
            RobotCommand::Fk(a) => text(commands::robot::fk(&a.urdf, &a.joints_deg, a.json)),
            RobotCommand::Ik(a) => text(commands::robot::ik(
                &a.urdf,
                &a.pose_mm_deg,
                a.seed_deg.as_deref(),
                a.json,
            )),
        },
    }
}

/// Writes `text` to stdout, ignoring a closed pipe.
fn print_out(text: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes());
    let _ = out.flush();
}

/// `e` as the JSON object of [`tcpcal::report::error_json`], on stdout, with what the
/// command noted about it.
fn print_json_error(e: &tcpcal::Error, notes: &ErrorNotes) {
    let value = tcpcal::report::error_json_with(e, notes);
    print_out(&(serde_json::to_string_pretty(&value).unwrap_or_default() + "\n"));
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            if e.use_stderr() && cli::args_want_json(&std::env::args_os().collect::<Vec<_>>()) {
                print_json_error(&cli::usage_error(&e), &ErrorNotes::default());
                return ExitCode::from(2);
            }
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let json = cli.wants_json();
    match run(cli) {
        Ok((text, code)) => {
            print_out(&text);
            ExitCode::from(code)
        }
        Err(failure) => {
            let Failure { error: e, notes } = *failure;
            if json {
                print_json_error(&e, &notes);
            } else {
                let _ = writeln!(std::io::stderr().lock(), "error: {e}");
            }
            ExitCode::from(if matches!(e, tcpcal::Error::Cancelled) {
                130
            } else {
                2
            })
        }
    }
}
