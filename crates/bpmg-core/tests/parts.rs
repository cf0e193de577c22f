//! Body-part segmentation: the paper's four-part split from joint names (CMU, Mixamo, Blender
//! naming), its errors, and the explicit TOML/JSON config.

use bpmg_core::parts::{
    Anchor, LEFT_ARM, LOWER_BODY, PartConfig, RIGHT_ARM, Segmentation, SegmentationConfig, SegmentationError,
    TRUNK,
};
use bpmg_core::{Joint, Skeleton};
use glam::Vec3;

/// Builds a skeleton from `(name, parent name, offset)` rows in topological order.
fn build(rows: &[(&str, &str, [f32; 3])]) -> Skeleton {
    let mut joints: Vec<Joint> = Vec::new();
    for &(name, parent, offset) in rows {
        let parent = if parent.is_empty() {
            None
        } else {
            Some(joints.iter().position(|j| j.name == parent).unwrap_or_else(|| panic!("no parent {parent}")))
        };
        joints.push(Joint::new(name, parent, Vec3::from(offset)));
    }
    Skeleton::new(joints, 0).expect("valid test skeleton")
}

/// The 31-joint CMU hierarchy of the README (subject 16's offsets), built by hand.
fn cmu_by_hand() -> Skeleton {
    build(&[
        ("Hips", "", [0.0, 0.0, 0.0]),
        ("LHipJoint", "Hips", [0.0, 0.0, 0.0]),
        ("LeftUpLeg", "LHipJoint", [1.57358, -1.76629, 0.73362]),
        ("LeftLeg", "LeftUpLeg", [2.406, -6.61045, 0.0]),
        ("LeftFoot", "LeftLeg", [2.66168, -7.31291, 0.0]),
        ("LeftToeBase", "LeftFoot", [0.2087, -0.57341, 2.12506]),
        ("RHipJoint", "Hips", [0.0, 0.0, 0.0]),
        ("RightUpLeg", "RHipJoint", [-1.49299, -1.76629, 0.73362]),
        ("RightLeg", "RightUpLeg", [-2.43663, -6.6946, 0.0]),
        ("RightFoot", "RightLeg", [-2.62959, -7.22475, 0.0]),
        ("RightToeBase", "RightFoot", [-0.25784, -0.70841, 2.21862]),
        ("LowerBack", "Hips", [0.0, 0.0, 0.0]),
        ("Spine", "LowerBack", [-0.00034, 2.12399, -0.2545]),
        ("Spine1", "Spine", [0.05594, 2.14379, -0.03318]),
        ("Neck", "Spine1", [0.0, 0.0, 0.0]),
        ("Neck1", "Neck", [-0.09835, 1.62725, 0.24211]),
        ("Head", "Neck1", [0.10849, 1.66041, -0.22648]),
        ("LeftShoulder", "Spine1", [0.0, 0.0, 0.0]),
        ("LeftArm", "LeftShoulder", [3.29108, 0.79398, -0.68179]),
        ("LeftForeArm", "LeftArm", [5.1531, 0.0, 0.0]),
        ("LeftHand", "LeftForeArm", [3.75138, 0.0, 0.0]),
        ("LeftFingerBase", "LeftHand", [0.0, 0.0, 0.0]),
        ("LeftHandIndex1", "LeftFingerBase", [0.52917, 0.0, 0.0]),
        ("LThumb", "LeftHand", [0.0, 0.0, 0.0]),
        ("RightShoulder", "Spine1", [0.0, 0.0, 0.0]),
        ("RightArm", "RightShoulder", [-3.07414, 1.06285, -0.44338]),
        ("RightForeArm", "RightArm", [-5.29613, 0.0, 0.0]),
        ("RightHand", "RightForeArm", [-3.76144, 0.0, 0.0]),
        ("RightFingerBase", "RightHand", [0.0, 0.0, 0.0]),
        ("RightHandIndex1", "RightFingerBase", [-0.74732, 0.0, 0.0]),
        ("RThumb", "RightHand", [0.0, 0.0, 0.0]),
    ])
}

fn names(skeleton: &Skeleton, joints: &[usize]) -> Vec<String> {
    joints.iter().map(|&j| skeleton.joint(j).name.clone()).collect()
}

