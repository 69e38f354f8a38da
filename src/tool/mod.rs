//! The probe on the flange: its body shapes and its styli (stem and ruby ball each), all
//! in the flange frame, read from a TOML tool file with units in every key.
//!
//! ```toml
//! name = "paper_probe"
//!
//! [[body]]                      # rigid shapes of the probe and its fixtures
//! name = "probe_body"
//! shape = "cylinder"            # cylinder | capsule (from_mm, to_mm, radius_mm)
//! from_mm = [0.0, 0.0, 0.0]     # box (center_mm, half_extents_mm; flange-aligned)
//! to_mm = [0.0, 0.0, 80.0]      # sphere (center_mm, radius_mm)
//! radius_mm = 12.5
//!
//! [[stylus]]
//! name = "main"
//! ball_center_mm = [-1.870, -0.023, 389.313]   # the TCP
//! ball_radius_mm = 3.0
//! stem_from_mm = [0.0, 0.0, 80.0]              # the stem runs from here to the ball centre
//! stem_radius_mm = 2.0
//! ```

use crate::error::{Error, Result};
use crate::math::{Vec3, mm};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A rigid shape of the tool, flange frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ToolShape {
    /// A cylinder between two points.
    Cylinder {
        /// One end of the axis.
        from: Vec3,
        /// The other end.
        to: Vec3,
        /// Radius.
        radius: f64,
    },
    /// A capsule (a segment swept by a ball).
    Capsule {
        /// One end of the segment.
        from: Vec3,
        /// The other end.
        to: Vec3,
        /// Radius.
        radius: f64,
    },
    /// A box aligned with the flange axes.
    Cuboid {
        /// Centre.
        center: Vec3,
        /// Half-extents along flange x, y, z.
        half_extents: Vec3,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f64,
    },
}

/// A named rigid shape of the tool (probe body, extensions, star hubs).
#[derive(Debug, Clone, PartialEq)]
pub struct ToolBody {
    /// Its name, used when it touches something.
    pub name: String,
    /// Its shape in the flange frame.
    pub shape: ToolShape,
}

/// One stylus: a ruby ball on a stem. Its ball centre is the stylus's TCP.
#[derive(Debug, Clone, PartialEq)]
pub struct Stylus {
    /// Its name (`main`, `upper`, `lower`, …).
    pub name: String,
    /// The ball centre (the TCP `t_k`), flange frame, metres.
    pub ball_center: Vec3,
    /// Ball radius, metres.
    pub ball_radius: f64,
    /// Where the stem starts (on the body or a hub), flange frame, metres. The stem is a
    /// capsule from here to the ball centre.
    pub stem_from: Vec3,
    /// Stem radius, metres (smaller than the ball's).
    pub stem_radius: f64,
}

