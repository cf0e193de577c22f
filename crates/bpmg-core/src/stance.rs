//! The standing body measured from its poses: rest height and leg length when the
//! zero-rotation pose of a skeleton is not a standing one.
//!
//! Thresholds are fractions of the rest height, so the rest height must be the height the
//! character stands at. Many files stand in their zero-rotation pose (CMU BVH, glTF bind poses);
//! others do not: studio exports whose bones run along their local X axes lie flat or fold up
//! until the motion's rotations stand the body up, and a static file root at the room origin
//! adds metres of nothing. So the height is also measured from the poses:
//!
//! - per frame, the highest point of the trunk (head and neck joints with their end sites)
//!   minus the lowest point of the legs (feet and toes with their end sites), along +Y;
//!   skeletons whose names give no trunk or no legs use the highest and lowest body points;
//! - the median over the frames of every clip (at most [`MAX_MEASURED_FRAMES`], evenly
//!   spaced), so a raised arm, a jump or a crouch does not move it;
//! - the leg length likewise: the motion root's height above the lowest leg point.
//!
//! **The rule** ([`choose`]): when the zero-rotation pose's height agrees with the measured one
//! within [`STANDING_TOLERANCE`] (a fraction of the measured height), the skeleton stands in its
//! zero pose and the zero-pose height and leg length stay — so data that always worked (the CMU
//! clips) keeps its rest height and every figure measured on it. Otherwise the measured height
//! and leg length are used. Joints above the motion root (a static file root) are never body
//! points, in either measurement.

use glam::{Affine3A, Quat, Vec3};

use crate::clip::Clip;
use crate::parts::names::{Region, regions};
use crate::skeleton::{RestSource, Skeleton};

/// How far (as a fraction of the measured height) the zero-rotation pose's height may differ
/// from the height measured from the poses for the zero pose to count as standing.
pub const STANDING_TOLERANCE: f32 = 0.2;

/// At most this many frames are measured (evenly spaced over all clips).
pub const MAX_MEASURED_FRAMES: usize = 4096;

/// The standing body measured from poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseMeasure {
    /// Median over frames of the highest trunk point minus the lowest leg point, along +Y.
    pub height: f32,
    /// Median over frames of the motion root's height above the lowest leg point.
    pub leg_length: f32,
    /// Frames measured.
    pub frames: usize,
}

/// Which joints give the top and the bottom of the standing body.
struct Landmarks {
    /// Trunk joints (head, neck, spine …), or every body joint when names give no trunk.
    top: Vec<usize>,
    /// Leg joints (hips down to the toes), or every body joint when names give no legs.
    bottom: Vec<usize>,
}

impl Landmarks {
    fn of(skeleton: &Skeleton) -> Self {
        let regions = regions(skeleton);
        let body: Vec<usize> = (0..skeleton.len()).filter(|&j| !skeleton.is_above_root(j)).collect();
        let pick = |want: Region| -> Vec<usize> {
            body.iter().copied().filter(|&j| regions[j] == want).collect::<Vec<_>>()
        };
        let (top, bottom) = (pick(Region::Trunk), pick(Region::Leg));
        let or_body = |v: Vec<usize>| if v.is_empty() { body.clone() } else { v };
        Self { top: or_body(top), bottom: or_body(bottom) }
    }
}

/// Measures the standing height and leg length of `skeleton` from the poses of `clips` (clips
/// with another joint count are skipped). `None` when no frame could be measured or the
/// measured height is not positive.
#[must_use]
pub fn measure_poses(skeleton: &Skeleton, clips: &[Clip]) -> Option<PoseMeasure> {
    let n = skeleton.len();
    let clips: Vec<&Clip> = clips.iter().filter(|c| c.joint_count() == n).collect();
    let total: usize = clips.iter().map(|c| c.frames()).sum();
    if total == 0 {
        return None;
    }
    let stride = total.div_ceil(MAX_MEASURED_FRAMES).max(1);
    let marks = Landmarks::of(skeleton);
    let root = skeleton.root();
    let mut translations = vec![Vec3::ZERO; n];
    let mut model = vec![Affine3A::IDENTITY; n];
    let mut heights = Vec::with_capacity(total / stride + 1);
    let mut legs = Vec::with_capacity(total / stride + 1);
    // The highest (or lowest) Y of a joint and its end sites.
    let extreme = |model: &[Affine3A], j: usize, high: bool| -> f32 {
        let m = &model[j];
        let mut y = m.translation.y;
        for e in &skeleton.joint(j).end_sites {
            let p = m.transform_point3(*e).y;
            y = if high { y.max(p) } else { y.min(p) };
        }
        y
    };
    let mut k = 0usize;
    for clip in clips {
        for f in 0..clip.frames() {
            k += 1;
            if !(k - 1).is_multiple_of(stride) {
                continue;
            }
            clip.local_translations(skeleton, f, &mut translations);
            skeleton.local_to_model(clip.rotations(f), &translations, &mut model);
            let top = marks.top.iter().map(|&j| extreme(&model, j, true)).fold(f32::NEG_INFINITY, f32::max);
            let bottom =
                marks.bottom.iter().map(|&j| extreme(&model, j, false)).fold(f32::INFINITY, f32::min);
            let h = top - bottom;
            let leg = model[root].translation.y - bottom;
            if h.is_finite() && leg.is_finite() {
                heights.push(h);
                legs.push(leg);
            }
        }
    }
    let frames = heights.len();
    let height = median(&mut heights)?;
    let leg_length = median(&mut legs)?;
    (height > 0.0).then_some(PoseMeasure { height, leg_length, frames })
}

