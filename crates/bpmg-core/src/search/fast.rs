//! The fast search: per part and departure frame every shortest way into the target clips
//! (read from the precomputed arrival profile of the departure node, or found by a breadth-first
//! search pruned by the reach table), only for departures that the reach bounds and the time
//! window leave possible; then, per target clip,
//! a sweep over the synchronisation frame `s` and the earliest departure of the window, with the
//! feasible transition times of each part kept in a bit set.
//!
//! What keeps the sweep's tail short (docs/tuning.md, "Search sweep", has the bench figures):
//! the lower bound of `T` at every `s` in one pass per part (`lower_bounds`); per
//! `s`, the parts' candidates sorted by wait once, so that each box of departures is one slice,
//! and a sync frame whose parts' time hulls do not meet is dropped before any box; boxes stop
//! at the first part that leaves no common time and end once neither `T` nor the response can
//! beat the best plan. None of this changes which plan is found: every box that could hold a
//! strictly better plan is still tried, in the same order, with its candidates in the same order.

// Loops index several per-part tables at once.
#![allow(clippy::needless_range_loop)]

use crate::graph::{GraphSet, PartGraph, Transition};

use super::tables::{Levels, NO_LANDING, PartTables, Scale, Tables};
use super::{
    Join, PartMask, PartPlan, PlanCost, PlanLayout, PlanRequest, SearchConfig, SearchError, TransitionPlan,
    unreachable,
};

/// The horizon the search's iterative deepening starts from, and its smallest step.
const DEEPEN_FROM: u32 = 4;
const DEEPEN_STEP: u32 = 4;

/// One way for a part into a target clip: wait `wait` frames (the paper's `w`), then a shortest
/// path of `length` edges (`l`) ending with a transition into `clip` at frame `end_frame` (`j`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Opt {
    pub(crate) clip: u32,
    pub(crate) end_frame: u32,
    pub(crate) wait: u32,
    pub(crate) length: u32,
    pub(crate) dist: f32,
}

/// What a part does in the best plan found so far.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Choice {
    Move(Opt),
    /// Stay from the given frame of the target clip.
    Stay(u32),
}

const BITS: usize = (super::MAX_HORIZON as usize + 1).div_ceil(64);
type Bits = [u64; BITS];

#[inline]
fn set_range(bits: &mut Bits, lo: u32, hi: u32) {
    // Whole words at a time: bits lo..=hi.
    let (lo, hi) = (lo as usize, hi as usize);
    for k in lo / 64..=hi / 64 {
        let from = if k == lo / 64 { lo % 64 } else { 0 };
        let to = if k == hi / 64 { hi % 64 } else { 63 };
        let width = to - from + 1;
        let mask = if width == 64 { u64::MAX } else { ((1u64 << width) - 1) << from };
        bits[k] |= mask;
    }
}

/// The first bit set.
#[inline]
fn first_set(bits: &Bits) -> Option<u32> {
    let k = bits.iter().position(|&w| w != 0)?;
    Some(k as u32 * 64 + bits[k].trailing_zeros())
}

/// One candidate of a part at the sync frame `s` being swept: an option whose end frame lies in
/// the window below `s`, on a run that reaches `s`, with the range of transition times at which
/// it arrives at `s` (clamped to the sweep's bound).
#[derive(Clone, Copy, Debug, Default)]
struct Cand {
    /// Its wait `w` (frames before the part leaves its clip).
    wait: u32,
    /// The earliest and latest transition times at which it arrives at the sync frame.
    earliest: u32,
    latest: u32,
    /// Its index in the part's options.
    opt: u32,
}

/// The options of one part indexed by end node: sorted by a counting sort over the range of end
/// nodes they have (a few clips of the graph, so the sort costs what the options do, not what
/// the graph does), with per end node the earliest arrival any of them allows.
#[derive(Clone, Debug, Default)]
struct EndIndex {
    /// The first end node of the range.
    lo: usize,
    /// `start[k]`: the first option (index into the part's options) ending at node `lo + k` or
    /// later, for `k` up to the range's length (where it is the number of options).
    start: Vec<u32>,
    /// Per end node of the range: the smallest `w + ⌈l / max_rate⌉` of its options, so that an
    /// option ending at `j` arrives at sync frame `s` no earlier than `key + s − j`
    /// (`u32::MAX`: no option ends there).
    key: Vec<u32>,
    /// The end node of each option being sorted.
    nodes: Vec<u32>,
}

impl EndIndex {
    /// Room for a graph of `nodes` nodes and `options` options.
    fn with_room(nodes: usize, options: usize) -> Self {
        Self {
            lo: 0,
            start: Vec::with_capacity(nodes + 2),
            key: Vec::with_capacity(nodes),
            nodes: Vec::with_capacity(options),
        }
    }

    /// Sorts `raw` into `opts` by end node (stable: waits stay increasing within a node, so the
    /// options of any end-frame range of a clip are one slice) and indexes them.
    fn sort(&mut self, g: &PartGraph, raw: &[Opt], opts: &mut Vec<Opt>, scale: &Scale) {
        let nodes = &mut self.nodes;
        nodes.clear();
        nodes.extend(raw.iter().map(|o| g.node(o.clip as usize, o.end_frame) as u32));
        let (lo, hi) = nodes.iter().fold((u32::MAX, 0), |(a, z), &n| (a.min(n), z.max(n)));
        let span = if raw.is_empty() { 0 } else { (hi - lo) as usize + 1 };
        self.lo = if raw.is_empty() { 0 } else { lo as usize };
        let (start, key) = (&mut self.start, &mut self.key);
        start.clear();
        start.resize(span + 2, 0);
        key.clear();
        key.resize(span, u32::MAX);
        for (o, &n) in raw.iter().zip(nodes.iter()) {
            let k = (n - lo) as usize;
            start[k + 2] += 1;
            key[k] = key[k].min(o.wait + scale.min_scaled(o.length));
        }
        for k in 2..span + 2 {
            start[k] += start[k - 1];
        }
        opts.clear();
        opts.resize(raw.len(), Opt { clip: 0, end_frame: 0, wait: 0, length: 0, dist: 0.0 });
        for (o, &n) in raw.iter().zip(nodes.iter()) {
            let slot = &mut start[(n - lo) as usize + 1];
            opts[*slot as usize] = *o;
            *slot += 1;
        }
        start.truncate(span + 1);
    }

