//! Holden's pruning structure: two layers of axis-aligned bounding boxes over each clip's
//! candidate rows (64 rows and 16 rows, aligned to the clip's first frame). A box whose nearest
//! point is no nearer to the query than the best row so far holds no better row, so it is
//! skipped whole; inside a box, a row's distance stops being summed once it passes the best.
//!
//! Exactness: a box's bound sums, dimension by dimension in row order, `(q − clamp(q, lo,
//! hi))²`, each term no larger in floating point than the row's own `(q − x)²` (subtraction and
//! squaring round monotonically), so the bound never exceeds any of its rows' distances; a
//! partial sum only grows. Rows are visited in the reference's order and replace the best only
//! when strictly nearer, so the search returns the reference's row and its distance bit for bit.

use serde::{Deserialize, Serialize};

use super::{Best, ClipRows, DIMS, Exclude};

/// Rows per small box.
pub(crate) const SMALL: usize = 16;
/// Rows per large box.
pub(crate) const LARGE: usize = 64;

/// The boxes of every clip.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Bounds {
    /// Per clip: index of its first small box and of its first large box.
    first: Vec<(usize, usize)>,
    /// Per small box: minimum and maximum per dimension (`DIMS` each, min then max).
    small: Vec<f32>,
    large: Vec<f32>,
}

/// The boxes of `size` rows over `rows` (row-major features), appended to `out`.
fn boxes(features: &[f32], rows: std::ops::Range<usize>, size: usize, out: &mut Vec<f32>) {
    let mut start = rows.start;
    while start < rows.end {
        let end = (start + size).min(rows.end);
        let mut lo = [f32::INFINITY; DIMS];
        let mut hi = [f32::NEG_INFINITY; DIMS];
        for r in start..end {
            for (d, &x) in features[r * DIMS..(r + 1) * DIMS].iter().enumerate() {
                lo[d] = lo[d].min(x);
                hi[d] = hi[d].max(x);
            }
        }
        out.extend_from_slice(&lo);
        out.extend_from_slice(&hi);
        start = end;
    }
}

/// The squared distance from `query` to the box at `b` (2 × `DIMS` values), stopping once it
/// reaches `best`.
#[inline]
fn box_cost(query: &[f32; DIMS], b: &[f32], best: f32) -> f32 {
    let (lo, hi) = b.split_at(DIMS);
    let mut s = 0.0f32;
    for d in 0..DIMS {
        let q = query[d];
        let e = q - q.clamp(lo[d], hi[d]);
        s += e * e;
        if s >= best {
            break;
        }
    }
    s
}

impl Bounds {
    /// The boxes over every clip's candidate rows.
    pub(crate) fn new(features: &[f32], clips: &[ClipRows]) -> Self {
        let mut first = Vec::with_capacity(clips.len());
        let (mut small, mut large) = (Vec::new(), Vec::new());
        for c in clips {
            first.push((small.len() / (2 * DIMS), large.len() / (2 * DIMS)));
            let rows = c.start..c.start + c.candidates as usize;
            boxes(features, rows.clone(), SMALL, &mut small);
            boxes(features, rows, LARGE, &mut large);
        }
        Self { first, small, large }
    }

    /// Bytes of the boxes.
    pub(crate) fn memory_bytes(&self) -> usize {
        (self.small.len() + self.large.len()) * 4 + self.first.len() * 16
    }

    /// Searches clip `clip`'s candidates for a row strictly nearer than `best`, updating it.
    pub(crate) fn search_clip(
        &self,
        features: &[f32],
        query: &[f32; DIMS],
        clip: usize,
        rows: &ClipRows,
        exclude: Option<Exclude>,
        best: &mut Best,
    ) {
        let Some(&(first_small, first_large)) = self.first.get(clip) else { return };
        let end = rows.candidates as usize;
        let mut i = 0usize;
        while i < end {
            let lg = i / LARGE;
            let lg_end = ((lg + 1) * LARGE).min(end);
            let b = (first_large + lg) * 2 * DIMS;
            if box_cost(query, &self.large[b..b + 2 * DIMS], best.cost) >= best.cost {
                i = lg_end;
                continue;
            }
            let sm = i / SMALL;
            let sm_end = ((sm + 1) * SMALL).min(end);
            let b = (first_small + sm) * 2 * DIMS;
            if box_cost(query, &self.small[b..b + 2 * DIMS], best.cost) >= best.cost {
                i = sm_end;
                continue;
            }
            while i < sm_end {
                let frame = i as u32;
                if exclude.is_some_and(|e| e.skips(clip, frame)) {
                    i += 1;
                    continue;
                }
                let r = rows.start + i;
                let row = &features[r * DIMS..(r + 1) * DIMS];
                // The sum in row order, checked against the best after each group of nine
                // dimensions (a check per dimension keeps the loop from vectorising).
                let mut s = 0.0f32;
                for chunk in (0..DIMS).step_by(9) {
                    for d in chunk..(chunk + 9).min(DIMS) {
                        let e = query[d] - row[d];
                        s += e * e;
                    }
                    if s >= best.cost {
                        break;
                    }
                }
                if s < best.cost {
                    *best = Best { row: Some((clip, frame)), cost: s };
                }
                i += 1;
            }
        }
    }
}
