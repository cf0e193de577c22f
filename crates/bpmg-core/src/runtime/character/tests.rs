#![allow(clippy::unwrap_used)]

use super::*;
use crate::generate::{GenerateConfig, generate_locomotion};
use crate::graph::GraphBuilder;
use crate::parts::Segmentation;
use crate::runtime::footlock::{LOCK_IN_FRAMES, RELEASE_FRAMES};

fn character(config: CharacterConfig) -> Character {
    let motion = generate_locomotion(&GenerateConfig::default()).unwrap();
    let seg = Segmentation::paper(motion.skeleton()).unwrap();
    let graphs = GraphBuilder::new(&motion, &seg).build().unwrap();
    let walk = graphs.behaviours()[0].clone();
    Character::new(Arc::new(graphs), Arc::new(motion), config, &walk).unwrap()
}

/// The largest lag of a part behind (or ahead of) the root's part, frames.
fn lag(c: &Character) -> f32 {
    let root = c.cursors[c.shared.root_part].frame;
    c.cursors.iter().map(|k| (k.frame - root).abs()).fold(0.0, f32::max)
}

#[test]
fn phase_locking_brings_parts_back_in_step_smoothly() {
    let mut c = character(CharacterConfig::default());
    let root = c.shared.root_part;
    let other = (root + 1) % c.cursors.len();
    c.warp(0, 20).unwrap();
    c.cursors[other].frame -= 1.5;
    let (mut last, limit) = (lag(&c), c.config.phase_lock);
    for _ in 0..60 {
        let before = c.cursors[other].frame;
        let root_before = c.cursors[root].frame;
        c.tick(1.0 / 60.0);
        let free = |k: &PartCursor| matches!(k.stage, Stage::Idle | Stage::InTarget);
        if !c.cursors.iter().all(free) || c.cursors[other].clip != c.cursors[root].clip {
            break;
        }
        // The part never plays more than `phase_lock` faster or slower than the root's.
        let (moved, root_moved) = (c.cursors[other].frame - before, c.cursors[root].frame - root_before);
        assert!((moved - root_moved).abs() <= limit + 1e-4, "{moved} vs {root_moved}");
        let now = lag(&c);
        assert!(now <= last + 1e-4, "the lag grew: {last} → {now}");
        last = now;
    }
    assert!(last < 0.05, "lag after a second: {last}");
    // Off: the lag stays.
    let mut c = character(CharacterConfig { phase_lock: 0.0, ..CharacterConfig::default() });
    c.warp(0, 20).unwrap();
    c.cursors[other].frame -= 1.5;
    c.tick(1.0 / 60.0);
    assert!((lag(&c) - 1.5).abs() < 1e-3, "{}", lag(&c));
}

#[test]
fn the_fast_leg_rigs_pose_as_the_reference_ik_does() {
    let mut fast = character(CharacterConfig::default());
    let mut reference = fast.clone();
    let mut shared = (*reference.shared).clone();
    shared.feet = shared.feet.map(Legs::without_rigs);
    reference.shared = Arc::new(shared);
    let behaviours = fast.graphs.behaviours().to_vec();
    for k in 0..600 {
        if k % 90 == 45 {
            let b = &behaviours[(k / 90) % behaviours.len()];
            assert_eq!(fast.request(b).is_ok(), reference.request(b).is_ok());
        }
        fast.tick(1.0 / 60.0);
        reference.tick(1.0 / 60.0);
        for (a, b) in fast.pose().model_transforms().iter().zip(reference.pose().model_transforms()) {
            let d = (Vec3::from(a.translation) - Vec3::from(b.translation)).length();
            assert!(d < 1e-3, "tick {k}: {d}");
        }
    }
}

