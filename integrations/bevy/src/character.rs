//! The components: [`BpmgCharacter`] on a scene root, [`BpmgJoint`] on the joints it drives.

use bevy::ecs::component::Component;
use bevy::ecs::entity::Entity;
use bevy::transform::components::{GlobalTransform, Transform};
use bpmg_core::retarget::{RetargetConfig, Retargeter, RoleTable};
use bpmg_core::runtime::{Character, CharacterError};
use bpmg_core::search::Scratch;

use crate::bind::BindError;
use crate::convert;
use crate::data::BpmgData;

/// Where a character's joints stand.
#[derive(Clone, Debug, PartialEq)]
pub enum BindStatus {
    /// The scene has not been spawned yet (or the component was added after it was): the
    /// character does not tick.
    Waiting,
    /// The scene's joints are bound, by name (every joint of the motion data's skeleton to the
    /// scene entity of its name) or, where the scene's skeleton is another, through a retarget
    /// map ([`BpmgCharacter::retargeter`]); the character ticks and drives them.
    Bound,
    /// The scene's joints do not match the motion data; the character does not tick. Also sent
    /// as a [`BpmgBindFailed`](crate::BpmgBindFailed) message and logged.
    Failed(BindError),
}

/// The entities a bound character drives and how its world sits in the scene.
#[derive(Clone, Debug)]
pub(crate) struct Binding {
    /// Per joint (of the motion data's skeleton, or of the retarget map's target), its entity.
    pub(crate) joints: Vec<Entity>,
    /// How the joints' transforms are found.
    pub(crate) drive: Drive,
}

/// How a bound character's joints are posed.
#[derive(Clone, Debug)]
pub(crate) enum Drive {
    /// The scene's joints are the motion data's skeleton, bound by name.
    Names {
        /// The inverse of the transform from the character entity down to the parent of the
        /// skeleton's top joint (the scene's own nodes above the skeleton, fixed at binding),
        /// so that the character's world is the character entity's frame.
        top_parent_inverse: glam::Affine3A,
    },
    /// The scene's skeleton is another: each tick the character's pose is retargeted onto it
    /// (its target's world is the character entity's frame).
    Retarget(Box<Retargeter>),
}

impl Binding {
    /// Whether the plugin writes joint `j`'s `Transform` (a retargeted scene's joints that the
    /// map does not drive stay at rest).
    pub(crate) fn writes(&self, j: usize) -> bool {
        match &self.drive {
            Drive::Names { .. } => true,
            Drive::Retarget(r) => r.map().is_driven(j),
        }
    }
}

/// How a character binds a scene whose joints are not its motion data's skeleton.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RetargetSettings {
    /// Whether it may (else binding is by name only).
    pub(crate) enabled: bool,
    /// The scene's roles where the automatic ones are wrong.
    pub(crate) roles: RoleTable,
    pub(crate) config: RetargetConfig,
}

impl Default for RetargetSettings {
    fn default() -> Self {
        Self { enabled: true, roles: RoleTable::default(), config: RetargetConfig::default() }
    }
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
///
/// # Another skeleton: retargeting
///
/// When the scene's joints are not the motion data's skeleton (other names, another
/// hierarchy: a Mixamo or Unreal character), binding by name fails and the plugin binds the
/// scene through a [`RetargetMap`](bpmg_core::retarget::RetargetMap) instead: the scene's
/// skeleton (the joints of its `SkinnedMesh`es and the nodes between them, else every named
/// entity below this one) with its rest `Transform`s is the target, its body roles are found
/// automatically (or named by [`with_roles`](Self::with_roles)), and after each tick a
/// [`Retargeter`] turns the character's pose into the scene's joints' local transforms. The
/// target's world is then this entity's frame in the scene's own units: the character's world
/// scaled by the map's [`scale`](bpmg_core::retarget::RetargetMap::scale) (the ratio of the
/// two skeletons' legs), so such an entity is placed without the data's metres-per-unit scale.
/// [`character_frame`](Self::character_frame) gives the character's frame in the world either
/// way. [`without_retargeting`](Self::without_retargeting) binds by name only.
#[derive(Component, Debug)]
pub struct BpmgCharacter {
    character: Character,
    pub(crate) status: BindStatus,
    pub(crate) binding: Option<Binding>,
    pub(crate) retarget: RetargetSettings,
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
        Self {
            character,
            status: BindStatus::Waiting,
            binding: None,
            retarget: RetargetSettings::default(),
            sources,
            goals_stale: false,
        }
    }

