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
mod tests;
