//! Body-part motion graphs: one graph per part of a [`Segmentation`], nodes `(clip, frame)`,
//! successor edges `f → f + 1` (implicit) and transition edges `(a, i) → (b, j + 1)`, pruned to
//! the largest strongly connected component.
//!
//! A transition is a jump followed by a blend: the cursor jumps from frame `i` of clip `a` to
//! frame `j + 1` of clip `b`, and the next [`Transition::blend_frames`] frames are blended from
//! the continuing source `a[i + 1..]` into `b[j + 1..]` while the part already counts as playing
//! `b`. Both edges cost one frame.
//!
//! Graphs are made offline by a [`GraphBuilder`] (method, [`BuildConfig`], threshold or the
//! lowest connecting one, SMG alongside) and are immutable afterwards: a [`GraphSet`] is the
//! runtime form the searches and characters share, saved and loaded by [`mod@file`].

use serde::{Deserialize, Serialize};

use crate::motion::MotionSet;
use crate::parts::{PartMask, Segmentation};

#[cfg(feature = "build")]
mod auto;
#[cfg(feature = "build")]
mod build;
#[cfg(feature = "build")]
mod builder;
#[cfg(feature = "build")]
pub(crate) mod candidates;
#[cfg(test)]
mod census;
#[cfg(feature = "build")]
pub mod compact;
pub mod file;
#[cfg(test)]
pub(crate) mod fixtures;
#[cfg(test)]
mod internal_tests;
#[cfg(feature = "build")]
pub mod prune;
#[cfg(feature = "build")]
pub(crate) mod scc;
#[cfg(feature = "build")]
pub mod shard;
pub mod stats;

#[cfg(feature = "build")]
pub use auto::{ThresholdRange, distance_bound};
#[cfg(feature = "build")]
pub use build::{Backend, BuildError, BuildProgress, BuildStage, ShardScanError};
#[cfg(feature = "build")]
pub use builder::GraphBuilder;
pub use file::GraphFileError;

/// What "every behaviour is connected" means for a threshold search
/// (`GraphBuilder::lowest_connecting`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Connectivity {
    /// Every behaviour is *covered* ([`GraphSet::covered_behaviours`]): every part graph it
    /// plays in keeps at least [`BuildConfig::coverage_floor`] of its frames (the default).
    #[default]
    Covered,
    /// The paper's: every behaviour has at least one frame in the component of every part
    /// graph it plays in ([`GraphSet::connected_behaviours`]). A sliver satisfies it (a run
    /// kept by 0.4 % of its frames plays a few frames and loops).
    AnyFrame,
}

impl Connectivity {
    /// The name used in tables and on the command line: `covered`, `any_frame`.
    #[must_use]
    pub fn key(self) -> &'static str {
        match self {
            Connectivity::Covered => "covered",
            Connectivity::AnyFrame => "any_frame",
        }
    }
}

/// Where a transition candidate came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateSource {
    /// A local minimum of this part's own window distance.
    Part,
    /// A local minimum of the whole-body distance (the SMG graph), given to every part so that
    /// BPMG can always do at least what SMG does.
    WholeBody,
}

/// A transition edge `(from_clip, from_frame) → (to_clip, to_frame)`, where `to_frame = j + 1`
/// for the matched frame pair `(i, j)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Source clip index (into [`GraphSet::clips`]).
    pub from_clip: u32,
    /// Source frame `i`: the last frame played in the source before the jump.
    pub from_frame: u32,
    /// Target clip index.
    pub to_clip: u32,
    /// Entry frame `j + 1` in the target clip.
    pub to_frame: u32,
    /// The window distance `D_p(a, i; b, j)` in fractions of rest height.
    pub distance: f32,
    /// Frames over which the source is blended into the target after the jump (the window W).
    pub blend_frames: u16,
    /// Whether the candidate came from this part or from the whole body.
    pub source: CandidateSource,
}

