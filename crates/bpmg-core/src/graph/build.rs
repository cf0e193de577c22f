//! The graph builder: features → candidates → transition edges (with the whole-body union) →
//! pruning to the largest strongly connected component, for every part of a segmentation.
//!
//! The clips of the motion set must already be at [`BuildConfig::fps`] (call
//! [`MotionSet::resampled`] first): the graph's frames are the set's frames, so a runtime that
//! plays the same set sees the same frame numbers. A set at another rate is an error, not a
//! silent resample.

use super::candidates::{self, Candidate, CandidateParams};
use super::scc::{Csr, largest_component};
use super::stats::part_stats;
use super::{BuildConfig, CandidateSource, ClipInfo, GraphSet, PartGraph, Transition};
use crate::features::{self, PartFeatures};
use crate::motion::MotionSet;
use crate::parts::{Anchor, Segmentation};

/// A configuration or input the builder cannot work with.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The threshold is zero, negative or not finite.
    #[error("threshold {0} is not a positive finite number (it is a fraction of rest height, e.g. 0.1)")]
    Threshold(f32),
    /// The window is zero or does not fit a transition's blend length (u16).
    #[error("window {0} is not between 1 and 65535 frames")]
    Window(usize),
    /// The frame rate is zero, negative or not finite.
    #[error("frame rate {0} is not a positive finite number")]
    Fps(f32),
    /// A feature weight is negative or not finite.
    #[error("{name} = {value} is not a finite number ≥ 0")]
    Weight {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f32,
    },
    /// The local-minimum radius is zero.
    #[error("minimum_radius must be at least 1")]
    Radius,
    /// The motion set has no clips.
    #[error("the motion set has no clips")]
    NoClips,
    /// No clip is longer than the window, so no transition fits anywhere.
    #[error("window {window} needs clips of more than {window} frames; the longest has {longest}")]
    WindowTooLong {
        /// The window.
        window: usize,
        /// Frames of the longest clip.
        longest: usize,
    },
    /// A clip is not at the build frame rate.
    #[error("clip `{clip}` is at {fps} fps, the build expects {expected} fps (resample the set first)")]
    FrameRate {
        /// The clip.
        clip: String,
        /// Its rate.
        fps: f32,
        /// [`BuildConfig::fps`].
        expected: f32,
    },
    /// The segmentation names a joint the skeleton does not have.
    #[error("part `{part}` names joint {joint}, but the skeleton has {joints} joints")]
    Segmentation {
        /// The part.
        part: String,
        /// The joint index.
        joint: usize,
        /// Joints in the skeleton.
        joints: usize,
    },
}

impl BuildConfig {
    /// Checks the parameters on their own: threshold and frame rate positive and finite, window
    /// in `1..=65535`, weights finite and ≥ 0, radius (if given) ≥ 1.
    pub fn validate(&self) -> Result<(), BuildError> {
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(BuildError::Threshold(self.threshold));
        }
        if self.window == 0 || self.window > usize::from(u16::MAX) {
            return Err(BuildError::Window(self.window));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(BuildError::Fps(self.fps));
        }
        for (name, value) in
            [("velocity_weight_s", self.velocity_weight_s), ("yaw_rate_weight_s", self.yaw_rate_weight_s)]
        {
            if !(value.is_finite() && value >= 0.0) {
                return Err(BuildError::Weight { name, value });
            }
        }
        if self.minimum_radius == Some(0) {
            return Err(BuildError::Radius);
        }
        Ok(())
    }

    /// Checks the parameters against a motion set and segmentation: [`validate`](Self::validate),
    /// then clips present, at [`fps`](Self::fps), at least one longer than the window, and every
    /// joint of the segmentation inside the skeleton.
    pub fn validate_for(&self, set: &MotionSet, segmentation: &Segmentation) -> Result<(), BuildError> {
        self.validate()?;
        if set.clips().is_empty() {
            return Err(BuildError::NoClips);
        }
        for clip in set.clips() {
            if (clip.fps() - self.fps).abs() > 1e-3 * self.fps {
                return Err(BuildError::FrameRate {
                    clip: clip.name.clone(),
                    fps: clip.fps(),
                    expected: self.fps,
                });
            }
        }
        let longest = set.clips().iter().map(crate::Clip::frames).max().unwrap_or(0);
        if longest <= self.window {
            return Err(BuildError::WindowTooLong { window: self.window, longest });
        }
        let joints = set.skeleton().len();
        for part in segmentation.parts() {
            let anchor = match part.anchor {
                Anchor::Joint(j) => Some(j),
                _ => None,
            };
            if let Some(&joint) =
                part.joints.iter().chain(&part.feature_joints).chain(&anchor).find(|&&j| j >= joints)
            {
                return Err(BuildError::Segmentation { part: part.name.clone(), joint, joints });
            }
        }
        Ok(())
    }

    /// The local-minimum radius in effect: [`minimum_radius`](Self::minimum_radius) or `W / 2`
    /// (at least 1).
    #[must_use]
    pub fn effective_radius(&self) -> usize {
        self.minimum_radius.unwrap_or(self.window / 2).max(1)
    }
}

