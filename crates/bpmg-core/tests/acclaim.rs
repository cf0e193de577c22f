//! The ASF/AMC reader against an independent conversion: the BVH files of `../shared/mocap/cmu`
//! (cgspeed's conversion of the same subject-16 trials) hold the same world bone directions and
//! lengths on every frame, the same joint positions for the legs and the spine up to the
//! thorax, and above it positions one thorax vector lower (the conversion starts the neck and
//! the clavicles at the thorax's start, where the ASF starts them at its end; it does the same
//! to the hands and thumbs at the wrists, which moves them by one wrist vector more). Then the whole
//! `cmu16` folder loads, splits into the paper's parts, finds its feet, and round-trips through
//! BVH.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use bpmg_core::io::acclaim::{Asf, DEFAULT_AMC_FPS};
use bpmg_core::{Clip, MotionSet, Segmentation, Skeleton};
use glam::{Affine3A, Vec3};

/// BVH joint name → ASF bone name.
const NAMES: [(&str, &str); 31] = [
    ("Hips", "root"),
    ("LHipJoint", "lhipjoint"),
    ("LeftUpLeg", "lfemur"),
    ("LeftLeg", "ltibia"),
    ("LeftFoot", "lfoot"),
    ("LeftToeBase", "ltoes"),
    ("RHipJoint", "rhipjoint"),
    ("RightUpLeg", "rfemur"),
    ("RightLeg", "rtibia"),
    ("RightFoot", "rfoot"),
    ("RightToeBase", "rtoes"),
    ("LowerBack", "lowerback"),
    ("Spine", "upperback"),
    ("Spine1", "thorax"),
    ("Neck", "lowerneck"),
    ("Neck1", "upperneck"),
    ("Head", "head"),
    ("LeftShoulder", "lclavicle"),
    ("LeftArm", "lhumerus"),
    ("LeftForeArm", "lradius"),
    ("LeftHand", "lwrist"),
    ("LeftFingerBase", "lhand"),
    ("LeftHandIndex1", "lfingers"),
    ("LThumb", "lthumb"),
    ("RightShoulder", "rclavicle"),
    ("RightArm", "rhumerus"),
    ("RightForeArm", "rradius"),
    ("RightHand", "rwrist"),
    ("RightFingerBase", "rhand"),
    ("RightHandIndex1", "rfingers"),
    ("RThumb", "rthumb"),
];

/// The bones at or below the thorax, whose joints sit at the same place in both.
const SAME_PLACE: [&str; 14] = [
    "root",
    "lhipjoint",
    "lfemur",
    "ltibia",
    "lfoot",
    "ltoes",
    "rhipjoint",
    "rfemur",
    "rtibia",
    "rfoot",
    "rtoes",
    "lowerback",
    "upperback",
    "thorax",
];

/// The AMC trials and their BVH conversions.
const PAIRS: [(&str, &str); 8] = [
    ("16_15", "extra/16_15_walk.bvh"),
    ("16_16", "extra/16_16_walk.bvh"),
    ("16_21", "extra/16_21_walk.bvh"),
    ("16_33", "slow_walk.bvh"),
    ("16_34", "extra/16_34_slow_walk_stop.bvh"),
    ("16_35", "extra/16_35_run.bvh"),
    ("16_36", "run.bvh"),
    ("16_47", "walk.bvh"),
];

fn model(skeleton: &Skeleton, clip: &Clip, frame: usize) -> Vec<Affine3A> {
    let mut t = vec![Vec3::ZERO; skeleton.len()];
    clip.local_translations(skeleton, frame, &mut t);
    let mut m = vec![Affine3A::IDENTITY; skeleton.len()];
    skeleton.local_to_model(clip.rotations(frame), &t, &mut m);
    m
}

/// The angle between two vectors in degrees, in f64 through atan2 (f32's `acos` cannot resolve
/// angles below about 0.02°).
fn angle_degrees(a: Vec3, b: Vec3) -> f64 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

fn at(m: &[Affine3A], j: usize) -> Vec3 {
    Vec3::from(m[j].translation)
}

