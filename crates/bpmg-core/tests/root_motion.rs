//! Root motion from the feet on clips made "in place" here: real and generated walks and runs
//! lose their motion root's ground progression (a centred moving average over one gait cycle,
//! so the hips' sway within the cycle stays — what an in-place export does), and for a turning
//! trial their heading too; then detection must call them in place (and the originals, and
//! standing clips, not), and the rebuild must give back the original ground path, per gait
//! cycle, without more foot skate than the original.

#![allow(clippy::unwrap_used)]

use std::path::Path;

use bpmg_core::contact::{ContactConfig, Contacts, Feet};
use bpmg_core::metrics::quality::{QualityConfig, SourceQuality};
use bpmg_core::root_motion::{RootMotionConfig, detect_in_place, root_motion_from_feet};
use bpmg_core::{Clip, MotionSet, Segmentation, Skeleton};
use glam::{Affine3A, Quat, Vec2, Vec3};

fn wrap(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f32::consts::PI { r - t } else { r }
}

/// Model transforms of every joint at `frame`.
fn model(skeleton: &Skeleton, clip: &Clip, frame: usize) -> Vec<Affine3A> {
    let mut t = vec![Vec3::ZERO; skeleton.len()];
    let mut out = vec![Affine3A::IDENTITY; skeleton.len()];
    clip.local_translations(skeleton, frame, &mut t);
    skeleton.local_to_model(clip.rotations(frame), &t, &mut out);
    out
}

/// The motion root's horizontal world position, every frame.
fn root_path(skeleton: &Skeleton, clip: &Clip) -> Vec<Vec2> {
    (0..clip.frames())
        .map(|f| {
            let p = model(skeleton, clip, f)[skeleton.root()].translation;
            Vec2::new(p.x, p.z)
        })
        .collect()
}

/// The body's heading every frame, unwrapped: the yaw of the direction square to the line from
/// the right hip to the left (the first two legs).
fn heading(skeleton: &Skeleton, feet: &Feet, clip: &Clip) -> Vec<f32> {
    let (l, r) = (feet.legs()[0].hip, feet.legs()[1].hip);
    let mut out: Vec<f32> = Vec::with_capacity(clip.frames());
    for f in 0..clip.frames() {
        let m = model(skeleton, clip, f);
        let d = m[l].translation - m[r].translation;
        let yaw = (-d.z).atan2(d.x); // the yaw of (−d.z, d.x): +Z when left is +X
        let yaw = match out.last() {
            Some(&prev) => prev + wrap(yaw - prev),
            None => yaw,
        };
        out.push(yaw);
    }
    out
}

/// Centred moving average over `2 half + 1` frames, the window shrunk symmetrically at the ends
/// (so the first and last frames are their own average).
fn moving_average<T>(values: &[T], half: usize) -> Vec<T>
where
    T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f32, Output = T>,
{
    (0..values.len())
        .map(|i| {
            let h = half.min(i).min(values.len() - 1 - i);
            let window = &values[i - h..=i + h];
            let sum = window[1..].iter().fold(window[0], |s, &v| s + v);
            sum * (1.0 / window.len() as f32)
        })
        .collect()
}

/// The clip "in place": each frame's world pose moved back by its ground progression `g_t` (the
/// root's path averaged over `cycle` frames) and, with `turn`, turned back by the heading change
/// since frame 0 (averaged likewise). Written here from the clip's joints, not with the crate's
/// ground code.
fn strip(skeleton: &Skeleton, feet: &Feet, clip: &Clip, cycle: usize, turn: bool) -> Clip {
    let half = cycle / 2;
    let path = moving_average(&root_path(skeleton, clip), half);
    let yaw =
        if turn { moving_average(&heading(skeleton, feet, clip), half) } else { vec![0.0; clip.frames()] };
    let root = skeleton.root();
    let n = skeleton.len();
    let mut rotations = clip.all_rotations().to_vec();
    let mut translations = clip.root_translations().to_vec();
    for f in 0..clip.frames() {
        let m = model(skeleton, clip, f);
        let parent = skeleton.parent(root).map_or(Affine3A::IDENTITY, |p| m[p]);
        let back = Affine3A::from_quat(Quat::from_rotation_y(-(yaw[f] - yaw[0])))
            * Affine3A::from_translation(-Vec3::new(path[f].x, 0.0, path[f].y));
        let local = parent.inverse() * back * m[root];
        let (_, r, t) = local.to_scale_rotation_translation();
        rotations[f * n + root] = r;
        translations[f] = t;
    }
    Clip::new(
        &clip.name,
        &clip.behaviour,
        clip.fps(),
        n,
        translations,
        rotations,
        clip.translation_tracks().to_vec(),
    )
    .unwrap()
}

