#![allow(clippy::unwrap_used)]

use proptest::prelude::*;

use super::Join;
use super::reference::plan_reference;
use super::*;
use crate::graph::fixtures;

/// [`fixtures::graph_set`] with every node in the component and distances that vary by edge.
fn graph_set(clips: &[(u32, u32)], behaviours: usize, edges: &[Vec<(u32, u32, u32, u32)>]) -> GraphSet {
    fixtures::graph_set(clips, behaviours, edges, &[], |a, i, b, j| {
        0.01 * (1 + (i * 7 + j * 3 + a + b) % 5) as f32
    })
}

/// The paper's model (no dwell, the default), which the hand-made cases below spell out.
fn cfg(window: u32, horizon: u32) -> SearchConfig {
    SearchConfig { time_window: window, horizon, min_dwell: 1, ..SearchConfig::default() }
}

#[test]
fn rejects_bad_inputs() {
    let gs = graph_set(&[(0, 10), (1, 10)], 2, &[vec![(0, 2, 1, 3)]]);
    let c = SearchConfig::default();
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&[], 1), &c),
        Err(SearchError::PartCount { expected: 1, got: 0 })
    ));
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&[(0, 0)], 5), &c),
        Err(SearchError::UnknownBehaviour { .. })
    ));
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&[(0, 10)], 1), &c),
        Err(SearchError::NotInGraph { .. })
    ));
    let bad = SearchConfig { min_rate: 0.0, ..c };
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&[(0, 0)], 1), &bad),
        Err(SearchError::BadConfig { .. })
    ));
    let bad = SearchConfig { horizon: MAX_HORIZON + 1, ..c };
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&[(0, 0)], 1), &bad),
        Err(SearchError::BadConfig { .. })
    ));
    // The only transition is at frame 2: from frame 3 on there is no way.
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&[(0, 3)], 1), &c),
        Err(SearchError::Unreachable { .. })
    ));
}

#[test]
fn single_part_counts_time_like_eq1() {
    // Clip 0 (b0) frames 0..20; transition at i = 5 into clip 1 (b1) at j + 1 = 8.
    let gs = graph_set(&[(0, 20), (1, 20)], 2, &[vec![(0, 5, 1, 8)]]);
    let p = plan(&gs, &PlanRequest::whole_body(&[(0, 2)], 1), &SearchConfig::default()).unwrap();
    p.check(&gs, &SearchConfig::default()).unwrap();
    // Wait 3 frames (2 → 5), jump (1 frame): T = 3 + 1 + (s − j) with s = j = 8.
    assert_eq!((p.time, p.response, p.sync_frame), (4, 3, 8));
    let pp = &p.parts[0];
    assert_eq!((pp.wait, pp.origin_frame, pp.length, pp.scaled_length, pp.end_frame), (3, 5, 1, 1, 8));
    assert_eq!(pp.path.len(), 1);
}

#[test]
fn early_part_is_slowed_to_arrive_together() {
    // Part 0 leaves at once: a jump into clip 2, 3 frames there, a jump into clip 1 at 10
    // (l = 5 edges). Part 1 can only leave at 8, jumping into clip 1 at 12.
    // At s = 12: part 1 needs T ∈ [8 + 1, 8 + 2]; part 0 needs [5, 10] + (12 − 10) = [7, 12].
    // So T = 9 and part 0 plays its 5 edges in 9 − 2 = 7 frames.
    let edges = vec![vec![(0, 0, 2, 0), (2, 3, 1, 10)], vec![(0, 8, 1, 12)]];
    let gs = graph_set(&[(0, 30), (1, 30), (2, 30)], 2, &edges);
    let c = cfg(20, 60);
    let p = plan(&gs, &PlanRequest::whole_body(&[(0, 0), (0, 0)], 1), &c).unwrap();
    p.check(&gs, &c).unwrap();
    assert_eq!((p.time, p.response, p.sync_frame), (9, 0, 12));
    assert_eq!((p.parts[0].length, p.parts[0].scaled_length, p.parts[0].end_frame), (5, 7, 10));
    assert_eq!((p.parts[1].wait, p.parts[1].scaled_length), (8, 1));
    assert_eq!(p.parts[0].path.len(), 2);
    let r = plan_reference(&gs, &PlanRequest::whole_body(&[(0, 0), (0, 0)], 1), &c).unwrap();
    assert_eq!((p.time, p.response), (r.time, r.response));
}

