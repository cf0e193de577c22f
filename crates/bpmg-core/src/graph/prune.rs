//! Exact pruning of the window-distance grid: lower bounds that prove a whole tile of the fast
//! path holds no cell below the threshold, so that its scan can be skipped without changing a
//! single candidate.
//!
//! The bound. Let `V` be an orthonormal basis of a few (`COMPONENTS`) principal directions of
//! a part's frame features. Projecting onto it never lengthens a vector, so for windows `i` of
//! clip `a` and `j` of clip `b`
//!
//! ```text
//! S(i, j) = Σ_{k<W} |x_{i+k} − y_{j+k}|²  ≥  Σ_{k<W} Σ_c (z_{i+k,c} − z_{j+k,c})²,   z = Vᵀ(x − mean).
//! ```
//!
//! For a block of [`BLOCK`] consecutive window starts the projections of its `k`-th frames lie
//! in a box (per `k` and component, the least and largest value), and the distance between two
//! boxes bounds every pair of the blocks' windows from below. A tile (256 × 256 window starts)
//! is skipped when every pair of its row and column blocks is bounded above the threshold by
//! more than the fast path's rounding error ([`fast_path_error`]): its cells are then at or
//! above the threshold in the fast path too, so none is a candidate. (Cells outside a tile's
//! core only serve as neighbours of the local-minimum test, and a neighbour at or above the
//! threshold never beats a cell below it, so skipping never changes another tile's result.)
//!
//! Everything is computed in f64 and the boxes are rounded outward to f32, so the bound is a
//! true lower bound; the skip test leaves a further relative margin of [`BOUND_MARGIN`].

use crate::features::PartFeatures;

/// Window starts per block of the bound: the boxes of short blocks are tight (a block spans an
/// eighth of a walking cycle), and a tile holds 32 × 32 block pairs, checked in a few
/// microseconds against the scan's hundreds.
pub const BLOCK: usize = 8;

/// Principal components the bound projects on.
pub const COMPONENTS: usize = 6;

/// Relative margin under which a bound does not prune (it covers the f32 sums of the check).
pub const BOUND_MARGIN: f64 = 1e-4;

/// Frames sampled (at most, evenly) to estimate the principal directions: the basis only needs
/// to be orthonormal for the bound to hold; the sample only decides how tight it is.
const PCA_SAMPLE_VALUES: usize = 1 << 20;

/// Subspace iterations of the principal directions.
const PCA_ITERATIONS: usize = 24;

/// The boxes of one part's window blocks.
#[derive(Clone, Debug)]
pub struct Bounds {
    /// Components (≤ [`COMPONENTS`], ≤ the feature dimension).
    q: usize,
    window: usize,
    /// First block of each clip (and the total at the end).
    clip_blocks: Vec<usize>,
    /// Per block, `window × q` least values then `window × q` largest values.
    boxes: Vec<f32>,
}

impl Bounds {
    /// The boxes of every block of `BLOCK` window starts of every clip of `features`.
    #[must_use]
    pub fn new(features: &PartFeatures, window: usize) -> Self {
        let (basis, mean) = principal_directions(features, COMPONENTS);
        let q = basis.len();
        let mut clip_blocks = vec![0];
        let mut boxes = Vec::new();
        let stride = 2 * window * q;
        for c in 0..features.clip_count() {
            let m = features.clip_frames(c).saturating_sub(window);
            let blocks = m.div_ceil(BLOCK);
            clip_blocks.push(clip_blocks[c] + blocks);
            if q == 0 {
                continue;
            }
            // The projections of every frame of the clip, in f64.
            let frames = features.clip_frames(c);
            let mut z = vec![0.0f64; frames * q];
            for f in 0..frames {
                let row = features.frame(c, f);
                for (k, v) in basis.iter().enumerate() {
                    z[f * q + k] =
                        v.iter().zip(row).zip(&mean).map(|((v, x), m)| v * (f64::from(*x) - m)).sum();
                }
            }
            let start = boxes.len();
            boxes.resize(start + blocks * stride, 0.0);
            for b in 0..blocks {
                let out = &mut boxes[start + b * stride..start + (b + 1) * stride];
                let (lo, hi) = out.split_at_mut(window * q);
                for k in 0..window {
                    for comp in 0..q {
                        let (mut l, mut h) = (f64::INFINITY, f64::NEG_INFINITY);
                        for i in b * BLOCK..((b + 1) * BLOCK).min(m) {
                            let v = z[(i + k) * q + comp];
                            l = l.min(v);
                            h = h.max(v);
                        }
                        lo[k * q + comp] = round_down(l);
                        hi[k * q + comp] = round_up(h);
                    }
                }
            }
        }
        Self { q, window, clip_blocks, boxes }
    }

