//! The build pipeline behind [`GraphBuilder`](super::GraphBuilder): features → candidates → transition edges (with the whole-body union) →
//! compaction ([`super::compact`]) → pruning to the largest strongly connected component of
//! what compaction kept, for every part of a segmentation.
//!
//! The clips of the motion set must already be at [`BuildConfig::fps`] (call
//! [`MotionSet::resampled`] first): the graph's frames are the set's frames, so a runtime that
//! plays the same set sees the same frame numbers. A set at another rate is an error, not a
//! silent resample.

use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::candidates::{self, Candidate, CandidateParams, Pruning, RowScanner};
use super::compact::{Compacted, Compaction, Dropped, Edge, compact_edges, compact_reference};
use super::scc::{Csr, largest_component_counting};
use super::shard::{PartialScan, Shard, SharePart};
use super::stats::part_stats;
use super::{BuildConfig, CandidateSource, ClipInfo, GraphSet, PartGraph, Transition};
use crate::features::{self, PartFeatures};
use crate::motion::MotionSet;
use crate::parts::{Anchor, PartMask, Segmentation};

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
    /// The coverage floor is not a share between 0 and 1.
    #[error("coverage floor {0} is not a share between 0 and 1 (e.g. 0.5 for half of a behaviour's frames)")]
    CoverageFloor(f32),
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
    /// No threshold up to `max` connects every behaviour (a
    /// [`GraphBuilder::lowest_connecting`](super::GraphBuilder::lowest_connecting) search).
    #[error("no threshold up to {max} connects every behaviour")]
    NotConnected {
        /// The top of the range searched.
        max: f32,
    },
    /// The partial scans of a sharded build do not make up one build.
    #[error("cannot merge the shards: {0}")]
    Shards(String),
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
    /// in `1..=65535`, weights finite and ≥ 0, radius (if given) ≥ 1, coverage floor in `0..=1`.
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
        if !(0.0..=1.0).contains(&self.coverage_floor) {
            return Err(BuildError::CoverageFloor(self.coverage_floor));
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

/// Which window-distance implementation a build uses. All three give the same graphs, byte for
/// byte.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// Tiled GEMM with diagonal running sums, parallel over tiles and parts, skipping the tiles
    /// a lower bound proves hold no candidate ([`super::prune`]; the default).
    #[default]
    Tiled,
    /// The tiled fast path over the full grid, every tile scanned (`--no-prune`): what pruning
    /// is compared against.
    FullGrid,
    /// Plain O(N² · W) loops over whole grids: for tests and benches.
    Reference,
}

/// What the probes of a threshold search learn of each part's tiles
/// ([`candidates::TileFloors`]), by part name (every probe computes the same features).
#[derive(Debug, Default)]
pub(super) struct FloorMap {
    parts: std::sync::Mutex<std::collections::HashMap<String, std::sync::Arc<candidates::TileFloors>>>,
}

impl FloorMap {
    fn of(&self, part: &str) -> std::sync::Arc<candidates::TileFloors> {
        let mut parts = self.parts.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        parts.entry(part.to_owned()).or_default().clone()
    }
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
    /// Of `done`, the units skipped without work: in the distance stage, the tiles pruning
    /// proved hold no candidate.
    pub skipped: usize,
}

/// How the fast path batches its work; the results do not depend on it (tested with tiny
/// values, which exercise every batch boundary and early compaction).
#[derive(Clone, Copy, Debug)]
pub(super) struct Tuning {
    /// Tiles scanned between two compactions: enough work to keep every core busy between
    /// two batches (each batch ends in a barrier), few enough candidates to hold at once (the
    /// trunk of 100,000 frames of walking has about 70 per tile, so a batch holds about
    /// 1.2 million, 24 MB).
    batch_tiles: usize,
    /// Transitions a clip's waiting list may grow by beyond twice its last compacted size
    /// before it is compacted again.
    slack: usize,
}

impl Default for Tuning {
    fn default() -> Self {
        Self { batch_tiles: 16384, slack: 4096 }
    }
}

/// What [`run`] builds; [`GraphBuilder`](super::GraphBuilder) fills it in.
pub(super) struct Job<'a> {
    pub(super) set: &'a MotionSet,
    pub(super) segmentation: &'a Segmentation,
    pub(super) config: &'a BuildConfig,
    pub(super) backend: Backend,
    /// Give the part graphs the whole-body candidates.
    pub(super) union: bool,
    /// Also return the whole-body graph set (SMG).
    pub(super) want_smg: bool,
    pub(super) tuning: Tuning,
    pub(super) progress: &'a (dyn Fn(BuildProgress) + Sync),
    /// Shared by the probes of a threshold search.
    pub(super) floors: Option<&'a FloorMap>,
    /// Assemble from these shards' scans instead of scanning ([`merge`]).
    pub(super) shards: Option<&'a [PartialScan]>,
}

