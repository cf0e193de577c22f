//! Loading folders into a motion set: behaviour labels, the manifest, retargeting of clips with
//! other bone lengths, and topology mismatches.

use std::path::Path;

use bpmg_core::{LoadError, MotionSet};
use bpmg_testing as testing;

/// A fresh folder for one test, removed when the test passes.
fn scratch(name: &str) -> testing::ScratchDir {
    testing::ScratchDir::new(&format!("motion-set-{name}"))
}

fn copy(from: &Path, to_dir: &Path, name: &str) {
    std::fs::copy(from, to_dir.join(name)).expect("copy clip to scratch dir");
}

#[test]
fn cmu_folder_loads_four_behaviours_and_retargets_subject_8() {
    let Some(cmu) = testing::cmu_dir() else { return };
    let loaded = MotionSet::load_dir(&cmu).expect("load CMU folder");
    let set = &loaded.set;
    let mut behaviours = set.behaviours().to_vec();
    behaviours.sort();
    assert_eq!(behaviours, ["long_step_walk", "run", "slow_walk", "walk"]);
    assert_eq!(set.skeleton().len(), 31);
    // long_step_walk.bvh is subject 8: same topology, other bone lengths. The reference is the
    // skeleton most files share (subject 16), so exactly that clip is put on it, with a warning.
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(loaded.warnings[0].path.ends_with("long_step_walk.bvh"));
    assert!(loaded.warnings[0].message.contains("bone lengths"), "{}", loaded.warnings[0].message);
    let (walk_skeleton, _) = bpmg_core::io::bvh::read_file(&cmu.join("walk.bvh")).unwrap();
    same_standing_skeleton(set.skeleton(), &walk_skeleton);
}

/// `set` is the skeleton `file` read from a file: same joints and motion root, and (CMU stands in
/// its zero pose) the same zero-pose rest height and leg length; the set also recorded what its
/// poses measure.
fn same_standing_skeleton(set: &bpmg_core::Skeleton, file: &bpmg_core::Skeleton) {
    assert_eq!(set.joints(), file.joints());
    assert_eq!(set.root(), file.root());
    assert_eq!(set.rest_info().source, bpmg_core::RestSource::ZeroPose, "{:?}", set.rest_info());
    assert_eq!((set.rest_height(), set.leg_length()), (file.rest_height(), file.leg_length()));
    assert!(set.rest_info().pose_height.is_some_and(|h| (h - set.rest_height()).abs() < 0.2 * h));
}

#[test]
fn manifest_relabels_orders_and_picks_the_reference() {
    let Some(cmu) = testing::cmu_dir() else { return };
    let dir = scratch("manifest");
    copy(&cmu.join("walk.bvh"), &dir, "walk.bvh");
    copy(&cmu.join("extra/16_15_walk.bvh"), &dir, "16_15_walk.bvh");
    copy(&cmu.join("long_step_walk.bvh"), &dir, "long_step_walk.bvh");
    copy(&cmu.join("run.bvh"), &dir, "run.bvh");
    std::fs::write(
        dir.join("behaviours.toml"),
        "reference = \"long_step_walk.bvh\"\norder = [\"walk\", \"run\", \"long_step_walk\"]\n[clips]\n\"16_15_walk.bvh\" = \"walk\"\n",
    )
    .unwrap();
    let loaded = MotionSet::load_dir(&dir).expect("load with manifest");
    assert_eq!(loaded.set.behaviours(), ["walk", "run", "long_step_walk"]);
    assert_eq!(loaded.set.clips().iter().filter(|c| c.behaviour == "walk").count(), 2);
    // The manifest names the subject-8 clip as the reference, overriding the majority: the
    // three subject-16 clips are put on its skeleton.
    assert_eq!(loaded.warnings.len(), 3, "{:?}", loaded.warnings);
    assert!(loaded.warnings.iter().all(|w| !w.path.ends_with("long_step_walk.bvh")));
    let (s8, _) = bpmg_core::io::bvh::read_file(&dir.join("long_step_walk.bvh")).unwrap();
    same_standing_skeleton(loaded.set.skeleton(), &s8);
    // Root motion is scaled by the leg-length ratio (subject 8's legs are shorter).
    let (s16, run) = bpmg_core::io::bvh::read_file(&dir.join("run.bvh")).unwrap();
    let scaled = loaded.set.clips().iter().find(|c| c.name == "run").unwrap();
    let ratio = scaled.root_translation(10).length() / run.root_translation(10).length();
    let expected = s8.leg_length() / s16.leg_length();
    assert!((ratio - expected).abs() < 1e-4, "{ratio} vs {expected}");
    assert!((0.90..0.98).contains(&expected), "leg ratio {expected}");
}

