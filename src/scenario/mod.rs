//! Scenarios: what to simulate, read from a TOML file.
//!
//! [`RawScenario`] is what the file says (serde, a default for every field, unknown keys
//! rejected); [`Scenario`] is the validated form in SI units with the robot, tool and
//! scene it names. Every error names the file, the key and, where it can be found, the
//! line. [`Scenario::from_raw`] validates one part of the file at a time, each in a
//! submodule of its own, in the order of the file's tables.

mod adaptive_probing;
mod compliance;
mod context;
mod controller;
mod gates;
mod identification;
mod noise;
mod operator;
mod pretravel;
mod procedure;
pub mod raw;
mod robot;
mod scene;
mod study;
pub mod sweep;
mod verification;

pub use identification::{IdentificationPlan, orientations as identification_orientations};
pub use raw::RawScenario;
pub use robot::DataFile;
pub use study::parse_method_spec;
pub use sweep::{SweepPoint, SweepSpec};

use crate::calibration::{CalibrationOptions, Method};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3};
use crate::probing::controller::ControllerModel;
use crate::probing::lost_motion::LostMotion;
use crate::probing::operator::OperatorModel;
use crate::probing::pretravel::PretravelModel;
use crate::probing::procedure::{Pole, Procedure};
use crate::probing::robot_noise::RobotNoise;
use crate::probing::touch::ProbingModels;
use crate::robot::{KinematicErrorModel, Robot};
use crate::study::metric::{GateMetric, Metric};
use crate::tool::Tool;
use crate::world::{SceneConfig, World};
use context::Ctx;
use std::path::{Path, PathBuf};

/// A validated scenario, SI units.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub file: PathBuf,
    /// What the file said, with every default filled in.
    pub raw: RawScenario,
    /// Name: results go to `results/<name>/` (the file stem when the file gives none).
    pub name: String,
    /// Random seed of the run; trial `i` draws from the stream of `(seed, i)`.
    pub seed: u64,
    /// The URDF file, resolved: a shipped robot, or a file (relative to the scenario's
    /// folder).
    pub urdf: DataFile,
    /// The tool file, resolved like the URDF.
    pub tool_file: DataFile,
    /// The nominal robot: what the controller believes (its kinematics compute the
    /// recorded poses), with the true arm's joint compliance (`[robot_compliance]`,
    /// default none) that every trial's true robot keeps.
    pub robot: Robot,
    /// The kinematic error model each trial's true robot is drawn from.
    pub kinematic_errors: KinematicErrorModel,
    /// The probe: body, stems and balls of every stylus.
    pub tool: Tool,
    /// Indices (into `tool.styli`) of the styli to calibrate.
    pub styli: Vec<usize>,
    /// The cell: sphere, its stem and the pin.
    pub scene: SceneConfig,
    /// Whether pin alignments (the manual method) are simulated.
    pub pin_enabled: bool,
    /// Probe pretravel and repeatability of every stylus without its own.
    pub pretravel: PretravelModel,
    /// Styli (indices into `tool.styli`) with their own pretravel.
    pub stylus_pretravel: Vec<(usize, PretravelModel)>,
    /// Controller timing and which pose it records.
    pub controller: ControllerModel,
    /// Pose repeatability of the true flange and encoder noise of the recorded joints.
    pub robot_noise: RobotNoise,
    /// The joints' gear backlash: direction-dependent lost motion of the true flange.
    pub lost_motion: LostMotion,
    /// The operator who aligns the styli on the pin (the four-point method).
    pub operator: OperatorModel,
    /// The calibration's flange orientations and touch pattern.
    pub procedure: Procedure,
    /// The Monte Carlo study: trials, methods, verification, gates, outputs.
    pub study: StudySpec,
    /// The sweep, every point validated (default: none).
    pub sweep: Option<SweepSpec>,
    /// The pose plan of a kinematic identification study (`[identification]`; default:
    /// none, a TCP study).
    pub identification: Option<IdentificationPlan>,
}

