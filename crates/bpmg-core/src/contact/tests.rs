use super::*;
use crate::clip::Clip;
use crate::generate::{GenerateConfig, behaviour_params, cmu_like_skeleton, generate_gait, stance_phases};
use crate::skeleton::Joint;
use glam::Quat;

/// Contact detection with nothing clever: every position from its own forward kinematics,
/// quantiles by counting, the filter by counting every window.
fn detect_reference(motion: &MotionSet, feet: &Feet, config: &ContactConfig) -> Vec<Vec<Vec<bool>>> {
    let skeleton = motion.skeleton();
    let scale = skeleton.rest_height();
    let legs = feet.legs();
    let position = |clip: &Clip, frame: usize, joint: usize| {
        let mut tr = vec![Vec3::ZERO; skeleton.len()];
        let mut out = vec![Vec3::ZERO; skeleton.len()];
        clip.local_translations(skeleton, frame, &mut tr);
        skeleton.local_to_model_positions(clip.rotations(frame), &tr, &mut out);
        out[joint]
    };
    let mut result = Vec::new();
    for clip in motion.clips() {
        let n = clip.frames();
        let joints_of = |leg: &Leg| [Some(leg.ankle), leg.toe];
        let half = config.ground_half_window(clip.fps()) as isize;
        let mut grounds = vec![[f32::INFINITY; 2]; n];
        for (f, ground) in grounds.iter_mut().enumerate() {
            for (w, g) in ground.iter_mut().enumerate() {
                let mut heights = Vec::new();
                for i in f as isize - half..=f as isize + half {
                    if i < 0 || i >= n as isize {
                        continue;
                    }
                    for leg in legs {
                        if let Some(j) = joints_of(leg)[w] {
                            heights.push(position(clip, i as usize, j).y);
                        }
                    }
                }
                let k = quantile_index(heights.len(), config.ground_quantile);
                // The value with at most k values below it and more than k at or below it.
                for &h in &heights {
                    let below = heights.iter().filter(|&&x| x < h).count();
                    let at_or_below = heights.iter().filter(|&&x| x <= h).count();
                    if below <= k && k < at_or_below {
                        *g = h;
                    }
                }
            }
        }
        let mut raw = vec![vec![false; legs.len()]; n];
        for (f, row) in raw.iter_mut().enumerate() {
            for (l, leg) in legs.iter().enumerate() {
                for (w, joint) in joints_of(leg).into_iter().enumerate() {
                    let Some(j) = joint else { continue };
                    let (before, after) = (f.saturating_sub(1), (f + 1).min(n - 1));
                    let d = position(clip, after, j) - position(clip, before, j);
                    let time = (after - before) as f32 / clip.fps();
                    let speed = if time > 0.0 { (d.x * d.x + d.z * d.z).sqrt() / time } else { 0.0 };
                    let height = position(clip, f, j).y - grounds[f][w];
                    if height < config.height * scale && speed < config.speed * scale {
                        row[l] = true;
                    }
                }
            }
        }
        let half = config.filter_half_window(clip.fps()) as isize;
        let filtered = (0..n)
            .map(|f| {
                (0..legs.len())
                    .map(|l| {
                        let votes = (f as isize - half..=f as isize + half)
                            .filter(|&i| raw[i.clamp(0, n as isize - 1) as usize][l])
                            .count();
                        votes as isize > half
                    })
                    .collect()
            })
            .collect();
        result.push(filtered);
    }
    result
}

fn assert_matches_reference(motion: &MotionSet, feet: &Feet, config: &ContactConfig) {
    let fast = Contacts::detect(motion, feet, config);
    let slow = detect_reference(motion, feet, config);
    assert_eq!(fast.clips(), slow.len());
    for (c, clip) in slow.iter().enumerate() {
        assert_eq!(fast.frames(c), clip.len());
        for (f, row) in clip.iter().enumerate() {
            for (l, &want) in row.iter().enumerate() {
                assert_eq!(fast.is_planted(c, f, l), want, "clip {c} frame {f} foot {l}");
            }
        }
    }
}

fn generated(behaviour: &str, fps: f32) -> (MotionSet, Vec<[bool; 2]>) {
    let config = GenerateConfig { seed: 7, cycles: 4, fps, turns: false };
    let params = behaviour_params(behaviour).unwrap();
    let clip = generate_gait(behaviour, &params, &config).unwrap();
    let phases = stance_phases(behaviour, &params, &config).unwrap();
    (MotionSet::new(cmu_like_skeleton(), vec![clip]).unwrap(), phases)
}

