#![allow(clippy::unwrap_used)]

use super::*;
use crate::generate::{GenerateConfig, generate_locomotion};
use crate::matching::DatabaseConfig;

fn setup() -> (Arc<Database>, Arc<MotionSet>) {
    let motion = generate_locomotion(&GenerateConfig { cycles: 3, ..GenerateConfig::default() }).unwrap();
    let db = Database::build(&motion, &DatabaseConfig::default()).unwrap();
    (Arc::new(db), Arc::new(motion))
}

fn root(ch: &MatchingCharacter) -> Vec3 {
    Vec3::from(ch.pose().root_transform().translation)
}

#[test]
fn a_request_jumps_at_once_and_the_next_tick_reports_it() {
    let (db, motion) = setup();
    let mut ch =
        MatchingCharacter::new(Arc::clone(&db), Arc::clone(&motion), MatchingConfig::default(), "walk")
            .unwrap();
    for _ in 0..30 {
        ch.tick(1.0 / 60.0);
    }
    assert_eq!(ch.playing_behaviour(), db.behaviour_index("walk").unwrap());
    let before = root(&ch);
    let s = ch.request("run").unwrap();
    let run = db.behaviour_index("run").unwrap();
    assert!(s.jumped && db.clip_behaviour(s.clip) == run, "{s:?}");
    assert_eq!(ch.response(), Some(0.0));
    // Inertialized: the root does not move at the jump itself.
    assert!(
        (root(&ch) - before).length() < 1e-3 * motion.skeleton().rest_height(),
        "{:?} {:?}",
        root(&ch),
        before
    );
    assert!(ch.blend_remaining() > 0.99);
    let ev = ch.tick(1.0 / 60.0).to_vec();
    assert_eq!(
        ev,
        vec![
            Event::PartStarted { part: 0 },
            Event::PartFinished { part: 0 },
            Event::Arrived { behaviour: run as u16 }
        ]
    );
    assert!(ch.tick(1.0 / 60.0).is_empty());
    // It stays in the run, never leaves its clip's candidates, and the blend decays.
    for k in 0..600 {
        ch.tick(1.0 / 60.0);
        assert_eq!(ch.playing_behaviour(), run, "tick {k}");
        assert!(ch.frame() <= db.clip_candidates(ch.clip()) as f32 + 1e-3);
        assert!(ch.pose().model_transforms().iter().all(|m| m.is_finite()));
    }
    assert!(ch.jumps() > 2, "{} jumps", ch.jumps());
    // The desired speed has reached the run's median.
    let far = ch.desired_trajectory().positions[2];
    let dist = (far[0] * far[0] + far[1] * far[1]).sqrt();
    let expect = db.median_speed(run) * 60.0 / 60.0;
    assert!((dist - expect).abs() < 0.02 * expect, "{dist} vs {expect}");
}

#[test]
fn searches_run_every_interval_and_moves_stay_continuous() {
    let (db, motion) = setup();
    let mut ch =
        MatchingCharacter::new(Arc::clone(&db), Arc::clone(&motion), MatchingConfig::default(), "slow_walk")
            .unwrap();
    ch.request("long_step_walk").unwrap();
    let h = motion.skeleton().rest_height();
    let mut last = root(&ch);
    let mut fastest = 0.0f32;
    for _ in 0..900 {
        ch.tick(1.0 / 60.0);
        let p = root(&ch);
        fastest = fastest.max((p - last).length() / h);
        last = p;
    }
    // The root never steps more than a fast frame of the source (a run covers about 0.06
    // rest heights per frame at 60 fps; a step would be a whole stride).
    assert!(fastest < 0.08, "{fastest}");
}

