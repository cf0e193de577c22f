#![allow(clippy::unwrap_used)]

use std::sync::Arc;

use glam::{Affine3A, Quat, Vec3};

use super::*;
use crate::metrics::retarget::measure_retarget;
use crate::motion::MotionSet;

fn turning() -> MotionSet {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/turning");
    MotionSet::load_dir(dir.as_ref()).unwrap().set
}

/// The generated skeleton's names in another convention (Unreal-style).
fn unreal_name(name: &str) -> String {
    let side = |s: &str| if s.starts_with("Left") { "_l" } else { "_r" };
    let base = name.trim_start_matches("Left").trim_start_matches("Right");
    let mapped = match base {
        "Hips" => return "pelvis".into(),
        "LowerBack" => return "spine_01".into(),
        "Spine" => return "spine_02".into(),
        "Spine1" => return "spine_03".into(),
        "Neck" => return "neck_01".into(),
        "Neck1" => return "neck_02".into(),
        "Head" => return "head".into(),
        "UpLeg" => "thigh",
        "Leg" => "calf",
        "Foot" => "foot",
        "ToeBase" => "ball",
        "Shoulder" => "clavicle",
        "Arm" => "upperarm",
        "ForeArm" => "lowerarm",
        "Hand" => "hand",
        _ => return format!("extra_{name}"),
    };
    format!("{mapped}{}", side(name))
}

/// A skin the tests build from a motion skeleton: other names, other proportions (thighs 10 %
/// longer, shins 5 % shorter), arms lowered into an A-pose, every joint with its own bind
/// rotation, and an armature above it rotated 90° about X and scaled by `units` (as Mixamo's
/// centimetres in a metre scene).
fn built_skin(skeleton: &crate::skeleton::Skeleton, units: f32) -> TargetSkeleton {
    let n = skeleton.len();
    let roles = Roles::find(skeleton, &RoleTable::default(), "source").unwrap();
    let mut world: Vec<Vec3> = skeleton.rest_model_positions();
    // Proportions: stretch the thigh and shrink the shin, moving everything below.
    for leg in roles.legs {
        for (top, factor) in [(leg.lower, 1.10), (leg.foot, 0.95)] {
            let parent = skeleton.parent(top).unwrap();
            let delta = (world[top] - world[parent]) * (factor - 1.0);
            for (j, w) in world.iter_mut().enumerate() {
                if skeleton.is_ancestor(top, j) || j == top {
                    *w += delta;
                }
            }
        }
    }
    // A-pose: each arm turned 40° down about the shoulder's forward axis.
    for (side, arm) in roles.arms.iter().enumerate() {
        let arm = arm.unwrap();
        let pivot = world[arm.upper];
        let turn = Quat::from_rotation_z(if side == 0 { -40f32.to_radians() } else { 40f32.to_radians() });
        for (j, w) in world.iter_mut().enumerate() {
            if skeleton.is_ancestor(arm.upper, j) && j != arm.upper {
                *w = pivot + turn * (*w - pivot);
            }
        }
    }
    let scene: Vec<Vec3> = world.iter().map(|p| *p * 0.01).collect();
    // Bind rotations: anything (they must not matter).
    let bind: Vec<Quat> =
        (0..n).map(|j| Quat::from_euler(glam::EulerRot::XYZ, j as f32 * 0.7, j as f32 * 1.3, 0.4)).collect();
    let base = Affine3A::from_scale_rotation_translation(
        Vec3::splat(units),
        Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
        Vec3::ZERO,
    );
    let world_tf: Vec<Affine3A> =
        (0..n).map(|j| Affine3A::from_rotation_translation(bind[j], scene[j])).collect();
    let joints = (0..n)
        .map(|j| {
            let parent = skeleton.parent(j).map_or(base, |p| world_tf[p]);
            let (scale, rotation, translation) =
                (parent.inverse() * world_tf[j]).to_scale_rotation_translation();
            TargetJoint {
                name: unreal_name(&skeleton.joint(j).name),
                parent: skeleton.parent(j),
                translation,
                rotation,
                scale,
                node: j,
            }
        })
        .collect();
    TargetSkeleton::new(joints, base, (0..n).collect(), Vec::new()).unwrap()
}

