//! The components: [`BpmgCharacter`] on a scene root, [`BpmgJoint`] on the joints it drives.

use bevy::ecs::component::Component;
use bevy::ecs::entity::Entity;
use bevy::transform::components::Transform;
use bpmg_core::runtime::{Character, CharacterError};

use crate::bind::BindError;
use crate::convert;
use crate::data::BpmgData;

/// Where a character's joints stand.
#[derive(Clone, Debug, PartialEq)]
pub enum BindStatus {
    /// The scene has not been spawned yet (or the component was added after it was): the
    /// character does not tick.
    Waiting,
    /// Every joint of the motion data's skeleton is bound to a scene entity; the character
    /// ticks and drives them.
    Bound,
    /// The scene's joints do not match the motion data; the character does not tick. Also sent
    /// as a [`BpmgBindFailed`](crate::BpmgBindFailed) message and logged.
    Failed(BindError),
}

/// The entities a bound character drives and how its world sits in the scene.
#[derive(Clone, Debug)]
pub(crate) struct Binding {
    /// Per skeleton joint, its entity.
    pub(crate) joints: Vec<Entity>,
    /// The inverse of the transform from the character entity down to the parent of the
    /// skeleton's top joint (the scene's own nodes above the skeleton, fixed at binding), so
    /// that the character's world is the character entity's frame.
    pub(crate) top_parent_inverse: glam::Affine3A,
}

/// A BPMG character driving the skinned glTF scene spawned under the same entity (put it next
/// to a `WorldAssetRoot`). When the scene is ready, [`BpmgPlugin`](crate::BpmgPlugin) binds
/// the skeleton's joints by name, turns Bevy's animation off on them and from then on ticks the
/// character every frame and writes their `Transform`s.
///
/// The character's world is this entity's frame: its `Transform` places the character's
/// origin (and heading) in the game, and the character walks away from it by its root motion,
/// written into the motion root joint. Every bound joint's `GlobalTransform` is this entity's
/// `GlobalTransform` times the joint's model transform ([`Character::pose`]).
#[derive(Component, Debug)]
pub struct BpmgCharacter {
    character: Character,
    pub(crate) status: BindStatus,
    pub(crate) binding: Option<Binding>,
    /// Per joint: how its `Transform` is found (see [`JointSource`]).
    sources: Vec<JointSource>,
    /// Set by [`replace`](Self::replace): the new character has not been given the entity's
    /// [`BpmgSteer`](crate::BpmgSteer) and [`BpmgLod`](crate::BpmgLod) yet.
    pub(crate) goals_stale: bool,
}

/// How a joint's local `Transform` is found from the character's pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum JointSource {
    /// The character's local rotation and translation (joints below the motion root, whose
    /// world transform is their parent's times them).
    Local,
    /// The parent's model transform inverted times the joint's (the motion root, whose world
    /// transform also holds the ground alignment, and the joints above it).
    Model { parent: u32 },
    /// The top joint: the binding's frame inverted times its model transform.
    Top,
}

impl BpmgCharacter {
    /// A component around `character` (which keeps its state: a character may be made,
    /// requested and warped before it is attached).
    #[must_use]
    pub fn new(character: Character) -> Self {
        let sources = sources(&character);
        Self { character, status: BindStatus::Waiting, binding: None, sources, goals_stale: false }
    }

    /// A new character of `data` playing `behaviour` (see [`BpmgData::character`]).
    ///
    /// # Errors
    /// [`CharacterError::UnknownBehaviour`] or [`CharacterError::NoStart`].
    pub fn from_data(data: &BpmgData, behaviour: &str) -> Result<Self, CharacterError> {
        data.character(behaviour).map(Self::new)
    }

    /// The character.
    #[must_use]
    pub fn character(&self) -> &Character {
        &self.character
    }

    /// The character, to request behaviours, warp or change its blending directly (requests
    /// through [`BpmgRequest`](crate::BpmgRequest) messages also report failures). To put
    /// another character in its place use [`replace`](Self::replace), which checks that it
    /// plays on the same skeleton.
    pub fn character_mut(&mut self) -> &mut Character {
        &mut self.character
    }

    /// Puts `character` in place of the current one (e.g. the same clips on other graphs) and
    /// returns the old one. The joints stay bound; the entity's [`BpmgSteer`](crate::BpmgSteer)
    /// and [`BpmgLod`](crate::BpmgLod), if any, are given to the new character before its
    /// next tick.
    ///
    /// # Errors
    /// [`ReplaceError`] (and nothing changes) when the new character plays on another
    /// skeleton.
    pub fn replace(&mut self, character: Character) -> Result<Character, ReplaceError> {
        let (old, new) = (self.character.motion().skeleton(), character.motion().skeleton());
        if old.structure_hash() != new.structure_hash() {
            return Err(ReplaceError { old_joints: old.len(), new_joints: new.len() });
        }
        self.sources = sources(&character);
        self.goals_stale = true;
        Ok(std::mem::replace(&mut self.character, character))
    }

    /// Whether the joints are bound, waiting for the scene, or could not be bound.
    #[must_use]
    pub fn status(&self) -> &BindStatus {
        &self.status
    }

    /// The bound joint entities in skeleton order (empty until bound).
    #[must_use]
    pub fn joints(&self) -> &[Entity] {
        self.binding.as_ref().map_or(&[], |b| &b.joints)
    }

    /// Joint `joint`'s local `Transform` for the current pose, or `None` when the character's
    /// skeleton has no such joint (a character of another skeleton put in through
    /// [`character_mut`](Self::character_mut) rather than [`replace`](Self::replace), which
    /// checks: its missing joints are left as they are).
    #[must_use]
    pub fn joint_transform(&self, joint: usize) -> Option<Transform> {
        let c = self.character.pose();
        let model = c.model_transforms();
        Some(match *self.sources.get(joint)? {
            JointSource::Local => Transform {
                translation: convert::vec3(*c.local_translations().get(joint)?),
                rotation: convert::quat(*c.local_rotations().get(joint)?),
                scale: bevy::math::Vec3::ONE,
            },
            JointSource::Model { parent } => {
                convert::transform(model.get(parent as usize)?.inverse() * *model.get(joint)?)
            }
            JointSource::Top => {
                let frame = self.binding.as_ref().map_or(glam::Affine3A::IDENTITY, |b| b.top_parent_inverse);
                convert::transform(frame * *model.get(joint)?)
            }
        })
    }
}

/// A character that plays on another skeleton cannot replace a bound one.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "the new character plays on another skeleton ({new_joints} joints) than the old one ({old_joints} joints)"
)]
pub struct ReplaceError {
    /// Joints of the current character's skeleton.
    pub old_joints: usize,
    /// Joints of the rejected character's skeleton.
    pub new_joints: usize,
}

fn sources(character: &Character) -> Vec<JointSource> {
    let skeleton = character.motion().skeleton();
    let root = skeleton.root();
    (0..skeleton.len())
        .map(|j| match skeleton.parent(j) {
            None => JointSource::Top,
            Some(p) if j == root || skeleton.is_above_root(j) => JointSource::Model { parent: p as u32 },
            Some(_) => JointSource::Local,
        })
        .collect()
}

/// On a scene entity driven by a [`BpmgCharacter`]: which character and which of its
/// skeleton's joints. Added when the joints are bound; the plugin writes the `Transform` of
/// every entity that has it.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct BpmgJoint {
    /// The entity holding the [`BpmgCharacter`].
    pub character: Entity,
    /// The joint's index in the character's skeleton.
    pub joint: u32,
}