    /// The first option ending at node `n` or later.
    #[inline]
    fn first(&self, n: usize) -> usize {
        match n.checked_sub(self.lo) {
            None => 0,
            Some(k) => self.start[k.min(self.start.len() - 1)] as usize,
        }
    }

    /// The earliest arrival of the options ending at node `n` (see the field).
    #[inline]
    fn key(&self, n: usize) -> u32 {
        n.checked_sub(self.lo).and_then(|k| self.key.get(k)).copied().unwrap_or(u32::MAX)
    }
}

/// The buffers a search writes: what each request needs beside a graph set's immutable tables.
/// A [`Planner`](super::Planner) owns one; a crowd of characters shares one per worker thread (see
/// [`crate::runtime::Crowd`] and [`crate::runtime::Character::swap_scratch`]), so that a
/// character holds none of its own. It grows to fit a graph set on its first search there
/// (allocating then: buffers of one entry per node) and keeps room for every graph set it has
/// served, so that it does not allocate afterwards, also when it serves characters of several
/// graph sets in turn (a crowd of BPMG and SMG characters); a clone has the same size and
/// empty contents (nothing is kept between searches).
#[derive(Debug, Default)]
pub struct Scratch {
    /// Per part: the options toward the current target behaviour, sorted by (clip, j, w).
    opts: Vec<Vec<Opt>>,
    /// Per part: the frame it may stay at, when its clip is of the target behaviour.
    stay: Vec<Option<(u32, u32)>>,
    /// The time-scaling functions of the current playback rates, tabulated.
    scale: Scale,
    /// Per part, per departure wait `w` on its current run: the fewest edges of any path from
    /// that departure into the target behaviour (`u32::MAX`: none).
    lmin: Vec<Vec<u32>>,
    stamp: Vec<u32>,
    generation: u32,
    depth: Vec<u32>,
    dsum: Vec<f32>,
    /// Per node: the transition (index into the part's edges) it was reached by, or `NO_EDGE`
    /// when reached by a successor edge.
    via: Vec<u32>,
    /// The nodes a BFS expanded, in order.
    queue: Vec<u32>,
    /// The BFS's nodes waiting by depth.
    levels: Levels,
    /// Per part: `opts[p]` indexed by end node.
    ends: Vec<EndIndex>,
    /// Per sync frame of the clip being swept: the lower bound of T (`u32::MAX`: none).
    lbs: Vec<u32>,
    /// The monotonic queue of end frames that computes `lbs`.
    lb_queue: Vec<u32>,
    /// Options as the BFS finds them, before sorting by end node.
    raw: Vec<Opt>,
    /// Per node: the BFS generation (`entry_gen`) in which it was last entered, and the index
    /// of its option in `raw`.
    entry_stamp: Vec<u32>,
    entry_at: Vec<u32>,
    entry_gen: u32,
    /// Per part: the candidates of the sync frame being swept, sorted by wait.
    slate: Vec<Vec<Cand>>,
    /// Per part: its staying frame and range of times at the sync frame being swept.
    stay_now: Vec<Option<(u32, u32, u32)>>,
    /// Per part: the slice of its slate in the box being tried.
    window: Vec<(u32, u32)>,
    /// The range of times in which every part can arrive at the sync frame being swept (the
    /// intersection of the parts' hulls; each box's common times lie in it).
    s_hull: (u32, u32),
    pub(super) cursors: Vec<(usize, u32)>,
    choice: Vec<Choice>,
    best_choice: Vec<Choice>,
    /// The parts the current search plans for (the others are neither constrained nor moved).
    pub(super) mask: PartMask,
    /// The current search's join, if any.
    join: Option<Join>,
    /// The request's landing set, copied (`landing_on` when the request has one): sync frames
    /// outside it are not swept.
    landing: Vec<u64>,
    landing_on: bool,
    /// Capacity `raw` and every `opts[p]` keep between searches.
    pub(super) retained: usize,
    /// The shape the buffers were made for: nodes per part graph, and the dwell.
    nodes: Vec<usize>,
    dwell: u32,
}

impl Clone for Scratch {
    fn clone(&self) -> Self {
        if self.nodes.is_empty() { Self::default() } else { Self::for_shape(self.nodes.clone(), self.dwell) }
    }
}

impl Scratch {
    /// Empty scratch; it grows to fit a graph set on its first search there.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Bytes of heap the buffers hold (their capacities), for memory reports.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let vv = |v: &Vec<Vec<Opt>>| v.iter().map(|x| x.capacity() * size_of::<Opt>()).sum::<usize>();
        vv(&self.opts)
            + self.stay.capacity() * size_of::<Option<(u32, u32)>>()
            + self.lmin.iter().map(|x| x.capacity() * 4).sum::<usize>()
            + (self.stamp.capacity() + self.depth.capacity() + self.via.capacity() + self.queue.capacity())
                * 4
            + self.dsum.capacity() * 4
            + self
                .ends
                .iter()
                .map(|x| (x.start.capacity() + x.key.capacity() + x.nodes.capacity()) * 4)
                .sum::<usize>()
            + (self.lbs.capacity() + self.lb_queue.capacity()) * 4
            + self.raw.capacity() * size_of::<Opt>()
            + (self.entry_stamp.capacity() + self.entry_at.capacity()) * 4
            + self.slate.iter().map(|x| x.capacity() * size_of::<Cand>()).sum::<usize>()
            + self.stay_now.capacity() * size_of::<Option<(u32, u32, u32)>>()
            + self.window.capacity() * size_of::<(u32, u32)>()
            + self.levels.heap_bytes()
    }
}

