//! The conditioned multi-part transition search (DESIGN.md "Search" and "Metrics").
//!
//! # The model
//!
//! Time is counted in frames of the graph's frame rate from the request (time 0). Every edge of
//! a part graph costs one frame: a successor `(c, f) → (c, f + 1)` or a transition
//! `(a, i) → (b, j + 1)`. At the request, part `p` is at node `(c_p, f_p)` (for a whole-body
//! request every part is at `(c, f_req)`). Its plan toward behaviour `L` is:
//!
//! 1. **wait** `w_p` frames on its current clip (successor edges at rate 1) to the origin frame
//!    `i_p = f_p + w_p`;
//! 2. the **transition path**: `l_p ≥ 1` edges that start with a transition at `i_p` and end with
//!    a transition into a clip `C` of `L` at the end frame `j_p` (the path may chain transitions
//!    and successor runs in between). Of all such paths from `i_p` to `(C, j_p)` the shortest is
//!    taken (ties: the smallest summed transition distance). The path is time-scaled: it plays
//!    in `l'_p` frames at the rate `l_p / l'_p`, which must lie in `[min_rate, max_rate]`;
//! 3. the target clip `C` from `j_p` to the synchronisation frame `s` at rate 1.
//!
//! Every part reaches frame `s` of `C` at the same time, the **transition time** (paper eq. 1)
//!
//! ```text
//! T = w_p + l'_p + (s − j_p)        for every part p
//! ```
//!
//! with `s = max(J)` at the optimum, so `T = (i_p − f_req) + l'_p + (max(J) − j_p)`. The **response**
//! is `min_p w_p` (`min(I) − f_req` for a whole-body request): the frames until the first part
//! starts moving. Constraints: the time window `max_p w_p − min_p w_p ≤ Wt` (departures, i.e.
//! `max(I) − min(I)` for a whole-body request) and `max(J) − min(J) ≤ Wt`; `T ≤ horizon`; every
//! frame a part plays lies in its graph's component.
//!
//! **Dwell.** A jump cuts short the blend of the jump before it, so a path that hops from clip
//! to clip every frame or two — which the fewest-edges rule alone favours — looks rough however
//! it is blended. With a dwell `D` ([`SearchConfig::min_dwell`]; the blend window is the value to
//! try, 1 — no dwell — the default, for the reasons below), a
//! transition that does not end its path must be followed by at least `D − 1` successor edges
//! of the clip it enters before the path takes another transition: such a transition lands on
//! `(b, j + D)` at the cost of `D` edges (the `D − 1` frames must lie on one run of the part's
//! component). The last transition (into the target clip) needs no dwell: the target clip plays
//! on. `D = 1` is the paper's model.
//!
//! A part already playing a clip of `L` may **stay** (when [`SearchConfig::allow_stay`]): its path
//! is its own clip's successors from `f_p` to `s` (no transition), time-scaled like a path, with
//! `w_p = 0`, `i_p = f_p`, `l_p = s − f_p` and `j_p = s`, so eq. 1 still holds and it counts as
//! having started at once (response 0). Only the part's own clip can be the target clip then.
//!
//! The plan minimises, in order: `T`; the response `min_p w_p`; the summed waits `Σ w_p` (the
//! earliest departures); the summed transition distance.
//!
//! SMG is the same search on a one-part [`GraphSet`].
//!
//! **Requests for some parts** (layering, [`PartMask`]): the same search over the named parts
//! only — their time window, time scaling, response and objectives are taken among them, and
//! the plan holds a [`PartPlan`] for each of them (in part order) and none for the others,
//! which the search neither constrains nor moves. A whole-body request is the mask of every
//! part.
//!
//! Two implementations: [`Planner`] (fast: per graph set it precomputes, per part and
//! behaviour, every node's fewest edges into the behaviour (a reverse BFS, which bounds `T`
//! from below, answers unreachable requests at once and prunes departures) and, within a memory
//! budget, every departure node's arrival profile (its shortest way into each entry; past the
//! budget a pruned BFS per departure frame takes its place); then a sweep over synchronisation
//! frames with bit sets of feasible `T`, deepening the horizon from the lower bound) and
//! [`reference::plan_reference`] (exhaustive: exact-length dynamic programming for the paths and
//! a brute-force product over the parts' options). Tests check that they agree.

