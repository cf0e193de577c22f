//! FBX on Mixamo's own files: `Walking.fbx` (binary FBX, in place) read against Blender's
//! import of it, as a data folder with its unit; `YBot.fbx` (skinned) as a character to
//! retarget onto, on the rig `Walking.fbx` plays on.

#![allow(clippy::unwrap_used)]

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use bpmg_core::metrics::retarget::measure_retarget;
use bpmg_core::retarget::{RetargetConfig, RetargetMap, RoleTable};
use bpmg_core::{Clip, MotionSet, Skeleton};
use glam::Vec3;

/// Blender 3.4.1's world joint positions of every frame of `Walking.fbx`, made by
/// `scripts/blender-fbx-positions.py` (the command is in its docstring).
const BLENDER: &str = include_str!("data/walking-fbx-blender.json");

fn world_positions(skeleton: &Skeleton, clip: &Clip, frame: usize) -> Vec<Vec3> {
    let mut t = vec![Vec3::ZERO; skeleton.len()];
    let mut p = vec![Vec3::ZERO; skeleton.len()];
    clip.local_translations(skeleton, frame, &mut t);
    skeleton.local_to_model_positions(clip.rotations(frame), &t, &mut p);
    p
}

#[test]
fn walking_matches_blenders_import_on_every_frame() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let (skeleton, clips) = bpmg_core::io::fbx::read_file(&dir.join("Walking.fbx")).unwrap();
    assert_eq!(clips.len(), 1);
    let clip = &clips[0];
    assert_eq!(clip.name, "Walking#mixamo.com");
    assert_eq!(clip.behaviour, "Walking");
    let blender: serde_json::Value = serde_json::from_str(BLENDER).unwrap();
    let frames = blender["frames"].as_array().unwrap().len();
    assert_eq!(clip.frames(), frames, "Blender's frame range and the take's frames at 30 fps");
    assert!((clip.fps() as f64 - blender["fps"].as_f64().unwrap()).abs() < 1e-6);
    let joints: BTreeMap<String, Vec<Vec3>> = blender["joints"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(name, positions)| {
            let p = positions
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    let c = |i: usize| p[i].as_f64().unwrap() as f32;
                    Vec3::new(c(0), c(1), c(2))
                })
                .collect();
            (name.clone(), p)
        })
        .collect();
    assert_eq!(joints.len(), skeleton.len(), "Blender makes a bone of every FBX bone");
    // Metres (Blender shows the file's centimetres as metres, so the units agree only if the
    // unit change is right) and 1e-3 of the body height, as the issue asks.
    let height = skeleton.rest_height();
    assert!((1.6..1.9).contains(&height), "a person's height in metres: {height}");
    let mut worst = (0.0f32, String::new());
    for f in 0..clip.frames() {
        // Blender numbers the take's frames from 1.
        let ours = world_positions(&skeleton, clip, f);
        for (j, joint) in skeleton.joints().iter().enumerate() {
            let theirs =
                joints.get(&joint.name).unwrap_or_else(|| panic!("Blender has no bone `{}`", joint.name));
            let d = (theirs[f] - ours[j]).length();
            if d > worst.0 {
                worst =
                    (d, format!("{} on frame {f}: ours {}, Blender's {}", joint.name, ours[j], theirs[f]));
            }
        }
    }
    eprintln!(
        "largest difference from Blender: {} m ({} of the height), {}",
        worst.0,
        worst.0 / height,
        worst.1
    );
    assert!(worst.0 <= 1e-3 * height, "{}", worst.1);
}

#[test]
fn a_folder_of_fbx_knows_its_unit() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let loaded = MotionSet::load_dir(&dir).unwrap();
    let set = loaded.set;
    assert_eq!(set.metres_per_unit(), Some(1.0), "FBX is read in metres");
    assert_eq!(set.behaviours(), ["Walking"]);
    assert_eq!(set.clips()[0].frames(), 32);
    // The same rig as Xbot's: the body-part split finds its four parts.
    let parts = bpmg_core::Segmentation::paper(set.skeleton()).unwrap();
    assert_eq!(parts.parts().len(), 4);
}

