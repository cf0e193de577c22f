//! Character-ticks per second for 1, 100, 10,000 and 100,000 characters on the 31-joint CMU
//! skeleton, forward kinematics included. Target (issue 4): ≥ 1,000,000 character-ticks/s on 2
//! cores.
//!
//! `floor` is what any animation runtime must do per character and tick, in the same run and
//! parallel split: sample one clip at a fractional frame and run forward kinematics for every
//! joint. Issue 15 asks `tick` (b) to cost at most 1.5× the floor (a) for 10,000 characters.
//!
//! Two configurations in one run: `tick` is the default (inertialized blending, rate ramps,
//! foot locking with two-bone IK, a dwell between jumps); `tick_paper` the runtime as it was
//! before them (the paper's crossfade, rates that step, no foot locking, no dwell) — the
//! before/after of the transition-quality work on the same machine and build.

#![allow(clippy::unwrap_used)]

mod common;

use common::floor::Sampler;

use std::sync::Arc;

use bpmg_core::MotionSet;
use bpmg_core::runtime::{BlendMode, Character, CharacterConfig, Crowd};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;

/// Crowd sizes measured.
const SIZES: [usize; 4] = [1, 100, 10_000, 100_000];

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
    floor(c, &set);
    for (name, config) in [("tick", CharacterConfig::default()), ("tick_paper", paper)] {
        let proto = Character::new(Arc::clone(&bpmg), Arc::clone(&set), config, "walk").unwrap();
        run(c, name, &proto);
    }
}

fn run(c: &mut Criterion, name: &str, proto: &Character) {
    let mut group = c.benchmark_group(name);
    for n in SIZES {
        let mut crowd = Crowd::new((0..n).map(|_| proto.clone()).collect());
        // Spread the crowd over phases and behaviours, and warm it up (loops, crossfades).
        let behaviours = proto.graphs().behaviours().to_vec();
        for k in 0..n {
            crowd.characters[k].tick((k % 97) as f32 / 60.0);
            let _ = crowd.request(k, &behaviours[k % behaviours.len()]);
        }
        for _ in 0..120 {
            crowd.tick(1.0 / 60.0);
        }
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(format!("{n}_characters"), |b| b.iter(|| crowd.tick(1.0 / 60.0)));
    }
    group.finish();
}

/// The floor: per character, sample its clip at a fractional frame and run FK, in the same
/// parallel split as `Crowd::tick` (chunks of at least 16 characters, four per thread).
fn floor(c: &mut Criterion, set: &MotionSet) {
    let mut group = c.benchmark_group("floor");
    for n in SIZES {
        let mut samplers: Vec<Sampler> = (0..n).map(|k| Sampler::new(set, k)).collect();
        let chunk = n.div_ceil(4 * rayon::current_num_threads().max(1)).max(16);
        group.throughput(Throughput::Elements(n as u64));
        group.bench_function(format!("{n}_characters"), |b| {
            b.iter(|| {
                samplers.par_chunks_mut(chunk).for_each(|ss| ss.iter_mut().for_each(|s| s.tick(set)));
            });
        });
    }
    group.finish();
}

criterion_group! { name = benches; config = Criterion::default().sample_size(20); targets = bench }
criterion_main!(benches);
