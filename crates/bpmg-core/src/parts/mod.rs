//! Body-part segmentation: every joint belongs to exactly one part.
//!
//! The paper's four parts (Fig. 1) are lower body (with the root), trunk, right arm and left
//! arm. SMG is the one-part segmentation [`Segmentation::whole_body`].

use serde::{Deserialize, Serialize};

use crate::skeleton::Skeleton;

mod config;
mod mask;
pub(crate) mod names;

pub use config::{PartConfig, SegmentationConfig};
pub(crate) use mask::mask_named;
pub use mask::{ALIASES, PartMask};

/// Name of the lower-body part of the paper's segmentation.
pub const LOWER_BODY: &str = "lower_body";
/// Name of the trunk part.
pub const TRUNK: &str = "trunk";
/// Name of the right-arm part.
pub const RIGHT_ARM: &str = "right_arm";
/// Name of the left-arm part.
pub const LEFT_ARM: &str = "left_arm";
/// Name of the single part of the whole-body (SMG) segmentation.
pub const WHOLE_BODY: &str = "whole_body";

/// The frame a part's features are expressed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Anchor {
    /// The motion root's ground projection with its heading (yaw) removed; the part's features
    /// also get the root's horizontal velocity and yaw rate. Used by the lower body and SMG.
    Ground,
    /// The motion root's full frame (position and rotation). Used by the trunk.
    Root,
    /// The model frame of the given joint (the chest joint an arm hangs from).
    Joint(usize),
}

/// One body part.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Part name (`lower_body`, `trunk`, `right_arm`, `left_arm`, `whole_body`, or a config's).
    pub name: String,
    /// Every joint of the part, ascending. The runtime writes these joints' rotations from the
    /// part's cursor.
    pub joints: Vec<usize>,
    /// The joints whose positions make up the part's features, ascending, a subset of
    /// `joints`: joints that carry no real data (CMU fingers and thumbs) or sit on their parent
    /// (zero offset) are left out.
    pub feature_joints: Vec<usize>,
    /// The frame the features are expressed in.
    pub anchor: Anchor,
}

/// A split of a skeleton's joints into parts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segmentation {
    parts: Vec<Part>,
    joint_part: Vec<usize>,
}

/// A segmentation that does not cover the skeleton.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SegmentationError {
    /// The name heuristic could not place these joints.
    #[error("could not assign these joints to a body part: {}", joints.join(", "))]
    Unplaced {
        /// Joint names.
        joints: Vec<String>,
    },
    /// A joint is in two parts.
    #[error("joint `{joint}` is in both `{first}` and `{second}`")]
    Overlap {
        /// Joint name.
        joint: String,
        /// First part.
        first: String,
        /// Second part.
        second: String,
    },
    /// A configuration names a joint the skeleton does not have.
    #[error("no joint called `{joint}` in the skeleton (part `{part}`)")]
    UnknownJoint {
        /// Joint name.
        joint: String,
        /// Part name.
        part: String,
    },
    /// A part has no joints, or two parts share a name.
    #[error("invalid part `{part}`: {reason}")]
    BadPart {
        /// Part name.
        part: String,
        /// Why.
        reason: String,
    },
    /// A configuration file could not be read or parsed.
    #[error("{path}: {message}")]
    Config {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A configuration file has a syntax error or does not match the config's shape.
    #[error("{path}:{line}:{column}: {message}")]
    ConfigSyntax {
        /// The file.
        path: String,
        /// One-based line (0 when unknown).
        line: usize,
        /// One-based column (0 when unknown).
        column: usize,
        /// What is wrong.
        message: String,
    },
}

