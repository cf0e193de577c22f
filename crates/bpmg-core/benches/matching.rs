//! Motion-matching query latency: building the query (the frame's pose features with a desired
//! trajectory) and the pruned nearest-neighbour search, per query, median and p99 printed, on
//! the CMU clips (every candidate frame × every behaviour, as the character asks: the frame
//! playing and its neighbours excluded, staying priced) and on a generated 100,000-frame
//! database (`generate_locomotion`, 2,000 sampled queries), each beside the brute-force
//! reference. Targets (issue 13): CMU median < 20 µs, p99 < 100 µs.
//!
//! As in the `search` bench, each query's figure is its fastest of five rounds, so load from
//! other processes mostly drops out.

#![allow(clippy::unwrap_used)]

use std::time::Instant;

use bpmg_core::MotionSet;
use bpmg_core::generate::{GenerateConfig, generate_locomotion};
use bpmg_core::matching::{DIMS, Database, DatabaseConfig, Exclude, Match, Trajectory, reference};
use criterion::{Criterion, criterion_group, criterion_main};

const ROUNDS: usize = 5;

/// One query as the character makes it: from `(clip, frame)` towards behaviour `b` at its
/// median speed, straight ahead.
#[derive(Clone, Copy)]
struct Query {
    clip: usize,
    frame: u32,
    behaviour: usize,
}

fn trajectory(db: &Database, b: usize) -> Trajectory {
    let (speed, f) = (db.median_speed(b), db.forward());
    let mut t = Trajectory::default();
    for (k, &h) in db.config().trajectory_frames.iter().enumerate() {
        let d = speed * h as f32 / db.fps();
        t.positions[k] = [f[0] * d, f[1] * d];
        t.directions[k] = [0.0, 1.0];
    }
    t
}

/// Runs query `q` with the pruned search (or the reference).
fn run(db: &Database, trajectories: &[Trajectory], q: Query, brute: bool) -> Option<Match> {
    let mut features = [0.0f32; DIMS];
    db.query_into(q.clip, q.frame, &trajectories[q.behaviour], &mut features);
    let here = db.clip_behaviour(q.clip) == q.behaviour && q.frame < db.clip_candidates(q.clip);
    let stay = if here { db.cost(&features, q.clip, q.frame) } else { f32::INFINITY };
    let exclude = Some(Exclude { clip: q.clip, frame: q.frame, radius: 20 });
    if brute {
        reference::search(db, &features, q.behaviour, exclude, stay)
    } else {
        db.search(&features, q.behaviour, exclude, stay)
    }
}

/// Median, p99 and max of each query's fastest round, in µs.
fn latency(db: &Database, queries: &[Query], brute: bool) -> (f64, f64, f64) {
    let trajectories: Vec<Trajectory> = (0..db.behaviours().len()).map(|b| trajectory(db, b)).collect();
    let mut best = vec![f64::INFINITY; queries.len()];
    for round in 0..=ROUNDS {
        for (k, &q) in queries.iter().enumerate() {
            let t0 = Instant::now();
            std::hint::black_box(run(db, &trajectories, q, brute));
            let us = t0.elapsed().as_secs_f64() * 1e6;
            if round > 0 {
                best[k] = best[k].min(us);
            }
        }
    }
    best.sort_by(f64::total_cmp);
    let at = |p: f64| best[((best.len() - 1) as f64 * p) as usize];
    (at(0.5), at(0.99), at(1.0))
}

fn report(name: &str, db: &Database, queries: &[Query], build_ms: f64) {
    let (m, p99, max) = latency(db, queries, false);
    let (bm, bp99, _) = latency(db, queries, true);
    println!(
        "matching {name}: {} rows, {:.1} MiB, built in {build_ms:.0} ms; {} queries: median {m:.2} µs, p99 {p99:.2} µs, max {max:.1} µs (brute force: median {bm:.1} µs, p99 {bp99:.1} µs)",
        db.rows(),
        db.memory_bytes() as f64 / (1024.0 * 1024.0),
        queries.len(),
    );
}

fn build(set: &MotionSet) -> (Database, f64) {
    let t0 = Instant::now();
    let db = Database::build(set, &DatabaseConfig::default()).unwrap();
    (db, t0.elapsed().as_secs_f64() * 1e3)
}

fn bench(c: &mut Criterion) {
    let mut sets: Vec<(&str, Database, Vec<Query>)> = Vec::new();
    if let Some(dir) = bpmg_testing::cmu_dir() {
        let set = MotionSet::load_dir(&dir).unwrap().set.resampled(60.0);
        let (db, ms) = build(&set);
        let mut queries = Vec::new();
        for clip in 0..db.clip_count() {
            for frame in 0..db.clip_candidates(clip) {
                for behaviour in 0..db.behaviours().len() {
                    queries.push(Query { clip, frame, behaviour });
                }
            }
        }
        report("cmu", &db, &queries, ms);
        sets.push(("cmu", db, queries));
    }
    // 380 gait cycles per behaviour: 99,789 frames at 60 fps.
    let set = generate_locomotion(&GenerateConfig { cycles: 380, ..GenerateConfig::default() }).unwrap();
    let (db, ms) = build(&set);
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = |n: usize| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng % n as u64) as usize
    };
    let queries: Vec<Query> = (0..2000)
        .map(|_| {
            let clip = next(db.clip_count());
            let frame = next(db.clip_candidates(clip) as usize) as u32;
            Query { clip, frame, behaviour: next(db.behaviours().len()) }
        })
        .collect();
    report("generated_100k", &db, &queries, ms);
    sets.push(("generated_100k", db, queries));
    for (name, db, queries) in &sets {
        let trajectories: Vec<Trajectory> = (0..db.behaviours().len()).map(|b| trajectory(db, b)).collect();
        let sample: Vec<Query> = queries.iter().step_by((queries.len() / 500).max(1)).copied().collect();
        c.bench_function(&format!("matching/{name}/500_queries"), |bench| {
            bench.iter(|| {
                for &q in &sample {
                    std::hint::black_box(run(db, &trajectories, q, false));
                }
            });
        });
    }
}

criterion_group! { name = benches; config = Criterion::default().sample_size(10); targets = bench }
criterion_main!(benches);
