//! Joint hierarchies: names, parents in topological order, rest offsets, rest height, and
//! forward kinematics.

use glam::{Affine3A, Quat, Vec3};
use serde::{Deserialize, Serialize};

use crate::error::SkeletonError;

/// One joint of a [`Skeleton`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Unique, non-empty name as written in the source file (`Hips`, `mixamorig:LeftArm`).
    pub name: String,
    /// Index of the parent joint; always smaller than this joint's own index. `None` for the
    /// top of the hierarchy (exactly one joint, index 0).
    pub parent: Option<usize>,
    /// Rest translation relative to the parent, in file units (BVH `OFFSET`).
    pub offset: Vec3,
    /// Rest (bind) rotation relative to the parent: identity for BVH (whose rest pose has no
    /// rotation), the node rotation for glTF. Used for rest-pose measurements only; clips store
    /// full local rotations, not rotations relative to this.
    #[serde(default = "identity")]
    pub rest_rotation: Quat,
    /// BVH `End Site` offsets hanging from this joint. They are not joints (they carry no
    /// rotation) but are kept so that bones can be drawn to the tips of the hands, feet and head.
    pub end_sites: Vec<Vec3>,
}

impl Joint {
    /// A joint without end sites.
    #[must_use]
    pub fn new(name: impl Into<String>, parent: Option<usize>, offset: Vec3) -> Self {
        Self { name: name.into(), parent, offset, rest_rotation: Quat::IDENTITY, end_sites: Vec::new() }
    }
}

fn identity() -> Quat {
    Quat::IDENTITY
}

/// How a skeleton's rest height (and leg length) was found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RestSource {
    /// From the zero-rotation (rest) pose: the skeleton stands in it (BVH files such as CMU's,
    /// glTF bind poses), or no poses were measured.
    #[default]
    ZeroPose,
    /// Measured from the poses of the clips (see [`crate::stance`]), because the zero-rotation
    /// pose is not a standing one (bones along their local X axes, a lying bind pose).
    Poses,
}

/// What is known about a skeleton's rest height: the height thresholds are fractions of, how it
/// was found, and both measurements.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RestInfo {
    /// Where [`Skeleton::rest_height`] comes from.
    pub source: RestSource,
    /// Height of the zero-rotation pose (lowest to highest point along +Y, end sites included,
    /// joints above the motion root left out), in file units.
    pub zero_pose_height: f32,
    /// The standing height measured from poses (median over frames), when poses were measured.
    pub pose_height: Option<f32>,
    /// How many frames the pose measurement used (0 when none).
    pub pose_frames: usize,
}

/// A joint hierarchy in topological order (every parent before its children).
///
/// Invariants, checked by [`Skeleton::new`]: at least one joint; joint 0 is the only one without
/// a parent; every parent index is smaller than its child's; names are unique and non-empty;
/// offsets are finite; the rest height is positive and finite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Skeleton {
    joints: Vec<Joint>,
    /// The joint whose translation carries the character's motion through the world (the
    /// "motion root"). Usually 0; a BVH file with a static `ROOT` above a moving `Hips` has the
    /// moving joint here. Joints above it never move.
    root: usize,
    rest_height: f32,
    leg_length: f32,
    #[serde(default = "RestInfo::unknown")]
    rest_info: RestInfo,
}

impl RestInfo {
    fn unknown() -> Self {
        Self { source: RestSource::ZeroPose, zero_pose_height: 0.0, pose_height: None, pose_frames: 0 }
    }
}

