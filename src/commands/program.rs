//! `tcpcal program SCENARIO --target urscript|krl|rapid [--out FILE] [--host H --port P]
//! [--locate] [--transport socket|file|datalist]`: the robot program that runs the
//! scenario's procedure on a real controller (see [`crate::program`]).

use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::math::mm;
use crate::probing::streams::name_key;
use crate::program::locate::DEFAULT_MAX_SHIFT;
use crate::program::targets::{PlannedScenario, plan_scenario_file};
use crate::program::units::Target;
use crate::program::{ProgramSpec, ProgramStylus, Transport, krl, rapid, urscript};
use std::path::{Path, PathBuf};

/// The recorder's default port (`tcpcal record`'s default listen address).
pub const DEFAULT_PORT: u16 = 30002;

/// The arguments of `program`.
#[derive(Debug, Clone, clap::Args)]
pub struct ProgramArgs {
    /// The scenario (TOML).
    pub scenario: PathBuf,
    /// The controller: urscript (UR), krl (KUKA) or rapid (ABB).
    #[arg(long)]
    pub target: String,
    /// The program file to write (default: `tcpcal_NAME.script|.src|.mod` in the current
    /// folder; a KUKA program's `.dat` and EthernetKRL `.xml` go beside it).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// The recorder's host: the address of the PC running `tcpcal record` as the
    /// controller reaches it (default: 127.0.0.1, which is the controller itself on a real
    /// arm: right only for a simulator on this PC).
    #[arg(long)]
    pub host: Option<String>,
    /// The recorder's port.
    #[arg(long, default_value_t = DEFAULT_PORT)]
    pub port: u16,
    /// Start each stylus with a locating stage: the recorder fits the sphere's centre
    /// and the program centres the rest of the pattern on it (needs a socket).
    #[arg(long)]
    pub locate: bool,
    /// The largest accepted shift of the located centre from the planned one, mm.
    #[arg(long, value_name = "MM")]
    pub max_shift_mm: Option<f64>,
    /// How touches are reported: socket (UR, KUKA EthernetKRL, ABB), file (ABB CSV on
    /// the controller) or datalist (KUKA `.dat`); default: urscript socket, krl
    /// datalist, rapid file.
    #[arg(long)]
    pub transport: Option<String>,
    /// Plan the pattern's groups adaptively: after each touch the program asks
    /// `tcpcal record --plan SCENARIO` for its next move (needs the scenario's
    /// `[adaptive_probing]` and a socket; urscript only for now).
    #[arg(long)]
    pub plan: bool,
}

/// The recorder's host when `--host` is not given.
pub const DEFAULT_HOST: &str = "127.0.0.1";

/// A usage error of flag `flag`.
fn usage(flag: &str, message: String) -> Error {
    Error::Usage {
        flag: flag.into(),
        message,
    }
}

/// A controller name from a file stem: letters, digits and `_`, starting with a letter,
/// at most 24 characters (KRL's limit).
fn program_name(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map_or("tcpcal_probe".into(), |s| s.to_string_lossy().into_owned());
    let mut name: String = stem
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .take(24)
        .collect();
    if !name.starts_with(|c: char| c.is_ascii_alphabetic()) {
        name = format!("P{name}");
        name.truncate(24);
    }
    name
}

