//! Skeleton layouts from other studios, each trait pinned by a small hand-written BVH file
//! (6 channels on every joint, a static `ROOT` at the room origin above a moving `Hips`, bones
//! along local X so the zero-rotation pose lies flat, 30 fps, centimetres), plus the same
//! checks on the shared Bandai and CMU clips when they are present:
//!
//! - the rest height is the standing height measured from the poses;
//! - the static root is no feature, so where a clip was captured in the room does not change
//!   its features;
//! - exports keep the world trajectory exact: every body joint of the exported BVH and glb, read
//!   back, lies where `Character::model_transforms` put it (to 1e-3 rest heights), the static
//!   root stays where the file had it, and the hips never step further in a frame than 1.5× the
//!   fastest hips step of the source clips.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use bpmg_core::graph::{GraphBuilder, ThresholdRange};
use bpmg_core::io::record::Recorder;
use bpmg_core::runtime::{Character, CharacterConfig};
use bpmg_core::{BuildConfig, Clip, MotionSet, RestSource, Segmentation, Skeleton};
use bpmg_testing::ScratchDir;
use glam::{Affine3A, Vec3};

const CHANNELS: &str = "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation";

/// (name, parent, offset) of the hand-written layout: bones along +X (or -X), Bandai names.
const JOINTS: [(&str, Option<usize>, [f32; 3]); 18] = [
    ("joint_Root", None, [0.0, 0.0, 0.0]),
    ("Hips", Some(0), [0.0, 93.0, 0.0]),
    ("Spine", Some(1), [16.0, 0.0, 0.0]),
    ("Chest", Some(2), [9.0, 0.0, 0.0]),
    ("Neck", Some(3), [16.0, 0.0, 0.0]),
    ("Head", Some(4), [7.0, 0.0, 0.0]),
    ("Shoulder_L", Some(3), [13.0, 0.0, 5.0]),
    ("UpperArm_L", Some(6), [5.0, 0.0, 0.0]),
    ("Hand_L", Some(7), [46.0, 0.0, 0.0]),
    ("Shoulder_R", Some(3), [13.0, 0.0, -5.0]),
    ("UpperArm_R", Some(9), [5.0, 0.0, 0.0]),
    ("Hand_R", Some(10), [46.0, 0.0, 0.0]),
    ("UpperLeg_L", Some(1), [-2.0, 0.0, 7.0]),
    ("LowerLeg_L", Some(12), [39.0, 0.0, 0.0]),
    ("Foot_L", Some(13), [41.0, 0.0, 0.0]),
    ("UpperLeg_R", Some(1), [-2.0, 0.0, -7.0]),
    ("LowerLeg_R", Some(15), [39.0, 0.0, 0.0]),
    ("Foot_R", Some(16), [41.0, 0.0, 0.0]),
];