/// The pipeline: features, then the whole-body scan (when SMG or the union needs it), then
/// every part's scan with the whole-body transitions forced in, each graph pruned to its
/// component. Returns the part graphs and, when [`Job::want_smg`], the whole-body ones.
pub(super) fn run(job: &Job) -> Result<(GraphSet, Option<GraphSet>), BuildError> {
    let Job { set, segmentation, config, union, want_smg, progress, .. } = *job;
    config.validate_for(set, segmentation)?;
    let whole = Segmentation::whole_body(set.skeleton());
    let (part_features, whole_features) = compute_features(job, &whole);
    let clips = clip_infos(set);
    // Parts are scanned one after the other (each one's tiles in parallel), a first clip at a
    // time, and every clip's transitions are compacted as soon as they are complete, so a
    // build holds one part's compacted transitions (and a few clips' raw ones) besides the
    // whole-body ones.
    let scanner = Scanner::new(job, &clips, whole_features.iter().chain(&part_features).collect(), None);
    // The whole-body graph's compacted transitions (before its component is taken): SMG's
    // edges, and the ones every part graph takes when `union` is on.
    let whole_scan = whole_features.as_ref().map(|_| scanner.scan(0, &[]));
    let first_part = usize::from(whole_features.is_some());

    let behaviours = set.behaviours().len();
    let layout = &scanner.layout;
    let (part_plays_in, whole_plays_in) = (super::plays_in(set, segmentation), super::plays_in(set, &whole));
    let make = |segmentation: &Segmentation, plays_in: &[PartMask], graphs| {
        GraphSet::assemble(
            config.clone(),
            segmentation.clone(),
            set.skeleton().structure_hash(),
            clips.clone(),
            set.behaviours().to_vec(),
            plays_in.to_vec(),
            graphs,
        )
    };
    // Part `p`'s component is chosen by the frames of the behaviours that play in it.
    let plays = |plays_in: &[PartMask], p: usize| -> Vec<bool> {
        clips
            .iter()
            .map(|c| plays_in.get(c.behaviour_index as usize).is_some_and(|m| m.contains(p)))
            .collect()
    };
    let (smg, whole_transitions) = match (want_smg, &whole_features, whole_scan) {
        (true, Some(f), Some(a)) => {
            let kept = if union { a.transitions.clone() } else { Vec::new() };
            let graph = finish(&f.part, &clips, &plays(&whole_plays_in, 0), behaviours, layout, a);
            (Some(make(&whole, &whole_plays_in, vec![graph])), kept)
        }
        (_, _, Some(a)) => (None, a.transitions),
        _ => (None, Vec::new()),
    };
    let union_list: &[Transition] = if union { &whole_transitions } else { &[] };
    let graphs: Vec<PartGraph> = part_features
        .iter()
        .enumerate()
        .map(|(p, f)| {
            let forced = with_part_distance(f, union_list, config.window);
            let plays = plays(&part_plays_in, p);
            finish(&f.part, &clips, &plays, behaviours, layout, scanner.scan(first_part + p, &forced))
        })
        .collect();
    let graph_count = segmentation.len() + usize::from(want_smg);
    progress(BuildProgress { stage: BuildStage::Graphs, done: graph_count, total: graph_count, skipped: 0 });
    Ok((make(segmentation, &part_plays_in, graphs), smg))
}

/// Why [`GraphBuilder::scan_shard_into`](super::GraphBuilder::scan_shard_into) failed: the
/// scan, or writing its partial file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ShardScanError {
    /// The scan failed (as a build would).
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The partial file could not be written.
    #[error(transparent)]
    File(#[from] super::shard::PartialFileError),
}

/// What identifies a build for its shards: the parameters that decide the candidates and the
/// graphs, the method, the clips and every feature value.
fn fingerprint(job: &Job, clips: &[ClipInfo], order: &[&PartFeatures]) -> u64 {
    let mut h = crate::skeleton::Fnv::new();
    let c = job.config;
    // The configuration's own serialised form covers every parameter (threshold, window,
    // weights, compaction, coverage floor).
    if let Ok(bytes) = postcard::to_allocvec(c) {
        h.write(&bytes);
    }
    h.write(&[u8::from(job.union), u8::from(job.want_smg)]);
    h.write(&job.set.skeleton().structure_hash().to_le_bytes());
    for clip in clips {
        h.write(clip.name.as_bytes());
        h.write(clip.behaviour.as_bytes());
        h.write(&clip.frames.to_le_bytes());
    }
    for f in order {
        h.write(f.part.as_bytes());
        for v in f.values() {
            h.write(&v.to_bits().to_le_bytes());
        }
    }
    h.finish()
}

