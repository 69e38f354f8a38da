//! `tcpcal calibrate TOUCHES.csv`: calibrate a recorded touch log.

use crate::calibration::{
    CalibrationOptions, Method, RadiusMode, SphereFit, calibrate as run_calibration,
    suspect_convention,
};
use crate::error::{Error, Result};
use crate::math::mm;
use crate::report::calibration_json::write_calibration_json;
use crate::report::calibration_text::controller_tcp_text;
use crate::report::{ControllerFormat, ErrorNotes, Failure, OutputFormat};
use crate::touchlog::{Controller, OrientationFormat, ReadOptions, TouchLog, read_touch_log_with};
use std::path::PathBuf;

/// The arguments of `calibrate` (its clap definition: `tcpcal calibrate --help`).
#[derive(Debug, Clone, clap::Args)]
pub struct CalibrateArgs {
    /// The touch log (see README: "File formats" → "Touch log (CSV)").
    pub touches: PathBuf,
    /// The calibration method.
    #[arg(long, default_value = "joint", value_parser = Method::value_parser())]
    pub method: Method,
    /// Sphere fit of the two-step methods: algebraic | jacobi | geometric | known-radius.
    #[arg(long, default_value = "algebraic")]
    pub sphere_fit: SphereFit,
    /// Calibration sphere radius in mm (overrides the log's comment line).
    #[arg(long, value_name = "R")]
    pub sphere_radius_mm: Option<f64>,
    /// Ball radius in mm for every stylus (`1.0`) or per stylus (`main=1.0,upper=1.5`).
    #[arg(long, value_name = "r|NAME=r,...")]
    pub ball_radius_mm: Option<String>,
    /// What to print.
    #[arg(long, default_value = "text", value_parser = OutputFormat::value_parser())]
    pub format: OutputFormat,
    /// Short for `--format json`.
    #[arg(long, conflicts_with = "format")]
    pub json: bool,
    /// joint: `auto` estimates each stylus's ρ = sphere + effective ball radius when the
    /// touches determine it (its correlation with the TCP in a free fit at most 0.99: a
    /// ring of touches wider than about 25°) and holds the nominal one otherwise, with a
    /// warning; `free` always estimates it (pretravel and
    /// overtravel shrink the effective radius); `nominal` holds sphere + ball radius when
    /// both are known.
    #[arg(long, default_value = "auto", value_name = "auto|free|nominal")]
    pub radius: RadiusMode,
    /// Short for `--radius free`.
    #[arg(long, conflicts_with = "radius")]
    pub free_radius: bool,
    /// four-point: the standard deviation of one alignment's tip position per axis, in mm,
    /// when known (from the operator's repeatability): enables a χ² consistency test.
    #[arg(long, value_name = "SIGMA")]
    pub point_sigma_mm: Option<f64>,
    /// Also print each stylus's TCP in a controller's syntax and units, with the 95 %
    /// region's half-width (with `--json`: `styli[].controller_tcp`).
    #[arg(long, value_name = "CONTROLLER", value_parser = ControllerFormat::value_parser())]
    pub tcp_format: Option<ControllerFormat>,
    /// The controller whose export the log is: reads its own column names, units and
    /// orientation convention (README: "Which columns does my controller write?").
    #[arg(long, value_parser = Controller::value_parser())]
    pub controller: Option<Controller>,
    /// Read the touch-log column NAME from the file's column SOURCE (repeatable), e.g.
    /// `--column x_mm=PosX`.
    #[arg(long = "column", value_name = "NAME=SOURCE")]
    pub columns: Vec<String>,
    /// Columns of the file to skip (a controller's timestamp, say).
    #[arg(long, value_name = "a,b", value_delimiter = ',')]
    pub ignore_columns: Vec<String>,
    /// Leave out the touches on these lines of the file (an outlier a warning names):
    /// `--exclude 17,23`; the report lists them.
    #[arg(long, value_name = "LINE,...", value_delimiter = ',')]
    pub exclude: Vec<u64>,
    /// Refit without the outliers the test locates: iteratively trimmed, worst first, at
    /// most a tenth of the touches; the report lists the removed lines. A clean log's
    /// result is unchanged.
    #[arg(long)]
    pub robust: bool,
    /// How to read the orientation columns: `auto` (the convention detection's reading
    /// when another convention or position unit fits significantly better; a warning says
    /// so), a format (abc, rpy, wpr, quaternion, abb-quaternion, euler-xyz, euler-zyz,
    /// rotvec, rotvec-deg: the file's orientation columns, in the file's order, are read
    /// as its columns) or column names in the file's order (`qx,qy,qz,qw`).
    #[arg(long, value_name = "auto|FORMAT|COLUMNS")]
    pub orientation: Option<String>,
    /// Recompute every flange pose from the log's joints (`j1_deg..j6_deg`) with this
    /// robot model (a URDF, e.g. `identify --out-urdf`, or a shipped robot's name): the
    /// TCPs then belong with that model. The file's orientation columns are not used.
    #[arg(long, value_name = "URDF", conflicts_with = "orientation")]
    pub robot: Option<PathBuf>,
    /// Compare every stylus's calibrated TCP with its nominal ball centre in this tool
    /// file (a path, or a shipped tool's name): warns for a stylus whose TCP is nearer
    /// another stylus's nominal than its own (swapped or mislabelled), and for one beyond
    /// its `tolerance_mm` (that check is skipped for a stylus without the key).
    #[arg(long, value_name = "TOOL.toml")]
    pub tool: Option<PathBuf>,
}

