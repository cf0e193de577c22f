//! The runtime character through its public API, on the hand-made data of `support`.

#![allow(clippy::unwrap_used)]

mod support;

use std::sync::Arc;

use bpmg_core::graph::ClipInfo;
use bpmg_core::runtime::{Character, CharacterConfig, Crowd, Event, RequestError};
use bpmg_core::{Clip, GraphSet, MotionSet};
use glam::Vec3;
use proptest::prelude::*;

fn character(parts: usize) -> Character {
    let (g, m) = support::toy(parts);
    Character::new(g, m, CharacterConfig::default(), "walk").unwrap()
}

fn positions(c: &Character) -> Vec<Vec3> {
    c.pose().model_transforms().iter().map(|m| Vec3::from(m.translation)).collect()
}

fn assert_sane(c: &Character) {
    for q in c.pose().local_rotations() {
        assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3, "{q:?}");
    }
    for m in c.pose().model_transforms() {
        assert!(m.is_finite());
    }
}

#[test]
fn rejects_mismatched_data_and_unknown_behaviours() {
    let (g, m) = support::toy(4);
    // A consistent graph set for another skeleton.
    let rehash = |hash: u64, clips: Vec<ClipInfo>| {
        GraphSet::new(
            g.config().clone(),
            g.segmentation().clone(),
            hash,
            clips,
            g.behaviours().to_vec(),
            g.parts().to_vec(),
        )
    };
    let other = rehash(g.skeleton_hash() ^ 1, g.clips().to_vec()).unwrap();
    let e = Character::new(Arc::new(other), Arc::clone(&m), CharacterConfig::default(), "walk").unwrap_err();
    assert!(e.to_string().contains("skeleton differs"), "{e}");
    // Clip metadata that disagrees with the graphs is refused when the set is assembled…
    let mut clips = g.clips().to_vec();
    clips[1].frames -= 1;
    let e = rehash(g.skeleton_hash(), clips).unwrap_err();
    assert!(e.to_string().contains("part `lower_body`"), "{e}");
    // …and a motion set with other clips than the graphs' is refused by the character.
    let shorter = {
        let clips: Vec<Clip> = m.clips().iter().map(|c| c.slice(0..c.frames() - 1)).collect();
        MotionSet::new(m.skeleton().clone(), clips).unwrap()
    };
    let e =
        Character::new(Arc::clone(&g), Arc::new(shorter), CharacterConfig::default(), "walk").unwrap_err();
    assert!(e.to_string().contains("frames"), "{e}");
    let e = Character::new(Arc::clone(&g), Arc::clone(&m), CharacterConfig::default(), "swim").unwrap_err();
    assert!(e.to_string().contains("walk, run"), "{e}");
    let mut c = Character::new(g, m, CharacterConfig::default(), "walk").unwrap();
    let before = c.cursors()[0];
    match c.request("fly") {
        Err(RequestError::UnknownBehaviour { name, known }) => {
            assert_eq!(name, "fly");
            assert_eq!(known, ["walk", "run"]);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(c.cursors()[0], before, "a failed request changes nothing");
    c.tick(0.1);
    assert_eq!(c.behaviour(), "walk");
}

#[test]
fn request_runs_the_plan_and_reports_events() {
    let mut c = character(4);
    c.tick(0.05);
    let summary = c.request("run").unwrap();
    assert!(summary.time >= summary.response);
    let plan = c.plan().unwrap().clone();
    plan.check(c.graphs(), &CharacterConfig::default().search).unwrap();
    let (mut started, mut finished, mut arrived_at) = (vec![false; 4], vec![false; 4], None);
    let dt = 1.0 / 60.0;
    for k in 1..=400 {
        for e in c.tick(dt) {
            match *e {
                Event::PartStarted { part } => started[part as usize] = true,
                Event::PartFinished { part } => finished[part as usize] = true,
                Event::Arrived { behaviour } => {
                    assert_eq!(behaviour, 1);
                    arrived_at.get_or_insert(k);
                }
                Event::PartsArrived { .. } => panic!("a whole-body request arrives for the whole body"),
            }
        }
        assert_sane(&c);
    }
    assert!(started.iter().all(|&s| s) && finished.iter().all(|&f| f), "{started:?} {finished:?}");
    // At 60 Hz one tick is one frame: the body arrives T frames after the request (± 1).
    let at = arrived_at.expect("the body arrives");
    assert!(
        (at as i64 - i64::from(summary.time)).abs() <= 1,
        "arrived after {at} ticks, T = {}",
        summary.time
    );
    assert_eq!(c.behaviour(), "run");
    assert!(c.cursors().iter().all(|k| k.clip == 1));
}

#[test]
fn loops_inside_a_behaviour_without_freezing() {
    for parts in [1, 4] {
        let mut c = character(parts);
        let mut last = c.pose().root_transform().translation.z;
        for second in 0..12 {
            for _ in 0..60 {
                c.tick(1.0 / 60.0);
                assert_sane(&c);
            }
            let z = c.pose().root_transform().translation.z;
            // Walking at 0.02 per frame: about 1.2 per second, never standing still.
            assert!(z - last > 0.8 && z - last < 1.6, "second {second}: moved {}", z - last);
            last = z;
            assert_eq!(c.behaviour(), "walk");
            assert!(c.cursors().iter().all(|k| k.clip == 0));
        }
    }
}

#[test]
fn bad_dt_is_treated_as_zero() {
    let mut c = character(4);
    c.tick(0.1);
    let before = positions(&c);
    for dt in [-1.0, f32::NAN, f32::INFINITY, 0.0] {
        c.tick(dt);
        assert_eq!(positions(&c), before);
    }
    // A huge step is sub-stepped and still loops.
    c.tick(30.0);
    assert_sane(&c);
    assert_eq!(c.behaviour(), "walk");
}

#[test]
fn replanning_during_a_transition_and_crowds() {
    let mut c = character(4);
    c.request("run").unwrap();
    for _ in 0..3 {
        c.tick(1.0 / 60.0);
    }
    let s = c.request("walk").unwrap();
    assert!(s.time >= s.response);
    for _ in 0..300 {
        c.tick(1.0 / 60.0);
        assert_sane(&c);
    }
    assert_eq!(c.behaviour(), "walk");
    assert!(c.cursors().iter().all(|k| k.clip == 0), "back in the walk clip");

    let proto = character(4);
    let mut crowd = Crowd::new((0..8).map(|_| proto.clone()).collect());
    for (k, ch) in crowd.characters.iter_mut().enumerate() {
        ch.warp(k % 2, 10 + k as u32).unwrap();
    }
    for _ in 0..120 {
        crowd.tick(1.0 / 60.0);
    }
    let dts: Vec<f32> = (0..8).map(|k| 0.01 * k as f32).collect();
    crowd.tick_each(&dts);
    // A crowd member ticks exactly like the same character ticked alone.
    let mut alone = proto.clone();
    alone.warp(0, 10).unwrap();
    for _ in 0..120 {
        alone.tick(1.0 / 60.0);
    }
    alone.tick(0.0);
    assert_eq!(positions(&alone), positions(&crowd.characters[0]));
}

/// A crowd large enough to tick in parallel chunks (each character with the next ones'
/// state prefetched) ticks every member exactly as that character ticked alone, each by its
/// own dt.
#[test]
fn a_parallel_crowd_ticks_every_member_as_alone() {
    const N: usize = 53;
    let proto = character(4);
    let start = |k: usize| {
        let mut c = proto.clone();
        c.warp(k % 2, 5 + (k as u32 * 7) % 40).unwrap();
        c
    };
    let dt = |k: usize, tick: usize| 0.004 + 0.002 * ((k * 31 + tick * 17) % 13) as f32;
    let mut crowd = Crowd::new((0..N).map(start).collect());
    let mut alone: Vec<Character> = (0..N).map(start).collect();
    for tick in 0..90 {
        if tick == 30 {
            for k in (0..N).step_by(3) {
                let behaviour = if k % 2 == 0 { "run" } else { "walk" };
                let crowd_plan = crowd.request(k, behaviour).map(|s| s.time);
                assert_eq!(crowd_plan, alone[k].request(behaviour).map(|s| s.time), "character {k}");
            }
        }
        let dts: Vec<f32> = (0..N).map(|k| dt(k, tick)).collect();
        crowd.tick_each(&dts);
        for (k, c) in alone.iter_mut().enumerate() {
            c.tick(dts[k]);
        }
    }
    for (k, c) in alone.iter().enumerate() {
        assert_eq!(positions(c), positions(&crowd.characters[k]), "character {k}");
    }
    // The same with one dt for all.
    for _ in 0..30 {
        crowd.tick(1.0 / 60.0);
        alone.iter_mut().for_each(|c| {
            c.tick(1.0 / 60.0);
        });
    }
    for (k, c) in alone.iter().enumerate() {
        assert_eq!(positions(c), positions(&crowd.characters[k]), "character {k}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Random request sequences at random dt: poses stay valid, joints never jump more than the
    /// data's own per-frame motion allows, and every plan is consistent (all parts reach the
    /// sync frame at T, T ≥ response ≥ 0).
    #[test]
    fn random_requests_keep_the_pose_valid(
        parts in prop_oneof![Just(1usize), Just(4usize)],
        steps in proptest::collection::vec((0.0f32..0.1, proptest::option::weighted(0.05, 0usize..3)), 50..400),
    ) {
        let (g, m) = support::toy(parts);
        let bound_per_frame = support::max_joint_step(&m);
        let config = CharacterConfig::default();
        let mut c = Character::new(g, m, config, "walk").unwrap();
        let mut prev = positions(&c);
        for (dt, req) in steps {
            if let Some(r) = req {
                let name = ["walk", "run", "jump"][r];
                match c.request(name) {
                    Ok(s) => {
                        prop_assert!(s.time >= s.response);
                        let plan = c.plan().unwrap();
                        prop_assert!(plan.check(c.graphs(), &config.search).is_ok(), "{:?}", plan.check(c.graphs(), &config.search));
                        for pp in &plan.parts {
                            prop_assert_eq!(pp.wait + pp.scaled_length + (plan.sync_frame - pp.end_frame), plan.time);
                        }
                    }
                    Err(e) => {
                        let expected = name == "jump" || matches!(e, RequestError::Unreachable { .. });
                        prop_assert!(expected, "{e}");
                    }
                }
            }
            c.tick(dt);
            for q in c.pose().local_rotations() {
                prop_assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3);
            }
            let now = positions(&c);
            // Frames played this tick (paths play at rate ≤ 1), plus one frame of slack for a
            // jump between matched poses and the crossfade's weight change.
            let bound = (dt * 60.0 + 1.0) * bound_per_frame * 2.0;
            for (a, b) in prev.iter().zip(&now) {
                prop_assert!(b.is_finite());
                prop_assert!((*a - *b).length() <= bound, "jump {} > {}", (*a - *b).length(), bound);
            }
            prev = now;
        }
    }
}

/// A request the search cannot serve, made while another transition is under way, leaves that
/// transition exactly as it was (its paths included) and the character follows it to the end.
#[test]
fn a_failed_request_during_a_transition_changes_nothing() {
    use bpmg_core::generate::{GenerateConfig, generate_locomotion};
    use bpmg_core::graph::GraphBuilder;
    let motion = generate_locomotion(&GenerateConfig::default()).unwrap();
    let seg = bpmg_core::Segmentation::paper(motion.skeleton()).unwrap();
    // At this threshold `run` is outside the lower body's component: requests for it fail.
    let graphs = GraphBuilder::new(&motion, &seg).build().unwrap();
    let (graphs, motion) = (Arc::new(graphs), Arc::new(motion));
    let mut c = Character::new(Arc::clone(&graphs), motion, CharacterConfig::default(), "walk").unwrap();
    c.tick(0.2);
    let summary = c.request("slow_walk").unwrap();
    assert!(summary.time > 2, "{summary:?}");
    c.tick(1.0 / 60.0);
    let (plan, cursors) = (c.plan().cloned().unwrap(), c.cursors().to_vec());
    assert!(plan.parts.iter().any(|p| !p.path.is_empty()), "some part moves along a path");
    match c.request("run") {
        Err(RequestError::Unreachable { behaviour, .. }) => assert_eq!(behaviour, "run"),
        other => panic!("expected run to be unreachable at this threshold: {other:?}"),
    }
    assert_eq!(c.plan(), Some(&plan), "the plan under way is untouched");
    assert_eq!(c.cursors(), &cursors[..]);
    for _ in 0..summary.time + 30 {
        c.tick(1.0 / 60.0);
        assert_sane(&c);
    }
    assert_eq!(c.behaviour(), "slow_walk");
}