fn cmu_like_feet() -> Feet {
    let s = cmu_like_skeleton();
    Feet::find(&s, &Segmentation::paper(&s).unwrap()).unwrap()
}

#[test]
fn finds_the_cmu_legs() {
    let s = cmu_like_skeleton();
    let feet = cmu_like_feet();
    let name = |j: usize| s.joint(j).name.as_str();
    assert_eq!(feet.len(), 2);
    for (leg, side, prefix) in
        [(&feet.legs()[0], Side::Left, "Left"), (&feet.legs()[1], Side::Right, "Right")]
    {
        assert_eq!(leg.side, Some(side));
        assert_eq!(name(leg.hip), format!("{prefix}UpLeg"));
        assert_eq!(name(leg.knee), format!("{prefix}Leg"));
        assert_eq!(name(leg.ankle), format!("{prefix}Foot"));
        assert_eq!(leg.toe.map(name), Some(format!("{prefix}ToeBase").as_str()));
        assert_eq!(leg.part, Some(0), "the lower body");
        assert_eq!(leg.subtree, vec![leg.hip, leg.knee, leg.ankle, leg.toe.unwrap()]);
        assert!(leg.thigh > 6.0 && leg.shin > 6.0);
    }
    let whole = Feet::find(&s, &Segmentation::whole_body(&s)).unwrap();
    assert!(whole.legs().iter().all(|l| l.part == Some(0)));
}

/// A skeleton given as (name, parent, offset) rows.
fn skeleton(rows: &[(&str, Option<usize>, [f32; 3])], root: usize) -> Skeleton {
    let joints = rows.iter().map(|(n, p, o)| Joint::new(*n, *p, Vec3::from_array(*o))).collect();
    Skeleton::new(joints, root).unwrap()
}

/// Bandai's layout: a static root above the moving hips, bones along local X (the
/// zero-rotation pose is not a standing pose), legs straight off the hips.
fn bandai_like() -> Skeleton {
    skeleton(
        &[
            ("joint_Root", None, [0.0, 0.0, 0.0]),
            ("Hips", Some(0), [-0.7, 93.3, -2.0]),
            ("Spine", Some(1), [15.7, 0.0, 0.0]),
            ("Chest", Some(2), [11.0, 0.0, 0.0]),
            ("Neck", Some(3), [26.0, 0.0, 0.0]),
            ("Head", Some(4), [9.0, 0.0, 0.0]),
            ("Shoulder_L", Some(3), [21.0, 3.0, 5.0]),
            ("UpperArm_L", Some(6), [12.0, 0.0, 0.0]),
            ("LowerArm_L", Some(7), [28.0, 0.0, 0.0]),
            ("Hand_L", Some(8), [23.0, 0.0, 0.0]),
            ("Shoulder_R", Some(3), [21.0, 3.0, -5.0]),
            ("UpperArm_R", Some(10), [12.0, 0.0, 0.0]),
            ("LowerArm_R", Some(11), [28.0, 0.0, 0.0]),
            ("Hand_R", Some(12), [23.0, 0.0, 0.0]),
            ("UpperLeg_L", Some(1), [-2.2, -6.5, 0.0]),
            ("LowerLeg_L", Some(14), [39.1, 0.0, 0.0]),
            ("Foot_L", Some(15), [41.0, 0.0, 0.0]),
            ("Toes_L", Some(16), [11.8, 0.0, 0.0]),
            ("UpperLeg_R", Some(1), [2.2, 6.5, 0.0]),
            ("LowerLeg_R", Some(18), [39.1, 0.0, 0.0]),
            ("Foot_R", Some(19), [41.0, 0.0, 0.0]),
            ("Toes_R", Some(20), [11.8, 0.0, 0.0]),
        ],
        1,
    )
}

fn describe(s: &Skeleton, feet: &Feet) -> Vec<String> {
    let n = |j: usize| s.joint(j).name.clone();
    feet.legs()
        .iter()
        .map(|l| format!("{} {} {} {}", n(l.hip), n(l.knee), n(l.ankle), l.toe.map_or("-".into(), n)))
        .collect()
}

