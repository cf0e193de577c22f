//! Coverage (`GraphSet::covered_behaviours`): a behaviour counts as connected when its graphs
//! keep its motion, not a sliver of it. On a walk take that starts from a standstill, beside
//! standing arm actions (built from `../shared/mocap/bandai-layers`), and on the shared sets.

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::graph::{Connectivity, GraphBuilder, ThresholdRange};
use bpmg_core::motion::BehaviourSpec;
use bpmg_core::runtime::{Character, CharacterConfig};
use bpmg_core::{BuildConfig, Clip, GraphSet, MotionSet, Segmentation};
use glam::Vec3;

const DT: f32 = 1.0 / 60.0;

/// Frames of the standing stretch put before the walk take (2 s at 60 fps).
const STANDING: usize = 120;

/// The bandai-layers clips at 60 fps, the walk replaced by a take that starts from a
/// standstill: the lower body of the first [`STANDING`] frames of the right-hand wave (the
/// actor standing) with the walk's first upper-body pose, then the walk, its root carried on
/// from where the standing stretch ends. Returns the set and the walk take's own speed.
fn standing_start_set() -> Option<(MotionSet, f32)> {
    let dir = bpmg_testing::bandai_layers_dir()?;
    let scratch = bpmg_testing::ScratchDir::new("coverage-standing-start");
    for f in ["walk.bvh", "wave_both_hands.bvh", "wave_right_hand.bvh", "raise_both_hands.bvh"] {
        std::os::unix::fs::symlink(dir.join(f), scratch.join(f)).unwrap();
    }
    let loaded = MotionSet::load_dir(scratch.path()).unwrap().set.resampled(60.0);
    let skeleton = loaded.skeleton().clone();
    let clip = |name: &str| loaded.clips().iter().find(|c| c.name == name).unwrap().clone();
    let (walk, wave) = (clip("walk"), clip("wave_right_hand"));
    let seg = Segmentation::paper(&skeleton).unwrap();
    let lower = &seg.parts()[seg.part_index("lower_body").unwrap()].joints;
    let n = skeleton.len();
    let root = skeleton.root();
    // The standing stretch ends where the walk starts (on the ground plane).
    let shift = walk.root_translation(0) - wave.root_translation(STANDING - 1);
    let shift = Vec3::new(shift.x, 0.0, shift.z);
    let mut rotations = Vec::with_capacity((STANDING + walk.frames()) * n);
    let mut translations = Vec::with_capacity(STANDING + walk.frames());
    for f in 0..STANDING {
        for j in 0..n {
            let from = if lower.contains(&j) { &wave } else { &walk };
            rotations.push(from.rotations(if lower.contains(&j) { f } else { 0 })[j]);
        }
        translations.push(wave.root_translation(f) + shift);
    }
    for f in 0..walk.frames() {
        rotations.extend_from_slice(walk.rotations(f));
        translations.push(walk.root_translation(f));
    }
    let tracks = walk
        .translation_tracks()
        .iter()
        .map(|t| {
            let standing: Vec<Vec3> = match wave.translation_tracks().iter().find(|w| w.joint == t.joint) {
                Some(w) if lower.contains(&t.joint) && t.joint != root => w.values[..STANDING].to_vec(),
                _ => vec![t.values[0]; STANDING],
            };
            bpmg_core::clip::TranslationTrack {
                joint: t.joint,
                values: standing.into_iter().chain(t.values.iter().copied()).collect(),
            }
        })
        .collect();
    let start = Clip::new("walk_from_standing", "walk", 60.0, n, translations, rotations, tracks).unwrap();
    let mut clips = vec![start];
    clips.extend(loaded.clips().iter().filter(|c| c.behaviour != "walk").cloned());
    let mut set = MotionSet::new(skeleton, clips).unwrap();
    set.set_behaviour_order(
        &["walk", "wave_both_hands", "wave_right_hand", "raise_both_hands"].map(String::from),
    );
    let ground = |f: usize| {
        let t = walk.root_translation(f);
        Vec3::new(t.x, 0.0, t.z)
    };
    let path: f32 = (1..walk.frames()).map(|f| (ground(f) - ground(f - 1)).length()).sum();
    Some((set, path / ((walk.frames() - 1) as f32 * DT)))
}

