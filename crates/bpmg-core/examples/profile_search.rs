//! A small driver for profiling the search (e.g. under `valgrind --tool=callgrind`): plans
//! every whole-body request of the CMU clips (every `STRIDE`-th frame, default 1) for BPMG and
//! SMG and prints the latency quantiles and a checksum of the results.
//!
//! ```text
//! cargo run --release -p bpmg-core --example profile_search [STRIDE]
//! ```
//!
//! The graphs are built once and cached in the system's temp folder. With `BPMG_SLOW` set,
//! every request slower than 500 µs is listed on stderr.

use std::path::Path;
use std::time::Instant;

use bpmg_core::search::{Planner, SearchConfig, TransitionPlan};
use bpmg_core::{GraphBuilder, GraphSet, MotionSet, Segmentation};

/// The graphs of the benches: BPMG at 0.105, SMG at 0.165, cached on disk.
fn graphs() -> Result<(GraphSet, GraphSet), Box<dyn std::error::Error>> {
    let tmp = std::env::temp_dir();
    let (pb, ps) = (tmp.join("bpmg_profile_bpmg.bpmg"), tmp.join("bpmg_profile_smg.bpmg"));
    if pb.exists() && ps.exists() {
        return Ok((GraphSet::load_file(&pb)?, GraphSet::load_file(&ps)?));
    }
    let dir = bpmg_testing::cmu_dir().ok_or("the CMU clips are needed")?;
    let set = MotionSet::load_dir(&dir)?.set.resampled(60.0);
    let seg = Segmentation::paper(set.skeleton())?;
    let bpmg = GraphBuilder::new(&set, &seg).threshold(0.105).build()?;
    let smg = GraphBuilder::whole_body(&set).threshold(0.165).build()?;
    bpmg.save_file(Path::new(&pb))?;
    smg.save_file(Path::new(&ps))?;
    Ok((bpmg, smg))
}

/// Plans every request; returns (latencies in µs, checksum of (T, response, waits)).
#[inline(never)]
fn run_requests(gs: &GraphSet, requests: &[(usize, u32, usize)]) -> (Vec<f64>, u64) {
    let config = SearchConfig::default();
    let mut planner = Planner::new(gs);
    let mut plan = TransitionPlan::default();
    let mut cursors = vec![(0, 0); gs.parts().len()];
    let mut times = Vec::with_capacity(requests.len());
    let mut sum = 0u64;
    for &(clip, f, b) in requests {
        cursors.fill((clip, f));
        let t0 = Instant::now();
        let r = planner.plan_into(gs, &cursors, b, &config, &mut plan);
        let us = t0.elapsed().as_secs_f64() * 1e6;
        times.push(us);
        if std::env::var_os("BPMG_SLOW").is_some() && us > 500.0 {
            eprintln!(
                "slow {us:.0} µs: clip {clip} frame {f} → {b}: {:?}",
                r.as_ref().map(|c| (c.time, c.response))
            );
        }
        sum = sum.wrapping_mul(31).wrapping_add(match r {
            Ok(c) => u64::from(c.time) * 1_000_003 + u64::from(c.response) * 1009 + u64::from(c.total_wait),
            Err(_) => 7,
        });
    }
    (times, sum)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stride: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1).max(1);
    let (bpmg, smg) = graphs()?;
    for (name, gs) in [("bpmg", &bpmg), ("smg", &smg)] {
        for g in gs.parts() {
            let kept = g.in_component().iter().filter(|&&k| k).count();
            println!(
                "{name} part {}: {} nodes ({kept} kept), {} transitions",
                g.part,
                g.node_count(),
                g.transitions().len()
            );
        }
        let mut requests = Vec::new();
        for (c, info) in gs.clips().iter().enumerate() {
            for f in (0..info.frames).step_by(stride) {
                if gs.parts().iter().all(|g| g.contains(c, f)) {
                    for b in (0..gs.behaviours().len()).filter(|&b| b != info.behaviour_index as usize) {
                        requests.push((c, f, b));
                    }
                }
            }
        }
        let (mut times, sum) = run_requests(gs, &requests);
        times.sort_by(f64::total_cmp);
        let q = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
        println!(
            "{name}: {} requests, median {:.1} µs, p99 {:.1} µs, max {:.1} µs, checksum {sum:016x}",
            times.len(),
            q(0.5),
            q(0.99),
            q(1.0)
        );
    }
    Ok(())
}
