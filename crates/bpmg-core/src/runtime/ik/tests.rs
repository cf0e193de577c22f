use super::*;
use crate::generate::rng::SplitMix64 as Rng;
use crate::skeleton::Joint;

fn random_vec(rng: &mut Rng, scale: f32) -> Vec3 {
    Vec3::new(rng.symmetric(), rng.symmetric(), rng.symmetric()) * scale
}

/// Applies a solution to the three points the way the pose does.
fn moved(hip: Vec3, knee: Vec3, ankle: Vec3, s: &TwoBone) -> (Vec3, Vec3) {
    let k = hip + s.hip * (knee - hip);
    let a = k + s.knee * (s.hip * (ankle - knee));
    (k, a)
}

/// A random leg (bone lengths 0.2–1.2) bent somewhere, and a pole.
fn random_leg(rng: &mut Rng) -> (Vec3, Vec3, Vec3, Vec3) {
    let hip = random_vec(rng, 2.0);
    let l1 = 0.2 + rng.unit();
    let l2 = 0.2 + rng.unit();
    let knee = hip + random_vec(rng, 1.0).normalize_or(Vec3::NEG_Y) * l1;
    let ankle = knee + random_vec(rng, 1.0).normalize_or(Vec3::NEG_Y) * l2;
    (hip, knee, ankle, random_vec(rng, 1.0))
}

#[test]
fn renormalising_brings_near_unit_quaternions_to_unit_length() {
    let mut rng = Rng::new(9);
    for _ in 0..10_000 {
        let q = Quat::from_scaled_axis(random_vec(&mut rng, 3.0));
        // Off by up to the branch's limit, and far off (the full normalisation).
        for scale in [1.0 + 4e-4 * rng.symmetric(), 1.0 + 0.3 * rng.unit(), 0.01] {
            let r = renormalized(q * scale);
            assert!((r.length() - 1.0).abs() < 1e-6, "{scale}: {}", r.length());
            assert!(r.dot(q) > 1.0 - 1e-6);
        }
    }
}

#[test]
fn a_turn_from_cosine_and_sine_is_the_axis_angle_rotation() {
    let mut rng = Rng::new(10);
    for k in 0..20_000 {
        let axis = random_vec(&mut rng, 1.0).normalize_or(Vec3::X);
        // Angles over the whole circle, and the half turn itself.
        let angle = if k == 0 { std::f32::consts::PI } else { std::f32::consts::PI * rng.symmetric() };
        let q = turn_about(axis.into(), angle.cos(), angle.sin());
        let reference = Quat::from_axis_angle(axis, angle);
        let diff = (q * reference.conjugate()).normalize();
        assert!(diff.w.abs() > 1.0 - 1e-6, "angle {angle}: {q} against {reference}");
        assert!((q.length() - 1.0).abs() < 1e-5);
    }
}

#[test]
fn reaches_reachable_targets() {
    let mut rng = Rng::new(11);
    let config = TwoBoneConfig::default();
    let mut worst = 0.0f32;
    for _ in 0..20_000 {
        let (hip, knee, ankle, pole) = random_leg(&mut rng);
        let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
        let lo = (l1 - l2).abs() * 1.001 + 1e-3;
        let hi = (l1 + l2) * (1.0 - config.softness);
        let dist = lo + (hi - lo) * rng.unit();
        let target = hip + random_vec(&mut rng, 1.0).normalize_or(Vec3::X) * dist;
        let s = solve(hip, knee, ankle, target, pole, config);
        let (k, a) = moved(hip, knee, ankle, &s);
        let err = (a - target).length();
        worst = worst.max(err);
        assert!(err < 1e-4, "missed by {err}");
        assert!(s.reached);
        assert!(((k - hip).length() - l1).abs() < 1e-4 && ((a - k).length() - l2).abs() < 1e-4);
        assert!((s.ankle - a).length() < 1e-4);
    }
    eprintln!("two-bone IK: worst miss over 20000 reachable targets {worst:.2e}");
}