/// One shard's scan: the features as [`run`] computes them, then every feature set's share of
/// rows ([`Shard::share`] of its first clips' tiles), the whole-body set compacted (no forced
/// transitions join it), the parts raw when the union forces whole-body transitions into them.
/// `head(fingerprint, sets)` is called first, then `emit` with each set's share as soon as it
/// is scanned (so a shard that writes them out holds one set's transitions at a time).
pub(super) fn run_shard<E: From<BuildError>>(
    job: &Job,
    shard: Shard,
    head: &mut dyn FnMut(u64, usize) -> Result<(), E>,
    emit: &mut dyn FnMut(SharePart) -> Result<(), E>,
) -> Result<(), E> {
    job.config.validate_for(job.set, job.segmentation)?;
    let whole = Segmentation::whole_body(job.set.skeleton());
    let (part_features, whole_features) = compute_features(job, &whole);
    let clips = clip_infos(job.set);
    let order: Vec<&PartFeatures> = whole_features.iter().chain(&part_features).collect();
    head(fingerprint(job, &clips, &order), order.len())?;
    let params = CandidateParams {
        window: job.config.window,
        threshold: job.config.threshold,
        radius: job.config.effective_radius(),
    };
    // The share of each feature set, and its tiles (the progress reports' total).
    let shares: Vec<(std::ops::Range<usize>, usize)> = order
        .iter()
        .map(|f| {
            let rows = candidates::row_tile_counts(f, &params);
            let share = shard.share(&rows);
            let tiles = rows[share.clone()].iter().sum();
            (share, tiles)
        })
        .collect();
    let scanner = Scanner::new(job, &clips, order.clone(), Some(shares.iter().map(|s| s.1).sum()));
    for (k, (f, (share, _))) in order.iter().zip(shares).enumerate() {
        let compacted = (k == 0 && whole_features.is_some()) || !job.union;
        emit(scanner.scan_share(f, share, compacted))?;
    }
    Ok(())
}

/// Checks that `shards` are every shard of the build `job` describes, once each.
pub(super) fn check_shards(job: &Job, shards: &[PartialScan]) -> Result<(), BuildError> {
    let whole = Segmentation::whole_body(job.set.skeleton());
    let (part_features, whole_features) = compute_features(job, &whole);
    let clips = clip_infos(job.set);
    let order: Vec<&PartFeatures> = whole_features.iter().chain(&part_features).collect();
    let expected = fingerprint(job, &clips, &order);
    let count = shards.first().map_or(0, |s| s.shard.count);
    if count == 0 {
        return Err(BuildError::Shards("no partial scans to merge".into()));
    }
    let mut seen = vec![false; count];
    for s in shards {
        if s.fingerprint != expected {
            return Err(BuildError::Shards(format!(
                "shard {} was scanned from other data, parameters or method than this merge's",
                s.shard
            )));
        }
        if s.shard.count != count {
            return Err(BuildError::Shards(format!(
                "shard {} and shard {} split the grid differently",
                s.shard, shards[0].shard
            )));
        }
        if std::mem::replace(&mut seen[s.shard.index], true) {
            return Err(BuildError::Shards(format!("shard {} is given twice", s.shard)));
        }
        if let Some(f) = order.iter().find(|f| s.part(&f.part).is_none_or(|p| p.edges.len() != clips.len())) {
            return Err(BuildError::Shards(format!("shard {} holds no share of `{}`", s.shard, f.part)));
        }
    }
    let missing: Vec<String> =
        seen.iter().enumerate().filter(|(_, s)| !**s).map(|(k, _)| format!("{k}/{count}")).collect();
    if !missing.is_empty() {
        return Err(BuildError::Shards(format!("missing shard(s) {}", missing.join(", "))));
    }
    // Every transition's nodes must lie inside the layout, or a crafted file could make the
    // assembly index out of range.
    let layout = Layout::new(&clips);
    let nodes = layout.clip_of.len() as u64;
    for s in shards {
        for p in &s.parts {
            let outside = p.edges.iter().enumerate().any(|(c, list)| {
                let (lo, hi) = (layout.offsets[c], layout.offsets[c + 1]);
                list.iter().any(|e| {
                    !(lo..hi).contains(&e.from) || u64::from(e.to) >= nodes || !e.distance.is_finite()
                })
            });
            if outside {
                return Err(BuildError::Shards(format!(
                    "shard {} holds a transition outside the clips",
                    s.shard
                )));
            }
        }
    }
    Ok(())
}