#[test]
fn ybot_is_a_character_in_t_pose_on_walkings_rig() {
    let Some(ybot) = bpmg_testing::ybot() else { return };
    let y = bpmg_core::io::read_character(&ybot).unwrap();
    assert_eq!(y.meshes.len(), 2, "Alpha_Surface and Alpha_Joints");
    assert!(y.meshes.iter().all(|m| {
        m.positions.len() == m.joints.len()
            && m.positions.len() == m.normals.len()
            && m.indices.len() % 3 == 0
            && !m.indices.is_empty()
            && m.indices.iter().all(|&i| (i as usize) < m.positions.len())
            && m.weights.iter().all(|w| (w.iter().sum::<f32>() - 1.0).abs() < 1e-4)
            && m.joints.iter().flatten().all(|&j| (j as usize) < y.skeleton.skin_joints().len())
    }));
    // The centimetre scale folds into the base; the bones' rest pose is the skin's bind pose.
    let (scale, ..) = y.skeleton.base().to_scale_rotation_translation();
    assert!((scale - Vec3::splat(0.01)).abs().max_element() < 1e-4, "{scale}");
    assert!(y.skeleton.bind_mismatch() < 1e-3, "{}", y.skeleton.bind_mismatch());
    // The mesh stands on the floor, about as tall as Xbot's, hips about 1 m up (the README).
    let (lo, hi) = y
        .meshes
        .iter()
        .flat_map(|m| &m.positions)
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
    assert!(lo.abs() < 0.03 && (1.6..2.0).contains(&hi), "mesh from {lo} to {hi}");
    let hips = y.skeleton.find("mixamorig:Hips").unwrap();
    let hips_y = y.skeleton.bind_world()[hips].translation.y;
    assert!((0.95..1.05).contains(&hips_y), "{hips_y}");
    // A T-pose facing +Z: the hands level with the shoulders, the left one at +X.
    let at = |name: &str| Vec3::from(y.skeleton.bind_world()[y.skeleton.find(name).unwrap()].translation);
    let (left, right, arm) = (at("mixamorig:LeftHand"), at("mixamorig:RightHand"), at("mixamorig:LeftArm"));
    assert!(left.x > 0.6 && right.x < -0.6 && (left.y - arm.y).abs() < 0.05, "{left} {right} {arm}");
    assert!(at("mixamorig:LeftToeBase").z > at("mixamorig:LeftFoot").z, "toes point forward (+Z)");
    // Walking.fbx is animated on this rig: every bone has the same length in both files.
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let (walking, _) = bpmg_core::io::fbx::read_file(&dir.join("Walking.fbx")).unwrap();
    let proxy = y.skeleton.proxy();
    for (j, joint) in walking.joints().iter().enumerate().skip(1) {
        let k = proxy.find(&joint.name).unwrap();
        let (a, b) = (joint.offset.length(), proxy.joint(k).offset.length());
        assert!((a - b).abs() < 1e-3, "{}: {a} m in Walking.fbx, {b} m in YBot.fbx", walking.joint(j).name);
    }
}

fn ybot_map(motion: &MotionSet, ybot: &Path) -> Arc<RetargetMap> {
    let character = bpmg_core::io::read_character(ybot).unwrap();
    Arc::new(
        RetargetMap::new(motion, character.skeleton, &RoleTable::default(), &RoleTable::default()).unwrap(),
    )
}

#[test]
fn cmu_onto_ybot_meets_the_retargeting_targets() {
    let Some(ybot) = bpmg_testing::ybot() else { return };
    let Some(cmu) = bpmg_testing::cmu_dir() else { return };
    let motion = MotionSet::load_dir(&cmu).unwrap().set;
    let map = ybot_map(&motion, &ybot);
    let q = measure_retarget(&motion, &map, RetargetConfig::default());
    eprintln!("CMU onto YBot: {q:?}");
    assert!(q.frames > 100);
    assert!(q.direction_median <= 2.0 && q.direction_p99 <= 8.0, "{q:?}");
    assert!(q.toe_mean.abs() <= 0.015 && q.toe_min >= -0.03, "{q:?}");
    assert!(q.skate <= 1.1 * q.source_skate, "{q:?}");
    assert_eq!(q.pops, 0);
}