/// Each bone as a world vector, per ASF joint: to every child, and to its end sites.
fn bones(skeleton: &Skeleton, m: &[Affine3A]) -> Vec<(usize, usize, Vec3)> {
    let mut out = Vec::new();
    for (c, joint) in skeleton.joints().iter().enumerate() {
        if let Some(p) = joint.parent {
            out.push((p, c, at(m, c) - at(m, p)));
        }
        for (k, e) in joint.end_sites.iter().enumerate() {
            out.push((c, usize::MAX - k, m[c].transform_point3(*e) - at(m, c)));
        }
    }
    out
}

#[test]
fn amc_matches_the_bvh_conversions_bone_for_bone() {
    let Some(cmu) = bpmg_testing::cmu_dir() else { return };
    let asf = Asf::read_file(&cmu.join("asfamc/16.asf")).unwrap();
    let sa = asf.skeleton();
    let (mut worst_angle, mut worst_length, mut worst_same, mut worst_shift) =
        (0.0f64, 0.0f32, 0.0f32, 0.0f32);
    for (trial, bvh) in PAIRS {
        let clip = asf.read_amc(&cmu.join(format!("asfamc/{trial}.amc")), DEFAULT_AMC_FPS).unwrap();
        let (sb, cb) = bpmg_core::io::bvh::read_file(&cmu.join(bvh)).unwrap();
        assert_eq!(clip.frames(), cb.frames(), "{trial}: frames");
        assert!((clip.fps() - cb.fps()).abs() < 0.01, "{trial}: {} fps vs {}", clip.fps(), cb.fps());
        let to_bvh: Vec<usize> = sa
            .joints()
            .iter()
            .map(|j| {
                let bvh_name = NAMES.iter().find(|(_, a)| *a == j.name).unwrap().0;
                sb.joints().iter().position(|b| b.name == bvh_name).unwrap()
            })
            .collect();
        let index = |name: &str| sa.joints().iter().position(|j| j.name == name).unwrap();
        let (thorax, lowerneck) = (index("thorax"), index("lowerneck"));
        let wrists = [index("lwrist"), index("rwrist")];
        let below = |j: usize, anc: usize| {
            let mut k = Some(j);
            while let Some(x) = k {
                if sa.joints()[x].parent == Some(anc) {
                    return true;
                }
                k = sa.joints()[x].parent;
            }
            false
        };
        for f in 0..clip.frames() {
            let (ma, mb) = (model(sa, &clip, f), model(&sb, &cb, f));

            let bones_b = bones(&sb, &mb);
            for (p, c, va) in bones(sa, &ma) {
                if p == thorax || wrists.contains(&p) {
                    continue; // the conversion starts these bones' children at their start
                }
                let vb = if c > sa.len() {
                    // An end site: the BVH joint's first end site.
                    let b = to_bvh[p];
                    bones_b.iter().find(|(q, k, _)| *q == b && *k > sb.len()).map(|x| x.2)
                } else {
                    let (bp, bc) = (to_bvh[p], to_bvh[c]);
                    bones_b.iter().find(|(q, k, _)| *q == bp && *k == bc).map(|x| x.2)
                };
                let vb =
                    vb.unwrap_or_else(|| panic!("{trial}: no BVH bone for {} → {c}", sa.joints()[p].name));
                if va.length() < 1e-6 {
                    assert!(
                        vb.length() < 1e-4,
                        "{trial} frame {f}: {} has a bone in the BVH only",
                        sa.joints()[p].name
                    );
                    continue;
                }
                worst_angle = worst_angle.max(angle_degrees(va, vb));
                worst_length = worst_length.max((va.length() - vb.length()).abs());
            }
            // Above the thorax, one thorax vector; below a wrist, also that wrist's vector.
            let thorax_vector = at(&ma, lowerneck) - at(&ma, thorax);
            for (a, &b) in to_bvh.iter().enumerate() {
                let d = at(&ma, a) - at(&mb, b);
                if SAME_PLACE.contains(&sa.joints()[a].name.as_str()) {
                    worst_same = worst_same.max(d.length());
                } else {
                    let mut shift = thorax_vector;
                    for &w in &wrists {
                        if below(a, w) {
                            let child = (0..sa.len()).find(|&c| sa.joints()[c].parent == Some(w)).unwrap();
                            shift += at(&ma, child) - at(&ma, w);
                        }
                    }
                    worst_shift = worst_shift.max((d - shift).length());
                }
            }
        }
    }
    eprintln!(
        "worst: bone direction {worst_angle:.6}°, bone length {worst_length:.2e}, same place {worst_same:.2e}, above the thorax {worst_shift:.2e} (rest height {})",
        sa.rest_height()
    );
    assert!(worst_angle < 0.01, "bone directions differ by {worst_angle}°");
    assert!(worst_length < 1e-4, "bone lengths differ by {worst_length}");
    let tolerance = 1e-4 * sa.rest_height();
    assert!(worst_same < tolerance, "legs and spine {worst_same} apart");
    assert!(worst_shift < tolerance, "above the thorax {worst_shift} off one thorax vector");
}

