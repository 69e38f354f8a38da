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
//! tolerance_mm = 1.0                           # optional: `calibrate --tool` warns beyond it
//! ```

mod raw;

use crate::error::{Error, Result};
use crate::math::Vec3;
use raw::{KeyError, RawTool};
use std::path::{Path, PathBuf};

/// A rigid shape of the tool, flange frame, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ToolShape {
    /// A cylinder between two points.
    Cylinder {
        /// One end of the axis, flange frame, metres.
        from: Vec3,
        /// The other end of the axis (differs from `from`), metres.
        to: Vec3,
        /// Radius, metres.
        radius: f64,
    },
    /// A capsule (a segment swept by a ball).
    Capsule {
        /// One end of the segment, flange frame, metres.
        from: Vec3,
        /// The other end of the segment (differs from `from`), metres.
        to: Vec3,
        /// Radius of the swept ball, metres.
        radius: f64,
    },
    /// A box aligned with the flange axes.
    Cuboid {
        /// Centre, flange frame, metres.
        center: Vec3,
        /// Half-extents along flange x, y, z, metres (each > 0).
        half_extents: Vec3,
    },
    /// A sphere.
    Sphere {
        /// Centre, flange frame, metres.
        center: Vec3,
        /// Radius, metres.
        radius: f64,
    },
}

/// A named rigid shape of the tool (probe body, extensions, star hubs).
#[derive(Debug, Clone, PartialEq)]
pub struct ToolBody {
    /// Its name (unique among bodies and styli), reported when it touches something.
    pub name: String,
    /// Its shape in the flange frame.
    pub shape: ToolShape,
}

/// One stylus: a ruby ball on a stem. Its ball centre is the stylus's TCP.
#[derive(Debug, Clone, PartialEq)]
pub struct Stylus {
    /// Its name (`main`, `upper`, `lower`, …), non-empty and unique in the tool; touch
    /// logs and scenarios refer to the stylus by it.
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
    /// How far a calibrated TCP may lie from [`Stylus::ball_center`] before
    /// `calibrate --tool` warns (`tolerance_mm`, optional), metres; `None`: that check is
    /// skipped for this stylus (the swapped-stylus check still runs).
    pub tolerance: Option<f64>,
}

/// A multi-stylus probe.
#[derive(Debug, Clone, PartialEq)]
pub struct Tool {
    /// The tool's name, as in the file's `name` key.
    pub name: String,
    /// Rigid shapes other than the styli, in file order (may be empty).
    pub bodies: Vec<ToolBody>,
    /// The styli in file order (at least one); stylus indices elsewhere index this.
    pub styli: Vec<Stylus>,
}

/// The largest coordinate or size a tool file may use, millimetres.
pub const MAX_TOOL_EXTENT_MM: f64 = 2000.0;

impl Tool {
    /// Reads a tool file.
    ///
    /// # Errors
    /// [`Error::Io`] when it cannot be read, [`Error::Config`] naming the file and key
    /// when a value is missing, unknown, or out of range.
    pub fn load(path: &Path) -> Result<Tool> {
        let text = crate::io::read_to_string(path, "cannot read the tool file")?;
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
        let err = |e: KeyError| Error::Config {
            file: PathBuf::from(file),
            key: Some(e.key),
            message: e.message,
        };
        let mut names: Vec<&str> = Vec::new();
        let mut bodies = Vec::new();
        for (i, b) in raw.body.iter().enumerate() {
            bodies.push(b.validate(i, &names).map_err(err)?);
            names.push(&b.name);
        }
        if raw.stylus.is_empty() {
            return Err(err(KeyError {
                key: "stylus".into(),
                message: "the tool needs at least one [[stylus]]".into(),
            }));
        }
        let mut styli = Vec::new();
        for (i, s) in raw.stylus.iter().enumerate() {
            styli.push(s.validate(i, &names).map_err(err)?);
            names.push(&s.name);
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
