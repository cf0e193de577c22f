//! Per-part feature vectors: for every frame, the positions of a part's feature joints in the
//! part's anchor frame (see `DESIGN.md`, "Features"), in fractions of rest height.
//!
//! The squared Euclidean distance between two feature rows is the summed squared joint
//! difference of Kovar's point-cloud distance, so a part with fewer joints has smaller
//! distances. Ground-anchored parts (the lower body and the whole body) carry two pseudo-joints
//! after the joints: the root's horizontal velocity in the heading frame
//! (× [`Weights::velocity_s`], two values) and the yaw rate
//! (× [`Weights::yaw_rate_s`] × rest height / 2, one value). The weights come from the
//! build's configuration (`BuildConfig::feature_weights`); this module does not know it.

use glam::{Affine3A, Quat, Vec3};
use rayon::prelude::*;

use crate::motion::MotionSet;

/// The weights of the ground-anchored pseudo-joints, in seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Weights {
    /// Of the root's horizontal velocity (fractions of rest height per second).
    pub(crate) velocity_s: f32,
    /// Of the yaw rate (radians per second).
    pub(crate) yaw_rate_s: f32,
}
use crate::parts::{Anchor, Part, Segmentation};

/// A joint whose position ranges over less than this (in fractions of rest height, on every
/// axis, over every frame of the set) is treated as fixed in its anchor frame and dropped: it
/// adds nothing to any distance but cost (e.g. a hip joint with no rotation channels seen from
/// the root).
pub const STATIC_JOINT_RANGE: f32 = 1e-4;

/// The feature matrix of one part: one row of [`dim`](Self::dim) values per frame of every clip,
/// frame-major, clips in motion-set order.
#[derive(Clone, Debug, PartialEq)]
pub struct PartFeatures {
    /// Part name.
    pub part: String,
    /// The feature joints kept (the part's `feature_joints` minus those that never move in the
    /// anchor frame), ascending. Each takes three values of a row, in this order.
    pub joints: Vec<usize>,
    /// Whether the row ends with the velocity and yaw-rate pseudo-joints (ground anchor).
    pub has_root_motion: bool,
    dim: usize,
    clip_offsets: Vec<usize>,
    values: Vec<f32>,
}

impl PartFeatures {
    /// Features from rows computed elsewhere (tests, custom features): `clip_frames[c]` rows of
    /// `dim` values for each clip, concatenated. `None` when `values` has another length.
    #[cfg(test)]
    #[must_use]
    pub fn from_rows(
        part: impl Into<String>,
        dim: usize,
        clip_frames: &[usize],
        values: Vec<f32>,
    ) -> Option<Self> {
        let mut clip_offsets = Vec::with_capacity(clip_frames.len() + 1);
        clip_offsets.push(0);
        for f in clip_frames {
            clip_offsets.push(clip_offsets[clip_offsets.len() - 1] + f);
        }
        let total = clip_offsets[clip_offsets.len() - 1];
        (values.len() == total * dim).then(|| Self {
            part: part.into(),
            joints: Vec::new(),
            has_root_motion: false,
            dim,
            clip_offsets,
            values,
        })
    }

    /// Values per frame.
    #[inline]
    #[must_use]
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of clips.
    #[inline]
    #[must_use]
    pub fn clip_count(&self) -> usize {
        self.clip_offsets.len() - 1
    }

    /// Frames of clip `clip`.
    #[inline]
    #[must_use]
    pub fn clip_frames(&self, clip: usize) -> usize {
        self.clip_offsets[clip + 1] - self.clip_offsets[clip]
    }

    /// Frames over all clips.
    #[inline]
    #[must_use]
    pub fn total_frames(&self) -> usize {
        self.clip_offsets[self.clip_offsets.len() - 1]
    }

    /// Index of the first frame of `clip` in the global frame order.
    #[inline]
    #[must_use]
    pub fn clip_offset(&self, clip: usize) -> usize {
        self.clip_offsets[clip]
    }

    /// Every row, frame-major over all clips.
    #[inline]
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The row of one frame.
    ///
    /// # Panics
    /// If `clip` or `frame` is out of range.
    #[inline]
    #[must_use]
    pub fn frame(&self, clip: usize, frame: usize) -> &[f32] {
        assert!(frame < self.clip_frames(clip), "frame out of range");
        let start = (self.clip_offsets[clip] + frame) * self.dim;
        &self.values[start..start + self.dim]
    }