/// The median of `values` (the upper one of the middle two for an even count); `None` when empty.
fn median(values: &mut [f32]) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let mid = values.len() / 2;
    let (_, m, _) = values.select_nth_unstable_by(mid, f32::total_cmp);
    Some(*m)
}

/// The rule of this module: [`RestSource::ZeroPose`] when the zero-rotation pose's height
/// `zero_pose_height` is within [`STANDING_TOLERANCE`] of the measured height (the skeleton
/// stands in its zero pose), else [`RestSource::Poses`].
#[must_use]
pub fn choose(zero_pose_height: f32, measured: &PoseMeasure) -> RestSource {
    if (zero_pose_height - measured.height).abs() <= STANDING_TOLERANCE * measured.height {
        RestSource::ZeroPose
    } else {
        RestSource::Poses
    }
}

/// `skeleton` with its rest height and leg length chosen by [`choose`] from the poses of
/// `clips`, and both measurements recorded in [`Skeleton::rest_info`]. Without measurable
/// poses the skeleton is returned as it is.
#[must_use]
pub fn measure_rest(skeleton: Skeleton, clips: &[Clip]) -> Skeleton {
    let Some(m) = measure_poses(&skeleton, clips) else { return skeleton };
    let zero = skeleton.rest_info().zero_pose_height;
    let source = choose(zero, &m);
    match skeleton.clone().with_pose_rest(source, m.height, m.leg_length, m.frames) {
        Ok(s) => s,
        Err(_) => skeleton,
    }
}

/// The summed bone lengths (offset lengths) of the legs, or of the whole body when names give
/// no legs: a measure of size that no pose changes, for comparing two skeletons of one
/// topology whose zero poses do not stand (a gait's knee bend would move a measured leg length).
#[must_use]
pub fn leg_bone_length(skeleton: &Skeleton) -> f32 {
    let marks = Landmarks::of(skeleton);
    marks.bottom.iter().map(|&j| skeleton.joint(j).offset.length()).sum()
}

/// The factor that puts the root motion of a clip recorded on `from` onto `to` (same topology,
/// other bone lengths): the ratio of their leg lengths when both stand in their zero poses
/// (as it always was), else the ratio of their [`leg_bone_length`]s, which does not depend on
/// what the clips do.
#[must_use]
pub fn retarget_scale(to: &Skeleton, from: &Skeleton) -> f32 {
    let standing = |s: &Skeleton| s.rest_info().source == RestSource::ZeroPose;
    if standing(to) && standing(from) {
        return to.leg_length() / from.leg_length();
    }
    let (a, b) = (leg_bone_length(to), leg_bone_length(from));
    if a.is_finite() && b.is_finite() && a > 0.0 && b > 0.0 {
        a / b
    } else {
        to.leg_length() / from.leg_length()
    }
}

/// The axis a file's body stands along.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum UpAxis {
    /// +X.
    #[serde(rename = "x")]
    X,
    /// +Y: the crate's own convention (BVH, glTF).
    #[serde(rename = "y")]
    Y,
    /// +Z (Blender, 3ds Max and many studio tools).
    #[serde(rename = "z")]
    Z,
    /// −X.
    #[serde(rename = "-x")]
    NegX,
    /// −Y.
    #[serde(rename = "-y")]
    NegY,
    /// −Z.
    #[serde(rename = "-z")]
    NegZ,
}

