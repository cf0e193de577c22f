//! Plan latency per request on the CMU clips: every request frame × target behaviour, median
//! and p99 printed, for BPMG and SMG. Targets (issue 4): BPMG median < 20 µs, p99 < 200 µs.

#![allow(clippy::unwrap_used)]

mod common;

use std::time::Instant;

use bpmg_core::search::{Planner, SearchConfig, TransitionPlan};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let Some((_, bpmg, smg)) = common::cmu() else { return };
    let config = SearchConfig::default();
    for (name, gs) in [("bpmg", &bpmg), ("smg", &smg)] {
        let requests = common::requests(gs);
        let mut planner = Planner::new(gs);
        let mut plan = TransitionPlan::default();
        let mut times = Vec::with_capacity(requests.len());
        let mut cursors = vec![(0, 0); gs.parts().len()];
        for _ in 0..2 {
            times.clear();
            for &(clip, f, b) in &requests {
                cursors.fill((clip, f));
                let t0 = Instant::now();
                let _ = planner.plan_into(gs, &cursors, b, &config, &mut plan);
                times.push(t0.elapsed().as_secs_f64() * 1e6);
            }
        }
        times.sort_by(f64::total_cmp);
        let q = |p: f64| times[((times.len() - 1) as f64 * p) as usize];
        println!(
            "search {name}: {} requests, median {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            times.len(),
            q(0.5),
            q(0.99),
            q(1.0)
        );
        c.bench_function(&format!("search/{name}/all_requests"), |bench| {
            bench.iter(|| {
                for &(clip, f, b) in &requests {
                    cursors.fill((clip, f));
                    let _ = planner.plan_into(gs, &cursors, b, &config, &mut plan);
                }
            });
        });
    }
}

criterion_group! { name = benches; config = Criterion::default().sample_size(10); targets = bench }
criterion_main!(benches);