    /// The summed squared difference between frame `i` of clip `a` and frame `j` of clip `b`,
    /// computed directly in f64 (the per-frame term of the window distance).
    #[must_use]
    pub fn frame_distance_sq(&self, a: usize, i: usize, b: usize, j: usize) -> f64 {
        self.frame(a, i)
            .iter()
            .zip(self.frame(b, j))
            .map(|(x, y)| {
                let d = f64::from(*x) - f64::from(*y);
                d * d
            })
            .sum()
    }

    /// The window distance `D_p(a, i; b, j)` computed directly (f64, O(W · dim)): the root of
    /// the mean over `k < window` of the per-frame squared differences of frames `i + k` and
    /// `j + k`.
    ///
    /// # Panics
    /// If a window runs past its clip.
    #[must_use]
    pub fn window_distance(&self, a: usize, i: usize, b: usize, j: usize, window: usize) -> f64 {
        let sum: f64 = (0..window).map(|k| self.frame_distance_sq(a, i + k, b, j + k)).sum();
        (sum / window.max(1) as f64).sqrt()
    }
}

/// The anchor frame and root motion of one frame.
#[derive(Clone, Copy)]
struct FrameAnchor {
    /// World (model) position of the motion root.
    root_position: Vec3,
    /// Heading: rotation about +Y of the motion root (its twist about the vertical).
    yaw: f32,
}

/// The twist of `q` about +Y, as an angle in radians (0 when `q` has no defined twist).
fn yaw_of(q: Quat) -> f32 {
    // Swing-twist decomposition: the twist about Y keeps the quaternion's y and w parts.
    let (y, w) = (q.y, q.w);
    if y * y + w * w < 1e-12 { 0.0 } else { 2.0 * y.atan2(w) }
}

/// Wraps an angle difference into (−π, π].
fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let mut x = a % tau;
    if x > std::f32::consts::PI {
        x -= tau;
    } else if x <= -std::f32::consts::PI {
        x += tau;
    }
    x
}

/// Computes every part's features for every clip of `set`.
///
/// The clips must already be at the build frame rate (`config.fps`); velocities use the clips'
/// own frame time. Joints are checked by the caller: every index in `segmentation` must be a
/// joint of `set.skeleton()`.
///
/// # Panics
/// If `segmentation` names a joint outside the skeleton.
#[must_use]
pub fn compute(set: &MotionSet, segmentation: &Segmentation, config: Weights) -> Vec<PartFeatures> {
    let parts = segmentation.parts();
    // Raw rows with every listed feature joint, per clip, per part: built in parallel over clips.
    let per_clip: Vec<Vec<Vec<f32>>> =
        set.clips().par_iter().map(|clip| clip_rows(set, clip, parts, config)).collect();
    let frames_per_clip: Vec<usize> = set.clips().iter().map(crate::Clip::frames).collect();
    let mut clip_offsets = Vec::with_capacity(frames_per_clip.len() + 1);
    clip_offsets.push(0);
    for f in &frames_per_clip {
        clip_offsets.push(clip_offsets[clip_offsets.len() - 1] + f);
    }
    parts
        .iter()
        .enumerate()
        .map(|(p, part)| {
            let has_root_motion = part.anchor == Anchor::Ground;
            let raw_dim = raw_dim(part);
            let joints = part.feature_joints.clone();
            // Which joints move in the anchor frame anywhere in the set.
            let mut lo = vec![f32::INFINITY; raw_dim];
            let mut hi = vec![f32::NEG_INFINITY; raw_dim];
            for rows in &per_clip {
                for row in rows[p].chunks_exact(raw_dim.max(1)) {
                    for (k, v) in row.iter().enumerate() {
                        lo[k] = lo[k].min(*v);
                        hi[k] = hi[k].max(*v);
                    }
                }
            }
            let moving: Vec<bool> = (0..joints.len())
                .map(|n| (0..3).any(|a| hi[3 * n + a] - lo[3 * n + a] >= STATIC_JOINT_RANGE))
                .collect();
            let mut keep_columns: Vec<usize> =
                (0..joints.len()).filter(|&n| moving[n]).flat_map(|n| 3 * n..3 * n + 3).collect();
            keep_columns.extend(3 * joints.len()..raw_dim);
            let dim = keep_columns.len();
            let mut values = Vec::with_capacity(clip_offsets[clip_offsets.len() - 1] * dim);
            for rows in &per_clip {
                for row in rows[p].chunks_exact(raw_dim.max(1)) {
                    values.extend(keep_columns.iter().map(|&k| row[k]));
                }
            }
            let kept = joints.iter().zip(&moving).filter(|(_, m)| **m).map(|(j, _)| *j).collect();
            PartFeatures {
                part: part.name.clone(),
                joints: kept,
                has_root_motion,
                dim,
                clip_offsets: clip_offsets.clone(),
                values,
            }
        })
        .collect()
}

