//! `MatchingCharacter::tick` (and `request`) do not allocate after warm-up: a counting global
//! allocator (this test binary only) counts allocations during many ticks, searches and jumps.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::generate::{GenerateConfig, generate_locomotion};
use bpmg_core::matching::{Database, DatabaseConfig};
use bpmg_core::runtime::{MatchingCharacter, MatchingConfig};
use bpmg_testing::alloc;

#[global_allocator]
static GLOBAL: alloc::Counting = alloc::Counting;

#[test]
fn matching_tick_and_request_do_not_allocate_after_warm_up() {
    let motion = generate_locomotion(&GenerateConfig { cycles: 3, ..GenerateConfig::default() }).unwrap();
    let db = Arc::new(Database::build(&motion, &DatabaseConfig::default()).unwrap());
    let mut c = MatchingCharacter::new(db, Arc::new(motion), MatchingConfig::default(), "walk").unwrap();
    let behaviours = ["run", "slow_walk", "long_step_walk", "walk"];
    for k in 0..2000 {
        if k % 200 == 0 {
            c.request(behaviours[(k / 200) % 4]).unwrap();
        }
        c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
    }
    let (before, jumps) = (alloc::allocations(), c.jumps());
    let mut moved = 0.0;
    for k in 0..5000 {
        if k % 250 == 0 {
            c.request(behaviours[(k / 250) % 4]).unwrap();
        }
        let z = c.pose().root_transform().translation;
        c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
        moved += (c.pose().root_transform().translation - z).length();
    }
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 5000 ticks and 20 requests");
    // The ticks did real work: searches jumped and the body walked.
    assert!(c.jumps() - jumps >= 20, "{} jumps", c.jumps() - jumps);
    assert!(moved > 100.0, "{moved}");

    // Steering allocates nothing either: goal changes, gait changes, the steered query.
    let f0 = c.facing();
    let speeds: Vec<f32> = c.gaits().all().iter().map(|g| g.1).collect();
    let round = |c: &mut MatchingCharacter, sign: f32| {
        for k in 0..3000 {
            if k % 90 == 0 {
                let speed = speeds[(k / 90) % speeds.len()];
                c.set_steer(Some(bpmg_core::runtime::Steer::heading(
                    f0 + sign * (k as f32).to_radians(),
                    speed,
                )));
            }
            c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
        }
    };
    round(&mut c, 1.0);
    let before = alloc::allocations();
    round(&mut c, -1.0);
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 3000 steered ticks");
}