/// What the build kept and cut for one part.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PartStats {
    /// Part name.
    pub part: String,
    /// Frames over all clips (nodes before pruning).
    pub frames_total: usize,
    /// Nodes in the largest strongly connected component.
    pub frames_kept: usize,
    /// Candidates found from this part's own distance.
    pub candidates_part: usize,
    /// Candidates taken from the whole-body distance (0 when the union is off).
    pub candidates_whole_body: usize,
    /// Own transitions dropped by compaction's per-target rule (at most
    /// [`BuildConfig::max_per_target`] per node and target clip, no near copies; see
    /// [`compact`]).
    #[serde(default)]
    pub pruned_per_target: usize,
    /// Own transitions dropped by compaction's per-node limit ([`BuildConfig::max_per_node`]).
    #[serde(default)]
    pub pruned_per_node: usize,
    /// Transition edges kept after compaction and pruning to the component (both ends in it).
    pub transitions_kept: usize,
    /// Kept transition edges by behaviour pair: `[from][to]`, indices into
    /// [`GraphSet::behaviours`].
    pub transitions_by_behaviour: Vec<Vec<usize>>,
    /// Fraction of each behaviour's frames inside the component (parallel to
    /// [`GraphSet::behaviours`]); a behaviour is in the component when its fraction is > 0.
    pub behaviour_fraction_kept: Vec<f32>,
}

/// A behaviour a part graph keeps too little of ([`GraphSet::coverage_gaps`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CoverageGap {
    /// The behaviour.
    pub behaviour: String,
    /// The part where its share is lowest.
    pub part: String,
    /// The share of its frames that part keeps (0 to 1).
    pub share: f32,
    /// The floor it falls under ([`BuildConfig::coverage_floor`]).
    pub floor: f32,
}

impl std::fmt::Display for CoverageGap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "behaviour `{}` is not covered: the {} graph keeps {:.1} % of its frames (floor {:.0} %)",
            self.behaviour,
            self.part,
            100.0 * self.share,
            100.0 * self.floor
        )
    }
}

/// The parts each behaviour of `set` plays in under `segmentation`, from the manifest's
/// `parts` ([`crate::motion::BehaviourSpec`]): every part for a behaviour without a limit, and
/// for one whose part names this segmentation does not have (the whole body of SMG, which
/// plays every behaviour on its one part; a character made from bad names reports them).
#[must_use]
pub fn plays_in(set: &MotionSet, segmentation: &Segmentation) -> Vec<PartMask> {
    let all = PartMask::all(segmentation.len());
    set.behaviours()
        .iter()
        .map(|b| {
            set.behaviour_spec(b)
                .and_then(|spec| spec.parts.as_ref())
                .and_then(|names| segmentation.parts_named(names).ok())
                .map_or(all, |m| m.and(all))
        })
        .collect()
}

/// Metadata of a clip the graph set was built from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClipInfo {
    /// Clip name.
    pub name: String,
    /// Behaviour label.
    pub behaviour: String,
    /// Index of the behaviour in [`GraphSet::behaviours`].
    pub behaviour_index: u32,
    /// Frames (at the build frame rate).
    pub frames: u32,
}

/// One part's graph.
///
/// Node `(clip, frame)` has index `clip_offsets[clip] + frame`. Transitions are stored sorted by
/// source node, with `out_start[node]..out_start[node + 1]` indexing a node's outgoing ones
/// (compressed sparse rows). Only edges with both ends in the component are stored. Every
/// transition of a graph blends over the same [`blend_frames`](Self::blend_frames), and its
/// distance is a multiple of [`distance_step`](Self::distance_step) below 65536 steps: the graph
/// file stores it in 16 bits, and the graph in memory holds the same value, so a saved and
/// loaded graph plans exactly as the built one.
#[derive(Clone, Debug, PartialEq)]
pub struct PartGraph {
    /// Part name.
    pub part: String,
    clip_offsets: Vec<u32>,
    in_component: Vec<bool>,
    transitions: Vec<Transition>,
    out_start: Vec<u32>,
    blend_frames: u16,
    distance_step: f32,
    /// Build statistics.
    pub stats: PartStats,
}

/// Quantisation of a graph's distances: the finest power-of-two step at which the largest one
/// fits 16 bits (at least 2^-24 rest heights).
fn distance_step(transitions: &[Transition]) -> f32 {
    let largest = transitions.iter().map(|t| clean_distance(t.distance)).fold(0.0f32, f32::max);
    let mut step = 2.0f32.powi(-24);
    while largest / step > f32::from(u16::MAX) && step < f32::MAX / 2.0 {
        step *= 2.0;
    }
    step
}

/// A distance as the graph keeps it before quantisation: NaN and negative values as 0,
/// infinity as the largest finite value.
#[inline]
fn clean_distance(d: f32) -> f32 {
    if d.is_nan() || d < 0.0 { 0.0 } else { d.min(f32::MAX) }
}

