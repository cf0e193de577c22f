//! A Bevy plugin that drives skinned glTF characters with body part motion graphs.
//!
//! Add [`BpmgPlugin`], make a [`BpmgData`] (graphs and the motion they were built from), and
//! spawn a glTF scene with a [`BpmgCharacter`] beside its `WorldAssetRoot`:
//!
//! ```no_run
//! use bevy::prelude::*;
//! use bevy::gltf::GltfAssetLabel;
//! use bevy::world_serialization::WorldAssetRoot;
//! use bpmg_bevy::{BpmgCharacter, BpmgData, BpmgPlugin, BpmgRequest, BpmgSteer, Method};
//! use bpmg_bevy::bpmg_core::runtime::CharacterConfig;
//!
//! fn setup(mut commands: Commands, assets: Res<AssetServer>, data: Res<BpmgData>) -> Result {
//!     commands.spawn((
//!         WorldAssetRoot(assets.load(GltfAssetLabel::Scene(0).from_asset("character.glb"))),
//!         BpmgCharacter::from_data(&data, "walk")?,
//!         // File units to metres, and a walk toward world +X at 1.3 m/s.
//!         Transform::from_scale(Vec3::splat(data.metres_per_unit())),
//!         BpmgSteer::new(Vec3::new(1.3, 0.0, 0.0)),
//!     ));
//!     Ok(())
//! }
//!
//! fn run_on_space(keys: Res<ButtonInput<KeyCode>>, heroes: Query<Entity, With<BpmgCharacter>>,
//!                 mut requests: MessageWriter<BpmgRequest>) {
//!     if keys.just_pressed(KeyCode::Space) {
//!         for entity in &heroes {
//!             requests.write(BpmgRequest { entity, behaviour: "run".into() });
//!         }
//!     }
//! }
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let data = BpmgData::build_dir("assets/locomotion".as_ref(), Method::Bpmg, CharacterConfig::default())?;
//! App::new()
//!     .add_plugins((DefaultPlugins, BpmgPlugin))
//!     .insert_resource(data)
//!     .add_systems(Startup, setup)
//!     .add_systems(Update, run_on_space)
//!     .run();
//! # Ok(())
//! # }
//! ```
//!
//! What the plugin does:
//!
//! - **Binding.** When a scene under a [`BpmgCharacter`] is ready (`WorldInstanceReady`), every
//!   joint of the motion data's skeleton is looked up by `Name` among the scene's entities
//!   (a name found twice is resolved to the one a `SkinnedMesh` uses) and the scene's hierarchy
//!   is checked against the skeleton's.
//! - **Retargeting.** When the scene's joints are not the motion data's skeleton (binding by
//!   name finds joints missing or hanging elsewhere: a Mixamo character's `mixamorig:Hips`
//!   under a turned, centimetre `Armature`), the scene is bound through a
//!   [`RetargetMap`](bpmg_core::retarget::RetargetMap) instead: the scene's skeleton (its
//!   `SkinnedMesh`es' joints and the nodes between them, else every named entity) with its
//!   rest `Transform`s is the target, its body roles found automatically or named by
//!   [`BpmgCharacter::with_roles`], the map shared by the characters of one scene; after each
//!   tick the character's [`Retargeter`](bpmg_core::retarget::Retargeter) poses it, and the
//!   joints it drives get their local rotations (the hips also their translation), the others
//!   stay at rest. Its world is the entity's frame in the scene's units, the character's
//!   scaled by the map ([`BpmgCharacter::character_frame`]).
//!   [`BpmgCharacter::without_retargeting`] binds by name only.
//! - **Bind errors.** A scene that fits neither way is a [`BindError`] naming the joints (or
//!   why no retarget map fits: no recognisable legs, a role table naming a joint the scene
//!   lacks): kept in [`BpmgCharacter::status`], sent as [`BpmgBindFailed`] and logged; nothing
//!   panics and the character does not tick.
//! - **Bevy's animation off.** Each bound joint loses its `AnimationTargetId` and `AnimatedBy`,
//!   so Bevy's `animate_targets` never writes it (the glTF's `AnimationPlayer` and any other
//!   animated node stay as they were), and gains a [`BpmgJoint`].
//! - **Steering.** A [`BpmgSteer`] on the character's entity is the ground velocity it should
//!   walk at, in world units (metres) per second (`x` world +X, `z` world +Z, `y` ignored).
//!   The plugin turns it into the character's own frame through the entity's
//!   `GlobalTransform` (rotation and scale: the root motion is written in that frame, in the
//!   data's file units) and hands it to `Character::set_steer` when it differs from the goal
//!   the character holds (so writing it every frame costs no new goal, and a
//!   [`BpmgRequest`] wins over its gait until it changes); also to a character not bound yet
//!   and to one put in with [`BpmgCharacter::replace`]. The speed picks the gait, zero the
//!   slowest (keeping the heading); removing the component stops steering. Scaling the entity
//!   by [`BpmgData::metres_per_unit`] makes world units the data's metres.
//! - **Level of detail.** A [`BpmgLod`] switches the character's foot locking
//!   (`Character::set_foot_lock`) when it changes, e.g. off for characters far from the camera.
//! - **Per frame**, in `PostUpdate`, after [`AnimationSystems`] and before
//!   [`TransformSystems::Propagate`] ([`BpmgSystems`], chained): the changed [`BpmgSteer`]s and
//!   [`BpmgLod`]s are given to their characters; then requests sent as [`BpmgRequest`] are
//!   planned ([`BpmgRequestFailed`] when one cannot be; after the goals, so a request sent with
//!   a new goal wins over its gait); every bound character ticks by `Time::delta_secs` (in
//!   parallel across characters, each task lending one search scratch of the plugin's; a
//!   retargeted character's retargeter follows its tick, allocating nothing); every bound
//!   joint's `Transform` is written (in parallel across joints), the motion root's holding the
//!   root motion; the ticks' events are sent as [`BpmgEvent`].
//!
//! The core uses glam 0.34 and Bevy 0.19 glam 0.32: [`convert`] copies between them at the
//! boundary.