/// Nodes each depth bucket of the BFS keeps room for between searches (a level of a search
/// on the CMU clips or the generated set holds well under this; a larger one grows its bucket
/// for its own duration).
const LEVEL_ROOM: usize = 256;

/// Candidates per part each sync frame's slate keeps room for between searches.
const SLATE_ROOM: usize = 1024;

/// Bounds of [`Planner::retained_options`](super::Planner::retained_options): at least this many options per part…
const RETAINED_MIN: usize = 1024;
/// …and at most this many (20 bytes each), however large the graphs.
const RETAINED_MAX: usize = 16 * 1024;

const NO_EDGE: u32 = u32::MAX;

impl Scratch {
    /// Plans `request` with `tables` (made for `graphs`, with the dwell of `config`) into `out`,
    /// its part entries laid out as `layout` says; the inputs are checked by the caller.
    pub(crate) fn plan_into(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        request: &PlanRequest<'_>,
        config: &SearchConfig,
        out: &mut TransitionPlan,
        layout: PlanLayout,
    ) -> Result<PlanCost, SearchError> {
        self.plan_found(tables, graphs, request, config, out, layout)
            .ok_or_else(|| unreachable(graphs, request.target, config))
    }

    /// [`plan_into`](Self::plan_into) without making the error: `None` when no plan reaches
    /// the behaviour (a runtime's loop and steering tries fail often and must not allocate).
    pub(crate) fn plan_found(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        request: &PlanRequest<'_>,
        config: &SearchConfig,
        out: &mut TransitionPlan,
        layout: PlanLayout,
    ) -> Option<PlanCost> {
        let PlanRequest { cursors, parts, join, target: target_behaviour, landing } = *request;
        let full = layout == PlanLayout::EveryPart;
        debug_assert!(tables.matches(graphs) && tables.dwell == config.dwell().max(1));
        self.fit(tables);
        self.mask = parts.and(PartMask::all(graphs.parts().len()));
        self.join = join;
        if let Some(l) = landing {
            self.landing.clear();
            self.landing.extend_from_slice(l.words());
            self.landing_on = true;
        }
        let cost = self.search_found(tables, graphs, cursors, target_behaviour, config);
        self.join = None;
        self.landing_on = false;
        let cost = cost?;
        out.target_behaviour = target_behaviour as u32;
        out.target_clip = cost.target_clip;
        out.sync_frame = cost.sync_frame;
        out.time = cost.time;
        out.response = cost.response;
        let len = if full { graphs.parts().len() } else { self.mask.len() };
        out.parts.resize_with(len, PartPlan::default);
        for (slot, p) in self.mask.iter().enumerate() {
            let slot = if full { p } else { slot };
            let choice = self.best_choice[p];
            let (clip, frame) = cursors[p];
            let pp = &mut out.parts[slot];
            pp.part = p as u32;
            pp.start_clip = clip as u32;
            pp.start_frame = frame;
            pp.path.clear();
            match choice {
                Choice::Stay(f) => {
                    pp.stays = true;
                    pp.wait = 0;
                    pp.origin_frame = f;
                    pp.length = cost.sync_frame - f;
                    pp.end_frame = cost.sync_frame;
                    pp.distance = 0.0;
                }
                Choice::Move(o) => {
                    pp.stays = false;
                    pp.wait = o.wait;
                    pp.origin_frame = frame + o.wait;
                    pp.length = o.length;
                    pp.end_frame = o.end_frame;
                    pp.distance = o.dist;
                    self.reconstruct(
                        tables,
                        &graphs.parts()[p],
                        p,
                        cursors[p],
                        o,
                        target_behaviour,
                        &mut pp.path,
                    );
                }
            }
            pp.scaled_length = cost.time - pp.wait - (cost.sync_frame - pp.end_frame);
        }
        Some(cost)
    }

    /// Makes the buffers fit `tables` (allocating only when they are too small for them).
    ///
    /// Grown, not replaced: the new buffers fit both the old shape and the new one, so scratch
    /// that serves several graph sets in turn allocates once for each, not at every switch.
    pub(super) fn fit(&mut self, tables: &Tables) {
        if !self.fits(tables) {
            let parts = self.nodes.len().max(tables.parts.len());
            let nodes = (0..parts)
                .map(|p| {
                    let had = self.nodes.get(p).copied().unwrap_or(0);
                    had.max(tables.parts.get(p).map_or(0, |t| t.succ.len()))
                })
                .collect();
            *self = Self::for_shape(nodes, self.dwell.max(tables.dwell));
        }
    }

    /// Whether the buffers are large enough for searches with `tables`: as many parts, as many
    /// nodes per part and as long a dwell, or more.
    pub(crate) fn fits(&self, tables: &Tables) -> bool {
        self.dwell >= tables.dwell
            && self.nodes.len() >= tables.parts.len()
            && self.nodes.iter().zip(&tables.parts).all(|(&n, t)| n >= t.succ.len())
    }

