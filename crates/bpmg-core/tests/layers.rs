//! Layered behaviours (`Character::request_parts`): on the generated locomotion set and, when
//! present, on `../shared/mocap/bandai-layers` (a walk and standing arm actions).

#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use bpmg_core::generate::{GenerateConfig, generate_locomotion};
use bpmg_core::graph::{GraphBuilder, ThresholdRange};
use bpmg_core::metrics::{QualityConfig, SourceQuality, quality::measure_positions};
use bpmg_core::motion::BehaviourSpec;
use bpmg_core::runtime::{Character, CharacterConfig, Event, RequestError};
use bpmg_core::search::PartMask;
use bpmg_core::{GraphSet, MotionSet, Segmentation};
use glam::Vec3;

const DT: f32 = 1.0 / 60.0;

fn generated() -> (Arc<GraphSet>, Arc<MotionSet>) {
    let motion = generate_locomotion(&GenerateConfig::default()).unwrap();
    let seg = Segmentation::paper(motion.skeleton()).unwrap();
    let graphs =
        GraphBuilder::new(&motion, &seg).lowest_connecting(ThresholdRange::default()).build().unwrap();
    (Arc::new(graphs), Arc::new(motion))
}

/// The bandai-layers clips at 60 fps with the manifest the README describes (written beside
/// links to the clips in a scratch folder: the shared folder is read-only), and their BPMG
/// graphs at the lowest threshold that connects every behaviour.
fn bandai_layers() -> Option<(Arc<GraphSet>, Arc<MotionSet>)> {
    let dir = bpmg_testing::bandai_layers_dir()?;
    let scratch = bpmg_testing::ScratchDir::new("layers-manifest");
    for f in ["walk.bvh", "wave_both_hands.bvh", "wave_right_hand.bvh", "raise_both_hands.bvh"] {
        std::os::unix::fs::symlink(dir.join(f), scratch.join(f)).unwrap();
    }
    std::fs::write(
        scratch.join("behaviours.toml"),
        "order = [\"walk\", \"wave_both_hands\", \"wave_right_hand\", \"raise_both_hands\"]\n\
         [behaviours]\n\
         wave_both_hands = { parts = [\"right_arm\", \"left_arm\"], one_shot = false }\n\
         wave_right_hand = { parts = [\"arms\"] }\n\
         raise_both_hands = { parts = [\"arms\"], one_shot = true }\n",
    )
    .unwrap();
    let motion = MotionSet::load_dir(scratch.path()).unwrap().set.resampled(60.0);
    let seg = Segmentation::paper(motion.skeleton()).unwrap();
    let graphs =
        GraphBuilder::new(&motion, &seg).lowest_connecting(ThresholdRange::default()).build().unwrap();
    Some((Arc::new(graphs), Arc::new(motion)))
}

fn part(c: &Character, name: &str) -> usize {
    c.part_names().iter().position(|n| n == name).unwrap()
}

fn hips(c: &Character) -> Vec3 {
    Vec3::from(c.pose().root_transform().translation)
}

/// Ticks `a` (layered by `layer` at `at_s`) and `b` (not) side by side for `seconds`: the
/// lower body's clip and frame and the root's path stay the same. Returns `a`'s events with
/// their times.
fn same_lower_body(
    a: &mut Character,
    b: &mut Character,
    at_s: f32,
    seconds: f32,
    mut layer: impl FnMut(&mut Character, f32),
) -> Vec<(f32, Event)> {
    let lower = a.root_part();
    let mut events = Vec::new();
    for k in 0..(seconds / DT) as usize {
        let t = k as f32 * DT;
        if (t - at_s).abs() < DT / 2.0 {
            layer(a, t);
        }
        events.extend(a.tick(DT).iter().map(|e| (t, *e)));
        b.tick(DT);
        let (ca, cb) = (a.cursors()[lower], b.cursors()[lower]);
        assert_eq!(ca.clip, cb.clip, "t = {t}: the lower body plays another clip");
        assert!((ca.frame - cb.frame).abs() < 1e-4, "t = {t}: frame {} vs {}", ca.frame, cb.frame);
        let d = (hips(a) - hips(b)).length();
        assert!(d < 1e-4 * a.motion().skeleton().rest_height(), "t = {t}: the root is {d} off");
        assert_eq!(a.behaviour(), b.behaviour(), "t = {t}");
    }
    events
}

