//! The glTF reader (`.gltf` JSON and `.glb`) on arbitrary bytes, with external buffers refused
//! (`base_dir = None`, so the fuzzer cannot reach the file system). It must return clips or an
//! error, never panic, hang or allocate beyond the limits; what it returns must be within the
//! limits and hold only finite values and unit rotations.

#![no_main]

use std::path::Path;

use bpmg_core::io::gltf;
use bpmg_core::limits::{MAX_FRAMES, MAX_JOINTS};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok((skeleton, clips)) = gltf::parse(data, Path::new("fuzz.glb"), None) else {
        return;
    };
    assert!(!skeleton.is_empty() && skeleton.len() <= MAX_JOINTS, "{} joints", skeleton.len());
    for clip in &clips {
        assert!(clip.frames() >= 1 && clip.frames() <= MAX_FRAMES, "{} frames", clip.frames());
        assert_eq!(clip.joint_count(), skeleton.len());
        for q in clip.all_rotations() {
            assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3, "rotation {q:?}");
        }
        assert!(clip.root_translations().iter().all(|t| t.is_finite()));
    }
});
