//! A census of the window-distance grid (an ignored test, for measuring): per feature set of a
//! generated database, the share of cells below each threshold and of the tiles and pruning
//! blocks that hold one, against the share the block bound keeps. Run it with
//! `FRAMES=12000 cargo test --release -p bpmg-core --lib grid_census -- --ignored --nocapture`.

use super::prune::{BLOCK, Bounds};
use crate::distance::{Prepared, Scratch, window_count, window_sums_tile};
use crate::generate::{GenerateConfig, generate_database};
use crate::graph::BuildConfig;

#[test]
#[ignore = "a measurement; prints a table"]
fn grid_census() {
    let frames = std::env::var("FRAMES").ok().and_then(|s| s.parse().ok()).unwrap_or(12_000);
    let set =
        generate_database(&GenerateConfig { turns: true, ..GenerateConfig::default() }, frames).unwrap();
    let config = BuildConfig::default();
    let w = config.window;
    let thresholds = [0.05f64, 0.1, 0.13, 0.16, 0.2];
    let features = super::fixtures::paper_and_whole_features(&set, &config);
    println!(
        "{} frames; shares of cells below threshold {thresholds:?}, and at 0.13 of blocks",
        set.total_frames()
    );
    for f in &features {
        let p = Prepared::new(f);
        let bounds = Bounds::new(f, w);
        let limit = 0.13f64 * 0.13 * w as f64;
        let mut scratch = Scratch::default();
        let (mut cells, mut below) = (0u64, vec![0u64; thresholds.len()]);
        // Blocks of BLOCK and of 256 (tiles): all, holding a cell below 0.13, kept by the bound.
        let mut blocks = [[0u64; 3]; 2];
        for a in 0..f.clip_count() {
            let ma = window_count(f.clip_frames(a), w);
            for b in a..f.clip_count() {
                let mb = window_count(f.clip_frames(b), w);
                if ma == 0 || mb == 0 {
                    continue;
                }
                let sums = window_sums_tile(&p, a, 0..ma, b, 0..mb, w, &mut scratch).to_vec();
                let valid = |i: usize, j: usize| a != b || j >= i + w;
                for i in 0..ma {
                    for j in (0..mb).filter(|&j| valid(i, j)) {
                        cells += 1;
                        let d = sums[i * mb + j];
                        for (t, n) in thresholds.iter().zip(&mut below) {
                            *n += u64::from(d < t * t * w as f64);
                        }
                    }
                }
                for (k, size) in [BLOCK, 256].into_iter().enumerate() {
                    for i0 in (0..ma).step_by(size) {
                        for j0 in (0..mb).step_by(size) {
                            let (i1, j1) = ((i0 + size).min(ma), (j0 + size).min(mb));
                            if a == b && j1 <= i0 + w {
                                continue;
                            }
                            let any =
                                (i0..i1).any(|i| (j0..j1).any(|j| valid(i, j) && sums[i * mb + j] < limit));
                            let kept = bounds.tile(a, i0..i1, b, j0..j1, limit) < limit;
                            assert!(kept || !any, "{}: the bound pruned a block below the threshold", f.part);
                            blocks[k][0] += 1;
                            blocks[k][1] += u64::from(any);
                            blocks[k][2] += u64::from(kept);
                        }
                    }
                }
            }
        }
        let share = |n: u64, of: u64| format!("{:.3}", n as f64 / of.max(1) as f64);
        let cells_below: Vec<String> = below.iter().map(|&n| share(n, cells)).collect();
        println!(
            "{:>10} dim {:>2}: cells below {} | {BLOCK}-blocks holding one {}, kept {} | tiles holding one {}, kept {}",
            f.part,
            f.dim(),
            cells_below.join(" "),
            share(blocks[0][1], blocks[0][0]),
            share(blocks[0][2], blocks[0][0]),
            share(blocks[1][1], blocks[1][0]),
            share(blocks[1][2], blocks[1][0]),
        );
    }
}