fn positions(skeleton: &Skeleton, clip: &Clip) -> Vec<Vec3> {
    (0..clip.frames())
        .flat_map(|f| model(skeleton, clip, f).iter().map(|m| Vec3::from(m.translation)).collect::<Vec<_>>())
        .collect()
}

#[test]
fn the_turning_set_loads_splits_finds_its_feet_and_round_trips_through_bvh() {
    let Some(dir) = bpmg_testing::cmu16_dir() else { return };
    let loaded = MotionSet::load_dir(&dir).unwrap();
    let set = loaded.set;
    assert_eq!(set.clips().len(), 48);
    assert_eq!(set.behaviours(), ["walk", "fast_walk", "jog", "run", "slow_walk", "stop", "jump"]);
    assert!(set.behaviour_spec("jump").is_some_and(|s| s.one_shot));
    assert!(set.clips().iter().all(|c| c.fps() == DEFAULT_AMC_FPS));
    assert_eq!(set.clips().iter().map(Clip::frames).sum::<usize>(), 14_165);
    // The ASF says its unit (`length 0.45`: 1/0.45 inch), so lengths have metres: the subject
    // stands a plausible adult height.
    let m = set.metres_per_unit().expect("the ASF's unit");
    assert!((m - 0.0254 / 0.45).abs() < 1e-6, "{m}");
    let height = m * set.skeleton().rest_height();
    assert!((1.4..2.0).contains(&height), "{height} m");
    let seg = Segmentation::paper(set.skeleton()).unwrap();
    let part = |joint: &str| {
        let j = set.skeleton().joints().iter().position(|x| x.name == joint).unwrap();
        seg.parts()[seg.part_of(j)].name.clone()
    };
    for (joint, want) in [
        ("root", "lower_body"),
        ("lfemur", "lower_body"),
        ("rtoes", "lower_body"),
        ("lowerback", "trunk"),
        ("head", "trunk"),
        ("lclavicle", "left_arm"),
        ("lthumb", "left_arm"),
        ("rhumerus", "right_arm"),
        ("rfingers", "right_arm"),
    ] {
        assert_eq!(part(joint), want, "{joint}");
    }
    let feet = bpmg_core::contact::Feet::find(set.skeleton(), &seg).unwrap();
    let names: Vec<&str> =
        feet.legs().iter().map(|l| set.skeleton().joints()[l.ankle].name.as_str()).collect();
    assert_eq!(names.len(), 2);
    assert!(names.contains(&"lfoot") && names.contains(&"rfoot"), "{names:?}");
    // AMC → BVH → read: the same positions.
    let skeleton = set.skeleton();
    for clip in set.clips().iter().step_by(7) {
        let text = bpmg_core::io::bvh::to_string(skeleton, clip);
        let (s2, c2) = bpmg_core::io::bvh::parse(text.as_bytes(), Path::new("round.bvh")).unwrap();
        assert_eq!(c2.frames(), clip.frames());
        let worst = positions(skeleton, clip)
            .iter()
            .zip(positions(&s2, &c2))
            .map(|(a, b)| (*a - b).length())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-4 * skeleton.rest_height(), "{}: {worst}", clip.name);
    }
}

