//! What every part's validation shares: the file (for messages), its text (to find the
//! line of a key) and the checks of one number.

use crate::error::{Error, Result};
use crate::math::{Vec3, vec_mm};
use crate::tool::Tool;
use std::path::Path;

/// The file being validated.
#[derive(Debug, Clone, Copy)]
pub struct Ctx<'a> {
    /// The file's text (may be empty): where the line of a bad key is looked up.
    pub text: &'a str,
    /// The file, named in every message and anchoring relative paths.
    pub path: &'a Path,
}

impl Ctx<'_> {
    /// An [`Error::Config`] naming `key` and, when it is written in the file, its line.
    pub fn bad(&self, key: &str, message: String) -> Error {
        let line = super::line_of_key(self.text, key)
            .map(|l| format!("line {l}: "))
            .unwrap_or_default();
        Error::Config {
            file: self.path.to_path_buf(),
            key: Some(key.to_string()),
            message: format!("{line}{message}"),
        }
    }

    /// `v` when it is finite.
    pub fn finite(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.bad(key, format!("{v} is not a finite number")))
        }
    }

    /// `v` when it is finite and positive.
    pub fn positive(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.bad(key, format!("{v} must be positive")))
        }
    }

    /// `v` when it is finite and zero or positive.
    pub fn non_negative(&self, key: &str, v: f64) -> Result<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.bad(key, format!("{v} must be zero or positive")))
        }
    }

    /// A point in millimetres, in metres, when its coordinates are finite.
    pub fn vec3_mm(&self, key: &str, v: [f64; 3]) -> Result<Vec3> {
        for x in v {
            self.finite(key, x)?;
        }
        Ok(vec_mm(v[0], v[1], v[2]))
    }

    /// The index of the tool's stylus `name`, named under `key`.
    pub fn stylus(&self, tool: &Tool, key: &str, name: &str) -> Result<usize> {
        tool.stylus(name).map(|(k, _)| k).ok_or_else(|| {
            self.bad(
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
    }
}