/// Checks that part `part` of `seg` holds exactly `want` (any order).
fn check_part(skeleton: &Skeleton, seg: &Segmentation, part: &str, want: &[&str]) {
    let index = seg.part_index(part).unwrap_or_else(|| panic!("no part {part}"));
    let mut got = names(skeleton, &seg.parts()[index].joints);
    let mut want: Vec<String> = want.iter().map(|s| (*s).to_owned()).collect();
    got.sort();
    want.sort();
    assert_eq!(got, want, "joints of {part}");
}

const CMU_LOWER: &[&str] = &[
    "Hips",
    "LHipJoint",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "LeftToeBase",
    "RHipJoint",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
    "RightToeBase",
];
const CMU_TRUNK: &[&str] = &["LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head"];
const CMU_RIGHT: &[&str] = &[
    "RightShoulder",
    "RightArm",
    "RightForeArm",
    "RightHand",
    "RightFingerBase",
    "RightHandIndex1",
    "RThumb",
];
const CMU_LEFT: &[&str] =
    &["LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase", "LeftHandIndex1", "LThumb"];

/// The README's grouping, the anchors and the feature joints of a CMU skeleton.
fn check_cmu(skeleton: &Skeleton) {
    assert_eq!(skeleton.len(), 31);
    let seg = Segmentation::paper(skeleton).expect("CMU skeleton splits");
    let order: Vec<&str> = seg.parts().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(order, [LOWER_BODY, TRUNK, RIGHT_ARM, LEFT_ARM]);
    check_part(skeleton, &seg, LOWER_BODY, CMU_LOWER);
    check_part(skeleton, &seg, TRUNK, CMU_TRUNK);
    check_part(skeleton, &seg, RIGHT_ARM, CMU_RIGHT);
    check_part(skeleton, &seg, LEFT_ARM, CMU_LEFT);
    let spine1 = skeleton.find("Spine1").expect("Spine1");
    let anchors: Vec<Anchor> = seg.parts().iter().map(|p| p.anchor).collect();
    assert_eq!(anchors, [Anchor::Ground, Anchor::Root, Anchor::Joint(spine1), Anchor::Joint(spine1)]);
    for part in seg.parts() {
        let features = names(skeleton, &part.feature_joints);
        assert!(!features.is_empty(), "{} has feature joints", part.name);
        for f in &features {
            assert!(
                !f.contains("Finger") && !f.contains("Thumb") && !f.contains("Index"),
                "{f} is a feature"
            );
        }
        // Zero-offset joints duplicate their parent's position.
        for z in ["LHipJoint", "RHipJoint", "LowerBack", "Neck", "LeftShoulder", "RightShoulder"] {
            assert!(!features.iter().any(|f| f == z), "{z} is a feature of {}", part.name);
        }
    }
    let left = &seg.parts()[3];
    assert_eq!(names(skeleton, &left.feature_joints), ["LeftArm", "LeftForeArm", "LeftHand"]);
    let lower = &seg.parts()[0];
    assert_eq!(
        names(skeleton, &lower.feature_joints),
        [
            "Hips",
            "LeftUpLeg",
            "LeftLeg",
            "LeftFoot",
            "LeftToeBase",
            "RightUpLeg",
            "RightLeg",
            "RightFoot",
            "RightToeBase"
        ]
    );
    for j in 0..skeleton.len() {
        assert!(seg.parts()[seg.part_of(j)].joints.contains(&j));
    }
}

#[test]
fn cmu_hand_built_splits_into_the_paper_parts() {
    check_cmu(&cmu_by_hand());
}

#[test]
fn cmu_walk_file_splits_into_the_paper_parts() {
    let Some(dir) = bpmg_testing::cmu_dir() else { return };
    for file in ["walk.bvh", "run.bvh", "long_step_walk.bvh", "slow_walk.bvh"] {
        let (skeleton, _) = bpmg_core::io::bvh::read_file(&dir.join(file)).expect("CMU file reads");
        check_cmu(&skeleton);
        assert_eq!(skeleton.topology_difference(&cmu_by_hand()), None, "{file} is the README's hierarchy");
    }
}

