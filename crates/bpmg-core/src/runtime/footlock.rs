//! Foot locking: a planted foot stays where it touched down.
//!
//! Contacts come from the clips ([`crate::contact::Contacts`], found once per graph set); each
//! tick, after forward kinematics, a leg whose part plays a planted frame keeps its ankle at the
//! world position it had when the contact began, held there by two-bone IK ([`super::ik`]); the
//! foot keeps the animation's world rotation, so it still rolls from heel to toe. The IK's
//! rotations are applied by a weight that rises to 1 over [`LOCK_IN_FRAMES`] when the foot
//! touches down and falls to 0 over [`RELEASE_FRAMES`] when it lifts (through a smoothstep), so
//! the leg never steps: a lock engages and lets go gradually, and a foot planted again while
//! its lock lets go keeps that lock. A lock that the animation leaves further than
//! [`MAX_DRIFT`] of the leg's length (a jump into a clip whose foot is elsewhere, a turn on the
//! spot) is dragged along at that distance rather than stretching the leg.

use glam::{Affine3A, Quat, Vec3};

use super::blend::smoothstep;
use super::cursor::PartCursor;
use super::ik::{self, Chain, TwoBoneConfig};
use crate::contact::{Contacts, Feet};
use crate::skeleton::Skeleton;

/// Frames over which a lock engages at touch-down.
pub(crate) const LOCK_IN_FRAMES: f32 = 4.0;

/// Frames over which a released lock hands the foot back to the animation. Measured on the
/// CMU clips (60 s of seeded requests, BPMG): 6 frames gave 43 pops and acc p99 68 rest
/// heights/s²; 12 gave 0–5 pops; 20 (with the drift below) none and 56.
pub(crate) const RELEASE_FRAMES: f32 = 20.0;

/// Farthest a lock may be from the animated ankle, as a fraction of the leg's length: the
/// further a lock holds the foot from the animation, the faster it must glide back when it
/// releases. Measured with the release above: 0.25 → acc p99 65, 0.1 → 59, 0.05 → 56 (foot
/// skate 0.049, 0.051, 0.060 rest heights/s; the sources' 0.068).
pub(crate) const MAX_DRIFT: f32 = 0.05;

/// One leg's lock.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Lock {
    locked: bool,
    /// Where the ankle is held (world space).
    target: Vec3,
    /// How far the lock is engaged, 0 to 1 (rises while locked, falls while released).
    level: f32,
}

impl Lock {
    const FREE: Self = Self { locked: false, target: Vec3::ZERO, level: 0.0 };

    /// The weight of the IK's rotations now.
    fn weight(&self) -> f32 {
        smoothstep(self.level)
    }
}

/// The locks of every leg of a character.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FootLocks {
    locks: Vec<Lock>,
}

impl FootLocks {
    /// Free locks for `legs` legs.
    pub(crate) fn new(legs: usize) -> Self {
        Self { locks: vec![Lock::FREE; legs] }
    }

    /// Frees every lock (a teleport).
    pub(crate) fn clear(&mut self) {
        self.locks.fill(Lock::FREE);
    }

    /// Lets `frames` frames of time pass for the locks engaging and letting go.
    pub(crate) fn advance(&mut self, frames: f32) {
        for l in &mut self.locks {
            l.level = if l.locked {
                (l.level + frames / LOCK_IN_FRAMES).min(1.0)
            } else {
                (l.level - frames / RELEASE_FRAMES).max(0.0)
            };
        }
    }

    /// Locks, releases and solves every leg on the pose just computed (`model` in world
    /// space), writing the corrected local rotations and model transforms of the legs.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn apply(
        &mut self,
        skeleton: &Skeleton,
        feet: &Feet,
        contacts: &Contacts,
        cursors: &[PartCursor],
        local_rotations: &mut [Quat],
        local_translations: &[Vec3],
        model: &mut [Affine3A],
    ) {
        for (i, (leg, lock)) in feet.legs().iter().zip(&mut self.locks).enumerate() {
            let Some(cur) = cursors.get(leg.part.unwrap_or(0)) else { continue };
            let Some(ankle_m) = model.get(leg.ankle) else { continue };
            let anim = Vec3::from(ankle_m.translation);
            let planted = contacts.planted_weight(cur.clip as usize, cur.frame, i) >= 0.5;
            if planted && !lock.locked {
                // Touch-down: hold the foot here — or, while the last lock still lets go, where
                // that lock holds it, so the IK's weight goes on from where it is.
                if lock.level <= 0.0 {
                    lock.target = anim;
                }
                lock.locked = true;
            } else if !planted && lock.locked {
                lock.locked = false;
            }
            let w = lock.weight();
            if w <= 0.0 {
                continue;
            }
            let reach = MAX_DRIFT * (leg.thigh + leg.shin);
            let off = lock.target - anim;
            if off.length() > reach {
                lock.target = anim + off * (reach / off.length());
            }
            let foot = Quat::from_mat3a(&ankle_m.matrix3).normalize();
            let forward = leg
                .toe
                .and_then(|t| model.get(t))
                .map_or(foot * Vec3::Z, |m| Vec3::from(m.translation) - anim);
            let chain = Chain::from(leg);
            let mut s = ik::solve_pose(model, chain, lock.target, forward, TwoBoneConfig::default());
            s.hip = Quat::IDENTITY.slerp(s.hip, w);
            s.knee = Quat::IDENTITY.slerp(s.knee, w);
            ik::apply(skeleton, chain, &s, Some(foot), local_rotations, local_translations, model);
        }
    }
}
