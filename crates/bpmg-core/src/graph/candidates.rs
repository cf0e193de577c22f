//! Transition candidates: local minima of a part's window distance under the threshold.
//!
//! The rule (the same for the fast and the reference path):
//!
//! - a cell `(a, i; b, j)` is a window start pair with `i + W < frames(a)` and `j + W <
//!   frames(b)` (the blend after the jump needs W frames on both sides);
//! - it is a candidate when `D < threshold` and it is the smallest cell of the square
//!   neighbourhood `|i' − i| ≤ r, |j' − j| ≤ r` (cells outside the grid are absent), ties
//!   broken by `(i, j)` order so that a flat valley yields one candidate (its first cell)
//!   instead of none or all of them. The radius `r` is [`BuildConfig::minimum_radius`](crate::graph::BuildConfig::minimum_radius)
//!   (default `W / 2`): a 3×3 neighbourhood picks up every ripple of the noisy valley floor
//!   along a diagonal and gives several near-identical transitions a frame or two apart, while
//!   `±W/2` keeps the best match of each stretch of valley — its neighbours would blend over
//!   almost the same frames anyway;
//! - within one clip, pairs with `|i − j| < W` are never candidates (they would blend a clip
//!   into itself a few frames later), but they are still neighbours: the valley of `D = 0` on
//!   the diagonal then stops cells just outside the band from counting as minima.
//!
//! The distance is symmetric, so each unordered pair of clips is scanned once (`a ≤ b`, and for
//! `a = b` only `j ≥ i + W`); every candidate found gives two transitions, `a,i → b,j+1` and
//! `b,j → a,i+1`.

#[cfg(test)]
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use crate::distance::{Prepared, Scratch, reference, window_count, window_sums_tile};
use crate::features::PartFeatures;

/// Core rows and columns of one tile of the fast path. A tile's buffers hold about
/// `(TILE + 2r + W)²` floats (≈ 330 KiB for W = 10), small enough to stay in cache.
pub const TILE: usize = 256;

/// A matched pair of window starts, `a ≤ b` (and `i + W ≤ j` when `a = b`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// First clip.
    pub a: u32,
    /// Window start in `a`.
    pub i: u32,
    /// Second clip.
    pub b: u32,
    /// Window start in `b`.
    pub j: u32,
    /// `D(a, i; b, j)` in fractions of rest height, computed directly (f64) for the candidate.
    pub distance: f32,
}

impl Candidate {
    /// The sort key: clips, then frames.
    #[inline]
    #[must_use]
    pub fn key(&self) -> (u32, u32, u32, u32) {
        (self.a, self.i, self.b, self.j)
    }
}

/// Parameters of candidate detection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CandidateParams {
    /// Window W in frames (≥ 1).
    pub window: usize,
    /// Threshold on `D` (fractions of rest height).
    pub threshold: f32,
    /// Neighbourhood radius `r` of the local-minimum test (≥ 1).
    pub radius: usize,
}

/// Whether cell `(u, v)` of a row-major `rows × cols` grid is a local minimum of its
/// `±radius` neighbourhood, ties broken by `(u, v)` order.
#[inline]
fn is_local_min<T: PartialOrd + Copy>(
    grid: &[T],
    rows: usize,
    cols: usize,
    u: usize,
    v: usize,
    radius: usize,
) -> bool {
    let at = |x: usize, y: usize| grid[x * cols + y];
    let centre = at(u, v);
    // A smaller (or earlier equal) neighbour disqualifies the cell. Checking the ring at
    // distance 1 first lets almost every non-minimum exit after a few comparisons.
    let beats = |x: usize, y: usize| {
        let n = at(x, y);
        n < centre || (n == centre && (x, y) < (u, v))
    };
    for ring in 1..=radius {
        let (x0, x1) = (u.saturating_sub(ring), (u + ring).min(rows - 1));
        let (y0, y1) = (v.saturating_sub(ring), (v + ring).min(cols - 1));
        for x in x0..=x1 {
            let on_edge_row = x + ring == u || x == u + ring;
            if on_edge_row {
                if (y0..=y1).any(|y| beats(x, y)) {
                    return false;
                }
            } else {
                if v >= ring && beats(x, v - ring) {
                    return false;
                }
                if v + ring < cols && beats(x, v + ring) {
                    return false;
                }
            }
        }
    }
    true
}