impl Segmentation {
    /// Checks that `parts` covers every joint of `skeleton` exactly once.
    pub fn new(skeleton: &Skeleton, mut parts: Vec<Part>) -> Result<Self, SegmentationError> {
        let mut joint_part = vec![usize::MAX; skeleton.len()];
        let names_before: Vec<String> = parts.iter().map(|p| p.name.clone()).collect();
        for (p, part) in parts.iter_mut().enumerate() {
            if part.joints.is_empty() {
                return Err(SegmentationError::BadPart {
                    part: part.name.clone(),
                    reason: "it has no joints".into(),
                });
            }
            part.joints.sort_unstable();
            part.feature_joints.sort_unstable();
            part.feature_joints.dedup();
            for &j in &part.joints {
                if j >= skeleton.len() {
                    return Err(SegmentationError::UnknownJoint {
                        joint: format!("#{j}"),
                        part: part.name.clone(),
                    });
                }
                if joint_part[j] != usize::MAX {
                    // Parts before `p` are final, so the earlier owner can be named.
                    let first = if joint_part[j] == p {
                        part.name.clone()
                    } else {
                        names_before[joint_part[j]].clone()
                    };
                    return Err(SegmentationError::Overlap {
                        joint: skeleton.joint(j).name.clone(),
                        first,
                        second: part.name.clone(),
                    });
                }
                joint_part[j] = p;
            }
            if let Some(&f) = part.feature_joints.iter().find(|f| part.joints.binary_search(f).is_err()) {
                return Err(SegmentationError::BadPart {
                    part: part.name.clone(),
                    reason: format!("feature joint `{}` is not one of its joints", skeleton.joint(f).name),
                });
            }
            if let Anchor::Joint(a) = part.anchor
                && a >= skeleton.len()
            {
                return Err(SegmentationError::BadPart {
                    part: part.name.clone(),
                    reason: "anchor joint out of range".into(),
                });
            }
        }
        for (i, a) in parts.iter().enumerate() {
            if parts[..i].iter().any(|b| b.name == a.name) {
                return Err(SegmentationError::BadPart {
                    part: a.name.clone(),
                    reason: "two parts have this name".into(),
                });
            }
        }
        let unplaced: Vec<String> = (0..skeleton.len())
            .filter(|&j| joint_part[j] == usize::MAX)
            .map(|j| skeleton.joint(j).name.clone())
            .collect();
        if !unplaced.is_empty() {
            return Err(SegmentationError::Unplaced { joints: unplaced });
        }
        Ok(Self { parts, joint_part })
    }

    /// The paper's four parts (Fig. 1), in this order: `lower_body` (the motion root, the joints
    /// above it and both legs), `trunk` (lower back, spine, chest, neck, head), `right_arm` and
    /// `left_arm` (each from the clavicle or shoulder down to the fingers).
    ///
    /// The split is read from joint names — CMU (`LHipJoint`, `LowerBack`, `RightShoulder`),
    /// Mixamo (`mixamorig:LeftArm`; any `prefix:` is dropped) and common naming (`Left`/`Right`/
    /// `L`/`R` prefixes, `_l`/`.R` suffixes; spine, chest, neck, head, clavicle, shoulder, arm,
    /// hand, finger, thigh, shin, knee, foot, toe …) — and from the hierarchy: an arm or a leg is
    /// the whole subtree below its topmost arm or leg joint, and a joint whose name says nothing
    /// follows its parent. Anchors: lower body [`Anchor::Ground`], trunk [`Anchor::Root`], each
    /// arm the joint it hangs from. Feature joints are [`default_feature_joints`], or all of a
    /// part's joints where that would leave none.
    ///
    /// # Errors
    /// [`SegmentationError::Unplaced`] listing the joints the names do not place, or
    /// [`SegmentationError::BadPart`] naming a part with no joints (no legs, no trunk, an arm
    /// missing).
    pub fn paper(skeleton: &Skeleton) -> Result<Self, SegmentationError> {
        use names::{Region, Side};
        let regions = names::regions(skeleton);
        let unplaced: Vec<String> = (0..skeleton.len())
            .filter(|&j| regions[j] == Region::Unplaced)
            .map(|j| skeleton.joint(j).name.clone())
            .collect();
        if !unplaced.is_empty() {
            return Err(SegmentationError::Unplaced { joints: unplaced });
        }
        let select = |f: &dyn Fn(Region) -> bool| -> Vec<usize> {
            (0..skeleton.len()).filter(|&j| f(regions[j])).collect()
        };
        let lower = select(&|r| matches!(r, Region::Root | Region::Leg));
        let trunk = select(&|r| r == Region::Trunk);
        let right = select(&|r| r == Region::Arm(Side::Right));
        let left = select(&|r| r == Region::Arm(Side::Left));
        let missing = |part: &str, what: &str| SegmentationError::BadPart {
            part: part.to_owned(),
            reason: format!("no joint is named like {what}"),
        };
        if !regions.contains(&Region::Leg) {
            return Err(missing(LOWER_BODY, "a leg (hip joint, thigh, upleg, knee, foot …)"));
        }
        if trunk.is_empty() {
            return Err(missing(TRUNK, "a spine, chest, neck or head joint"));
        }
        if right.is_empty() {
            return Err(missing(RIGHT_ARM, "a right clavicle, shoulder, arm or hand"));
        }
        if left.is_empty() {
            return Err(missing(LEFT_ARM, "a left clavicle, shoulder, arm or hand"));
        }
        // An arm hangs from the parent of its topmost joint (joints are in topological order,
        // so the first one is the topmost); an arm joint always has a parent.
        let arm_anchor =
            |arm: &[usize]| Anchor::Joint(arm.first().and_then(|&j| skeleton.parent(j)).unwrap_or(0));
        let part = |name: &str, joints: Vec<usize>, anchor: Anchor| {
            let mut feature_joints = default_feature_joints(skeleton, &joints);
            if feature_joints.is_empty() {
                feature_joints.clone_from(&joints);
            }
            Part { name: name.to_owned(), joints, feature_joints, anchor }
        };
        let right_anchor = arm_anchor(&right);
        let left_anchor = arm_anchor(&left);
        Self::new(
            skeleton,
            vec![
                part(LOWER_BODY, lower, Anchor::Ground),
                part(TRUNK, trunk, Anchor::Root),
                part(RIGHT_ARM, right, right_anchor),
                part(LEFT_ARM, left, left_anchor),
            ],
        )
    }