impl Skeleton {
    /// Builds and validates a skeleton whose motion root is `root`.
    pub fn new(joints: Vec<Joint>, root: usize) -> Result<Self, SkeletonError> {
        if joints.is_empty() {
            return Err(SkeletonError::Empty);
        }
        if root >= joints.len() {
            return Err(SkeletonError::BadRoot { root, joints: joints.len() });
        }
        let mut names = std::collections::HashSet::with_capacity(joints.len());
        for (index, joint) in joints.iter().enumerate() {
            if joint.name.trim().is_empty() {
                return Err(SkeletonError::EmptyName { index });
            }
            if !names.insert(joint.name.as_str()) {
                return Err(SkeletonError::DuplicateName { name: joint.name.clone() });
            }
            match (index, joint.parent) {
                (0, None) => {}
                (0, Some(_)) => {
                    return Err(SkeletonError::BadParent { joint: joint.name.clone() });
                }
                (_, None) => return Err(SkeletonError::SecondTop { joint: joint.name.clone() }),
                (_, Some(parent)) if parent >= index => {
                    return Err(SkeletonError::BadParent { joint: joint.name.clone() });
                }
                _ => {}
            }
            if !joint.offset.is_finite()
                || !joint.rest_rotation.is_finite()
                || joint.end_sites.iter().any(|e| !e.is_finite())
            {
                return Err(SkeletonError::NonFinite { joint: joint.name.clone() });
            }
        }
        let mut skeleton =
            Self { joints, root, rest_height: 1.0, leg_length: 1.0, rest_info: RestInfo::unknown() };
        let (rest_height, leg_length) = skeleton.measure_rest();
        if !(rest_height.is_finite() && rest_height > 0.0) {
            return Err(SkeletonError::DegenerateRest);
        }
        skeleton.rest_height = rest_height;
        skeleton.leg_length = if leg_length > 1e-6 * rest_height { leg_length } else { rest_height };
        skeleton.rest_info.zero_pose_height = rest_height;
        Ok(skeleton)
    }

    /// The same skeleton with the rest height and leg length measured from poses
    /// ([`crate::stance::measure_rest`] decides when): `pose_height` becomes the rest height and
    /// `pose_leg_length` the leg length when `source` is [`RestSource::Poses`]; with
    /// [`RestSource::ZeroPose`] the zero-pose values stay and the pose measurement is only
    /// recorded.
    ///
    /// # Errors
    /// [`SkeletonError::DegenerateRest`] when a value to be used is not positive and finite.
    pub fn with_pose_rest(
        mut self,
        source: RestSource,
        pose_height: f32,
        pose_leg_length: f32,
        pose_frames: usize,
    ) -> Result<Self, SkeletonError> {
        let (height, leg_length) = match source {
            RestSource::Poses => (pose_height, pose_leg_length),
            RestSource::ZeroPose => self.measure_rest(),
        };
        if !(height.is_finite() && height > 0.0) {
            return Err(SkeletonError::DegenerateRest);
        }
        self.rest_height = height;
        self.leg_length =
            if leg_length.is_finite() && leg_length > 1e-6 * height { leg_length } else { height };
        self.rest_info.source = source;
        self.rest_info.pose_height = pose_height.is_finite().then_some(pose_height);
        self.rest_info.pose_frames = pose_frames;
        Ok(self)
    }

    /// How the rest height was found, and both measurements.
    #[inline]
    #[must_use]
    pub fn rest_info(&self) -> RestInfo {
        self.rest_info
    }

    /// Whether joint `index` lies strictly above the motion root: a file's static root (a
    /// `ROOT` at the room origin above a moving `Hips`). Such joints do not move with the body:
    /// they are kept for I/O (files round-trip) but are no part of any body part's features,
    /// of the standing height, or of the bones a viewer draws.
    #[inline]
    #[must_use]
    pub fn is_above_root(&self, index: usize) -> bool {
        index != self.root && self.is_ancestor(index, self.root)
    }