/// A walk of `frames` frames at 30 fps in the hand-written layout: hips `speed` cm/s along +Z
/// from `start` in the room, legs and arms swinging with amplitude `swing` degrees.
fn walk_bvh(frames: usize, speed: f32, swing: f32, start: Vec3) -> String {
    let mut text = String::from("HIERARCHY\n");
    let mut depth = vec![0usize; JOINTS.len()];
    let mut open: Vec<usize> = Vec::new();
    for (j, (name, parent, offset)) in JOINTS.iter().enumerate() {
        while let Some(&top) = open.last() {
            if Some(top) == *parent {
                break;
            }
            open.pop();
            let _ = writeln!(text, "{}}}", "  ".repeat(depth[top]));
        }
        depth[j] = open.len();
        let pad = "  ".repeat(depth[j]);
        let keyword = if j == 0 { "ROOT" } else { "JOINT" };
        let _ = writeln!(
            text,
            "{pad}{keyword} {name}\n{pad}{{\n{pad}  OFFSET {} {} {}\n{pad}  {CHANNELS}",
            offset[0], offset[1], offset[2]
        );
        let leaf = !JOINTS.iter().any(|(_, p, _)| *p == Some(j));
        if leaf {
            let _ = writeln!(text, "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET 0 0 0\n{pad}  }}");
        }
        open.push(j);
    }
    while let Some(top) = open.pop() {
        let _ = writeln!(text, "{}}}", "  ".repeat(depth[top]));
    }
    let _ = writeln!(text, "MOTION\nFrames: {frames}\nFrame Time: 0.0333333");
    for f in 0..frames {
        let t = f as f32 / 30.0;
        let phase = std::f32::consts::TAU * t;
        let s = swing * phase.sin();
        for (j, (name, _, offset)) in JOINTS.iter().enumerate() {
            // Position channels repeat the OFFSET, except the hips' (the path through the room).
            let p = if j == 1 {
                Vec3::new(start.x, 93.0 + 2.0 * (2.0 * phase).cos(), start.z + speed * t)
            } else {
                Vec3::from(*offset)
            };
            // Z X Y rotations: the hips turn +X up; legs and arms turn back down (180° about Z)
            // and swing about their own Y (forward and back).
            let (z, x, y) = match *name {
                "Hips" => (90.0, 0.0, 0.0),
                "UpperLeg_L" => (180.0, 0.0, s),
                "UpperLeg_R" => (180.0, 0.0, -s),
                "LowerLeg_L" | "LowerLeg_R" => (0.0, 0.0, -0.5 * swing * (1.0 + phase.cos())),
                "UpperArm_L" => (180.0, 0.0, -0.6 * s),
                "UpperArm_R" => (180.0, 0.0, 0.6 * s),
                _ => (0.0, 0.0, 0.0),
            };
            let _ = write!(text, "{} {} {} {z} {x} {y} ", p.x, p.y, p.z);
        }
        text.push('\n');
    }
    text
}

/// A scratch folder with two walks (other speeds, captured at other places in the room).
fn hand_made_set(dir: &Path) -> MotionSet {
    std::fs::write(dir.join("walk.bvh"), walk_bvh(60, 120.0, 25.0, Vec3::new(-250.0, 0.0, -400.0))).unwrap();
    std::fs::write(dir.join("stroll.bvh"), walk_bvh(75, 90.0, 18.0, Vec3::new(300.0, 0.0, 150.0))).unwrap();
    MotionSet::load_dir(dir).expect("the hand-written files load").set
}

#[test]
fn hand_written_layout_loads_with_measured_height_and_hips_root() {
    let dir = ScratchDir::new("layout-load");
    let set = hand_made_set(&dir);
    let s = set.skeleton();
    assert_eq!(s.joint(s.root()).name, "Hips", "the moving hips are the motion root");
    assert!(s.is_above_root(0) && (1..s.len()).all(|j| !s.is_above_root(j)));
    let rest = s.rest_info();
    assert_eq!(rest.source, RestSource::Poses, "the zero pose lies along X: {rest:?}");
    // Head 16 + 9 + 16 + 7 = 48 above the hips; feet at most 39 + 41 = 80 below them, less
    // with the knees bent and the legs swung, and the hips bob 2 up and down around 93.
    let h = s.rest_height();
    assert!(h > 118.0 && h < 128.5, "standing height {h}");
    assert!(rest.zero_pose_height < 0.8 * h, "zero pose {rest:?}");
    assert!((s.leg_length() - (h - 48.0)).abs() < 1.0, "leg {} of {h}", s.leg_length());
    assert_eq!(rest.pose_frames, 135);
    for seg in [Segmentation::paper(s).expect("Bandai names"), Segmentation::whole_body(s)] {
        for part in seg.parts() {
            assert!(!part.feature_joints.contains(&0), "{}: the static root is a feature", part.name);
        }
    }
}

/// World transforms of every joint of `clip` at `frame` on `skeleton`.
fn world(skeleton: &Skeleton, clip: &Clip, frame: usize) -> Vec<Affine3A> {
    let mut t = vec![Vec3::ZERO; skeleton.len()];
    let mut m = vec![Affine3A::IDENTITY; skeleton.len()];
    clip.local_translations(skeleton, frame, &mut t);
    skeleton.local_to_model(clip.rotations(frame), &t, &mut m);
    m
}

