//! The `calibrate --json` object (a contract other tools read; see `shared/design.md`).
//!
//! `{"method", "sphere_fit", "source", "warnings": [...], "suspected_convention",
//!   "sphere_center_mm"?,
//!   "styli": [{"name", "tcp_mm", "std_mm", "covariance_mm2", "dof", "std_from_scatter_mm",
//!   "dof_from_scatter", "misfit_included", "between_group_sigma_mm", "consistency",
//!   "rms_residual_mm", "sphere_center_mm" | "reference_point_mm" | "stations", "rho_mm", "design",
//!   "groups" (each with its "station" on a multi-station log), "touches": [{"line",
//!   "group", "residual_mm"}], "controller_tcp"?, "radius_mode"?, ...}],
//!   "outliers"?: [{"stylus", "group", "line" (null: the group as a whole), "residual_mm",
//!   "test": "t" | "F", "statistic", "dof", "critical", "p_value", "tests"}],
//!   "excluded_lines"?: [...], "robust"?: {"refit": "iteratively trimmed",
//!   "removed_lines": [...], "stopped"}}`; the keys marked `?` appear only when there is
//!   something to say (an outlier, `--exclude`, `--robust`).
//! A method that can hold or estimate `ρ` (`joint`) adds per stylus `"radius_mode"`:
//! `"free"` | `"nominal"` (which was used), `"radius_auto"` (true when `--radius auto`
//! chose it), `"rho_nominal_mm"` (sphere + ball radius, null when unknown),
//! `"rho_effective_mm"` and `"rho_effective_std_mm"` (the free fit's `ρ`, null without
//! one), `"effective_overtravel_mm"` and `"effective_overtravel_std_mm"` (nominal −
//! effective `ρ` and its standard uncertainty; null when it cannot be estimated),
//! `"rho_tcp_correlation"` (the free fit's multiple correlation of `ρ` with the TCP, what
//! `auto` decides by; null without a free fit).
//! A log with more than one station (the `station` column) has, instead of the
//! `sphere_center_mm` / `reference_point_mm` keys, `"stations": [{"name", "center_mm",
//! "std_mm", "truth_center_mm"?, "true_error_mm"?}]`: at the top level the centres shared
//! by every stylus (`joint`), per stylus its own reference points (`stacked`) or the
//! shared centres of the stations it touched (`joint`).
//! Lengths in millimetres, angles in degrees; a value that cannot be estimated is `null`.
//! `suspected_convention` is `null`, or the header that would read the log's columns
//! correctly when another orientation convention or position unit fits significantly
//! better (`"roll_deg,pitch_deg,yaw_deg"`, `"qx,qy,qz,qw"`, `"x_m,y_m,z_m"`; a warning
//! says how much better).
//!
//! The object is built as a `JsonNode` tree whose per-group and per-touch arrays are
//! produced lazily while it is written ([`write_calibration_json`]): a million-touch
//! report never holds a value tree of its touches. Keys are written in sorted order, as
//! `serde_json::Map` keeps them, so the bytes equal `to_string_pretty` of the value.

use super::json_parallel_arrays::{BigArray, Pretty, RenderArrays, hand_over, pretty_elements};
use super::tcp_format::{ControllerFormat, half_width_95};
use crate::calibration::consistency::{Consistency, ConsistencyTest};
use crate::calibration::{Calibration, Outlier, RadiusEstimate, StationPoint, StylusCalibration};
use crate::math::{Mat3, Vec3, to_mm};
use crate::touchlog::TouchLog;
use serde::ser::{Serialize, Serializer};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::Write;