/// A multi-stylus probe.
#[derive(Debug, Clone, PartialEq)]
pub struct Tool {
    /// The tool's name.
    pub name: String,
    /// Rigid shapes other than the styli.
    pub bodies: Vec<ToolBody>,
    /// The styli.
    pub styli: Vec<Stylus>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTool {
    name: String,
    #[serde(default)]
    body: Vec<RawBody>,
    #[serde(default)]
    stylus: Vec<RawStylus>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    name: String,
    shape: String,
    from_mm: Option<[f64; 3]>,
    to_mm: Option<[f64; 3]>,
    radius_mm: Option<f64>,
    center_mm: Option<[f64; 3]>,
    half_extents_mm: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStylus {
    name: String,
    ball_center_mm: [f64; 3],
    ball_radius_mm: f64,
    stem_from_mm: [f64; 3],
    stem_radius_mm: f64,
}

/// The largest coordinate or size a tool file may use, millimetres.
pub const MAX_TOOL_EXTENT_MM: f64 = 2000.0;

fn vec_mm3(v: [f64; 3]) -> Vec3 {
    Vec3::new(mm(v[0]), mm(v[1]), mm(v[2]))
}

impl Tool {
    /// Reads a tool file.
    ///
    /// # Errors
    /// [`Error::Io`] when it cannot be read, [`Error::Config`] naming the file and key
    /// when a value is missing, unknown, or out of range.
    pub fn load(path: &Path) -> Result<Tool> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            action: "cannot read the tool file",
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parses a tool file's text; `file` names it in errors.
    ///
    /// # Errors
    /// [`Error::Config`] naming the file and key.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Tool> {
        let raw: RawTool = toml::from_str(text).map_err(|e| Error::Config {
            file: file.to_path_buf(),
            key: None,
            message: e.to_string().trim_end().to_string(),
        })?;
        let err = |key: String, message: String| Error::Config {
            file: PathBuf::from(file),
            key: Some(key),
            message,
        };
        // Finite and within 2 m of the flange: anything larger is a typo (wrong unit).
        let finite3 = |v: [f64; 3]| {
            v.iter()
                .all(|x| x.is_finite() && x.abs() <= MAX_TOOL_EXTENT_MM)
        };
        let positive = |x: f64| x.is_finite() && x > 0.0 && x <= MAX_TOOL_EXTENT_MM;
        let mut names: Vec<&str> = Vec::new();
        let mut bodies = Vec::new();
        for (i, b) in raw.body.iter().enumerate() {
            let key = |k: &str| format!("body[{i}].{k}");
            let need3 = |v: Option<[f64; 3]>, k: &str| -> Result<Vec3> {
                match v {
                    Some(v) if finite3(v) => Ok(vec_mm3(v)),
                    Some(_) => Err(err(
                        key(k),
                        format!("must be finite and within ±{MAX_TOOL_EXTENT_MM} mm"),
                    )),
                    None => Err(err(key(k), format!("is required for shape `{}`", b.shape))),
                }
            };
            let need_radius = || -> Result<f64> {
                match b.radius_mm {
                    Some(r) if positive(r) => Ok(mm(r)),
                    Some(r) => Err(err(
                        key("radius_mm"),
                        format!("must be > 0 and ≤ {MAX_TOOL_EXTENT_MM} (got {r})"),
                    )),
                    None => Err(err(
                        key("radius_mm"),
                        format!("is required for shape `{}`", b.shape),
                    )),
                }
            };
            let unused = |present: bool, k: &str| -> Result<()> {
                if present {
                    Err(err(
                        key(k),
                        format!("does not apply to shape `{}`", b.shape),
                    ))
                } else {
                    Ok(())
                }
            };
            let shape = match b.shape.as_str() {
                "cylinder" | "capsule" => {
                    unused(b.center_mm.is_some(), "center_mm")?;
                    unused(b.half_extents_mm.is_some(), "half_extents_mm")?;
                    let (from, to, radius) = (
                        need3(b.from_mm, "from_mm")?,
                        need3(b.to_mm, "to_mm")?,
                        need_radius()?,
                    );
                    if (to - from).norm() < 1e-9 {
                        return Err(err(key("to_mm"), "must differ from from_mm".into()));
                    }
                    if b.shape == "cylinder" {
                        ToolShape::Cylinder { from, to, radius }
                    } else {
                        ToolShape::Capsule { from, to, radius }
                    }
                }
                "box" => {
                    unused(b.from_mm.is_some(), "from_mm")?;
                    unused(b.to_mm.is_some(), "to_mm")?;
                    unused(b.radius_mm.is_some(), "radius_mm")?;
                    let half_extents = need3(b.half_extents_mm, "half_extents_mm")?;
                    if half_extents.iter().any(|h| *h <= 0.0) {
                        return Err(err(key("half_extents_mm"), "must all be > 0".into()));
                    }
                    ToolShape::Cuboid {
                        center: need3(b.center_mm, "center_mm")?,
                        half_extents,
                    }
                }
                "sphere" => {
                    unused(b.from_mm.is_some(), "from_mm")?;
                    unused(b.to_mm.is_some(), "to_mm")?;
                    unused(b.half_extents_mm.is_some(), "half_extents_mm")?;
                    ToolShape::Sphere {
                        center: need3(b.center_mm, "center_mm")?,
                        radius: need_radius()?,
                    }
                }
                other => {
                    return Err(err(
                        key("shape"),
                        format!("unknown shape `{other}` (cylinder, capsule, box or sphere)"),
                    ));
                }
            };
            if names.contains(&b.name.as_str()) {
                return Err(err(key("name"), format!("`{}` is used twice", b.name)));
            }
            names.push(&b.name);
            bodies.push(ToolBody {
                name: b.name.clone(),
                shape,
            });
        }
        if raw.stylus.is_empty() {
            return Err(err(
                "stylus".into(),
                "the tool needs at least one [[stylus]]".into(),
            ));
        }
        let mut styli = Vec::new();
        for (i, s) in raw.stylus.iter().enumerate() {
            let key = |k: &str| format!("stylus[{i}].{k}");
            for (k, v) in [
                ("ball_center_mm", s.ball_center_mm),
                ("stem_from_mm", s.stem_from_mm),
            ] {
                if !finite3(v) {
                    return Err(err(
                        key(k),
                        format!("must be finite and within ±{MAX_TOOL_EXTENT_MM} mm"),
                    ));
                }
            }
            for (k, v) in [
                ("ball_radius_mm", s.ball_radius_mm),
                ("stem_radius_mm", s.stem_radius_mm),
            ] {
                if !positive(v) {
                    return Err(err(
                        key(k),
                        format!("must be > 0 and ≤ {MAX_TOOL_EXTENT_MM} (got {v})"),
                    ));
                }
            }
            if s.stem_radius_mm >= s.ball_radius_mm {
                return Err(err(
                    key("stem_radius_mm"),
                    format!(
                        "{} must be smaller than ball_radius_mm {}",
                        s.stem_radius_mm, s.ball_radius_mm
                    ),
                ));
            }
            if s.name.is_empty() || names.contains(&s.name.as_str()) {
                return Err(err(
                    key("name"),
                    format!("`{}` is empty or used twice", s.name),
                ));
            }
            names.push(&s.name);
            let stylus = Stylus {
                name: s.name.clone(),
                ball_center: vec_mm3(s.ball_center_mm),
                ball_radius: mm(s.ball_radius_mm),
                stem_from: vec_mm3(s.stem_from_mm),
                stem_radius: mm(s.stem_radius_mm),
            };
            if (stylus.ball_center - stylus.stem_from).norm() <= stylus.ball_radius {
                return Err(err(
                    key("stem_from_mm"),
                    "the stem must start outside the ball".into(),
                ));
            }
            styli.push(stylus);
        }
        Ok(Tool {
            name: raw.name,
            bodies,
            styli,
        })
    }

    /// The stylus called `name` and its index.
    pub fn stylus(&self, name: &str) -> Option<(usize, &Stylus)> {
        self.styli.iter().enumerate().find(|(_, s)| s.name == name)
    }
}