#[test]
fn foot_locking_switches_off_and_on_without_a_step() {
    let dt = 1.0 / 60.0;
    let mut locked = character(CharacterConfig::default());
    let mut animated = character(CharacterConfig { foot_lock: false, ..CharacterConfig::default() });
    assert!(!animated.set_foot_lock(true), "a character made without foot locking has no contacts");
    assert!(!animated.config().foot_lock);
    let run = animated.graphs.behaviours()[1].clone();
    let ticks = std::cell::Cell::new(0);
    let both = |a: &mut Character, b: &mut Character| {
        if ticks.get() == 30 {
            assert_eq!(a.request(&run).is_ok(), b.request(&run).is_ok());
        }
        ticks.set(ticks.get() + 1);
        a.tick(dt);
        b.tick(dt);
        assert_eq!(a.cursors, b.cursors, "the locks never move the cursors");
    };
    // The largest change of a lock's IK weight in one frame: what a lock that lets go or
    // engages at its own pace may do (the smoothstep's steepest slope, 1.5).
    let release_step = 1.5 / RELEASE_FRAMES + 1e-5;
    let engage_step = 1.5 / LOCK_IN_FRAMES + 1e-5;
    // Until a lock is fully engaged, holding its leg off the animation.
    while !locked.locks.weights().contains(&1.0)
        || locked.pose().model_transforms() == animated.pose().model_transforms()
    {
        both(&mut locked, &mut animated);
        assert!(ticks.get() < 600, "no lock engaged");
    }
    // Off: every lock lets go at the pace of a lift-off.
    let mut last = locked.locks.weights();
    assert!(locked.set_foot_lock(false));
    assert!(!locked.config().foot_lock);
    assert_eq!(locked.locks.weights(), last, "the switch itself changes no weight");
    for _ in 0..=RELEASE_FRAMES as usize + 1 {
        both(&mut locked, &mut animated);
        let now = locked.locks.weights();
        for (a, b) in now.iter().zip(&last) {
            assert!(a <= b && b - a <= release_step, "a lock's weight went {b} → {a}");
        }
        last = now;
    }
    // Let go: the pose is the animation's, bit for bit, and stays so.
    assert!(!locked.locks.working(locked.config.foot_lock));
    for _ in 0..120 {
        assert_eq!(locked.pose().model_transforms(), animated.pose().model_transforms());
        assert_eq!(locked.pose().local_rotations(), animated.pose().local_rotations());
        both(&mut locked, &mut animated);
    }
    // On again: the feet lock at their next touch-down, engaging at its pace.
    assert!(locked.set_foot_lock(true));
    let mut last = locked.locks.weights();
    assert!(last.iter().all(|&w| w == 0.0));
    for _ in 0..120 {
        both(&mut locked, &mut animated);
        let now = locked.locks.weights();
        for (a, b) in now.iter().zip(&last) {
            assert!((a - b).abs() <= engage_step.max(release_step), "a lock's weight went {b} → {a}");
        }
        last = now;
    }
    assert!(locked.locks.working(locked.config.foot_lock));
    assert_ne!(
        locked.pose().model_transforms(),
        animated.pose().model_transforms(),
        "the locks engage again"
    );
}

#[test]
fn seams_change_nothing_while_every_part_plays_the_same_frame() {
    let mut on = character(CharacterConfig::default());
    let mut off = character(CharacterConfig { ground_seams: false, ..CharacterConfig::default() });
    assert!(!on.shared.seams.is_empty());
    for _ in 0..30 {
        on.tick(1.0 / 60.0);
        off.tick(1.0 / 60.0);
    }
    assert_eq!(on.cursors, off.cursors);
    for (a, b) in on.pose().local_rotations().iter().zip(off.pose().local_rotations()) {
        assert!(a.dot(*b).abs() > 1.0 - 1e-6, "{a} vs {b}");
    }
}

#[test]
fn a_seam_keeps_its_own_clips_rotation_over_another_part() {
    let mut c = character(CharacterConfig::default());
    let clips = c.motion.clips().len();
    assert!(clips >= 2);
    let seam = c.shared.seams[0].clone();
    let (p, j) = (seam.part as usize, seam.joint as usize);
    // The seam's part plays another clip than the parts above it.
    let other = (c.cursors[p].clip as usize + 1) % clips;
    c.cursors[p].clip = other as u32;
    c.cursors[p].frame = 10.0;
    c.update_pose();
    let motion = Arc::clone(&c.motion);
    let clip = &motion.clips()[other];
    let want = seam.at_frame(clip, 10);
    let shown = seam.shown_above(c.pose().local_rotations()) * c.pose().local_rotations()[j];
    assert!(want.dot(shown).abs() > 1.0 - 1e-5, "{want} vs {shown}");
    // Composed from local rotations instead, the joint keeps the clip's local rotation.
    c.config.ground_seams = false;
    c.update_pose();
    assert!(c.pose().local_rotations()[j].dot(clip.rotations(10)[j]).abs() > 1.0 - 1e-6);
}
