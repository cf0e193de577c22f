#![allow(clippy::unwrap_used)]

use super::*;
use crate::graph::fixtures;

/// [`fixtures::graph_set`] with every transition at distance 0.01.
fn graph_set(
    clips: &[(u32, u32)],
    behaviours: usize,
    edges: &[Vec<(u32, u32, u32, u32)>],
    outside: &[Vec<(u32, u32)>],
) -> GraphSet {
    fixtures::graph_set(clips, behaviours, edges, outside, |_, _, _, _| 0.01)
}

fn approx(a: Option<f64>, b: f64) {
    let a = a.unwrap_or(f64::NAN);
    assert!((a - b).abs() < 1e-9, "{a} != {b} (difference {})", a - b);
}

/// One part, two 10-frame clips joined at frame 5 both ways: from frame f ≤ 5 the only plan
/// waits 5 − f and jumps (one edge), so T = 6 − f and the response is 5 − f; frames 6..9 reach
/// nothing.
fn one_part() -> GraphSet {
    graph_set(&[(0, 10), (1, 10)], 2, &[vec![(0, 5, 1, 3), (1, 5, 0, 3)]], &[])
}

/// Two parts over two 20-frame clips (c1's frame 19 outside part 1's component). From c0:
/// part 0 can leave at frame 2 (into c1 at 3), part 1 at 8 (into c1 at 9): from f ≤ 2 the plan
/// syncs at s = 9 with T = 9 − f, waits (2 − f, 8 − f). From c1: part 0 at 10 (into c0 at 11),
/// part 1 at 12 (into c0 at 13): from f ≤ 10, T = 13 − f, waits (10 − f, 12 − f).
fn two_parts() -> GraphSet {
    graph_set(
        &[(0, 20), (1, 20)],
        2,
        &[vec![(0, 2, 1, 3), (1, 10, 0, 11)], vec![(0, 8, 1, 9), (1, 12, 0, 13)]],
        &[vec![], vec![(1, 19)]],
    )
}

#[test]
fn one_part_tbf_response_and_unreachable() {
    let r = evaluate_requests(&one_part(), &SearchConfig::default()).unwrap();
    let s = r.summary();
    assert_eq!((s.requests, s.served, s.unreachable, s.outside_frames), (20, 12, 8, 0));
    // T = 6 − f over f = 0..=5 (mean 3.5), response 5 − f (mean 2.5), for both clips.
    approx(s.tbf, 3.5);
    approx(s.response, 2.5);
    assert_eq!(s.response_by_part.len(), 1);
    approx(s.response_by_part[0].1, 2.5);
    assert_eq!(s.connected, 2);
    assert_eq!(s.unreachable_unconnected_target, 0);
    let m = r.matrix();
    approx(m.lm[0][1], 3.5);
    approx(m.lm[1][0], 3.5);
    approx(m.response[0][1], 2.5);
    approx(m.lm[0][0], 0.0);
    assert_eq!(m.served, vec![vec![0, 6], vec![6, 0]]);
    assert_eq!(m.unreachable, vec![vec![0, 4], vec![4, 0]]);
}

#[test]
fn two_parts_per_part_response_matrix_and_outside_frames() {
    let r = evaluate_requests(&two_parts(), &SearchConfig::default()).unwrap();
    let s = r.summary();
    // c1 frame 19 is outside part 1's component: not a request frame.
    assert_eq!(s.outside_frames, 1);
    assert_eq!(r.behaviour_request_frames, vec![20, 19]);
    // Served: c0 f = 0..=2 (3) and c1 f = 0..=10 (11); unreachable: c0 3..=19, c1 11..=18.
    assert_eq!((s.requests, s.served, s.unreachable), (39, 14, 25));
    // T: (9 + 8 + 7) + (13 + … + 3) = 24 + 88 over 14.
    approx(s.tbf, 112.0 / 14.0);
    // Response: (2 + 1 + 0) + (10 + … + 0) = 3 + 55.
    approx(s.response, 58.0 / 14.0);
    assert_eq!(s.response_by_part[0].0, "p0");
    approx(s.response_by_part[0].1, 58.0 / 14.0);
    // Part 1 waits (8 + 7 + 6) + (12 + … + 2) = 21 + 77.
    approx(s.response_by_part[1].1, 98.0 / 14.0);
    let m = r.matrix();
    approx(m.lm[0][1], 8.0);
    approx(m.response[0][1], 1.0);
    approx(m.lm[1][0], 8.0);
    approx(m.response[1][0], 5.0);
    assert_eq!(m.unreachable, vec![vec![0, 17], vec![8, 0]]);
}

