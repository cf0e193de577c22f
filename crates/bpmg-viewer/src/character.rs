//! The user's own skinned character (`--character X.glb`): loaded once, its skeleton mapped
//! from the data's ([`RetargetMap`]), and drawn in place of each method's capsule figure.
//!
//! Each simulated character keeps a [`Retargeter`] of its own (in its
//! [`Actor`](crate::sim::Actor)) that poses the target after every step. The target's world
//! is the character file's scene space: the source's world scaled by [`RetargetMap::scale`]
//! (target units per source unit), ground on ground. The view draws the source at
//! [`Figure::scale`](crate::figure::Figure) metres per source unit, so the target is placed by
//! a uniform scale of `figure scale / map scale` and the lane offset of its method.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use bpmg_core::MotionSet;
use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter, RoleTable};
use glam::{Mat4, Vec3};

use crate::render::skin::{SkinMesh, SkinnedDraw};

/// A loaded character: its meshes ready for the GPU and the map from the data's skeleton.
#[derive(Debug)]
pub struct CharacterModel {
    /// The file.
    pub path: PathBuf,
    /// The data's skeleton onto the character's.
    pub map: Arc<RetargetMap>,
    /// Every skinned mesh of the file, joined.
    pub mesh: Arc<SkinMesh>,
    /// The bind pose's height (its mesh's, file units).
    height: f32,
}

impl CharacterModel {
    /// Reads `path` (a skinned `.glb`/`.gltf`/`.fbx`) and maps `motion`'s skeleton onto it.
    ///
    /// # Errors
    /// A sentence naming the file and what is wrong: unreadable, no skin, no skinned mesh, no
    /// legs found on either skeleton, more skin joints than the viewer draws.
    pub fn load(path: &Path, motion: &MotionSet) -> Result<Self, String> {
        let name = path.display();
        let character = bpmg_core::io::read_character(path).map_err(|e| {
            // The reader's errors name the file already.
            let text = e.to_string();
            if text.contains(&name.to_string()) {
                format!("--character: {text}")
            } else {
                format!("--character {name}: {text}")
            }
        })?;
        let mesh = SkinMesh::new(&character.meshes, character.skeleton.skin_joints().len())
            .map_err(|e| format!("--character {name}: {e}"))?;
        let map = RetargetMap::new(motion, character.skeleton, &RoleTable::default(), &RoleTable::default())
            .map_err(|e| format!("--character {name}: cannot map the data's skeleton onto it: {e}"))?;
        if !(map.scale().is_finite() && map.scale() > 0.0) {
            return Err(format!("--character {name}: its legs have no length to scale the motion to"));
        }
        tracing::info!(
            file = %name,
            joints = map.target().len(),
            vertices = mesh.vertices.len(),
            triangles = mesh.indices.len() / 3,
            scale = map.scale(),
            unmapped = map.unmapped().len(),
            "character"
        );
        // The mesh's bind space need not be the scene's: skin it in the bind pose to measure it.
        let map = Arc::new(map);
        let mut bind = vec![Mat4::IDENTITY; map.target().skin_joints().len()];
        Retargeter::new(Arc::clone(&map), RetargetConfig::default()).skin_matrices(&mut bind);
        let (low, high) = crate::render::skin::skin_positions(&mesh, &bind, Mat4::IDENTITY)
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
        let height = if high > low { high - low } else { 0.0 };
        Ok(Self { path: path.to_owned(), map, mesh: Arc::new(mesh), height })
    }

    /// The file's name, for the panels.
    #[must_use]
    pub fn name(&self) -> String {
        self.path
            .file_name()
            .map_or_else(|| self.path.display().to_string(), |n| n.to_string_lossy().into_owned())
    }

    /// From the target's world (file units) to the view's world (metres): the source's
    /// figure scale over the map's scale, then the lane `offset`.
    #[must_use]
    pub fn placement(&self, figure_scale: f32, offset: Vec3) -> Mat4 {
        placement(self.map.scale(), figure_scale, offset)
    }

    /// How tall the character's bind pose stands in the view (metres), placed as
    /// [`placement`](Self::placement): its height over the map's scale, at the figure's.
    #[must_use]
    pub fn view_height(&self, figure_scale: f32) -> f32 {
        self.height / self.map.scale() * figure_scale
    }

    /// What the view draws of the pose `retargeter` holds, placed as [`placement`](Self::placement).
    #[must_use]
    pub fn draw(&self, retargeter: &Retargeter, figure_scale: f32, offset: Vec3) -> SkinnedDraw {
        let mut joints = vec![Mat4::IDENTITY; self.map.target().skin_joints().len()];
        retargeter.skin_matrices(&mut joints);
        SkinnedDraw { mesh: Arc::clone(&self.mesh), model: self.placement(figure_scale, offset), joints }
    }
}

/// The model matrix of a target whose world is `map_scale` times the source's, drawn where a
/// source figure at `figure_scale` (view metres per source unit) plus `offset` stands.
#[must_use]
pub fn placement(map_scale: f32, figure_scale: f32, offset: Vec3) -> Mat4 {
    Mat4::from_translation(offset) * Mat4::from_scale(Vec3::splat(figure_scale / map_scale))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_undoes_the_map_scale_and_keeps_the_lane() {
        // A target at 100 units per source unit (centimetres on metres), a figure drawn at 2
        // view metres per source unit, in a lane 1.6 m to the right.
        let m = placement(100.0, 2.0, Vec3::new(1.6, 0.0, 0.0));
        let source = Vec3::new(0.5, 1.0, -0.25);
        let target = source * 100.0;
        let view = m.transform_point3(target);
        assert!((view - (source * 2.0 + Vec3::new(1.6, 0.0, 0.0))).length() < 1e-5, "{view}");
        // The ground stays the ground.
        assert!(m.transform_point3(Vec3::new(30.0, 0.0, 10.0)).y.abs() < 1e-6);
    }
}