/// One unit of work of the fast path: a tile of one clip pair of one part.
#[derive(Clone, Copy, Debug)]
struct Task {
    /// Position in [`plan`]'s order for its part (the key of a [`TileFloors`] entry).
    index: u32,
    part: usize,
    a: usize,
    b: usize,
    i0: usize,
    i1: usize,
    j0: usize,
    j1: usize,
}

fn plan(features: &[&PartFeatures], params: &CandidateParams) -> Vec<Task> {
    let w = params.window;
    let mut tasks = Vec::new();
    for (part, f) in features.iter().enumerate() {
        let clips = f.clip_count();
        let mut index = 0u32;
        for a in 0..clips {
            let ma = window_count(f.clip_frames(a), w);
            for b in a..clips {
                let mb = window_count(f.clip_frames(b), w);
                for i0 in (0..ma).step_by(TILE) {
                    let i1 = (i0 + TILE).min(ma);
                    for j0 in (0..mb).step_by(TILE) {
                        let j1 = (j0 + TILE).min(mb);
                        // Within one clip only j ≥ i + W counts; skip tiles with no such cell.
                        if a == b && j1 <= i0 + w {
                            continue;
                        }
                        tasks.push(Task { index, part, a, b, i0, i1, j0, j1 });
                        index += 1;
                    }
                }
            }
        }
    }
    tasks
}

/// Tiles of each first clip's rows of one part, before pruning (what a shard's share splits).
#[must_use]
pub fn row_tile_counts(features: &PartFeatures, params: &CandidateParams) -> Vec<usize> {
    let mut rows = vec![0; features.clip_count()];
    for t in plan(&[features], params) {
        rows[t.a] += 1;
    }
    rows
}

/// Number of tiles [`find`] scans for these parts (the `total` of its progress reports).
#[must_use]
pub fn tile_count(features: &[&PartFeatures], params: &CandidateParams) -> usize {
    plan(features, params).len()
}

/// Candidates of every part, fast path: tiles of every clip pair of every part in parallel
/// (rayon), each tile with a halo of `radius` cells so that minima at tile borders see their
/// whole neighbourhood. `progress(done, total)` is called after each tile. Result: one sorted
/// list per part.
#[cfg(test)]
#[must_use]
pub fn find(
    features: &[&PartFeatures],
    params: &CandidateParams,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Vec<Vec<Candidate>> {
    find_with(features, params, progress, Isa::best())
}

/// The instruction sets the fast path's loops are compiled for. Each gives the same bits (plain
/// adds, subtractions and comparisons; Rust never fuses them into FMAs), only faster.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Isa {
    /// The target's baseline (SSE2 on x86-64).
    Baseline,
    /// x86-64 with AVX2.
    Avx2,
    /// x86-64 with AVX-512F.
    Avx512,
}

impl Isa {
    /// The widest set this CPU has.
    pub(crate) fn best() -> Self {
        [Isa::Avx512, Isa::Avx2].into_iter().find(|isa| isa.available()).unwrap_or(Isa::Baseline)
    }

