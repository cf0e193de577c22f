//! The procedural locomotion generator: determinism, skeleton, gait measurements taken from the
//! generated motion by forward kinematics (speed, cadence from foot contacts, ground contact,
//! no foot skating, flight and double support) and joint ranges.
//!
//! `BPMG_DEBUG_GAIT=1 cargo test -p bpmg-core --test generate -- --nocapture` prints per-frame
//! foot heights and knee angles of every clip.

use bpmg_core::generate::{
    GaitParams, GenerateConfig, GenerateError, METRES_PER_UNIT, generate_gait, generate_locomotion,
};
use bpmg_core::parts::Segmentation;
use bpmg_core::{Clip, MotionSet, Skeleton};
use glam::{Affine3A, Quat, Vec3};

const CMU_NAMES: [&str; 31] = [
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
    "LowerBack",
    "Spine",
    "Spine1",
    "Neck",
    "Neck1",
    "Head",
    "LeftShoulder",
    "LeftArm",
    "LeftForeArm",
    "LeftHand",
    "LeftFingerBase",
    "LeftHandIndex1",
    "LThumb",
    "RightShoulder",
    "RightArm",
    "RightForeArm",
    "RightHand",
    "RightFingerBase",
    "RightHandIndex1",
    "RThumb",
];

/// Targets: speed (m/s) and cadence (steps/min) per behaviour.
const TARGETS: [(&str, f32, f32); 4] =
    [("walk", 1.3, 108.0), ("run", 2.7, 150.0), ("long_step_walk", 1.6, 106.0), ("slow_walk", 0.7, 90.0)];

fn set() -> MotionSet {
    generate_locomotion(&GenerateConfig::default()).expect("default config generates")
}

fn clip<'a>(set: &'a MotionSet, behaviour: &str) -> &'a Clip {
    set.clips().iter().find(|c| c.behaviour == behaviour).unwrap_or_else(|| panic!("no {behaviour}"))
}

/// Per-frame model-space transforms.
fn fk(skeleton: &Skeleton, clip: &Clip) -> Vec<Vec<Affine3A>> {
    let mut translations = vec![Vec3::ZERO; skeleton.len()];
    (0..clip.frames())
        .map(|f| {
            clip.local_translations(skeleton, f, &mut translations);
            let mut out = vec![Affine3A::IDENTITY; skeleton.len()];
            skeleton.local_to_model(clip.rotations(f), &translations, &mut out);
            out
        })
        .collect()
}

/// The measured points of one foot per frame: ankle, toe joint, toe tip (end site).
fn foot_points(skeleton: &Skeleton, model: &[Vec<Affine3A>], side: &str) -> Vec<[Vec3; 3]> {
    let ankle = skeleton.find(&format!("{side}Foot")).expect("foot");
    let toe = skeleton.find(&format!("{side}ToeBase")).expect("toe");
    let tip = skeleton.joint(toe).end_sites[0];
    model
        .iter()
        .map(|m| {
            [Vec3::from(m[ankle].translation), Vec3::from(m[toe].translation), m[toe].transform_point3(tip)]
        })
        .collect()
}

struct Gait {
    fps: f32,
    /// Lowest foot point per frame, left and right.
    height: [Vec<f32>; 2],
    /// Frames with the foot planted (lowest point within 0.5 % of the rest height of the floor).
    contact: [Vec<bool>; 2],
    /// Frames with the foot bearing weight: planted, or rolling over the heel (the skeleton has
    /// no heel joint: the ankle is within 2 % of the rest height of its lowest height and moves
    /// at under a quarter of the walking speed).
    support: [Vec<bool>; 2],
    /// Horizontal speed (units/s) of the foot points planted on the ground (within 0.5 % of the
    /// rest height of the floor in this frame and the last), per frame (0 if none).
    contact_speed: [Vec<f32>; 2],
    /// Touchdown frames.
    touchdowns: [Vec<usize>; 2],
    speed_mps: f32,
    rest_height: f32,
}

