use super::*;
use crate::parts::Segmentation;
use crate::skeleton::Joint;

fn close(a: GroundTransform, b: GroundTransform, eps: f32) -> bool {
    wrap(a.yaw - b.yaw).abs() < eps && (a.translation - b.translation).length() < eps
}

#[test]
fn ground_composes_as_its_affine_map() {
    let a = GroundTransform { yaw: 0.7, translation: Vec2::new(1.0, -2.0) };
    let b = GroundTransform { yaw: -0.3, translation: Vec2::new(0.5, 0.25) };
    let p = Vec3::new(0.3, 1.5, -0.8);
    let composed = a.then(&b).affine().transform_point3(p);
    let direct = a.affine().transform_point3(b.affine().transform_point3(p));
    assert!((composed - direct).length() < 1e-5, "{composed} vs {direct}");
    let q = a.apply(xz(p));
    assert!((q - xz(a.affine().transform_point3(p))).length() < 1e-5);
    assert!(close(a.then(&a.inverse()), GroundTransform::IDENTITY, 1e-5));
    // Yaw as glam's: +Z turned by yaw_of of a direction is that direction.
    let d = Vec2::new(0.6, -0.8);
    assert!((rotate(yaw_of(d), Vec2::new(0.0, 1.0)) - d).length() < 1e-5);
}

#[test]
fn the_delta_solve_recovers_a_known_step() {
    // Two feet (ankle and toe each) carried by a known step.
    let truth = GroundTransform { yaw: 0.05, translation: Vec2::new(0.02, -0.3) };
    let cur = [Vec2::new(0.1, 0.0), Vec2::new(0.1, 0.2), Vec2::new(-0.1, 0.5), Vec2::new(-0.1, 0.7)];
    let points: Vec<_> = cur.iter().zip([0.2, 0.8, 1.0, 0.0]).map(|(&c, w)| (truth.apply(c), c, w)).collect();
    let d = solve_translation(&points, truth.yaw).unwrap();
    assert!((d - truth.translation).length() < 1e-5, "{d}");
    // A point without weight does not count, however far it moved.
    let mut more = points.clone();
    more.push((Vec2::new(9.0, 9.0), Vec2::ZERO, 0.0));
    assert!((solve_translation(&more, truth.yaw).unwrap() - truth.translation).length() < 1e-5);
    // Two feet that disagree: the weighted mean of their translations.
    let pts = [(Vec2::new(1.0, 0.0), Vec2::ZERO, 3.0), (Vec2::new(0.0, 1.0), Vec2::ZERO, 1.0)];
    assert!((solve_translation(&pts, 0.0).unwrap() - Vec2::new(0.75, 0.25)).length() < 1e-6);
    // A large turn is undone exactly too (no small-angle step in the solve).
    let turn = GroundTransform { yaw: 2.5, translation: Vec2::new(-1.0, 0.5) };
    let pts: Vec<_> = cur.iter().map(|&c| (turn.apply(c), c, 1.0)).collect();
    assert!((solve_translation(&pts, 2.5).unwrap() - turn.translation).length() < 1e-5);
    // No weight, no answer.
    assert!(solve_translation(&[], 0.0).is_none());
    assert!(solve_translation(&[(Vec2::ONE, Vec2::ZERO, 0.0)], 0.0).is_none());
    assert!(solve_translation(&[(Vec2::ONE, Vec2::ZERO, f32::NAN)], 0.0).is_none());
    // Foot yaw changes (one frame's: small): weighted, each wrapped first, so a change that
    // crossed ±180° in the angles counts as the small one it is.
    assert!((mean_yaw(&[(0.1, 1.0), (0.4, 0.0)]).unwrap() - 0.1).abs() < 1e-6);
    let y = mean_yaw(&[(0.1 + std::f32::consts::TAU, 1.0), (0.3, 1.0)]).unwrap();
    assert!((y - 0.2).abs() < 1e-5, "{y}");
    assert!(mean_yaw(&[]).is_none() && mean_yaw(&[(0.1, 0.0)]).is_none());
}

#[test]
fn the_median_drops_a_touch_down_spike() {
    let g = |yaw: f32| Some(GroundTransform { yaw, translation: Vec2::new(yaw, 0.0) });
    let r = robust(&[g(0.1), g(0.1), g(3.0), g(0.1), None, g(0.2)], 1);
    assert!(close(r[2].unwrap(), g(0.1).unwrap(), 1e-6), "{:?}", r[2]);
    assert!(r[4].is_none());
    // At the end the window holds the solved frames only.
    assert!(close(r[5].unwrap(), g(0.2).unwrap(), 1e-6), "{:?}", r[5]);
    assert_eq!(robust(&[g(0.3)], 0), vec![g(0.3)]);
}

