//! The window distance `D_p(a, i; b, j)` (see `DESIGN.md`, "Window distance"): the root of the
//! mean, over `k < W`, of the summed squared feature difference between frame `i + k` of clip
//! `a` and frame `j + k` of clip `b`.
//!
//! Two implementations compute the same numbers:
//!
//! - [`window_sums_tile`], the fast path: per-frame squared distances of a tile of frames as one
//!   matrix product (`|x|² + |y|² − 2 x·y`, clamped at 0, with `matrixmultiply::sgemm`), then
//!   window sums along the diagonals with running sums. A tile holds `(rows + W − 1) × (cols +
//!   W − 1)` values, so memory is bounded by the tile size, never by the data.
//! - [`mod@reference`], plain `O(N² · W · dim)` loops in f64, kept for tests and benches.
//!
//! Only window starts `i` with `i + W < frames` are used (the transition's blend needs the W
//! frames after `i` in the source and after `j` in the target), so clip `c` has
//! [`window_count`] `= frames − W` window starts (or none).

use std::ops::Range;

use crate::features::PartFeatures;

/// Number of usable window starts in a clip of `frames` frames: `i` with `i + window < frames`.
#[inline]
#[must_use]
pub fn window_count(frames: usize, window: usize) -> usize {
    frames.saturating_sub(window)
}

/// A part's features prepared for the fast path: each column centred on its mean (so that
/// `|x|² + |y|² − 2 x·y` loses as little as possible to cancellation in f32), with the squared
/// norm of every row.
#[derive(Clone, Debug)]
pub struct Prepared {
    dim: usize,
    clip_offsets: Vec<usize>,
    values: Vec<f32>,
    norms: Vec<f32>,
}

impl Prepared {
    /// Centres `features` and computes the row norms.
    #[must_use]
    pub fn new(features: &PartFeatures) -> Self {
        let dim = features.dim();
        let total = features.total_frames();
        let mut mean = vec![0.0f64; dim];
        for row in features.values().chunks_exact(dim.max(1)) {
            for (m, v) in mean.iter_mut().zip(row) {
                *m += f64::from(*v);
            }
        }
        for m in &mut mean {
            *m /= total.max(1) as f64;
        }
        let mut values = Vec::with_capacity(total * dim);
        let mut norms = Vec::with_capacity(total);
        for row in features.values().chunks_exact(dim.max(1)) {
            let mut n = 0.0f64;
            for (v, m) in row.iter().zip(&mean) {
                let c = f64::from(*v) - m;
                n += c * c;
                values.push(c as f32);
            }
            norms.push(n as f32);
        }
        if dim == 0 {
            norms = vec![0.0; total];
        }
        let clip_offsets = (0..=features.clip_count())
            .map(|c| if c == features.clip_count() { total } else { features.clip_offset(c) })
            .collect();
        Self { dim, clip_offsets, values, norms }
    }

    /// Frames of clip `clip`.
    #[inline]
    #[must_use]
    pub fn clip_frames(&self, clip: usize) -> usize {
        self.clip_offsets[clip + 1] - self.clip_offsets[clip]
    }

    /// Values per frame.
    #[inline]
    #[must_use]
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The largest squared centred norm of frames `frames` of clip `clip` (0 for none).
    #[must_use]
    pub fn largest_norm(&self, clip: usize, frames: Range<usize>) -> f32 {
        let o = self.clip_offsets[clip];
        self.norms[o + frames.start..o + frames.end].iter().fold(0.0f32, |m, &x| m.max(x))
    }
}

/// Reusable buffers of [`window_sums_tile`]; one per worker thread.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    products: Vec<f32>,
    sums: Vec<f64>,
    has_tiny: Vec<bool>,
}

/// Rows between direct recomputations of a window sum: bounds the drift of the running sums
/// (each step adds one term and removes another). The sums are f64: in f32, a diagonal that
/// passes through large distances before a near-zero one would keep an error of an ulp of the
/// large values.
const REANCHOR_ROWS: usize = 32;

