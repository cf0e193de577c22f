//! Immutable per-graph-set tables of the fast search, built once per [`super::Planner`] (and
//! shared by its clones): node-indexed adjacency, run ends, and per part and behaviour a
//! reverse breadth-first search giving every node's fewest edges to enter that behaviour.
//!
//! Memory is linear in the graph: per part, a few words per node and per transition plus two
//! bytes per node and behaviour.

use std::sync::Arc;

use crate::graph::{GraphId, GraphSet, PartGraph, Transition};

use super::MAX_HORIZON;

/// A node that cannot enter the behaviour within [`MAX_HORIZON`] + 1 edges. Every real value
/// is smaller, and any value above [`MAX_HORIZON`] already rules a path out of every horizon,
/// so storing "far" as this is still a valid lower bound for the search.
pub(crate) const UNREACHED: u16 = u16::MAX;

/// One part's tables.
#[derive(Debug)]
pub(crate) struct PartTables {
    /// Per node: whether the successor edge `n → n + 1` exists.
    pub(crate) succ: Vec<bool>,
    /// Compressed rows: the transitions leaving node `n` are
    /// `graph.transitions()[out_start[n]..out_start[n + 1]]`.
    pub(crate) out_start: Vec<u32>,
    /// Per transition (in `graph.transitions()` order): its destination node.
    pub(crate) to_node: Vec<u32>,
    /// Per transition: where a path that goes on after it may take its next transition — its
    /// destination plus `dwell − 1` successor frames — or [`NO_LANDING`] when the destination's
    /// run is shorter than that.
    pub(crate) land: Vec<u32>,
    /// Per transition: its source node.
    pub(crate) from_node: Vec<u32>,
    /// Per transition: the behaviour of the clip it enters.
    pub(crate) to_behaviour: Vec<u32>,
    /// Per node: the last frame of the successor run it lies on.
    pub(crate) run_end: Vec<u32>,
    /// Per behaviour, per node: the fewest edges of a path from the node whose last edge is a
    /// transition into a clip of the behaviour ([`UNREACHED`] when none within
    /// `MAX_HORIZON + 1`).
    pub(crate) reach: Vec<Vec<u16>>,
    /// Behaviours (the stride of `prof_start`).
    behaviours: usize,
    /// The dwell of the paths (see [`super::SearchConfig::min_dwell`]), ≥ 1.
    pub(crate) dwell: u32,
    /// Arrival profiles: for departure node `n` and behaviour `b`, every way into the
    /// behaviour, `prof[prof_start[n * behaviours + b]..prof_start[n * behaviours + b + 1]]`,
    /// sorted by length. Empty for nodes without transitions or past the memory budget (see
    /// `profiled`).
    prof_start: Vec<u32>,
    prof: Vec<Arrival>,
    /// Per node: whether its profile was computed (else the search runs its BFS).
    profiled: Vec<bool>,
}

/// One way into a behaviour from a departure: the shortest path (fewest edges, then smallest
/// summed distance) that starts with a transition at the departure node and ends with the
/// transition into the end node of `edge`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Arrival {
    /// Index of the last transition (into `graph.transitions()`); it gives the end clip and frame.
    pub(crate) edge: u32,
    /// Edges of the path.
    pub(crate) l: u32,
    /// Summed distance of the path's transitions.
    pub(crate) dist: f32,
}

impl PartTables {
    /// The transitions leaving node `n`, as a range of indices into `graph.transitions()`.
    #[inline]
    pub(crate) fn out(&self, n: usize) -> std::ops::Range<usize> {
        self.out_start[n] as usize..self.out_start[n + 1] as usize
    }

    /// The arrival profile of departure node `n` into behaviour `b` (sorted by length), or
    /// `None` when it was not precomputed.
    #[inline]
    pub(crate) fn profile(&self, n: usize, b: usize) -> Option<&[Arrival]> {
        if !self.profiled[n] {
            return None;
        }
        let k = n * self.behaviours + b;
        Some(&self.prof[self.prof_start[k] as usize..self.prof_start[k + 1] as usize])
    }
}

/// A transition after which no path can go on within the dwell (see [`PartTables::land`]).
pub(crate) const NO_LANDING: u32 = u32::MAX;

/// The tables of every part, with the identity of the graph set they were made for (the default
/// is empty and matches no graph set).
#[derive(Debug, Default)]
pub(crate) struct Tables {
    /// The graph set the tables were made for.
    graph: Option<GraphId>,
    /// The dwell the landings and profiles were made for.
    pub(crate) dwell: u32,
    pub(crate) parts: Vec<PartTables>,
}

