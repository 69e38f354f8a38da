//! `Robot`: a robot model (URDF or a shipped name), its forward and inverse kinematics
//! as `tcpcal robot fk` / `robot ik` compute them, and `identify`.

use crate::arrays::{matrices, out, rows};
use crate::calibration::json_to_py;
use crate::errors::{OrRaise, to_py, usage};
use crate::touch_log::TouchLog;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use tcpcal::Error;
use tcpcal::commands::robot::{ik_solutions, load_robot};
use tcpcal::math::{Mat3, Vec3, abc_to_matrix, mm, to_mm};
use tcpcal::robot::{Joints, Pose};

/// A numpy array of `f64`.
type Array<'py> = Bound<'py, PyArrayDyn<f64>>;

/// A six-axis robot's nominal model.
#[pyclass(module = "tcpcal", name = "Robot", frozen)]
pub struct Robot {
    inner: Arc<tcpcal::robot::Robot>,
    source: String,
}

/// Joints in radians from exactly one of `joints_deg=` / `joints_rad=`: the rows and
/// whether one row was given as a 1-D array.
fn joints(
    py: Python<'_>,
    deg: Option<&Bound<'_, PyAny>>,
    rad: Option<&Bound<'_, PyAny>>,
    names: (&str, &str),
) -> PyResult<(Vec<Joints>, bool)> {
    let (value, name, scale) = match (deg, rad) {
        (Some(v), None) => (v, names.0, 1f64.to_radians()),
        (None, Some(v)) => (v, names.1, 1.0),
        _ => {
            return Err(usage(
                names.0,
                format!("give exactly one of {}= and {}=", names.0, names.1),
            ));
        }
    };
    let (data, _, single) = rows(py, value, 6, name)?;
    if let Some(v) = data.iter().find(|v| !v.is_finite()) {
        return Err(usage(name, format!("{v} is not a finite number")));
    }
    Ok((
        data.chunks_exact(6)
            .map(|q| Joints::from_fn(|i, _| q[i] * scale))
            .collect(),
        single,
    ))
}

#[pymethods]
impl Robot {
    /// Loads a robot from a URDF file, or a shipped robot by name (ur10e, ur5e,
    /// kr6_r900_sixx).
    #[staticmethod]
    fn load(py: Python<'_>, urdf: PathBuf) -> PyResult<Self> {
        let source = urdf.display().to_string();
        let robot = py.detach(|| load_robot(&urdf)).or_raise()?;
        Ok(Robot {
            inner: Arc::new(robot),
            source,
        })
    }

    /// The robot's name in its URDF.
    #[getter]
    fn name(&self) -> String {
        self.inner.model.name.clone()
    }