/// Window sums `S[u][v] = Σ_{k<W} |x_{i+k} − y_{j+k}|²` for the window starts `i ∈ rows` of clip
/// `a` and `j ∈ cols` of clip `b`, row-major (`rows.len() × cols.len()`). `D = sqrt(S / W)`.
///
/// Always inlined, so that a caller compiled for wider vector instructions (see
/// `graph::candidates`) gets these loops compiled for them too. Plain adds, subtractions and
/// comparisons only (Rust never contracts them into FMAs), so every instruction set gives the
/// same bits.
///
/// # Panics
/// If a window runs past its clip (`rows.end + window > frames(a)`, likewise for `cols`), or
/// `window == 0`.
#[inline(always)]
pub fn window_sums_tile<'s>(
    f: &Prepared,
    a: usize,
    rows: Range<usize>,
    b: usize,
    cols: Range<usize>,
    window: usize,
    scratch: &'s mut Scratch,
) -> &'s [f64] {
    assert!(window > 0, "window must be at least one frame");
    assert!(rows.end + window - 1 <= f.clip_frames(a) && cols.end + window - 1 <= f.clip_frames(b));
    let (nr, nc) = (rows.len(), cols.len());
    if nr == 0 || nc == 0 {
        return &scratch.sums[..0];
    }
    let (ra, rb) = (nr + window - 1, nc + window - 1);
    let d = f.dim;
    let fa = f.clip_offsets[a] + rows.start;
    let fb = f.clip_offsets[b] + cols.start;
    let products = &mut scratch.products;
    // No clearing: sgemm with beta = 0 overwrites every element, and the norm pass below
    // writes them when the part has no features.
    if products.len() < ra * rb {
        products.resize(ra * rb, 0.0);
    }
    let products = &mut products[..ra * rb];
    let sums = &mut scratch.sums;
    if sums.len() < nr * nc {
        sums.resize(nr * nc, 0.0);
    }
    let sums = &mut sums[..nr * nc];
    let (na, nb) = (&f.norms[fa..fa + ra], &f.norms[fb..fb + rb]);
    frame_distances(products, &f.values[fa * d..(fa + ra) * d], na, &f.values[fb * d..(fb + rb) * d], nb, d);
    let tiny = tiny_sum(na, nb, d, window);
    running_window_sums(sums, nc, products, rb, window, tiny, &mut scratch.has_tiny);
    // Recompute the near-zero cells exactly (see `tiny_sum`).
    for (u, row) in sums.chunks_exact_mut(nc).enumerate() {
        if scratch.has_tiny[u] {
            recompute_tiny(row, f, fa + u, fb, window, tiny);
        }
    }
    sums
}

/// `P[i][j] = |x_i − y_j|²` (clamped at 0) for the `ra` frames `xs` (norms `na`) against the
/// `rb` frames `ys` (norms `nb`), row-major `ra × rb`, through `|x|² + |y|² − 2x·y` (one GEMM).
#[inline(always)]
fn frame_distances(products: &mut [f32], xs: &[f32], na: &[f32], ys: &[f32], nb: &[f32], d: usize) {
    let (ra, rb) = (na.len(), nb.len());
    if d > 0 {
        gemm_abt(xs, ra, d, ys, rb, -2.0, products);
    } else {
        products.fill(0.0);
    }
    for (row, &x) in products.chunks_exact_mut(rb).zip(na) {
        for (p, &y) in row.iter_mut().zip(nb) {
            *p = (*p + x + y).max(0.0);
        }
    }
}

/// The window sum below which a cell is recomputed exactly.
///
/// Near-identical windows lose their distance to f32 cancellation in `|x|² + |y|² − 2x·y`
/// (an absolute error of a few ulps of |x|², i.e. ~1e-4 in D near 0). Such cells are rare
/// (the diagonal of a clip with itself, duplicated frames), so they are recomputed exactly
/// after the running sums. Cells whose true sum could be that small given the rounding
/// bound of the f32 product (d + 2 roundings of magnitude |x|² + |y|² per frame) are
/// recomputed too, so that data with large coordinates (far from the column means) still
/// gets exact near-zero cells.
#[inline(always)]
fn tiny_sum(na: &[f32], nb: &[f32], d: usize, window: usize) -> f64 {
    let largest = |n: &[f32]| n.iter().fold(0.0f32, |m, &x| m.max(x));
    let bound =
        f64::from(f32::EPSILON) * (d + 2) as f64 * window as f64 * f64::from(largest(na) + largest(nb));
    NEAR_ZERO_D * NEAR_ZERO_D * window as f64 + bound
}