#[test]
fn scaling_lets_an_early_part_wait_on_the_path() {
    // Part 0 jumps at frame 0 into clip 2 and then at frame 2 of clip 2 into target clip 1 at 6:
    // l = 1 + 2 + 1 = 4 edges. Part 1 leaves at 3 and enters clip 1 at 6: T = 4.
    // Unscaled, part 0 would arrive at 4 too: rate 1. Shift part 1 to leave at 5: part 0 must
    // stretch to 6 frames (rate 4/6 ≥ 0.5).
    let edges = vec![vec![(0, 0, 2, 0), (2, 2, 1, 6)], vec![(0, 5, 1, 6)]];
    let gs = graph_set(&[(0, 30), (1, 30), (2, 30)], 2, &edges);
    let c = cfg(20, 60);
    let p = plan(&gs, &PlanRequest::whole_body(&[(0, 0), (0, 0)], 1), &c).unwrap();
    p.check(&gs, &c).unwrap();
    assert_eq!((p.time, p.response, p.sync_frame), (6, 0, 6));
    assert_eq!((p.parts[0].length, p.parts[0].scaled_length), (4, 6));
    assert!((p.parts[0].rate() - 4.0 / 6.0).abs() < 1e-6);
    assert_eq!(p.parts[0].path.len(), 2);
    // With the rate fixed at 1 part 0 cannot wait on the path; it has no later departure, so
    // the request is unreachable.
    let rigid = SearchConfig { min_rate: 1.0, ..c };
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&[(0, 0), (0, 0)], 1), &rigid),
        Err(SearchError::Unreachable { .. })
    ));
    assert!(plan_reference(&gs, &PlanRequest::whole_body(&[(0, 0), (0, 0)], 1), &rigid).is_err());
}

#[test]
fn time_window_binds_departures() {
    // Part 0 can only leave at 0 (into frame 15), part 1 only at 25 (into frame 40): they
    // would meet at s = 40, T = 26, but departures and end frames are 25 apart.
    let edges = vec![vec![(0, 0, 1, 15)], vec![(0, 25, 1, 40)]];
    let gs = graph_set(&[(0, 60), (1, 60)], 2, &edges);
    assert!(plan(&gs, &PlanRequest::whole_body(&[(0, 0), (0, 0)], 1), &cfg(20, 120)).is_err());
    let p = plan(&gs, &PlanRequest::whole_body(&[(0, 0), (0, 0)], 1), &cfg(30, 120)).unwrap();
    p.check(&gs, &cfg(30, 120)).unwrap();
    assert_eq!((p.time, p.response, p.sync_frame), (26, 0, 40));
}

#[test]
fn staying_part_is_time_scaled_in_its_clip() {
    // Part 0 is already in clip 1 (behaviour 1) at frame 5; part 1 is in clip 0 and jumps at 3
    // into clip 1 at 10.
    let edges = vec![vec![(0, 0, 1, 0)], vec![(0, 3, 1, 10)]];
    let gs = graph_set(&[(0, 30), (1, 30)], 2, &edges);
    let c = cfg(20, 60);
    let p = plan(&gs, &PlanRequest::whole_body(&[(1, 5), (0, 0)], 1), &c).unwrap();
    p.check(&gs, &c).unwrap();
    assert!(p.parts[0].stays);
    assert_eq!(p.response, 0);
    let r = plan_reference(&gs, &PlanRequest::whole_body(&[(1, 5), (0, 0)], 1), &c).unwrap();
    assert_eq!((p.time, p.response, p.total_wait()), (r.time, r.response, r.total_wait));
    // A request for the behaviour the whole body is in is served at once.
    let p = plan(&gs, &PlanRequest::whole_body(&[(1, 5), (1, 5)], 1), &c).unwrap();
    assert_eq!((p.time, p.response), (0, 0));
    // Without staying the parts must find a transition into behaviour 1.
    let no_stay = SearchConfig { allow_stay: false, ..c };
    assert!(plan(&gs, &PlanRequest::whole_body(&[(1, 5), (1, 5)], 1), &no_stay).is_err());
}

impl TransitionPlan {
    fn total_wait(&self) -> u32 {
        self.parts.iter().map(|p| p.wait).sum()
    }
}

/// Compares the fast and the reference search on one request.
fn agree(gs: &GraphSet, cursors: &[(usize, u32)], target: usize, c: &SearchConfig) -> Result<(), String> {
    let fast = plan(gs, &PlanRequest::whole_body(cursors, target), c);
    let slow = plan_reference(gs, &PlanRequest::whole_body(cursors, target), c);
    match (fast, slow) {
        (Ok(f), Ok(s)) => {
            f.check(gs, c).map_err(|e| format!("{cursors:?} → {target}: invalid plan: {e}\n{f:#?}"))?;
            let fc = f.cost();
            if (fc.time, fc.response, fc.total_wait) != (s.time, s.response, s.total_wait)
                || (fc.distance - s.distance).abs() > 1e-4
            {
                return Err(format!("{cursors:?} → {target}: fast {fc:?} reference {s:?}"));
            }
            Ok(())
        }
        (Err(_), Err(_)) => Ok(()),
        (f, s) => Err(format!("{cursors:?} → {target}: fast {:?} reference {:?}", f.map(|p| p.cost()), s)),
    }
}

