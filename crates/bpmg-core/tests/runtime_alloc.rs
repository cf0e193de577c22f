//! `Character::tick` does not allocate after warm-up: a counting global allocator (this test
//! binary only) counts allocations during many ticks, loops and crossfades included.

#![allow(clippy::unwrap_used)]

mod support;

use bpmg_core::runtime::{Character, CharacterConfig};
use bpmg_testing::alloc;

#[global_allocator]
static GLOBAL: alloc::Counting = alloc::Counting;

/// The allocation counter is the process's, and the test harness allocates while it reports a
/// finished test: this binary holds one test, which checks plain and layered characters in turn.
#[test]
fn tick_does_not_allocate_after_warm_up() {
    plain_characters();
    layered_characters();
    steered_characters();
    retargeted_characters();
}

/// Retargeting each tick's pose onto another skeleton allocates nothing after warm-up (on the
/// generated data, whose skeleton has legs; the toy's has none).
fn retargeted_characters() {
    use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter, RoleTable, TargetSkeleton};
    use std::sync::Arc;
    let dir = bpmg_testing::workspace_root().join("assets").join("turning");
    let m = bpmg_core::MotionSet::load_dir(&dir).unwrap().set;
    let target = TargetSkeleton::from_skeleton(m.skeleton()).unwrap();
    let map = Arc::new(RetargetMap::new(&m, target, &RoleTable::default(), &RoleTable::default()).unwrap());
    let mut onto = Retargeter::new(map, RetargetConfig::default());
    let mut skin = vec![glam::Mat4::IDENTITY; onto.map().target().skin_joints().len()];
    let sk = m.skeleton();
    let n = sk.len();
    let (mut r, mut t, mut model) =
        (vec![glam::Quat::IDENTITY; n], vec![glam::Vec3::ZERO; n], vec![glam::Affine3A::IDENTITY; n]);
    let mut round = || {
        for clip in m.clips() {
            for f in 0..clip.frames() {
                clip.sample(sk, f as f32, &mut r, &mut t);
                sk.local_to_model(&r, &t, &mut model);
                onto.apply(&model, 1.0 / clip.fps());
                onto.skin_matrices(&mut skin);
            }
        }
    };
    round();
    let before = alloc::allocations();
    round();
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations retargeting every frame of the generated set");
}

/// Steering allocates nothing after warm-up: goal changes, gait changes, heading searches with
/// their landing sets, the correction.
fn steered_characters() {
    use bpmg_core::runtime::Steer;
    let (g, m) = support::toy(4);
    let mut c = Character::new(g, m, CharacterConfig::default(), "walk").unwrap();
    let f0 = c.facing();
    let speeds: Vec<f32> = c.gaits().all().iter().map(|g| g.1).collect();
    assert!(speeds.len() >= 2, "{speeds:?}");
    let round = |c: &mut Character, sign: f32| {
        for k in 0..3000 {
            if k % 90 == 0 {
                let speed = speeds[(k / 90) % speeds.len()];
                c.set_steer(Some(Steer::heading(f0 + sign * (k as f32).to_radians(), speed)));
            }
            c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
        }
    };
    round(&mut c, 1.0);
    let before = alloc::allocations();
    round(&mut c, -1.0);
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 3000 steered ticks");
    assert!(c.steer_stats().unwrap().turned > 1.0, "the steered character turned");
}

fn plain_characters() {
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
            let before = c.pose().root_transform().translation.z;
            c.tick(if k % 3 == 0 { 1.0 / 30.0 } else { 1.0 / 144.0 });
            frames_moved += c.pose().root_transform().translation.z - before;
        }
        let n = alloc::allocations() - before;
        assert_eq!(n, 0, "{n} allocations in 5000 ticks ({parts} parts)");
        // The ticks did real work: about 62 s of running, with loops.
        assert!(frames_moved > 100.0, "{frames_moved}");
    }
}

/// Layers allocate nothing after warm-up either: the groups' pool and plan buffers are made
/// with the character, so layered requests, the layers' own loops, a one-shot's return and
/// the merge that follows it reuse them.
fn layered_characters() {
    use bpmg_core::motion::BehaviourSpec;
    let (g, m) = support::toy(4);
    let mut m = (*m).clone();
    m.set_behaviour_spec("run", Some(BehaviourSpec { parts: None, one_shot: true, ..Default::default() }));
    let mut c = Character::new(g, std::sync::Arc::new(m), CharacterConfig::default(), "walk").unwrap();
    let arms = c.parts_named(&["arms"]).unwrap();
    let upper = c.parts_named(&["upper"]).unwrap();
    let cycle = |c: &mut Character, k: usize| {
        // Every 0.5 s: a layer of the arms or the upper body, or the whole body.
        if k.is_multiple_of(30) {
            let r = match (k / 30) % 4 {
                0 => c.request_parts("run", arms),
                1 => c.request_parts("walk", arms),
                2 => c.request_parts("run", upper),
                _ => c.request("walk"),
            };
            assert!(r.is_ok(), "{r:?}");
        }
        c.tick(1.0 / 60.0);
    };
    for k in 0..2000 {
        cycle(&mut c, k);
    }
    let before = alloc::allocations();
    let mut layered = 0;
    for k in 2000..6000 {
        cycle(&mut c, k);
        layered += usize::from(c.layered());
    }
    let n = alloc::allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 4000 layered ticks");
    assert!(layered > 1000, "layered for {layered} ticks only");
}
