//! `Character::tick` does not allocate after warm-up: a counting global allocator (this test
//! binary only) counts allocations during many ticks, loops and crossfades included.

#![allow(clippy::unwrap_used)]

mod support;

use bpmg_core::runtime::{Character, CharacterConfig};
use bpmg_testing::alloc;

#[global_allocator]
static GLOBAL: alloc::Counting = alloc::Counting;

#[test]
fn tick_does_not_allocate_after_warm_up() {
    for parts in [1, 4] {
        let (g, m) = support::toy(parts);
        let mut c = Character::new(g, m, CharacterConfig::default(), "walk").unwrap();
        // Warm up: a request, its transition, and several loops in the new behaviour.
        c.request("run").unwrap();
        for k in 0..2000 {
            c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
        }
        let before = alloc::allocations();
        let mut frames_moved = 0.0;
        for k in 0..5000 {
            let before = c.root_transform().translation.z;
            c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
            frames_moved += c.root_transform().translation.z - before;
        }
        let n = alloc::allocations() - before;
        assert_eq!(n, 0, "{n} allocations in 5000 ticks ({parts} parts)");
        // The ticks did real work: about 62 s of running, with loops.
        assert!(frames_moved > 100.0, "{frames_moved}");
    }
}