mod fast;
mod planner;
#[cfg(feature = "eval")]
pub mod reference;
pub(crate) mod tables;

use serde::{Deserialize, Serialize};

use crate::graph::{GraphSet, PartGraph, Transition};

pub use crate::parts::PartMask;
pub use fast::Scratch;
pub use planner::Planner;
pub(crate) use tables::run_ends;

/// A request of some parts that must land in step with parts it does not move (a layer
/// returning to the base behaviour): those play `clip` from frame `frame` at rate 1, so the
/// plan's target clip must be `clip` and its synchronisation frame `frame + T`, at most `last`
/// (where the others leave their run). Among such plans the search minimises the same
/// objectives in the same order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Join {
    /// The clip the other parts play.
    pub clip: u32,
    /// The frame they are at (time 0).
    pub frame: u32,
    /// The last frame they play on this run: the sync frame may not be later.
    pub last: u32,
}

impl Join {
    /// Whether a plan into `clip` at sync frame `s` after `time` frames keeps the join.
    #[inline]
    #[must_use]
    pub fn holds(&self, clip: u32, s: u32, time: u32) -> bool {
        clip == self.clip && s <= self.last && s.checked_sub(self.frame) == Some(time)
    }
}

/// One planning request: from where each part is, to a behaviour, for the parts that move,
/// perhaps landing in step with the others. Every planner ([`plan`], [`Planner::plan_into`],
/// [`reference::plan_reference`]) takes one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlanRequest<'a> {
    /// Per part of the graph set, in part order, its `(clip, frame)`; only those of the parts
    /// that move are read.
    pub cursors: &'a [(usize, u32)],
    /// The parts that move: every part for a whole-body request, some for a layer.
    pub parts: PartMask,
    /// Land in step with the parts that do not move ([`Join`]), when set.
    pub join: Option<Join>,
    /// The target behaviour's index.
    pub target: usize,
    /// The sync frames the plan may land on ([`LandingSet`]), when set: among the plans that
    /// land there, the best by the usual order (time, response, waits, distance). A steering
    /// request lands where the clip's coming turn suits the goal.
    pub landing: Option<&'a LandingSet>,
}

impl<'a> PlanRequest<'a> {
    /// A whole-body request: every part moves from its cursor to `target`.
    #[must_use]
    pub fn whole_body(cursors: &'a [(usize, u32)], target: usize) -> Self {
        Self { cursors, parts: PartMask::all(cursors.len()), join: None, target, landing: None }
    }

    /// A request for the parts of `parts` only (a layer): the plan holds one [`PartPlan`] per
    /// part of the mask, and the other parts' cursors are not read.
    #[must_use]
    pub fn parts(cursors: &'a [(usize, u32)], parts: PartMask, target: usize) -> Self {
        Self { cursors, parts, join: None, target, landing: None }
    }

    /// The same request, landing in step with the parts it does not move.
    #[must_use]
    pub fn joining(self, join: Join) -> Self {
        Self { join: Some(join), ..self }
    }

    /// The same request, landing only on the sync frames of `landing`.
    #[must_use]
    pub fn landing_on(self, landing: &'a LandingSet) -> Self {
        Self { landing: Some(landing), ..self }
    }
}

/// A set of nodes `(clip, frame)` of a graph set (its node layout, [`PartGraph::node`], the
/// same for every part): where a [`PlanRequest`] may land. Filled by the caller; reused
/// without allocating once sized.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LandingSet {
    bits: Vec<u64>,
    nodes: usize,
}

impl LandingSet {
    /// An empty set over `nodes` nodes.
    #[must_use]
    pub fn new(nodes: usize) -> Self {
        Self { bits: vec![0; nodes.div_ceil(64)], nodes }
    }

    /// An empty set over the nodes of `graphs`.
    #[must_use]
    pub fn for_graphs(graphs: &GraphSet) -> Self {
        Self::new(graphs.parts().first().map_or(0, PartGraph::node_count))
    }