/// The largest step of the motion root's world position between frames of the set's clips.
fn fastest_source_step(set: &MotionSet) -> f32 {
    let s = set.skeleton();
    let mut best = 0.0_f32;
    for clip in set.clips() {
        let mut last: Option<Vec3> = None;
        for f in 0..clip.frames() {
            let p = Vec3::from(world(s, clip, f)[s.root()].translation);
            if let Some(q) = last {
                best = best.max((p - q).length());
            }
            last = Some(p);
        }
    }
    best
}

/// Plays `script` on graphs that connect every behaviour, records it, exports BVH and glb, reads
/// them back and compares every joint with the character's model transforms.
fn check_export(
    set: MotionSet,
    method_whole_body: bool,
    script: &[(&str, f32)],
    duration_s: f32,
    dir: &Path,
) {
    let set = set.resampled(60.0);
    let s = set.skeleton().clone();
    let seg = if method_whole_body {
        Segmentation::whole_body(&s)
    } else {
        Segmentation::paper(&s).expect("named parts")
    };
    let config = BuildConfig { fps: 60.0, ..BuildConfig::default() };
    let range = ThresholdRange::for_data(&set, &seg, &config);
    let graphs =
        GraphBuilder::new(&set, &seg).config(config).lowest_connecting(range).build().expect("connects");
    let source_step = fastest_source_step(&set);
    let set = Arc::new(set);
    let mut character =
        Character::new(Arc::new(graphs), Arc::clone(&set), CharacterConfig::default(), script[0].0).unwrap();
    let mut recorder = Recorder::new(&s, 60.0);
    let mut expected: Vec<Vec<Affine3A>> = Vec::new();
    let frames = (duration_s * 60.0) as usize;
    let mut next = 1;
    for k in 0..frames {
        let t = k as f32 / 60.0;
        while next < script.len() && script[next].1 <= t {
            let _ = character.request(script[next].0);
            next += 1;
        }
        if k > 0 {
            character.tick(1.0 / 60.0);
        }
        recorder.push(character.pose());
        expected.push(character.pose().model_transforms().to_vec());
    }
    let clip = recorder.finish("synth").unwrap();
    let h = s.rest_height();
    // Joints above the motion root stay where the file has them.
    let fixed = world(&s, &set.clips()[0], 0);
    let bvh = dir.join("synth.bvh");
    let glb = dir.join("synth.glb");
    bpmg_core::io::bvh::write_file(&bvh, &s, &clip).unwrap();
    bpmg_core::io::gltf::write_glb_file(&glb, &s, &clip).unwrap();
    let (bs, bc) = bpmg_core::io::bvh::read_file(&bvh).unwrap();
    let (gs, gc) = bpmg_core::io::gltf::read_file(&glb).unwrap();
    assert_eq!(bs.joint(bs.root()).name, s.joint(s.root()).name, "BVH round trip keeps the motion root");
    assert_eq!(gs.joint(gs.root()).name, s.joint(s.root()).name, "glb round trip keeps the motion root");
    let mut hips_step = 0.0_f32;
    for (what, rs, rc) in [("bvh", &bs, &bc), ("glb", &gs, &gc[0])] {
        assert!(rc.frames() >= frames, "{what}: {} frames of {frames}", rc.frames());
        for (f, want) in expected.iter().enumerate() {
            let got = world(rs, rc, f);
            for (j, joint) in s.joints().iter().enumerate() {
                let r = rs.find(&joint.name).expect("same joint names");
                let target = if s.is_above_root(j) { fixed[j] } else { want[j] };
                let d = (Vec3::from(got[r].translation) - Vec3::from(target.translation)).length();
                assert!(
                    d <= 1e-3 * h,
                    "{what} frame {f} joint `{}`: {d} off ({} rest heights)",
                    joint.name,
                    d / h
                );
            }
            if f > 0 && what == "bvh" {
                let a = rs_root(rs, rc, f - 1);
                let b = rs_root(rs, rc, f);
                hips_step = hips_step.max((b - a).length());
            }
        }
    }
    assert!(
        hips_step <= 1.5 * source_step,
        "the hips step {hips_step} in a frame, the sources at most {source_step}"
    );
    eprintln!(
        "export exact; hips step at most {hips_step:.3} (sources {source_step:.3}) on rest height {h:.3}"
    );
    independent_reader(&bvh, &s, &expected, &fixed, h);
}

