//! The target skeleton: a skin's joints with their full node transforms (scale included) and
//! the inverse bind matrices, independent of any file format.

use glam::{Affine3A, Mat4, Quat, Vec3};

use super::RetargetError;
use crate::skeleton::{Joint, Skeleton};

/// One joint of a [`TargetSkeleton`]: a node of the target's hierarchy with its bind (rest)
/// transform relative to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct TargetJoint {
    /// The node's name (`mixamorig:LeftArm`).
    pub name: String,
    /// Parent joint, smaller than this joint's index; `None` for joint 0, which hangs from
    /// [`TargetSkeleton::base`].
    pub parent: Option<usize>,
    /// Bind translation relative to the parent, the parent's units.
    pub translation: Vec3,
    /// Bind rotation relative to the parent.
    pub rotation: Quat,
    /// Bind scale relative to the parent.
    pub scale: Vec3,
    /// The node this joint came from in its file (glTF node index), for writing animation.
    pub node: usize,
}

impl TargetJoint {
    /// A joint with unit scale.
    #[must_use]
    pub fn new(name: impl Into<String>, parent: Option<usize>, translation: Vec3, rotation: Quat) -> Self {
        Self { name: name.into(), parent, translation, rotation, scale: Vec3::ONE, node: usize::MAX }
    }

    /// The bind transform relative to the parent.
    #[must_use]
    pub fn local(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// A character's skeleton to retarget onto: joints in topological order (parents first), the
/// fixed transform above the first joint (an armature node's rotation and centimetre scale),
/// and for skinning, the skin's joints and inverse bind matrices.
///
/// Its world space is the file's scene space (glTF: Y up, metres, facing +Z).
#[derive(Clone, Debug, PartialEq)]
pub struct TargetSkeleton {
    joints: Vec<TargetJoint>,
    base: Affine3A,
    /// Per skin joint (in the skin's order): its joint index here.
    skin_joints: Vec<usize>,
    /// Per skin joint: its inverse bind matrix.
    inverse_binds: Vec<Mat4>,
    bind_world: Vec<Affine3A>,
    proxy: Skeleton,
}

impl TargetSkeleton {
    /// Builds and checks a target skeleton. `skin_joints` index `joints` (each at most once);
    /// `inverse_binds` has one matrix per skin joint (empty: the inverses of the bind pose).
    ///
    /// # Errors
    /// [`RetargetError::Target`] when the joints are not in topological order, a transform is
    /// not finite or not invertible, names repeat, or the skin lists are inconsistent.
    pub fn new(
        joints: Vec<TargetJoint>,
        base: Affine3A,
        skin_joints: Vec<usize>,
        inverse_binds: Vec<Mat4>,
    ) -> Result<Self, RetargetError> {
        let bad = |m: String| RetargetError::Target(m);
        if joints.is_empty() {
            return Err(bad("the skeleton has no joints".into()));
        }
        if !base.is_finite() || base.matrix3.determinant().abs() < 1e-12 {
            return Err(bad("the transform above the skeleton is singular or not finite".into()));
        }
        let mut bind_world: Vec<Affine3A> = Vec::with_capacity(joints.len());
        for (i, j) in joints.iter().enumerate() {
            let parent_ok = match (i, j.parent) {
                (0, None) => true,
                (_, Some(p)) => p < i,
                _ => false,
            };
            if !parent_ok {
                return Err(bad(format!("joint `{}` is not below an earlier joint", j.name)));
            }
            let local = j.local();
            if !local.is_finite() || local.matrix3.determinant().abs() < 1e-12 {
                return Err(bad(format!("joint `{}` has a singular or non-finite transform", j.name)));
            }
            let parent = j.parent.map_or(base, |p| bind_world[p]);
            bind_world.push(parent * local);
        }
        let inverse_binds = if inverse_binds.is_empty() {
            skin_joints
                .iter()
                .map(|&j| bind_world.get(j).map_or(Mat4::IDENTITY, |m| Mat4::from(*m).inverse()))
                .collect()
        } else {
            inverse_binds
        };
        if inverse_binds.len() != skin_joints.len() {
            return Err(bad(format!(
                "the skin has {} joints but {} inverse bind matrices",
                skin_joints.len(),
                inverse_binds.len()
            )));
        }
        let mut seen = vec![false; joints.len()];
        for &s in &skin_joints {
            if s >= joints.len() || std::mem::replace(&mut seen[s], true) {
                return Err(bad(format!("the skin lists joint {s} twice or names one that is not there")));
            }
        }
        if inverse_binds.iter().any(|m| !m.is_finite()) {
            return Err(bad("an inverse bind matrix is not finite".into()));
        }
        // A plain skeleton in world (scene) space: what the role finder and the foot finder read.
        let proxy_joints = joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let here = Vec3::from(bind_world[i].translation);
                let offset = j.parent.map_or(here, |p| here - Vec3::from(bind_world[p].translation));
                Joint::new(j.name.clone(), j.parent, offset)
            })
            .collect();
        let proxy = Skeleton::new(proxy_joints, 0).map_err(|e| bad(format!("{e}")))?;
        Ok(Self { joints, base, skin_joints, inverse_binds, bind_world, proxy })
    }

