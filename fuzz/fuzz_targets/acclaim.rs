//! The ASF/AMC readers on arbitrary bytes. The first byte picks the mode: even, the rest is an
//! ASF; odd, the rest is `ASF \0 AMC` (without a NUL, or when that ASF does not parse, the AMC
//! plays on a small fixed skeleton), so mutations reach the motion reader past a valid
//! skeleton. Either must return a value or an error, never panic, hang or allocate beyond the
//! limits; an accepted clip is within the limits, finite, with unit rotations, and what
//! `bvh::to_string` writes of it reads back with the same joints and frames.

#![no_main]

use std::path::Path;

use bpmg_core::io::acclaim::Asf;
use bpmg_core::io::bvh;
use bpmg_core::limits::{MAX_FRAMES, MAX_JOINTS};
use libfuzzer_sys::fuzz_target;

/// A root, a leg of two bones with translation and length dofs, and a spine bone.
const FIXED: &str = ":units\n length 0.45\n angle deg\n:root\n order TX TY TZ RX RY RZ\n axis XYZ\n \
position 0 0 0\n orientation 0 0 0\n:bonedata\n begin\n  name lfemur\n  direction 0 -1 0\n  length 4\n  \
axis 0 0 20 XYZ\n  dof rx ry rz l\n end\n begin\n  name ltibia\n  direction 0 -1 0\n  length 3\n  \
axis 0 0 0 XYZ\n  dof rx tx\n end\n begin\n  name lowerback\n  direction 0 1 0\n  length 2\n  \
axis 0 0 0 XYZ\n end\n:hierarchy\n begin\n  root lfemur lowerback\n  lfemur ltibia\n end\n";

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    if mode % 2 == 0 {
        if let Ok(asf) = Asf::parse(rest, Path::new("fuzz.asf")) {
            let s = asf.skeleton();
            assert!(!s.is_empty() && s.len() <= MAX_JOINTS, "{} joints", s.len());
        }
        return;
    }
    let (asf_bytes, amc) = match rest.iter().position(|&b| b == 0) {
        Some(i) => (&rest[..i], &rest[i + 1..]),
        None => (FIXED.as_bytes(), rest),
    };
    let asf = Asf::parse(asf_bytes, Path::new("fuzz.asf"))
        .or_else(|_| Asf::parse(FIXED.as_bytes(), Path::new("fixed.asf")))
        .expect("the fixed skeleton parses");
    let Ok(clip) = asf.parse_amc(amc, Path::new("fuzz.amc"), 120.0) else { return };
    let skeleton = asf.skeleton();
    assert!(clip.frames() >= 1 && clip.frames() <= MAX_FRAMES, "{} frames", clip.frames());
    assert_eq!(clip.joint_count(), skeleton.len());
    for q in clip.all_rotations() {
        assert!(q.is_finite() && (q.length() - 1.0).abs() < 1e-3, "rotation {q:?}");
    }
    assert!(clip.root_translations().iter().all(|t| t.is_finite()));
    assert!(clip.translation_tracks().iter().all(|t| t.values.iter().all(|v| v.is_finite())));
    let text = bvh::to_string(skeleton, &clip);
    match bvh::parse(text.as_bytes(), Path::new("fuzz.bvh")) {
        Ok((s2, c2)) => {
            assert_eq!(s2.len(), skeleton.len(), "joints after a round trip");
            assert_eq!(c2.frames(), clip.frames(), "frames after a round trip");
        }
        Err(e) => panic!("the writer's output does not read back: {e}\n{text}"),
    }
});