fn rs_root(s: &Skeleton, c: &Clip, f: usize) -> Vec3 {
    Vec3::from(world(s, c, f)[s.root()].translation)
}

/// Python's bvhio reads the exported BVH: every joint's world position at a few frames.
fn independent_reader(bvh: &Path, s: &Skeleton, expected: &[Vec<Affine3A>], fixed: &[Affine3A], h: f32) {
    let frames: Vec<usize> = (0..expected.len()).step_by((expected.len() / 7).max(1)).collect();
    let script = format!(
        "import bvhio\nroot = bvhio.readAsHierarchy({:?})\nfor f in {frames:?}:\n    root.loadPose(f)\n    for j, i, d in root.layout():\n        p = j.PositionWorld\n        print(f, j.Name, p.x, p.y, p.z)\n",
        bvh.display().to_string()
    );
    let out = std::process::Command::new("python3").arg("-c").arg(&script).output();
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    let text = match out {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).into_owned(),
        other => {
            assert!(!ci, "bvhio must be installed in CI (scripts/setup): {other:?}");
            eprintln!("notice: python3 with bvhio not available; skipping the independent reader");
            return;
        }
    };
    let mut checked = 0;
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let [f, name, x, y, z] = w[..] else { panic!("bvhio printed `{line}`") };
        let f: usize = f.parse().unwrap();
        let p = Vec3::new(x.parse().unwrap(), y.parse().unwrap(), z.parse().unwrap());
        let j = s.find(name).unwrap_or_else(|| panic!("bvhio names joint `{name}`"));
        let target = if s.is_above_root(j) { fixed[j] } else { expected[f][j] };
        let d = (p - Vec3::from(target.translation)).length();
        assert!(d <= 1e-3 * h, "bvhio frame {f} joint `{name}`: {d} off");
        checked += 1;
    }
    assert_eq!(checked, frames.len() * s.len(), "bvhio printed every joint of every frame asked");
}

#[test]
fn hand_written_layout_exports_the_world_trajectory_exactly() {
    let dir = ScratchDir::new("layout-export");
    let set = hand_made_set(&dir);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    for whole_body in [true, false] {
        let script = [("walk", 0.0), ("stroll", 1.0), ("walk", 2.5), ("stroll", 4.0)];
        check_export(set.clone(), whole_body, &script, 6.0, &out);
    }
}

#[test]
fn bandai_clips_measure_their_height_and_export_exactly() {
    let Some(dir) = bpmg_testing::bandai_dir() else { return };
    let set = MotionSet::load_dir(&dir).expect("the Bandai clips load").set;
    let s = set.skeleton();
    assert_eq!(s.joint(s.root()).name, "Hips");
    assert_eq!(s.rest_info().source, RestSource::Poses);
    // The README: bodies about 130 cm from toes to head joint in their poses.
    assert!(s.rest_height() > 120.0 && s.rest_height() < 145.0, "{:?}", s.rest_info());
    let out = ScratchDir::new("bandai-export");
    let script = [("walk", 0.0), ("run", 2.0), ("slow_walk", 5.0), ("walk", 8.0)];
    for whole_body in [true, false] {
        check_export(set.clone(), whole_body, &script, 10.0, &out);
    }
}

#[test]
fn cmu_clips_keep_their_height_and_export_exactly() {
    let Some(dir) = bpmg_testing::cmu_dir() else { return };
    let set = MotionSet::load_dir(&dir).expect("the CMU clips load").set;
    let s = set.skeleton();
    let rest = s.rest_info();
    // CMU stands in its zero pose: its height (and every figure measured with it) stays.
    assert_eq!(rest.source, RestSource::ZeroPose, "{rest:?}");
    assert_eq!(s.rest_height(), rest.zero_pose_height);
    let out = ScratchDir::new("cmu-export");
    let script = [("walk", 0.0), ("run", 2.0), ("slow_walk", 5.0), ("long_step_walk", 7.0)];
    check_export(set, false, &script, 9.0, &out);
}

