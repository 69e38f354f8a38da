//! What a scenario file says, as written: serde structs with a default for every field and
//! unknown keys rejected. Units are in every key name (mm, deg, um, ms, mm_s, mm_s2).
//! [`super::Scenario`] is the validated form in SI units.

use crate::probing::controller::RecordingMode;
use crate::probing::procedure::{Approach, Pole};
use crate::robot::KinematicErrorModel;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A scenario file as written: every table optional, every key with a default, unknown
/// keys rejected (`docs/scenario.md` lists them all).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawScenario {
    /// Name; results go to `results/<name>/` (default: the file's stem).
    pub name: String,
    /// What the scenario is for (default: empty).
    pub description: String,
    /// Random seed of the run (default: 1).
    pub seed: u64,
    /// `[robot]`: the URDF, the IK seed and the kinematic errors of the true robot.
    pub robot: RawRobot,
    /// `[tool]`: the probe's tool file and the styli to calibrate.
    pub tool: RawTool,
    /// `[sphere]`: centre, radius, form error and stem of the calibration sphere.
    pub sphere: RawSphere,
    /// The pin of the manual method.
    pub pin: RawPin,
    /// Probe pretravel and repeatability.
    pub probe: RawProbe,
    /// Controller timing and recording.
    pub controller: RawController,
    /// `[robot_noise]`: the robot's pose repeatability (ISO 9283 RP).
    pub robot_noise: RawRobotNoise,
    /// `[robot_compliance]`: the true arm's joint compliance under gravity (default: off,
    /// a rigid arm; left out when written).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robot_compliance: Option<RawRobotCompliance>,
    /// The manual operator (four-point method).
    pub operator: RawOperator,
    /// Orientations and touch pattern.
    pub procedure: RawProcedure,
    /// The Monte Carlo study: trials, repeats, methods.
    pub study: RawStudy,
    /// Verification measurements after calibrating (the paper's Tables 3 and 4).
    pub verification: RawVerification,
    /// `[[gates]]`: bounds on summary figures that make `run` exit 1 when missed
    /// (default: none).
    pub gates: Vec<RawGate>,
    /// `[outputs]`: whether to write `trials.csv` and the plots.
    pub outputs: RawOutputs,
    /// A sweep over one or two parameters (default: none).
    pub sweep: Option<RawSweep>,
    /// `[identification]`: a kinematic identification study's pose plan over several
    /// stations (default: none, a TCP study; left out when written).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub identification: Option<RawIdentification>,
    /// `[adaptive_probing]`: each group's touches planned one at a time from the touches
    /// so far (default: none, the fixed pattern; left out when written).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adaptive_probing: Option<RawAdaptiveProbing>,
}

impl Default for RawScenario {
    fn default() -> Self {
        RawScenario {
            name: String::new(),
            description: String::new(),
            seed: 1,
            robot: RawRobot::default(),
            tool: RawTool::default(),
            sphere: RawSphere::default(),
            pin: RawPin::default(),
            probe: RawProbe::default(),
            controller: RawController::default(),
            robot_noise: RawRobotNoise::default(),
            robot_compliance: None,
            operator: RawOperator::default(),
            procedure: RawProcedure::default(),
            study: RawStudy::default(),
            verification: RawVerification::default(),
            gates: Vec::new(),
            outputs: RawOutputs::default(),
            sweep: None,
            identification: None,
            adaptive_probing: None,
        }
    }
}

/// `[robot]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawRobot {
    /// The robot: a shipped one by its bare name (`ur10e`, `ur5e`, `kr6_r900_sixx`), or a
    /// URDF file, relative to the scenario file's folder (default: `ur10e`).
    pub urdf: String,
    /// Joint angles (deg) that seed the inverse kinematics of the first pose
    /// (default: [90, −90, 90, −90, −90, 0], an elbow-up pose over the +y side).
    pub ik_seed_deg: [f64; 6],
    /// Kinematic errors of the true robot (default: none).
    pub kinematic_errors: KinematicErrorModel,
}

impl Default for RawRobot {
    fn default() -> Self {
        RawRobot {
            urdf: "ur10e".into(),
            ik_seed_deg: [90.0, -90.0, 90.0, -90.0, -90.0, 0.0],
            kinematic_errors: KinematicErrorModel::default(),
        }
    }
}