#[test]
fn gaps_take_the_velocity_interpolated_between_supported_frames() {
    let a = GroundTransform { yaw: 0.0, translation: Vec2::new(1.0, 0.0) };
    let b = GroundTransform { yaw: 0.3, translation: Vec2::new(4.0, 3.0) };
    let filled = fill_gaps(&[None, Some(a), None, None, Some(b), None]).unwrap();
    assert_eq!(filled.len(), 6);
    assert!(close(filled[0], a, 1e-6) && close(filled[1], a, 1e-6));
    assert!(
        close(filled[2], GroundTransform { yaw: 0.1, translation: Vec2::new(2.0, 1.0) }, 1e-6),
        "{:?}",
        filled[2]
    );
    assert!(close(filled[3], GroundTransform { yaw: 0.2, translation: Vec2::new(3.0, 2.0) }, 1e-6));
    assert!(close(filled[4], b, 1e-6) && close(filled[5], b, 1e-6));
    assert!(fill_gaps(&[None, None]).is_none());
    assert!(fill_gaps(&[]).is_none());
    assert_eq!(fill_gaps(&[Some(a)]).unwrap(), vec![a]);
}

#[test]
fn the_turn_rate_is_averaged_over_the_window_and_carried_across_gaps() {
    let y = |yaw: f32| Some(GroundTransform { yaw, translation: Vec2::ZERO });
    let yaws = [y(0.1), None, y(0.3), None, None, None, None, y(0.5)];
    let got: Vec<f32> = windowed_mean(&yaws, 1).iter().map(|g| g.yaw).collect();
    let want = [0.1, 0.2, 0.3, 0.3, 0.3, 0.5, 0.5, 0.5];
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).abs() < 1e-6, "{got:?}");
    }
    // A wide window: every frame takes the mean of all.
    assert!(windowed_mean(&yaws, 10).iter().all(|g| (g.yaw - 0.3).abs() < 1e-6));
    assert!(windowed_mean(&[None, None], 1).iter().all(|g| g.yaw == 0.0));
    assert!(windowed_mean(&[], 1).is_empty());
}

#[test]
fn smoothing_keeps_constants_and_averages_steps() {
    let a = GroundTransform { yaw: 0.1, translation: Vec2::new(1.0, 2.0) };
    let s = smooth(&[a; 5], 2);
    assert!(s.iter().all(|g| close(*g, a, 1e-6)));
    let step: Vec<GroundTransform> = (0..5)
        .map(|i| GroundTransform { yaw: 0.0, translation: Vec2::new(if i < 2 { 0.0 } else { 3.0 }, 0.0) })
        .collect();
    let s = smooth(&step, 1);
    assert!((s[1].translation.x - 1.0).abs() < 1e-6 && (s[2].translation.x - 2.0).abs() < 1e-6);
    assert!((s[0].translation.x).abs() < 1e-6 && (s[4].translation.x - 3.0).abs() < 1e-6);
    assert_eq!(smooth(&step, 0), step);
}

/// A body of hips and two legs (hip, knee, ankle, toe), 1 unit tall.
fn legs_skeleton() -> Skeleton {
    let mut joints = vec![Joint::new("Hips", None, Vec3::new(0.0, 0.95, 0.0))];
    for (side, x) in [("Left", 0.1), ("Right", -0.1)] {
        let base = joints.len();
        joints.push(Joint::new(format!("{side}UpLeg"), Some(0), Vec3::new(x, 0.0, 0.0)));
        joints.push(Joint::new(format!("{side}Leg"), Some(base), Vec3::new(0.0, -0.45, 0.0)));
        joints.push(Joint::new(format!("{side}Foot"), Some(base + 1), Vec3::new(0.0, -0.45, 0.0)));
        joints.push(Joint::new(format!("{side}ToeBase"), Some(base + 2), Vec3::new(0.0, -0.05, 0.15)));
    }
    Skeleton::new(joints, 0).unwrap()
}

fn clip_of(skeleton: &Skeleton, frames: usize, root: impl Fn(usize) -> (Vec3, Quat)) -> Clip {
    let n = skeleton.len();
    let (mut translations, mut rotations) = (Vec::new(), Vec::new());
    for f in 0..frames {
        let (t, r) = root(f);
        translations.push(t);
        rotations.push(r);
        rotations.extend(std::iter::repeat_n(Quat::IDENTITY, n - 1));
    }
    Clip::new("c", "walk", 30.0, n, translations, rotations, vec![]).unwrap()
}