fn contacts(skeleton: &Skeleton, clip: &Clip, feet: &Feet) -> Contacts {
    let set = MotionSet::new(skeleton.clone(), vec![clip.clone()]).unwrap();
    Contacts::detect(&set, feet, &ContactConfig::default())
}

/// Frames per gait cycle: twice the median time between touch-downs of either foot (a step).
fn cycle_frames(skeleton: &Skeleton, clip: &Clip, feet: &Feet) -> Option<usize> {
    let c = contacts(skeleton, clip, feet);
    let downs: Vec<usize> = (1..clip.frames())
        .filter(|&f| (0..feet.len()).any(|l| c.is_planted(0, f, l) && !c.is_planted(0, f - 1, l)))
        .collect();
    let mut gaps: Vec<usize> = downs.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_unstable();
    gaps.get(gaps.len() / 2).map(|g| 2 * g)
}

/// Skate as the crate measures it (mean horizontal speed of the feet while low and slow).
fn crate_skate(skeleton: &Skeleton, clip: &Clip) -> f32 {
    let set = MotionSet::new(skeleton.clone(), vec![clip.clone()]).unwrap();
    SourceQuality::of(&set, &QualityConfig::default()).clips[0].quality.skate.unwrap()
}

/// Skate on fixed frames: the mean horizontal speed, rest heights per second, of each foot's
/// stiller joint (ankle or toe) over the frames `planted` marks (the original's contacts).
fn held_skate(skeleton: &Skeleton, clip: &Clip, feet: &Feet, planted: &Contacts) -> f32 {
    let pos: Vec<Vec<Affine3A>> = (0..clip.frames()).map(|f| model(skeleton, clip, f)).collect();
    let h = |a: Vec3| Vec2::new(a.x, a.z);
    let (mut sum, mut n) = (0.0, 0);
    for f in 1..clip.frames() {
        for (l, leg) in feet.legs().iter().enumerate() {
            if planted.is_planted(0, f, l) && planted.is_planted(0, f - 1, l) {
                let speed = |j: usize| {
                    (h(pos[f][j].translation.into()) - h(pos[f - 1][j].translation.into())).length()
                };
                let s = leg.toe.map_or(speed(leg.ankle), |t| speed(leg.ankle).min(speed(t)));
                sum += s * clip.fps() / skeleton.rest_height();
                n += 1;
            }
        }
    }
    sum / n as f32
}

/// Per whole gait cycle of `a`'s root path: the largest |speed ratio − 1| and heading
/// difference (degrees) of `b`'s over the same frames, and the number of cycles.
fn path_errors(a: &[Vec2], b: &[Vec2], cycle: usize) -> (f32, f32, usize) {
    let (mut speed, mut heading, mut cycles) = (0.0f32, 0.0f32, 0);
    let mut start = 0;
    while start + cycle < a.len() {
        let (da, db) = (a[start + cycle] - a[start], b[start + cycle] - b[start]);
        speed = speed.max((db.length() / da.length() - 1.0).abs());
        heading = heading.max(wrap(db.x.atan2(db.y) - da.x.atan2(da.y)).abs().to_degrees());
        cycles += 1;
        start += cycle;
    }
    (speed, heading, cycles)
}

/// What one clip gave.
#[derive(Debug)]
#[allow(dead_code)] // read through Debug in the failure message
struct Figures {
    name: String,
    cycles: usize,
    /// Against the capture's root path, per whole gait cycle: largest |speed ratio − 1|.
    speed_error: f32,
    /// … and largest heading difference, degrees.
    heading_error: f32,
    /// Against the path the same rebuild gives the original clip (the capture's path less
    /// what its planted feet slide and twist on the ground): speed and heading errors.
    feet_speed_error: f32,
    feet_heading_error: f32,
    /// The crate's skate, original then rebuilt, rest heights per second.
    skate: (f32, f32),
    /// Skate on the original's contact frames, original then rebuilt.
    held_skate: (f32, f32),
}