/// `[tool]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawTool {
    /// The tool: a shipped one by its bare name (`paper_probe`), or a tool file, relative
    /// to the scenario file's folder (default: `paper_probe`).
    pub file: String,
    /// The styli to calibrate (default: `["main"]`).
    pub styli: Vec<String>,
}

impl Default for RawTool {
    fn default() -> Self {
        RawTool {
            file: "paper_probe".into(),
            styli: vec!["main".into()],
        }
    }
}

/// `[sphere]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawSphere {
    /// Centre in the base frame, mm (default: the paper's (245.1135, 907.839, 284.0553)).
    pub center_mm: [f64; 3],
    /// Radius, mm (default: 12.5; assumed, the paper gives none).
    pub radius_mm: f64,
    /// Peak form error, µm (default: 0).
    pub form_error_um: f64,
    /// Lobes of the form error around z (default: 3).
    pub form_error_lobes: u32,
    /// Stem radius, mm (default: 5).
    pub stem_radius_mm: f64,
}

impl Default for RawSphere {
    fn default() -> Self {
        RawSphere {
            center_mm: [245.1135, 907.839, 284.0553],
            radius_mm: 12.5,
            form_error_um: 0.0,
            form_error_lobes: 3,
            stem_radius_mm: 5.0,
        }
    }
}

/// `[pin]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawPin {
    /// The pin's tip in the base frame, mm (default: (450, 700, 250); assumed).
    pub tip_mm: [f64; 3],
    /// Whether the procedure also aligns every stylus on the pin in every orientation
    /// (the manual four-point method) (default: true).
    pub enabled: bool,
}

impl Default for RawPin {
    fn default() -> Self {
        RawPin {
            tip_mm: [450.0, 700.0, 250.0],
            enabled: true,
        }
    }
}

/// `[probe]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawProbe {
    /// Mean lateral pretravel, µm (default: 0).
    pub pretravel_lateral_um: f64,
    /// Amplitude of the three-lobed lateral pretravel variation, µm (default: 0).
    pub lobe_amplitude_um: f64,
    /// Azimuth of the first lobe maximum around the stylus axis, deg (default: 0).
    pub lobe_phase_deg: f64,
    /// Axial pretravel, µm (default: 0).
    pub pretravel_axial_um: f64,
    /// Unidirectional repeatability, 2σ, µm (default: 0).
    pub repeatability_2sigma_um: f64,
    /// Per-stylus values, `[probe.stylus.NAME]`: a stylus's own pretravel (a probe is
    /// qualified per stylus because pretravel depends on the stylus's length, stiffness
    /// and direction); keys left out take the `[probe]` value (default: none).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub stylus: BTreeMap<String, RawStylusProbe>,
}

/// `[probe.stylus.NAME]`: the `[probe]` keys for one stylus, each optional.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawStylusProbe {
    /// Mean lateral pretravel, µm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pretravel_lateral_um: Option<f64>,
    /// Amplitude of the three-lobed lateral pretravel variation, µm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lobe_amplitude_um: Option<f64>,
    /// Azimuth of the first lobe maximum around the stylus axis, deg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lobe_phase_deg: Option<f64>,
    /// Axial pretravel, µm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pretravel_axial_um: Option<f64>,
    /// Unidirectional repeatability, 2σ, µm.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub repeatability_2sigma_um: Option<f64>,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawController {
    /// Approach speed, mm/s (default: 10).
    pub approach_speed_mm_s: f64,
    /// Servo cycle, ms; 0 = a perfect position latch (default: 0).
    pub cycle_ms: f64,
    /// Input latency, ms (default: 0).
    pub latency_ms: f64,
    /// Which pose is recorded (default: `latched`).
    pub recording: RawRecording,
    /// Deceleration of the stop, mm/s² (default: 1000).
    pub deceleration_mm_s2: f64,
}

impl Default for RawController {
    fn default() -> Self {
        RawController {
            approach_speed_mm_s: 10.0,
            cycle_ms: 0.0,
            latency_ms: 0.0,
            recording: RawRecording::Latched,
            deceleration_mm_s2: 1000.0,
        }
    }
}

/// `controller.recording`: which pose the controller records for a touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RawRecording {
    /// `latched`: the pose at the servo tick that saw the trigger.
    Latched,
    /// `after_stop`: the pose after the arm has stopped.
    AfterStop,
}

