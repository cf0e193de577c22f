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

use glam::{Quat, Vec3};

use super::blend::smoothstep;
use super::cursor::PartCursor;
use super::ik::{self, Chain, Rig, RigPose, TwoBoneConfig};
use crate::contact::{Contacts, Feet};
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// Frames over which a lock engages at touch-down.
pub(crate) const LOCK_IN_FRAMES: f32 = 4.0;

/// Frames over which a released lock hands the foot back to the animation. A short hand-back
/// snaps the foot to the animation and shows as pops; the default is long enough that, with
/// the drift below, the CMU clips show none, and it is smoother than the shortest hand-back
/// tried (measurements: docs/tuning.md, section "Foot-lock release").
pub(crate) const RELEASE_FRAMES: f32 = 20.0;

/// Farthest a lock may be from the animated ankle, as a fraction of the leg's length: the
/// further a lock holds the foot from the animation, the faster it must glide back when it
/// releases, and the nearer, the more a planted foot is dragged along. The default is the
/// least drift at which the generated gaits skate no more than their sources (within 10 %),
/// and at it BPMG's acceleration stays below SMG's on both the CMU clips and the generated
/// set. The price is paid on the Bandai clips' Table 1 windows (each from a warp, so every
/// lock starts fresh), where BPMG's acceleration rises more than SMG's (measurements:
/// docs/tuning.md, section "Foot-lock drift").
pub(crate) const MAX_DRIFT: f32 = 0.1;

/// Most legs whose forward kinematics [`FootLocks::apply`] takes over in one tick (more legs are
/// posed twice, as any leg without a consecutive rig is).
pub(crate) const MAX_DEFERRED_LEGS: usize = 8;

/// Which legs [`FootLocks::deferred`] left to [`FootLocks::apply`]: how many spans, and a bit
/// per leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Deferred {
    pub(crate) len: usize,
    pub(crate) legs: u64,
}

/// The legs of a skeleton, their clips' contacts and, per leg, its [`Rig`] for the fast IK
/// (`None` for a leg that goes through the reference [`ik::apply`]). Shared by every character on
/// the same data.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Legs {
    pub(crate) feet: Feet,
    pub(crate) contacts: Contacts,
    rigs: Vec<Option<Rig>>,
}

impl Legs {
    /// The legs `feet` of `skeleton` with their contacts.
    pub(crate) fn new(skeleton: &Skeleton, feet: Feet, contacts: Contacts) -> Self {
        let rigs = feet.legs().iter().map(|leg| Rig::new(skeleton, Chain::from(leg))).collect();
        Self { feet, contacts, rigs }
    }

    /// The legs of `motion`'s skeleton under `seg` and its clips' foot contacts, or `None`
    /// (with a warning) when the skeleton has no recognisable legs.
    pub(crate) fn find(motion: &crate::motion::MotionSet, seg: &crate::parts::Segmentation) -> Option<Self> {
        match Feet::find(motion.skeleton(), seg) {
            Ok(feet) => {
                let contacts = Contacts::detect(motion, &feet, &crate::contact::ContactConfig::default());
                Some(Self::new(motion.skeleton(), feet, contacts))
            }
            Err(e) => {
                tracing::warn!("foot locking is off: {e}");
                None
            }
        }
    }

    /// How many legs there are.
    pub(crate) fn len(&self) -> usize {
        self.feet.len()
    }

    /// Drops the fast rigs, so every leg goes through the reference [`ik::apply`] (for tests
    /// that compare the two).
    #[cfg(test)]
    pub(crate) fn without_rigs(mut self) -> Self {
        self.rigs.fill(None);
        self
    }
}

/// One leg's lock.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Lock {
    locked: bool,
    /// Where the ankle is held (world space).
    target: Vec3,
    /// How far the lock is engaged, 0 to 1 (rises while locked, falls while released).
    level: f32,
    /// The animated ankle and toe (world space) of the last pose, when there was one.
    last: Option<(Vec3, Vec3)>,
    /// The pole the IK bent the knee toward last, while the lock is engaged.
    pole: Option<Vec3>,
}

impl Lock {
    const FREE: Self = Self { locked: false, target: Vec3::ZERO, level: 0.0, last: None, pole: None };

    /// Rolls the held ankle with the foot while the clip rolls it about its toe (the toe
    /// planted, the heel lifting; `pivot` how much, from the contacts): the ankle then moves as
    /// it turns about the toe in the animation, up and forward as the heel lifts, so the toe
    /// stays planted — never faster than the animated ankle moves. Holding the ankle alone makes
    /// the toe slide as the foot rolls: on the generated gaits the toes slid 0.03–0.05 rest
    /// heights/s held that way; in the sources they stay within 0.005.
    fn roll(&mut self, ankle: Vec3, toe: Vec3, pivot: f32) {
        let Some((last_ankle, last_toe)) = self.last else { return };
        let step = (pivot * ((ankle - toe) - (last_ankle - last_toe)))
            .clamp_length_max((ankle - last_ankle).length());
        self.target += step;
    }