    /// Whether this CPU can run code compiled for the set.
    pub(crate) fn available(self) -> bool {
        match self {
            Isa::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }
}

/// [`find`] through the loops compiled for `isa` (which must be [`available`](Isa::available);
/// an unavailable one falls back to the baseline).
#[cfg(test)]
pub(crate) fn find_with(
    features: &[&PartFeatures],
    params: &CandidateParams,
    progress: &(dyn Fn(usize, usize) + Sync),
    isa: Isa,
) -> Vec<Vec<Candidate>> {
    let isa = if isa.available() { isa } else { Isa::Baseline };
    let prepared: Vec<Prepared> = features.par_iter().map(|f| Prepared::new(f)).collect();
    let tasks = plan(features, params);
    let done = AtomicUsize::new(0);
    let report = |_: usize| progress(done.fetch_add(1, Ordering::Relaxed) + 1, tasks.len());
    gather(features, &prepared, &tasks, params, isa, &report, None)
}

/// Scans the tiles of `tasks` in parallel and returns one sorted list per part.
/// `tile_done(part)` is called after each tile. With `floors`, each scanned tile's least core
/// window sum is recorded there (the task's index).
fn gather(
    features: &[&PartFeatures],
    prepared: &[Prepared],
    tasks: &[Task],
    params: &CandidateParams,
    isa: Isa,
    tile_done: &(dyn Fn(usize) + Sync),
    floors: Option<&TileFloors>,
) -> Vec<Vec<Candidate>> {
    // Each rayon split gathers its tiles' candidates per part; the splits are then joined into
    // one exactly sized list per part. Dense data (long periodic clips) has millions of
    // candidates, so the build holds them once plus the splits' lists, never a list per tile.
    let parts = features.len();
    let record = floors.is_some();
    // Per split: candidates per part, and each scanned tile's least sum (when recording).
    type Split = (Vec<Vec<Candidate>>, Vec<(u32, f64)>);
    let gathered: Vec<Split> = tasks
        .par_iter()
        .fold(
            || (Scratch::default(), vec![Vec::new(); parts], Vec::new()),
            |(mut scratch, mut lists, mut least), task| {
                let list = &mut lists[task.part];
                let m = tile_candidates(
                    features[task.part],
                    &prepared[task.part],
                    task,
                    params,
                    &mut scratch,
                    list,
                    isa,
                    record,
                );
                if record {
                    least.push((task.index, m));
                }
                tile_done(task.part);
                (scratch, lists, least)
            },
        )
        .map(|(_, lists, least)| (lists, least))
        .collect();
    if let Some(floors) = floors {
        for (_, least) in &gathered {
            floors.record(least);
        }
    }
    (0..parts)
        .map(|part| {
            let len = gathered.iter().map(|(lists, _)| lists[part].len()).sum();
            let mut list = Vec::with_capacity(len);
            for (lists, _) in &gathered {
                list.extend_from_slice(&lists[part]);
            }
            // Keys are unique (every cell lies in one tile), so an unstable sort gives the one
            // order without the buffer a stable sort allocates.
            list.sort_unstable_by_key(Candidate::key);
            list
        })
        .collect()
}

/// What a scan knows of each tile of one part across builds at several thresholds (the probes
/// of [`GraphBuilder::lowest_connecting`](crate::graph::GraphBuilder::lowest_connecting)): a
/// value at or below every window sum the fast path computes in the tile's core, by tile
/// (in [`plan`] order), `NaN` while unknown. A tile whose floor is at or above a threshold's
/// limit holds no candidate at that threshold, so a later probe skips it. The floors do not
/// depend on the threshold: they are the least sum of a scanned tile, or the bound of a pruned
/// one less the fast path's error.
#[derive(Debug, Default)]
pub struct TileFloors {
    floors: std::sync::Mutex<Vec<f64>>,
}

impl TileFloors {
    fn get(&self, tiles: usize) -> Vec<f64> {
        let mut f = self.floors.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if f.len() != tiles {
            *f = vec![f64::NAN; tiles];
        }
        f.clone()
    }

    fn record(&self, values: &[(u32, f64)]) {
        let mut f = self.floors.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        for &(k, v) in values {
            if let Some(x) = f.get_mut(k as usize) {
                *x = v;
            }
        }
    }
}

/// How a [`RowScanner`] decides which tiles to scan.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pruning<'m> {
    /// Skip the tiles that a lower bound ([`super::prune`]) proves hold no candidate. Off,
    /// every tile is scanned (the full grid).
    pub bounds: bool,
    /// Floors of earlier scans of the same features to reuse, and to add to.
    pub floors: Option<&'m TileFloors>,
}

/// One part's candidates, a few first clips at a time: [`rows`](Self::rows)`(a0..a1)` scans
/// the tiles of the clip pairs `(a, b ≥ a)` for `a` in `a0..a1` in parallel and returns their
/// candidates, sorted by key. The builder compacts each clip's transitions as soon as they
/// are complete, so a dense part never holds all its candidates at once. The rows together
/// give exactly [`find`]'s list.
#[derive(Debug)]
pub struct RowScanner<'f> {
    features: &'f PartFeatures,
    prepared: Prepared,
    params: CandidateParams,
    /// The tiles of each first clip that are scanned.
    rows: Vec<Vec<Task>>,
    /// The tiles of each first clip that pruning skips.
    skipped: Vec<usize>,
    floors: Option<&'f TileFloors>,
    isa: Isa,
}

impl<'f> RowScanner<'f> {
    /// Prepares `features` (centred values and norms), plans its tiles and leaves out those
    /// `pruning` proves hold no candidate.
    #[must_use]
    pub fn new(features: &'f PartFeatures, params: &CandidateParams, pruning: Pruning<'f>) -> Self {
        let prepared = Prepared::new(features);
        let tasks = plan(&[features], params);
        let keep = keep_tiles(features, &prepared, &tasks, params, pruning);
        let mut rows = vec![Vec::new(); features.clip_count()];
        let mut skipped = vec![0; features.clip_count()];
        for (task, keep) in tasks.into_iter().zip(keep) {
            if keep {
                rows[task.a].push(task);
            } else {
                skipped[task.a] += 1;
            }
        }
        Self { features, prepared, params: *params, rows, skipped, floors: pruning.floors, isa: Isa::best() }
    }