/// Strips one clip, checks detection, rebuilds, and measures the rebuild against the original.
fn check(skeleton: &Skeleton, feet: &Feet, clip: &Clip, config: &RootMotionConfig) -> Figures {
    let cycle = cycle_frames(skeleton, clip, feet).unwrap();
    let stripped = strip(skeleton, feet, clip, cycle, false);
    let original = detect_in_place(skeleton, clip, feet);
    let flat = detect_in_place(skeleton, &stripped, feet);
    assert!(!original.in_place, "{}: the original is called in place: {original:?}", clip.name);
    assert!(flat.in_place, "{}: the stripped clip is not called in place: {flat:?}", clip.name);
    let rebuilt = root_motion_from_feet(skeleton, &stripped, feet, config).unwrap();
    assert_eq!(
        (rebuilt.name.as_str(), rebuilt.behaviour.as_str(), rebuilt.frames(), rebuilt.fps()),
        (clip.name.as_str(), clip.behaviour.as_str(), clip.frames(), clip.fps())
    );
    let own = root_motion_from_feet(skeleton, clip, feet, config).unwrap();
    let (a, b) = (root_path(skeleton, clip), root_path(skeleton, &rebuilt));
    let (speed_error, heading_error, cycles) = path_errors(&a, &b, cycle);
    let (feet_speed_error, feet_heading_error, _) = path_errors(&root_path(skeleton, &own), &b, cycle);
    let planted = contacts(skeleton, clip, feet);
    Figures {
        name: clip.name.clone(),
        cycles,
        speed_error,
        heading_error,
        feet_speed_error,
        feet_heading_error,
        skate: (crate_skate(skeleton, clip), crate_skate(skeleton, &rebuilt)),
        held_skate: (
            held_skate(skeleton, clip, feet, &planted),
            held_skate(skeleton, &rebuilt, feet, &planted),
        ),
    }
}

/// Checks the named clips of a folder: detection, and the skate must not grow by more than
/// 10 % (or, for the held skate, by 0.002 rest heights/s: 3 mm/s). With `exact` (clean feet:
/// the generated set) the path must match the capture's within 5 % and 3° per gait cycle.
/// Captured feet slide and twist on the ground (CMU's walks by 10 % of their speed and about
/// +5° per stance), which no rebuild from the feet can see; there the path must match the
/// one the same rebuild gives the original clip (the capture's path less what its planted feet
/// slide and twist) within `feet` (speed share, degrees) per cycle — the rebuild must not
/// depend on whether the clip had its root motion.
fn check_set(dir: &Path, names: &[&str], exact: bool, feet_tolerance: &[(&str, f32, f32)]) {
    check_set_with(dir, names, &RootMotionConfig::default(), exact.then_some(&[][..]), feet_tolerance);
}

