//! Hand-made graph sets for the unit tests of the search and the metrics.

use glam::Vec3;

use crate::features::PartFeatures;
use crate::motion::MotionSet;

use super::{BuildConfig, CandidateSource, ClipInfo, GraphSet, PartGraph, PartStats, Transition};
use crate::parts::{Anchor, Part, Segmentation};
use crate::skeleton::{Joint, Skeleton};

/// A graph set over clips `(behaviour, frames)` with one part per entry of `edges`; part `k`'s
/// transitions are `(from_clip, i, to_clip, j + 1)` with the window distance `distance(a, i, b,
/// j + 1)`, and `outside[k]` (when given) lists the `(clip, frame)` nodes left out of part `k`'s
/// component; every other node is in it.
pub(crate) fn graph_set(
    clips: &[(u32, u32)],
    behaviours: usize,
    edges: &[Vec<(u32, u32, u32, u32)>],
    outside: &[Vec<(u32, u32)>],
    distance: impl Fn(u32, u32, u32, u32) -> f32,
) -> GraphSet {
    let parts = edges.len();
    // One joint per part plus a tip on part 0, so that the rest pose has a height.
    let mut joints: Vec<Joint> = (0..parts)
        .map(|k| Joint::new(format!("j{k}"), if k == 0 { None } else { Some(k - 1) }, Vec3::Y))
        .collect();
    joints.push(Joint::new("tip", Some(parts - 1), Vec3::Y));
    let skeleton = Skeleton::new(joints, 0).expect("valid skeleton");
    let seg_parts = (0..parts)
        .map(|k| Part {
            name: format!("p{k}"),
            joints: if k == 0 { vec![0, parts] } else { vec![k] },
            feature_joints: vec![k],
            anchor: Anchor::Root,
        })
        .collect();
    let segmentation = Segmentation::new(&skeleton, seg_parts).expect("valid segmentation");
    let frames: Vec<u32> = clips.iter().map(|c| c.1).collect();
    let offset = |c: u32| frames[..c as usize].iter().sum::<u32>() as usize;
    let total: u32 = frames.iter().sum();
    let graphs: Vec<PartGraph> = edges
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let t = e
                .iter()
                .map(|&(a, i, b, j)| Transition {
                    from_clip: a,
                    from_frame: i,
                    to_clip: b,
                    to_frame: j,
                    distance: distance(a, i, b, j),
                    blend_frames: 4,
                    source: CandidateSource::Part,
                })
                .collect();
            let mut in_component = vec![true; total as usize];
            for &(c, f) in outside.get(k).map_or(&[][..], Vec::as_slice) {
                in_component[offset(c) + f as usize] = false;
            }
            PartGraph::new(format!("p{k}"), &frames, in_component, t, PartStats::default())
        })
        .collect();
    GraphSet::assemble(
        BuildConfig::default(),
        segmentation,
        skeleton.structure_hash(),
        clips
            .iter()
            .enumerate()
            .map(|(c, &(b, f))| ClipInfo {
                name: format!("c{c}"),
                behaviour: format!("b{b}"),
                behaviour_index: b,
                frames: f,
            })
            .collect(),
        (0..behaviours).map(|b| format!("b{b}")).collect(),
        vec![crate::parts::PartMask::all(graphs.len()); behaviours],
        graphs,
    )
}

/// The features of every part of the paper segmentation of `set`, then of the whole body, at
/// `config`'s weights (what a build with SMG scans).
#[cfg(feature = "build")]
pub(crate) fn paper_and_whole_features(set: &MotionSet, config: &BuildConfig) -> Vec<PartFeatures> {
    let paper = Segmentation::paper(set.skeleton()).expect("a skeleton with the paper's joints");
    let mut features = crate::features::compute(set, &paper, config.feature_weights());
    features.extend(crate::features::compute(
        set,
        &Segmentation::whole_body(set.skeleton()),
        config.feature_weights(),
    ));
    features
}
