//! Shared set-up of the benches: the CMU clips at 60 fps and their graphs.

#![allow(dead_code, clippy::unwrap_used)]

pub mod floor;

use bpmg_core::{BuildConfig, GraphBuilder, GraphSet, MotionSet, Segmentation};

/// The paper's BPMG and SMG thresholds (Table 2).
pub const BPMG_THRESHOLD: f32 = 0.105;
/// SMG's threshold.
pub const SMG_THRESHOLD: f32 = 0.165;

/// `(motion, bpmg, smg)` on the CMU clips, each graph set at its own threshold (each from a
/// pair build, as the figures in the README were measured); `None` (with a
/// notice) when the clips are absent.
pub fn cmu() -> Option<(MotionSet, GraphSet, GraphSet)> {
    cmu_with(&BuildConfig::default())
}

/// [`cmu`] with the other build parameters of `base` (e.g. compaction off).
pub fn cmu_with(base: &BuildConfig) -> Option<(MotionSet, GraphSet, GraphSet)> {
    let dir = bpmg_testing::cmu_dir()?;
    let set = MotionSet::load_dir(&dir).unwrap().set.resampled(60.0);
    let seg = Segmentation::paper(set.skeleton()).unwrap();
    let at = |t: f32| BuildConfig { threshold: t, ..base.clone() };
    let (bpmg, _) = GraphBuilder::new(&set, &seg).config(at(BPMG_THRESHOLD)).build_with_smg().unwrap();
    let (_, smg) = GraphBuilder::new(&set, &seg).config(at(SMG_THRESHOLD)).build_with_smg().unwrap();
    Some((set, bpmg, smg))
}

/// Where each method connects every Bandai behaviour (docs/evaluation.md).
pub const BANDAI_BPMG_THRESHOLD: f32 = 0.291;
/// SMG's threshold on the Bandai clips.
pub const BANDAI_SMG_THRESHOLD: f32 = 0.437;

/// `(motion, bpmg, smg)` on the Bandai clips at their connecting thresholds, with the other
/// build parameters of `base`; `None` (with a notice) when the clips are absent.
pub fn bandai_with(base: &BuildConfig) -> Option<(MotionSet, GraphSet, GraphSet)> {
    let dir = bpmg_testing::bandai_dir()?;
    let set = MotionSet::load_dir(&dir).unwrap().set.resampled(60.0);
    let seg = Segmentation::paper(set.skeleton()).unwrap();
    let at = |t: f32| BuildConfig { threshold: t, ..base.clone() };
    let (bpmg, _) = GraphBuilder::new(&set, &seg).config(at(BANDAI_BPMG_THRESHOLD)).build_with_smg().unwrap();
    let (_, smg) = GraphBuilder::new(&set, &seg).config(at(BANDAI_SMG_THRESHOLD)).build_with_smg().unwrap();
    Some((set, bpmg, smg))
}

/// Every whole-body request `(clip, frame, target)` of a graph set: frames in every part's
/// graph, targets other than the clip's own behaviour.
pub fn requests(gs: &GraphSet) -> Vec<(usize, u32, usize)> {
    let mut out = Vec::new();
    for (c, info) in gs.clips().iter().enumerate() {
        for f in 0..info.frames {
            if gs.parts().iter().all(|g| g.contains(c, f)) {
                for b in (0..gs.behaviours().len()).filter(|&b| b != info.behaviour_index as usize) {
                    out.push((c, f, b));
                }
            }
        }
    }
    out
}