#[test]
fn finds_legs_by_topology() {
    let s = bandai_like();
    let feet = Feet::find(&s, &Segmentation::whole_body(&s)).unwrap();
    assert_eq!(
        describe(&s, &feet),
        ["UpperLeg_L LowerLeg_L Foot_L Toes_L", "UpperLeg_R LowerLeg_R Foot_R Toes_R"]
    );
    assert_eq!(feet.legs()[0].side, Some(Side::Left));

    // Names that say nothing: the topology alone, no sides.
    let anon = skeleton(
        &[
            ("a", None, [0.0, 0.0, 0.0]),
            ("b", Some(0), [1.0, -1.0, 0.0]),
            ("c", Some(1), [0.0, -8.0, 0.0]),
            ("d", Some(2), [0.0, -8.0, 0.0]),
            ("e", Some(3), [0.0, -1.0, 2.0]),
            ("f", Some(0), [-1.0, -1.0, 0.0]),
            ("g", Some(5), [0.0, -8.0, 0.0]),
            ("h", Some(6), [0.0, -8.0, 0.0]),
            ("i", Some(0), [0.0, 4.0, 0.0]),
            ("j", Some(8), [0.0, 6.0, 0.0]),
            ("k", Some(9), [0.0, 3.0, 0.0]),
            ("l", Some(9), [5.0, 0.0, 0.0]),
            ("m", Some(11), [8.0, 0.0, 0.0]),
            ("n", Some(9), [-5.0, 0.0, 0.0]),
            ("o", Some(13), [-8.0, 0.0, 0.0]),
        ],
        0,
    );
    let feet = Feet::find(&anon, &Segmentation::whole_body(&anon)).unwrap();
    assert_eq!(describe(&anon, &feet), ["b c d e", "f g h -"]);
    assert!(feet.legs().iter().all(|l| l.side.is_none()));

    // Mixamo: a static-free root whose legs end in a toe-end joint; a static root above.
    let mixamo = skeleton(
        &[
            ("Armature", None, [0.0, 0.0, 0.0]),
            ("mixamorig:Hips", Some(0), [0.0, 100.0, 0.0]),
            ("mixamorig:Spine", Some(1), [0.0, 10.0, 0.0]),
            ("mixamorig:Neck", Some(2), [0.0, 40.0, 0.0]),
            ("mixamorig:LeftArm", Some(2), [20.0, 35.0, 0.0]),
            ("mixamorig:LeftForeArm", Some(4), [28.0, 0.0, 0.0]),
            ("mixamorig:RightArm", Some(2), [-20.0, 35.0, 0.0]),
            ("mixamorig:RightForeArm", Some(6), [-28.0, 0.0, 0.0]),
            ("mixamorig:LeftUpLeg", Some(1), [9.0, -6.0, 0.0]),
            ("mixamorig:LeftLeg", Some(8), [0.0, -42.0, 0.0]),
            ("mixamorig:LeftFoot", Some(9), [0.0, -40.0, 0.0]),
            ("mixamorig:LeftToeBase", Some(10), [0.0, -7.0, 12.0]),
            ("mixamorig:LeftToe_End", Some(11), [0.0, 0.0, 8.0]),
            ("mixamorig:RightUpLeg", Some(1), [-9.0, -6.0, 0.0]),
            ("mixamorig:RightLeg", Some(13), [0.0, -42.0, 0.0]),
            ("mixamorig:RightFoot", Some(14), [0.0, -40.0, 0.0]),
            ("mixamorig:RightToeBase", Some(15), [0.0, -7.0, 12.0]),
            ("mixamorig:RightToe_End", Some(16), [0.0, 0.0, 8.0]),
        ],
        1,
    );
    let feet = Feet::find(&mixamo, &Segmentation::paper(&mixamo).unwrap()).unwrap();
    let d = describe(&mixamo, &feet);
    assert_eq!(d[0], "mixamorig:LeftUpLeg mixamorig:LeftLeg mixamorig:LeftFoot mixamorig:LeftToeBase");
    assert_eq!(feet.legs()[1].side, Some(Side::Right));

    // No legs: an arm-like chain and a spine.
    let none = skeleton(
        &[("root", None, [0.0, 0.0, 0.0]), ("a", Some(0), [0.0, 1.0, 0.0]), ("b", Some(1), [0.0, 1.0, 0.0])],
        0,
    );
    let err = Feet::find(&none, &Segmentation::whole_body(&none)).unwrap_err();
    assert!(err.to_string().contains("no feet"), "{err}");
    let mut top = Joint::new("root", None, Vec3::ZERO);
    top.end_sites.push(Vec3::Y);
    let single = Skeleton::new(vec![top], 0).unwrap();
    assert!(Feet::find(&single, &Segmentation::whole_body(&single)).is_err());
}