/// The skeleton of an `.amc`: the manifest's, else the folder's only `.asf`, else `NN.asf`
/// for `NN_MM.amc`; anything else is an error naming the `.amc` and the candidates. The
/// manifest's `fps` sets the AMC frame rate.
#[test]
fn a_folder_finds_the_skeleton_of_its_amc_files() {
    let Some(cmu) = bpmg_testing::cmu_dir() else { return };
    let src = cmu.join("asfamc");
    let link = |dir: &bpmg_testing::ScratchDir, from: &str, to: &str| {
        std::os::unix::fs::symlink(src.join(from), dir.join(to)).unwrap();
    };
    // The only .asf, whatever its name.
    let one = bpmg_testing::ScratchDir::new("acclaim-one-asf");
    link(&one, "16.asf", "subject.asf");
    link(&one, "16_35.amc", "16_35.amc");
    let set = MotionSet::load_dir(one.path()).unwrap().set;
    assert_eq!((set.clips().len(), set.clips()[0].fps(), set.skeleton().len()), (1, 120.0, 31));
    // Two: the one named after the subject.
    let two = bpmg_testing::ScratchDir::new("acclaim-two-asf");
    link(&two, "16.asf", "16.asf");
    link(&two, "16.asf", "other.asf");
    link(&two, "16_35.amc", "16_35.amc");
    assert_eq!(MotionSet::load_dir(two.path()).unwrap().set.clips().len(), 1);
    // Two, neither named after the subject: an error naming the .amc and both candidates.
    let none = bpmg_testing::ScratchDir::new("acclaim-no-asf");
    link(&none, "16.asf", "a.asf");
    link(&none, "16.asf", "b.asf");
    link(&none, "16_35.amc", "16_35.amc");
    let e = MotionSet::load_dir(none.path()).unwrap_err().to_string();
    assert!(e.contains("16_35.amc: no skeleton for this motion") && e.contains("a.asf, b.asf"), "{e}");
    // …which the manifest settles, with a frame rate.
    std::fs::write(none.join("behaviours.toml"), "skeleton = \"b.asf\"\nfps = 60\n").unwrap();
    let set = MotionSet::load_dir(none.path()).unwrap().set;
    assert_eq!(set.clips()[0].fps(), 60.0);
    std::fs::write(none.join("behaviours.toml"), "skeleton = \"c.asf\"\n").unwrap();
    let e = MotionSet::load_dir(none.path()).unwrap_err().to_string();
    assert!(e.contains("`c.asf` is not a file"), "{e}");
    std::fs::write(none.join("behaviours.toml"), "skeleton = \"b.asf\"\nfps = -1\n").unwrap();
    let e = MotionSet::load_dir(none.path()).unwrap_err().to_string();
    assert!(e.contains("behaviours.toml:2: fps = -1 is not a positive frame rate"), "{e}");
    // No .asf at all.
    let bare = bpmg_testing::ScratchDir::new("acclaim-bare");
    link(&bare, "16_35.amc", "16_35.amc");
    let e = MotionSet::load_dir(bare.path()).unwrap_err().to_string();
    assert!(e.contains("holds no .asf file"), "{e}");
    // An AMC beside the BVH conversions: different skeletons, an error naming both files.
    let mixed = bpmg_testing::ScratchDir::new("acclaim-mixed");
    link(&mixed, "16.asf", "16.asf");
    link(&mixed, "16_35.amc", "16_35.amc");
    std::os::unix::fs::symlink(cmu.join("run.bvh"), mixed.join("run.bvh")).unwrap();
    let e = MotionSet::load_dir(mixed.path()).unwrap_err().to_string();
    assert!(e.contains("have different skeletons"), "{e}");
}