#[test]
fn walking_fbx_onto_ybot() {
    let Some(ybot) = bpmg_testing::ybot() else { return };
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let motion = MotionSet::load_dir(&dir).unwrap().set;
    let map = ybot_map(&motion, &ybot);
    // The clip's own rig: every body joint has its namesake.
    let name = |j: usize| map.target().joints()[j].name.as_str();
    assert_eq!(name(map.target_roles().hips), "mixamorig:Hips");
    assert!((map.scale() - 1.0).abs() < 0.02, "same rig, same legs: scale {}", map.scale());
    let q = measure_retarget(&motion, &map, RetargetConfig::default());
    eprintln!("Walking.fbx onto YBot: {q:?}");
    assert!(q.direction_median <= 2.0 && q.direction_p99 <= 8.0, "{q:?}");
    // Its ground motion rebuilt from its feet: they are planted, on the floor, and stay put.
    assert!(q.planted > 20, "{q:?}");
    assert!(q.toe_mean.abs() <= 0.015 && q.toe_min >= -0.03, "{q:?}");
    assert!(q.skate <= 1.1 * q.source_skate, "{q:?}");
    assert_eq!(q.pops, 0);
}

#[test]
fn characters_by_extension() {
    let err = bpmg_core::io::read_character(Path::new("hero.obj")).unwrap_err();
    assert!(err.to_string().contains(".fbx"), "{err}");
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    // Walking.fbx has bones but no mesh.
    let err = bpmg_core::io::read_character(&dir.join("Walking.fbx")).unwrap_err();
    assert!(err.to_string().contains("no mesh skinned"), "{err}");
}

#[test]
fn the_manifest_names_an_fbx_take_as_the_file_or_blender_does() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let bytes = std::fs::read(dir.join("Walking.fbx")).unwrap();
    for key in ["Walking.fbx#mixamo.com", "Walking.fbx#Armature|mixamo.com|Layer0"] {
        let scratch = bpmg_testing::ScratchDir::new("fbx-manifest");
        std::fs::write(scratch.path().join("Walking.fbx"), &bytes).unwrap();
        std::fs::write(scratch.path().join("behaviours.toml"), format!("[clips]\n\"{key}\" = \"walk\"\n"))
            .unwrap();
        let set = MotionSet::load_dir(scratch.path()).unwrap().set;
        assert_eq!(set.behaviours(), ["walk"], "{key}");
    }
}

/// Straight-line ground speed of the motion root over a clip, m/s (the set is in metres).
fn clip_speed(skeleton: &Skeleton, clip: &Clip) -> f32 {
    let a = world_positions(skeleton, clip, 0)[skeleton.root()];
    let b = world_positions(skeleton, clip, clip.frames() - 1)[skeleton.root()];
    glam::Vec2::new(b.x - a.x, b.z - a.z).length() / ((clip.frames() - 1) as f32 / clip.fps())
}

#[test]
fn walking_in_place_travels_by_its_feet_unless_the_manifest_says_file() {
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    let loaded = MotionSet::load_dir(&dir).unwrap();
    assert_eq!(loaded.root_motion_from_feet, [true]);
    assert!(loaded.warnings.iter().any(|w| w.message.contains("in place")), "{:?}", loaded.warnings);
    let set = &loaded.set;
    let speed = clip_speed(set.skeleton(), &set.clips()[0]);
    eprintln!("Walking.fbx travels at {speed:.2} m/s from its feet");
    assert!((0.9..1.7).contains(&speed), "{speed} m/s");
    let scratch = bpmg_testing::ScratchDir::new("fbx-file-root");
    std::fs::write(scratch.path().join("Walking.fbx"), std::fs::read(dir.join("Walking.fbx")).unwrap())
        .unwrap();
    std::fs::write(scratch.path().join("behaviours.toml"), "root_motion = \"file\"\n").unwrap();
    let kept = MotionSet::load_dir(scratch.path()).unwrap();
    assert_eq!(kept.root_motion_from_feet, [false]);
    let speed = clip_speed(kept.set.skeleton(), &kept.set.clips()[0]);
    assert!(speed < 0.1, "as the file has it, in place: {speed} m/s");
}

/// `clip` mirrored left to right on a rig whose left and right bones mirror each other across
/// the X = 0 plane (Mixamo's): each joint takes its partner's rotation, reflected.
fn mirrored(skeleton: &Skeleton, clip: &Clip) -> Clip {
    let n = skeleton.len();
    let partner: Vec<usize> = skeleton
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| {
            let other = if joint.name.contains("Left") {
                joint.name.replace("Left", "Right")
            } else {
                joint.name.replace("Right", "Left")
            };
            skeleton.find(&other).unwrap_or(j)
        })
        .collect();
    let reflect = |q: glam::Quat| glam::Quat::from_xyzw(q.x, -q.y, -q.z, q.w);
    let mut rotations = Vec::with_capacity(clip.frames() * n);
    for f in 0..clip.frames() {
        let r = clip.rotations(f);
        rotations.extend(partner.iter().map(|&p| reflect(r[p])));
    }
    let root = clip.root_translations().iter().map(|t| Vec3::new(-t.x, t.y, t.z)).collect();
    Clip::new("mirrored", "mirrored_walk", clip.fps(), n, root, rotations, Vec::new()).unwrap()
}

