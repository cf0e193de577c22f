//! The CMU-like skeleton the generator animates: CMU's 31 joint names, order and hierarchy,
//! with subject 16's bone lengths made left-right symmetric.

use glam::{Quat, Vec3};

use crate::skeleton::{Joint, Skeleton};

// Joint indices, in CMU file order.
pub(crate) const HIPS: usize = 0;
pub(crate) const L_HIP_JOINT: usize = 1;
pub(crate) const L_UP_LEG: usize = 2;
pub(crate) const L_LEG: usize = 3;
pub(crate) const L_FOOT: usize = 4;
pub(crate) const L_TOE: usize = 5;
pub(crate) const R_HIP_JOINT: usize = 6;
pub(crate) const R_UP_LEG: usize = 7;
pub(crate) const R_LEG: usize = 8;
pub(crate) const R_FOOT: usize = 9;
pub(crate) const R_TOE: usize = 10;
pub(crate) const LOWER_BACK: usize = 11;
pub(crate) const SPINE: usize = 12;
pub(crate) const SPINE1: usize = 13;
pub(crate) const NECK: usize = 14;
pub(crate) const NECK1: usize = 15;
pub(crate) const HEAD: usize = 16;
pub(crate) const L_SHOULDER: usize = 17;
pub(crate) const L_ARM: usize = 18;
pub(crate) const L_FORE_ARM: usize = 19;
pub(crate) const L_HAND: usize = 20;
pub(crate) const R_SHOULDER: usize = 24;
pub(crate) const R_ARM: usize = 25;
pub(crate) const R_FORE_ARM: usize = 26;
pub(crate) const R_HAND: usize = 27;

/// Number of joints (as in every CMU BVH file).
pub(crate) const JOINTS: usize = 31;

// Subject 16's offsets (walk.bvh), averaged over left and right.
const UP_LEG: Vec3 = Vec3::new(1.5333, -1.7663, 0.7336);
const LEG: Vec3 = Vec3::new(2.4213, -6.6525, 0.0);
const FOOT: Vec3 = Vec3::new(2.6456, -7.2688, 0.0);
const TOE_BASE: Vec3 = Vec3::new(0.2333, -0.6409, 2.1718);
const TOE_END: Vec3 = Vec3::new(0.0, 0.0, 1.1350);
const ARM: Vec3 = Vec3::new(3.1826, 0.9284, -0.5626);
const FORE_ARM: Vec3 = Vec3::new(5.2246, 0.0, 0.0);
const HAND: Vec3 = Vec3::new(3.7564, 0.0, 0.0);
const INDEX: Vec3 = Vec3::new(0.6382, 0.0, 0.0);
const INDEX_END: Vec3 = Vec3::new(0.5146, 0.0, 0.0);
const THUMB_END: Vec3 = Vec3::new(0.5224, 0.0, 0.5224);

fn mirror(v: Vec3) -> Vec3 {
    Vec3::new(-v.x, v.y, v.z)
}