    /// Empties the set (its size stays).
    pub fn clear(&mut self) {
        self.bits.fill(0);
    }

    /// Adds node `node` (nodes past the set's size are ignored).
    #[inline]
    pub fn insert(&mut self, node: usize) {
        if node < self.nodes {
            self.bits[node / 64] |= 1 << (node % 64);
        }
    }

    /// Whether node `node` is in the set.
    #[inline]
    #[must_use]
    pub fn contains(&self, node: usize) -> bool {
        node < self.nodes && self.bits[node / 64] >> (node % 64) & 1 == 1
    }

    /// The nodes the set is over.
    #[must_use]
    pub fn node_count(&self) -> usize {
        self.nodes
    }

    /// Nodes in the set.
    #[must_use]
    pub fn len(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether the set holds no node.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.bits.iter().all(|&w| w == 0)
    }

    /// Its words, for copying into a search's scratch.
    pub(crate) fn words(&self) -> &[u64] {
        &self.bits
    }
}

/// Where a plan's part entries go in [`TransitionPlan::parts`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PlanLayout {
    /// One entry per part that moves, in part order.
    Moved,
    /// One entry per part of the graph set at the part's index, those of the parts that do not
    /// move left as they were (the runtime's layout: its plan buffers keep one path buffer per
    /// part whatever the plans they follow, so following them does not allocate).
    EveryPart,
}

/// The largest [`SearchConfig::horizon`] accepted (the fast search keeps feasible times in a
/// fixed bit set).
pub const MAX_HORIZON: u32 = 511;

/// Parameters of the search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SearchConfig {
    /// The time window `Wt` in frames: departures and end frames of the parts may differ by at
    /// most this much (default 20).
    pub time_window: u32,
    /// Slowest playback rate of a transition path (default 0.5; in `(0, max_rate]`).
    pub min_rate: f32,
    /// Fastest playback rate (default 1.0: parts are only slowed down; above 1 is allowed as an
    /// experiment).
    pub max_rate: f32,
    /// The most frames a plan may take (`T ≤ horizon`, default 180 = 3 s at 60 fps; at most
    /// [`MAX_HORIZON`]).
    pub horizon: u32,
    /// Whether a part already in the target behaviour may stay in its clip (default true). The
    /// runtime turns it off to loop inside the current behaviour.
    pub allow_stay: bool,
    /// The fewest frames between two jumps of a part on one path (the *dwell*): a transition
    /// that does not end the path is followed by at least `dwell − 1` successor frames before
    /// the next one, so its blend has time to play out instead of being cut by the next jump.
    /// 1 (the default; 0 means the same) puts no price on a jump, the paper's model; the blend
    /// window is the value to try. See the module docs for what it costs.
    pub min_dwell: u32,
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self { time_window: 20, min_rate: 0.5, max_rate: 1.0, horizon: 180, allow_stay: true, min_dwell: 1 }
    }
}

impl SearchConfig {
    /// Checks the ranges documented on the fields.
    pub fn validate(&self) -> Result<(), SearchError> {
        let bad = |reason: String| Err(SearchError::BadConfig { reason });
        if !(self.min_rate.is_finite() && self.min_rate > 0.0) {
            return bad(format!("min_rate {} must be a positive number", self.min_rate));
        }
        if !(self.max_rate.is_finite() && self.max_rate >= self.min_rate) {
            return bad(format!("max_rate {} must be at least min_rate {}", self.max_rate, self.min_rate));
        }
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            return bad(format!("horizon {} must be in 1..={MAX_HORIZON}", self.horizon));
        }
        Ok(())
    }

    /// The dwell in frames (at least 1; see [`min_dwell`](Self::min_dwell)).
    #[inline]
    #[must_use]
    pub fn dwell(&self) -> u32 {
        self.min_dwell.clamp(1, MAX_HORIZON)
    }

    /// Fewest frames a path of `l` edges can take (`⌈l / max_rate⌉`).
    #[inline]
    #[must_use]
    pub(crate) fn min_scaled(&self, l: u32) -> u32 {
        (f64::from(l) / f64::from(self.max_rate) - 1e-9).ceil().max(0.0) as u32
    }

    /// Most frames a path of `l` edges can take (`⌊l / min_rate⌋`).
    #[inline]
    #[must_use]
    pub(crate) fn max_scaled(&self, l: u32) -> u32 {
        (f64::from(l) / f64::from(self.min_rate) + 1e-9).floor() as u32
    }

    /// Longest path that still fits in the horizon after waiting `w` frames.
    #[inline]
    #[must_use]
    pub(crate) fn max_length_after(&self, w: u32) -> u32 {
        let budget = self.horizon.saturating_sub(w);
        let mut l = (f64::from(budget) * f64::from(self.max_rate) + 1e-9).floor() as u32;
        while l > 0 && self.min_scaled(l) > budget {
            l -= 1;
        }
        l
    }
}