/// [`check_set`] with `config`; with `capture`, every clip's path must match the capture's
/// within 3° and 5 % per gait cycle, or the speed share `capture` names for it.
fn check_set_with(
    dir: &Path,
    names: &[&str],
    config: &RootMotionConfig,
    capture: Option<&[(&str, f32)]>,
    feet_tolerance: &[(&str, f32, f32)],
) {
    let set = MotionSet::load_dir(dir).unwrap().set;
    let skeleton = set.skeleton();
    let feet = Feet::find(skeleton, &Segmentation::paper(skeleton).unwrap()).unwrap();
    let mut failures = Vec::new();
    let mut checked = 0;
    for clip in set.clips().iter().filter(|c| names.contains(&c.name.as_str())) {
        let f = check(skeleton, &feet, clip, config);
        eprintln!("{f:?}");
        checked += 1;
        let (speed, degrees) =
            feet_tolerance.iter().find(|t| t.0 == f.name).map_or((0.05, 3.0), |t| (t.1, t.2));
        let off_capture = capture.is_some_and(|c| {
            let tolerance = c.iter().find(|t| t.0 == f.name).map_or(0.05, |t| t.1);
            f.speed_error > tolerance || f.heading_error > 3.0
        });
        if f.cycles == 0
            || off_capture
            || f.feet_speed_error > speed
            || f.feet_heading_error > degrees
            || f.skate.1 > 1.1 * f.skate.0
            || f.held_skate.1 > (1.1 * f.held_skate.0).max(f.held_skate.0 + 0.002)
        {
            failures.push(f);
        }
    }
    assert_eq!(checked, names.len());
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn cmu_walks_and_run_get_their_ground_path_back() {
    let Some(dir) = bpmg_testing::cmu_dir() else { return };
    // The run: 1.6 s, one whole gait cycle with flight phases; 10 % and 5°.
    check_set(&dir, &["walk", "run", "long_step_walk"], false, &[("run", 0.1, 5.0)]);
}

#[test]
fn bandai_walks_and_run_get_their_ground_path_back() {
    let Some(dir) = bpmg_testing::bandai_dir() else { return };
    // The run: 80 frames at 30 fps, three gait cycles with flight phases; 10 % and 10°. The
    // walk: 4° (holding each foot's lowest point, not its ankle or toe joint, its turning
    // rebuild differs from the original's by 3.4° per cycle; 1.9° with the joints).
    check_set(&dir, &["walk", "slow_walk", "run"], false, &[("run", 0.1, 10.0), ("walk", 0.05, 4.0)]);
}

#[test]
fn generated_gaits_get_their_ground_path_back() {
    check_set(
        &bpmg_testing::workspace_root().join("assets/locomotion"),
        &["walk", "run", "long_step_walk", "slow_walk"],
        true,
        &[],
    );
}

/// The loader's rebuild (translation only, the clip's heading kept: in-place exports keep the
/// turn in the hips) gives back the captured path: heading within 3° per gait cycle on every
/// clip, speed within 5 % but on CMU's walk, whose planted feet creep forward through
/// mid-stance at 3–5 % of the walking speed (heel, ankle and toe alike: no point of the foot
/// stands still), and which comes back 7.2 % slow (8 % allowed).
#[test]
fn the_loaders_rebuild_gives_back_the_captured_path() {
    let config = RootMotionConfig { turning: false, ..RootMotionConfig::default() };
    let generated = bpmg_testing::workspace_root().join("assets/locomotion");
    check_set_with(&generated, &["walk", "run", "long_step_walk", "slow_walk"], &config, Some(&[]), &[]);
    if let Some(dir) = bpmg_testing::cmu_dir() {
        let names = ["walk", "run", "long_step_walk"];
        check_set_with(&dir, &names, &config, Some(&[("walk", 0.08)]), &[("run", 0.1, 5.0)]);
    }
    if let Some(dir) = bpmg_testing::bandai_dir() {
        let names = ["walk", "slow_walk", "run"];
        check_set_with(&dir, &names, &config, Some(&[]), &[("run", 0.1, 10.0), ("walk", 0.05, 4.0)]);
    }
}

#[test]
fn standing_clips_are_not_in_place() {
    let Some(dir) = bpmg_testing::bandai_layers_dir() else { return };
    let set = MotionSet::load_dir(&dir).unwrap().set;
    let skeleton = set.skeleton();
    let feet = Feet::find(skeleton, &Segmentation::paper(skeleton).unwrap()).unwrap();
    let mut standing = 0;
    for clip in set.clips() {
        let found = detect_in_place(skeleton, clip, &feet);
        eprintln!("{}: {found:?}", clip.name);
        assert!(!found.in_place, "{}: {found:?}", clip.name);
        standing += usize::from(clip.name != "walk");
    }
    assert_eq!(standing, 3);
}

/// 90° turns of CMU subject 16 lose their horizontal translation and their heading (both
/// averaged over a gait cycle): the rebuild must turn the same way through the trial.
///
/// The turn comes from the planted feet's yaw, and in these captures the planted feet pivot on
/// the ground with the body (the same rebuild on the original clip, whose heading is right,
/// turns by that much: `twist`). So the rebuilt turn is held to the captured one less that
/// pivot, within 25° (16_29 pivots 63° and is 22° off even so), and to at least half the
/// captured turn where the feet pivot less than 30°.
#[test]
fn a_turning_trial_gets_its_turn_back() {
    let Some(dir) = bpmg_testing::cmu16_dir() else { return };
    let mut failures = Vec::new();
    for trial in ["16_17", "16_20", "16_27", "16_29"] {
        let set = MotionSet::load_files(&[dir.join(format!("{trial}.amc"))]).unwrap().set;
        let skeleton = set.skeleton();
        let feet = Feet::find(skeleton, &Segmentation::paper(skeleton).unwrap()).unwrap();
        let clip = &set.clips()[0];
        let cycle = cycle_frames(skeleton, clip, &feet).unwrap();
        let stripped = strip(skeleton, &feet, clip, cycle, true);
        let flat = detect_in_place(skeleton, &stripped, &feet);
        assert!(flat.in_place, "{trial}: {flat:?}");
        let rebuilt =
            root_motion_from_feet(skeleton, &stripped, &feet, &RootMotionConfig::default()).unwrap();
        // Heading change from the first gait cycle to the last, each averaged.
        let change = |c: &Clip| {
            let h = heading(skeleton, &feet, c);
            let mean = |r: std::ops::Range<usize>| r.clone().map(|f| h[f]).sum::<f32>() / r.len() as f32;
            (mean(h.len() - cycle..h.len()) - mean(0..cycle)).to_degrees()
        };
        let (want, got, left) = (change(clip), change(&rebuilt), change(&stripped));
        // How far the capture's planted feet turn on the ground themselves: the turn the same
        // rebuild finds on the original clip, whose root motion is right as it is.
        let own = root_motion_from_feet(skeleton, clip, &feet, &RootMotionConfig::default()).unwrap();
        let twist = change(&own) - want;
        eprintln!(
            "{trial}: heading change {want:.1}° captured, {got:.1}° rebuilt, {left:.1}° left in place; \
             the planted feet turn {twist:.1}° on the ground"
        );
        let half_turn =
            twist.abs() >= 30.0 || (got.signum() == want.signum() && got.abs() >= 0.5 * want.abs());
        if (got - (want + twist)).abs() > 25.0 || left.abs() > 10.0 || !half_turn {
            failures.push((trial, want, got, twist));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