impl From<RawRecording> for RecordingMode {
    fn from(r: RawRecording) -> Self {
        match r {
            RawRecording::Latched => RecordingMode::Latched,
            RawRecording::AfterStop => RecordingMode::AfterStop,
        }
    }
}

/// `[robot_noise]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawRobotNoise {
    /// ISO 9283 pose repeatability RP, mm; per-move isotropic Gaussian with
    /// σ = RP/3.615 per axis (default: 0).
    pub repeatability_rp_mm: f64,
    /// Joint encoder noise of the recorded angles, σ, deg (default: 0).
    pub joint_encoder_sigma_deg: f64,
    /// Gear backlash (direction-dependent lost motion) of the joints, arcsec: one value
    /// for every joint or one per joint, base first (default: 0, left out when written).
    #[serde(skip_serializing_if = "RawBacklash::is_zero")]
    pub backlash_arcsec: RawBacklash,
}

/// `[robot_compliance]`: the true arm's joints are torsional springs deflected by gravity
/// acting on the links' masses (the URDF's `<inertial>`) and a payload.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawRobotCompliance {
    /// Torsional stiffness of each joint, N·m/rad, base first: six positive values
    /// (required).
    pub joint_stiffness_nm_per_rad: Vec<f64>,
    /// Mass of the tool (payload) on the flange, kg (default: 0).
    pub payload_kg: f64,
    /// The payload's centre of mass in the flange frame, mm (default: [0, 0, 0]).
    pub payload_com_mm: [f64; 3],
    /// The acceleration of gravity, m/s², along the base frame's −z (default: 9.80665,
    /// standard gravity).
    pub gravity_mps2: f64,
}

impl Default for RawRobotCompliance {
    fn default() -> Self {
        RawRobotCompliance {
            joint_stiffness_nm_per_rad: Vec::new(),
            payload_kg: 0.0,
            payload_com_mm: [0.0; 3],
            gravity_mps2: 9.80665,
        }
    }
}

/// `robot_noise.backlash_arcsec`: one backlash for every joint, or one per joint.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged, expecting = "a number or a list of one number per joint")]
pub enum RawBacklash {
    /// The same backlash on every joint, arcsec.
    Every(f64),
    /// One backlash per joint, base first, arcsec.
    PerJoint(Vec<f64>),
}

impl Default for RawBacklash {
    fn default() -> Self {
        RawBacklash::Every(0.0)
    }
}

impl RawBacklash {
    /// Whether this is the default (no backlash written as one zero).
    pub fn is_zero(&self) -> bool {
        *self == RawBacklash::Every(0.0)
    }
}

/// `[operator]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawOperator {
    /// Alignment error across the line of sight, σ per axis, mm (default: 0).
    pub lateral_sigma_mm: f64,
    /// Alignment error along the line of sight, σ, mm (default: 0).
    pub depth_sigma_mm: f64,
    /// Jog increment, mm; 0 = continuous jogging (default: 0).
    pub jog_increment_mm: f64,
    /// Pin push / wobble: lateral displacement of the pin tip while aligning, σ per axis,
    /// mm (default: 0).
    pub pin_wobble_sigma_mm: f64,
    /// The operator's line of sight, base frame (default: (0, 1, 0), looking at the cell
    /// from the front).
    pub view_direction: [f64; 3],
}

impl Default for RawOperator {
    fn default() -> Self {
        RawOperator {
            lateral_sigma_mm: 0.0,
            depth_sigma_mm: 0.0,
            jog_increment_mm: 0.0,
            pin_wobble_sigma_mm: 0.0,
            view_direction: [0.0, 1.0, 0.0],
        }
    }
}