    /// A lower bound on `S(i, j)` over the window starts `i` of block `ra` of clip `a` and `j`
    /// of block `cb` of clip `b` (both within their clips' block counts).
    #[inline]
    fn pair(&self, a: usize, ra: usize, b: usize, cb: usize) -> f64 {
        let n = self.window * self.q;
        if n == 0 {
            return 0.0;
        }
        let stride = 2 * n;
        let x = &self.boxes[(self.clip_blocks[a] + ra) * stride..][..stride];
        let y = &self.boxes[(self.clip_blocks[b] + cb) * stride..][..stride];
        let (xl, xh) = x.split_at(n);
        let (yl, yh) = y.split_at(n);
        let mut s = 0.0f32;
        for k in 0..n {
            let g = (yl[k] - xh[k]).max(xl[k] - yh[k]).max(0.0);
            s += g * g;
        }
        f64::from(s) * (1.0 - BOUND_MARGIN)
    }

    /// The least bound over the block pairs of the tile of window starts `rows` of clip `a` and
    /// `cols` of clip `b` (tile cores start at multiples of [`BLOCK`]), leaving out pairs whose
    /// every cell lies in the band `j < i + W` of a clip with itself (never candidates). Stops
    /// early, with a value below `stop`, once one pair is bounded below `stop`.
    #[must_use]
    pub fn tile(
        &self,
        a: usize,
        rows: std::ops::Range<usize>,
        b: usize,
        cols: std::ops::Range<usize>,
        stop: f64,
    ) -> f64 {
        debug_assert!(rows.start.is_multiple_of(BLOCK) && cols.start.is_multiple_of(BLOCK));
        let mut least = f64::INFINITY;
        for ra in rows.start / BLOCK..rows.end.div_ceil(BLOCK) {
            let r0 = ra * BLOCK;
            for cb in cols.start / BLOCK..cols.end.div_ceil(BLOCK) {
                let c1 = ((cb + 1) * BLOCK).min(cols.end);
                if a == b && c1 <= r0 + self.window {
                    continue;
                }
                least = least.min(self.pair(a, ra, b, cb));
                if least < stop {
                    return least;
                }
            }
        }
        least
    }
}

/// The largest error of a window sum of the fast path (`distance::window_sums_tile`) for frames
/// of squared centred norms at most `na` (rows) and `nb` (columns) in `dim` dimensions: each
/// frame distance `|x|² + |y|² − 2x·y` in f32 is off by at most `(dim + 6) ε (na + nb)` (a dot
/// product of `dim` terms, two norms, two additions), a direct sum adds `W` of them and a
/// running sum carries at most `2 × 32` more (the terms entering and leaving since its anchor
/// row); doubled for safety.
#[must_use]
pub fn fast_path_error(na: f32, nb: f32, dim: usize, window: usize) -> f64 {
    let term = (dim as f64 + 6.0) * f64::from(f32::EPSILON) * (f64::from(na) + f64::from(nb));
    2.0 * (window as f64 + 64.0) * term
}

fn round_down(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) > x { y.next_down() } else { y }
}

fn round_up(x: f64) -> f32 {
    let y = x as f32;
    if f64::from(y) < x { y.next_up() } else { y }
}

