//! The pose of a skeleton and the stateless steps that make it, as ozz-animation splits its
//! runtime: one [`Pose`] buffer (local rotations, local translations, model transforms) that
//! every player writes, and jobs over caller-owned buffers that read only the skeleton and the
//! clips — sampling a clip at a continuous frame (`sample`), placing the body on the ground
//! (`Ground`) and local-to-model (`local_to_model`); those are the crate's own.
//!
//! The players of [`crate::runtime`] run these steps each tick, with their own between them
//! (inertial offsets, seams, foot locks); a [`crate::io::record::Recorder`] records a `Pose`
//! whoever wrote it.

use glam::{Affine3A, Quat, Vec3};

use crate::skeleton::Skeleton;

mod ground;
pub(crate) mod sample;

pub(crate) use ground::{Ground, smoothed};

/// A joint without a parent in a parent table: placed by the world transform.
pub(crate) const NO_PARENT: u32 = u32::MAX;

/// One pose of a skeleton: per joint, in skeleton order, its local rotation (clip space), its
/// local translation (rest offsets; the motion root's clip-space translation) and its world
/// (model) transform, root motion and the character's placement included.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    pub(crate) local_rotations: Vec<Quat>,
    pub(crate) local_translations: Vec<Vec3>,
    pub(crate) model: Vec<Affine3A>,
    pub(crate) root: usize,
}

impl Pose {
    /// The rest pose of `skeleton`: identity rotations, the rest offsets, and the model
    /// transforms of that pose at the origin.
    #[must_use]
    pub fn rest(skeleton: &Skeleton) -> Self {
        let n = skeleton.len();
        let mut pose = Self {
            local_rotations: vec![Quat::IDENTITY; n],
            local_translations: skeleton.joints().iter().map(|j| j.offset).collect(),
            model: vec![Affine3A::IDENTITY; n],
            root: skeleton.root(),
        };
        let parents = parent_table(skeleton);
        local_to_model(&parents, Affine3A::IDENTITY, &mut pose, &[]);
        pose
    }

    /// Joints in the pose.
    #[must_use]
    pub fn len(&self) -> usize {
        self.local_rotations.len()
    }

    /// Whether the pose has no joints (never for a pose of a valid skeleton).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.local_rotations.is_empty()
    }

    /// Local joint rotations (clip space; the world heading is in
    /// [`model_transforms`](Self::model_transforms)).
    #[must_use]
    pub fn local_rotations(&self) -> &[Quat] {
        &self.local_rotations
    }

    /// Local joint translations (rest offsets; the motion root's clip-space translation).
    #[must_use]
    pub fn local_translations(&self) -> &[Vec3] {
        &self.local_translations
    }

    /// World transforms of every joint (root motion included), in skeleton order.
    #[must_use]
    pub fn model_transforms(&self) -> &[Affine3A] {
        &self.model
    }

    /// The motion root joint's index.
    #[must_use]
    pub fn root(&self) -> usize {
        self.root
    }

    /// World transform of the motion root joint.
    #[must_use]
    pub fn root_transform(&self) -> Affine3A {
        self.model[self.root]
    }
}

/// Per joint: its parent's index, or [`NO_PARENT`].
pub(crate) fn parent_table(skeleton: &Skeleton) -> Vec<u32> {
    skeleton.joints().iter().map(|j| j.parent.map_or(NO_PARENT, |p| p as u32)).collect()
}

/// The local-to-model job: `pose`'s model transforms from its local rotations and
/// translations. Joint `j` hangs from `model[parents[j]]`, or from `world` where its parent is
/// [`NO_PARENT`]; parents come before their children (skeleton order). The joint ranges `skip`
/// (ascending, disjoint, each a whole subtree: no joint after a range hangs from a joint in it)
/// are left out: someone else writes their transforms (the foot locks write the legs they
/// turn).
pub(crate) fn local_to_model(parents: &[u32], world: Affine3A, pose: &mut Pose, skip: &[(u32, u32)]) {
    let Pose { local_rotations: rotations, local_translations: translations, model, .. } = pose;
    let n = model.len().min(rotations.len()).min(translations.len()).min(parents.len());
    let mut start = 0;
    for &(a, b) in skip.iter().chain(std::iter::once(&(n as u32, n as u32))) {
        for j in start..(a as usize).min(n) {
            let local = Affine3A::from_rotation_translation(rotations[j], translations[j]);
            let parent = match parents[j] {
                NO_PARENT => world,
                p => model[p as usize],
            };
            model[j] = parent * local;
        }
        start = start.max(b as usize);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    fn skeleton() -> Skeleton {
        let joint = Joint::new;
        Skeleton::new(
            vec![
                joint("hips", None, Vec3::new(0.0, 1.0, 0.0)),
                joint("leg", Some(0), Vec3::new(0.1, -0.5, 0.0)),
                joint("foot", Some(1), Vec3::new(0.0, -0.4, 0.1)),
                joint("spine", Some(0), Vec3::new(0.0, 0.3, 0.0)),
                joint("head", Some(3), Vec3::new(0.0, 0.3, 0.0)),
            ],
            0,
        )
        .unwrap()
    }

    #[test]
    fn local_to_model_matches_the_skeletons_positions() {
        let s = skeleton();
        let mut pose = Pose::rest(&s);
        for (j, q) in pose.local_rotations.iter_mut().enumerate() {
            *q = Quat::from_euler(glam::EulerRot::YXZ, 0.3 * j as f32, -0.2 * j as f32, 0.1);
        }
        pose.local_translations[0] = Vec3::new(0.5, 0.9, -1.0);
        local_to_model(&parent_table(&s), Affine3A::IDENTITY, &mut pose, &[]);
        let mut positions = vec![Vec3::ZERO; s.len()];
        s.local_to_model_positions(&pose.local_rotations, &pose.local_translations, &mut positions);
        for (m, p) in pose.model.iter().zip(&positions) {
            assert!((Vec3::from(m.translation) - *p).length() < 1e-5, "{m:?} vs {p}");
        }
        assert_eq!(pose.root_transform(), pose.model[0]);
    }

    #[test]
    fn skipped_subtrees_keep_what_was_written_and_the_rest_is_posed() {
        let s = skeleton();
        let parents = parent_table(&s);
        let world = Affine3A::from_translation(Vec3::new(2.0, 0.0, 0.0));
        let mut full = Pose::rest(&s);
        full.local_rotations[3] = Quat::from_rotation_x(0.4);
        let mut part = full.clone();
        local_to_model(&parents, world, &mut full, &[]);
        let marker = Affine3A::from_translation(Vec3::splat(9.0));
        part.model.fill(marker);
        // The leg (joints 1..3) is someone else's.
        local_to_model(&parents, world, &mut part, &[(1, 3)]);
        for j in 0..s.len() {
            if (1..3).contains(&j) {
                assert_eq!(part.model[j], marker, "joint {j} was skipped");
            } else {
                assert_eq!(part.model[j], full.model[j], "joint {j}");
            }
        }
    }
}