    /// Buffers for searches over part graphs of `nodes` nodes each, with paths of `dwell`.
    fn for_shape(nodes: Vec<usize>, dwell: u32) -> Self {
        let parts = nodes.len();
        let max_nodes = nodes.iter().copied().max().unwrap_or(0);
        // Twice the nodes of the largest part graph holds the options of all but the rarest
        // requests on the generated locomotion set; those grow a list for their own duration
        // (measurements: docs/tuning.md, section "Retained options").
        let retained = (2 * max_nodes).clamp(RETAINED_MIN, RETAINED_MAX);
        Self {
            opts: (0..parts).map(|_| Vec::with_capacity(retained)).collect(),
            stay: vec![None; parts],
            scale: Scale::default(),
            lmin: (0..parts).map(|_| Vec::with_capacity(super::MAX_HORIZON as usize + 1)).collect(),
            stamp: vec![0; max_nodes],
            generation: 0,
            depth: vec![0; max_nodes],
            dsum: vec![0.0; max_nodes],
            via: vec![NO_EDGE; max_nodes],
            queue: Vec::with_capacity(max_nodes),
            levels: Levels::with_room(dwell, LEVEL_ROOM),
            ends: nodes.iter().map(|&n| EndIndex::with_room(n, retained)).collect(),
            lbs: Vec::with_capacity(max_nodes),
            lb_queue: Vec::with_capacity(max_nodes),
            raw: Vec::with_capacity(retained),
            entry_stamp: vec![0; max_nodes],
            entry_at: vec![0; max_nodes],
            entry_gen: 0,
            slate: (0..parts).map(|_| Vec::with_capacity(SLATE_ROOM)).collect(),
            stay_now: vec![None; parts],
            window: vec![(0, 0); parts],
            s_hull: (0, 0),
            cursors: Vec::with_capacity(parts),
            choice: Vec::with_capacity(parts),
            best_choice: Vec::with_capacity(parts),
            mask: PartMask::all(parts),
            join: None,
            landing: Vec::new(),
            landing_on: false,
            retained,
            nodes,
            dwell,
        }
    }

    pub(super) fn search(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        cursors: &[(usize, u32)],
        target: usize,
        config: &SearchConfig,
    ) -> Result<PlanCost, SearchError> {
        self.search_found(tables, graphs, cursors, target, config)
            .ok_or_else(|| unreachable(graphs, target, config))
    }

    /// [`search`](Self::search), `None` for no plan.
    fn search_found(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        cursors: &[(usize, u32)],
        target: usize,
        config: &SearchConfig,
    ) -> Option<PlanCost> {
        let r = self.search_untrimmed(tables, graphs, cursors, target, config);
        // Give back what a large search grew beyond the retained room (the lists' contents are
        // not needed once the search has returned).
        let keep = self.retained;
        let trim = |list: &mut Vec<Opt>| {
            if list.capacity() > keep {
                list.clear();
                list.shrink_to(keep);
            }
        };
        trim(&mut self.raw);
        self.opts.iter_mut().for_each(trim);
        for e in &mut self.ends {
            if e.nodes.capacity() > keep {
                e.nodes.clear();
                e.nodes.shrink_to(keep);
            }
        }
        for slate in &mut self.slate {
            if slate.capacity() > SLATE_ROOM {
                slate.clear();
                slate.shrink_to(SLATE_ROOM);
            }
        }
        self.levels.trim(LEVEL_ROOM);
        r
    }

    fn search_untrimmed(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        cursors: &[(usize, u32)],
        target: usize,
        config: &SearchConfig,
    ) -> Option<PlanCost> {
        self.scale.prepare(config);
        // A lower bound of T from the reach tables: each part's earliest possible arrival. A part
        // with no way into the behaviour within the horizon makes the request unreachable at once.
        let mut lb = 0u32;
        for p in self.mask.iter() {
            match self.departure_bounds(tables, graphs, p, cursors[p], target, config) {
                Some(e) => lb = lb.max(e),
                None => return None,
            }
        }
        if lb > config.horizon {
            return None;
        }
        // Iterative deepening on the horizon: a search bounded by h that finds a plan has found
        // the best plan for any larger horizon too (every option of a plan with T ≤ h is within
        // h), and a short horizon explores far less. No plan is faster than `lb`.
        let mut h = lb.max(config.horizon.min(DEEPEN_FROM));
        loop {
            let bounded = SearchConfig { horizon: h, ..*config };
            if let Some(best) = self.search_bounded(tables, graphs, cursors, target, &bounded) {
                return Some(best);
            }
            if h >= config.horizon {
                return None;
            }
            h = (h + (h / 2).max(DEEPEN_STEP)).min(config.horizon);
        }
    }

    /// Fills `self.lmin[p]` (per departure wait on the part's run, the fewest edges into the
    /// target behaviour) and returns the part's earliest possible arrival: the smallest
    /// `w + ⌈lmin(w) / max_rate⌉` (0 when it may stay), `None` when no departure can reach the
    /// behaviour within the horizon.
    fn departure_bounds(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        p: usize,
        (clip, frame): (usize, u32),
        target: usize,
        config: &SearchConfig,
    ) -> Option<u32> {
        let tab = &tables.parts[p];
        let g = &graphs.parts()[p];
        let reach = &tab.reach[target];
        let lmin = &mut self.lmin[p];
        lmin.clear();
        let stays = config.allow_stay && graphs.clips()[clip].behaviour_index as usize == target;
        let mut best = if stays { Some(0) } else { None };
        let mut n = g.node(clip, frame);
        let mut w = 0u32;
        loop {
            let l_max = self.scale.max_length_after(config.horizon, w);
            if l_max == 0 {
                break;
            }
            let mut l = u32::MAX;
            for k in tab.out(n) {
                let lk = if tab.to_behaviour[k] as usize == target {
                    1
                } else {
                    1 + u32::from(reach[tab.to_node[k] as usize])
                };
                l = l.min(lk);
            }
            if l <= l_max {
                let e = w + self.scale.min_scaled(l);
                best = Some(best.map_or(e, |b: u32| b.min(e)));
            } else {
                l = u32::MAX;
            }
            lmin.push(l);
            if !tab.succ[n] {
                break;
            }
            n += 1;
            w += 1;
        }
        best
    }