/// The result name of the identified model (and its TCP) in an identification study.
pub const IDENTIFIED: &str = "identified";
/// The result name of the identification's TCP with the nominal kinematics (what belongs
/// in the controller's own tool table) in an identification study.
pub const NOMINAL_MODEL: &str = "nominal-model";

/// What the command line replaces in a scenario (`tcpcal run --seed --trials`), applied
/// when the scenario is loaded so that everything drawn from the seed (the trials and the
/// random orientations) and the written `scenario.used.toml` agree with the run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Overrides {
    /// Replaces `seed` (default: the file's).
    pub seed: Option<u64>,
    /// Replaces `study.trials` by a fixed count (default: the file's).
    pub trials: Option<u64>,
}

impl Overrides {
    /// `raw` with the overrides applied.
    fn apply(self, mut raw: RawScenario) -> RawScenario {
        if let Some(seed) = self.seed {
            raw.seed = seed;
        }
        if let Some(trials) = self.trials {
            raw.study.trials = raw::RawTrials::Count(trials);
        }
        raw
    }
}

/// How many trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trials {
    /// Exactly this many.
    Fixed(u64),
    /// JCGM 101 §7.9 adaptive: stop when the watched figures are stable to `digits`
    /// significant digits.
    Adaptive {
        /// Significant digits wanted, 1 to 6.
        digits: u32,
    },
}

/// One method of a study: a `calibrate` method with its options.
#[derive(Debug, Clone)]
pub struct MethodSpec {
    /// The name as written (`virtual-reference:geometric`); the key in the results.
    pub name: String,
    /// The `calibrate` method and options the name stands for
    /// ([`CalibrationOptions::from_spec`]).
    pub options: CalibrationOptions,
}

impl PartialEq for MethodSpec {
    /// By name: the name determines the options.
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl MethodSpec {
    /// The method.
    pub fn method(&self) -> Method {
        self.options.method
    }
}

/// A validated `[[gates]]` entry: a bound on one figure of one method and stylus.
#[derive(Debug, Clone, PartialEq)]
pub struct GateSpec {
    /// The figure (`true_error_mm.p95`), or its ratio between two methods
    /// (`ratio:repeatability_mm.mean`).
    pub metric: GateMetric,
    /// The method's name.
    pub method: String,
    /// The stylus, one of `tool.styli`.
    pub stylus: String,
    /// The denominator method of a ratio (given exactly when `metric.ratio`).
    pub over: Option<String>,
    /// Lower bound, inclusive (at least one of `min`, `max` is given).
    pub min: Option<f64>,
    /// Upper bound, inclusive.
    pub max: Option<f64>,
    /// What the gate guards: a fitted figure (regression) or a prediction.
    pub kind: raw::GateKind,
}

/// The validated study settings.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySpec {
    /// How many trials: fixed, or adaptive (JCGM 101 §7.9).
    pub trials: Trials,
    /// The metric the adaptive procedure watches, for every method and stylus.
    pub adaptive_metric: Metric,
    /// Calibrations per trial on the same robot, M.
    pub repeats: usize,
    /// Methods to compare, in file order (the order of every result table); every
    /// method sees the same simulated touches in a trial.
    pub methods: Vec<MethodSpec>,
    /// Verification measurements per stylus, K.
    pub verification_measurements: usize,
    /// Orientations of the verification measurements (measurement k uses k mod len).
    pub verification_orientations: Vec<Mat3>,
    /// Styli (indices into the tool's styli) measured at their own orientations.
    pub stylus_verification_orientations: Vec<(usize, Vec<Mat3>)>,
    /// The pattern pole of the verification measurements.
    pub verification_pole: Pole,
    /// The sphere centre of the verification station, when it is not the calibration
    /// sphere (metres).
    pub verification_station: Option<Vec3>,
    /// Bounds on summary figures; a missed one makes `tcpcal run` exit 1.
    pub gates: Vec<GateSpec>,
    /// Write `trials.csv`, one row per calibration.
    pub trials_csv: bool,
    /// Write the SVG plots.
    pub plots: bool,
}