#[test]
fn walking_with_retimed_and_mirrored_takes_builds_graphs_that_travel() {
    use bpmg_core::graph::{BuildConfig, ThresholdRange};
    use bpmg_core::runtime::{Character, CharacterConfig};
    let Some(dir) = bpmg_testing::mixamo_dir() else { return };
    // The folder: Walking.fbx, and two more in-place takes on its rig made from it — slowed to
    // 1.3× its length and mirrored — written as glTF.
    let (skeleton, clips) = bpmg_core::io::fbx::read_file(&dir.join("Walking.fbx")).unwrap();
    let walk = &clips[0];
    let slow = walk.resampled(&skeleton, 1.3 * walk.fps());
    let slow = Clip::new(
        "slow",
        "slow_walk",
        walk.fps(),
        slow.joint_count(),
        slow.root_translations().to_vec(),
        slow.all_rotations().to_vec(),
        Vec::new(),
    )
    .unwrap();
    let scratch = bpmg_testing::ScratchDir::new("fbx-mixamo-set");
    std::fs::write(scratch.path().join("Walking.fbx"), std::fs::read(dir.join("Walking.fbx")).unwrap())
        .unwrap();
    bpmg_core::io::gltf::write_glb_file(&scratch.path().join("slow_walk.glb"), &skeleton, &slow).unwrap();
    let mirror = mirrored(&skeleton, walk);
    bpmg_core::io::gltf::write_glb_file(&scratch.path().join("mirrored_walk.glb"), &skeleton, &mirror)
        .unwrap();
    std::fs::write(
        scratch.path().join("behaviours.toml"),
        "[clips]\n\"Walking.fbx\" = \"walk\"\n\"slow_walk.glb\" = \"slow_walk\"\n\"mirrored_walk.glb\" = \"mirrored_walk\"\n",
    )
    .unwrap();
    let loaded = MotionSet::load_dir(scratch.path()).unwrap();
    assert_eq!(loaded.root_motion_from_feet, [true, true, true], "every take steps in place");
    let set = loaded.set.resampled(60.0);
    for clip in set.clips() {
        let speed = clip_speed(set.skeleton(), clip);
        eprintln!("{} travels at {speed:.2} m/s", clip.behaviour);
        let range = if clip.behaviour == "slow_walk" { 0.6..1.4 } else { 0.9..1.7 };
        assert!(range.contains(&speed), "{}: {speed} m/s", clip.behaviour);
    }
    let parts = bpmg_core::Segmentation::paper(set.skeleton()).unwrap();
    let range = ThresholdRange::for_data(&set, &parts, &BuildConfig::default());
    let graphs = bpmg_core::GraphBuilder::new(&set, &parts).lowest_connecting(range).build().unwrap();
    let mut hero =
        Character::new(Arc::new(graphs), Arc::new(set), CharacterConfig::default(), "walk").unwrap();
    let dt = 1.0 / 60.0;
    let at = |c: &Character| {
        let t = Vec3::from(c.pose().root_transform().translation);
        glam::Vec2::new(t.x, t.z)
    };
    let start = at(&hero);
    let mut path = 0.0;
    let mut last = start;
    let mut played = std::collections::BTreeSet::new();
    for step in 0..(6.0 / dt) as usize {
        if step == 120 {
            hero.request("mirrored_walk").unwrap();
        }
        if step == 240 {
            hero.request("walk").unwrap();
        }
        hero.tick(dt);
        played.insert(hero.behaviour().to_owned());
        let now = at(&hero);
        path += (now - last).length();
        last = now;
    }
    assert!(played.contains("mirrored_walk") && played.contains("walk"), "{played:?}");
    let speed = path / 6.0;
    eprintln!("the character travels {path:.2} m in 6 s: {speed:.2} m/s");
    assert!((0.9..1.7).contains(&speed), "{speed} m/s");
}