/// Nodes waiting to be expanded, by depth: a shortest-path search on edges that cost 1 (a
/// successor, a path's last transition) or `dwell` (a transition the path goes on from), kept
/// as `dwell + 1` buckets (Dial's algorithm). With `dwell = 1` it visits nodes in exactly the
/// order of a FIFO breadth-first search.
#[derive(Clone, Debug, Default)]
pub(crate) struct Levels {
    ring: Vec<Vec<u32>>,
    pending: usize,
}

impl Levels {
    /// Buckets for edges of at most `dwell` frames, each with room for `room` nodes.
    pub(crate) fn with_room(dwell: u32, room: usize) -> Self {
        Self { ring: (0..=dwell).map(|_| Vec::with_capacity(room)).collect(), pending: 0 }
    }

    /// Bytes of heap the buckets hold.
    pub(crate) fn heap_bytes(&self) -> usize {
        self.ring.capacity() * std::mem::size_of::<Vec<u32>>()
            + self.ring.iter().map(|b| b.capacity() * 4).sum::<usize>()
    }

    /// Gives back what a large search grew beyond `room` nodes per bucket (the buckets are
    /// empty between searches), so a planner's heap does not creep up.
    pub(crate) fn trim(&mut self, room: usize) {
        for b in &mut self.ring {
            if b.capacity() > room {
                b.clear();
                b.shrink_to(room);
            }
        }
    }

    /// Empties the buckets, for edges of at most `dwell` frames.
    pub(crate) fn reset(&mut self, dwell: u32) {
        self.ring.resize_with(dwell as usize + 1, Vec::new);
        self.ring.truncate(dwell as usize + 1);
        self.ring.iter_mut().for_each(Vec::clear);
        self.pending = 0;
    }

    /// Schedules node `n` at `depth`.
    #[inline]
    pub(crate) fn push(&mut self, depth: u32, n: u32) {
        let k = depth as usize % self.ring.len();
        self.ring[k].push(n);
        self.pending += 1;
    }

    /// Whether any node is scheduled.
    #[inline]
    pub(crate) fn is_empty(&self) -> bool {
        self.pending == 0
    }

    /// Takes the bucket of `depth` (give it back with [`restore`](Self::restore)).
    #[inline]
    pub(crate) fn take(&mut self, depth: u32) -> Vec<u32> {
        let k = depth as usize % self.ring.len();
        let b = std::mem::take(&mut self.ring[k]);
        self.pending -= b.len();
        b
    }

    /// Gives back an emptied bucket's buffer.
    #[inline]
    pub(crate) fn restore(&mut self, depth: u32, mut bucket: Vec<u32>) {
        bucket.clear();
        let k = depth as usize % self.ring.len();
        if self.ring[k].is_empty() {
            self.ring[k] = bucket;
        }
    }
}

impl Tables {
    /// Builds the tables of `graphs`.
    pub(crate) fn new(graphs: &GraphSet, dwell: u32) -> Arc<Self> {
        Self::with_budget(graphs, dwell, PROFILE_ENTRIES_MAX, PROFILE_VISITS_MAX)
    }

    /// Builds the tables of `graphs` for paths with `dwell` (≥ 1), keeping arrival profiles
    /// only within the budget (arrivals per part, BFS node visits per part).
    pub(crate) fn with_budget(
        graphs: &GraphSet,
        dwell: u32,
        entries_max: usize,
        visits_max: usize,
    ) -> Arc<Self> {
        let behaviour_of: Vec<u32> = graphs.clips().iter().map(|c| c.behaviour_index).collect();
        let budget = (entries_max, visits_max);
        let dwell = dwell.max(1);
        let parts = graphs
            .parts()
            .iter()
            .map(|g| part_tables(g, &behaviour_of, graphs.behaviours().len(), dwell, budget))
            .collect();
        Arc::new(Self { graph: Some(graphs.id()), dwell, parts })
    }

    /// Whether the tables were made for `graphs` (by its identity: a graph set cannot change
    /// once made, and a clone keeps the identity of its original).
    pub(crate) fn matches(&self, graphs: &GraphSet) -> bool {
        self.graph == Some(graphs.id())
    }
}

