//! Scenarios: what to simulate, read from a TOML file.
//!
//! [`RawScenario`] is what the file says (serde, a default for every field, unknown keys
//! rejected); [`Scenario`] is the validated form in SI units with the robot, tool and
//! scene it names. Every error names the file, the key and, where it can be found, the
//! line.

pub mod raw;

pub use raw::RawScenario;

use crate::calibration::{Method, SphereFit};
use crate::error::{Error, Result};
use crate::math::{Mat3, Vec3, abc_to_matrix, deg, mm, rot_x, vec_mm};
use crate::probing::controller::{ControllerModel, RecordingMode};
use crate::probing::operator::OperatorModel;
use crate::probing::pretravel::PretravelModel;
use crate::probing::procedure::{Approach, Pole, Procedure};
use crate::probing::robot_noise::RobotNoise;
use crate::robot::{KinematicErrorModel, Robot};
use crate::tool::Tool;
use crate::world::{FormError, SceneConfig};
use std::path::{Path, PathBuf};

/// A validated scenario, SI units.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The file it came from.
    pub file: PathBuf,
    /// What the file said, with every default filled in.
    pub raw: RawScenario,
    /// Name (the file stem when the file gives none).
    pub name: String,
    /// Random seed.
    pub seed: u64,
    /// The URDF file.
    pub urdf: PathBuf,
    /// The tool file.
    pub tool_file: PathBuf,
    /// The nominal robot.
    pub robot: Robot,
    /// The kinematic error model of the true robot.
    pub kinematic_errors: KinematicErrorModel,
    /// The tool.
    pub tool: Tool,
    /// Indices (into `tool.styli`) of the styli to calibrate.
    pub styli: Vec<usize>,
    /// The scene.
    pub scene: SceneConfig,
    /// Whether pin alignments (the manual method) are simulated.
    pub pin_enabled: bool,
    /// Probe pretravel.
    pub pretravel: PretravelModel,
    /// Styli (indices into `tool.styli`) with their own pretravel.
    pub stylus_pretravel: Vec<(usize, PretravelModel)>,
    /// Controller.
    pub controller: ControllerModel,
    /// Robot noise.
    pub robot_noise: RobotNoise,
    /// The manual operator.
    pub operator: OperatorModel,
    /// Orientations and touch pattern.
    pub procedure: Procedure,
    /// The Monte Carlo study.
    pub study: StudySpec,
}

/// How many trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trials {
    /// Exactly this many.
    Fixed(u64),
    /// JCGM 101 §7.9 adaptive: stop when the watched figures are stable to `digits`
    /// significant digits.
    Adaptive {
        /// Significant digits.
        digits: u32,
    },
}

/// One method of a study: a `calibrate` method with its sphere fit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MethodSpec {
    /// The name as written (`virtual-reference:geometric`); the key in the results.
    pub name: String,
    /// The method.
    pub method: Method,
    /// The sphere fit of a two-step method.
    pub sphere_fit: SphereFit,
    /// `joint:free-radius`: estimate the effective radius even when it is known.
    pub estimate_radius: bool,
}

/// A validated gate.
#[derive(Debug, Clone, PartialEq)]
pub struct GateSpec {
    /// The figure (`true_error_mm.p95`, `ratio:repeatability_mm.mean`, …).
    pub metric: String,
    /// The method's name.
    pub method: String,
    /// The stylus.
    pub stylus: String,
    /// The denominator method of a ratio.
    pub over: Option<String>,
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
}