/// A JSON value some of whose arrays are made only while it is serialised.
enum JsonNode<'a> {
    /// A small value, built.
    Value(Value),
    /// An object; its keys sorted, as `serde_json::Map` sorts them.
    Object(BTreeMap<String, JsonNode<'a>>),
    /// An array of nodes.
    Array(Vec<JsonNode<'a>>),
    /// A stylus's `groups` array, one small object at a time; `k` is the stylus's index.
    Groups(&'a TouchLog, &'a StylusCalibration, usize),
    /// A stylus's `touches` array (its per-touch residuals), one object at a time; `k`
    /// is the stylus's index.
    Touches(&'a StylusCalibration, usize),
}

impl JsonNode<'_> {
    /// The object's entry `key` (panics on a non-object: a programming error).
    fn insert(&mut self, key: &str, value: Value) {
        match self {
            JsonNode::Object(map) => {
                map.insert(key.to_string(), JsonNode::Value(value));
            }
            _ => unreachable!("only objects have keys"),
        }
    }

    /// The whole value, built.
    fn into_value(self) -> Value {
        match self {
            JsonNode::Value(v) => v,
            JsonNode::Object(map) => {
                Value::Object(map.into_iter().map(|(k, v)| (k, v.into_value())).collect())
            }
            JsonNode::Array(items) => items.into_iter().map(JsonNode::into_value).collect(),
            JsonNode::Groups(log, s, _) => s
                .groups
                .iter()
                .map(|g| built(&group_json(log, g)))
                .collect(),
            JsonNode::Touches(s, _) => (0..s.residuals.len())
                .map(|i| built(&touch_json(s, i)))
                .collect(),
        }
    }
}

impl Serialize for JsonNode<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        match self {
            JsonNode::Value(v) => v.serialize(serializer),
            JsonNode::Object(map) => serializer.collect_map(map),
            JsonNode::Array(items) => serializer.collect_seq(items),
            // Written in parallel by the report's formatter, when it is the one writing.
            JsonNode::Groups(_, _, k) if hand_over(BigArray::Groups(*k)) => {
                serializer.serialize_unit()
            }
            JsonNode::Touches(_, k) if hand_over(BigArray::Touches(*k)) => {
                serializer.serialize_unit()
            }
            JsonNode::Groups(log, s, _) => {
                serializer.collect_seq(s.groups.iter().map(|g| group_json(log, g)))
            }
            JsonNode::Touches(s, _) => {
                serializer.collect_seq((0..s.residuals.len()).map(|i| touch_json(s, i)))
            }
        }
    }
}

/// A serialisable value as a built [`Value`].
fn built(v: &impl Serialize) -> Value {
    serde_json::to_value(v).expect("a report object is plain JSON")
}

/// An object node of the small values `v` (a `json!({...})` object).
fn object<'a>(v: Value) -> JsonNode<'a> {
    match v {
        Value::Object(map) => JsonNode::Object(
            map.into_iter()
                .map(|(k, v)| (k, JsonNode::Value(v)))
                .collect(),
        ),
        _ => unreachable!("object() takes a json! object"),
    }
}

fn mm3(v: &Vec3) -> Value {
    json!([to_mm(v.x), to_mm(v.y), to_mm(v.z)])
}

fn mm2(m: &Mat3) -> Value {
    let row = |i: usize| json!([m[(i, 0)] * 1e6, m[(i, 1)] * 1e6, m[(i, 2)] * 1e6]);
    json!([row(0), row(1), row(2)])
}

fn finite(m: &Mat3) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// `{"test": "F" | "chi_square", "statistic", "dof", "dof_noise", "p_value", "birge_ratio"}`.
fn consistency_json(c: &Consistency) -> Value {
    json!({
        "test": match c.test {
            ConsistencyTest::F => "F",
            ConsistencyTest::ChiSquare => "chi_square",
        },
        "statistic": c.statistic,
        "dof": c.dof,
        "dof_noise": c.dof_noise,
        "p_value": c.p_value,
        "birge_ratio": c.birge_ratio,
    })
}

/// The stylus's `i`-th per-touch residual: its line, its group's label, the residual.
/// Serialised directly (a million-row log has a million): the fields in the sorted key
/// order of a `serde_json::Map`, so that the bytes are those of the built value.
fn touch_json<'a>(s: &'a StylusCalibration, i: usize) -> TouchJson<'a> {
    let r = &s.residuals[i];
    TouchJson {
        group: s.groups.get(r.group).map(|g| g.label.as_str()),
        line: r.line,
        residual_mm: to_mm(r.residual),
    }
}

/// One object of a stylus's `touches` array (keys in sorted order).
#[derive(serde::Serialize)]
struct TouchJson<'a> {
    group: Option<&'a str>,
    line: u64,
    residual_mm: f64,
}

/// One group's object of a stylus's `groups` array, serialised directly as
/// [`touch_json`] is (keys in sorted order).
fn group_json<'a>(log: &'a TouchLog, g: &'a crate::calibration::GroupReport) -> GroupJson<'a> {
    GroupJson {
        cap_half_angle_deg: g.cap_half_angle.map(f64::to_degrees),
        center_mm: g
            .center
            .as_ref()
            .map(|c| [to_mm(c.x), to_mm(c.y), to_mm(c.z)]),
        closure_mm: g.closure.map(to_mm),
        condition: g.condition,
        iterations: g.iterations,
        label: &g.label,
        line: g.line,
        radius_mm: g.radius.map(to_mm),
        rms_residual_mm: to_mm(g.rms_residual),
        station: log
            .is_multi_station()
            .then(|| log.stations.get(g.station).map(|s| s.name.as_str())),
        touches: g.touches,
    }
}

