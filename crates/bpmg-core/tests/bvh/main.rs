//! BVH reader and writer through the public API: the real CMU clips (skipped when absent), round
//! trips, a hand-made file with mixed channel and rotation orders, and (in `malformed`) the
//! malformed-input suite.

#![allow(clippy::unwrap_used)] // a failed unwrap is a failed test

use std::path::{Path, PathBuf};

use bpmg_core::io::bvh;
use bpmg_core::{Clip, LoadError, Skeleton};
use glam::{EulerRot, Quat, Vec3, Vec4};

mod malformed;

// ---------------------------------------------------------------------------------------------
// Helpers

fn cmu_files() -> Vec<PathBuf> {
    let Some(dir) = bpmg_testing::cmu_dir() else { return Vec::new() };
    let mut files = Vec::new();
    for d in [dir.clone(), dir.join("extra")] {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "bvh") {
                files.push(path);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 9, "expected the 4 main and 5 extra CMU clips, found {files:?}");
    files
}

/// `Frames:` and the number of non-blank motion lines, read from the text independently of the
/// parser.
fn header_frames(text: &str) -> (usize, usize) {
    let mut lines = text.lines().skip_while(|l| !l.trim_start().starts_with("Frames:"));
    let declared = lines.next().unwrap().trim().trim_start_matches("Frames:").trim().parse().unwrap();
    let motion = lines.skip(1).filter(|l| !l.trim().is_empty()).count();
    (declared, motion)
}

fn fk(skeleton: &Skeleton, clip: &Clip, frame: usize) -> Vec<Vec3> {
    let mut translations = vec![Vec3::ZERO; skeleton.len()];
    clip.local_translations(skeleton, frame, &mut translations);
    let mut out = vec![Vec3::ZERO; skeleton.len()];
    skeleton.local_to_model_positions(clip.rotations(frame), &translations, &mut out);
    out
}

fn parse_str(text: &str) -> Result<(Skeleton, Clip), LoadError> {
    bvh::parse(text.as_bytes(), Path::new("test.bvh"))
}

/// Same names, parents, motion root, offsets and end sites (within `tol`), and the same poses:
/// rotations (up to sign) and local translations within `tol` on every frame.
fn assert_same(a: (&Skeleton, &Clip), b: (&Skeleton, &Clip), tol: f32) {
    let ((sa, ca), (sb, cb)) = (a, b);
    assert_eq!(sa.len(), sb.len());
    assert_eq!(sa.root(), sb.root(), "motion root");
    for (ja, jb) in sa.joints().iter().zip(sb.joints()) {
        assert_eq!((&ja.name, ja.parent), (&jb.name, jb.parent));
        assert!(
            (ja.offset - jb.offset).abs().max_element() <= tol,
            "{}: {} vs {}",
            ja.name,
            ja.offset,
            jb.offset
        );
        assert_eq!(ja.end_sites.len(), jb.end_sites.len(), "{}", ja.name);
        for (ea, eb) in ja.end_sites.iter().zip(&jb.end_sites) {
            assert!((*ea - *eb).abs().max_element() <= tol);
        }
    }
    assert_eq!((ca.frames(), ca.joint_count()), (cb.frames(), cb.joint_count()));
    assert!((ca.fps() - cb.fps()).abs() <= 1e-4 * ca.fps(), "{} vs {}", ca.fps(), cb.fps());
    let tracks = |c: &Clip| c.translation_tracks().iter().map(|t| t.joint).collect::<Vec<_>>();
    assert_eq!(tracks(ca), tracks(cb));
    let n = sa.len();
    let (mut ta, mut tb) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
    let mut worst = 0.0_f32;
    for f in 0..ca.frames() {
        for (j, (qa, qb)) in ca.rotations(f).iter().zip(cb.rotations(f)).enumerate() {
            let qb = if qa.dot(*qb) < 0.0 { -*qb } else { *qb };
            let d = (Vec4::from(*qa) - Vec4::from(qb)).abs().max_element();
            worst = worst.max(d);
            assert!(d <= tol, "frame {f} joint {j}: {qa} vs {qb}");
        }
        ca.local_translations(sa, f, &mut ta);
        cb.local_translations(sb, f, &mut tb);
        for (j, (x, y)) in ta.iter().zip(&tb).enumerate() {
            assert!((*x - *y).abs().max_element() <= tol, "frame {f} joint {j}: {x} vs {y}");
        }
    }
    eprintln!("largest rotation component difference: {worst:e}");
}

