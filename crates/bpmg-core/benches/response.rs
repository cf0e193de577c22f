//! Times the evaluation of every whole-body request and prints the mean response and mean
//! transition time (frames at 60 fps) of BPMG and SMG, so `cargo bench` shows them.

#![allow(clippy::unwrap_used)]

mod common;

use bpmg_core::search::{Planner, SearchConfig};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let Some((_, bpmg, smg)) = common::cmu() else { return };
    let config = SearchConfig::default();
    for (name, gs) in [("bpmg", &bpmg), ("smg", &smg)] {
        let requests = common::requests(gs);
        let mut planner = Planner::new(gs);
        let run = |planner: &mut Planner| {
            let (mut n, mut resp, mut time) = (0u32, 0u64, 0u64);
            for &(clip, f, b) in &requests {
                if let Ok(cost) = planner.evaluate_whole_body(gs, clip, f, b, &config) {
                    n += 1;
                    resp += u64::from(cost.response);
                    time += u64::from(cost.time);
                }
            }
            (n, resp, time)
        };
        let (n, resp, time) = run(&mut planner);
        let (mean_r, mean_t) = (resp as f64 / f64::from(n.max(1)), time as f64 / f64::from(n.max(1)));
        println!(
            "response {name} (threshold {}): {n} of {} requests served, mean response {mean_r:.2} frames, mean T {mean_t:.2} frames",
            gs.config().threshold,
            requests.len()
        );
        c.bench_function(&format!("response/{name}"), |bench| bench.iter(|| run(&mut planner)));
    }
}

criterion_group! { name = benches; config = Criterion::default().sample_size(10); targets = bench }
criterion_main!(benches);
