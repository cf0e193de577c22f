//! Recording the [`Pose`] of a playing character into a [`Clip`] that the BVH and glTF writers can export
//! with the world trajectory exact, whatever the skeleton's layout.
//!
//! A character's pose is its local rotations, rest offsets, the motion root's clip-space
//! translation, and a ground alignment (heading and place on the ground) that carries the
//! clip's motion to where the character walks. A file has no room for the alignment, so the
//! recorder folds it into the motion root: the motion root's recorded local transform is its
//! world transform seen from its parent's fixed frame. Joints above the motion root (a static
//! file root at the room origin, see [`Skeleton::is_above_root`]) keep their local transforms,
//! so they stay where the source file has them, never moving relative to the world; every
//! joint from the motion root down lands exactly where
//! [`Pose::model_transforms`] puts it. On a skeleton whose motion root is joint 0 (CMU)
//! this is joint 0's world rotation and translation.

use glam::{Affine3A, Quat, Vec3};

use crate::clip::Clip;
use crate::error::ClipError;
use crate::pose::Pose;
use crate::skeleton::Skeleton;

/// Collects one frame per [`push`](Self::push) of a pose on one skeleton: of a
/// [`Character`](crate::runtime::Character), a
/// [`MatchingCharacter`](crate::runtime::MatchingCharacter), or any player that writes a [`Pose`].
#[derive(Clone, Debug)]
pub struct Recorder {
    skeleton: Skeleton,
    fps: f32,
    rotations: Vec<Quat>,
    root_translation: Vec<Vec3>,
    /// Fixed model transforms of the joints above the motion root (scratch).
    fixed: Vec<Affine3A>,
}

impl Recorder {
    /// A recorder for characters on `skeleton`, whose frames are `1 / fps` apart.
    #[must_use]
    pub fn new(skeleton: &Skeleton, fps: f32) -> Self {
        Self {
            skeleton: skeleton.clone(),
            fps,
            rotations: Vec::new(),
            root_translation: Vec::new(),
            fixed: vec![Affine3A::IDENTITY; skeleton.len()],
        }
    }

    /// Frames recorded so far.
    #[must_use]
    pub fn frames(&self) -> usize {
        self.root_translation.len()
    }

    /// Records `pose` (a character's [`pose`](crate::runtime::Character::pose)) as the next
    /// frame.
    ///
    /// # Panics
    /// If the pose has another joint count than the skeleton.
    pub fn push(&mut self, pose: &Pose) {
        let (locals, translations, model) =
            (pose.local_rotations(), pose.local_translations(), pose.model_transforms());
        let s = &self.skeleton;
        let n = s.len();
        let root = s.root();
        assert_eq!(locals.len(), n, "the character plays on another skeleton");
        // The parent frame of the motion root without the ground alignment: the fixed chain of
        // joints above it (parents come first in skeleton order).
        for j in 0..root {
            if s.is_above_root(j) {
                let local = Affine3A::from_rotation_translation(locals[j], translations[j]);
                self.fixed[j] = match s.parent(j) {
                    Some(p) => self.fixed[p] * local,
                    None => local,
                };
            }
        }
        let parent = s.parent(root).map_or(Affine3A::IDENTITY, |p| self.fixed[p]);
        let world = model[root];
        let (_, rotation, translation) = (parent.inverse() * world).to_scale_rotation_translation();
        for (j, q) in locals.iter().enumerate() {
            self.rotations.push(if j == root { rotation.normalize() } else { *q });
        }
        self.root_translation.push(translation);
    }

    /// The recorded clip, called `name` (also its behaviour).
    ///
    /// # Errors
    /// [`ClipError::NoFrames`] when nothing was recorded; any other [`ClipError`] of a
    /// non-finite pose.
    pub fn finish(self, name: &str) -> Result<Clip, ClipError> {
        Clip::new(name, name, self.fps, self.skeleton.len(), self.root_translation, self.rotations, vec![])
    }
}