/// A Mixamo rig: 52 joints with the `mixamorig:` prefix, full hands.
fn mixamo() -> Skeleton {
    let mut rows: Vec<(String, String, [f32; 3])> = Vec::new();
    let mut add = |n: &str, p: &str, o: [f32; 3]| {
        let pre = |s: &str| if s.is_empty() { String::new() } else { format!("mixamorig:{s}") };
        rows.push((pre(n), pre(p), o));
    };
    add("Hips", "", [0.0, 100.0, 0.0]);
    for (s, x) in [("Left", 1.0), ("Right", -1.0)] {
        add(&format!("{s}UpLeg"), "Hips", [9.0 * x, -6.0, 0.0]);
        add(&format!("{s}Leg"), &format!("{s}UpLeg"), [0.0, -42.0, 0.0]);
        add(&format!("{s}Foot"), &format!("{s}Leg"), [0.0, -42.0, 0.0]);
        add(&format!("{s}ToeBase"), &format!("{s}Foot"), [0.0, -8.0, 12.0]);
        add(&format!("{s}Toe_End"), &format!("{s}ToeBase"), [0.0, 0.0, 8.0]);
    }
    add("Spine", "Hips", [0.0, 10.0, 0.0]);
    add("Spine1", "Spine", [0.0, 12.0, 0.0]);
    add("Spine2", "Spine1", [0.0, 13.0, 0.0]);
    add("Neck", "Spine2", [0.0, 15.0, 0.0]);
    add("Head", "Neck", [0.0, 10.0, 0.0]);
    add("HeadTop_End", "Head", [0.0, 18.0, 0.0]);
    for (s, x) in [("Left", 1.0), ("Right", -1.0)] {
        add(&format!("{s}Shoulder"), "Spine2", [6.0 * x, 12.0, 0.0]);
        add(&format!("{s}Arm"), &format!("{s}Shoulder"), [12.0 * x, 0.0, 0.0]);
        add(&format!("{s}ForeArm"), &format!("{s}Arm"), [27.0 * x, 0.0, 0.0]);
        add(&format!("{s}Hand"), &format!("{s}ForeArm"), [27.0 * x, 0.0, 0.0]);
        for finger in ["Thumb", "Index", "Middle"] {
            let mut parent = format!("{s}Hand");
            for k in 1..=4 {
                let name = format!("{s}Hand{finger}{k}");
                add(&name, &parent, [3.0 * x, 0.0, 1.0]);
                parent = name;
            }
        }
    }
    let borrowed: Vec<(&str, &str, [f32; 3])> =
        rows.iter().map(|(a, b, o)| (a.as_str(), b.as_str(), *o)).collect();
    build(&borrowed)
}

#[test]
fn mixamo_rig_splits_into_the_paper_parts() {
    let skeleton = mixamo();
    assert!(skeleton.len() >= 20);
    let seg = Segmentation::paper(&skeleton).expect("Mixamo rig splits");
    let m = |v: &[&str]| v.iter().map(|s| format!("mixamorig:{s}")).collect::<Vec<_>>();
    let part_names = |p: &str| {
        let mut v = names(&skeleton, &seg.parts()[seg.part_index(p).expect("part")].joints);
        v.sort();
        v
    };
    let mut lower = m(&[
        "Hips",
        "LeftUpLeg",
        "LeftLeg",
        "LeftFoot",
        "LeftToeBase",
        "LeftToe_End",
        "RightUpLeg",
        "RightLeg",
        "RightFoot",
        "RightToeBase",
        "RightToe_End",
    ]);
    lower.sort();
    assert_eq!(part_names(LOWER_BODY), lower);
    let mut trunk = m(&["Spine", "Spine1", "Spine2", "Neck", "Head", "HeadTop_End"]);
    trunk.sort();
    assert_eq!(part_names(TRUNK), trunk);
    for (part, side) in [(RIGHT_ARM, "Right"), (LEFT_ARM, "Left")] {
        let joints = part_names(part);
        assert_eq!(joints.len(), 4 + 12, "{part}: {joints:?}");
        assert!(joints.iter().all(|j| j.starts_with(&format!("mixamorig:{side}"))), "{part}: {joints:?}");
        let p = &seg.parts()[seg.part_index(part).expect("arm")];
        assert_eq!(p.anchor, Anchor::Joint(skeleton.find("mixamorig:Spine2").expect("Spine2")));
        let features = names(&skeleton, &p.feature_joints);
        assert_eq!(
            features,
            [
                format!("mixamorig:{side}Shoulder"),
                format!("mixamorig:{side}Arm"),
                format!("mixamorig:{side}ForeArm"),
                format!("mixamorig:{side}Hand")
            ]
        );
    }
}