/// The validated study settings.
#[derive(Debug, Clone, PartialEq)]
pub struct StudySpec {
    /// Trials.
    pub trials: Trials,
    /// The figure the adaptive procedure watches.
    pub adaptive_metric: String,
    /// Calibrations per trial on the same robot, M.
    pub repeats: usize,
    /// Methods to compare.
    pub methods: Vec<MethodSpec>,
    /// Verification measurements per stylus, K.
    pub verification_measurements: usize,
    /// Orientations of the verification measurements.
    pub verification_orientations: Vec<Mat3>,
    /// Styli (indices into the tool's styli) measured at their own orientations.
    pub stylus_verification_orientations: Vec<(usize, Vec<Mat3>)>,
    /// The pattern pole of the verification measurements.
    pub verification_pole: Pole,
    /// The sphere centre of the verification station, when it is not the calibration
    /// sphere (metres).
    pub verification_station: Option<Vec3>,
    /// Gates.
    pub gates: Vec<GateSpec>,
    /// Write `trials.csv`.
    pub trials_csv: bool,
    /// Write plots.
    pub plots: bool,
}

/// The figures a gate or the adaptive procedure may name.
pub const METRICS: [&str; 14] = [
    "true_error_mm",
    "error_x_mm",
    "error_y_mm",
    "error_z_mm",
    "repeatability_mm",
    "verification_center_error_mm",
    "verification_vs_calibration_mm",
    "verification_spread_mm",
    "verification_offset_x_mm",
    "verification_offset_y_mm",
    "verification_offset_z_mm",
    "stylus_difference_x_mm",
    "stylus_difference_y_mm",
    "stylus_difference_z_mm",
];
/// The statistics of a figure.
pub const STATISTICS: [&str; 5] = ["mean", "std", "p50", "p95", "max"];

fn valid_metric(metric: &str) -> bool {
    let metric = metric.strip_prefix("ratio:").unwrap_or(metric);
    if metric == "coverage_95" || metric == "failures" {
        return true;
    }
    match metric.split_once('.') {
        Some((m, s)) => METRICS.contains(&m) && STATISTICS.contains(&s),
        None => false,
    }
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

/// Resolves a data file named in a scenario: relative to the scenario's directory, else
/// relative to the tcpcal source tree (for the shipped robots and tools).
fn resolve(scenario_file: &Path, name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.exists().then(|| p.to_path_buf());
    }
    let dir = scenario_file.parent().unwrap_or(Path::new("."));
    [dir.join(p), Path::new(env!("CARGO_MANIFEST_DIR")).join(p)]
        .into_iter()
        .find(|c| c.exists())
}

