//! Analytic two-bone IK (hip–knee–ankle) on model-space poses, for foot locking.
//!
//! The runtime runs forward kinematics first, then corrects each locked leg: [`solve`] reads the
//! hip, knee and ankle positions of the pose, and returns two model-space delta rotations that
//! move the ankle onto the target; [`apply`] writes them into the local rotations and recomputes
//! the model transforms of the leg's joints. Nothing here allocates.
//!
//! The solution keeps the knee a hinge: the knee turns only about the current bend axis (the
//! normal of the hip–knee–ankle plane), then the whole leg turns rigidly about the hip so that
//! thigh and bend plane land where the target triangle needs them. The bend plane is chosen by a
//! pole direction; [`leg_pole`] derives it from the pose (the knee's current bend, or the foot's
//! forward direction when the leg is nearly straight), so a target at the current ankle changes
//! nothing.
//!
//! A leg that must stretch further than [`TwoBoneConfig::softness`] short of its full length
//! reaches less and less of the remaining distance (an exponential approach, continuous and with
//! a continuous first derivative): the knee never snaps straight, and the knee angle stays a
//! continuous function of the target distance. Targets nearer the hip than the two bones can fold
//! are clamped the other way. Degenerate input (zero-length bones, a target at the hip, a pole
//! along the leg, non-finite values) gives a finite answer, the identity where nothing sensible
//! exists.
//!
//! How the runtime uses it, per tick after forward kinematics, for each [`crate::contact::Leg`]
//! whose lock is on (all in the space of `model`, which is world space in `Character::pose`):
//!
//! ```text
//! let chain = Chain::from(leg);
//! // The foot's forward direction: toe − ankle from `model` (or the root's facing without a toe).
//! let target = animated_ankle.lerp(locked_ankle, lock_weight);
//! let s = solve_pose(&model, chain, target, forward, TwoBoneConfig::default());
//! // Keep the foot's locked world rotation (slerped by the same weight), or pass None.
//! apply(skeleton, chain, &s, Some(foot_rotation), &mut local_rotations, &local_translations, &mut model);
//! ```
//!
//! `apply` touches only the leg's own joints (`leg.subtree`), so legs can be solved one after
//! the other on the same pose.

use glam::{Affine3A, Mat3A, Quat, Vec3, Vec3A};

use crate::skeleton::Skeleton;

/// Parameters of the solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TwoBoneConfig {
    /// Width of the soft limit, a fraction of thigh + shin: targets up to `1 − softness` of the
    /// full length are reached exactly, farther ones approach full extension exponentially and
    /// never reach it. Default 0.02 (the leg reaches within 0.75 % of its length when the target
    /// lies at full extension). 0 disables the soft limit (the leg then snaps straight).
    pub(crate) softness: f32,
}

impl Default for TwoBoneConfig {
    fn default() -> Self {
        Self { softness: 0.02 }
    }
}

/// The result of [`solve`]: rotate the leg (the hip joint and everything below it) by `hip`
/// about the hip, then the shin (the knee joint and everything below it) by `knee` about the
/// knee's new position. Both are model-space rotations: the hip joint's new model rotation is
/// `hip * old`, the knee joint's `knee * hip * old`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct TwoBone {
    /// Model-space delta of the hip joint.
    pub(crate) hip: Quat,
    /// Model-space delta of the knee joint, applied after `hip`.
    pub(crate) knee: Quat,
    /// Where the ankle ends up (the target, or the nearest point the leg reaches toward it).
    pub(crate) ankle: Vec3,
    /// Whether `ankle` is the target (within the solver's precision): false when the target is
    /// out of reach or inside the soft limit.
    pub(crate) reached: bool,
}

impl TwoBone {
    /// No change: the ankle stays at `ankle`.
    #[must_use]
    pub(crate) fn identity(ankle: Vec3) -> Self {
        Self { hip: Quat::IDENTITY, knee: Quat::IDENTITY, ankle, reached: false }
    }
}

/// Joints of one leg, as [`apply`] needs them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chain<'a> {
    /// The joint whose rotation swings the thigh (it sits at the hip).
    pub(crate) hip: usize,
    /// The joint whose rotation swings the shin (it sits at the knee), below `hip`.
    pub(crate) knee: usize,
    /// The foot joint, below `knee`.
    pub(crate) ankle: usize,
    /// The joint below the ankle (the ball of the foot), if any.
    pub(crate) toe: Option<usize>,
    /// `hip` and every joint below it, ascending (skeleton order, so parents come first).
    pub(crate) subtree: &'a [usize],
}

impl<'a> From<&'a crate::contact::Leg> for Chain<'a> {
    fn from(leg: &'a crate::contact::Leg) -> Self {
        Self { hip: leg.hip, knee: leg.knee, ankle: leg.ankle, toe: leg.toe, subtree: &leg.subtree }
    }
}

/// The distance the leg reaches for a target `d` from the hip: `d` up to `limit − soft`, then
/// `limit − soft · e^{−(d − (limit − soft))/soft}`, which meets `d` with the same slope and
/// approaches `limit` without reaching it.
#[must_use]
pub(crate) fn soft_reach(d: f32, limit: f32, soft: f32) -> f32 {
    let start = limit - soft;
    if soft <= 0.0 || d <= start {
        return d.min(limit);
    }
    limit - soft * (-(d - start) / soft).exp()
}

/// The unit component of `v` perpendicular to the unit vector `axis`, or `None` when `v` is
/// (nearly) along it.
fn perpendicular(v: Vec3A, axis: Vec3A) -> Option<Vec3A> {
    let p = v - axis * v.dot(axis);
    // |p| > 10⁻⁶ |v|, compared squared: one square root, not two.
    let l2 = p.length_squared();
    (l2.is_finite() && l2 > 0.0 && l2 > 1e-12 * v.length_squared()).then(|| p * l2.sqrt().recip())
}

/// A quaternion that is unit length up to rounding (a product of unit quaternions, or one read
/// off a rotation matrix), brought back to unit length by one Newton step of `1/√(q·q)` — no
/// square root or division on the leg's chain of dependent products, to within 4·10⁻⁷ for
/// `|q|² − 1` up to 10⁻³ — or normalised outright when it is further off.
#[inline]
fn renormalized(q: Quat) -> Quat {
    let n2 = q.length_squared();
    if (n2 - 1.0).abs() < 1e-3 { q * (1.5 - 0.5 * n2) } else { q.normalize() }
}