/// A Blender (Rigify-style) rig: `.L`/`.R` suffixes, lower-case names, unnamed end bones.
#[test]
fn blender_rig_splits_into_the_paper_parts() {
    let skeleton = build(&[
        ("root", "", [0.0, 0.0, 0.0]),
        ("hips", "root", [0.0, 1.0, 0.0]),
        ("thigh.L", "hips", [0.1, 0.0, 0.0]),
        ("shin.L", "thigh.L", [0.0, -0.45, 0.0]),
        ("foot.L", "shin.L", [0.0, -0.45, 0.0]),
        ("toe.L", "foot.L", [0.0, -0.08, 0.12]),
        ("Bone.001", "toe.L", [0.0, 0.0, 0.05]),
        ("thigh.R", "hips", [-0.1, 0.0, 0.0]),
        ("shin.R", "thigh.R", [0.0, -0.45, 0.0]),
        ("foot.R", "shin.R", [0.0, -0.45, 0.0]),
        ("toe.R", "foot.R", [0.0, -0.08, 0.12]),
        ("spine", "hips", [0.0, 0.1, 0.0]),
        ("spine.001", "spine", [0.0, 0.1, 0.0]),
        ("chest", "spine.001", [0.0, 0.15, 0.0]),
        ("neck", "chest", [0.0, 0.2, 0.0]),
        ("head", "neck", [0.0, 0.1, 0.0]),
        ("shoulder.L", "chest", [0.05, 0.15, 0.0]),
        ("upper_arm.L", "shoulder.L", [0.15, 0.0, 0.0]),
        ("forearm.L", "upper_arm.L", [0.28, 0.0, 0.0]),
        ("hand.L", "forearm.L", [0.26, 0.0, 0.0]),
        ("f_index.01.L", "hand.L", [0.05, 0.0, 0.02]),
        ("tip", "f_index.01.L", [0.03, 0.0, 0.0]),
        ("shoulder.R", "chest", [-0.05, 0.15, 0.0]),
        ("upper_arm.R", "shoulder.R", [-0.15, 0.0, 0.0]),
        ("forearm.R", "upper_arm.R", [-0.28, 0.0, 0.0]),
        ("hand.R", "forearm.R", [-0.26, 0.0, 0.0]),
    ]);
    let seg = Segmentation::paper(&skeleton).expect("Blender rig splits");
    check_part(
        &skeleton,
        &seg,
        LOWER_BODY,
        &[
            "root", "hips", "thigh.L", "shin.L", "foot.L", "toe.L", "Bone.001", "thigh.R", "shin.R",
            "foot.R", "toe.R",
        ],
    );
    check_part(&skeleton, &seg, TRUNK, &["spine", "spine.001", "chest", "neck", "head"]);
    check_part(
        &skeleton,
        &seg,
        LEFT_ARM,
        &["shoulder.L", "upper_arm.L", "forearm.L", "hand.L", "f_index.01.L", "tip"],
    );
    check_part(&skeleton, &seg, RIGHT_ARM, &["shoulder.R", "upper_arm.R", "forearm.R", "hand.R"]);
    let chest = skeleton.find("chest").expect("chest");
    assert_eq!(seg.parts()[2].anchor, Anchor::Joint(chest));
    assert_eq!(seg.parts()[3].anchor, Anchor::Joint(chest));
}