/// Measures a clip. A foot is planted when its lowest point is within 0.5 % of the rest height
/// of the floor (y = 0); touchdowns are the frames where it becomes planted.
fn measure(skeleton: &Skeleton, clip: &Clip) -> Gait {
    let model = fk(skeleton, clip);
    let planted = 0.005 * skeleton.rest_height();
    let fps = clip.fps();
    let mut g = Gait {
        fps,
        height: [vec![], vec![]],
        contact: [vec![], vec![]],
        support: [vec![], vec![]],
        contact_speed: [vec![], vec![]],
        touchdowns: [vec![], vec![]],
        speed_mps: 0.0,
        rest_height: skeleton.rest_height(),
    };
    for (s, side) in ["Left", "Right"].iter().enumerate() {
        let pts = foot_points(skeleton, &model, side);
        for (f, p) in pts.iter().enumerate() {
            let h = p.iter().map(|v| v.y).fold(f32::INFINITY, f32::min);
            g.height[s].push(h);
            let on = h < planted;
            g.contact[s].push(on);
            let mut speed = 0.0f32;
            if on && f > 0 {
                for k in 0..3 {
                    if p[k].y < planted && pts[f - 1][k].y < planted {
                        let d = p[k] - pts[f - 1][k];
                        speed = speed.max(Vec3::new(d.x, 0.0, d.z).length() * fps);
                    }
                }
            }
            g.contact_speed[s].push(speed);
            if f > 0 && on && !g.contact[s][f - 1] {
                g.touchdowns[s].push(f);
            }
        }
        let ankle_floor = pts.iter().map(|p| p[0].y).fold(f32::INFINITY, f32::min);
        let root_speed = path_speed(clip.root_translations(), fps);
        for (f, p) in pts.iter().enumerate() {
            let prev = pts[f.saturating_sub(1)][0];
            let d = p[0] - prev;
            let still = Vec3::new(d.x, 0.0, d.z).length() * fps < 0.25 * root_speed;
            let on_heel = p[0].y - ankle_floor < 0.02 * skeleton.rest_height() && still;
            g.support[s].push(g.contact[s][f] || on_heel);
        }
    }
    g.speed_mps = path_speed(clip.root_translations(), fps) * METRES_PER_UNIT;
    g
}

/// Horizontal path length of the root over the duration, units per second.
fn path_speed(roots: &[Vec3], fps: f32) -> f32 {
    let path: f32 = roots.windows(2).map(|w| Vec3::new(w[1].x - w[0].x, 0.0, w[1].z - w[0].z).length()).sum();
    path / ((roots.len() - 1) as f32 / fps)
}

impl Gait {
    /// Steps per minute from the mean interval between touchdowns of the same foot.
    fn cadence(&self) -> f32 {
        let mut intervals = Vec::new();
        for t in &self.touchdowns {
            intervals.extend(t.windows(2).map(|w| (w[1] - w[0]) as f32));
        }
        assert!(intervals.len() >= 4, "too few touchdowns: {:?}", self.touchdowns);
        let stride_s = intervals.iter().sum::<f32>() / intervals.len() as f32 / self.fps;
        2.0 * 60.0 / stride_s
    }

    fn frames(&self) -> usize {
        self.height[0].len()
    }

    fn both_down(&self) -> usize {
        (0..self.frames()).filter(|&f| self.support[0][f] && self.support[1][f]).count()
    }

    fn both_up(&self) -> usize {
        (0..self.frames()).filter(|&f| !self.support[0][f] && !self.support[1][f]).count()
    }
}

fn knee_flexion_deg(skeleton: &Skeleton, clip: &Clip, f: usize, knee: usize) -> (f32, f32) {
    // The knee bends about the axis perpendicular to the rest shin and forward (+Z).
    let rest_dir = skeleton.joint(knee + 1).offset.normalize();
    let axis = Vec3::Z.cross(rest_dir).normalize();
    let q: Quat = clip.rotations(f)[knee];
    let q = if q.w < 0.0 { -q } else { q };
    let (a, angle) = q.to_axis_angle();
    let along = a.dot(axis);
    (angle.to_degrees() * along.signum(), (1.0 - along.abs()) * angle.to_degrees())
}

#[test]
fn same_seed_same_data_other_seed_other_data() {
    let a = generate_locomotion(&GenerateConfig::default()).expect("a");
    let b = generate_locomotion(&GenerateConfig::default()).expect("b");
    assert_eq!(a.clips(), b.clips());
    let c = generate_locomotion(&GenerateConfig { seed: 2, ..GenerateConfig::default() }).expect("c");
    for (x, y) in a.clips().iter().zip(c.clips()) {
        assert_ne!(x.all_rotations(), y.all_rotations(), "{}", x.name);
    }
    // Cycles differ from each other (seeded variation), but only a little.
    let walk = clip(&a, "walk");
    let g = measure(a.skeleton(), walk);
    let t = &g.touchdowns[0];
    let intervals: Vec<usize> = t.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(intervals.iter().any(|&i| i != intervals[0]), "identical cycles: {intervals:?}");
    assert!(
        intervals.iter().all(|&i| (i as f32 - intervals[0] as f32).abs() < 0.15 * intervals[0] as f32),
        "{intervals:?}"
    );
}