/// The features of every part of the job's segmentation and, when SMG or the union needs
/// them, of the whole body (`whole`).
fn compute_features(job: &Job, whole: &Segmentation) -> (Vec<PartFeatures>, Option<PartFeatures>) {
    let need_whole = job.union || job.want_smg;
    let total = job.segmentation.len() + usize::from(need_whole);
    (job.progress)(BuildProgress { stage: BuildStage::Features, done: 0, total, skipped: 0 });
    let part_features = features::compute(job.set, job.segmentation, job.config.feature_weights());
    let whole_features =
        need_whole.then(|| features::compute(job.set, whole, job.config.feature_weights()).remove(0));
    (job.progress)(BuildProgress { stage: BuildStage::Features, done: total, total, skipped: 0 });
    (part_features, whole_features)
}

/// Scans the window distances of one feature set after another (`order`: the whole body
/// first when it is needed, then the parts) and compacts what it finds, counting tiles for
/// the progress reports.
struct Scanner<'a> {
    order: Vec<&'a PartFeatures>,
    params: CandidateParams,
    rule: Compaction,
    clips: &'a [ClipInfo],
    layout: Layout,
    backend: Backend,
    window: usize,
    tuning: Tuning,
    progress: &'a (dyn Fn(BuildProgress) + Sync),
    floors: Option<&'a FloorMap>,
    shards: Option<&'a [PartialScan]>,
    /// Units (tiles, or feature sets for the reference) scanned or skipped so far, of `total`.
    done: AtomicUsize,
    /// Tiles skipped by pruning so far.
    skipped: AtomicUsize,
    total: usize,
}

impl<'a> Scanner<'a> {
    /// A scanner for `order`; reports the start of the distance stage.
    /// A scanner for `order`, `tiles` of work in all (default: every tile of every set).
    fn new(job: &Job<'a>, clips: &'a [ClipInfo], order: Vec<&'a PartFeatures>, tiles: Option<usize>) -> Self {
        let config = job.config;
        let params = CandidateParams {
            window: config.window,
            threshold: config.threshold,
            radius: config.effective_radius(),
        };
        let total = match (tiles, job.backend) {
            (Some(t), _) => t,
            (None, Backend::Tiled | Backend::FullGrid) => {
                order.iter().map(|f| candidates::tile_count(&[f], &params)).sum()
            }
            (None, Backend::Reference) => order.len(),
        };
        (job.progress)(BuildProgress { stage: BuildStage::Distances, done: 0, total, skipped: 0 });
        Self {
            order,
            params,
            rule: Compaction::of(config),
            clips,
            layout: Layout::new(clips),
            backend: job.backend,
            window: config.window,
            tuning: job.tuning,
            progress: job.progress,
            floors: job.floors,
            shards: job.shards,
            done: AtomicUsize::new(0),
            skipped: AtomicUsize::new(0),
            total,
        }
    }

    /// Counts `units` done, `skipped` of them without work, and reports.
    fn units_done(&self, units: usize, skipped: usize) {
        let d = self.done.fetch_add(units, Ordering::Relaxed) + units;
        let s = self.skipped.fetch_add(skipped, Ordering::Relaxed) + skipped;
        (self.progress)(BuildProgress {
            stage: BuildStage::Distances,
            done: d.min(self.total),
            total: self.total,
            skipped: s.min(d),
        });
    }

    fn unit_done(&self) {
        self.units_done(1, 0);
    }

    /// The compacted transitions of feature set `k` of the order, with `forced` (whole-body
    /// transitions at this part's distance) added.
    fn scan(&self, k: usize, forced: &[Transition]) -> Assembled {
        if let Some(shards) = self.shards {
            return self.assemble_shards(self.order[k], shards, forced);
        }
        match self.backend {
            Backend::Tiled => self.scan_tiled(self.order[k], forced, true),
            Backend::FullGrid => self.scan_tiled(self.order[k], forced, false),
            Backend::Reference => self.scan_reference(self.order[k], forced),
        }
    }