#[test]
fn finds_roles_in_other_conventions() {
    let motion = turning();
    let target = built_skin(motion.skeleton(), 0.01);
    let roles = Roles::find(target.proxy(), &RoleTable::default(), "target").unwrap();
    let name = |j: usize| target.joints()[j].name.as_str();
    assert_eq!(name(roles.hips), "pelvis");
    assert_eq!(
        roles.spine.iter().map(|&j| name(j)).collect::<Vec<_>>(),
        ["spine_01", "spine_02", "spine_03"]
    );
    assert_eq!(roles.neck.iter().map(|&j| name(j)).collect::<Vec<_>>(), ["neck_01", "neck_02"]);
    assert_eq!(roles.head.map(name), Some("head"));
    let l = roles.arms[0].unwrap();
    assert_eq!(
        [l.clavicle.map(name), Some(name(l.upper)), Some(name(l.lower)), Some(name(l.hand))],
        [Some("clavicle_l"), Some("upperarm_l"), Some("lowerarm_l"), Some("hand_l")]
    );
    let r = roles.legs[1];
    assert_eq!([name(r.upper), name(r.lower), name(r.foot)], ["thigh_r", "calf_r", "foot_r"]);
    assert_eq!(r.toe.map(name), Some("ball_r"));
}

#[test]
fn reads_blender_and_acclaim_names() {
    use crate::skeleton::{Joint, Skeleton};
    // Blender's `.L`/`.R` and a bare hierarchy with nothing but names to go on for the arms.
    let j = |name: &str, parent: Option<usize>, o: [f32; 3]| Joint::new(name, parent, Vec3::from(o));
    let joints = vec![
        j("hips", None, [0.0, 1.0, 0.0]),
        j("spine", Some(0), [0.0, 0.1, 0.0]),
        j("chest", Some(1), [0.0, 0.2, 0.0]),
        j("neck", Some(2), [0.0, 0.2, 0.0]),
        j("head", Some(3), [0.0, 0.1, 0.0]),
        j("shoulder.L", Some(2), [0.05, 0.15, 0.0]),
        j("upper_arm.L", Some(5), [0.1, 0.0, 0.0]),
        j("forearm.L", Some(6), [0.25, 0.0, 0.0]),
        j("hand.L", Some(7), [0.25, 0.0, 0.0]),
        j("shoulder.R", Some(2), [-0.05, 0.15, 0.0]),
        j("upper_arm.R", Some(9), [-0.1, 0.0, 0.0]),
        j("forearm.R", Some(10), [-0.25, 0.0, 0.0]),
        j("hand.R", Some(11), [-0.25, 0.0, 0.0]),
        j("thigh.L", Some(0), [0.1, -0.05, 0.0]),
        j("shin.L", Some(13), [0.0, -0.45, 0.0]),
        j("foot.L", Some(14), [0.0, -0.42, 0.0]),
        j("toe.L", Some(15), [0.0, -0.05, 0.12]),
        j("thigh.R", Some(0), [-0.1, -0.05, 0.0]),
        j("shin.R", Some(17), [0.0, -0.45, 0.0]),
        j("foot.R", Some(18), [0.0, -0.42, 0.0]),
        j("toe.R", Some(19), [0.0, -0.05, 0.12]),
    ];
    let sk = Skeleton::new(joints, 0).unwrap();
    let roles = Roles::find(&sk, &RoleTable::default(), "blender").unwrap();
    let name = |j: usize| sk.joint(j).name.as_str();
    assert_eq!(name(roles.arms[0].unwrap().hand), "hand.L");
    assert_eq!(name(roles.arms[1].unwrap().upper), "upper_arm.R");
    assert_eq!(roles.arms[1].unwrap().clavicle.map(name), Some("shoulder.R"));
    assert_eq!(name(roles.legs[0].upper), "thigh.L");
    assert_eq!(name(roles.legs[1].foot), "foot.R");
    assert_eq!(roles.spine.iter().map(|&j| name(j)).collect::<Vec<_>>(), ["spine", "chest"]);
    assert_eq!(roles.head.map(name), Some("head"));
}

