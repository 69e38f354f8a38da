//! `TouchLog`: a touch log read from a file or built from arrays, its columns as numpy
//! arrays.

use crate::arrays::{matrices, out, rows};
use crate::errors::{OrRaise, usage};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;
use std::sync::Arc;
use tcpcal::Error;
use tcpcal::math::{Mat3, Vec3, mm, to_mm};
use tcpcal::touchlog::{
    BuildError, Controller, OrientationFormat, ReadOptions, TouchKind, TouchLogBuilder, TouchRow,
    read_touch_log_with,
};

/// A touch log in SI units inside, grouped by `(stylus, group)`; its touches are stored
/// group after group (`line` gives each touch's line in its file).
#[pyclass(module = "tcpcal", name = "TouchLog", frozen)]
pub struct TouchLog {
    /// The log (shared with the calibrations made from it, never copied per access).
    pub inner: Arc<tcpcal::touchlog::TouchLog>,
}

/// One value per row: a sequence of `n` (each converted with `str`) or one value for
/// every row.
fn labels(value: &Bound<'_, PyAny>, n: usize, argument: &str) -> PyResult<Vec<String>> {
    if value.is_instance_of::<PyString>() || value.extract::<i64>().is_ok() {
        return Ok(vec![value.str()?.to_string(); n]);
    }
    let mut out = Vec::with_capacity(n);
    for item in value
        .try_iter()
        .map_err(|_| usage(argument, "is neither a string nor a sequence"))?
    {
        out.push(item?.str()?.to_string());
    }
    if out.len() != n {
        return Err(usage(
            argument,
            format!("has {} values for {n} rows", out.len()),
        ));
    }
    Ok(out)
}

/// A table error at `row` (0-based) of a log built from arrays: line `row + 1`.
fn row_error(row: usize, column: &str, message: String) -> PyErr {
    crate::errors::to_py(Error::Table {
        file: PathBuf::new(),
        line: row as u64 + 1,
        column: Some(column.to_string()),
        message,
    })
}

/// Ball radii in mm as the `--ball-radius-mm` flag writes them: `1.0` or `main=1.0,…`.
pub fn ball_radius_flag(value: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    let Some(v) = value else { return Ok(None) };
    if v.is_none() {
        return Ok(None);
    }
    if let Ok(r) = v.extract::<f64>() {
        return Ok(Some(format!("{r:?}")));
    }
    let d = v.cast::<PyDict>().map_err(|_| {
        usage(
            "ball_radius_mm",
            "is neither a number nor a dict {stylus: radius_mm}",
        )
    })?;
    let mut items = Vec::new();
    for (k, r) in d.iter() {
        let r: f64 = r.extract().map_err(|_| {
            usage(
                "ball_radius_mm",
                format!("the radius of `{k}` is not a number"),
            )
        })?;
        items.push(format!("{}={r:?}", k.str()?));
    }
    Ok(Some(items.join(",")))
}

#[pymethods]
impl TouchLog {
    /// Reads a touch-log CSV (README: "File formats"), optionally a controller's own export
    /// (`controller="ur"`), with `columns={"x_mm": "PosX"}` mapping touch-log names onto the
    /// file's and `ignore_columns` skipped.
    #[staticmethod]
    #[pyo3(signature = (path, *, controller=None, columns=None, ignore_columns=None))]
    fn read(
        py: Python<'_>,
        path: PathBuf,
        controller: Option<&str>,
        columns: Option<std::collections::BTreeMap<String, String>>,
        ignore_columns: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let controller = match controller {
            Some(name) => Some(Controller::by_name(name).ok_or_else(|| {
                usage(
                    "controller",
                    format!(
                        "unknown controller `{name}` (known: {})",
                        Controller::known()
                    ),
                )
            })?),
            None => None,
        };
        let columns: Vec<String> = columns
            .unwrap_or_default()
            .into_iter()
            .map(|(n, s)| format!("{n}={s}"))
            .collect();
        let options =
            ReadOptions::from_flags(controller, &columns, &ignore_columns.unwrap_or_default())
                .or_raise()?;
        let log = py
            .detach(|| read_touch_log_with(&path, &options))
            .or_raise()?;
        Ok(TouchLog {
            inner: Arc::new(log),
        })
    }