/// Which window-distance implementation a build uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// Tiled GEMM with diagonal running sums, parallel over tiles and parts (the default).
    #[default]
    Tiled,
    /// Plain O(N² · W) loops over whole grids: for tests and benches.
    Reference,
}

/// The stage a build is in, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BuildStage {
    /// Computing features (`done`/`total` in parts).
    Features,
    /// Scanning window distances (`done`/`total` in tiles, or parts for the reference).
    Distances,
    /// Assembling and pruning graphs (`done`/`total` in graphs).
    Graphs,
}

/// A progress report; `done` never exceeds `total`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BuildProgress {
    /// The stage.
    pub stage: BuildStage,
    /// Units done in this stage.
    pub done: usize,
    /// Units in this stage.
    pub total: usize,
}

/// Builds one graph per part of `segmentation`. Unless
/// [`include_whole_body`](BuildConfig::include_whole_body) is off (or the segmentation has one
/// part), the whole-body distance is scanned too and its candidates join every part's graph.
pub fn build(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    progress: &(dyn Fn(BuildProgress) + Sync),
) -> Result<GraphSet, BuildError> {
    build_with(set, segmentation, config, Backend::Tiled, progress)
}

/// [`build`] with a chosen backend.
pub fn build_with(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    backend: Backend,
    progress: &(dyn Fn(BuildProgress) + Sync),
) -> Result<GraphSet, BuildError> {
    let union = config.include_whole_body && !segmentation.is_whole_body();
    let (graphs, _) = run(set, segmentation, config, backend, union, false, progress)?;
    Ok(graphs)
}

/// Builds BPMG (the graphs of `segmentation`) and SMG (the whole-body graph) together,
/// scanning the whole-body distance once for both. Returns `(bpmg, smg)`.
pub fn build_pair(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    progress: &(dyn Fn(BuildProgress) + Sync),
) -> Result<(GraphSet, GraphSet), BuildError> {
    build_pair_with(set, segmentation, config, Backend::Tiled, progress)
}

/// [`build_pair`] with a chosen backend.
pub fn build_pair_with(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    backend: Backend,
    progress: &(dyn Fn(BuildProgress) + Sync),
) -> Result<(GraphSet, GraphSet), BuildError> {
    let (bpmg, smg) = run(set, segmentation, config, backend, config.include_whole_body, true, progress)?;
    // `run` always returns the whole-body set when asked for it; the fallback is unreachable
    // but keeps this path free of panics.
    let smg = match smg {
        Some(s) => s,
        None => build_with(set, &Segmentation::whole_body(set.skeleton()), config, backend, progress)?,
    };
    Ok((bpmg, smg))
}

/// The shared pipeline. `union`: give the parts the whole-body candidates; `want_smg`: also
/// return the whole-body graph set.
fn run(
    set: &MotionSet,
    segmentation: &Segmentation,
    config: &BuildConfig,
    backend: Backend,
    union: bool,
    want_smg: bool,
    progress: &(dyn Fn(BuildProgress) + Sync),
) -> Result<(GraphSet, Option<GraphSet>), BuildError> {
    config.validate_for(set, segmentation)?;
    let whole = Segmentation::whole_body(set.skeleton());
    let need_whole = union || want_smg;
    let feature_parts = segmentation.len() + usize::from(need_whole);
    progress(BuildProgress { stage: BuildStage::Features, done: 0, total: feature_parts });
    let part_features = features::compute(set, segmentation, config);
    let whole_features = need_whole.then(|| features::compute(set, &whole, config).remove(0));
    progress(BuildProgress { stage: BuildStage::Features, done: feature_parts, total: feature_parts });

    let params = CandidateParams {
        window: config.window,
        threshold: config.threshold,
        radius: config.effective_radius(),
    };
    // Parts are scanned one after the other (each one's tiles in parallel) and assembled at
    // once, so that only one part's candidates are in memory besides the whole-body ones.
    let mut order: Vec<&PartFeatures> = whole_features.iter().collect();
    order.extend(&part_features);
    let units: Vec<usize> = match backend {
        Backend::Tiled => order.iter().map(|f| candidates::tile_count(&[f], &params)).collect(),
        Backend::Reference => vec![1; order.len()],
    };
    let total_units: usize = units.iter().sum();
    let scan = |k: usize| -> Vec<Candidate> {
        let before: usize = units[..k].iter().sum();
        let report = |done: usize, _| {
            progress(BuildProgress { stage: BuildStage::Distances, done: before + done, total: total_units });
        };
        let found = match backend {
            Backend::Tiled => candidates::find(&[order[k]], &params, &report),
            Backend::Reference => {
                let out = candidates::find_reference(&[order[k]], &params);
                report(1, 1);
                out
            }
        };
        found.into_iter().next().unwrap_or_default()
    };
    progress(BuildProgress { stage: BuildStage::Distances, done: 0, total: total_units });
    let whole_candidates = whole_features.as_ref().map(|_| scan(0));
    let first_part = usize::from(whole_features.is_some());

    let clips = clip_infos(set);
    let behaviours = set.behaviours().len();
    let make = |segmentation: &Segmentation, graphs| {
        GraphSet::assemble(
            config.clone(),
            segmentation.clone(),
            set.skeleton().structure_hash(),
            clips.clone(),
            set.behaviours().to_vec(),
            graphs,
        )
    };
    let smg = match (want_smg, &whole_features, &whole_candidates) {
        (true, Some(f), Some(c)) => {
            Some(make(&whole, vec![assemble(f, c, None, &clips, behaviours, config.window)]))
        }
        _ => None,
    };
    let union_list = if union { whole_candidates.as_deref() } else { None };
    let graphs: Vec<PartGraph> = part_features
        .iter()
        .enumerate()
        .map(|(p, f)| assemble(f, &scan(first_part + p), union_list, &clips, behaviours, config.window))
        .collect();
    let graph_count = segmentation.len() + usize::from(want_smg);
    progress(BuildProgress { stage: BuildStage::Graphs, done: graph_count, total: graph_count });
    Ok((make(segmentation, graphs), smg))
}