/// The 1-based line of `dotted` (`"probe.lobe_amplitude_um"`) in TOML text, when it is
/// written there.
pub fn line_of_key(text: &str, dotted: &str) -> Option<usize> {
    let (table, key) = match dotted.rsplit_once('.') {
        Some((t, k)) => (t, k),
        None => ("", dotted),
    };
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix('[') {
            current = h
                .trim_start_matches('[')
                .trim_end_matches(']')
                .trim()
                .to_string();
            // A key that names a table (`probe.stylus.NAME`) is at its header.
            if current == dotted {
                return Some(i + 1);
            }
            continue;
        }
        if current == table {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == key {
                    return Some(i + 1);
                }
            }
        }
    }
    None
}

/// The line (1-based) of a touch log's CSV header when `text` starts like one: its first
/// line that is neither blank nor a `#` comment has commas and neither `=` nor `[`. A
/// scenario never does, and checking first spares the TOML parser a large log.
fn touch_log_header_line(text: &str) -> Option<usize> {
    let (i, line) = text
        .lines()
        .take(1000)
        .enumerate()
        .find(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))?;
    (line.contains(',') && !line.contains('=') && !line.contains('[')).then_some(i + 1)
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// [`Error::Io`] when it cannot be read; [`Error::Config`] naming the key (and line)
    /// of the first problem; the robot's and tool's own errors.
    pub fn load(path: &Path) -> Result<Scenario> {
        Self::load_with(path, Overrides::default())
    }

    /// Reads and validates a scenario file with `overrides` applied to what it says.
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn load_with(path: &Path, overrides: Overrides) -> Result<Scenario> {
        let text = crate::io::read_to_string(path, "cannot read scenario")?;
        let raw = Self::parse(&text, path)?;
        Self::from_raw(overrides.apply(raw), &text, path)
    }

    /// Parses and validates scenario text; `path` names it in messages and anchors its
    /// relative paths.
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Scenario> {
        Self::from_raw(Self::parse(text, path)?, text, path)
    }

    /// What scenario text says; `path` names it in messages.
    fn parse(text: &str, path: &Path) -> Result<RawScenario> {
        if let Some(line) = touch_log_header_line(text) {
            return Err(Error::Config {
                file: path.to_path_buf(),
                key: None,
                message: format!(
                    "line {line} is a CSV header (comma-separated names, no `=`): this looks like a touch log, not a scenario (TOML); calibrate it with `tcpcal calibrate {}`",
                    path.display()
                ),
            });
        }
        toml::from_str(text).map_err(|e| Error::Config {
            file: path.to_path_buf(),
            key: e.span().and_then(|span| key_at(text, span.start)),
            message: e.to_string().trim_end().to_string(),
        })
    }

    /// The same scenario run with another seed: validated again, so that what it draws
    /// from the seed at load time (the random orientations) comes from `seed` too.
    ///
    /// # Errors
    /// As [`Scenario::load`] (the robot and tool files are read again).
    pub fn with_seed(&self, seed: u64) -> Result<Scenario> {
        if seed == self.seed {
            return Ok(self.clone());
        }
        let mut raw = self.raw.clone();
        raw.seed = seed;
        Self::from_raw(raw, "", &self.file)
    }

    /// Validates a raw scenario. `text` (the file's text, may be empty) is used to find
    /// the line of a bad key.
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn from_raw(mut raw: RawScenario, text: &str, path: &Path) -> Result<Scenario> {
        let ctx = Ctx { text, path };
        if raw.name.is_empty() {
            raw.name = path
                .file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
        }
        let (mut robot, tool) = robot::validate(&raw.robot, &raw.tool, &ctx)?;
        let scene = scene::validate(&raw.sphere, &raw.pin, &ctx)?;
        let pretravel = pretravel::validate(&raw.probe, &ctx)?;
        let stylus_pretravel = pretravel::validate_styli(&raw.probe, pretravel, &tool.tool, &ctx)?;
        let controller = controller::validate(&raw.controller, &ctx)?;
        let robot_noise = noise::validate(&raw.robot_noise, &ctx)?;
        let lost_motion = noise::validate_lost_motion(&raw.robot_noise, &ctx)?;
        if let Some(c) = &raw.robot_compliance {
            let urdf = robot.urdf.to_string();
            robot.robot.compliance = Some(compliance::validate(c, &robot.robot, &urdf, &ctx)?);
        }
        let operator = operator::validate(&raw.operator, &ctx)?;
        let mut procedure =
            procedure::validate(&raw.procedure, raw.seed, raw.robot.ik_seed_deg, &ctx)?;
        procedure.adaptive = adaptive_probing::validate(&raw, &ctx)?;
        let identification = raw
            .identification
            .as_ref()
            .map(|i| identification::validate(i, &procedure, raw.seed, &ctx))
            .transpose()?;
        let study = validate_study(
            &raw,
            procedure.pole,
            &tool.tool,
            identification.is_some(),
            &ctx,
        )?;
        let sweep = sweep::validate(&raw, &ctx)?;
        Ok(Scenario {
            identification,
            study,
            sweep,
            file: path.to_path_buf(),
            name: raw.name.clone(),
            seed: raw.seed,
            urdf: robot.urdf,
            tool_file: tool.file,
            robot: robot.robot,
            kinematic_errors: raw.robot.kinematic_errors,
            tool: tool.tool,
            styli: tool.styli,
            scene,
            pin_enabled: raw.pin.enabled,
            pretravel,
            stylus_pretravel,
            controller,
            robot_noise,
            lost_motion,
            operator,
            procedure,
            raw,
        })
    }

    /// The fully resolved scenario as TOML: every default written out, and the robot and
    /// tool named so that they resolve from any folder (a shipped name, or an absolute
    /// path). Run again, it gives the same results.
    pub fn resolved_toml(&self) -> String {
        self.resolved_toml_with_seed(self.seed)
    }

    /// [`Scenario::resolved_toml`] with `seed` as its seed (a run's, when the scenario was
    /// loaded without the override).
    pub fn resolved_toml_with_seed(&self, seed: u64) -> String {
        let mut raw = self.raw.clone();
        raw.seed = seed;
        raw.robot.urdf = self.urdf.scenario_value();
        raw.tool.file = self.tool_file.scenario_value();
        toml::to_string(&raw).unwrap_or_else(|e| format!("# cannot print: {e}\n"))
    }

    /// The true robot of one trial: the nominal robot with kinematic errors drawn from
    /// `rng` (the trial's stream).
    pub fn true_robot(&self, rng: &mut (impl rand::Rng + ?Sized)) -> Robot {
        let mut robot = self.robot.clone();
        robot.set_errors(self.kinematic_errors.draw(rng));
        robot
    }

    /// The offset of one trial's true sphere from `sphere.center_mm` (metres): a normal
    /// draw of σ = `sphere.placement_uncertainty_mm` per axis from `rng` (the trial's
    /// placement stream); three draws whatever σ, so that σ = 0 gives exactly zero.
    pub fn placement_offset(&self, rng: &mut (impl rand::Rng + ?Sized)) -> Vec3 {
        use rand_distr::{Distribution, StandardNormal};
        let sigma = crate::math::mm(self.raw.sphere.placement_uncertainty_mm);
        let z: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(rng));
        Vec3::new(z[0], z[1], z[2]) * sigma
    }

    /// The world of one trial: the cell with [`Scenario::true_robot`] drawn from `rng`.
    ///
    /// # Errors
    /// When the world cannot be built from the scenario.
    pub fn trial_world(&self, rng: &mut (impl rand::Rng + ?Sized)) -> Result<World> {
        World::new(self.true_robot(rng), self.tool.clone(), self.scene)
    }
}