    /// Rest height and leg length from the rest pose (identity rotations), without the joints
    /// above the motion root (a static file root at the room origin is not body).
    fn measure_rest(&self) -> (f32, f32) {
        let positions = self.rest_positions_with_end_sites();
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for p in &positions {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let extent = hi - lo;
        // Y is up for BVH and glTF. A skeleton lying flat (no vertical extent) still gets a
        // usable scale from its largest extent.
        let height = if extent.y > 1e-6 * extent.max_element() { extent.y } else { extent.max_element() };
        let root_y = self.rest_model_positions()[self.root].y;
        (height, root_y - lo.y)
    }

    /// Number of joints.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Always false for a valid skeleton; present for API symmetry with `len`.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The joints in topological order.
    #[inline]
    #[must_use]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The joint at `index`.
    ///
    /// # Panics
    /// If `index >= self.len()`.
    #[inline]
    #[must_use]
    pub fn joint(&self, index: usize) -> &Joint {
        &self.joints[index]
    }

    /// Parent of joint `index`, `None` for joint 0.
    #[inline]
    #[must_use]
    pub fn parent(&self, index: usize) -> Option<usize> {
        self.joints[index].parent
    }

    /// Index of the joint called `name`.
    #[must_use]
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The motion root: the joint whose translation moves the character through the world.
    #[inline]
    #[must_use]
    pub fn root(&self) -> usize {
        self.root
    }

    /// The standing height, in file units; distances and thresholds are fractions of it. It is
    /// the height of the zero-rotation pose (lowest to highest point, end sites included,
    /// joints above the motion root left out) unless a motion set measured it from the poses
    /// of its clips because that pose is not a standing one ([`rest_info`](Self::rest_info)
    /// says which).
    #[inline]
    #[must_use]
    pub fn rest_height(&self) -> f32 {
        self.rest_height
    }

    /// Height of the motion root above the lowest point, in file units, from the same pose
    /// (zero-rotation or measured) as [`rest_height`](Self::rest_height). Used to scale
    /// the root motion of a clip recorded on a skeleton with other bone lengths.
    #[inline]
    #[must_use]
    pub fn leg_length(&self) -> f32 {
        self.leg_length
    }

    /// True if `ancestor` is `joint` or lies on the path from `joint` to the top.
    #[must_use]
    pub fn is_ancestor(&self, ancestor: usize, joint: usize) -> bool {
        let mut j = Some(joint);
        while let Some(i) = j {
            if i == ancestor {
                return true;
            }
            j = self.joints[i].parent;
        }
        false
    }

    /// Direct children of joint `index`, in order.
    #[must_use]
    pub fn children(&self, index: usize) -> Vec<usize> {
        (0..self.len()).filter(|&j| self.joints[j].parent == Some(index)).collect()
    }

    /// Rest translations of every joint (their offsets), the default local translations.
    #[must_use]
    pub fn rest_translations(&self) -> Vec<Vec3> {
        self.joints.iter().map(|j| j.offset).collect()
    }

    /// Rest rotations of every joint.
    #[must_use]
    pub fn rest_rotations(&self) -> Vec<Quat> {
        self.joints.iter().map(|j| j.rest_rotation.normalize()).collect()
    }

    /// Model-space transforms of the rest pose (rest offsets and rest rotations).
    #[must_use]
    pub fn rest_model_transforms(&self) -> Vec<Affine3A> {
        let mut out = vec![Affine3A::IDENTITY; self.len()];
        self.local_to_model(&self.rest_rotations(), &self.rest_translations(), &mut out);
        out
    }

    /// Model-space joint positions of the rest pose.
    #[must_use]
    pub fn rest_model_positions(&self) -> Vec<Vec3> {
        self.rest_model_transforms().iter().map(|m| Vec3::from(m.translation)).collect()
    }

    /// Rest-pose points of the body: joints from the motion root down, and their end sites.
    fn rest_positions_with_end_sites(&self) -> Vec<Vec3> {
        let transforms = self.rest_model_transforms();
        let mut all = Vec::with_capacity(self.len());
        for (j, (m, joint)) in transforms.iter().zip(&self.joints).enumerate() {
            if self.is_above_root(j) {
                continue;
            }
            all.push(Vec3::from(m.translation));
            all.extend(joint.end_sites.iter().map(|e| m.transform_point3(*e)));
        }
        all
    }

    /// Compares joint names, parents and order with `other`; on a difference returns a sentence
    /// naming the first joint that differs.
    #[must_use]
    pub fn topology_difference(&self, other: &Skeleton) -> Option<String> {
        for (i, (a, b)) in self.joints.iter().zip(&other.joints).enumerate() {
            if a.name != b.name {
                return Some(format!("joint {i} is `{}` in one and `{}` in the other", a.name, b.name));
            }
            if a.parent != b.parent {
                let name = |s: &Skeleton, p: Option<usize>| {
                    p.map_or("none".to_owned(), |p| s.joints[p].name.clone())
                };
                return Some(format!(
                    "joint `{}` has parent `{}` in one and `{}` in the other",
                    a.name,
                    name(self, a.parent),
                    name(other, b.parent)
                ));
            }
        }
        if self.len() != other.len() {
            let (longer, n) =
                if self.len() > other.len() { (self, other.len()) } else { (other, self.len()) };
            return Some(format!(
                "one has {} joints, the other {}; the first extra joint is `{}`",
                self.len(),
                other.len(),
                longer.joints[n].name
            ));
        }
        None
    }

    /// A stable 64-bit hash (FNV-1a) of names, parents, motion root and offsets, used to check
    /// that a saved graph file belongs to this skeleton.
    #[must_use]
    pub fn structure_hash(&self) -> u64 {
        let mut h = Fnv::new();
        h.write(&(self.root as u64).to_le_bytes());
        for j in &self.joints {
            h.write(j.name.as_bytes());
            h.write(&[0xff]);
            h.write(&(j.parent.map_or(u64::MAX, |p| p as u64)).to_le_bytes());
            for v in j.offset.to_array() {
                // Rounded to 1e-4 so that a text round trip keeps the hash.
                h.write(&((v * 1e4).round() as i64).to_le_bytes());
            }
        }
        h.finish()
    }

    /// Forward kinematics: local rotations and translations (one per joint) to model-space
    /// transforms. Does not allocate.
    ///
    /// # Panics
    /// If any slice's length differs from `self.len()`.
    pub fn local_to_model(&self, rotations: &[Quat], translations: &[Vec3], out: &mut [Affine3A]) {
        assert_eq!(rotations.len(), self.len(), "one rotation per joint");
        assert_eq!(translations.len(), self.len(), "one translation per joint");
        assert_eq!(out.len(), self.len(), "one output transform per joint");
        for (i, joint) in self.joints.iter().enumerate() {
            let local = Affine3A::from_rotation_translation(rotations[i], translations[i]);
            out[i] = match joint.parent {
                Some(p) => out[p] * local,
                None => local,
            };
        }
    }

    /// Forward kinematics to model-space positions only.
    ///
    /// # Panics
    /// If any slice's length differs from `self.len()`.
    pub fn local_to_model_positions(&self, rotations: &[Quat], translations: &[Vec3], out: &mut [Vec3]) {
        assert_eq!(rotations.len(), self.len(), "one rotation per joint");
        assert_eq!(translations.len(), self.len(), "one translation per joint");
        assert_eq!(out.len(), self.len(), "one output position per joint");
        // Children need their parent's accumulated model rotation.
        let mut model_rot = SmallRot::new(self.len());
        for (i, joint) in self.joints.iter().enumerate() {
            match joint.parent {
                Some(p) => {
                    let pr = model_rot.get(p);
                    out[i] = out[p] + pr * translations[i];
                    model_rot.set(i, (pr * rotations[i]).normalize());
                }
                None => {
                    out[i] = translations[i];
                    model_rot.set(i, rotations[i]);
                }
            }
        }
    }
}

/// Model rotations buffer for [`Skeleton::local_to_model_positions`]; inline for typical
/// skeletons so that the call does not allocate.
struct SmallRot {
    inline: [Quat; 64],
    heap: Vec<Quat>,
}

impl SmallRot {
    fn new(n: usize) -> Self {
        Self { inline: [Quat::IDENTITY; 64], heap: if n > 64 { vec![Quat::IDENTITY; n] } else { Vec::new() } }
    }
    #[inline]
    fn get(&self, i: usize) -> Quat {
        if self.heap.is_empty() { self.inline[i] } else { self.heap[i] }
    }
    #[inline]
    fn set(&mut self, i: usize, q: Quat) {
        if self.heap.is_empty() {
            self.inline[i] = q;
        } else {
            self.heap[i] = q;
        }
    }
}

/// FNV-1a, used for stable hashes across platforms and releases.
pub(crate) struct Fnv(u64);

impl Fnv {
    pub(crate) fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    pub(crate) fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    pub(crate) fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> Skeleton {
        Skeleton::new(
            vec![
                Joint::new("root", None, Vec3::ZERO),
                Joint::new("a", Some(0), Vec3::new(0.0, 1.0, 0.0)),
                Joint::new("b", Some(1), Vec3::new(0.0, 1.0, 0.0)),
            ],
            0,
        )
        .unwrap()
    }