#[test]
fn finds_the_bandai_and_cmu_file_legs() {
    let Some(dir) = bpmg_testing::mocap_dir() else { return };
    for (set, file, want) in [
        ("bandai", "walk.bvh", "UpperLeg_L LowerLeg_L Foot_L Toes_L"),
        ("cmu", "walk.bvh", "LeftUpLeg LeftLeg LeftFoot LeftToeBase"),
    ] {
        let path = dir.join(set).join(file);
        if !path.is_file() {
            eprintln!("notice: {} absent; skipping", path.display());
            continue;
        }
        let (s, _) = crate::io::bvh::read_file(&path).unwrap();
        let feet = Feet::find(&s, &Segmentation::whole_body(&s)).unwrap();
        assert_eq!(feet.len(), 2, "{set}");
        assert_eq!(describe(&s, &feet)[0], want, "{set}");
        assert_eq!(feet.legs()[1].side, Some(Side::Right));
    }
}

/// Agreement of detected contacts with the generator's stance phases, leaving out `skip`
/// frames either side of every phase change.
fn agreement(contacts: &Contacts, phases: &[[bool; 2]], skip: usize) -> (usize, usize) {
    let n = phases.len();
    let (mut agree, mut total) = (0, 0);
    for foot in [0, 1] {
        for f in 0..n {
            let lo = f.saturating_sub(skip);
            let hi = (f + skip).min(n - 1);
            if (lo..=hi).any(|i| phases[i][foot] != phases[f][foot]) {
                continue;
            }
            total += 1;
            agree += usize::from(contacts.is_planted(0, f, foot) == phases[f][foot]);
        }
    }
    (agree, total)
}

#[test]
fn matches_the_generated_stance_phases() {
    let feet = cmu_like_feet();
    for fps in [60.0, 30.0, 120.0] {
        for behaviour in crate::generate::BEHAVIOURS {
            let (motion, phases) = generated(behaviour, fps);
            let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
            let skip = (fps / 30.0).ceil() as usize; // two frames at 60 fps
            let (agree, total) = agreement(&contacts, &phases, skip);
            let share = agree as f32 / total as f32;
            let (all_agree, all) = agreement(&contacts, &phases, 0);
            let planned = phases.iter().filter(|p| p[0]).count() as f32 / phases.len() as f32;
            eprintln!(
                "{behaviour} at {fps} fps: {:.1} % of {total} frames agree ({:.1} % of all {all}; left planted {:.0} % detected, {:.0} % planned)",
                100.0 * share,
                100.0 * all_agree as f32 / all as f32,
                100.0 * contacts.planted_fraction(0, 0),
                100.0 * planned
            );
            assert!(share >= 0.95, "{behaviour} at {fps} fps: {share}");
        }
    }
}

#[test]
fn the_toe_becomes_the_pivot_as_the_heel_lifts() {
    let feet = cmu_like_feet();
    for behaviour in ["walk", "run", "slow_walk"] {
        let (motion, phases) = generated(behaviour, 60.0);
        let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
        let frames = contacts.frames(0);
        assert!((0..frames).all(|f| (0.0..=1.0).contains(&contacts.toe_pivot(0, f, 0))));
        assert_eq!(contacts.toe_pivot(0, frames, 0), 0.0, "out of range");
        assert_eq!(contacts.toe_pivot(0, 0, 5), 0.0, "out of range");
        // Over each stance of the left foot, the first third rolls about the heel (or is
        // flat) and the last third about the toe.
        let (mut early, mut late) = ((0.0f32, 0), (0.0f32, 0));
        let mut f = 0;
        while f < frames {
            if !phases[f][0] {
                f += 1;
                continue;
            }
            let start = f;
            while f < frames && phases[f][0] {
                f += 1;
            }
            let (len, third) = (f - start, (f - start) / 3);
            if start == 0 || f == frames || len < 6 {
                continue; // a stance cut by the clip's ends
            }
            for k in start..start + third {
                early = (early.0 + contacts.toe_pivot(0, k, 0), early.1 + 1);
            }
            for k in f - third..f {
                late = (late.0 + contacts.toe_pivot(0, k, 0), late.1 + 1);
            }
        }
        let (early, late) = (early.0 / early.1.max(1) as f32, late.0 / late.1.max(1) as f32);
        eprintln!("{behaviour}: toe pivot {early:.2} early in stance, {late:.2} late");
        assert!(late > 0.6 && late > early + 0.2, "{behaviour}: early {early}, late {late}");
    }
}