/// The generator's skeleton: CMU's 31 joints (names, order, hierarchy, zero-offset joints and
/// seven end sites) with subject 16's bone lengths, symmetric. Its rest pose is CMU's: legs
/// straight and slightly apart, arms out to the sides (T-pose), facing +Z with Y up.
#[must_use]
pub fn cmu_like_skeleton() -> Skeleton {
    let j = |name: &str, parent: usize, offset: Vec3| Joint::new(name, Some(parent), offset);
    let with_end = |mut joint: Joint, end: Vec3| {
        joint.end_sites.push(end);
        joint
    };
    let joints = vec![
        Joint::new("Hips", None, Vec3::ZERO),
        j("LHipJoint", HIPS, Vec3::ZERO),
        j("LeftUpLeg", L_HIP_JOINT, UP_LEG),
        j("LeftLeg", L_UP_LEG, LEG),
        j("LeftFoot", L_LEG, FOOT),
        with_end(j("LeftToeBase", L_FOOT, TOE_BASE), TOE_END),
        j("RHipJoint", HIPS, Vec3::ZERO),
        j("RightUpLeg", R_HIP_JOINT, mirror(UP_LEG)),
        j("RightLeg", R_UP_LEG, mirror(LEG)),
        j("RightFoot", R_LEG, mirror(FOOT)),
        with_end(j("RightToeBase", R_FOOT, mirror(TOE_BASE)), TOE_END),
        j("LowerBack", HIPS, Vec3::ZERO),
        j("Spine", LOWER_BACK, Vec3::new(0.0, 2.1240, -0.2545)),
        j("Spine1", SPINE, Vec3::new(0.0, 2.1438, -0.0332)),
        j("Neck", SPINE1, Vec3::ZERO),
        j("Neck1", NECK, Vec3::new(0.0, 1.6273, 0.2421)),
        with_end(j("Head", NECK1, Vec3::new(0.0, 1.6604, -0.2265)), Vec3::new(0.0, 1.6827, -0.1054)),
        j("LeftShoulder", SPINE1, Vec3::ZERO),
        j("LeftArm", L_SHOULDER, ARM),
        j("LeftForeArm", L_ARM, FORE_ARM),
        j("LeftHand", L_FORE_ARM, HAND),
        j("LeftFingerBase", L_HAND, Vec3::ZERO),
        with_end(j("LeftHandIndex1", 21, INDEX), INDEX_END),
        with_end(j("LThumb", L_HAND, Vec3::ZERO), THUMB_END),
        j("RightShoulder", SPINE1, Vec3::ZERO),
        j("RightArm", R_SHOULDER, mirror(ARM)),
        j("RightForeArm", R_ARM, mirror(FORE_ARM)),
        j("RightHand", R_FORE_ARM, mirror(HAND)),
        j("RightFingerBase", R_HAND, Vec3::ZERO),
        with_end(j("RightHandIndex1", 28, mirror(INDEX)), mirror(INDEX_END)),
        with_end(j("RThumb", R_HAND, Vec3::ZERO), mirror(THUMB_END)),
    ];
    debug_assert_eq!(joints.len(), JOINTS);
    // A fixed hierarchy, checked by the tests: no input can make this fail.
    Skeleton::new(joints, 0).expect("the CMU-like hierarchy is a valid skeleton")
}

/// The points of a foot, in the foot joint's frame (identity rotation: foot flat on the ground).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FootGeometry {
    /// Height of the ankle above the ground when the foot is flat.
    pub(crate) ankle_height: f32,
    /// The heel: below and behind the ankle. The skeleton has no heel joint; the foot rolls
    /// over this point at heel strike.
    pub(crate) heel: Vec3,
    /// The toe joint (ball of the foot).
    pub(crate) toe: Vec3,
    /// The toe tip, in the toe joint's frame.
    pub(crate) toe_tip: Vec3,
}

impl FootGeometry {
    /// The geometry of the left (`side` = 1) or right (`side` = −1) foot.
    pub(crate) fn new(side: f32) -> Self {
        let toe = if side < 0.0 { mirror(TOE_BASE) } else { TOE_BASE };
        Self { ankle_height: -TOE_BASE.y, heel: Vec3::new(0.0, TOE_BASE.y, -0.9), toe, toe_tip: TOE_END }
    }

    /// The lowest height of the ankle, heel, toe joint and toe tip for a foot whose ankle is at
    /// `ankle` with world rotation `foot` and toe rotation `toe` (relative to the foot).
    pub(crate) fn lowest(&self, ankle: Vec3, foot: Quat, toe: Quat) -> f32 {
        let toe_joint = ankle + foot * self.toe;
        let tip = toe_joint + foot * toe * self.toe_tip;
        let heel = ankle + foot * self.heel;
        ankle.y.min(toe_joint.y).min(tip.y).min(heel.y)
    }
}

/// Lengths of the leg bones: thigh (hip to knee) and shin (knee to ankle).
pub(crate) fn leg_lengths() -> (f32, f32) {
    (LEG.length(), FOOT.length())
}

/// Rest directions of thigh and shin of the left leg (the right is mirrored).
pub(crate) fn leg_rest_dirs() -> (Vec3, Vec3) {
    (LEG.normalize(), FOOT.normalize())
}

/// The hip joint (top of the thigh) relative to the root, left side.
pub(crate) fn hip_offset() -> Vec3 {
    UP_LEG
}

/// `v` mirrored across the body's midplane (x negated).
pub(crate) fn mirror_x(v: Vec3) -> Vec3 {
    mirror(v)
}