/// Knee offsets from the hip–ankle line below this fraction of the leg's length count as a
/// straight leg in [`leg_pole`], whose pole then leans on the forward direction.
const STRAIGHT_BEND: f32 = 0.05;

/// A pole for [`solve`] from the current pose: the knee's bend direction (its offset from the
/// hip–ankle line) when the knee is bent, blended continuously into `forward` (the foot's forward
/// direction, toe − ankle, or the character's facing) as the leg straightens, where the bend
/// direction means nothing. With the current bend as pole, a target at the current ankle leaves
/// a bent leg exactly as it is.
#[must_use]
pub(crate) fn leg_pole(hip: Vec3, knee: Vec3, ankle: Vec3, forward: Vec3) -> Vec3 {
    let [hip, knee, ankle, forward] = [hip, knee, ankle, forward].map(Vec3A::from);
    let axis = (ankle - hip).normalize_or_zero();
    let bend = (knee - hip) - axis * (knee - hip).dot(axis);
    let straight = STRAIGHT_BEND * ((knee - hip).length() + (ankle - knee).length());
    // 1 for a straight leg, 0 from a bend of `straight` on, smooth in between.
    let lean = if straight > 0.0 { (1.0 - bend.length() / straight).clamp(0.0, 1.0) } else { 1.0 };
    let pole = bend + forward.normalize_or_zero() * (straight * lean * lean);
    if pole.is_finite() { pole.into() } else { Vec3::ZERO }
}

/// Solves the leg with hip, knee and ankle at `hip`, `knee`, `ankle` (model space) for the
/// ankle target `target`, bending the knee toward `pole` (its component perpendicular to the
/// hip–target line; when that vanishes, the current bend direction; then any).
#[must_use]
pub(crate) fn solve(
    hip: Vec3,
    knee: Vec3,
    ankle: Vec3,
    target: Vec3,
    pole: Vec3,
    config: TwoBoneConfig,
) -> TwoBone {
    if !(hip.is_finite() && knee.is_finite() && ankle.is_finite() && target.is_finite()) {
        return TwoBone::identity(if ankle.is_finite() { ankle } else { Vec3::ZERO });
    }
    let pole = if pole.is_finite() { pole } else { Vec3::ZERO };
    let (thigh, shin) = (knee - hip, ankle - knee);
    let (l1, l2) = (thigh.length(), shin.length());
    let total = l1 + l2;
    let tiny = 1e-6 * total;
    if !total.is_finite() || total <= 1e-30 {
        return TwoBone::identity(ankle);
    }
    if l1 <= tiny || l2 <= tiny {
        return solve_one_bone(hip, knee, ankle, target, l1, l2);
    }
    // The rest in SIMD vectors (a leg solve is a chain of dependent vector steps).
    let [hip, ankle, target, pole, thigh, shin] = [hip, ankle, target, pole, thigh, shin].map(Vec3A::from);
    let to_target = target - hip;
    let d_target = to_target.length();
    // The direction to reach in: toward the target, or along the leg when it is at the hip.
    let u = if d_target > tiny {
        to_target / d_target
    } else {
        (ankle - hip).try_normalize().unwrap_or(thigh / l1)
    };
    let soft = config.softness.clamp(0.0, 0.5) * total;
    let min_reach = (l1 - l2).abs();
    let d = soft_reach(d_target, total, soft).clamp(min_reach, total);
    // The bend direction in the target plane.
    let w = perpendicular(pole, u)
        .or_else(|| perpendicular(thigh, u))
        .unwrap_or_else(|| u.any_orthonormal_vector());

    // Current bend: the angle between thigh and shin directions (0 = straight, up to π), as
    // its cosine and sine, about the normal of the hip–knee–ankle plane.
    let x0 = thigh / l1;
    let cross = thigh.cross(shin);
    let n0 = bend_normal(cross, x0, w, u);
    let inv = 1.0 / (l1 * l2);
    let (cos0, sin0) = (thigh.dot(shin) * inv, cross.length() * inv);
    // Wanted bend: |hip → ankle|² = l1² + l2² + 2 l1 l2 cos(bend), its sine ≥ 0.
    let cos1 = ((d * d - l1 * l1 - l2 * l2) * (0.5 * inv)).clamp(-1.0, 1.0);
    let sin1 = (1.0 - cos1 * cos1).max(0.0).sqrt();
    // The knee turns by the difference: cos and sin of (bend1 − bend0).
    let knee_bend = turn_about(n0, cos1 * cos0 + sin1 * sin0, sin1 * cos0 - cos1 * sin0);

    // Target triangle: knee at angle `alpha` from the hip–ankle line, toward w.
    let cos_a = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d.max(tiny))).clamp(-1.0, 1.0);
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let x1 = cos_a * u + sin_a * w;
    // thigh' × shin' = d sin(alpha) (w × u): the new plane normal, defined even when straight.
    let n1 = w.cross(u);
    // The rigid turn taking (thigh direction, bend normal) to the new ones. Both frames are
    // orthonormal (n ⟂ x), so the matrix is a rotation.
    let f0 = Mat3A::from_cols(x0, n0.cross(x0), n0);
    let f1 = Mat3A::from_cols(x1, n1.cross(x1), n1);
    let turn = renormalized(Quat::from_mat3a(&(f1 * f0.transpose())));
    // The shin's delta in the frame after the turn: turn · bend · turn⁻¹.
    let knee_delta = renormalized(turn * knee_bend * turn.conjugate());
    let new_knee = hip + turn * thigh;
    let new_ankle = new_knee + knee_delta * (turn * shin);
    let result = TwoBone {
        hip: turn,
        knee: knee_delta,
        ankle: new_ankle.into(),
        // Neither the soft limit nor the fold limit moved the target.
        reached: d_target >= min_reach && d_target <= total - soft && d_target > tiny,
    };
    if result.hip.is_finite() && result.knee.is_finite() && result.ankle.is_finite() {
        result
    } else {
        TwoBone::identity(ankle.into())
    }
}

