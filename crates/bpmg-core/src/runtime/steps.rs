//! The pose steps both players run each tick, over a caller-owned [`Pose`]: sample joints
//! (with their inertial offsets), then place the body and pose it ([`Body::pose`]: local to
//! model, then the foot-lock pass). [`super::Character`] runs them per part, with seams and
//! crossfades between; [`super::MatchingCharacter`] on its one clip.

use glam::{Affine3A, Quat, Vec3};

use super::cursor::PartCursor;
use super::footlock::{FootLockPass, FootLocks, Legs, MAX_DEFERRED_LEGS};
use super::inertia::{Decay, exp_rotation};
use crate::pose::sample::Frames;
use crate::pose::{Ground, Pose, local_to_model};

/// The sample step: each joint of `joints` gets its rotation at `frames`, turned by its
/// inertial offset (`offset`: the decay now and every joint's initial offset and velocity)
/// while one decays.
#[inline]
pub(crate) fn sample_joints(
    frames: &Frames<'_>,
    joints: impl Iterator<Item = usize>,
    offset: Option<(Decay, &[Vec3], &[Vec3])>,
    out: &mut [Quat],
) {
    match offset {
        Some((d, x0, v0)) => {
            for j in joints {
                out[j] = exp_rotation(d.offset(x0[j], v0[j])) * frames.rotation(j);
            }
        }
        None => {
            for j in joints {
                out[j] = frames.rotation(j);
            }
        }
    }
}

/// What posing a sampled skeleton needs besides the pose: the skeleton, its parents, its legs
/// (when feet lock) and where the character stands.
pub(crate) struct Body<'a> {
    pub(crate) skeleton: &'a crate::skeleton::Skeleton,
    pub(crate) parents: &'a [u32],
    pub(crate) legs: Option<&'a Legs>,
    /// Whether feet lock at touch-down (the configuration's `foot_lock`); off, the locks still
    /// let go of the feet they hold.
    pub(crate) foot_lock: bool,
    pub(crate) ground: Ground,
}

impl Body<'_> {
    /// Local to model into world space, then the foot locks (`cursors` say which frame each
    /// leg's part plays). The legs whose locks are engaged are posed once, by the locks, instead
    /// of by local to model and again by the locks.
    pub(crate) fn pose(&self, locks: &mut FootLocks, cursors: &[PartCursor], pose: &mut Pose) {
        let world = Affine3A::from_rotation_translation(self.ground.rotation(), self.ground.offset);
        let Some(legs) = self.legs.filter(|_| locks.working(self.foot_lock)) else {
            local_to_model(self.parents, world, pose, &[]);
            return;
        };
        let mut spans = [(0, 0); MAX_DEFERRED_LEGS];
        let deferred = locks.deferred(legs, &mut spans);
        local_to_model(self.parents, world, pose, &spans[..deferred.len]);
        let pass = FootLockPass {
            skeleton: self.skeleton,
            legs,
            world: self.ground.rotation(),
            cursors,
            deferred: deferred.legs,
            enabled: self.foot_lock,
        };
        locks.apply(&pass, pose);
    }
}