/// Up to `q` orthonormal principal directions of the rows of `features` (f64, each of the
/// feature dimension) and the rows' mean: a few subspace iterations on an even sample of the
/// rows, orthonormalised by Gram–Schmidt (twice, so that they are orthonormal to rounding).
fn principal_directions(features: &PartFeatures, q: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
    let d = features.dim();
    let n = features.total_frames();
    let q = q.min(d);
    if d == 0 || n == 0 {
        return (Vec::new(), vec![0.0; d]);
    }
    let step = (n * d).div_ceil(PCA_SAMPLE_VALUES).max(1);
    let rows: Vec<&[f32]> = features.values().chunks_exact(d).step_by(step).collect();
    let mut mean = vec![0.0f64; d];
    for r in &rows {
        for (m, x) in mean.iter_mut().zip(*r) {
            *m += f64::from(*x);
        }
    }
    for m in &mut mean {
        *m /= rows.len() as f64;
    }
    // A deterministic start: the first q unit vectors, perturbed so none is orthogonal to the
    // data by accident.
    let mut basis: Vec<Vec<f64>> = (0..q)
        .map(|k| {
            (0..d)
                .map(|i| if i == k { 1.0 } else { 1e-3 * (((i * 31 + k * 17) % 13) as f64 - 6.0) })
                .collect()
        })
        .collect();
    orthonormalise(&mut basis);
    for _ in 0..PCA_ITERATIONS {
        // basis ← Cov · basis, through the sample rows (never forming the d × d matrix).
        let mut next = vec![vec![0.0f64; d]; basis.len()];
        for r in &rows {
            for (v, out) in basis.iter().zip(next.iter_mut()) {
                let p: f64 = v.iter().zip(*r).zip(&mean).map(|((v, x), m)| v * (f64::from(*x) - m)).sum();
                for ((o, x), m) in out.iter_mut().zip(*r).zip(&mean) {
                    *o += p * (f64::from(*x) - m);
                }
            }
        }
        basis = next;
        orthonormalise(&mut basis);
    }
    (basis, mean)
}

/// Gram–Schmidt, twice; vectors that vanish are replaced by nothing (dropped).
fn orthonormalise(basis: &mut Vec<Vec<f64>>) {
    for _ in 0..2 {
        let mut done: Vec<Vec<f64>> = Vec::with_capacity(basis.len());
        for mut v in basis.drain(..) {
            for u in &done {
                let p: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
                for (a, b) in v.iter_mut().zip(u) {
                    *a -= p * b;
                }
            }
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm > 1e-12 && norm.is_finite() {
                v.iter_mut().for_each(|a| *a /= norm);
                done.push(v);
            }
        }
        *basis = done;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distance::reference;
    use crate::generate::{GenerateConfig, generate_locomotion};
    use crate::graph::BuildConfig;
    use crate::parts::Segmentation;

    /// The block bound never exceeds any cell's exact window sum it covers, on every part of
    /// the generated set with its turning clips, and it is not vacuous (it bounds some block
    /// pairs far above zero).
    #[test]
    fn the_bound_is_below_every_cell() {
        let set =
            generate_locomotion(&GenerateConfig { cycles: 2, turns: true, ..GenerateConfig::default() })
                .unwrap();
        let config = BuildConfig::default();
        let w = config.window;
        let features = crate::graph::fixtures::paper_and_whole_features(&set, &config);
        for f in &features {
            let bounds = Bounds::new(f, w);
            let mut useful = 0;
            for (a, b) in [(0, 1), (1, 5), (3, 3), (6, 14)] {
                let grid = reference::window_sums_grid(f, a, b, w);
                let (ma, mb) = (f.clip_frames(a) - w, f.clip_frames(b) - w);
                for ra in 0..ma.div_ceil(BLOCK) {
                    for cb in 0..mb.div_ceil(BLOCK) {
                        let lb = bounds.pair(a, ra, b, cb);
                        let mut least = f64::INFINITY;
                        for i in ra * BLOCK..((ra + 1) * BLOCK).min(ma) {
                            for j in cb * BLOCK..((cb + 1) * BLOCK).min(mb) {
                                least = least.min(grid[i * mb + j]);
                            }
                        }
                        assert!(lb <= least, "{}: clips {a}, {b}, blocks {ra}, {cb}: {lb} > {least}", f.part);
                        if lb > 0.25 * least && least > 0.0 {
                            useful += 1;
                        }
                    }
                }
            }
            assert!(useful > 0, "{}: the bound prunes nothing anywhere", f.part);
        }
    }

    #[test]
    fn principal_directions_are_orthonormal() {
        let set = generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).unwrap();
        let config = BuildConfig::default();
        let features = crate::features::compute(
            &set,
            &Segmentation::whole_body(set.skeleton()),
            config.feature_weights(),
        );
        let (basis, _) = principal_directions(&features[0], COMPONENTS);
        assert_eq!(basis.len(), COMPONENTS);
        for (i, u) in basis.iter().enumerate() {
            for (j, v) in basis.iter().enumerate() {
                let p: f64 = u.iter().zip(v).map(|(a, b)| a * b).sum();
                assert!((p - f64::from(u8::from(i == j))).abs() < 1e-12, "{i}·{j} = {p}");
            }
        }
    }
}