/// The set with the arm actions limited to the arms, as the manifest would say.
fn arms_only(mut set: MotionSet) -> MotionSet {
    for b in ["wave_both_hands", "wave_right_hand", "raise_both_hands"] {
        let spec = BehaviourSpec {
            parts: Some(vec!["arms".into()]),
            one_shot: b == "raise_both_hands",
            ..Default::default()
        };
        set.set_behaviour_spec(b, Some(spec));
    }
    set
}

fn build(set: &MotionSet, connectivity: Connectivity) -> GraphSet {
    let seg = Segmentation::paper(set.skeleton()).unwrap();
    let range = ThresholdRange::for_data(set, &seg, &BuildConfig::default());
    GraphBuilder::new(set, &seg).connectivity(connectivity).lowest_connecting(range).build().unwrap()
}

/// The mean ground speed of the hips (path length over time) over `seconds` of walking, after
/// the standing stretch the character starts in.
fn synth_speed(graphs: GraphSet, set: MotionSet, seconds: f32) -> f32 {
    let mut c = Character::new(Arc::new(graphs), Arc::new(set), CharacterConfig::default(), "walk").unwrap();
    let hips = |c: &Character| {
        let t = Vec3::from(c.pose().root_transform().translation);
        Vec3::new(t.x, 0.0, t.z)
    };
    for _ in 0..STANDING {
        c.tick(DT);
    }
    let mut path = 0.0;
    let mut last = hips(&c);
    let ticks = (seconds / DT) as usize;
    for _ in 0..ticks {
        c.tick(DT);
        let now = hips(&c);
        path += (now - last).length();
        last = now;
    }
    path / (ticks as f32 * DT)
}

#[test]
fn a_standing_start_walk_is_covered_at_the_default_threshold_and_walks_at_its_speed() {
    let Some((set, take_speed)) = standing_start_set() else { return };
    let walk = set.behaviour_index("walk").unwrap();
    let covered = build(&set, Connectivity::Covered);
    let paper = build(&set, Connectivity::AnyFrame);
    let (t_cov, t_any) = (covered.config().threshold, paper.config().threshold);
    let shares = |g: &GraphSet| (0..g.parts().len()).map(|p| g.part_coverage(p, walk)).collect::<Vec<_>>();
    eprintln!(
        "covering at {t_cov}: walk {:?}; the paper's at {t_any}: walk {:?}",
        shares(&covered),
        shares(&paper)
    );
    // The default keeps at least half of the walk in every part, and covers every behaviour.
    assert!(shares(&covered).iter().all(|&s| s >= 0.5), "{:?}", shares(&covered));
    assert_eq!(covered.covered_behaviours().len(), set.behaviours().len());
    assert!(covered.coverage_gaps().is_empty());
    // The paper's connectivity is met no later, and where it is met earlier, it is met by
    // a graph that leaves some behaviour under the floor, which the gaps name.
    assert!(t_any <= t_cov);
    if t_any < t_cov {
        let gaps = paper.coverage_gaps();
        assert!(!gaps.is_empty(), "the threshold below the covering one covers everything");
        assert!(
            gaps.iter().all(|g| g.share < 0.5 && set.behaviour_index(&g.behaviour).is_some()),
            "{gaps:?}"
        );
    }
    // The character walks at the take's speed, not on the spot.
    let speed = synth_speed(covered, set.clone(), 8.0);
    eprintln!("take {take_speed:.3} units/s, synthesised {speed:.3}");
    assert!((speed - take_speed).abs() <= 0.15 * take_speed, "hips at {speed}, the take at {take_speed}");

    // Arm actions limited to the arms do not hold the lower body back.
    let limited = build(&arms_only(set.clone()), Connectivity::Covered);
    let t_limited = limited.config().threshold;
    eprintln!("arms only: covering at {t_limited}: walk {:?}", shares(&limited));
    assert!(t_limited <= t_cov, "{t_limited} > {t_cov}");
    assert!(shares(&limited).iter().all(|&s| s >= 0.5), "{:?}", shares(&limited));
    let lower = limited.segmentation().part_index("lower_body").unwrap();
    for b in ["wave_both_hands", "wave_right_hand", "raise_both_hands"] {
        let b = limited.behaviour_index(b).unwrap();
        assert!(!limited.plays_in(b).contains(lower));
        assert!(limited.coverage(b).is_some_and(|(share, p)| share >= 0.5 && p != lower));
    }
    let speed = synth_speed(limited, arms_only(set), 8.0);
    assert!(
        (speed - take_speed).abs() <= 0.15 * take_speed,
        "arms only: hips at {speed}, the take at {take_speed}"
    );
}