/// Why no plan was made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SearchError {
    /// The configuration is out of range.
    #[error("invalid search configuration: {reason}")]
    BadConfig {
        /// What is wrong.
        reason: String,
    },
    /// One cursor per part is needed.
    #[error("{got} cursors given for {expected} parts")]
    PartCount {
        /// Parts in the graph set.
        expected: usize,
        /// Cursors given.
        got: usize,
    },
    /// The target behaviour index is out of range.
    #[error("behaviour {index} does not exist (the graph set has {count})")]
    UnknownBehaviour {
        /// The index given.
        index: usize,
        /// Behaviours in the set.
        count: usize,
    },
    /// The parts of a request are none, or not parts of the graph set.
    #[error("a request must name at least one of the {parts} parts (mask {mask:#x})")]
    BadParts {
        /// The mask given.
        mask: u64,
        /// Parts in the graph set.
        parts: usize,
    },
    /// A part's cursor is not a node of its graph's component.
    #[error("part `{part}` is at clip {clip} frame {frame}, which is not in its graph")]
    NotInGraph {
        /// Part name.
        part: String,
        /// Clip index.
        clip: usize,
        /// Frame.
        frame: u32,
    },
    /// A request's landing set is over another number of nodes than the graph set has.
    #[error("the landing set is over {got} nodes, the graph set has {expected}")]
    LandingSize {
        /// Nodes of the graph set.
        expected: usize,
        /// Nodes of the landing set.
        got: usize,
    },
    /// No plan reaches the behaviour within the horizon and the time window.
    #[error("behaviour `{behaviour}` cannot be reached within {horizon} frames")]
    Unreachable {
        /// Behaviour name.
        behaviour: String,
        /// The horizon searched.
        horizon: u32,
    },
}

/// One part's share of a [`TransitionPlan`]. `clone_from` reuses the path's buffer.
#[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PartPlan {
    /// Part index (into [`GraphSet::parts`]).
    pub part: u32,
    /// Clip the part was playing at the request.
    pub start_clip: u32,
    /// Frame the part was at when the request was planned.
    pub start_frame: u32,
    /// Frames waited on the start clip before the path starts (`i_p − f_p`).
    pub wait: u32,
    /// The origin frame `i_p` in the start clip, where the first transition leaves.
    pub origin_frame: u32,
    /// The transition edges of the path, in order; between two of them the part plays successor
    /// frames of the clip it is in. Empty when the part stays.
    pub path: Vec<Transition>,
    /// `l_p`: edges of the path (transitions plus successors between them).
    pub length: u32,
    /// `l'_p`: frames the path takes after time scaling.
    pub scaled_length: u32,
    /// `j_p`: the frame of the target clip the path ends at.
    pub end_frame: u32,
    /// Summed window distance of the path's transitions.
    pub distance: f32,
    /// Whether the part stays in its own clip (no transition).
    pub stays: bool,
}

impl Clone for PartPlan {
    fn clone(&self) -> Self {
        Self { path: self.path.clone(), ..*self }
    }

    fn clone_from(&mut self, source: &Self) {
        let mut path = std::mem::take(&mut self.path);
        path.clone_from(&source.path);
        *self = Self { path, ..*source };
    }
}

