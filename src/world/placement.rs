//! The true sphere placed away from the planned one (`sphere.placement_uncertainty_mm`):
//! one function for the study's trials and `tcpcal simulate`.

use super::World;
use crate::error::Result;
use crate::math::Vec3;

impl World {
    /// This world with its true sphere moved by `offset` (metres, base frame) while the
    /// touches stay planned about the sphere the scenario names; `None` when `offset` is
    /// zero (the world as it is, to the bit).
    ///
    /// # Errors
    /// [`crate::error::Error::Config`] when the moved scene is invalid.
    pub fn with_sphere_placed(&self, offset: Vec3) -> Result<Option<World>> {
        if offset == Vec3::zeros() {
            return Ok(None);
        }
        let mut scene = self.scene;
        scene.planned_sphere_center = Some(scene.planned_center());
        scene.sphere_center += offset;
        World::new(self.robot.clone(), self.tool.clone(), scene).map(Some)
    }
}
