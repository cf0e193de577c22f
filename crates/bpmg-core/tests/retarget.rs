//! Retargeting onto a real character: Mixamo's Xbot (glTF, 65 joints, T-pose bind, an
//! armature rotated 90° and scaled 0.01) from the CMU, Bandai, CMU subject 16 and generated
//! data, measured by the crate's own measures against the issue's targets; the character's
//! file written back with the motion on its joints; bad input.

#![allow(clippy::unwrap_used)]

use std::path::Path;
use std::sync::Arc;

use bpmg_core::MotionSet;
use bpmg_core::io::gltf::{TargetAnimation, character_glb, parse_character, read_character};
use bpmg_core::metrics::retarget::measure_retarget;
use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter, RoleTable};

fn assets(name: &str) -> std::path::PathBuf {
    bpmg_testing::workspace_root().join("assets").join(name)
}

fn map_onto_xbot(motion: &MotionSet, xbot: &Path) -> Arc<RetargetMap> {
    let character = read_character(xbot).unwrap();
    Arc::new(
        RetargetMap::new(motion, character.skeleton, &RoleTable::default(), &RoleTable::default()).unwrap(),
    )
}

#[test]
fn xbot_reads_with_its_roles() {
    let Some(xbot) = bpmg_testing::xbot() else { return };
    let c = read_character(&xbot).unwrap();
    assert_eq!(c.skeleton.skin_joints().len(), 65);
    assert_eq!(c.meshes.len(), 2);
    assert!(c.meshes.iter().all(|m| m.positions.len() == m.joints.len() && m.indices.len() % 3 == 0));
    // The armature's centimetres and rotation fold into the base; the bind pose agrees with the
    // inverse bind matrices and stands about 1.8 m tall, on the floor.
    let (scale, ..) = c.skeleton.base().to_scale_rotation_translation();
    assert!((scale - glam::Vec3::splat(0.01)).abs().max_element() < 1e-4, "{scale}");
    assert!(c.skeleton.bind_mismatch() < 1e-3);
    let height = c.skeleton.proxy().rest_height();
    assert!((1.6..2.0).contains(&height), "{height}");
    let motion = MotionSet::load_dir(&assets("turning")).unwrap().set;
    let map = RetargetMap::new(&motion, c.skeleton, &RoleTable::default(), &RoleTable::default()).unwrap();
    let name = |j: usize| map.target().joints()[j].name.as_str();
    let roles = map.target_roles();
    assert_eq!(name(roles.hips), "mixamorig:Hips");
    assert_eq!(
        roles.spine.iter().map(|&j| name(j)).collect::<Vec<_>>(),
        ["mixamorig:Spine", "mixamorig:Spine1", "mixamorig:Spine2"]
    );
    assert_eq!(name(roles.arms[0].unwrap().hand), "mixamorig:LeftHand");
    assert_eq!(name(roles.arms[1].unwrap().upper), "mixamorig:RightArm");
    assert_eq!(name(roles.legs[0].foot), "mixamorig:LeftFoot");
    assert_eq!(roles.legs[1].toe.map(name), Some("mixamorig:RightToeBase"));
    // Fingers keep their bind pose.
    let unmapped: Vec<&str> = map.unmapped().into_iter().map(name).collect();
    assert!(
        unmapped.contains(&"mixamorig:LeftHandIndex1") && unmapped.contains(&"mixamorig:HeadTop_End"),
        "{unmapped:?}"
    );
}

/// The issue's targets on one data set.
fn meets_targets(motion: &MotionSet, xbot: &Path, what: &str) {
    let map = map_onto_xbot(motion, xbot);
    let q = measure_retarget(motion, &map, RetargetConfig::default());
    eprintln!("{what}: {q:?}");
    assert!(q.frames > 100, "{what}: {q:?}");
    assert!(q.direction_median <= 2.0, "{what}: limb direction median {} > 2°", q.direction_median);
    assert!(q.direction_p99 <= 8.0, "{what}: limb direction p99 {} > 8°", q.direction_p99);
    // Xbot is in metres.
    assert!(q.toe_mean.abs() <= 0.015, "{what}: toe height in contact {} m", q.toe_mean);
    assert!(q.toe_min >= -0.03, "{what}: toe {} m below the floor", q.toe_min);
    assert!(q.skate <= 1.1 * q.source_skate, "{what}: skate {} vs the source's {}", q.skate, q.source_skate);
    assert!(q.root_path_error <= 0.01, "{what}: root path off by {}", q.root_path_error);
    assert_eq!(q.pops, 0, "{what}: pops");
}