#[test]
fn manifest_errors_name_file_and_line() {
    let Some(cmu) = testing::cmu_dir() else { return };
    let dir = scratch("bad-manifest");
    copy(&cmu.join("walk.bvh"), &dir, "walk.bvh");
    std::fs::write(dir.join("behaviours.toml"), "order = [\"walk\"]\n[clips]\n\"missing.bvh\" = \"run\"\n")
        .unwrap();
    match MotionSet::load_dir(&dir) {
        Err(LoadError::Manifest { line, message, .. }) => {
            assert_eq!(line, 3);
            assert!(message.contains("missing.bvh"), "{message}");
        }
        other => panic!("expected a manifest error, got {other:?}"),
    }
    std::fs::write(dir.join("behaviours.toml"), "order = [\"walk\"\nbogus = 1\n").unwrap();
    match MotionSet::load_dir(&dir) {
        Err(e @ LoadError::Manifest { .. }) => assert!(e.to_string().contains("behaviours.toml:"), "{e}"),
        other => panic!("expected a manifest error, got {other:?}"),
    }
}

#[test]
fn other_topology_is_an_error_naming_both_files_and_the_joint() {
    let Some(cmu) = testing::cmu_dir() else { return };
    let dir = scratch("topology");
    copy(&cmu.join("walk.bvh"), &dir, "a_walk.bvh");
    let text = std::fs::read_to_string(cmu.join("run.bvh")).unwrap().replacen(
        "JOINT LeftFoot",
        "JOINT LeftAnkle",
        1,
    );
    std::fs::write(dir.join("b_run.bvh"), text).unwrap();
    let err = MotionSet::load_dir(&dir).expect_err("different joint names");
    let msg = err.to_string();
    assert!(matches!(err, LoadError::Topology { .. }), "{msg}");
    assert!(msg.contains("a_walk.bvh") && msg.contains("b_run.bvh"), "{msg}");
    assert!(msg.contains("LeftFoot") && msg.contains("LeftAnkle"), "{msg}");
}

#[test]
fn empty_and_missing_folders_are_errors() {
    let dir = scratch("empty");
    assert!(matches!(MotionSet::load_dir(&dir), Err(LoadError::NoClips { .. })));
    assert!(matches!(MotionSet::load_dir(&dir.join("nope")), Err(LoadError::Io { .. })));
}

#[test]
fn resampling_cmu_to_60_fps_keeps_every_second_frame() {
    let Some(cmu) = testing::cmu_dir() else { return };
    let (skeleton, clip) = bpmg_core::io::bvh::read_file(&cmu.join("run.bvh")).unwrap();
    assert!((clip.fps() - 120.0).abs() < 0.01);
    let r = clip.resampled(&skeleton, 60.0);
    assert_eq!(r.frames(), (clip.frames() - 1) / 2 + 1);
    for f in [0, 7, r.frames() - 1] {
        assert!((r.root_translation(f) - clip.root_translation(2 * f)).length() < 1e-3);
        for (a, b) in r.rotations(f).iter().zip(clip.rotations(2 * f)) {
            assert!(a.dot(*b).abs() > 1.0 - 1e-5);
        }
    }
}