#[test]
fn four_named_behaviours_on_the_cmu_skeleton() {
    let set = set();
    assert_eq!(set.behaviours(), ["walk", "run", "long_step_walk", "slow_walk"]);
    let names: Vec<&str> = set.clips().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["walk", "run", "long_step_walk", "slow_walk"]);
    let skeleton = set.skeleton();
    let joint_names: Vec<&str> = skeleton.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(joint_names, CMU_NAMES);
    let ends: usize = skeleton.joints().iter().map(|j| j.end_sites.len()).sum();
    assert_eq!(ends, 7);
    for name in
        ["LeftToeBase", "RightToeBase", "Head", "LeftHandIndex1", "LThumb", "RightHandIndex1", "RThumb"]
    {
        assert_eq!(skeleton.joint(skeleton.find(name).expect("joint")).end_sites.len(), 1, "{name}");
    }
    // The CMU hierarchy, checked against the real file where it is available.
    if let Some(dir) = bpmg_testing::cmu_dir() {
        let (cmu, _) = bpmg_core::io::bvh::read_file(&dir.join("walk.bvh")).expect("walk.bvh");
        assert_eq!(skeleton.topology_difference(&cmu), None);
        for (a, b) in skeleton.joints().iter().zip(cmu.joints()) {
            let d = (a.offset - b.offset).length();
            assert!(d <= 0.1 * b.offset.length() + 0.1, "{}: {} vs {}", a.name, a.offset, b.offset);
        }
    }
    let seg = Segmentation::paper(skeleton).expect("paper segmentation applies");
    assert_eq!(seg.len(), 4);
    for c in set.clips() {
        assert_eq!(c.fps(), 60.0);
        assert_eq!(c.joint_count(), 31);
        // Six cycles of two steps.
        let g = measure(skeleton, c);
        let steps = g.touchdowns[0].len() + g.touchdowns[1].len();
        assert!((10..=13).contains(&steps), "{}: {steps} touchdowns", c.name);
        assert!(c.all_rotations().iter().all(|q| q.is_finite()));
        assert!(c.root_translations().iter().all(|v| v.is_finite()));
    }
}

#[test]
fn speeds_and_cadences_match_the_targets() {
    let set = set();
    let mut speeds = Vec::new();
    for (behaviour, speed, cadence) in TARGETS {
        let g = measure(set.skeleton(), clip(&set, behaviour));
        let measured = g.cadence();
        assert!(
            (g.speed_mps - speed).abs() <= 0.25 * speed,
            "{behaviour}: {} m/s, want {speed}",
            g.speed_mps
        );
        assert!(
            (measured - cadence).abs() <= 0.15 * cadence,
            "{behaviour}: {measured} steps/min, want {cadence}"
        );
        speeds.push(g.speed_mps);
    }
    // run > long_step_walk > walk > slow_walk
    assert!(speeds[1] > speeds[2] && speeds[2] > speeds[0] && speeds[0] > speeds[3], "{speeds:?}");
    // Long steps: longer than the walk's at about the same cadence.
    let step = |b: &str| {
        let g = measure(set.skeleton(), clip(&set, b));
        g.speed_mps / (g.cadence() / 60.0)
    };
    assert!(step("long_step_walk") > 1.1 * step("walk"));
}

#[test]
fn feet_touch_the_ground_and_do_not_skate() {
    let set = set();
    for (behaviour, ..) in TARGETS {
        let c = clip(&set, behaviour);
        let g = measure(set.skeleton(), c);
        let tol = 0.02 * g.rest_height;
        let root_speed = g.speed_mps / METRES_PER_UNIT;
        for s in 0..2 {
            // Per cycle (between successive touchdowns) the foot reaches the floor and never
            // goes through it.
            for w in g.touchdowns[s].windows(2) {
                let lowest = g.height[s][w[0]..w[1]].iter().copied().fold(f32::INFINITY, f32::min);
                assert!(lowest.abs() <= tol, "{behaviour} foot {s}: lowest {lowest} in frames {w:?}");
            }
            let below = g.height[s].iter().copied().fold(f32::INFINITY, f32::min);
            assert!(below > -0.01 * g.rest_height, "{behaviour}: foot {s} goes {below} below the floor");
            // The foot points on the ground stay put.
            let worst = g.contact_speed[s].iter().copied().fold(0.0f32, f32::max);
            let limit = if behaviour == "run" { 0.2 } else { 0.1 };
            assert!(worst < limit * root_speed, "{behaviour}: foot {s} slides at {worst} units/s");
        }
    }
}