impl Scenario {
    /// Reads and validates a scenario file.
    ///
    /// # Errors
    /// [`Error::Io`] when it cannot be read; [`Error::Config`] naming the key (and line)
    /// of the first problem; the robot's and tool's own errors.
    pub fn load(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            action: "cannot read scenario",
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses and validates scenario text; `path` names it in messages and anchors its
    /// relative paths.
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Scenario> {
        let raw: RawScenario = toml::from_str(text).map_err(|e| Error::Config {
            file: path.to_path_buf(),
            key: None,
            message: e.to_string().trim_end().to_string(),
        })?;
        Self::from_raw(raw, text, path)
    }

    /// Validates a raw scenario. `text` (the file's text, may be empty) is used to find
    /// the line of a bad key.
    ///
    /// # Errors
    /// As [`Scenario::load`].
    pub fn from_raw(mut raw: RawScenario, text: &str, path: &Path) -> Result<Scenario> {
        let bad = |key: &str, message: String| {
            let line = line_of_key(text, key)
                .map(|l| format!("line {l}: "))
                .unwrap_or_default();
            Error::Config {
                file: path.to_path_buf(),
                key: Some(key.to_string()),
                message: format!("{line}{message}"),
            }
        };
        if raw.name.is_empty() {
            raw.name = path
                .file_stem()
                .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
        }
        let urdf = resolve(path, &raw.robot.urdf).ok_or_else(|| {
            bad(
                "robot.urdf",
                format!(
                    "file `{}` not found (relative to the scenario or the tcpcal tree)",
                    raw.robot.urdf
                ),
            )
        })?;
        let tool_file = resolve(path, &raw.tool.file).ok_or_else(|| {
            bad(
                "tool.file",
                format!(
                    "file `{}` not found (relative to the scenario or the tcpcal tree)",
                    raw.tool.file
                ),
            )
        })?;
        let robot = Robot::load(&urdf)?;
        raw.robot
            .kinematic_errors
            .validate()
            .map_err(|(k, m)| bad(&format!("robot.kinematic_errors.{k}"), m))?;
        let tool = Tool::load(&tool_file)?;
        let mut styli = Vec::new();
        if raw.tool.styli.is_empty() {
            return Err(bad(
                "tool.styli",
                "name at least one stylus to calibrate".into(),
            ));
        }
        // A stylus named under `key` must be one of the tool's.
        let tool_stylus = |key: &str, name: &str| -> Result<usize> {
            tool.stylus(name).map(|(k, _)| k).ok_or_else(|| {
                bad(
                    key,
                    format!(
                        "the tool has no stylus `{name}` (it has {})",
                        tool.styli
                            .iter()
                            .map(|s| s.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })
        };
        for name in &raw.tool.styli {
            styli.push(tool_stylus("tool.styli", name)?);
        }

        let finite = |key: &str, v: f64| -> Result<f64> {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(key, format!("{v} is not a finite number")))
            }
        };
        let positive = |key: &str, v: f64| -> Result<f64> {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(key, format!("{v} must be positive")))
            }
        };
        let non_negative = |key: &str, v: f64| -> Result<f64> {
            if v.is_finite() && v >= 0.0 {
                Ok(v)
            } else {
                Err(bad(key, format!("{v} must be zero or positive")))
            }
        };
        let vec3 = |key: &str, v: [f64; 3]| -> Result<Vec3> {
            for x in v {
                finite(key, x)?;
            }
            Ok(vec_mm(v[0], v[1], v[2]))
        };

        let s = &raw.sphere;
        let mut scene = SceneConfig::paper();
        scene.sphere_center = vec3("sphere.center_mm", s.center_mm)?;
        scene.sphere_radius = mm(positive("sphere.radius_mm", s.radius_mm)?);
        scene.stem_radius = mm(positive("sphere.stem_radius_mm", s.stem_radius_mm)?);
        if finite("sphere.form_error_um", s.form_error_um)? != 0.0 {
            scene.sphere_form_error = Some(FormError {
                amplitude_m: s.form_error_um * 1e-6,
                lobes: s.form_error_lobes,
            });
        }
        scene.pin_tip = vec3("pin.tip_mm", raw.pin.tip_mm)?;
        scene.validate().map_err(|m| bad("sphere", m))?;

        let p = &raw.probe;
        let pretravel = PretravelModel {
            lateral_mean: finite("probe.pretravel_lateral_um", p.pretravel_lateral_um)? * 1e-6,
            lobe_amplitude: finite("probe.lobe_amplitude_um", p.lobe_amplitude_um)? * 1e-6,
            lobe_phase: deg(finite("probe.lobe_phase_deg", p.lobe_phase_deg)?),
            axial: finite("probe.pretravel_axial_um", p.pretravel_axial_um)? * 1e-6,
            repeatability_sigma: non_negative(
                "probe.repeatability_2sigma_um",
                p.repeatability_2sigma_um,
            )? * 0.5e-6,
        };
        let mut stylus_pretravel = Vec::new();
        for (name, o) in &p.stylus {
            let k = tool_stylus(&format!("probe.stylus.{name}"), name)?;
            let key = |field: &str| format!("probe.stylus.{name}.{field}");
            let value = |field: &str, v: Option<f64>| -> Result<Option<f64>> {
                v.map(|v| finite(&key(field), v)).transpose()
            };
            let mut m = pretravel;
            if let Some(v) = value("pretravel_lateral_um", o.pretravel_lateral_um)? {
                m.lateral_mean = v * 1e-6;
            }
            if let Some(v) = value("lobe_amplitude_um", o.lobe_amplitude_um)? {
                m.lobe_amplitude = v * 1e-6;
            }
            if let Some(v) = value("lobe_phase_deg", o.lobe_phase_deg)? {
                m.lobe_phase = deg(v);
            }
            if let Some(v) = value("pretravel_axial_um", o.pretravel_axial_um)? {
                m.axial = v * 1e-6;
            }
            if let Some(v) = o.repeatability_2sigma_um {
                m.repeatability_sigma = non_negative(&key("repeatability_2sigma_um"), v)? * 0.5e-6;
            }
            stylus_pretravel.push((k, m));
        }

        let c = &raw.controller;
        let recording = match c.recording.as_str() {
            "latched" => RecordingMode::Latched,
            "after_stop" => RecordingMode::AfterStop,
            other => {
                return Err(bad(
                    "controller.recording",
                    format!("`{other}` is not `latched` or `after_stop`"),
                ));
            }
        };
        let controller = ControllerModel {
            approach_speed: mm(positive(
                "controller.approach_speed_mm_s",
                c.approach_speed_mm_s,
            )?),
            cycle: non_negative("controller.cycle_ms", c.cycle_ms)? * 1e-3,
            latency: non_negative("controller.latency_ms", c.latency_ms)? * 1e-3,
            recording,
            deceleration: mm(positive(
                "controller.deceleration_mm_s2",
                c.deceleration_mm_s2,
            )?),
        };

        let n = &raw.robot_noise;
        let robot_noise = RobotNoise {
            flange_sigma: mm(non_negative(
                "robot_noise.repeatability_rp_mm",
                n.repeatability_rp_mm,
            )?) / RobotNoise::RP_PER_SIGMA,
            joint_sigma: deg(non_negative(
                "robot_noise.joint_encoder_sigma_deg",
                n.joint_encoder_sigma_deg,
            )?),
        };

        let o = &raw.operator;
        let view = Vec3::new(
            o.view_direction[0],
            o.view_direction[1],
            o.view_direction[2],
        );
        if !view.iter().all(|v| v.is_finite()) || view.norm() < 1e-9 {
            return Err(bad(
                "operator.view_direction",
                "must be a non-zero direction".into(),
            ));
        }
        let operator = OperatorModel {
            lateral_sigma: mm(non_negative(
                "operator.lateral_sigma_mm",
                o.lateral_sigma_mm,
            )?),
            depth_sigma: mm(non_negative("operator.depth_sigma_mm", o.depth_sigma_mm)?),
            jog_increment: mm(non_negative(
                "operator.jog_increment_mm",
                o.jog_increment_mm,
            )?),
            pin_wobble_sigma: mm(non_negative(
                "operator.pin_wobble_sigma_mm",
                o.pin_wobble_sigma_mm,
            )?),
            view_direction: view.normalize(),
        };

        let pr = &raw.procedure;
        if pr.touches_per_group < 4 {
            return Err(bad(
                "procedure.touches_per_group",
                format!(
                    "{} touches cannot determine a sphere; use at least 4 (5 or more to estimate the noise)",
                    pr.touches_per_group
                ),
            ));
        }
        let approach = match pr.approach.as_str() {
            "radial" => Approach::Radial,
            "axial" => Approach::Axial,
            other => {
                return Err(bad(
                    "procedure.approach",
                    format!("`{other}` is not `radial` or `axial`"),
                ));
            }
        };
        let pole_of = |key: &str, value: &str| match value {
            "stylus_axis" => Ok(Pole::StylusAxis),
            "sphere_top" => Ok(Pole::SphereTop),
            other => Err(bad(
                key,
                format!("`{other}` is not `stylus_axis` or `sphere_top`"),
            )),
        };
        let pole = pole_of("procedure.pole", &pr.pole)?;
        let orientations: Vec<Mat3> = if pr.random_orientations > 0 {
            let cone = deg(positive("procedure.random_cone_deg", pr.random_cone_deg)?);
            crate::probing::procedure::random_orientations(pr.random_orientations, cone, raw.seed)
                .into_iter()
                .map(|r| r * rot_x(std::f64::consts::PI))
                .collect()
        } else {
            if pr.orientations_abc_deg.len() < 2 {
                return Err(bad(
                    "procedure.orientations_abc_deg",
                    "give at least 2 orientations (4 or more for a useful calibration)".into(),
                ));
            }
            pr.orientations_abc_deg
                .iter()
                .map(|a| {
                    for v in a {
                        finite("procedure.orientations_abc_deg", *v)?;
                    }
                    Ok(abc_to_matrix(deg(a[0]), deg(a[1]), deg(a[2])))
                })
                .collect::<Result<_>>()?
        };
        let procedure = Procedure {
            orientations,
            touches_per_group: pr.touches_per_group,
            ring_polar: deg(positive("procedure.ring_polar_deg", pr.ring_polar_deg)?),
            approach,
            pole,
            standoff: mm(positive("procedure.standoff_mm", pr.standoff_mm)?),
            retract: mm(positive("procedure.retract_mm", pr.retract_mm)?),
            ik_seed: raw.robot.ik_seed_deg.map(deg).into(),
        };
        let mut study = validate_study(&raw, &bad)?;
        study.verification_pole = match &raw.verification.pole {
            Some(p) => pole_of("verification.pole", p)?,
            None => pole,
        };
        for (name, o) in &raw.verification.stylus {
            let k = tool_stylus(&format!("verification.stylus.{name}"), name)?;
            if o.orientations_abc_deg.is_empty() {
                return Err(bad(
                    &format!("verification.stylus.{name}.orientations_abc_deg"),
                    "give at least one orientation".into(),
                ));
            }
            let orientations = o
                .orientations_abc_deg
                .iter()
                .map(|a| abc_to_matrix(deg(a[0]), deg(a[1]), deg(a[2])))
                .collect();
            study
                .stylus_verification_orientations
                .push((k, orientations));
        }
        Ok(Scenario {
            study,
            file: path.to_path_buf(),
            name: raw.name.clone(),
            seed: raw.seed,
            urdf,
            tool_file,
            robot,
            kinematic_errors: raw.robot.kinematic_errors,
            tool,
            styli,
            scene,
            pin_enabled: raw.pin.enabled,
            pretravel,
            stylus_pretravel,
            controller,
            robot_noise,
            operator,
            procedure,
            raw,
        })
    }

