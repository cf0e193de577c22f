//! A driver for measuring and profiling the search on the graph sets of the `search` bench:
//! plans every whole-body request (every `--stride`-th frame, default 1) of the CMU clips and,
//! with `--bandai`, of the Bandai clips, for BPMG and SMG, and prints the latency quantiles
//! (fastest of `--rounds` rounds per request, default 5), the slowest requests and what they
//! are (T, response, target clip, the parts' waits and path lengths).
//!
//! ```text
//! cargo run --release -p bpmg-core --example profile_search -- [--bandai] [--stride N]
//!     [--rounds N] [--slow N] [--tail] [--exact-horizon] [--dump FILE]
//! ```
//!
//! - `--slow N` lists the `N` slowest requests of each graph set (default 10).
//! - `--tail` then plans only the slowest 1 % of each set again, 50 times, in
//!   `run_tail` (profile the tail alone with
//!   `valgrind --tool=callgrind --toggle-collect='*run_tail*'`).
//! - `--exact-horizon` times every request that has a plan again with the horizon set to its
//!   plan's `T`: what it would cost if the search's deepening of the horizon started at the
//!   answer (on the CMU clips BPMG's median is then about half).
//! - `--dump FILE` writes every plan (or error) of every request as a JSON line, under the
//!   default configuration and a few others (a dwell of 10, rates up to 1.5, the runtime's
//!   loop configuration, a request of the arms only), so that two versions of the search can be
//!   compared plan for plan (`cmp`).
//!
//! The graphs are built as the bench builds them (each at its own threshold from a pair build)
//! and cached in the system's temp folder, so a run under valgrind does not build them.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use bpmg_core::search::{PartMask, PlanRequest, Planner, SearchConfig, TransitionPlan};
use bpmg_core::{BuildConfig, GraphBuilder, GraphSet, MotionSet, Segmentation};

type Error = Box<dyn std::error::Error>;

/// The BPMG and SMG graph sets of the clips in `dir` at the two thresholds, cached on disk
/// under `name`.
fn graphs(
    name: &str,
    dir: Option<PathBuf>,
    bpmg_at: f32,
    smg_at: f32,
) -> Result<(GraphSet, GraphSet), Error> {
    let tmp = std::env::temp_dir();
    let (pb, ps) = (
        tmp.join(format!("bpmg_profile_{name}_bpmg.bpmg")),
        tmp.join(format!("bpmg_profile_{name}_smg.bpmg")),
    );
    if pb.exists() && ps.exists() {
        return Ok((GraphSet::load_file(&pb)?, GraphSet::load_file(&ps)?));
    }
    let dir = dir.ok_or("the clips are needed")?;
    let set = MotionSet::load_dir(&dir)?.set.resampled(60.0);
    let seg = Segmentation::paper(set.skeleton())?;
    let at = |t: f32| BuildConfig { threshold: t, ..BuildConfig::default() };
    let (bpmg, _) = GraphBuilder::new(&set, &seg).config(at(bpmg_at)).build_with_smg()?;
    let (_, smg) = GraphBuilder::new(&set, &seg).config(at(smg_at)).build_with_smg()?;
    bpmg.save_file(Path::new(&pb))?;
    smg.save_file(Path::new(&ps))?;
    Ok((bpmg, smg))
}

/// Every whole-body request `(clip, frame, target)` of every `stride`-th frame, as the bench
/// makes them.
fn requests(gs: &GraphSet, stride: usize) -> Vec<(usize, u32, usize)> {
    let mut out = Vec::new();
    for (c, info) in gs.clips().iter().enumerate() {
        for f in (0..info.frames).step_by(stride) {
            if gs.parts().iter().all(|g| g.contains(c, f)) {
                for b in (0..gs.behaviours().len()).filter(|&b| b != info.behaviour_index as usize) {
                    out.push((c, f, b));
                }
            }
        }
    }
    out
}

/// Plans every request `rounds` times; returns the fastest latency of each in µs.
#[inline(never)]
fn time_requests(gs: &GraphSet, requests: &[(usize, u32, usize)], rounds: usize) -> Vec<f64> {
    let config = SearchConfig::default();
    let mut planner = Planner::new(gs);
    let mut plan = TransitionPlan::default();
    let mut cursors = vec![(0, 0); gs.parts().len()];
    let mut best = vec![f64::INFINITY; requests.len()];
    for _ in 0..rounds {
        for (r, &(clip, f, b)) in requests.iter().enumerate() {
            cursors.fill((clip, f));
            let t0 = Instant::now();
            let _ = planner.plan_into(gs, &PlanRequest::whole_body(&cursors, b), &config, &mut plan);
            best[r] = best[r].min(t0.elapsed().as_secs_f64() * 1e6);
        }
    }
    best
}

/// Plans the requests `repeat` times (the function to profile the tail in).
#[inline(never)]
fn run_tail(gs: &GraphSet, requests: &[(usize, u32, usize)], repeat: usize) -> u64 {
    let config = SearchConfig::default();
    let mut planner = Planner::new(gs);
    let mut plan = TransitionPlan::default();
    let mut cursors = vec![(0, 0); gs.parts().len()];
    let mut sum = 0u64;
    for _ in 0..repeat {
        for &(clip, f, b) in requests {
            cursors.fill((clip, f));
            if let Ok(c) = planner.plan_into(gs, &PlanRequest::whole_body(&cursors, b), &config, &mut plan) {
                sum = sum.wrapping_add(u64::from(c.time));
            }
        }
    }
    sum
}