#[test]
fn run_has_flight_and_walks_have_double_support() {
    let set = set();
    for (behaviour, ..) in TARGETS {
        let g = measure(set.skeleton(), clip(&set, behaviour));
        let (down, up) = (g.both_down(), g.both_up());
        if behaviour == "run" {
            assert!(up >= g.frames() / 20, "run: {up} flight frames of {}", g.frames());
            assert_eq!(down, 0, "run: both feet down in {down} frames");
        } else {
            assert!(down >= g.frames() / 20, "{behaviour}: {down} double-support frames");
            assert_eq!(up, 0, "{behaviour}: both feet up in {up} frames");
        }
    }
}

#[test]
fn joint_angles_stay_in_human_ranges() {
    let set = set();
    let skeleton = set.skeleton();
    let find = |n: &str| skeleton.find(n).expect("joint");
    for c in set.clips() {
        let mut peak_knee: f32 = 0.0;
        for f in 0..c.frames() {
            for knee in [find("LeftLeg"), find("RightLeg")] {
                let (flexion, off_axis) = knee_flexion_deg(skeleton, c, f, knee);
                assert!((-0.5..=150.0).contains(&flexion), "{} frame {f}: knee {flexion}°", c.name);
                assert!(off_axis < 1.0, "{} frame {f}: knee twists {off_axis}°", c.name);
                peak_knee = peak_knee.max(flexion);
            }
            // Nothing else turns more than a human joint can; the thighs include the 20° that
            // bring the CMU rest pose's splayed legs together, the arms the 80° from the T-pose.
            for (j, q) in c.rotations(f).iter().enumerate() {
                let angle = q.angle_between(Quat::IDENTITY).to_degrees();
                let name = &skeleton.joint(j).name;
                let limit = if name.ends_with("Arm") && !name.contains("Fore") { 130.0 } else { 100.0 };
                if name.ends_with("Leg") && !name.ends_with("UpLeg") {
                    continue; // knees: checked above
                }
                assert!(angle <= limit, "{} frame {f}: {name} turns {angle}°", c.name);
            }
        }
        // Swing knees bend like a human's: about 60° walking, more running.
        let (lo, hi) = if c.name == "run" { (75.0, 130.0) } else { (35.0, 85.0) };
        assert!((lo..=hi).contains(&peak_knee), "{}: peak knee flexion {peak_knee}°", c.name);
    }
}

#[test]
fn hips_stay_at_a_human_height() {
    let set = set();
    for c in set.clips() {
        let ys: Vec<f32> = c.root_translations().iter().map(|v| v.y).collect();
        let (lo, hi) = ys.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
        // CMU subject 16 walks with the hips at about 17.4 units.
        assert!(lo > 14.0 && hi < 17.3, "{}: hip height {lo}..{hi}", c.name);
        assert!(hi - lo > 0.2 && hi - lo < 2.0, "{}: bob {}", c.name, hi - lo);
        // Straight along +Z.
        let last = c.root_translation(c.frames() - 1);
        assert!(last.z > 20.0 && last.x.abs() < 2.0, "{}: ends at {last}", c.name);
    }
}

#[test]
fn bad_configs_are_rejected() {
    let zero = GenerateConfig { cycles: 0, ..GenerateConfig::default() };
    assert_eq!(generate_locomotion(&zero).err(), Some(GenerateError::BadCycles { cycles: 0 }));
    for fps in [0.0, -60.0, f32::NAN, f32::INFINITY] {
        let c = GenerateConfig { fps, ..GenerateConfig::default() };
        assert!(matches!(generate_locomotion(&c), Err(GenerateError::BadFps { .. })), "{fps}");
    }
    let huge = GenerateConfig { cycles: 10_000, fps: 10_000.0, ..GenerateConfig::default() };
    assert!(matches!(generate_locomotion(&huge), Err(GenerateError::TooLong { .. })));
    let bad = GaitParams { duty_factor: 0.95, ..GaitParams::walk() };
    assert!(matches!(
        generate_gait("odd", &bad, &GenerateConfig::default()),
        Err(GenerateError::BadParams { behaviour, .. }) if behaviour == "odd"
    ));
    let nan = GaitParams { speed_mps: f32::NAN, ..GaitParams::walk() };
    assert!(generate_gait("nan", &nan, &GenerateConfig::default()).is_err());
}