fn part_tables(
    g: &PartGraph,
    behaviour_of: &[u32],
    behaviours: usize,
    dwell: u32,
    budget: (usize, usize),
) -> PartTables {
    let nodes = g.node_count();
    let mut succ = vec![false; nodes];
    for c in 0..g.clip_count() {
        for f in 0..g.clip_frames(c) {
            succ[g.node(c, f)] = g.has_successor(c, f);
        }
    }
    let trans = g.transitions();
    let from_node: Vec<u32> =
        trans.iter().map(|t| g.node(t.from_clip as usize, t.from_frame) as u32).collect();
    let to_node: Vec<u32> = trans.iter().map(|t| g.node(t.to_clip as usize, t.to_frame) as u32).collect();
    let to_behaviour: Vec<u32> = trans.iter().map(|t| behaviour_of[t.to_clip as usize]).collect();
    let run_end = run_ends(g);
    let land: Vec<u32> = trans
        .iter()
        .zip(&to_node)
        .map(|(t, &n)| {
            let last = t.to_frame + (dwell - 1);
            if run_end[n as usize] >= last { n + (dwell - 1) } else { NO_LANDING }
        })
        .collect();
    // `transitions()` is sorted by source node, so the rows are prefix sums of the counts.
    let out_start = row_starts(nodes, &from_node);
    let reach = reach_tables(&succ, &from_node, &to_node, &to_behaviour, behaviours);
    let mut t = PartTables {
        succ,
        out_start,
        to_node,
        land,
        from_node,
        to_behaviour,
        run_end,
        reach,
        behaviours,
        dwell,
        prof_start: Vec::new(),
        prof: Vec::new(),
        profiled: vec![false; nodes],
    };
    profiles(&mut t, g, budget);
    t
}

/// Compressed-row starts over `nodes` nodes for edges keyed by `node_of_edge` (the counts per
/// node, as prefix sums): the edges of node `n` are `starts[n]..starts[n + 1]` once they are
/// ordered by that node.
fn row_starts(nodes: usize, node_of_edge: &[u32]) -> Vec<u32> {
    let mut starts = vec![0u32; nodes + 1];
    for &n in node_of_edge {
        starts[n as usize + 1] += 1;
    }
    for n in 0..nodes {
        starts[n + 1] += starts[n];
    }
    starts
}

/// [`PartTables::reach`]: per behaviour, a reverse breadth-first search from the sources of
/// the transitions into it, along reversed successor and transition edges, up to
/// `MAX_HORIZON + 1` edges.
fn reach_tables(
    succ: &[bool],
    from_node: &[u32],
    to_node: &[u32],
    to_behaviour: &[u32],
    behaviours: usize,
) -> Vec<Vec<u16>> {
    let nodes = succ.len();
    // Reverse rows: the sources of the transitions entering each node.
    let in_start = row_starts(nodes, to_node);
    let mut fill = in_start.clone();
    let mut in_from = vec![0u32; to_node.len()];
    for (k, &n) in to_node.iter().enumerate() {
        in_from[fill[n as usize] as usize] = from_node[k];
        fill[n as usize] += 1;
    }
    let mut queue = Vec::with_capacity(nodes);
    (0..behaviours)
        .map(|b| {
            let mut h = vec![UNREACHED; nodes];
            queue.clear();
            // Every source of an entry is one edge (the entry) from the behaviour.
            for (k, &tb) in to_behaviour.iter().enumerate() {
                let n = from_node[k] as usize;
                if tb as usize == b && h[n] == UNREACHED {
                    h[n] = 1;
                    queue.push(n as u32);
                }
            }
            let mut head = 0;
            while head < queue.len() {
                let n = queue[head] as usize;
                head += 1;
                let v = h[n] + 1;
                if u32::from(v) > MAX_HORIZON + 1 {
                    continue;
                }
                if n > 0 && succ[n - 1] && h[n - 1] == UNREACHED {
                    h[n - 1] = v;
                    queue.push(n as u32 - 1);
                }
                for &m in &in_from[in_start[n] as usize..in_start[n + 1] as usize] {
                    if h[m as usize] == UNREACHED {
                        h[m as usize] = v;
                        queue.push(m);
                    }
                }
            }
            h
        })
        .collect()
}

/// Most arrivals kept per part (12 bytes each), and most BFS node visits spent building them:
/// profiles are quadratic in the graph, so large graphs keep them only for their first
/// departure nodes and search the others on the fly.
const PROFILE_ENTRIES_MAX: usize = 1 << 21;
const PROFILE_VISITS_MAX: usize = 1 << 25;