#[test]
fn fast_detection_matches_the_reference() {
    let feet = cmu_like_feet();
    for behaviour in ["walk", "run"] {
        let (motion, _) = generated(behaviour, 60.0);
        assert_matches_reference(&motion, &feet, &ContactConfig::default());
        let other = ContactConfig {
            height: 0.05,
            speed: 0.4,
            ground_quantile: 0.2,
            ground_window_s: 0.3,
            filter_s: 0.25,
        };
        assert_matches_reference(&motion, &feet, &other);
        let none = ContactConfig { filter_s: 0.0, ..ContactConfig::default() };
        assert_matches_reference(&motion, &feet, &none);
    }
    // Short clips: one, two and three frames.
    let (motion, _) = generated("walk", 60.0);
    let clip = &motion.clips()[0];
    let short: Vec<Clip> = (1..=3).map(|n| clip.slice(10..10 + n)).collect();
    let motion = MotionSet::new(motion.skeleton().clone(), short).unwrap();
    assert_matches_reference(&motion, &feet, &ContactConfig::default());
    let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
    assert_eq!(contacts.frames(0), 1);
    assert!(contacts.is_planted(0, 0, 0) || !contacts.is_planted(0, 0, 0));
}

#[test]
fn queries_are_safe_and_interpolate() {
    let (motion, _) = generated("walk", 60.0);
    let contacts = Contacts::detect(&motion, &cmu_like_feet(), &ContactConfig::default());
    assert!(
        !contacts.is_planted(5, 0, 0) && !contacts.is_planted(0, 1 << 20, 0) && !contacts.is_planted(0, 0, 9)
    );
    assert_eq!(contacts.planted_weight(3, 1.0, 0), 0.0);
    // Find a lift-off of the left foot and check the weight in between.
    let f = (0..contacts.frames(0) - 1)
        .find(|&f| contacts.is_planted(0, f, 0) && !contacts.is_planted(0, f + 1, 0))
        .unwrap();
    assert_eq!(contacts.planted_weight(0, f as f32, 0), 1.0);
    assert!((contacts.planted_weight(0, f as f32 + 0.25, 0) - 0.75).abs() < 1e-6);
    assert_eq!(contacts.planted_weight(0, f32::NAN, 0), contacts.planted_weight(0, 0.0, 0));
    assert_eq!(
        contacts.planted_weight(0, 1e9, 0),
        contacts.planted_weight(0, (contacts.frames(0) - 1) as f32, 0)
    );
}

#[test]
fn median_filter_removes_flicker() {
    // Foot 0 flickers off for one frame, foot 1 on for two.
    let raw: Vec<u8> = (0..20).map(|f| u8::from(f != 7) | (u8::from(f == 12 || f == 13) << 1)).collect();
    let out = median_filter(&raw, 2, 3);
    assert!(out.iter().all(|b| b & 1 == 1));
    assert!(out.iter().all(|b| b & 2 == 0));
    assert_eq!(median_filter(&raw, 2, 0), raw);
    assert_eq!(median_filter(&[1], 1, 3), vec![1]);
    assert!(median_filter(&[], 1, 3).is_empty());
}

#[test]
fn a_foot_held_up_is_not_planted() {
    // Left foot lifted by 5 % of the rest height all clip long: its quantile alone would call
    // it planted; the shared ground does not.
    let s = cmu_like_skeleton();
    let feet = cmu_like_feet();
    let frames = 30;
    let mut rotations = vec![Quat::IDENTITY; frames * s.len()];
    for f in 0..frames {
        rotations[f * s.len() + 3] = Quat::from_rotation_x(-0.9);
    }
    let clip = Clip::new(
        "stand",
        "stand",
        60.0,
        s.len(),
        vec![Vec3::new(0.0, 16.0, 0.0); frames],
        rotations,
        vec![],
    )
    .unwrap();
    let motion = MotionSet::new(s, vec![clip]).unwrap();
    let contacts = Contacts::detect(&motion, &feet, &ContactConfig::default());
    assert_eq!(contacts.planted_fraction(0, 0), 0.0, "lifted left foot");
    assert_eq!(contacts.planted_fraction(0, 1), 1.0, "standing right foot");
}