/// The window sums `sums` (row-major, `nc` columns) of the frame distances `products` (`rb`
/// columns): every [`REANCHOR_ROWS`]th row directly, the others as running sums along the
/// diagonals. `has_tiny[u]` says whether row `u` has a sum below `tiny` (an OR reduction,
/// which vectorises where a minimum would not).
#[inline(always)]
fn running_window_sums(
    sums: &mut [f64],
    nc: usize,
    products: &[f32],
    rb: usize,
    window: usize,
    tiny: f64,
    has_tiny: &mut Vec<bool>,
) {
    has_tiny.clear();
    for u in 0..sums.len() / nc {
        if u % REANCHOR_ROWS == 0 {
            // A direct row: add the W shifted product rows (vectorisable slice zips).
            let row = &mut sums[u * nc..(u + 1) * nc];
            row.fill(0.0);
            for k in 0..window {
                let p = &products[(u + k) * rb + k..(u + k) * rb + k + nc];
                for (s, q) in row.iter_mut().zip(p) {
                    *s += f64::from(*q);
                }
            }
            has_tiny.push(row.iter().fold(false, |t, &x| t | (x < tiny)));
            continue;
        }
        let first: f64 = (0..window).map(|k| f64::from(products[(u + k) * rb + k])).sum();
        sums[u * nc] = first;
        // S[u][v] = S[u−1][v−1] + P[u−1+W][v−1+W] − P[u−1][v−1]: a running sum along each
        // diagonal, written row by row so that the inner loop is a vectorisable slice zip.
        let (done, rest) = sums.split_at_mut(u * nc);
        let prev = &done[(u - 1) * nc..u * nc - 1];
        let cur = &mut rest[1..nc];
        let enter = &products[(u - 1 + window) * rb + window..(u - 1 + window) * rb + window + nc - 1];
        let leave = &products[(u - 1) * rb..(u - 1) * rb + nc - 1];
        let n = cur.len();
        let (prev, enter, leave) = (&prev[..n], &enter[..n], &leave[..n]);
        let mut t = u8::from(first < tiny);
        for k in 0..n {
            let c = (prev[k] + f64::from(enter[k]) - f64::from(leave[k])).max(0.0);
            cur[k] = c;
            t |= u8::from(c < tiny);
        }
        has_tiny.push(t != 0);
    }
}

/// Recomputes in f64, straight from the features, the sums below `tiny` of one row: the
/// windows starting at frame `x0` (an index over all clips) against those at `y0`, `y0 + 1`, ….
#[inline(always)]
fn recompute_tiny(row: &mut [f64], f: &Prepared, x0: usize, y0: usize, window: usize, tiny: f64) {
    let d = f.dim;
    for (v, sum) in row.iter_mut().enumerate() {
        if *sum < tiny {
            let mut s = 0.0f64;
            for k in 0..window {
                let (x, y) = ((x0 + k) * d, (y0 + v + k) * d);
                for (p, q) in f.values[x..x + d].iter().zip(&f.values[y..y + d]) {
                    let e = f64::from(*p) - f64::from(*q);
                    s += e * e;
                }
            }
            *sum = s;
        }
    }
}

/// Window distances below this (fractions of rest height) are recomputed directly by
/// [`window_sums_tile`]; above it the f32 product's error in `D` is below 1e-5.
const NEAR_ZERO_D: f64 = 2e-3;

/// `c = alpha · A · Bᵀ` for row-major `A` (`m × k`) and `B` (`n × k`), `c` row-major `m × n`.
///
/// # Panics
/// If a slice is shorter than its shape.
#[allow(unsafe_code)]
fn gemm_abt(a: &[f32], m: usize, k: usize, b: &[f32], n: usize, alpha: f32, c: &mut [f32]) {
    assert!(a.len() >= m * k && b.len() >= n * k && c.len() >= m * n, "gemm shapes");
    let (k_i, n_i) = (k as isize, n as isize);
    // SAFETY: the asserts above guarantee that every element the strides address lies inside
    // its slice: A is read at u·k + l (u < m, l < k), B at v·k + l (v < n), C written at
    // u·n + v. The slices do not overlap (`c` is borrowed mutably).
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            alpha,
            a.as_ptr(),
            k_i,
            1,
            b.as_ptr(),
            1,
            k_i,
            0.0,
            c.as_mut_ptr(),
            n_i,
            1,
        );
    }
}

/// The window distances `D(a, i; b, j)` of every pair of window starts of clips `a` and `b`
/// through the fast path, row-major `window_count(a) × window_count(b)`. Memory is O(N²) in
/// the output: for tests and tools, not for the build (which never holds a whole grid).
#[cfg(test)]
#[must_use]
pub fn window_distance_grid(f: &Prepared, a: usize, b: usize, window: usize, tile: usize) -> Vec<f32> {
    let (ma, mb) = (window_count(f.clip_frames(a), window), window_count(f.clip_frames(b), window));
    let mut out = vec![0.0f32; ma * mb];
    let mut scratch = Scratch::default();
    let tile = tile.max(1);
    for i0 in (0..ma).step_by(tile) {
        let i1 = (i0 + tile).min(ma);
        for j0 in (0..mb).step_by(tile) {
            let j1 = (j0 + tile).min(mb);
            let sums = window_sums_tile(f, a, i0..i1, b, j0..j1, window, &mut scratch);
            for (u, row) in sums.chunks_exact(j1 - j0).enumerate() {
                for (v, s) in row.iter().enumerate() {
                    out[(i0 + u) * mb + j0 + v] = (s / window as f64).sqrt() as f32;
                }
            }
        }
    }
    out
}

