//! Steering (`set_steer`) on both players: the goal turns the body, speed picks the gait, a
//! straight goal on straight data adds no warp, a request wins over the gait, and on CMU subject
//! 16 (turning trials) the graph character turns through the captured turns.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::graph::ThresholdRange;
use bpmg_core::matching::{Database, DatabaseConfig};
use bpmg_core::runtime::steer::wrap;
use bpmg_core::runtime::{
    Character, CharacterConfig, Crowd, HeadingTracks, MatchingCharacter, MatchingConfig, Steer,
};
use bpmg_core::{BuildConfig, GraphBuilder, MotionSet, Segmentation};

const DT: f32 = 1.0 / 60.0;

fn build(motion: &MotionSet) -> bpmg_core::GraphSet {
    let parts = Segmentation::paper(motion.skeleton()).unwrap();
    let range = ThresholdRange::for_data(motion, &parts, &BuildConfig::default());
    GraphBuilder::new(motion, &parts).lowest_connecting(range).build().unwrap()
}

fn default_data() -> Arc<MotionSet> {
    let dir = bpmg_testing::workspace_root().join("assets/locomotion");
    Arc::new(MotionSet::load_dir(&dir).unwrap().set.resampled(60.0))
}

/// Degrees between two headings.
fn off(a: f32, b: f32) -> f32 {
    wrap(a - b).abs().to_degrees()
}

#[test]
fn a_graph_character_turns_to_the_goal_and_holds_it() {
    let motion = default_data();
    let graphs = Arc::new(build(&motion));
    let mut c = Character::new(graphs, motion.clone(), CharacterConfig::default(), "walk").unwrap();
    let walk = c.gaits().speed_of(motion.behaviour_index("walk").unwrap()).unwrap();
    let start = c.facing();
    let goal = start + 90f32.to_radians();
    c.set_steer(Some(Steer::heading(goal, walk)));
    let mut worst_after = 0.0f32;
    let mut max_step = 0.0f32;
    let mut last = c.facing();
    for tick in 0..480 {
        c.tick(DT);
        let f = c.facing();
        max_step = max_step.max(off(f, last));
        last = f;
        if tick >= 240 {
            worst_after = worst_after.max(off(f, goal));
        }
    }
    assert_eq!(c.behaviour(), "walk", "a walking speed keeps the walk");
    assert!(worst_after < 10.0, "within 10° of the goal from 4 s on, worst {worst_after:.1}°");
    // The correction is rate-limited: the facing never jumps (60°/s is 1° a frame; the
    // clip's own sway adds a little).
    assert!(max_step < 3.0, "largest facing change in one frame {max_step:.2}°");
    // The default data has no turning clips: the correction did the turn.
    let stats = c.steer_stats().unwrap();
    assert!(stats.correction.to_degrees() > 80.0, "{stats:?}");
    // The root went the new way: over the last second it moved along the goal's heading.
    let a = c.pose().root_transform().translation;
    for _ in 0..60 {
        c.tick(DT);
    }
    let d = c.pose().root_transform().translation - a;
    let heading = d.x.atan2(d.z);
    assert!(
        off(heading, goal) < 15.0,
        "travelled at {:.1}°, goal {:.1}°",
        heading.to_degrees(),
        goal.to_degrees()
    );
}

#[test]
fn a_crowd_steers_each_member_its_own_way_with_the_crowds_scratch() {
    let motion = default_data();
    let graphs = Arc::new(build(&motion));
    let hero = Character::new(graphs, motion.clone(), CharacterConfig::default(), "walk").unwrap();
    let walk = hero.gaits().speed_of(motion.behaviour_index("walk").unwrap()).unwrap();
    let n = 20;
    let mut crowd = Crowd::new(vec![hero; n]);
    let start = crowd.characters[0].facing();
    // Half turn left, half right; one is told apart and then stopped steering.
    let goal = |k: usize| start + if k.is_multiple_of(2) { 90f32 } else { -90f32 }.to_radians();
    crowd.steer_each(|k, _| Some(Steer::heading(goal(k), walk)));
    crowd.set_steer(3, Some(Steer::heading(start + 180f32.to_radians(), walk)));
    for _ in 0..360 {
        crowd.tick(DT);
    }
    for (k, c) in crowd.characters.iter().enumerate() {
        let want = if k == 3 { start + 180f32.to_radians() } else { goal(k) };
        assert!(
            off(c.facing(), want) < 15.0,
            "character {k}: facing {:.0}° for {:.0}°",
            c.facing().to_degrees(),
            want.to_degrees()
        );
        assert!(c.steer().is_some());
    }
    crowd.set_steer(5, None);
    assert!(crowd.characters[5].steer().is_none());
    let (buffers, _) = crowd.scratch_usage();
    assert!(buffers >= 1, "the crowd planned the turns with its own scratch");
}