/// The normal of the hip–knee–ankle plane the knee bends about, from `cross` = thigh × shin
/// (`x0` the thigh's direction). A straight
/// leg has no plane; it bends toward the pole's direction in the target plane (`w × x0`), then
/// toward the target (`u × x0`), then anywhere.
#[inline]
fn bend_normal(cross: Vec3A, x0: Vec3A, w: Vec3A, u: Vec3A) -> Vec3A {
    perpendicular(cross, x0)
        .or_else(|| perpendicular(w.cross(x0), x0))
        .or_else(|| perpendicular(u.cross(x0), x0))
        .unwrap_or_else(|| x0.any_orthonormal_vector())
}

/// The rotation about the unit `axis` by the angle whose cosine and sine are `cos` and `sin`
/// (`cos² + sin² = 1`), without trigonometry: the half-angle quaternion is `(axis · sin,
/// 1 + cos)` normalised, exact up to rounding except at a half turn, which it takes directly.
/// (The reference `Quat::from_axis_angle(axis, sin.atan2(cos))` is what a test compares with.)
#[inline]
fn turn_about(axis: Vec3A, cos: f32, sin: f32) -> Quat {
    let w = 1.0 + cos;
    if w <= 1e-6 {
        return Quat::from_xyzw(axis.x, axis.y, axis.z, 0.0);
    }
    let v = axis * sin;
    Quat::from_xyzw(v.x, v.y, v.z, w).normalize()
}

/// A leg with one bone of zero length: one rotation aims the remaining bone at the target.
fn solve_one_bone(hip: Vec3, knee: Vec3, ankle: Vec3, target: Vec3, l1: f32, l2: f32) -> TwoBone {
    // Whichever joint the real bone hangs from turns it toward the target.
    let (pivot, tip) = if l1 > l2 { (hip, knee) } else { (knee, ankle) };
    let (Some(from), Some(to)) = ((tip - pivot).try_normalize(), (target - pivot).try_normalize()) else {
        return TwoBone::identity(ankle);
    };
    let q = Quat::from_rotation_arc(from, to).normalize();
    if !q.is_finite() {
        return TwoBone::identity(ankle);
    }
    let new_ankle = pivot + q * (ankle - pivot);
    let reached = (new_ankle - target).length() <= 1e-4 * (l1 + l2).max(1.0);
    if l1 > l2 {
        TwoBone { hip: q, knee: Quat::IDENTITY, ankle: new_ankle, reached }
    } else {
        TwoBone { hip: Quat::IDENTITY, knee: q, ankle: new_ankle, reached }
    }
}

/// [`solve`] on a posed skeleton: positions read from `model`, the pole from the pose
/// ([`leg_pole`] with `forward`). Returns the identity when an index is out of range.
#[must_use]
#[cfg(test)]
pub(crate) fn solve_pose(
    model: &[Affine3A],
    chain: Chain<'_>,
    target: Vec3,
    forward: Vec3,
    config: TwoBoneConfig,
) -> TwoBone {
    let at = |j: usize| model.get(j).map(|m| Vec3::from(m.translation));
    let (Some(hip), Some(knee), Some(ankle)) = (at(chain.hip), at(chain.knee), at(chain.ankle)) else {
        return TwoBone::identity(target);
    };
    solve(hip, knee, ankle, target, leg_pole(hip, knee, ankle, forward), config)
}

/// The rotation part of a model transform (FK of unit quaternions has no scale).
#[inline]
fn rotation_of(m: &Affine3A) -> Quat {
    Quat::from_mat3a(&m.matrix3).normalize()
}

/// Writes a [`TwoBone`] solution into a pose: the local rotations of the hip and knee joints
/// (and of the ankle when `ankle_rotation` gives the foot's model-space rotation to keep, so
/// the foot stays flat where it was locked rather than tilting with the shin), and the model
/// transforms of `chain.subtree`, recomputed from their parents in skeleton order. `model` must
/// hold the pose the solution was computed from, with parents' transforms (including the
/// world placement) above the hip. Does nothing when an index is out of range.
pub(crate) fn apply(
    skeleton: &Skeleton,
    chain: Chain<'_>,
    solution: &TwoBone,
    ankle_rotation: Option<Quat>,
    local_rotations: &mut [Quat],
    local_translations: &[Vec3],
    model: &mut [Affine3A],
) {
    let n = skeleton.len().min(local_rotations.len()).min(local_translations.len()).min(model.len());
    if chain.hip >= n || chain.knee >= n || chain.ankle >= n || chain.subtree.iter().any(|&j| j >= n) {
        return;
    }
    let new_hip = (solution.hip * rotation_of(&model[chain.hip])).normalize();
    let new_knee = (solution.knee * solution.hip * rotation_of(&model[chain.knee])).normalize();
    for &j in chain.subtree {
        let parent = skeleton.parent(j).map_or(Affine3A::IDENTITY, |p| model[p]);
        let wanted = if j == chain.hip {
            Some(new_hip)
        } else if j == chain.knee {
            Some(new_knee)
        } else if j == chain.ankle {
            ankle_rotation
        } else {
            None
        };
        if let Some(q) = wanted.filter(|q| q.is_finite()) {
            local_rotations[j] = (rotation_of(&parent).inverse() * q).normalize();
        }
        model[j] = parent * Affine3A::from_rotation_translation(local_rotations[j], local_translations[j]);
    }
}

/// Subtree joints a [`Rig`] handles without falling back to [`apply`] (the legs of the CMU and
/// Bandai skeletons have four or five; the rig's fixed arrays are copied per leg and tick).
pub(crate) const RIG_MAX_JOINTS: usize = 8;

/// Where a [`Rig`] joint's parent is.
const ABOVE: u32 = u32::MAX;

/// What [`apply_rig`] writes into a rig joint's local rotation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Hip,
    Knee,
    Ankle,
    Other,
}

/// One joint of a [`Rig`]'s subtree.
#[derive(Clone, Copy, Debug, PartialEq)]
struct RigJoint {
    joint: u32,
    /// The parent's index in the rig's subtree, or [`ABOVE`] for the hip (whose parent lies above
    /// the leg, or is the world).
    parent: u32,
    role: Role,
}