    fn search_bounded(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        cursors: &[(usize, u32)],
        target: usize,
        config: &SearchConfig,
    ) -> Option<PlanCost> {
        let is_target = |clip: u32| graphs.clips()[clip as usize].behaviour_index as usize == target;
        // The time window on departures: every part waits at least its first feasible departure
        // (0 if it may stay) and at most its last, so all waits lie in [max first − Wt, min last + Wt].
        let (mut w_lo, mut w_hi) = (0u32, u32::MAX);
        let mask = self.mask;
        for (p, &(clip, _)) in cursors.iter().enumerate().filter(|(p, _)| mask.contains(*p)) {
            let stays = config.allow_stay && is_target(clip as u32);
            let feasible = |w: usize| {
                let l = self.lmin[p][w];
                l != u32::MAX && l <= self.scale.max_length_after(config.horizon, w as u32)
            };
            let n = self.lmin[p].len();
            let first = (0..n).find(|&w| feasible(w)).map(|w| w as u32);
            let last = (0..n).rev().find(|&w| feasible(w)).map(|w| w as u32);
            let (first, last) = match (stays, first, last) {
                (true, _, l) => (0, l.unwrap_or(0)),
                (false, Some(f), Some(l)) => (f, l),
                _ => return None,
            };
            w_lo = w_lo.max(first.saturating_sub(config.time_window));
            w_hi = w_hi.min(last.saturating_add(config.time_window));
        }
        for (p, g) in graphs.parts().iter().enumerate() {
            if !mask.contains(p) {
                self.stay[p] = None;
                continue;
            }
            let (clip, frame) = cursors[p];
            self.stay[p] = (config.allow_stay && is_target(clip as u32)).then_some((clip as u32, frame));
            let mut raw = std::mem::take(&mut self.raw);
            raw.clear();
            self.collect_options(&tables.parts[p], g, p, cursors[p], target, (w_lo, w_hi), config, &mut raw);
            self.ends[p].sort(g, &raw, &mut self.opts[p], &self.scale);
            self.raw = raw;
        }
        let mut best: Option<PlanCost> = None;
        for (c, info) in graphs.clips().iter().enumerate() {
            if info.behaviour_index as usize == target && self.join.is_none_or(|j| j.clip == c as u32) {
                self.sweep_clip(tables, graphs, c as u32, config, &mut best);
            }
        }
        best
    }

    /// Every option of one part: for each departure frame on its current run (waits in
    /// `w_range`) that can reach the behaviour within the horizon, a BFS from the transitions
    /// leaving it.
    #[allow(clippy::too_many_arguments)]
    fn collect_options(
        &mut self,
        tab: &PartTables,
        g: &PartGraph,
        p: usize,
        (clip, frame): (usize, u32),
        target: usize,
        (w_lo, w_hi): (u32, u32),
        config: &SearchConfig,
        opts: &mut Vec<Opt>,
    ) {
        let trans = g.transitions();
        let n0 = g.node(clip, frame);
        let last = (self.lmin[p].len() as u32).min(w_hi.saturating_add(1));
        let mut seen = std::mem::take(&mut self.entry_stamp);
        let mut at = std::mem::take(&mut self.entry_at);
        for w in w_lo..last {
            let l_max = self.scale.max_length_after(config.horizon, w);
            if l_max == 0 {
                break;
            }
            if self.lmin[p][w as usize] > l_max {
                continue;
            }
            if let Some(arrivals) = tab.profile(n0 + w as usize, target) {
                // Precomputed: the arrivals are already one per end node, sorted by length.
                for a in arrivals {
                    if a.l > l_max {
                        break;
                    }
                    let t = &trans[a.edge as usize];
                    opts.push(Opt {
                        clip: t.to_clip,
                        end_frame: t.to_frame,
                        wait: w,
                        length: a.l,
                        dist: a.dist,
                    });
                }
                continue;
            }
            self.entry_gen = self.entry_gen.wrapping_add(1);
            if self.entry_gen == 0 {
                seen.fill(0);
                self.entry_gen = 1;
            }
            let generation = self.entry_gen;
            // One option per end node and departure: the fewest edges, then the smallest
            // distance (the BFS reports entries in nondecreasing length).
            self.bfs(tab, trans, target, n0 + w as usize, l_max, |k, l, dist| {
                if tab.to_behaviour[k] as usize == target {
                    let n = tab.to_node[k] as usize;
                    if seen[n] != generation {
                        seen[n] = generation;
                        at[n] = opts.len() as u32;
                        let t = &trans[k];
                        opts.push(Opt { clip: t.to_clip, end_frame: t.to_frame, wait: w, length: l, dist });
                    } else {
                        let o = &mut opts[at[n] as usize];
                        if l < o.length || (l == o.length && dist < o.dist) {
                            o.length = l;
                            o.dist = dist;
                        }
                    }
                }
            });
        }
        self.entry_stamp = seen;
        self.entry_at = at;
    }

