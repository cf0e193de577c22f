//! Per-entity goals the plugin gives its character: [`BpmgSteer`] (where to go, how fast) and
//! [`BpmgLod`] (foot locking on or off).

use bevy::ecs::prelude::*;
use bevy::math::{Mat3, Vec3};
use bevy::transform::components::GlobalTransform;
use bpmg_core::runtime::Steer;

use crate::character::BpmgCharacter;

/// Steers the [`BpmgCharacter`] on the same entity: the ground velocity it should walk at, in
/// the Bevy **world**'s units (metres) per second.
///
/// `velocity.x` is world +X, `velocity.z` world +Z; `velocity.y` is ignored (the goal lies on the
/// ground). Before every tick ([`BpmgSystems::Steer`](crate::BpmgSystems::Steer)) the plugin turns
/// it into the character's own frame through the entity's `GlobalTransform` (its rotation and
/// scale: the character's root motion, in the motion data's file units, is written in the
/// entity's frame), so a character spawned turned or scaled still goes the world way the
/// component says, at that speed in the world (exactly so for an entity turned about Y only; a
/// tilted one's goal is laid onto its own ground plane). For an entity placed at the data's own scale
/// (`Transform::from_scale(Vec3::splat(data.metres_per_unit()))`, see
/// [`BpmgData::metres_per_unit`](crate::BpmgData::metres_per_unit)) world units are metres of
/// the data, and gait speeds are [`Gaits`](bpmg_core::runtime::Gaits) speeds times that scale.
///
/// What the character does with it is the core's
/// [`Character::set_steer`](bpmg_core::runtime::Character::set_steer): the speed picks the gait
/// (nearest measured gait speed, with hysteresis), the direction the heading; a velocity of
/// zero (or too small to have a direction) asks for the slowest gait and keeps the last heading
/// (the character stops only if its data has a gait that stands). A
/// [`BpmgRequest`](crate::BpmgRequest) wins over the goal's gait until the goal changes.
///
/// The goal is given to the character only when the goal in the character's frame differs from
/// the one it holds: writing the same value again is no new goal (a behaviour request keeps
/// winning), so a game may write the component every frame. It is worked out again when the
/// component changes, when the entity's `GlobalTransform` does (Bevy rewrites the root of a
/// hierarchy whose joints move every frame: a 3×3 inverse per steered character then), and when
/// the [`BpmgCharacter`] is added or [`replace`](BpmgCharacter::replace)d; a character whose
/// scene is not bound yet holds the goal until it ticks. Removing the component stops steering
/// (`set_steer(None)`: the character keeps its behaviour and heading).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq)]
pub struct BpmgSteer {
    /// World velocity on the ground, world units (metres) per second; `y` is ignored.
    pub velocity: Vec3,
}

impl BpmgSteer {
    /// The slowest gait, keeping the heading.
    pub const SLOWEST: Self = Self { velocity: Vec3::ZERO };

    /// A goal of `velocity` (world units per second; `y` is ignored).
    #[must_use]
    pub fn new(velocity: Vec3) -> Self {
        Self { velocity }
    }

    /// Going toward world heading `yaw` (radians from +Z toward +X, positive to the left:
    /// counter-clockwise seen from above, Y up, as the core's headings) at `speed` world units
    /// per second (negative is zero).
    #[must_use]
    pub fn heading(yaw: f32, speed: f32) -> Self {
        let speed = speed.max(0.0);
        Self { velocity: Vec3::new(yaw.sin() * speed, 0.0, yaw.cos() * speed) }
    }

    /// The world heading asked for (radians, as [`heading`](Self::heading)), `None` for a goal
    /// too slow to have one.
    #[must_use]
    pub fn yaw(&self) -> Option<f32> {
        let v = self.velocity;
        (v.x * v.x + v.z * v.z > 1e-12).then(|| v.x.atan2(v.z))
    }

    /// The speed asked for on the ground, world units per second.
    #[must_use]
    pub fn speed(&self) -> f32 {
        self.velocity.x.hypot(self.velocity.z)
    }