    /// Each joint's paper part as the name heuristic of [`paper`](Self::paper) places it
    /// ([`LOWER_BODY`], [`TRUNK`], [`RIGHT_ARM`], [`LEFT_ARM`]), `None` where it cannot: for
    /// showing the parts of a skeleton that cannot be split (a viewer colouring its joints).
    #[must_use]
    pub fn guess_parts(skeleton: &Skeleton) -> Vec<Option<&'static str>> {
        use names::{Region, Side};
        names::regions(skeleton)
            .into_iter()
            .map(|r| match r {
                Region::Root | Region::Leg => Some(LOWER_BODY),
                Region::Trunk => Some(TRUNK),
                Region::Arm(Side::Right) => Some(RIGHT_ARM),
                Region::Arm(Side::Left) => Some(LEFT_ARM),
                Region::Unplaced => None,
            })
            .collect()
    }

    /// One part holding every joint, anchored on the ground frame: the standard motion graph.
    #[must_use]
    pub fn whole_body(skeleton: &Skeleton) -> Self {
        let joints: Vec<usize> = (0..skeleton.len()).collect();
        let feature_joints = default_feature_joints(skeleton, &joints);
        let part = Part { name: WHOLE_BODY.into(), joints, feature_joints, anchor: Anchor::Ground };
        Self { joint_part: vec![0; skeleton.len()], parts: vec![part] }
    }

    /// The parts.
    #[inline]
    #[must_use]
    pub fn parts(&self) -> &[Part] {
        &self.parts
    }

    /// Number of parts.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.parts.len()
    }

    /// Always false: a segmentation has at least one part.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// The part joint `joint` belongs to.
    ///
    /// # Panics
    /// If `joint` is out of range.
    #[inline]
    #[must_use]
    pub fn part_of(&self, joint: usize) -> usize {
        self.joint_part[joint]
    }

    /// Index of the part called `name`.
    #[must_use]
    pub fn part_index(&self, name: &str) -> Option<usize> {
        self.parts.iter().position(|p| p.name == name)
    }

    /// Whether this is the one-part (SMG) segmentation.
    #[must_use]
    pub fn is_whole_body(&self) -> bool {
        self.parts.len() == 1
    }
}

/// Joints worth using as features: not fingers or thumbs (no real data in CMU captures), not
/// sitting on their parent (a zero offset duplicates the parent's position), and not above the
/// motion root (a static file root at the room origin: its place relative to the hips is where
/// the clip was captured, not a pose).
#[must_use]
pub fn default_feature_joints(skeleton: &Skeleton, joints: &[usize]) -> Vec<usize> {
    let eps = 1e-4 * skeleton.rest_height();
    joints
        .iter()
        .copied()
        .filter(|&j| {
            let joint = skeleton.joint(j);
            let lower = joint.name.to_ascii_lowercase();
            let is_digit = ["finger", "thumb", "index", "middle", "ring", "pinky", "handindex"]
                .iter()
                .any(|k| lower.contains(k));
            let on_parent = joint.parent.is_some() && joint.offset.length() <= eps;
            !is_digit && !on_parent && !skeleton.is_above_root(j)
        })
        .collect()
}