    /// Breadth-first search from the transitions leaving node `start`, up to paths of `l_max`
    /// edges, visiting only nodes from which the target behaviour can still be entered within
    /// `l_max` (by the reach table: the shortest depths and distances of the nodes on any path
    /// into the behaviour are unchanged). Calls `entry(k, l, dist)` for every transition `k`
    /// that ends a path of `l` edges (the shortest to the node it leaves, plus one) with summed
    /// distance `dist`.
    fn bfs(
        &mut self,
        tab: &PartTables,
        trans: &[Transition],
        target: usize,
        start: usize,
        l_max: u32,
        mut entry: impl FnMut(usize, u32, f32),
    ) {
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.generation = 1;
        }
        let reach = &tab.reach[target];
        let dwell = tab.dwell;
        self.queue.clear();
        self.levels.reset(dwell);
        for k in tab.out(start) {
            let t = &trans[k];
            entry(k, 1, t.distance);
            self.relax(reach, l_max, tab.land[k], dwell, t.distance, k as u32);
        }
        // Level by level (Dial's algorithm: edges cost 1 or the dwell), so a node is expanded
        // once, at its fewest edges, with the smallest distance at that depth.
        let mut level = 1;
        while !self.levels.is_empty() {
            let bucket = self.levels.take(level);
            for &n in &bucket {
                let n = n as usize;
                if self.depth[n] != level {
                    continue; // scheduled again at a smaller depth, and expanded there
                }
                self.queue.push(n as u32);
                if level >= l_max {
                    continue;
                }
                let s = self.dsum[n];
                if tab.succ[n] {
                    self.relax(reach, l_max, n as u32 + 1, level + 1, s, NO_EDGE);
                }
                for k in tab.out(n) {
                    let sd = s + trans[k].distance;
                    entry(k, level + 1, sd);
                    self.relax(reach, l_max, tab.land[k], level + dwell, sd, k as u32);
                }
            }
            self.levels.restore(level, bucket);
            level += 1;
        }
    }

    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn relax(&mut self, reach: &[u16], l_max: u32, n: u32, d: u32, s: f32, via: u32) {
        if n == NO_LANDING {
            return;
        }
        let n = n as usize;
        let schedule = if self.stamp[n] != self.generation {
            // No path into the behaviour within l_max passes through n: leave it unvisited.
            if d + u32::from(reach[n]) > l_max {
                return;
            }
            self.stamp[n] = self.generation;
            true
        } else if d < self.depth[n] {
            true
        } else if d == self.depth[n] && s < self.dsum[n] {
            false
        } else {
            return;
        };
        self.depth[n] = d;
        self.dsum[n] = s;
        self.via[n] = via;
        if schedule {
            self.levels.push(d, n as u32);
        }
    }

    /// Rebuilds the path of option `o` of one part.
    #[allow(clippy::too_many_arguments)]
    fn reconstruct(
        &mut self,
        tables: &Tables,
        g: &PartGraph,
        p: usize,
        (clip, frame): (usize, u32),
        o: Opt,
        target: usize,
        path: &mut Vec<Transition>,
    ) {
        let tab = &tables.parts[p];
        let trans = g.transitions();
        let start = g.node(clip, frame + o.wait);
        // The last transition and the node it leaves: the best (smallest distance) among those
        // at depth l − 1 (or the departure itself for l = 1).
        let mut last: Option<(Option<usize>, usize, f32)> = None;
        let mut consider = |from: Option<usize>, k: usize, dist: f32| {
            let t = &trans[k];
            if t.to_clip == o.clip
                && t.to_frame == o.end_frame
                && last.as_ref().is_none_or(|(_, _, d)| dist < *d)
            {
                last = Some((from, k, dist));
            }
        };
        if o.length == 1 {
            for k in tab.out(start) {
                consider(None, k, trans[k].distance);
            }
        } else {
            // Only depths up to l matter: the nodes of every path of l edges into the behaviour
            // keep their depths and distances under the reach pruning at l.
            self.bfs(tab, trans, target, start, o.length, |_, _, _| {});
            for &n in &self.queue {
                let n = n as usize;
                if self.depth[n] + 1 == o.length {
                    for k in tab.out(n) {
                        consider(Some(n), k, self.dsum[n] + trans[k].distance);
                    }
                }
            }
        }
        let Some((from, k_last, _)) = last else {
            return;
        };
        path.push(trans[k_last]);
        let mut cur = from;
        while let Some(n) = cur {
            match self.via[n] {
                NO_EDGE => cur = Some(n - 1),
                k => {
                    path.push(trans[k as usize]);
                    // A transition from the departure itself lands at depth `dwell`.
                    cur = (self.depth[n] > tab.dwell).then(|| tab.from_node[k as usize] as usize);
                }
            }
        }
        path.reverse();
    }

    /// Options of part `p` into clip `c` whose end frame lies in `[s − Wt, s]`: a range of
    /// `self.opts[p]` (sorted by end node, then wait).
    #[inline]
    fn cands(&self, g: &PartGraph, p: usize, c: u32, s: u32, wt: u32) -> std::ops::Range<usize> {
        let e = &self.ends[p];
        e.first(g.node(c as usize, s.saturating_sub(wt)))..e.first(g.node(c as usize, s) + 1)
    }

    /// Finds the best plan into clip `c`, updating `best`.
    fn sweep_clip(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        c: u32,
        config: &SearchConfig,
        best: &mut Option<PlanCost>,
    ) {
        let (h, wt) = (config.horizon, config.time_window);
        if graphs.parts().len() > 64 {
            return;
        }
        let Some((s_lo, s_hi)) = self.sync_range(tables, graphs, c, wt) else {
            return;
        };
        let (s_lo, s_hi) = match self.join {
            // T = s − frame: the sync frames of times within the horizon.
            Some(j) => (s_lo.max(j.frame), s_hi.min(j.last).min(j.frame.saturating_add(h))),
            None => (s_lo, s_hi),
        };
        if s_lo > s_hi {
            return;
        }
        self.lower_bounds(tables, graphs, c, (s_lo, s_hi), wt);
        let first_node = graphs.parts()[0].node(c as usize, 0);
        for s in s_lo..=s_hi {
            if self.join.is_some() && best.is_some() {
                // Joining, T grows with s: the first sync frame with a plan has the best.
                break;
            }
            if self.landing_on {
                let n = first_node + s as usize;
                if self.landing.get(n / 64).is_none_or(|w| w >> (n % 64) & 1 == 0) {
                    continue;
                }
            }
            let lb_all = self.lbs[(s - s_lo) as usize];
            if lb_all == u32::MAX {
                continue;
            }
            let lb_all = match self.join {
                Some(j) if lb_all > s - j.frame => continue,
                Some(j) => s - j.frame,
                None => lb_all,
            };
            if lb_all > h || best.is_some_and(|b| lb_all > b.time) {
                continue;
            }
            // Times above this cannot make a better plan.
            let bound = best.map_or(h, |b| b.time.min(h));
            let Some(waits) = self.fill_slates(tables, graphs, c, s, wt, bound) else {
                continue;
            };
            // The earliest time any box of `s` can have.
            let lb_all = match self.join {
                Some(_) => lb_all,
                None => lb_all.max(self.s_hull.0),
            };
            'boxes: for k in 0..BITS {
                let mut word = waits[k];
                while word != 0 {
                    let w0 = k as u32 * 64 + word.trailing_zeros();
                    word &= word - 1;
                    // Every part of this box waits at least w0 and then moves, so T > w0; and its
                    // response is at least w0, so once T cannot beat the best plan's (it is at
                    // least `lb_all`), neither can a later box.
                    if best.is_some_and(|b| w0 >= b.time || (lb_all >= b.time && w0 > b.response)) {
                        break 'boxes;
                    }
                    self.try_box(graphs, c, s, w0, config, best);
                }
            }
        }
    }

    /// Sync frames of clip `c` where every part has a candidate: from the latest of the parts'
    /// first end frames (or staying frame) to the earliest of their last end frames plus the
    /// window `wt` (or the end of the staying run). `None` when a part has no candidate.
    #[inline(always)]
    fn sync_range(&self, tables: &Tables, graphs: &GraphSet, c: u32, wt: u32) -> Option<(u32, u32)> {
        let frames = graphs.clips()[c as usize].frames;
        let (mut s_lo, mut s_hi) = (0u32, frames.saturating_sub(1));
        for p in self.mask.iter() {
            let g = &graphs.parts()[p];
            let e = &self.ends[p];
            let (lo, hi) = (e.first(g.node(c as usize, 0)), e.first(g.node(c as usize, frames - 1) + 1));
            let mut range: Option<(u32, u32)> = (lo < hi)
                .then(|| (self.opts[p][lo].end_frame, self.opts[p][hi - 1].end_frame.saturating_add(wt)));
            if let Some((sc, f)) = self.stay[p]
                && sc == c
            {
                let end = tables.parts[p].run_end[g.node(c as usize, f)];
                range = Some(range.map_or((f, end), |(a, z)| (a.min(f), z.max(end))));
            }
            let (a, z) = range?;
            s_lo = s_lo.max(a);
            s_hi = s_hi.min(z);
        }
        Some((s_lo, s_hi))
    }

    /// The lower bounds of T at the sync frames `s_lo..=s_hi` of clip `c`, into `self.lbs`
    /// (`u32::MAX` where a part has no way to be at `s`): per part the smallest over its
    /// candidate options (end frame `j` within the window below `s`, on a run that reaches `s`)
    /// or its staying run, the largest over the parts.
    ///
    /// An option ending at `j` arrives at `s` no earlier than `key(j) − j + s` (see
    /// [`EndIndex::key`]), so a part's bound at `s` is `s` plus the smallest `key(j) − j` over a
    /// window of end frames that only moves forward with `s` (its start is the later of
    /// `s − Wt` and the start of the run of `s`): one pass with a monotonic queue per part, in
    /// place of a scan of every candidate at every `s`.
    fn lower_bounds(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        c: u32,
        (s_lo, s_hi): (u32, u32),
        wt: u32,
    ) {
        self.lbs.clear();
        self.lbs.resize((s_hi - s_lo + 1) as usize, 0);
        for p in self.mask.iter() {
            let g = &graphs.parts()[p];
            let run_end = &tables.parts[p].run_end;
            let e = &self.ends[p];
            let base = g.node(c as usize, 0);
            let value = |j: u32| {
                let k = e.key(base + j as usize);
                (k != u32::MAX).then(|| i64::from(k) - i64::from(j))
            };
            // The end frames that may still give the window's smallest value, increasing in
            // both frame and value, from `queue[head]`.
            let queue = &mut self.lb_queue;
            queue.clear();
            let mut head = 0;
            let stay = self.stay[p].filter(|&(sc, _)| sc == c).map(|(_, f)| f);
            for j in s_lo.saturating_sub(wt)..=s_hi {
                if let Some(v) = value(j) {
                    while queue.len() > head && value(queue[queue.len() - 1]).is_some_and(|x| x >= v) {
                        queue.pop();
                    }
                    queue.push(j);
                }
                let s = j;
                if s < s_lo {
                    continue;
                }
                // Out of the window: before `s − Wt`, or on a run that ends before `s` (run ends
                // are nondecreasing along a clip, so those are the window's first frames).
                while head < queue.len()
                    && (queue[head].saturating_add(wt) < s || run_end[base + queue[head] as usize] < s)
                {
                    head += 1;
                }
                let mut lb = match queue.get(head) {
                    Some(&q) => value(q).map_or(u32::MAX, |v| (v + i64::from(s)) as u32),
                    None => u32::MAX,
                };
                if let Some(f) = stay
                    && f <= s
                    && run_end[base + f as usize] >= s
                {
                    lb = lb.min(self.scale.min_scaled(s - f));
                }
                let slot = &mut self.lbs[(s - s_lo) as usize];
                *slot = if lb == u32::MAX { u32::MAX } else { (*slot).max(lb) };
            }
        }
    }

    /// Prepares the boxes of sync frame `s` of clip `c`: per part, the candidates (end frame
    /// within the window below `s`, run reaching `s`) that can arrive by `bound`, sorted by
    /// wait, into `self.slate`, and its staying range into `self.stay_now`; into `self.s_hull`
    /// the intersection over the parts of the hull of their times at `s` (earliest to latest
    /// arrival of any candidate, whatever its wait), which holds every box's common times.
    /// Returns the earliest departures of the boxes: every distinct wait among all the
    /// candidates (those left out of the slates too), as a bit set (0 for a part that can
    /// stay); `None`, as soon as the hulls leave no common time, when no box of `s` can have a
    /// plan. On the CMU clips this rules out most sync frames of a search that finds no plan
    /// (a horizon too short), for a min and a max per candidate; the parts' time bits
    /// intersected instead of hulls cost more and gained less (docs/tuning.md, "Search sweep").
    fn fill_slates(
        &mut self,
        tables: &Tables,
        graphs: &GraphSet,
        c: u32,
        s: u32,
        wt: u32,
        bound: u32,
    ) -> Option<Bits> {
        let mut waits = [0u64; BITS];
        let mut hull = (0u32, u32::MAX);
        for p in self.mask.iter() {
            let g = &graphs.parts()[p];
            let run_end = &tables.parts[p].run_end;
            let range = self.cands(g, p, c, s, wt);
            let slate = &mut self.slate[p];
            slate.clear();
            for (k, x) in self.opts[p][range.clone()].iter().enumerate() {
                waits[x.wait as usize / 64] |= 1 << (x.wait % 64);
                if run_end[g.node(c as usize, x.end_frame)] >= s {
                    let tlo = x.wait + self.scale.min_scaled(x.length) + s - x.end_frame;
                    if tlo <= bound {
                        let thi = (x.wait + self.scale.max_scaled(x.length) + s - x.end_frame).min(bound);
                        slate.push(Cand {
                            wait: x.wait,
                            earliest: tlo,
                            latest: thi,
                            opt: (range.start + k) as u32,
                        });
                    }
                }
            }
            // By wait, and within a wait in the options' order (the order the picks break ties
            // in), so that every box is one slice.
            slate.sort_unstable_by_key(|x| (x.wait, x.opt));
            self.stay_now[p] = match self.stay[p] {
                Some((sc, f)) if sc == c => {
                    waits[0] |= 1;
                    (f <= s && tables.parts[p].run_end[g.node(c as usize, f)] >= s)
                        .then(|| (f, self.scale.min_scaled(s - f), self.scale.max_scaled(s - f)))
                }
                _ => None,
            };
            // Staying counts although only the first box has it: the hull stays a superset.
            let (lo, hi) = slate
                .iter()
                .map(|x| (x.earliest, x.latest))
                .chain(self.stay_now[p].map(|(_, lo, hi)| (lo, hi.min(bound))))
                .fold((u32::MAX, 0), |(a, z), (lo, hi)| (a.min(lo), z.max(hi)));
            hull = (hull.0.max(lo), hull.1.min(hi));
            if hull.0 > hull.1 {
                return None;
            }
        }
        if let Some(j) = self.join {
            let t = s - j.frame;
            if t < hull.0 || t > hull.1 {
                return None;
            }
        }
        self.s_hull = hull;
        Some(waits)
    }

    /// Tries the box "waits in `[w0, w0 + Wt]`, end frames in `[s − Wt, s]`, sync at `s`" on
    /// the slates of `s` ([`fill_slates`](Self::fill_slates)).
    fn try_box(
        &mut self,
        graphs: &GraphSet,
        c: u32,
        s: u32,
        w0: u32,
        config: &SearchConfig,
        best: &mut Option<PlanCost>,
    ) {
        let (h, wt) = (config.horizon, config.time_window);
        // Only a time up to the best plan's can make a better plan.
        let bound = best.map_or(h, |b| b.time.min(h));
        let w_hi = w0.saturating_add(wt);
        // The transition times at which every part can arrive at `s`, as bits: per part the
        // union of its box options' ranges, intersected over the parts (stopping at the first
        // part that leaves none).
        let mut common = [u64::MAX; BITS];
        for p in self.mask.iter() {
            let slate = &self.slate[p];
            let lo = slate.partition_point(|x| x.wait < w0);
            let hi = lo + slate[lo..].partition_point(|x| x.wait <= w_hi);
            // Staying waits nothing: only the first box has it.
            let stay = self.stay_now[p].filter(|_| w0 == 0).map(|(_, tlo, thi)| (tlo, thi));
            let mut bits = [0u64; BITS];
            for (tlo, thi) in slate[lo..hi].iter().map(|x| (x.earliest, x.latest)).chain(stay) {
                let thi = thi.min(bound);
                if tlo <= thi {
                    set_range(&mut bits, tlo, thi);
                }
            }
            let mut any = 0;
            for k in 0..BITS {
                common[k] &= bits[k];
                any |= common[k];
            }
            if any == 0 {
                return;
            }
            self.window[p] = (lo as u32, hi as u32);
        }
        let t = match self.join {
            Some(j) => {
                let t = s - j.frame;
                if !(t <= h && common[t as usize / 64] >> (t % 64) & 1 == 1) {
                    return;
                }
                t
            }
            None => match first_set(&common) {
                Some(t) => t,
                None => return,
            },
        };
        if best.is_some_and(|b| t > b.time) {
            return;
        }
        // Each part independently takes its earliest departure, then its smallest distance:
        // that minimises the response, the summed waits and the summed distance at once.
        self.choice.clear();
        let (mut resp, mut total_w, mut dist) = (u32::MAX, 0u32, 0.0f32);
        for p in 0..graphs.parts().len() {
            if !self.mask.contains(p) {
                // A place holder: plans hold no entry for a part outside the mask.
                self.choice.push(Choice::Stay(0));
                continue;
            }
            let mut pick: Option<(u32, f32, Choice)> = None;
            if let Some((f, tlo, thi)) = self.stay_now[p]
                && w0 == 0
                && tlo <= t
                && t <= thi
            {
                pick = Some((0, 0.0, Choice::Stay(f)));
            }
            let (lo, hi) = self.window[p];
            for x in &self.slate[p][lo as usize..hi as usize] {
                let o = &self.opts[p][x.opt as usize];
                if x.earliest <= t
                    && t <= x.latest
                    && pick.is_none_or(|(pw, pd, _)| (x.wait, o.dist) < (pw, pd))
                {
                    pick = Some((x.wait, o.dist, Choice::Move(*o)));
                }
            }
            let Some((pw, pd, ch)) = pick else {
                return;
            };
            resp = resp.min(pw);
            total_w += pw;
            dist += pd;
            self.choice.push(ch);
        }
        let cost = PlanCost {
            time: t,
            response: resp,
            total_wait: total_w,
            distance: dist,
            target_clip: c,
            sync_frame: s,
        };
        if best.is_none_or(|b| cost.better_than(&b)) {
            *best = Some(cost);
            std::mem::swap(&mut self.best_choice, &mut self.choice);
        }
    }
}