/// `distance` in steps of `step` (rounded, at most 65535).
#[inline]
pub(crate) fn quantise(distance: f32, step: f32) -> u16 {
    (clean_distance(distance) / step).round().min(f32::from(u16::MAX)) as u16
}

impl PartGraph {
    /// Assembles a graph from its parts. `clip_frames[c]` is the frame count of clip `c`;
    /// `in_component[node]` marks the kept nodes; `transitions` may be in any order and may hold
    /// edges outside the component, which are dropped. Distances are rounded to the graph's
    /// [`distance_step`](Self::distance_step) (NaN and negative ones to 0).
    ///
    /// # Panics
    /// If `in_component` does not have one entry per frame of every clip, an edge points
    /// outside the clips, or the transitions do not all have the same `blend_frames`.
    #[must_use]
    pub fn new(
        part: String,
        clip_frames: &[u32],
        in_component: Vec<bool>,
        mut transitions: Vec<Transition>,
        stats: PartStats,
    ) -> Self {
        let mut clip_offsets = Vec::with_capacity(clip_frames.len() + 1);
        let mut total = 0u32;
        clip_offsets.push(0);
        for &f in clip_frames {
            total += f;
            clip_offsets.push(total);
        }
        assert_eq!(in_component.len(), total as usize, "one component flag per node");
        let node = |c: u32, f: u32| (clip_offsets[c as usize] + f) as usize;
        transitions.retain(|t| {
            in_component[node(t.from_clip, t.from_frame)] && in_component[node(t.to_clip, t.to_frame)]
        });
        transitions.shrink_to_fit();
        let blend_frames = transitions.first().map_or(0, |t| t.blend_frames);
        assert!(transitions.iter().all(|t| t.blend_frames == blend_frames), "one blend length per graph");
        let distance_step = distance_step(&transitions);
        for t in &mut transitions {
            t.distance = f32::from(quantise(t.distance, distance_step)) * distance_step;
        }
        // Unstable: no extra buffer for large graphs (a stable sort would need one as large as
        // the edges); the order is still deterministic.
        transitions.sort_unstable_by_key(|t| (node(t.from_clip, t.from_frame), node(t.to_clip, t.to_frame)));
        let mut out_start = vec![0u32; total as usize + 1];
        for t in &transitions {
            out_start[node(t.from_clip, t.from_frame) + 1] += 1;
        }
        for n in 0..total as usize {
            out_start[n + 1] += out_start[n];
        }
        Self { part, clip_offsets, in_component, transitions, out_start, blend_frames, distance_step, stats }
    }

    /// Frames every transition of this graph blends over (0 for a graph without transitions).
    #[inline]
    #[must_use]
    pub fn blend_frames(&self) -> u16 {
        self.blend_frames
    }

    /// The step of the graph's distances (a power of two, in fractions of rest height): every
    /// transition's distance is a multiple of it, below 65536 steps.
    #[inline]
    #[must_use]
    pub fn distance_step(&self) -> f32 {
        self.distance_step
    }

    /// Number of clips.
    #[inline]
    #[must_use]
    pub fn clip_count(&self) -> usize {
        self.clip_offsets.len() - 1
    }