#[test]
fn a_layer_leaves_the_lower_body_as_it_was_and_the_arms_arrive_in_time() {
    let (g, m) = generated();
    let mut a = Character::new(Arc::clone(&g), Arc::clone(&m), CharacterConfig::default(), "walk").unwrap();
    let mut b = a.clone();
    let arms = a.parts_named(&["arms"]).unwrap();
    let (right, left, lower) = (part(&a, "right_arm"), part(&a, "left_arm"), a.root_part());
    assert_eq!(arms, PartMask::of([right, left]));
    let mut planned = None;
    let events = same_lower_body(&mut a, &mut b, 1.0, 10.0, |c, t| {
        let s = c.request_parts("run", arms).unwrap();
        assert_eq!(s.parts, arms);
        assert!(c.layered());
        planned = Some((t, s));
    });
    let (t0, s) = planned.unwrap();
    // The arms arrived in the run within the planned time (a tick's rounding aside)…
    let arrival = events
        .iter()
        .find(|(_, e)| matches!(e, Event::PartsArrived { parts, .. } if *parts == arms))
        .map(|(t, e)| (*t, *e))
        .unwrap();
    let run = g.behaviour_index("run").unwrap() as u16;
    assert_eq!(arrival.1, Event::PartsArrived { behaviour: run, parts: arms });
    let took = (arrival.0 - t0) * 60.0;
    assert!(took <= s.time as f32 + 1.0, "arrived after {took} frames, planned {}", s.time);
    // …the two arms started (and only they), no whole-body arrival was reported…
    assert!(events.iter().all(|(_, e)| !matches!(e, Event::Arrived { .. })));
    assert!(events.iter().any(|(_, e)| *e == Event::PartStarted { part: right as u16 }));
    assert!(
        events.iter().all(|(_, e)| !matches!(e, Event::PartStarted { part } if usize::from(*part) == lower))
    );
    // …and they play it now, while the body walks.
    assert_eq!(a.part_behaviour(right), Some("run"));
    assert_eq!(a.part_behaviour(left), Some("run"));
    assert_eq!((a.behaviour(), a.part_behaviour(lower)), ("walk", Some("walk")));
    assert_eq!(a.group_of_part(right), arms);
    assert_eq!(a.group_of_part(lower), PartMask::all(4).without(arms));
    // The arms loop in the run on their own: still there after 10 s.
    for _ in 0..600 {
        a.tick(DT);
    }
    assert_eq!(a.part_behaviour(right), Some("run"));
}

#[test]
fn a_later_request_replaces_the_layer_and_the_arms_walk_in_step_again() {
    let (g, m) = generated();
    let mut a = Character::new(Arc::clone(&g), Arc::clone(&m), CharacterConfig::default(), "walk").unwrap();
    let arms = a.parts_named(&["arms"]).unwrap();
    a.request_parts("run", arms).unwrap();
    for _ in 0..180 {
        a.tick(DT);
    }
    assert!(a.layered());
    // Back to the walk, for the arms: they return (in step with the legs where a path allows).
    let back = a.request_parts("walk", arms).unwrap();
    let mut arrived = false;
    for _ in 0..(back.time as usize + 600) {
        arrived |=
            a.tick(DT).iter().any(|e| matches!(e, Event::PartsArrived { parts, .. } if *parts == arms));
    }
    assert!(arrived);
    assert!((0..4).all(|p| a.part_behaviour(p) == Some("walk")));
    // Merged: the character is one group again, its arms kept in step with the lower body.
    assert!(!a.layered(), "{:?}", (0..4).map(|p| a.group_of_part(p)).collect::<Vec<_>>());
    let lower = a.cursors()[a.root_part()];
    for c in a.cursors() {
        assert_eq!(c.clip, lower.clip);
        assert!((c.frame - lower.frame).abs() < 1.0, "{} vs {}", c.frame, lower.frame);
    }
    // A whole-body request replaces a layer at once.
    a.request_parts("run", arms).unwrap();
    assert!(a.layered());
    a.request("slow_walk").unwrap();
    assert!(!a.layered());
}

#[test]
fn a_one_shot_layer_returns_to_the_base_behaviour() {
    let (g, m) = generated();
    let mut m = (*m).clone();
    m.set_behaviour_spec(
        "run",
        Some(BehaviourSpec { parts: Some(vec!["arms".into()]), one_shot: true, ..Default::default() }),
    );
    let mut a = Character::new(Arc::clone(&g), Arc::new(m), CharacterConfig::default(), "walk").unwrap();
    let arms = a.parts_named(&["arms"]).unwrap();
    a.request_parts("run", arms).unwrap();
    let run = g.behaviour_index("run").unwrap() as u16;
    let walk = g.behaviour_index("walk").unwrap() as u16;
    let mut arrivals = Vec::new();
    for _ in 0..60 * 30 {
        for e in a.tick(DT) {
            if let Event::PartsArrived { behaviour, parts } = *e {
                arrivals.push((behaviour, parts));
            }
        }
        if !a.layered() {
            break;
        }
    }
    assert_eq!(arrivals, [(run, arms), (walk, arms)]);
    assert!(!a.layered());
    // The whole body may not run: the manifest says the run drives the arms only.
    let e = a.request("run").unwrap_err();
    assert!(matches!(e, RequestError::PartsNotAllowed { .. }));
    let text = e.to_string();
    assert!(text.contains("right_arm") && text.contains("left_arm") && text.contains("whole body"), "{text}");
}