/// `[procedure]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawProcedure {
    /// Flange orientations, KUKA A, B, C in deg, one group each (default: the paper's
    /// Table 1).
    pub orientations_abc_deg: Vec<[f64; 3]>,
    /// Instead of the list: this many orientations drawn at random within a cone of
    /// `random_cone_deg` around "tool down", with the run's seed (default: 0 = use the
    /// list).
    pub random_orientations: usize,
    /// Half-angle of the random cone, deg (default: 30).
    pub random_cone_deg: f64,
    /// Touches per group: 1 at the pole and the rest evenly around it (default: 5).
    pub touches_per_group: usize,
    /// Polar angle of the ring of touches around the pole, deg (default: 45; an assumed
    /// reading of the paper's 5 touches).
    pub ring_polar_deg: f64,
    /// How each touch approaches the sphere (default: `radial`).
    pub approach: RawApproach,
    /// Where each group's pattern is centred (default: `stylus_axis`).
    pub pole: RawPole,
    /// Stand-off before the touch, mm (default: 5).
    pub standoff_mm: f64,
    /// Retract distance after the touch, mm (default: 5).
    pub retract_mm: f64,
    /// How each group's arm configuration is chosen (default: `keep`).
    pub configuration: RawConfiguration,
    /// With `configuration = "per_group"`: one joint seed per orientation, deg; each
    /// group's inverse kinematics starts from its own seed and keeps its configuration.
    pub group_ik_seed_deg: Vec<[f64; 6]>,
}

impl Default for RawProcedure {
    fn default() -> Self {
        RawProcedure {
            orientations_abc_deg: vec![
                [-180.0, 0.0, -180.0],
                [0.0, 0.0, -180.0],
                [-180.0, 0.0, 180.0],
                [-180.0, 0.0, 90.0],
            ],
            random_orientations: 0,
            random_cone_deg: 30.0,
            touches_per_group: 5,
            ring_polar_deg: 45.0,
            approach: RawApproach::Radial,
            pole: RawPole::StylusAxis,
            standoff_mm: 5.0,
            retract_mm: 5.0,
            configuration: RawConfiguration::Keep,
            group_ik_seed_deg: Vec::new(),
        }
    }
}

/// `procedure.configuration`: how each group's arm configuration is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RawConfiguration {
    /// `keep`: the configuration of `robot.ik_seed_deg` for every group, each group
    /// continuing from the previous one's joints, as a controller moving from pose to
    /// pose (the branch changes only where a limit forces it).
    Keep,
    /// `per_group`: each group starts from its own `procedure.group_ik_seed_deg`.
    PerGroup,
}

/// `procedure.approach`: how a touch moves toward the sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RawApproach {
    /// `radial`: toward the sphere centre.
    Radial,
    /// `axial`: every touch along the pattern's axis (the stylus axis for the default
    /// pole).
    Axial,
}

impl From<RawApproach> for Approach {
    fn from(a: RawApproach) -> Self {
        match a {
            RawApproach::Radial => Approach::Radial,
            RawApproach::Axial => Approach::Axial,
        }
    }
}

/// `procedure.pole`, `verification.pole`: where a group's touch pattern is centred.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RawPole {
    /// `stylus_axis`: where the stylus points.
    StylusAxis,
    /// `sphere_top`: base +z, touching from above.
    SphereTop,
}

impl From<RawPole> for Pole {
    fn from(p: RawPole) -> Self {
        match p {
            RawPole::StylusAxis => Pole::StylusAxis,
            RawPole::SphereTop => Pole::SphereTop,
        }
    }
}

/// `trials`: a number, or `"adaptive"` (JCGM 101 §7.9). The mode stays a string (not a
/// serde enum) so that a bad value is reported with the value itself: serde's message
/// for an untagged enum names neither.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(untagged)]
pub enum RawTrials {
    /// A fixed number of trials.
    Count(u64),
    /// `"adaptive"`.
    Mode(String),
}

/// `[study]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawStudy {
    /// Trials: a number or `"adaptive"` (default: 1000).
    pub trials: RawTrials,
    /// Significant digits wanted by the adaptive procedure (default: 2).
    pub adaptive_digits: u32,
    /// The metric the adaptive procedure watches, `METRIC` of every method and stylus
    /// (default: `true_error_mm`).
    pub adaptive_metric: String,
    /// Calibrations repeated on the same robot in one trial, M (default: 4, as the paper).
    pub repeats: usize,
    /// Methods to compare, by their `calibrate` names, optionally with a sphere fit:
    /// `virtual-reference`, `virtual-reference:geometric`, `stacked`, `joint`,
    /// `four-point` (default: `["four-point", "virtual-reference", "joint"]`).
    pub methods: Vec<String>,
}

impl Default for RawStudy {
    fn default() -> Self {
        RawStudy {
            trials: RawTrials::Count(1000),
            adaptive_digits: 2,
            adaptive_metric: "true_error_mm".into(),
            repeats: 4,
            methods: vec![
                "four-point".into(),
                "virtual-reference".into(),
                "joint".into(),
            ],
        }
    }
}