    /// The weight of the IK's rotations now.
    fn weight(&self) -> f32 {
        smoothstep(self.level)
    }

    /// Follows leg `i` (`leg`, its part's cursor `cur`) on the animated ankle and toe of this
    /// tick: rolls the held ankle, locks at touch-down (unless locking is switched off,
    /// `enabled` false), unlocks at lift-off, and keeps the lock within [`MAX_DRIFT`] of the
    /// animation. Returns the weight of the IK's rotations, or `None` when the lock is not
    /// engaged (the leg plays as animated).
    #[allow(clippy::too_many_arguments)]
    fn track(
        &mut self,
        legs: &Legs,
        i: usize,
        leg: &crate::contact::Leg,
        cur: &PartCursor,
        anim: Vec3,
        toe: Option<Vec3>,
        enabled: bool,
    ) -> Option<f32> {
        if self.level > 0.0
            && let Some(toe) = toe
        {
            self.roll(anim, toe, legs.contacts.toe_pivot_weight(cur.clip as usize, cur.frame, i));
        }
        self.last = toe.map(|t| (anim, t));
        let planted = enabled && legs.contacts.planted_weight(cur.clip as usize, cur.frame, i) >= 0.5;
        if planted && !self.locked {
            // Touch-down: hold the foot here — or, while the last lock still lets go, where
            // that lock holds it, so the IK's weight goes on from where it is.
            if self.level <= 0.0 {
                self.target = anim;
            }
            self.locked = true;
        } else if !planted && self.locked {
            self.locked = false;
        }
        let w = self.weight();
        if w <= 0.0 {
            self.pole = None;
            return None;
        }
        let reach = MAX_DRIFT * (leg.thigh + leg.shin);
        let off = self.target - anim;
        let d = off.length();
        if d > reach {
            self.target = anim + off * (reach / d);
        }
        Some(w)
    }
}