    /// The same component, naming the scene's joints for body roles where the automatic guess
    /// is wrong, should the scene be bound through a retarget map (keys are
    /// [`ROLE_NAMES`](bpmg_core::retarget::ROLE_NAMES), values the scene entities' `Name`s:
    /// `left_hand = "hand_l"`, `spine = ["spine_01", "spine_02"]`;
    /// [`RoleTable::from_toml`] reads a file of them). Only used when binding by name fails; a
    /// table naming a joint the scene lacks is a [`BindError::Retarget`].
    #[must_use]
    pub fn with_roles(mut self, roles: RoleTable) -> Self {
        self.retarget.roles = roles;
        self
    }

    /// The same component with `config` for its [`Retargeter`], should the scene be bound
    /// through a retarget map (default [`RetargetConfig::default`]: the scene's feet locked
    /// where the character's are planted). A [`BpmgLod`](crate::BpmgLod) without foot locking
    /// switches the retargeter's off too.
    #[must_use]
    pub fn with_retarget_config(mut self, config: RetargetConfig) -> Self {
        self.retarget.config = config;
        self
    }

    /// The same component binding by name only: a scene whose joints are not the motion data's
    /// skeleton is a [`BindError::MissingJoints`] or [`BindError::Hierarchy`], not retargeted.
    #[must_use]
    pub fn without_retargeting(mut self) -> Self {
        self.retarget.enabled = false;
        self
    }

    /// The role table given by [`with_roles`](Self::with_roles) (empty by default).
    #[must_use]
    pub fn roles(&self) -> &RoleTable {
        &self.retarget.roles
    }

    /// The retargeter of a character bound through a retarget map (`None` when bound by name
    /// or not bound): its [`map`](Retargeter::map) has the scene's skeleton
    /// ([`target`](bpmg_core::retarget::RetargetMap::target), in the order of
    /// [`joints`](Self::joints)), the roles found on both sides and the scale; its
    /// [`world`](Retargeter::world) is the scene joints' transforms in this entity's frame.
    #[must_use]
    pub fn retargeter(&self) -> Option<&Retargeter> {
        match &self.binding.as_ref()?.drive {
            Drive::Retarget(r) => Some(r),
            Drive::Names { .. } => None,
        }
    }

    /// The retargeter, to switch its foot locking or [`reset`](Retargeter::reset) it after
    /// warping the character (see [`retargeter`](Self::retargeter)).
    pub fn retargeter_mut(&mut self) -> Option<&mut Retargeter> {
        match &mut self.binding.as_mut()?.drive {
            Drive::Retarget(r) => Some(r),
            Drive::Names { .. } => None,
        }
    }

    /// Whether the scene is bound through a retarget map.
    #[must_use]
    pub fn is_retargeted(&self) -> bool {
        self.retargeter().is_some()
    }

