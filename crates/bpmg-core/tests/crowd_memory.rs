//! Heap per character in a crowd, measured by a counting global allocator (this test binary
//! only): after warm-up (requests, transitions, loops), a character of a `Crowd` holds only its
//! own state, and the crowd's search scratch does not grow with the number of characters.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::generate::{GenerateConfig, generate_locomotion};
use bpmg_core::graph::{GraphBuilder, ThresholdRange};
use bpmg_core::runtime::{Character, CharacterConfig, Crowd};
use bpmg_core::{MotionSet, Segmentation};

#[global_allocator]
static GLOBAL: bpmg_testing::alloc::Counting = bpmg_testing::alloc::Counting;

/// The heap limit per character after warm-up (issue #15).
const LIMIT: usize = 16 * 1024;

/// Live heap bytes per character of a crowd of `n` clones of `hero`, after a warm-up of
/// seeded requests and 10 s of ticks; and the crowd's scratch buffers (count, bytes).
fn per_character(hero: &Character, n: usize) -> (usize, (usize, usize)) {
    let behaviours: Vec<String> = hero.graphs().behaviours().to_vec();
    let before = bpmg_testing::alloc::live_bytes();
    let mut crowd = Crowd::new(vec![hero.clone(); n]);
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    for tick in 0..600 {
        for k in 0..n {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            if seed % 100 < 2 || tick == 0 {
                let b = &behaviours[(seed >> 32) as usize % behaviours.len()];
                let _ = crowd.request(k, b);
            }
        }
        crowd.tick(1.0 / 60.0);
    }
    let live = (bpmg_testing::alloc::live_bytes() - before).max(0) as usize;
    let (count, scratch) = crowd.scratch_usage();
    assert!(crowd.characters.iter().all(|c| c.pose().model_transforms().iter().all(|m| m.is_finite())));
    drop(crowd);
    ((live - scratch.min(live)) / n, (count, scratch))
}

fn check(name: &str, motion: MotionSet) {
    let motion = Arc::new(motion);
    let seg = Segmentation::paper(motion.skeleton()).unwrap();
    let graphs = GraphBuilder::new(&motion, &seg)
        .lowest_connecting(ThresholdRange::default())
        .build()
        .expect("a threshold connects every behaviour");
    let start = graphs.behaviours()[0].clone();
    let hero = Character::new(Arc::new(graphs), motion, CharacterConfig::default(), &start).unwrap();
    let (small, (_, scratch_small)) = per_character(&hero, 64);
    let (large, (count, scratch_large)) = per_character(&hero, 512);
    eprintln!(
        "{name}: {small} B per character (64), {large} B (512); crowd scratch {scratch_small} / {scratch_large} B"
    );
    assert!(large <= LIMIT, "{name}: {large} bytes per character, more than {LIMIT}");
    assert!(small <= LIMIT, "{name}: {small} bytes per character, more than {LIMIT}");
    // The scratch pool is bounded by the thread count (four per thread), not by the characters.
    let threads = rayon::current_num_threads();
    assert!(count <= 4 * threads, "{count} scratch buffers for {threads} threads");
    assert!(scratch_large <= scratch_small.max(1) * 4 * threads, "{scratch_small} → {scratch_large}");
}

#[test]
fn a_crowd_character_holds_a_few_kib() {
    check("generated", generate_locomotion(&GenerateConfig::default()).unwrap());
    if let Some(dir) = bpmg_testing::cmu_dir() {
        check("CMU", MotionSet::load_dir(&dir).unwrap().set.resampled(60.0));
    }
}