/// A leg prepared for [`apply_rig`], the fast form of [`apply`]: the joints from the skeleton's
/// root down to the hip's parent, whose local rotations compose the model rotation above the
/// leg, and the leg's subtree with each joint's parent inside it. With them the model rotations
/// the solution needs come from quaternion products instead of being read back out of the model
/// matrices.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Rig {
    /// Root first, down to the hip's parent.
    above: Vec<u32>,
    /// The hip's parent joint.
    hip_parent: u32,
    joints: Vec<RigJoint>,
    /// The subtree as a joint range `start..end`, when its joints are consecutive (a skeleton
    /// in depth-first order): forward kinematics can then leave the whole leg to [`apply_rig`]
    /// (see [`RigPose::posed`]).
    span: Option<(u32, u32)>,
    /// Indices into the subtree of the knee, the ankle and the toe (`u32::MAX`: none).
    knee_at: u32,
    ankle_at: u32,
    toe_at: u32,
}

impl Rig {
    /// The rig of `chain` on `skeleton`, or `None` when the chain's indices are out of range,
    /// its subtree is not `hip` and joints below it in skeleton order, the hip is the root, or it
    /// has more than [`RIG_MAX_JOINTS`] joints (such legs go through [`apply`]).
    pub(crate) fn new(skeleton: &Skeleton, chain: Chain<'_>) -> Option<Self> {
        let n = skeleton.len();
        if chain.subtree.first() != Some(&chain.hip)
            || chain.subtree.len() > RIG_MAX_JOINTS
            || chain.subtree.iter().any(|&j| j >= n)
            || chain.knee >= n
            || chain.ankle >= n
        {
            return None;
        }
        let mut above = Vec::new();
        let mut j = skeleton.parent(chain.hip);
        while let Some(a) = j {
            above.push(a as u32);
            j = skeleton.parent(a);
        }
        above.reverse();
        // A hip at the root hangs from the world, not from a joint: [`apply`] handles it.
        let hip_parent = *above.last()?;
        let mut joints = Vec::with_capacity(chain.subtree.len());
        for (i, &j) in chain.subtree.iter().enumerate() {
            let parent = if i == 0 {
                ABOVE
            } else {
                let p = skeleton.parent(j)?;
                chain.subtree[..i].iter().position(|&s| s == p)? as u32
            };
            let role = match j {
                _ if j == chain.hip => Role::Hip,
                _ if j == chain.knee => Role::Knee,
                _ if j == chain.ankle => Role::Ankle,
                _ => Role::Other,
            };
            joints.push(RigJoint { joint: j as u32, parent, role });
        }
        let at = |r: Role| joints.iter().position(|rj| rj.role == r).map(|i| i as u32);
        let (knee_at, ankle_at) = (at(Role::Knee)?, at(Role::Ankle)?);
        let toe_at =
            chain.toe.and_then(|t| chain.subtree.iter().position(|&s| s == t)).map_or(u32::MAX, |i| i as u32);
        let start = chain.hip;
        let span = chain
            .subtree
            .iter()
            .enumerate()
            .all(|(i, &j)| j == start + i)
            .then_some((start as u32, (start + chain.subtree.len()) as u32));
        Some(Self { above, hip_parent, joints, span, knee_at, ankle_at, toe_at })
    }

    /// The subtree's joint range, when its joints are consecutive.
    #[must_use]
    pub(crate) fn span(&self) -> Option<(u32, u32)> {
        self.span
    }
}

/// The model rotations of a [`Rig`]'s leg on a pose: above the hip, and of each subtree joint.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RigPose {
    above: Quat,
    joints: [Quat; RIG_MAX_JOINTS],
    ankle: usize,
    /// The model positions of the subtree's joints, from [`posed`](Self::posed).
    positions: [Vec3A; RIG_MAX_JOINTS],
}

impl RigPose {
    /// The leg's model rotations from the local rotations, the world's rotation first (the
    /// rotation part of the transform the pose's root hangs from).
    #[must_use]
    pub(crate) fn of(rig: &Rig, world: Quat, local_rotations: &[Quat]) -> Self {
        let above = rig.above.iter().fold(world, |q, &a| q * local_rotations[a as usize]);
        let mut joints = [Quat::IDENTITY; RIG_MAX_JOINTS];
        let mut ankle = 0;
        for (i, rj) in rig.joints.iter().enumerate() {
            let parent = if rj.parent == ABOVE { above } else { joints[rj.parent as usize] };
            joints[i] = parent * local_rotations[rj.joint as usize];
            if rj.role == Role::Ankle {
                ankle = i;
            }
        }
        Self { above, joints, ankle, positions: [Vec3A::ZERO; RIG_MAX_JOINTS] }
    }

    /// [`of`](Self::of), with the model positions of the subtree's joints too, for a leg whose
    /// model transforms forward kinematics left out (`model` holds the hip's parent's): the
    /// positions come from the model rotations, three products per joint instead of a matrix
    /// product, and [`apply_rig`] writes the leg's transforms once.
    #[must_use]
    pub(crate) fn posed(
        rig: &Rig,
        world: Quat,
        local_rotations: &[Quat],
        local_translations: &[Vec3],
        model: &[Affine3A],
    ) -> Self {
        let mut pose = Self::of(rig, world, local_rotations);
        let top = model[rig.hip_parent as usize].translation;
        for (i, rj) in rig.joints.iter().enumerate() {
            let (parent_q, parent_p) = if rj.parent == ABOVE {
                (pose.above, top)
            } else {
                (pose.joints[rj.parent as usize], pose.positions[rj.parent as usize])
            };
            pose.positions[i] = parent_p + parent_q * Vec3A::from(local_translations[rj.joint as usize]);
        }
        pose
    }

    /// Writes the leg's model transforms as posed (a pose from [`posed`](Self::posed)): a leg
    /// that forward kinematics left out and that nothing corrects.
    pub(crate) fn write(&self, rig: &Rig, model: &mut [Affine3A]) {
        for ((rj, &q), &p) in rig.joints.iter().zip(&self.joints).zip(&self.positions) {
            model[rj.joint as usize] = Affine3A::from_rotation_translation(q, p.into());
        }
    }

    /// The model positions of the hip, knee, ankle and toe (a pose from
    /// [`posed`](Self::posed)).
    #[must_use]
    pub(crate) fn leg_positions(&self, rig: &Rig) -> (Vec3, Vec3, Vec3, Option<Vec3>) {
        let at = |i: u32| Vec3::from(self.positions[i as usize]);
        let toe = (rig.toe_at != u32::MAX).then(|| at(rig.toe_at));
        (at(0), at(rig.knee_at), at(rig.ankle_at), toe)
    }