#[test]
fn a_straight_goal_on_straight_data_adds_no_warp() {
    let motion = default_data();
    let graphs = Arc::new(build(&motion));
    let mut c = Character::new(graphs, motion.clone(), CharacterConfig::default(), "walk").unwrap();
    let walk = c.gaits().speed_of(motion.behaviour_index("walk").unwrap()).unwrap();
    c.set_steer(Some(Steer::heading(c.facing(), walk)));
    for _ in 0..600 {
        c.tick(DT);
    }
    // The smoothed facing still sways by a degree or two inside the correction's dead band;
    // what passes it in 10 s of walking is a few degrees, not a turn.
    let stats = c.steer_stats().unwrap();
    assert!(stats.correction.to_degrees() < 3.0, "straight on straight data: {stats:?}");
}

#[test]
fn speed_picks_the_gait_and_a_request_wins_until_the_next_goal() {
    let motion = default_data();
    let graphs = Arc::new(build(&motion));
    let mut c = Character::new(graphs, motion.clone(), CharacterConfig::default(), "walk").unwrap();
    let gaits: Vec<(String, f32)> =
        c.gaits().all().iter().map(|&(b, s)| (motion.behaviours()[b].clone(), s)).collect();
    assert_eq!(
        gaits.len(),
        motion.behaviours().len(),
        "every behaviour of the default data loops: {gaits:?}"
    );
    let (fastest, top) = gaits.last().cloned().unwrap();
    assert_eq!(fastest, "run", "{gaits:?}");
    let facing = c.facing();
    c.set_steer(Some(Steer::heading(facing, top * 1.2)));
    for _ in 0..240 {
        c.tick(DT);
    }
    assert_eq!(c.behaviour(), "run", "a goal faster than every gait runs");
    // A request wins over the goal's gait...
    c.request("walk").unwrap();
    for _ in 0..240 {
        c.tick(DT);
    }
    assert_eq!(c.behaviour(), "walk", "the request holds while the goal stays");
    // ...until the next goal.
    c.set_steer(Some(Steer::heading(facing, top * 1.2)));
    for _ in 0..240 {
        c.tick(DT);
    }
    assert_eq!(c.behaviour(), "run");
    // No steering: the character keeps what it plays.
    c.set_steer(None);
    assert!(c.steer().is_none() && c.steer_stats().is_none());
    for _ in 0..120 {
        c.tick(DT);
    }
    assert_eq!(c.behaviour(), "run");
}

#[test]
fn a_matching_character_turns_to_the_goal() {
    let motion = default_data();
    let db = Arc::new(Database::build(&motion, &DatabaseConfig::default()).unwrap());
    let mut c = MatchingCharacter::new(db, motion.clone(), MatchingConfig::default(), "walk").unwrap();
    let walk = c.gaits().speed_of(motion.behaviour_index("walk").unwrap()).unwrap();
    let goal = c.facing() - 90f32.to_radians();
    c.set_steer(Some(Steer::heading(goal, walk)));
    let mut worst_after = 0.0f32;
    for tick in 0..480 {
        c.tick(DT);
        if tick >= 240 {
            worst_after = worst_after.max(off(c.facing(), goal));
        }
    }
    assert_eq!(c.behaviour(), "walk");
    assert!(worst_after < 10.0, "within 10° of the goal from 4 s on, worst {worst_after:.1}°");
    // The query's trajectory turns toward the goal: its far direction points left or right
    // as the goal does.
    c.set_steer(Some(Steer::heading(c.facing() + 90f32.to_radians(), walk)));
    let t = c.desired_trajectory();
    assert!(t.directions[2][0] > 0.3, "a goal to the left turns the query left: {t:?}");
    c.set_steer(Some(Steer::heading(c.facing() - 90f32.to_radians(), walk)));
    let t = c.desired_trajectory();
    assert!(t.directions[2][0] < -0.3, "a goal to the right turns the query right: {t:?}");
}