    /// A target with the joints and rest pose of a motion skeleton (every joint skinned), the
    /// rest pose standing on y = 0: to retarget between two motion skeletons, or onto a BVH
    /// character.
    ///
    /// # Errors
    /// As [`TargetSkeleton::new`].
    pub fn from_skeleton(skeleton: &Skeleton) -> Result<Self, RetargetError> {
        let joints = skeleton
            .joints()
            .iter()
            .enumerate()
            .map(|(i, j)| TargetJoint {
                node: i,
                ..TargetJoint::new(j.name.clone(), j.parent, j.offset, j.rest_rotation)
            })
            .collect();
        let lowest = skeleton.rest_model_positions().iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
        let base =
            Affine3A::from_translation(Vec3::new(0.0, if lowest.is_finite() { -lowest } else { 0.0 }, 0.0));
        Self::new(joints, base, (0..skeleton.len()).collect(), Vec::new())
    }

    /// The joints, parents first.
    #[must_use]
    pub fn joints(&self) -> &[TargetJoint] {
        &self.joints
    }

    /// Number of joints.
    #[must_use]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Whether there are no joints (never: [`TargetSkeleton::new`] refuses it).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The joint called `name`.
    #[must_use]
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The fixed world transform joint 0 hangs from.
    #[must_use]
    pub fn base(&self) -> Affine3A {
        self.base
    }

    /// Per skin joint, its index in [`TargetSkeleton::joints`].
    #[must_use]
    pub fn skin_joints(&self) -> &[usize] {
        &self.skin_joints
    }

    /// Per skin joint, its inverse bind matrix.
    #[must_use]
    pub fn inverse_binds(&self) -> &[Mat4] {
        &self.inverse_binds
    }

    /// The world transforms of the bind pose, one per joint.
    #[must_use]
    pub fn bind_world(&self) -> &[Affine3A] {
        &self.bind_world
    }

    /// The bind pose as a plain [`Skeleton`] in world space (offsets are world-space differences,
    /// rotations identity): names, parents and positions for the role and foot finders.
    #[must_use]
    pub fn proxy(&self) -> &Skeleton {
        &self.proxy
    }

    /// How far the bind pose's joints lie from the inverse bind matrices: the largest distance,
    /// over skin joints, between a joint's bind position and where its inverse bind matrix puts
    /// it, divided by the skeleton's height. A skin whose nodes rest in the bind pose gives ≈ 0.
    #[must_use]
    pub fn bind_mismatch(&self) -> f32 {
        let height = self.proxy.rest_height().max(1e-12);
        self.skin_joints
            .iter()
            .zip(&self.inverse_binds)
            .map(|(&j, ibm)| {
                let from_ibm = ibm.inverse().w_axis.truncate();
                (from_ibm - Vec3::from(self.bind_world[j].translation)).length() / height
            })
            .fold(0.0, f32::max)
    }

    /// Replaces the bind pose by the one the inverse bind matrices describe (for skins whose
    /// nodes rest in another pose than the mesh was bound in).
    ///
    /// # Errors
    /// As [`TargetSkeleton::new`].
    pub fn with_bind_from_inverse_binds(self) -> Result<Self, RetargetError> {
        let mut world = self.bind_world.clone();
        for (&j, ibm) in self.skin_joints.iter().zip(&self.inverse_binds) {
            world[j] = Affine3A::from_mat4(ibm.inverse());
        }
        let mut joints = self.joints.clone();
        for (i, joint) in joints.iter_mut().enumerate() {
            let parent = joint.parent.map_or(self.base, |p| world[p]);
            let local = parent.inverse() * world[i];
            let (scale, rotation, translation) = local.to_scale_rotation_translation();
            joint.scale = scale;
            joint.rotation = rotation.normalize();
            joint.translation = translation;
        }
        Self::new(joints, self.base, self.skin_joints, self.inverse_binds)
    }
}