/// The tool file `--tool` names: a shipped tool's bare name, else a path.
///
/// # Errors
/// [`Error::Usage`] for an unknown bare name; the tool file's errors.
pub fn load_tool(spec: &std::path::Path) -> Result<crate::tool::Tool> {
    let text = spec.to_string_lossy();
    if crate::shipped::is_bare_name(&text) && !spec.exists() {
        let shipped = crate::shipped::find(crate::shipped::TOOLS, &text).ok_or_else(|| {
            Error::Usage {
                flag: "--tool".into(),
                message: format!(
                    "`{text}` is not a shipped tool (shipped: {}); for a file of your own give a path",
                    crate::shipped::names(crate::shipped::TOOLS)
                ),
            }
        })?;
        return crate::tool::Tool::from_toml_str(
            shipped.text,
            std::path::Path::new(shipped.source),
        );
    }
    crate::tool::Tool::load(spec)
}

impl CalibrateArgs {
    /// The output format asked for (`--json` is `--format json`).
    pub fn output_format(&self) -> OutputFormat {
        if self.json {
            OutputFormat::by_name("json").expect("the json format is registered")
        } else {
            self.format
        }
    }

    /// The radius mode asked for (`--free-radius` is `--radius free`).
    pub fn radius_mode(&self) -> RadiusMode {
        if self.free_radius {
            RadiusMode::Free
        } else {
            self.radius
        }
    }

    /// Whether the output is JSON (errors are then printed as JSON too).
    pub fn wants_json(&self) -> bool {
        self.output_format().name() == "json"
    }
}