#[test]
fn knee_bends_toward_the_pole() {
    let mut rng = Rng::new(12);
    for _ in 0..5_000 {
        let (hip, knee, ankle, pole) = random_leg(&mut rng);
        let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
        let dist = (l1 - l2).abs() + 0.2 * (l1 + l2 - (l1 - l2).abs()) * (1.0 + 3.0 * rng.unit());
        let target = hip + random_vec(&mut rng, 1.0).normalize_or(Vec3::X) * dist;
        let u = (target - hip).normalize();
        if (pole - u * pole.dot(u)).length() < 1e-2 {
            continue;
        }
        let s = solve(hip, knee, ankle, target, pole, TwoBoneConfig::default());
        let (k, _) = moved(hip, knee, ankle, &s);
        let off = (k - hip) - u * (k - hip).dot(u);
        assert!(off.dot(pole) > 0.0, "knee offset {off} against pole {pole}");
    }
}

#[test]
fn knee_stays_a_hinge() {
    // The shin turns about the bend axis only: the knee's relative rotation changes about the
    // thigh-frame axis that was the bend normal.
    let mut rng = Rng::new(13);
    for _ in 0..2_000 {
        let (hip, knee, ankle, _) = random_leg(&mut rng);
        let normal = (knee - hip).cross(ankle - knee).normalize();
        let target = hip + (ankle - hip) * (0.6 + 0.3 * rng.unit()) + random_vec(&mut rng, 0.1);
        let pole = leg_pole(hip, knee, ankle, Vec3::Z);
        let s = solve(hip, knee, ankle, target, pole, TwoBoneConfig::default());
        // Relative shin rotation change (in the hip-turned frame) is about hip·normal.
        let (axis, angle) = s.knee.to_axis_angle();
        let hinge = s.hip * normal;
        if angle.abs() > 1e-3 && (std::f32::consts::TAU - angle).abs() > 1e-3 {
            assert!(axis.cross(hinge).length() < 1e-3, "knee turned about {axis}, hinge {hinge}");
        }
    }
}

#[test]
fn current_ankle_as_target_changes_nothing() {
    let mut rng = Rng::new(14);
    for _ in 0..2_000 {
        let (hip, knee, ankle, _) = random_leg(&mut rng);
        let total = (knee - hip).length() + (ankle - knee).length();
        let axis = (ankle - hip).normalize();
        let bend = ((knee - hip) - axis * (knee - hip).dot(axis)).length();
        if (ankle - hip).length() > 0.97 * total || bend < STRAIGHT_BEND * total {
            // Inside the soft limit the ankle is pulled in a little; a straight leg swings to
            // the forward direction.
            continue;
        }
        let s = solve(hip, knee, ankle, ankle, leg_pole(hip, knee, ankle, Vec3::Z), TwoBoneConfig::default());
        let (k, a) = moved(hip, knee, ankle, &s);
        assert!((k - knee).length() < 1e-4 && (a - ankle).length() < 1e-4, "{k} {knee} / {a} {ankle}");
    }
}