    /// The six joints' names.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.inner.model.joint_names.to_vec()
    }

    /// Joint limits in degrees, shape (6, 2): lower, upper.
    #[getter]
    fn joint_limits_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArrayDyn<f64>> {
        let c = &self.inner.nominal;
        let data = (0..6)
            .flat_map(|i| [c.lower_rad[i].to_degrees(), c.upper_rad[i].to_degrees()])
            .collect();
        out(py, data, &[6, 2])
    }

    /// Forward kinematics of the nominal model: the flange pose in the base frame for
    /// joints (`joints_deg=` or `joints_rad=`, shape (6,) or (n, 6)). Returns
    /// `(position_mm, rotation)`: shapes (3,), (3, 3), or (n, 3), (n, 3, 3).
    #[pyo3(signature = (*, joints_deg=None, joints_rad=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        joints_deg: Option<&Bound<'py, PyAny>>,
        joints_rad: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Array<'py>, Array<'py>)> {
        let (qs, single) = joints(py, joints_deg, joints_rad, ("joints_deg", "joints_rad"))?;
        let robot = self.inner.clone();
        let poses: Vec<Pose> = py.detach(|| qs.iter().map(|q| robot.nominal.forward(q)).collect());
        let p = poses
            .iter()
            .flat_map(|f| {
                [
                    to_mm(f.translation.x),
                    to_mm(f.translation.y),
                    to_mm(f.translation.z),
                ]
            })
            .collect();
        let r = poses
            .iter()
            .flat_map(|f| (0..9).map(move |k| f.rotation[(k / 3, k % 3)]))
            .collect();
        let n = poses.len();
        if single {
            Ok((out(py, p, &[3]), out(py, r, &[3, 3])))
        } else {
            Ok((out(py, p, &[n, 3]), out(py, r, &[n, 3, 3])))
        }
    }

    /// Inverse kinematics of the nominal model for one flange pose: the position
    /// (`position_mm=` or `position_m=`, shape (3,)) and the orientation (`rotation=`, a
    /// 3×3 matrix, or `abc_deg=`, KUKA A, B, C in degrees). Returns
    /// `(solutions_deg, solver)`: every closed-form branch within the joint limits for a UR
    /// (nearest `seed_deg=` / `seed_rad=` first), else the damped least-squares solution
    /// from the seed; shape (k, 6).
    #[pyo3(signature = (*, position_mm=None, position_m=None, rotation=None, abc_deg=None, seed_deg=None, seed_rad=None))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        position_mm: Option<&Bound<'py, PyAny>>,
        position_m: Option<&Bound<'py, PyAny>>,
        rotation: Option<&Bound<'py, PyAny>>,
        abc_deg: Option<&Bound<'py, PyAny>>,
        seed_deg: Option<&Bound<'py, PyAny>>,
        seed_rad: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Bound<'py, PyArrayDyn<f64>>, &'static str)> {
        let position = match (position_mm, position_m) {
            (Some(p), None) => rows(py, p, 3, "position_mm")?
                .0
                .iter()
                .map(|v| mm(*v))
                .collect::<Vec<_>>(),
            (None, Some(p)) => rows(py, p, 3, "position_m")?.0,
            _ => {
                return Err(usage(
                    "position_mm",
                    "give exactly one of position_mm= and position_m=",
                ));
            }
        };
        if position.len() != 3 || !position.iter().all(|v| v.is_finite()) {
            return Err(usage("position_mm", "needs one finite position (x, y, z)"));
        }
        let r = match (rotation, abc_deg) {
            (Some(r), None) => {
                let (m, k, _) = matrices(py, r, "rotation")?;
                if k != 1 {
                    return Err(usage("rotation", "needs one 3×3 matrix"));
                }
                Mat3::from_row_slice(&m)
            }
            (None, Some(a)) => {
                let (v, k, _) = rows(py, a, 3, "abc_deg")?;
                if k != 1 {
                    return Err(usage("abc_deg", "needs one A, B, C triple"));
                }
                abc_to_matrix(v[0].to_radians(), v[1].to_radians(), v[2].to_radians())
            }
            _ => {
                return Err(usage(
                    "rotation",
                    "give exactly one of rotation= and abc_deg=",
                ));
            }
        };
        let seed = if seed_deg.is_none() && seed_rad.is_none() {
            Joints::zeros()
        } else {
            let (s, _) = joints(py, seed_deg, seed_rad, ("seed_deg", "seed_rad"))?;
            if s.len() != 1 {
                return Err(usage("seed_deg", "needs one row of six joints"));
            }
            s[0]
        };
        let target = Pose::new(r, Vec3::new(position[0], position[1], position[2]));
        let robot = self.inner.clone();
        let (solver, solutions) =
            py.detach(|| ik_solutions(&robot, &target, &seed))
                .map_err(|e| {
                    to_py(Error::Pose {
                        pose: format!(
                            "position_mm = [{:.3}, {:.3}, {:.3}]",
                            to_mm(position[0]),
                            to_mm(position[1]),
                            to_mm(position[2])
                        ),
                        message: format!("{}: robot `{}`: {e}", self.source, self.inner.model.name),
                    })
                })?;
        let k = solutions.len();
        let data = solutions
            .iter()
            .flat_map(|q| (0..6).map(move |i| q[i].to_degrees()))
            .collect();
        Ok((out(py, data, &[k, 6]), solver))
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, source={:?})",
            self.inner.model.name, self.source
        )
    }
}

/// Identifies the robot's kinematic errors, every stylus's TCP and every station's
/// sphere centre from a log with joints, as `tcpcal identify --json` does; returns its
/// JSON as a dict. `radius`: "free" (estimate ρ) or "nominal". The GIL is released
/// while it runs.
#[pyfunction]
#[pyo3(signature = (log, robot, *, radius="free"))]
pub fn identify<'py>(
    py: Python<'py>,
    log: &TouchLog,
    robot: &Robot,
    radius: &str,
) -> PyResult<Bound<'py, PyAny>> {
    use tcpcal::identification::RadiusMode;
    let mode = match radius {
        "free" => RadiusMode::Free,
        "nominal" => RadiusMode::Nominal,
        other => {
            return Err(usage(
                "radius",
                format!("`{other}` is neither free nor nominal"),
            ));
        }
    };
    let input = log.inner.clone();
    let model = robot.inner.clone();
    let value = py
        .detach(|| {
            tcpcal::api::identify_log(&input, &model, mode).map(|(id, problem, warnings)| {
                tcpcal::report::identification_json::identification_json(
                    &id,
                    &problem,
                    &input.source.display().to_string(),
                    &robot.source,
                    &warnings,
                )
            })
        })
        .or_raise()?;
    json_to_py(py, &value)
}