/// The validated specification of the program `args` asks for.
///
/// # Errors
/// [`Error::Usage`] for an unknown target or transport or one the target cannot use;
/// the scenario's errors; [`Error::Pose`] when a pose of the plan is unreachable.
pub fn program_spec(args: &ProgramArgs) -> Result<ProgramSpec> {
    let target = Target::by_name(&args.target).ok_or_else(|| {
        usage(
            "--target",
            format!(
                "unknown target `{}` (expected urscript, krl or rapid)",
                args.target
            ),
        )
    })?;
    let transport = match &args.transport {
        None => Transport::default_for(target),
        Some(t) => Transport::by_name(t).ok_or_else(|| {
            usage(
                "--transport",
                format!("unknown transport `{t}` (expected socket, file or datalist)"),
            )
        })?,
    };
    if !transport.supported_by(target) {
        return Err(usage(
            "--transport",
            format!(
                "target {} cannot use `{}` (urscript: socket; krl: socket or datalist; rapid: socket or file)",
                target.name(),
                transport.name()
            ),
        ));
    }
    if args.locate && transport != Transport::Socket {
        return Err(usage(
            "--locate",
            format!(
                "locating needs the recorder's answer: use --transport socket (not {})",
                transport.name()
            ),
        ));
    }
    if args.plan && target != Target::UrScript {
        return Err(usage(
            "--plan",
            format!(
                "planned (adaptive) programs are UR-only for now (--target urscript), not {}",
                target.name()
            ),
        ));
    }
    if args.plan && transport != Transport::Socket {
        return Err(usage(
            "--plan",
            "planned groups need the recorder's answers: use --transport socket".into(),
        ));
    }
    let max_shift = match args.max_shift_mm {
        None => DEFAULT_MAX_SHIFT,
        Some(v) if v.is_finite() && v > 0.0 => mm(v),
        Some(v) => {
            return Err(usage(
                "--max-shift-mm",
                format!("{v} is not a positive distance"),
            ));
        }
    };
    // The scenario's own procedure may locate (`[procedure] locate = true`, as its
    // simulation does): the program then locates too.
    let PlannedScenario {
        text,
        scenario,
        world: _,
        plan,
        locate,
    } = plan_scenario_file(&args.scenario, |s| args.locate || s.procedure.locate)?;
    if locate && transport != Transport::Socket {
        return Err(usage(
            "--transport",
            format!(
                "scenario {} locates the sphere (`[procedure] locate = true`), which needs the recorder's answer: use --transport socket (not {})",
                args.scenario.display(),
                transport.name()
            ),
        ));
    }
    let planned_max = match (args.plan, scenario.procedure.adaptive) {
        (false, _) => None,
        (true, Some(a)) => Some(a.max_touches),
        (true, None) => {
            return Err(usage(
                "--plan",
                format!(
                    "scenario {} has no [adaptive_probing] table (enabled): nothing to plan with",
                    args.scenario.display()
                ),
            ));
        }
    };
    let styli = scenario
        .styli
        .iter()
        .map(|&k| {
            let s = &scenario.tool.styli[k];
            ProgramStylus {
                name: s.name.clone(),
                tcp: s.ball_center,
                ball_radius: s.ball_radius,
            }
        })
        .collect();
    let scenario_hash = format!("{:016x}", name_key(&text));
    let run_id = format!(
        "{:016x}",
        name_key(&format!(
            "{text}\n{}\n{}\n{}{}\n{}:{}",
            target.name(),
            transport.name(),
            locate,
            if args.plan { " plan" } else { "" },
            host_of(args),
            args.port
        ))
    );
    Ok(ProgramSpec {
        plan,
        target,
        transport,
        scenario_name: scenario.name.clone(),
        scenario_path: args.scenario.display().to_string(),
        scenario_hash,
        run_id,
        host: host_of(args).to_string(),
        port: args.port,
        styli,
        sphere_radius: scenario.scene.sphere_radius,
        max_shift,
        planned_max,
    })
}

/// The recorder's host `args` give, or [`DEFAULT_HOST`].
fn host_of(args: &ProgramArgs) -> &str {
    args.host.as_deref().unwrap_or(DEFAULT_HOST)
}

/// The files of the program: `(path, text)`.
pub fn program_files(spec: &ProgramSpec, out: &Path) -> Vec<(PathBuf, String)> {
    let name = program_name(out);
    match spec.target {
        Target::UrScript => vec![(out.to_path_buf(), urscript::generate(spec))],
        Target::Rapid => vec![(out.to_path_buf(), rapid::generate(spec, &name))],
        Target::Krl => {
            let files = krl::generate(spec, &name);
            let mut v = vec![
                (out.to_path_buf(), files.src),
                (out.with_extension("dat"), files.dat),
            ];
            if let Some(xml) = files.eki_xml {
                v.push((out.with_extension("xml"), xml));
            }
            v
        }
    }
}

/// Runs `program` and returns the message to print.
///
/// # Errors
/// As [`program_spec`], and a file that cannot be written.
pub fn program(args: &ProgramArgs) -> Result<String> {
    let spec = program_spec(args)?;
    let out = args.out.clone().unwrap_or_else(|| {
        let ext = match spec.target {
            Target::UrScript => "script",
            Target::Krl => "src",
            Target::Rapid => "mod",
        };
        PathBuf::from(format!("tcpcal_{}.{ext}", spec.scenario_name))
    });
    let files = program_files(&spec, &out);
    for (path, text) in &files {
        write_atomic(path, text.as_bytes())?;
    }
    let mut msg = format!(
        "{} program for scenario `{}` ({} touches in {} groups, transport {}, run {}):\n",
        spec.target.name(),
        spec.scenario_name,
        spec.plan.touch_count(),
        spec.plan.groups.len(),
        spec.transport.name(),
        spec.run_id
    );
    for (path, _) in &files {
        msg.push_str(&format!("  wrote {}\n", path.display()));
    }
    if spec.transport == Transport::Socket && args.host.is_none() {
        msg.push_str(&format!(
            "note: it connects to the recorder at {DEFAULT_HOST}:{} (no --host): on a real controller that is the controller itself; for a cell pass --host with this PC's address as the controller reaches it, and `tcpcal record --listen 0.0.0.0:{}`\n",
            spec.port, spec.port
        ));
    }
    msg.push_str("generated and tested against a simulated client only: check the header's list on the pendant before running it\n");
    Ok(msg)
}