/// Applies `--sphere-radius-mm` and `--ball-radius-mm` to a log (flags win over the
/// log's comment line).
///
/// # Errors
/// [`Error::Usage`] for a non-positive radius, a malformed list or an unknown stylus.
pub fn apply_radius_flags(
    log: &mut TouchLog,
    sphere_radius_mm: Option<f64>,
    ball_radius_mm: Option<&str>,
) -> Result<()> {
    let usage = |flag: &str, message: String| Error::Usage {
        flag: flag.into(),
        message,
    };
    if let Some(r) = sphere_radius_mm {
        if !r.is_finite() || r <= 0.0 {
            return Err(usage(
                "--sphere-radius-mm",
                format!("{r} must be a positive length"),
            ));
        }
        log.sphere_radius = Some(mm(r));
        // One radius for every station: it overrides the per-station comments too.
        for station in &mut log.stations {
            station.sphere_radius = None;
        }
    }
    let Some(text) = ball_radius_mm else {
        return Ok(());
    };
    let parse = |v: &str| -> Result<f64> {
        crate::touchlog::parse_positive_mm("--ball-radius-mm", v)
            .map_err(|m| usage("--ball-radius-mm", m))
    };
    if !text.contains('=') {
        let r = parse(text)?;
        for s in &mut log.styli {
            s.ball_radius = Some(mm(r));
        }
        return Ok(());
    }
    for item in text.split(',') {
        let (name, value) = item
            .split_once('=')
            .ok_or_else(|| usage("--ball-radius-mm", format!("`{item}` is not NAME=RADIUS")))?;
        let r = parse(value)?;
        let i = log.stylus_index(name.trim()).ok_or_else(|| {
            usage(
                "--ball-radius-mm",
                format!(
                    "the log has no stylus `{name}` (styli: {})",
                    log.styli
                        .iter()
                        .map(|s| s.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })?;
        log.styli[i].ball_radius = Some(mm(r));
    }
    Ok(())
}

/// `--point-sigma-mm`, when given, must be a positive length.
///
/// # Errors
/// [`Error::Usage`] naming the flag.
pub(crate) fn check_point_sigma(sigma: Option<f64>) -> Result<()> {
    match sigma {
        Some(s) if !(s.is_finite() && s > 0.0) => Err(Error::Usage {
            flag: "--point-sigma-mm".into(),
            message: format!("{s} must be a positive length"),
        }),
        _ => Ok(()),
    }
}

/// Applies `--exclude`: drops the touches on `lines` from the log; returns them ascending.
///
/// # Errors
/// [`Error::Usage`] naming the lines that are no touch of the log.
pub(crate) fn exclude_lines(log: &mut TouchLog, lines: &[u64]) -> Result<Vec<u64>> {
    if lines.is_empty() {
        return Ok(Vec::new());
    }
    *log = log.without_lines(lines).map_err(|unknown| {
        let list: Vec<String> = unknown.iter().map(u64::to_string).collect();
        Error::Usage {
            flag: "--exclude".into(),
            message: format!(
                "{} {} of {} holds no touch (comments, the header and blank lines hold none)",
                if unknown.len() == 1 { "line" } else { "lines" },
                list.join(", "),
                log.source.display()
            ),
        }
    })?;
    let mut lines = lines.to_vec();
    lines.sort_unstable();
    lines.dedup();
    Ok(lines)
}

/// `--orientation FORMAT|COLUMNS` as `(NAME, SOURCE)` pairs: the file's orientation
/// columns, in the file's order, read as the named columns.
///
/// # Errors
/// [`Error::Usage`] when the count differs from the file's orientation columns.
fn orientation_mapping(log: &TouchLog, spec: &str) -> Result<Vec<(String, String)>> {
    let names: Vec<String> = match OrientationFormat::by_name(spec) {
        Some(f) => f.columns().iter().map(|c| c.to_string()).collect(),
        None => spec.split(',').map(|c| c.trim().to_lowercase()).collect(),
    };
    let mut sources: Vec<(usize, String)> = log
        .source_columns
        .as_ref()
        .map(|s| s.orientation.clone())
        .unwrap_or_default();
    sources.sort_by_key(|c| c.0);
    if names.len() != sources.len() {
        return Err(Error::Usage {
            flag: "--orientation".into(),
            message: format!(
                "`{spec}` names {} columns, the file has {} orientation columns ({}); give auto, a format ({}) or {} column names in the file's order",
                names.len(),
                sources.len(),
                sources
                    .iter()
                    .map(|c| c.1.as_str())
                    .collect::<Vec<_>>()
                    .join(","),
                OrientationFormat::ALL
                    .map(OrientationFormat::name)
                    .join(", "),
                sources.len()
            ),
        });
    }
    Ok(names
        .into_iter()
        .zip(sources)
        .map(|(name, (_, source))| (name, source))
        .collect())
}

/// `columns` with `mapping` taking over the names and sources it mentions.
fn merged(columns: &[(String, String)], mapping: &[(String, String)]) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = columns
        .iter()
        .filter(|(n, s)| {
            !mapping
                .iter()
                .any(|(mn, ms)| mn.eq_ignore_ascii_case(n) || ms.eq_ignore_ascii_case(s))
        })
        .cloned()
        .collect();
    out.extend(mapping.iter().cloned());
    out
}

/// A failed calibration's error, with the suspected convention when the detection finds
/// one: appended to its message, and noted for the JSON error object.
fn with_suspicion(e: Error, log: &TouchLog, options: &CalibrationOptions) -> Box<Failure> {
    let Some(s) = options
        .detect_convention
        .then(|| suspect_convention(log, options))
        .flatten()
    else {
        return e.into();
    };
    let hint = format!(" ({})", s.message);
    let e = match e {
        Error::Table {
            file,
            line,
            column,
            message,
        } => Error::Table {
            file,
            line,
            column,
            message: message + &hint,
        },
        Error::Degenerate { at, message } => Error::Degenerate {
            at,
            message: message + &hint,
        },
        Error::NotConverged {
            what,
            at,
            iterations,
            message,
        } => Error::NotConverged {
            what,
            at,
            iterations,
            message: message + &hint,
        },
        e => e,
    };
    Box::new(Failure {
        error: e,
        notes: ErrorNotes {
            suspected_convention: Some((s.columns, s.message)),
        },
    })
}

/// Runs `calibrate` and returns what to print.
///
/// # Errors
/// Any error of reading the log or calibrating it.
pub fn calibrate(args: &CalibrateArgs) -> Result<String> {
    calibrate_noting(args).map_err(|f| f.error)
}

/// [`calibrate`], its error with what the JSON adds to it (a suspected convention).
///
/// # Errors
/// As [`calibrate`].
pub fn calibrate_noting(args: &CalibrateArgs) -> std::result::Result<String, Box<Failure>> {
    let mut out = Vec::new();
    calibrate_noting_to(args, &mut out)?;
    Ok(String::from_utf8(out).expect("the reports are UTF-8"))
}

/// [`calibrate_noting`], writing what to print to `out` as it is made (a `--json`
/// report of a million touches is never held whole). Nothing is written on an error;
/// an error of writing (a closed pipe) ends the output quietly.
///
/// # Errors
/// As [`calibrate`].
pub fn calibrate_noting_to(
    args: &CalibrateArgs,
    out: &mut dyn std::io::Write,
) -> std::result::Result<(), Box<Failure>> {
    let mut read = ReadOptions::from_flags(args.controller, &args.columns, &args.ignore_columns)?;
    let load = |read: &ReadOptions| -> Result<(TouchLog, Vec<u64>)> {
        let mut log = read_touch_log_with(&args.touches, read)?;
        let excluded = exclude_lines(&mut log, &args.exclude)?;
        apply_radius_flags(
            &mut log,
            args.sphere_radius_mm,
            args.ball_radius_mm.as_deref(),
        )?;
        Ok((log, excluded))
    };
    let tool = args.tool.as_deref().map(load_tool).transpose()?;
    let (mut log, mut excluded) = load(&read)?;
    let mut notes = Vec::new();
    let pose_model = match &args.robot {
        Some(robot) => Some(super::calibrate_robot::recompute_poses(
            &mut log, robot, &mut notes,
        )?),
        None => None,
    };
    let options = CalibrationOptions {
        method: args.method,
        sphere_fit: args.sphere_fit,
        radius: args.radius_mode(),
        ..CalibrationOptions::default()
    };
    check_point_sigma(args.point_sigma_mm)?;
    let options = CalibrationOptions {
        point_sigma: args.point_sigma_mm.map(mm),
        robust: args.robust,
        // Recomputed poses are no file's orientation numbers: no convention to detect.
        detect_convention: pose_model.is_none(),
        ..options
    };
    if let Some(spec) = args.orientation.as_deref() {
        let reading = if spec.trim().eq_ignore_ascii_case("auto") {
            suspect_convention(&log, &options).map(|s| (s.mapping, s.columns, s.message))
        } else {
            let mapping = orientation_mapping(&log, spec)?;
            let columns = mapping
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(",");
            Some((mapping, columns, "as asked".to_string()))
        };
        if let Some((mapping, columns, why)) = reading {
            read.columns = merged(&read.columns, &mapping);
            (log, excluded) = load(&read)?;
            let sources = mapping
                .iter()
                .map(|(n, s)| format!("{s} as {n}"))
                .collect::<Vec<_>>()
                .join(", ");
            notes.push(format!(
                "--orientation {spec}: the columns were read as {columns} ({sources}); {why}"
            ));
        }
    }
    let result = crate::touchlog::plausible::check_plausible(&log)
        .and_then(|()| run_calibration(&log, &options));
    let mut result = result.map_err(|e| with_suspicion(e, &log, &options))?;
    result.warnings.splice(0..0, notes);
    result.excluded_lines = excluded;
    if let Some(tool) = &tool {
        let warnings = crate::calibration::tool_check::tool_check_warnings(&result, tool);
        result.warnings.extend(warnings);
    }
    if let Some(model) = &pose_model {
        result
            .warnings
            .extend(super::calibrate_robot::group_rotation_note(&log, &result));
        let text = super::calibrate_robot::render(
            &log,
            &result,
            model,
            args.wants_json(),
            args.tcp_format,
        );
        let _ = out.write_all(text.as_bytes());
        return Ok(());
    }
    let format = args.output_format();
    let written = match args.tcp_format {
        None => format.get().write_to(&log, &result, out),
        Some(tcp) if args.wants_json() => write_calibration_json(&log, &result, Some(tcp), out),
        Some(tcp) => format
            .get()
            .write_to(&log, &result, out)
            .and_then(|()| out.write_all(controller_tcp_text(&result, tcp).as_bytes())),
    };
    // A closed pipe ends the output quietly (as `main` does for every command).
    let _ = written;
    Ok(())
}
