//! Motion matching on the CMU clips: the pruned search equals the brute force on every query
//! the character can make, and every request is answered within one search interval.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::MotionSet;
use bpmg_core::matching::{DIMS, Database, DatabaseConfig, Exclude, Trajectory, reference};
use bpmg_core::metrics::{MatchingEvalConfig, QualityConfig, evaluate_matching};
use bpmg_core::runtime::{MatchingCharacter, MatchingConfig};

fn cmu() -> Option<MotionSet> {
    let dir = bpmg_testing::cmu_dir()?;
    Some(MotionSet::load_dir(&dir).unwrap().set.resampled(60.0))
}

#[test]
fn pruned_search_equals_brute_force_on_the_cmu_clips() {
    let Some(motion) = cmu() else { return };
    let db = Database::build(&motion, &DatabaseConfig::default()).unwrap();
    assert_eq!(db.rows(), motion.total_frames());
    let mut checked = 0;
    let mut pruned_differs = 0;
    for clip in 0..db.clip_count() {
        for frame in (0..db.clip_frames(clip)).step_by(3) {
            for b in 0..db.behaviours().len() {
                // The desired trajectory of each behaviour's median speed, straight ahead, and
                // the frame's own.
                let speed = db.median_speed(b);
                let f = db.forward();
                let mut t = Trajectory::default();
                for (k, &h) in db.config().trajectory_frames.iter().enumerate() {
                    let d = speed * h as f32 / 60.0;
                    t.positions[k] = [f[0] * d, f[1] * d];
                    t.directions[k] = [0.0, 1.0];
                }
                let mut q = [0.0f32; DIMS];
                db.query_into(clip, frame, &t, &mut q);
                let own: [f32; DIMS] = db.row(clip, frame).try_into().unwrap();
                for query in [q, own] {
                    let exclude = Exclude { clip, frame, radius: 20 };
                    let stay = db.cost(&query, clip, frame);
                    for (ex, best) in
                        [(None, f32::INFINITY), (Some(exclude), f32::INFINITY), (Some(exclude), stay)]
                    {
                        let fast = db.search(&query, b, ex, best);
                        let slow = reference::search(&db, &query, b, ex, best);
                        assert_eq!(fast, slow, "clip {clip} frame {frame} behaviour {b} {ex:?}");
                        pruned_differs += usize::from(fast.is_none());
                        checked += 1;
                    }
                }
            }
        }
    }
    assert!(checked > 2000, "{checked}");
    // Some searches with a cost to beat find nothing better (the character stays).
    assert!(pruned_differs > 0);
}

#[test]
fn every_request_is_answered_within_one_search_interval() {
    let Some(motion) = cmu() else { return };
    let db = Arc::new(Database::build(&motion, &DatabaseConfig::default()).unwrap());
    let motion = Arc::new(motion);
    let config = MatchingConfig::default();
    let eval = evaluate_matching(
        Arc::clone(&db),
        Arc::clone(&motion),
        config,
        &MatchingEvalConfig::default(),
        &QualityConfig::default(),
    )
    .unwrap();
    let s = eval.requests.summary();
    let interval = (config.search_interval_s * db.fps()).round() as u32;
    assert_eq!(interval, 6);
    // Every request made is served, and answered within the interval.
    assert!(s.served > 1000 && s.unreachable == 0, "{s:?}");
    assert!(eval.max_response.unwrap() <= interval, "{:?}", eval.max_response);
    for r in &eval.requests.requests {
        let served = r.served.as_ref().unwrap();
        assert!(served.response <= interval, "{r:?}");
        assert!(served.time >= served.response);
    }
    println!(
        "mm on CMU: TBF {:?} response {:?} (max {:?}), {} requests, jumps per request {:?}, quality {:?}",
        s.tbf, s.response, eval.max_response, s.requests, eval.mean_jumps, eval.quality
    );
    assert!(eval.quality.acc_p99.is_finite() && eval.quality.samples > 0);
}

#[test]
fn the_character_plays_the_cmu_clips_through_requests() {
    let Some(motion) = cmu() else { return };
    let db = Arc::new(Database::build(&motion, &DatabaseConfig::default()).unwrap());
    let mut ch =
        MatchingCharacter::new(Arc::clone(&db), Arc::new(motion), MatchingConfig::default(), "walk").unwrap();
    for (k, b) in ["run", "slow_walk", "long_step_walk", "walk", "run"].iter().enumerate() {
        ch.request(b).unwrap();
        for _ in 0..(60 + 17 * k) {
            ch.tick(1.0 / 60.0);
            assert!(ch.pose().model_transforms().iter().all(|m| m.is_finite()));
        }
        assert_eq!(ch.behaviour(), *b);
        assert_eq!(db.behaviours()[ch.playing_behaviour()], *b);
    }
}
