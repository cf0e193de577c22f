//! A motion set: one reference skeleton and many behaviour-labelled clips. Reading them from
//! files and folders is [`crate::io::folder`]'s work (`MotionSet::load_dir` and friends live
//! there): the model knows no file format.

use std::path::PathBuf;

use crate::clip::Clip;
use crate::skeleton::Skeleton;

/// One skeleton and the clips that play on it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MotionSet {
    pub(crate) skeleton: Skeleton,
    pub(crate) clips: Vec<Clip>,
    pub(crate) sources: Vec<PathBuf>,
    pub(crate) behaviours: Vec<String>,
}

impl MotionSet {
    /// A set from parts already in memory. Every clip must have `skeleton.len()` joints.
    pub fn new(skeleton: Skeleton, clips: Vec<Clip>) -> Result<Self, crate::error::ClipError> {
        for c in &clips {
            if c.joint_count() != skeleton.len() {
                return Err(crate::error::ClipError::Shape {
                    clip: c.name.clone(),
                    what: format!("{} joints, the skeleton has {}", c.joint_count(), skeleton.len()),
                });
            }
        }
        let sources = clips.iter().map(|c| PathBuf::from(&c.name)).collect();
        let behaviours = behaviour_order(&clips, &[]);
        let skeleton = crate::stance::measure_rest(skeleton, &clips);
        Ok(Self { skeleton, clips, sources, behaviours })
    }

    /// The reference skeleton.
    #[inline]
    #[must_use]
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The clips, in load order.
    #[inline]
    #[must_use]
    pub fn clips(&self) -> &[Clip] {
        &self.clips
    }

    /// The file each clip came from (parallel to [`clips`](Self::clips)).
    #[inline]
    #[must_use]
    pub fn sources(&self) -> &[PathBuf] {
        &self.sources
    }

    /// Behaviour labels in their display order (manifest `order` first, then first appearance).
    #[inline]
    #[must_use]
    pub fn behaviours(&self) -> &[String] {
        &self.behaviours
    }

    /// Index of `behaviour` in [`behaviours`](Self::behaviours).
    #[must_use]
    pub fn behaviour_index(&self, behaviour: &str) -> Option<usize> {
        self.behaviours.iter().position(|b| b == behaviour)
    }

    /// Total frames over all clips.
    #[must_use]
    pub fn total_frames(&self) -> usize {
        self.clips.iter().map(Clip::frames).sum()
    }

    /// The same set with every clip resampled to `fps` (the paper works at 60).
    #[must_use]
    pub fn resampled(&self, fps: f32) -> Self {
        let clips = self.clips.iter().map(|c| c.resampled(&self.skeleton, fps)).collect();
        Self {
            skeleton: self.skeleton.clone(),
            clips,
            sources: self.sources.clone(),
            behaviours: self.behaviours.clone(),
        }
    }

    /// Replaces the behaviour order (names not present are ignored; missing ones are appended).
    pub fn set_behaviour_order(&mut self, order: &[String]) {
        self.behaviours = behaviour_order(&self.clips, order);
    }
}

pub(crate) fn behaviour_order(clips: &[Clip], order: &[String]) -> Vec<String> {
    let mut out: Vec<String> =
        order.iter().filter(|b| clips.iter().any(|c| &c.behaviour == *b)).cloned().collect();
    for c in clips {
        if !out.contains(&c.behaviour) {
            out.push(c.behaviour.clone());
        }
    }
    out
}