/// What one foot-lock pass reads besides the pose ([`FootLocks::apply`]).
#[derive(Clone, Copy)]
pub(crate) struct FootLockPass<'a> {
    pub(crate) skeleton: &'a Skeleton,
    pub(crate) legs: &'a Legs,
    /// The rotation of the transform the pose hangs from (the character's heading).
    pub(crate) world: Quat,
    /// Which frame each leg's part plays.
    pub(crate) cursors: &'a [PartCursor],
    /// The legs left out of forward kinematics (bits, from [`FootLocks::deferred`]).
    pub(crate) deferred: u64,
    /// Whether feet lock at touch-down; off, the locks still let go of the feet they hold.
    pub(crate) enabled: bool,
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

    /// Switches locking on or off for a character with `legs` (none: nothing to lock, and
    /// nothing changes) by its configuration's `foot_lock`, which [`apply`](Self::apply) then
    /// reads. Off, every lock lets go as at lift-off (over [`RELEASE_FRAMES`]) and no foot locks
    /// again; once all have let go the locks stop [`working`](Self::working) and the legs play
    /// as animated. On, a foot locks at its next planted frame, engaging over
    /// [`LOCK_IN_FRAMES`] as at any touch-down. Whether the character has legs.
    pub(crate) fn switch(&mut self, legs: Option<&Legs>, on: bool, foot_lock: &mut bool) -> bool {
        if legs.is_none() {
            return false;
        }
        *foot_lock = on;
        if !on {
            for l in &mut self.locks {
                l.locked = false;
            }
        }
        true
    }

    /// Each lock's IK weight now.
    #[cfg(test)]
    pub(crate) fn weights(&self) -> Vec<f32> {
        self.locks.iter().map(Lock::weight).collect()
    }

    /// Whether the locks need to run this tick: locking is on (`enabled`), or a lock is still
    /// letting go.
    #[inline]
    pub(crate) fn working(&self, enabled: bool) -> bool {
        enabled || self.locks.iter().any(|l| l.level > 0.0)
    }

    /// Prefetches the locks ([`super::prefetch`]).
    #[inline]
    pub(crate) fn prefetch(&self) {
        super::prefetch::slice(&self.locks);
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

    /// The legs whose locks are engaged this tick and whose joints forward kinematics may leave
    /// to [`apply`](Self::apply): their subtree spans, ascending, in `spans`, and a bit per leg
    /// (at most [`MAX_DEFERRED_LEGS`]; legs without a consecutive rig are never left out).
    pub(crate) fn deferred(&self, legs: &Legs, spans: &mut [(u32, u32); MAX_DEFERRED_LEGS]) -> Deferred {
        let mut out = Deferred { len: 0, legs: 0 };
        for (i, (rig, lock)) in legs.rigs.iter().zip(&self.locks).enumerate().take(MAX_DEFERRED_LEGS) {
            let Some(span) = rig.as_ref().and_then(Rig::span) else { continue };
            if lock.weight() <= 0.0 {
                continue;
            }
            // Insert in order of the span's start.
            let mut k = out.len;
            while k > 0 && spans[k - 1].0 > span.0 {
                spans[k] = spans[k - 1];
                k -= 1;
            }
            spans[k] = span;
            out.len += 1;
            out.legs |= 1 << i;
        }
        out
    }

    /// Locks (while locking is `enabled`), releases and solves every leg on the pose just
    /// computed (`pose.model` in world space, hanging from a transform whose rotation is
    /// `pass.world`), writing the corrected local rotations and model transforms of the legs.
    /// The legs in `pass.deferred` (bits from [`deferred`](Self::deferred)) were left out of
    /// forward kinematics: they are posed here from their rigs, and their transforms written
    /// whatever the lock decides.
    pub(crate) fn apply(&mut self, pass: &FootLockPass<'_>, pose: &mut Pose) {
        let FootLockPass { skeleton, legs, world, cursors, deferred, enabled } = *pass;
        let Pose { local_rotations, local_translations, model, .. } = pose;
        let (local_rotations, local_translations, model) =
            (&mut local_rotations[..], &local_translations[..], &mut model[..]);
        for (i, ((leg, rig), lock)) in
            legs.feet.legs().iter().zip(&legs.rigs).zip(&mut self.locks).enumerate()
        {
            let posed = match rig {
                Some(rig) if i < 64 && deferred >> i & 1 == 1 => {
                    Some(RigPose::posed(rig, world, local_rotations, local_translations, model))
                }
                _ => None,
            };
            // The animated hip, knee, ankle and toe.
            let points = match (&posed, rig) {
                (Some(p), Some(rig)) => Some(p.leg_positions(rig)),
                _ => {
                    let at = |j: usize| model.get(j).map(|m| Vec3::from(m.translation));
                    match (at(leg.hip), at(leg.knee), at(leg.ankle)) {
                        (Some(hip), Some(knee), Some(ankle)) => {
                            Some((hip, knee, ankle, leg.toe.and_then(at)))
                        }
                        _ => None,
                    }
                }
            };
            let weight = match (cursors.get(leg.part.unwrap_or(0)), points) {
                (Some(cur), Some((_, _, ankle, toe))) => lock.track(legs, i, leg, cur, ankle, toe, enabled),
                _ => None,
            };
            let (Some(w), Some((hip, knee, anim, toe))) = (weight, points) else {
                // No correction: a leg left out of forward kinematics is posed as animated.
                if let (Some(rig), Some(p)) = (rig, &posed) {
                    p.write(rig, model);
                }
                continue;
            };
            // The leg's model rotations: composed from the local ones (fast), or read back out
            // of the matrices (the reference).
            let composed;
            let before = match (&posed, rig) {
                (Some(p), _) => Some(p),
                (None, Some(r)) => {
                    composed = RigPose::of(r, world, local_rotations);
                    Some(&composed)
                }
                (None, None) => None,
            };
            let foot = before.map_or_else(
                || model.get(leg.ankle).map_or(Quat::IDENTITY, |m| Quat::from_mat3a(&m.matrix3).normalize()),
                RigPose::foot,
            );
            // The foot's heading, level: a rolled foot points down along a leg stretched behind
            // the body, where its own direction would leave the knee's bend plane undefined.
            let forward = toe.map_or(foot * Vec3::Z, |t| t - anim) * Vec3::new(1.0, 0.0, 1.0);
            // Hinge memory: a clip whose knee passes through straight (a little behind the
            // hip–ankle line, then in front) turns the bend direction round in one frame; the
            // lock goes on bending the knee the way it did, or the leg's bend plane would flip
            // about the leg (a knee pop).
            let mut pole = ik::leg_pole(hip, knee, anim, forward);
            if let Some(last) = lock.pole
                && pole.dot(last) < 0.0
            {
                pole = last;
            }
            lock.pole = Some(pole);
            let mut s = ik::solve(hip, knee, anim, lock.target, pole, TwoBoneConfig::default());
            if w < 1.0 {
                // Normalised lerp from the identity: the corrections turn a joint by a few
                // degrees, where it matches slerp to rounding, at a fraction of the cost.
                s.hip = Quat::IDENTITY.lerp(s.hip, w);
                s.knee = Quat::IDENTITY.lerp(s.knee, w);
            }
            match (rig, before) {
                (Some(rig), Some(before)) => {
                    ik::apply_rig(rig, before, &s, Some(foot), local_rotations, local_translations, model);
                }
                _ => ik::apply(
                    skeleton,
                    Chain::from(leg),
                    &s,
                    Some(foot),
                    local_rotations,
                    local_translations,
                    model,
                ),
            }
        }
    }
}
