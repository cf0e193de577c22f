//! A motion set: one reference skeleton and many behaviour-labelled clips. Reading them from
//! files and folders is [`crate::io::folder`]'s work (`MotionSet::load_dir` and friends live
//! there): the model knows no file format.

use std::collections::BTreeMap;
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
    /// Per behaviour named in a manifest's `[behaviours]` table: which parts it may drive and
    /// whether it plays once.
    #[serde(default)]
    pub(crate) specs: BTreeMap<String, BehaviourSpec>,
    /// Metres per file unit, where the files or the manifest say (ASF's `:units length`, the
    /// manifest's `metres_per_unit`, the generator's skeleton).
    #[serde(default)]
    pub(crate) metres_per_unit: Option<f32>,
}

/// What a behaviour may do in a layered request, and its speed as a gait (the manifest's
/// `[behaviours]` table, `wave_both_hands = { parts = ["right_arm", "left_arm"], one_shot =
/// false }`, `jog = { speed = 42.0 }`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BehaviourSpec {
    /// The parts the behaviour may drive when requested alone — part names of the
    /// segmentation, or the aliases `arms` (both arms) and `upper` (trunk and both arms). A
    /// request for other parts (the whole body included) is an error naming these. `None`:
    /// any parts.
    #[serde(default)]
    pub parts: Option<Vec<String>>,
    /// Whether the behaviour plays once: a layer in it returns its parts to the base behaviour
    /// (the lower body's) through the graphs when its clip ends, instead of looping.
    #[serde(default)]
    pub one_shot: bool,
    /// The behaviour's ground speed as a gait, file units per second, instead of the median
    /// measured from its clips ([`crate::runtime::Gaits::measure`]; steering requests the gait
    /// nearest the goal's speed). A positive finite number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<f32>,
}

/// The standing height (metres) of a body whose data does not say its unit: an adult's.
pub const ASSUMED_BODY_HEIGHT_M: f32 = 1.75;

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
        Ok(Self { skeleton, clips, sources, behaviours, specs: BTreeMap::new(), metres_per_unit: None })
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

    /// Metres per file unit, where known: from an ASF skeleton's `:units length`, a manifest's
    /// `metres_per_unit`, or [`Self::set_metres_per_unit`]; `None` for files that do not say
    /// (BVH, whose lengths are in whatever unit the exporter chose).
    #[must_use]
    pub fn metres_per_unit(&self) -> Option<f32> {
        self.metres_per_unit
    }

    /// Metres per file unit, where known ([`Self::metres_per_unit`]), else those of a body
    /// [`ASSUMED_BODY_HEIGHT_M`] tall at rest; and whether it was assumed. What steering goals
    /// in metres per second and paths in metres are turned into file units with.
    #[must_use]
    pub fn metres_per_unit_or_assumed(&self) -> (f32, bool) {
        match self.metres_per_unit {
            Some(m) => (m, false),
            None => (ASSUMED_BODY_HEIGHT_M / self.skeleton.rest_height().max(1e-6), true),
        }
    }

    /// Sets the metres per file unit (`None`: unknown). A value that is not a positive finite
    /// number is taken as unknown.
    pub fn set_metres_per_unit(&mut self, metres: Option<f32>) {
        self.metres_per_unit = metres.filter(|m| m.is_finite() && *m > 0.0);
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
            specs: self.specs.clone(),
            metres_per_unit: self.metres_per_unit,
        }
    }

    /// What the manifest says of `behaviour` in a layered request, if anything.
    #[must_use]
    pub fn behaviour_spec(&self, behaviour: &str) -> Option<&BehaviourSpec> {
        self.specs.get(behaviour)
    }

    /// Every behaviour spec, by behaviour name.
    #[must_use]
    pub fn behaviour_specs(&self) -> &BTreeMap<String, BehaviourSpec> {
        &self.specs
    }

    /// Sets (or with `None` removes) what `behaviour` may do in a layered request, as a
    /// manifest's `[behaviours]` entry does. Part names are checked when a character is made.
    pub fn set_behaviour_spec(&mut self, behaviour: &str, spec: Option<BehaviourSpec>) {
        match spec {
            Some(s) => {
                self.specs.insert(behaviour.to_owned(), s);
            }
            None => {
                self.specs.remove(behaviour);
            }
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