/// The same motion with every world position `p` turned to `C p`, C = +90° about X (Y up
/// becomes Z up, as Blender stores it): offsets and end sites turned, local rotations
/// conjugated, the root translation turned.
fn turned_z_up(s: &Skeleton, clip: &Clip) -> (Skeleton, Clip) {
    let c = glam::Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let joints = s
        .joints()
        .iter()
        .map(|j| bpmg_core::Joint {
            offset: c * j.offset,
            end_sites: j.end_sites.iter().map(|e| c * *e).collect(),
            ..j.clone()
        })
        .collect();
    let turned = Skeleton::new(joints, s.root()).unwrap();
    let rotations = clip.all_rotations().iter().map(|q| c * *q * c.inverse()).collect();
    let root = clip.root_translations().iter().map(|t| c * *t).collect();
    let clip =
        Clip::new(&clip.name, &clip.behaviour, clip.fps(), clip.joint_count(), root, rotations, vec![])
            .unwrap();
    (turned, clip)
}

/// Writes every clip of `set` turned to Z-up into `dir`, loads the folder, and checks that it
/// is found Z-up, turned back with one note, and measures as the Y-up set does.
fn check_z_up(set: &MotionSet, dir: &Path) {
    for clip in set.clips() {
        let (s, c) = turned_z_up(set.skeleton(), clip);
        bpmg_core::io::bvh::write_file(&dir.join(format!("{}.bvh", clip.behaviour)), &s, &c).unwrap();
    }
    let loaded = MotionSet::load_dir(dir).expect("the Z-up files load");
    let notes: Vec<&str> =
        loaded.warnings.iter().map(|w| w.message.as_str()).filter(|m| m.contains("turned to Y-up")).collect();
    assert_eq!(notes.len(), 1, "one note for the set: {:?}", loaded.warnings);
    assert!(notes[0].contains("along z"), "{}", notes[0]);
    let (a, b) = (set.skeleton(), loaded.set.skeleton());
    let h = a.rest_height();
    assert!(
        (b.rest_height() - h).abs() < 1e-3 * h,
        "rest height {} after the turn, {h} before",
        b.rest_height()
    );
    assert_eq!(a.rest_info().source, b.rest_info().source);
    for (x, y) in set.clips().iter().zip(loaded.set.clips()) {
        for f in (0..x.frames()).step_by(7) {
            let (p, q) = (world(a, x, f), world(b, y, f));
            for j in (0..a.len()).filter(|&j| !a.is_above_root(j)) {
                let d = (Vec3::from(p[j].translation) - Vec3::from(q[j].translation)).length();
                assert!(d < 1e-3 * h, "clip {} frame {f} joint {j}: {d} off after the turn back", x.name);
            }
        }
    }
    // The manifest can say otherwise: read as Y-up, the lying zero pose no longer stands.
    std::fs::write(dir.join("behaviours.toml"), "up = \"y\"\n").unwrap();
    let as_is = MotionSet::load_dir(dir).unwrap();
    assert!(as_is.warnings.iter().all(|w| !w.message.contains("turned to Y-up")), "{:?}", as_is.warnings);
    std::fs::write(dir.join("behaviours.toml"), "up = \"z\"\n").unwrap();
    let told = MotionSet::load_dir(dir).unwrap();
    assert!(told.warnings.iter().any(|w| w.message.contains("manifest")), "{:?}", told.warnings);
    assert!((told.set.skeleton().rest_height() - h).abs() < 1e-3 * h);
    std::fs::write(dir.join("behaviours.toml"), "up = \"w\"\n").unwrap();
    let bad = MotionSet::load_dir(dir).unwrap_err().to_string();
    assert!(bad.contains("behaviours.toml") && bad.contains(":1"), "{bad}");
}

#[test]
fn hand_written_z_up_files_are_turned_to_y_up() {
    let dir = ScratchDir::new("layout-z-up");
    let set = hand_made_set(&dir);
    let turned = dir.join("z");
    std::fs::create_dir_all(&turned).unwrap();
    check_z_up(&set, &turned);
}

#[test]
fn cmu_clips_turned_z_up_by_code_load_as_the_originals() {
    let Some(cmu) = bpmg_testing::cmu_dir() else { return };
    let set = MotionSet::load_dir(&cmu).unwrap().set;
    let dir = ScratchDir::new("cmu-z-up");
    check_z_up(&set, &dir);
}