impl UpAxis {
    /// The unit vector of the axis.
    #[must_use]
    pub fn vector(self) -> Vec3 {
        match self {
            Self::X => Vec3::X,
            Self::Y => Vec3::Y,
            Self::Z => Vec3::Z,
            Self::NegX => Vec3::NEG_X,
            Self::NegY => Vec3::NEG_Y,
            Self::NegZ => Vec3::NEG_Z,
        }
    }

    /// The rotation that turns this axis into +Y: for +Z the one Blender's glTF exporter uses
    /// (`(x, y, z) → (x, z, −y)`, so Blender's −Y forward becomes +Z).
    #[must_use]
    pub fn to_y_up(self) -> Quat {
        use std::f32::consts::{FRAC_PI_2, PI};
        match self {
            Self::Y => Quat::IDENTITY,
            Self::Z => Quat::from_rotation_x(-FRAC_PI_2),
            Self::NegZ => Quat::from_rotation_x(FRAC_PI_2),
            Self::X => Quat::from_rotation_z(FRAC_PI_2),
            Self::NegX => Quat::from_rotation_z(-FRAC_PI_2),
            Self::NegY => Quat::from_rotation_x(PI),
        }
    }

    /// The name as a manifest writes it (`y`, `z`, `-x` …).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::X => "x",
            Self::Y => "y",
            Self::Z => "z",
            Self::NegX => "-x",
            Self::NegY => "-y",
            Self::NegZ => "-z",
        }
    }
}

/// What the poses say about the up axis: the median over frames of the trunk's centre minus
/// the legs' centre (head above feet), summed over the clips given.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpEvidence {
    /// Sum over clips of frames × the clip's median trunk-minus-legs vector.
    pub sum: Vec3,
    /// Frames measured.
    pub frames: usize,
}

impl UpEvidence {
    /// Adds what the poses of `clips` on `skeleton` say. Skeletons whose names give no trunk or
    /// no legs add nothing.
    pub fn add(&mut self, skeleton: &Skeleton, clips: &[Clip]) {
        let regions = regions(skeleton);
        let body = |want: Region| -> Vec<usize> {
            (0..skeleton.len()).filter(|&j| !skeleton.is_above_root(j) && regions[j] == want).collect()
        };
        let (top, bottom) = (body(Region::Trunk), body(Region::Leg));
        if top.is_empty() || bottom.is_empty() {
            return;
        }
        let n = skeleton.len();
        let mut translations = vec![Vec3::ZERO; n];
        let mut model = vec![Affine3A::IDENTITY; n];
        let centre = |model: &[Affine3A], joints: &[usize]| {
            joints.iter().map(|&j| Vec3::from(model[j].translation)).sum::<Vec3>() / joints.len() as f32
        };
        for clip in clips.iter().filter(|c| c.joint_count() == n) {
            let stride = clip.frames().div_ceil(MAX_MEASURED_FRAMES).max(1);
            let mut d: [Vec<f32>; 3] = Default::default();
            for f in (0..clip.frames()).step_by(stride) {
                clip.local_translations(skeleton, f, &mut translations);
                skeleton.local_to_model(clip.rotations(f), &translations, &mut model);
                let v = centre(&model, &top) - centre(&model, &bottom);
                if v.is_finite() {
                    for (a, x) in d.iter_mut().zip(v.to_array()) {
                        a.push(x);
                    }
                }
            }
            let frames = d[0].len();
            let [Some(x), Some(y), Some(z)] = d.map(|mut a| median(&mut a)) else { continue };
            self.sum += Vec3::new(x, y, z) * frames as f32;
            self.frames += frames;
        }
    }

    /// The axis the body stands along: the signed axis of the largest component, when it is
    /// at least twice each other component (else `None`: no clear answer, keep the file's).
    #[must_use]
    pub fn up(&self) -> Option<UpAxis> {
        let a = self.sum.abs();
        let (axis, big, others) = if a.x >= a.y && a.x >= a.z {
            (0, a.x, a.y.max(a.z))
        } else if a.y >= a.z {
            (1, a.y, a.x.max(a.z))
        } else {
            (2, a.z, a.x.max(a.y))
        };
        if !(big > 0.0 && big >= 2.0 * others) {
            return None;
        }
        let positive = self.sum[axis] > 0.0;
        Some(match (axis, positive) {
            (0, true) => UpAxis::X,
            (0, false) => UpAxis::NegX,
            (1, true) => UpAxis::Y,
            (1, false) => UpAxis::NegY,
            (2, true) => UpAxis::Z,
            _ => UpAxis::NegZ,
        })
    }
}