fn clip_infos(set: &MotionSet) -> Vec<ClipInfo> {
    set.clips()
        .iter()
        .map(|c| ClipInfo {
            name: c.name.clone(),
            behaviour: c.behaviour.clone(),
            // A motion set lists every behaviour of its clips, so the lookup always succeeds.
            behaviour_index: set.behaviour_index(&c.behaviour).unwrap_or(0) as u32,
            frames: c.frames() as u32,
        })
        .collect()
}

/// Both directed transitions of a matched pair.
fn transitions_of(c: &Candidate, distance: f32, window: usize, source: CandidateSource) -> [Transition; 2] {
    let blend_frames = window as u16;
    [
        Transition {
            from_clip: c.a,
            from_frame: c.i,
            to_clip: c.b,
            to_frame: c.j + 1,
            distance,
            blend_frames,
            source,
        },
        Transition {
            from_clip: c.b,
            from_frame: c.j,
            to_clip: c.a,
            to_frame: c.i + 1,
            distance,
            blend_frames,
            source,
        },
    ]
}

/// One part's graph: its own candidates, plus the whole-body ones it does not have already
/// (recorded with this part's own distance at that pair), pruned to the largest SCC.
fn assemble(
    f: &PartFeatures,
    own: &[Candidate],
    whole: Option<&[Candidate]>,
    clips: &[ClipInfo],
    behaviours: usize,
    window: usize,
) -> PartGraph {
    // The whole-body candidates this part does not have already (`own` is sorted by key).
    let extra: Vec<&Candidate> = whole
        .unwrap_or_default()
        .iter()
        .filter(|c| own.binary_search_by_key(&c.key(), Candidate::key).is_err())
        .collect();
    // Sized once: dense data has millions of transitions, and growing by doubling would hold
    // the old and the new buffer at once.
    let mut transitions: Vec<Transition> = Vec::with_capacity(2 * (own.len() + extra.len()));
    for c in own {
        transitions.extend(transitions_of(c, c.distance, window, CandidateSource::Part));
    }
    let candidates_part = transitions.len();
    for c in extra {
        let d = f.window_distance(c.a as usize, c.i as usize, c.b as usize, c.j as usize, window) as f32;
        transitions.extend(transitions_of(c, d, window, CandidateSource::WholeBody));
    }
    let candidates_whole_body = transitions.len() - candidates_part;

    let clip_frames: Vec<u32> = clips.iter().map(|c| c.frames).collect();
    let mut offsets = Vec::with_capacity(clip_frames.len() + 1);
    offsets.push(0u32);
    for &n in &clip_frames {
        offsets.push(offsets[offsets.len() - 1] + n);
    }
    let nodes = offsets[offsets.len() - 1] as usize;
    let node = |c: u32, frame: u32| offsets[c as usize] + frame;
    let edges = || {
        let successors = clip_frames.iter().enumerate().flat_map(move |(c, &n)| {
            (0..n.saturating_sub(1)).map(move |frame| (node(c as u32, frame), node(c as u32, frame + 1)))
        });
        successors
            .chain(transitions.iter().map(|t| (node(t.from_clip, t.from_frame), node(t.to_clip, t.to_frame))))
    };
    let in_component = largest_component(&Csr::from_edge_fn(nodes, edges));
    let stats = part_stats(
        &f.part,
        clips,
        behaviours,
        &in_component,
        &transitions,
        candidates_part,
        candidates_whole_body,
    );
    PartGraph::new(f.part.clone(), &clip_frames, in_component, transitions, stats)
}
