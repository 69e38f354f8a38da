//! The `tcpcal` command line: parse, call the library, map errors to exit codes
//! (0 success, 1 a gate failed, 2 bad input).

mod cli;

use clap::Parser;
use cli::{Cli, Command, RobotCommand};
use std::io::Write;
use std::process::ExitCode;
use tcpcal::commands;

fn run(cli: Cli) -> tcpcal::Result<String> {
    match cli.command {
        Command::Calibrate {
            touches,
            method,
            sphere_fit,
            sphere_radius_mm,
            ball_radius_mm,
            json,
        } => commands::calibrate::calibrate(&commands::calibrate::CalibrateArgs {
            touches,
            method,
            sphere_fit,
            sphere_radius_mm,
            ball_radius_mm,
            json,
        }),
        Command::Simulate {
            scenario,
            export,
            seed,
        } => commands::simulate::simulate(&scenario, &export, seed),
        Command::Robot { command } => match command {
            RobotCommand::Fk {
                urdf,
                joints_deg,
                json,
            } => commands::robot::fk(&urdf, &joints_deg, json),
            RobotCommand::Ik {
                urdf,
                pose_mm_deg,
                seed_deg,
                json,
            } => commands::robot::ik(&urdf, &pose_mm_deg, seed_deg.as_deref(), json),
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
        Ok(text) => {
            let mut out = std::io::stdout().lock();
            let _ = out.write_all(text.as_bytes());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
