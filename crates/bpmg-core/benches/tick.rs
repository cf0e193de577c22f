//! Character-ticks per second for 1, 100 and 10,000 characters on the 31-joint CMU skeleton,
//! forward kinematics included. Target (issue 4): ≥ 1,000,000 character-ticks/s on 2 cores.
//!
//! Two configurations in one run: `tick` is the default (inertialized blending, rate ramps,
//! foot locking with two-bone IK, a dwell between jumps); `tick_paper` the runtime as it was
//! before them (the paper's crossfade, rates that step, no foot locking, no dwell) — the
//! before/after of the transition-quality work on the same machine and build.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use bpmg_core::runtime::{BlendMode, Character, CharacterConfig, Crowd};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let Some((set, bpmg, _)) = common::cmu() else { return };
    let (set, bpmg) = (Arc::new(set), Arc::new(bpmg));
    let mut paper = CharacterConfig {
        blend: BlendMode::Crossfade,
        rate_ramp_frames: 0.0,
        foot_lock: false,
        ..CharacterConfig::default()
    };
    paper.loop_time_window = None;
    for (name, config) in [("tick", CharacterConfig::default()), ("tick_paper", paper)] {
        let proto = Character::new(Arc::clone(&bpmg), Arc::clone(&set), config, "walk").unwrap();
        run(c, name, &proto);
    }
}

fn run(c: &mut Criterion, name: &str, proto: &Character) {
    let mut group = c.benchmark_group(name);
    for n in [1usize, 100, 10_000] {
        let mut crowd = Crowd::new((0..n).map(|_| proto.clone()).collect());
        // Spread the crowd over phases and behaviours, and warm it up (loops, crossfades).
        let behaviours = proto.graphs().behaviours().to_vec();
        for (k, ch) in crowd.characters.iter_mut().enumerate() {
            ch.tick((k % 97) as f32 / 60.0);
            let _ = ch.request(&behaviours[k % behaviours.len()]);
        }
        for _ in 0..120 {
            crowd.tick(1.0 / 60.0);
        }
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(format!("{n}_characters"), |b| b.iter(|| crowd.tick(1.0 / 60.0)));
    }
    group.finish();
}

criterion_group! { name = benches; config = Criterion::default().sample_size(20); targets = bench }
criterion_main!(benches);