    /// The fully resolved scenario as TOML (every default written out).
    pub fn resolved_toml(&self) -> String {
        toml::to_string(&self.raw).unwrap_or_else(|e| format!("# cannot print: {e}\n"))
    }
}

fn validate_study(raw: &RawScenario, bad: &dyn Fn(&str, String) -> Error) -> Result<StudySpec> {
    let st = &raw.study;
    let trials = match &st.trials {
        raw::RawTrials::Count(0) => return Err(bad("study.trials", "must be at least 1".into())),
        raw::RawTrials::Count(n) => Trials::Fixed(*n),
        raw::RawTrials::Mode(m) if m == "adaptive" => {
            if !(1..=6).contains(&st.adaptive_digits) {
                return Err(bad(
                    "study.adaptive_digits",
                    format!("{} must be 1 to 6", st.adaptive_digits),
                ));
            }
            Trials::Adaptive {
                digits: st.adaptive_digits,
            }
        }
        raw::RawTrials::Mode(m) => {
            return Err(bad(
                "study.trials",
                format!("`{m}` is neither a number nor \"adaptive\""),
            ));
        }
    };
    if st.repeats == 0 {
        return Err(bad("study.repeats", "must be at least 1".into()));
    }
    if st.methods.is_empty() {
        return Err(bad("study.methods", "name at least one method".into()));
    }
    let mut methods = Vec::new();
    for name in &st.methods {
        let (m, f) = name.split_once(':').unwrap_or((name.as_str(), "algebraic"));
        let method: Method = m.parse().map_err(|e: String| bad("study.methods", e))?;
        let estimate_radius = method.name() == "joint" && f == "free-radius";
        let sphere_fit: SphereFit = if estimate_radius {
            SphereFit::Algebraic
        } else {
            f.parse().map_err(|e: String| {
                bad("study.methods", format!("{e} (or `joint:free-radius`)"))
            })?
        };
        if methods.iter().any(|x: &MethodSpec| x.name == *name) {
            return Err(bad("study.methods", format!("`{name}` is listed twice")));
        }
        methods.push(MethodSpec {
            name: name.clone(),
            method,
            sphere_fit,
            estimate_radius,
        });
    }
    if !METRICS.contains(&st.adaptive_metric.as_str()) {
        return Err(bad(
            "study.adaptive_metric",
            format!(
                "`{}` is not one of {}",
                st.adaptive_metric,
                METRICS.join(", ")
            ),
        ));
    }
    let v = &raw.verification;
    let verification_orientations = v
        .orientations_abc_deg
        .iter()
        .map(|a| abc_to_matrix(deg(a[0]), deg(a[1]), deg(a[2])))
        .collect::<Vec<_>>();
    if v.measurements > 0 && verification_orientations.is_empty() {
        return Err(bad(
            "verification.orientations_abc_deg",
            "give at least one orientation".into(),
        ));
    }
    let mut gates = Vec::new();
    for (i, g) in raw.gates.iter().enumerate() {
        let key = |k: &str| format!("gates[{i}].{k}");
        if !valid_metric(&g.metric) {
            return Err(bad(
                &key("metric"),
                format!(
                    "`{}` is not a figure: use METRIC.STAT with METRIC one of {} and STAT one of {}, or coverage_95, failures (optionally prefixed `ratio:`)",
                    g.metric,
                    METRICS.join(", "),
                    STATISTICS.join(", ")
                ),
            ));
        }
        for m in std::iter::once(&g.method).chain(g.over.iter()) {
            if !methods.iter().any(|x| x.name == *m) {
                return Err(bad(
                    &key("method"),
                    format!("`{m}` is not among study.methods"),
                ));
            }
        }
        if g.metric.starts_with("ratio:") != g.over.is_some() {
            return Err(bad(
                &key("over"),
                "a `ratio:` metric needs `over` (and only a ratio takes it)".into(),
            ));
        }
        if !raw.tool.styli.contains(&g.stylus) {
            return Err(bad(
                &key("stylus"),
                format!("`{}` is not among tool.styli", g.stylus),
            ));
        }
        if g.min.is_none() && g.max.is_none() {
            return Err(bad(&key("max"), "give `min`, `max` or both".into()));
        }
        gates.push(GateSpec {
            metric: g.metric.clone(),
            method: g.method.clone(),
            stylus: g.stylus.clone(),
            over: g.over.clone(),
            min: g.min,
            max: g.max,
        });
    }
    if let Some(sw) = &raw.sweep {
        for m in &sw.metrics {
            if !valid_metric(m) || m.starts_with("ratio:") {
                return Err(bad(
                    "sweep.metrics",
                    format!("`{m}` is not a figure (METRIC.STAT, coverage_95 or failures)"),
                ));
            }
        }
    }
    Ok(StudySpec {
        trials,
        adaptive_metric: st.adaptive_metric.clone(),
        repeats: st.repeats,
        methods,
        verification_measurements: v.measurements,
        verification_station: match v.station_center_mm {
            Some(c) if c.iter().all(|x| x.is_finite()) => Some(vec_mm(c[0], c[1], c[2])),
            Some(_) => {
                return Err(bad(
                    "verification.station_center_mm",
                    "must be three finite numbers".into(),
                ));
            }
            None => None,
        },
        verification_orientations,
        stylus_verification_orientations: Vec::new(),
        verification_pole: Pole::StylusAxis,
        gates,
        trials_csv: raw.outputs.trials_csv,
        plots: raw.outputs.plots,
    })
}
