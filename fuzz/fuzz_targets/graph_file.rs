//! The graph-file loader on arbitrary bytes, and the search on whatever it accepts.
//!
//! The first byte picks the mode. Even: the rest is a whole file, as a user would hand it over.
//! Odd: the rest is a payload, wrapped here in a valid header and checksum, so that mutations
//! reach the payload decoder and the shape checks instead of stopping at the checksum. A graph
//! set the loader accepts is then walked (every row of every part) and searched from a few
//! cursors: the loader promises that a file it accepts cannot make the accessors or the
//! planner panic.

#![no_main]

use bpmg_core::GraphSet;
use bpmg_core::search::{PlanRequest, Planner, SearchConfig, TransitionPlan};
use libfuzzer_sys::fuzz_target;

#[path = "../src/graph_wrap.rs"]
mod graph_wrap;

fn exercise(set: &GraphSet) {
    for g in set.parts() {
        for c in 0..g.clip_count() {
            for f in 0..g.clip_frames(c) {
                let n = g.node(c, f);
                assert_eq!(g.node_clip_frame(n), (c, f));
                let _ = g.contains(c, f) && g.has_successor(c, f);
                for t in g.transitions_from(c, f) {
                    assert_eq!((t.from_clip as usize, t.from_frame), (c, f));
                }
            }
        }
    }
    // A few searches: from the first frame of each clip that every part keeps, to each behaviour.
    let config = SearchConfig::default();
    let mut planner = Planner::new(set);
    let mut plan = TransitionPlan::default();
    let mut searches = 0;
    for (c, info) in set.clips().iter().enumerate() {
        let Some(f) = (0..info.frames).find(|&f| set.parts().iter().all(|g| g.contains(c, f))) else {
            continue;
        };
        let cursors = vec![(c, f); set.parts().len()];
        for b in 0..set.behaviours().len() {
            if planner.plan_into(set, &PlanRequest::whole_body(&cursors, b), &config, &mut plan).is_ok() {
                assert!(plan.response <= plan.time, "response {} after T {}", plan.response, plan.time);
            }
            searches += 1;
            if searches >= 16 {
                return;
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some(bytes) = graph_wrap::file_of_input(data) else {
        return;
    };
    if let Ok(set) = GraphSet::load(&bytes) {
        exercise(&set);
    }
});