#[test]
fn retargets_onto_a_skin_of_other_names_proportions_rest_and_units() {
    let motion = turning().resampled(60.0);
    for units in [0.01, 1.0] {
        let target = built_skin(motion.skeleton(), units);
        let map = Arc::new(
            RetargetMap::new(&motion, target, &RoleTable::default(), &RoleTable::default()).unwrap(),
        );
        let q = measure_retarget(&motion, &map, RetargetConfig::default());
        assert!(q.direction_median <= 2.0 && q.direction_p99 <= 8.0, "{q:?}");
        // Toe heights in centimetres: the skin's scene is the source's units times 0.01.
        let cm = 0.01 / (motion.metres_per_unit_or_assumed().0 / 0.01);
        assert!(q.toe_mean.abs() <= 1.5 * cm && q.toe_min >= -3.0 * cm, "{q:?} (1 cm = {cm})");
        assert!(q.skate <= q.source_skate * 1.1, "{q:?}");
        assert!(q.root_path_error <= 0.01, "{q:?}");
        assert_eq!(q.pops, 0, "{q:?}");
        // The motion crosses the scene at the source's pace, scaled: 0.01 (positions ×0.01) × the
        // legs' ratio (thighs +10 %, shins −5 %).
        assert!((map.scale() / 0.01 - 1.0).abs() < 0.05, "{}", map.scale());
    }
}

#[test]
fn without_foot_locks_limbs_copy_the_source_exactly() {
    let motion = turning();
    let map = Arc::new(
        RetargetMap::new(
            &motion,
            built_skin(motion.skeleton(), 0.01),
            &RoleTable::default(),
            &RoleTable::default(),
        )
        .unwrap(),
    );
    let q = measure_retarget(&motion, &map, RetargetConfig { foot_lock: false, ..RetargetConfig::default() });
    assert!(q.direction_max < 0.1, "{q:?}");
}

#[test]
fn the_same_skeleton_maps_onto_itself() {
    let motion = turning();
    let target = TargetSkeleton::from_skeleton(motion.skeleton()).unwrap();
    let map =
        Arc::new(RetargetMap::new(&motion, target, &RoleTable::default(), &RoleTable::default()).unwrap());
    assert!((map.scale() - 1.0).abs() < 1e-4, "{}", map.scale());
    let sk = motion.skeleton();
    let n = sk.len();
    let (mut rot, mut tr, mut model) =
        (vec![Quat::IDENTITY; n], vec![Vec3::ZERO; n], vec![Affine3A::IDENTITY; n]);
    let mut r =
        Retargeter::new(Arc::clone(&map), RetargetConfig { foot_lock: false, ..RetargetConfig::default() });
    let clip = &motion.clips()[0];
    let (mut shape, mut path) = (0.0f32, 0.0f32);
    let hips = map.source_roles().hips;
    for f in 0..clip.frames() {
        clip.sample(sk, f as f32, &mut rot, &mut tr);
        sk.local_to_model(&rot, &tr, &mut model);
        let out = r.apply(&model, 1.0 / clip.fps());
        let at = |m: &[Affine3A], j: usize| Vec3::from(m[j].translation);
        // The pose about the hips is the source's; the hips go where the source's go, on the
        // floor the rest pose stands on.
        for j in 0..n {
            // Joints whose translation the clip animates keep the target's own bone lengths.
            let stretched = clip.translation_tracks().iter().any(|t| t.joint == j);
            if map.is_driven(j) && !stretched {
                shape =
                    shape.max(((at(out, j) - at(out, hips)) - (at(&model, j) - at(&model, hips))).length());
            }
        }
        let d = at(out, hips) - at(&model, hips);
        path = path.max(Vec3::new(d.x, 0.0, d.z).length());
    }
    assert!(shape < 1e-3 * sk.rest_height(), "{shape}");
    assert!(path < 1e-3 * sk.rest_height(), "{path}");
}