/// One object of a stylus's `groups` array (keys in sorted order; `station` only for a
/// multi-station log).
#[derive(serde::Serialize)]
struct GroupJson<'a> {
    cap_half_angle_deg: Option<f64>,
    center_mm: Option<[f64; 3]>,
    closure_mm: Option<f64>,
    condition: Option<f64>,
    iterations: Option<usize>,
    label: &'a str,
    line: u64,
    radius_mm: Option<f64>,
    rms_residual_mm: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    station: Option<Option<&'a str>>,
    touches: usize,
}

/// One flagged outlier (see [`crate::calibration::outliers`]).
fn outlier_json(o: &Outlier) -> Value {
    json!({
        "stylus": o.stylus,
        "group": o.group,
        "line": o.line(),
        "residual_mm": to_mm(o.residual),
        "test": if o.is_t { "t" } else { "F" },
        "statistic": o.statistic,
        "dof": if o.is_t { json!(o.dof.1) } else { json!([o.dof.0, o.dof.1]) },
        "critical": o.critical,
        "p_value": o.p_value,
        "tests": o.tests,
    })
}

/// A stylus's TCP in a controller's syntax: `{"format", "text", "half_width_95_mm",
/// "note"?}` (see [`super::tcp_format`]).
fn controller_tcp(s: &StylusCalibration, format: ControllerFormat) -> Value {
    let mut o = json!({
        "format": format.name(),
        "text": format.get().render(s),
        "half_width_95_mm": half_width_95(s).map(to_mm),
    });
    if let Some(note) = format.get().note() {
        o["note"] = json!(note);
    }
    o
}

/// One station's point: `{"name", "center_mm", "std_mm" (null when unknown),
/// "truth_center_mm"?, "true_error_mm"?}`.
fn station_json(log: &TouchLog, p: &StationPoint) -> Value {
    let mut o = json!({
        "name": p.name,
        "center_mm": mm3(&p.point),
        "std_mm": p.std().as_ref().map(mm3),
    });
    if let Some((_, truth)) = log.truth.station_centers.iter().find(|(n, _)| *n == p.name) {
        o["truth_center_mm"] = mm3(truth);
        o["true_error_mm"] = json!(to_mm((p.point - truth).norm()));
    }
    o
}

/// Adds a stylus's radius keys (see the module's doc) to its object `o`.
fn add_radius(o: &mut Value, r: &RadiusEstimate) {
    o["radius_mode"] = json!(if r.free { "free" } else { "nominal" });
    o["radius_auto"] = json!(r.auto);
    o["rho_nominal_mm"] = json!(r.nominal.map(to_mm));
    o["rho_effective_mm"] = json!(r.effective.map(to_mm));
    o["rho_effective_std_mm"] = json!(r.effective_std.map(to_mm));
    o["effective_overtravel_mm"] = json!(r.overtravel().map(to_mm));
    o["effective_overtravel_std_mm"] = json!(r.overtravel_std().map(to_mm));
    o["rho_tcp_correlation"] = json!(r.tcp_correlation);
}

/// Builds the JSON object of a calibration of `log`.
pub fn calibration_json(log: &TouchLog, calibration: &Calibration) -> Value {
    calibration_json_with_tcp(log, calibration, None)
}

/// [`calibration_json`] with, when `tcp_format` is given, each stylus's
/// `controller_tcp` in that controller's syntax (`calibrate --tcp-format`).
pub fn calibration_json_with_tcp(
    log: &TouchLog,
    calibration: &Calibration,
    tcp_format: Option<ControllerFormat>,
) -> Value {
    calibration_node(log, calibration, tcp_format).into_value()
}

/// Writes [`calibration_json_with_tcp`] pretty-printed, with a final newline, to `out`
/// as it goes (the same bytes as `serde_json::to_string_pretty` of the value + `"\n"`),
/// without building the value of the groups and touches.
///
/// # Errors
/// Any error of writing to `out`.
pub fn write_calibration_json(
    log: &TouchLog,
    calibration: &Calibration,
    tcp_format: Option<ControllerFormat>,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    let node = calibration_node(log, calibration, tcp_format);
    // The serialiser writes a few bytes at a time: buffered here, without a dynamic call
    // for each.
    let mut buffered = std::io::BufWriter::with_capacity(1 << 16, &mut *out);
    let arrays = ReportArrays { log, calibration };
    let formatter = Pretty::parallel(&arrays);
    let mut serializer = serde_json::Serializer::with_formatter(&mut buffered, formatter);
    node.serialize(&mut serializer)
        .map_err(std::io::Error::from)?;
    drop(serializer);
    buffered.write_all(b"\n")?;
    buffered.flush()
}