/// The scenario's probing error models, as a study runs them: the recorded joints are
/// not solved without encoder noise (`record_joints: false`; set it to export a log),
/// and the contacts carry the kinematic error's model when the study repeats each
/// calibration (`repeated_contacts`).
impl From<&Scenario> for ProbingModels {
    fn from(s: &Scenario) -> Self {
        ProbingModels {
            pretravel: s.pretravel,
            stylus_pretravel: s.stylus_pretravel.clone(),
            controller: s.controller,
            noise: s.robot_noise,
            lost_motion: s.lost_motion,
            record_joints: false,
            repeated_contacts: s.study.repeats > 1,
        }
    }
}

/// `[study]`, `[verification]`, `[[gates]]` and `[outputs]`: the study settings.
/// `procedure_pole` is the verification's pole when the file gives none; in an
/// identification study (`identification`) the methods are the TCP-only baselines, each
/// a sphere method, and the gates may also name [`IDENTIFIED`] and [`NOMINAL_MODEL`].
fn validate_study(
    raw: &RawScenario,
    procedure_pole: Pole,
    tool: &Tool,
    identification: bool,
    ctx: &Ctx<'_>,
) -> Result<StudySpec> {
    let study = study::validate(&raw.study, ctx)?;
    if identification {
        if let Some(m) = study.methods.iter().find(|m| !m.method().uses_sphere()) {
            return Err(ctx.bad(
                "study.methods",
                format!(
                    "`{}` does not use the sphere; an identification study's baselines are                      sphere methods (e.g. `joint:free-radius`)",
                    m.name
                ),
            ));
        }
    }
    let verification = verification::validate(&raw.verification, procedure_pole, tool, ctx)?;
    let names = result_names(&study.methods, identification);
    let gates = gates::validate(&raw.gates, &names, &raw.tool.styli, ctx)?;
    Ok(StudySpec {
        trials: study.trials,
        adaptive_metric: study.adaptive_metric,
        repeats: study.repeats,
        methods: study.methods,
        verification_measurements: verification.measurements,
        verification_orientations: verification.orientations,
        stylus_verification_orientations: verification.stylus_orientations,
        verification_pole: verification.pole,
        verification_station: verification.station,
        gates,
        trials_csv: raw.outputs.trials_csv,
        plots: raw.outputs.plots,
    })
}