#[test]
fn any_tick_rate_works_and_large_steps_are_taken_in_searches() {
    let (db, motion) = setup();
    let base = MatchingCharacter::new(db, motion, MatchingConfig::default(), "walk").unwrap();
    for dt in [1.0 / 240.0, 1.0 / 30.0, 0.5, 3.0, -1.0, f32::NAN, f32::INFINITY] {
        let mut ch = base.clone();
        ch.request("run").unwrap();
        for _ in 0..20 {
            ch.tick(dt);
            assert!(ch.pose().model_transforms().iter().all(|m| m.is_finite()), "dt {dt}");
            assert!(ch.frame() < ch.database().clip_frames(ch.clip()) as f32);
        }
    }
}

#[test]
fn bad_input_gives_errors() {
    let (db, motion) = setup();
    let cfg = MatchingConfig::default();
    let e = MatchingCharacter::new(Arc::clone(&db), Arc::clone(&motion), cfg, "swim").unwrap_err();
    assert!(matches!(e, MatchingCharacterError::UnknownBehaviour { .. }), "{e}");
    for bad in [
        MatchingConfig { search_interval_s: 0.0, ..cfg },
        MatchingConfig { velocity_halflife_s: f32::NAN, ..cfg },
        MatchingConfig { halflife_s: -1.0, ..cfg },
    ] {
        let e = MatchingCharacter::new(Arc::clone(&db), Arc::clone(&motion), bad, "walk").unwrap_err();
        assert!(matches!(e, MatchingCharacterError::BadConfig { .. }), "{e}");
    }
    let other = generate_locomotion(&GenerateConfig { cycles: 2, ..GenerateConfig::default() }).unwrap();
    let e = MatchingCharacter::new(Arc::clone(&db), Arc::new(other), cfg, "walk").unwrap_err();
    assert!(matches!(e, MatchingCharacterError::Mismatch { .. }), "{e}");
    let mut ch = MatchingCharacter::new(db, motion, cfg, "walk").unwrap();
    assert!(matches!(ch.request("fly"), Err(RequestError::UnknownBehaviour { .. })));
    assert!(matches!(ch.warp(0, 100_000), Err(MatchingCharacterError::NoFrame { .. })));
    assert!(matches!(ch.warp(99, 0), Err(MatchingCharacterError::NoFrame { .. })));
    ch.warp(1, 5).unwrap();
    assert_eq!((ch.clip(), ch.frame()), (1, 5.0));
}

#[test]
fn foot_locking_switches_off_with_the_locks_letting_go() {
    let (db, motion) = setup();
    let make = |foot_lock| {
        let config = MatchingConfig { foot_lock, ..MatchingConfig::default() };
        MatchingCharacter::new(Arc::clone(&db), Arc::clone(&motion), config, "walk").unwrap()
    };
    let (mut locked, mut animated) = (make(true), make(false));
    assert!(!animated.set_foot_lock(true), "made without foot locking, it has no contacts");
    let both = |a: &mut MatchingCharacter, b: &mut MatchingCharacter| {
        a.tick(1.0 / 60.0);
        b.tick(1.0 / 60.0);
    };
    let mut ticks = 0;
    while !locked.locks.weights().contains(&1.0)
        || locked.pose().model_transforms() == animated.pose().model_transforms()
    {
        both(&mut locked, &mut animated);
        ticks += 1;
        assert!(ticks < 600, "no lock engaged");
    }
    let held = locked.locks.weights();
    assert!(locked.set_foot_lock(false));
    assert_eq!(locked.locks.weights(), held, "the switch itself changes no weight");
    both(&mut locked, &mut animated);
    assert!(
        locked.locks.weights().iter().zip(&held).any(|(now, was)| now > &0.0 && now < was),
        "the locks let go gradually"
    );
    for _ in 0..=super::super::footlock::RELEASE_FRAMES as usize {
        both(&mut locked, &mut animated);
    }
    assert!(!locked.locks.working(locked.config.foot_lock));
    for _ in 0..60 {
        both(&mut locked, &mut animated);
        assert_eq!(locked.pose().model_transforms(), animated.pose().model_transforms());
    }
}