/// Turns a file whose body stands along `up` into the crate's Y-up: the motion root's motion
/// (each frame's local transform) and its rest transform are rotated, as seen from the world,
/// by [`UpAxis::to_y_up`] — through the fixed frame of any joints above it (a static file root
/// stays where it is) — so every body joint's world position `p` becomes `to_y_up * p`.
/// Offsets below the root are untouched (they are relative to their parents).
///
/// # Errors
/// A [`SkeletonError`](crate::SkeletonError) when the turned skeleton is not valid (it always
/// is when `skeleton` was).
pub fn convert_to_y_up(
    skeleton: &Skeleton,
    clips: &mut [Clip],
    up: UpAxis,
) -> Result<Skeleton, crate::SkeletonError> {
    if up == UpAxis::Y {
        return Ok(skeleton.clone());
    }
    let root = skeleton.root();
    // The fixed frame of the root's parent, from the first frame (joints above the root do not
    // move; their rest offsets are their translations).
    let mut fixed = vec![Affine3A::IDENTITY; skeleton.len()];
    let first = clips.iter().find(|c| c.joint_count() == skeleton.len());
    for j in 0..root {
        if skeleton.is_above_root(j) {
            let r = first.map_or(skeleton.joint(j).rest_rotation, |c| c.rotations(0)[j]);
            let local = Affine3A::from_rotation_translation(r, skeleton.joint(j).offset);
            fixed[j] = skeleton.parent(j).map_or(local, |p| fixed[p] * local);
        }
    }
    let parent = skeleton.parent(root).map_or(Affine3A::IDENTITY, |p| fixed[p]);
    let turn = parent.inverse() * Affine3A::from_quat(up.to_y_up()) * parent;
    for clip in clips.iter_mut().filter(|c| c.joint_count() == skeleton.len()) {
        clip.transform_root_motion(root, turn);
    }
    let mut joints = skeleton.joints().to_vec();
    let (_, turn_rotation, _) = turn.to_scale_rotation_translation();
    joints[root].offset = turn.transform_point3(joints[root].offset);
    joints[root].rest_rotation = (turn_rotation * joints[root].rest_rotation).normalize();
    Skeleton::new(joints, root)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Joint;

    /// Hips at the origin, a spine and head up +X, two legs down +X: the zero pose lies along
    /// X; a -90° turn about Z stands it up along +Y.
    fn lying() -> Skeleton {
        Skeleton::new(
            vec![
                Joint::new("Hips", None, Vec3::ZERO),
                Joint::new("Spine", Some(0), Vec3::new(30.0, 0.0, 0.0)),
                Joint::new("Head", Some(1), Vec3::new(40.0, 0.0, 0.0)),
                Joint::new("UpperLeg_L", Some(0), Vec3::new(-5.0, 0.0, 10.0)),
                Joint::new("Foot_L", Some(3), Vec3::new(-85.0, 0.0, 0.0)),
                Joint::new("UpperLeg_R", Some(0), Vec3::new(-5.0, 0.0, -10.0)),
                Joint::new("Foot_R", Some(5), Vec3::new(-85.0, 0.0, 0.0)),
            ],
            0,
        )
        .unwrap()
    }

    fn standing_clip(frames: usize, hips_y: f32) -> Clip {
        let up = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let mut rotations = Vec::new();
        for _ in 0..frames {
            rotations.push(up);
            rotations.extend([Quat::IDENTITY; 6]);
        }
        Clip::new("stand", "stand", 30.0, 7, vec![Vec3::new(0.0, hips_y, 0.0); frames], rotations, vec![])
            .unwrap()
    }

    #[test]
    fn lying_zero_pose_gets_the_measured_height() {
        let s = lying();
        // The zero pose lies along X: its Y extent is 0, so its height is the largest extent.
        assert!((s.rest_height() - 160.0).abs() < 1e-3, "{}", s.rest_height());
        let m = measure_poses(&s, &[standing_clip(5, 90.0)]).unwrap();
        // Head 70 above the hips, feet 90 below them.
        assert!((m.height - 160.0).abs() < 1e-3 && (m.leg_length - 90.0).abs() < 1e-3, "{m:?}");
        assert_eq!(m.frames, 5);
    }

    #[test]
    fn folded_zero_pose_is_replaced_and_standing_one_kept() {
        // The legs folded up beside the spine in the zero pose (75 long, lying along X).
        let mut joints = lying().joints().to_vec();
        joints[4].offset = Vec3::new(25.0, 0.0, 0.0);
        joints[6].offset = Vec3::new(25.0, 0.0, 0.0);
        let folded = Skeleton::new(joints, 0).unwrap();
        // A clip that turns the legs down by 180° about Z and the body by 90° about Z stands
        // it up along +Y: head 70 above the hips, feet 30 below.
        let up = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let down = Quat::from_rotation_z(std::f32::consts::PI);
        let rotations = vec![up, Quat::IDENTITY, Quat::IDENTITY, down, Quat::IDENTITY, down, Quat::IDENTITY];
        let clip = Clip::new("c", "c", 30.0, 7, vec![Vec3::ZERO], rotations, vec![]).unwrap();
        let measured = measure_rest(folded.clone(), std::slice::from_ref(&clip));
        let info = measured.rest_info();
        assert_eq!(info.source, RestSource::Poses);
        // Feet at x = -5 - 25 → 30 below the hips after the fold; head 70 above.
        assert!((measured.rest_height() - 100.0).abs() < 1e-3, "{}", measured.rest_height());
        assert!((measured.leg_length() - 30.0).abs() < 1e-3, "{}", measured.leg_length());
        assert!((info.zero_pose_height - folded.rest_height()).abs() < 1e-6);
        assert_eq!(info.pose_frames, 1);

        // A skeleton standing in its zero pose keeps its zero-pose height even when its poses
        // measure a little less (knees bent).
        let standing = Skeleton::new(
            vec![
                Joint::new("Hips", None, Vec3::new(0.0, 90.0, 0.0)),
                Joint::new("Head", Some(0), Vec3::new(0.0, 70.0, 0.0)),
                Joint::new("LeftUpLeg", Some(0), Vec3::new(10.0, 0.0, 0.0)),
                Joint::new("LeftFoot", Some(2), Vec3::new(0.0, -90.0, 0.0)),
                Joint::new("RightUpLeg", Some(0), Vec3::new(-10.0, 0.0, 0.0)),
                Joint::new("RightFoot", Some(4), Vec3::new(0.0, -90.0, 0.0)),
            ],
            0,
        )
        .unwrap();
        let bent = Quat::from_rotation_x(0.5);
        let rotations = vec![Quat::IDENTITY, Quat::IDENTITY, bent, Quat::IDENTITY, bent, Quat::IDENTITY];
        let clip = Clip::new("c", "c", 30.0, 6, vec![Vec3::new(0.0, 80.0, 0.0)], rotations, vec![]).unwrap();
        let kept = measure_rest(standing.clone(), &[clip]);
        assert_eq!(kept.rest_info().source, RestSource::ZeroPose);
        assert_eq!(kept.rest_height(), standing.rest_height());
        assert_eq!(kept.leg_length(), standing.leg_length());
        let pose = kept.rest_info().pose_height.unwrap();
        assert!(pose < standing.rest_height() && pose > 0.8 * standing.rest_height(), "{pose}");
    }

    #[test]
    fn static_root_is_not_body() {
        // A room root at the origin, the body 500 away: neither measurement sees the root.
        let mut joints = vec![Joint::new("joint_Root", None, Vec3::ZERO)];
        for mut j in lying().joints().iter().cloned() {
            j.parent = Some(j.parent.map_or(0, |p| p + 1));
            joints.push(j);
        }
        joints[1].offset = Vec3::new(500.0, 90.0, 0.0);
        let s = Skeleton::new(joints, 1).unwrap();
        assert!(s.is_above_root(0) && !s.is_above_root(1));
        assert!((s.rest_height() - 160.0).abs() < 1e-3, "{}", s.rest_height());
        let up = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let mut rotations = vec![Quat::IDENTITY, up];
        rotations.extend([Quat::IDENTITY; 6]);
        let clip =
            Clip::new("c", "c", 30.0, 8, vec![Vec3::new(500.0, 90.0, 3.0)], rotations, vec![]).unwrap();
        let m = measure_poses(&s, &[clip]).unwrap();
        assert!((m.height - 160.0).abs() < 1e-3 && (m.leg_length - 90.0).abs() < 1e-3, "{m:?}");
    }

    #[test]
    fn no_poses_leave_the_skeleton_alone() {
        let s = lying();
        assert_eq!(measure_poses(&s, &[]), None);
        assert_eq!(measure_rest(s.clone(), &[]), s);
        let mut v = vec![3.0, 1.0, 2.0];
        assert_eq!(median(&mut v), Some(2.0));
    }
}