    /// Tiles of the rows of first clip `a` (`a < clip count`) that are scanned.
    #[must_use]
    pub fn row_tiles(&self, a: usize) -> usize {
        self.rows[a].len()
    }

    /// Tiles of the rows of first clip `a` that pruning skips.
    #[must_use]
    pub fn skipped_tiles(&self, a: usize) -> usize {
        self.skipped[a]
    }

    /// The candidates whose first clip lies in `clips` (within the clip count), sorted by
    /// key. `tile_done()` is called after each tile.
    #[must_use]
    pub fn rows(&self, clips: std::ops::Range<usize>, tile_done: &(dyn Fn() + Sync)) -> Vec<Candidate> {
        let tasks: Vec<Task> = self.rows[clips].iter().flatten().copied().collect();
        let report = |_: usize| tile_done();
        gather(
            &[self.features],
            std::slice::from_ref(&self.prepared),
            &tasks,
            &self.params,
            self.isa,
            &report,
            self.floors,
        )
        .pop()
        .unwrap_or_default()
    }
}

/// Whether each tile of `tasks` (one part's, in [`plan`] order) may hold a candidate: its floor
/// from an earlier scan, else its bound less the fast path's error, is below the limit. The
/// floors of newly bounded tiles are recorded. Every tile is kept when pruning is off and no
/// floor is known.
fn keep_tiles(
    f: &PartFeatures,
    p: &Prepared,
    tasks: &[Task],
    params: &CandidateParams,
    pruning: Pruning,
) -> Vec<bool> {
    let limit = f64::from(params.threshold).powi(2) * params.window as f64;
    let known = pruning.floors.map(|fl| fl.get(tasks.len()));
    let bounds = pruning.bounds.then(|| super::prune::Bounds::new(f, params.window));
    let decided: Vec<(bool, Option<f64>)> = tasks
        .par_iter()
        .map(|t| {
            if let Some(floor) = known.as_ref().map(|k| k[t.index as usize]).filter(|v| !v.is_nan()) {
                return (floor < limit, None);
            }
            let Some(bounds) = &bounds else { return (true, None) };
            let w = params.window;
            let err = super::prune::fast_path_error(
                p.largest_norm(
                    t.a,
                    t.i0.saturating_sub(params.radius)..(t.i1 + params.radius + w).min(p.clip_frames(t.a)),
                ),
                p.largest_norm(
                    t.b,
                    t.j0.saturating_sub(params.radius)..(t.j1 + params.radius + w).min(p.clip_frames(t.b)),
                ),
                p.dim(),
                w,
            );
            let floor = bounds.tile(t.a, t.i0..t.i1, t.b, t.j0..t.j1, limit + err) - err;
            // A bound that stopped early is no floor worth keeping (it is below the limit).
            (floor < limit, (floor >= limit).then_some(floor))
        })
        .collect();
    if let Some(fl) = pruning.floors {
        let found: Vec<(u32, f64)> =
            tasks.iter().zip(&decided).filter_map(|(t, (_, v))| v.map(|v| (t.index, v))).collect();
        fl.record(&found);
    }
    decided.into_iter().map(|(keep, _)| keep).collect()
}

/// Appends one tile's candidates to `out`, through the loops compiled for `isa`, which the
/// caller has checked is [`available`](Isa::available) (the same numbers on every set: see
/// [`window_sums_tile`]).
#[allow(clippy::too_many_arguments)]
fn tile_candidates(
    f: &PartFeatures,
    p: &Prepared,
    t: &Task,
    params: &CandidateParams,
    scratch: &mut Scratch,
    out: &mut Vec<Candidate>,
    isa: Isa,
    record: bool,
) -> f64 {
    match isa {
        #[cfg(target_arch = "x86_64")]
        Isa::Avx512 => {
            #[allow(unsafe_code)]
            // SAFETY: `find_with` runs this set only when the CPU has AVX-512F.
            unsafe {
                tile_candidates_avx512(f, p, t, params, scratch, out, record)
            }
        }
        #[cfg(target_arch = "x86_64")]
        Isa::Avx2 => {
            #[allow(unsafe_code)]
            // SAFETY: `find_with` runs this set only when the CPU has AVX2.
            unsafe {
                tile_candidates_avx2(f, p, t, params, scratch, out, record)
            }
        }
        _ => tile_candidates_inline(f, p, t, params, scratch, out, record),
    }
}

