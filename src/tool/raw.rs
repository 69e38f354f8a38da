//! The tool file as written (serde, millimetres) and its validation into [`ToolBody`] and
//! [`Stylus`] (metres).

use super::{MAX_TOOL_EXTENT_MM, Stylus, ToolBody, ToolShape};
use crate::math::{Vec3, mm};
use serde::Deserialize;

/// A tool file as written: every length in millimetres.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTool {
    pub name: String,
    #[serde(default)]
    pub body: Vec<RawBody>,
    #[serde(default)]
    pub stylus: Vec<RawStylus>,
}

/// One `[[body]]`; which of the optional keys are required depends on `shape`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBody {
    pub name: String,
    shape: String,
    from_mm: Option<[f64; 3]>,
    to_mm: Option<[f64; 3]>,
    radius_mm: Option<f64>,
    center_mm: Option<[f64; 3]>,
    half_extents_mm: Option<[f64; 3]>,
}

/// One `[[stylus]]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStylus {
    pub name: String,
    ball_center_mm: [f64; 3],
    ball_radius_mm: f64,
    stem_from_mm: [f64; 3],
    stem_radius_mm: f64,
    #[serde(default)]
    tolerance_mm: Option<f64>,
}

/// What is wrong with one key of a tool file (`body[2].radius_mm`), before the file name
/// is attached.
pub(super) struct KeyError {
    pub key: String,
    pub message: String,
}

fn vec_mm3(v: [f64; 3]) -> Vec3 {
    Vec3::new(mm(v[0]), mm(v[1]), mm(v[2]))
}

/// Finite and within 2 m of the flange: anything larger is a typo (wrong unit).
fn finite3(v: [f64; 3]) -> bool {
    v.iter()
        .all(|x| x.is_finite() && x.abs() <= MAX_TOOL_EXTENT_MM)
}

fn positive(x: f64) -> bool {
    x.is_finite() && x > 0.0 && x <= MAX_TOOL_EXTENT_MM
}

impl RawBody {
    /// Validates body number `index` of the file, whose name must not be in `taken`.
    ///
    /// # Errors
    /// The first key that is missing, does not apply to the shape, is out of range, or a
    /// name used twice.
    pub fn validate(&self, index: usize, taken: &[&str]) -> Result<ToolBody, KeyError> {
        let shape = self.shape(index)?;
        if taken.contains(&self.name.as_str()) {
            return Err(self.error(index, "name", format!("`{}` is used twice", self.name)));
        }
        Ok(ToolBody {
            name: self.name.clone(),
            shape,
        })
    }

    fn shape(&self, i: usize) -> Result<ToolShape, KeyError> {
        Ok(match self.shape.as_str() {
            "cylinder" | "capsule" => {
                self.unused(i, self.center_mm.is_some(), "center_mm")?;
                self.unused(i, self.half_extents_mm.is_some(), "half_extents_mm")?;
                let (from, to, radius) = (
                    self.need3(i, self.from_mm, "from_mm")?,
                    self.need3(i, self.to_mm, "to_mm")?,
                    self.need_radius(i)?,
                );
                if (to - from).norm() < 1e-9 {
                    return Err(self.error(i, "to_mm", "must differ from from_mm".into()));
                }
                if self.shape == "cylinder" {
                    ToolShape::Cylinder { from, to, radius }
                } else {
                    ToolShape::Capsule { from, to, radius }
                }
            }
            "box" => {
                self.unused(i, self.from_mm.is_some(), "from_mm")?;
                self.unused(i, self.to_mm.is_some(), "to_mm")?;
                self.unused(i, self.radius_mm.is_some(), "radius_mm")?;
                let half_extents = self.need3(i, self.half_extents_mm, "half_extents_mm")?;
                if half_extents.iter().any(|h| *h <= 0.0) {
                    return Err(self.error(i, "half_extents_mm", "must all be > 0".into()));
                }
                ToolShape::Cuboid {
                    center: self.need3(i, self.center_mm, "center_mm")?,
                    half_extents,
                }
            }
            "sphere" => {
                self.unused(i, self.from_mm.is_some(), "from_mm")?;
                self.unused(i, self.to_mm.is_some(), "to_mm")?;
                self.unused(i, self.half_extents_mm.is_some(), "half_extents_mm")?;
                ToolShape::Sphere {
                    center: self.need3(i, self.center_mm, "center_mm")?,
                    radius: self.need_radius(i)?,
                }
            }
            other => {
                return Err(self.error(
                    i,
                    "shape",
                    format!("unknown shape `{other}` (cylinder, capsule, box or sphere)"),
                ));
            }
        })
    }