    /// The character's own frame (where its pose and root motion are, in the motion data's
    /// units) in the world, for an entity at `place`: `place` itself when bound by name (or
    /// not bound); for a retargeted character `place` times the map's scale about the origin,
    /// raised so that the character's standing level is the scene skeleton's
    /// ([`RetargetMap::map_point`](bpmg_core::retarget::RetargetMap::map_point); the
    /// retargeter's feet and floor adjustments aside). [`BpmgSteer`](crate::BpmgSteer) goals
    /// are turned into the character's frame through it.
    #[must_use]
    pub fn character_frame(&self, place: &GlobalTransform) -> GlobalTransform {
        let Some(r) = self.retargeter() else { return *place };
        let map = r.map();
        let (source_level, target_level) = map.levels();
        let s = map.scale();
        let frame = bevy::math::Affine3A::from_scale_rotation_translation(
            bevy::math::Vec3::splat(s),
            bevy::math::Quat::IDENTITY,
            bevy::math::Vec3::new(0.0, target_level - s * source_level, 0.0),
        );
        GlobalTransform::from(place.affine() * frame)
    }

    /// Ticks the character by `dt_s` with `scratch`, then retargets its pose onto the scene
    /// when bound through a map.
    pub(crate) fn tick(&mut self, dt_s: f32, scratch: &mut Option<Box<Scratch>>) {
        self.character.with_scratch(scratch, |c| {
            c.tick(dt_s);
        });
        self.retarget_pose(dt_s);
    }

    /// Retargets the character's current pose, `dt_s` after the last (nothing when bound by
    /// name). Allocates nothing.
    pub(crate) fn retarget_pose(&mut self, dt_s: f32) {
        if let Some(Binding { drive: Drive::Retarget(r), .. }) = &mut self.binding {
            r.apply(self.character.pose().model_transforms(), dt_s);
        }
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
    /// next tick. A retargeter forgets the feet's history and takes the new character's pose.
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
        let old = std::mem::replace(&mut self.character, character);
        if let Some(r) = self.retargeter_mut() {
            r.reset();
        }
        self.retarget_pose(0.0);
        Ok(old)
    }

    /// Whether the joints are bound, waiting for the scene, or could not be bound.
    #[must_use]
    pub fn status(&self) -> &BindStatus {
        &self.status
    }

    /// The bound joint entities in skeleton order (empty until bound): the motion data's
    /// skeleton when bound by name, the retarget map's target (the scene's skeleton) when
    /// retargeted.
    #[must_use]
    pub fn joints(&self) -> &[Entity] {
        self.binding.as_ref().map_or(&[], |b| &b.joints)
    }

    /// Joint `joint`'s local `Transform` for the current pose, or `None` when the character's
    /// skeleton has no such joint (a character of another skeleton put in through
    /// [`character_mut`](Self::character_mut) rather than [`replace`](Self::replace), which
    /// checks: its missing joints are left as they are). For a retargeted character `joint`
    /// indexes the scene's skeleton ([`joints`](Self::joints)): the retargeter's local
    /// rotation and translation (the bind translation but for the hips') and the joint's bind
    /// scale; joints the map does not drive keep their rest transforms.
    #[must_use]
    pub fn joint_transform(&self, joint: usize) -> Option<Transform> {
        let top_parent_inverse = match &self.binding {
            Some(Binding { drive: Drive::Retarget(r), .. }) => {
                let bind = r.map().target().joints().get(joint)?;
                return Some(Transform {
                    translation: convert::vec3(*r.local_translations().get(joint)?),
                    rotation: convert::quat(*r.local_rotations().get(joint)?),
                    scale: convert::vec3(bind.scale),
                });
            }
            Some(Binding { drive: Drive::Names { top_parent_inverse }, .. }) => *top_parent_inverse,
            None => glam::Affine3A::IDENTITY,
        };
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
            JointSource::Top => convert::transform(top_parent_inverse * *model.get(joint)?),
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
/// skeleton's joints. Added when the joints are bound (for a retargeted character, on the
/// joints the map drives); the plugin writes the `Transform` of every entity that has it.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct BpmgJoint {
    /// The entity holding the [`BpmgCharacter`].
    pub character: Entity,
    /// The joint's index in the character's skeleton ([`BpmgCharacter::joints`]: the scene's
    /// skeleton when retargeted).
    pub joint: u32,
}