#[test]
fn unreachable_targets_clamp_without_nan() {
    let mut rng = Rng::new(15);
    for _ in 0..5_000 {
        let (hip, knee, ankle, pole) = random_leg(&mut rng);
        let (l1, l2) = ((knee - hip).length(), (ankle - knee).length());
        let dir = random_vec(&mut rng, 1.0).normalize_or(Vec3::X);
        let far = hip + dir * (l1 + l2) * (1.0 + 10.0 * rng.unit());
        let s = solve(hip, knee, ankle, far, pole, TwoBoneConfig::default());
        let (k, a) = moved(hip, knee, ankle, &s);
        assert!(k.is_finite() && a.is_finite() && s.hip.is_finite() && s.knee.is_finite());
        // Straightened toward the target, short of full extension.
        assert!((a - hip).normalize().dot(dir) > 1.0 - 1e-4);
        let reach = (a - hip).length();
        // Short of full extension (for far targets by less than f32 resolves).
        assert!(
            reach <= (l1 + l2) * (1.0 + 1e-6) && reach > (l1 + l2) * 0.98,
            "reach {reach} of {}",
            l1 + l2
        );
        assert!(!s.reached);
        // Too near: the leg folds as far as it can, toward the target.
        let near = hip + dir * (l1 - l2).abs() * 0.5 * rng.unit();
        let s = solve(hip, knee, ankle, near, pole, TwoBoneConfig::default());
        let (k, a) = moved(hip, knee, ankle, &s);
        assert!(k.is_finite() && a.is_finite());
        assert!(((a - hip).length() - (l1 - l2).abs()).abs() < 1e-3);
    }
}

#[test]
fn degenerate_input_is_finite() {
    let o = Vec3::ZERO;
    let y = Vec3::NEG_Y;
    let cases = [
        // Zero-length thigh, shin, both.
        (o, o, y, Vec3::new(1.0, 0.0, 0.0), Vec3::Z),
        (o, y, y, Vec3::new(1.0, 0.0, 0.0), Vec3::Z),
        (o, o, o, Vec3::new(1.0, 0.0, 0.0), Vec3::Z),
        // Target at the hip.
        (o, y, 2.0 * y, o, Vec3::Z),
        // Straight leg, pole along the leg, target along the leg.
        (o, y, 2.0 * y, 1.5 * y, y),
        (o, y, 2.0 * y, 3.0 * y, Vec3::ZERO),
        // Folded leg (ankle at hip).
        (o, y, o, Vec3::X, Vec3::Z),
        // Non-finite.
        (o, y, 2.0 * y, Vec3::NAN, Vec3::Z),
        (o, y, 2.0 * y, Vec3::X, Vec3::NAN),
        (o, y, 2.0 * y, Vec3::splat(f32::INFINITY), Vec3::Z),
    ];
    for (hip, knee, ankle, target, pole) in cases {
        let s = solve(hip, knee, ankle, target, pole, TwoBoneConfig::default());
        assert!(
            s.hip.is_finite() && s.knee.is_finite() && s.ankle.is_finite(),
            "{hip} {knee} {ankle} {target}"
        );
        assert!((s.hip.length() - 1.0).abs() < 1e-4 && (s.knee.length() - 1.0).abs() < 1e-4);
        let p = leg_pole(hip, knee, ankle, Vec3::Z);
        assert!(p.is_finite());
    }
    // A straight leg bends toward the pole.
    let s = solve(o, y, 2.0 * y, 1.5 * y, Vec3::Z, TwoBoneConfig::default());
    let (k, a) = moved(o, y, 2.0 * y, &s);
    assert!(k.z > 0.1 && (a - 1.5 * y).length() < 1e-4, "{k} {a}");
    // One zero-length bone: the other aims at the target.
    let s = solve(o, o, y, Vec3::X * 3.0, Vec3::Z, TwoBoneConfig::default());
    assert!((s.ankle - Vec3::X).length() < 1e-5);
}