    #[test]
    fn rejects_bad_hierarchies() {
        assert!(matches!(Skeleton::new(vec![], 0), Err(SkeletonError::Empty)));
        let dup = vec![Joint::new("a", None, Vec3::ZERO), Joint::new("a", Some(0), Vec3::Y)];
        assert!(matches!(Skeleton::new(dup, 0), Err(SkeletonError::DuplicateName { .. })));
        let fwd = vec![Joint::new("a", None, Vec3::ZERO), Joint::new("b", Some(1), Vec3::Y)];
        assert!(matches!(Skeleton::new(fwd, 0), Err(SkeletonError::BadParent { .. })));
        let nan = vec![Joint::new("a", None, Vec3::ZERO), Joint::new("b", Some(0), Vec3::NAN)];
        assert!(matches!(Skeleton::new(nan, 0), Err(SkeletonError::NonFinite { .. })));
        let flat = vec![Joint::new("a", None, Vec3::ZERO)];
        assert!(matches!(Skeleton::new(flat, 0), Err(SkeletonError::DegenerateRest)));
        let two_tops = vec![Joint::new("a", None, Vec3::ZERO), Joint::new("b", None, Vec3::Y)];
        assert!(matches!(Skeleton::new(two_tops, 0), Err(SkeletonError::SecondTop { .. })));
    }