#[test]
fn the_search_configuration_reaches_the_metrics() {
    // With Wt = 4 the departures from c0 (6 frames apart) no longer fit the window; those from
    // c1 (2 frames apart) still do.
    let narrow = SearchConfig { time_window: 4, ..SearchConfig::default() };
    let s = evaluate_requests(&two_parts(), &narrow).unwrap().summary();
    assert_eq!(s.served, 11);
    approx(s.tbf, 88.0 / 11.0);
    let bad = SearchConfig { min_rate: -1.0, ..SearchConfig::default() };
    assert!(matches!(evaluate_requests(&two_parts(), &bad), Err(SearchError::BadConfig { .. })));
}

#[test]
fn unconnected_target_is_counted_not_averaged() {
    // A third behaviour whose clip has no transitions at all: every request toward it is
    // unreachable and counted as such; the means do not change.
    // Behaviour 2's clip is outside the component, as pruning would leave it.
    let outside: Vec<(u32, u32)> = (0..10).map(|f| (2, f)).collect();
    let g = graph_set(&[(0, 10), (1, 10), (2, 10)], 3, &[vec![(0, 5, 1, 3), (1, 5, 0, 3)]], &[outside]);
    let s = evaluate_requests(&g, &SearchConfig::default()).unwrap().summary();
    assert_eq!(s.connected, 2);
    assert_eq!(s.outside_frames, 10);
    assert_eq!((s.requests, s.served, s.unreachable, s.unreachable_unconnected_target), (40, 12, 28, 20));
    approx(s.tbf, 3.5);
}

#[test]
fn common_requests_compare_like_with_like() {
    let a = evaluate_requests(&two_parts(), &SearchConfig::default()).unwrap();
    // One part over the same clips, joined at frame 5 both ways (T = 6 − f, response 5 − f).
    let b = graph_set(&[(0, 20), (1, 20)], 2, &[vec![(0, 5, 1, 6), (1, 5, 0, 6)]], &[]);
    let b = evaluate_requests(&b, &SearchConfig::default()).unwrap();
    let (sa, sb) = common_summaries(&a, &b);
    // Both serve c0 f = 0..=2 and c1 f = 0..=5.
    assert_eq!((sa.served, sb.served, sa.unreachable, sb.unreachable), (9, 9, 0, 0));
    approx(sa.tbf, (24.0 + 63.0) / 9.0);
    approx(sb.tbf, (15.0 + 21.0) / 9.0);
    approx(sb.response, (12.0 + 15.0) / 9.0);
}

#[test]
fn fast_evaluation_matches_the_reference() {
    // A denser graph with chains of transitions, three behaviours and three parts.
    let clips = [(0, 30), (1, 25), (2, 28), (0, 22)];
    let mut edges = Vec::new();
    for k in 0..3u32 {
        let mut e = Vec::new();
        for a in 0..4u32 {
            for b in 0..4u32 {
                if a != b {
                    for i in (3 + k + a..20).step_by(7 + (a + b + k) as usize % 3) {
                        e.push((a, i, b, (i * 3 + k) % 18 + 1));
                    }
                }
            }
        }
        edges.push(e);
    }
    let g = graph_set(&clips, 3, &edges, &[vec![(1, 24)], vec![], vec![(2, 0), (2, 27)]]);
    for search in [
        SearchConfig::default(),
        SearchConfig { time_window: 5, ..SearchConfig::default() },
        SearchConfig { max_rate: 1.5, ..SearchConfig::default() },
    ] {
        let fast = evaluate_requests(&g, &search).unwrap();
        let slow = evaluate_requests_reference(&g, &search).unwrap();
        assert_eq!(fast, slow);
        assert!(fast.summary().served > 0);
    }
}

#[test]
fn method_keys_round_trip() {
    for m in Method::ALL {
        assert_eq!(Method::from_key(m.key()), Some(m));
    }
    assert_eq!(Method::from_key("paper"), None);
}

#[test]
fn lowest_fully_connected_picks_the_first_full_row() {
    let full = evaluate_requests(&one_part(), &SearchConfig::default()).unwrap();
    let mut partial = full.clone();
    partial.connected = vec![0];
    let row = |threshold, r: &Requests| ThresholdResult {
        threshold,
        methods: vec![MethodResult { method: Method::Smg, summary: r.summary(), requests: r.clone() }],
    };
    let sweep = vec![row(0.1, &partial), row(0.2, &full), row(0.3, &full)];
    assert_eq!(lowest_fully_connected(&sweep, Method::Smg).map(|(t, _)| t), Some(0.2));
    assert!(lowest_fully_connected(&sweep, Method::Bpmg).is_none());
}