    /// Builds a log from poses in memory, one row per touch: `stylus` and `group` (a
    /// sequence, or one value for every row), the flange position (`position_mm` or
    /// `position_m`, shape (n, 3)), the orientation (`rotation`, (n, 3, 3) matrices, or
    /// `orientation` numbers in `orientation_format`: abc, rpy, wpr, quaternion,
    /// abb-quaternion, euler-xyz, euler-zyz, rotvec, rotvec-deg, as the touch-log
    /// columns of that format), optional joints (`joints_deg` or `joints_rad`, (n, 6)),
    /// `kind` ("sphere" or "point") and `station`, and the radii in mm. Errors name the
    /// row as `line` (1-based).
    #[staticmethod]
    #[pyo3(signature = (stylus, group, *, position_mm=None, position_m=None, rotation=None,
        orientation=None, orientation_format="abc", joints_deg=None, joints_rad=None,
        kind=None, station=None, sphere_radius_mm=None, ball_radius_mm=None, source=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_arrays(
        py: Python<'_>,
        stylus: &Bound<'_, PyAny>,
        group: &Bound<'_, PyAny>,
        position_mm: Option<&Bound<'_, PyAny>>,
        position_m: Option<&Bound<'_, PyAny>>,
        rotation: Option<&Bound<'_, PyAny>>,
        orientation: Option<&Bound<'_, PyAny>>,
        orientation_format: &str,
        joints_deg: Option<&Bound<'_, PyAny>>,
        joints_rad: Option<&Bound<'_, PyAny>>,
        kind: Option<&Bound<'_, PyAny>>,
        station: Option<&Bound<'_, PyAny>>,
        sphere_radius_mm: Option<f64>,
        ball_radius_mm: Option<&Bound<'_, PyAny>>,
        source: Option<PathBuf>,
    ) -> PyResult<Self> {
        let (positions, scale, pos_name) = match (position_mm, position_m) {
            (Some(p), None) => (rows(py, p, 3, "position_mm")?, mm(1.0), "position_mm"),
            (None, Some(p)) => (rows(py, p, 3, "position_m")?, 1.0, "position_m"),
            _ => {
                return Err(usage(
                    "position_mm",
                    "give exactly one of position_mm= and position_m=",
                ));
            }
        };
        let n = positions.1;
        let rotations: Vec<Mat3> = match (rotation, orientation) {
            (Some(r), None) => {
                let (data, k, _) = matrices(py, r, "rotation")?;
                if k != n {
                    return Err(usage("rotation", format!("has {k} matrices for {n} rows")));
                }
                let mut out = Vec::with_capacity(n);
                for (i, m) in data.chunks_exact(9).enumerate() {
                    let r = Mat3::from_row_slice(m);
                    if !r.iter().all(|v| v.is_finite()) {
                        return Err(row_error(i, "rotation", "is not finite".into()));
                    }
                    let off = (r.transpose() * r - Mat3::identity()).norm();
                    if off > 1e-6 || r.determinant() <= 0.0 {
                        return Err(row_error(
                            i,
                            "rotation",
                            format!(
                                "is not a rotation matrix (|RᵀR − I| = {off:.3e}, det = {:.6})",
                                r.determinant()
                            ),
                        ));
                    }
                    out.push(r);
                }
                out
            }
            (None, Some(o)) => {
                let format = OrientationFormat::by_name(orientation_format).ok_or_else(|| {
                    usage(
                        "orientation_format",
                        format!(
                            "unknown orientation format `{orientation_format}` (known: {})",
                            OrientationFormat::ALL
                                .map(OrientationFormat::name)
                                .join(", ")
                        ),
                    )
                })?;
                let width = format.column_count();
                let (data, k, _) = rows(py, o, width, "orientation")?;
                if k != n {
                    return Err(usage(
                        "orientation",
                        format!("has {k} rows for {n} positions"),
                    ));
                }
                let columns = format.columns().join(",");
                let mut out = Vec::with_capacity(n);
                for (i, v) in data.chunks_exact(width).enumerate() {
                    if !v.iter().all(|x| x.is_finite()) {
                        return Err(row_error(i, &columns, "is not finite".into()));
                    }
                    let mut four = [0.0; 4];
                    four[..width].copy_from_slice(v);
                    let r = format.matrix(&four).ok_or_else(|| {
                        let norm = four.iter().map(|x| x * x).sum::<f64>().sqrt();
                        row_error(i, &columns, format!("quaternion norm {norm} is not 1"))
                    })?;
                    out.push(r);
                }
                out
            }
            _ => {
                return Err(usage(
                    "rotation",
                    "give exactly one of rotation= and orientation=",
                ));
            }
        };
        let joints: Option<Vec<[f64; 6]>> = match (joints_deg, joints_rad) {
            (None, None) => None,
            (Some(j), None) | (None, Some(j)) => {
                let name = if joints_deg.is_some() {
                    "joints_deg"
                } else {
                    "joints_rad"
                };
                let (data, k, _) = rows(py, j, 6, name)?;
                if k != n {
                    return Err(usage(name, format!("has {k} rows for {n} positions")));
                }
                let scale = if joints_deg.is_some() {
                    1f64.to_radians()
                } else {
                    1.0
                };
                let mut out = Vec::with_capacity(n);
                for (i, q) in data.chunks_exact(6).enumerate() {
                    if !q.iter().all(|x| x.is_finite()) {
                        return Err(row_error(i, name, "is not finite".into()));
                    }
                    out.push(std::array::from_fn(|a| q[a] * scale));
                }
                Some(out)
            }
            _ => {
                return Err(usage(
                    "joints_deg",
                    "give at most one of joints_deg= and joints_rad=",
                ));
            }
        };
        let styli = labels(stylus, n, "stylus")?;
        let groups = labels(group, n, "group")?;
        let kinds = match kind {
            Some(k) => labels(k, n, "kind")?,
            None => vec!["sphere".into(); n],
        };
        let stations = match station {
            Some(s) => labels(s, n, "station")?,
            None => vec![tcpcal::touchlog::DEFAULT_STATION.to_string(); n],
        };
        let mut builder = TouchLogBuilder::with_capacity(n);
        for i in 0..n {
            let p = &positions.0[3 * i..3 * i + 3];
            if !p.iter().all(|x| x.is_finite()) {
                return Err(row_error(i, pos_name, "is not finite".into()));
            }
            if styli[i].trim().is_empty() || groups[i].trim().is_empty() {
                let column = if styli[i].trim().is_empty() {
                    "stylus"
                } else {
                    "group"
                };
                return Err(row_error(i, column, "empty value".into()));
            }
            let kind = match kinds[i].as_str() {
                "sphere" => TouchKind::Sphere,
                "point" => TouchKind::Point,
                other => {
                    return Err(row_error(
                        i,
                        "kind",
                        format!("`{other}` is neither sphere nor point"),
                    ));
                }
            };
            let row = TouchRow {
                line: i as u64 + 1,
                joints: joints.as_ref().map(|j| j[i]),
                ..TouchRow::pose(Vec3::new(p[0], p[1], p[2]) * scale, rotations[i])
            };
            builder
                .push_at(&styli[i], &groups[i], &stations[i], kind, row)
                .map_err(|e| match e {
                    BuildError::MixedKinds { group, first } => row_error(
                        i,
                        "kind",
                        format!("group `{group}` started with {} rows", first.name()),
                    ),
                    BuildError::MixedStations { group, first, row } => row_error(
                        i,
                        "station",
                        format!("group `{group}` is at station `{first}`, this row at `{row}`"),
                    ),
                    BuildError::InconsistentExtras(c) => row_error(i, c, "missing value".into()),
                })?;
        }
        let mut log = builder
            .finish()
            .map_err(|e| row_error(0, "log", format!("{e:?}")))?;
        log.source = source.unwrap_or_default();
        tcpcal::commands::calibrate::apply_radius_flags(
            &mut log,
            sphere_radius_mm,
            ball_radius_flag(ball_radius_mm)?.as_deref(),
        )
        .or_raise()?;
        Ok(TouchLog {
            inner: Arc::new(log),
        })
    }