    /// The foot's (ankle joint's) model rotation.
    #[must_use]
    pub(crate) fn foot(&self) -> Quat {
        self.joints[self.ankle]
    }
}

/// [`apply`] for a [`Rig`], with the model rotations of the pose the solution was computed from
/// (`before`, from [`RigPose::of`] on the same local rotations): writes the same local rotations
/// and model transforms, up to rounding, without reading rotations back out of matrices.
pub(crate) fn apply_rig(
    rig: &Rig,
    before: &RigPose,
    solution: &TwoBone,
    ankle_rotation: Option<Quat>,
    local_rotations: &mut [Quat],
    local_translations: &[Vec3],
    model: &mut [Affine3A],
) {
    let mut after = [Quat::IDENTITY; RIG_MAX_JOINTS];
    for (i, rj) in rig.joints.iter().enumerate() {
        let j = rj.joint as usize;
        let (parent_q, parent_m) = if rj.parent == ABOVE {
            (before.above, model[rig.hip_parent as usize])
        } else {
            (after[rj.parent as usize], model[rig.joints[rj.parent as usize].joint as usize])
        };
        let wanted = match rj.role {
            Role::Hip => Some(solution.hip * before.joints[i]),
            Role::Knee => Some(solution.knee * solution.hip * before.joints[i]),
            Role::Ankle => ankle_rotation,
            Role::Other => None,
        };
        // The joint's model rotation: the one wanted (its local rotation made to give it), or
        // its local rotation under its parent's.
        after[i] = match wanted.filter(|q| q.is_finite()) {
            Some(q) => {
                local_rotations[j] = renormalized(parent_q.conjugate() * q);
                q
            }
            None => parent_q * local_rotations[j],
        };
        // The model transform from the model rotation (one matrix from a quaternion instead of
        // a local matrix and a matrix product).
        let at = parent_m.transform_point3a(local_translations[j].into());
        model[j] = Affine3A::from_rotation_translation(after[i], at.into());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::rng::SplitMix64 as Rng;
    use crate::skeleton::Joint;

    fn random_vec(rng: &mut Rng, scale: f32) -> Vec3 {
        Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * scale
    }

    /// Applies a solution to the three points the way the pose does.
    fn moved(hip: Vec3, knee: Vec3, ankle: Vec3, s: &TwoBone) -> (Vec3, Vec3) {
        let k = hip + s.hip * (knee - hip);
        let a = k + s.knee * (s.hip * (ankle - knee));
        (k, a)
    }

    /// A random leg (bone lengths 0.2–1.2) bent somewhere, and a pole.
    fn random_leg(rng: &mut Rng) -> (Vec3, Vec3, Vec3, Vec3) {
        let hip = random_vec(rng, 2.0);
        let l1 = 0.2 + rng.unit();
        let l2 = 0.2 + rng.unit();
        let knee = hip + random_vec(rng, 1.0).normalize_or(Vec3::NEG_Y) * l1;
        let ankle = knee + random_vec(rng, 1.0).normalize_or(Vec3::NEG_Y) * l2;
        (hip, knee, ankle, random_vec(rng, 1.0))
    }

    #[test]
    fn renormalising_brings_near_unit_quaternions_to_unit_length() {
        let mut rng = Rng::new(9);
        for _ in 0..10_000 {
            let q = Quat::from_scaled_axis(random_vec(&mut rng, 3.0));
            // Off by up to the branch's limit, and far off (the full normalisation).
            for scale in [1.0 + 4e-4 * rng.symmetric(), 1.0 + 0.3 * rng.unit(), 0.01] {
                let r = renormalized(q * scale);
                assert!((r.length() - 1.0).abs() < 1e-6, "{scale}: {}", r.length());
                assert!(r.dot(q) > 1.0 - 1e-6);
            }
        }
    }

    #[test]
    fn a_turn_from_cosine_and_sine_is_the_axis_angle_rotation() {
        let mut rng = Rng::new(10);
        for k in 0..20_000 {
            let axis = random_vec(&mut rng, 1.0).normalize_or(Vec3::X);
            // Angles over the whole circle, and the half turn itself.
            let angle = if k == 0 { std::f32::consts::PI } else { std::f32::consts::PI * rng.symmetric() };
            let q = turn_about(axis.into(), angle.cos(), angle.sin());
            let reference = Quat::from_axis_angle(axis, angle);
            let diff = (q * reference.conjugate()).normalize();
            assert!(diff.w.abs() > 1.0 - 1e-6, "angle {angle}: {q} against {reference}");
            assert!((q.length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn reaches_reachable_targets() {
        let mut rng = Rng::new(11);
        let config = TwoBoneConfig::default();
        let mut worst = 0.0f32;
        for _ in 0..20_000 {
            let (hip, knee, ankle, pole) = random_leg(&mut rng);
            let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
            let lo = (l1 - l2).abs() * 1.001 + 1e-3;
            let hi = (l1 + l2) * (1.0 - config.softness);
            let dist = lo + (hi - lo) * rng.unit();
            let target = hip + random_vec(&mut rng, 1.0).normalize_or(Vec3::X) * dist;
            let s = solve(hip, knee, ankle, target, pole, config);
            let (k, a) = moved(hip, knee, ankle, &s);
            let err = (a - target).length();
            worst = worst.max(err);
            assert!(err < 1e-4, "missed by {err}");
            assert!(s.reached);
            assert!(((k - hip).length() - l1).abs() < 1e-4 && ((a - k).length() - l2).abs() < 1e-4);
            assert!((s.ankle - a).length() < 1e-4);
        }
        eprintln!("two-bone IK: worst miss over 20000 reachable targets {worst:.2e}");
    }

    #[test]
    fn knee_bends_toward_the_pole() {
        let mut rng = Rng::new(12);
        for _ in 0..5_000 {
            let (hip, knee, ankle, pole) = random_leg(&mut rng);
            let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
            let dist = (l1 - l2).abs() + 0.2 * (l1 + l2 - (l1 - l2).abs()) * (1.0 + 3.0 * rng.unit());
            let target = hip + random_vec(&mut rng, 1.0).normalize_or(Vec3::X) * dist;
            let u = (target - hip).normalize();
            if (pole - u * pole.dot(u)).length() < 1e-2 {
                continue;
            }
            let s = solve(hip, knee, ankle, target, pole, TwoBoneConfig::default());
            let (k, _) = moved(hip, knee, ankle, &s);
            let off = (k - hip) - u * (k - hip).dot(u);
            assert!(off.dot(pole) > 0.0, "knee offset {off} against pole {pole}");
        }
    }

    #[test]
    fn knee_stays_a_hinge() {
        // The shin turns about the bend axis only: the knee's relative rotation changes about the
        // thigh-frame axis that was the bend normal.
        let mut rng = Rng::new(13);
        for _ in 0..2_000 {
            let (hip, knee, ankle, _) = random_leg(&mut rng);
            let normal = (knee - hip).cross(ankle - knee).normalize();
            let target = hip + (ankle - hip) * (0.6 + 0.3 * rng.unit()) + random_vec(&mut rng, 0.1);
            let pole = leg_pole(hip, knee, ankle, Vec3::Z);
            let s = solve(hip, knee, ankle, target, pole, TwoBoneConfig::default());
            // Relative shin rotation change (in the hip-turned frame) is about hip·normal.
            let (axis, angle) = s.knee.to_axis_angle();
            let hinge = s.hip * normal;
            if angle.abs() > 1e-3 && (std::f32::consts::TAU - angle).abs() > 1e-3 {
                assert!(axis.cross(hinge).length() < 1e-3, "knee turned about {axis}, hinge {hinge}");
            }
        }
    }

    #[test]
    fn current_ankle_as_target_changes_nothing() {
        let mut rng = Rng::new(14);
        for _ in 0..2_000 {
            let (hip, knee, ankle, _) = random_leg(&mut rng);
            let total = (knee - hip).length() + (ankle - knee).length();
            let axis = (ankle - hip).normalize();
            let bend = ((knee - hip) - axis * (knee - hip).dot(axis)).length();
            if (ankle - hip).length() > 0.97 * total || bend < STRAIGHT_BEND * total {
                // Inside the soft limit the ankle is pulled in a little; a straight leg swings to
                // the forward direction.
                continue;
            }
            let s =
                solve(hip, knee, ankle, ankle, leg_pole(hip, knee, ankle, Vec3::Z), TwoBoneConfig::default());
            let (k, a) = moved(hip, knee, ankle, &s);
            assert!((k - knee).length() < 1e-4 && (a - ankle).length() < 1e-4, "{k} {knee} / {a} {ankle}");
        }
    }

    #[test]
    fn unreachable_targets_clamp_without_nan() {
        let mut rng = Rng::new(15);
        for _ in 0..5_000 {
            let (hip, knee, ankle, pole) = random_leg(&mut rng);
            let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
            let dir = random_vec(&mut rng, 1.0).normalize_or(Vec3::X);
            let far = hip + dir * (l1 + l2) * (1.0 + 10.0 * rng.unit());
            let s = solve(hip, knee, ankle, far, pole, TwoBoneConfig::default());
            let (k, a) = moved(hip, knee, ankle, &s);
            assert!(k.is_finite() && a.is_finite() && s.hip.is_finite() && s.knee.is_finite());
            // Straightened toward the target, short of full extension.
            assert!((a - hip).normalize().dot(dir) > 1.0 - 1e-4);
            let reach = (a - hip).length();
            // Short of full extension (for far targets by less than f32 resolves).
            assert!(
                reach <= (l1 + l2) * (1.0 + 1e-6) && reach > (l1 + l2) * 0.98,
                "reach {reach} of {}",
                l1 + l2
            );
            assert!(!s.reached);
            // Too near: the leg folds as far as it can, toward the target.
            let near = hip + dir * (l1 - l2).abs() * 0.5 * rng.unit();
            let s = solve(hip, knee, ankle, near, pole, TwoBoneConfig::default());
            let (k, a) = moved(hip, knee, ankle, &s);
            assert!(k.is_finite() && a.is_finite());
            assert!(((a - hip).length() - (l1 - l2).abs()).abs() < 1e-3);
        }
    }

    #[test]
    fn degenerate_input_is_finite() {
        let o = Vec3::ZERO;
        let y = Vec3::NEG_Y;
        let cases = [
            // Zero-length thigh, shin, both.
            (o, o, y, Vec3::new(1.0, 0.0, 0.0), Vec3::Z),
            (o, y, y, Vec3::new(1.0, 0.0, 0.0), Vec3::Z),
            (o, o, o, Vec3::new(1.0, 0.0, 0.0), Vec3::Z),
            // Target at the hip.
            (o, y, 2.0 * y, o, Vec3::Z),
            // Straight leg, pole along the leg, target along the leg.
            (o, y, 2.0 * y, 1.5 * y, y),
            (o, y, 2.0 * y, 3.0 * y, Vec3::ZERO),
            // Folded leg (ankle at hip).
            (o, y, o, Vec3::X, Vec3::Z),
            // Non-finite.
            (o, y, 2.0 * y, Vec3::NAN, Vec3::Z),
            (o, y, 2.0 * y, Vec3::X, Vec3::NAN),
            (o, y, 2.0 * y, Vec3::splat(f32::INFINITY), Vec3::Z),
        ];
        for (hip, knee, ankle, target, pole) in cases {
            let s = solve(hip, knee, ankle, target, pole, TwoBoneConfig::default());
            assert!(
                s.hip.is_finite() && s.knee.is_finite() && s.ankle.is_finite(),
                "{hip} {knee} {ankle} {target}"
            );
            assert!((s.hip.length() - 1.0).abs() < 1e-4 && (s.knee.length() - 1.0).abs() < 1e-4);
            let p = leg_pole(hip, knee, ankle, Vec3::Z);
            assert!(p.is_finite());
        }
        // A straight leg bends toward the pole.
        let s = solve(o, y, 2.0 * y, 1.5 * y, Vec3::Z, TwoBoneConfig::default());
        let (k, a) = moved(o, y, 2.0 * y, &s);
        assert!(k.z > 0.1 && (a - 1.5 * y).length() < 1e-4, "{k} {a}");
        // One zero-length bone: the other aims at the target.
        let s = solve(o, o, y, Vec3::X * 3.0, Vec3::Z, TwoBoneConfig::default());
        assert!((s.ankle - Vec3::X).length() < 1e-5);
    }

    #[test]
    fn soft_extension_is_continuous() {
        // Knee angle as the target moves out through the soft limit and past full extension: no
        // step anywhere, and the slope stays bounded.
        let (hip, knee, ankle) = (Vec3::ZERO, Vec3::new(0.0, -1.0, 0.1), Vec3::new(0.0, -2.0, 0.0));
        let config = TwoBoneConfig::default();
        let total = (knee - hip).length() + (ankle - knee).length();
        let steps = 20_000;
        let mut prev: Option<f32> = None;
        let mut max_step = 0.0f32;
        for i in 0..=steps {
            let d = total * (0.9 + 0.3 * i as f32 / steps as f32);
            let target = Vec3::new(0.0, -d, 0.0);
            let s = solve(hip, knee, ankle, target, Vec3::Z, config);
            let (k, a) = moved(hip, knee, ankle, &s);
            let angle = (k - hip).angle_between(a - k);
            assert!(angle.is_finite() && angle > 0.0, "knee straight at {d}");
            if let Some(p) = prev {
                max_step = max_step.max((angle - p).abs());
            }
            prev = Some(angle);
        }
        // 0.3 leg lengths in 20000 steps: a continuous angle moves by well under a degree a step.
        assert!(max_step < 2e-3, "knee angle jumped by {max_step} rad");
        // soft_reach itself: continuous and C¹ at the start of the soft zone.
        let (limit, soft) = (2.0, 0.04);
        let start = limit - soft;
        assert!((soft_reach(start, limit, soft) - start).abs() < 1e-6);
        let slope = (soft_reach(start + 1e-3, limit, soft) - soft_reach(start, limit, soft)) / 1e-3;
        assert!((slope - 1.0).abs() < 0.03, "slope {slope}");
        assert!(soft_reach(limit, limit, soft) < limit && soft_reach(100.0, limit, soft) <= limit);
    }

    #[test]
    fn apply_moves_the_posed_ankle_onto_the_target() {
        // A small skeleton: root, a zero-offset pelvis-side joint, hip, knee, ankle, toe.
        let joints = vec![
            Joint::new("Hips", None, Vec3::ZERO),
            Joint::new("LHipJoint", Some(0), Vec3::ZERO),
            Joint::new("LeftUpLeg", Some(1), Vec3::new(1.0, -1.0, 0.5)),
            Joint::new("LeftLeg", Some(2), Vec3::new(0.5, -7.0, 0.0)),
            Joint::new("LeftFoot", Some(3), Vec3::new(0.5, -7.5, 0.0)),
            Joint::new("LeftToeBase", Some(4), Vec3::new(0.0, -0.6, 2.0)),
            Joint::new("Spine", Some(0), Vec3::new(0.0, 3.0, 0.0)),
        ];
        let skeleton = Skeleton::new(joints, 0).unwrap();
        let mut rng = Rng::new(16);
        let subtree = [2, 3, 4, 5];
        let chain = Chain { hip: 2, knee: 3, ankle: 4, toe: None, subtree: &subtree };
        for _ in 0..500 {
            let mut rot: Vec<Quat> =
                (0..7).map(|_| Quat::from_scaled_axis(random_vec(&mut rng, 0.6)).normalize()).collect();
            let mut tr = skeleton.rest_translations();
            tr[0] = random_vec(&mut rng, 5.0);
            let world =
                Affine3A::from_rotation_translation(Quat::from_rotation_y(rng.symmetric() * 3.0), Vec3::X);
            let mut model = vec![Affine3A::IDENTITY; 7];
            skeleton.local_to_model(&rot, &tr, &mut model);
            for m in &mut model {
                *m = world * *m;
            }
            let ankle_before = Vec3::from(model[4].translation);
            let target = ankle_before + random_vec(&mut rng, 3.0);
            let foot_rot = rotation_of(&model[4]);
            let s = solve_pose(&model, chain, target, Vec3::Z, TwoBoneConfig::default());
            apply(&skeleton, chain, &s, Some(foot_rot), &mut rot, &tr, &mut model);
            // The model transforms are FK of the new local rotations.
            let mut check = vec![Affine3A::IDENTITY; 7];
            skeleton.local_to_model(&rot, &tr, &mut check);
            for (a, b) in model.iter().zip(&check) {
                let b = world * *b;
                assert!((Vec3::from(a.translation) - Vec3::from(b.translation)).length() < 1e-4);
            }
            let ankle = Vec3::from(model[4].translation);
            assert!((ankle - s.ankle).length() < 1e-4);
            if s.reached {
                assert!((ankle - target).length() < 1e-4, "{ankle} vs {target}");
            }
            assert!(rotation_of(&model[4]).dot(foot_rot).abs() > 1.0 - 1e-5, "foot rotation kept");
            assert!(rot.iter().all(|q| q.is_finite()));
        }
        // Out-of-range indices: nothing happens, no panic.
        let bad = Chain { hip: 2, knee: 3, ankle: 99, toe: None, subtree: &subtree };
        let mut rot = vec![Quat::IDENTITY; 7];
        let mut model = vec![Affine3A::IDENTITY; 7];
        let s = solve_pose(&model, bad, Vec3::ONE, Vec3::Z, TwoBoneConfig::default());
        apply(&skeleton, bad, &s, None, &mut rot, &skeleton.rest_translations(), &mut model);
        assert!(rot.iter().all(|q| *q == Quat::IDENTITY));
    }

    #[test]
    fn the_rig_writes_what_the_reference_apply_writes() {
        // A leg with a twist joint between hip and knee and a toe with an end, under a static
        // top and the hips, so the rig's chain above the hip and its parents inside the subtree
        // are both exercised.
        let joints = vec![
            Joint::new("Top", None, Vec3::ZERO),
            Joint::new("Hips", Some(0), Vec3::new(0.0, 9.0, 0.0)),
            Joint::new("LHipJoint", Some(1), Vec3::new(0.5, -0.3, 0.0)),
            Joint::new("LeftUpLeg", Some(2), Vec3::new(1.0, -1.0, 0.5)),
            Joint::new("LeftUpLegTwist", Some(3), Vec3::new(0.2, -3.0, 0.0)),
            Joint::new("LeftLeg", Some(4), Vec3::new(0.3, -4.0, 0.0)),
            Joint::new("LeftFoot", Some(5), Vec3::new(0.5, -7.5, 0.0)),
            Joint::new("LeftToeBase", Some(6), Vec3::new(0.0, -0.6, 2.0)),
            Joint::new("LeftToeEnd", Some(7), Vec3::new(0.0, 0.0, 0.8)),
            Joint::new("Spine", Some(1), Vec3::new(0.0, 3.0, 0.0)),
        ];
        let n = joints.len();
        let skeleton = Skeleton::new(joints, 1).unwrap();
        let subtree = [3, 4, 5, 6, 7, 8];
        let chain = Chain { hip: 3, knee: 5, ankle: 6, toe: Some(7), subtree: &subtree };
        let rig = Rig::new(&skeleton, chain).expect("a rig");
        assert_eq!(rig.span(), Some((3, 9)));
        let mut rng = Rng::new(17);
        for case in 0..500 {
            let rot: Vec<Quat> =
                (0..n).map(|_| Quat::from_scaled_axis(random_vec(&mut rng, 0.8)).normalize()).collect();
            let mut tr = skeleton.rest_translations();
            tr[1] = random_vec(&mut rng, 5.0);
            let world_rotation = Quat::from_rotation_y(rng.symmetric() * 3.0);
            let world = Affine3A::from_rotation_translation(world_rotation, random_vec(&mut rng, 4.0));
            let mut model = vec![Affine3A::IDENTITY; n];
            skeleton.local_to_model(&rot, &tr, &mut model);
            for m in &mut model {
                *m = world * *m;
            }
            let target = Vec3::from(model[6].translation) + random_vec(&mut rng, 3.0);
            let s = solve_pose(&model, chain, target, Vec3::Z, TwoBoneConfig::default());
            let foot = (case % 3 != 0).then(|| Quat::from_scaled_axis(random_vec(&mut rng, 2.0)).normalize());
            let before = RigPose::of(&rig, world_rotation, &rot);
            assert!(before.foot().dot(rotation_of(&model[6])).abs() > 1.0 - 1e-5, "the rig's foot rotation");
            let (mut rot_ref, mut model_ref) = (rot.clone(), model.clone());
            apply(&skeleton, chain, &s, foot, &mut rot_ref, &tr, &mut model_ref);
            let (mut rot_rig, mut model_rig) = (rot.clone(), model.clone());
            apply_rig(&rig, &before, &s, foot, &mut rot_rig, &tr, &mut model_rig);
            for j in 0..n {
                assert!(
                    rot_ref[j].dot(rot_rig[j]).abs() > 1.0 - 1e-5,
                    "case {case} joint {j}: {} vs {}",
                    rot_ref[j],
                    rot_rig[j]
                );
                let d =
                    (Vec3::from(model_ref[j].translation) - Vec3::from(model_rig[j].translation)).length();
                assert!(d < 1e-4, "case {case} joint {j}: {d}");
            }
            // A leg that forward kinematics left out (its transforms stale): the posed rig finds
            // its joints where the full pose has them, and writes the same leg.
            let mut stale = model.clone();
            for &j in &subtree {
                stale[j] = Affine3A::from_translation(Vec3::splat(1e3));
            }
            let posed = RigPose::posed(&rig, world_rotation, &rot, &tr, &stale);
            let (hip, knee, ankle, toe) = posed.leg_positions(&rig);
            let toe = toe.expect("a toe");
            for (got, j) in [(hip, 3), (knee, 5), (ankle, 6), (toe, 7)] {
                let d = (got - Vec3::from(model[j].translation)).length();
                assert!(d < 1e-4, "case {case}: joint {j} posed {d} away");
            }
            let mut as_posed = stale.clone();
            posed.write(&rig, &mut as_posed);
            for (j, (a, b)) in as_posed.iter().zip(&model).enumerate() {
                let d = (Vec3::from(a.translation) - Vec3::from(b.translation)).length();
                let r = rotation_of(a).dot(rotation_of(b)).abs();
                assert!(d < 1e-4 && r > 1.0 - 1e-5, "case {case} joint {j}: written {d} away");
            }
            let mut rot_posed = rot.clone();
            apply_rig(&rig, &posed, &s, foot, &mut rot_posed, &tr, &mut stale);
            for j in 0..n {
                assert!(rot_posed[j].dot(rot_rig[j]).abs() > 1.0 - 1e-5, "case {case} joint {j}");
                let d = (Vec3::from(stale[j].translation) - Vec3::from(model_rig[j].translation)).length();
                assert!(d < 1e-4, "case {case} joint {j}: {d}");
            }
        }
        // Legs the rig does not take: the hip at the top, a subtree not starting at the hip.
        let root_chain =
            Chain { hip: 0, knee: 5, ankle: 6, toe: None, subtree: &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9] };
        assert!(Rig::new(&skeleton, root_chain).is_none());
        assert!(
            Rig::new(&skeleton, Chain { hip: 3, knee: 5, ankle: 6, toe: None, subtree: &[4, 5, 6] })
                .is_none()
        );
        assert!(
            Rig::new(&skeleton, Chain { hip: 3, knee: 5, ankle: 60, toe: None, subtree: &subtree }).is_none()
        );
        // A leg whose joints are not consecutive (a skeleton not in depth-first order) is
        // rigged, but forward kinematics cannot leave it out.
        let interleaved = Skeleton::new(
            vec![
                Joint::new("Hips", None, Vec3::ZERO),
                Joint::new("LeftUpLeg", Some(0), Vec3::X),
                Joint::new("Spine", Some(0), Vec3::Y),
                Joint::new("LeftLeg", Some(1), Vec3::NEG_Y),
                Joint::new("LeftFoot", Some(3), Vec3::NEG_Y),
            ],
            0,
        )
        .unwrap();
        let apart =
            Rig::new(&interleaved, Chain { hip: 1, knee: 3, ankle: 4, toe: None, subtree: &[1, 3, 4] });
        assert_eq!(apart.map(|r| r.span()), Some(None));
    }
}