    fn error(&self, i: usize, key: &str, message: String) -> KeyError {
        KeyError {
            key: format!("body[{i}].{key}"),
            message,
        }
    }

    /// A point or size the shape requires, converted to metres.
    fn need3(&self, i: usize, v: Option<[f64; 3]>, key: &str) -> Result<Vec3, KeyError> {
        match v {
            Some(v) if finite3(v) => Ok(vec_mm3(v)),
            Some(_) => Err(self.error(
                i,
                key,
                format!("must be finite and within ±{MAX_TOOL_EXTENT_MM} mm"),
            )),
            None => Err(self.error(i, key, format!("is required for shape `{}`", self.shape))),
        }
    }

    /// The radius the shape requires, converted to metres.
    fn need_radius(&self, i: usize) -> Result<f64, KeyError> {
        match self.radius_mm {
            Some(r) if positive(r) => Ok(mm(r)),
            Some(r) => Err(self.error(
                i,
                "radius_mm",
                format!("must be > 0 and ≤ {MAX_TOOL_EXTENT_MM} (got {r})"),
            )),
            None => Err(self.error(
                i,
                "radius_mm",
                format!("is required for shape `{}`", self.shape),
            )),
        }
    }

    /// An error when a key that the shape does not use is `present`.
    fn unused(&self, i: usize, present: bool, key: &str) -> Result<(), KeyError> {
        if present {
            Err(self.error(i, key, format!("does not apply to shape `{}`", self.shape)))
        } else {
            Ok(())
        }
    }
}

impl RawStylus {
    /// Validates stylus number `index` of the file, whose name must be non-empty and not
    /// in `taken`.
    ///
    /// # Errors
    /// The first key that is out of range, a stem not thinner than its ball or starting
    /// inside it, or a name that is empty or used twice.
    pub fn validate(&self, index: usize, taken: &[&str]) -> Result<Stylus, KeyError> {
        let error = |k: &str, message: String| KeyError {
            key: format!("stylus[{index}].{k}"),
            message,
        };
        for (k, v) in [
            ("ball_center_mm", self.ball_center_mm),
            ("stem_from_mm", self.stem_from_mm),
        ] {
            if !finite3(v) {
                return Err(error(
                    k,
                    format!("must be finite and within ±{MAX_TOOL_EXTENT_MM} mm"),
                ));
            }
        }
        for (k, v) in [
            ("ball_radius_mm", self.ball_radius_mm),
            ("stem_radius_mm", self.stem_radius_mm),
        ] {
            if !positive(v) {
                return Err(error(
                    k,
                    format!("must be > 0 and ≤ {MAX_TOOL_EXTENT_MM} (got {v})"),
                ));
            }
        }
        if self.stem_radius_mm >= self.ball_radius_mm {
            return Err(error(
                "stem_radius_mm",
                format!(
                    "{} must be smaller than ball_radius_mm {}",
                    self.stem_radius_mm, self.ball_radius_mm
                ),
            ));
        }
        if let Some(t) = self.tolerance_mm {
            if !positive(t) {
                return Err(error(
                    "tolerance_mm",
                    format!("must be > 0 and ≤ {MAX_TOOL_EXTENT_MM} (got {t})"),
                ));
            }
        }
        if self.name.is_empty() || taken.contains(&self.name.as_str()) {
            return Err(error(
                "name",
                format!("`{}` is empty or used twice", self.name),
            ));
        }
        let stylus = Stylus {
            name: self.name.clone(),
            ball_center: vec_mm3(self.ball_center_mm),
            ball_radius: mm(self.ball_radius_mm),
            stem_from: vec_mm3(self.stem_from_mm),
            stem_radius: mm(self.stem_radius_mm),
            tolerance: self.tolerance_mm.map(mm),
        };
        if (stylus.ball_center - stylus.stem_from).norm() <= stylus.ball_radius {
            return Err(error(
                "stem_from_mm",
                "the stem must start outside the ball".into(),
            ));
        }
        Ok(stylus)
    }
}