    /// The goal in the frame of a character whose entity is at `place`: file units per second,
    /// x and z of the entity's frame (what [`Character::set_steer`] takes). `None` when the
    /// place cannot be inverted (a zero scale) or the velocity is not finite. For a character
    /// retargeted onto its scene pass its
    /// [`character_frame`](BpmgCharacter::character_frame) (the plugin does).
    ///
    /// [`Character::set_steer`]: bpmg_core::runtime::Character::set_steer
    #[must_use]
    pub fn to_character(&self, place: &GlobalTransform) -> Option<Steer> {
        let linear = Mat3::from(place.affine().matrix3);
        let det = linear.determinant();
        if !(det.is_finite() && det.abs() > 1e-12) {
            return None;
        }
        let local = linear.inverse() * Vec3::new(self.velocity.x, 0.0, self.velocity.z);
        let steer = Steer { velocity: glam::Vec2::new(local.x, local.z) };
        steer.is_finite().then_some(steer)
    }

    /// The world goal of `steer` (file units per second in the frame of a character whose
    /// entity is at `place`): the inverse of [`to_character`](Self::to_character).
    #[must_use]
    pub fn from_character(steer: Steer, place: &GlobalTransform) -> Self {
        let linear = Mat3::from(place.affine().matrix3);
        let world = linear * Vec3::new(steer.velocity.x, 0.0, steer.velocity.y);
        Self { velocity: Vec3::new(world.x, 0.0, world.z) }
    }
}

/// A level of detail for the [`BpmgCharacter`] on the same entity, applied when it changes (and
/// when it or the character is added or the character is
/// [`replace`](BpmgCharacter::replace)d), before the tick: a crowd can switch the costly
/// parts of a tick off for characters far from the camera without reaching into them.
///
/// Removing it leaves the character as it was last set.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct BpmgLod {
    /// Whether planted feet stay where they were planted (two-bone IK, the largest cost of a
    /// tick): [`Character::set_foot_lock`](bpmg_core::runtime::Character::set_foot_lock). Off,
    /// engaged locks let go over a few frames and the legs play as animated; on, each foot
    /// locks at its next touch-down. A character made without foot locking
    /// (`CharacterConfig::foot_lock` false) or on a skeleton without recognisable legs cannot
    /// switch it on. A character retargeted onto its scene switches its
    /// [`Retargeter`](bpmg_core::retarget::Retargeter)'s foot locks with it (those of a
    /// [`with_retarget_config`](BpmgCharacter::with_retarget_config) without them stay off).
    /// Default on.
    pub foot_lock: bool,
}

impl Default for BpmgLod {
    fn default() -> Self {
        Self { foot_lock: true }
    }
}

impl BpmgLod {
    /// Everything a tick does (the default).
    pub const FULL: Self = Self { foot_lock: true };
    /// The cheapest tick: no foot locking.
    pub const LOW: Self = Self { foot_lock: false };
}

/// The entities the goal system looks at.
type WithGoals = Or<(With<BpmgSteer>, With<BpmgLod>)>;

/// What the goal system reads of an entity.
type Goals<'a> = (
    &'a mut BpmgCharacter,
    Option<Ref<'a, BpmgSteer>>,
    Option<Ref<'a, BpmgLod>>,
    Option<Ref<'a, GlobalTransform>>,
);

/// Gives every character its changed steering goal and level of detail.
pub(crate) fn apply_goals(mut characters: Query<Goals<'_>, WithGoals>) {
    for (mut c, steer, lod, place) in &mut characters {
        // A new or replaced character gets both again (its own state is not the components').
        let fresh = c.is_added() || c.goals_stale;
        if let Some(steer) = steer
            && (fresh || steer.is_changed() || place.as_ref().is_some_and(Ref::is_changed))
        {
            let place = c.character_frame(&place.as_deref().copied().unwrap_or_default());
            if let Some(goal) = steer.to_character(&place)
                && c.character().steer() != Some(goal)
            {
                c.character_mut().set_steer(Some(goal));
            }
        }
        if let Some(lod) = lod
            && (fresh || lod.is_changed())
        {
            if c.character().config().foot_lock != lod.foot_lock {
                c.character_mut().set_foot_lock(lod.foot_lock);
            }
            if c.is_retargeted() {
                let on = lod.foot_lock && c.retarget.config.foot_lock;
                if let Some(r) = c.retargeter_mut() {
                    r.set_foot_lock(on);
                }
            }
        }
        if c.goals_stale {
            c.goals_stale = false;
        }
    }
}

/// Stops the character steering when its [`BpmgSteer`] goes.
pub(crate) fn on_steer_removed(removed: On<Remove, BpmgSteer>, mut characters: Query<&mut BpmgCharacter>) {
    if let Ok(mut c) = characters.get_mut(removed.entity) {
        c.character_mut().set_steer(None);
    }
}