#[test]
fn other_frame_rates_and_lengths() {
    for (fps, cycles) in [(30.0, 1), (120.0, 3)] {
        let set =
            generate_locomotion(&GenerateConfig { seed: 9, cycles, fps, turns: false }).expect("generates");
        for c in set.clips() {
            assert_eq!(c.fps(), fps);
            let want = 2.0 * cycles as f32 * 60.0 / TARGETS.iter().find(|t| t.0 == c.behaviour).expect("t").2;
            assert!((c.duration_s() - want).abs() < 0.1 * want, "{}: {} s", c.name, c.duration_s());
        }
    }
}

/// Prints per-frame foot heights (and knee flexion) of every clip, the turning ones too, when
/// `BPMG_DEBUG_GAIT` is set; always checks that the summary it would print is sane.
#[test]
fn debug_print_gait() {
    let set =
        generate_locomotion(&GenerateConfig { turns: true, ..GenerateConfig::default() }).expect("generates");
    let verbose = std::env::var_os("BPMG_DEBUG_GAIT").is_some();
    let skeleton = set.skeleton();
    for c in set.clips() {
        let g = measure(skeleton, c);
        if verbose {
            println!(
                "{}: {} frames, {:.2} m/s, {:.1} steps/min, double support {}, flight {}",
                c.name,
                g.frames(),
                g.speed_mps,
                g.cadence(),
                g.both_down(),
                g.both_up()
            );
            for f in 0..g.frames() {
                let kl = knee_flexion_deg(skeleton, c, f, 3).0;
                let kr = knee_flexion_deg(skeleton, c, f, 8).0;
                println!(
                    "  {f:4} root y {:6.2}  L {:5.2} {} {:5.2}  R {:5.2} {} {:5.2}  knees {kl:5.1} {kr:5.1}",
                    c.root_translation(f).y,
                    g.height[0][f],
                    if g.contact[0][f] {
                        '#'
                    } else if g.support[0][f] {
                        'h'
                    } else {
                        '.'
                    },
                    g.contact_speed[0][f],
                    g.height[1][f],
                    if g.contact[1][f] {
                        '#'
                    } else if g.support[1][f] {
                        'h'
                    } else {
                        '.'
                    },
                    g.contact_speed[1][f],
                );
            }
        }
        assert_eq!(g.frames(), c.frames());
        // `BPMG_DEBUG_GAIT_DUMP=DIR`: model-space joint positions per frame (x y z per joint,
        // parents on the first line) for plotting.
        if let Some(dir) = std::env::var_os("BPMG_DEBUG_GAIT_DUMP") {
            let model = fk(skeleton, c);
            let mut text = skeleton
                .joints()
                .iter()
                .map(|j| j.parent.map_or(-1, |p| p as i64).to_string())
                .collect::<Vec<_>>()
                .join(" ");
            text.push('\n');
            for m in &model {
                let row: Vec<String> = m
                    .iter()
                    .map(|t| format!("{:.3} {:.3} {:.3}", t.translation.x, t.translation.y, t.translation.z))
                    .collect();
                text.push_str(&row.join(" "));
                text.push('\n');
            }
            std::fs::write(std::path::Path::new(&dir).join(format!("{}.txt", c.name)), text).expect("dump");
        }
    }
}

/// Heading (radians, positive left: atan2(x, z)) of the hips' forward axis in frame `f`.
fn facing(clip: &Clip, f: usize) -> f32 {
    let fwd = clip.rotations(f)[0] * Vec3::Z;
    fwd.x.atan2(fwd.z)
}

fn wrap(a: f32) -> f32 {
    (a + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU) - std::f32::consts::PI
}