/// Fills the arrival profiles of every departure node (a node with transitions), one full BFS
/// each, within the budgets.
fn profiles(t: &mut PartTables, g: &PartGraph, (entries_max, visits_max): (usize, usize)) {
    let nodes = t.succ.len();
    let b_count = t.behaviours;
    t.prof_start = vec![0; nodes * b_count + 1];
    let mut bfs = ProfileSearch::new(nodes, b_count);
    let mut visits = 0usize;
    for n in 0..nodes {
        let k_at = n * b_count;
        let start = t.prof.len() as u32;
        for b in 0..b_count {
            t.prof_start[k_at + b] = start;
        }
        t.prof_start[k_at + b_count] = start;
        if t.out(n).is_empty() {
            t.profiled[n] = true;
            continue;
        }
        if visits >= visits_max || t.prof.len() >= entries_max {
            continue;
        }
        visits += bfs.run(t, g.transitions(), n) + 1;
        for (b, arrivals) in bfs.by_behaviour(t).iter_mut().enumerate() {
            // By length; ties keep the BFS order (stable).
            arrivals.sort_by_key(|a| a.l);
            t.prof.extend_from_slice(arrivals);
            t.prof_start[k_at + b + 1] = t.prof.len() as u32;
        }
        t.profiled[n] = true;
    }
    t.prof.shrink_to_fit();
}

/// The buffers of the profile BFS, reused for every departure node: the BFS of the fast search
/// without any bound (shortest depths, then smallest sums), keeping per end node the best
/// arrival.
struct ProfileSearch {
    depth: Vec<u32>,
    dsum: Vec<f32>,
    /// Per end node: its arrival in the current BFS (index into `found`), or u32::MAX.
    found_at: Vec<u32>,
    found: Vec<Arrival>,
    /// Expanded nodes, in order (to reset `depth` after each search).
    queue: Vec<u32>,
    levels: Levels,
    per_b: Vec<Vec<Arrival>>,
}

impl ProfileSearch {
    fn new(nodes: usize, behaviours: usize) -> Self {
        Self {
            depth: vec![u32::MAX; nodes],
            dsum: vec![0f32; nodes],
            found_at: vec![u32::MAX; nodes],
            found: Vec::new(),
            queue: Vec::with_capacity(nodes),
            levels: Levels::default(),
            per_b: vec![Vec::new(); behaviours],
        }
    }

    /// The BFS from departure node `n` into `found`; returns the nodes it expanded (and leaves
    /// `depth` reset for the next one).
    fn run(&mut self, t: &PartTables, trans: &[Transition], n: usize) -> usize {
        self.found.clear();
        self.queue.clear();
        self.levels.reset(t.dwell);
        for k in t.out(n) {
            self.enter(t, k, 1, trans[k].distance);
            self.relax(t.land[k], t.dwell, trans[k].distance);
        }
        let mut level = 1;
        while !self.levels.is_empty() {
            let bucket = self.levels.take(level);
            for &m in &bucket {
                let m = m as usize;
                if self.depth[m] != level {
                    continue; // scheduled again at a smaller depth, and expanded there
                }
                self.queue.push(m as u32);
                let s = self.dsum[m];
                if t.succ[m] {
                    self.relax(m as u32 + 1, level + 1, s);
                }
                for k in t.out(m) {
                    let sd = s + trans[k].distance;
                    self.enter(t, k, level + 1, sd);
                    self.relax(t.land[k], level + t.dwell, sd);
                }
            }
            self.levels.restore(level, bucket);
            level += 1;
        }
        for &m in &self.queue {
            self.depth[m as usize] = u32::MAX;
        }
        self.queue.len()
    }

    /// Records reaching the end node of transition `k` with `l` edges and summed distance
    /// `dist`, where that beats the arrival found so far (fewer edges, then a smaller sum).
    #[inline]
    fn enter(&mut self, t: &PartTables, k: usize, l: u32, dist: f32) {
        let e = t.to_node[k] as usize;
        match self.found_at[e] {
            u32::MAX => {
                self.found_at[e] = self.found.len() as u32;
                self.found.push(Arrival { edge: k as u32, l, dist });
            }
            i => {
                let a = &mut self.found[i as usize];
                if l < a.l || (l == a.l && dist < a.dist) {
                    *a = Arrival { edge: k as u32, l, dist };
                }
            }
        }
    }

