//! The FBX reader (binary and ASCII, through ufbx) on arbitrary bytes: as motion
//! (`io::fbx::parse`) and as a skinned character (`io::fbx::parse_character`). It must return
//! clips, a character or an error, never panic, hang or allocate beyond the limits; what it
//! returns must be within the limits and hold only finite values and unit rotations.

#![no_main]

use std::path::Path;

use bpmg_core::io::fbx;
use bpmg_core::limits::{MAX_FRAMES, MAX_JOINTS};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok((skeleton, clips)) = fbx::parse(data, Path::new("fuzz.fbx")) {
        assert!(!skeleton.is_empty() && skeleton.len() <= MAX_JOINTS, "{} joints", skeleton.len());
        for clip in &clips {
            assert!(clip.frames() >= 1 && clip.frames() <= MAX_FRAMES, "{} frames", clip.frames());
            assert_eq!(clip.joint_count(), skeleton.len());
            for q in clip.all_rotations() {
                assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3, "rotation {q:?}");
            }
            assert!(clip.root_translations().iter().all(|t| t.is_finite()));
        }
    }
    if let Ok(character) = fbx::parse_character(data, Path::new("fuzz.fbx")) {
        let skeleton = &character.skeleton;
        assert!(skeleton.bind_world().iter().all(|m| m.is_finite()));
        for mesh in &character.meshes {
            assert_eq!(mesh.positions.len(), mesh.joints.len());
            assert!(mesh.indices.iter().all(|&i| (i as usize) < mesh.positions.len()));
            assert!(mesh.joints.iter().flatten().all(|&j| (j as usize) < skeleton.skin_joints().len()));
        }
    }
});