/// The names results are kept under: `methods` in order, after [`IDENTIFIED`] and
/// [`NOMINAL_MODEL`] in an identification study.
fn result_names(methods: &[MethodSpec], identification: bool) -> Vec<String> {
    let own = if identification {
        vec![IDENTIFIED.to_string(), NOMINAL_MODEL.to_string()]
    } else {
        Vec::new()
    };
    own.into_iter()
        .chain(methods.iter().map(|m| m.name.clone()))
        .collect()
}

impl Scenario {
    /// The names the study's results are kept under (`summary.json`'s methods, gates):
    /// the study's methods, after [`IDENTIFIED`] and [`NOMINAL_MODEL`] in an
    /// identification study.
    pub fn result_names(&self) -> Vec<String> {
        result_names(&self.study.methods, self.identification.is_some())
    }
}

/// The dotted key written on the line holding byte `offset` of TOML text
/// (`controller.recording`, `gates[1].metric`), when that line is `key = value`.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let mut table = String::new();
    let mut arrays: Vec<(String, usize)> = Vec::new();
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        let end = start + line.len();
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[") {
            let name = h.trim_end_matches(']').trim().to_string();
            let i = match arrays.iter_mut().find(|(n, _)| *n == name) {
                Some((_, count)) => {
                    *count += 1;
                    *count - 1
                }
                None => {
                    arrays.push((name.clone(), 1));
                    0
                }
            };
            table = format!("{name}[{i}]");
        } else if let Some(h) = t.strip_prefix('[') {
            table = h.trim_end_matches(']').trim().to_string();
        } else if (start..end).contains(&offset) {
            let (key, _) = t.split_once('=')?;
            let key = key.trim();
            return Some(if table.is_empty() {
                key.to_string()
            } else {
                format!("{table}.{key}")
            });
        }
        if (start..end).contains(&offset) {
            return None;
        }
        start = end;
    }
    None
}
