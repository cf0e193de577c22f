//! Character-ticks per second for 1, 100 and 10,000 characters on the 31-joint CMU skeleton,
//! forward kinematics included. Target (issue 4): ≥ 1,000,000 character-ticks/s on 2 cores.

#![allow(clippy::unwrap_used)]

mod common;

use std::sync::Arc;

use bpmg_core::runtime::{Character, CharacterConfig, Crowd};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let Some((set, bpmg, _)) = common::cmu() else { return };
    let proto = Character::new(Arc::new(bpmg), Arc::new(set), CharacterConfig::default(), "walk").unwrap();
    let mut group = c.benchmark_group("tick");
    for n in [1usize, 100, 10_000] {
        let mut crowd = Crowd::new((0..n).map(|_| proto.clone()).collect());
        // Spread the crowd over phases and behaviours, and warm it up (loops, crossfades).
        let behaviours = proto.graphs().behaviours.clone();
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
