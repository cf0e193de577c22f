//! The `tick` bench's floor, shared with `examples/profile_tick.rs` (which includes this file):
//! what any animation runtime must do per character and tick — sample one clip at a fractional
//! frame and run forward kinematics for every joint.

use bpmg_core::MotionSet;
use glam::{Affine3A, Quat, Vec3};

/// One character of the floor: a clip, a frame position and the pose buffers.
pub struct Sampler {
    clip: usize,
    frame: f32,
    rotations: Vec<Quat>,
    translations: Vec<Vec3>,
    /// The pose's model transforms after the last tick.
    pub model: Vec<Affine3A>,
}

impl Sampler {
    /// Character `k` of a floor crowd on `set` (spread over clips and phases).
    pub fn new(set: &MotionSet, k: usize) -> Self {
        let n = set.skeleton().len();
        Self {
            clip: k % set.clips().len(),
            frame: (k % 89) as f32 + 0.37,
            rotations: vec![Quat::IDENTITY; n],
            translations: set.skeleton().rest_translations(),
            model: vec![Affine3A::IDENTITY; n],
        }
    }

    /// One tick: a frame on, sampled, forward kinematics.
    #[inline]
    pub fn tick(&mut self, set: &MotionSet) {
        let (skeleton, clip) = (set.skeleton(), &set.clips()[self.clip]);
        self.frame = (self.frame + 1.0) % (clip.frames() - 1) as f32;
        clip.sample(skeleton, self.frame, &mut self.rotations, &mut self.translations);
        skeleton.local_to_model(&self.rotations, &self.translations, &mut self.model);
    }
}