impl PartPlan {
    /// Playback rate of the path, `l_p / l'_p` (1 for an empty path).
    #[must_use]
    pub fn rate(&self) -> f32 {
        if self.scaled_length == 0 { 1.0 } else { self.length as f32 / self.scaled_length as f32 }
    }

    /// When each transition of the path is taken, beside it: the frames of time after the
    /// request at which its edge starts — the wait, then the edges before it (transitions and
    /// the successor frames between them) played at the path's rate.
    pub fn transition_times(&self) -> impl Iterator<Item = (f32, &Transition)> + '_ {
        let frame_time = if self.length > 0 { self.scaled_length as f32 / self.length as f32 } else { 1.0 };
        let mut edges = 0u32;
        self.path.iter().enumerate().map(move |(k, t)| {
            if k > 0 {
                edges += 1 + t.from_frame.saturating_sub(self.path[k - 1].to_frame);
            }
            (self.wait as f32 + edges as f32 * frame_time, t)
        })
    }

    /// Frame of the target clip this part is at when `T` frames have passed.
    #[must_use]
    pub fn arrival_offset(&self) -> u32 {
        self.wait + self.scaled_length
    }
}

/// The result of a search: every part's path into the target clip and the shared timing.
/// `clone_from` reuses the buffers of the parts and their paths (no allocation once they are
/// large enough), as a runtime copying precomputed plans needs.
#[derive(Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransitionPlan {
    /// Target behaviour index.
    pub target_behaviour: u32,
    /// The target clip every part lands in.
    pub target_clip: u32,
    /// The synchronisation frame `s` of the target clip.
    pub sync_frame: u32,
    /// `T`: frames from the request until every part plays frame `s` of the target clip.
    pub time: u32,
    /// Frames from the request until the first part starts (`min(I) − f_req`).
    pub response: u32,
    /// One entry per planned part, in part order: every part for a whole-body request, the
    /// requested ones for a request of some parts ([`PlanRequest::parts`]).
    pub parts: Vec<PartPlan>,
}

impl Clone for TransitionPlan {
    fn clone(&self) -> Self {
        Self { parts: self.parts.clone(), ..*self }
    }

    fn clone_from(&mut self, source: &Self) {
        let mut parts = std::mem::take(&mut self.parts);
        parts.clone_from(&source.parts);
        *self = Self { parts, ..*source };
    }
}

impl TransitionPlan {
    /// The parts the plan moves.
    #[must_use]
    pub fn part_mask(&self) -> PartMask {
        PartMask::of(self.parts.iter().map(|p| p.part as usize))
    }

    /// The plan of part `p`, if the plan moves it.
    #[inline]
    #[must_use]
    pub fn part_plan(&self, p: usize) -> Option<&PartPlan> {
        // Whole-body plans hold part p at index p: one comparison.
        match self.parts.get(p) {
            Some(pp) if pp.part as usize == p => Some(pp),
            _ => self.parts.iter().find(|pp| pp.part as usize == p),
        }
    }

    /// Summed transition distance over all parts.
    #[must_use]
    pub fn distance(&self) -> f32 {
        self.parts.iter().map(|p| p.distance).sum()
    }

    /// The plan's cost summary.
    #[must_use]
    pub fn cost(&self) -> PlanCost {
        PlanCost {
            time: self.time,
            response: self.response,
            total_wait: self.parts.iter().map(|p| p.wait).sum(),
            distance: self.distance(),
            target_clip: self.target_clip,
            sync_frame: self.sync_frame,
        }
    }