    /// Total nodes (frames over all clips, kept or not).
    #[inline]
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.in_component.len()
    }

    /// Frames of clip `clip`.
    ///
    /// # Panics
    /// If `clip` is not below [`clip_count`](Self::clip_count).
    #[inline]
    #[must_use]
    pub fn clip_frames(&self, clip: usize) -> u32 {
        self.clip_offsets[clip + 1] - self.clip_offsets[clip]
    }

    /// Node index of `(clip, frame)` (not checked against the clip's frames: see
    /// [`contains`](Self::contains)).
    ///
    /// # Panics
    /// If `clip` is not below [`clip_count`](Self::clip_count).
    #[inline]
    #[must_use]
    pub fn node(&self, clip: usize, frame: u32) -> usize {
        (self.clip_offsets[clip] + frame) as usize
    }

    /// `(clip, frame)` of a node index.
    ///
    /// # Panics
    /// If `node` is not below [`node_count`](Self::node_count).
    #[must_use]
    pub fn node_clip_frame(&self, node: usize) -> (usize, u32) {
        let clip = self.clip_offsets.partition_point(|&o| o as usize <= node) - 1;
        (clip, node as u32 - self.clip_offsets[clip])
    }

    /// Whether `(clip, frame)` is in the largest strongly connected component. Out-of-range
    /// frames are not.
    #[inline]
    #[must_use]
    pub fn contains(&self, clip: usize, frame: u32) -> bool {
        clip < self.clip_count()
            && frame < self.clip_frames(clip)
            && self.in_component[self.node(clip, frame)]
    }

    /// Whether the successor edge `(clip, frame) → (clip, frame + 1)` is in the graph.
    #[inline]
    #[must_use]
    pub fn has_successor(&self, clip: usize, frame: u32) -> bool {
        self.contains(clip, frame) && self.contains(clip, frame + 1)
    }

    /// Transition edges leaving `(clip, frame)`.
    #[inline]
    #[must_use]
    pub fn transitions_from(&self, clip: usize, frame: u32) -> &[Transition] {
        if clip >= self.clip_count() || frame >= self.clip_frames(clip) {
            return &[];
        }
        let n = self.node(clip, frame);
        &self.transitions[self.out_start[n] as usize..self.out_start[n + 1] as usize]
    }

    /// Every kept transition edge, sorted by source node.
    #[inline]
    #[must_use]
    pub fn transitions(&self) -> &[Transition] {
        &self.transitions
    }

    /// Component flags per node.
    #[inline]
    #[must_use]
    pub fn in_component(&self) -> &[bool] {
        &self.in_component
    }

    /// Checks the internal invariants against the clips (after deserialising untrusted bytes):
    /// offsets match the clip lengths, one flag per node, rows cover the transitions in order,
    /// and every transition lies inside the clips. Returns what is wrong.
    pub(crate) fn check_shape(&self, clips: &[ClipInfo]) -> Result<(), String> {
        if self.clip_offsets.len() != clips.len() + 1 || self.clip_offsets.first() != Some(&0) {
            return Err("clip offsets do not match the clips".into());
        }
        for (c, info) in clips.iter().enumerate() {
            if self.clip_offsets[c].checked_add(info.frames) != Some(self.clip_offsets[c + 1]) {
                return Err(format!("clip {c} has a length other than its offsets say"));
            }
        }
        let nodes = self.clip_offsets[clips.len()] as usize;
        if self.in_component.len() != nodes || self.out_start.len() != nodes + 1 {
            return Err("component flags or rows do not have one entry per node".into());
        }
        if self.out_start[0] != 0
            || self.out_start.windows(2).any(|w| w[0] > w[1])
            || self.out_start[nodes] as usize != self.transitions.len()
        {
            return Err("transition rows are not monotone or do not cover the transitions".into());
        }
        for n in 0..nodes {
            for t in &self.transitions[self.out_start[n] as usize..self.out_start[n + 1] as usize] {
                let inside = |c: u32, f: u32| (c as usize) < clips.len() && f < clips[c as usize].frames;
                if !inside(t.from_clip, t.from_frame) || !inside(t.to_clip, t.to_frame) {
                    return Err("a transition points outside the clips".into());
                }
                if self.node(t.from_clip as usize, t.from_frame) != n {
                    return Err("a transition is stored in another node's row".into());
                }
            }
        }
        Ok(())
    }
}

/// Build parameters. See `DESIGN.md` for their meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BuildConfig {
    /// Candidate threshold on the window distance, in fractions of rest height (> 0).
    pub threshold: f32,
    /// Blend window W in frames (≥ 1): the window distance sums W frames, and each transition
    /// blends over W frames.
    pub window: usize,
    /// Frame rate the clips are resampled to before building (the paper uses 60).
    pub fps: f32,
    /// Weight of the root-velocity pseudo-joint in the lower-body and whole-body features, as
    /// seconds of travel (default 0.1 s).
    pub velocity_weight_s: f32,
    /// Weight of the yaw-rate pseudo-joint, as seconds (default 0.1 s; multiplied by half the
    /// rest height).
    pub yaw_rate_weight_s: f32,
    /// Give every part graph the whole-body candidates too (default true; false is the paper's
    /// pure per-part graphs).
    pub include_whole_body: bool,
    /// Radius `r` of the local-minimum test on the window distance: a candidate is the smallest
    /// cell of its `(2r + 1) × (2r + 1)` neighbourhood of `(i, j)`. `None` (the default) means
    /// `W / 2` (at least 1) (the candidate search of the build).
    #[serde(default)]
    pub minimum_radius: Option<usize>,
    /// Compaction: own transitions kept per source node and target clip, the closest first and
    /// no two landing within W frames of each other (0: no limit). See [`compact`].
    #[serde(default = "default_max_per_target")]
    pub max_per_target: usize,
    /// Compaction: own transitions kept per source node after the per-target rule, the closest
    /// first (0: no limit). Whole-body transitions a part graph takes count against neither
    /// limit. Both at 0 turn compaction off ([`BuildConfig::uncompacted`]).
    #[serde(default = "default_max_per_node")]
    pub max_per_node: usize,
    /// Coverage floor: the share of a behaviour's frames (0 to 1) a part graph must keep for
    /// the behaviour to count as *covered* in it ([`GraphSet::covered_behaviours`]); the
    /// default threshold search ([`GraphBuilder::lowest_connecting`]) looks for the lowest
    /// threshold at which every behaviour is covered in every part it plays in. It does not
    /// change the graphs. Default [`DEFAULT_COVERAGE_FLOOR`].
    #[serde(default = "default_coverage_floor")]
    pub coverage_floor: f32,
}