fn arb_set() -> impl Strategy<Value = GraphSet> {
    (1usize..=3, proptest::collection::vec((0u32..3, 8u32..24), 2..4)).prop_flat_map(|(parts, clips)| {
        let n = clips.len() as u32;
        let clips2 = clips.clone();
        let edge = (0..n, 0u32..24, 0..n, 0u32..24);
        proptest::collection::vec(proptest::collection::vec(edge, 1..10), parts).prop_map(move |edges| {
            let fixed: Vec<Vec<(u32, u32, u32, u32)>> = edges
                .into_iter()
                .map(|e| {
                    e.into_iter()
                        .map(|(a, i, b, j)| (a, i % clips2[a as usize].1, b, j % clips2[b as usize].1))
                        .filter(|&(a, i, b, j)| !(a == b && i + 1 == j))
                        .collect()
                })
                .collect();
            graph_set(&clips2, 3, &fixed)
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    /// Fast and reference search give the same T, response, summed waits and distance on every
    /// whole-body request of random small graph sets, and on random per-part cursors.
    #[test]
    fn fast_matches_reference_on_random_graphs(
        gs in arb_set(),
        window in 0u32..8,
        horizon in 4u32..40,
        max_rate in prop_oneof![Just(1.0f32), Just(1.5f32)],
        stay in any::<bool>(),
        min_dwell in prop_oneof![Just(0u32), Just(1), Just(3), Just(10)],
        seed in any::<u64>(),
    ) {
        let c = SearchConfig { time_window: window, horizon, min_rate: 0.5, max_rate, allow_stay: stay, min_dwell };
        let parts = gs.parts().len();
        for (clip, info) in gs.clips().iter().enumerate() {
            for f in 0..info.frames {
                for target in 0..gs.behaviours().len() {
                    let cursors = vec![(clip, f); parts];
                    prop_assert!(agree(&gs, &cursors, target, &c).is_ok(), "{}", agree(&gs, &cursors, target, &c).unwrap_err());
                }
            }
        }
        let mut x = seed;
        for _ in 0..20 {
            let cursors: Vec<(usize, u32)> = (0..parts).map(|_| {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let clip = (x >> 33) as usize % gs.clips().len();
                (clip, (x >> 13) as u32 % gs.clips()[clip].frames)
            }).collect();
            let target = (x >> 50) as usize % gs.behaviours().len();
            prop_assert!(agree(&gs, &cursors, target, &c).is_ok(), "{}", agree(&gs, &cursors, target, &c).unwrap_err());
        }
    }
}

#[test]
fn plan_round_trips_through_serde() {
    let gs = graph_set(&[(0, 20), (1, 20)], 2, &[vec![(0, 5, 1, 8)]]);
    let p = plan(&gs, &PlanRequest::whole_body(&[(0, 2)], 1), &SearchConfig::default()).unwrap();
    let text = serde_json::to_string(&p).unwrap();
    let back: TransitionPlan = serde_json::from_str(&text).unwrap();
    assert_eq!(p, back);
    let mut planner = Planner::new(&gs);
    let cost = planner.evaluate_whole_body(&gs, 0, 2, 1, &SearchConfig::default()).unwrap();
    assert_eq!(cost, p.cost());
}

/// The cost of the planner `planner` on one request, compared with the reference.
fn agree_with(
    planner: &mut Planner,
    gs: &GraphSet,
    cursors: &[(usize, u32)],
    target: usize,
    c: &SearchConfig,
) -> Result<(), String> {
    // A whole-body request is the request for every part (`PlanRequest::whole_body` is
    // `PlanRequest::parts` with every part).
    agree_parts(planner, gs, cursors, PartMask::all(gs.parts().len()), target, c)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// The on-the-fly BFS path (taken by departures past the arrival-profile budget) agrees
    /// with the reference too, and so does one planner reused across every request of a set
    /// (tables and scratch kept between requests).
    #[test]
    fn bfs_path_and_reused_planner_match_reference(
        gs in arb_set(),
        window in 0u32..8,
        horizon in 4u32..40,
        max_rate in prop_oneof![Just(1.0f32), Just(1.5f32)],
        stay in any::<bool>(),
        min_dwell in prop_oneof![Just(1u32), Just(4), Just(10)],
    ) {
        let c = SearchConfig { time_window: window, horizon, min_rate: 0.5, max_rate, allow_stay: stay, min_dwell };
        let parts = gs.parts().len();
        let mut no_profiles = Planner::without_profiles(&gs);
        let mut reused = Planner::new(&gs);
        for (clip, info) in gs.clips().iter().enumerate() {
            for f in 0..info.frames {
                for target in 0..gs.behaviours().len() {
                    let cursors = vec![(clip, f); parts];
                    if !gs.parts().iter().all(|g| g.contains(clip, f)) {
                        continue;
                    }
                    let r = agree_with(&mut no_profiles, &gs, &cursors, target, &c);
                    prop_assert!(r.is_ok(), "no profiles: {}", r.unwrap_err());
                    let r = agree_with(&mut reused, &gs, &cursors, target, &c);
                    prop_assert!(r.is_ok(), "reused: {}", r.unwrap_err());
                }
            }
        }
    }
}

#[test]
fn unreachable_behaviour_is_answered_without_search_and_agrees() {
    // Part 1 has no transition into behaviour 1 at all; part 0 has one. Behaviour 2 has no
    // clip. Behaviour 1 from clip 0 frame 0 for part 0 alone: reachable, but only beyond a
    // short horizon (wait 9, jump at frame 9).
    let edges = vec![vec![(0, 9, 1, 3)], vec![(0, 2, 2, 5)]];
    let gs = graph_set(&[(0, 20), (1, 20), (0, 20)], 3, &edges);
    let c = SearchConfig::default();
    for (cursors, target) in [(vec![(0, 0), (0, 0)], 1), (vec![(0, 0), (2, 4)], 1), (vec![(0, 0), (0, 0)], 2)]
    {
        for planner in [Planner::new(&gs), Planner::without_profiles(&gs)] {
            let mut planner = planner;
            let mut out = TransitionPlan::default();
            let fast = planner.plan_into(&gs, &PlanRequest::whole_body(&cursors, target), &c, &mut out);
            assert!(matches!(fast, Err(SearchError::Unreachable { .. })), "{cursors:?} → {target}: {fast:?}");
            assert!(matches!(
                plan_reference(&gs, &PlanRequest::whole_body(&cursors, target), &c),
                Err(SearchError::Unreachable { .. })
            ));
        }
    }
    // One part: reachable at T = 10 with the default horizon, not within 9 frames.
    let one = graph_set(&[(0, 20), (1, 20)], 2, &[vec![(0, 9, 1, 3)]]);
    let p = plan(&one, &PlanRequest::whole_body(&[(0, 0)], 1), &c).unwrap();
    assert_eq!((p.time, p.response), (10, 9));
    for h in [9, 10] {
        let short = SearchConfig { horizon: h, ..c };
        let fast = plan(&one, &PlanRequest::whole_body(&[(0, 0)], 1), &short).map(|p| p.time);
        let slow = plan_reference(&one, &PlanRequest::whole_body(&[(0, 0)], 1), &short).map(|p| p.time);
        assert_eq!(fast.is_ok(), slow.is_ok(), "horizon {h}");
        assert_eq!(fast.is_ok(), h >= 10, "horizon {h}");
    }
}

/// With a dwell, a path that chains transitions plays the dwell's frames of each intermediate
/// clip; without one it may hop at once. Both searches agree, and `check` holds the rule.
#[test]
fn dwell_spaces_the_jumps_of_a_path() {
    // Clip 0 (behaviour 0) → clip 1 (behaviour 2) → clip 2 (behaviour 1): the only way into
    // behaviour 1 goes through clip 1, from frame 5 (a hop right after landing on frame 4) or
    // from frame 12.
    let gs = graph_set(
        &[(0, 30), (2, 30), (1, 30)],
        3,
        &[vec![(0, 3, 1, 4), (1, 4, 2, 6), (1, 12, 2, 9), (2, 20, 0, 1)]],
    );
    let hop = SearchConfig { min_dwell: 1, horizon: 60, ..SearchConfig::default() };
    let p = plan(&gs, &PlanRequest::whole_body(&[(0, 0)], 1), &hop).unwrap();
    p.check(&gs, &hop).unwrap();
    let path = &p.parts[0].path;
    assert_eq!((path.len(), path[1].from_frame), (2, 4), "{path:?}");
    for d in [2u32, 5, 9] {
        let c = SearchConfig { min_dwell: d, ..hop };
        let p = plan(&gs, &PlanRequest::whole_body(&[(0, 0)], 1), &c).unwrap();
        p.check(&gs, &c).unwrap();
        let path = &p.parts[0].path;
        assert_eq!(path[1].from_frame, 12, "dwell {d}: {path:?}");
        assert!(agree(&gs, &[(0, 0)], 1, &c).is_ok(), "{}", agree(&gs, &[(0, 0)], 1, &c).unwrap_err());
        // The hop plan breaks the rule.
        let hopping = plan(&gs, &PlanRequest::whole_body(&[(0, 0)], 1), &hop).unwrap();
        assert!(hopping.check(&gs, &c).is_err());
    }
    // A dwell longer than clip 1's run after frame 4 (to frame 29): no way in.
    let c = SearchConfig { min_dwell: 27, ..hop };
    assert!(plan(&gs, &PlanRequest::whole_body(&[(0, 0)], 1), &c).is_err());
    assert!(plan_reference(&gs, &PlanRequest::whole_body(&[(0, 0)], 1), &c).is_err());
}

#[test]
fn plan_clone_from_reuses_the_buffers() {
    let t = Transition {
        from_clip: 0,
        from_frame: 3,
        to_clip: 1,
        to_frame: 4,
        distance: 0.5,
        blend_frames: 10,
        source: crate::graph::CandidateSource::Part,
    };
    let part =
        |k: u32| PartPlan { part: k, path: vec![t; k as usize + 1], length: 7 + k, ..PartPlan::default() };
    let src = TransitionPlan {
        target_clip: 1,
        time: 12,
        parts: (0..3).map(part).collect(),
        ..TransitionPlan::default()
    };
    let mut dst = TransitionPlan {
        parts: (0..3).map(|_| PartPlan { path: Vec::with_capacity(32), ..PartPlan::default() }).collect(),
        ..TransitionPlan::default()
    };
    let buffers: Vec<*const Transition> = dst.parts.iter().map(|p| p.path.as_ptr()).collect();
    let parts = dst.parts.as_ptr();
    dst.clone_from(&src);
    assert_eq!(dst, src);
    assert_eq!(dst.parts.as_ptr(), parts);
    assert_eq!(dst.parts.iter().map(|p| p.path.as_ptr()).collect::<Vec<_>>(), buffers);
    assert_eq!(src.clone(), src);
}

#[test]
fn transition_times_follow_the_wait_and_the_rate() {
    let edge = |from: (u32, u32), to: (u32, u32)| Transition {
        from_clip: from.0,
        from_frame: from.1,
        to_clip: to.0,
        to_frame: to.1,
        distance: 0.1,
        blend_frames: 10,
        source: crate::graph::CandidateSource::Part,
    };
    // Wait 4, walk → jog at once, 6 successor frames, jog → run: 8 edges played over 16 frames.
    let p = PartPlan {
        wait: 4,
        path: vec![edge((0, 9), (2, 30)), edge((2, 36), (1, 12))],
        length: 8,
        scaled_length: 16,
        ..PartPlan::default()
    };
    let times: Vec<(f32, u32)> = p.transition_times().map(|(t, e)| (t, e.to_clip)).collect();
    assert_eq!(times, [(4.0, 2), (18.0, 1)]);
    assert_eq!(PartPlan::default().transition_times().count(), 0);
}

/// Compares the fast and the reference search on one request for the parts of `mask`.
fn agree_parts(
    planner: &mut Planner,
    gs: &GraphSet,
    cursors: &[(usize, u32)],
    mask: PartMask,
    target: usize,
    c: &SearchConfig,
) -> Result<(), String> {
    let mut out = TransitionPlan::default();
    let fast = planner.plan_into(gs, &PlanRequest::parts(cursors, mask, target), c, &mut out);
    let slow = super::reference::plan_reference(gs, &PlanRequest::parts(cursors, mask, target), c);
    match (fast, slow) {
        (Ok(f), Ok(s)) => {
            out.check(gs, c)
                .map_err(|e| format!("{cursors:?} {mask:?} → {target}: invalid plan: {e}\n{out:#?}"))?;
            if out.part_mask() != mask {
                return Err(format!("{mask:?}: the plan moves {:?}", out.part_mask()));
            }
            if (f.time, f.response, f.total_wait) != (s.time, s.response, s.total_wait)
                || (f.distance - s.distance).abs() > 1e-4
            {
                return Err(format!("{cursors:?} {mask:?} → {target}: fast {f:?} reference {s:?}"));
            }
            Ok(())
        }
        (Err(SearchError::Unreachable { .. }), Err(SearchError::Unreachable { .. })) => Ok(()),
        (f, s) => Err(format!("{cursors:?} {mask:?} → {target}: fast {f:?} reference {s:?}")),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// Requests for some parts: the fast search and the reference agree on every non-empty
    /// subset of the parts, from random per-part cursors, with one planner reused throughout.
    #[test]
    fn part_subsets_match_reference(
        gs in arb_set(),
        window in 0u32..8,
        horizon in 4u32..40,
        stay in any::<bool>(),
        min_dwell in prop_oneof![Just(1u32), Just(4)],
        seed in any::<u64>(),
    ) {
        let c = SearchConfig { time_window: window, horizon, allow_stay: stay, min_dwell, ..SearchConfig::default() };
        let parts = gs.parts().len();
        let mut planner = Planner::new(&gs);
        let mut x = seed;
        for _ in 0..30 {
            let cursors: Vec<(usize, u32)> = (0..parts).map(|_| {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                let clip = (x >> 33) as usize % gs.clips().len();
                (clip, (x >> 13) as u32 % gs.clips()[clip].frames)
            }).collect();
            let target = (x >> 50) as usize % gs.behaviours().len();
            for bits in 1..(1u64 << parts) {
                let r = agree_parts(&mut planner, &gs, &cursors, PartMask(bits), target, &c);
                prop_assert!(r.is_ok(), "{}", r.unwrap_err());
                // Joining parts that play a clip of the target from some frame.
                let clip = (x >> 7) as usize % gs.clips().len();
                let frames = gs.clips()[clip].frames;
                let join = Join { clip: clip as u32, frame: (x >> 21) as u32 % frames, last: frames - 1 - (x >> 40) as u32 % 3 };
                let r = agree_joining(&mut planner, &gs, &cursors, PartMask(bits), join, target, &c);
                prop_assert!(r.is_ok(), "{}", r.unwrap_err());
            }
        }
    }
}

/// [`agree_parts`] with a join: both searches agree, and the fast plan keeps the join.
#[allow(clippy::too_many_arguments)]
fn agree_joining(
    planner: &mut Planner,
    gs: &GraphSet,
    cursors: &[(usize, u32)],
    mask: PartMask,
    join: Join,
    target: usize,
    c: &SearchConfig,
) -> Result<(), String> {
    let mut out = TransitionPlan::default();
    let fast = planner.plan_into(gs, &PlanRequest::parts(cursors, mask, target).joining(join), c, &mut out);
    let slow = super::reference::plan_reference(
        gs,
        &PlanRequest { cursors, parts: mask, join: Some(join), target, landing: None },
        c,
    );
    match (fast, slow) {
        (Ok(f), Ok(s)) => {
            out.check(gs, c).map_err(|e| format!("{cursors:?} {mask:?} {join:?}: invalid plan: {e}"))?;
            if !join.holds(out.target_clip, out.sync_frame, out.time) {
                return Err(format!(
                    "{join:?}: the plan lands at {} frame {} after {}",
                    out.target_clip, out.sync_frame, out.time
                ));
            }
            if (f.time, f.response, f.total_wait) != (s.time, s.response, s.total_wait)
                || (f.distance - s.distance).abs() > 1e-4
            {
                return Err(format!("{cursors:?} {mask:?} {join:?} → {target}: fast {f:?} reference {s:?}"));
            }
            Ok(())
        }
        (Err(SearchError::Unreachable { .. }), Err(SearchError::Unreachable { .. })) => Ok(()),
        (f, s) => Err(format!("{cursors:?} {mask:?} {join:?} → {target}: fast {f:?} reference {s:?}")),
    }
}

#[test]
fn a_join_lands_in_step_with_the_parts_that_stay() {
    // Part 0 plays clip 0 (behaviour 0); part 1 plays clip 1 (behaviour 1) and has two ways
    // back into clip 0: at once into frame 4, or from frame 6 into frame 17. Part 0 is at
    // frame 10 now; joining it, part 1 must land at frame 10 + T.
    let edges = vec![vec![(0, 0, 1, 0)], vec![(1, 0, 0, 4), (1, 6, 0, 17)]];
    let gs = graph_set(&[(0, 40), (1, 40)], 2, &edges);
    let c = cfg(4, 60);
    let cursors = [(0, 10), (1, 0)];
    let free = plan(&gs, &PlanRequest::parts(&cursors, PartMask::one(1), 0), &c).unwrap();
    assert_eq!((free.time, free.sync_frame), (1, 4));
    let join = Join { clip: 0, frame: 10, last: 39 };
    let p = plan(&gs, &PlanRequest::parts(&cursors, PartMask::one(1), 0).joining(join), &c).unwrap();
    p.check(&gs, &c).unwrap();
    // Frame 17 at T = 7: wait 6, jump (1 frame). The first way lands at frame 4 after 1 or 2
    // frames and never catches up.
    assert_eq!((p.target_clip, p.time, p.sync_frame, p.response), (0, 7, 17, 6));
    assert!(join.holds(p.target_clip, p.sync_frame, p.time));
    // The others leave their run at frame 16: no way in step.
    let short = Join { last: 16, ..join };
    assert!(plan(&gs, &PlanRequest::parts(&cursors, PartMask::one(1), 0).joining(short), &c).is_err());
}

#[test]
fn a_request_for_some_parts_ignores_the_others() {
    // Part 1 cannot reach behaviour 1 at all; part 0 leaves at 3. Part 2 could leave at once,
    // but is not requested: it sets neither the response nor the time window.
    let edges = vec![vec![(0, 3, 1, 8)], vec![(0, 2, 2, 5)], vec![(0, 0, 1, 5)]];
    let gs = graph_set(&[(0, 40), (1, 40), (0, 40)], 3, &edges);
    let c = cfg(2, 60);
    let cursors = [(0, 0), (0, 0), (0, 0)];
    assert!(matches!(
        plan(&gs, &PlanRequest::whole_body(&cursors, 1), &c),
        Err(SearchError::Unreachable { .. })
    ));
    let p = plan(&gs, &PlanRequest::parts(&cursors, PartMask::one(0), 1), &c).unwrap();
    p.check(&gs, &c).unwrap();
    assert_eq!((p.parts.len(), p.parts[0].part, p.time, p.response, p.sync_frame), (1, 0, 4, 3, 8));
    assert!(p.part_plan(0).is_some() && p.part_plan(1).is_none() && p.part_plan(2).is_none());
    // Parts 0 and 2 together: their window binds (departures 3 frames apart).
    assert!(plan(&gs, &PlanRequest::parts(&cursors, PartMask::of([0, 2]), 1), &c).is_err());
    let p = plan(&gs, &PlanRequest::parts(&cursors, PartMask::of([0, 2]), 1), &cfg(3, 60)).unwrap();
    assert_eq!((p.part_mask(), p.response, p.time, p.sync_frame), (PartMask::of([0, 2]), 0, 4, 8));
    // Part 1 alone cannot reach it; no part, or a part past the set, is a clear error.
    assert!(matches!(
        plan(&gs, &PlanRequest::parts(&cursors, PartMask::one(1), 1), &c),
        Err(SearchError::Unreachable { .. })
    ));
    let e = plan(&gs, &PlanRequest::parts(&cursors, PartMask::EMPTY, 1), &c).unwrap_err();
    assert!(matches!(e, SearchError::BadParts { .. }) && e.to_string().contains("at least one"), "{e}");
    assert!(matches!(
        plan(&gs, &PlanRequest::parts(&cursors, PartMask::one(3), 1), &c),
        Err(SearchError::BadParts { .. })
    ));
    // A cursor outside its graph matters only for a requested part.
    let mut planner = Planner::new(&gs);
    let mut out = TransitionPlan::default();
    let off = [(0, 0), (0, 40), (0, 0)];
    assert!(planner.plan_into(&gs, &PlanRequest::parts(&off, PartMask::one(0), 1), &c, &mut out).is_ok());
    assert!(matches!(
        planner.plan_into(&gs, &PlanRequest::parts(&off, PartMask::of([0, 1]), 1), &c, &mut out),
        Err(SearchError::NotInGraph { .. })
    ));
}

#[test]
fn part_masks_count_and_iterate() {
    let m = PartMask::of([3, 0, 5]);
    assert_eq!(m.iter().collect::<Vec<_>>(), [0, 3, 5]);
    assert_eq!((m.len(), m.contains(3), m.contains(4)), (3, true, false));
    assert_eq!(PartMask::all(4), PartMask(0b1111));
    assert_eq!(PartMask::all(64), PartMask(u64::MAX));
    assert!(PartMask::all(4).covers(m.and(PartMask::all(4))) && !PartMask::all(4).covers(m));
    assert_eq!(m.without(PartMask::one(0)), PartMask::of([3, 5]));
    assert!(PartMask::one(64).is_empty());
}

#[test]
fn scratch_serving_two_graph_sets_in_turn_grows_once() {
    // Shapes differ in parts and nodes: 1 part of 40 nodes, 2 parts of 70.
    let a = graph_set(&[(0, 20), (1, 20)], 2, &[vec![(0, 5, 1, 8)]]);
    let b = graph_set(&[(0, 40), (1, 30)], 2, &[vec![(0, 5, 1, 8), (1, 9, 0, 3)], vec![(0, 7, 1, 9)]]);
    let c = cfg(6, 60);
    let (ta, tb) = (tables::Tables::new(&a, c.dwell()), tables::Tables::new(&b, c.dwell()));
    let mut scratch = Scratch::new();
    let mut out = TransitionPlan::default();
    let mut serve = |scratch: &mut Scratch, gs: &GraphSet, t: &tables::Tables| {
        let cursors = vec![(0, 0); gs.parts().len()];
        scratch
            .plan_into(t, gs, &PlanRequest::whole_body(&cursors, 1), &c, &mut out, PlanLayout::Moved)
            .unwrap();
        assert_eq!(out, plan(gs, &PlanRequest::whole_body(&cursors, 1), &c).unwrap());
    };
    serve(&mut scratch, &a, &ta);
    serve(&mut scratch, &b, &tb);
    let bytes = scratch.heap_bytes();
    for _ in 0..3 {
        serve(&mut scratch, &a, &ta);
        serve(&mut scratch, &b, &tb);
        assert!(scratch.fits(&ta) && scratch.fits(&tb));
        assert_eq!(scratch.heap_bytes(), bytes, "the scratch was made again");
    }
}

/// Fast (one planner reused) and reference search on one request restricted to `landing`:
/// the same cost, a sync frame in the set, and the planner's next request without a landing
/// set unaffected by this one.
fn agree_landing(
    planner: &mut Planner,
    gs: &GraphSet,
    request: &PlanRequest<'_>,
    c: &SearchConfig,
) -> Result<(), String> {
    let landing = request.landing.expect("a landing set");
    let mut out = TransitionPlan::default();
    let fast = planner.plan_into(gs, request, c, &mut out);
    let slow = plan_reference(gs, request, c);
    let what = format!("{:?} → {} landing on {} nodes", request.cursors, request.target, landing.len());
    match (&fast, &slow) {
        (Ok(f), Ok(s)) => {
            out.check(gs, c).map_err(|e| format!("{what}: invalid plan: {e}"))?;
            if !landing.contains(gs.parts()[0].node(f.target_clip as usize, f.sync_frame)) {
                return Err(format!("{what}: lands outside the set: {f:?}"));
            }
            if (f.time, f.response, f.total_wait) != (s.time, s.response, s.total_wait)
                || (f.distance - s.distance).abs() > 1e-4
            {
                return Err(format!("{what}: fast {f:?} reference {s:?}"));
            }
        }
        (Err(_), Err(_)) => {}
        (f, s) => return Err(format!("{what}: fast {f:?} reference {s:?}")),
    }
    let free = PlanRequest { landing: None, ..*request };
    let after = planner.plan_into(gs, &free, c, &mut out).map(|p| (p.time, p.response, p.total_wait));
    let fresh = plan_reference(gs, &free, c).map(|p| (p.time, p.response, p.total_wait));
    if after.as_ref().ok() != fresh.as_ref().ok() {
        return Err(format!("{what}: the next request without a landing set: {after:?} reference {fresh:?}"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// A landing set restricts the sync frame and nothing else: fast and reference agree on
    /// random sets, for whole-body and per-part requests.
    #[test]
    fn landing_sets_match_reference(
        gs in arb_set(),
        window in 0u32..8,
        horizon in 4u32..40,
        stay in any::<bool>(),
        density in 1u64..4,
        seed in any::<u64>(),
    ) {
        let c = SearchConfig { time_window: window, horizon, min_rate: 0.5, max_rate: 1.5, allow_stay: stay, min_dwell: 1 };
        let parts = gs.parts().len();
        let mut landing = LandingSet::for_graphs(&gs);
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            x >> 20
        };
        for n in 0..landing.node_count() {
            if next() % 4 < density {
                landing.insert(n);
            }
        }
        let mut planner = Planner::new(&gs);
        for (clip, info) in gs.clips().iter().enumerate() {
            for f in 0..info.frames {
                if !gs.parts().iter().all(|g| g.contains(clip, f)) {
                    continue;
                }
                for target in 0..gs.behaviours().len() {
                    let cursors = vec![(clip, f); parts];
                    let request = PlanRequest::whole_body(&cursors, target).landing_on(&landing);
                    let r = agree_landing(&mut planner, &gs, &request, &c);
                    prop_assert!(r.is_ok(), "{}", r.unwrap_err());
                    let first = PartMask::one(0);
                    let request = PlanRequest::parts(&cursors, first, target).landing_on(&landing);
                    let r = agree_landing(&mut planner, &gs, &request, &c);
                    prop_assert!(r.is_ok(), "{}", r.unwrap_err());
                }
            }
        }
    }
}

#[test]
fn a_landing_set_of_another_size_is_an_error() {
    let gs = graph_set(&[(0, 20), (1, 20)], 2, &[vec![(0, 5, 1, 8)]]);
    let wrong = LandingSet::new(7);
    let request = PlanRequest::whole_body(&[(0, 2)], 1).landing_on(&wrong);
    let e = plan(&gs, &request, &SearchConfig::default()).unwrap_err();
    assert!(matches!(e, SearchError::LandingSize { expected: 40, got: 7 }), "{e:?}");
    assert!(matches!(
        plan_reference(&gs, &request, &SearchConfig::default()),
        Err(SearchError::LandingSize { .. })
    ));
    // An empty set of the right size lands nowhere.
    let none = LandingSet::for_graphs(&gs);
    assert!(
        plan(&gs, &PlanRequest::whole_body(&[(0, 2)], 1).landing_on(&none), &SearchConfig::default())
            .is_err()
    );
    // The set holding the unrestricted plan's sync frame gives that plan.
    let free = plan(&gs, &PlanRequest::whole_body(&[(0, 2)], 1), &SearchConfig::default()).unwrap();
    let mut one = LandingSet::for_graphs(&gs);
    one.insert(gs.parts()[0].node(free.target_clip as usize, free.sync_frame));
    let landed =
        plan(&gs, &PlanRequest::whole_body(&[(0, 2)], 1).landing_on(&one), &SearchConfig::default()).unwrap();
    assert_eq!(landed.cost(), free.cost());
}