/// Other common namings: `_l`/`_r` suffixes (Unreal), `L`/`R` words (3ds Max Biped), side-less
/// arm names placed by their rest position.
#[test]
fn other_namings_split() {
    let unreal = build(&[
        ("pelvis", "", [0.0, 95.0, 0.0]),
        ("thigh_l", "pelvis", [10.0, 0.0, 0.0]),
        ("calf_l", "thigh_l", [0.0, -45.0, 0.0]),
        ("foot_l", "calf_l", [0.0, -45.0, 0.0]),
        ("ball_l", "foot_l", [0.0, -5.0, 12.0]),
        ("thigh_r", "pelvis", [-10.0, 0.0, 0.0]),
        ("calf_r", "thigh_r", [0.0, -45.0, 0.0]),
        ("foot_r", "calf_r", [0.0, -45.0, 0.0]),
        ("spine_01", "pelvis", [0.0, 10.0, 0.0]),
        ("spine_02", "spine_01", [0.0, 15.0, 0.0]),
        ("clavicle_l", "spine_02", [3.0, 15.0, 0.0]),
        ("upperarm_l", "clavicle_l", [14.0, 0.0, 0.0]),
        ("lowerarm_l", "upperarm_l", [28.0, 0.0, 0.0]),
        ("hand_l", "lowerarm_l", [26.0, 0.0, 0.0]),
        ("clavicle_r", "spine_02", [-3.0, 15.0, 0.0]),
        ("upperarm_r", "clavicle_r", [-14.0, 0.0, 0.0]),
        ("lowerarm_r", "upperarm_r", [-28.0, 0.0, 0.0]),
        ("hand_r", "lowerarm_r", [-26.0, 0.0, 0.0]),
        ("neck_01", "spine_02", [0.0, 20.0, 0.0]),
        ("head", "neck_01", [0.0, 10.0, 0.0]),
    ]);
    let seg = Segmentation::paper(&unreal).expect("Unreal naming splits");
    check_part(&unreal, &seg, LEFT_ARM, &["clavicle_l", "upperarm_l", "lowerarm_l", "hand_l"]);
    check_part(&unreal, &seg, RIGHT_ARM, &["clavicle_r", "upperarm_r", "lowerarm_r", "hand_r"]);
    check_part(&unreal, &seg, TRUNK, &["spine_01", "spine_02", "neck_01", "head"]);
    assert_eq!(seg.parts()[0].joints.len(), 8);

    let biped = build(&[
        ("Bip01", "", [0.0, 0.0, 0.0]),
        ("Bip01 Pelvis", "Bip01", [0.0, 95.0, 0.0]),
        ("Bip01 L Thigh", "Bip01 Pelvis", [10.0, 0.0, 0.0]),
        ("Bip01 L Calf", "Bip01 L Thigh", [0.0, -45.0, 0.0]),
        ("Bip01 R Thigh", "Bip01 Pelvis", [-10.0, 0.0, 0.0]),
        ("Bip01 R Calf", "Bip01 R Thigh", [0.0, -45.0, 0.0]),
        ("Bip01 Spine", "Bip01 Pelvis", [0.0, 10.0, 0.0]),
        ("Bip01 Neck", "Bip01 Spine", [0.0, 40.0, 0.0]),
        ("Bip01 Head", "Bip01 Neck", [0.0, 10.0, 0.0]),
        // No side in the name: placed by rest position (+X is the left of a +Z-facing rig).
        ("Shoulder", "Bip01 Neck", [15.0, 0.0, 0.0]),
        ("Elbow", "Shoulder", [28.0, 0.0, 0.0]),
        ("Bip01 R UpperArm", "Bip01 Neck", [-15.0, 0.0, 0.0]),
        ("Bip01 R Forearm", "Bip01 R UpperArm", [-28.0, 0.0, 0.0]),
    ]);
    let seg = Segmentation::paper(&biped).expect("Biped naming splits");
    check_part(
        &biped,
        &seg,
        LOWER_BODY,
        &["Bip01", "Bip01 Pelvis", "Bip01 L Thigh", "Bip01 L Calf", "Bip01 R Thigh", "Bip01 R Calf"],
    );
    check_part(&biped, &seg, LEFT_ARM, &["Shoulder", "Elbow"]);
    check_part(&biped, &seg, RIGHT_ARM, &["Bip01 R UpperArm", "Bip01 R Forearm"]);
    assert_eq!(seg.parts()[3].anchor, Anchor::Joint(biped.find("Bip01 Neck").expect("neck")));
}

#[test]
fn unknown_names_are_listed_as_unplaced() {
    let mut rows = vec![
        ("Hips", "", [0.0, 0.0, 0.0]),
        ("LeftUpLeg", "Hips", [1.0, -1.0, 0.0]),
        ("LeftLeg", "LeftUpLeg", [0.0, -7.0, 0.0]),
        ("RightUpLeg", "Hips", [-1.0, -1.0, 0.0]),
        ("RightLeg", "RightUpLeg", [0.0, -7.0, 0.0]),
        ("Spine", "Hips", [0.0, 2.0, 0.0]),
        ("Head", "Spine", [0.0, 5.0, 0.0]),
        ("LeftArm", "Spine", [2.0, 4.0, 0.0]),
        ("RightArm", "Spine", [-2.0, 4.0, 0.0]),
        // Hanging off the pelvis with names that say nothing: no part can be inferred.
        ("Gizmo", "Hips", [0.0, 0.0, 1.0]),
        ("Widget", "Gizmo", [0.0, 0.0, 1.0]),
    ];
    let err = Segmentation::paper(&build(&rows)).expect_err("unknown names");
    assert_eq!(err, SegmentationError::Unplaced { joints: vec!["Gizmo".into(), "Widget".into()] });
    assert!(err.to_string().contains("Gizmo, Widget"), "{err}");

    // The same joints below a named joint follow it.
    rows[9].1 = "Head";
    let seg = Segmentation::paper(&build(&rows)).expect("named ancestor");
    assert_eq!(seg.parts()[seg.part_of(10)].name, TRUNK);

    // Nothing recognisable at all: every joint but the root is listed.
    let anon = build(&[("a", "", [0.0; 3]), ("b", "a", [0.0, 1.0, 0.0]), ("c", "b", [0.0, 1.0, 0.0])]);
    assert_eq!(
        Segmentation::paper(&anon),
        Err(SegmentationError::Unplaced { joints: vec!["b".into(), "c".into()] })
    );
}

