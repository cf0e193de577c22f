//! `Character::tick` does not allocate after warm-up: a counting global allocator (this test
//! binary only) counts allocations during many ticks, loops and crossfades included.

// A global allocator needs `unsafe impl GlobalAlloc`; it only forwards to the system allocator.
#![allow(unsafe_code, clippy::unwrap_used)]

mod support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use bpmg_core::runtime::{Character, CharacterConfig};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call forwards unchanged to `System`, which upholds the `GlobalAlloc` contract.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same layout, forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
        ALLOCATIONS.store(0, Ordering::Relaxed);
        COUNTING.store(true, Ordering::Relaxed);
        let mut frames_moved = 0.0;
        for k in 0..5000 {
            let before = c.root_transform().translation.z;
            c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
            frames_moved += c.root_transform().translation.z - before;
        }
        COUNTING.store(false, Ordering::Relaxed);
        let n = ALLOCATIONS.load(Ordering::Relaxed);
        assert_eq!(n, 0, "{n} allocations in 5000 ticks ({parts} parts)");
        // The ticks did real work: about 62 s of running, with loops.
        assert!(frames_moved > 100.0, "{frames_moved}");
    }
}