#[test]
fn requests_that_cannot_be_served_change_nothing() {
    let (g, m) = generated();
    // A horizon of two frames: no part reaches another behaviour that fast.
    let mut config = CharacterConfig::default();
    config.search.horizon = 2;
    let mut a = Character::new(g, m, config, "walk").unwrap();
    for _ in 0..30 {
        a.tick(DT);
    }
    let before = (a.cursors().to_vec(), a.pose().model_transforms().to_vec());
    let arms = a.parts_named(&["arms"]).unwrap();
    assert!(matches!(a.request_parts("run", arms), Err(RequestError::Unreachable { .. })));
    assert!(matches!(a.request_parts("run", PartMask::EMPTY), Err(RequestError::BadParts { .. })));
    assert!(matches!(a.request_parts("run", PartMask::one(9)), Err(RequestError::BadParts { .. })));
    assert!(matches!(a.request_parts("fly", arms), Err(RequestError::UnknownBehaviour { .. })));
    let e = a.parts_named(&["tail"]).unwrap_err().to_string();
    assert!(e.contains("`tail` is not a part") && e.contains("lower_body") && e.contains("arms"), "{e}");
    assert_eq!((a.cursors().to_vec(), a.pose().model_transforms().to_vec()), before);
    assert!(!a.layered());
    assert!((0..4).all(|p| a.part_behaviour(p) == Some("walk")));
}

#[test]
fn a_manifest_naming_a_part_the_character_lacks_is_an_error() {
    let (g, m) = generated();
    let mut m = (*m).clone();
    m.set_behaviour_spec(
        "run",
        Some(BehaviourSpec { parts: Some(vec!["wings".into()]), one_shot: false, ..Default::default() }),
    );
    let e = Character::new(g, Arc::new(m), CharacterConfig::default(), "walk").unwrap_err().to_string();
    assert!(e.contains("`run`") && e.contains("`wings` is not a part"), "{e}");
}

/// The check on the layering clips: `walk@0,wave_both_hands:arms@1.5,walk:arms@5` for
/// 8 s — the hips walk as without the layer (same path to 1e-4 rest heights), both hands rise
/// above the head during the wave, and nothing pops.
#[test]
fn on_the_layering_clips_the_legs_walk_while_the_arms_wave() {
    let Some((g, m)) = bandai_layers() else { return };
    let mut a = Character::new(Arc::clone(&g), Arc::clone(&m), CharacterConfig::default(), "walk").unwrap();
    let mut b = a.clone();
    let arms = a.parts_named(&["arms"]).unwrap();
    // A whole-body request for an arm-only behaviour is a clear error naming its parts.
    let e = a.request("wave_both_hands").unwrap_err().to_string();
    assert!(e.contains("right_arm, left_arm") || e.contains("left_arm, right_arm"), "{e}");
    let skel = m.skeleton();
    let joint = |n: &str| skel.joints().iter().position(|j| j.name == n).unwrap();
    let (head, hand_l, hand_r) = (joint("Head"), joint("Hand_L"), joint("Hand_R"));
    let joints = skel.len();
    let mut positions = Vec::new();
    let (mut left_up, mut right_up) = (0, 0);
    let (mut t_wave, mut t_walk) = (None, None);
    for k in 0..(8.0 / DT) as usize {
        let t = k as f32 * DT;
        if (t - 1.5).abs() < DT / 2.0 {
            a.request_parts("wave_both_hands", arms).unwrap();
        }
        if (t - 5.0).abs() < DT / 2.0 {
            a.request_parts("walk", arms).unwrap();
        }
        for e in a.tick(DT) {
            if let Event::PartsArrived { behaviour, .. } = *e {
                let name = &g.behaviours()[usize::from(behaviour)];
                if name == "wave_both_hands" {
                    t_wave = Some(t);
                } else if name == "walk" {
                    t_walk = Some(t);
                }
            }
        }
        b.tick(DT);
        let d = (hips(&a) - hips(&b)).length();
        assert!(d < 1e-4 * skel.rest_height(), "t = {t}: the hips are {d} off the walk's path");
        let y = |j: usize| a.pose().model_transforms()[j].translation.y;
        left_up += usize::from(y(hand_l) > y(head));
        right_up += usize::from(y(hand_r) > y(head));
        positions.extend(a.pose().model_transforms().iter().map(|x| Vec3::from(x.translation)));
    }
    let (t_wave, t_walk) = (t_wave.unwrap(), t_walk.unwrap());
    assert!(
        t_wave < 5.0 && t_walk > 5.0,
        "arrived in the wave at {t_wave} s, back in the walk at {t_walk} s"
    );
    assert!(
        left_up > 30 && right_up > 30,
        "frames with a hand above the head: left {left_up}, right {right_up}"
    );
    let source = SourceQuality::of(&m, &QualityConfig::default());
    let q = measure_positions(&positions, joints, 60.0, &source, &QualityConfig::default());
    assert_eq!(q.pops, 0, "{q:?}");
    assert!(!a.layered() || a.part_behaviour(part(&a, "right_arm")) == Some("walk"));
}