#[test]
fn cmu_feet_alternate() {
    let Some(dir) = bpmg_testing::cmu_dir() else { return };
    check_alternation(&dir, 0.15);
}

#[test]
fn bandai_feet_alternate() {
    let Some(dir) = bpmg_testing::mocap_dir().map(|d| d.join("bandai")) else { return };
    if !dir.is_dir() {
        eprintln!("notice: {} absent; skipping", dir.display());
        return;
    }
    check_alternation(&dir, 0.1);
}

/// Each foot of each walk or run clip in `dir` is planted a plausible share of the time (a
/// run at least `run_low`), and the feet touch down in turn.
fn check_alternation(dir: &std::path::Path, run_low: f32) {
    let motion = MotionSet::load_dir(dir).unwrap().set.resampled(60.0);
    let s = motion.skeleton();
    let feet = Feet::find(s, &Segmentation::whole_body(s)).unwrap();
    let config = ContactConfig::default();
    let contacts = Contacts::detect(&motion, &feet, &config);
    assert_matches_reference(&motion, &feet, &config);
    for (c, clip) in motion.clips().iter().enumerate() {
        let fractions = [0, 1].map(|f| contacts.planted_fraction(c, f));
        // Touchdowns in order: a foot planting after being up.
        let mut downs = Vec::new();
        for f in 1..contacts.frames(c) {
            for foot in 0..2 {
                if contacts.is_planted(c, f, foot) && !contacts.is_planted(c, f - 1, foot) {
                    downs.push(foot);
                }
            }
        }
        let repeats = downs.windows(2).filter(|w| w[0] == w[1]).count();
        eprintln!(
            "{}: planted left {:.0} %, right {:.0} %, touchdowns {downs:?}",
            clip.name,
            100.0 * fractions[0],
            100.0 * fractions[1]
        );
        let (lo, hi) = if clip.behaviour == "run" { (run_low, 0.6) } else { (0.25, 0.8) };
        for f in fractions {
            assert!((lo..=hi).contains(&f), "{}: planted {f}", clip.name);
        }
        assert!(downs.len() >= 2, "{}: {downs:?}", clip.name);
        assert_eq!(repeats, 0, "{}: touchdowns do not alternate: {downs:?}", clip.name);
    }
}

/// Threshold survey behind the defaults: `cargo test -p bpmg-core --lib contact::tests::survey
/// -- --ignored --nocapture`.
#[test]
#[ignore = "prints a survey of thresholds; run by hand"]
fn survey() {
    let feet = cmu_like_feet();
    let cmu = bpmg_testing::cmu_dir().map(|d| MotionSet::load_dir(&d).unwrap().set.resampled(60.0));
    let bandai = bpmg_testing::mocap_dir()
        .map(|d| d.join("bandai"))
        .filter(|d| d.is_dir())
        .map(|d| MotionSet::load_dir(&d).unwrap().set.resampled(60.0));
    if let Some(b) = &bandai {
        eprintln!("bandai rest height {}", b.skeleton().rest_height());
    }
    for height in [0.02, 0.03, 0.04, 0.05, 0.06] {
        for speed in [0.15, 0.2, 0.25, 0.3, 0.4] {
            let config = ContactConfig { height, speed, ..ContactConfig::default() };
            let mut line = format!("height {height:.2} speed {speed:.2}:");
            for behaviour in crate::generate::BEHAVIOURS {
                let (motion, phases) = generated(behaviour, 60.0);
                let contacts = Contacts::detect(&motion, &feet, &config);
                let (a, t) = agreement(&contacts, &phases, 2);
                line += &format!(" {behaviour} {:.1}", 100.0 * a as f32 / t as f32);
            }
            for cmu in cmu.iter().chain(&bandai) {
                let s = cmu.skeleton();
                let f = Feet::find(s, &Segmentation::paper(s).unwrap()).unwrap();
                let contacts = Contacts::detect(cmu, &f, &config);
                for (c, clip) in cmu.clips().iter().enumerate() {
                    line += &format!(
                        " | {} {:.0}/{:.0}",
                        clip.name,
                        100.0 * contacts.planted_fraction(c, 0),
                        100.0 * contacts.planted_fraction(c, 1)
                    );
                }
            }
            eprintln!("{line}");
        }
    }
}