/// Values per row before static joints are dropped.
fn raw_dim(part: &Part) -> usize {
    3 * part.feature_joints.len() + if part.anchor == Anchor::Ground { 3 } else { 0 }
}

/// The raw rows of one clip for every part (`frames × raw_dim(part)` values each).
fn clip_rows(set: &MotionSet, clip: &crate::Clip, parts: &[Part], config: Weights) -> Vec<Vec<f32>> {
    let skeleton = set.skeleton();
    let n = skeleton.len();
    let root = skeleton.root();
    let scale = 1.0 / skeleton.rest_height();
    let frames = clip.frames();
    let dt = 1.0 / clip.fps();
    let mut translations = vec![Vec3::ZERO; n];
    let mut model = vec![Affine3A::IDENTITY; n];
    let mut out: Vec<Vec<f32>> = parts.iter().map(|p| Vec::with_capacity(frames * raw_dim(p))).collect();
    let mut anchors = Vec::with_capacity(frames);
    for f in 0..frames {
        clip.local_translations(skeleton, f, &mut translations);
        skeleton.local_to_model(clip.rotations(f), &translations, &mut model);
        let (_, root_rotation, root_position) = model[root].to_scale_rotation_translation();
        let anchor = FrameAnchor { root_position, yaw: yaw_of(root_rotation) };
        anchors.push(anchor);
        let ground = Affine3A::from_rotation_translation(
            Quat::from_rotation_y(anchor.yaw),
            Vec3::new(root_position.x, 0.0, root_position.z),
        )
        .inverse();
        for (part, rows) in parts.iter().zip(&mut out) {
            let to_anchor = match part.anchor {
                Anchor::Ground => ground,
                Anchor::Root => model[root].inverse(),
                Anchor::Joint(j) => model[j].inverse(),
            };
            for &j in &part.feature_joints {
                let p = to_anchor.transform_point3(Vec3::from(model[j].translation)) * scale;
                rows.extend_from_slice(&p.to_array());
            }
            if part.anchor == Anchor::Ground {
                // Filled below, once the neighbouring frames are known.
                rows.extend_from_slice(&[0.0; 3]);
            }
        }
    }
    // Root motion by central differences (one-sided at the ends), in the heading frame.
    for f in 0..frames {
        let (f0, f1) = (f.saturating_sub(1), (f + 1).min(frames - 1));
        let span = (f1 - f0) as f32 * dt;
        let (velocity, yaw_rate) = if span > 0.0 {
            let d = anchors[f1].root_position - anchors[f0].root_position;
            let local = Quat::from_rotation_y(-anchors[f].yaw) * Vec3::new(d.x, 0.0, d.z);
            (local / span, wrap_angle(anchors[f1].yaw - anchors[f0].yaw) / span)
        } else {
            (Vec3::ZERO, 0.0)
        };
        let v = velocity * config.velocity_s * scale;
        // yaw rate × s × rest height / 2, then in fractions of rest height.
        let w = yaw_rate * config.yaw_rate_s * 0.5;
        for (part, rows) in parts.iter().zip(&mut out) {
            if part.anchor == Anchor::Ground {
                let d = raw_dim(part);
                let row = &mut rows[f * d..(f + 1) * d];
                row[d - 3] = v.x;
                row[d - 2] = v.z;
                row[d - 1] = w;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::clip::Clip;
    use crate::skeleton::{Joint, Skeleton};

    fn skeleton() -> Skeleton {
        Skeleton::new(
            vec![
                Joint::new("Hips", None, Vec3::new(0.0, 1.0, 0.0)),
                Joint::new("Leg", Some(0), Vec3::new(0.0, -1.0, 0.0)),
                Joint::new("Fixed", Some(0), Vec3::new(0.2, 0.0, 0.0)),
                Joint::new("Hand", Some(2), Vec3::new(0.3, 0.0, 0.0)),
            ],
            0,
        )
        .unwrap()
    }

    /// A clip walking along +X while turning, the leg swinging.
    fn clip(frames: usize) -> Clip {
        // The hips bob, so the lower body's joints move in its ground frame.
        let root = (0..frames)
            .map(|f| Vec3::new(f as f32 * 0.02, 1.0 + 0.05 * (f as f32 * 0.1).sin(), 0.0))
            .collect();
        let rot = (0..frames)
            .flat_map(|f| {
                let t = f as f32 * 0.1;
                [
                    Quat::from_rotation_y(0.5 + 0.01 * f as f32),
                    Quat::from_rotation_x(t.sin()),
                    Quat::from_rotation_z(t.cos()),
                    Quat::IDENTITY,
                ]
            })
            .collect();
        Clip::new("c", "walk", 60.0, 4, root, rot, vec![]).unwrap()
    }

    fn segmentation(s: &Skeleton) -> Segmentation {
        Segmentation::new(
            s,
            vec![
                Part {
                    name: "lower".into(),
                    joints: vec![0, 1],
                    feature_joints: vec![0, 1],
                    anchor: Anchor::Ground,
                },
                Part {
                    name: "upper".into(),
                    joints: vec![2, 3],
                    feature_joints: vec![2, 3],
                    anchor: Anchor::Root,
                },
            ],
        )
        .unwrap()
    }

    #[test]
    fn ground_features_drop_heading_and_carry_root_motion() {
        let s = skeleton();
        let set = MotionSet::new(s.clone(), vec![clip(30)]).unwrap();
        let config = crate::graph::BuildConfig::default().feature_weights();
        let f = compute(&set, &segmentation(&s), config);
        // Lower body: the hips move (height stays, but the leg swings: keep both).
        assert_eq!(f[0].joints, vec![0, 1]);
        assert_eq!(f[0].dim(), 9);
        let row = f[0].frame(0, 10);
        // The hips sit at the ground frame's origin, at hip height / rest height.
        assert!(row[0].abs() < 1e-5 && row[2].abs() < 1e-5, "{row:?}");
        assert!((row[1] - (1.0 + 0.05 * 1f32.sin()) / s.rest_height()).abs() < 1e-5);
        // Velocity 0.02 units/frame × 60 fps = 1.2 units/s, along +X in the world, rotated by
        // the heading into the local frame; its length is kept.
        let v = (row[6] * row[6] + row[7] * row[7]).sqrt();
        assert!((v - 1.2 * 0.1 / s.rest_height()).abs() < 1e-4, "{v}");
        // Yaw rate 0.01 rad/frame = 0.6 rad/s × 0.1 s × 0.5.
        assert!((row[8] - 0.6 * 0.1 * 0.5).abs() < 1e-4, "{}", row[8]);
        // Upper: `Fixed` sits rigidly on the root and is dropped; the hand swings with it.
        assert_eq!(f[1].joints, vec![3]);
        assert_eq!(f[1].dim(), 3);
        assert!(!f[1].has_root_motion);
    }

    #[test]
    fn window_distance_is_root_mean_of_summed_squares() {
        let s = skeleton();
        let set = MotionSet::new(s.clone(), vec![clip(40)]).unwrap();
        let f = compute(&set, &segmentation(&s), crate::graph::BuildConfig::default().feature_weights());
        let direct: f64 = (0..5).map(|k| f[0].frame_distance_sq(0, 3 + k, 0, 20 + k)).sum::<f64>() / 5.0;
        assert!((f[0].window_distance(0, 3, 0, 20, 5) - direct.sqrt()).abs() < 1e-12);
        assert_eq!(f[0].window_distance(0, 7, 0, 7, 5), 0.0);
    }

    #[test]
    fn angles_wrap() {
        assert!((wrap_angle(3.0 * std::f32::consts::PI) - std::f32::consts::PI).abs() < 1e-5);
        assert!((yaw_of(Quat::from_rotation_y(0.7)) - 0.7).abs() < 1e-5);
        let tilted = Quat::from_rotation_y(0.4) * Quat::from_rotation_x(0.3);
        assert!((yaw_of(tilted) - 0.4).abs() < 0.05);
    }
}