/// `tile_candidates_inline` compiled for a target feature (`unsafe` to call: the CPU must have
/// it).
macro_rules! compiled_for {
    ($name:ident, $feature:literal) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $feature)]
        fn $name(
            f: &PartFeatures,
            p: &Prepared,
            t: &Task,
            params: &CandidateParams,
            scratch: &mut Scratch,
            out: &mut Vec<Candidate>,
            record: bool,
        ) -> f64 {
            tile_candidates_inline(f, p, t, params, scratch, out, record)
        }
    };
}

compiled_for!(tile_candidates_avx512, "avx512f");
compiled_for!(tile_candidates_avx2, "avx2");

/// Returns, when `record`, the least window sum of the tile's core cells that may be
/// candidates (`j ≥ i + W` within one clip), else infinity.
#[inline(always)]
fn tile_candidates_inline(
    f: &PartFeatures,
    p: &Prepared,
    t: &Task,
    params: &CandidateParams,
    scratch: &mut Scratch,
    out: &mut Vec<Candidate>,
    record: bool,
) -> f64 {
    let (w, r) = (params.window, params.radius);
    let ma = window_count(p.clip_frames(t.a), w);
    let mb = window_count(p.clip_frames(t.b), w);
    let (ie0, ie1) = (t.i0.saturating_sub(r), (t.i1 + r).min(ma));
    let (je0, je1) = (t.j0.saturating_sub(r), (t.j1 + r).min(mb));
    let (rows, cols) = (ie1 - ie0, je1 - je0);
    let sums = window_sums_tile(p, t.a, ie0..ie1, t.b, je0..je1, w, scratch);
    let limit = f64::from(params.threshold).powi(2) * w as f64;
    let mut mask: Vec<u8> = Vec::with_capacity(cols);
    let mut least = f64::INFINITY;
    for i in t.i0..t.i1 {
        let u = i - ie0;
        let j_start = if t.a == t.b { t.j0.max(i + w) } else { t.j0 };
        if j_start >= t.j1 {
            continue;
        }
        let (vs, ve) = (j_start - je0, t.j1 - je0);
        if record {
            least = sums[u * cols + vs..u * cols + ve].iter().fold(least, |m, &x| m.min(x));
        }
        // Cheap necessary condition first, vectorised over the row: below the threshold and no
        // smaller cross neighbour. Most cells fail it; the survivors get the full test. Border
        // cells of the grid (a side without neighbours) always get the full test.
        mask.clear();
        mask.resize(ve - vs, 1);
        if u > 0 && u + 1 < rows {
            let (lo, hi) = (vs.max(1), ve.min(cols - 1));
            if lo < hi {
                let row = &sums[u * cols..(u + 1) * cols];
                let up = &sums[(u - 1) * cols..u * cols];
                let down = &sums[(u + 1) * cols..(u + 2) * cols];
                let cells = row[lo..hi].iter().zip(&row[lo - 1..hi - 1]).zip(&row[lo + 1..hi + 1]);
                let cross = up[lo..hi].iter().zip(&down[lo..hi]);
                for (m, (((c, l), r), (p, q))) in mask[lo - vs..hi - vs].iter_mut().zip(cells.zip(cross)) {
                    *m = u8::from((*c < limit) & (c <= l) & (c <= r) & (c <= p) & (c <= q));
                }
            }
        }
        // Survivors are sparse: skip the mask eight cells at a time.
        for (c, chunk) in mask.chunks(8).enumerate() {
            let word = match <[u8; 8]>::try_from(chunk) {
                Ok(bytes) => u64::from_ne_bytes(bytes),
                Err(_) => chunk.iter().fold(0, |acc, &m| acc | u64::from(m)),
            };
            if word == 0 {
                continue;
            }
            for (k, _) in chunk.iter().enumerate().filter(|(_, m)| **m != 0) {
                let k = 8 * c + k;
                let (v, j) = (vs + k, j_start + k);
                if sums[u * cols + v] < limit && is_local_min(sums, rows, cols, u, v, r) {
                    out.push(Candidate {
                        a: t.a as u32,
                        i: i as u32,
                        b: t.b as u32,
                        j: j as u32,
                        distance: f.window_distance(t.a, i, t.b, j, w) as f32,
                    });
                }
            }
        }
    }
    least
}