// ---------------------------------------------------------------------------------------------
// Real CMU clips

#[test]
fn cmu_clips_match_their_headers() {
    for path in cmu_files() {
        let text = std::fs::read_to_string(&path).unwrap();
        let (declared, lines) = header_frames(&text);
        assert_eq!(declared, lines, "{}: the file itself disagrees", path.display());
        let (skeleton, clip) = bvh::read_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let stem = path.file_stem().unwrap().to_str().unwrap();
        assert_eq!((clip.name.as_str(), clip.behaviour.as_str()), (stem, stem));
        assert_eq!(skeleton.len(), 31, "{}", path.display());
        assert_eq!(clip.joint_count(), 31);
        assert_eq!(clip.frames(), declared, "{}", path.display());
        assert_eq!(clip.fps(), 120.0, "{}", path.display());
        assert_eq!(skeleton.root(), 0);
        assert_eq!(skeleton.joint(0).name, "Hips");
        assert!(clip.translation_tracks().is_empty());
        let end_sites: usize = skeleton.joints().iter().map(|j| j.end_sites.len()).sum();
        assert_eq!(end_sites, 7, "{}", path.display());
        for name in
            ["LeftToeBase", "RightToeBase", "Head", "LeftHandIndex1", "LThumb", "RightHandIndex1", "RThumb"]
        {
            let j = skeleton.find(name).unwrap();
            assert_eq!(skeleton.joint(j).end_sites.len(), 1, "{name}");
        }
        // The first motion line's first values come through unchanged.
        let first_line = text.lines().skip_while(|l| !l.starts_with("Frame Time")).nth(1).unwrap();
        let v: Vec<f32> = first_line.split_whitespace().take(3).map(|w| w.parse().unwrap()).collect();
        assert!((clip.root_translation(0) - Vec3::new(v[0], v[1], v[2])).length() < 1e-5);
    }
}

#[test]
fn cmu_forward_kinematics_stands_on_the_floor() {
    for path in cmu_files() {
        let (skeleton, clip) = bvh::read_file(&path).unwrap();
        let p = fk(&skeleton, &clip, 0);
        let at = |name: &str| p[skeleton.find(name).unwrap()];
        let floor =
            at("LeftToeBase").y.min(at("RightToeBase").y).min(at("LeftFoot").y).min(at("RightFoot").y);
        // Y is up and the floor is y = 0 in the CMU files.
        let hip_height = at("Hips").y;
        let expected = if path.file_stem().unwrap() == "long_step_walk" { 15.7 } else { 17.4 };
        assert!((hip_height - expected).abs() < 0.8, "{}: hip height {hip_height}", path.display());
        assert!((-1.0..2.0).contains(&floor), "{}: feet at y = {floor}", path.display());
        assert!(
            at("Head").y > at("Hips").y + 5.0,
            "{}: head {} hips {}",
            path.display(),
            at("Head"),
            at("Hips")
        );
        assert!(at("Neck").y > at("Spine").y && at("Spine").y > at("Hips").y);
    }
}

#[test]
fn cmu_round_trip_keeps_skeleton_and_poses() {
    for path in cmu_files() {
        let (s1, c1) = bvh::read_file(&path).unwrap();
        let text = bvh::to_string(&s1, &c1);
        let (s2, c2) = bvh::parse(text.as_bytes(), &path).unwrap_or_else(|e| panic!("{e}"));
        assert_same((&s1, &c1), (&s2, &c2), 1e-4);
        assert_eq!(s1.structure_hash(), s2.structure_hash());
        // FK agrees as well, on a few frames.
        for f in [0, c1.frames() / 2, c1.frames() - 1] {
            for (a, b) in fk(&s1, &c1, f).iter().zip(fk(&s2, &c2, f)) {
                assert!((*a - b).length() < 1e-4 * s1.rest_height(), "{a} vs {b}");
            }
        }
    }
}