#[test]
fn generated_data_onto_xbot_meets_the_targets() {
    let Some(xbot) = bpmg_testing::xbot() else { return };
    meets_targets(&MotionSet::load_dir(&assets("turning")).unwrap().set, &xbot, "generated");
}

#[test]
fn cmu_onto_xbot_meets_the_targets() {
    let (Some(xbot), Some(cmu)) = (bpmg_testing::xbot(), bpmg_testing::cmu_dir()) else { return };
    meets_targets(&MotionSet::load_dir(&cmu).unwrap().set.resampled(60.0), &xbot, "CMU");
}

#[test]
fn bandai_onto_xbot_meets_the_targets() {
    let (Some(xbot), Some(bandai)) = (bpmg_testing::xbot(), bpmg_testing::bandai_dir()) else { return };
    meets_targets(&MotionSet::load_dir(&bandai).unwrap().set.resampled(60.0), &xbot, "Bandai");
}

#[test]
fn cmu16_onto_xbot_meets_the_targets() {
    let (Some(xbot), Some(cmu16)) = (bpmg_testing::xbot(), bpmg_testing::cmu16_dir()) else { return };
    meets_targets(&MotionSet::load_dir(&cmu16).unwrap().set.resampled(60.0), &xbot, "CMU subject 16");
}

#[test]
fn the_character_file_comes_back_with_the_motion_on_its_joints() {
    let Some(xbot) = bpmg_testing::xbot() else { return };
    let motion = MotionSet::load_dir(&assets("turning")).unwrap().set;
    let map = map_onto_xbot(&motion, &xbot);
    let target = map.target().clone();
    let clip = &motion.clips()[0];
    let sk = motion.skeleton();
    let n = sk.len();
    let mut onto = Retargeter::new(Arc::clone(&map), RetargetConfig::default());
    let (mut r, mut t, mut model) =
        (vec![glam::Quat::IDENTITY; n], vec![glam::Vec3::ZERO; n], vec![glam::Affine3A::IDENTITY; n]);
    let mut animation = TargetAnimation {
        name: "walk".into(),
        fps: clip.fps(),
        translated: map.target_roles().hips,
        animated: (0..target.len()).map(|j| map.is_driven(j)).collect(),
        ..TargetAnimation::default()
    };
    let mut hips_world = Vec::new();
    for f in 0..clip.frames() {
        clip.sample(sk, f as f32, &mut r, &mut t);
        sk.local_to_model(&r, &t, &mut model);
        let world = onto.apply(&model, 1.0 / clip.fps());
        hips_world.push(glam::Vec3::from(world[map.target_roles().hips].translation));
        animation.rotations.extend_from_slice(onto.local_rotations());
        animation.translations.push(onto.local_translations()[animation.translated]);
    }
    let bytes = std::fs::read(&xbot).unwrap();
    let glb = character_glb(&bytes, &xbot, &target, &animation).unwrap();
    // The meshes, materials and skin are still there …
    let back = parse_character(&glb, Path::new("out.glb"), None).unwrap();
    let original = read_character(&xbot).unwrap();
    assert_eq!(back.meshes, original.meshes);
    assert_eq!(back.skeleton.skin_joints(), original.skeleton.skin_joints());
    // … and the animation read back plays the same world hips path.
    let (skeleton, clips) = bpmg_core::io::gltf::parse(&glb, Path::new("out.glb"), None).unwrap();
    assert_eq!(clips.len(), 1);
    assert_eq!(clips[0].frames(), clip.frames());
    // The reader leaves out the armature above the joints: its hips' translations come back
    // in the armature's space, which the base turns into the scene's.
    assert_eq!(skeleton.joint(skeleton.root()).name, "mixamorig:Hips");
    let base = back.skeleton.base();
    for (f, want) in hips_world.iter().enumerate() {
        let got = base.transform_point3(clips[0].root_translations()[f]);
        assert!((got - *want).length() < 1e-3, "frame {f}: hips at {got}, retargeted {want}");
    }
    let travelled = (hips_world[hips_world.len() - 1] - hips_world[0]).length();
    assert!(travelled > 1.0, "the retargeted walk travels {travelled} m");
}

#[test]
fn a_file_without_a_skin_is_a_clear_error() {
    let text = br#"{"asset":{"version":"2.0"},"nodes":[{"name":"box"}],"scenes":[{"nodes":[0]}],"scene":0}"#;
    let err = parse_character(text, Path::new("box.gltf"), None).unwrap_err().to_string();
    assert!(err.contains("box.gltf") && err.contains("no skin"), "{err}");
    let err = parse_character(b"glTF\x02\x00\x00\x00", Path::new("short.glb"), None).unwrap_err().to_string();
    assert!(err.contains("short.glb"), "{err}");
}