/// CMU subject 16: the clips' measured turns, and the graph character turning through them.
#[test]
fn cmu16_turns_are_measured_and_used() {
    let Some(dir) = bpmg_testing::cmu16_dir() else { return };
    let motion = Arc::new(MotionSet::load_dir(&dir).unwrap().set.resampled(60.0));
    let tracks = HeadingTracks::measure(&motion, 1.0);
    let turn_of = |name: &str| {
        let c = motion.clips().iter().position(|c| c.name == name).unwrap();
        let frames = motion.clips()[c].frames();
        // Unwrapped over the clip: the coming turns of its frames, a second apart.
        let mut total = 0.0;
        let mut f = 0;
        while f + 60 < frames {
            total += tracks.coming(c, f as f32);
            f += 60;
        }
        total + wrap(tracks.heading(c, (frames - 1) as f32) - tracks.heading(c, f as f32))
    };
    // The README's root-yaw figures: 16_17 +97°, 16_20 −77°, 16_15 +4°.
    for (name, want) in
        [("16_17", 97.0f32), ("16_20", -77.0), ("16_15", 4.0), ("16_27", 83.0), ("16_29", -94.0)]
    {
        let got = turn_of(name).to_degrees();
        assert!((got - want).abs() < 15.0, "{name} turns {got:.1}°, the README says {want}°");
    }
    let graphs = Arc::new(build(&motion));
    let mut c = Character::new(graphs, motion.clone(), CharacterConfig::default(), "walk").unwrap();
    let walk = c.gaits().speed_of(motion.behaviour_index("walk").unwrap()).unwrap();
    for turn in [90.0f32, -90.0] {
        let goal = c.facing() + turn.to_radians();
        c.set_steer(Some(Steer::heading(goal, walk)));
        let before = c.steer_stats().unwrap();
        let mut reached = None;
        for tick in 0..360 {
            c.tick(DT);
            if reached.is_none() && off(c.facing(), goal) < 20.0 {
                reached = Some(tick);
            }
        }
        let reached = reached.unwrap_or_else(|| panic!("a {turn}° turn not within 20° in 6 s"));
        assert!(reached < 150, "a {turn}° turn took {:.2} s", reached as f32 * DT);
        let after = c.steer_stats().unwrap();
        let warp = (after.correction - before.correction).to_degrees();
        assert!(warp < 0.5 * turn.abs() as f64, "the correction turned {warp:.1}° of a {turn}° turn");
        assert!(off(c.facing(), goal) < 15.0, "holds the heading: {:.1}° off", off(c.facing(), goal));
    }
}

#[test]
fn a_manifest_speed_overrides_the_measured_gait_speed_and_a_bad_one_names_the_line() {
    let dir = bpmg_testing::ScratchDir::new("steering-manifest-speed");
    let assets = bpmg_testing::workspace_root().join("assets/locomotion");
    for f in ["walk.bvh", "run.bvh", "long_step_walk.bvh", "slow_walk.bvh"] {
        std::fs::copy(assets.join(f), dir.join(f)).unwrap();
    }
    let measured = bpmg_core::runtime::Gaits::measure(&default_data());
    let walk = default_data().behaviour_index("walk").unwrap();
    let run = default_data().behaviour_index("run").unwrap();
    let (walk_speed, run_speed) = (measured.speed_of(walk).unwrap(), measured.speed_of(run).unwrap());
    assert!(run_speed > walk_speed);
    // The manifest makes the walk the fastest gait.
    let fast = 2.0 * run_speed;
    std::fs::write(
        dir.join("behaviours.toml"),
        format!("order = [\"walk\", \"run\", \"long_step_walk\", \"slow_walk\"]\n[behaviours]\nwalk = {{ speed = {fast} }}\n"),
    )
    .unwrap();
    let motion = MotionSet::load_dir(&dir).unwrap().set;
    let gaits = bpmg_core::runtime::Gaits::measure(&motion);
    assert_eq!(gaits.speed_of(walk), Some(fast));
    assert_eq!(gaits.speed_of(run), Some(run_speed), "the others stay measured");
    assert_eq!(gaits.all().last().map(|g| g.0), Some(walk), "the walk is now the fastest");
    // The default data says its unit; a manifest without one leaves it unknown, a bad one is
    // refused on its line.
    assert_eq!(default_data().metres_per_unit(), Some(bpmg_core::generate::METRES_PER_UNIT));
    assert_eq!(motion.metres_per_unit(), None);
    std::fs::write(dir.join("behaviours.toml"), "order = [\"walk\"]\nmetres_per_unit = -1\n").unwrap();
    let e = MotionSet::load_dir(&dir).expect_err("refused").to_string();
    assert!(e.contains("behaviours.toml:2") && e.contains("metres_per_unit"), "{e}");
    // A speed that is not a positive number is refused, naming the file and the line.
    for bad in ["0", "-3", "nan", "inf"] {
        std::fs::write(
            dir.join("behaviours.toml"),
            format!("order = [\"walk\"]\n[behaviours]\nwalk = {{ speed = {bad} }}\n"),
        )
        .unwrap();
        let e = MotionSet::load_dir(&dir).err().unwrap_or_else(|| panic!("speed {bad} accepted")).to_string();
        assert!(e.contains("behaviours.toml") && e.contains("speed") && e.contains('3'), "{bad}: {e}");
    }
}
