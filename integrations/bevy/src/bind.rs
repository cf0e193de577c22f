//! Binding a character's skeleton to the joints of its spawned scene, by name.

use std::collections::HashMap;

use bevy::animation::{AnimatedBy, AnimationTargetId};
use bevy::ecs::message::MessageWriter;
use bevy::ecs::prelude::*;
use bevy::log::{error, info};
use bevy::mesh::skinning::SkinnedMesh;
use bevy::prelude::{ChildOf, Children, Name};
use bevy::transform::components::Transform;
use bevy::world_serialization::WorldInstanceReady;

use crate::BpmgBindFailed;
use crate::character::{BindStatus, Binding, BpmgCharacter, BpmgJoint};
use crate::convert;

/// Most names listed in a [`BindError`] message (the error holds them all).
const NAMES_SHOWN: usize = 8;

/// Why a spawned scene's joints do not fit a character's skeleton.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BindError {
    /// Joints of the motion data's skeleton that no entity of the scene is named after.
    #[error(
        "the scene lacks {} of the motion data's {skeleton_joints} joints: {}",
        missing.len(), shown(missing)
    )]
    MissingJoints {
        /// The missing joint names, in skeleton order.
        missing: Vec<String>,
        /// Joints in the motion data's skeleton.
        skeleton_joints: usize,
    },
    /// Several entities of the scene carry one joint's name and none of them (or more than
    /// one) is a joint of a skin.
    #[error("{} entities of the scene are named `{joint}`", count)]
    Ambiguous {
        /// The joint name.
        joint: String,
        /// Entities with that name.
        count: usize,
    },
    /// A joint hangs from another parent in the scene than in the motion data.
    #[error(
        "joint `{joint}` hangs from `{scene_parent}` in the scene but from `{data_parent}` in the motion data"
    )]
    Hierarchy {
        /// The joint.
        joint: String,
        /// Its parent in the motion data's skeleton.
        data_parent: String,
        /// Its parent's name in the scene (`(unnamed)` when it has none).
        scene_parent: String,
    },
}

fn shown(names: &[String]) -> String {
    let mut s = names.iter().take(NAMES_SHOWN).map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ");
    if names.len() > NAMES_SHOWN {
        s.push_str(&format!(" and {} more", names.len() - NAMES_SHOWN));
    }
    s
}

/// What binding reads of the scene.
#[derive(bevy::ecs::system::SystemParam)]
pub(crate) struct SceneQueries<'w, 's> {
    children: Query<'w, 's, &'static Children>,
    names: Query<'w, 's, &'static Name>,
    parents: Query<'w, 's, &'static ChildOf>,
    transforms: Query<'w, 's, &'static Transform>,
    skins: Query<'w, 's, &'static SkinnedMesh>,
}

/// Binds the character of the entity whose scene just became ready.
pub(crate) fn on_scene_ready(
    ready: On<WorldInstanceReady>,
    mut characters: Query<&mut BpmgCharacter>,
    scene: SceneQueries,
    mut commands: Commands,
    mut failed: MessageWriter<BpmgBindFailed>,
) {
    let root = ready.entity;
    let Ok(mut character) = characters.get_mut(root) else { return };
    match bind(root, &character, &scene) {
        Ok(binding) => {
            for (j, &entity) in binding.joints.iter().enumerate() {
                // Without these two, Bevy's animation never writes the joint (see Bevy's
                // `animation_masks` example); the scene's other nodes keep theirs.
                commands
                    .entity(entity)
                    .remove::<(AnimationTargetId, AnimatedBy)>()
                    .insert(BpmgJoint { character: root, joint: j as u32 });
            }
            info!("bpmg: bound {} joints of entity {root}", binding.joints.len());
            character.binding = Some(binding);
            character.status = BindStatus::Bound;
            // Ticks lend the plugin's per-thread scratch; the character's own is not needed.
            character.character_mut().swap_scratch(&mut None);
        }
        Err(error) => {
            error!("bpmg: cannot drive the scene of entity {root}: {error}");
            character.binding = None;
            character.status = BindStatus::Failed(error.clone());
            failed.write(BpmgBindFailed { entity: root, error });
        }
    }
}

/// The scene entities of `character`'s joints under `root`, checked against the skeleton.
fn bind(root: Entity, character: &BpmgCharacter, scene: &SceneQueries) -> Result<Binding, BindError> {
    let skeleton = character.character().motion().skeleton();
    let wanted: HashMap<&str, usize> =
        skeleton.joints().iter().enumerate().map(|(j, joint)| (joint.name.as_str(), j)).collect();
    let mut found: Vec<Vec<Entity>> = vec![Vec::new(); skeleton.len()];
    let mut skin_joints = Vec::new();
    for entity in scene.children.iter_descendants(root) {
        if let Ok(name) = scene.names.get(entity)
            && let Some(&j) = wanted.get(name.as_str())
        {
            found[j].push(entity);
        }
        if let Ok(skin) = scene.skins.get(entity) {
            skin_joints.extend_from_slice(&skin.joints);
        }
    }
    let missing: Vec<String> = found
        .iter()
        .zip(skeleton.joints())
        .filter(|(e, _)| e.is_empty())
        .map(|(_, joint)| joint.name.clone())
        .collect();
    if !missing.is_empty() {
        return Err(BindError::MissingJoints { missing, skeleton_joints: skeleton.len() });
    }
    let mut joints = Vec::with_capacity(skeleton.len());
    for (candidates, joint) in found.iter().zip(skeleton.joints()) {
        let entity = match candidates.as_slice() {
            [one] => *one,
            many => {
                let mut skinned = many.iter().filter(|e| skin_joints.contains(e));
                match (skinned.next(), skinned.next()) {
                    (Some(&e), None) => e,
                    _ => return Err(BindError::Ambiguous { joint: joint.name.clone(), count: many.len() }),
                }
            }
        };
        joints.push(entity);
    }
    let name_of =
        |e: Entity| scene.names.get(e).map_or_else(|_| "(unnamed)".to_owned(), |n| n.as_str().to_owned());
    for (j, joint) in skeleton.joints().iter().enumerate() {
        let Some(p) = joint.parent else { continue };
        let scene_parent = scene.parents.get(joints[j]).map(ChildOf::parent).ok();
        if scene_parent != Some(joints[p]) {
            return Err(BindError::Hierarchy {
                joint: joint.name.clone(),
                data_parent: skeleton.joint(p).name.clone(),
                scene_parent: scene_parent.map_or_else(|| "(nothing)".to_owned(), name_of),
            });
        }
    }
    // The scene's nodes between the character entity and the top joint (the glTF scene's
    // root, an armature node, ...), composed once.
    let mut top_parent = bevy::math::Affine3A::IDENTITY;
    let mut at = scene.parents.get(joints[0]).map(ChildOf::parent).ok();
    while let Some(e) = at
        && e != root
    {
        let local = scene.transforms.get(e).map_or(bevy::math::Affine3A::IDENTITY, Transform::compute_affine);
        top_parent = local * top_parent;
        at = scene.parents.get(e).map(ChildOf::parent).ok();
    }
    Ok(Binding { joints, top_parent_inverse: convert::affine_to_core(top_parent).inverse() })
}