#[test]
fn soft_extension_is_continuous() {
    // Knee angle as the target moves out through the soft limit and past full extension: no
    // step anywhere, and the slope stays bounded.
    let (hip, knee, ankle) = (Vec3::ZERO, Vec3::new(0.0, -1.0, 0.1), Vec3::new(0.0, -2.0, 0.0));
    let config = TwoBoneConfig::default();
    let total = (knee - hip).length() + (ankle - knee).length();
    let steps = 20_000;
    let mut prev: Option<f32> = None;
    let mut max_step = 0.0f32;
    for i in 0..=steps {
        let d = total * (0.9 + 0.3 * i as f32 / steps as f32);
        let target = Vec3::new(0.0, -d, 0.0);
        let s = solve(hip, knee, ankle, target, Vec3::Z, config);
        let (k, a) = moved(hip, knee, ankle, &s);
        let angle = (k - hip).angle_between(a - k);
        assert!(angle.is_finite() && angle > 0.0, "knee straight at {d}");
        if let Some(p) = prev {
            max_step = max_step.max((angle - p).abs());
        }
        prev = Some(angle);
    }
    // 0.3 leg lengths in 20000 steps: a continuous angle moves by well under a degree a step.
    assert!(max_step < 2e-3, "knee angle jumped by {max_step} rad");
    // soft_reach itself: continuous and C¹ at the start of the soft zone.
    let (limit, soft) = (2.0, 0.04);
    let start = limit - soft;
    assert!((soft_reach(start, limit, soft) - start).abs() < 1e-6);
    let slope = (soft_reach(start + 1e-3, limit, soft) - soft_reach(start, limit, soft)) / 1e-3;
    assert!((slope - 1.0).abs() < 0.03, "slope {slope}");
    assert!(soft_reach(limit, limit, soft) < limit && soft_reach(100.0, limit, soft) <= limit);
}

#[test]
fn apply_moves_the_posed_ankle_onto_the_target() {
    // A small skeleton: root, a zero-offset pelvis-side joint, hip, knee, ankle, toe.
    let joints = vec![
        Joint::new("Hips", None, Vec3::ZERO),
        Joint::new("LHipJoint", Some(0), Vec3::ZERO),
        Joint::new("LeftUpLeg", Some(1), Vec3::new(1.0, -1.0, 0.5)),
        Joint::new("LeftLeg", Some(2), Vec3::new(0.5, -7.0, 0.0)),
        Joint::new("LeftFoot", Some(3), Vec3::new(0.5, -7.5, 0.0)),
        Joint::new("LeftToeBase", Some(4), Vec3::new(0.0, -0.6, 2.0)),
        Joint::new("Spine", Some(0), Vec3::new(0.0, 3.0, 0.0)),
    ];
    let skeleton = Skeleton::new(joints, 0).unwrap();
    let mut rng = Rng::new(16);
    let subtree = [2, 3, 4, 5];
    let chain = Chain { hip: 2, knee: 3, ankle: 4, toe: None, subtree: &subtree };
    for _ in 0..500 {
        let mut rot: Vec<Quat> =
            (0..7).map(|_| Quat::from_scaled_axis(random_vec(&mut rng, 0.6)).normalize()).collect();
        let mut tr = skeleton.rest_translations();
        tr[0] = random_vec(&mut rng, 5.0);
        let world =
            Affine3A::from_rotation_translation(Quat::from_rotation_y(rng.symmetric() * 3.0), Vec3::X);
        let mut model = vec![Affine3A::IDENTITY; 7];
        skeleton.local_to_model(&rot, &tr, &mut model);
        for m in &mut model {
            *m = world * *m;
        }
        let ankle_before = Vec3::from(model[4].translation);
        let target = ankle_before + random_vec(&mut rng, 3.0);
        let foot_rot = rotation_of(&model[4]);
        let s = solve_pose(&model, chain, target, Vec3::Z, TwoBoneConfig::default());
        apply(&skeleton, chain, &s, Some(foot_rot), &mut rot, &tr, &mut model);
        // The model transforms are FK of the new local rotations.
        let mut check = vec![Affine3A::IDENTITY; 7];
        skeleton.local_to_model(&rot, &tr, &mut check);
        for (a, b) in model.iter().zip(&check) {
            let b = world * *b;
            assert!((Vec3::from(a.translation) - Vec3::from(b.translation)).length() < 1e-4);
        }
        let ankle = Vec3::from(model[4].translation);
        assert!((ankle - s.ankle).length() < 1e-4);
        if s.reached {
            assert!((ankle - target).length() < 1e-4, "{ankle} vs {target}");
        }
        assert!(rotation_of(&model[4]).dot(foot_rot).abs() > 1.0 - 1e-5, "foot rotation kept");
        assert!(rot.iter().all(|q| q.is_finite()));
    }
    // Out-of-range indices: nothing happens, no panic.
    let bad = Chain { hip: 2, knee: 3, ankle: 99, toe: None, subtree: &subtree };
    let mut rot = vec![Quat::IDENTITY; 7];
    let mut model = vec![Affine3A::IDENTITY; 7];
    let s = solve_pose(&model, bad, Vec3::ONE, Vec3::Z, TwoBoneConfig::default());
    apply(&skeleton, bad, &s, None, &mut rot, &skeleton.rest_translations(), &mut model);
    assert!(rot.iter().all(|q| *q == Quat::IDENTITY));
}

