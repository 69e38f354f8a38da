//! The `tcpcal` command line: parse, call the library, map errors to exit codes
//! (0 success, 1 a gate failed, 2 bad input).

mod cli;

use clap::Parser;
use cli::{Cli, Command, RobotCommand};
use std::io::Write;
use std::process::ExitCode;
use tcpcal::commands;

/// Exit 1 when a gate failed.
fn gated(text: String, gates_pass: bool) -> (String, u8) {
    (text, if gates_pass { 0 } else { 1 })
}

/// What a command printed and the exit code it asks for.
fn run(cli: Cli) -> tcpcal::Result<(String, u8)> {
    let text = |r: tcpcal::Result<String>| r.map(|t| (t, 0));
    match cli.command {
        Command::Run {
            scenario,
            trials,
            seed,
            threads,
            out,
            quiet,
            shard,
        } => {
            let report = commands::run::run(&commands::run::RunArgs {
                scenario,
                trials,
                seed,
                threads,
                out,
                quiet,
                shard: shard.map(|s| s.parse()).transpose().map_err(|message| {
                    tcpcal::Error::Usage {
                        flag: "--shard".into(),
                        message,
                    }
                })?,
                cancel: None,
            })?;
            Ok(gated(report.text, report.gates_pass))
        }
        Command::Paper {
            trials,
            out,
            scenarios,
            threads,
            quiet,
        } => {
            let report = commands::paper::paper(&commands::paper::PaperArgs {
                trials,
                out,
                scenarios,
                threads,
                quiet,
                cancel: None,
            })?;
            Ok(gated(report.text, report.gates_pass))
        }
        Command::Merge { dirs, out } => {
            let report = commands::run::merge(&dirs, &out)?;
            Ok(gated(report.text, report.gates_pass))
        }
        Command::Calibrate(args) => text(commands::calibrate::calibrate(&args)),
        Command::Check { scenario } => text(commands::check::check(&scenario)),
        Command::Simulate {
            scenario,
            export,
            seed,
        } => text(commands::simulate::simulate(&scenario, &export, seed)),
        Command::Robot { command } => match command {
            RobotCommand::Fk {
                urdf,
                joints_deg,
                json,
            } => text(commands::robot::fk(&urdf, &joints_deg, json)),
            RobotCommand::Ik {
                urdf,
                pose_mm_deg,
                seed_deg,
                json,
            } => text(commands::robot::ik(
                &urdf,
                &pose_mm_deg,
                seed_deg.as_deref(),
                json,
            )),
        },
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match run(cli) {
        Ok((text, code)) => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
            ExitCode::from(code)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