#[test]
fn missing_parts_are_named() {
    let no_arms = build(&[
        ("Hips", "", [0.0; 3]),
        ("LeftUpLeg", "Hips", [1.0, -1.0, 0.0]),
        ("RightUpLeg", "Hips", [-1.0, -1.0, 0.0]),
        ("Spine", "Hips", [0.0, 2.0, 0.0]),
        ("Head", "Spine", [0.0, 5.0, 0.0]),
        ("LeftArm", "Spine", [2.0, 4.0, 0.0]),
    ]);
    match Segmentation::paper(&no_arms) {
        Err(SegmentationError::BadPart { part, reason }) => {
            assert_eq!(part, RIGHT_ARM);
            assert!(reason.contains("right"), "{reason}");
        }
        other => panic!("expected a missing right arm, got {other:?}"),
    }
    let no_legs = build(&[
        ("Hips", "", [0.0; 3]),
        ("Spine", "Hips", [0.0, 2.0, 0.0]),
        ("LeftArm", "Spine", [2.0, 4.0, 0.0]),
        ("RightArm", "Spine", [-2.0, 4.0, 0.0]),
    ]);
    assert!(matches!(
        Segmentation::paper(&no_legs),
        Err(SegmentationError::BadPart { part, .. }) if part == LOWER_BODY
    ));
    let no_trunk = build(&[
        ("Hips", "", [0.0; 3]),
        ("LeftUpLeg", "Hips", [1.0, -1.0, 0.0]),
        ("LeftArm", "Hips", [2.0, 4.0, 0.0]),
        ("RightArm", "Hips", [-2.0, 4.0, 0.0]),
    ]);
    assert!(matches!(
        Segmentation::paper(&no_trunk),
        Err(SegmentationError::BadPart { part, .. }) if part == TRUNK
    ));
}

#[test]
fn overlap_names_both_parts() {
    let skeleton = cmu_by_hand();
    let mut config =
        SegmentationConfig::from_segmentation(&skeleton, &Segmentation::paper(&skeleton).expect("paper"));
    config.parts[2].joints.push("Spine1".into());
    let err = Segmentation::from_config(&skeleton, &config).expect_err("overlap");
    assert_eq!(
        err,
        SegmentationError::Overlap { joint: "Spine1".into(), first: TRUNK.into(), second: RIGHT_ARM.into() }
    );
    assert_eq!(err.to_string(), "joint `Spine1` is in both `trunk` and `right_arm`");
}

/// A fresh folder for one test, removed when the test passes.
fn temp_dir(name: &str) -> bpmg_testing::ScratchDir {
    bpmg_testing::ScratchDir::new(&format!("parts-{name}"))
}

#[test]
fn config_round_trips_through_toml_and_json() {
    let skeleton = cmu_by_hand();
    let paper = Segmentation::paper(&skeleton).expect("paper");
    let config = SegmentationConfig::from_segmentation(&skeleton, &paper);
    assert_eq!(config.parts.len(), 4);
    assert_eq!(config.parts[2].anchor, "Spine1");
    assert_eq!(config.parts[0].anchor, "ground");
    assert_eq!(config.parts[1].anchor, "root");

    let toml_text = config.to_toml().expect("toml");
    let json_text = config.to_json().expect("json");
    assert_eq!(SegmentationConfig::parse_toml(&toml_text, "t.toml").expect("parse toml"), config);
    assert_eq!(SegmentationConfig::parse_json(&json_text, "t.json").expect("parse json"), config);

    let dir = temp_dir("round-trip");
    for (file, text) in [("seg.toml", &toml_text), ("seg.JSON", &json_text)] {
        let path = dir.join(file);
        std::fs::write(&path, text).expect("write");
        let loaded = SegmentationConfig::load(&path).expect("load");
        assert_eq!(Segmentation::from_config(&skeleton, &loaded).expect("from config"), paper, "{file}");
    }
}