/// [`BuildConfig::max_per_target`] by default.
pub const DEFAULT_MAX_PER_TARGET: usize = 4;
/// [`BuildConfig::max_per_node`] by default.
pub const DEFAULT_MAX_PER_NODE: usize = 10;

/// [`BuildConfig::coverage_floor`] by default: half of a behaviour's frames.
pub const DEFAULT_COVERAGE_FLOOR: f32 = 0.5;

fn default_coverage_floor() -> f32 {
    DEFAULT_COVERAGE_FLOOR
}

fn default_max_per_target() -> usize {
    DEFAULT_MAX_PER_TARGET
}

fn default_max_per_node() -> usize {
    DEFAULT_MAX_PER_NODE
}

impl Default for BuildConfig {
    fn default() -> Self {
        Self {
            threshold: 0.1,
            window: 10,
            fps: 60.0,
            velocity_weight_s: 0.1,
            yaw_rate_weight_s: 0.1,
            include_whole_body: true,
            minimum_radius: None,
            max_per_target: DEFAULT_MAX_PER_TARGET,
            max_per_node: DEFAULT_MAX_PER_NODE,
            coverage_floor: DEFAULT_COVERAGE_FLOOR,
        }
    }
}

impl BuildConfig {
    /// The weights of the features' velocity and yaw-rate pseudo-joints.
    #[cfg(feature = "build")]
    pub(crate) fn feature_weights(&self) -> crate::features::Weights {
        crate::features::Weights { velocity_s: self.velocity_weight_s, yaw_rate_s: self.yaw_rate_weight_s }
    }

    /// The same configuration with compaction off: every transition candidate is kept (both
    /// limits 0), as before compaction existed; for measuring what it costs.
    #[must_use]
    pub fn uncompacted(self) -> Self {
        Self { max_per_target: 0, max_per_node: 0, ..self }
    }
}

/// Identity of a [`GraphSet`]: stamped when a set is built, assembled or loaded, kept by its
/// clones (a set cannot change after it is made, so a clone is the same set). Planners use it
/// to know that their tables belong to the set they are given.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct GraphId(u64);

impl GraphId {
    /// A new identity, different from every other of this process.
    fn fresh() -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        Self(NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed))
    }
}

impl Default for GraphId {
    fn default() -> Self {
        Self::fresh()
    }
}

/// A graph set whose parts do not fit together (see [`GraphSet::new`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("inconsistent graph set: {what}")]
#[non_exhaustive]
pub struct ShapeError {
    /// What does not fit.
    pub what: String,
}

/// The graphs of every part of one segmentation, built from one motion set: the runtime form.
///
/// Opaque, as ozz-animation's runtime animation is: it is made by the builder
/// ([`GraphBuilder`]), by the file loader ([`GraphSet::load`]), or from hand-made
/// parts through [`GraphSet::new`], which checks that they fit together. It cannot change
/// afterwards, so the searches and the runtime rely on its shape without re-checking it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GraphSet {
    config: BuildConfig,
    segmentation: Segmentation,
    skeleton_hash: u64,
    clips: Vec<ClipInfo>,
    behaviours: Vec<String>,
    /// Per behaviour, the parts it plays in (all but where the manifest limits it).
    plays_in: Vec<PartMask>,
    parts: Vec<PartGraph>,
    #[serde(skip)]
    id: GraphId,
}