#[test]
fn the_rig_writes_what_the_reference_apply_writes() {
    // A leg with a twist joint between hip and knee and a toe with an end, under a static
    // top and the hips, so the rig's chain above the hip and its parents inside the subtree
    // are both exercised.
    let joints = vec![
        Joint::new("Top", None, Vec3::ZERO),
        Joint::new("Hips", Some(0), Vec3::new(0.0, 9.0, 0.0)),
        Joint::new("LHipJoint", Some(1), Vec3::new(0.5, -0.3, 0.0)),
        Joint::new("LeftUpLeg", Some(2), Vec3::new(1.0, -1.0, 0.5)),
        Joint::new("LeftUpLegTwist", Some(3), Vec3::new(0.2, -3.0, 0.0)),
        Joint::new("LeftLeg", Some(4), Vec3::new(0.3, -4.0, 0.0)),
        Joint::new("LeftFoot", Some(5), Vec3::new(0.5, -7.5, 0.0)),
        Joint::new("LeftToeBase", Some(6), Vec3::new(0.0, -0.6, 2.0)),
        Joint::new("LeftToeEnd", Some(7), Vec3::new(0.0, 0.0, 0.8)),
        Joint::new("Spine", Some(1), Vec3::new(0.0, 3.0, 0.0)),
    ];
    let n = joints.len();
    let skeleton = Skeleton::new(joints, 1).unwrap();
    let subtree = [3, 4, 5, 6, 7, 8];
    let chain = Chain { hip: 3, knee: 5, ankle: 6, toe: Some(7), subtree: &subtree };
    let rig = Rig::new(&skeleton, chain).expect("a rig");
    assert_eq!(rig.span(), Some((3, 9)));
    let mut rng = Rng::new(17);
    for case in 0..500 {
        let rot: Vec<Quat> =
            (0..n).map(|_| Quat::from_scaled_axis(random_vec(&mut rng, 0.8)).normalize()).collect();
        let mut tr = skeleton.rest_translations();
        tr[1] = random_vec(&mut rng, 5.0);
        let world_rotation = Quat::from_rotation_y(rng.symmetric() * 3.0);
        let world = Affine3A::from_rotation_translation(world_rotation, random_vec(&mut rng, 4.0));
        let mut model = vec![Affine3A::IDENTITY; n];
        skeleton.local_to_model(&rot, &tr, &mut model);
        for m in &mut model {
            *m = world * *m;
        }
        let target = Vec3::from(model[6].translation) + random_vec(&mut rng, 3.0);
        let s = solve_pose(&model, chain, target, Vec3::Z, TwoBoneConfig::default());
        let foot = (case % 3 != 0).then(|| Quat::from_scaled_axis(random_vec(&mut rng, 2.0)).normalize());
        let before = RigPose::of(&rig, world_rotation, &rot);
        assert!(before.foot().dot(rotation_of(&model[6])).abs() > 1.0 - 1e-5, "the rig's foot rotation");
        let (mut rot_ref, mut model_ref) = (rot.clone(), model.clone());
        apply(&skeleton, chain, &s, foot, &mut rot_ref, &tr, &mut model_ref);
        let (mut rot_rig, mut model_rig) = (rot.clone(), model.clone());
        apply_rig(&rig, &before, &s, foot, &mut rot_rig, &tr, &mut model_rig);
        for j in 0..n {
            assert!(
                rot_ref[j].dot(rot_rig[j]).abs() > 1.0 - 1e-5,
                "case {case} joint {j}: {} vs {}",
                rot_ref[j],
                rot_rig[j]
            );
            let d = (Vec3::from(model_ref[j].translation) - Vec3::from(model_rig[j].translation)).length();
            assert!(d < 1e-4, "case {case} joint {j}: {d}");
        }
        // A leg that forward kinematics left out (its transforms stale): the posed rig finds
        // its joints where the full pose has them, and writes the same leg.
        let mut stale = model.clone();
        for &j in &subtree {
            stale[j] = Affine3A::from_translation(Vec3::splat(1e3));
        }
        let posed = RigPose::posed(&rig, world_rotation, &rot, &tr, &stale);
        let (hip, knee, ankle, toe) = posed.leg_positions(&rig);
        let toe = toe.expect("a toe");
        for (got, j) in [(hip, 3), (knee, 5), (ankle, 6), (toe, 7)] {
            let d = (got - Vec3::from(model[j].translation)).length();
            assert!(d < 1e-4, "case {case}: joint {j} posed {d} away");
        }
        let mut as_posed = stale.clone();
        posed.write(&rig, &mut as_posed);
        for (j, (a, b)) in as_posed.iter().zip(&model).enumerate() {
            let d = (Vec3::from(a.translation) - Vec3::from(b.translation)).length();
            let r = rotation_of(a).dot(rotation_of(b)).abs();
            assert!(d < 1e-4 && r > 1.0 - 1e-5, "case {case} joint {j}: written {d} away");
        }
        let mut rot_posed = rot.clone();
        apply_rig(&rig, &posed, &s, foot, &mut rot_posed, &tr, &mut stale);
        for j in 0..n {
            assert!(rot_posed[j].dot(rot_rig[j]).abs() > 1.0 - 1e-5, "case {case} joint {j}");
            let d = (Vec3::from(stale[j].translation) - Vec3::from(model_rig[j].translation)).length();
            assert!(d < 1e-4, "case {case} joint {j}: {d}");
        }
    }
    // Legs the rig does not take: the hip at the top, a subtree not starting at the hip.
    let root_chain = Chain { hip: 0, knee: 5, ankle: 6, toe: None, subtree: &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9] };
    assert!(Rig::new(&skeleton, root_chain).is_none());
    assert!(
        Rig::new(&skeleton, Chain { hip: 3, knee: 5, ankle: 6, toe: None, subtree: &[4, 5, 6] }).is_none()
    );
    assert!(
        Rig::new(&skeleton, Chain { hip: 3, knee: 5, ankle: 60, toe: None, subtree: &subtree }).is_none()
    );
    // A leg whose joints are not consecutive (a skeleton not in depth-first order) is
    // rigged, but forward kinematics cannot leave it out.
    let interleaved = Skeleton::new(
        vec![
            Joint::new("Hips", None, Vec3::ZERO),
            Joint::new("LeftUpLeg", Some(0), Vec3::X),
            Joint::new("Spine", Some(0), Vec3::Y),
            Joint::new("LeftLeg", Some(1), Vec3::NEG_Y),
            Joint::new("LeftFoot", Some(3), Vec3::NEG_Y),
        ],
        0,
    )
    .unwrap();
    let apart = Rig::new(&interleaved, Chain { hip: 1, knee: 3, ankle: 4, toe: None, subtree: &[1, 3, 4] });
    assert_eq!(apart.map(|r| r.span()), Some(None));
}
