//! Character-ticks per second for 1, 100, 10,000 and 100,000 characters on the 31-joint CMU
//! skeleton, forward kinematics included. Target (issue 4): ≥ 1,000,000 character-ticks/s on 2
//! cores.
//!
//! `floor` is what any animation runtime must do per character and tick, in the same run and
//! parallel split: sample one clip at a fractional frame and run forward kinematics for every
//! joint. Issue 15 asks `tick` (b) to cost at most 1.5× the floor (a) for 10,000 characters.
//!
//! Three configurations in one run: `tick` is the default (inertialized blending, rate ramps,
//! foot locking with two-bone IK, a dwell between jumps); `tick_lod` the default with foot
//! locking switched off (`Character::set_foot_lock(false)`: the level of detail a crowd gives
//! its distant characters); `tick_paper` the runtime as it was before the transition-quality
//! work (the paper's crossfade, rates that step, no foot locking, no dwell) — its before/after
//! on the same machine and build.
//!
//! `tick_steered` is the default with a steering goal held (`Character::set_steer`): the issue
//! asks a tick with a goal to cost within 10 % of one without.
//!
//! After criterion's groups, the bench prints per size the floor and both configurations timed
//! again, interleaved round by round, with each one's cost as a multiple of the floor's: the
//! (b)/(a) ratio from one run.

#![allow(clippy::unwrap_used)]

mod common;

use common::floor::Sampler;

use std::sync::Arc;
use std::time::Instant;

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
    let make = |config| Character::new(Arc::clone(&bpmg), Arc::clone(&set), config, "walk").unwrap();
    let mut lod = make(CharacterConfig::default());
    assert!(lod.set_foot_lock(false), "the CMU skeleton has legs");
    // Steering: every character holds a goal (its start facing plus 30°, at the walk's speed),
    // so the correction, the gait check and the heading searches run.
    let mut steered = make(CharacterConfig::default());
    let walk = steered.gaits().all().first().map_or(1.0, |g| g.1);
    steered.set_steer(Some(bpmg_core::runtime::Steer::heading(steered.facing() + 30f32.to_radians(), walk)));
    let protos: Vec<(&str, Character)> = vec![
        ("tick", make(CharacterConfig::default())),
        ("tick_lod", lod),
        ("tick_paper", make(paper)),
        ("tick_steered", steered),
    ];
    for (name, proto) in &protos {
        run(c, name, proto);
    }
    ratios(&set, &protos);
}

/// A crowd of `n` copies of `proto`, spread over phases and behaviours and warmed up (loops,
/// blends), as the benches tick it.
fn crowd_of(proto: &Character, n: usize) -> Crowd {
    let mut crowd = Crowd::new((0..n).map(|_| proto.clone()).collect());
    let behaviours = proto.graphs().behaviours().to_vec();
    for k in 0..n {
        crowd.characters[k].tick((k % 97) as f32 / 60.0);
        let _ = crowd.request(k, &behaviours[k % behaviours.len()]);
    }
    for _ in 0..120 {
        crowd.tick(1.0 / 60.0);
    }
    crowd
}

/// Rounds of [`ratios`]; each times every configuration once, one after another.
const RATIO_ROUNDS: usize = 7;

/// The floor and each configuration timed in the same run, interleaved round by round (so a
/// change in the machine's load shows in all of them alike), the fastest round of each: M
/// character-ticks/s and the ratio of each configuration's cost to the floor's, printed per
/// crowd size.
fn ratios(set: &MotionSet, protos: &[(&str, Character)]) {
    for n in SIZES {
        // About 200,000 character-ticks per timing.
        let ticks = (200_000 / n).clamp(2, 2_000);
        let mut samplers: Vec<Sampler> = (0..n).map(|k| Sampler::new(set, k)).collect();
        let chunk = n.div_ceil(4 * rayon::current_num_threads().max(1)).max(16);
        let mut crowds: Vec<Crowd> = protos.iter().map(|(_, p)| crowd_of(p, n)).collect();
        let mut best = vec![f64::INFINITY; 1 + crowds.len()];
        for _ in 0..RATIO_ROUNDS {
            let t0 = Instant::now();
            for _ in 0..ticks {
                samplers.par_chunks_mut(chunk).for_each(|ss| ss.iter_mut().for_each(|s| s.tick(set)));
            }
            best[0] = best[0].min(t0.elapsed().as_secs_f64());
            for (k, crowd) in crowds.iter_mut().enumerate() {
                let t0 = Instant::now();
                for _ in 0..ticks {
                    crowd.tick(1.0 / 60.0);
                }
                best[k + 1] = best[k + 1].min(t0.elapsed().as_secs_f64());
            }
        }
        let rate = |s: f64| (n * ticks) as f64 / s / 1e6;
        let mut line = format!("tick ratios, {n} characters: floor {:.2} M/s", rate(best[0]));
        for ((name, _), &s) in protos.iter().zip(&best[1..]) {
            line += &format!(", {name} {:.2} M/s = {:.2}× the floor", rate(s), s / best[0]);
        }
        println!("{line} (fastest of {RATIO_ROUNDS} interleaved rounds of {ticks} ticks)");
    }
}

fn run(c: &mut Criterion, name: &str, proto: &Character) {
    let mut group = c.benchmark_group(name);
    for n in SIZES {
        let mut crowd = crowd_of(proto, n);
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