/// The `groups` and `touches` arrays of a report, for [`Pretty::parallel`].
struct ReportArrays<'a> {
    log: &'a TouchLog,
    calibration: &'a Calibration,
}

impl RenderArrays for ReportArrays<'_> {
    fn len(&self, array: BigArray) -> usize {
        match array {
            BigArray::Groups(k) => self.calibration.styli[k].groups.len(),
            BigArray::Touches(k) => self.calibration.styli[k].residuals.len(),
        }
    }

    fn render(&self, array: BigArray, range: std::ops::Range<usize>, depth: usize) -> Vec<u8> {
        match array {
            BigArray::Groups(k) => {
                let s = &self.calibration.styli[k];
                pretty_elements(range, depth, |g| group_json(self.log, &s.groups[g]))
            }
            BigArray::Touches(k) => {
                let s = &self.calibration.styli[k];
                pretty_elements(range, depth, |i| touch_json(s, i))
            }
        }
    }
}

/// The calibration's JSON as a node tree (see the module's doc).
fn calibration_node<'a>(
    log: &'a TouchLog,
    calibration: &'a Calibration,
    tcp_format: Option<ControllerFormat>,
) -> JsonNode<'a> {
    let sphere = calibration.method.uses_sphere();
    let multi_station = log.is_multi_station();
    let styli: Vec<JsonNode<'a>> = calibration
        .styli
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let known = s.uncertainty_known();
            let mut o = json!({
                "name": s.name,
                "tcp_mm": mm3(&s.tcp),
                "std_mm": known.then(|| mm3(&s.std())),
                "covariance_mm2": known.then(|| mm2(&s.covariance)),
                "dof": s.dof,
                "std_from_scatter_mm": finite(&s.covariance_from_scatter).then(|| mm3(&s.std_from_scatter())),
                "dof_from_scatter": s.dof_from_scatter,
                "misfit_included": s.misfit_included,
                "between_group_sigma_mm": s.misfit.map(|m| to_mm(m.sigma)),
                "consistency": s.consistency.as_ref().map(consistency_json),
                "rms_residual_mm": to_mm(s.rms_residual),
                "rho_mm": s.rho.map(to_mm),
                "design": {
                    "singular_values": s.design.singular_values,
                    "condition": s.design.condition,
                    "distinct_orientations": s.design.distinct_orientations,
                    "weakest_direction": [s.design.weakest_direction.x, s.design.weakest_direction.y, s.design.weakest_direction.z],
                },
            });
            if let Some(r) = &s.radius {
                add_radius(&mut o, r);
            }
            if let Some(format) = tcp_format {
                o["controller_tcp"] = controller_tcp(s, format);
            }
            if multi_station {
                o["stations"] = s.stations.iter().map(|p| station_json(log, p)).collect();
            } else {
                let key = if sphere { "sphere_center_mm" } else { "reference_point_mm" };
                o[key] = mm3(&s.reference_point);
            }
            if let Some((_, truth)) = log.truth.tcp.iter().find(|(n, _)| *n == s.name) {
                o["truth_tcp_mm"] = mm3(truth);
                o["true_error_mm"] = json!(to_mm((s.tcp - truth).norm()));
            }
            let mut node = object(o);
            if let JsonNode::Object(map) = &mut node {
                map.insert("groups".to_string(), JsonNode::Groups(log, s, k));
                map.insert("touches".to_string(), JsonNode::Touches(s, k));
            }
            node
        })
        .collect();
    let mut out = object(json!({
        "method": calibration.method.name(),
        "source": log.source.display().to_string(),
        "warnings": calibration.warnings,
        "suspected_convention": calibration.suspected_convention,
    }));
    if let JsonNode::Object(map) = &mut out {
        map.insert("styli".to_string(), JsonNode::Array(styli));
    }
    if !calibration.outliers.is_empty() {
        out.insert(
            "outliers",
            calibration.outliers.iter().map(outlier_json).collect(),
        );
    }
    if !calibration.excluded_lines.is_empty() {
        out.insert("excluded_lines", json!(calibration.excluded_lines));
    }
    if let Some(r) = &calibration.robust {
        out.insert(
            "robust",
            json!({
                "refit": "iteratively trimmed",
                "removed_lines": r.removed_lines(),
                "stopped": r.stopped,
            }),
        );
    }
    if let Some(fit) = calibration.sphere_fit {
        out.insert("sphere_fit", json!(fit.name()));
    }
    if let Some(c) = &calibration.sphere_center {
        out.insert("sphere_center_mm", mm3(c));
    }
    if multi_station && !calibration.station_centers.is_empty() {
        out.insert(
            "stations",
            calibration
                .station_centers
                .iter()
                .map(|p| station_json(log, p))
                .collect(),
        );
    }
    out
}