    /// The number of touches.
    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "TouchLog(source={:?}, touches={}, styli={:?}, groups={})",
            self.inner.source.display().to_string(),
            self.inner.len(),
            self.styli(),
            self.inner.groups.len()
        )
    }

    /// The file the log was read from (`""` for a log built from arrays).
    #[getter]
    fn source(&self) -> String {
        self.inner.source.display().to_string()
    }

    /// Stylus names in order of first appearance.
    #[getter]
    fn styli(&self) -> Vec<String> {
        self.inner.styli.iter().map(|s| s.name.clone()).collect()
    }

    /// Station names in order of first appearance.
    #[getter]
    fn stations(&self) -> Vec<String> {
        self.inner.stations.iter().map(|s| s.name.clone()).collect()
    }

    /// The sphere radius in mm, when stated.
    #[getter]
    fn sphere_radius_mm(&self) -> Option<f64> {
        self.inner.sphere_radius.map(to_mm)
    }

    /// Ball radius in mm per stylus, `{name: mm}` (`None` when unknown).
    #[getter]
    fn ball_radius_mm<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for s in &self.inner.styli {
            d.set_item(&s.name, s.ball_radius.map(to_mm))?;
        }
        Ok(d)
    }

    /// Each touch's line in its file (the row number, 1-based, for a log from arrays).
    #[getter]
    fn line<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<u64>> {
        numpy::PyArray1::from_slice(py, &self.inner.lines)
    }

    /// Each touch's stylus name.
    #[getter]
    fn stylus(&self) -> Vec<String> {
        self.per_touch(|g| self.inner.styli[g.stylus].name.clone())
    }

    /// Each touch's group label.
    #[getter]
    fn group(&self) -> Vec<String> {
        self.per_touch(|g| g.label.clone())
    }

    /// Each touch's station name.
    #[getter]
    fn station(&self) -> Vec<String> {
        self.per_touch(|g| self.inner.stations[g.station].name.clone())
    }

    /// Each touch's kind, "sphere" or "point".
    #[getter]
    fn kind(&self) -> Vec<String> {
        self.per_touch(|g| g.kind.name().to_string())
    }

    /// Flange positions in mm, shape (n, 3).
    #[getter]
    fn position_mm<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .inner
            .positions
            .iter()
            .flat_map(|p| [to_mm(p.x), to_mm(p.y), to_mm(p.z)])
            .collect();
        out(py, data, &[self.inner.len(), 3])
    }

    /// Flange positions in metres, shape (n, 3).
    #[getter]
    fn position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .inner
            .positions
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .collect();
        out(py, data, &[self.inner.len(), 3])
    }

    /// Flange orientations as rotation matrices, shape (n, 3, 3).
    #[getter]
    fn rotation<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let data = self
            .inner
            .rotations
            .iter()
            .flat_map(|r| (0..9).map(move |k| r[(k / 3, k % 3)]))
            .collect();
        out(py, data, &[self.inner.len(), 3, 3])
    }

    /// Flange orientations as the numbers of a touch-log format (`"abc"`: A, B, C in
    /// degrees; `"quaternion"`: qw, qx, qy, qz; …), shape (n, 3) or (n, 4).
    #[pyo3(signature = (format="abc"))]
    fn orientation<'py>(
        &self,
        py: Python<'py>,
        format: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let f = OrientationFormat::by_name(format)
            .ok_or_else(|| usage("format", format!("unknown orientation format `{format}`")))?;
        let w = f.column_count();
        let data = self
            .inner
            .rotations
            .iter()
            .flat_map(|r| f.values(r)[..w].to_vec())
            .collect();
        Ok(out(py, data, &[self.inner.len(), w]))
    }

    /// Joint angles in degrees, shape (n, 6), or `None` when the log has none.
    #[getter]
    fn joints_deg<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArrayDyn<f64>>> {
        let j = self.inner.joints.as_ref()?;
        Some(out(
            py,
            j.iter().flat_map(|q| q.map(f64::to_degrees)).collect(),
            &[j.len(), 6],
        ))
    }

    /// Joint angles in radians, shape (n, 6), or `None` when the log has none.
    #[getter]
    fn joints_rad<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArrayDyn<f64>>> {
        let j = self.inner.joints.as_ref()?;
        Some(out(
            py,
            j.iter().flat_map(|q| q.to_vec()).collect(),
            &[j.len(), 6],
        ))
    }

    /// Writes the log as a canonical touch-log CSV (atomically).
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let log = self.inner.clone();
        py.detach(|| tcpcal::touchlog::write_touch_log(&log, &path))
            .or_raise()
    }
}

impl TouchLog {
    /// One value per touch, from its group.
    fn per_touch<T>(&self, f: impl Fn(&tcpcal::touchlog::Group) -> T) -> Vec<T>
    where
        T: Clone,
    {
        let mut out = Vec::with_capacity(self.inner.len());
        for g in &self.inner.groups {
            let v = f(g);
            out.extend(std::iter::repeat_n(v, g.len()));
        }
        out
    }
}

/// Reads a touch-log CSV: the same as `TouchLog.read(path, ...)`.
#[pyfunction]
#[pyo3(signature = (path, *, controller=None, columns=None, ignore_columns=None))]
pub fn read_touch_log(
    py: Python<'_>,
    path: PathBuf,
    controller: Option<&str>,
    columns: Option<std::collections::BTreeMap<String, String>>,
    ignore_columns: Option<Vec<String>>,
) -> PyResult<TouchLog> {
    TouchLog::read(py, path, controller, columns, ignore_columns)
}