    /// Checks every invariant of the model against `graphs`: paths follow real edges inside
    /// each part's component, the lengths and rates add up to `T` for every part, the windows
    /// hold, and the response is the earliest wait. Returns the first violation as a sentence.
    /// A plan of some parts ([`PlanRequest::parts`]) is checked among its own parts.
    pub fn check(&self, graphs: &GraphSet, config: &SearchConfig) -> Result<(), String> {
        if self.parts.is_empty() {
            return Err("a plan without parts".into());
        }
        if self.parts.windows(2).any(|w| w[0].part >= w[1].part)
            || self.parts.iter().any(|p| p.part as usize >= graphs.parts().len())
        {
            return Err(format!(
                "the part plans are not distinct parts of the {} in increasing order",
                graphs.parts().len()
            ));
        }
        let c = self.target_clip as usize;
        if graphs.clips().get(c).map(|i| i.behaviour_index) != Some(self.target_behaviour) {
            return Err("target clip is not of the target behaviour".into());
        }
        for pp in &self.parts {
            self.check_part(pp, graphs, config)?;
        }
        let span = |v: &mut dyn Iterator<Item = u32>| {
            let (lo, hi) = v.fold((u32::MAX, 0), |(lo, hi), x| (lo.min(x), hi.max(x)));
            hi.saturating_sub(lo)
        };
        if span(&mut self.parts.iter().map(|p| p.wait)) > config.time_window
            || span(&mut self.parts.iter().map(|p| p.end_frame)) > config.time_window
        {
            return Err("the time window is violated".into());
        }
        if self.parts.iter().map(|p| p.wait).min() != Some(self.response) {
            return Err("response is not the earliest departure".into());
        }
        if self.time > config.horizon || self.response > self.time {
            return Err("T outside [response, horizon]".into());
        }
        Ok(())
    }

    /// [`check`](Self::check) for one part's plan: it reaches the sync frame at `T`, its path
    /// is a walk of the part's graph that ends at its end frame in the target clip (or it stays
    /// there), its length is the walk's, and its rate is allowed.
    fn check_part(&self, pp: &PartPlan, graphs: &GraphSet, config: &SearchConfig) -> Result<(), String> {
        let g = &graphs.parts()[pp.part as usize];
        let name = &g.part;
        let (c, s) = (self.target_clip as usize, self.sync_frame);
        if pp.wait + pp.scaled_length + (s - pp.end_frame.min(s)) != self.time || pp.end_frame > s {
            return Err(format!("part {name} does not reach frame {s} at T = {}", self.time));
        }
        let (clip, frame, mut edges) = walk(g, pp, config.dwell())?;
        if pp.stays {
            if !pp.path.is_empty() || pp.end_frame != s || clip != c {
                return Err(format!("part {name}: a staying part must stay in the target clip"));
            }
            edges = s - frame;
        } else if pp.path.is_empty() || clip != c || frame != pp.end_frame {
            return Err(format!("part {name}: path does not end at its end frame in the target clip"));
        }
        if edges != pp.length {
            return Err(format!("part {name}: length {} but the path has {edges} edges", pp.length));
        }
        for f in frame..s {
            if !g.has_successor(c, f) {
                return Err(format!("part {name}: target clip frames {frame}..{s} leave the component"));
            }
        }
        if pp.length > 0 {
            let r = f64::from(pp.length) / f64::from(pp.scaled_length.max(1));
            if r < f64::from(config.min_rate) - 1e-6 || r > f64::from(config.max_rate) + 1e-6 {
                return Err(format!("part {name}: rate {r} outside the allowed range"));
            }
        } else if pp.scaled_length != 0 {
            return Err(format!("part {name}: an empty path cannot take time"));
        }
        Ok(())
    }
}

/// Walks a part's plan through its graph `g`: the wait along the start clip, then each
/// transition of the path with the successor frames before it (at least `dwell − 1` after the
/// previous landing). Returns where the walk ends `(clip, frame)` and its edges, or what is
/// not an edge of the graph.
fn walk(g: &PartGraph, pp: &PartPlan, dwell: u32) -> Result<(usize, u32, u32), String> {
    let name = &g.part;
    let (mut clip, mut frame) = (pp.start_clip as usize, pp.start_frame);
    for _ in 0..pp.wait {
        if !g.has_successor(clip, frame) {
            return Err(format!("part {name} waits past the end of its run"));
        }
        frame += 1;
    }
    if frame != pp.origin_frame {
        return Err(format!("part {name}: origin frame mismatch"));
    }
    let mut edges = 0u32;
    for (k, t) in pp.path.iter().enumerate() {
        if t.from_clip as usize != clip || t.from_frame < frame {
            return Err(format!("part {name}: path is not connected"));
        }
        if k > 0 && t.from_frame < frame + (dwell - 1) {
            return Err(format!(
                "part {name}: transition {k} leaves {} frames after the last one lands (dwell {dwell})",
                t.from_frame - frame + 1
            ));
        }
        while frame < t.from_frame {
            if !g.has_successor(clip, frame) {
                return Err(format!("part {name}: path leaves the component"));
            }
            frame += 1;
            edges += 1;
        }
        if !g.transitions_from(clip, frame).contains(t) {
            return Err(format!("part {name}: transition is not an edge of its graph"));
        }
        clip = t.to_clip as usize;
        frame = t.to_frame;
        edges += 1;
    }
    Ok((clip, frame, edges))
}