/// Equal content; the identity is not compared (a loaded set equals the one saved).
impl PartialEq for GraphSet {
    fn eq(&self, other: &Self) -> bool {
        self.config == other.config
            && self.segmentation == other.segmentation
            && self.skeleton_hash == other.skeleton_hash
            && self.clips == other.clips
            && self.behaviours == other.behaviours
            && self.plays_in == other.plays_in
            && self.parts == other.parts
    }
}

impl GraphSet {
    /// Assembles a graph set from its parts (for hand-made graphs; the builder and the loader
    /// make the others): `parts` holds one graph per part of `segmentation`, each over exactly
    /// `clips`, and every clip's behaviour index points into `behaviours`. Every behaviour
    /// plays in every part ([`plays_in`](Self::plays_in)).
    pub fn new(
        config: BuildConfig,
        segmentation: Segmentation,
        skeleton_hash: u64,
        clips: Vec<ClipInfo>,
        behaviours: Vec<String>,
        parts: Vec<PartGraph>,
    ) -> Result<Self, ShapeError> {
        let plays_in = vec![PartMask::all(parts.len()); behaviours.len()];
        let set = Self::assemble(config, segmentation, skeleton_hash, clips, behaviours, plays_in, parts);
        set.check_shape().map_err(|what| ShapeError { what })?;
        Ok(set)
    }

