//! Plan latency per request on the CMU clips: every request frame × target behaviour, median
//! and p99 printed, for BPMG and SMG, on the compacted graphs (the default) and on the full
//! ones (`_full`: compaction off), so one run compares them. Targets (issue 4): BPMG median
//! < 20 µs, p99 < 200 µs; (issue 15) BPMG median ≤ 10× and p99 ≤ 30× SMG's in the same run,
//! printed after the figures for each BPMG / SMG pair. The same on the Bandai clips
//! (`bandai_…`, printed only), whose denser graphs compaction cuts more.
//!
//! The printed figures take, for every request, the fastest of five rounds that visit the
//! graph sets in turn, so load from other processes (which only ever slows a request down)
//! affects both sides alike and mostly drops out.

#![allow(clippy::unwrap_used)]

mod common;

use std::time::Instant;

use bpmg_core::BuildConfig;
use bpmg_core::search::{PlanRequest, Planner, SearchConfig, TransitionPlan};
use criterion::{Criterion, criterion_group, criterion_main};

const ROUNDS: usize = 5;

fn bench(c: &mut Criterion) {
    let Some((_, bpmg, smg)) = common::cmu() else { return };
    let Some((_, bpmg_full, smg_full)) = common::cmu_with(&BuildConfig::default().uncompacted()) else {
        return;
    };
    let config = SearchConfig::default();
    let mut sets = vec![("bpmg", &bpmg), ("smg", &smg), ("bpmg_full", &bpmg_full), ("smg_full", &smg_full)];
    let bandai = common::bandai_with(&BuildConfig::default());
    let bandai_full = common::bandai_with(&BuildConfig::default().uncompacted());
    if let (Some((_, b, s)), Some((_, bf, sf))) = (&bandai, &bandai_full) {
        sets.extend([
            ("bandai_bpmg", b),
            ("bandai_smg", s),
            ("bandai_bpmg_full", bf),
            ("bandai_smg_full", sf),
        ]);
    }
    let requests: Vec<_> = sets.iter().map(|(_, gs)| common::requests(gs)).collect();
    let mut planners: Vec<Planner> = sets.iter().map(|(_, gs)| Planner::new(gs)).collect();
    let mut plan = TransitionPlan::default();
    let mut best: Vec<Vec<f64>> = requests.iter().map(|r| vec![f64::INFINITY; r.len()]).collect();
    // One warm-up round, then the measured ones.
    for round in 0..=ROUNDS {
        for (k, (_, gs)) in sets.iter().enumerate() {
            let mut cursors = vec![(0, 0); gs.parts().len()];
            for (r, &(clip, f, b)) in requests[k].iter().enumerate() {
                cursors.fill((clip, f));
                let t0 = Instant::now();
                let _ = planners[k].plan_into(gs, &PlanRequest::whole_body(&cursors, b), &config, &mut plan);
                let us = t0.elapsed().as_secs_f64() * 1e6;
                if round > 0 {
                    best[k][r] = best[k][r].min(us);
                }
            }
        }
    }
    let mut quantiles = Vec::new();
    for (k, (name, gs)) in sets.iter().enumerate() {
        let times = &mut best[k];
        times.sort_by(f64::total_cmp);
        let q = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
        quantiles.push((q(0.5), q(0.99)));
        let edges: usize = gs.parts().iter().map(|g| g.transitions().len()).sum();
        println!(
            "search {name}: {edges} transitions, {} requests, median {:.1} µs, p99 {:.1} µs, max {:.1} µs, total {:.2} ms (fastest of {ROUNDS} rounds per request)",
            times.len(),
            q(0.5),
            q(0.99),
            q(1.0),
            times.iter().sum::<f64>() / 1e3,
        );
    }
    // The sets come in pairs: BPMG, then SMG on the same clips and build.
    for (pair, q) in sets.chunks(2).zip(quantiles.chunks(2)) {
        if let ([(b, _), (s, _)], [(bm, bp), (sm, sp)]) = (pair, q) {
            println!("search {b} / {s}: median {:.1}×, p99 {:.1}×", bm / sm, bp / sp);
        }
    }
    for (k, (name, gs)) in sets.iter().enumerate().take(4) {
        let mut cursors = vec![(0, 0); gs.parts().len()];
        let planner = &mut planners[k];
        c.bench_function(&format!("search/{name}/all_requests"), |bench| {
            bench.iter(|| {
                for &(clip, f, b) in &requests[k] {
                    cursors.fill((clip, f));
                    let _ = planner.plan_into(gs, &PlanRequest::whole_body(&cursors, b), &config, &mut plan);
                }
            });
        });
    }
}

criterion_group! { name = benches; config = Criterion::default().sample_size(10); targets = bench }
criterion_main!(benches);