    /// The fast path: the rows of first clips in batches of about `tuning.batch_tiles` tiles,
    /// streamed into compaction.
    fn scan_tiled(&self, f: &PartFeatures, forced: &[Transition], prune: bool) -> Assembled {
        // The full grid scans every tile, so it neither uses nor keeps floors.
        let floors = self.floors.filter(|_| prune).map(|m| m.of(&f.part));
        let pruning = Pruning { bounds: prune, floors: floors.as_deref() };
        let scanner = RowScanner::new(f, &self.params, pruning);
        let skipped: usize = (0..f.clip_count()).map(|a| scanner.skipped_tiles(a)).sum();
        self.units_done(skipped, skipped);
        let mut forced: Vec<Edge> = forced.iter().map(|t| self.layout.edge(t)).collect();
        forced.sort_unstable_by_key(|e| (e.from, e.to));
        let mut batches = Vec::new();
        let mut start = 0;
        let mut tiles = 0;
        for a in 0..f.clip_count() {
            tiles += scanner.row_tiles(a);
            if tiles >= self.tuning.batch_tiles || a + 1 == f.clip_count() {
                batches.push(start..a + 1);
                (start, tiles) = (a + 1, 0);
            }
        }
        let unit_done = || self.unit_done();
        let rows = |clips| scanner.rows(clips, &unit_done);
        stream(&rows, &batches, &forced, &self.layout, &self.rule, self.window as u16, self.tuning.slack)
    }

    /// One shard's share of feature set `f`: the rows of the first clips `clips`, scanned in
    /// batches as [`scan_tiled`](Self::scan_tiled) scans them, each source clip's transitions
    /// compacted (own rules only, as the build compacts a waiting list) whenever they have
    /// grown and once more at the end.
    fn scan_share(&self, f: &PartFeatures, clips: std::ops::Range<usize>, compacted: bool) -> SharePart {
        let pruning = Pruning { bounds: self.backend == Backend::Tiled, floors: None };
        let scanner = RowScanner::new(f, &self.params, pruning);
        let skipped: usize = clips.clone().map(|a| scanner.skipped_tiles(a)).sum();
        self.units_done(skipped, skipped);
        let layout = &self.layout;
        // The whole-body set has no forced edges (only it is compacted here).
        let compact =
            |own: Vec<Edge>, c: usize, _: bool| compact_clip(own, &[], c, layout, &self.rule, false);
        let mut pending: Vec<Vec<Edge>> = vec![Vec::new(); layout.clip_frames.len()];
        let mut floor = vec![0usize; pending.len()];
        let mut part =
            SharePart { part: f.part.clone(), own_found: 0, dropped: Dropped::default(), edges: Vec::new() };
        let unit_done = || self.unit_done();
        let (mut start, mut tiles) = (clips.start, 0);
        for a in clips.clone() {
            tiles += scanner.row_tiles(a);
            if tiles < self.tuning.batch_tiles && a + 1 < clips.end {
                continue;
            }
            let found = scanner.rows(start..a + 1, &unit_done);
            (start, tiles) = (a + 1, 0);
            part.own_found += 2 * found.len();
            push_both_directions(&mut pending, &found, layout);
            drop(found);
            if compacted && !self.rule.is_off() {
                part.dropped.add(shrink_waiting(&mut pending, &mut floor, 0, self.tuning.slack, &compact));
            }
        }
        if compacted && !self.rule.is_off() {
            // Every list that grew since its last compaction, once more (the file holds what
            // compaction keeps). Every (source clip, target clip) group of a shard is complete
            // (all of it comes from the row of the lower clip), as the build's waiting lists
            // are, so compacting them here drops what the build drops.
            let dropped = pending
                .par_iter_mut()
                .zip(&floor)
                .enumerate()
                .filter(|(_, (list, floor))| list.len() > **floor)
                .map(|(c, (list, _))| {
                    let (kept, dropped) = compact(std::mem::take(list), c, false);
                    *list = kept.own;
                    dropped
                })
                .reduce(Dropped::default, |mut x, y| {
                    x.add(y);
                    x
                });
            part.dropped.add(dropped);
        }
        part.edges = pending;
        part
    }

