//! The scene as people write it (millimetres in every key, every key optional with the
//! paper's default), and its conversion to [`SceneConfig`].
//!
//! ```toml
//! [scene]
//! sphere_center_mm = [245.1135, 907.839, 284.0553]
//! sphere_radius_mm = 12.5
//! sphere_form_error = { amplitude_um = 0.1, lobes = 3 }
//! stem_radius_mm = 5.0
//! base_radius_mm = 30.0
//! base_height_mm = 40.0
//! pin_tip_mm = [450.0, 700.0, 250.0]
//! pin_radius_mm = 3.0
//! table_top_z_mm = 0.0
//! table_center_xy_mm = [300.0, 500.0]
//! table_half_extents_xy_mm = [1000.0, 1200.0]
//! table_thickness_mm = 50.0
//! ```

use super::scene::{FormError, SceneConfig};
use crate::error::{Error, Result};
use crate::math::{Vec3, mm};
use serde::Deserialize;
use std::path::Path;

/// The form error as written: amplitude in micrometres.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FormErrorFile {
    /// Peak radial deviation, micrometres.
    pub amplitude_um: f64,
    /// Lobes around the z axis (≥ 1).
    pub lobes: u32,
}

/// The `[scene]` table of a scenario; every key defaults to [`SceneConfig::paper`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Calibration sphere centre, base frame, mm.
    pub sphere_center_mm: Option<[f64; 3]>,
    /// Calibration sphere radius, mm.
    pub sphere_radius_mm: Option<f64>,
    /// Optional form error of the sphere.
    pub sphere_form_error: Option<FormErrorFile>,
    /// Radius of the sphere's stem, mm.
    pub stem_radius_mm: Option<f64>,
    /// Radius of the sphere's base, mm.
    pub base_radius_mm: Option<f64>,
    /// Height of the sphere's base, mm.
    pub base_height_mm: Option<f64>,
    /// The pin's tip, base frame, mm.
    pub pin_tip_mm: Option<[f64; 3]>,
    /// The pin's radius, mm.
    pub pin_radius_mm: Option<f64>,
    /// Table top height, mm.
    pub table_top_z_mm: Option<f64>,
    /// Centre of the table top in x, y, mm.
    pub table_center_xy_mm: Option<[f64; 2]>,
    /// Half-extents of the table top in x, y, mm.
    pub table_half_extents_xy_mm: Option<[f64; 2]>,
    /// Table thickness, mm.
    pub table_thickness_mm: Option<f64>,
}

fn v3(v: [f64; 3]) -> Vec3 {
    Vec3::new(mm(v[0]), mm(v[1]), mm(v[2]))
}

impl SceneFile {
    /// The validated scene; `file` and `key` (the table's dotted key, e.g. `scene`) name it
    /// in errors.
    ///
    /// # Errors
    /// [`Error::Config`] when a value is not finite or the geometry is impossible.
    pub fn to_config(&self, file: &Path, key: &str) -> Result<SceneConfig> {
        let d = SceneConfig::paper();
        let finite = self
            .sphere_center_mm
            .iter()
            .chain(self.pin_tip_mm.iter())
            .flatten()
            .chain(self.table_center_xy_mm.iter().flatten())
            .chain(self.table_half_extents_xy_mm.iter().flatten())
            .chain(
                [
                    self.sphere_radius_mm,
                    self.stem_radius_mm,
                    self.base_radius_mm,
                    self.base_height_mm,
                    self.pin_radius_mm,
                    self.table_top_z_mm,
                    self.table_thickness_mm,
                ]
                .iter()
                .flatten(),
            )
            .all(|v| v.is_finite());
        let fail = |message: String| Error::Config {
            file: file.to_path_buf(),
            key: Some(key.to_string()),
            message,
        };
        if !finite {
            return Err(fail("every value must be a finite number".into()));
        }
        let config = SceneConfig {
            sphere_center: self.sphere_center_mm.map_or(d.sphere_center, v3),
            sphere_radius: self.sphere_radius_mm.map_or(d.sphere_radius, mm),
            sphere_form_error: self.sphere_form_error.map(|f| FormError {
                amplitude_m: f.amplitude_um * 1e-6,
                lobes: f.lobes,
            }),
            stem_radius: self.stem_radius_mm.map_or(d.stem_radius, mm),
            base_radius: self.base_radius_mm.map_or(d.base_radius, mm),
            base_height: self.base_height_mm.map_or(d.base_height, mm),
            pin_tip: self.pin_tip_mm.map_or(d.pin_tip, v3),
            pin_radius: self.pin_radius_mm.map_or(d.pin_radius, mm),
            table_top_z: self.table_top_z_mm.map_or(d.table_top_z, mm),
            table_center_xy: self
                .table_center_xy_mm
                .map_or(d.table_center_xy, |v| [mm(v[0]), mm(v[1])]),
            table_half_extents_xy: self
                .table_half_extents_xy_mm
                .map_or(d.table_half_extents_xy, |v| [mm(v[0]), mm(v[1])]),
            table_thickness: self.table_thickness_mm.map_or(d.table_thickness, mm),
            planned_sphere_center: None,
        };
        config.validate().map_err(fail)?;
        Ok(config)
    }
}