/// Candidates of every part through the reference path: the whole grid of every clip pair by
/// direct summation ([`reference::window_sums_grid`]), then the same minimum rule. O(N² · W ·
/// dim) time and O(N²) memory per clip pair: for tests and benches only.
#[must_use]
pub fn find_reference(features: &[&PartFeatures], params: &CandidateParams) -> Vec<Vec<Candidate>> {
    let w = params.window;
    let limit = f64::from(params.threshold).powi(2) * w as f64;
    features
        .iter()
        .map(|f| {
            let mut out = Vec::new();
            for a in 0..f.clip_count() {
                for b in a..f.clip_count() {
                    let (ma, mb) = (window_count(f.clip_frames(a), w), window_count(f.clip_frames(b), w));
                    if ma == 0 || mb == 0 {
                        continue;
                    }
                    let grid = reference::window_sums_grid(f, a, b, w);
                    for i in 0..ma {
                        let j_start = if a == b { i + w } else { 0 };
                        for j in j_start..mb {
                            if grid[i * mb + j] < limit && is_local_min(&grid, ma, mb, i, j, params.radius) {
                                out.push(Candidate {
                                    a: a as u32,
                                    i: i as u32,
                                    b: b as u32,
                                    j: j as u32,
                                    distance: (grid[i * mb + j] / w as f64).sqrt() as f32,
                                });
                            }
                        }
                    }
                }
            }
            out.sort_by_key(Candidate::key);
            out
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every instruction set this CPU has finds exactly the baseline's candidates (same cells,
    /// same distances) on the generated locomotion set, for every part and the whole body.
    #[test]
    fn every_instruction_set_gives_the_same_candidates() {
        use crate::generate::{GenerateConfig, generate_locomotion};
        use crate::graph::BuildConfig;
        let set = generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).unwrap();
        let config = BuildConfig { threshold: 0.3, ..BuildConfig::default() };
        let features = crate::graph::fixtures::paper_and_whole_features(&set, &config);
        let refs: Vec<&PartFeatures> = features.iter().collect();
        for radius in [1, 5] {
            let params = CandidateParams { window: config.window, threshold: config.threshold, radius };
            let baseline = find_with(&refs, &params, &|_, _| {}, Isa::Baseline);
            assert!(baseline.iter().all(|list| !list.is_empty()), "every part has candidates");
            for isa in [Isa::Avx2, Isa::Avx512] {
                if isa.available() {
                    assert_eq!(
                        find_with(&refs, &params, &|_, _| {}, isa),
                        baseline,
                        "{isa:?}, radius {radius}"
                    );
                } else {
                    eprintln!("{isa:?} not available on this CPU: not compared");
                }
            }
        }
    }

    /// A grid with known minima: a bowl of value (x−3)² + (y−4)² plus a separate dip at (8, 1),
    /// and a flat plateau row.
    #[test]
    fn local_minimum_rule() {
        let (rows, cols) = (10, 9);
        let mut g = vec![0.0f64; rows * cols];
        for x in 0..rows {
            for y in 0..cols {
                g[x * cols + y] = ((x as f64 - 3.0).powi(2) + (y as f64 - 4.0).powi(2)).min(20.0);
            }
        }
        g[8 * cols + 1] = 1.0;
        let minima = |r: usize| -> Vec<(usize, usize)> {
            (0..rows)
                .flat_map(|x| (0..cols).map(move |y| (x, y)))
                .filter(|&(x, y)| is_local_min(&g, rows, cols, x, y, r))
                .collect()
        };
        assert_eq!(minima(1), vec![(3, 4), (8, 1)]);
        // Radius 5 reaches from (8,1) to the bowl, whose centre (0) is smaller.
        assert_eq!(minima(5), vec![(3, 4)]);
        // A flat grid: ties go to the earliest cell, so a plateau gives exactly one minimum.
        let flat = vec![1.0f32; 4 * 4];
        let m: Vec<_> = (0..4)
            .flat_map(|x| (0..4).map(move |y| (x, y)))
            .filter(|&(x, y)| is_local_min(&flat, 4, 4, x, y, 1))
            .collect();
        assert_eq!(m, vec![(0, 0)]);
    }
}