/// Plain loops, O(N² · W · dim), in f64: the reference the fast path is tested against.
pub mod reference {
    use super::window_count;
    use crate::features::PartFeatures;

    /// Window sums `S(i, j)` (f64) of every pair of window starts of clips `a` and `b`,
    /// row-major `window_count(a) × window_count(b)`, by direct summation.
    #[must_use]
    pub fn window_sums_grid(f: &PartFeatures, a: usize, b: usize, window: usize) -> Vec<f64> {
        let (ma, mb) = (window_count(f.clip_frames(a), window), window_count(f.clip_frames(b), window));
        let mut out = Vec::with_capacity(ma * mb);
        for i in 0..ma {
            for j in 0..mb {
                let mut s = 0.0f64;
                for k in 0..window {
                    s += f.frame_distance_sq(a, i + k, b, j + k);
                }
                out.push(s);
            }
        }
        out
    }

    /// The window distances of every pair of window starts, `sqrt(S / W)`.
    #[cfg(test)]
    #[must_use]
    pub fn window_distance_grid(f: &PartFeatures, a: usize, b: usize, window: usize) -> Vec<f64> {
        window_sums_grid(f, a, b, window).into_iter().map(|s| (s / window as f64).sqrt()).collect()
    }
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};

    use super::*;
    use crate::clip::Clip;
    use crate::graph::BuildConfig;
    use crate::motion::MotionSet;
    use crate::parts::{Anchor, Part, Segmentation};
    use crate::skeleton::{Joint, Skeleton};

    fn set() -> (MotionSet, Segmentation) {
        let s = Skeleton::new(
            vec![
                Joint::new("Hips", None, Vec3::new(0.0, 1.0, 0.0)),
                Joint::new("Knee", Some(0), Vec3::new(0.1, -0.5, 0.0)),
                Joint::new("Foot", Some(1), Vec3::new(0.0, -0.5, 0.0)),
            ],
            0,
        )
        .unwrap();
        let clip = |name: &str, frames: usize, speed: f32| {
            let root = (0..frames).map(|f| Vec3::new(0.0, 1.0, f as f32 * 0.01 * speed)).collect();
            let rot = (0..frames)
                .flat_map(|f| {
                    let t = f as f32 * 0.07 * speed;
                    [
                        Quat::from_rotation_y(0.1 * t.sin()),
                        Quat::from_rotation_x(t.sin()),
                        Quat::from_rotation_x(0.5 * t.cos()),
                    ]
                })
                .collect();
            Clip::new(name, name, 60.0, 3, root, rot, vec![]).unwrap()
        };
        let set = MotionSet::new(s.clone(), vec![clip("a", 70, 1.0), clip("b", 45, 1.6), clip("c", 11, 1.0)])
            .unwrap();
        let seg = Segmentation::new(
            &s,
            vec![Part {
                name: "all".into(),
                joints: vec![0, 1, 2],
                feature_joints: vec![0, 1, 2],
                anchor: Anchor::Ground,
            }],
        )
        .unwrap();
        (set, seg)
    }

    #[test]
    fn tiled_matches_reference_for_any_tile() {
        let (set, seg) = set();
        let f = &crate::features::compute(&set, &seg, BuildConfig::default().feature_weights())[0];
        let p = Prepared::new(f);
        for (a, b) in [(0, 0), (0, 1), (1, 0), (1, 1), (0, 2), (2, 2)] {
            for window in [1, 5, 10] {
                let reference = reference::window_distance_grid(f, a, b, window);
                for tile in [1, 7, 16, 256] {
                    let fast = window_distance_grid(&p, a, b, window, tile);
                    assert_eq!(fast.len(), reference.len());
                    for (k, (x, y)) in fast.iter().zip(&reference).enumerate() {
                        assert!(
                            (f64::from(*x) - y).abs() < 1e-4,
                            "pair {a},{b} W {window} tile {tile} cell {k}: {x} vs {y}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn short_clips_have_no_windows() {
        assert_eq!(window_count(10, 10), 0);
        assert_eq!(window_count(11, 10), 1);
        let (set, seg) = set();
        let f = &crate::features::compute(&set, &seg, BuildConfig::default().feature_weights())[0];
        let p = Prepared::new(f);
        assert_eq!(window_distance_grid(&p, 2, 0, 10, 4).len(), 60);
        assert!(window_distance_grid(&p, 2, 2, 11, 4).is_empty());
    }
}