#[test]
fn turning_clips_turn_by_their_angle_with_planted_feet_and_lean_in() {
    let config = GenerateConfig { turns: true, ..GenerateConfig::default() };
    let set = generate_locomotion(&config).expect("generates");
    let straight = generate_locomotion(&GenerateConfig::default()).expect("straight");
    // The straight clips come first, unchanged; the behaviours are the same four.
    assert_eq!(set.behaviours(), straight.behaviours());
    assert_eq!(&set.clips()[..4], straight.clips());
    assert_eq!(set.clips().len(), 4 * 5);
    let skeleton = set.skeleton();
    let up = |clip: &Clip, f: usize, joint: &str| -> Vec3 {
        let model = fk(skeleton, clip);
        let neck = Vec3::from(model[f][skeleton.find(joint).expect("joint")].translation);
        let hips = Vec3::from(model[f][0].translation);
        neck - hips
    };
    for (behaviour, ..) in TARGETS {
        for (suffix, turn) in bpmg_core::generate::turns() {
            let name = format!("{behaviour}_{suffix}");
            let c = set.clips().iter().find(|c| c.name == name).unwrap_or_else(|| panic!("no {name}"));
            assert_eq!(c.behaviour, behaviour);
            let g = measure(skeleton, c);
            let fps = c.fps();
            let n = c.frames();
            // The path turns by the angle: travel direction over the first and the last gait
            // cycle (whole cycles, so the sway cancels).
            let cadence = TARGETS.iter().find(|t| t.0 == behaviour).expect("target").2;
            let half = (120.0 / cadence * fps).round() as usize;
            let roots = c.root_translations();
            let dir = |a: usize, b: usize| {
                let d = roots[b] - roots[a];
                d.x.atan2(d.z)
            };
            let travelled = wrap(dir(n - 1 - half, n - 1) - dir(0, half)).to_degrees();
            assert!(
                (travelled - turn.degrees).abs() < 6.0,
                "{name}: travels {travelled}° for {}°",
                turn.degrees
            );
            let faced = wrap(facing(c, n - 1) - facing(c, 0)).to_degrees();
            assert!((faced - turn.degrees).abs() < 8.0, "{name}: faces {faced}° for {}°", turn.degrees);
            // Feet touch the ground each cycle, never go through it and do not slide.
            let root_speed = g.speed_mps / METRES_PER_UNIT;
            for s in 0..2 {
                for w in g.touchdowns[s].windows(2) {
                    let lowest = g.height[s][w[0]..w[1]].iter().copied().fold(f32::INFINITY, f32::min);
                    assert!(
                        lowest.abs() <= 0.02 * g.rest_height,
                        "{name} foot {s}: lowest {lowest} in {w:?}"
                    );
                }
                let below = g.height[s].iter().copied().fold(f32::INFINITY, f32::min);
                assert!(below > -0.01 * g.rest_height, "{name}: foot {s} goes {below} below the floor");
                let worst = g.contact_speed[s].iter().copied().fold(0.0f32, f32::max);
                let limit = if behaviour == "run" { 0.2 } else { 0.1 };
                assert!(worst < limit * root_speed, "{name}: foot {s} slides at {worst} units/s");
            }
            // Mid-turn the trunk leans into the turn (toward the left, +X in the path's frame,
            // for a left turn), more at the run than at the slow walk; at the ends it is upright.
            let mid = n / 2;
            let lean = |f: usize| {
                let v = up(c, f, "Neck");
                let left = Quat::from_rotation_y(facing(c, f)) * Vec3::X;
                v.dot(left).atan2(v.y).to_degrees()
            };
            let at_mid: f32 = (mid - 10..mid + 10).map(lean).sum::<f32>() / 20.0;
            let at_start: f32 = (0..20).map(lean).sum::<f32>() / 20.0;
            assert!(
                at_mid * turn.degrees.signum() > at_start * turn.degrees.signum() + 1.0,
                "{name}: lean {at_start}° → {at_mid}°"
            );
            assert!(at_mid.abs() < 25.0, "{name}: lean {at_mid}°");
            assert!(c.all_rotations().iter().all(|q| q.is_finite()));
        }
    }
    // A bad turn is refused, naming the behaviour.
    let bad = bpmg_core::generate::Turn { degrees: 400.0, duration_s: 1.0 };
    let e = bpmg_core::generate::generate_turn("x", "walk", &GaitParams::walk(), bad, &config)
        .expect_err("refused");
    assert!(e.to_string().contains("walk") && e.to_string().contains("400"), "{e}");
}