#![warn(missing_docs)]

mod bind;
mod character;
pub mod convert;
mod data;
mod drive;
mod steer;

pub use bevy;
pub use bind::BindError;
pub use bpmg_core;
pub use character::{BindStatus, BpmgCharacter, BpmgJoint, ReplaceError};
pub use data::{ASSUMED_BODY_M, BpmgData, DataError, Method};
pub use steer::{BpmgLod, BpmgSteer};

use bevy::app::{AnimationSystems, App, Plugin, PostUpdate};
use bevy::ecs::entity::Entity;
use bevy::ecs::message::Message;
use bevy::ecs::schedule::{IntoScheduleConfigs, SystemSet};
use bevy::transform::TransformSystems;
use bpmg_core::runtime::{Event, RequestError};

/// Drives every [`BpmgCharacter`]: binds joints when scenes are ready, gives it its
/// [`BpmgSteer`] and [`BpmgLod`], applies [`BpmgRequest`]s, ticks, writes joint transforms and sends [`BpmgEvent`]s. Needs Bevy's
/// time, transform and world-serialization (scene) plugins, which `DefaultPlugins` has, or
/// `MinimalPlugins` with `TransformPlugin` and `WorldSerializationPlugin` headless.
#[derive(Clone, Copy, Debug, Default)]
pub struct BpmgPlugin;

impl Plugin for BpmgPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<BpmgRequest>()
            .add_message::<BpmgRequestFailed>()
            .add_message::<BpmgEvent>()
            .add_message::<BpmgBindFailed>()
            .add_observer(bind::on_scene_ready)
            .add_observer(steer::on_steer_removed)
            .configure_sets(
                PostUpdate,
                (
                    BpmgSystems::Steer,
                    BpmgSystems::Requests,
                    BpmgSystems::Tick,
                    BpmgSystems::WriteJoints,
                    BpmgSystems::Events,
                )
                    .chain()
                    .after(AnimationSystems)
                    .before(TransformSystems::Propagate),
            )
            .add_systems(
                PostUpdate,
                (
                    steer::apply_goals.in_set(BpmgSystems::Steer),
                    drive::apply_requests.in_set(BpmgSystems::Requests),
                    drive::tick_characters.in_set(BpmgSystems::Tick),
                    drive::write_joints.in_set(BpmgSystems::WriteJoints),
                    drive::send_events.in_set(BpmgSystems::Events),
                ),
            );
    }
}

/// The plugin's systems in `PostUpdate`, in this order, after Bevy's animation and before
/// transform propagation.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BpmgSystems {
    /// Gives the characters their changed [`BpmgSteer`] goals and [`BpmgLod`] levels of
    /// detail (before the requests, so that a request sent in the same frame as a new goal
    /// wins over its gait, as a later one does).
    Steer,
    /// Plans the frame's [`BpmgRequest`]s.
    Requests,
    /// Ticks every bound character by the frame's time.
    Tick,
    /// Writes the bound joints' `Transform`s.
    WriteJoints,
    /// Sends the ticks' [`BpmgEvent`]s.
    Events,
}

/// Asks the character on `entity` for `behaviour` (planned this frame, in `PostUpdate`).
#[derive(Message, Clone, Debug, PartialEq, Eq)]
pub struct BpmgRequest {
    /// The entity holding the [`BpmgCharacter`].
    pub entity: Entity,
    /// The behaviour's name.
    pub behaviour: String,
}

/// A [`BpmgRequest`] that could not be served; the character keeps playing what it played.
#[derive(Message, Clone, Debug, PartialEq)]
pub struct BpmgRequestFailed {
    /// The entity the request named.
    pub entity: Entity,
    /// The behaviour asked for.
    pub behaviour: String,
    /// Why it failed.
    pub failure: RequestFailure,
}

/// Why a [`BpmgRequest`] failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RequestFailure {
    /// The entity has no [`BpmgCharacter`] (or does not exist).
    #[error("the entity has no BpmgCharacter")]
    NoCharacter,
    /// The character refused the request.
    #[error("{0}")]
    Rejected(#[source] RequestError),
}

/// Something that happened to the character on `entity` during this frame's tick: a part
/// started its transition or entered the target clip, or the whole body arrived.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct BpmgEvent {
    /// The entity holding the [`BpmgCharacter`].
    pub entity: Entity,
    /// What happened (part and behaviour indices of the character's graph set).
    pub event: Event,
}

/// The scene spawned under `entity` does not fit its character's skeleton.
#[derive(Message, Clone, Debug, PartialEq, Eq)]
pub struct BpmgBindFailed {
    /// The entity holding the [`BpmgCharacter`].
    pub entity: Entity,
    /// What does not fit.
    pub error: BindError,
}
