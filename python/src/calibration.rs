//! `calibrate(log, ...)` and its `Calibration`: TCPs, covariances, consistency, warnings
//! and per-touch residuals as numpy arrays, and `.to_dict()`, the CLI's JSON.

use crate::arrays::out;
use crate::errors::{OrRaise, usage};
use crate::touch_log::{TouchLog, ball_radius_flag};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use std::sync::Arc;
use tcpcal::api::{CalibrateSettings, calibrate_log};
use tcpcal::calibration::{Method, RadiusMode, SphereFit, StylusCalibration};
use tcpcal::math::to_mm;
use tcpcal::report::calibration_json::calibration_json;

/// The result of calibrating a touch log: one TCP per stylus (in the order of
/// `styli`), in mm in the flange frame.
#[pyclass(module = "tcpcal", name = "Calibration", frozen)]
pub struct Calibration {
    log: Arc<tcpcal::touchlog::TouchLog>,
    result: tcpcal::calibration::Calibration,
}

/// A JSON text as Python objects (`json.loads`: floats round-trip exactly).
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    // Serialising a `Value` cannot fail.
    let text = serde_json::to_string(value).unwrap_or_default();
    py.import("json")?.call_method1("loads", (text,))
}

impl Calibration {
    fn stylus_at(&self, name: Option<&str>) -> PyResult<&StylusCalibration> {
        match name {
            None if self.result.styli.len() == 1 => Ok(&self.result.styli[0]),
            None => Err(usage(
                "stylus",
                format!(
                    "the log has {} styli: name one of {:?}",
                    self.result.styli.len(),
                    self.names()
                ),
            )),
            Some(n) => self.result.stylus(n).ok_or_else(|| {
                usage(
                    "stylus",
                    format!("no stylus `{n}` (styli: {:?})", self.names()),
                )
            }),
        }
    }

    fn names(&self) -> Vec<String> {
        self.result.styli.iter().map(|s| s.name.clone()).collect()
    }
}