    /// What [`scan_tiled`](Self::scan_tiled) returns for feature set `f`, from the shards'
    /// scans of it: each clip's edges of every shard, compacted with the forced ones.
    fn assemble_shards(&self, f: &PartFeatures, shards: &[PartialScan], forced: &[Transition]) -> Assembled {
        let layout = &self.layout;
        let mut forced: Vec<Edge> = forced.iter().map(|t| layout.edge(t)).collect();
        forced.sort_unstable_by_key(|e| (e.from, e.to));
        let parts: Vec<&SharePart> = shards.iter().filter_map(|s| s.part(&f.part)).collect();
        let kept: Vec<(Compacted, Dropped)> = (0..layout.clip_frames.len())
            .into_par_iter()
            .map(|c| {
                let own: Vec<Edge> =
                    parts.iter().flat_map(|p| p.edges.get(c).into_iter().flatten().copied()).collect();
                compact_clip(own, &forced, c, layout, &self.rule, true)
            })
            .collect();
        let mut out = Assembled {
            transitions: Vec::new(),
            own_found: parts.iter().map(|p| p.own_found).sum(),
            forced_added: 0,
            dropped: Dropped::default(),
        };
        for p in &parts {
            out.dropped.add(p.dropped);
        }
        for (kept, dropped) in kept {
            out.dropped.add(dropped);
            out.forced_added += kept.forced.len();
            merge_into(&mut out.transitions, &kept, layout, self.window as u16);
        }
        out
    }

    /// The reference: every candidate of the whole grid, then the brute-force compaction.
    fn scan_reference(&self, f: &PartFeatures, forced: &[Transition]) -> Assembled {
        let found = candidates::find_reference(&[f], &self.params).remove(0);
        self.unit_done();
        let own: Vec<Transition> = found
            .iter()
            .flat_map(|c| transitions_of(c, c.distance, self.window, CandidateSource::Part))
            .collect();
        let (transitions, dropped) = compact_reference(&own, forced, self.clips, &self.rule);
        let forced_added = transitions.iter().filter(|t| t.source == CandidateSource::WholeBody).count();
        Assembled { transitions, own_found: own.len(), forced_added, dropped }
    }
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

/// Node numbering of the clips: node `(clip, frame)` is `offsets[clip] + frame`.
struct Layout {
    clip_frames: Vec<u32>,
    /// The behaviour index of every clip.
    behaviour_of: Vec<u32>,
    offsets: Vec<u32>,
    /// The clip of every node.
    clip_of: Vec<u32>,
}

impl Layout {
    fn new(clips: &[ClipInfo]) -> Self {
        let clip_frames: Vec<u32> = clips.iter().map(|c| c.frames).collect();
        let mut offsets = Vec::with_capacity(clip_frames.len() + 1);
        offsets.push(0u32);
        for &n in &clip_frames {
            offsets.push(offsets[offsets.len() - 1] + n);
        }
        let clip_of = (0..clip_frames.len() as u32)
            .flat_map(|c| std::iter::repeat_n(c, clip_frames[c as usize] as usize))
            .collect();
        let behaviour_of = clips.iter().map(|c| c.behaviour_index).collect();
        Self { clip_frames, behaviour_of, offsets, clip_of }
    }

    #[inline]
    fn node(&self, clip: u32, frame: u32) -> u32 {
        self.offsets[clip as usize] + frame
    }

    fn edge(&self, t: &Transition) -> Edge {
        Edge {
            from: self.node(t.from_clip, t.from_frame),
            to: self.node(t.to_clip, t.to_frame),
            distance: t.distance,
        }
    }