    #[test]
    fn fk_matches_positions_and_rest() {
        let s = chain();
        assert!((s.rest_height() - 2.0).abs() < 1e-6);
        let rot = [Quat::IDENTITY, Quat::from_rotation_z(std::f32::consts::FRAC_PI_2), Quat::IDENTITY];
        let tr = s.rest_translations();
        let mut m = vec![Affine3A::IDENTITY; 3];
        s.local_to_model(&rot, &tr, &mut m);
        let mut p = vec![Vec3::ZERO; 3];
        s.local_to_model_positions(&rot, &tr, &mut p);
        for i in 0..3 {
            assert!((Vec3::from(m[i].translation) - p[i]).length() < 1e-5);
        }
        // Joint a rotated 90° about Z: b sits at (-1, 1, 0).
        assert!((p[2] - Vec3::new(-1.0, 1.0, 0.0)).length() < 1e-5, "{:?}", p[2]);
    }

    #[test]
    fn topology_difference_names_joint() {
        let a = chain();
        let mut joints = a.joints().to_vec();
        joints[2].name = "c".into();
        let b = Skeleton::new(joints, 0).unwrap();
        let d = a.topology_difference(&b).unwrap();
        assert!(d.contains("`b`") && d.contains("`c`"), "{d}");
        assert!(a.topology_difference(&a).is_none());
        assert_eq!(a.structure_hash(), chain().structure_hash());
        assert_ne!(a.structure_hash(), b.structure_hash());
    }
}