#[pymethods]
impl Calibration {
    /// The method's name (`joint`, `virtual-reference`, …).
    #[getter]
    fn method(&self) -> &'static str {
        self.result.method.name()
    }

    /// The stylus names, in the order of the arrays.
    #[getter]
    fn styli(&self) -> Vec<String> {
        self.names()
    }

    /// TCPs in mm, shape (styli, 3).
    #[getter]
    fn tcp_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .result
            .styli
            .iter()
            .flat_map(|s| [to_mm(s.tcp.x), to_mm(s.tcp.y), to_mm(s.tcp.z)])
            .collect();
        out(py, data, &[self.result.styli.len(), 3])
    }

    /// TCPs in metres, shape (styli, 3).
    #[getter]
    fn tcp_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .result
            .styli
            .iter()
            .flat_map(|s| [s.tcp.x, s.tcp.y, s.tcp.z])
            .collect();
        out(py, data, &[self.result.styli.len(), 3])
    }

    /// Standard uncertainties of the TCPs in mm, shape (styli, 3) (NaN when unknown).
    #[getter]
    fn std_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .result
            .styli
            .iter()
            .flat_map(|s| {
                if s.uncertainty_known() {
                    let d = s.std();
                    [to_mm(d.x), to_mm(d.y), to_mm(d.z)]
                } else {
                    [f64::NAN; 3]
                }
            })
            .collect();
        out(py, data, &[self.result.styli.len(), 3])
    }

    /// TCP covariances in mm², shape (styli, 3, 3) (NaN when unknown).
    #[getter]
    fn covariance_mm2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .result
            .styli
            .iter()
            .flat_map(|s| {
                let known = s.uncertainty_known();
                (0..9).map(move |k| {
                    if known {
                        s.covariance[(k / 3, k % 3)] * 1e6
                    } else {
                        f64::NAN
                    }
                })
            })
            .collect();
        out(py, data, &[self.result.styli.len(), 3, 3])
    }

    /// RMS residual per stylus in mm, shape (styli,).
    #[getter]
    fn rms_residual_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .result
            .styli
            .iter()
            .map(|s| to_mm(s.rms_residual))
            .collect();
        out(py, data, &[self.result.styli.len()])
    }

    /// The sphere centre in mm (methods that estimate one shared centre), or `None`.
    #[getter]
    fn sphere_center_mm<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArrayDyn<f64>>> {
        self.result
            .sphere_center
            .map(|c| out(py, vec![to_mm(c.x), to_mm(c.y), to_mm(c.z)], &[3]))
    }

    /// The warnings, as the CLI prints them.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.result.warnings.clone()
    }

    /// The consistency test of each stylus (`None` when there is none), as in the JSON.
    #[getter]
    fn consistency<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let value = calibration_json(&self.log, &self.result);
        let list: Vec<serde_json::Value> = value["styli"]
            .as_array()
            .map(|a| a.iter().map(|s| s["consistency"].clone()).collect())
            .unwrap_or_default();
        json_to_py(py, &serde_json::Value::Array(list))
    }

    /// One stylus's TCP in mm, shape (3,) (`stylus` may be left out for a one-stylus log).
    #[pyo3(signature = (stylus=None))]
    fn tcp<'py>(
        &self,
        py: Python<'py>,
        stylus: Option<&str>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let s = self.stylus_at(stylus)?;
        Ok(out(
            py,
            vec![to_mm(s.tcp.x), to_mm(s.tcp.y), to_mm(s.tcp.z)],
            &[3],
        ))
    }

    /// One stylus's per-touch residuals: `{"line": int array, "group": [labels],
    /// "residual_mm": float array}`, in the order of its touches.
    #[pyo3(signature = (stylus=None))]
    fn residuals<'py>(
        &self,
        py: Python<'py>,
        stylus: Option<&str>,
    ) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let s = self.stylus_at(stylus)?;
        let d = pyo3::types::PyDict::new(py);
        let lines: Vec<u64> = s.residuals.iter().map(|r| r.line).collect();
        let groups: Vec<String> = s
            .residuals
            .iter()
            .map(|r| {
                s.groups
                    .get(r.group)
                    .map(|g| g.label.clone())
                    .unwrap_or_default()
            })
            .collect();
        let res: Vec<f64> = s.residuals.iter().map(|r| to_mm(r.residual)).collect();
        let n = res.len();
        d.set_item("line", numpy::PyArray1::from_vec(py, lines))?;
        d.set_item("group", groups)?;
        d.set_item("residual_mm", out(py, res, &[n]))?;
        Ok(d)
    }

    /// The calibration as `tcpcal calibrate --json` prints it (equal to its parsed JSON).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &calibration_json(&self.log, &self.result))
    }

    /// The calibration's JSON text, as `tcpcal calibrate --json` prints it.
    fn to_json(&self) -> String {
        serde_json::to_string_pretty(&calibration_json(&self.log, &self.result)).unwrap_or_default()
            + "\n"
    }

    fn __repr__(&self) -> String {
        let tcps: Vec<String> = self
            .result
            .styli
            .iter()
            .map(|s| {
                format!(
                    "{}: [{:.4}, {:.4}, {:.4}] mm",
                    s.name,
                    to_mm(s.tcp.x),
                    to_mm(s.tcp.y),
                    to_mm(s.tcp.z)
                )
            })
            .collect();
        format!(
            "Calibration(method={:?}, {})",
            self.result.method.name(),
            tcps.join("; ")
        )
    }
}

/// Calibrates `log` as `tcpcal calibrate` does with the same flags (names as the CLI's,
/// `-` as `_`): `method`, `sphere_fit`, `radius` ("auto" | "free" | "nominal"),
/// `sphere_radius_mm` and `ball_radius_mm` (a number or `{stylus: mm}`) overriding the
/// log's, `point_sigma_mm` (four-point), `robust`, `exclude` (lines). The GIL is released
/// while it runs.
#[pyfunction]
#[pyo3(signature = (log, *, method="joint", sphere_fit="algebraic", radius="auto",
    sphere_radius_mm=None, ball_radius_mm=None, point_sigma_mm=None, robust=false, exclude=None))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate(
    py: Python<'_>,
    log: &TouchLog,
    method: &str,
    sphere_fit: &str,
    radius: &str,
    sphere_radius_mm: Option<f64>,
    ball_radius_mm: Option<&Bound<'_, PyAny>>,
    point_sigma_mm: Option<f64>,
    robust: bool,
    exclude: Option<Vec<u64>>,
) -> PyResult<Calibration> {
    let settings = CalibrateSettings {
        method: Method::by_name(method).ok_or_else(|| {
            usage(
                "method",
                format!("unknown method `{method}` (known: {})", Method::known()),
            )
        })?,
        sphere_fit: sphere_fit
            .parse::<SphereFit>()
            .map_err(|m| usage("sphere_fit", m))?,
        radius: radius
            .parse::<RadiusMode>()
            .map_err(|m| usage("radius", m))?,
        sphere_radius_mm,
        ball_radius_mm: ball_radius_flag(ball_radius_mm)?,
        point_sigma_mm,
        robust,
        exclude: exclude.unwrap_or_default(),
    };
    let input = log.inner.clone();
    let (log, result) = py.detach(|| calibrate_log(&input, &settings)).or_raise()?;
    Ok(Calibration {
        log: Arc::new(log),
        result,
    })
}
