//! Binding a character's skeleton to the joints of its spawned scene: by name, else through a
//! retarget map onto the scene's own skeleton.

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Weak};

use bevy::animation::{AnimatedBy, AnimationTargetId};
use bevy::ecs::message::MessageWriter;
use bevy::ecs::prelude::*;
use bevy::log::{error, info};
use bevy::mesh::skinning::SkinnedMesh;
use bevy::prelude::{ChildOf, Children, Name};
use bevy::transform::components::Transform;
use bevy::world_serialization::WorldInstanceReady;
use bpmg_core::MotionSet;
use bpmg_core::retarget::{RetargetError, RetargetMap, Retargeter, RoleTable, TargetJoint, TargetSkeleton};

use crate::BpmgBindFailed;
use crate::character::{BindStatus, Binding, BpmgCharacter, BpmgJoint, Drive};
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
    /// The scene's joints are not the motion data's skeleton (binding by name failed) and the
    /// motion cannot be retargeted onto the scene's skeleton either: it has no recognisable
    /// legs, a [`with_roles`](crate::BpmgCharacter::with_roles) table names a joint it lacks,
    /// it has no joints, ...
    #[error(
        "{names}; nor can the motion be retargeted onto the scene's skeleton ({joints} joints): {retarget}"
    )]
    Retarget {
        /// Why binding by name failed ([`BindError::MissingJoints`] or
        /// [`BindError::Hierarchy`]).
        names: Box<BindError>,
        /// Joints of the scene's skeleton as collected for retargeting (0 when none).
        joints: usize,
        /// Why the retarget map could not be made.
        retarget: RetargetError,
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
    mut maps: Local<MapCache>,
) {
    let root = ready.entity;
    let Ok(mut character) = characters.get_mut(root) else { return };
    match bind(root, &character, &scene, &mut maps) {
        Ok(binding) => {
            for (j, &entity) in binding.joints.iter().enumerate() {
                // Without these two, Bevy's animation never writes the joint (see Bevy's
                // `animation_masks` example); the scene's other nodes keep theirs. A
                // retargeted scene's joints that the map does not drive stay at rest (their
                // driven descendants' rotations assume it).
                let mut e = commands.entity(entity);
                e.remove::<(AnimationTargetId, AnimatedBy)>();
                if binding.writes(j) {
                    e.insert(BpmgJoint { character: root, joint: j as u32 });
                }
            }
            let retargeted = matches!(binding.drive, Drive::Retarget(_));
            if !retargeted {
                info!("bpmg: bound {} joints of entity {root}", binding.joints.len());
            }
            character.binding = Some(binding);
            character.status = BindStatus::Bound;
            if retargeted {
                // The scene shows the character's pose from the start, and the entity's goals
                // are given again in the character's new frame.
                character.retarget_pose(0.0);
                character.goals_stale = true;
            }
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

/// Binds `character` to the scene under `root`: by name, else (when the scene's joints are not
/// the motion data's skeleton and the character may) through a retarget map.
fn bind(
    root: Entity,
    character: &BpmgCharacter,
    scene: &SceneQueries,
    maps: &mut MapCache,
) -> Result<Binding, BindError> {
    let names = match bind_by_name(root, character, scene) {
        Ok(binding) => return Ok(binding),
        Err(e @ (BindError::MissingJoints { .. } | BindError::Hierarchy { .. }))
            if character.retarget.enabled =>
        {
            e
        }
        Err(e) => return Err(e),
    };
    let fail = |joints: usize, retarget: RetargetError| BindError::Retarget {
        names: Box::new(names.clone()),
        joints,
        retarget,
    };
    let (joints, target) = scene_skeleton(root, scene).map_err(|e| fail(0, e))?;
    let n = joints.len();
    let map = maps
        .get_or_make(character.character().motion(), target, &character.retarget.roles)
        .map_err(|e| fail(n, e))?;
    let driven = (0..n).filter(|&j| map.is_driven(j)).count();
    info!(
        "bpmg: bound the {n} joints of entity {root}'s scene ({driven} driven) through a retarget map \
         (scale {:.4}), as binding by name failed: {names}",
        map.scale()
    );
    let retargeter = Retargeter::new(map, character.retarget.config);
    Ok(Binding { joints, drive: Drive::Retarget(Box::new(retargeter)) })
}

/// The scene entities of `character`'s joints under `root`, found by name and checked against
/// the skeleton.
fn bind_by_name(root: Entity, character: &BpmgCharacter, scene: &SceneQueries) -> Result<Binding, BindError> {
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
    let top_parent = above(joints[0], root, scene);
    Ok(Binding { joints, drive: Drive::Names { top_parent_inverse: top_parent.inverse() } })
}

/// The scene's nodes between the character entity `root` and `top` (the glTF scene's root, an
/// armature node, ...), composed once: the transform `top` hangs from in `root`'s frame.
fn above(top: Entity, root: Entity, scene: &SceneQueries) -> glam::Affine3A {
    let mut frame = bevy::math::Affine3A::IDENTITY;
    let mut at = scene.parents.get(top).map(ChildOf::parent).ok();
    while let Some(e) = at
        && e != root
    {
        let local = scene.transforms.get(e).map_or(bevy::math::Affine3A::IDENTITY, Transform::compute_affine);
        frame = local * frame;
        at = scene.parents.get(e).map(ChildOf::parent).ok();
    }
    convert::affine_to_core(frame)
}

/// The scene's skeleton under `root` as a retarget target, with its entities in the target's
/// joint order: the joints of the scene's `SkinnedMesh`es (else every named entity), the nodes
/// between them and their lowest common ancestor (the top joint), each with its rest (current)
/// `Transform`; the nodes above the top joint are the target's base. Joints in several
/// separate trees below `root` (a named camera beside the armature): the tree with the most.
fn scene_skeleton(
    root: Entity,
    scene: &SceneQueries,
) -> Result<(Vec<Entity>, TargetSkeleton), RetargetError> {
    let mut inside = HashSet::new();
    let (mut skinned, mut seen, mut named) = (Vec::new(), HashSet::new(), Vec::new());
    for e in scene.children.iter_descendants(root) {
        inside.insert(e);
        if let Ok(skin) = scene.skins.get(e) {
            skinned.extend(skin.joints.iter().copied().filter(|&j| seen.insert(j)));
        }
        if scene.names.contains(e) {
            named.push(e);
        }
    }
    let from_skin = !skinned.is_empty();
    let mut wanted = if from_skin { skinned } else { named };
    wanted.retain(|e| inside.contains(e));
    // The parent below `root`.
    let up = |e: Entity| scene.parents.get(e).ok().map(ChildOf::parent).filter(|&p| p != root);
    let tree_of = |mut e: Entity| {
        while let Some(p) = up(e) {
            e = p;
        }
        e
    };
    let mut trees: Vec<(Entity, usize)> = Vec::new();
    for &w in &wanted {
        let t = tree_of(w);
        match trees.iter_mut().find(|(e, _)| *e == t) {
            Some((_, count)) => *count += 1,
            None => trees.push((t, 1)),
        }
    }
    let Some(&(tree, _)) = trees.iter().rev().max_by_key(|(_, count)| *count) else {
        return Err(RetargetError::Target(if from_skin {
            "the skin's joints are not below the character's entity".into()
        } else {
            "the scene has no skinned mesh and no named entity".into()
        }));
    };
    wanted.retain(|&w| tree_of(w) == tree);
    // The lowest common ancestor: the highest point where the others' paths up meet the first's.
    let first: Vec<Entity> = std::iter::successors(Some(wanted[0]), |&e| up(e)).collect();
    let mut top = 0;
    for &w in &wanted[1..] {
        let meet =
            std::iter::successors(Some(w), |&e| up(e)).find_map(|e| first.iter().position(|&f| f == e));
        top = top.max(meet.unwrap_or(first.len() - 1));
    }
    let top = first[top];
    let mut members = HashSet::from([top]);
    for &w in &wanted {
        for e in std::iter::successors(Some(w), |&e| up(e)).take_while(|&e| e != top) {
            members.insert(e);
        }
    }
    // Parents first, in the scene's child order.
    let mut order = Vec::with_capacity(members.len());
    let mut stack = vec![top];
    while let Some(e) = stack.pop() {
        order.push(e);
        if let Ok(children) = scene.children.get(e) {
            stack.extend(children.iter().rev().filter(|c| members.contains(c)));
        }
    }
    let index: HashMap<Entity, usize> = order.iter().enumerate().map(|(j, &e)| (e, j)).collect();
    let mut names = HashSet::new();
    let joints = order
        .iter()
        .map(|&e| {
            let mut name = scene
                .names
                .get(e)
                .map(|n| n.as_str().trim())
                .ok()
                .filter(|n| !n.is_empty())
                .map_or_else(|| format!("(unnamed {e})"), str::to_owned);
            while !names.insert(name.clone()) {
                name.push('_');
            }
            let rest = scene.transforms.get(e).copied().unwrap_or_default();
            TargetJoint {
                name,
                parent: if e == top { None } else { up(e).and_then(|p| index.get(&p).copied()) },
                translation: convert::vec3_to_core(rest.translation),
                rotation: convert::quat_to_core(rest.rotation).normalize(),
                scale: convert::vec3_to_core(rest.scale),
                node: usize::MAX,
            }
        })
        .collect();
    let skin_joints = if from_skin {
        wanted.iter().filter_map(|w| index.get(w).copied()).collect()
    } else {
        (0..order.len()).collect()
    };
    let target = TargetSkeleton::new(joints, above(top, root, scene), skin_joints, Vec::new())?;
    Ok((order, target))
}

/// Retarget maps made for earlier bindings, shared by the characters of one motion set on
/// scenes of one skeleton (making one samples the motion's clips): held weakly, so a map lives
/// as long as a character uses it.
#[derive(Default)]
pub(crate) struct MapCache(Vec<CachedMap>);

struct CachedMap {
    motion: Weak<MotionSet>,
    roles: RoleTable,
    map: Weak<RetargetMap>,
}

impl MapCache {
    /// The map of `motion` onto `target` with the target's `roles`: an earlier one if it is
    /// still used, else a new one.
    fn get_or_make(
        &mut self,
        motion: &Arc<MotionSet>,
        target: TargetSkeleton,
        roles: &RoleTable,
    ) -> Result<Arc<RetargetMap>, RetargetError> {
        self.0.retain(|c| c.map.strong_count() > 0 && c.motion.strong_count() > 0);
        let same =
            |c: &CachedMap| c.motion.upgrade().is_some_and(|m| Arc::ptr_eq(&m, motion)) && c.roles == *roles;
        if let Some(map) =
            self.0.iter().filter(|c| same(c)).filter_map(|c| c.map.upgrade()).find(|m| *m.target() == target)
        {
            return Ok(map);
        }
        let map = Arc::new(RetargetMap::new(motion, target, &RoleTable::default(), roles)?);
        self.0.push(CachedMap {
            motion: Arc::downgrade(motion),
            roles: roles.clone(),
            map: Arc::downgrade(&map),
        });
        Ok(map)
    }
}