#[test]
fn hand_written_config_applies_defaults_and_exclusions() {
    let skeleton = cmu_by_hand();
    let text = r#"
# Two parts: legs, everything else.
[[parts]]
name = "legs"
joints = ["Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
          "RHipJoint", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"]
anchor = "ground"
exclude_from_features = ["LeftToeBase", "RightToeBase"]

[[parts]]
name = "upper"
joints = ["LowerBack", "Spine", "Spine1", "Neck", "Neck1", "Head",
          "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftFingerBase", "LeftHandIndex1", "LThumb",
          "RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightFingerBase", "RightHandIndex1", "RThumb"]
anchor = "Spine"
features = ["Head", "LeftHand", "RightHand", "LeftHandIndex1"]
"#;
    let config = SegmentationConfig::parse_toml(text, "two.toml").expect("parse");
    let seg = Segmentation::from_config(&skeleton, &config).expect("valid");
    assert_eq!(seg.len(), 2);
    let legs = &seg.parts()[0];
    assert_eq!(
        names(&skeleton, &legs.feature_joints),
        ["Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "RightUpLeg", "RightLeg", "RightFoot"]
    );
    let upper = &seg.parts()[1];
    assert_eq!(upper.anchor, Anchor::Joint(skeleton.find("Spine").expect("Spine")));
    assert_eq!(names(&skeleton, &upper.feature_joints), ["Head", "LeftHand", "LeftHandIndex1", "RightHand"]);
}

#[test]
fn bad_configs_are_rejected_with_file_and_line() {
    let skeleton = cmu_by_hand();
    let paper =
        SegmentationConfig::from_segmentation(&skeleton, &Segmentation::paper(&skeleton).expect("paper"));

    // TOML syntax error: the line is reported.
    let broken = "[[parts]]\nname = \"a\"\njoints = [\"Hips\"\nanchor = \"ground\"\n";
    match SegmentationConfig::parse_toml(broken, "bad.toml") {
        Err(SegmentationError::ConfigSyntax { path, line, .. }) => {
            assert_eq!(path, "bad.toml");
            assert!((3..=4).contains(&line), "line {line}");
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
    // Unknown field, missing field.
    let unknown_field = "[[parts]]\nname = \"a\"\njoints = []\nanchor = \"ground\"\ncolour = \"red\"\n";
    let err = SegmentationConfig::parse_toml(unknown_field, "f.toml").expect_err("unknown field");
    assert!(matches!(&err, SegmentationError::ConfigSyntax { line: 5, .. }), "{err:?}");
    assert!(err.to_string().starts_with("f.toml:5:"), "{err}");
    let missing = "[[parts]]\nname = \"a\"\njoints = []\n";
    assert!(matches!(
        SegmentationConfig::parse_toml(missing, "m.toml"),
        Err(SegmentationError::ConfigSyntax { .. })
    ));
    // JSON syntax error on line 3.
    let json = "{\n  \"parts\": [\n    {\"name\": \"a\",, }\n  ]\n}\n";
    match SegmentationConfig::parse_json(json, "bad.json") {
        Err(SegmentationError::ConfigSyntax { line, column, .. }) => {
            assert_eq!(line, 3);
            assert!(column > 0);
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }

    // Unknown joints, wherever they are named.
    let mut c = paper.clone();
    c.parts[1].joints.push("Tail".into());
    assert_eq!(
        Segmentation::from_config(&skeleton, &c),
        Err(SegmentationError::UnknownJoint { joint: "Tail".into(), part: TRUNK.into() })
    );
    let mut c = paper.clone();
    c.parts[3].anchor = "Chest".into();
    assert!(
        matches!(Segmentation::from_config(&skeleton, &c), Err(SegmentationError::UnknownJoint { joint, .. }) if joint == "Chest")
    );
    let mut c = paper.clone();
    c.parts[0].exclude_from_features.push("Toe".into());
    assert!(
        matches!(Segmentation::from_config(&skeleton, &c), Err(SegmentationError::UnknownJoint { joint, .. }) if joint == "Toe")
    );

    // A joint left out, a feature outside the part, nothing left to use as a feature.
    let mut c = paper.clone();
    c.parts[1].joints.retain(|j| j != "Head");
    c.parts[1].features = None;
    assert_eq!(
        Segmentation::from_config(&skeleton, &c),
        Err(SegmentationError::Unplaced { joints: vec!["Head".into()] })
    );
    let mut c = paper.clone();
    c.parts[1].features = Some(vec!["LeftHand".into()]);
    assert!(
        matches!(Segmentation::from_config(&skeleton, &c), Err(SegmentationError::BadPart { part, .. }) if part == TRUNK)
    );
    let mut c = paper.clone();
    c.parts[3].exclude_from_features = c.parts[3].joints.clone();
    assert!(
        matches!(Segmentation::from_config(&skeleton, &c), Err(SegmentationError::BadPart { part, .. }) if part == LEFT_ARM)
    );
    // Two parts with one name, an empty part, no parts.
    let mut c = paper.clone();
    c.parts[3].name = RIGHT_ARM.into();
    assert!(matches!(Segmentation::from_config(&skeleton, &c), Err(SegmentationError::BadPart { .. })));
    let mut c = paper.clone();
    c.parts.push(PartConfig {
        name: "empty".into(),
        joints: vec![],
        anchor: "root".into(),
        features: None,
        exclude_from_features: vec![],
    });
    assert!(
        matches!(Segmentation::from_config(&skeleton, &c), Err(SegmentationError::BadPart { part, .. }) if part == "empty")
    );
    assert!(matches!(
        Segmentation::from_config(&skeleton, &SegmentationConfig::default()),
        Err(SegmentationError::BadPart { .. })
    ));

    // Files: a missing file and a wrong extension name the file.
    let dir = temp_dir("bad-files");
    let missing = dir.join("absent.toml");
    let err = SegmentationConfig::load(&missing).expect_err("missing");
    assert!(
        matches!(&err, SegmentationError::Config { path, .. } if path.contains("absent.toml")),
        "{err:?}"
    );
    let yaml = dir.join("seg.yaml");
    std::fs::write(&yaml, "parts: []").expect("write");
    let err = SegmentationConfig::load(&yaml).expect_err("yaml");
    assert!(err.to_string().contains("seg.yaml") && err.to_string().contains(".toml"), "{err}");
    let bad = dir.join("broken.toml");
    std::fs::write(&bad, broken).expect("write");
    let err = SegmentationConfig::load(&bad).expect_err("broken");
    assert!(err.to_string().contains("broken.toml:"), "{err}");
    let binary = dir.join("binary.json");
    std::fs::write(&binary, [0xff, 0xfe, 0x00]).expect("write");
    assert!(matches!(SegmentationConfig::load(&binary), Err(SegmentationError::Config { .. })));
}

#[test]
fn whole_body_holds_every_joint() {
    let skeleton = cmu_by_hand();
    let seg = Segmentation::whole_body(&skeleton);
    assert!(seg.is_whole_body());
    assert_eq!(seg.parts()[0].joints.len(), 31);
    assert!(!seg.parts()[0].feature_joints.is_empty());
}

#[test]
fn guessed_parts_place_what_the_names_say_where_the_split_fails() {
    use bpmg_core::parts::{LEFT_ARM, LOWER_BODY, RIGHT_ARM, TRUNK};
    // No left arm and a bone the names do not place: `paper` refuses, the guess still colours.
    let skeleton = Skeleton::new(
        vec![
            Joint::new("Hips", None, Vec3::new(0.0, 1.0, 0.0)),
            Joint::new("LeftUpLeg", Some(0), Vec3::new(0.1, -0.05, 0.0)),
            Joint::new("LeftLeg", Some(1), Vec3::new(0.0, -0.45, 0.0)),
            Joint::new("Spine", Some(0), Vec3::new(0.0, 0.2, 0.0)),
            Joint::new("Head", Some(3), Vec3::new(0.0, 0.4, 0.0)),
            Joint::new("RightArm", Some(3), Vec3::new(-0.2, 0.3, 0.0)),
            Joint::new("RightHand", Some(5), Vec3::new(-0.25, 0.0, 0.0)),
            Joint::new("Bone007", Some(0), Vec3::new(0.0, 0.0, 0.2)),
        ],
        0,
    )
    .unwrap();
    assert!(Segmentation::paper(&skeleton).is_err());
    let guess = Segmentation::guess_parts(&skeleton);
    let want = [
        Some(LOWER_BODY),
        Some(LOWER_BODY),
        Some(LOWER_BODY),
        Some(TRUNK),
        Some(TRUNK),
        Some(RIGHT_ARM),
        Some(RIGHT_ARM),
        None,
    ];
    assert_eq!(guess, want);
    assert!(!guess.contains(&Some(LEFT_ARM)));
}