#[test]
fn write_file_then_read_file() {
    let Some(dir) = bpmg_testing::cmu_dir() else { return };
    let (s1, c1) = bvh::read_file(&dir.join("run.bvh")).unwrap();
    let out = std::env::temp_dir().join(format!("bpmg-bvh-test-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let file = out.join("run_copy.bvh");
    bvh::write_file(&file, &s1, &c1).unwrap();
    let (s2, c2) = bvh::read_file(&file).unwrap();
    assert_eq!(c2.name, "run_copy");
    assert_same((&s1, &c1), (&s2, &c2), 1e-4);
    std::fs::remove_dir_all(&out).unwrap();
}

// ---------------------------------------------------------------------------------------------
// A hand-made file: a static ROOT above a moving Hips, position channels on every joint,
// XYZ / YXZ / ZYX orders, a position-only joint.

const STATIC_ROOT: &str = "HIERARCHY
ROOT joint_Root
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
\tJOINT Hips
\t{
\t\tOFFSET 0 10 0
\t\tCHANNELS 6 Zposition Xposition Yposition Yrotation Xrotation Zrotation
\t\tJOINT Spine
\t\t{
\t\t\tOFFSET 0 5 0
\t\t\tCHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
\t\t\tJOINT Head
\t\t\t{
\t\t\t\tOFFSET 0 5 0
\t\t\t\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\t\t\t\tEnd Site
\t\t\t\t{
\t\t\t\t\tOFFSET 0 2 0
\t\t\t\t}
\t\t\t}
\t\t}
\t\tJOINT LeftLeg
\t\t{
\t\t\tOFFSET 1 0 0
\t\t\tCHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation
\t\t\tJOINT LeftFoot
\t\t\t{
\t\t\t\tOFFSET 0 -9 0
\t\t\t\tCHANNELS 3 Xposition Yposition Zposition
\t\t\t\tEnd Site
\t\t\t\t{
\t\t\t\t\tOFFSET 0 0 1
\t\t\t\t}
\t\t\t}
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.0333333
";

/// Motion line `f` of [`STATIC_ROOT`], and the values it holds.
fn static_root_line(f: usize) -> String {
    let f = f as f32;
    let v: Vec<f32> = [
        // joint_Root: constant position (not its OFFSET) and a constant 10° about X.
        vec![0.5, 0.0, 0.0, 10.0, 0.0, 0.0],
        // Hips: Z X Y positions, Y X Z rotations, all moving.
        vec![2.0 * f, 0.1 * f, 10.0 + 0.2 * f, 5.0 * f, -3.0 * f, 20.0 + f],
        // Spine: constant position unlike its OFFSET, X Y Z rotations.
        vec![0.0, 5.5, 0.0, 15.0 - f, 7.0 * f, -12.0],
        // Head: moving position (a translation track), Z Y X rotations.
        vec![0.0, 5.0 + 0.1 * f, 0.0, 30.0, -f, 2.0 * f],
        // LeftLeg: constant position equal to its OFFSET.
        vec![1.0, 0.0, 0.0, -45.0 + f, 0.0, 0.0],
        // LeftFoot: position channels only, moving.
        vec![0.0, -9.0 + 0.05 * f, 0.0],
    ]
    .concat();
    v.iter().map(f32::to_string).collect::<Vec<_>>().join(" ")
}

fn static_root_file() -> String {
    let mut text = STATIC_ROOT.to_owned();
    for f in 0..3 {
        text.push_str(&static_root_line(f));
        text.push('\n');
    }
    text
}

fn euler(order: EulerRot, a: f32, b: f32, c: f32) -> Quat {
    Quat::from_euler(order, a.to_radians(), b.to_radians(), c.to_radians())
}

fn assert_quat(a: Quat, b: Quat, what: &str) {
    assert!(a.dot(b).abs() > 1.0 - 1e-6, "{what}: {a} vs {b}");
}

#[test]
fn static_root_file_picks_moving_hips_and_keeps_every_track() {
    let (s, c) = parse_str(&static_root_file()).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<&str> = s.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["joint_Root", "Hips", "Spine", "Head", "LeftLeg", "LeftFoot"]);
    let parents: Vec<Option<usize>> = s.joints().iter().map(|j| j.parent).collect();
    assert_eq!(parents, [None, Some(0), Some(1), Some(2), Some(1), Some(4)]);
    assert_eq!(s.root(), 1, "the motion root is the topmost joint that moves");
    assert_eq!(c.fps(), 30.0);
    // Constant position channels become the offset; moving joints keep the file's OFFSET.
    let offsets: Vec<Vec3> = s.joints().iter().map(|j| j.offset).collect();
    assert_eq!(
        offsets,
        [
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.0, 10.0, 0.0),
            Vec3::new(0.0, 5.5, 0.0),
            Vec3::new(0.0, 5.0, 0.0),
            Vec3::X,
            Vec3::new(0.0, -9.0, 0.0)
        ]
    );
    assert_eq!(s.joint(3).end_sites, [Vec3::new(0.0, 2.0, 0.0)]);
    assert_eq!(s.joint(5).end_sites, [Vec3::Z]);
    let tracks: Vec<usize> = c.translation_tracks().iter().map(|t| t.joint).collect();
    assert_eq!(tracks, [3, 5]);
    for f in 0..3 {
        let x = f as f32;
        assert!((c.root_translation(f) - Vec3::new(0.1 * x, 10.0 + 0.2 * x, 2.0 * x)).length() < 1e-5);
        let mut t = vec![Vec3::ZERO; 6];
        c.local_translations(&s, f, &mut t);
        assert!((t[3] - Vec3::new(0.0, 5.0 + 0.1 * x, 0.0)).length() < 1e-5);
        assert!((t[5] - Vec3::new(0.0, -9.0 + 0.05 * x, 0.0)).length() < 1e-5);
        let r = c.rotations(f);
        assert_quat(r[0], Quat::from_rotation_x(10f32.to_radians()), "joint_Root");
        assert_quat(r[1], euler(EulerRot::YXZ, 5.0 * x, -3.0 * x, 20.0 + x), "Hips YXZ");
        assert_quat(r[2], euler(EulerRot::XYZ, 15.0 - x, 7.0 * x, -12.0), "Spine XYZ");
        assert_quat(r[3], euler(EulerRot::ZYX, 30.0, -x, 2.0 * x), "Head ZYX");
        // Hand-composed: first listed is outermost.
        let hand = Quat::from_rotation_y((5.0 * x).to_radians())
            * Quat::from_rotation_x((-3.0 * x).to_radians())
            * Quat::from_rotation_z((20.0 + x).to_radians());
        assert_quat(r[1], hand, "Hips by hand");
        assert_quat(r[5], Quat::IDENTITY, "position-only LeftFoot");
    }
}

#[test]
fn static_root_file_round_trips() {
    let (s1, c1) = parse_str(&static_root_file()).unwrap();
    let text = bvh::to_string(&s1, &c1);
    // The writer's layout: 6 channels on the motion root and the tracked joints, ZYX elsewhere.
    let channel_lines: Vec<&str> =
        text.lines().filter(|l| l.trim_start().starts_with("CHANNELS")).map(str::trim).collect();
    let six = "CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation";
    let three = "CHANNELS 3 Zrotation Yrotation Xrotation";
    assert_eq!(channel_lines, [three, six, three, six, three, six]);
    let (s2, c2) = parse_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_same((&s1, &c1), (&s2, &c2), 1e-4);
}

#[test]
fn accepts_crlf_bom_names_with_colons_and_glued_braces() {
    let text = "\u{feff}HIERARCHY\r\nROOT mixamorig:Hips{\r\n OFFSET 0 0 0\r\n CHANNELS 3 Xposition Yposition Zposition\r\n JOINT Left Arm\r\n {\r\n  OFFSET 0 1 0\r\n }\r\n}\r\nMOTION\r\nFrames : 1\r\nFrame Time : 0.5\r\n1 2 3\r\n\r\n";
    let (s, c) = parse_str(text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.joint(0).name, "mixamorig:Hips");
    assert_eq!(s.joint(1).name, "Left Arm");
    assert_eq!((c.frames(), c.fps()), (1, 2.0));
    assert_eq!(c.root_translation(0), Vec3::new(1.0, 2.0, 3.0));
    // Position channels on a root that does not move: still the motion root.
    assert_eq!(s.root(), 0);
}
