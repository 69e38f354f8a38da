//! The fixed surroundings of a calibration: the calibration sphere on its stem and base,
//! a pin for the manual method, and a table. Sizes in metres, base frame.

use crate::math::{Vec3, mm};

/// A smooth form error of the calibration sphere: the surface radius in unit direction
/// `u` (sphere frame = base axes) is `R + amplitude·Re((u_x + i·u_y)^lobes)`, i.e.
/// `amplitude·sinⁿθ·cos(nφ)` — a sectoral spherical harmonic, zero at the poles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormError {
    /// Peak radial deviation, metres.
    pub amplitude_m: f64,
    /// Number of lobes around the z axis (≥ 1).
    pub lobes: u32,
}

impl FormError {
    /// The radial deviation (metres) in unit direction `u`.
    #[inline]
    pub fn deviation(&self, u: &Vec3) -> f64 {
        let (mut re, mut im) = (1.0, 0.0);
        for _ in 0..self.lobes {
            let r = re * u.x - im * u.y;
            im = re * u.y + im * u.x;
            re = r;
        }
        self.amplitude_m * re
    }
}

/// The largest coordinate or size of the scene, metres.
pub const MAX_SCENE_EXTENT_M: f64 = 100.0;

/// The scene's geometry. Every field has a default ([`SceneConfig::paper`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneConfig {
    /// Calibration sphere centre, base frame, metres (default: the paper's
    /// (245.1135, 907.839, 284.0553) mm).
    pub sphere_center: Vec3,
    /// Calibration sphere radius, metres (default: 12.5 mm, assumed).
    pub sphere_radius: f64,
    /// Optional form error of the sphere (default: none).
    pub sphere_form_error: Option<FormError>,
    /// Radius of the sphere's stem, a vertical cylinder from the base up to the sphere
    /// centre, metres (default: 5 mm, assumed).
    pub stem_radius: f64,
    /// Radius of the sphere's base, a cylinder standing on the table, metres
    /// (default: 30 mm, assumed).
    pub base_radius: f64,
    /// Height of the sphere's base, metres (default: 40 mm, assumed).
    pub base_height: f64,
    /// The pin's tip (the manual method's reference point), base frame, metres
    /// (default: (450, 700, 250) mm, assumed; clear of the sphere).
    pub pin_tip: Vec3,
    /// The pin's radius, metres; it stands vertically on the table (default: 3 mm).
    pub pin_radius: f64,
    /// Height of the table top in the base frame, metres; the robot stands on it
    /// (default: 0).
    pub table_top_z: f64,
    /// Centre of the table top in x, y, metres (default: (0.3, 0.5) m).
    pub table_center_xy: [f64; 2],
    /// Half-extents of the table top in x, y, metres (default: (1.0, 1.2) m).
    pub table_half_extents_xy: [f64; 2],
    /// Table thickness, metres (default: 50 mm).
    pub table_thickness: f64,
    /// Where the procedure believes the sphere is, when that is not where it is
    /// (`sphere.placement_uncertainty_mm`, or a located centre): touches are planned
    /// about this centre and land on the true one (default: none, planned at
    /// `sphere_center`).
    pub planned_sphere_center: Option<Vec3>,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self::paper()
    }
}

impl SceneConfig {
    /// The paper's sphere position with assumed sizes for everything else.
    pub fn paper() -> Self {
        SceneConfig {
            sphere_center: Vec3::new(mm(245.1135), mm(907.839), mm(284.0553)),
            sphere_radius: mm(12.5),
            sphere_form_error: None,
            stem_radius: mm(5.0),
            base_radius: mm(30.0),
            base_height: mm(40.0),
            pin_tip: Vec3::new(mm(450.0), mm(700.0), mm(250.0)),
            pin_radius: mm(3.0),
            table_top_z: 0.0,
            table_center_xy: [0.3, 0.5],
            table_half_extents_xy: [1.0, 1.2],
            table_thickness: mm(50.0),
            planned_sphere_center: None,
        }
    }

    /// The centre touches are planned about: [`SceneConfig::planned_sphere_center`], or
    /// the sphere's own centre.
    #[inline]
    pub fn planned_center(&self) -> Vec3 {
        self.planned_sphere_center.unwrap_or(self.sphere_center)
    }

    /// Checks sizes; returns what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |v: f64| v.is_finite() && v > 0.0 && v < MAX_SCENE_EXTENT_M;
        let coordinates = self
            .sphere_center
            .iter()
            .chain(self.pin_tip.iter())
            .chain(self.table_center_xy.iter());
        if !coordinates
            .chain(std::iter::once(&self.table_top_z))
            .all(|v| v.is_finite() && v.abs() < MAX_SCENE_EXTENT_M)
        {
            return Err(format!(
                "every position must be finite and within ±{MAX_SCENE_EXTENT_M} m"
            ));
        }
        for (name, v) in [
            ("sphere radius", self.sphere_radius),
            ("stem radius", self.stem_radius),
            ("base radius", self.base_radius),
            ("base height", self.base_height),
            ("pin radius", self.pin_radius),
            ("table thickness", self.table_thickness),
            ("table half-extent x", self.table_half_extents_xy[0]),
            ("table half-extent y", self.table_half_extents_xy[1]),
        ] {
            if !positive(v) {
                return Err(format!(
                    "{name} must be > 0 and below {MAX_SCENE_EXTENT_M} m (got {v})"
                ));
            }
        }
        let base_top = self.table_top_z + self.base_height;
        if self.sphere_center.z - self.sphere_radius <= base_top {
            return Err(format!(
                "the sphere (bottom at z = {:.1} mm) must be above its base (top at z = {:.1} mm)",
                (self.sphere_center.z - self.sphere_radius) * 1e3,
                base_top * 1e3
            ));
        }
        if self.pin_tip.z <= self.table_top_z {
            return Err("the pin tip must be above the table".into());
        }
        if self.stem_radius >= self.sphere_radius {
            return Err("the stem must be thinner than the sphere".into());
        }
        if let Some(f) = self.sphere_form_error {
            if !f.amplitude_m.is_finite()
                || f.amplitude_m.abs() >= 0.01 * self.sphere_radius
                || f.lobes == 0
            {
                return Err(
                    "form error needs lobes ≥ 1 and an amplitude below 1 % of the radius".into(),
                );
            }
        }
        Ok(())
    }
}

/// What in the scene was touched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SceneItem {
    /// The calibration sphere.
    Sphere,
    /// The calibration sphere's stem.
    SphereStem,
    /// The calibration sphere's base.
    SphereBase,
    /// The pin of the manual method.
    Pin,
    /// The table.
    Table,
}

impl SceneItem {
    /// All items, in collider order.
    pub const ALL: [SceneItem; 5] = [
        SceneItem::Sphere,
        SceneItem::SphereStem,
        SceneItem::SphereBase,
        SceneItem::Pin,
        SceneItem::Table,
    ];

    /// A name for messages.
    pub fn describe(&self) -> &'static str {
        match self {
            SceneItem::Sphere => "the calibration sphere",
            SceneItem::SphereStem => "the calibration sphere's stem",
            SceneItem::SphereBase => "the calibration sphere's base",
            SceneItem::Pin => "the pin",
            SceneItem::Table => "the table",
        }
    }
}