    /// A set from parts the builder made (consistent by construction).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble(
        config: BuildConfig,
        segmentation: Segmentation,
        skeleton_hash: u64,
        clips: Vec<ClipInfo>,
        behaviours: Vec<String>,
        plays_in: Vec<PartMask>,
        parts: Vec<PartGraph>,
    ) -> Self {
        Self { config, segmentation, skeleton_hash, clips, behaviours, plays_in, parts, id: GraphId::fresh() }
    }

    /// Checks the invariants the accessors of [`PartGraph`] and the searches rely on.
    pub(crate) fn check_shape(&self) -> Result<(), String> {
        if self.parts.len() != self.segmentation.len() {
            return Err(format!("{} graphs for {} parts", self.parts.len(), self.segmentation.len()));
        }
        for g in &self.parts {
            // The graph's own checks first: `clip_count` subtracts one from the length of the
            // clip offsets, which a crafted file may leave empty (found by fuzzing).
            if let Err(what) = g.check_shape(&self.clips) {
                return Err(format!("part `{}`: {what}", g.part));
            }
        }
        if self.clips.iter().any(|c| c.behaviour_index as usize >= self.behaviours.len()) {
            return Err("a clip's behaviour index is out of range".into());
        }
        if self.plays_in.len() != self.behaviours.len() {
            return Err(format!(
                "{} part sets for {} behaviours",
                self.plays_in.len(),
                self.behaviours.len()
            ));
        }
        let all = PartMask::all(self.parts.len());
        if self.plays_in.iter().any(|&m| m.is_empty() || !all.covers(m)) {
            return Err("a behaviour plays in no part or in a part the set does not have".into());
        }
        Ok(())
    }

    /// The parameters it was built with.
    #[must_use]
    pub fn config(&self) -> &BuildConfig {
        &self.config
    }

    /// The segmentation (one part per graph, in the same order).
    #[must_use]
    pub fn segmentation(&self) -> &Segmentation {
        &self.segmentation
    }

    /// [`crate::Skeleton::structure_hash`] of the skeleton it was built for.
    #[must_use]
    pub fn skeleton_hash(&self) -> u64 {
        self.skeleton_hash
    }

    /// The clips (at [`BuildConfig::fps`]), in motion-set order.
    #[must_use]
    pub fn clips(&self) -> &[ClipInfo] {
        &self.clips
    }

    /// Behaviour labels in display order.
    #[must_use]
    pub fn behaviours(&self) -> &[String] {
        &self.behaviours
    }

    /// One graph per part, in segmentation order.
    #[must_use]
    pub fn parts(&self) -> &[PartGraph] {
        &self.parts
    }

    /// The graph of part `p`.
    ///
    /// # Panics
    /// If `p` is not below [`parts`](Self::parts)`().len()`.
    #[must_use]
    pub fn part(&self, p: usize) -> &PartGraph {
        &self.parts[p]
    }

    /// This set's identity (kept by clones; a loaded or newly built set gets a new one).
    #[must_use]
    pub fn id(&self) -> GraphId {
        self.id
    }

    /// The parts behaviour `b` plays in: every part, unless the manifest limits the behaviour
    /// to some ([`crate::motion::BehaviourSpec::parts`]); such a behaviour is left out of the
    /// other parts' connectivity and coverage (the lower body need not reach the legs of a
    /// standing wave). The empty set for a `b` out of range.
    #[must_use]
    pub fn plays_in(&self, b: usize) -> PartMask {
        self.plays_in.get(b).copied().unwrap_or(PartMask::EMPTY)
    }

    /// The share (0 to 1) of behaviour `b`'s frames that part graph `p` keeps in its component
    /// (0 for indices out of range), counted on the graph itself, so a hand-made set without
    /// statistics has it too; on a built set it equals [`PartStats::behaviour_fraction_kept`].
    #[must_use]
    pub fn part_coverage(&self, p: usize, b: usize) -> f32 {
        let Some(g) = self.parts.get(p) else { return 0.0 };
        let (mut kept, mut all) = (0usize, 0usize);
        for (c, info) in self.clips.iter().enumerate().filter(|(_, info)| info.behaviour_index as usize == b)
        {
            let start = g.node(c, 0);
            all += info.frames as usize;
            kept += g.in_component()[start..start + info.frames as usize].iter().filter(|&&k| k).count();
        }
        if all == 0 { 0.0 } else { kept as f32 / all as f32 }
    }

    /// The coverage of behaviour `b`: the lowest [`part_coverage`](Self::part_coverage) over
    /// the parts it [`plays_in`](Self::plays_in), with that part (`None` when it plays in
    /// none).
    #[must_use]
    pub fn coverage(&self, b: usize) -> Option<(f32, usize)> {
        self.plays_in(b)
            .iter()
            .filter(|&p| p < self.parts.len())
            .map(|p| (self.part_coverage(p, b), p))
            .min_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)))
    }

    /// Behaviours with at least one frame in the component of every part graph they
    /// [`plays_in`](Self::plays_in): the paper's connectivity (`DESIGN.md`), which a sliver of
    /// a behaviour satisfies; see [`covered_behaviours`](Self::covered_behaviours). Indices
    /// into [`behaviours`](Self::behaviours).
    #[must_use]
    pub fn connected_behaviours(&self) -> Vec<usize> {
        (0..self.behaviours.len())
            .filter(|&b| {
                self.plays_in(b)
                    .iter()
                    .filter(|&p| p < self.parts.len())
                    .all(|p| self.part_coverage(p, b) > 0.0)
            })
            .collect()
    }

    /// Behaviours *covered*: every part graph they [`plays_in`](Self::plays_in) keeps at least
    /// [`BuildConfig::coverage_floor`] of their frames, so the behaviour plays as its clips do
    /// rather than as a few frames that loop. Indices into [`behaviours`](Self::behaviours).
    /// A covered behaviour is connected (a floor of 0 is the paper's connectivity).
    #[must_use]
    pub fn covered_behaviours(&self) -> Vec<usize> {
        let connected = self.connected_behaviours();
        connected
            .into_iter()
            .filter(|&b| self.coverage(b).is_none_or(|(share, _)| share >= self.config.coverage_floor))
            .collect()
    }

    /// Every behaviour whose graphs meet `connectivity`.
    #[must_use]
    pub fn meets(&self, connectivity: Connectivity) -> bool {
        let wanted = self.behaviours.len();
        match connectivity {
            Connectivity::AnyFrame => self.connected_behaviours().len() >= wanted,
            Connectivity::Covered => self.covered_behaviours().len() >= wanted,
        }
    }

    /// The behaviours not covered, each with the part where its share is lowest and that
    /// share: what a build warns about (`bpmg build` prints one line each).
    #[must_use]
    pub fn coverage_gaps(&self) -> Vec<CoverageGap> {
        let covered = self.covered_behaviours();
        (0..self.behaviours.len())
            .filter(|b| !covered.contains(b))
            .filter_map(|b| {
                let (share, p) = self.coverage(b)?;
                Some(CoverageGap {
                    behaviour: self.behaviours[b].clone(),
                    part: self.parts[p].part.clone(),
                    share,
                    floor: self.config.coverage_floor,
                })
            })
            .collect()
    }

    /// Index of `behaviour`.
    #[must_use]
    pub fn behaviour_index(&self, behaviour: &str) -> Option<usize> {
        self.behaviours.iter().position(|b| b == behaviour)
    }
}
