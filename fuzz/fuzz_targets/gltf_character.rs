//! The skinned-character reader (the target of retargeting) on arbitrary bytes, external
//! buffers refused, then the retarget map onto it from a small built-in motion when the file
//! gives a character. It must return a character or an error, never panic; what it returns
//! must hold finite transforms, and a mapped character's retargeted pose must stay finite.

#![no_main]

use std::path::Path;
use std::sync::Arc;

use bpmg_core::io::gltf;
use bpmg_core::retarget::{RetargetConfig, RetargetMap, Retargeter, RoleTable};
use libfuzzer_sys::fuzz_target;

/// The motion mapped onto every character the fuzzer finds, generated once.
static MOTION: std::sync::OnceLock<Option<bpmg_core::MotionSet>> = std::sync::OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let Ok(character) = gltf::parse_character(data, Path::new("fuzz.glb"), None) else {
        return;
    };
    let skeleton = &character.skeleton;
    assert!(skeleton.bind_world().iter().all(|m| m.is_finite()));
    for mesh in &character.meshes {
        assert_eq!(mesh.positions.len(), mesh.joints.len());
        assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.positions.len()));
        assert!(mesh.joints.iter().flatten().all(|&j| (j as usize) < skeleton.skin_joints().len()));
    }
    let Some(motion) = MOTION.get_or_init(|| {
        bpmg_core::generate::generate_locomotion(&bpmg_core::generate::GenerateConfig {
            cycles: 1,
            ..Default::default()
        })
        .ok()
    }) else {
        return;
    };
    let Ok(map) = RetargetMap::new(motion, skeleton.clone(), &RoleTable::default(), &RoleTable::default())
    else {
        return;
    };
    let mut onto = Retargeter::new(Arc::new(map), RetargetConfig::default());
    let pose = motion.skeleton().rest_model_transforms();
    for _ in 0..3 {
        assert!(onto.apply(&pose, 1.0 / 60.0).iter().all(|m| m.is_finite()));
    }
});