#[test]
fn degenerate_clips_give_errors_or_the_clip_unchanged() {
    let skeleton = legs_skeleton();
    let feet = Feet::find(&skeleton, &Segmentation::whole_body(&skeleton)).unwrap();
    let config = RootMotionConfig::default();
    let stand = |_| (Vec3::new(0.0, 0.95, 0.0), Quat::IDENTITY);
    // One frame: returned unchanged, and not in place.
    let one = clip_of(&skeleton, 1, stand);
    assert_eq!(root_motion_from_feet(&skeleton, &one, &feet, &config).unwrap(), one);
    assert!(!detect_in_place(&skeleton, &one, &feet).in_place);
    // Standing still: no ground motion, not in place.
    let still = clip_of(&skeleton, 40, stand);
    let grounds = ground_from_feet(&skeleton, &still, &feet, &config).unwrap();
    assert!(grounds.iter().all(|g| close(*g, GroundTransform::IDENTITY, 1e-5)), "{:?}", grounds.last());
    let found = detect_in_place(&skeleton, &still, &feet);
    assert!(!found.in_place && found.planted_speed < 1e-6, "{found:?}");
    // Spinning fast on the spot: the feet are low but never still, so nothing is planted.
    let spin = clip_of(&skeleton, 60, |f| (Vec3::new(0.0, 0.95, 0.0), Quat::from_rotation_y(f as f32 * 1.3)));
    let e = root_motion_from_feet(&skeleton, &spin, &feet, &config);
    assert!(matches!(e, Err(RootMotionError::NoContacts { .. })), "{e:?}");
    // A clip of another skeleton.
    let other = Clip::new("o", "walk", 30.0, 2, vec![Vec3::ZERO], vec![Quat::IDENTITY; 2], vec![]).unwrap();
    let e = root_motion_from_feet(&skeleton, &other, &feet, &config);
    assert!(matches!(e, Err(RootMotionError::Mismatch { .. })), "{e:?}");
    assert!(!detect_in_place(&skeleton, &other, &feet).in_place);
    // Odd settings do not panic.
    let odd = RootMotionConfig { smoothing_s: f32::NAN, rebuilds: 0, ..config };
    assert!(root_motion_from_feet(&skeleton, &still, &feet, &odd).is_ok());
}

#[test]
fn a_body_sliding_in_place_gets_the_opposite_ground_motion() {
    // The whole body (feet included) glides backwards along −Z at 1 unit/s while the feet are
    // low: its feet are the ground, so the rebuild must carry it forwards at the same speed,
    // which holds the feet still in the world.
    let skeleton = legs_skeleton();
    let feet = Feet::find(&skeleton, &Segmentation::whole_body(&skeleton)).unwrap();
    let clip = clip_of(&skeleton, 60, |f| (Vec3::new(0.0, 0.95, -(f as f32) / 30.0), Quat::IDENTITY));
    let found = detect_in_place(&skeleton, &clip, &feet);
    // The root travels too here (it is the foot's carrier): not in place by the definition.
    assert!(found.planted_speed > 0.9 && !found.in_place, "{found:?}");
    let grounds = ground_from_feet(&skeleton, &clip, &feet, &RootMotionConfig::default()).unwrap();
    let last = grounds.last().unwrap();
    assert!((last.translation - Vec2::new(0.0, 59.0 / 30.0)).length() < 1e-3, "{last:?}");
    assert!(last.yaw.abs() < 1e-4);
    let rebuilt = apply_ground(&skeleton, &clip, &grounds).unwrap();
    for f in 0..rebuilt.frames() {
        assert!((rebuilt.root_translation(f) - Vec3::new(0.0, 0.95, 0.0)).length() < 1e-3);
    }
}

#[test]
fn ground_goes_through_a_static_parent_of_the_motion_root() {
    // A file root turned 90° about Y above the moving hips: the ground motion is world motion.
    let mut joints = vec![Joint::new("Room", None, Vec3::new(5.0, 0.0, 0.0))];
    joints.push(Joint::new("Hips", Some(0), Vec3::ZERO));
    joints.push(Joint::new("Leg", Some(1), Vec3::new(0.0, -1.0, 0.0)));
    let skeleton = Skeleton::new(joints, 1).unwrap();
    let turn = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    let rotations = vec![turn, Quat::IDENTITY, Quat::IDENTITY];
    let clip = Clip::new("c", "w", 30.0, 3, vec![Vec3::new(1.0, 1.0, 0.0)], rotations, vec![]).unwrap();
    let ground = GroundTransform { yaw: 0.4, translation: Vec2::new(2.0, -1.0) };
    let moved = apply_ground(&skeleton, &clip, &[ground]).unwrap();
    let world = |c: &Clip| {
        let mut t = vec![Vec3::ZERO; 3];
        let mut p = vec![Vec3::ZERO; 3];
        c.local_translations(&skeleton, 0, &mut t);
        skeleton.local_to_model_positions(c.rotations(0), &t, &mut p);
        p
    };
    let (before, after) = (world(&clip), world(&moved));
    assert!((after[0] - before[0]).length() < 1e-6, "the file root stays");
    for j in 1..3 {
        let expected = ground.affine().transform_point3(before[j]);
        assert!((after[j] - expected).length() < 1e-4, "joint {j}: {} vs {expected}", after[j]);
    }
    assert_eq!(apply_ground(&skeleton, &clip, &[]).unwrap(), clip);
}