    fn transition(&self, e: &Edge, blend_frames: u16, source: CandidateSource) -> Transition {
        let (fc, tc) = (self.clip_of[e.from as usize], self.clip_of[e.to as usize]);
        Transition {
            from_clip: fc,
            from_frame: e.from - self.offsets[fc as usize],
            to_clip: tc,
            to_frame: e.to - self.offsets[tc as usize],
            distance: e.distance,
            blend_frames,
            source,
        }
    }
}

/// One graph's compacted transitions (before its component is taken) and what compaction did.
struct Assembled {
    /// Sorted by source node, then target node.
    transitions: Vec<Transition>,
    /// Own transitions found (two per candidate).
    own_found: usize,
    /// Forced (whole-body) transitions added that were not own ones.
    forced_added: usize,
    dropped: Dropped,
}

/// The fast path's assembly: `rows(a0..a1)` gives the candidates whose first clip lies in
/// `a0..a1`, for the consecutive `batches` of clips. Clip `a`'s own transitions are those of
/// its rows (`a, i → b, j + 1`, and within `a` both directions) and the reverse ones of earlier
/// rows (`b, j → a, i + 1` for `b < a`); they wait in `pending[a]`. Once the rows of a batch
/// are scanned, the transitions of its clips are complete and are compacted (in parallel)
/// with the forced ones. `pending[b]` of a later clip only holds transitions into finished
/// clips, so it is compacted whenever it has doubled (plus `slack`), which bounds it by what
/// compaction keeps.
fn stream(
    rows: &(dyn Fn(std::ops::Range<usize>) -> Vec<Candidate> + Sync),
    batches: &[std::ops::Range<usize>],
    forced: &[Edge],
    layout: &Layout,
    rule: &Compaction,
    blend_frames: u16,
    slack: usize,
) -> Assembled {
    let clips = layout.clip_frames.len();
    let compact =
        |own: Vec<Edge>, c: usize, add_forced: bool| compact_clip(own, forced, c, layout, rule, add_forced);
    let mut pending: Vec<Vec<Edge>> = vec![Vec::new(); clips];
    let mut floor = vec![0usize; clips];
    let mut out =
        Assembled { transitions: Vec::new(), own_found: 0, forced_added: 0, dropped: Dropped::default() };
    for batch in batches {
        let found = rows(batch.clone());
        out.own_found += 2 * found.len();
        push_both_directions(&mut pending, &found, layout);
        drop(found);
        let complete: Vec<(usize, Vec<Edge>)> =
            batch.clone().map(|a| (a, std::mem::take(&mut pending[a]))).collect();
        let kept: Vec<(Compacted, Dropped)> =
            complete.into_par_iter().map(|(a, own)| compact(own, a, true)).collect();
        for (kept, dropped) in kept {
            out.dropped.add(dropped);
            out.forced_added += kept.forced.len();
            merge_into(&mut out.transitions, &kept, layout, blend_frames);
        }
        if !rule.is_off() {
            let shrunk = shrink_waiting(
                &mut pending[batch.end..],
                &mut floor[batch.end..],
                batch.end,
                slack,
                &compact,
            );
            out.dropped.add(shrunk);
        }
    }
    out
}

/// Compacts clip `c`'s own edges `own` with its forced ones (of `forced`, sorted by source
/// node), returning them and what was dropped; with `add_forced`, the forced edges come back too.
fn compact_clip(
    own: Vec<Edge>,
    forced: &[Edge],
    c: usize,
    layout: &Layout,
    rule: &Compaction,
    add_forced: bool,
) -> (Compacted, Dropped) {
    let (lo, hi) = (layout.offsets[c], layout.offsets[c + 1]);
    let forced = &forced[forced.partition_point(|e| e.from < lo)..forced.partition_point(|e| e.from < hi)];
    let mut dropped = Dropped::default();
    let kept =
        compact_edges(own, forced, &layout.clip_of, &layout.behaviour_of, rule, add_forced, &mut dropped);
    (kept, dropped)
}

/// Compacts (own edges only) every waiting list of the clips from `first` on that has grown
/// past twice its last compacted size (`floor`) plus `slack`, in parallel; returns what was
/// dropped.
fn shrink_waiting(
    pending: &mut [Vec<Edge>],
    floor: &mut [usize],
    first: usize,
    slack: usize,
    compact: &(dyn Fn(Vec<Edge>, usize, bool) -> (Compacted, Dropped) + Sync),
) -> Dropped {
    pending
        .par_iter_mut()
        .zip(floor)
        .enumerate()
        .map(|(k, (list, floor))| {
            if list.len() <= 2 * *floor + slack {
                return Dropped::default();
            }
            let (kept, dropped) = compact(std::mem::take(list), first + k, false);
            *list = kept.own;
            *floor = list.len();
            dropped
        })
        .reduce(Dropped::default, |mut x, y| {
            x.add(y);
            x
        })
}

/// Both directed transitions of every candidate, each into the waiting list of its source
/// clip: `a, i → b, j + 1` into `pending[a]` and `b, j → a, i + 1` into `pending[b]`.
fn push_both_directions(pending: &mut [Vec<Edge>], found: &[Candidate], layout: &Layout) {
    for c in found {
        let (a, b) = (c.a as usize, c.b as usize);
        pending[a].push(Edge {
            from: layout.node(c.a, c.i),
            to: layout.node(c.b, c.j + 1),
            distance: c.distance,
        });
        pending[b].push(Edge {
            from: layout.node(c.b, c.j),
            to: layout.node(c.a, c.i + 1),
            distance: c.distance,
        });
    }
}

/// Appends a compacted clip's own and forced edges to `out`, merged so that it stays sorted by
/// (from, to).
fn merge_into(out: &mut Vec<Transition>, kept: &Compacted, layout: &Layout, blend_frames: u16) {
    let (mut o, mut f) = (kept.own.iter().peekable(), kept.forced.iter().peekable());
    out.reserve(kept.own.len() + kept.forced.len());
    loop {
        let take_own = match (o.peek(), f.peek()) {
            (Some(x), Some(y)) => (x.from, x.to) < (y.from, y.to),
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (None, None) => break,
        };
        let (e, source) =
            if take_own { (o.next(), CandidateSource::Part) } else { (f.next(), CandidateSource::WholeBody) };
        if let Some(e) = e {
            out.push(layout.transition(e, blend_frames, source));
        }
    }
}

/// `whole` (whole-body transitions) with this part's own window distance at each pair.
fn with_part_distance(f: &PartFeatures, whole: &[Transition], window: usize) -> Vec<Transition> {
    whole
        .par_iter()
        .map(|t| {
            // The pair of a transition `a, i → b, j + 1` is `(a, i; b, j)`.
            let d = f.window_distance(
                t.from_clip as usize,
                t.from_frame as usize,
                t.to_clip as usize,
                t.to_frame as usize - 1,
                window,
            ) as f32;
            Transition { distance: d, source: CandidateSource::WholeBody, ..*t }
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

/// One graph from its compacted transitions: pruned to the largest strongly connected
/// component of what compaction kept (so the component is what the runtime can use), with
/// its statistics. "Largest" counts the frames of the clips that play in this part
/// (`plays[clip]`; every clip unless the manifest limits its behaviour to other parts), so a
/// standing wave limited to the arms does not pull the lower body's component away from the
/// walk.
fn finish(
    part: &str,
    clips: &[ClipInfo],
    plays: &[bool],
    behaviours: usize,
    layout: &Layout,
    a: Assembled,
) -> PartGraph {
    let transitions = a.transitions;
    let nodes = layout.clip_of.len();
    let edges = || {
        let successors = layout.clip_frames.iter().enumerate().flat_map(move |(c, &n)| {
            (0..n.saturating_sub(1))
                .map(move |frame| (layout.node(c as u32, frame), layout.node(c as u32, frame + 1)))
        });
        successors.chain(
            transitions
                .iter()
                .map(|t| (layout.node(t.from_clip, t.from_frame), layout.node(t.to_clip, t.to_frame))),
        )
    };
    let counts = |node: usize| plays.get(layout.clip_of[node] as usize).copied().unwrap_or(true);
    let in_component = largest_component_counting(&Csr::from_edge_fn(nodes, edges), counts);
    let mut stats =
        part_stats(part, clips, behaviours, &in_component, &transitions, a.own_found, a.forced_added);
    stats.pruned_per_target = a.dropped.per_target;
    stats.pruned_per_node = a.dropped.per_node;
    PartGraph::new(part.to_owned(), &layout.clip_frames, in_component, transitions, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{GenerateConfig, generate_locomotion};

    /// The fast path with one clip per batch and a compaction of every waiting list after
    /// every batch gives exactly the reference build (whole edge lists, brute-force filter), and
    /// so does the default batching.
    #[test]
    fn batching_does_not_change_the_graphs() {
        let generated =
            generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).unwrap();
        let cmu = bpmg_testing::cmu_dir().map(|dir| MotionSet::load_dir(&dir).unwrap().set.resampled(60.0));
        let tiny = Tuning { batch_tiles: 1, slack: 0 };
        for set in std::iter::once(generated).chain(cmu) {
            let seg = Segmentation::paper(set.skeleton()).unwrap();
            for (k, config) in [
                BuildConfig { threshold: 0.3, ..BuildConfig::default() },
                BuildConfig { threshold: 0.3, max_per_target: 1, max_per_node: 2, ..BuildConfig::default() },
                BuildConfig { threshold: 0.2, max_per_target: 2, max_per_node: 0, ..BuildConfig::default() },
            ]
            .into_iter()
            .enumerate()
            {
                let at = |backend, tuning| {
                    let job = Job {
                        set: &set,
                        segmentation: &seg,
                        config: &config,
                        backend,
                        union: true,
                        want_smg: true,
                        tuning,
                        progress: &|_| {},
                        floors: None,
                        shards: None,
                    };
                    run(&job).unwrap()
                };
                let (slow_bpmg, slow_smg) = at(Backend::Reference, Tuning::default());
                for tuning in [tiny, Tuning::default()] {
                    let (bpmg, smg) = at(Backend::Tiled, tuning);
                    assert_eq!(bpmg, slow_bpmg, "{config:?}, {tuning:?}");
                    assert_eq!(smg, slow_smg, "{config:?}, {tuning:?}");
                }
                let dropped: usize = slow_bpmg
                    .parts()
                    .iter()
                    .map(|g| g.stats.pruned_per_target + g.stats.pruned_per_node)
                    .sum();
                // The tight limits drop transitions (the defaults may not, on small data).
                assert!(k == 0 || dropped > 0, "{config:?} drops transitions");
            }
        }
    }
}