/// The shared sets, each as its folder holds it, with `bandai-layers` also under the manifest
/// of its README (the arm actions limited to the arms).
fn shared_sets() -> Vec<(String, MotionSet)> {
    let mut sets = Vec::new();
    for dir in [bpmg_testing::cmu_dir(), bpmg_testing::bandai_dir(), bpmg_testing::bandai_layers_dir()]
        .into_iter()
        .flatten()
    {
        let set = MotionSet::load_dir(&dir).unwrap().set.resampled(60.0);
        sets.push((dir.display().to_string(), set));
    }
    if let Some((name, set)) = sets.iter().find(|(n, _)| n.ends_with("bandai-layers")).cloned() {
        let mut set = arms_only(set);
        set.set_behaviour_spec("walk", None);
        sets.push((format!("{name} (arm actions on the arms)"), set));
    }
    sets
}

#[test]
fn the_default_threshold_covers_every_behaviour_of_the_shared_sets() {
    for (name, set) in shared_sets() {
        let seg = Segmentation::paper(set.skeleton()).unwrap();
        let range = ThresholdRange::for_data(&set, &seg, &BuildConfig::default());
        let builder = GraphBuilder::new(&set, &seg).lowest_connecting(range);
        let (bpmg, smg) = builder.build_with_smg().unwrap();
        let t = bpmg.config().threshold;
        assert_eq!(smg.config().threshold, t, "{name}");
        for g in [&bpmg, &smg] {
            for b in 0..g.behaviours().len() {
                for p in g.plays_in(b).iter() {
                    let share = g.part_coverage(p, b);
                    assert!(
                        share >= 0.5,
                        "{name} at {t}: {} keeps {share} of {}",
                        g.part(p).part,
                        g.behaviours()[b]
                    );
                }
            }
            assert!(g.coverage_gaps().is_empty(), "{name}: {:?}", g.coverage_gaps());
        }
        // The lowest such threshold: one step lower, one of the two leaves a behaviour under
        // the floor (and says which).
        let below = t - range.step;
        if below >= range.min {
            let (b, s) = GraphBuilder::new(&set, &seg).threshold(below).build_with_smg().unwrap();
            assert!(
                !(b.meets(Connectivity::Covered) && s.meets(Connectivity::Covered)),
                "{name}: {below} covers already"
            );
            assert!(!(b.coverage_gaps().is_empty() && s.coverage_gaps().is_empty()), "{name}");
        }
        // The paper's connectivity comes no later.
        let paper = builder.connectivity(Connectivity::AnyFrame).build_with_smg().unwrap();
        assert!(paper.0.config().threshold <= t, "{name}");
        eprintln!("{name}: covered at {t}, connected at {}", paper.0.config().threshold);
    }
}