/// The objective values of a plan, in the order the search minimises them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlanCost {
    /// `T` in frames.
    pub time: u32,
    /// Response in frames.
    pub response: u32,
    /// Summed waits `Σ w_p`.
    pub total_wait: u32,
    /// Summed transition distance.
    pub distance: f32,
    /// Target clip.
    pub target_clip: u32,
    /// Synchronisation frame.
    pub sync_frame: u32,
}

impl PlanCost {
    /// Whether `self` is strictly better than `other` in the search's objective order.
    #[must_use]
    pub fn better_than(&self, other: &PlanCost) -> bool {
        (self.time, self.response, self.total_wait) < (other.time, other.response, other.total_wait)
            || ((self.time, self.response, self.total_wait) == (other.time, other.response, other.total_wait)
                && self.distance < other.distance - 1e-5)
    }
}

/// Plans `request` with the fast search. Allocates its scratch and tables; reuse a [`Planner`]
/// to plan many requests.
pub fn plan(
    graphs: &GraphSet,
    request: &PlanRequest<'_>,
    config: &SearchConfig,
) -> Result<TransitionPlan, SearchError> {
    let mut planner = Planner::new(graphs);
    let mut out = TransitionPlan::default();
    planner.plan_into(graphs, request, config, &mut out)?;
    Ok(out)
}

/// Validates the inputs shared by both implementations, for a request of the parts of
/// `parts`: a non-empty set of the graph set's parts, whose cursors (only) must lie in their
/// graphs.
pub(crate) fn check_part_inputs(
    graphs: &GraphSet,
    request: &PlanRequest<'_>,
    config: &SearchConfig,
) -> Result<(), SearchError> {
    let PlanRequest { cursors, parts, target: target_behaviour, .. } = *request;
    config.validate()?;
    let n = graphs.parts().len();
    // The cursors first: a whole-body request's mask is made from them.
    if cursors.len() != n {
        return Err(SearchError::PartCount { expected: n, got: cursors.len() });
    }
    if parts.is_empty() || !PartMask::all(n).covers(parts) {
        return Err(SearchError::BadParts { mask: parts.0, parts: n });
    }
    if target_behaviour >= graphs.behaviours().len() {
        return Err(SearchError::UnknownBehaviour {
            index: target_behaviour,
            count: graphs.behaviours().len(),
        });
    }
    if let Some(landing) = request.landing {
        let expected = graphs.parts().first().map_or(0, PartGraph::node_count);
        if landing.node_count() != expected {
            return Err(SearchError::LandingSize { expected, got: landing.node_count() });
        }
    }
    for (_, (g, &(clip, frame))) in
        graphs.parts().iter().zip(cursors).enumerate().filter(|(p, _)| parts.contains(*p))
    {
        if !g.contains(clip, frame) {
            return Err(SearchError::NotInGraph { part: g.part.clone(), clip, frame });
        }
    }
    Ok(())
}

/// The unreachable error for `target_behaviour`.
pub(crate) fn unreachable(graphs: &GraphSet, target_behaviour: usize, config: &SearchConfig) -> SearchError {
    SearchError::Unreachable {
        behaviour: graphs.behaviours()[target_behaviour].clone(),
        horizon: config.horizon,
    }
}

#[cfg(test)]
mod tests;