    /// Schedules node `m` at depth `d` with sum `s`: shortest depths first (a node's depth
    /// only falls until its level is expanded), then the smallest sums at equal depth.
    #[inline]
    fn relax(&mut self, m: u32, d: u32, s: f32) {
        if m == NO_LANDING {
            return;
        }
        let m = m as usize;
        if d < self.depth[m] {
            self.depth[m] = d;
            self.dsum[m] = s;
            self.levels.push(d, m as u32);
        } else if self.depth[m] == d && s < self.dsum[m] {
            self.dsum[m] = s;
        }
    }

    /// The arrivals of the last [`run`](Self::run) by target behaviour, in BFS order (and
    /// `found_at` reset for the next run).
    fn by_behaviour(&mut self, t: &PartTables) -> &mut [Vec<Arrival>] {
        for v in &mut self.per_b {
            v.clear();
        }
        for a in &self.found {
            self.found_at[t.to_node[a.edge as usize] as usize] = u32::MAX;
            // A clip labelled with a behaviour index past the list can never be a target.
            if let Some(v) = self.per_b.get_mut(t.to_behaviour[a.edge as usize] as usize) {
                v.push(*a);
            }
        }
        &mut self.per_b
    }
}

/// [`SearchConfig`](super::SearchConfig)'s time-scaling functions tabulated for one pair of
/// playback rates (they take a float division and a rounding each, and the search calls them
/// in its inner loops). Values past the tables fall back to the functions themselves.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scale {
    rates: (u32, u32),
    min: Vec<u32>,
    max: Vec<u32>,
    /// Per frame budget `b` (`0..=MAX_HORIZON`): the longest path that fits in `b` frames.
    len_for_budget: Vec<u32>,
    config: super::SearchConfig,
}

/// Longest table of path lengths kept (paths are at most `MAX_HORIZON × max_rate` edges).
const SCALE_TABLE_MAX: usize = 4096;

impl Scale {
    /// Makes the tables match `config`'s rates (no work when they already do).
    pub(crate) fn prepare(&mut self, config: &super::SearchConfig) {
        let rates = (config.min_rate.to_bits(), config.max_rate.to_bits());
        if rates == self.rates && !self.len_for_budget.is_empty() {
            return;
        }
        let base = super::SearchConfig { horizon: MAX_HORIZON, ..*config };
        let longest = (base.max_length_after(0) as usize + 1).min(SCALE_TABLE_MAX);
        self.rates = rates;
        self.config = base;
        self.min = (0..longest as u32).map(|l| base.min_scaled(l)).collect();
        self.max = (0..longest as u32).map(|l| base.max_scaled(l)).collect();
        self.len_for_budget = (0..=MAX_HORIZON)
            .map(|b| super::SearchConfig { horizon: b, ..base }.max_length_after(0))
            .collect();
    }

    /// [`SearchConfig::min_scaled`](super::SearchConfig::min_scaled).
    #[inline]
    pub(crate) fn min_scaled(&self, l: u32) -> u32 {
        match self.min.get(l as usize) {
            Some(&v) => v,
            None => self.config.min_scaled(l),
        }
    }

    /// [`SearchConfig::max_scaled`](super::SearchConfig::max_scaled).
    #[inline]
    pub(crate) fn max_scaled(&self, l: u32) -> u32 {
        match self.max.get(l as usize) {
            Some(&v) => v,
            None => self.config.max_scaled(l),
        }
    }

    /// [`SearchConfig::max_length_after`](super::SearchConfig::max_length_after) for horizon
    /// `horizon` (at most [`MAX_HORIZON`]).
    #[inline]
    pub(crate) fn max_length_after(&self, horizon: u32, w: u32) -> u32 {
        self.len_for_budget.get(horizon.saturating_sub(w) as usize).copied().unwrap_or(0)
    }
}

/// Per node: the last frame of the successor run it lies on (its own frame when it has no
/// successor or is outside the component).
pub(crate) fn run_ends(g: &PartGraph) -> Vec<u32> {
    let mut out = vec![0u32; g.node_count()];
    for c in 0..g.clip_count() {
        let frames = g.clip_frames(c);
        let mut end = frames.saturating_sub(1);
        for f in (0..frames).rev() {
            if !g.has_successor(c, f) {
                end = f;
            }
            out[g.node(c, f)] = end;
        }
    }
    out
}