#[test]
fn a_table_overrides_and_checks_roles() {
    let motion = turning();
    let target = built_skin(motion.skeleton(), 0.01);
    let table = RoleTable::from_toml(
        "left_hand = \"lowerarm_l\"\nleft_lower_arm = \"upperarm_l\"\nleft_upper_arm = \"clavicle_l\"\n",
        "roles.toml",
    )
    .unwrap();
    let roles = Roles::find(target.proxy(), &table, "target").unwrap();
    assert_eq!(target.joints()[roles.arms[0].unwrap().hand].name, "lowerarm_l");
    let missing = RoleTable::from_toml("left_hand = \"hand_left\"\n", "roles.toml").unwrap();
    let err = Roles::find(target.proxy(), &missing, "the target skeleton").unwrap_err().to_string();
    assert!(
        err.contains("`hand_left`") && err.contains("left_hand") && err.contains("the target skeleton"),
        "{err}"
    );
    let unknown = RoleTable::from_toml("left_wing = \"hand_l\"\n", "roles.toml").unwrap();
    let err = Roles::find(target.proxy(), &unknown, "t").unwrap_err().to_string();
    assert!(err.contains("left_wing") && err.contains("not a role"), "{err}");
    let upside =
        RoleTable::from_toml("left_lower_leg = \"thigh_l\"\nleft_upper_leg = \"calf_l\"\n", "roles.toml")
            .unwrap();
    let err = Roles::find(target.proxy(), &upside, "t").unwrap_err().to_string();
    assert!(err.contains("not below"), "{err}");
    let bad = RoleTable::from_toml("left_hand = 3\n", "roles.toml").unwrap_err().to_string();
    assert!(bad.starts_with("roles.toml:1:"), "{bad}");
}

#[test]
fn a_skeleton_without_legs_is_refused() {
    use crate::skeleton::{Joint, Skeleton};
    let joints = vec![
        Joint::new("root", None, Vec3::ZERO),
        Joint::new("spine", Some(0), Vec3::Y),
        Joint::new("neck", Some(1), Vec3::Y),
        Joint::new("head", Some(2), Vec3::Y * 0.3),
    ];
    let sk = Skeleton::new(joints, 0).unwrap();
    let target = TargetSkeleton::from_skeleton(&sk).unwrap();
    let err = RetargetMap::new(&turning(), target, &RoleTable::default(), &RoleTable::default()).unwrap_err();
    assert!(err.to_string().contains("no recognisable left and right legs"), "{err}");
}

#[test]
fn bad_target_skeletons_are_refused() {
    let j = |name: &str, parent: Option<usize>| TargetJoint::new(name, parent, Vec3::Y, Quat::IDENTITY);
    assert!(TargetSkeleton::new(vec![], Affine3A::IDENTITY, vec![], vec![]).is_err());
    assert!(
        TargetSkeleton::new(vec![j("a", None), j("b", Some(1))], Affine3A::IDENTITY, vec![], vec![]).is_err()
    );
    assert!(TargetSkeleton::new(vec![j("a", None)], Affine3A::IDENTITY, vec![0, 0], vec![]).is_err());
    assert!(
        TargetSkeleton::new(vec![j("a", None)], Affine3A::IDENTITY, vec![0], vec![glam::Mat4::IDENTITY; 2])
            .is_err()
    );
    let mut degenerate = j("a", None);
    degenerate.scale = Vec3::ZERO;
    assert!(TargetSkeleton::new(vec![degenerate], Affine3A::IDENTITY, vec![0], vec![]).is_err());
}

#[test]
fn skin_matrices_are_identity_in_the_bind_pose() {
    let motion = turning();
    let target = built_skin(motion.skeleton(), 0.01);
    let skin = target.skin_joints().len();
    let map =
        Arc::new(RetargetMap::new(&motion, target, &RoleTable::default(), &RoleTable::default()).unwrap());
    let r = Retargeter::new(map, RetargetConfig::default());
    let mut m = vec![glam::Mat4::ZERO; skin];
    r.skin_matrices(&mut m);
    for x in m {
        assert!(x.abs_diff_eq(glam::Mat4::IDENTITY, 1e-4), "{x}");
    }
}

#[test]
fn bad_source_poses_leave_the_pose_alone() {
    let motion = turning();
    let map = Arc::new(
        RetargetMap::new(
            &motion,
            built_skin(motion.skeleton(), 0.01),
            &RoleTable::default(),
            &RoleTable::default(),
        )
        .unwrap(),
    );
    let mut r = Retargeter::new(map, RetargetConfig::default());
    let before = r.world().to_vec();
    assert_eq!(r.apply(&[Affine3A::IDENTITY; 3], 0.016), before.as_slice());
    let mut nan = motion.skeleton().rest_model_transforms();
    nan[0].translation.x = f32::NAN;
    assert_eq!(r.apply(&nan, 0.016), before.as_slice());
}