/// Writes one JSON line per request and configuration: the plan, or the error.
fn dump(
    out: &mut impl Write,
    name: &str,
    gs: &GraphSet,
    requests: &[(usize, u32, usize)],
) -> Result<(), Error> {
    let base = SearchConfig::default();
    let configs = [
        ("default", base),
        ("dwell10", SearchConfig { min_dwell: 10, ..base }),
        ("rate1.5", SearchConfig { max_rate: 1.5, ..base }),
        ("loop", SearchConfig { allow_stay: false, time_window: 8, ..base }),
    ];
    let parts = gs.parts().len();
    // The arms (parts 2 and 3 of the paper's segmentation), or the one part of SMG.
    let masks = [PartMask::all(parts), PartMask::of((2..parts).filter(|_| parts > 2))];
    let mut plan = TransitionPlan::default();
    let mut cursors = vec![(0, 0); parts];
    for (cname, config) in configs {
        let mut planner = Planner::new(gs);
        for mask in masks.iter().filter(|m| !m.is_empty()) {
            for &(clip, f, b) in requests {
                cursors.fill((clip, f));
                let r = planner.plan_into(gs, &PlanRequest::parts(&cursors, *mask, b), &config, &mut plan);
                let line = match r {
                    Ok(_) => serde_json::to_string(&plan)?,
                    Err(e) => format!("\"{e}\""),
                };
                writeln!(out, "{name} {cname} {:#x} {clip} {f} {b}: {line}", mask.0)?;
            }
        }
    }
    Ok(())
}

fn main() -> Result<(), Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1));
    let number = |flag: &str, default: usize| value(flag).and_then(|s| s.parse().ok()).unwrap_or(default);
    let stride = number("--stride", 1).max(1);
    let rounds = number("--rounds", 5).max(1);
    let slow = number("--slow", 10);
    let tail = args.iter().any(|a| a == "--tail");
    let exact = args.iter().any(|a| a == "--exact-horizon");
    let mut out = match value("--dump") {
        Some(path) => Some(std::io::BufWriter::new(std::fs::File::create(path)?)),
        None => None,
    };
    let mut sets = Vec::new();
    let (bpmg, smg) = graphs("cmu", bpmg_testing::cmu_dir(), 0.105, 0.165)?;
    sets.extend([("bpmg", bpmg), ("smg", smg)]);
    if args.iter().any(|a| a == "--bandai") {
        let (bpmg, smg) = graphs("bandai", bpmg_testing::bandai_dir(), 0.291, 0.437)?;
        sets.extend([("bandai_bpmg", bpmg), ("bandai_smg", smg)]);
    }
    for (name, gs) in &sets {
        let requests = requests(gs, stride);
        if let Some(out) = &mut out {
            dump(out, name, gs, &requests)?;
            continue;
        }
        let mut times = time_requests(gs, &requests, rounds);
        if exact {
            let config = SearchConfig::default();
            let mut planner = Planner::new(gs);
            let mut plan = TransitionPlan::default();
            for (r, &(clip, f, b)) in requests.iter().enumerate() {
                let cursors = vec![(clip, f); gs.parts().len()];
                let Ok(c) = planner.plan_into(gs, &PlanRequest::whole_body(&cursors, b), &config, &mut plan)
                else {
                    continue;
                };
                let exact = SearchConfig { horizon: c.time.max(1), ..config };
                let mut best = f64::INFINITY;
                for _ in 0..rounds {
                    let t0 = Instant::now();
                    let _ = planner.plan_into(gs, &PlanRequest::whole_body(&cursors, b), &exact, &mut plan);
                    best = best.min(t0.elapsed().as_secs_f64() * 1e6);
                }
                times[r] = best;
            }
        }
        let mut order: Vec<usize> = (0..requests.len()).collect();
        order.sort_by(|&a, &b| times[a].total_cmp(&times[b]));
        let q = |p: f64| times[order[((order.len() - 1) as f64 * p) as usize]];
        println!(
            "{name}: {} requests, median {:.1} µs, p99 {:.1} µs, max {:.1} µs, total {:.2} ms",
            requests.len(),
            q(0.5),
            q(0.99),
            q(1.0),
            times.iter().sum::<f64>() / 1e3
        );
        let config = SearchConfig::default();
        let mut planner = Planner::new(gs);
        let mut plan = TransitionPlan::default();
        for &r in order.iter().rev().take(slow) {
            let (clip, f, b) = requests[r];
            let cursors = vec![(clip, f); gs.parts().len()];
            let res = planner.plan_into(gs, &PlanRequest::whole_body(&cursors, b), &config, &mut plan);
            let what = match res {
                Ok(c) => {
                    let parts: Vec<String> = plan
                        .parts
                        .iter()
                        .map(|p| format!("w{} l{} j{}", p.wait, p.length, p.end_frame))
                        .collect();
                    format!(
                        "T {} resp {} → clip {} s {} [{}]",
                        c.time,
                        c.response,
                        c.target_clip,
                        c.sync_frame,
                        parts.join(", ")
                    )
                }
                Err(e) => format!("{e}"),
            };
            println!("  {:7.1} µs  clip {clip} frame {f} → {b}: {what}", times[r]);
        }
        if tail {
            let n = (requests.len() / 100).max(1);
            let worst: Vec<_> = order.iter().rev().take(n).map(|&r| requests[r]).collect();
            let t0 = Instant::now();
            let sum = run_tail(gs, &worst, 50);
            println!(
                "  tail: {n} requests × 50 in {:.1} ms (checksum {sum})",
                t0.elapsed().as_secs_f64() * 1e3
            );
        }
    }
    if let Some(mut out) = out {
        out.flush()?;
    }
    Ok(())
}
