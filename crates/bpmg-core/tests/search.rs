//! The search on the real CMU clips: the fast search agrees with the exhaustive reference on
//! every whole-body request, and every plan satisfies the model's invariants.

#![allow(clippy::unwrap_used)]

use bpmg_core::search::reference::plan_reference;
use bpmg_core::search::{PlanRequest, Planner, SearchConfig, TransitionPlan};
use bpmg_core::{GraphBuilder, GraphSet, MotionSet, Segmentation};

fn cmu_graphs(threshold: f32) -> Option<(GraphSet, GraphSet)> {
    let dir = bpmg_testing::cmu_dir()?;
    let set = MotionSet::load_dir(&dir).unwrap().set.resampled(60.0);
    let seg = Segmentation::paper(set.skeleton()).unwrap();
    Some(GraphBuilder::new(&set, &seg).threshold(threshold).build_with_smg().unwrap())
}

/// Every request frame of every clip toward every other behaviour, in both graph sets: the fast
/// search and the reference agree on T, response, summed waits and distance.
const STRIDE: usize = 16;

#[test]
fn fast_matches_reference_on_cmu() {
    let Some((bpmg, smg)) = cmu_graphs(0.1) else { return };
    // A short horizon keeps the exhaustive reference quick.
    let config = SearchConfig { horizon: 24, time_window: 6, ..SearchConfig::default() };
    let t0 = std::time::Instant::now();
    for gs in [&bpmg, &smg] {
        let mut planner = Planner::new(gs);
        let mut plan = TransitionPlan::default();
        let (mut served, mut total) = (0, 0);
        for (clip, info) in gs.clips().iter().enumerate() {
            // Every `STRIDE`-th request frame: the reference is exhaustive and slow.
            for f in (0..info.frames).step_by(STRIDE) {
                if !gs.parts().iter().all(|g| g.contains(clip, f)) {
                    continue;
                }
                let cursors = vec![(clip, f); gs.parts().len()];
                for target in (0..gs.behaviours().len()).filter(|&b| b != info.behaviour_index as usize) {
                    total += 1;
                    let fast =
                        planner.plan_into(gs, &PlanRequest::whole_body(&cursors, target), &config, &mut plan);
                    let slow = plan_reference(gs, &PlanRequest::whole_body(&cursors, target), &config);
                    match (fast, slow) {
                        (Ok(f), Ok(s)) => {
                            served += 1;
                            plan.check(gs, &config).unwrap();
                            assert_eq!(
                                (f.time, f.response, f.total_wait),
                                (s.time, s.response, s.total_wait),
                                "{cursors:?} → {target}"
                            );
                            assert!((f.distance - s.distance).abs() < 1e-4);
                            assert!(f.time >= f.response);
                        }
                        (Err(_), Err(_)) => {}
                        (f, s) => panic!("{cursors:?} → {target}: fast {f:?}, reference {s:?}"),
                    }
                }
            }
        }
        eprintln!("{} parts: {served} of {total} requests served ({:?})", gs.parts().len(), t0.elapsed());
        assert!(served > 0, "the data set must exercise the search");
    }
}
