//! The BVH reader on arbitrary bytes: it must return a clip or an error, never panic, hang or
//! allocate beyond the limits of `bpmg_core::limits`. A clip it returns must be within those
//! limits, hold only finite values and unit rotations, and survive a write/read round trip.

#![no_main]

use std::path::Path;

use bpmg_core::io::bvh;
use bpmg_core::limits::{MAX_FRAMES, MAX_JOINTS};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.bvh");
    let Ok((skeleton, clip)) = bvh::parse(data, path) else {
        return;
    };
    assert!(!skeleton.is_empty() && skeleton.len() <= MAX_JOINTS, "{} joints", skeleton.len());
    assert!(clip.frames() >= 1 && clip.frames() <= MAX_FRAMES, "{} frames", clip.frames());
    assert_eq!(clip.joint_count(), skeleton.len());
    assert!(clip.fps().is_finite() && clip.fps() > 0.0, "fps {}", clip.fps());
    for q in clip.all_rotations() {
        assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3, "rotation {q:?}");
    }
    assert!(clip.root_translations().iter().all(|t| t.is_finite()));
    // What the writer makes of an accepted file must read back with the same shape.
    let text = bvh::to_string(&skeleton, &clip);
    match bvh::parse(text.as_bytes(), path) {
        Ok((s2, c2)) => {
            assert_eq!(s2.len(), skeleton.len(), "joints after a round trip");
            assert_eq!(c2.frames(), clip.frames(), "frames after a round trip");
        }
        Err(e) => panic!("the writer's output does not read back: {e}\n{text}"),
    }
});