/// `[verification]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawVerification {
    /// Sphere-centre measurements per stylus after calibrating, K (default: 0 = none).
    pub measurements: usize,
    /// Flange orientations of the measurements, A, B, C deg; measurement k uses
    /// orientation k mod len (default: the first calibration orientation).
    pub orientations_abc_deg: Vec<[f64; 3]>,
    /// Measure at another station: the sphere centre there, base frame, mm (default:
    /// none, the calibration sphere). The paper claims the TCP holds "at any station".
    pub station_center_mm: Option<[f64; 3]>,
    /// The measurements' pattern pole (default: the procedure's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pole: Option<RawPole>,
    /// Per-stylus orientations, `[verification.stylus.NAME]` (default: none, every
    /// stylus uses `orientations_abc_deg`).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub stylus: BTreeMap<String, RawStylusVerification>,
}

/// `[verification.stylus.NAME]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawStylusVerification {
    /// This stylus's measurement orientations, A, B, C deg (measurement k uses
    /// orientation k mod len).
    pub orientations_abc_deg: Vec<[f64; 3]>,
}

impl Default for RawVerification {
    fn default() -> Self {
        RawVerification {
            station_center_mm: None,
            measurements: 0,
            orientations_abc_deg: vec![[-180.0, 0.0, -180.0]],
            pole: None,
            stylus: BTreeMap::new(),
        }
    }
}

/// `[[gates]]`: a bound on one summary figure.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGate {
    /// The figure, e.g. `true_error_mm.p95`, `repeatability_mm.mean`, `coverage_95`,
    /// `failures`, or `ratio:repeatability_mm.mean` (this method's over `over`'s).
    pub metric: String,
    /// The method, as named in `study.methods`.
    pub method: String,
    /// The stylus (default: `main`).
    #[serde(default = "default_stylus")]
    pub stylus: String,
    /// For a `ratio:` metric, the method in the denominator.
    #[serde(default)]
    pub over: Option<String>,
    /// Lower bound (inclusive).
    #[serde(default)]
    pub min: Option<f64>,
    /// Upper bound (inclusive).
    #[serde(default)]
    pub max: Option<f64>,
    /// What the gate guards (default: `regression`).
    #[serde(default)]
    pub kind: GateKind,
}

fn default_stylus() -> String {
    "main".into()
}

/// `gates[].kind`: what a gate's bounds mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GateKind {
    /// `regression`: the figure was fitted to the paper (or is pinned to an earlier
    /// result); the gate catches a change of the code, it says nothing about the physics.
    #[default]
    Regression,
    /// `prediction`: the figure was not used to fit any parameter; the bounds are the
    /// paper's figure widened by its sampling spread, so the gate tests the model.
    Prediction,
}

impl GateKind {
    /// The name used in scenario files and reports.
    pub fn name(self) -> &'static str {
        match self {
            GateKind::Regression => "regression",
            GateKind::Prediction => "prediction",
        }
    }
}

/// `[outputs]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawOutputs {
    /// Write `trials.csv`, one row per calibration (default: false).
    pub trials_csv: bool,
    /// Write SVG plots (default: true).
    pub plots: bool,
}

impl Default for RawOutputs {
    fn default() -> Self {
        RawOutputs {
            trials_csv: false,
            plots: true,
        }
    }
}

/// `[sweep]`: run the study at every point of a grid over one or two scenario keys, with
/// the same seeds at every point (common random numbers).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    /// One or two dotted keys, e.g. `"robot_noise.repeatability_rp_mm"`.
    pub parameters: Vec<String>,
    /// Per parameter, its values (a list), …
    #[serde(default)]
    pub values: Vec<Vec<toml::Value>>,
    /// … or per parameter a range `{ from, to, steps }` (used when `values` is empty).
    #[serde(default)]
    pub ranges: Vec<RawRange>,
    /// The figures to tabulate and plot (default: `["true_error_mm.mean",
    /// "repeatability_mm.mean"]`).
    #[serde(default = "default_sweep_metrics")]
    pub metrics: Vec<String>,
}

/// A range of a sweep: `steps` evenly spaced values from `from` to `to` inclusive.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawRange {
    /// The first value, in the unit of the swept key.
    pub from: f64,
    /// The last value (included), in the unit of the swept key.
    pub to: f64,
    /// Number of values (≥ 2).
    pub steps: usize,
}

fn default_sweep_metrics() -> Vec<String> {
    vec!["true_error_mm.mean".into(), "repeatability_mm.mean".into()]
}

/// `[identification]`: the pose plan of a kinematic identification study. Every trial
/// touches the sphere placed at every station (the calibration stations and the held-out
/// ones) with the real simulator, identifies the robot from the calibration stations'
/// recorded joints, and measures the held-out stations with each model.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawIdentification {
    /// Sphere centres of the stations, base frame, mm (required; station `1` is the
    /// first). Calibration stations are those not held out.
    pub stations_mm: Vec<[f64; 3]>,
    /// Stations (1-based numbers) held out of the identification and measured with each
    /// model for validation (required: at least one; two or more give length errors).
    pub held_out_stations: Vec<usize>,
    /// The stations (1-based) the identification uses (default: every station not held
    /// out); stations neither listed nor held out are not touched.
    pub calibration_stations: Vec<usize>,
    /// Pairs of calibration stations (1-based) whose centre distance is known, e.g. a
    /// ball bar's (default: none; the scale is then unidentified).
    pub known_distances: Vec<[usize; 2]>,
    /// Standard uncertainty of a known distance, mm: both what the identification is told
    /// and the spread of the certificate's actual error, drawn per trial (default:
    /// 0.0005, a ball bar's certificate).
    pub known_distance_std_mm: f64,
    /// Flange orientations (groups) per calibration station (default: 12).
    pub configurations_per_station: usize,
    /// Flange orientations per held-out station (default: 8).
    pub held_out_configurations: usize,
    /// Touches per group (default: 5).
    pub touches_per_group: usize,
    /// Largest tilt of the tool axis from pointing straight down, deg; tilts are uniform
    /// over the cone's solid angle (default: 30).
    pub tilt_cone_deg: f64,
    /// Turns about the tool axis are uniform in ±this, deg (default: 180).
    pub turn_range_deg: f64,
    /// Arm configurations: joint seeds in deg; group `g` of a station starts from seed
    /// `g mod len` and keeps its configuration (default: none, every group on the
    /// configuration of `robot.ik_seed_deg`).
    pub configuration_ik_seeds_deg: Vec<[f64; 6]>,
    /// Effective radii: `free` (one per stylus and station, estimated) or `nominal` (the
    /// sphere radius plus the ball radius, held) (default: `free`).
    pub radius: RawIdentificationRadius,
}

impl Default for RawIdentification {
    fn default() -> Self {
        RawIdentification {
            stations_mm: Vec::new(),
            held_out_stations: Vec::new(),
            calibration_stations: Vec::new(),
            known_distances: Vec::new(),
            known_distance_std_mm: 0.0005,
            configurations_per_station: 12,
            held_out_configurations: 8,
            touches_per_group: 5,
            tilt_cone_deg: 30.0,
            turn_range_deg: 180.0,
            configuration_ik_seeds_deg: Vec::new(),
            radius: RawIdentificationRadius::Free,
        }
    }
}

/// `identification.radius`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RawIdentificationRadius {
    /// `free`: one effective radius per stylus and station, estimated.
    Free,
    /// `nominal`: the sphere radius plus the ball radius, held.
    Nominal,
}

/// `[adaptive_probing]`: adaptive probing (see `docs/scenario.md`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawAdaptiveProbing {
    /// Plan each group's touches adaptively (default: true once the table is given).
    pub enabled: bool,
    /// Stop a group once its centre's standard uncertainty is at most this, mm
    /// (default: 0.005).
    pub target_std_mm: f64,
    /// The fewest good touches a group stops with (default: 5).
    pub min_touches: usize,
    /// The most touches a group takes (default: 12).
    pub max_touches: usize,
    /// A touch farther than this from its group's fitted sphere is a wrong contact, mm
    /// (default: 0.05).
    pub residual_limit_mm: f64,
    /// 0: stop on the data's own noise estimate; p in (0, 1): on its one-sided p upper
    /// confidence bound (default: 0).
    pub stop_confidence: f64,
}

impl Default for RawAdaptiveProbing {
    fn default() -> Self {
        RawAdaptiveProbing {
            enabled: true,
            target_std_mm: 0.005,
            min_touches: 5,
            max_touches: 12,
            residual_limit_mm: 0.05,
            stop_confidence: 0.0,
        }
    }
}
